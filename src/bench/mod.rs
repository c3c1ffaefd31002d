//! `tapom bench`: reruns the paper's comparison. A bench is a list of runs, one per
//! (scene, planner variant, trial), each planned with seed `seed0 + trial` on its own checker;
//! the outputs (runs table, summaries, OMPL logs, plots) are all computed from the list of
//! finished [`Run`]s, so a merged set of shards gives exactly what one big bench would.
//!
//! This module knows nothing of threads, terminals or recordings: the command line runs the
//! keys (in parallel, with a progress bar, optionally recording each run) and hands the
//! finished runs back here.

pub mod ompl;
pub mod output;
pub mod plot;
pub mod stats;

use crate::collision::MotionCheck;
use crate::events::Observer;
use crate::params::PlannerParams;
use crate::planning::{self, PlanOptions, PlanReport, PlannerKind};
use crate::scene::Scene;
use serde::{Deserialize, Serialize};

/// A planner with parameter overrides, e.g. `tapom` or `tapom alpha=0.5` in a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    /// The name in every output: the planner's name, then the overrides that distinguish it.
    pub label: String,
    pub kind: PlannerKind,
    /// `(parameter, value)` pairs applied after the bench-wide overrides.
    pub overrides: Vec<(String, String)>,
}

impl Variant {
    pub fn plain(kind: PlannerKind) -> Variant {
        Variant {
            label: kind.name().to_string(),
            kind,
            overrides: Vec::new(),
        }
    }
}

/// One slice of a bench for a cluster job array: runs whose index is `index` modulo `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses `i/n` with `0 <= i < n` (a SLURM array `--array=0-(n-1)` passes its task id).
    pub fn parse(s: &str) -> Result<Shard, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| "expected i/n, e.g. 0/4".to_string())?;
        let index: usize = i
            .trim()
            .parse()
            .map_err(|_| format!("`{i}` is not a shard index"))?;
        let count: usize = n
            .trim()
            .parse()
            .map_err(|_| format!("`{n}` is not a shard count"))?;
        if count == 0 || index >= count {
            return Err(format!("need 0 <= i < n, got {index}/{count}"));
        }
        Ok(Shard { index, count })
    }
}

/// Which run: indices into the bench's scene and variant lists, the trial and its seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunKey {
    pub scene: usize,
    pub variant: usize,
    pub trial: u32,
    pub seed: u64,
}

/// Every run of a bench in a fixed order (trial, then scene, then variant), the shard's slice
/// of it. Trials vary slowest so that an interrupted or sharded bench still covers every cell.
pub fn run_keys(
    scenes: usize,
    variants: usize,
    trials: u32,
    seed0: u64,
    shard: Shard,
) -> Vec<RunKey> {
    let mut keys = Vec::new();
    for trial in 0..trials {
        for scene in 0..scenes {
            for variant in 0..variants {
                keys.push(RunKey {
                    scene,
                    variant,
                    trial,
                    seed: seed0 + trial as u64,
                });
            }
        }
    }
    keys.into_iter()
        .enumerate()
        .filter(|(i, _)| i % shard.count == shard.index)
        .map(|(_, k)| k)
        .collect()
}

/// One finished run: a row of `runs.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Run {
    /// The scene's `name`.
    pub scene: String,
    /// The variant's label.
    pub planner: String,
    pub seed: u64,
    pub success: bool,
    /// Planning time (s): from the start to a path that passed the dense re-check, the
    /// high level included, smoothing excluded (OMPL's `time`). A failed run reports the
    /// time it gave up after, normally the limit.
    pub time_s: f64,
    /// CPU time of the run's thread (s); equals `total_s` unless the machine is oversubscribed.
    pub cpu_s: f64,
    pub collision_checks: u64,
    /// Waypoints of the returned (smoothed) path; empty when the run failed.
    pub waypoints: Option<usize>,
    /// Joint-space length (rad) of the returned path; empty when the run failed.
    pub joint_path_length: Option<f64>,
    /// The stage that failed; empty on success.
    pub failed_stage: String,
    pub trial: u32,
    pub time_limit_s: f64,
    /// Wall time with smoothing and time parameterisation (s).
    pub total_s: f64,
    pub simplify_s: f64,
    pub iterations: u64,
    pub raw_waypoints: usize,
    /// The re-check of the returned path (s), part of `time_s`.
    #[serde(default)]
    pub recheck_s: f64,
    /// State checks per second of the whole run (`collision_checks / total_s`): the
    /// checker's rate as planning uses it.
    #[serde(default)]
    pub checks_per_s: f64,
    /// How a TAPOM run found its path: `probe` (the direct probe before the high level),
    /// `keyframes` (a route through channels, or start -> goal as a route), `direct` (the
    /// start -> goal search beside the passes); empty for the baselines and failures.
    #[serde(default)]
    pub route: String,
}

