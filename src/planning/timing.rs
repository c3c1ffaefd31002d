//! Time-optimal parameterisation of a joint path (TOPP-RA, Pham & Pham 2018) within box
//! limits on joint velocity and acceleration, on a smooth geometric path through the
//! planner's waypoints.
//!
//! Why a smooth path: along a piecewise-linear joint path the tangent jumps at every corner,
//! so any finite acceleration forces a stop there. A natural cubic spline through the
//! waypoints, parameterised by cumulative chord length, is C2, so the arm can keep moving.
//! The spline leaves the checked polyline between waypoints, so the caller re-checks it and
//! makes it hug the polyline more ([`Knots::tighten`]) where it fails.
//!
//! The algorithm: the path parameter s on a grid s_0 < ... < s_N; state x = s_dot^2, control
//! u = s_ddot, x_{i+1} = x_i + 2 (s_{i+1} - s_i) u_i. At each grid point the joint limits are
//! linear in (u, x): |q'_j x^(1/2)| <= v_j gives x <= v_j^2 / q'_j^2, and
//! |q'_j u + q''_j x| <= a_j gives u in [-w_j - c_j x, w_j - c_j x] with w_j = a_j / |q'_j|,
//! c_j = q''_j / q'_j. A backward pass computes the controllable sets K_i (the x from which
//! the end, at rest, stays reachable); a forward pass then takes the largest u that keeps
//! x_{i+1} in K_{i+1}. With only box limits each stage's 2-variable LP is solved exactly by
//! eliminating u (every lower bound on u must lie below every upper bound, a linear
//! inequality in x each), so no LP solver is needed.

use super::space::Config;
use serde::Serialize;

/// Below this |q'_j| a joint's acceleration limit constrains x alone (q''_j x), not u.
const TINY_SLOPE: f64 = 1e-9;
/// The largest x (s_dot^2) considered where no limit bounds it (a path with q' = q'' = 0).
const X_CAP: f64 = 1e12;

/// Per-joint limits: velocity (rad/s or m/s) and acceleration (rad/s^2 or m/s^2), all > 0.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Limits {
    pub velocity: Vec<f64>,
    pub acceleration: Vec<f64>,
}

impl Limits {
    /// The robot's URDF velocity limits (1 where the URDF gives none, as the rest-to-rest
    /// timing always did) and its URDF acceleration limits, `default_acceleration` where the
    /// URDF has none (most URDFs: the format has no acceleration attribute, only some
    /// parsers read one).
    pub fn of(robot: &crate::robot::Robot, default_acceleration: f64) -> Limits {
        let joints = robot.active.iter().map(|&j| &robot.joints[j]);
        Limits {
            velocity: joints
                .clone()
                .map(|j| {
                    if j.velocity.is_finite() && j.velocity > 0.0 {
                        j.velocity
                    } else {
                        1.0
                    }
                })
                .collect(),
            acceleration: joints
                .map(|j| j.acceleration.unwrap_or(default_acceleration))
                .collect(),
        }
    }
}

/// A geometric path q(s), s in [0, length], with its first and second derivatives.
#[derive(Clone, Debug)]
pub enum GeometricPath {
    /// Natural cubic spline (q'' = 0 at both ends) through the knots.
    Spline(Spline),
    /// Straight segments between the knots; the arm stops at every interior knot.
    Polyline { s: Vec<f64>, points: Vec<Config> },
}

/// A natural cubic spline per joint over shared knots `s` (cumulative chord length).
#[derive(Clone, Debug)]
pub struct Spline {
    pub s: Vec<f64>,
    pub points: Vec<Config>,
    /// Second derivative at each knot, per joint.
    m: Vec<Config>,
}

/// Cumulative Euclidean chord length of a joint path.
pub fn chord_lengths(points: &[Config]) -> Vec<f64> {
    let mut s = vec![0.0];
    for w in points.windows(2) {
        let d = super::space::distance(&w[0], &w[1]);
        s.push(s.last().unwrap_or(&0.0) + d);
    }
    s
}

impl Spline {
    /// The natural cubic spline through `points` (at least two, no two consecutive equal).
    pub fn new(points: &[Config]) -> Spline {
        let s = chord_lengths(points);
        let n = points.len() - 1;
        let dof = points[0].len();
        let mut m = vec![vec![0.0; dof]; n + 1];
        if n >= 2 {
            // tridiagonal system for M_1..M_{n-1} (M_0 = M_n = 0), the same matrix for
            // every joint: Thomas algorithm, forward sweep once, right-hand sides per joint
            let h: Vec<f64> = (0..n).map(|k| s[k + 1] - s[k]).collect();
            let rows = n - 1;
            let mut cp = vec![0.0; rows];
            let mut denom = vec![0.0; rows];
            for r in 0..rows {
                let k = r + 1;
                let diag = 2.0 * (h[k - 1] + h[k]);
                let sub = if r > 0 { h[k - 1] } else { 0.0 };
                let prev = if r > 0 { cp[r - 1] } else { 0.0 };
                denom[r] = diag - sub * prev;
                cp[r] = if r + 1 < rows { h[k] / denom[r] } else { 0.0 };
            }
            for j in 0..dof {
                let mut dp = vec![0.0; rows];
                for r in 0..rows {
                    let k = r + 1;
                    let rhs = 6.0
                        * ((points[k + 1][j] - points[k][j]) / h[k]
                            - (points[k][j] - points[k - 1][j]) / h[k - 1]);
                    let prev = if r > 0 { dp[r - 1] } else { 0.0 };
                    let sub = if r > 0 { h[k - 1] } else { 0.0 };
                    dp[r] = (rhs - sub * prev) / denom[r];
                }
                for r in (0..rows).rev() {
                    let next = if r + 1 < rows { m[r + 2][j] } else { 0.0 };
                    m[r + 1][j] = dp[r] - cp[r] * next;
                }
            }
        }
        Spline {
            s,
            points: points.to_vec(),
            m,
        }
    }

