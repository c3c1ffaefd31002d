//! The collision model of a scene: robot bodies (one per link with geometry, plus the grasped
//! object), the obstacle parts under a BVH, the self-collision pairs to test, and the motion
//! bounds the certified edge check needs.

use crate::geometry::Primitive;
use crate::math::Pose;
use crate::robot::{JointKind, Robot};
use parry3d::bounding_volume::Aabb;
use parry3d::partitioning::{Bvh, BvhBuildStrategy};
use parry3d::shape::SharedShape;

/// One parry shape of a body, placed in the body's link frame.
#[derive(Clone)]
pub struct BodyShape {
    pub local: parry3d::math::Pose,
    pub shape: SharedShape,
}

/// Something that moves with the robot: a link, or the grasped object.
#[derive(Clone)]
pub struct Body {
    pub name: String,
    /// Link whose frame the shapes are in (the tip link for the object).
    pub link: usize,
    /// Extra fixed offset from the link frame (the grasp, for the object).
    pub offset: Pose,
    pub shapes: Vec<BodyShape>,
    pub is_object: bool,
    /// For each active joint: bound (m per rad, or m per m) on how far any point of this body
    /// moves per unit motion of that joint, valid in every configuration.
    pub motion_bound: Vec<f64>,
}

/// A sub-obstacle as the checker sees it.
#[derive(Clone)]
pub struct ObstacleShape {
    /// `obstacle/part`.
    pub name: String,
    pub pose: parry3d::math::Pose,
    pub shape: SharedShape,
}

#[derive(Clone)]
pub struct CollisionModel {
    pub bodies: Vec<Body>,
    /// Pairs of body indices tested for self-collision (robot-robot and object-robot).
    pub self_pairs: Vec<(usize, usize)>,
    pub obstacles: Vec<ObstacleShape>,
    pub bvh: Bvh,
    /// Robot root in the world.
    pub base: Pose,
}

pub struct ModelSpec<'a> {
    pub robot: &'a Robot,
    pub base: Pose,
    /// Object primitive and its pose in the tip frame.
    pub object: Option<(&'a Primitive, Pose)>,
    /// Extra ignored robot link pairs, by link index.
    pub ignore_pairs: &'a [(usize, usize)],
    /// Links the object may touch, besides the tip's rigid group.
    pub object_ignore: &'a [usize],
    /// (name, world pose, primitive)
    pub obstacles: Vec<(String, Pose, Primitive)>,
}

fn shapes_of(geoms: &[(Pose, Primitive)]) -> Vec<BodyShape> {
    geoms
        .iter()
        .filter_map(|(p, prim)| {
            let (local, shape) = prim.placed_shape(p)?;
            Some(BodyShape { local, shape })
        })
        .collect()
}

/// Radius around the link frame origin containing every shape of the body.
fn reach(geoms: &[(Pose, Primitive)], offset: &Pose) -> f64 {
    geoms
        .iter()
        .map(|(p, prim)| (offset * p).translation.vector.norm() + prim.bounding_radius())
        .fold(0.0, f64::max)
}

/// Per active joint: bound on the speed of any point of a body on `link` with `radius` around
/// the link origin. For a revolute joint the bound is the distance from its axis, which the
/// triangle inequality caps by the lengths of the later joint offsets plus the body radius.
fn motion_bound(robot: &Robot, link: usize, radius: f64) -> Vec<f64> {
    let chain = robot.chain_to(link);
    let mut bound = vec![0.0; robot.dof()];
    for (pos, &j) in chain.iter().enumerate() {
        let Some(i) = robot.joint_dof[j] else {
            continue;
        };
        bound[i] = match robot.joints[j].kind {
            JointKind::Prismatic => 1.0,
            _ => {
                let mut r = radius;
                for &k in &chain[pos + 1..] {
                    let jk = &robot.joints[k];
                    r += jk.origin.translation.vector.norm();
                    if jk.kind == JointKind::Prismatic {
                        r += jk.limits.0.abs().max(jk.limits.1.abs());
                    }
                }
                r
            }
        };
    }
    bound
}

impl CollisionModel {
    pub fn new(spec: ModelSpec) -> CollisionModel {
        let robot = spec.robot;
        let mut bodies = Vec::new();
        for (li, link) in robot.links.iter().enumerate() {
            let shapes = shapes_of(&link.collision);
            if shapes.is_empty() {
                continue;
            }
            let r = reach(&link.collision, &Pose::identity());
            bodies.push(Body {
                name: link.name.clone(),
                link: li,
                offset: Pose::identity(),
                shapes,
                is_object: false,
                motion_bound: motion_bound(robot, li, r),
            });
        }
        let n_links = bodies.len();
        if let Some((prim, grasp)) = spec.object {
            let geoms = [(grasp, prim.clone())];
            let shapes = shapes_of(&geoms);
            let r = reach(&geoms, &Pose::identity());
            bodies.push(Body {
                name: "object".into(),
                link: robot.tip,
                offset: Pose::identity(),
                shapes,
                is_object: true,
                motion_bound: motion_bound(robot, robot.tip, r),
            });
        }
        let group = |l: usize| robot.rigid_group[l];
        let adjacent = |a: usize, b: usize| {
            robot.joints.iter().any(|j| {
                j.kind != JointKind::Fixed
                    && ((group(j.parent) == group(a) && group(j.child) == group(b))
                        || (group(j.parent) == group(b) && group(j.child) == group(a)))
            })
        };
        let ignored = |a: usize, b: usize| {
            spec.ignore_pairs
                .iter()
                .any(|&(x, y)| (x == a && y == b) || (x == b && y == a))
        };
        let mut self_pairs = Vec::new();
        for i in 0..n_links {
            for k in i + 1..n_links {
                let (a, b) = (bodies[i].link, bodies[k].link);
                if group(a) == group(b) || adjacent(a, b) || ignored(a, b) {
                    continue;
                }
                self_pairs.push((i, k));
            }
        }
        if spec.object.is_some() {
            let obj = bodies.len() - 1;
            for (i, body) in bodies.iter().enumerate().take(n_links) {
                if group(body.link) == group(robot.tip) || spec.object_ignore.contains(&body.link) {
                    continue;
                }
                self_pairs.push((i, obj));
            }
        }
        let mut obstacles = Vec::new();
        for (name, pose, prim) in spec.obstacles {
            if let Some((pose, shape)) = prim.placed_shape(&pose) {
                obstacles.push(ObstacleShape { name, pose, shape });
            }
        }
        let aabbs: Vec<Aabb> = obstacles
            .iter()
            .map(|o| o.shape.compute_aabb(&o.pose))
            .collect();
        let bvh = Bvh::from_leaves(BvhBuildStrategy::default(), &aabbs);
        CollisionModel {
            bodies,
            self_pairs,
            obstacles,
            bvh,
            base: spec.base,
        }
    }
}
