//! Channel pose sampling, shared by w_reach (high level) and keyframes (low level): a position
//! in the channel's free aperture (half in its inscribed disc, half uniform) and its
//! thickness band, and an object orientation that
//! either goes "through" the channel (long axis along the normal, either sign) or lies
//! "along" it (long axis on the polygon's major axis, for slots wider than the object is long),
//! with a little tilt noise and a random roll about the long axis. A pose is kept only when
//! the object alone is collision-free there (the paper's f(p)).

use super::channel::Channel;
use crate::collision::Checker;
use crate::math::Pose;
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector2, Vector3};
use rand::Rng;

#[derive(Clone, Copy, Debug)]
pub struct PoseSampling {
    /// Largest tilt (rad) of the long axis away from the nominal direction.
    pub tilt: f64,
    /// Object length (m): "along" poses are only used when the polygon is longer.
    pub object_length: f64,
    /// Attempts per kept pose before giving up.
    pub attempts_per_pose: usize,
}

/// Uniform point in a convex polygon (fan triangulation weighted by area).
pub fn sample_polygon<R: Rng>(poly: &[Vector2<f64>], rng: &mut R) -> Vector2<f64> {
    if poly.len() < 3 {
        return poly.first().copied().unwrap_or_else(Vector2::zeros);
    }
    let areas: Vec<f64> = (1..poly.len() - 1)
        .map(|i| {
            let (a, b, c) = (poly[0], poly[i], poly[i + 1]);
            ((b - a).x * (c - a).y - (b - a).y * (c - a).x).abs() * 0.5
        })
        .collect();
    let total: f64 = areas.iter().sum();
    let mut pick = rng.random_range(0.0..total.max(1e-300));
    let mut k = 0;
    while k + 1 < areas.len() && pick > areas[k] {
        pick -= areas[k];
        k += 1;
    }
    let (a, b, c) = (poly[0], poly[k + 1], poly[k + 2]);
    let (mut r1, mut r2): (f64, f64) = (rng.random(), rng.random());
    if r1 + r2 > 1.0 {
        r1 = 1.0 - r1;
        r2 = 1.0 - r2;
    }
    a + (b - a) * r1 + (c - a) * r2
}

/// A rotation whose x axis is `dir`.
fn x_onto(dir: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::x(), dir).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
    })
}

/// One candidate object pose in the channel (not yet checked).
pub fn candidate_pose<R: Rng>(ch: &Channel, s: &PoseSampling, rng: &mut R) -> Pose {
    // half the positions in the aperture's inscribed disc (where the object fits best),
    // half anywhere in the opening (slots, corners)
    let p2 = if rng.random_bool(0.5) {
        ch.aperture.sample_disc(rng)
    } else {
        ch.aperture.sample(rng)
    };
    let offset = if ch.thickness > 0.0 {
        rng.random_range(-0.5..=0.5) * ch.thickness
    } else {
        0.0
    };
    let pos = ch.plane.lift(&p2) + ch.plane.normal * offset;
    let (eu, _) = ch.aperture.extents;
    let along_ok = 2.0 * eu > s.object_length;
    let mut dir = if along_ok && rng.random_bool(0.5) {
        if rng.random_bool(0.5) {
            ch.plane.u
        } else {
            -ch.plane.u
        }
    } else if rng.random_bool(0.5) {
        ch.plane.normal
    } else {
        -ch.plane.normal
    };
    // tilt: rotate dir about a random perpendicular axis by up to s.tilt
    if s.tilt > 0.0 {
        let any = if dir.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let perp = dir.cross(&any).normalize();
        let spin = UnitQuaternion::from_axis_angle(
            &Unit::new_normalize(dir),
            rng.random_range(0.0..std::f64::consts::TAU),
        );
        let axis = Unit::new_normalize(spin * perp);
        dir = UnitQuaternion::from_axis_angle(&axis, rng.random_range(0.0..=s.tilt)) * dir;
    }
    let roll = UnitQuaternion::from_axis_angle(
        &Vector3::x_axis(),
        rng.random_range(0.0..std::f64::consts::TAU),
    );
    Isometry3::from_parts(Translation3::from(pos), x_onto(&dir) * roll)
}

/// Samples up to `n` object-collision-free poses in the channel; fewer when the attempt cap
/// (`n * attempts_per_pose`) is reached.
pub fn sample_channel_poses<R: Rng>(
    ch: &Channel,
    checker: &Checker,
    s: &PoseSampling,
    n: usize,
    budget: &crate::planning::Budget,
    rng: &mut R,
) -> Vec<Pose> {
    // capacity bounded: a huge `n` (a reach_samples override) must not allocate up front
    let mut out = Vec::with_capacity(n.min(4096));
    let cap = n.saturating_mul(s.attempts_per_pose.max(1));
    let mut tries = 0;
    // fewer than n poses when the budget ends (the same draws as without it until then)
    while out.len() < n && tries < cap && !budget.expired() {
        tries += 1;
        let p = candidate_pose(ch, s, rng);
        if checker.object_free(&p) {
            out.push(p);
        }
    }
    out
}
