//! The self-collision matrix of a robot, by the rules of MoveIt Setup Assistant: which pairs
//! of links never need a self-collision check, and why. A user bringing a new robot gets the
//! ignore file from this instead of writing pairs by hand, and a MoveIt user recognises every
//! reason:
//!
//! - `adjacent`: joined by a joint (or rigidly, through fixed joints);
//! - `default`: in collision at the default pose (every joint at 0, or the nearest limit), so
//!   the meshes overlap by design (a cover over a motor, say);
//! - `always`: in collision in at least [`ALWAYS_FRACTION`] of the random configurations;
//! - `never`: in collision in none of them.
//!
//! The sampled rules are MoveIt's, and so is their risk: a pair that collides only in a
//! corner of the joint space that no sample hit is called `never`. So each `never` pair also
//! says whether the fast checker *proved* it free over the whole joint box
//! (`prune.rs`, branch and bound); the proven ones are safe whatever the sampling saw.
//!
//! Collisions are tested on the robot alone (no grasped object, no obstacles) with the parry
//! reference checker, shape pair by shape pair.

use super::checker::Checker;
use super::model::{CollisionModel, ModelSpec};
use crate::math::Pose;
use crate::robot::Robot;
use rand::{Rng, SeedableRng};

/// MoveIt Setup Assistant's threshold for "always in collision".
pub const ALWAYS_FRACTION: f64 = 0.95;

/// Why a pair needs no check.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Reason {
    Adjacent,
    Default,
    Always,
    Never,
}

impl Reason {
    pub fn as_str(self) -> &'static str {
        match self {
            Reason::Adjacent => "adjacent",
            Reason::Default => "default",
            Reason::Always => "always",
            Reason::Never => "never",
        }
    }

    /// The word an SRDF's `disable_collisions` uses.
    pub fn srdf(self) -> &'static str {
        match self {
            Reason::Adjacent => "Adjacent",
            Reason::Default => "Default",
            Reason::Always => "Always",
            Reason::Never => "Never",
        }
    }

    /// Reads an SRDF or ignore-file reason (any case); `None` for ones tapom does not know,
    /// such as MoveIt's "User" or "Not Concerned", which are kept as given.
    pub fn parse(s: &str) -> Option<Reason> {
        match s.to_ascii_lowercase().as_str() {
            "adjacent" => Some(Reason::Adjacent),
            "default" => Some(Reason::Default),
            "always" => Some(Reason::Always),
            "never" => Some(Reason::Never),
            _ => None,
        }
    }
}

/// One pair of links that both carry collision geometry.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PairVerdict {
    pub link1: String,
    pub link2: String,
    /// `None`: the pair is checked.
    pub reason: Option<Reason>,
    /// Random configurations in which the pair collided (0 for adjacent pairs: not sampled).
    pub collisions: usize,
    /// For `never` pairs: proven free over the whole joint box, not only in the samples.
    pub proven: bool,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct Matrix {
    /// Random configurations sampled.
    pub samples: usize,
    pub seed: u64,
    /// The default pose the `default` rule used.
    pub default_pose: Vec<f64>,
    pub pairs: Vec<PairVerdict>,
}

impl Matrix {
    pub fn disabled(&self) -> impl Iterator<Item = &PairVerdict> {
        self.pairs.iter().filter(|p| p.reason.is_some())
    }

    pub fn count(&self, r: Reason) -> usize {
        self.pairs.iter().filter(|p| p.reason == Some(r)).count()
    }
}

/// Every joint at 0, or at the nearest limit when 0 is outside them: MoveIt's default state.
pub fn default_pose(robot: &Robot) -> Vec<f64> {
    robot
        .limits()
        .iter()
        .map(|&(lo, hi)| 0.0f64.clamp(lo, hi))
        .collect()
}

