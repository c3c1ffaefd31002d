//! General numerical IK for any chain: damped least squares (Levenberg-Marquardt on the 6-D
//! pose error) with joint limits, restarted from seeded random configurations. This is the
//! fallback for arms that match no closed-form family (every 7-DOF arm), and the reference
//! the closed-form solvers are tested against.
//!
//! Redundant arms (more than six joints) have a continuum of solutions per pose, so two
//! things matter beyond plain DLS:
//!
//! - **Null-space motion.** While the pose error is still large, each step also moves the
//!   joints, inside the Jacobian's null space, towards a rest configuration (the hint, or the
//!   middle of the limits for a random restart). That keeps the descent away from the limits,
//!   where clamping would stall it, and lands near the hint when there is one. It is switched
//!   off for the last digits (pose error under [`NULL_SPACE_UNTIL`]) so the pure Gauss-Newton
//!   steps converge quadratically to the tolerance.
//! - **Limits as an active set.** A joint sitting on a limit whose step points out of the range
//!   is taken out of the Jacobian for that step, and the step is solved again with the other
//!   joints, instead of being clamped to no motion (the clamp would leave the error where it
//!   was and the damping would grow until the descent gives up).

use crate::math::Pose;
use crate::robot::model::{JointKind, Robot};
use nalgebra::{DMatrix, DVector, Vector3, Vector6};

#[derive(Clone, Copy, Debug)]
pub struct NumericParams {
    pub max_iters: usize,
    /// Converged when position error (m) and rotation error (rad) are both below.
    pub tolerance: f64,
    /// Largest change of a joint in one iteration (rad or m).
    pub max_step: f64,
    /// Gain of the null-space pull towards the rest configuration (per iteration, as a
    /// fraction of the distance to it).
    pub null_gain: f64,
}

impl Default for NumericParams {
    fn default() -> Self {
        NumericParams {
            max_iters: 150,
            tolerance: 1e-10,
            max_step: 0.4,
            null_gain: 0.2,
        }
    }
}

/// Pose error (m + rad, as one norm) under which the null-space pull stops: from here on
/// the steps only close the pose error.
pub const NULL_SPACE_UNTIL: f64 = 1e-3;

fn pose_err(target: &Pose, cur: &Pose) -> Vector6<f64> {
    let ep = target.translation.vector - cur.translation.vector;
    let er = (target.rotation * cur.rotation.inverse()).scaled_axis();
    Vector6::new(ep.x, ep.y, ep.z, er.x, er.y, er.z)
}

/// Geometric Jacobian of the tip (linear velocity rows first) in the root frame.
fn jacobian(robot: &Robot, frames: &[Pose]) -> DMatrix<f64> {
    let n = robot.dof();
    let mut jac = DMatrix::zeros(6, n);
    let tip = frames[robot.tip].translation.vector;
    let chain = robot.chain_to(robot.tip);
    for j in chain {
        let Some(i) = robot.joint_dof[j] else {
            continue;
        };
        let joint = &robot.joints[j];
        let frame = frames[joint.parent] * joint.origin;
        let axis: Vector3<f64> = frame.rotation * joint.axis.into_inner();
        match joint.kind {
            JointKind::Prismatic => {
                jac.fixed_view_mut::<3, 1>(0, i).copy_from(&axis);
            }
            _ => {
                let lin = axis.cross(&(tip - frame.translation.vector));
                jac.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
                jac.fixed_view_mut::<3, 1>(3, i).copy_from(&axis);
            }
        }
    }
    jac
}

fn clamp_to_limits(robot: &Robot, q: &mut [f64]) {
    for (i, &j) in robot.active.iter().enumerate() {
        let joint = &robot.joints[j];
        if joint.kind == JointKind::Continuous {
            q[i] = crate::math::wrap_pi(q[i]);
        } else {
            q[i] = q[i].clamp(joint.limits.0, joint.limits.1);
        }
    }
}

/// The middle of every joint's range: the rest configuration of a random restart.
pub fn limit_centres(robot: &Robot) -> Vec<f64> {
    robot
        .limits()
        .iter()
        .map(|&(lo, hi)| 0.5 * (lo + hi))
        .collect()
}

/// One damped-least-squares descent from `seed` towards the tip pose `target` (root frame),
/// with the null-space pull towards `seed` itself (for a 6-DOF arm the null space is empty
/// away from singularities, so this is plain DLS).
pub fn solve_from(
    robot: &Robot,
    target: &Pose,
    seed: &[f64],
    p: &NumericParams,
) -> Option<Vec<f64>> {
    solve_towards(robot, target, seed, seed, p)
}

