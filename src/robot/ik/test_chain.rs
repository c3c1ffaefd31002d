//! Test support for the closed-form solvers: a serial chain written out joint by joint (the
//! independent reference their forward kinematics are checked against) and the checks every
//! round trip applies to the branches it gets back.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// One URDF joint: fixed origin (xyz, rpy) then, if `axis` is set, a
/// rotation by the next joint value about that axis.
pub struct Joint {
    pub xyz: [f64; 3],
    pub rpy: [f64; 3],
    pub axis: Option<[f64; 3]>,
}

pub fn rot(axis: [f64; 3], angle: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::from(axis)), angle)
}

/// Generic serial chain FK with the URDF convention
/// R = Rz(yaw)·Ry(pitch)·Rx(roll).
pub fn chain_fk(chain: &[Joint], q: &[f64]) -> Isometry3<f64> {
    let mut t = Isometry3::identity();
    let mut i = 0;
    for j in chain {
        let [r, pch, y] = j.rpy;
        let origin = Isometry3::from_parts(
            Translation3::new(j.xyz[0], j.xyz[1], j.xyz[2]),
            rot([0.0, 0.0, 1.0], y) * rot([0.0, 1.0, 0.0], pch) * rot([1.0, 0.0, 0.0], r),
        );
        t *= origin;
        if let Some(axis) = j.axis {
            t *= Isometry3::from_parts(Translation3::identity(), rot(axis, q[i]));
            i += 1;
        }
    }
    t
}

/// (translation error in m, rotation angle of the difference in rad).
pub fn pose_err(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    let dq = a.rotation.inverse() * b.rotation;
    let ang = 2.0 * dq.imag().norm().atan2(dq.w.abs());
    ((a.translation.vector - b.translation.vector).norm(), ang)
}

pub fn same_mod_2pi(a: &[f64; 6], b: &[f64; 6], tol: f64) -> bool {
    a.iter()
        .zip(b)
        .all(|(x, y)| crate::math::wrap_pi(x - y).abs() < tol)
}

/// Every branch is finite, wrapped to (-pi, pi] and reaches `target` to 1e-6; one of them is
/// `q` itself (modulo full turns).
pub fn check_branches(
    sols: &[[f64; 6]],
    fk: impl Fn(&[f64; 6]) -> Isometry3<f64>,
    target: &Isometry3<f64>,
    q: &[f64; 6],
) {
    use std::f64::consts::PI;
    assert!(!sols.is_empty() && sols.len() <= 8, "q={q:?}");
    for s in sols {
        assert!(s.iter().all(|v| v.is_finite() && *v > -PI && *v <= PI));
        let (dp, dr) = pose_err(&fk(s), target);
        assert!(dp < 1e-6 && dr < 1e-6, "q={q:?} sol={s:?} dp={dp} dr={dr}");
    }
    assert!(
        sols.iter().any(|s| same_mod_2pi(s, q, 1e-6)),
        "q={q:?} not among {sols:?}"
    );
}
