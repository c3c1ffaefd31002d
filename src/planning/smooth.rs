//! Post-processing of a found path, which the paper lists as its limitation: shortcutting
//! that keeps validity (every new edge is checked with the planner's own motion check), and a
//! time parameterisation within the URDF velocity (and, when given, acceleration) limits.

use super::problem::Problem;
use super::space::{distance, Config};
use super::validity::Validity;
use rand::Rng;

/// Random shortcuts: pick two waypoints, replace what lies between with a straight edge
/// when that edge is valid. Then drop waypoints whose neighbours see each other.
///
/// Shortcutting only removes waypoints, so every edge it can try joins two of the input's
/// waypoints, and an edge check is deterministic: an edge that failed once fails again. Failed
/// edges are remembered by the input indices of their ends and never checked twice (a path
/// of a dozen waypoints has only a few dozen edges to try, and 200 draws would otherwise
/// re-check each several times), and the draws stop once every edge the path could still take
/// has failed. The result is the same as checking each draw, at the cost of the distinct edges.
pub fn shortcut<V: Validity, R: Rng>(
    p: &Problem<V>,
    path: &[Config],
    iters: usize,
    budget: &super::Budget,
    rng: &mut R,
) -> Vec<Config> {
    let mut path = path.to_vec();
    // input index of every waypoint still on the path
    let mut ids: Vec<usize> = (0..path.len()).collect();
    let mut failed = std::collections::HashSet::new();
    let edge_valid = |failed: &mut std::collections::HashSet<(usize, usize)>,
                      path: &[Config],
                      ids: &[usize],
                      i: usize,
                      j: usize| {
        if failed.contains(&(ids[i], ids[j])) {
            return false;
        }
        let ok = !collides_inside(p, &path[i], &path[j]) && p.edge_valid(&path[i], &path[j]);
        if !ok {
            failed.insert((ids[i], ids[j]));
        }
        ok
    };
    for _ in 0..iters {
        if path.len() < 3 || budget.expired() {
            break;
        }
        let i = rng.random_range(0..path.len() - 2);
        let j = rng.random_range(i + 2..path.len());
        if edge_valid(&mut failed, &path, &ids, i, j) {
            path.drain(i + 1..j);
            ids.drain(i + 1..j);
        } else {
            // (n - 1)(n - 2) / 2 edges skip a waypoint or more; all failed: nothing is left
            // to draw that could succeed
            let n = path.len();
            if failed.len() >= (n - 1) * (n - 2) / 2
                && (0..n - 2).all(|a| (a + 2..n).all(|b| failed.contains(&(ids[a], ids[b]))))
            {
                break;
            }
        }
    }
    // greedy pass: skip every waypoint whose neighbours connect directly
    let mut k = 1;
    while k + 1 < path.len() {
        if edge_valid(&mut failed, &path, &ids, k - 1, k + 1) {
            path.remove(k);
            ids.remove(k);
        } else {
            k += 1;
        }
    }
    path
}

/// Joint-space spacing of the states [`collides_inside`] tries on a shortcut.
const PROBE_SPACING: f64 = 0.2;
/// Most states [`collides_inside`] tries on one shortcut.
const MAX_PROBES: usize = 15;

/// Whether a state inside the straight edge a -> b is invalid, tried at a few evenly spaced
/// states, coarsest first (1/2, then 1/4 and 3/4, ...). Most shortcuts that fail pass
/// through an obstacle far from their ends, and one state check finds that where the
/// certified edge check would bisect down to it, with clearances at every step. Under the
/// certified edge check an invalid state inside the edge means that the check refuses it
/// too, so the shortcut's result is the same. Under `--motion discrete` a probe may also
/// find a collision between the check's samples, and refuse a shortcut the samples missed.
fn collides_inside<V: Validity>(p: &Problem<V>, a: &[f64], b: &[f64]) -> bool {
    let n = ((distance(a, b) / PROBE_SPACING).ceil() as usize).clamp(1, MAX_PROBES + 1);
    if n < 2 {
        return false;
    }
    let levels = usize::BITS - (n - 1).leading_zeros();
    let steps = 1usize << levels;
    let mut q = vec![0.0; a.len()];
    // bit-reversed order over `steps` equal pieces: the midpoint, then the quarters, ...
    (1..steps)
        .map(|i| i.reverse_bits() >> (usize::BITS - levels))
        .take(n - 1)
        .any(|k| {
            let t = k as f64 / steps as f64;
            for (o, (x, y)) in q.iter_mut().zip(a.iter().zip(b)) {
                *o = x + (y - x) * t;
            }
            !p.validity.is_valid(&q)
        })
}

