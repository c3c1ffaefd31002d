//! Collision checking: robot links, the grasped object and the segmented obstacles (parry3d).

pub mod checker;
pub mod compiled;
pub mod hull;
pub mod kept;
pub mod kernels;
pub mod kinematics;
pub mod matrix;
pub mod model;
pub mod motion_bounds;
pub mod narrow;
pub mod obstacles;
pub mod prune;
pub mod reference;
pub mod samples;
pub mod spheres;

pub use checker::{Checker, CounterSnapshot, MotionCheck, StateStatus, Who};
pub use compiled::{Straight, Sweep};
pub use model::{Body, CollisionModel, ModelSpec, ObstacleShape};

/// A random pose for the kernels' unit tests (`narrow`, `hull`): a uniform axis, an angle in
/// (-3, 3) rad, the position in the cube of half-side `reach` m.
#[cfg(test)]
pub(crate) fn random_pose(rng: &mut impl rand::Rng, reach: f32) -> parry3d::math::Pose {
    let axis = glam::Vec3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    )
    .normalize_or(glam::Vec3::Z);
    parry3d::math::Pose::from_parts(
        glam::Vec3::new(
            rng.random_range(-reach..reach),
            rng.random_range(-reach..reach),
            rng.random_range(-reach..reach),
        ),
        glam::Quat::from_axis_angle(axis, rng.random_range(-3.0..3.0)),
    )
}
