//! tapom: task-space topology-guided motion planning for robot arms that carry elongated
//! objects through narrow passages (Li et al., "TAPOM").
//!
//! The core (this library without features) holds the scene model, the robot's kinematics,
//! collision checking and, in later modules, the topology analysis and the planners. It
//! never depends on GUI or recording crates: those consume the core's events.
//!
//! ```
//! use tapom::{Scene, topology};
//! use tapom::events::NullObserver;
//!
//! let scene = Scene::load(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/window.toml")).unwrap();
//! let checker = scene.checker();
//! assert!(checker.is_valid(&scene.start) && checker.is_valid(&scene.goal));
//! let topo = topology::analyze(&scene, &checker, &scene.params, 0, &mut NullObserver);
//! assert_eq!(topo.channels.len(), 1); // the window's opening
//! assert!((topo.channels[0].area - 0.18).abs() < 1e-6);
//! ```

pub mod bench;
pub mod cache;
pub mod collision;
pub mod draw;
pub mod error;
pub mod events;
pub mod geometry;
pub mod math;
pub mod mesh;
pub mod params;
pub mod planning;
#[cfg(feature = "rerun")]
pub mod record;
pub mod robot;
pub mod scene;
pub mod segment;
pub mod topology;
pub mod trace;
pub mod trajectory;
#[cfg(feature = "viewer")]
pub mod viewer;
pub mod xml;

pub use error::{Error, Result};
pub use scene::Scene;
