//! Scenes: the robot, the grasped elongated object, the segmented obstacles and the query.

pub mod edit;
pub mod file;
pub mod generate;
pub mod ignore;
pub mod load;

pub use file::{SceneFile, FORMAT_VERSION};

use crate::collision::{Checker, CollisionModel, ModelSpec};
use crate::geometry::Primitive;
use crate::math::Pose;
use crate::params::PlannerParams;
use crate::robot::{IkSolver, Robot};
use std::path::PathBuf;

/// The scene files (`*.toml`) in a folder, sorted by name: the bundled set for benchmarks.
pub fn scene_files(dir: &std::path::Path) -> Vec<PathBuf> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .collect()
        })
        .unwrap_or_default();
    paths.sort();
    paths
}

/// A sub-obstacle o_ij: one primitive of a parent obstacle O_i.
#[derive(Clone, Debug)]
pub struct Part {
    /// `obstacle/part` (the part's index when it has no name).
    pub name: String,
    /// Index of the parent obstacle.
    pub obstacle: usize,
    pub primitive: Primitive,
    /// Pose in the world.
    pub pose: Pose,
}

#[derive(Clone, Debug)]
pub struct Obstacle {
    pub name: String,
    pub mesh: Option<PathBuf>,
    /// Indices into [`Scene::parts`].
    pub parts: Vec<usize>,
}

/// The grasped elongated object. Its long axis is local x.
#[derive(Clone, Debug)]
pub struct Object {
    /// In the object frame (a cylinder's axis is already turned onto x).
    pub primitive: Primitive,
    /// Primitive frame in the object frame (identity for a box, Ry(pi/2) for a cylinder).
    pub shape_offset: Pose,
    /// Object frame in the tip-link frame.
    pub grasp: Pose,
    /// Length along the long axis.
    pub length: f64,
    /// Half extents of the cross-section (y, z); equal for a cylinder.
    pub half_width: [f64; 2],
}

impl Object {
    /// Smallest half-width of the cross-section: the radius that must fit through a passage.
    pub fn min_half_width(&self) -> f64 {
        self.half_width[0].min(self.half_width[1])
    }
}

/// A loaded, validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    pub path: PathBuf,
    pub file: SceneFile,
    pub robot: Robot,
    pub ik: IkSolver,
    /// Robot root link in the world.
    pub base: Pose,
    pub object: Object,
    pub obstacles: Vec<Obstacle>,
    pub parts: Vec<Part>,
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
    pub params: PlannerParams,
    /// Extra ignored link pairs (by link index).
    pub ignore_pairs: Vec<(usize, usize)>,
    pub object_ignore: Vec<usize>,
}

impl Scene {
    /// The collision checker for this scene (robot, object, every part).
    pub fn checker(&self) -> Checker {
        let spec = ModelSpec {
            robot: &self.robot,
            base: self.base,
            object: Some((
                &self.object.primitive,
                self.object.grasp * self.object.shape_offset,
            )),
            ignore_pairs: &self.ignore_pairs,
            object_ignore: &self.object_ignore,
            obstacles: self
                .parts
                .iter()
                .map(|p| (p.name.clone(), p.pose, p.primitive.clone()))
                .collect(),
        };
        Checker::new(
            self.robot.clone(),
            CollisionModel::new(spec),
            self.object.grasp,
        )
    }

    /// World pose of the tip link at `q`.
    pub fn tip_pose(&self, q: &[f64]) -> Pose {
        self.base * self.robot.fk_tip(q)
    }

    /// World pose of the object frame at `q`.
    pub fn object_pose(&self, q: &[f64]) -> Pose {
        self.tip_pose(q) * self.object.grasp
    }

    /// Tip-link pose (robot root frame) that puts the object at `object_world`: the target
    /// to hand to IK.
    pub fn tip_target_for_object(&self, object_world: &Pose) -> Pose {
        self.base.inverse() * object_world * self.object.grasp.inverse()
    }
}
