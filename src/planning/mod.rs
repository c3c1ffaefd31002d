//! Planning in joint space: TAPOM's low level and the baselines the paper compares against,
//! all on the same checker, bounds, motion check, step size and seeds, plus the dense
//! re-check and post-processing every returned path goes through.

pub mod budget;
pub mod est;
pub mod forest;
pub mod kdtree;
pub mod prm;
pub mod problem;
pub mod push;
pub mod rrt;
pub mod rrt_connect;
pub mod rrt_star;
pub mod smooth;
pub mod space;
pub mod stepper;
pub mod tapom;
pub mod timing;
pub mod tree;
pub mod validity;

pub use budget::{Budget, CancelToken};
pub use problem::{Problem, RawPlan, Settings};

use crate::collision::{Checker, MotionCheck};
use crate::events::{Event, Observer};
use crate::params::PlannerParams;
use crate::scene::Scene;
use crate::topology::{self, Topology};
use crate::trajectory::{certified_check, dense_check_until, CheckReport, Trajectory};
use rand::SeedableRng;
use serde::Serialize;
use space::Config;
use std::time::Instant;

/// Share of the time limit the search may use (the high level, IK, keyframes and the planner
/// itself); smoothing and the re-check have the rest.
pub const SEARCH_SHARE: f64 = 0.97;
/// Mixed into the seed for TAPOM's passes (passages, keyframes, local trees, segments), whose
/// stream is kept apart from the direct search's (which is RRT-Connect's own).
const PASS_STREAM: u64 = 0x9e37_79b9_7f4a_7c15;
/// Smoothing stops at this share of the time limit.
pub const SMOOTH_SHARE: f64 = 0.98;
/// The dense re-check gives up at this share (or earlier, when its rate says it will not
/// finish), leaving the rest to the certified per-edge check that replaces it.
pub const RECHECK_SHARE: f64 = 0.99;

/// Every planner `tapom plan` runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum PlannerKind {
    Tapom,
    TapomNoHighlevel,
    TapomNoPrioritize,
    RrtConnect,
    Rrt,
    Prm,
    LazyPrm,
    Est,
    RrtStar,
}

impl PlannerKind {
    pub const ALL: [PlannerKind; 9] = [
        PlannerKind::Tapom,
        PlannerKind::TapomNoHighlevel,
        PlannerKind::TapomNoPrioritize,
        PlannerKind::RrtConnect,
        PlannerKind::Rrt,
        PlannerKind::Prm,
        PlannerKind::LazyPrm,
        PlannerKind::Est,
        PlannerKind::RrtStar,
    ];

    pub fn name(&self) -> &'static str {
        match self {
            PlannerKind::Tapom => "tapom",
            PlannerKind::TapomNoHighlevel => "tapom-no-highlevel",
            PlannerKind::TapomNoPrioritize => "tapom-no-prioritize",
            PlannerKind::RrtConnect => "rrt-connect",
            PlannerKind::Rrt => "rrt",
            PlannerKind::Prm => "prm",
            PlannerKind::LazyPrm => "lazy-prm",
            PlannerKind::Est => "est",
            PlannerKind::RrtStar => "rrt-star",
        }
    }

    pub fn parse(s: &str) -> Option<PlannerKind> {
        PlannerKind::ALL.into_iter().find(|k| k.name() == s)
    }

    fn uses_high_level(&self) -> bool {
        matches!(self, PlannerKind::Tapom | PlannerKind::TapomNoPrioritize)
    }
}

/// How a run is set up besides the scene's parameters.
#[derive(Clone, Debug)]
pub struct PlanOptions {
    pub planner: PlannerKind,
    pub seed: u64,
    pub motion: MotionCheck,
    /// Shortcut and keep the result (the raw path is reported either way).
    pub smooth: bool,
    /// How the returned path and its timed motion are re-checked.
    pub recheck: Recheck,
    /// Stops the search early (the viewer's Reset); `None` runs to the budget.
    pub cancel: Option<budget::CancelToken>,
}

impl PlanOptions {
    /// `tapom plan`'s defaults for `planner` and `seed`: certified edges, shortcutting, the
    /// certified re-check, nothing to cancel it.
    pub fn new(planner: PlannerKind, seed: u64) -> PlanOptions {
        PlanOptions {
            planner,
            seed,
            motion: MotionCheck::CERTIFIED,
            smooth: true,
            recheck: Recheck::Certified,
            cancel: None,
        }
    }
}

