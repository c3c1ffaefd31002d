//! EST, the Expansive Space Tree (Hsu, Latombe and Motwani 1997), single-tree form from the
//! start. Instead of pulling the tree towards uniform samples as RRT does, EST picks a node
//! to expand with probability inversely proportional to how crowded its neighbourhood is,
//! then tries a random state near it. The tree spreads out from sparse regions, with no
//! nearest-neighbour bias towards large Voronoi cells, which is why it is a baseline here.
//!
//! Density is the number of tree nodes within `2 * s.range` of a node, itself included. It is
//! kept exact: each new node increments the count of every node in that ball. The weights
//! `1 / density` sit in a Fenwick (binary indexed) tree, so drawing a node and updating a
//! weight both take O(log n) rather than a scan over the whole tree per iteration.
//!
//! One addition to the paper: with probability `s.goal_bias` the chosen node is extended
//! towards the goal (by at most `s.range`) instead of towards a random nearby state. Hsu et
//! al. grow a second tree from the goal and join the two; with one tree and nothing pulling
//! it, the tree spreads in every direction, and in six dimensions it rarely comes within
//! `s.range` of the goal (on the window scene it did not, in 20 000 iterations, for a goal
//! 0.78 rad away). The node is still chosen by density, so the expansion stays EST's.

use super::budget::Budget;
use super::problem::{Problem, RawPlan, Settings};
use super::space::Config;
use super::tree::Tree;
use super::validity::Validity;
use rand::Rng;

/// EST from `p.start`, goal-biased as described above. One iteration per expansion
/// attempt. An invalid start fails at once; an invalid goal is never connected (every edge
/// to it checks its end state). info: `tree`.
pub fn plan<V: Validity, R: Rng>(
    p: &Problem<V>,
    s: &Settings,
    budget: &Budget,
    rng: &mut R,
) -> RawPlan {
    if !p.valid(&p.start) {
        let mut out = RawPlan::failed("search", 0);
        out.info.insert("tree".into(), 0.into());
        return out;
    }
    let radius = 2.0 * s.range;
    let mut tree = Tree::new(&p.start);
    let mut density: Vec<u32> = vec![1];
    let mut weights = Fenwick::default();
    weights.push(1.0);
    let mut iters = 0u64;
    let mut path = p.reach_goal(&tree, 0, s.range);
    while path.is_none() && !budget.done(iters) {
        iters += 1;
        let n = weights.find(rng.random::<f64>() * weights.total());
        let target = if rng.random::<f64>() < s.goal_bias {
            p.goal.clone()
        } else {
            sample_near(tree.node(n), s.range, &p.bounds, rng)
        };
        let Some(q) = p.extend(tree.node(n), &target, s.range) else {
            continue;
        };
        let near = tree.within(&q, radius);
        let i = tree.add(&q, n);
        for &j in &near {
            let c = density[j] as f64;
            weights.add(j, 1.0 / (c + 1.0) - 1.0 / c);
            density[j] += 1;
        }
        density.push(near.len() as u32 + 1);
        weights.push(1.0 / (near.len() as f64 + 1.0));
        path = p.reach_goal(&tree, i, s.range);
    }
    RawPlan::search(path, iters, &[("tree", tree.len().into())])
}

/// A uniform state in the ball of radius `r` around `c` (Gaussian direction, radius
/// r * u^(1/d)), clamped to `bounds`. Clamping moves each coordinate towards `c`'s side, so
/// the result stays within `r` of `c`.
fn sample_near<R: Rng>(c: &[f64], r: f64, bounds: &[(f64, f64)], rng: &mut R) -> Config {
    let dir: Vec<f64> = (0..c.len()).map(|_| gaussian(rng)).collect();
    let norm = dir.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-300);
    let rad = r * rng.random::<f64>().powf(1.0 / c.len().max(1) as f64);
    c.iter()
        .zip(&dir)
        .zip(bounds)
        .map(|((&x, &u), &(lo, hi))| (x + u / norm * rad).clamp(lo, hi.max(lo)))
        .collect()
}