/// Rest-to-rest timing per segment: each segment takes the longest of its joints' minimum
/// times under the velocity limit (and the acceleration limit, trapezoidal, when given).
/// Stopping at every waypoint keeps the straight joint-space edges, so validity is kept.
pub fn time_parameterize(path: &[Config], vmax: &[f64], amax: &[Option<f64>]) -> Vec<f64> {
    let mut t = vec![0.0];
    for w in path.windows(2) {
        let mut seg: f64 = 0.0;
        for j in 0..w[0].len() {
            let d = (w[1][j] - w[0][j]).abs();
            let v = if vmax[j] > 0.0 { vmax[j] } else { 1.0 };
            let a = amax[j].filter(|&a| a > 0.0).unwrap_or(f64::INFINITY);
            let tj = super::timing::rest_to_rest_time(d, v, a);
            seg = seg.max(tj);
        }
        let last = *t.last().unwrap_or(&0.0);
        t.push(last + seg);
    }
    t
}

/// Total length, for reports.
pub fn length(path: &[Config]) -> f64 {
    path.windows(2).map(|w| distance(&w[0], &w[1])).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::validity::{AllValid, Discs};
    use crate::planning::Budget;
    use rand::SeedableRng;

    fn problem<V>(validity: V, path: &[Config]) -> Problem<V> {
        Problem {
            validity,
            start: path[0].clone(),
            goal: path.last().unwrap().clone(),
            bounds: vec![(-2.0, 2.0); 2],
        }
    }

    fn unlimited() -> Budget {
        Budget::iterations(u64::MAX)
    }

    /// With nothing in the way, a zig-zag becomes the straight edge: length 1 from 2.8.
    #[test]
    fn shortcut_straightens_a_zig_zag_in_free_space() {
        let path = vec![
            vec![0.0, 0.0],
            vec![0.25, 0.5],
            vec![0.5, -0.5],
            vec![0.75, 0.5],
            vec![1.0, 0.0],
        ];
        assert!(length(&path) > 2.7);
        let p = problem(AllValid, &path);
        let mut rng = rand_pcg::Pcg64::seed_from_u64(0);
        let out = shortcut(&p, &path, 50, &unlimited(), &mut rng);
        assert_eq!(out, vec![vec![0.0, 0.0], vec![1.0, 0.0]]);
        assert!((length(&out) - 1.0).abs() < 1e-12);
    }

    /// Around a disc on the straight line the detour stays, but its long way round is cut:
    /// the result is shorter than the input, still valid edge by edge, still a detour (longer
    /// than the blocked straight edge), with the same end points.
    #[test]
    fn shortcut_cuts_a_detour_down_and_keeps_it_valid() {
        let world = Discs {
            discs: vec![([0.5, 0.0], 0.2)],
        };
        let path = vec![
            vec![0.0, 0.0],
            vec![0.0, 0.6],
            vec![0.5, 0.6],
            vec![1.0, 0.6],
            vec![1.0, 0.0],
        ];
        let p = problem(world, &path);
        assert!(
            !p.edge_valid(&path[0], &path[4]),
            "the straight edge is blocked"
        );
        assert!(path.windows(2).all(|w| p.edge_valid(&w[0], &w[1])));
        // the greedy pass alone (no random shortcut): (0,0) (1,0.6) (1,0), 1.766
        let mut rng = rand_pcg::Pcg64::seed_from_u64(0);
        let greedy = shortcut(&p, &path, 0, &unlimited(), &mut rng);
        assert_eq!(
            greedy,
            vec![path[0].clone(), path[3].clone(), path[4].clone()]
        );
        let greedy_len = length(&greedy);
        assert!((greedy_len - (1.36f64.sqrt() + 0.6)).abs() < 1e-12);
        let mut best = f64::INFINITY;
        for seed in 0..8 {
            let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
            let out = shortcut(&p, &path, 50, &unlimited(), &mut rng);
            assert_eq!(out.first(), path.first());
            assert_eq!(out.last(), path.last());
            assert!(out.len() >= 3 && out.len() < path.len(), "{out:?}");
            assert!(
                out.windows(2).all(|w| p.edge_valid(&w[0], &w[1])),
                "{out:?}"
            );
            let l = length(&out);
            assert!(
                l > 1.0 && l <= greedy_len + 1e-12,
                "seed {seed}: {l} for {out:?}"
            );
            best = best.min(l);
        }
        // the random shortcuts find the symmetric way over the top, (0,0) (0.5,0.6) (1,0):
        // 2 sqrt(0.61) = 1.562, which the greedy pass alone never reaches
        assert!((best - 2.0 * 0.61f64.sqrt()).abs() < 1e-12, "{best}");
    }

    /// The disc world, counting the edges it is asked about.
    struct Counting {
        world: Discs,
        edges: std::cell::RefCell<Vec<(Config, Config)>>,
    }

    impl crate::planning::validity::StateValidity for Counting {
        fn is_valid(&self, q: &[f64]) -> bool {
            self.world.is_valid(q)
        }
    }

    impl crate::planning::validity::MotionValidity for Counting {
        fn motion_valid(&self, a: &[f64], b: &[f64]) -> bool {
            self.edges.borrow_mut().push((a.to_vec(), b.to_vec()));
            self.world.motion_valid(a, b)
        }
    }

    /// Shortcutting without the memory of failed edges: what `shortcut` must return.
    fn shortcut_checking_every_draw<V: Validity>(
        p: &Problem<V>,
        path: &[Config],
        iters: usize,
        rng: &mut impl Rng,
    ) -> Vec<Config> {
        let mut path = path.to_vec();
        for _ in 0..iters {
            if path.len() < 3 {
                break;
            }
            let i = rng.random_range(0..path.len() - 2);
            let j = rng.random_range(i + 2..path.len());
            if p.edge_valid(&path[i], &path[j]) {
                path.drain(i + 1..j);
            }
        }
        let mut k = 1;
        while k + 1 < path.len() {
            if p.edge_valid(&path[k - 1], &path[k + 1]) {
                path.remove(k);
            } else {
                k += 1;
            }
        }
        path
    }

    /// 13 waypoints 15 degrees apart on a half circle of radius 0.5 around a disc of radius
    /// 0.3: an edge skipping up to 7 steps (105 degrees) clears the disc, a longer one does
    /// not. At every seed, 200 draws check each edge at most once and return exactly what
    /// checking every draw returns, in far fewer edge checks.
    #[test]
    fn shortcut_checks_each_edge_once_and_returns_what_checking_every_draw_returns() {
        let path: Vec<Config> = (0..13)
            .map(|k| {
                let a = std::f64::consts::PI * (1.0 - k as f64 / 12.0);
                vec![0.5 * a.cos(), 0.5 * a.sin()]
            })
            .collect();
        let p = Problem {
            validity: Counting {
                world: Discs {
                    discs: vec![([0.0, 0.0], 0.3)],
                },
                edges: Default::default(),
            },
            start: path[0].clone(),
            goal: path[12].clone(),
            bounds: vec![(-2.0, 2.0); 2],
        };
        assert!(path.windows(2).all(|w| p.edge_valid(&w[0], &w[1])));
        assert!(p.edge_valid(&path[0], &path[7]) && !p.edge_valid(&path[0], &path[8]));
        let (mut with_memory, mut every_draw) = (0, 0);
        for seed in 0..10 {
            p.validity.edges.borrow_mut().clear();
            let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
            let out = shortcut(&p, &path, 200, &unlimited(), &mut rng);
            {
                let edges = p.validity.edges.borrow();
                let mut seen = std::collections::HashSet::new();
                for (a, b) in edges.iter() {
                    let key: Vec<u64> = a.iter().chain(b).map(|x| x.to_bits()).collect();
                    assert!(
                        seen.insert(key),
                        "seed {seed}: {a:?} -> {b:?} checked twice"
                    );
                }
                with_memory += edges.len();
            }
            p.validity.edges.borrow_mut().clear();
            let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
            let every = shortcut_checking_every_draw(&p, &path, 200, &mut rng);
            every_draw += p.validity.edges.borrow().len();
            assert_eq!(out, every, "seed {seed}");
            // one edge cannot cover the half circle; two or three of at most 105 degrees do
            assert!((3..=4).contains(&out.len()), "seed {seed}: {out:?}");
            let world = problem(
                Discs {
                    discs: vec![([0.0, 0.0], 0.3)],
                },
                &path,
            );
            assert!(out.windows(2).all(|w| world.edge_valid(&w[0], &w[1])));
        }
        assert!(
            with_memory * 5 < every_draw,
            "{with_memory} edge checks with the memory, {every_draw} checking every draw"
        );
    }

    #[test]
    fn timing_respects_velocity_and_acceleration() {
        let path = vec![vec![0.0, 0.0], vec![1.0, 0.5], vec![1.0, 0.5 + 0.01]];
        let t = time_parameterize(&path, &[1.0, 2.0], &[None, None]);
        // segment 1: joint 0 needs 1 s at 1 rad/s, joint 1 0.25 s
        assert!((t[1] - 1.0).abs() < 1e-12);
        assert!((t[2] - 1.005).abs() < 1e-12);
        let t = time_parameterize(&path, &[1.0, 2.0], &[Some(2.0), Some(2.0)]);
        // 1 rad at v 1, a 2: accelerate 0.5 s, cruise 0.5 s, brake 0.5 s = 1.5 s
        assert!((t[1] - 1.5).abs() < 1e-12);
        // 0.01 rad never reaches v: 2 sqrt(0.01 / 2)
        assert!((t[2] - t[1] - 2.0 * (0.005f64).sqrt()).abs() < 1e-12);
    }
}