/// How a run re-checks what it returns (the path edge by edge, then the timed motion the arm
/// runs, segment by segment) before it reports success. Never skipped: the search's own
/// edge checks may be discrete, and the timed motion is a spline, not the planner's edges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Recheck {
    /// Every edge and every segment of the timed motion proven free by the certified check
    /// (clearance bounds that hold between its states, no state within 10 um of contact):
    /// a few dozen states per edge, so it costs milliseconds where the dense re-check costs
    /// tens of thousands of states.
    Certified,
    /// Every state at most `resolution` rad apart on any joint (what `tapom check` runs):
    /// independent of the certified check's bounds, blind between its samples.
    Dense { resolution: f64 },
}

impl Recheck {
    /// The dense re-check at 1e-4 rad, `tapom check`'s default.
    pub const DENSE: Recheck = Recheck::Dense { resolution: 1e-4 };

    pub fn name(&self) -> String {
        match self {
            Recheck::Certified => "certified".into(),
            Recheck::Dense { resolution } => format!("dense at {resolution} rad"),
        }
    }

    /// Re-checks the states along the path's straight edges: dense until `end` (certified
    /// per edge when the dense check would not finish by then), or certified.
    pub fn path(&self, checker: &Checker, points: &[Config], end: Instant) -> (CheckReport, bool) {
        match *self {
            Recheck::Certified => (certified_check(checker, points), false),
            Recheck::Dense { resolution } => {
                match dense_check_until(checker, points, resolution, Some(end)) {
                    Some(r) => (r, false),
                    None => (certified_check(checker, points), true),
                }
            }
        }
    }

    /// Re-checks the timed motion segment by segment: the report and the failing segments,
    /// or `None` when `end` passed first.
    pub fn motion(
        &self,
        checker: &Checker,
        tr: &Trajectory,
        on_invalid: crate::trajectory::OnInvalid,
        end: Option<Instant>,
    ) -> Option<(CheckReport, Vec<usize>)> {
        match *self {
            Recheck::Certified => {
                crate::trajectory::certified_check_motion(checker, tr, on_invalid, end)
            }
            Recheck::Dense { resolution } => {
                // A candidate that fails usually fails over far more than 10 re-check
                // steps, so a pass at 10 times the step finds where it fails at a tenth of
                // the cost; only a candidate that passes it gets the full resolution, which
                // alone accepts it.
                let coarse = crate::trajectory::dense_check_motion(
                    checker,
                    tr,
                    10.0 * resolution,
                    on_invalid,
                    end,
                )?;
                if !coarse.0.valid {
                    return Some(coarse);
                }
                crate::trajectory::dense_check_motion(checker, tr, resolution, on_invalid, end)
            }
        }
    }
}

/// Everything `tapom plan --json` reports.
#[derive(Clone, Debug, Serialize)]
pub struct PlanReport {
    pub scene: String,
    pub planner: &'static str,
    pub seed: u64,
    pub success: bool,
    pub time_s: f64,
    /// State checks (collision queries) made, the dense re-check included.
    pub collision_checks: u64,
    pub iterations: u64,
    pub waypoints: usize,
    pub raw_waypoints: usize,
    pub joint_path_length: f64,
    /// The stage that failed, when `success` is false.
    pub stage: Option<String>,
    /// Raw or smoothed paths that failed the dense re-check (0 with the certified motion check
    /// unless there is a bug; the discrete check can miss thin obstacles between its states).
    pub recheck_failures: u32,
    /// Seconds per stage.
    pub stage_times: Vec<(String, f64)>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub high_level: Option<serde_json::Value>,
    pub info: serde_json::Map<String, serde_json::Value>,
    /// The planner's waypoints, with the times the timed motion passes them.
    #[serde(skip)]
    pub trajectory: Option<Trajectory>,
    /// Duration (s) of the timed motion.
    pub duration_s: Option<f64>,
    /// The timed motion the arm runs (`tapom plan --out`, `--joint-trajectory`).
    #[serde(skip)]
    pub motion: Option<timing::Timed>,
}

/// Counts stage times from the event stream while forwarding events to the caller's observer.
struct Timing<'a> {
    inner: &'a mut dyn Observer,
    times: Vec<(String, f64)>,
}

impl Observer for Timing<'_> {
    fn event(&mut self, e: &Event) {
        if let Event::StageFinished { stage, seconds } = e {
            match self.times.iter_mut().find(|(s, _)| s == stage) {
                Some(t) => t.1 += seconds,
                None => self.times.push((stage.clone(), *seconds)),
            }
        }
        self.inner.event(e);
    }
}

