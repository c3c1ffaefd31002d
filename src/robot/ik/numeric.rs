//! General numerical IK for any chain: damped least squares (Levenberg-Marquardt on the 6-D
//! pose error) with joint limits, restarted from seeded random configurations. This is the
//! fallback for arms that match no closed-form family, and the reference the closed-form
//! solvers are tested against.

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
}

impl Default for NumericParams {
    fn default() -> Self {
        NumericParams {
            max_iters: 150,
            tolerance: 1e-10,
            max_step: 0.4,
        }
    }
}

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

/// One damped-least-squares descent from `seed` towards the tip pose `target` (root frame).
pub fn solve_from(
    robot: &Robot,
    target: &Pose,
    seed: &[f64],
    p: &NumericParams,
) -> Option<Vec<f64>> {
    let n = robot.dof();
    let mut q = seed.to_vec();
    clamp_to_limits(robot, &mut q);
    let mut frames = Vec::with_capacity(robot.links.len());
    robot.fk_into(&q, &mut frames);
    let mut err = pose_err(target, &frames[robot.tip]);
    let mut cost = err.norm_squared();
    let mut lambda = 1e-2;
    let mut trial = q.clone();
    for _ in 0..p.max_iters {
        let (ep, er) = (err.fixed_rows::<3>(0).norm(), err.fixed_rows::<3>(3).norm());
        if ep < p.tolerance && er < p.tolerance {
            return Some(q);
        }
        let jac = jacobian(robot, &frames);
        let jt = jac.transpose();
        let mut a = &jac * &jt;
        for k in 0..6 {
            a[(k, k)] += lambda * lambda;
        }
        let e = DVector::from_column_slice(err.as_slice());
        let Some(y) = a.lu().solve(&e) else {
            lambda *= 10.0;
            continue;
        };
        let mut dq = jt * y;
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
            lambda = (lambda * 5.0).min(1e3);
            if lambda >= 1e3 {
                return None; // stuck at a limit or a local minimum: let the caller restart
            }
        }
    }
    let (ep, er) = (err.fixed_rows::<3>(0).norm(), err.fixed_rows::<3>(3).norm());
    (ep < p.tolerance.max(1e-9) && er < p.tolerance.max(1e-9)).then_some(q)
}
