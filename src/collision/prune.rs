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
//! cached per robot and object: in memory (the app rebuilds its checker on every obstacle
//! edit), and where the proof is slow, in the user's cache folder ([`crate::cache`]).

use super::compiled::{Compiled, Workspace};
use super::narrow::{ShapeKind, BAND};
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

/// Box evaluations (summed over the pairs) from which a proof is kept in the user's cache
/// folder: a robot whose proofs cost less than this (every bundled scene's but `pd`'s) is
/// proven again on each load rather than leave files behind.
pub const PERSIST_FROM: usize = 20_000;

/// Proves each self pair of `c` free over the joint limits, or not. `true`: never collides.
///
/// The pairs are proven in parallel. Results are cached in memory (the app rebuilds its
/// checker on every obstacle edit) and, for robots whose proof is slow (hull meshes: over
/// half of the Jaco's load time), in the user's cache folder ([`crate::cache`]), under
/// a key that holds every input of the proof and a fingerprint of the code that proves it.
pub fn prove_pairs(c: &Compiled, robot: &Robot) -> Vec<bool> {
    static CACHE: Mutex<Option<HashMap<String, Vec<bool>>>> = Mutex::new(None);
    if !describable(c) {
        return prove_uncached(c, robot).0;
    }
    let key = cache_key(c, robot);
    if let Some(hit) = CACHE
        .lock()
        .ok()
        .and_then(|m| m.as_ref().and_then(|m| m.get(&key).cloned()))
    {
        return hit;
    }
    let root = crate::cache::root();
    let (out, _) = prove_through(c, robot, &key, root.as_deref(), PERSIST_FROM);
    if let Ok(mut m) = CACHE.lock() {
        m.get_or_insert_with(HashMap::new).insert(key, out.clone());
    }
    out
}

/// The proof through the cache folder `root` (none: no folder): the stored answer under
/// `key` when there is one, else the proof, stored when it spent at least `persist_from`
/// box evaluations. Also says whether the answer was read.
fn prove_through(
    c: &Compiled,
    robot: &Robot,
    key: &str,
    root: Option<&std::path::Path>,
    persist_from: usize,
) -> (Vec<bool>, bool) {
    if let Some(hit) = root
        .and_then(|r| crate::cache::read_in(r, CACHE_FOLDER, key))
        .and_then(|v| decode(&v, c))
    {
        return (hit, true);
    }
    let (out, evals) = prove_uncached(c, robot);
    if let Some(r) = root.filter(|_| evals >= persist_from) {
        crate::cache::write_in(r, CACHE_FOLDER, key, &encode(&out));
    }
    (out, false)
}

/// The cache's folder for proofs.
const CACHE_FOLDER: &str = "pair-proofs";

/// One character per pair: `1` never collides, `0` kept.
fn encode(v: &[bool]) -> String {
    v.iter().map(|&b| if b { '1' } else { '0' }).collect()
}

/// The stored answer, when it has one valid character per pair of `c`.
fn decode(s: &str, c: &Compiled) -> Option<Vec<bool>> {
    let v: Option<Vec<bool>> = s
        .chars()
        .map(|ch| match ch {
            '1' => Some(true),
            '0' => Some(false),
            _ => None,
        })
        .collect();
    v.filter(|v| v.len() == c.pairs.len())
}

/// The proof itself, without the caches: the answer per pair and the box evaluations spent.
pub fn prove_uncached(c: &Compiled, robot: &Robot) -> (Vec<bool>, usize) {
    use rayon::prelude::*;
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
    let per_pair: Vec<(bool, usize)> = (0..c.pairs.len())
        .into_par_iter()
        .map_init(Workspace::default, |ws, i| {
            never_collide(c, ws, &limits, &revolute, i)
        })
        .collect();
    (
        per_pair.iter().map(|p| p.0).collect(),
        per_pair.iter().map(|p| p.1).sum(),
    )
}

/// The source of everything the proof's answer depends on (the proof, the shapes' poses
/// and kernels): a changed line in any of them changes the key, so an answer cached by an
/// older build is never read by a newer one.
fn code_fingerprint() -> u64 {
    static HASH: std::sync::OnceLock<u64> = std::sync::OnceLock::new();
    *HASH.get_or_init(|| {
        crate::cache::fnv64(&[
            include_str!("prune.rs").as_bytes(),
            include_str!("compiled.rs").as_bytes(),
            include_str!("hull.rs").as_bytes(),
            include_str!("kernels.rs").as_bytes(),
            include_str!("kinematics.rs").as_bytes(),
            include_str!("motion_bounds.rs").as_bytes(),
            include_str!("narrow.rs").as_bytes(),
            include_str!("spheres.rs").as_bytes(),
        ])
    })
}