/// Share of a limit by which a written trajectory may exceed it: TOPP-RA meets the limits
/// exactly at its grid points only; between them they drift with the path's tangent. The
/// same tolerance is `tapom check --limit-tolerance`'s default.
pub const LIMIT_TOLERANCE: f64 = 0.01;

/// Times the re-checked path: [`timing::smooth_time`] with the re-check of every grid
/// sample's motion (the polynomial between samples, as `tapom check` reads it) until `end`.
fn time_final_path(
    checker: &Checker,
    path: &[Config],
    names: &[String],
    limits: &timing::Limits,
    opts: &PlanOptions,
    end: Instant,
) -> Result<timing::Outcome, timing::TimingError> {
    let mut check = |tr: &Trajectory| {
        opts.recheck
            .motion(
                checker,
                tr,
                crate::trajectory::OnInvalid::NextSegment,
                Some(end),
            )
            .map(|(_, bad)| bad)
            .ok_or_else(|| "the smoothed path's re-check ran past the time limit".to_string())
    };
    timing::smooth_time(path, names, limits, LIMIT_TOLERANCE, &mut check)
}

/// Plans the scene's query with one planner; never panics on a failed search.
pub fn plan(
    scene: &Scene,
    checker: &Checker,
    params: &PlannerParams,
    opts: &PlanOptions,
    obs: &mut dyn Observer,
) -> PlanReport {
    let t0 = Instant::now();
    checker.reset_counters();
    // what the thread's earlier checks kept would change this run's counts, not its answers
    crate::collision::compiled::forget_kept();
    // The limit holds for the whole run: the search (high level and IK included) stops at
    // SEARCH_SHARE of it, smoothing at SMOOTH_SHARE, and the re-check takes the rest (dense
    // when it fits, certified per edge when it would not).
    let limit = params.time_limit;
    let until = |share: f64| {
        Budget {
            deadline: Some(t0 + std::time::Duration::from_secs_f64((limit * share).max(0.0))),
            max_iters: None,
            cancel: None,
        }
        .with_cancel(opts.cancel)
    };
    let overall = until(SEARCH_SHARE);
    let smoothing_budget = until(SMOOTH_SHARE);
    let end = t0 + std::time::Duration::from_secs_f64((limit * RECHECK_SHARE).max(0.0));
    let mut rng = rand_pcg::Pcg64::seed_from_u64(opts.seed);
    let problem = Problem {
        validity: validity::CheckerSpace {
            checker,
            motion: opts.motion,
        },
        start: scene.start.clone(),
        goal: scene.goal.clone(),
        bounds: scene.robot.limits(),
    };
    let settings = Settings::of(params);
    let mut timing = Timing {
        inner: obs,
        times: Vec::new(),
    };
    let mut topo: Option<Topology> = None;
    let raw = if opts.planner.uses_high_level() {
        // the direct probe: a few iterations of the start -> goal BiRRT before anything
        // else. Where the passage is not narrow this is all it takes (the high level,
        // keyframes and pushes would cost more than the search); where it is, it costs one
        // small budget, and the same search continues beside the keyframe passes.
        let mut direct = tapom::Direct::new(&problem, opts.seed);
        // the passes draw from a stream of their own (the high level seeds its own from
        // the seed), so that the direct search's draws are RRT-Connect's whatever they do;
        // smoothing then draws from the outer `rng`, untouched by the search
        let mut rng = rand_pcg::Pcg64::seed_from_u64(opts.seed ^ PASS_STREAM);
        let mut probe_iters = 0u64;
        let probe = Budget::iterations(params.direct_probe_iters as u64).within(&overall);
        let probed = (params.direct_probe_iters > 0)
            .then(|| direct.run(&problem, params, &probe, &mut probe_iters, &mut timing))
            .flatten();
        let mut r = if let Some(path) = probed {
            let mut info = serde_json::Map::new();
            info.insert(
                "fallback".into(),
                format!(
                    "the direct probe ({} iterations of the start -> goal BiRRT, before the high level) connected",
                    params.direct_probe_iters
                )
                .into(),
            );
            RawPlan {
                path: Some(path),
                iterations: probe_iters,
                failed_stage: None,
                info,
            }
        } else {
            let t =
                topology::analyze_within(scene, checker, params, opts.seed, &overall, &mut timing);
            let variant = tapom::Variant {
                prioritize: opts.planner != PlannerKind::TapomNoPrioritize,
            };
            let mut r = match t.out_of_time {
                // the high level used the time: no low level to run, the stage is named
                Some(stage) => {
                    let mut r = RawPlan::failed(stage, 0);
                    r.info.insert(
                        "failure".into(),
                        format!(
                            "the time limit ({limit} s) ran out in the high level, in stage `{stage}` ({} loops, {} channels so far)",
                            t.loops.len(),
                            t.channels.len()
                        )
                        .into(),
                    );
                    r
                }
                None => crate::events::stage(&mut timing, "low_level", |o| {
                    tapom::plan(
                        scene,
                        &t,
                        &problem,
                        params,
                        variant,
                        &overall,
                        &mut direct,
                        &mut rng,
                        o,
                    )
                }),
            };
            r.iterations += probe_iters;
            topo = Some(t);
            r
        };
        // what the start -> goal search beside the passes did, and what everything else did
        // (state checks): the split `direct_share` sets, and the iterations that RRT-Connect
        // with the same seed would have run to this point
        r.info.insert(
            "direct_search".into(),
            serde_json::json!({
                "iterations": direct.iterations(),
                "checks": direct.work(),
                "other_checks": direct.other_checks(&problem),
            }),
        );
        r
    } else {
        crate::events::stage(&mut timing, "search", |_| match opts.planner {
            PlannerKind::TapomNoHighlevel | PlannerKind::RrtConnect => {
                rrt_connect::plan(&problem, &settings, &overall, &mut rng)
            }
            PlannerKind::Rrt => rrt::plan(&problem, &settings, &overall, &mut rng),
            PlannerKind::Prm => prm::plan(&problem, &settings, &overall, &mut rng),
            PlannerKind::LazyPrm => prm::plan_lazy(&problem, &settings, &overall, &mut rng),
            PlannerKind::Est => est::plan(&problem, &settings, &overall, &mut rng),
            PlannerKind::RrtStar => rrt_star::plan(&problem, &settings, &overall, &mut rng),
            PlannerKind::Tapom | PlannerKind::TapomNoPrioritize => RawPlan::failed("search", 0),
        })
    };
    let mut report = PlanReport {
        scene: scene.name.clone(),
        planner: opts.planner.name(),
        seed: opts.seed,
        success: false,
        time_s: 0.0,
        collision_checks: 0,
        iterations: raw.iterations,
        waypoints: 0,
        raw_waypoints: 0,
        joint_path_length: 0.0,
        stage: raw.failed_stage.clone(),
        recheck_failures: 0,
        stage_times: Vec::new(),
        high_level: topo.as_ref().map(|t| {
            serde_json::json!({
                "channels": t.channels.len(),
                "paths": t.paths.len(),
                "best_path": t.best_path().map(|p| serde_json::json!(p.nodes)),
                "best_score": t.best_path().map(|p| p.score),
            })
        }),
        info: raw.info.clone(),
        trajectory: None,
        duration_s: None,
        motion: None,
    };
    if let Some(path) = raw.path {
        timing.event(&Event::RawPath {
            points: path.clone(),
        });
        report.raw_waypoints = path.len();
        let endpoints_ok = path.first() == Some(&scene.start) && path.last() == Some(&scene.goal);
        // Shortcut first, then re-check what would be returned: the smoothed path, and the
        // raw one only when that fails. Every returned path is re-checked densely; a raw path
        // that is shortcut away is never returned, so re-checking it would only cost time.
        let mut smoothed = None;
        if endpoints_ok && opts.smooth && params.shortcut_iters > 0 {
            smoothed = Some(crate::events::stage(&mut timing, "smoothing", |_| {
                smooth::shortcut(
                    &problem,
                    &path,
                    params.shortcut_iters,
                    &smoothing_budget,
                    &mut rng,
                )
            }));
        }
        let mut certified_rechecks = 0u32;
        let mut recheck = |timing: &mut Timing, points: &[Config]| {
            crate::events::stage(timing, "recheck", |_| {
                let (r, fell_back) = opts.recheck.path(checker, points, end);
                certified_rechecks += fell_back as u32;
                r
            })
        };
        let mut final_path = None;
        if let Some(sm) = smoothed {
            if recheck(&mut timing, &sm).valid {
                final_path = Some(sm);
            } else {
                report.recheck_failures += 1;
            }
        }
        if final_path.is_none() {
            let raw_check = recheck(&mut timing, &path);
            if endpoints_ok && raw_check.valid {
                final_path = Some(path.clone());
            } else {
                // what the re-check found, so a failure can be reproduced and diagnosed
                let mut why = serde_json::json!({ "endpoints_match": endpoints_ok });
                if let Some(bad) = &raw_check.first_invalid {
                    why["first_invalid"] = serde_json::to_value(bad).unwrap_or_default();
                    if let Some(w) = path.get(bad.segment..bad.segment + 2) {
                        why["segment_from"] = serde_json::json!(w[0]);
                        why["segment_to"] = serde_json::json!(w[1]);
                        why["motion_check_accepts_segment"] =
                            checker.motion_valid(&w[0], &w[1], opts.motion).into();
                    }
                }
                report.info.insert("recheck".into(), why);
                // the planner's own edge checks accepted a path the dense re-check refuses:
                // with the certified check this is a bug; with --motion discrete it is the
                // known blind spot of a coarse resolution. Either way the path is never
                // returned as a success.
                report.recheck_failures += 1;
                report.info.insert(
                    "failure".into(),
                    format!("the raw path failed the re-check ({}; with --motion discrete, a finer planner.motion_resolution or --motion certified avoids this)", opts.recheck.name()).into(),
                );
                report.stage = Some("recheck".into());
            }
        }
        let mode = if certified_rechecks > 0 {
            "certified per edge: the dense re-check would have run past the time limit".into()
        } else {
            opts.recheck.name()
        };
        report.info.insert("recheck_mode".into(), mode.into());
        if let Some(final_path) = final_path {
            let names = scene.robot.joint_names();
            let limits = timing::Limits::of(&scene.robot, params.joint_acceleration);
            let outcome = crate::events::stage(&mut timing, "timing", |_| {
                time_final_path(checker, &final_path, &names, &limits, opts, end)
            });
            // what the rest-to-rest timing of issue 15 gave (velocity limits only, a stop at
            // every waypoint): the "before" of BENCHMARKS.md
            let vmax = limits.velocity.clone();
            let old = smooth::time_parameterize(&final_path, &vmax, &vec![None; vmax.len()]);
            let mut how = serde_json::json!({
                "rest_to_rest_velocity_only_s": old.last().copied().unwrap_or(0.0),
                "rest_to_rest_s": timing::rest_to_rest_duration(&final_path, &limits),
                "velocity_limits": limits.velocity,
                "acceleration_limits": limits.acceleration,
            });
            let times = match outcome {
                Ok(o) => {
                    how["method"] = if o.smooth {
                        "toppra on a natural cubic spline through the waypoints (no stops)"
                    } else {
                        "rest-to-rest (a stop at every waypoint)"
                    }
                    .into();
                    how["rounds"] = o.rounds.into();
                    how["inserted_knots"] = o.inserted.into();
                    how["duration_s"] = o.timed.duration().into();
                    if let Some(why) = &o.fallback {
                        how["fallback"] = why.clone().into();
                    }
                    let s = timing::chord_lengths(&final_path);
                    let t = s.iter().map(|&si| o.timed.time_at(si)).collect();
                    report.duration_s = Some(o.timed.duration());
                    report.motion = Some(o.timed);
                    t
                }
                Err(e) => {
                    // cannot happen with positive limits; the waypoints keep the old times
                    how["method"] = "none".into();
                    how["error"] = e.to_string().into();
                    report.duration_s = old.last().copied();
                    old
                }
            };
            report.info.insert("timing".into(), how);
            report.success = true;
            report.stage = None;
            report.waypoints = final_path.len();
            report.joint_path_length = smooth::length(&final_path);
            report.trajectory = Some(Trajectory {
                joint_names: names,
                points: final_path,
                times: Some(times),
                ..Default::default()
            });
        }
    }
    if !report.success && opts.cancel.is_some_and(|c| c.is_cancelled()) {
        report.info.insert("cancelled".into(), true.into());
        report.info.insert(
            "failure".into(),
            format!(
                "cancelled after {:.3} s, in stage `{}`",
                t0.elapsed().as_secs_f64(),
                report.stage.as_deref().unwrap_or("?")
            )
            .into(),
        );
    }
    report.time_s = t0.elapsed().as_secs_f64();
    report.collision_checks = checker.counters().states;
    report.stage_times = timing.times;
    report
}
