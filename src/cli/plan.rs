//! `tapom plan`: plan the scene's query with TAPOM or a baseline, re-check, post-process,
//! and write the trajectory.

use super::params::ParamOverrides;
use std::io::IsTerminal;
use std::path::Path;
use tapom::events::{Event, Observer};
use tapom::planning::timing::{GeometricPath, Limits};
use tapom::planning::{self, PlanOptions, PlannerKind, LIMIT_TOLERANCE};
use tapom::trajectory::{check_limits, JointTrajectory, OnInvalid};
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

/// Highest --rate: a JointTrajectory counts time in nanoseconds, and 10 kHz is beyond any
/// arm controller's cycle.
const MAX_RATE: f64 = 10_000.0;

pub struct Args<'a> {
    pub planner: &'a str,
    pub seed: u64,
    pub out: Option<&'a Path>,
    pub joint_trajectory: Option<&'a Path>,
    pub rate: f64,
    pub timing_path: Option<&'a Path>,
    pub json: bool,
    pub no_smooth: bool,
    pub motion: &'a str,
    pub recheck: &'a str,
    pub recheck_resolution: f64,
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
    if a.joint_trajectory.is_some() && !(a.rate.is_finite() && a.rate > 0.0 && a.rate <= MAX_RATE) {
        return Err(Error::field(
            cl,
            "--rate",
            a.rate,
            format!("must be a number of samples per second in (0, {MAX_RATE}]"),
        ));
    }
    let scene = Scene::load(path)?;
    let mut params = scene.params.clone();
    a.overrides.apply(&mut params);
    params
        .validate()
        .map_err(|(k, v, r)| Error::field(cl, format!("--{}", k.replace('_', "-")), v, r))?;
    let motion = super::parse_motion(a.motion, params.motion_resolution)?;
    let recheck = super::parse_recheck(a.recheck, a.recheck_resolution)?;
    let checker = scene.checker();
    scene.validate_query(&checker)?;
    let opts = PlanOptions {
        planner,
        seed: a.seed,
        motion,
        smooth: !a.no_smooth,
        recheck,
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
    let names = scene.robot.joint_names();
    if let (Some(out), Some(m)) = (a.out, &report.motion) {
        m.grid_trajectory(&names).save(out)?;
    }
    let mut sampled_check = None;
    if let (Some(file), Some(m)) = (a.joint_trajectory, &report.motion) {
        let states = m.sample(a.rate);
        let jt = JointTrajectory::from_states(names.clone(), &states);
        // re-check what is written, read the way `tapom check` reads it (times rounded to
        // nanoseconds, the polynomial between samples)
        let tr = jt.clone().into_trajectory(file)?;
        let limits = Limits::of(&scene.robot, params.joint_acceleration);
        let (rep, _) = opts
            .recheck
            .motion(&checker, &tr, OnInvalid::Stop, None)
            .unwrap_or_else(|| unreachable!("no deadline"));
        let lim = check_limits(&tr, &limits, LIMIT_TOLERANCE);
        if rep.valid && lim.is_none() {
            jt.save(file)?;
        }
        sampled_check = Some((rep, lim, jt.points.len()));
    }
    if let (Some(file), Some(m)) = (a.timing_path, &report.motion) {
        let (s, knots) = m.path.knots();
        let limits = Limits::of(&scene.robot, params.joint_acceleration);
        let v = serde_json::json!({
            "scene": report.scene,
            "joint_names": names,
            "path": match m.path {
                GeometricPath::Spline(_) => "natural cubic spline",
                GeometricPath::Polyline { .. } => "polyline with a stop at every knot",
            },
            "s": s,
            "knots": knots,
            "grid": m.profile.grid,
            "velocity": limits.velocity,
            "acceleration": limits.acceleration,
            "duration_s": m.duration(),
            "timing": report.info.get("timing"),
        });
        std::fs::write(file, serde_json::to_string(&v).unwrap_or_default())
            .map_err(|e| Error::io(file, "cannot write the timing path", e))?;
    }
    let sampled_ok = sampled_check
        .as_ref()
        .is_none_or(|(rep, lim, _)| rep.valid && lim.is_none());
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
            if let (Some(t), Some(how)) = (report.duration_s, report.info.get("timing")) {
                println!(
                    "  duration {t:.3} s: {} ({} knots inserted, {} rounds); rest-to-rest {:.3} s, {:.3} s at the velocity limits alone",
                    how["method"].as_str().unwrap_or("?"),
                    how["inserted_knots"],
                    how["rounds"],
                    how["rest_to_rest_s"].as_f64().unwrap_or(0.0),
                    how["rest_to_rest_velocity_only_s"].as_f64().unwrap_or(0.0)
                );
                if let Some(f) = how.get("fallback").and_then(|f| f.as_str()) {
                    println!("  timing fallback: {f}");
                }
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
        if let Some(d) = report.info.get("direct_search") {
            println!(
                "  start -> goal search (RRT-Connect's draws, `direct_share` of the work): {} iterations, {} state checks; everything else {} state checks",
                d["iterations"], d["checks"], d["other_checks"]
            );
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
    if let (Some(file), Some((rep, lim, n))) = (a.joint_trajectory, &sampled_check) {
        // on stderr, so that --json stays one object on stdout
        if sampled_ok {
            eprintln!(
                "joint trajectory written to {} ({n} points at {} Hz, re-checked: {} states, limits within {} %)",
                file.display(),
                a.rate,
                rep.states_checked,
                LIMIT_TOLERANCE * 100.0
            );
        } else {
            eprintln!(
                "{}: not written: the motion sampled at {} Hz fails the re-check: {}",
                file.display(),
                a.rate,
                match (&rep.first_invalid, lim) {
                    (Some(bad), _) =>
                        format!("segment {} (s = {:.4}): {}", bad.segment, bad.s, bad.status),
                    (None, Some(l)) => format!(
                        "{} {} of {} at {} {} exceeds {}",
                        l.joint, l.quantity, l.value, l.at, l.index, l.limit
                    ),
                    (None, None) => String::new(),
                }
            );
        }
    }
    Ok(if report.success && sampled_ok { 0 } else { 1 })
}
