//! Small pose helpers shared by kinematics, collision and the scene loader.
//!
//! Kinematics runs in f64 (nalgebra) because IK round trips are checked to 1e-6; collision
//! runs in f32 (parry3d's glam types) because that is what the checker is fast in.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

pub type Pose = Isometry3<f64>;

/// URDF `rpy`: R = Rz(yaw) * Ry(pitch) * Rx(roll) (fixed-axis roll, then pitch, then yaw).
pub fn rpy(rpy: [f64; 3]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2])
}

/// Pose from URDF-style `xyz` and `rpy`.
pub fn pose(xyz: [f64; 3], r: [f64; 3]) -> Pose {
    Isometry3::from_parts(Translation3::new(xyz[0], xyz[1], xyz[2]), rpy(r))
}

/// The f32 pose parry3d works in.
pub fn to_parry(p: &Pose) -> parry3d::math::Pose {
    let t = p.translation.vector;
    let q = p.rotation.into_inner();
    parry3d::math::Pose::from_parts(
        glam::Vec3::new(t.x as f32, t.y as f32, t.z as f32),
        glam::Quat::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

/// Position error and rotation angle (radians) between two poses.
pub fn pose_error(a: &Pose, b: &Pose) -> (f64, f64) {
    let dp = (a.translation.vector - b.translation.vector).norm();
    let dr = a.rotation.angle_to(&b.rotation);
    (dp, dr)
}

pub fn vec3(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// Wrap an angle to (-pi, pi].
pub fn wrap_pi(a: f64) -> f64 {
    let y = a.rem_euclid(std::f64::consts::TAU);
    if y > std::f64::consts::PI {
        y - std::f64::consts::TAU
    } else {
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn rpy_is_urdf_convention() {
        // R = Rz(yaw) Ry(pitch) Rx(roll): rotating x by yaw = pi/2 gives y.
        let r = rpy([0.0, 0.0, FRAC_PI_2]);
        let x = r * Vector3::x();
        assert!((x - Vector3::y()).norm() < 1e-12);
        // roll then yaw: z stays z under roll about x? No: roll pi/2 maps y to z.
        let r = rpy([FRAC_PI_2, 0.0, FRAC_PI_2]);
        // Rx(pi/2) y = z, then Rz(pi/2) z = z.
        assert!((r * Vector3::y() - Vector3::z()).norm() < 1e-12);
        // Rx(pi/2) z = -y, then Rz(pi/2) (-y) = x.
        assert!((r * Vector3::z() - Vector3::x()).norm() < 1e-12);
    }

    #[test]
    fn wrap() {
        assert!((wrap_pi(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_pi(-0.5) + 0.5).abs() < 1e-15);
        assert!((wrap_pi(7.0) - (7.0 - std::f64::consts::TAU)).abs() < 1e-12);
    }
}
