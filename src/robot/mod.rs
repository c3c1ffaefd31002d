//! The robot: a serial chain from a URDF, its forward kinematics and its inverse kinematics.

pub mod fk;
pub mod ik;
pub mod model;

pub use ik::IkSolver;
pub use model::{CollisionMesh, Joint, JointKind, Link, Robot};
