//! Joint trajectories on disk and the dense re-check every returned path must pass.
//!
//! Two formats, told apart by what `points` holds:
//! - tapom's (`tapom plan --out`): `{"joint_names": [...], "points": [[...]], "times": [...],
//!   "velocities": [[...]], "accelerations": [[...]]}`, the last three optional;
//! - ROS `trajectory_msgs/JointTrajectory` as JSON (`tapom plan --joint-trajectory`):
//!   `{"joint_names": [...], "points": [{"positions": [...], "velocities": [...],
//!   "accelerations": [...], "time_from_start": {"sec": S, "nanosec": N}}]}`.
//!
//! Between two points the motion is the polynomial a ROS joint trajectory controller runs:
//! quintic when both points have accelerations, cubic with velocities only, straight
//! otherwise. The dense re-check follows that polynomial.

use crate::collision::{Checker, MotionCheck, StateStatus, Sweep};
use crate::error::{Error, Result};
use crate::scene::Scene;
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Trajectory {
    pub joint_names: Vec<String>,
    pub points: Vec<Vec<f64>>,
    /// Seconds from the start, one per point, when time-parameterised.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub times: Option<Vec<f64>>,
    /// Joint velocities at each point (needs `times`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocities: Option<Vec<Vec<f64>>>,
    /// Joint accelerations at each point (needs `velocities`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accelerations: Option<Vec<Vec<f64>>>,
}

/// `builtin_interfaces/Duration` (ROS 2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RosDuration {
    pub sec: i64,
    pub nanosec: u32,
}

impl RosDuration {
    /// The nearest nanosecond to `t` seconds (t >= 0).
    pub fn from_secs(t: f64) -> RosDuration {
        let total = (t * 1e9).round() as i64;
        RosDuration {
            sec: total.div_euclid(1_000_000_000),
            nanosec: total.rem_euclid(1_000_000_000) as u32,
        }
    }

    pub fn secs(&self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }
}

/// `trajectory_msgs/JointTrajectoryPoint`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointTrajectoryPoint {
    pub positions: Vec<f64>,
    #[serde(default)]
    pub velocities: Vec<f64>,
    #[serde(default)]
    pub accelerations: Vec<f64>,
    /// Read and ignored (tapom plans kinematics only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub effort: Vec<f64>,
    pub time_from_start: RosDuration,
}

/// `trajectory_msgs/JointTrajectory` as JSON (the field names of the ROS 2 message).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointTrajectory {
    /// Read and ignored (a stamp and frame, meaningless for a file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub header: Option<serde_json::Value>,
    pub joint_names: Vec<String>,
    pub points: Vec<JointTrajectoryPoint>,
}

impl JointTrajectory {
    /// Samples of a timed motion.
    pub fn from_states(
        joint_names: Vec<String>,
        states: &[crate::planning::timing::State],
    ) -> Self {
        JointTrajectory {
            header: None,
            joint_names,
            points: states
                .iter()
                .map(|s| JointTrajectoryPoint {
                    positions: s.q.clone(),
                    velocities: s.qd.clone(),
                    accelerations: s.qdd.clone(),
                    effort: Vec::new(),
                    time_from_start: RosDuration::from_secs(s.t),
                })
                .collect(),
        }
    }

    pub fn save(&self, path: &Path) -> Result<()> {
        write_json(path, self)
    }

    /// tapom's form, checking what only this format can get wrong: per point, velocities
    /// and accelerations either empty or one per joint (all points alike), nanosec below
    /// 1e9, times strictly increasing.
    pub fn into_trajectory(self, path: &Path) -> Result<Trajectory> {
        let n = self.joint_names.len();
        let mut times = Vec::with_capacity(self.points.len());
        for (i, p) in self.points.iter().enumerate() {
            let d = p.time_from_start;
            if d.nanosec >= 1_000_000_000 || d.sec < 0 {
                return Err(Error::field(
                    path,
                    format!("points[{i}].time_from_start"),
                    d,
                    "needs sec >= 0 and nanosec < 1000000000",
                ));
            }
            let t = d.secs();
            if let Some(&prev) = times.last() {
                if t <= prev {
                    return Err(Error::field(
                        path,
                        format!("points[{i}].time_from_start"),
                        d,
                        format!("times must increase strictly (the point before is at {prev} s)"),
                    ));
                }
            }
            times.push(t);
        }
        let column = |name: &str, get: &dyn Fn(&JointTrajectoryPoint) -> &Vec<f64>| {
            let given = self.points.iter().filter(|p| !get(p).is_empty()).count();
            if given == 0 {
                return Ok(None);
            }
            if let Some(i) = self.points.iter().position(|p| get(p).len() != n) {
                return Err(Error::field(
                    path,
                    format!("points[{i}].{name}"),
                    get(&self.points[i]),
                    format!("needs {n} values (one per joint name) on every point, as other points have"),
                ));
            }
            Ok(Some(self.points.iter().map(|p| get(p).clone()).collect()))
        };
        let velocities = column("velocities", &|p| &p.velocities)?;
        let accelerations = column("accelerations", &|p| &p.accelerations)?;
        if accelerations.is_some() && velocities.is_none() {
            return Err(Error::field(
                path,
                "points[0].velocities",
                "[]",
                "accelerations need velocities",
            ));
        }
        for (i, p) in self.points.iter().enumerate() {
            if p.positions.len() != n {
                return Err(Error::field(
                    path,
                    format!("points[{i}].positions"),
                    &p.positions,
                    format!("needs {n} values (one per joint name)"),
                ));
            }
        }
        Ok(Trajectory {
            joint_names: self.joint_names,
            points: self.points.into_iter().map(|p| p.positions).collect(),
            times: Some(times),
            velocities,
            accelerations,
        })
    }
}

fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| Error::Syntax {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, text).map_err(|e| Error::io(&tmp, "cannot write trajectory", e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, "cannot write trajectory", e))
}

impl Trajectory {
    /// Reads either format (see the module doc): a JointTrajectory when the first point is
    /// an object.
    pub fn load(path: &Path) -> Result<Trajectory> {
        Ok(Trajectory::load_any(path)?.0)
    }

    /// [`Trajectory::load`], and whether the file was a ROS JointTrajectory.
    pub fn load_any(path: &Path) -> Result<(Trajectory, bool)> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::io(path, "cannot read trajectory", e))?;
        let syntax = |e: serde_json::Error| Error::Syntax {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let value: serde_json::Value = serde_json::from_str(&text).map_err(syntax)?;
        let ros = value
            .get("points")
            .and_then(|p| p.get(0))
            .is_some_and(|p| p.is_object());
        if ros {
            let jt: JointTrajectory = serde_json::from_value(value).map_err(syntax)?;
            Ok((jt.into_trajectory(path)?, true))
        } else {
            Ok((serde_json::from_value(value).map_err(syntax)?, false))
        }
    }

    pub fn save(&self, path: &Path) -> Result<()> {
        write_json(path, self)
    }

    /// The states of a timed motion in tapom's form.
    pub fn from_states(
        joint_names: Vec<String>,
        states: &[crate::planning::timing::State],
    ) -> Self {
        Trajectory {
            joint_names,
            points: states.iter().map(|s| s.q.clone()).collect(),
            times: Some(states.iter().map(|s| s.t).collect()),
            velocities: Some(states.iter().map(|s| s.qd.clone()).collect()),
            accelerations: Some(states.iter().map(|s| s.qdd.clone()).collect()),
        }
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
        for (name, rows) in [
            ("velocities", &self.velocities),
            ("accelerations", &self.accelerations),
        ] {
            let Some(rows) = rows else { continue };
            let needs = if name == "velocities" {
                "times"
            } else {
                "velocities"
            };
            if (name == "velocities" && self.times.is_none())
                || (name == "accelerations" && self.velocities.is_none())
            {
                return Err(Error::field(
                    path,
                    name,
                    "[...]",
                    format!("{name} need {needs}"),
                ));
            }
            if rows.len() != self.points.len() {
                return Err(Error::field(
                    path,
                    name,
                    rows.len(),
                    format!("needs one row per point ({})", self.points.len()),
                ));
            }
            for (i, r) in rows.iter().enumerate() {
                if r.len() != names.len() {
                    return Err(Error::field(
                        path,
                        format!("{name}[{i}]"),
                        r,
                        format!("needs {} values", names.len()),
                    ));
                }
                if let Some(k) = r.iter().position(|v| !v.is_finite()) {
                    return Err(Error::field(
                        path,
                        format!("{name}[{i}][{k}]"),
                        r[k],
                        "must be a finite number",
                    ));
                }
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
    crate::collision::compiled::forget_kept();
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

/// The polynomial between points k and k + 1 of a timed trajectory, per joint, in the
/// normalised time tau in [0, 1]: coefficients c_0..c_5 of tau^0..tau^5.
fn segment_poly(tr: &Trajectory, k: usize, out: &mut Vec<[f64; 6]>) {
    out.clear();
    segment_poly_into(tr, k, out);
}

/// [`segment_poly`], appended to `out`.
fn segment_poly_into(tr: &Trajectory, k: usize, out: &mut Vec<[f64; 6]>) {
    let (a, b) = (&tr.points[k], &tr.points[k + 1]);
    let dt = match &tr.times {
        Some(t) => t[k + 1] - t[k],
        None => 0.0,
    };
    let vel = tr.velocities.as_ref().filter(|_| dt > 0.0);
    let acc = tr.accelerations.as_ref().filter(|_| vel.is_some());
    for j in 0..a.len() {
        let d = b[j] - a[j];
        let mut c = [a[j], d, 0.0, 0.0, 0.0, 0.0];
        if let Some(v) = vel {
            let (v0, v1) = (v[k][j] * dt, v[k + 1][j] * dt);
            match acc {
                Some(ac) => {
                    let (a0, a1) = (ac[k][j] * dt * dt, ac[k + 1][j] * dt * dt);
                    c[1] = v0;
                    c[2] = 0.5 * a0;
                    c[3] = 10.0 * d - 6.0 * v0 - 4.0 * v1 - 0.5 * (3.0 * a0 - a1);
                    c[4] = -15.0 * d + 8.0 * v0 + 7.0 * v1 + 0.5 * (3.0 * a0 - 2.0 * a1);
                    c[5] = 6.0 * d - 3.0 * (v0 + v1) - 0.5 * (a0 - a1);
                }
                None => {
                    c[1] = v0;
                    c[2] = 3.0 * d - 2.0 * v0 - v1;
                    c[3] = -2.0 * d + v0 + v1;
                }
            }
        }
        out.push(c);
    }
}

fn poly_at(c: &[f64; 6], tau: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ck| acc * tau + ck)
}

/// Largest |dq/dtau| on [0, 1], bounded by the sum of |k c_k|.
fn slope_bound(c: &[f64; 6]) -> f64 {
    (1..6).map(|k| k as f64 * c[k].abs()).sum()
}

/// What the dense re-check of a timed trajectory does at an invalid state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OnInvalid {
    /// Stop and report it.
    Stop,
    /// Note it and go on with the next segment (to collect every failing segment).
    NextSegment,
}

/// Re-checks every state of the motion the trajectory describes (the interpolating
/// polynomial between points, see the module doc), at most `resolution` apart on any joint.
/// Returns the report (its `first_invalid.s` is the share of the segment's time) and every
/// segment with an invalid state; None when `deadline` passed first.
pub fn dense_check_motion(
    checker: &Checker,
    tr: &Trajectory,
    resolution: f64,
    on_invalid: OnInvalid,
    deadline: Option<std::time::Instant>,
) -> Option<(CheckReport, Vec<usize>)> {
    let mut found = Findings::new(resolution);
    let Some(first) = tr.points.first() else {
        return Some(found.done());
    };
    found.report.states_checked += 1;
    let st = checker.check_state(first);
    if !st.is_valid() {
        found.note(0, 0.0, first, st);
        if on_invalid == OnInvalid::Stop {
            return Some(found.done());
        }
    }
    let mut polys = Vec::new();
    let mut q = vec![0.0; first.len()];
    for k in 0..tr.points.len() - 1 {
        segment_poly(tr, k, &mut polys);
        let bound = polys.iter().map(slope_bound).fold(0.0, f64::max);
        let n = (bound / resolution).ceil().clamp(1.0, 1e9) as usize;
        // A segment whose global slope bound asks for more than ADAPTIVE_ABOVE uniform steps
        // (a velocity of thousands of rad/s in a mutated or hand-made file) is stepped by
        // local bounds instead: the same guarantee (no joint moves more than `resolution`
        // between checked states) in as many states as the motion's own length needs, so
        // such a file is answered in milliseconds (it leaves its limits within a few rad)
        // rather than after 10^8 states.
        let adaptive = n > ADAPTIVE_ABOVE;
        let (mut tau_prev, mut h) = (0.0, 1.0 / ADAPTIVE_ABOVE as f64);
        let mut i = 0usize;
        loop {
            i += 1;
            let tau = if adaptive {
                loop {
                    let local = polys
                        .iter()
                        .map(|c| local_slope_bound(c, tau_prev, h))
                        .fold(0.0, f64::max);
                    if local * h <= resolution || h <= 1e-15 {
                        break;
                    }
                    h *= 0.5;
                }
                let t = (tau_prev + h).min(1.0);
                h *= 2.0;
                t
            } else {
                i as f64 / n as f64
            };
            tau_prev = tau;
            let last = if adaptive { tau >= 1.0 } else { i == n };
            if last {
                q.copy_from_slice(&tr.points[k + 1]);
            } else {
                for (qj, c) in q.iter_mut().zip(&polys) {
                    *qj = poly_at(c, tau);
                }
            }
            found.report.states_checked += 1;
            if found.report.states_checked.is_multiple_of(256)
                && deadline.is_some_and(|d| std::time::Instant::now() >= d)
            {
                return None;
            }
            let st = checker.check_state(&q);
            if !st.is_valid() {
                found.note(k, tau, &q, st);
                match on_invalid {
                    OnInvalid::Stop => return Some(found.done()),
                    OnInvalid::NextSegment => break,
                }
            }
            if last {
                break;
            }
        }
    }
    Some(found.done())
}

/// What a motion re-check found: its report, and every segment with an invalid state.
struct Findings {
    report: CheckReport,
    bad: Vec<usize>,
}

impl Findings {
    fn new(resolution: f64) -> Findings {
        Findings {
            report: CheckReport {
                valid: true,
                states_checked: 0,
                resolution,
                first_invalid: None,
            },
            bad: Vec::new(),
        }
    }

    /// An invalid state at `s` of `segment`; the report keeps the first.
    fn note(&mut self, segment: usize, s: f64, q: &[f64], status: StateStatus) {
        self.report.valid = false;
        if self.report.first_invalid.is_none() {
            self.report.first_invalid = Some(InvalidState {
                segment,
                s,
                q: q.to_vec(),
                status,
            });
        }
        self.bad.push(segment);
    }

    fn done(self) -> (CheckReport, Vec<usize>) {
        (self.report, self.bad)
    }
}

/// Segments that [`certified_check_motion`] first tries to prove as one sweep. TOPP-RA's
/// grid splits a path into about 200 segments of nearly equal joint-space length, far
/// shorter than what one certified sweep proves in open space: checked one by one, each
/// pays for its two ends' clearances (every inner state twice).
const RUN: usize = 32;

/// Consecutive segments of a trajectory as one sweep: segment `i` of `m` covers
/// s in [i / m, (i + 1) / m], at its own polynomial's time tau = s m - i. One segment alone
/// (m = 1) is that segment's polynomial over its time.
struct RunSweep<'a> {
    /// The run's m + 1 points.
    points: &'a [Vec<f64>],
    /// Each segment's polynomial per joint, segment by segment.
    polys: &'a [[f64; 6]],
    /// Each segment's bound on |dq/dtau| per joint, segment by segment.
    slopes: &'a [f64],
    dof: usize,
}