/// One descent from `seed` whose null-space motion pulls towards `rest`.
pub fn solve_towards(
    robot: &Robot,
    target: &Pose,
    seed: &[f64],
    rest: &[f64],
    p: &NumericParams,
) -> Option<Vec<f64>> {
    let n = robot.dof();
    let limits = robot.limits();
    let continuous: Vec<bool> = robot
        .active
        .iter()
        .map(|&j| robot.joints[j].kind == JointKind::Continuous)
        .collect();
    let mut q = seed.to_vec();
    clamp_to_limits(robot, &mut q);
    let mut frames = Vec::with_capacity(robot.links.len());
    robot.fk_into(&q, &mut frames);
    let mut err = pose_err(target, &frames[robot.tip]);
    let mut cost = err.norm_squared();
    let mut lambda = 1e-2;
    let mut trial = q.clone();
    // the pull is dropped for good once a step with it is rejected: it then fights the task
    let mut pull = n > 6 && p.null_gain > 0.0;
    for _ in 0..p.max_iters {
        let (ep, er) = (err.fixed_rows::<3>(0).norm(), err.fixed_rows::<3>(3).norm());
        if ep < p.tolerance && er < p.tolerance {
            return Some(q);
        }
        let full = jacobian(robot, &frames);
        let e = DVector::from_column_slice(err.as_slice());
        let use_pull = pull && ep + er > NULL_SPACE_UNTIL;
        // joints on a limit whose step leaves the range are frozen and the step solved again
        let mut frozen = vec![false; n];
        let mut dq = DVector::zeros(n);
        let mut solved = false;
        for _ in 0..=n {
            let mut jac = full.clone();
            for (i, f) in frozen.iter().enumerate() {
                if *f {
                    jac.column_mut(i).fill(0.0);
                }
            }
            let jt = jac.transpose();
            let mut a = &jac * &jt;
            for k in 0..6 {
                a[(k, k)] += lambda * lambda;
            }
            let lu = a.lu();
            let Some(y) = lu.solve(&e) else { break };
            dq = &jt * y;
            if use_pull {
                // (I - J+ J) z with J+ = J^T (J J^T + l^2 I)^-1
                let z = DVector::from_iterator(
                    n,
                    (0..n).map(|i| {
                        if frozen[i] {
                            0.0
                        } else {
                            p.null_gain * (rest[i] - q[i])
                        }
                    }),
                );
                if let Some(w) = lu.solve(&(&jac * &z)) {
                    dq += z - &jt * w;
                }
            }
            solved = true;
            let mut again = false;
            for i in 0..n {
                if frozen[i] || continuous[i] {
                    continue;
                }
                let (lo, hi) = limits[i];
                if (q[i] <= lo + 1e-12 && dq[i] < 0.0) || (q[i] >= hi - 1e-12 && dq[i] > 0.0) {
                    frozen[i] = true;
                    again = true;
                }
            }
            if !again {
                break;
            }
            solved = false;
        }
        if !solved {
            lambda *= 10.0;
            if lambda >= 1e3 {
                return None;
            }
            continue;
        }
        let m = dq.amax();
        if m > p.max_step {
            dq *= p.max_step / m;
        }
        for i in 0..n {
            trial[i] = q[i] + dq[i];
        }
        clamp_to_limits(robot, &mut trial);
        robot.fk_into(&trial, &mut frames);
        let new_err = pose_err(target, &frames[robot.tip]);
        let new_cost = new_err.norm_squared();
        if new_cost < cost {
            q.copy_from_slice(&trial);
            err = new_err;
            cost = new_cost;
            lambda = (lambda * 0.3).max(1e-9);
        } else {
            robot.fk_into(&q, &mut frames);
            if use_pull {
                pull = false; // try the same point without the pull before damping more
                continue;
            }
            lambda = (lambda * 5.0).min(1e3);
            if lambda >= 1e3 {
                return None; // stuck at a limit or a local minimum: let the caller restart
            }
        }
    }
    let (ep, er) = (err.fixed_rows::<3>(0).norm(), err.fixed_rows::<3>(3).norm());
    (ep < p.tolerance.max(1e-9) && er < p.tolerance.max(1e-9)).then_some(q)
}
