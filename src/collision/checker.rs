//! State and motion validity on one collision model, shared by every planner and by the
//! topology stage, with counters so benchmarks can report checks per second. States and
//! edges run on the compiled fast path (`compiled.rs`); `reference()` gives the plain parry
//! path on the same model, which tests and benches hold the fast one to.

use super::compiled::{with_workspace, Compiled, Hit, Straight, Sweep};
use super::model::CollisionModel;
use super::reference::Reference;
use crate::math::{to_parry, Pose};
use crate::robot::Robot;
use parry3d::query;
use std::sync::atomic::{AtomicU64, Ordering};

/// Who takes part in a collision, for messages.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(tag = "kind", content = "name", rename_all = "snake_case")]
pub enum Who {
    Link(String),
    Object,
    Obstacle(String),
}

impl std::fmt::Display for Who {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Who::Link(n) => write!(f, "link `{n}`"),
            Who::Object => write!(f, "the object"),
            Who::Obstacle(n) => write!(f, "obstacle `{n}`"),
        }
    }
}

#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum StateStatus {
    Valid,
    OutOfLimits {
        joint: String,
        value: f64,
        lower: f64,
        upper: f64,
    },
    NotFinite {
        joint: String,
    },
    WrongLength {
        expected: usize,
        got: usize,
    },
    Collision {
        a: Who,
        b: Who,
    },
}

impl StateStatus {
    pub fn is_valid(&self) -> bool {
        matches!(self, StateStatus::Valid)
    }
}

impl std::fmt::Display for StateStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StateStatus::Valid => write!(f, "valid"),
            StateStatus::OutOfLimits {
                joint,
                value,
                lower,
                upper,
            } => {
                write!(
                    f,
                    "joint `{joint}` = {value} is outside its limits [{lower}, {upper}]"
                )
            }
            StateStatus::NotFinite { joint } => write!(f, "joint `{joint}` is not a finite number"),
            StateStatus::WrongLength { expected, got } => {
                write!(f, "{got} joint values for a robot with {expected} joints")
            }
            StateStatus::Collision { a, b } => write!(f, "{a} collides with {b}"),
        }
    }
}

/// How an edge between two states is checked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MotionCheck {
    /// States every `resolution` radians (max-norm over joints), end state included.
    Discrete { resolution: f64 },
    /// Conservative advancement: step by what the current clearance proves safe. Rejects edges
    /// that pass within `min_clearance` metres of contact, or need more than `max_steps` steps.
    Certified {
        min_clearance: f64,
        max_steps: usize,
    },
}

impl MotionCheck {
    pub const CERTIFIED: MotionCheck = MotionCheck::Certified {
        min_clearance: 1e-5,
        max_steps: 20_000,
    };
}

/// Counters of work done, readable while planners run on several threads.
#[derive(Debug, Default)]
pub struct Counters {
    pub states: AtomicU64,
    pub motions: AtomicU64,
    pub distance_queries: AtomicU64,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct CounterSnapshot {
    pub states: u64,
    pub motions: u64,
    pub distance_queries: u64,
}

pub struct Checker {
    pub robot: Robot,
    pub model: CollisionModel,
    /// The model compiled for the fast path (spheres, lanes, bounds, pruned pairs).
    pub compiled: Compiled,
    pub counters: Counters,
    /// Object frame in the tip frame (to place the object alone at a task-space pose).
    pub object_grasp: Pose,
}

/// States at most `resolution` apart (max-norm) on the edge a -> b, the end state first and
/// then the interior in bisection order, so collisions in the middle are found after few
/// checks. The parameter of the first invalid state found.
pub(crate) fn discrete_edge(
    a: &[f64],
    b: &[f64],
    resolution: f64,
    mut valid: impl FnMut(&[f64]) -> bool,
) -> Option<f64> {
    let span = a
        .iter()
        .zip(b)
        .map(|(x, y)| (y - x).abs())
        .fold(0.0, f64::max);
    let n = ((span / resolution.max(1e-12)).ceil() as usize).max(1);
    if !valid(b) {
        return Some(1.0);
    }
    let mut q = vec![0.0; a.len()];
    let mut step = n.next_power_of_two();
    while step > 1 {
        let half = step / 2;
        let mut k = half;
        while k < n {
            if !k.is_multiple_of(step) {
                let s = k as f64 / n as f64;
                for i in 0..a.len() {
                    q[i] = a[i] + (b[i] - a[i]) * s;
                }
                if !valid(&q) {
                    return Some(s);
                }
            }
            k += half;
        }
        step = half;
    }
    None
}

/// Is the finite value `v` within `joint`'s limits (continuous joints have none)?
#[inline]
fn in_limits(joint: &crate::robot::Joint, v: f64) -> bool {
    joint.kind == crate::robot::JointKind::Continuous
        || (v >= joint.limits.0 - 1e-12 && v <= joint.limits.1 + 1e-12)
}

impl Checker {
    pub fn new(robot: Robot, model: CollisionModel, object_grasp: Pose) -> Checker {
        let compiled = Compiled::new(&model, &robot);
        Checker {
            robot,
            model,
            compiled,
            counters: Counters::default(),
            object_grasp,
        }
    }