impl Sweep for RunSweep<'_> {
    fn start(&self) -> &[f64] {
        &self.points[0]
    }
    fn end(&self) -> &[f64] {
        &self.points[self.points.len() - 1]
    }
    fn at(&self, s: f64, q: &mut Vec<f64>) {
        let m = self.points.len() - 1;
        let x = s.clamp(0.0, 1.0) * m as f64;
        let i = (x.floor() as usize).min(m - 1);
        q.clear();
        q.extend(
            self.polys[i * self.dof..(i + 1) * self.dof]
                .iter()
                .map(|c| poly_at(c, x - i as f64)),
        );
    }
    /// dq/ds = m dq/dtau on every segment, so m times the largest segment's bound.
    fn speed_bounds(&self, out: &mut Vec<f64>) {
        let m = (self.points.len() - 1) as f64;
        out.clear();
        out.resize(self.dof, 0.0);
        for seg in self.slopes.chunks(self.dof) {
            for (o, b) in out.iter_mut().zip(seg) {
                *o = o.max(m * b);
            }
        }
    }
}

/// What [`certified_check_motion`] carries through its runs of segments: every segment's
/// polynomials, speed bounds and first exit from the joint range, computed once.
struct RunCheck<'a> {
    checker: &'a Checker,
    tr: &'a Trajectory,
    dof: usize,
    /// Segment by segment, each joint's polynomial.
    polys: Vec<[f64; 6]>,
    /// Segment by segment, each joint's [`tight_slope_bound`].
    slopes: Vec<f64>,
    /// Per joint, its range (None for a continuous joint).
    limits: Vec<Option<(f64, f64)>>,
    /// Per segment once asked, where a joint's polynomial may first leave its range
    /// ([`RunCheck::leaves`]).
    leaves: Vec<Option<Option<f64>>>,
    min_clearance: f64,
    max_steps: usize,
    on_invalid: OnInvalid,
    found: &'a mut Findings,
    q: Vec<f64>,
    deadline: Option<std::time::Instant>,
    /// Set when the check stopped because `deadline` passed.
    timed_out: bool,
}