    /// Largest |q''_j| on knot interval k (q'' is linear there).
    fn curvature_bound(&self, k: usize) -> f64 {
        self.m[k]
            .iter()
            .chain(&self.m[k + 1])
            .fold(0.0, |b, v| b.max(v.abs()))
    }
}

/// Index of the knot interval holding `s` (the last one at the end).
fn interval(s: &[f64], at: f64) -> usize {
    let n = s.len() - 1;
    s.partition_point(|&k| k <= at).saturating_sub(1).min(n - 1)
}

impl GeometricPath {
    pub fn knots(&self) -> (&[f64], &[Config]) {
        match self {
            GeometricPath::Spline(sp) => (&sp.s, &sp.points),
            GeometricPath::Polyline { s, points } => (s, points),
        }
    }

    pub fn length(&self) -> f64 {
        *self.knots().0.last().unwrap_or(&0.0)
    }

    pub fn dof(&self) -> usize {
        self.knots().1[0].len()
    }

    /// q, q', q'' at `s` (right-continuous at a polyline's corners; the end uses the last
    /// piece). The end points are returned exactly.
    pub fn eval(&self, at: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) {
        let (s, points) = self.knots();
        let k = interval(s, at);
        let h = s[k + 1] - s[k];
        let t = (at - s[k]).clamp(0.0, h);
        let (a, b) = (&points[k], &points[k + 1]);
        match self {
            GeometricPath::Spline(sp) => {
                let (m0, m1) = (&sp.m[k], &sp.m[k + 1]);
                for j in 0..a.len() {
                    let slope = (b[j] - a[j]) / h - h * (2.0 * m0[j] + m1[j]) / 6.0;
                    let cubic = (m1[j] - m0[j]) / (6.0 * h);
                    q[j] = a[j] + t * (slope + t * (0.5 * m0[j] + t * cubic));
                    dq[j] = slope + t * (m0[j] + 3.0 * cubic * t);
                    ddq[j] = m0[j] + 6.0 * cubic * t;
                }
            }
            GeometricPath::Polyline { .. } => {
                for j in 0..a.len() {
                    dq[j] = (b[j] - a[j]) / h;
                    q[j] = a[j] + dq[j] * t;
                    ddq[j] = 0.0;
                }
            }
        }
        if at <= s[0] {
            q.copy_from_slice(&points[0]);
        } else if at >= s[s.len() - 1] {
            q.copy_from_slice(&points[points.len() - 1]);
        }
    }

    /// Grid indices where the arm must be at rest besides the ends (a polyline's corners).
    fn stops(&self) -> &[f64] {
        match self {
            GeometricPath::Spline(_) => &[],
            GeometricPath::Polyline { s, .. } => &s[1..s.len() - 1],
        }
    }

    /// The TOPP-RA grid: every knot, each knot interval cut into at least 2 stages, stages at
    /// most `max_step` long (path units) and short enough that no joint's tangent turns by
    /// more than 0.05 within one (the limits hold exactly at grid points only; between them
    /// they drift with the tangent).
    pub fn grid(&self, max_step: f64) -> Vec<f64> {
        let (s, _) = self.knots();
        let mut g = vec![s[0]];
        for k in 0..s.len() - 1 {
            let h = s[k + 1] - s[k];
            let bend = match self {
                GeometricPath::Spline(sp) => h * sp.curvature_bound(k) / 0.05,
                GeometricPath::Polyline { .. } => 0.0,
            };
            let m = (h / max_step).ceil().max(bend.ceil()).clamp(2.0, 1e6) as usize;
            for i in 1..m {
                g.push(s[k] + h * i as f64 / m as f64);
            }
            g.push(s[k + 1]);
        }
        g
    }
}

/// A TOPP-RA result on a grid: x = s_dot^2 at each grid point, u = s_ddot on each stage,
/// and the time at each grid point.
#[derive(Clone, Debug)]
pub struct Profile {
    pub grid: Vec<f64>,
    pub x: Vec<f64>,
    pub u: Vec<f64>,
    pub t: Vec<f64>,
}

impl Profile {
    pub fn duration(&self) -> f64 {
        *self.t.last().unwrap_or(&0.0)
    }
}

/// Linear bounds on u at one grid point: lower_k(x) = lo[k].0 + lo[k].1 x <= u <=
/// hi[k].0 + hi[k].1 x, and x <= xmax.
struct Stage {
    lo: Vec<(f64, f64)>,
    hi: Vec<(f64, f64)>,
    xmax: f64,
}

