//! Self-collision pairs that cannot collide anywhere within the joint limits, found at load
//! and dropped from every check. A proof, not a sampling guess: branch and bound over the
//! box of the joints that move one shape relative to the other. At the centre of a box the
//! two shapes are at least `d` apart (the kernels' lower bound); no point moves further
//! than `sum_j rate_j * halfwidth_j` from there anywhere in the box (the pair's motion
//! bounds), so if `d` beats that, the whole box is free. Otherwise the box is split along
//! its widest joint (in metres of travel). A colliding centre ends the search (the pair is
//! kept), and so does the evaluation budget: a pair is pruned only when every box is proven.
//! A few hundred random configurations go first, so that a pair that does collide is
//! usually kept before the search starts, and a revolute joint is searched over one turn.
//!
//! The answer depends only on the robot and the object, not on the obstacles, so it is
//! cached per robot and object (the app rebuilds its checker on every obstacle edit).

use super::compiled::{Compiled, Workspace};
use super::narrow::BAND;
use crate::robot::{JointKind, Robot};
use rand::{Rng, SeedableRng};
use std::collections::HashMap;
use std::sync::Mutex;

/// Box evaluations spent on one pair before it is kept unproven.
pub const BUDGET: usize = 20_000;

/// Random configurations tried on each pair before the proof: a pair that collides
/// somewhere usually does so in a few percent of them, and is then kept at once instead of
/// spending the proof's whole budget on finding that out.
pub const SAMPLES: usize = 500;

/// Proves each self pair of `c` free over the joint limits, or not. `true`: never collides.
pub fn prove_pairs(c: &Compiled, robot: &Robot) -> Vec<bool> {
    static CACHE: Mutex<Option<HashMap<String, Vec<bool>>>> = Mutex::new(None);
    let key = cache_key(c, robot);
    if let Some(hit) = CACHE
        .lock()
        .ok()
        .and_then(|m| m.as_ref().and_then(|m| m.get(&key).cloned()))
    {
        return hit;
    }
    let mut ws = Workspace::default();
    let limits = robot.limits();
    let revolute: Vec<bool> = robot
        .active
        .iter()
        .map(|&j| {
            matches!(
                robot.joints[j].kind,
                JointKind::Revolute | JointKind::Continuous
            )
        })
        .collect();
    let out: Vec<bool> = (0..c.pairs.len())
        .map(|i| never_collide(c, &mut ws, &limits, &revolute, i))
        .collect();
    if let Ok(mut m) = CACHE.lock() {
        m.get_or_insert_with(HashMap::new).insert(key, out.clone());
    }
    out
}

/// Everything the proof depends on: the robot's chain and limits, and the moving shapes.
fn cache_key(c: &Compiled, robot: &Robot) -> String {
    let joints: Vec<String> = robot
        .joints
        .iter()
        .map(|j| format!("{:?}{:?}{:?}{:?}", j.kind, j.origin, j.axis, j.limits))
        .collect();
    let shapes: Vec<String> = c
        .shapes
        .iter()
        .map(|s| format!("{}{:?}{:?}{:?}", s.body, s.local, s.kind, s.bound))
        .collect();
    let pairs: Vec<(usize, usize)> = c.pairs.iter().map(|p| (p.a, p.b)).collect();
    format!("{joints:?}|{shapes:?}|{pairs:?}|{:?}", c.body_link)
}

fn never_collide(
    c: &Compiled,
    ws: &mut Workspace,
    limits: &[(f64, f64)],
    revolute: &[bool],
    i: usize,
) -> bool {
    let pair = &c.pairs[i];
    let moving: Vec<usize> = (0..limits.len()).filter(|&j| pair.rates[j] > 0.0).collect();
    if moving.is_empty() {
        return false; // rigidly together: the pair is whatever it is at load; keep it
    }
    // joints that do not move the pair apart sit at their middle
    let centre: Vec<f64> = limits.iter().map(|&(lo, hi)| 0.5 * (lo + hi)).collect();
    let mut q = centre;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(i as u64);
    for _ in 0..SAMPLES {
        for &j in &moving {
            let (lo, hi) = limits[j];
            q[j] = rng.random_range(lo..=hi);
        }
        c.pose(ws, &q);
        if c.shapes_touch(ws, pair.a, pair.b) {
            return false; // a colliding configuration exists
        }
    }
    // a revolute joint's pose repeats every turn, so one turn of its range covers all of it
    // (the UR5e's +-2 pi limits are two turns: the search over one is a quarter per pair of
    // such joints)
    let one_turn = |j: usize| -> (f64, f64) {
        let (lo, hi) = limits[j];
        if revolute[j] && hi - lo > std::f64::consts::TAU {
            (lo, lo + std::f64::consts::TAU)
        } else {
            (lo, hi)
        }
    };
    let mut stack: Vec<Vec<(f64, f64)>> = vec![moving.iter().map(|&j| one_turn(j)).collect()];
    let mut evals = 0;
    while let Some(bx) = stack.pop() {
        evals += 1;
        if evals > BUDGET {
            return false;
        }
        for (k, &j) in moving.iter().enumerate() {
            q[j] = 0.5 * (bx[k].0 + bx[k].1);
        }
        c.pose(ws, &q);
        let lb = c.pair_lower_bound(ws, pair.a, pair.b, f32::NEG_INFINITY, f32::INFINITY);
        if lb <= BAND && c.shapes_touch(ws, pair.a, pair.b) {
            return false; // a colliding configuration exists
        }
        let travel: Vec<f64> = moving
            .iter()
            .enumerate()
            .map(|(k, &j)| pair.rates[j] as f64 * 0.5 * (bx[k].1 - bx[k].0))
            .collect();
        let total: f64 = travel.iter().sum();
        if lb as f64 > total + 1e-4 {
            continue; // the whole box is free
        }
        // split along the joint that moves the pair the most across the box
        let (k, _) =
            travel.iter().enumerate().fold(
                (0, -1.0),
                |best, (k, &t)| if t > best.1 { (k, t) } else { best },
            );
        let mid = 0.5 * (bx[k].0 + bx[k].1);
        let (mut lo, mut hi) = (bx.clone(), bx);
        lo[k].1 = mid;
        hi[k].0 = mid;
        stack.push(lo);
        stack.push(hi);
    }
    true
}
