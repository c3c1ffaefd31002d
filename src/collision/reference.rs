//! The reference checker: the plain parry path the fast checker is measured and tested
//! against. Every body shape is posed, its AABB queried in the obstacles' BVH, and every
//! candidate pair (and every self-collision pair whose AABBs meet) goes to parry's
//! intersection test. Its certified edge check is conservative advancement on parry
//! distances (certified by a separating axis, see `narrow::parry_lower_bound`) with
//! per-link chain-length bounds. Slow, simple, and independent of the fast
//! path's spheres, kernels and bounds: tests and benches compare the two.

use super::checker::{Checker, MotionCheck, StateStatus, Who};
use super::narrow::parry_lower_bound;
use crate::math::to_parry;
use parry3d::bounding_volume::BoundingVolume;
use parry3d::query;
use std::sync::atomic::Ordering;

/// The reference checker over a [`Checker`]'s model (`checker.reference()`).
pub struct Reference<'a> {
    pub(crate) c: &'a Checker,
}

/// World poses of each body shape for one configuration.
struct Posed {
    /// Per body, per shape.
    shapes: Vec<Vec<parry3d::math::Pose>>,
}

impl Reference<'_> {
    fn pose_bodies(&self, q: &[f64]) -> Posed {
        let frames = self.c.link_poses(q);
        let shapes = self
            .c
            .model
            .bodies
            .iter()
            .map(|b| {
                let bp = to_parry(&(frames[b.link] * b.offset));
                b.shapes.iter().map(|s| bp * s.local).collect()
            })
            .collect();
        Posed { shapes }
    }

    fn body_vs_obstacles(&self, posed: &Posed, body: usize) -> Option<usize> {
        let b = &self.c.model.bodies[body];
        for (s, pose) in b.shapes.iter().zip(&posed.shapes[body]) {
            let aabb = s.shape.compute_aabb(pose);
            for leaf in self.c.model.bvh.intersect_aabb(&aabb) {
                let o = &self.c.model.obstacles[leaf as usize];
                if query::intersection_test(pose, s.shape.as_ref(), &o.pose, o.shape.as_ref())
                    .map(|r| r.intersecting)
                    .unwrap_or(true)
                {
                    return Some(leaf as usize);
                }
            }
        }
        None
    }

    fn pair_collides(&self, posed: &Posed, a: usize, b: usize) -> bool {
        let (ba, bb) = (&self.c.model.bodies[a], &self.c.model.bodies[b]);
        for (sa, pa) in ba.shapes.iter().zip(&posed.shapes[a]) {
            let aabb_a = sa.shape.compute_aabb(pa);
            for (sb, pb) in bb.shapes.iter().zip(&posed.shapes[b]) {
                if !aabb_a.intersects(&sb.shape.compute_aabb(pb)) {
                    continue;
                }
                if query::intersection_test(pa, sa.shape.as_ref(), pb, sb.shape.as_ref())
                    .map(|r| r.intersecting)
                    .unwrap_or(true)
                {
                    return true;
                }
            }
        }
        false
    }

    /// For each body pair of `pairs`, whether the two collide at `q` (joint limits are not
    /// looked at): what the self-collision matrix samples (`matrix.rs`).
    pub fn colliding_pairs(&self, q: &[f64], pairs: &[(usize, usize)]) -> Vec<bool> {
        let posed = self.pose_bodies(q);
        pairs
            .iter()
            .map(|&(a, b)| self.pair_collides(&posed, a, b))
            .collect()
    }

    /// Full diagnosis of one state: limits, then obstacles, then self-collision.
    pub fn check_state(&self, q: &[f64]) -> StateStatus {
        self.c.counters.states.fetch_add(1, Ordering::Relaxed);
        let lim = self.c.limits_status(q);
        if !lim.is_valid() {
            return lim;
        }
        let posed = self.pose_bodies(q);
        for body in 0..self.c.model.bodies.len() {
            if let Some(o) = self.body_vs_obstacles(&posed, body) {
                return StateStatus::Collision {
                    a: self.c.who(body),
                    b: Who::Obstacle(self.c.model.obstacles[o].name.clone()),
                };
            }
        }
        for &(a, b) in &self.c.model.self_pairs {
            if self.pair_collides(&posed, a, b) {
                return StateStatus::Collision {
                    a: self.c.who(a),
                    b: self.c.who(b),
                };
            }
        }
        StateStatus::Valid
    }

    pub fn is_valid(&self, q: &[f64]) -> bool {
        self.check_state(q).is_valid()
    }

    /// The world poses and shapes of one of the parties a collision names, at `q` (an
    /// obstacle's parts, or a body's shapes), posed as this checker poses them.
    pub fn posed_shapes(
        &self,
        q: &[f64],
        who: &Who,
    ) -> Vec<(parry3d::math::Pose, parry3d::shape::SharedShape)> {
        if let Who::Obstacle(n) = who {
            return self
                .c
                .model
                .obstacles
                .iter()
                .filter(|o| &o.name == n)
                .map(|o| (o.pose, o.shape.clone()))
                .collect();
        }
        let posed = self.pose_bodies(q);
        self.c
            .model
            .bodies
            .iter()
            .enumerate()
            .filter(|(_, bd)| match who {
                Who::Object => bd.is_object,
                Who::Link(n) => !bd.is_object && &bd.name == n,
                Who::Obstacle(_) => false,
            })
            .flat_map(|(i, bd)| {
                bd.shapes
                    .iter()
                    .zip(&posed.shapes[i])
                    .map(|(s, p)| (*p, s.shape.clone()))
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    /// parry's distance between two of the parties a collision names (the smallest over
    /// their shape pairs), at `q`. The distance query and the intersection test are
    /// separate algorithms in parry; tests use this to see where they disagree.
    pub fn distance_between(&self, q: &[f64], a: &Who, b: &Who) -> Option<f64> {
        let (sa, sb) = (self.posed_shapes(q, a), self.posed_shapes(q, b));
        let mut best: Option<f64> = None;
        for (pa, a) in &sa {
            for (pb, b) in &sb {
                let d = query::distance(pa, a.as_ref(), pb, b.as_ref())
                    .map(|r| r.distance as f64)
                    .unwrap_or(0.0);
                best = Some(best.map_or(d, |x| x.min(d)));
            }
        }
        best
    }

    /// Is the straight joint-space edge a -> b valid? `a` is assumed already checked.
    pub fn motion_valid(&self, a: &[f64], b: &[f64], mode: MotionCheck) -> bool {
        self.first_invalid_on_edge(a, b, mode).is_none()
    }

    /// As [`Checker::first_invalid_on_edge`], on the reference path.
    pub fn first_invalid_on_edge(&self, a: &[f64], b: &[f64], mode: MotionCheck) -> Option<f64> {
        self.c.counters.motions.fetch_add(1, Ordering::Relaxed);
        match mode {
            MotionCheck::Discrete { resolution } => {
                super::checker::discrete_edge(a, b, resolution, |q| self.is_valid(q))
            }
            MotionCheck::Certified {
                min_clearance,
                max_steps,
            } => self.certified(a, b, min_clearance, max_steps),
        }
    }

    /// Smallest distance from `body` to any obstacle within `horizon` metres (None: nothing
    /// that close).
    fn body_clearance(&self, posed: &Posed, body: usize, horizon: f64) -> Option<f64> {
        let b = &self.c.model.bodies[body];
        let mut best: Option<f64> = None;
        for (s, pose) in b.shapes.iter().zip(&posed.shapes[body]) {
            let aabb = s.shape.compute_aabb(pose).loosened(horizon as f32);
            for leaf in self.c.model.bvh.intersect_aabb(&aabb) {
                let o = &self.c.model.obstacles[leaf as usize];
                self.c
                    .counters
                    .distance_queries
                    .fetch_add(1, Ordering::Relaxed);
                let d = parry_lower_bound(pose, &s.shape, &o.pose, &o.shape) as f64;
                best = Some(best.map_or(d, |x: f64| x.min(d)));
            }
        }
        best
    }

    fn pair_clearance(&self, posed: &Posed, a: usize, b: usize, horizon: f64) -> Option<f64> {
        let (ba, bb) = (&self.c.model.bodies[a], &self.c.model.bodies[b]);
        let mut best: Option<f64> = None;
        for (sa, pa) in ba.shapes.iter().zip(&posed.shapes[a]) {
            let aabb_a = sa.shape.compute_aabb(pa).loosened(horizon as f32);
            for (sb, pb) in bb.shapes.iter().zip(&posed.shapes[b]) {
                if !aabb_a.intersects(&sb.shape.compute_aabb(pb)) {
                    continue;
                }
                self.c
                    .counters
                    .distance_queries
                    .fetch_add(1, Ordering::Relaxed);
                let d = parry_lower_bound(pa, &sa.shape, pb, &sb.shape) as f64;
                best = Some(best.map_or(d, |x: f64| x.min(d)));
            }
        }
        best
    }

    /// Smallest distance between the robot (with object) and obstacles or between checked
    /// pairs, in metres; 0 when in collision.
    pub fn clearance(&self, q: &[f64]) -> f64 {
        let posed = self.pose_bodies(q);
        let mut best = f64::INFINITY;
        for body in 0..self.c.model.bodies.len() {
            if let Some(d) = self.body_clearance(&posed, body, 1e3) {
                best = best.min(d);
            }
        }
        for &(a, b) in &self.c.model.self_pairs {
            if let Some(d) = self.pair_clearance(&posed, a, b, 1e3) {
                best = best.min(d);
            }
        }
        best
    }

    /// Conservative advancement: step by the smallest clearance over the largest per-link
    /// travel bound, until the end or until the clearance falls to `min_clearance`.
    fn certified(&self, a: &[f64], b: &[f64], min_clearance: f64, max_steps: usize) -> Option<f64> {
        let delta: Vec<f64> = a.iter().zip(b).map(|(x, y)| y - x).collect();
        // how far each body can move over the whole edge
        let travel: Vec<f64> = self
            .c
            .model
            .bodies
            .iter()
            .map(|body| {
                body.motion_bound
                    .iter()
                    .zip(&delta)
                    .map(|(c, d)| c * d.abs())
                    .sum()
            })
            .collect();
        let mut s = 0.0f64;
        let mut q = a.to_vec();
        for _ in 0..max_steps {
            for i in 0..q.len() {
                q[i] = a[i] + delta[i] * s;
            }
            let posed = self.pose_bodies(&q);
            self.c.counters.states.fetch_add(1, Ordering::Relaxed);
            let left = 1.0 - s;
            let mut step = f64::INFINITY;
            for (body, &t) in travel.iter().enumerate() {
                if t <= 0.0 {
                    continue;
                }
                if let Some(d) = self.body_clearance(&posed, body, t * left + min_clearance) {
                    if d <= min_clearance {
                        return Some(s.max(f64::MIN_POSITIVE));
                    }
                    step = step.min((d - min_clearance) / t);
                }
            }
            for &(x, y) in &self.c.model.self_pairs {
                let t = travel[x] + travel[y];
                if t <= 0.0 {
                    continue;
                }
                if let Some(d) = self.pair_clearance(&posed, x, y, t * left + min_clearance) {
                    if d <= min_clearance {
                        return Some(s.max(f64::MIN_POSITIVE));
                    }
                    step = step.min((d - min_clearance) / t);
                }
            }
            s += step;
            if s >= 1.0 {
                return if self.is_valid(b) { None } else { Some(1.0) };
            }
        }
        Some(s.max(f64::MIN_POSITIVE))
    }
}