    /// The plain parry checker on the same model, for tests and benchmarks.
    pub fn reference(&self) -> Reference<'_> {
        Reference { c: self }
    }

    pub fn counters(&self) -> CounterSnapshot {
        CounterSnapshot {
            states: self.counters.states.load(Ordering::Relaxed),
            motions: self.counters.motions.load(Ordering::Relaxed),
            distance_queries: self.counters.distance_queries.load(Ordering::Relaxed),
        }
    }

    pub fn reset_counters(&self) {
        self.counters.states.store(0, Ordering::Relaxed);
        self.counters.motions.store(0, Ordering::Relaxed);
        self.counters.distance_queries.store(0, Ordering::Relaxed);
    }

    /// World pose of every link.
    pub fn link_poses(&self, q: &[f64]) -> Vec<Pose> {
        let mut frames = self.robot.fk_all(q);
        for f in &mut frames {
            *f = self.model.base * *f;
        }
        frames
    }

    pub(crate) fn who(&self, body: usize) -> Who {
        let b = &self.model.bodies[body];
        if b.is_object {
            Who::Object
        } else {
            Who::Link(b.name.clone())
        }
    }

    /// Length, finiteness and joint limits of `q`.
    pub(crate) fn limits_status(&self, q: &[f64]) -> StateStatus {
        if q.len() != self.robot.dof() {
            return StateStatus::WrongLength {
                expected: self.robot.dof(),
                got: q.len(),
            };
        }
        for (i, &j) in self.robot.active.iter().enumerate() {
            let joint = &self.robot.joints[j];
            let v = q[i];
            if !v.is_finite() {
                return StateStatus::NotFinite {
                    joint: joint.name.clone(),
                };
            }
            if !in_limits(joint, v) {
                return StateStatus::OutOfLimits {
                    joint: joint.name.clone(),
                    value: v,
                    lower: joint.limits.0,
                    upper: joint.limits.1,
                };
            }
        }
        StateStatus::Valid
    }