impl<'a> RunCheck<'a> {
    fn new(
        checker: &'a Checker,
        tr: &'a Trajectory,
        (min_clearance, max_steps): (f64, usize),
        (on_invalid, deadline): (OnInvalid, Option<std::time::Instant>),
        found: &'a mut Findings,
    ) -> RunCheck<'a> {
        let dof = tr.points[0].len();
        // continuous joints have no range
        let limits: Vec<Option<(f64, f64)>> = checker
            .robot
            .active
            .iter()
            .map(|&j| {
                let joint = &checker.robot.joints[j];
                (joint.kind != crate::robot::JointKind::Continuous).then_some(joint.limits)
            })
            .collect();
        let segments = tr.points.len() - 1;
        let mut polys = Vec::with_capacity(segments * dof);
        for k in 0..segments {
            segment_poly_into(tr, k, &mut polys);
        }
        let slopes = polys.iter().map(tight_slope_bound).collect();
        RunCheck {
            checker,
            tr,
            dof,
            polys,
            slopes,
            limits,
            leaves: vec![None; segments],
            min_clearance,
            max_steps,
            on_invalid,
            found,
            q: Vec::with_capacity(dof),
            deadline,
            timed_out: false,
        }
    }

    /// Where segment `k`'s polynomials may first leave the joint range, if they may; computed
    /// once per segment, when a run holding it is first tried. It is a bisection that can
    /// take long on absurd values, and a run's test stops at its first segment that may
    /// leave, so beyond the first failing segment at most one such segment per run is paid.
    fn leaves(&mut self, k: usize) -> Option<f64> {
        if let Some(at) = self.leaves[k] {
            return at;
        }
        let d = self.dof;
        let at = self.polys[k * d..(k + 1) * d]
            .iter()
            .zip(&self.limits)
            .filter_map(|(c, l)| l.and_then(|(lo, hi)| leaves_range(c, lo, hi, 1e-12)))
            .reduce(f64::min);
        self.leaves[k] = Some(at);
        at
    }

    /// Proves segments `k..end` free, or notes each one that is not. A run of several is
    /// tried as one sweep first, and split in halves only where that does not prove it,
    /// down to single segments, which are checked as [`certified_check_motion_in_runs`]
    /// with a run of 1 checks them. The left half goes first, so under [`OnInvalid::Stop`]
    /// the first failing segment is the one found, and the check breaks there.
    fn check(&mut self, k: usize, end: usize) -> std::ops::ControlFlow<()> {
        use std::ops::ControlFlow;
        if self
            .deadline
            .is_some_and(|d| std::time::Instant::now() >= d)
        {
            self.timed_out = true;
            return ControlFlow::Break(());
        }
        let d = self.dof;
        // the joint limits along each polynomial first (arithmetic only), then collisions
        let in_range = (k..end).all(|i| self.leaves(i).is_none());
        let sweep = RunSweep {
            points: &self.tr.points[k..=end],
            polys: &self.polys[k * d..end * d],
            slopes: &self.slopes[k * d..end * d],
            dof: d,
        };
        if end - k == 1 {
            let hit = self.leaves[k].flatten().or_else(|| {
                self.checker
                    .first_invalid_on_sweep(&sweep, self.min_clearance, self.max_steps)
            });
            if let Some(s) = hit {
                sweep.at(s, &mut self.q);
                let st = self.checker.check_state(&self.q);
                self.found.note(k, s, &self.q, st);
                if self.on_invalid == OnInvalid::Stop {
                    return ControlFlow::Break(());
                }
            }
            return ControlFlow::Continue(());
        }
        let proven = in_range
            && self
                .checker
                .first_invalid_on_sweep(&sweep, self.min_clearance, self.max_steps)
                .is_none();
        if proven {
            return ControlFlow::Continue(());
        }
        let mid = k + (end - k) / 2;
        self.check(k, mid)?;
        self.check(mid, end)
    }
}