/// A standard normal deviate (Box-Muller; `rand` alone has no normal distribution).
fn gaussian<R: Rng>(rng: &mut R) -> f64 {
    let u1 = 1.0 - rng.random::<f64>(); // (0, 1]
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Prefix sums of non-negative weights with O(log n) append, update and weighted draw.
/// `t` is 1-based: `t[i]` holds the sum of the weights in (i - lowbit(i), i].
#[derive(Default)]
struct Fenwick {
    t: Vec<f64>,
}

fn lowbit(i: usize) -> usize {
    i & i.wrapping_neg()
}

impl Fenwick {
    fn len(&self) -> usize {
        self.t.len().saturating_sub(1)
    }

    /// Appends a weight (index = previous length).
    fn push(&mut self, w: f64) {
        if self.t.is_empty() {
            self.t.push(0.0);
        }
        let i = self.t.len();
        // the new cell covers (i - lowbit(i), i]: the new weight plus the cells tiling the rest
        let mut s = w;
        let stop = i - lowbit(i);
        let mut j = i - 1;
        while j > stop {
            s += self.t[j];
            j -= lowbit(j);
        }
        self.t.push(s);
    }

    /// Adds `delta` to weight `idx` (0-based).
    fn add(&mut self, idx: usize, delta: f64) {
        let mut i = idx + 1;
        while i < self.t.len() {
            self.t[i] += delta;
            i += lowbit(i);
        }
    }

    /// Sum of the first `n` weights.
    fn prefix(&self, n: usize) -> f64 {
        let mut s = 0.0;
        let mut i = n;
        while i > 0 {
            s += self.t[i];
            i -= lowbit(i);
        }
        s
    }

    fn total(&self) -> f64 {
        self.prefix(self.len())
    }

    /// The 0-based index k with prefix(k) <= u < prefix(k + 1), for u in [0, total); a draw
    /// with u uniform in [0, total) picks k with probability weight(k) / total.
    fn find(&self, mut u: f64) -> usize {
        let n = self.len();
        let mut pos = 0;
        let mut step = if n == 0 {
            0
        } else {
            1 << (usize::BITS - 1 - n.leading_zeros())
        };
        while step > 0 {
            let next = pos + step;
            if next <= n && self.t[next] <= u {
                pos = next;
                u -= self.t[next];
            }
            step >>= 1;
        }
        pos.min(n.saturating_sub(1))
    }
}

#[cfg(test)]
mod tests {
    use super::super::rrt::tests::{
        blocked_goal_fails, finds_a_detour, finds_path_deterministically,
    };
    use super::Fenwick;
    use rand::{Rng, SeedableRng};

    #[test]
    fn est_finds_a_valid_deterministic_path() {
        finds_path_deterministically("est", super::plan);
    }

    #[test]
    fn est_finds_a_detour() {
        finds_a_detour("est", super::plan);
    }

    #[test]
    fn est_fails_on_a_goal_in_collision() {
        blocked_goal_fails("est", super::plan);
    }

    #[test]
    fn fenwick_matches_a_scan() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        let mut f = Fenwick::default();
        let mut w: Vec<f64> = Vec::new();
        for _ in 0..300 {
            let x = rng.random_range(0.1..1.0);
            f.push(x);
            w.push(x);
            let j = rng.random_range(0..w.len());
            let d = rng.random_range(-0.05..0.05);
            f.add(j, d);
            w[j] += d;
            for n in [0, w.len() / 2, w.len()] {
                assert!((f.prefix(n) - w[..n].iter().sum::<f64>()).abs() < 1e-9);
            }
            let u = rng.random::<f64>() * f.total();
            let k = f.find(u);
            let before: f64 = w[..k].iter().sum();
            assert!(
                before <= u + 1e-9 && u < before + w[k] + 1e-9,
                "find({u}) = {k}"
            );
        }
    }

    #[test]
    fn samples_stay_in_the_ball_and_bounds() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(2);
        let bounds = vec![(-1.0, 1.0); 6];
        let c = vec![0.95, 0.0, -0.95, 0.5, 0.0, 0.0];
        for _ in 0..1000 {
            let q = super::sample_near(&c, 0.2, &bounds, &mut rng);
            assert!(crate::planning::space::distance(&q, &c) <= 0.2 + 1e-12);
            assert!(q.iter().all(|x| (-1.0..=1.0).contains(x)));
        }
    }
}
