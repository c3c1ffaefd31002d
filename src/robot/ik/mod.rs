//! Inverse kinematics for the tip link: closed-form solvers for the UR family and for
//! ortho-parallel spherical-wrist arms (OPW, e.g. the ABB IRB 4600), which return every branch,
//! and a general numerical solver for any other chain.
//!
//! A closed-form model has its own base and flange frames. tapom does not trust a URDF to use
//! them: it finds the model's base from the URDF's first two joint axes (the turn about joint 1
//! is tried in eighths), takes the flange-to-tip offset from q = 0, and accepts the model only
//! when it reproduces the URDF's forward kinematics on random configurations to 1e-9. So "auto"
//! picks the closed form for a real UR or ABB description and falls back to numeric IK for
//! anything else, and a named preset that does not fit is an error instead of wrong answers.

pub mod numeric;
pub mod opw;
#[cfg(test)]
mod test_chain;
pub mod ur;

use crate::math::Pose;
use crate::robot::model::{JointKind, Robot};
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use rand::Rng;

/// The closed-form kinematic models tapom knows.
#[derive(Clone, Copy, Debug)]
pub enum Family {
    Ur(ur::UrParams),
    Opw(opw::OpwParams),
}

impl Family {
    fn fk(&self, q: &[f64; 6]) -> Pose {
        match self {
            Family::Ur(p) => ur::fk(p, q),
            Family::Opw(p) => opw::fk(p, q),
        }
    }
    fn ik(&self, t: &Pose) -> Vec<[f64; 6]> {
        match self {
            Family::Ur(p) => ur::ik(p, t),
            Family::Opw(p) => opw::ik(p, t),
        }
    }
    /// Height of the model's base below the foot of joint 2's axis on joint 1's axis.
    fn base_height(&self) -> f64 {
        match self {
            Family::Ur(p) => p.d1,
            Family::Opw(p) => p.c1,
        }
    }
}