/// Pieces over which [`tight_slope_bound`] takes local bounds.
const SLOPE_PIECES: usize = 8;

/// A bound on |dq/dtau| over [0, 1], the largest of the local Taylor bounds over
/// [`SLOPE_PIECES`] equal pieces: within a few percent of the true maximum for the
/// trajectories TOPP-RA writes, where the global coefficient sum of [`slope_bound`] can be
/// several times it (and the certified check would bisect that much deeper).
fn tight_slope_bound(c: &[f64; 6]) -> f64 {
    let h = 1.0 / SLOPE_PIECES as f64;
    (0..SLOPE_PIECES)
        .map(|i| local_slope_bound(c, i as f64 * h, h))
        .fold(0.0, f64::max)
        .min(slope_bound(c))
}

/// Where the polynomial leaves [lo - tol, hi + tol] on [0, 1], if it may: bisection on the
/// local slope bound, which brackets the polynomial between two sampled values. Gives up
/// (and answers with the place) once the pieces are shorter than 2^-40, where an excursion
/// could be at most the bound times that.
fn leaves_range(c: &[f64; 6], lo: f64, hi: f64, tol: f64) -> Option<f64> {
    let inside = |v: f64| v >= lo - tol && v <= hi + tol;
    let (v0, v1) = (poly_at(c, 0.0), poly_at(c, 1.0));
    if !inside(v0) {
        return Some(0.0);
    }
    if !inside(v1) {
        return Some(1.0);
    }
    let mut stack = vec![(0.0f64, 1.0f64, v0, v1)];
    let mut pieces = 0u32;
    while let Some((t0, h, v0, v1)) = stack.pop() {
        let spread = 0.5 * local_slope_bound(c, t0, h) * h;
        let mid = 0.5 * (v0 + v1);
        if mid - spread >= lo - tol && mid + spread <= hi + tol {
            continue;
        }
        pieces += 1;
        let tm = t0 + 0.5 * h;
        let vm = poly_at(c, tm);
        if !inside(vm) || h < f64::powi(2.0, -40) || pieces > 100_000 {
            return Some(tm);
        }
        stack.push((t0, 0.5 * h, v0, vm));
        stack.push((tm, 0.5 * h, vm, v1));
    }
    None
}

