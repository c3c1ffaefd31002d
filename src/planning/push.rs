//! Passages: keyframes that split a narrow passage in two. The object is placed in the
//! opening, lined up with the channel's normal and aimed inside the aperture's inscribed
//! circle; a straight Cartesian push moves it along the normal until it is through the wall
//! (the exit keyframe), and a pull back the other way until it is out before the wall (the
//! entry keyframe). Each step is tracked by IK (the solution nearest the last one) and
//! checked by the certified edge check. Starting in the wall, not before it, matters for an
//! arm close to the wall: it cannot hold a long object entirely before the wall, so the pull
//! back stops where the arm does, and the entry is then inside the opening. BiRRT then
//! only has to join passages through open space, which is what it is good at; the narrow
//! part, where random sampling almost never lands, is crossed by construction.
//!
//! The held end trails: the object's long axis points along the push when the gripper holds
//! its -x end, against it otherwise, so the gripper reaches the wall last. A push that cannot
//! go all the way still counts once the object's leading end is through the wall (an arm
//! cannot follow a long rod through a small deep hole; the rest of the way is BiRRT's). Plates
//! (one cross-section side at least twice the other) are rolled so that their wide side lies
//! along the opening's long side: their plane contains the normal.

use super::problem::Problem;
use super::space::{distance, Config};
use super::validity::CheckerSpace;
use crate::scene::Scene;
use crate::topology::Channel;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector2, Vector3};
use rand::Rng;

/// An entry keyframe, the push from it and the exit keyframe it reached.
#[derive(Clone, Debug, PartialEq)]
pub struct Passage {
    /// Entry first, exit last; every edge passed the certified check.
    pub path: Vec<Config>,
    /// The push went all the way (the object entirely beyond the wall).
    pub full: bool,
    /// The pull back got the object (all but its last `margin`) out before the wall: the
    /// entry is in open space, not deep inside the opening.
    pub clear_entry: bool,
    /// Made from an anchor (the goal or start state in the opening): it ends (or begins)
    /// exactly there.
    pub anchored: bool,
}

impl Passage {
    pub fn entry(&self) -> &Config {
        &self.path[0]
    }

    pub fn exit(&self) -> &Config {
        &self.path[self.path.len() - 1]
    }
}

/// How pushes are made.
#[derive(Clone, Copy, Debug)]
pub struct PushSettings {
    /// Cartesian step of the object (m).
    pub step: f64,
    /// Largest joint-space jump (rad, Euclidean) between two IK-tracked steps: a larger one
    /// is a branch switch, not a push.
    pub max_joint_step: f64,
    /// Clearance (m) between the object and the wall at the entry and the full exit.
    pub margin: f64,
}

impl Default for PushSettings {
    fn default() -> Self {
        PushSettings {
            step: 0.01,
            max_joint_step: 0.25,
            margin: 0.02,
        }
    }
}

/// Where along the normal the gripper holds the object (object-frame x of the tip).
fn grip_x(scene: &Scene) -> f64 {
    (scene.object.grasp.inverse() * Point3::origin()).x
}

/// The object's orientation for a push along `d` through `ch`.
fn push_rotation<R: Rng>(
    scene: &Scene,
    ch: &Channel,
    d: &Vector3<f64>,
    rng: &mut R,
) -> UnitQuaternion<f64> {
    // long axis along d with the held end trailing
    let x = if grip_x(scene) <= 0.0 { *d } else { -*d };
    let base = UnitQuaternion::rotation_between(&Vector3::x(), &x).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
    });
    let [hy, hz] = scene.object.half_width;
    let plate = hy.max(hz) >= 2.0 * hy.min(hz);
    let roll = if plate {
        // the wide side (local y or z) along the aperture's long side (plane u or v)
        let (eu, ev) = ch.aperture.extents;
        let long = if eu >= ev { ch.plane.u } else { ch.plane.v };
        let wide_local = if hy >= hz { Vector3::y() } else { Vector3::z() };
        let w = base * wide_local;
        // the roll about x that turns w onto `long` (either sign of it)
        let angle = w.cross(&long).dot(&x).atan2(w.dot(&long));
        if rng.random_bool(0.5) {
            angle
        } else {
            angle + std::f64::consts::PI
        }
    } else {
        rng.random_range(0.0..std::f64::consts::TAU)
    };
    UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(x), roll) * base
}

/// The IK solution for `target` nearest `from` within `max_step`, valid along the edge.
fn track(
    scene: &Scene,
    p: &Problem<CheckerSpace<'_>>,
    object: &Isometry3<f64>,
    from: &[f64],
    max_step: f64,
    rng: &mut impl Rng,
) -> Option<Config> {
    let target = scene.tip_target_for_object(object);
    let mut sols = scene
        .ik
        .solve_accepting(&scene.robot, &target, Some(from), rng, |q| {
            distance(q, from) <= max_step && p.valid(q)
        });
    sols.sort_by(|a, b| distance(a, from).total_cmp(&distance(b, from)));
    let q = sols.into_iter().next()?;
    (distance(&q, from) <= max_step && p.edge_valid(from, &q)).then_some(q)
}

