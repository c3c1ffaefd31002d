//! Test support: a serial chain written out joint by joint, the independent reference the
//! closed-form solvers' forward kinematics are checked against.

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
