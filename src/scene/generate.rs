//! Generated scenes for tests and benchmarks: a planar grid wall and a 3-D scaffold, with the
//! bundled UR5e and a rod, so topology scaling can be measured on thousands of parts.

use super::file::{
    ObjectSpec, ObstacleSpec, PartSpec, PoseSpec, QuerySpec, RobotSpec, SceneFile, FORMAT_VERSION,
};
use crate::params::PlannerParams;
use std::path::PathBuf;

fn bx(name: String, size: [f64; 3], xyz: [f64; 3]) -> PartSpec {
    PartSpec {
        name: Some(name),
        shape: "box".into(),
        size: Some(size),
        radius: None,
        length: None,
        xyz,
        rpy: [0.0; 3],
    }
}

fn base(name: &str, urdf: PathBuf, obstacles: Vec<ObstacleSpec>) -> SceneFile {
    SceneFile {
        version: FORMAT_VERSION,
        name: name.into(),
        description: String::new(),
        robot: RobotSpec {
            urdf,
            base: PoseSpec::default(),
            tip: "tool0".into(),
            ik: "auto".into(),
            ignore_pairs: vec![],
            ignore_file: None,
            srdf: None,
            object_ignore: vec![],
            decompose: vec![],
            max_hull_vertices: None,
            locked_joints: Default::default(),
        },
        object: ObjectSpec {
            shape: "box".into(),
            size: Some([0.6, 0.04, 0.04]),
            radius: None,
            length: None,
            grasp: PoseSpec {
                xyz: [0.25, 0.0, 0.05],
                rpy: [0.0; 3],
            },
        },
        obstacles,
        query: QuerySpec {
            start: vec![
                0.0811,
                -2.2468,
                1.9743,
                -1.2983,
                -std::f64::consts::FRAC_PI_2,
                -3.0605,
            ],
            goal: vec![
                -0.3488,
                -1.8673,
                1.7891,
                -1.4926,
                -std::f64::consts::FRAC_PI_2,
                -1.9196,
            ],
        },
        planner: PlannerParams::default(),
    }
}

/// A wall in the plane x = `x` of `cols` x `rows` square windows (opening `cell`, bars `t`):
/// one rail per row boundary along y, posts between rails. Exactly `cols * rows` channels.
pub fn grid_wall(urdf: PathBuf, cols: usize, rows: usize, cell: f64, t: f64, x: f64) -> SceneFile {
    let pitch = cell + t;
    let (y0, z0) = (-0.5 * cell - 0.5 * t, 0.2);
    let mut parts = Vec::new();
    let width = cols as f64 * pitch + t;
    for r in 0..=rows {
        parts.push(bx(
            format!("rail_{r}"),
            [t, width, t],
            [x, y0 + 0.5 * cols as f64 * pitch, z0 + r as f64 * pitch],
        ));
    }
    for r in 0..rows {
        for c in 0..=cols {
            parts.push(bx(
                format!("post_{r}_{c}"),
                [t, t, cell],
                [x, y0 + c as f64 * pitch, z0 + (r as f64 + 0.5) * pitch],
            ));
        }
    }
    base(
        "grid_wall",
        urdf,
        vec![ObstacleSpec {
            name: "wall".into(),
            mesh: None,
            parts,
        }],
    )
}

/// A scaffold of `n.0 x n.1 x n.2` bays (`bay` metres): a coupler cube of side `t` at every
/// lattice node and one tube (section 0.8 t, so tubes meet only couplers, not each other) per
/// lattice edge, placed beyond the robot (x from 1.5 m) so start and goal stay valid. Every
/// bay face is an 8-loop of 4 couplers and 4 tubes.
pub fn scaffold(urdf: PathBuf, n: (usize, usize, usize), bay: f64, t: f64) -> SceneFile {
    let origin = [1.5, -0.5 * n.1 as f64 * bay, 0.0];
    let at = |i: usize, j: usize, k: usize| {
        [
            origin[0] + i as f64 * bay,
            origin[1] + j as f64 * bay,
            origin[2] + k as f64 * bay,
        ]
    };
    let mut parts = Vec::new();
    let len = bay - t;
    let w = 0.8 * t;
    for i in 0..=n.0 {
        for j in 0..=n.1 {
            for k in 0..=n.2 {
                let p = at(i, j, k);
                parts.push(bx(format!("node_{i}_{j}_{k}"), [t, t, t], p));
                if i < n.0 {
                    parts.push(bx(
                        format!("ledger_{i}_{j}_{k}"),
                        [len, w, w],
                        [p[0] + 0.5 * bay, p[1], p[2]],
                    ));
                }
                if j < n.1 {
                    parts.push(bx(
                        format!("transom_{i}_{j}_{k}"),
                        [w, len, w],
                        [p[0], p[1] + 0.5 * bay, p[2]],
                    ));
                }
                if k < n.2 {
                    parts.push(bx(
                        format!("standard_{i}_{j}_{k}"),
                        [w, w, len],
                        [p[0], p[1], p[2] + 0.5 * bay],
                    ));
                }
            }
        }
    }
    base(
        "scaffold",
        urdf,
        vec![ObstacleSpec {
            name: "scaffold".into(),
            mesh: None,
            parts,
        }],
    )
}
