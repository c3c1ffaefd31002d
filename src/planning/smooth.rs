//! Post-processing of a found path, which the paper lists as its limitation: shortcutting
//! that keeps validity (every new edge is checked with the planner's own motion check), and a
//! time parameterisation within the URDF velocity (and, when given, acceleration) limits.

use super::problem::Problem;
use super::space::{distance, Config};
use super::validity::Validity;
use rand::Rng;

/// Random shortcuts: pick two waypoints, replace what lies between with a straight edge
/// when that edge is valid. Then drop waypoints whose neighbours see each other.
pub fn shortcut<V: Validity, R: Rng>(
    p: &Problem<V>,
    path: &[Config],
    iters: usize,
    budget: &super::Budget,
    rng: &mut R,
) -> Vec<Config> {
    let mut path = path.to_vec();
    for _ in 0..iters {
        if path.len() < 3 || budget.expired() {
            break;
        }
        let i = rng.random_range(0..path.len() - 2);
        let j = rng.random_range(i + 2..path.len());
        if p.edge_valid(&path[i], &path[j]) {
            path.drain(i + 1..j);
        }
    }
    // greedy pass: skip every waypoint whose neighbours connect directly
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
            let tj = match amax[j] {
                Some(a) if a > 0.0 => {
                    if d >= v * v / a {
                        d / v + v / a
                    } else {
                        2.0 * (d / a).sqrt()
                    }
                }
                _ => d / v,
            };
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
