//! The topology tables of the right panel: channels, high-level paths and loops, from the
//! trace shown (the live topology, or the planner run's).

use super::App;
use egui::Color32;

fn fmt_opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.3}")).unwrap_or_else(|| "-".into())
}

impl App {
    pub(super) fn channel_table(&mut self, ui: &mut egui::Ui) {
        let channels = self.ctl.trace().channels.clone();
        egui::CollapsingHeader::new(format!("Channels ({})", channels.len()))
            .id_salt("channels")
            .default_open(true)
            .show(ui, |ui| {
                egui::Grid::new("channel table")
                    .striped(true)
                    .num_columns(9)
                    .show(ui, |ui| {
                        for h in [
                            "id",
                            "area m^2",
                            "r_in m",
                            "open m^2",
                            "open r_in m",
                            "thick m",
                            "w_reach",
                            "w_pass",
                            "weight",
                        ] {
                            ui.strong(h);
                        }
                        ui.end_row();
                        for c in &channels {
                            let on = self.channel_highlight == Some(c.id);
                            if ui.selectable_label(on, format!("c{}", c.id)).clicked() {
                                self.channel_highlight = (!on).then_some(c.id);
                            }
                            ui.label(format!("{:.4}", c.area));
                            ui.label(format!("{:.3}", c.inscribed_radius));
                            ui.label(format!("{:.4}", c.aperture.area));
                            ui.label(format!("{:.3}", c.aperture.inscribed_radius));
                            ui.label(format!("{:.3}", c.thickness));
                            ui.label(fmt_opt(c.w_reach));
                            ui.label(fmt_opt(c.w_pass));
                            ui.label(fmt_opt(c.weight));
                            ui.end_row();
                        }
                    });
            });
    }

    pub(super) fn paths_list(&mut self, ui: &mut egui::Ui) {
        let paths = self.ctl.trace().paths.clone();
        egui::CollapsingHeader::new(format!("High-level paths ({})", paths.len()))
            .id_salt("paths")
            .default_open(true)
            .show(ui, |ui| {
                for (i, (nodes, score)) in paths.iter().enumerate().take(50) {
                    let text = format!(
                        "{}#{i} score {score:.3}: {}",
                        if i == 0 { "P* " } else { "" },
                        nodes
                            .iter()
                            .map(|n| n.to_string())
                            .collect::<Vec<_>>()
                            .join(" -> ")
                    );
                    let on = self.path_highlight == Some(i);
                    if ui.selectable_label(on, text).clicked() {
                        self.path_highlight = (!on).then_some(i);
                    }
                }
            });
    }

    pub(super) fn loops_list(&mut self, ui: &mut egui::Ui) {
        let n = self.ctl.trace().loops.len();
        egui::CollapsingHeader::new(format!("Loops ({n})"))
            .id_salt("loops")
            .default_open(false)
            .show(ui, |ui| {
                if !self.layers.loops {
                    ui.weak("turn on the loops layer to see them in the view");
                }
                let mut hover = None;
                for (i, l) in self.ctl.trace().loops.iter().enumerate().take(300) {
                    let [r, g, b] = crate::draw::loop_color_srgb(l.status);
                    let color = Color32::from_rgb(r, g, b);
                    let r = ui
                        .colored_label(
                            color,
                            format!("{i}: {} [{}]", l.status.as_str(), l.segments.join(", ")),
                        )
                        .on_hover_text(if l.reason.is_empty() {
                            "accepted as a channel".to_string()
                        } else {
                            l.reason.clone()
                        });
                    if r.hovered() {
                        hover = Some(i);
                    }
                }
                if hover.is_some() {
                    self.loop_hover = hover;
                }
            });
    }
}