/// The certified counterpart of [`dense_check_motion`]: every segment's polynomial is
/// proven free by the certified check's clearance bounds (no state of it lies within
/// `min_clearance` metres of contact) and within the joint limits, rather than sampled.
/// A few dozen states per segment instead of one per `resolution`, and it holds between the
/// samples too. Returns what [`dense_check_motion`] returns (`first_invalid.s`: where the
/// collision was proven or the clearance ran out, as a share of the segment's time, and its
/// status there, which is `valid` when the state itself is free but too close to prove the
/// segment); None when `deadline` passed first.
pub fn certified_check_motion(
    checker: &Checker,
    tr: &Trajectory,
    on_invalid: OnInvalid,
    deadline: Option<std::time::Instant>,
) -> Option<(CheckReport, Vec<usize>)> {
    certified_check_motion_in_runs(checker, tr, on_invalid, deadline, RUN)
}

/// [`certified_check_motion`], trying `run` consecutive segments as one sweep before it
/// splits them (1: every segment alone). Every segment it reports fails when checked alone,
/// as each is then (see [`RunCheck::check`]); a run proven free as a whole has no state in
/// collision, so a segment with one is always found. The two can differ only on a segment
/// that passes within `min_clearance` of contact, which alone gives up and a run may prove.
pub fn certified_check_motion_in_runs(
    checker: &Checker,
    tr: &Trajectory,
    on_invalid: OnInvalid,
    deadline: Option<std::time::Instant>,
    run: usize,
) -> Option<(CheckReport, Vec<usize>)> {
    let run = run.max(1);
    crate::collision::compiled::forget_kept();
    let (min_clearance, max_steps) = match MotionCheck::CERTIFIED {
        MotionCheck::Certified {
            min_clearance,
            max_steps,
        } => (min_clearance, max_steps),
        MotionCheck::Discrete { .. } => unreachable!("CERTIFIED is the certified mode"),
    };
    let before = checker.counters().states;
    let mut found = Findings::new(0.0);
    let Some(first) = tr.points.first() else {
        return Some(found.done());
    };
    let st = checker.check_state(first);
    if !st.is_valid() {
        found.note(0, 0.0, first, st);
        if on_invalid == OnInvalid::Stop {
            found.report.states_checked = checker.counters().states - before;
            return Some(found.done());
        }
    }
    if tr.points.len() < 2 {
        found.report.states_checked = checker.counters().states - before;
        return Some(found.done());
    }
    let mut ctx = RunCheck::new(
        checker,
        tr,
        (min_clearance, max_steps),
        (on_invalid, deadline),
        &mut found,
    );
    let segments = tr.points.len() - 1;
    for k in (0..segments).step_by(run) {
        if ctx.check(k, (k + run).min(segments)).is_break() {
            break;
        }
    }
    if ctx.timed_out {
        return None;
    }
    found.report.states_checked = checker.counters().states - before;
    Some(found.done())
}

/// Uniform steps per segment above which [`dense_check_motion`] steps by local bounds.
const ADAPTIVE_ABOVE: usize = 100_000;

/// A bound on |dq/dtau| over [t0, t0 + h]: the derivative's Taylor coefficients at t0,
/// each times h^m (exact for a polynomial, so the bound holds on the whole interval).
fn local_slope_bound(c: &[f64; 6], t0: f64, h: f64) -> f64 {
    // p'(t) = sum_{k>=1} k c_k t^(k-1); expanded at t0: e_m = sum_k k c_k C(k-1, m) t0^(k-1-m)
    let mut total = 0.0;
    let mut hm = 1.0;
    for m in 0..5 {
        let mut e = 0.0;
        for (k, ck) in c.iter().enumerate().skip(m + 1) {
            e += k as f64 * ck * choose(k - 1, m) * t0.powi((k - 1 - m) as i32);
        }
        total += e.abs() * hm;
        hm *= h;
    }
    total
}

