//! Collision checking: robot links, the grasped object and the segmented obstacles (parry3d).

pub mod checker;
pub mod model;

pub use checker::{Checker, CounterSnapshot, MotionCheck, StateStatus, Who};
pub use model::{Body, CollisionModel, ModelSpec, ObstacleShape};