/// Stage i's bounds: the limits at grid point i, and the acceleration limits at grid point
/// i + 1 reached with stage i's u (`next`: q', q'' there and the stage length). Standard
/// TOPP-RA constrains u at the stage's start only, so the acceleration at its end may exceed
/// the limit by a share that shrinks with the stage length; with both ends bound (each
/// linear in (u, x) too: x_{i+1} = x + 2 d u) it stays within the limit at every grid point
/// from either side, and drifts only quadratically between them.
fn stage(dq: &[f64], ddq: &[f64], next: Option<(&[f64], &[f64], f64)>, lim: &Limits) -> Stage {
    let mut st = Stage {
        lo: Vec::with_capacity(2 * dq.len() + 1),
        hi: Vec::with_capacity(2 * dq.len() + 1),
        xmax: X_CAP,
    };
    for (d, v) in dq.iter().zip(&lim.velocity) {
        if d.abs() > TINY_SLOPE {
            st.xmax = st.xmax.min(v * v / (d * d));
        }
    }
    let bound = |on_u: f64, on_x: f64, a: f64, st: &mut Stage| {
        // -a <= on_u u + on_x x <= a
        if on_u.abs() > TINY_SLOPE {
            let w = a / on_u.abs();
            let c = on_x / on_u;
            st.lo.push((-w, -c));
            st.hi.push((w, -c));
        } else if on_x != 0.0 {
            st.xmax = st.xmax.min(a / on_x.abs());
        }
    };
    for j in 0..dq.len() {
        let a = lim.acceleration[j];
        bound(dq[j], ddq[j], a, &mut st);
        if let Some((dq1, ddq1, d)) = next {
            bound(dq1[j] + 2.0 * d * ddq1[j], ddq1[j], a, &mut st);
        }
    }
    st
}

/// The x interval on which some u satisfies every bound of `st` (the lower-before-upper
/// inequalities of every pair), within [0, xmax].
fn feasible_x(st: &Stage) -> (f64, f64) {
    let (mut lo_x, mut hi_x) = (0.0f64, st.xmax);
    for l in &st.lo {
        for h in &st.hi {
            // l.0 + l.1 x <= h.0 + h.1 x  <=>  (l.1 - h.1) x <= h.0 - l.0
            let (b, c) = (l.1 - h.1, h.0 - l.0);
            if b > 0.0 {
                hi_x = hi_x.min(c / b);
            } else if b < 0.0 {
                lo_x = lo_x.max(c / b);
            } else if c < 0.0 {
                return (0.0, -1.0);
            }
        }
    }
    (lo_x, hi_x)
}

/// Why a path cannot be timed.
#[derive(Clone, Debug, PartialEq)]
pub enum TimingError {
    /// The path has fewer than two distinct points or bad limits.
    Degenerate(String),
    /// A controllable set came out empty (cannot happen with box limits and a rest-to-rest
    /// boundary, where x = 0 is always feasible; kept for numerical surprises).
    Infeasible { stage: usize },
}

impl std::fmt::Display for TimingError {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            TimingError::Degenerate(why) => write!(f, "{why}"),
            TimingError::Infeasible { stage } => {
                write!(f, "no controllable velocity at grid point {stage}")
            }
        }
    }
}

/// TOPP-RA on `path` over `grid`, starting and ending at rest (and at rest at the path's
/// stops).
pub fn toppra(path: &GeometricPath, grid: &[f64], lim: &Limits) -> Result<Profile, TimingError> {
    let n = grid.len();
    if n < 2 {
        return Err(TimingError::Degenerate("a grid needs two points".into()));
    }
    let ok = |v: &f64| v.is_finite() && *v > 0.0;
    if !(lim.velocity.iter().all(ok) && lim.acceleration.iter().all(ok)) {
        return Err(TimingError::Degenerate(format!(
            "limits must be finite and > 0: {lim:?}"
        )));
    }
    let dof = path.dof();
    let (mut q, mut dq, mut ddq) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
    let stops = path.stops();
    let derivs: Vec<(Vec<f64>, Vec<f64>)> = grid
        .iter()
        .map(|&s| {
            path.eval(s, &mut q, &mut dq, &mut ddq);
            (dq.clone(), ddq.clone())
        })
        .collect();
    let mut stages: Vec<Stage> = (0..n)
        .map(|i| {
            // a polyline's corner: the next grid point is reached on this segment, so its
            // left-hand tangent (q'' = 0 on a segment, q' of this one)
            let next = (i + 1 < n).then(|| {
                let (dq1, ddq1) = match path {
                    GeometricPath::Polyline { .. } => (&derivs[i].0, &derivs[i].1),
                    GeometricPath::Spline(_) => (&derivs[i + 1].0, &derivs[i + 1].1),
                };
                (dq1.as_slice(), ddq1.as_slice(), grid[i + 1] - grid[i])
            });
            stage(&derivs[i].0, &derivs[i].1, next, lim)
        })
        .collect();
    for (i, &s) in grid.iter().enumerate() {
        if stops
            .iter()
            .any(|&c| (c - s).abs() <= 1e-12 * (1.0 + c.abs()))
        {
            stages[i].xmax = 0.0;
        }
    }
    // backward pass: K_N = {0}; K_i = feasible x at i whose next state can land in K_{i+1}
    let mut k_hi = vec![0.0; n];
    for i in (0..n - 1).rev() {
        let d2 = 2.0 * (grid[i + 1] - grid[i]);
        let st = &mut stages[i];
        // x + d2 u >= 0 and x + d2 u <= K_{i+1}.hi as bounds on u, removed after use
        st.lo.push((0.0, -1.0 / d2));
        st.hi.push((k_hi[i + 1] / d2, -1.0 / d2));
        let (lo, hi) = feasible_x(st);
        st.lo.pop();
        st.hi.pop();
        if hi < lo - 1e-9 * (1.0 + lo.abs()) || hi < 0.0 {
            return Err(TimingError::Infeasible { stage: i });
        }
        k_hi[i] = hi.max(0.0);
    }
    // forward pass: the greedy largest u that stays controllable
    let mut x = vec![0.0; n];
    let mut u = vec![0.0; n - 1];
    for i in 0..n - 1 {
        let d2 = 2.0 * (grid[i + 1] - grid[i]);
        let st = &stages[i];
        let xi = x[i];
        let mut best = (k_hi[i + 1] - xi) / d2;
        for h in &st.hi {
            best = best.min(h.0 + h.1 * xi);
        }
        let next = (xi + d2 * best).clamp(0.0, k_hi[i + 1]);
        x[i + 1] = next;
        u[i] = (next - xi) / d2;
    }
    let mut t = vec![0.0; n];
    for i in 0..n - 1 {
        let v = x[i].sqrt() + x[i + 1].sqrt();
        let dt = if v > 0.0 {
            2.0 * (grid[i + 1] - grid[i]) / v
        } else {
            return Err(TimingError::Infeasible { stage: i });
        };
        t[i + 1] = t[i] + dt;
    }
    Ok(Profile {
        grid: grid.to_vec(),
        x,
        u,
        t,
    })
}

