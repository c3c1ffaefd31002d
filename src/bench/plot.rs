//! The results figure: per scene one row of three bar charts (success rate, average planning
//! time with failures at the limit, average time of the successful trials), one bar per
//! planner, as in the paper's results figure. Drawn with plotters into PNG, with a font
//! bundled in the binary so no system font library is needed.

use super::stats::Cell;
use plotters::coord::ranged1d::SegmentValue;
use plotters::prelude::*;
use std::path::Path;

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // the bundled font parses, so this cannot fail at run time
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

/// Bar colour of a planner: TAPOM and its variants in blue shades, baselines in others.
fn colour(planner: &str, i: usize) -> RGBColor {
    if planner.starts_with("tapom") {
        [
            RGBColor(31, 119, 180),
            RGBColor(94, 158, 214),
            RGBColor(23, 76, 128),
        ][i % 3]
    } else {
        [
            RGBColor(255, 127, 14),
            RGBColor(44, 160, 44),
            RGBColor(214, 39, 40),
            RGBColor(148, 103, 189),
            RGBColor(140, 86, 75),
            RGBColor(127, 127, 127),
        ][i % 6]
    }
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

fn bars(
    area: &Area,
    title: &str,
    planners: &[String],
    values: &[Option<f64>],
    max: f64,
    unit: &str,
) -> Result<(), String> {
    let n = planners.len().max(1);
    let max = if max.is_finite() && max > 0.0 {
        max * 1.15
    } else {
        1.0
    };
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(28)
        .y_label_area_size(150)
        .build_cartesian_2d(0.0..max, (0..n).into_segmented())
        .map_err(|e| e.to_string())?;
    let names = planners.to_vec();
    chart
        .configure_mesh()
        .disable_y_mesh()
        .light_line_style(WHITE)
        .y_labels(n)
        .y_label_formatter(&|v| match v {
            SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => {
                names.get(*i).cloned().unwrap_or_default()
            }
            SegmentValue::Last => String::new(),
        })
        .label_style(("sans-serif", 13))
        .x_desc(unit)
        .axis_desc_style(("sans-serif", 13))
        .draw()
        .map_err(|e| e.to_string())?;
    for (i, (p, v)) in planners.iter().zip(values).enumerate() {
        let Some(v) = v else {
            chart
                .draw_series(std::iter::once(Text::new(
                    "no success",
                    (0.0, SegmentValue::CenterOf(i)),
                    ("sans-serif", 12).into_font().color(&BLACK),
                )))
                .map_err(|e| e.to_string())?;
            continue;
        };
        let c = colour(p, i);
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [
                    (0.0, SegmentValue::Exact(i)),
                    (*v, SegmentValue::Exact(i + 1)),
                ],
                c.filled(),
            )))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!(" {v:.2}"),
                (*v, SegmentValue::CenterOf(i)),
                ("sans-serif", 12).into_font().color(&BLACK),
            )))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn scene_row(area: &Area, scene: &str, cells: &[&Cell]) -> Result<(), String> {
    let planners: Vec<String> = cells.iter().map(|c| c.planner.clone()).collect();
    let limit = cells.iter().map(|c| c.time_limit_s).fold(0.0, f64::max);
    let parts = area.split_evenly((1, 3));
    let rate: Vec<Option<f64>> = cells.iter().map(|c| Some(100.0 * c.success_rate)).collect();
    bars(
        &parts[0],
        &format!("{scene}: success rate"),
        &planners,
        &rate,
        100.0,
        "% of trials",
    )?;
    let avg: Vec<Option<f64>> = cells.iter().map(|c| Some(c.avg_time_s)).collect();
    bars(
        &parts[1],
        &format!("{scene}: average time (failures at {limit} s)"),
        &planners,
        &avg,
        limit,
        "seconds",
    )?;
    let ok: Vec<Option<f64>> = cells.iter().map(|c| c.avg_success_time_s).collect();
    let ok_max = ok.iter().flatten().copied().fold(0.0, f64::max);
    bars(
        &parts[2],
        &format!("{scene}: average successful time"),
        &planners,
        &ok,
        ok_max,
        "seconds",
    )?;
    Ok(())
}

/// Draws one row per scene of `cells` (scenes in order of appearance) into a PNG.
pub fn figure(path: &Path, cells: &[Cell]) -> Result<(), String> {
    register_font();
    let (scenes, planners) = super::stats::order_cells(cells);
    let planners = planners.len().max(1);
    let row_h = (60 + 26 * planners) as u32;
    let h = row_h * scenes.len().max(1) as u32;
    let root = BitMapBackend::new(path, (1500, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let rows = root.split_evenly((scenes.len().max(1), 1));
    for (scene, area) in scenes.iter().zip(&rows) {
        let cs: Vec<&Cell> = cells.iter().filter(|c| c.scene == *scene).collect();
        scene_row(area, scene, &cs)?;
    }
    root.present()
        .map_err(|e| format!("{}: cannot write the plot: {e}", path.display()))
}
