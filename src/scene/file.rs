//! The scene file as written on disk (`scenes/*.toml`). This is the serde model only; the
//! checks that turn it into a usable [`crate::scene::Scene`] live in `load.rs`.
//!
//! Every table denies unknown keys, so a misspelt field is an error that names it instead of
//! a silently ignored line. `version` makes the format forward-compatible: a file from a
//! newer tapom is refused with a clear message instead of being half-understood.

use crate::params::PlannerParams;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The scene format version this build reads and writes.
pub const FORMAT_VERSION: u32 = 1;

fn default_version() -> u32 {
    FORMAT_VERSION
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    #[serde(default = "default_version")]
    pub version: u32,
    pub name: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    pub robot: RobotSpec,
    pub object: ObjectSpec,
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
    pub query: QuerySpec,
    #[serde(default)]
    pub planner: PlannerParams,
}

/// A pose as URDF writes it: translation and roll-pitch-yaw.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    #[serde(default)]
    pub xyz: [f64; 3],
    #[serde(default)]
    pub rpy: [f64; 3],
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Path to the URDF, relative to the scene file, or a ROS `package://pkg/rest` URL found
    /// through ROS_PACKAGE_PATH the way the URDF's own meshes are (so a scene can name a
    /// description installed by a package manager, e.g. example-robot-data's Panda).
    pub urdf: PathBuf,
    /// Robot root link in the world.
    #[serde(default)]
    pub base: PoseSpec,
    /// Link the object is attached to.
    pub tip: String,
    /// IK solver: "auto" (closed form when the arm matches a known family, else numeric),
    /// "numeric", or a closed-form preset name ("ur5e", "irb4600_60_205", ...).
    #[serde(default = "default_ik")]
    pub ik: String,
    /// Extra link pairs never checked for self-collision (adjacent links always are skipped).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub ignore_pairs: Vec<[String; 2]>,
    /// A TOML file of disabled pairs (`[[disable]]` entries as `tapom robot` writes them, or
    /// `pairs = [[a, b], ...]`), relative to the scene. Defaults to `<urdf stem>.ignore.toml`
    /// next to the URDF when that exists.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ignore_file: Option<PathBuf>,
    /// A MoveIt SRDF, relative to the scene: its `disable_collisions` pairs are skipped too.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub srdf: Option<PathBuf>,
    /// Links the grasped object may touch (besides the rigid group of the tip link).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub object_ignore: Vec<String>,
    /// Links whose single concave collision mesh is cut into convex pieces (VHACD, cached
    /// next to the mesh); `["*"]` for every link.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub decompose: Vec<String>,
    /// Most vertices a collision hull keeps (default 64); bigger hulls are replaced by a
    /// containing polytope of their own supporting planes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_hull_vertices: Option<usize>,
    /// Movable joints held at a value (joint name -> rad or m): each becomes a fixed joint.
    /// A gripper's fingers that branch off the arm must be locked for the arm to be one chain.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub locked_joints: std::collections::BTreeMap<String, f64>,
}

fn default_ik() -> String {
    "auto".into()
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// "box" or "cylinder"; the long axis is local x.
    pub shape: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    /// Object frame in the tip frame.
    #[serde(default)]
    pub grasp: PoseSpec,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    pub name: String,
    /// Raw mesh (OBJ/STL) the parts approximate; shown by the viewer, not used for collision.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<PathBuf>,
    #[serde(default)]
    pub parts: Vec<PartSpec>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// "box" (size), "cylinder" (radius, length; axis local z) or "sphere" (radius).
    pub shape: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    #[serde(default)]
    pub xyz: [f64; 3],
    #[serde(default)]
    pub rpy: [f64; 3],
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuerySpec {
    /// One value per actuated joint, URDF order.
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
}