/// A timed path: what the arm runs.
#[derive(Clone, Debug)]
pub struct Timed {
    pub path: GeometricPath,
    pub profile: Profile,
}

/// Position, velocity and acceleration of every joint at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    pub t: f64,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
}

impl Timed {
    pub fn duration(&self) -> f64 {
        self.profile.duration()
    }

    /// The state at grid point i. At rest (the ends, a polyline's stops) the acceleration
    /// is written 0: a point holds one acceleration, and 0 keeps an interpolation through
    /// a stop on the straight segments on both sides.
    pub fn grid_state(&self, i: usize) -> State {
        let p = &self.profile;
        let u = p.u[i.min(p.u.len() - 1)];
        self.state(p.t[i], p.grid[i], p.x[i].sqrt(), u)
    }

    fn state(&self, t: f64, s: f64, sd: f64, u: f64) -> State {
        let dof = self.path.dof();
        let (mut q, mut dq, mut ddq) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
        self.path.eval(s, &mut q, &mut dq, &mut ddq);
        let rest = sd <= 0.0;
        State {
            t,
            qd: dq.iter().map(|d| d * sd).collect(),
            qdd: if rest {
                vec![0.0; dof]
            } else {
                dq.iter()
                    .zip(&ddq)
                    .map(|(d, dd)| d * u + dd * sd * sd)
                    .collect()
            },
            q,
        }
    }

    /// The state at time `t` (clamped to [0, duration]): within stage i, u is constant, so
    /// s = s_i + s_dot_i tau + u tau^2 / 2.
    pub fn at(&self, t: f64) -> State {
        let p = &self.profile;
        let n = p.grid.len();
        if t >= p.duration() {
            return self.grid_state(n - 1);
        }
        let t = t.max(0.0);
        let i =
            p.t.partition_point(|&ti| ti <= t)
                .saturating_sub(1)
                .min(n - 2);
        let tau = t - p.t[i];
        let sd0 = p.x[i].sqrt();
        let s = (p.grid[i] + sd0 * tau + 0.5 * p.u[i] * tau * tau).clamp(p.grid[i], p.grid[i + 1]);
        let sd = (sd0 + p.u[i] * tau).max(0.0);
        let mut st = self.state(t, s, sd, p.u[i]);
        st.t = t;
        st
    }

    /// Samples at `rate` Hz from 0, the last one exactly at the end.
    pub fn sample(&self, rate: f64) -> Vec<State> {
        let end = self.duration();
        let n = (end * rate).floor() as usize;
        let mut out: Vec<State> = (0..=n).map(|k| self.at(k as f64 / rate)).collect();
        // a last sample within a nanosecond of the end is the end
        if out.last().is_some_and(|s| end - s.t < 1e-9) {
            out.pop();
        }
        out.push(self.grid_state(self.profile.grid.len() - 1));
        out
    }
}

/// Drops consecutive duplicates (a zero-length chord has no tangent).
pub fn distinct(points: &[Config]) -> Vec<Config> {
    let mut out: Vec<Config> = Vec::with_capacity(points.len());
    for p in points {
        if out
            .last()
            .is_none_or(|l| super::space::distance(l, p) > 1e-12)
        {
            out.push(p.clone());
        }
    }
    if out.len() == 1 && points.len() > 1 {
        out.push(points[points.len() - 1].clone());
    }
    out
}

/// The default grid step: 1/200 of the path, at most 0.02 (rad in joint space).
pub fn default_step(length: f64) -> f64 {
    (length / 200.0).clamp(1e-9, 0.02)
}

/// Times a path: TOPP-RA on `path` with the default grid.
pub fn time(path: GeometricPath, lim: &Limits, step: f64) -> Result<Timed, TimingError> {
    if path.knots().1.len() < 2 || path.length() <= 0.0 {
        return Err(TimingError::Degenerate(
            "a path needs two distinct points".into(),
        ));
    }
    let grid = path.grid(step);
    let profile = toppra(&path, &grid, lim)?;
    Ok(Timed { path, profile })
}