/// Everything the proof depends on: the robot's chain and limits, the moving shapes (a
/// hull's every vertex), the pairs, the budgets and the code. Floats print exactly (Rust's
/// shortest round-trip form), so equal keys mean equal inputs.
fn cache_key(c: &Compiled, robot: &Robot) -> String {
    let joints: Vec<String> = robot
        .joints
        .iter()
        .map(|j| format!("{:?}{:?}{:?}{:?}", j.kind, j.origin, j.axis, j.limits))
        .collect();
    let shapes: Vec<String> = c
        .shapes
        .iter()
        .zip(&c.hulls)
        .map(|(s, h)| {
            format!(
                "{}{:?}{:?}{:?}{:?}",
                s.body,
                s.local,
                s.kind,
                s.bound,
                h.as_ref().map(|h| &h.pts)
            )
        })
        .collect();
    let pairs: Vec<(usize, usize)> = c.pairs.iter().map(|p| (p.a, p.b)).collect();
    format!(
        "tapom {} code {:016x} budget {BUDGET} samples {SAMPLES}|{:?}|{joints:?}|{shapes:?}|{pairs:?}|{:?}",
        env!("CARGO_PKG_VERSION"),
        code_fingerprint(),
        robot.active,
        c.body_link
    )
}

/// Whether the key describes every shape: a shape that is neither a primitive nor a hull
/// (parry alone knows its geometry) would be missing from it, so its proofs are not cached.
fn describable(c: &Compiled) -> bool {
    c.shapes
        .iter()
        .zip(&c.hulls)
        .all(|(s, h)| !matches!(s.kind, ShapeKind::Other) || h.is_some())
}

fn never_collide(
    c: &Compiled,
    ws: &mut Workspace,
    limits: &[(f64, f64)],
    revolute: &[bool],
    i: usize,
) -> (bool, usize) {
    let pair = &c.pairs[i];
    let moving: Vec<usize> = (0..limits.len()).filter(|&j| pair.rates[j] > 0.0).collect();
    if moving.is_empty() {
        return (false, 0); // rigidly together: the pair is whatever it is at load; keep it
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
            return (false, 0); // a colliding configuration exists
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
            return (false, evals);
        }
        for (k, &j) in moving.iter().enumerate() {
            q[j] = 0.5 * (bx[k].0 + bx[k].1);
        }
        c.pose(ws, &q);
        let lb = c.pair_lower_bound(ws, pair.a, pair.b, f32::NEG_INFINITY, f32::INFINITY);
        if lb <= BAND && c.shapes_touch(ws, pair.a, pair.b) {
            return (false, evals); // a colliding configuration exists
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
    (true, evals)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    /// The look fixture's arm with its OBJ mesh as the arm's collision geometry (one hull),
    /// written to a temporary folder.
    fn hull_scene(dir: &std::path::Path) -> Scene {
        let fixture = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/look");
        let urdf = std::fs::read_to_string(format!("{fixture}/look.urdf"))
            .unwrap()
            .replacen(
                r#"<geometry><box size="0.12 0.12 0.27"/></geometry>"#,
                &format!(
                    r#"<geometry><mesh filename="file://{fixture}/meshes/arm.obj"/></geometry>"#
                ),
                1,
            );
        std::fs::write(dir.join("look.urdf"), urdf).unwrap();
        std::fs::copy(format!("{fixture}/look.toml"), dir.join("look.toml")).unwrap();
        Scene::load(dir.join("look.toml")).unwrap()
    }

    /// A proof stored in the cache folder is read back as the same answer; an entry of the
    /// wrong length is proven again; and the key changes with any vertex of a hull and any
    /// joint limit, so another robot never reads this one's answer.
    #[test]
    fn stored_proofs_are_the_proofs_and_keyed_by_every_input() {
        let dir = tempfile::tempdir().unwrap();
        let scene = hull_scene(dir.path());
        let checker = scene.checker();
        let c = &checker.compiled;
        assert!(c.hulls.iter().any(Option::is_some), "the arm is a hull");
        assert!(describable(c));
        let robot = &scene.robot;
        let key = cache_key(c, robot);
        let root = dir.path().join("cache");
        let (proven, read) = prove_through(c, robot, &key, Some(&root), 0);
        assert!(!read);
        assert_eq!(proven, prove_uncached(c, robot).0);
        let (again, read) = prove_through(c, robot, &key, Some(&root), 0);
        assert!(read, "the second proof is read from the folder");
        assert_eq!(again, proven);
        // a damaged entry (one character short) is not used
        let file = std::fs::read_dir(root.join(CACHE_FOLDER))
            .unwrap()
            .next()
            .unwrap()
            .unwrap()
            .path();
        let text = std::fs::read_to_string(&file).unwrap();
        std::fs::write(&file, &text[1..]).unwrap();
        let (third, read) = prove_through(c, robot, &key, Some(&root), 0);
        assert!(!read);
        assert_eq!(third, proven);
        // below the persistence threshold nothing is written
        let other = dir.path().join("cache2");
        prove_through(c, robot, &key, Some(&other), usize::MAX);
        assert!(!other.exists());
        // every input is in the key
        let mut moved = c.clone();
        let h = moved.hulls.iter_mut().flatten().next().unwrap();
        h.pts[0].x += 1e-6;
        assert_ne!(cache_key(&moved, robot), key);
        let mut limited = robot.clone();
        let j = limited.active[0];
        limited.joints[j].limits.1 -= 1e-9;
        assert_ne!(cache_key(c, &limited), key);
    }
}