/// Every preset, by name.
pub fn presets() -> Vec<(&'static str, Family)> {
    let mut v: Vec<(&'static str, Family)> = ur::UrParams::presets()
        .iter()
        .map(|(n, p)| (*n, Family::Ur(*p)))
        .collect();
    v.extend(
        opw::OpwParams::presets()
            .iter()
            .map(|(n, p)| (*n, Family::Opw(*p))),
    );
    v
}

#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)] // one solver per scene: size does not matter
pub enum SolverKind {
    Numeric,
    Analytic {
        preset: &'static str,
        family: Family,
        /// Robot root -> model base.
        base: Pose,
        /// Model flange -> tip link.
        tool: Pose,
    },
}

#[derive(Clone, Debug)]
pub struct IkSolver {
    pub kind: SolverKind,
    pub numeric: numeric::NumericParams,
    /// Random restarts of the numerical solver per query.
    pub restarts: usize,
    /// Further restarts `solve_accepting` may spend while no solution is accepted.
    pub extra_restarts: usize,
}

impl IkSolver {
    /// `spec`: "auto", "numeric" or a preset name. Errors are plain reasons; the caller adds
    /// the file and field.
    pub fn new(robot: &Robot, spec: &str) -> Result<IkSolver, String> {
        let numeric = IkSolver {
            kind: SolverKind::Numeric,
            numeric: numeric::NumericParams::default(),
            restarts: 12,
            extra_restarts: 36,
        };
        match spec {
            "numeric" => Ok(numeric),
            "auto" => {
                for (name, fam) in presets() {
                    if let Some(kind) = fit(robot, name, fam) {
                        return Ok(IkSolver { kind, ..numeric });
                    }
                }
                Ok(numeric)
            }
            name => {
                let all = presets();
                let Some((n, fam)) = all.iter().find(|(n, _)| *n == name) else {
                    let names: Vec<&str> = all.iter().map(|(n, _)| *n).collect();
                    return Err(format!(
                        "unknown IK solver; use \"auto\", \"numeric\" or one of: {}",
                        names.join(", ")
                    ));
                };
                fit(robot, n, *fam)
                    .map(|kind| IkSolver { kind, ..numeric })
                    .ok_or_else(|| format!("the URDF's kinematics do not match the {name} closed-form model (FK differs); use \"auto\" or \"numeric\""))
            }
        }
    }

    pub fn name(&self) -> String {
        match &self.kind {
            SolverKind::Numeric => "numeric".into(),
            SolverKind::Analytic { preset, family, .. } => match family {
                Family::Ur(_) => format!("closed-form UR ({preset})"),
                Family::Opw(_) => format!("closed-form OPW ({preset})"),
            },
        }
    }

    /// IK for the tip link pose `target` in the robot's root frame. Returns every solution
    /// found within joint limits: all branches for closed-form solvers (each shifted by 2*pi
    /// towards `hint` where the limits allow), or the distinct results of seeded restarts for
    /// the numerical solver (the first restart starts at `hint`).
    pub fn solve<R: Rng>(
        &self,
        robot: &Robot,
        target: &Pose,
        hint: Option<&[f64]>,
        rng: &mut R,
    ) -> Vec<Vec<f64>> {
        self.solve_accepting(robot, target, hint, rng, |_| true)
    }

    /// Like [`IkSolver::solve`], but the numerical solver keeps restarting (up to
    /// [`IkSolver::extra_restarts`] more) until one solution passes `accept` (the caller's
    /// collision check). A redundant arm has a continuum of solutions per pose and a
    /// descent lands on any of them, often one whose links touch; a closed form already
    /// returns every branch, so there it is the same as `solve`. All solutions found are
    /// returned, accepted or not, in the order found: the caller still filters.
    pub fn solve_accepting<R: Rng>(
        &self,
        robot: &Robot,
        target: &Pose,
        hint: Option<&[f64]>,
        rng: &mut R,
        mut accept: impl FnMut(&[f64]) -> bool,
    ) -> Vec<Vec<f64>> {
        let limits = robot.limits();
        let mut out: Vec<Vec<f64>> = Vec::new();
        match &self.kind {
            SolverKind::Analytic {
                family, base, tool, ..
            } => {
                let t = base.inverse() * target * tool.inverse();
                for sol in family.ik(&t) {
                    if let Some(q) = fit_limits(&sol, &limits, hint) {
                        push_distinct(&mut out, q);
                    }
                }
            }
            SolverKind::Numeric => {
                let centres = numeric::limit_centres(robot);
                let base = self.restarts.max(1);
                let mut accepted = false;
                for k in 0..base + self.extra_restarts {
                    // the extra restarts only while nothing is accepted, and only when the
                    // pose is reachable at all (an unreachable one does not cost them)
                    if k >= base && (accepted || out.is_empty()) {
                        break;
                    }
                    // the hint's descent pulls towards the hint (the nearest solution to it
                    // for a redundant arm); random ones towards the middle of the limits
                    let (seed, rest): (Vec<f64>, &[f64]) = match (k, hint) {
                        (0, Some(h)) => (h.to_vec(), h),
                        _ => (
                            limits
                                .iter()
                                .map(|&(lo, hi)| rng.random_range(lo..=hi))
                                .collect(),
                            &centres,
                        ),
                    };
                    if let Some(q) =
                        numeric::solve_towards(robot, target, &seed, rest, &self.numeric)
                    {
                        // the same configuration up to full turns: report it once, nearest the hint
                        let q = shift_turns(robot, &q, &limits, hint);
                        accepted |= accept(&q);
                        push_distinct(&mut out, q);
                    }
                }
            }
        }
        out
    }
}

fn push_distinct(out: &mut Vec<Vec<f64>>, q: Vec<f64>) {
    let same = |a: &Vec<f64>| a.iter().zip(&q).all(|(x, y)| (x - y).abs() < 1e-6);
    if !out.iter().any(same) {
        out.push(q);
    }
}

/// Moves each revolute joint by whole turns, within its limits, as close as possible to the
/// hint (or to 0).
fn shift_turns(robot: &Robot, q: &[f64], limits: &[(f64, f64)], hint: Option<&[f64]>) -> Vec<f64> {
    let tau = std::f64::consts::TAU;
    q.iter()
        .enumerate()
        .map(|(i, &v)| {
            if robot.joints[robot.active[i]].kind == JointKind::Prismatic {
                return v;
            }
            let want = hint.map(|h| h[i]).unwrap_or(0.0);
            let (lo, hi) = limits[i];
            (-3..=3)
                .map(|k| v + k as f64 * tau)
                .filter(|x| *x >= lo - 1e-12 && *x <= hi + 1e-12)
                .min_by(|a, b| {
                    (a - want)
                        .abs()
                        .partial_cmp(&(b - want).abs())
                        .unwrap_or(std::cmp::Ordering::Equal)
                })
                .unwrap_or(v)
        })
        .collect()
}

/// Shifts each joint of a wrapped solution by multiples of 2*pi into the limits, nearest to
/// the hint (or to 0); `None` when a joint cannot be placed within its limits.
fn fit_limits(sol: &[f64; 6], limits: &[(f64, f64)], hint: Option<&[f64]>) -> Option<Vec<f64>> {
    let tau = std::f64::consts::TAU;
    let mut q = Vec::with_capacity(6);
    for i in 0..6 {
        let (lo, hi) = limits[i];
        let want = hint.map(|h| h[i]).unwrap_or(0.0);
        let mut best: Option<f64> = None;
        for k in -3..=3 {
            let v = sol[i] + k as f64 * tau;
            if v >= lo - 1e-9
                && v <= hi + 1e-9
                && best.is_none_or(|b| (v - want).abs() < (b - want).abs())
            {
                best = Some(v.clamp(lo, hi));
            }
        }
        q.push(best?);
    }
    Some(q)
}

/// Uniform in [lo, hi] narrowed to [-3.1, 3.1] when that leaves a range (wide joints are
/// periodic anyway); the full range otherwise.
fn sample_in<R: Rng>(rng: &mut R, lo: f64, hi: f64) -> f64 {
    let (a, b) = (lo.max(-3.1), hi.min(3.1));
    if a < b {
        rng.random_range(a..=b)
    } else if lo < hi {
        rng.random_range(lo..=hi)
    } else {
        lo
    }
}

/// Tries to express the robot's root->tip kinematics as `base * family(q) * tool`.
fn fit(robot: &Robot, preset: &'static str, family: Family) -> Option<SolverKind> {
    if robot.dof() != 6 {
        return None;
    }
    let chain: Vec<usize> = robot.chain_to(robot.tip);
    if chain
        .iter()
        .any(|&j| robot.joints[j].kind == JointKind::Prismatic)
    {
        return None;
    }
    let zero = [0.0; 6];
    let frames = robot.fk_all(&zero);
    let axis_line = |k: usize| -> (Vector3<f64>, Vector3<f64>) {
        let j = &robot.joints[robot.active[k]];
        let f = frames[j.parent] * j.origin;
        (f.translation.vector, f.rotation * j.axis.into_inner())
    };
    let (o1, a1) = axis_line(0);
    let (o2, a2) = axis_line(1);
    // foot on axis 1 of the common perpendicular with axis 2
    let w = o1 - o2;
    let b = a1.dot(&a2);
    let denom = 1.0 - b * b;
    if denom < 1e-9 {
        return None; // joints 1 and 2 parallel: neither family
    }
    let s = (b * a2.dot(&w) - a1.dot(&w)) / denom;
    let foot = o1 + a1 * s;
    let origin = foot - a1 * family.base_height();
    // an x direction perpendicular to a1: toward joint 2's origin, or any perpendicular
    let mut x = (o2 - foot) - a1 * a1.dot(&(o2 - foot));
    if x.norm() < 1e-9 {
        x = a1.cross(&Vector3::x());
        if x.norm() < 1e-9 {
            x = a1.cross(&Vector3::y());
        }
    }
    let x = x.normalize();
    let align = UnitQuaternion::from_basis_unchecked(&[x, a1.cross(&x), a1]);
    let mut rng = rand_pcg::Pcg64::new(0xcafe_f00d_d15e_a5e5, 0x0a02_bdbf_7bb3_c0a7);
    let limits = robot.limits();
    let tests: Vec<Vec<f64>> = (0..24)
        .map(|_| {
            limits
                .iter()
                .map(|&(lo, hi)| sample_in(&mut rng, lo, hi))
                .collect()
        })
        .collect();
    for k in 0..8 {
        let spin = UnitQuaternion::from_axis_angle(
            &Unit::new_unchecked(Vector3::z()),
            k as f64 * std::f64::consts::FRAC_PI_4,
        );
        let base = Isometry3::from_parts(Translation3::from(origin), align * spin);
        let tool = (base * family.fk(&zero)).inverse() * frames[robot.tip];
        let ok = tests.iter().all(|q| {
            let qa = [q[0], q[1], q[2], q[3], q[4], q[5]];
            let (dp, dr) =
                crate::math::pose_error(&(base * family.fk(&qa) * tool), &robot.fk_tip(q));
            dp < 1e-9 && dr < 1e-9
        });
        if ok {
            return Some(SolverKind::Analytic {
                preset,
                family,
                base,
                tool,
            });
        }
    }
    None
}