/// The rest-to-rest timing: straight segments, stopping at every waypoint, each segment
/// time-optimal (bang-bang) within the limits. It keeps the checked polyline, so it is the
/// fallback when no smooth path passes the re-check.
pub fn rest_to_rest(points: &[Config], lim: &Limits) -> Result<Timed, TimingError> {
    let points = distinct(points);
    let s = chord_lengths(&points);
    let step = default_step(*s.last().unwrap_or(&0.0));
    time(GeometricPath::Polyline { s, points }, lim, step)
}

/// The least time to move `d` from rest to rest with speed at most `v` and acceleration at
/// most `a`: bang-bang (2 sqrt(d / a)) or, where `v` is reached (d >= v^2 / a), a trapezoid
/// (d / v + v / a). An infinite bound leaves the other one (both infinite: 0).
pub fn rest_to_rest_time(d: f64, v: f64, a: f64) -> f64 {
    match (v.is_finite(), a.is_finite()) {
        (false, false) => 0.0,
        (true, false) => d / v,
        (false, true) => 2.0 * (d / a).sqrt(),
        (true, true) if d >= v * v / a => d / v + v / a,
        (true, true) => 2.0 * (d / a).sqrt(),
    }
}

/// The duration of [`rest_to_rest`]'s motion in closed form, without a grid: on a straight
/// segment q = a + s (b - a), s in [0, 1], every joint's limits bound the path's speed by
/// V = min_j v_j / |d_j| and its acceleration by A = min_j a_j / |d_j| (infinite for a
/// joint that does not move), and the segment takes [`rest_to_rest_time`] of 1 under V and
/// A. It is the optimum that TOPP-RA's grid approaches from above; the plan report gives
/// it for comparison, where a second TOPP-RA run would cost as much as the timing itself.
pub fn rest_to_rest_duration(points: &[Config], lim: &Limits) -> f64 {
    distinct(points)
        .windows(2)
        .map(|w| {
            let (mut v, mut a) = (f64::INFINITY, f64::INFINITY);
            for (j, (x, y)) in w[0].iter().zip(&w[1]).enumerate() {
                let d = (y - x).abs();
                if d > 0.0 {
                    v = v.min(lim.velocity[j] / d);
                    a = a.min(lim.acceleration[j] / d);
                }
            }
            rest_to_rest_time(1.0, v, a)
        })
        .sum()
}

/// The knots of a smooth path: the waypoints and knots inserted on the polyline's segments.
#[derive(Clone, Debug)]
pub struct Knots {
    pub points: Vec<Config>,
    /// How many of `points` are the planner's waypoints.
    pub waypoints: usize,
}

impl Knots {
    pub fn new(points: &[Config]) -> Knots {
        let points = distinct(points);
        Knots {
            waypoints: points.len(),
            points,
        }
    }

    /// Makes the spline hug the polyline around the given knot intervals: a knot at the
    /// middle of each, and of its neighbours. Every knot lies on the polyline and no corner
    /// lies between two knots, so the middle of two knots is on the polyline too. Returns the
    /// number inserted.
    pub fn tighten(&mut self, intervals: &[usize]) -> usize {
        let n = self.points.len() - 1;
        let mut mark = vec![false; n];
        for &k in intervals {
            let hi = (k + 1).min(n - 1);
            mark[k.saturating_sub(1)..=hi].fill(true);
        }
        let mut out = Vec::with_capacity(self.points.len() * 2);
        for (k, &m) in mark.iter().enumerate() {
            out.push(self.points[k].clone());
            if m {
                let (a, b) = (&self.points[k], &self.points[k + 1]);
                out.push(a.iter().zip(b).map(|(x, y)| 0.5 * (x + y)).collect());
            }
        }
        out.push(self.points[n].clone());
        let added = out.len() - self.points.len();
        self.points = out;
        added
    }

    pub fn spline(&self) -> GeometricPath {
        GeometricPath::Spline(Spline::new(&self.points))
    }
}

/// The interval of `knots_s` holding each path position in `at` (deduplicated, sorted).
pub fn intervals_of(knots_s: &[f64], at: &[f64]) -> Vec<usize> {
    let mut v: Vec<usize> = at.iter().map(|&s| interval(knots_s, s)).collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// How [`smooth_time`] timed a path.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub timed: Timed,
    /// True for the spline without stops, false for the rest-to-rest fallback.
    pub smooth: bool,
    /// Spline candidates timed and re-checked.
    pub rounds: usize,
    /// Knots inserted to hug the polyline.
    pub inserted: usize,
    /// Why the fallback was taken.
    pub fallback: Option<String>,
}

/// Most rounds of [`smooth_time`] before it falls back to rest-to-rest.
pub const MAX_ROUNDS: usize = 24;