    /// [`Checker::limits_status`] as a yes or no, without building a status (the hot path:
    /// a status that names its joint is slower to make and drop, measurably so per check).
    #[inline]
    fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == self.robot.dof()
            && self
                .robot
                .active
                .iter()
                .zip(q)
                .all(|(&j, &v)| v.is_finite() && in_limits(&self.robot.joints[j], v))
    }

    fn first_hit(&self, q: &[f64]) -> Option<Hit> {
        with_workspace(|ws| {
            self.compiled.pose(ws, q);
            self.compiled.first_hit(ws)
        })
    }

    /// Full diagnosis of one state: limits, then obstacles, then self-collision.
    pub fn check_state(&self, q: &[f64]) -> StateStatus {
        self.counters.states.fetch_add(1, Ordering::Relaxed);
        let lim = self.limits_status(q);
        if !lim.is_valid() {
            return lim;
        }
        match self.first_hit(q) {
            None => StateStatus::Valid,
            Some(Hit::Obstacle { body, obstacle }) => StateStatus::Collision {
                a: self.who(body),
                b: Who::Obstacle(self.model.obstacles[obstacle].name.clone()),
            },
            Some(Hit::SelfPair { a, b }) => StateStatus::Collision {
                a: self.who(a),
                b: self.who(b),
            },
        }
    }

    /// Is `q` within limits and collision-free?
    pub fn is_valid(&self, q: &[f64]) -> bool {
        self.counters.states.fetch_add(1, Ordering::Relaxed);
        self.within_limits(q) && self.first_hit(q).is_none()
    }

    /// Is the straight joint-space edge a -> b valid? `a` is assumed already checked; `b`,
    /// the end state, is checked here (callers need not check it again).
    pub fn motion_valid(&self, a: &[f64], b: &[f64], mode: MotionCheck) -> bool {
        self.first_invalid_on_edge(a, b, mode).is_none()
    }

    /// The parameter s in (0, 1] of an invalid state found on the edge, if any. With the
    /// certified mode the state at s may itself be valid: it is where clearance ran out.
    pub fn first_invalid_on_edge(&self, a: &[f64], b: &[f64], mode: MotionCheck) -> Option<f64> {
        self.counters.motions.fetch_add(1, Ordering::Relaxed);
        match mode {
            MotionCheck::Discrete { resolution } => {
                discrete_edge(a, b, resolution, |q| self.is_valid(q))
            }
            MotionCheck::Certified {
                min_clearance,
                max_steps,
            } => self.certified_on(&Straight { a, b }, min_clearance, max_steps),
        }
    }

    /// The certified check on any sweep (a curve through joint space with bounded joint
    /// speeds, see [`Sweep`]): the parameter of an invalid state or of the place where
    /// clearance ran out, as [`Checker::first_invalid_on_edge`]. Joint limits are checked at
    /// the two ends only: between them a curve may leave a box that holds its ends, so the
    /// caller bounds its range (`trajectory::certified_check_motion` does).
    pub fn first_invalid_on_sweep<S: Sweep + ?Sized>(
        &self,
        sweep: &S,
        min_clearance: f64,
        max_steps: usize,
    ) -> Option<f64> {
        self.counters.motions.fetch_add(1, Ordering::Relaxed);
        self.certified_on(sweep, min_clearance, max_steps)
    }

    /// The certified check of one sweep, its states counted (the motion is the caller's to
    /// count): limits at both ends, then the compiled bisection.
    fn certified_on<S: Sweep + ?Sized>(
        &self,
        sweep: &S,
        min_clearance: f64,
        max_steps: usize,
    ) -> Option<f64> {
        self.counters.states.fetch_add(1, Ordering::Relaxed);
        if !self.within_limits(sweep.end()) || !self.within_limits(sweep.start()) {
            return Some(1.0);
        }
        let (res, steps) = with_workspace(|ws| {
            self.compiled
                .certified_sweep(ws, sweep, min_clearance, max_steps)
        });
        self.counters.states.fetch_add(steps - 1, Ordering::Relaxed);
        res
    }

    /// Smallest distance between the robot (with object) and obstacles or between checked
    /// pairs, in metres; 0 when in collision. Used for clearance profiles (parry distances).
    pub fn clearance(&self, q: &[f64]) -> f64 {
        self.reference().clearance(q)
    }

    // --- task-space queries for the topology stage (same obstacles, same counters) ---

    fn shape_hits_obstacles(
        &self,
        pose: &parry3d::math::Pose,
        shape: &dyn parry3d::shape::Shape,
    ) -> bool {
        let aabb = shape.compute_aabb(pose);
        let hit = self.model.bvh.intersect_aabb(&aabb).any(|leaf| {
            let o = &self.model.obstacles[leaf as usize];
            query::intersection_test(pose, shape, &o.pose, o.shape.as_ref())
                .map(|r| r.intersecting)
                .unwrap_or(true)
        });
        hit
    }

    /// Is the grasped object alone free of obstacles with its frame at `object_world`? (The
    /// paper's f(p) for a channel pose.)
    pub fn object_free(&self, object_world: &Pose) -> bool {
        self.counters.states.fetch_add(1, Ordering::Relaxed);
        let Some(obj) = self.model.bodies.iter().find(|b| b.is_object) else {
            return true;
        };
        // the object's shapes are stored in the tip frame: undo the grasp
        let tip = to_parry(&(object_world * self.object_grasp.inverse()));
        !obj.shapes
            .iter()
            .any(|s| self.shape_hits_obstacles(&(tip * s.local), s.shape.as_ref()))
    }

    /// Is the straight segment a -> b, swept by a sphere of `radius`, free of obstacles?
    pub fn segment_free(
        &self,
        a: &nalgebra::Vector3<f64>,
        b: &nalgebra::Vector3<f64>,
        radius: f64,
    ) -> bool {
        self.counters.states.fetch_add(1, Ordering::Relaxed);
        let f = |v: &nalgebra::Vector3<f64>| glam::Vec3::new(v.x as f32, v.y as f32, v.z as f32);
        let capsule = parry3d::shape::Capsule::new(f(a), f(b), radius as f32);
        !self.shape_hits_obstacles(&parry3d::math::Pose::IDENTITY, &capsule)
    }

    /// Is the world point outside every obstacle?
    pub fn point_free(&self, p: &nalgebra::Vector3<f64>) -> bool {
        let v = glam::Vec3::new(p.x as f32, p.y as f32, p.z as f32);
        let aabb = parry3d::bounding_volume::Aabb::new(v, v);
        let inside = self.model.bvh.intersect_aabb(&aabb).any(|leaf| {
            let o = &self.model.obstacles[leaf as usize];
            o.shape.contains_point(&o.pose, v)
        });
        !inside
    }
}
