//! Collision checking: robot links, the grasped object and the segmented obstacles (parry3d).

pub mod checker;
pub mod compiled;
pub mod hull;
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
pub use model::{Body, CollisionModel, ModelSpec, ObstacleShape};
