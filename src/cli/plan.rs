//! `tapom plan`: plan the scene's query with TAPOM or a baseline, re-check, post-process,
//! and write the trajectory.

use super::params::ParamOverrides;
use std::io::IsTerminal;
use std::path::Path;
use tapom::events::{Event, Observer};
use tapom::planning::{self, PlanOptions, PlannerKind};
use tapom::{Error, Scene};

/// Shows the current stage on a terminal.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    segments: u64,
}

impl Observer for Progress {
    fn event(&mut self, e: &Event) {
        let Some(bar) = &self.bar else { return };
        match e {
            Event::StageStarted { stage } => bar.set_message(stage.clone()),
            Event::Segment {
                from, to, success, ..
            } => {
                self.segments += 1;
                bar.set_message(format!(
                    "connection: segment {from} -> {to} {} ({} tried)",
                    if *success { "connected" } else { "failed" },
                    self.segments
                ));
            }
            _ => {}
        }
        bar.tick();
    }
}

pub struct Args<'a> {
    pub planner: &'a str,
    pub seed: u64,
    pub out: Option<&'a Path>,
    pub json: bool,
    pub no_smooth: bool,
    pub motion: &'a str,
    pub sink: super::Sink<'a>,
    pub overrides: &'a ParamOverrides,
}

pub fn run(path: &Path, a: &Args) -> Result<i32, Error> {
    let cl = Path::new("<command line>");
    let names: Vec<&str> = PlannerKind::ALL.iter().map(|k| k.name()).collect();
    let planner = PlannerKind::parse(a.planner).ok_or_else(|| {
        Error::field(
            cl,
            "--planner",
            a.planner,
            format!("use one of: {}", names.join(", ")),
        )
    })?;
    let scene = Scene::load(path)?;
    let mut params = scene.params.clone();
    a.overrides.apply(&mut params);
    params
        .validate()
        .map_err(|(k, v, r)| Error::field(cl, format!("--{}", k.replace('_', "-")), v, r))?;
    let motion = super::parse_motion(a.motion, params.motion_resolution)?;
    let checker = scene.checker();
    scene.validate_query(&checker)?;
    let opts = PlanOptions {
        planner,
        seed: a.seed,
        motion,
        smooth: !a.no_smooth,
        recheck_resolution: 1e-4,
        cancel: None,
    };
    let bar = (!a.json && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new_spinner();
        b.set_style(
            indicatif::ProgressStyle::with_template("{spinner} {elapsed} {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
        );
        b.enable_steady_tick(std::time::Duration::from_millis(120));
        b
    });
    let mut progress = Progress { bar, segments: 0 };
    let mut recorder = super::recorder(&scene, a.sink)?;
    let report = match recorder.as_mut() {
        Some(r) => {
            let report = planning::plan(
                &scene,
                &checker,
                &params,
                &opts,
                &mut tapom::events::Fanout(vec![&mut progress, r]),
            );
            // the direct probe ended the run before the high level: record the high level
            // anyway, so that the recording shows the channels and routes (the path does not
            // depend on it, and the report's times do not include it)
            let probed = report.high_level.is_none()
                && matches!(planner, PlannerKind::Tapom | PlannerKind::TapomNoPrioritize);
            if probed {
                tapom::topology::analyze(&scene, &checker, &params, a.seed, r);
            }
            report
        }
        None => planning::plan(&scene, &checker, &params, &opts, &mut progress),
    };
    #[cfg(feature = "rerun")]
    if let Some(r) = recorder {
        if let Some(t) = &report.trajectory {
            r.log_trajectory(t, &checker);
        }
        r.finish().map_err(|e| a.sink.error(e))?;
    }
    if let Some(b) = &progress.bar {
        b.finish_and_clear();
    }
    if let (Some(out), Some(traj)) = (a.out, &report.trajectory) {
        traj.save(out)?;
    }
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).unwrap_or_default()
        );
    } else {
        println!(
            "scene {} planner {} seed {}",
            report.scene, report.planner, report.seed
        );
        if report.success {
            println!(
                "found a path in {:.3} s: {} waypoints ({} raw), joint path length {:.3} rad, {} collision checks, {} iterations",
                report.time_s, report.waypoints, report.raw_waypoints, report.joint_path_length, report.collision_checks, report.iterations
            );
            if let Some(t) = report
                .trajectory
                .as_ref()
                .and_then(|t| t.times.as_ref())
                .and_then(|t| t.last())
            {
                println!("  duration {t:.3} s at the URDF velocity limits");
            }
        } else {
            let why = report
                .info
                .get("failure")
                .and_then(|v| v.as_str())
                .unwrap_or("the search ran out of time");
            println!(
                "no path after {:.3} s: stage `{}` failed ({})",
                report.time_s,
                report.stage.as_deref().unwrap_or("?"),
                why
            );
        }
        if let Some(hl) = &report.high_level {
            println!(
                "  high level: {} channels, P* = {}",
                hl["channels"], hl["best_path"]
            );
        }
        for key in ["high_level_fallback", "fallback"] {
            if let Some(f) = report.info.get(key) {
                println!("  {key}: {}", f.as_str().unwrap_or(""));
            }
        }
        println!(
            "  time per stage: {}",
            report
                .stage_times
                .iter()
                .map(|(k, v)| format!("{k} {v:.3} s"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        if let (Some(out), true) = (a.out, report.success) {
            println!("  trajectory written to {}", out.display());
        }
    }
    Ok(if report.success { 0 } else { 1 })
}
