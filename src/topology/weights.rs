//! Node and edge weights of the channel graph.
//! - w_pass (of the free aperture): 0 when the inscribed radius is below the object's smallest half-width (it cannot
//!   fit), else min(1, area / cross-section area).
//! - w_reach: fraction of `reach_samples` channel poses (object free) for which some IK branch
//!   puts robot and object collision-free.
//! - edges: xi = fraction of `edge_samples` straight connections between points of the two
//!   nodes that a sphere of the object's smallest half-width sweeps freely; w_e = xi / d. A
//!   channel's points are where the sphere fits in its aperture (the inscribed disc less the
//!   radius), on the face of its thickness band that looks at the other node.

use super::channel::Channel;
use super::sampling::{sample_channel_poses, PoseSampling};
use crate::collision::Checker;
use crate::scene::Scene;
use nalgebra::Vector3;
use rand::Rng;

/// Cross-section area of the object (box: y-z face; cylinder: pi r^2).
pub fn object_cross_section(scene: &Scene) -> f64 {
    match &scene.object.primitive {
        crate::geometry::Primitive::Cylinder { radius, .. } => {
            std::f64::consts::PI * radius * radius
        }
        _ => 4.0 * scene.object.half_width[0] * scene.object.half_width[1],
    }
}

/// Passability of the free aperture (not of the contact polygon, which for walls of big
/// boxes is mostly wall).
pub fn w_pass(ch: &Channel, min_half_width: f64, cross_section: f64) -> f64 {
    if ch.aperture.inscribed_radius < min_half_width {
        0.0
    } else {
        (ch.aperture.area / cross_section.max(1e-12)).min(1.0)
    }
}

/// Reachability of one channel: the share of `samples` object poses in it that IK reaches
/// with a valid configuration. Poses and IK stop when `budget` ends (the share then counts
/// the samples not drawn as unreachable; the caller sees the budget expired).
pub fn w_reach<R: Rng>(
    scene: &Scene,
    checker: &Checker,
    ch: &Channel,
    sampling: &PoseSampling,
    samples: usize,
    budget: &crate::planning::Budget,
    rng: &mut R,
) -> f64 {
    let poses = sample_channel_poses(ch, checker, sampling, samples, budget, rng);
    let mut ok = 0;
    for p in &poses {
        if budget.expired() {
            break;
        }
        let target = scene.tip_target_for_object(p);
        let sols = scene
            .ik
            .solve_accepting(&scene.robot, &target, Some(&scene.start), rng, |q| {
                checker.is_valid(q)
            });
        if sols.iter().any(|q| checker.is_valid(q)) {
            ok += 1;
        }
    }
    ok as f64 / samples.max(1) as f64
}

/// Where an edge endpoint is drawn from.
pub enum Endpoint<'a> {
    Point(Vector3<f64>),
    Channel(&'a Channel),
}

impl Endpoint<'_> {
    fn center(&self) -> Vector3<f64> {
        match self {
            Endpoint::Point(p) => *p,
            Endpoint::Channel(c) => c.aperture.center,
        }
    }

    /// A point of the endpoint. A channel's is where a sphere of `radius` fits: in the
    /// aperture's inscribed disc shrunk by the radius, on the face of the channel's
    /// thickness band that looks towards `toward` (a thick wall's tunnel is not part of the
    /// open space between two nodes, and a sphere centred on the rim of a hole is not in it).
    fn sample<R: Rng>(&self, toward: &Vector3<f64>, radius: f64, rng: &mut R) -> Vector3<f64> {
        match self {
            Endpoint::Point(p) => *p,
            Endpoint::Channel(c) => {
                let a = &c.aperture;
                let room = (a.inscribed_radius - radius).max(0.0);
                let r = room * rng.random::<f64>().sqrt();
                let t = rng.random_range(0.0..std::f64::consts::TAU);
                let q = a.center2 + nalgebra::Vector2::new(t.cos(), t.sin()) * r;
                let p = c.plane.lift(&q);
                let side = (toward - c.aperture.center).dot(&c.plane.normal).signum();
                p + c.plane.normal * (side * 0.5 * c.aperture.thickness)
            }
        }
    }
}

/// xi: fraction of free sampled straight connections. Sampling stops early, returning None,
/// once even all remaining samples being free could not exceed `xi_needed` (the edge would
/// be dropped anyway), and when `budget` ends (the caller sees it expired).
#[allow(clippy::too_many_arguments)]
pub fn xi<R: Rng>(
    checker: &Checker,
    a: &Endpoint,
    b: &Endpoint,
    radius: f64,
    samples: usize,
    xi_needed: f64,
    budget: &crate::planning::Budget,
    rng: &mut R,
) -> Option<f64> {
    let n = samples.max(1);
    let mut free = 0usize;
    for k in 0..n {
        if budget.expired() {
            return None;
        }
        let (ca, cb) = (a.center(), b.center());
        if checker.segment_free(
            &a.sample(&cb, radius, rng),
            &b.sample(&ca, radius, rng),
            radius,
        ) {
            free += 1;
        }
        let best_possible = (free + n - k - 1) as f64 / n as f64;
        if best_possible <= xi_needed {
            return None;
        }
    }
    Some(free as f64 / n as f64)
}