/// A query state that holds the object in the opening, lined up with it: the passage is
/// made from that very state (the goal of an insertion, or the start of an extraction).
#[derive(Clone, Copy, Debug)]
pub enum Anchor<'a> {
    /// The passage ends at this state: it is only pulled back from it.
    Goal(&'a Config),
    /// The passage begins at this state: it is only pushed on from it.
    Start(&'a Config),
}

/// Samples one passage through `ch` in direction `sign` (+1: along the normal, from the
/// start side), its IK seeded by `hint`; with an anchor, from the anchor's own state.
#[allow(clippy::too_many_arguments)]
pub fn sample_passage<R: Rng>(
    scene: &Scene,
    p: &Problem<CheckerSpace<'_>>,
    ch: &Channel,
    sign: f64,
    hint: &[f64],
    anchor: Option<Anchor<'_>>,
    s: &PushSettings,
    rng: &mut R,
) -> Option<Passage> {
    let ap = &ch.aperture;
    let d = ch.plane.normal * sign;
    let [hy, hz] = scene.object.half_width;
    let half_len = 0.5 * scene.object.length;
    let t = ap.thickness;
    // object centre offset along d from the plane: entry (leading end `margin` before the
    // near face), through (leading end `margin` past the far face), full exit (trailing end
    // `margin` past it)
    let entry = -(0.5 * t + half_len + s.margin);
    let through = 0.5 * t - half_len + s.margin;
    let full = 0.5 * t + half_len + s.margin;
    // where the push line runs (`aim`, in the plane), the object's orientation, the first
    // state and its offset
    let (aim, rot, q0, off0) = match anchor {
        Some(Anchor::Goal(q)) | Some(Anchor::Start(q)) => {
            let pose = scene.object_pose(q);
            let c = pose.translation.vector;
            let off = ch.plane.distance(&c) * sign;
            (c - d * off, pose.rotation, q.clone(), off)
        }
        None => {
            // inside the inscribed circle, leaving the object's cross-section room
            let room = (ap.inscribed_radius - (hy * hy + hz * hz).sqrt())
                .max(0.25 * (ap.inscribed_radius - hy.min(hz)))
                .max(0.0);
            let r = room * rng.random::<f64>().sqrt();
            let a = rng.random_range(0.0..std::f64::consts::TAU);
            let aim = ch
                .plane
                .lift(&(ap.center2 + Vector2::new(a.cos(), a.sin()) * r));
            let rot = push_rotation(scene, ch, &d, rng);
            // start in the middle of the wall (an arm close to the wall cannot hold a long
            // object entirely before it), then push on to the exit and pull back to the entry
            let pose = Isometry3::from_parts(Translation3::from(aim), rot);
            let target = scene.tip_target_for_object(&pose);
            let mut mids = scene
                .ik
                .solve_accepting(&scene.robot, &target, Some(hint), rng, |q| p.valid(q));
            mids.sort_by(|a, b| distance(a, hint).total_cmp(&distance(b, hint)));
            let q0 = mids.into_iter().find(|q| p.valid(q))?;
            (aim, rot, q0, 0.0)
        }
    };
    let pose_at = |off: f64| Isometry3::from_parts(Translation3::from(aim + d * off), rot);
    // IK-tracked steps from off0 towards `to`; returns the states and the offset reached
    let walk = |to: f64, rng: &mut R| {
        let mut states = vec![q0.clone()];
        let mut reached = off0;
        let span = to - off0;
        let steps = (span.abs() / s.step).ceil() as usize;
        for k in 1..=steps {
            let off = off0 + (k as f64 * s.step).min(span.abs()) * span.signum();
            let last = states.last().expect("the first state is in the walk");
            match track(scene, p, &pose_at(off), last, s.max_joint_step, rng) {
                Some(q) => {
                    states.push(q);
                    reached = off;
                }
                None => break,
            }
        }
        (states, reached)
    };
    let (ahead, reached) = match anchor {
        Some(Anchor::Goal(_)) => (vec![q0.clone()], off0),
        _ => walk(full, rng),
    };
    if reached < through {
        return None;
    }
    // the pull back goes on for another half length where the arm can follow: the object is
    // then clear of whatever stands before the wall on the same axis (a compartment's front
    // opening before the hole in its back), not just out of this wall
    let (mut back, backed) = match anchor {
        Some(Anchor::Start(_)) => (vec![q0.clone()], off0),
        _ => walk(entry - half_len, rng),
    };
    back.reverse();
    back.extend(ahead.into_iter().skip(1));
    Some(Passage {
        path: back,
        full: reached >= full - 1e-9,
        // the leading end at most `margin` inside the near face: a short, straight start
        clear_entry: backed <= -(0.5 * t + half_len) + s.margin + 1e-9,
        anchored: anchor.is_some(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Where the grip sits along the object (the push puts the other end first; the
    /// trailing held end itself is checked on a real push in tests/planning.rs).
    #[test]
    fn the_grip_is_measured_from_the_objects_centre() {
        let scene = crate::Scene::load(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/window.toml"),
        )
        .unwrap();
        // window.toml holds the rod 0.05 m off its -x end
        assert!((grip_x(&scene) + 0.25).abs() < 1e-9, "{}", grip_x(&scene));
    }
}
