//! Joint trajectories on disk (`{"joint_names": [...], "points": [[...]], "times": [...]}`)
//! and the dense re-check every returned path must pass.

use crate::collision::{Checker, StateStatus};
use crate::error::{Error, Result};
use crate::scene::Scene;
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Trajectory {
    pub joint_names: Vec<String>,
    pub points: Vec<Vec<f64>>,
    /// Seconds from the start, one per point, when time-parameterised.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub times: Option<Vec<f64>>,
}

impl Trajectory {
    pub fn load(path: &Path) -> Result<Trajectory> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::io(path, "cannot read trajectory", e))?;
        serde_json::from_str(&text).map_err(|e| Error::Syntax {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }

    pub fn save(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(|e| Error::Syntax {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let tmp = path.with_extension("json.tmp");
        std::fs::write(&tmp, text).map_err(|e| Error::io(&tmp, "cannot write trajectory", e))?;
        std::fs::rename(&tmp, path).map_err(|e| Error::io(path, "cannot write trajectory", e))
    }

    /// Checks shape against the scene's robot: joint names, point sizes, finite numbers,
    /// non-decreasing times.
    pub fn validate(&self, path: &Path, scene: &Scene) -> Result<()> {
        let names = scene.robot.joint_names();
        if self.joint_names != names {
            return Err(Error::field(
                path,
                "joint_names",
                &self.joint_names,
                format!("the scene's robot has joints {names:?}"),
            ));
        }
        if self.points.is_empty() {
            return Err(Error::field(
                path,
                "points",
                "[]",
                "a trajectory needs at least one point",
            ));
        }
        for (i, p) in self.points.iter().enumerate() {
            if p.len() != names.len() {
                return Err(Error::field(
                    path,
                    format!("points[{i}]"),
                    p,
                    format!("needs {} values", names.len()),
                ));
            }
            if let Some(k) = p.iter().position(|v| !v.is_finite()) {
                return Err(Error::field(
                    path,
                    format!("points[{i}][{k}]"),
                    p[k],
                    "must be a finite number",
                ));
            }
            // far outside any joint's range: a re-check at 1e-4 rad would never end on a
            // continuous joint (limits are checked state by state in the re-check)
            if let Some(k) = p.iter().position(|v| v.abs() > 1e4) {
                return Err(Error::field(
                    path,
                    format!("points[{i}][{k}]"),
                    p[k],
                    "must be within [-1e4, 1e4]",
                ));
            }
        }
        if let Some(t) = &self.times {
            if t.len() != self.points.len() {
                return Err(Error::field(
                    path,
                    "times",
                    t.len(),
                    format!("needs one time per point ({})", self.points.len()),
                ));
            }
            if let Some(i) = (0..t.len()).find(|&i| !t[i].is_finite() || (i > 0 && t[i] < t[i - 1]))
            {
                return Err(Error::field(
                    path,
                    format!("times[{i}]"),
                    t[i],
                    "times must be finite and non-decreasing",
                ));
            }
        }
        Ok(())
    }

    /// Sum of joint-space segment lengths (Euclidean).
    pub fn joint_path_length(&self) -> f64 {
        self.points
            .windows(2)
            .map(|w| {
                w[0].iter()
                    .zip(&w[1])
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>()
                    .sqrt()
            })
            .sum()
    }
}

/// The first invalid state found by a dense re-check.
#[derive(Clone, Debug, Serialize)]
pub struct InvalidState {
    /// Segment index (points[segment] -> points[segment + 1]); for the first point, 0.
    pub segment: usize,
    /// Position along the segment in [0, 1].
    pub s: f64,
    pub q: Vec<f64>,
    pub status: StateStatus,
}

#[derive(Clone, Debug, Serialize)]
pub struct CheckReport {
    pub valid: bool,
    pub states_checked: u64,
    pub resolution: f64,
    pub first_invalid: Option<InvalidState>,
}

/// Re-checks every state along the path, in order, at most `resolution` radians apart on any
/// joint, and reports the first invalid one.
pub fn dense_check(checker: &Checker, points: &[Vec<f64>], resolution: f64) -> CheckReport {
    dense_check_until(checker, points, resolution, None)
        .expect("without a deadline the re-check always finishes")
}

/// Re-checks the path edge by edge with the certified motion check (every state of every
/// edge, proved by clearance bounds): what a planner's time limit leaves room for when the
/// dense re-check would not finish in time. Reports the first invalid edge (`s` = 0: the
/// certified check names the edge, not the state).
pub fn certified_check(checker: &Checker, points: &[Vec<f64>]) -> CheckReport {
    let fail = |segment: usize, q: &[f64], st: StateStatus| CheckReport {
        valid: false,
        states_checked: segment as u64 + 1,
        resolution: 0.0,
        first_invalid: Some(InvalidState {
            segment,
            s: 0.0,
            q: q.to_vec(),
            status: st,
        }),
    };
    if let Some(first) = points.first() {
        let st = checker.check_state(first);
        if !st.is_valid() {
            return fail(0, first, st);
        }
    }
    for (i, w) in points.windows(2).enumerate() {
        if !checker.motion_valid(&w[0], &w[1], crate::collision::MotionCheck::CERTIFIED) {
            let st = checker.check_state(&w[1]);
            return fail(i, &w[0], st);
        }
    }
    CheckReport {
        valid: true,
        states_checked: points.len() as u64,
        resolution: 0.0,
        first_invalid: None,
    }
}

/// [`dense_check`] that gives up (None) once `deadline` has passed, looking at the clock
/// every 256 states, or as soon as its rate so far says the remaining states would not fit
/// before it (so a re-check that cannot finish costs a few thousand states, not the time
/// left).
pub fn dense_check_until(
    checker: &Checker,
    points: &[Vec<f64>],
    resolution: f64,
    deadline: Option<std::time::Instant>,
) -> Option<CheckReport> {
    let mut states = 0u64;
    let fail = |segment: usize, s: f64, q: &[f64], st: StateStatus| CheckReport {
        valid: false,
        states_checked: 0,
        resolution,
        first_invalid: Some(InvalidState {
            segment,
            s,
            q: q.to_vec(),
            status: st,
        }),
    };
    if let Some(first) = points.first() {
        states += 1;
        let st = checker.check_state(first);
        if !st.is_valid() {
            let mut r = fail(0, 0.0, first, st);
            r.states_checked = states;
            return Some(r);
        }
    }
    let steps = |a: &[f64], b: &[f64]| {
        let span = a
            .iter()
            .zip(b)
            .map(|(x, y)| (y - x).abs())
            .fold(0.0, f64::max);
        ((span / resolution).ceil()).max(1.0)
    };
    let total: f64 = points.windows(2).map(|w| steps(&w[0], &w[1])).sum();
    let t0 = std::time::Instant::now();
    let mut q = Vec::new();
    for (i, w) in points.windows(2).enumerate() {
        let (a, b) = (&w[0], &w[1]);
        let n = steps(a, b) as usize;
        for k in 1..=n {
            let s = k as f64 / n as f64;
            q.clear();
            q.extend(a.iter().zip(b).map(|(x, y)| x + (y - x) * s));
            states += 1;
            if let Some(d) = deadline.filter(|_| states.is_multiple_of(256)) {
                let now = std::time::Instant::now();
                let rate = states as f64 / (now - t0).as_secs_f64().max(1e-9);
                let needed = (total - states as f64).max(0.0) / rate;
                if now >= d
                    || (states >= 4096
                        && now + std::time::Duration::from_secs_f64(needed.min(1e9)) > d)
                {
                    return None;
                }
            }
            let st = checker.check_state(&q);
            if !st.is_valid() {
                let mut r = fail(i, s, &q, st);
                r.states_checked = states;
                return Some(r);
            }
        }
    }
    Some(CheckReport {
        valid: true,
        states_checked: states,
        resolution,
        first_invalid: None,
    })
}