/// Times `points` without stops where the re-check allows: TOPP-RA on the natural cubic
/// spline through them, its grid samples re-checked by `check` (which returns the sample
/// segments, grid stage indices, with an invalid state; or Err when it cannot finish, such
/// as past a deadline) and by [`crate::trajectory::check_limits`] within `tolerance`. Where
/// the check fails, knots are inserted there ([`Knots::tighten`]); where the limits fail
/// between grid points, the grid is refined. After [`MAX_ROUNDS`] rounds, or when `check`
/// gives up, the rest-to-rest timing of the polyline (which the planner re-checked already)
/// is returned instead.
pub fn smooth_time(
    points: &[Config],
    joint_names: &[String],
    lim: &Limits,
    tolerance: f64,
    check: &mut dyn FnMut(&crate::trajectory::Trajectory) -> Result<Vec<usize>, String>,
) -> Result<Outcome, TimingError> {
    let mut knots = Knots::new(points);
    let fallback = |why: String, rounds: usize, inserted: usize| {
        Ok(Outcome {
            timed: rest_to_rest(points, lim)?,
            smooth: false,
            rounds,
            inserted,
            fallback: Some(why),
        })
    };
    if knots.points.len() < 2 {
        return fallback("fewer than two distinct waypoints".into(), 0, 0);
    }
    let length = *chord_lengths(&knots.points).last().unwrap_or(&0.0);
    let mut step = default_step(length);
    let mut inserted = 0;
    for round in 1..=MAX_ROUNDS {
        let timed = time(knots.spline(), lim, step)?;
        let samples = timed.grid_trajectory(joint_names);
        if crate::trajectory::check_limits(&samples, lim, tolerance).is_some() {
            step *= 0.5;
            continue;
        }
        let bad = match check(&samples) {
            Ok(bad) => bad,
            Err(why) => return fallback(why, round, inserted),
        };
        if bad.is_empty() {
            return Ok(Outcome {
                timed,
                smooth: true,
                rounds: round,
                inserted,
                fallback: None,
            });
        }
        let g = &timed.profile.grid;
        let at: Vec<f64> = bad
            .iter()
            .flat_map(|&k| [g[k], g[(k + 1).min(g.len() - 1)]])
            .collect();
        let (s, _) = timed.path.knots();
        // a sample segment's end on a knot belongs to the interval before it, too
        let mut intervals = intervals_of(s, &at);
        intervals.extend(intervals_of(
            s,
            &at.iter().map(|a| a - 1e-12).collect::<Vec<_>>(),
        ));
        inserted += knots.tighten(&intervals);
    }
    fallback(
        format!("the smoothed path still failed the re-check after {MAX_ROUNDS} rounds"),
        MAX_ROUNDS,
        inserted,
    )
}

impl Timed {
    /// The motion's state at every grid point, in tapom's trajectory format.
    pub fn grid_trajectory(&self, joint_names: &[String]) -> crate::trajectory::Trajectory {
        let states: Vec<State> = (0..self.profile.grid.len())
            .map(|i| self.grid_state(i))
            .collect();
        crate::trajectory::Trajectory::from_states(joint_names.to_vec(), &states)
    }