fn choose(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// A joint faster or harder-accelerating than its limit allows.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LimitViolation {
    /// "velocity" or "acceleration".
    pub quantity: &'static str,
    /// Where: `point` (a listed value) or `segment` (the mean over a segment: a motion
    /// from point k to k + 1 in dt has, at some instant, at least the mean velocity
    /// |dq| / dt and the mean acceleration |dv| / dt, whatever runs it).
    pub at: &'static str,
    pub index: usize,
    pub joint: String,
    pub value: f64,
    pub limit: f64,
}

/// Checks the velocity and acceleration limits, within `tolerance` (a share of the
/// limit): the listed velocities and accelerations at every point, and the mean velocity
/// and acceleration over every segment (see [`LimitViolation::at`]). Without times there
/// is nothing to check; without accelerations, mean accelerations are checked only where
/// velocities are listed.
pub fn check_limits(
    tr: &Trajectory,
    lim: &crate::planning::timing::Limits,
    tolerance: f64,
) -> Option<LimitViolation> {
    let times = tr.times.as_ref()?;
    let over = |value: f64, limit: f64| value.is_nan() || value.abs() > limit * (1.0 + tolerance);
    let name = |j: usize| tr.joint_names.get(j).cloned().unwrap_or_default();
    let found = |quantity, at, index, j: usize, value: f64, limit| LimitViolation {
        quantity,
        at,
        index,
        joint: name(j),
        value,
        limit,
    };
    for (quantity, rows, limits) in [
        ("velocity", &tr.velocities, &lim.velocity),
        ("acceleration", &tr.accelerations, &lim.acceleration),
    ] {
        for (i, r) in rows.iter().flatten().enumerate() {
            if let Some(j) = (0..r.len()).find(|&j| over(r[j], limits[j])) {
                return Some(found(quantity, "point", i, j, r[j], limits[j]));
            }
        }
    }
    for k in 0..tr.points.len().saturating_sub(1) {
        let dt = times[k + 1] - times[k];
        let (a, b) = (&tr.points[k], &tr.points[k + 1]);
        for j in 0..a.len() {
            let d = b[j] - a[j];
            let v = if dt > 0.0 {
                d / dt
            } else if d == 0.0 {
                0.0
            } else {
                f64::INFINITY
            };
            if over(v, lim.velocity[j]) {
                return Some(found("velocity", "segment", k, j, v, lim.velocity[j]));
            }
            if let Some(vel) = &tr.velocities {
                let dv = vel[k + 1][j] - vel[k][j];
                let acc = if dt > 0.0 {
                    dv / dt
                } else if dv == 0.0 {
                    0.0
                } else {
                    f64::INFINITY
                };
                if over(acc, lim.acceleration[j]) {
                    return Some(found(
                        "acceleration",
                        "segment",
                        k,
                        j,
                        acc,
                        lim.acceleration[j],
                    ));
                }
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::timing::Limits;

    fn one_joint(
        points: &[f64],
        times: &[f64],
        v: Option<&[f64]>,
        a: Option<&[f64]>,
    ) -> Trajectory {
        let rows = |x: &[f64]| x.iter().map(|&x| vec![x]).collect();
        Trajectory {
            joint_names: vec!["j".into()],
            points: rows(points),
            times: Some(times.to_vec()),
            velocities: v.map(rows),
            accelerations: a.map(rows),
        }
    }

    /// q = t^3 on [0, 1]: the quintic through (0, 0, 0) and (1, 3, 6) is t^3 itself, and
    /// so is the cubic through positions and velocities alone; with time 2 s the same
    /// motion in tau = t / 2 has q' = 3 * 2 at the end (v = 3 rad/s there).
    #[test]
    fn the_interpolating_polynomial_reproduces_a_cubic() {
        let mut c = Vec::new();
        segment_poly(
            &one_joint(
                &[0.0, 1.0],
                &[0.0, 1.0],
                Some(&[0.0, 3.0]),
                Some(&[0.0, 6.0]),
            ),
            0,
            &mut c,
        );
        assert_eq!(c[0], [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        segment_poly(
            &one_joint(&[0.0, 1.0], &[0.0, 1.0], Some(&[0.0, 3.0]), None),
            0,
            &mut c,
        );
        assert_eq!(c[0], [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        segment_poly(
            &one_joint(
                &[0.0, 1.0],
                &[0.0, 2.0],
                Some(&[0.0, 1.5]),
                Some(&[0.0, 1.5]),
            ),
            0,
            &mut c,
        );
        assert_eq!(c[0], [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        assert_eq!(poly_at(&c[0], 0.5), 0.125);
        // without velocities: the straight line
        segment_poly(&one_joint(&[0.0, 1.0], &[0.0, 1.0], None, None), 0, &mut c);
        assert_eq!(c[0], [0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    }

    /// Limits 1 rad/s and 2 rad/s^2: a listed velocity of 1.5 is refused at its point; 3 rad
    /// in 1 s with both ends listed at rest is refused as a mean velocity of 3 over the
    /// segment; 0.5 rad in 1 s from rest to 1 rad/s is a mean acceleration of 1 (fine), and
    /// to 1 rad/s in 0.25 s (0.125 rad) one of 4 (refused). The tolerance admits 1 %.
    #[test]
    fn the_local_slope_bound_holds_and_is_the_global_one_on_the_whole_segment() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(4);
        for _ in 0..2000 {
            let c: [f64; 6] = std::array::from_fn(|_| rng.random_range(-50.0..50.0));
            assert!((local_slope_bound(&c, 0.0, 1.0) - slope_bound(&c)).abs() < 1e-9);
            let t0 = rng.random_range(0.0..1.0);
            let h = rng.random_range(0.0..(1.0 - t0));
            let bound = local_slope_bound(&c, t0, h);
            for i in 0..=50 {
                let t = t0 + h * i as f64 / 50.0;
                let d: f64 = (1..6).map(|k| k as f64 * c[k] * t.powi(k as i32 - 1)).sum();
                assert!(d.abs() <= bound * (1.0 + 1e-12) + 1e-12, "{d} > {bound}");
            }
        }
    }

    /// A file with an absurd end velocity (found by fuzzing: 10 000 rad/s on the elbow) asked
    /// for 10^8 uniform states and 47 s; stepped by local bounds it is answered at once, with
    /// its first invalid state.
    #[test]
    fn an_absurd_velocity_is_checked_in_few_states() {
        let scene =
            crate::Scene::load(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/window.toml")).unwrap();
        let a = scene.start.clone();
        let mut b = a.clone();
        b[0] += 0.2;
        let zero = vec![0.0; 6];
        let mut fast = zero.clone();
        fast[2] = 1e4;
        let tr = Trajectory {
            joint_names: scene.robot.joint_names(),
            points: vec![a.clone(), b],
            times: Some(vec![0.0, 1.0]),
            velocities: Some(vec![zero.clone(), fast]),
            accelerations: Some(vec![zero.clone(), zero]),
        };
        let checker = scene.checker();
        let (report, bad) = dense_check_motion(&checker, &tr, 1e-4, OnInvalid::Stop, None).unwrap();
        assert!(!report.valid);
        assert_eq!(bad, vec![0]);
        assert!(report.states_checked < 200_000, "{}", report.states_checked);
        // the first invalid state found is a real one: the checker refuses it
        let first = report.first_invalid.unwrap();
        assert!(!checker.check_state(&first.q).is_valid());
        assert!(first.s > 0.0 && first.s < 1.0);
    }

    #[test]
    fn limits_are_checked_at_points_and_over_segments() {
        let lim = Limits {
            velocity: vec![1.0],
            acceleration: vec![2.0],
        };
        let v = check_limits(
            &one_joint(&[0.0, 0.5], &[0.0, 1.0], Some(&[0.0, 1.5]), None),
            &lim,
            0.01,
        )
        .unwrap();
        assert_eq!(
            (v.quantity, v.at, v.index, v.value),
            ("velocity", "point", 1, 1.5)
        );
        let v = check_limits(
            &one_joint(&[0.0, 3.0], &[0.0, 1.0], Some(&[0.0, 0.0]), None),
            &lim,
            0.01,
        )
        .unwrap();
        assert_eq!(
            (v.quantity, v.at, v.index, v.value),
            ("velocity", "segment", 0, 3.0)
        );
        assert_eq!(
            check_limits(
                &one_joint(&[0.0, 0.5], &[0.0, 1.0], Some(&[0.0, 1.0]), None),
                &lim,
                0.01
            ),
            None
        );
        let v = check_limits(
            &one_joint(&[0.0, 0.125], &[0.0, 0.25], Some(&[0.0, 1.0]), None),
            &lim,
            0.01,
        )
        .unwrap();
        assert_eq!(
            (v.quantity, v.at, v.value),
            ("acceleration", "segment", 4.0)
        );
        // 1 % over passes, 2 % does not
        assert_eq!(
            check_limits(
                &one_joint(
                    &[0.0, 0.0],
                    &[0.0, 1.0],
                    Some(&[0.0, 0.0]),
                    Some(&[2.02, 0.0])
                ),
                &lim,
                0.01
            ),
            None
        );
        assert!(check_limits(
            &one_joint(
                &[0.0, 0.0],
                &[0.0, 1.0],
                Some(&[0.0, 0.0]),
                Some(&[2.04, 0.0])
            ),
            &lim,
            0.01
        )
        .is_some());
    }
}
