//! The robot: a serial chain from a URDF, its forward kinematics and its inverse kinematics.

pub mod fk;
pub mod hulls;
pub mod ik;
pub mod model;
pub mod visual;

pub use hulls::MeshOptions;
pub use ik::IkSolver;
pub use model::{CollisionMesh, Joint, JointKind, Link, Robot};
pub use visual::{Visual, VisualGeometry};