impl Run {
    /// Time for the paper's "average planning time": failures count at the limit.
    pub fn time_or_limit(&self) -> f64 {
        if self.success {
            self.time_s
        } else {
            self.time_limit_s.max(self.time_s)
        }
    }
}

/// Sets one planner parameter from text, with the same names as the scene's `[planner]`
/// table (`-` or `_`). Integer parameters take integers only.
pub fn set_param(p: &mut PlannerParams, name: &str, value: &str) -> Result<(), String> {
    let key = name.trim().replace('-', "_");
    let serde_json::Value::Object(mut map) =
        serde_json::to_value(&*p).map_err(|e| e.to_string())?
    else {
        return Err("parameters are not a table".into());
    };
    let Some(old) = map.get(&key) else {
        let mut known: Vec<&String> = map.keys().collect();
        known.sort();
        return Err(format!(
            "unknown parameter `{name}`; known: {}",
            known
                .iter()
                .map(|s| s.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ));
    };
    let new = if old.is_u64() {
        serde_json::Value::from(
            value
                .trim()
                .parse::<u64>()
                .map_err(|_| format!("`{key}` takes a whole number, got `{value}`"))?,
        )
    } else {
        let v: f64 = value
            .trim()
            .parse()
            .map_err(|_| format!("`{key}` takes a number, got `{value}`"))?;
        if !v.is_finite() {
            return Err(format!("`{key}` must be finite, got `{value}`"));
        }
        serde_json::Value::from(v)
    };
    map.insert(key, new);
    *p = serde_json::from_value(serde_json::Value::Object(map)).map_err(|e| e.to_string())?;
    p.validate()
        .map_err(|(k, v, r)| format!("`{k}` = {v}: {r}"))?;
    Ok(())
}

/// How every run of a bench is planned besides its variant.
#[derive(Clone, Debug)]
pub struct RunSettings {
    pub time_limit: f64,
    /// The edge check; a discrete one steps by each run's `motion_resolution`, so
    /// `--param motion_resolution=...` and a scene's own value apply.
    pub motion: MotionCheck,
    pub smooth: bool,
    /// Bench-wide `(parameter, value)` overrides, applied before the variant's own.
    pub overrides: Vec<(String, String)>,
}

/// The parameters one run plans with: the scene's, the bench's overrides, the variant's
/// overrides, and the bench's time limit.
pub fn run_params(
    scene: &Scene,
    variant: &Variant,
    settings: &RunSettings,
) -> Result<PlannerParams, String> {
    let mut p = scene.params.clone();
    for (k, v) in settings.overrides.iter().chain(&variant.overrides) {
        set_param(&mut p, k, v)?;
    }
    p.time_limit = settings.time_limit;
    p.validate()
        .map_err(|(k, v, r)| format!("`{k}` = {v}: {r}"))?;
    Ok(p)
}

/// Plans one run on a fresh checker (so collision counts are the run's own) and measures it.
/// Returns the row and the full report (for a recording of the trajectory).
pub fn run_one(
    scene: &Scene,
    variant: &Variant,
    params: &PlannerParams,
    settings: &RunSettings,
    key: RunKey,
    obs: &mut dyn Observer,
) -> (Run, PlanReport) {
    let checker = scene.checker();
    let opts = PlanOptions {
        planner: variant.kind,
        seed: key.seed,
        motion: match settings.motion {
            MotionCheck::Discrete { .. } => MotionCheck::Discrete {
                resolution: params.motion_resolution,
            },
            certified => certified,
        },
        smooth: settings.smooth,
        recheck: crate::planning::Recheck::Certified,
        cancel: None,
    };
    let cpu0 = thread_cpu_seconds();
    let report = planning::plan(scene, &checker, params, &opts, obs);
    let cpu_s = thread_cpu_seconds().map(|c| c - cpu0.unwrap_or(c));
    let stage_time = |name: &str| -> f64 {
        report
            .stage_times
            .iter()
            .filter(|(s, _)| s == name)
            .map(|(_, t)| t)
            .fold(0.0, |a, b| a + b)
    };
    // post-processing, as OMPL's simplification time: shortcutting and the time
    // parameterisation (with its re-check of the smoothed path)
    let simplify_s = stage_time("smoothing") + stage_time("timing");
    let run = Run {
        scene: scene.name.clone(),
        planner: variant.label.clone(),
        seed: key.seed,
        success: report.success,
        time_s: (report.time_s - simplify_s).max(0.0),
        cpu_s: cpu_s.unwrap_or(report.time_s),
        collision_checks: report.collision_checks,
        waypoints: report.success.then_some(report.waypoints),
        joint_path_length: report.success.then_some(report.joint_path_length),
        failed_stage: report.stage.clone().unwrap_or_default(),
        trial: key.trial,
        time_limit_s: params.time_limit,
        total_s: report.time_s,
        simplify_s,
        iterations: report.iterations,
        raw_waypoints: report.raw_waypoints,
        recheck_s: stage_time("recheck"),
        checks_per_s: report.collision_checks as f64 / report.time_s.max(1e-9),
        route: route_of(&report),
    };
    (run, report)
}

/// The `route` column: how a successful TAPOM run ended, from its report's info.
fn route_of(report: &PlanReport) -> String {
    if !report.success {
        return String::new();
    }
    let fallback = report.info.get("fallback").and_then(|f| f.as_str());
    match fallback {
        Some(f) if f.contains("direct probe") => "probe".into(),
        Some(_) => "direct".into(),
        None if report.info.contains_key("high_level_path") => "keyframes".into(),
        None => String::new(),
    }
}

/// CPU seconds the calling thread has used, where the platform reports it.
pub fn thread_cpu_seconds() -> Option<f64> {
    #[cfg(unix)]
    {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: clock_gettime writes one timespec into the pointer we pass, which is valid.
        let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
        (rc == 0).then_some(ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9)
    }
    #[cfg(not(unix))]
    {
        None
    }
}

/// What the outputs say about where they were measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Machine {
    pub host: String,
    pub cpu: String,
    pub logical_cpus: usize,
}

