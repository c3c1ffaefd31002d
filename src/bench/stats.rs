//! The paper's three metrics per (scene, planner) cell, plus the spread a single average
//! hides: success rate, average planning time over all trials (failures counted at the time
//! limit), average time of the successful trials, and the median and 90th percentile.

use super::Run;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    pub scene: String,
    pub planner: String,
    pub trials: usize,
    pub successes: usize,
    pub success_rate: f64,
    /// Mean over all trials, failures at the limit (the paper's "avg time").
    pub avg_time_s: f64,
    /// Mean over the successful trials; `None` when none succeeded.
    pub avg_success_time_s: Option<f64>,
    /// Median and 90th percentile over all trials, failures at the limit.
    pub median_time_s: f64,
    pub p90_time_s: f64,
    pub avg_cpu_s: f64,
    pub avg_collision_checks: f64,
    /// Median over the trials of each run's state checks per second (`Run::checks_per_s`).
    #[serde(default)]
    pub median_checks_per_s: f64,
    /// Mean joint path length (rad) of the successful trials.
    pub avg_joint_path_length: Option<f64>,
    /// Time limits of the cell's runs (one value unless shards were run differently).
    pub time_limit_s: f64,
}

/// Percentile by linear interpolation between order statistics (NumPy's default), `q` in [0, 1].
pub fn percentile(values: &[f64], q: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let pos = q.clamp(0.0, 1.0) * (v.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    v[lo] + (v[hi] - v[lo]) * (pos - lo as f64)
}

fn mean(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0usize);
    for v in values {
        s += v;
        n += 1;
    }
    (n > 0).then(|| s / n as f64)
}

/// Distinct scenes and planners of `(scene, planner)` pairs, in order of first appearance.
pub fn first_appearance<'a>(
    pairs: impl Iterator<Item = (&'a String, &'a String)>,
) -> (Vec<String>, Vec<String>) {
    let mut scenes: Vec<String> = Vec::new();
    let mut planners: Vec<String> = Vec::new();
    for (s, p) in pairs {
        if !scenes.contains(s) {
            scenes.push(s.clone());
        }
        if !planners.contains(p) {
            planners.push(p.clone());
        }
    }
    (scenes, planners)
}

/// Scenes and planners in the order they first appear in `runs`.
pub fn order(runs: &[Run]) -> (Vec<String>, Vec<String>) {
    first_appearance(runs.iter().map(|r| (&r.scene, &r.planner)))
}

/// Scenes and planners of `cells` in order of appearance.
pub fn order_cells(cells: &[Cell]) -> (Vec<String>, Vec<String>) {
    first_appearance(cells.iter().map(|c| (&c.scene, &c.planner)))
}

/// One cell per (scene, planner) that has runs, scenes outer, in first-appearance order.
pub fn cells(runs: &[Run]) -> Vec<Cell> {
    let (scenes, planners) = order(runs);
    let mut out = Vec::new();
    for s in &scenes {
        for p in &planners {
            let rs: Vec<&Run> = runs
                .iter()
                .filter(|r| &r.scene == s && &r.planner == p)
                .collect();
            if rs.is_empty() {
                continue;
            }
            let times: Vec<f64> = rs.iter().map(|r| r.time_or_limit()).collect();
            let ok: Vec<&&Run> = rs.iter().filter(|r| r.success).collect();
            out.push(Cell {
                scene: s.clone(),
                planner: p.clone(),
                trials: rs.len(),
                successes: ok.len(),
                success_rate: ok.len() as f64 / rs.len() as f64,
                avg_time_s: mean(times.iter().copied()).unwrap_or(f64::NAN),
                avg_success_time_s: mean(ok.iter().map(|r| r.time_s)),
                median_time_s: percentile(&times, 0.5),
                p90_time_s: percentile(&times, 0.9),
                avg_cpu_s: mean(rs.iter().map(|r| r.cpu_s)).unwrap_or(f64::NAN),
                avg_collision_checks: mean(rs.iter().map(|r| r.collision_checks as f64))
                    .unwrap_or(f64::NAN),
                median_checks_per_s: percentile(
                    &rs.iter().map(|r| r.checks_per_s).collect::<Vec<_>>(),
                    0.5,
                ),
                avg_joint_path_length: mean(ok.iter().filter_map(|r| r.joint_path_length)),
                time_limit_s: rs.iter().map(|r| r.time_limit_s).fold(0.0, f64::max),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_interpolate() {
        assert_eq!(percentile(&[3.0, 1.0, 2.0], 0.5), 2.0);
        assert_eq!(percentile(&[1.0, 2.0, 3.0, 4.0], 0.5), 2.5);
        assert!((percentile(&[0.0, 10.0], 0.9) - 9.0).abs() < 1e-12);
        assert!(percentile(&[], 0.5).is_nan());
    }
}