/// Are links `a` and `b` joined directly by a movable joint, or rigidly by fixed joints?
/// Links without geometry in between are looked through, as MoveIt does: a joint whose
/// parent has no collision geometry counts from that link's own parent.
pub fn adjacent(robot: &Robot, a: usize, b: usize) -> bool {
    let group = |l: usize| robot.rigid_group[l];
    if group(a) == group(b) {
        return true;
    }
    // the nearest ancestor group of `l` that carries geometry, starting from l's parent
    let parent_with_geometry = |l: usize| -> Option<usize> {
        let mut cur = l;
        loop {
            let j = robot.links[cur].parent_joint?;
            let p = robot.joints[j].parent;
            let has_geometry = robot
                .links
                .iter()
                .enumerate()
                .any(|(i, lk)| group(i) == group(p) && !lk.collision.is_empty());
            if group(p) != group(l) && has_geometry {
                return Some(group(p));
            }
            cur = p;
        }
    };
    parent_with_geometry(a) == Some(group(b)) || parent_with_geometry(b) == Some(group(a))
}

/// Builds the matrix over `samples` uniform random configurations within the joint limits.
pub fn compute(robot: &Robot, samples: usize, seed: u64) -> Matrix {
    let spec = ModelSpec {
        robot,
        base: Pose::identity(),
        object: None,
        ignore_pairs: &[],
        object_ignore: &[],
        obstacles: Vec::new(),
    };
    let model = CollisionModel::new(spec);
    let checker = Checker::new(robot.clone(), model, Pose::identity());
    let bodies = &checker.model.bodies;
    // every pair of bodies, adjacent ones marked at once
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    let mut out: Vec<PairVerdict> = Vec::new();
    for a in 0..bodies.len() {
        for b in a + 1..bodies.len() {
            let adj = adjacent(robot, bodies[a].link, bodies[b].link);
            out.push(PairVerdict {
                link1: bodies[a].name.clone(),
                link2: bodies[b].name.clone(),
                reason: adj.then_some(Reason::Adjacent),
                collisions: 0,
                proven: false,
            });
            pairs.push((a, b));
        }
    }
    let reference = checker.reference();
    let q0 = default_pose(robot);
    let hits0 = reference.colliding_pairs(&q0, &pairs);
    for (v, hit) in out.iter_mut().zip(&hits0) {
        if v.reason.is_none() && *hit {
            v.reason = Some(Reason::Default);
        }
    }
    let limits = robot.limits();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut q = vec![0.0; limits.len()];
    // only the pairs still undecided are tested on each sample
    let open: Vec<usize> = (0..out.len())
        .filter(|&i| out[i].reason.is_none())
        .collect();
    let open_pairs: Vec<(usize, usize)> = open.iter().map(|&i| pairs[i]).collect();
    for _ in 0..samples {
        for (v, &(lo, hi)) in q.iter_mut().zip(&limits) {
            *v = if hi > lo {
                rng.random_range(lo..hi)
            } else {
                lo
            };
        }
        for (k, hit) in reference
            .colliding_pairs(&q, &open_pairs)
            .into_iter()
            .enumerate()
        {
            if hit {
                out[open[k]].collisions += 1;
            }
        }
    }
    // pairs the fast checker proved free over the joint box (it drops them at load)
    let kept: Vec<(usize, usize)> = checker
        .compiled
        .pairs
        .iter()
        .map(|p| {
            let (x, y) = (
                checker.compiled.shapes[p.a].body,
                checker.compiled.shapes[p.b].body,
            );
            (x.min(y), x.max(y))
        })
        .collect();
    let checked: Vec<(usize, usize)> = checker.model.self_pairs.clone();
    for (k, &i) in open.iter().enumerate() {
        let v = &mut out[i];
        let n = v.collisions;
        if samples > 0 && n as f64 >= ALWAYS_FRACTION * samples as f64 {
            v.reason = Some(Reason::Always);
        } else if samples > 0 && n == 0 {
            v.reason = Some(Reason::Never);
            let pair = open_pairs[k];
            v.proven = checked.contains(&pair) && !kept.contains(&pair);
        }
    }
    Matrix {
        samples,
        seed,
        default_pose: q0,
        pairs: out,
    }
}