impl Machine {
    pub fn this() -> Machine {
        let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .map(|s| s.trim().to_string())
            .ok()
            .filter(|s| !s.is_empty())
            .or_else(|| std::env::var("HOSTNAME").ok())
            .unwrap_or_else(|| "unknown".into());
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|s| {
                s.lines()
                    .find(|l| l.starts_with("model name"))
                    .and_then(|l| l.split_once(':'))
                    .map(|(_, v)| v.trim().to_string())
            })
            .unwrap_or_else(|| "unknown".into());
        Machine {
            host,
            cpu,
            logical_cpus: std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_runs() {
        let all = run_keys(3, 4, 5, 10, Shard::ALL);
        assert_eq!(all.len(), 60);
        assert_eq!(all[0].seed, 10);
        assert_eq!(all.last().map(|k| k.seed), Some(14));
        let mut joined: Vec<RunKey> = (0..7)
            .flat_map(|i| run_keys(3, 4, 5, 10, Shard { index: i, count: 7 }))
            .collect();
        assert_eq!(joined.len(), 60);
        joined.sort_by_key(|k| (k.trial, k.scene, k.variant));
        assert_eq!(joined, all);
        assert!(Shard::parse("2/2").is_err());
        assert!(Shard::parse("x/2").is_err());
        assert_eq!(Shard::parse("1/3"), Ok(Shard { index: 1, count: 3 }));
    }

    #[test]
    fn parameters_set_by_name_with_types_and_ranges() {
        let mut p = PlannerParams::default();
        set_param(&mut p, "alpha", "0.25").unwrap();
        assert_eq!(p.alpha, 0.25);
        set_param(&mut p, "n-key", "7").unwrap();
        assert_eq!(p.n_key, 7);
        assert!(set_param(&mut p, "n_key", "7.5")
            .unwrap_err()
            .contains("whole"));
        assert!(set_param(&mut p, "alpah", "1")
            .unwrap_err()
            .contains("unknown"));
        assert!(set_param(&mut p, "kappa", "nan").is_err());
        assert!(set_param(&mut p, "contact_tolerance", "-1").is_err());
    }
}