    /// The time at which the motion reaches path position `s` (a grid point's time when `s`
    /// is one, as every knot is).
    pub fn time_at(&self, s: f64) -> f64 {
        let p = &self.profile;
        let i = p.grid.partition_point(|&g| g < s - 1e-12 * (1.0 + s.abs()));
        p.t[i.min(p.t.len() - 1)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lim(v: &[f64], a: &[f64]) -> Limits {
        Limits {
            velocity: v.to_vec(),
            acceleration: a.to_vec(),
        }
    }

    /// The spline interpolates its knots, is C2 across them, and has q'' = 0 at both ends;
    /// for three points (0, 0), (1, 1), (2, 0) on knots 0, sqrt 2, 2 sqrt 2 the middle second
    /// derivative solves 2 (h + h) M = 6 (-1/h - 1/h) for joint 1: M = -3 / h^2.
    #[test]
    fn natural_spline_through_three_points() {
        let pts = vec![vec![0.0, 0.0], vec![1.0, 1.0], vec![2.0, 0.0]];
        let sp = Spline::new(&pts);
        let h = 2f64.sqrt();
        assert!((sp.m[1][1] + 3.0 / (h * h)).abs() < 1e-12, "{:?}", sp.m);
        assert!(sp.m[1][0].abs() < 1e-12);
        let path = GeometricPath::Spline(sp);
        let (mut q, mut dq, mut ddq) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]);
        for (k, p) in pts.iter().enumerate() {
            path.eval(k as f64 * h, &mut q, &mut dq, &mut ddq);
            assert!((q[0] - p[0]).abs() < 1e-12 && (q[1] - p[1]).abs() < 1e-12);
        }
        let e = 1e-7;
        let (mut q2, mut dq2, mut ddq2) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]);
        path.eval(h - e, &mut q, &mut dq, &mut ddq);
        path.eval(h + e, &mut q2, &mut dq2, &mut ddq2);
        assert!((dq[1] - dq2[1]).abs() < 1e-6 && (ddq[1] - ddq2[1]).abs() < 1e-5);
        path.eval(0.0, &mut q, &mut dq, &mut ddq);
        assert!(ddq[1].abs() < 1e-12);
    }

    /// One joint, 2 rad straight at v 1, a 2: accelerate 0.5 s over 0.25 rad, cruise 1.5 rad
    /// in 1.5 s, brake 0.5 s: 2.5 s (D / v + v / a). On a short move (0.25 rad) v is never
    /// reached: 2 sqrt(D / a) = 0.7071 s. The grid is fine, so TOPP-RA is within 0.5 %.
    #[test]
    fn straight_path_matches_the_bang_bang_time() {
        for (d, want) in [(2.0, 2.5), (0.25, 2.0 * (0.125f64).sqrt())] {
            let path = GeometricPath::Spline(Spline::new(&[vec![0.0], vec![d]]));
            let timed = time(path, &lim(&[1.0], &[2.0]), d / 2000.0).unwrap();
            let got = timed.duration();
            assert!(
                (got - want).abs() < 5e-3 * want,
                "{d} rad: {got} s, want {want}"
            );
            assert!(
                got >= want - 1e-9,
                "never faster than the optimum: {got} < {want}"
            );
            // the state is the bang-bang one: at t = 0.25 s, v = a t = 0.5, q = a t^2 / 2
            let st = timed.at(0.25);
            assert!((st.qd[0] - 0.5).abs() < 0.01, "{st:?}");
            assert!((st.q[0] - 0.0625).abs() < 0.002, "{st:?}");
        }
    }

    /// A 3-joint path with corners: at every grid point every joint is within its velocity
    /// and acceleration limits (reached from either side), and the arm never stops before the end.
    #[test]
    fn limits_hold_at_every_grid_point_and_the_spline_keeps_moving() {
        let pts = vec![
            vec![0.0, 0.0, 0.0],
            vec![1.0, 0.5, -0.2],
            vec![1.2, 1.5, 0.3],
            vec![0.4, 2.0, 1.0],
        ];
        let l = lim(&[1.0, 0.8, 1.5], &[2.0, 1.0, 3.0]);
        let timed = time(Knots::new(&pts).spline(), &l, 0.01).unwrap();
        let p = &timed.profile;
        let (mut q, mut dq, mut ddq) = (vec![0.0; 3], vec![0.0; 3], vec![0.0; 3]);
        let mut tight_v = 0.0f64;
        let mut tight_a = 0.0f64;
        for i in 0..p.grid.len() {
            timed.path.eval(p.grid[i], &mut q, &mut dq, &mut ddq);
            let sd = p.x[i].sqrt();
            for j in 0..3 {
                let v = (dq[j] * sd).abs() / l.velocity[j];
                assert!(v <= 1.0 + 1e-9, "grid {i} joint {j}: {v} of the limit");
                tight_v = tight_v.max(v);
                // stage i's u at its start and stage i - 1's at its end: both sides hold
                let before = i.checked_sub(1).map(|k| p.u[k]);
                for u in p.u.get(i).copied().into_iter().chain(before) {
                    let acc = (dq[j] * u + ddq[j] * p.x[i]).abs() / l.acceleration[j];
                    assert!(acc <= 1.0 + 1e-9, "grid {i} joint {j}: {acc} of a_max");
                    tight_a = tight_a.max(acc);
                }
            }
            if i > 0 && i + 1 < p.grid.len() {
                assert!(
                    p.x[i] > 1e-6,
                    "stopped at grid point {i} (s = {})",
                    p.grid[i]
                );
            }
        }
        // time-optimal: some limit is active (not merely respected)
        assert!(tight_v > 0.999 && tight_a > 0.999, "{tight_v} {tight_a}");
        assert_eq!(p.x[0], 0.0);
        assert_eq!(*p.x.last().unwrap(), 0.0);
    }

    /// The rest-to-rest polyline stops at its corner and each segment is bang-bang: two
    /// 1-rad moves at v 1, a 2 take 1.5 s each.
    #[test]
    fn rest_to_rest_stops_at_every_waypoint() {
        let pts = vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![1.0, 1.0]];
        let l = lim(&[1.0, 1.0], &[2.0, 2.0]);
        let timed = rest_to_rest(&pts, &l).unwrap();
        assert!(
            (timed.duration() - 3.0).abs() < 0.01,
            "{}",
            timed.duration()
        );
        assert!((rest_to_rest_duration(&pts, &l) - 3.0).abs() < 1e-12);
        let t1 = timed.time_at(1.0);
        assert!((t1 - 1.5).abs() < 0.005, "{t1}");
        let at_corner = timed.at(t1);
        assert!(at_corner.qd.iter().all(|v| v.abs() < 1e-9), "{at_corner:?}");
    }

    /// The closed form against TOPP-RA's grid on paths with diagonal segments, short ones
    /// (bang-bang) and long ones (trapezoids): the grid is within 1 % above the optimum.
    #[test]
    fn rest_to_rest_duration_is_the_grids_optimum() {
        let pts = vec![
            vec![0.0, 0.0, 0.0],
            vec![0.05, -0.02, 0.01],
            vec![1.5, 0.7, -0.3],
            vec![1.5, 0.7, 2.0],
            vec![-1.0, 0.9, 2.2],
        ];
        let l = lim(&[1.0, 0.8, 1.5], &[2.0, 1.0, 3.0]);
        let grid = rest_to_rest(&pts, &l).unwrap().duration();
        let exact = rest_to_rest_duration(&pts, &l);
        assert!(
            grid >= exact - 1e-9 && grid <= 1.01 * exact,
            "{grid} against {exact}"
        );
        // a bound that does not bind leaves the other: 2 rad at v 1 takes 2 s without an
        // acceleration limit, and 2 sqrt(2 / 2) = 2 s at a 2 without a velocity limit
        let one = [vec![0.0], vec![2.0]];
        assert_eq!(
            rest_to_rest_duration(&one, &lim(&[1.0], &[f64::INFINITY])),
            2.0
        );
        assert_eq!(
            rest_to_rest_duration(&one, &lim(&[f64::INFINITY], &[2.0])),
            2.0
        );
    }

    /// Tightening puts a knot in the middle of the interval and its neighbours only.
    #[test]
    fn tighten_inserts_midpoints_on_the_polyline() {
        let mut k = Knots::new(&[vec![0.0], vec![1.0], vec![2.0], vec![3.0], vec![4.0]]);
        assert_eq!(k.tighten(&[0]), 2);
        let got: Vec<f64> = k.points.iter().map(|p| p[0]).collect();
        assert_eq!(got, vec![0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0]);
    }

    /// Samples at a rate: every 1/rate s, the last exactly at the end, at rest.
    #[test]
    fn sampling_ends_exactly_at_the_end() {
        let path = GeometricPath::Spline(Spline::new(&[vec![0.0], vec![2.0]]));
        let timed = time(path, &lim(&[1.0], &[2.0]), 0.001).unwrap();
        let s = timed.sample(10.0);
        let end = timed.duration();
        assert_eq!(s.len(), (end * 10.0).floor() as usize + 2);
        assert!((s[1].t - 0.1).abs() < 1e-12);
        assert_eq!(s.last().unwrap().t, end);
        assert_eq!(s.last().unwrap().q, vec![2.0]);
        assert_eq!(s.last().unwrap().qd, vec![0.0]);
    }

    /// Distance from q to the polyline through `pts` (Euclidean, joint space).
    fn off_polyline(q: &[f64], pts: &[Config]) -> f64 {
        pts.windows(2)
            .map(|w| {
                let d: Vec<f64> = w[1].iter().zip(&w[0]).map(|(b, a)| b - a).collect();
                let dd: f64 = d.iter().map(|x| x * x).sum();
                let t = (q
                    .iter()
                    .zip(&w[0])
                    .zip(&d)
                    .map(|((q, a), d)| (q - a) * d)
                    .sum::<f64>()
                    / dd)
                    .clamp(0.0, 1.0);
                q.iter()
                    .zip(&w[0])
                    .zip(&d)
                    .map(|((q, a), d)| (q - a - t * d).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// A right-angle corner, and a "re-check" that refuses every sample farther than 0.01
    /// from the polyline (a corridor of clearance 0.01 around it): the spline through the
    /// three waypoints cuts the corner by far more (about 0.1), so knots go in until every
    /// sample is within the corridor; the result still does not stop at the corner.
    #[test]
    fn smooth_time_hugs_the_polyline_until_the_check_passes() {
        let pts = vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![1.0, 1.0]];
        let names = vec!["a".to_string(), "b".to_string()];
        let l = lim(&[1.0, 1.0], &[2.0, 2.0]);
        let first = time(Knots::new(&pts).spline(), &l, 0.01).unwrap();
        let worst = first
            .grid_trajectory(&names)
            .points
            .iter()
            .map(|q| off_polyline(q, &pts))
            .fold(0.0, f64::max);
        assert!(worst > 0.05, "the plain spline cuts the corner by {worst}");
        let mut calls = 0;
        let mut check = |tr: &crate::trajectory::Trajectory| {
            calls += 1;
            let far = |q: &Vec<f64>| off_polyline(q, &pts) > 0.01;
            Ok((0..tr.points.len() - 1)
                .filter(|&k| far(&tr.points[k]) || far(&tr.points[k + 1]))
                .collect())
        };
        let o = smooth_time(&pts, &names, &l, 0.01, &mut check).unwrap();
        assert!(o.smooth && o.fallback.is_none(), "{:?}", o.fallback);
        assert!(o.inserted > 0 && o.rounds > 1 && o.rounds == calls, "{o:?}");
        let samples = o.timed.grid_trajectory(&names);
        for q in &samples.points {
            assert!(off_polyline(q, &pts) <= 0.01 + 1e-12, "{q:?}");
        }
        let corner = o.timed.at(o.timed.time_at(1.0));
        let speed = corner.qd.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(speed > 0.05, "stopped at the corner: {corner:?}");
        // faster than stopping there: 2 x 1.5 s rest-to-rest
        assert!(o.timed.duration() < 3.0, "{}", o.timed.duration());
    }

    /// A check that never passes: after MAX_ROUNDS the rest-to-rest polyline, with the
    /// reason, and its duration (two 1-rad bang-bang moves at v 1, a 2: 3 s).
    #[test]
    fn smooth_time_falls_back_to_rest_to_rest() {
        let pts = vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![1.0, 1.0]];
        let names = vec!["a".to_string(), "b".to_string()];
        let l = lim(&[1.0, 1.0], &[2.0, 2.0]);
        let mut never = |tr: &crate::trajectory::Trajectory| Ok(vec![tr.points.len() / 2]);
        let o = smooth_time(&pts, &names, &l, 0.01, &mut never).unwrap();
        assert!(!o.smooth);
        assert_eq!(o.rounds, MAX_ROUNDS);
        assert!(o.fallback.as_deref().unwrap().contains("24 rounds"));
        assert!((o.timed.duration() - 3.0).abs() < 0.01);
        let mut gives_up = |_: &crate::trajectory::Trajectory| Err("out of time".to_string());
        let o = smooth_time(&pts, &names, &l, 0.01, &mut gives_up).unwrap();
        assert_eq!(
            (o.smooth, o.fallback.as_deref()),
            (false, Some("out of time"))
        );
    }
}
