//! RRT* (Karaman and Frazzoli 2011), the asymptotically optimal baseline. It grows like RRT
//! (goal-biased samples, extension by at most `s.range`), but every new node takes the
//! parent that gives it the lowest cost-to-come among the tree nodes within a shrinking
//! radius r, and then offers itself as a cheaper parent to those same nodes (rewiring).
//! Cost is joint-space path length, the same metric as `space::distance`.
//!
//! The radius is r(n) = min(gamma * (ln n / n)^(1/d), 3 * s.range) for a tree of n nodes in
//! d dimensions. gamma is the paper's lower bound for asymptotic optimality,
//! gamma = 2 (1 + 1/d)^(1/d) (mu / zeta_d)^(1/d), with mu the volume of the sampling box
//! (an upper bound on the free volume, so the bound holds strictly whenever there are
//! obstacles) and zeta_d the volume of the unit d-ball. For a 6-joint arm with ±2π limits
//! (the UR5e's elbow has ±π) that gives gamma ≈ 17.5 and r(n) above 0.6 rad until n is
//! past 10^10, so in practice the cap of 3 * `s.range` sets the neighbourhood; it keeps the
//! per-node edge checks bounded, which the uncapped radius would not.
//!
//! RRT* is anytime: run longer, it keeps improving its solution. Here it returns the first
//! solution found, so that its run time is comparable with the other planners' (all of which
//! stop at their first path). That first solution already benefits from the rewiring done so
//! far; the goal itself takes the cheapest valid parent within r. The optimality guarantee
//! is therefore not exercised: this baseline measures what RRT*'s extra edge checks cost and
//! how much shorter its first path is.

use super::budget::Budget;
use super::problem::{Problem, RawPlan, Settings};
use super::space::{distance, path_length, Config};
use super::tree::Tree;
use super::validity::Validity;
use rand::Rng;

/// Smaller cost improvements than this do not trigger a rewire (avoids churn on ties).
const EPS: f64 = 1e-9;

/// RRT* from `p.start`, stopping at the first solution. One iteration per sample. An invalid
/// start fails at once; an invalid goal is never connected (every edge to it checks its end
/// state). info: `tree` (node count) and `cost` (the path's length, null without a path).
pub fn plan<V: Validity, R: Rng>(
    p: &Problem<V>,
    s: &Settings,
    budget: &Budget,
    rng: &mut R,
) -> RawPlan {
    if !p.valid(&p.start) {
        let mut out = RawPlan::failed("search", 0);
        out.info.insert("tree".into(), 0.into());
        out.info.insert("cost".into(), serde_json::Value::Null);
        return out;
    }
    let (t, path, iters) = grow(p, s, budget, rng);
    let mut out = RawPlan {
        path,
        iterations: iters,
        failed_stage: None,
        info: Default::default(),
    };
    out.info.insert("tree".into(), t.tree.len().into());
    match &out.path {
        Some(path) => {
            out.info.insert("cost".into(), path_length(path).into());
        }
        None => {
            out.info.insert("cost".into(), serde_json::Value::Null);
            out.failed_stage = Some("search".into());
        }
    }
    out
}

/// The search loop: the tree, the first path (if any) and the iteration count.
fn grow<V: Validity, R: Rng>(
    p: &Problem<V>,
    s: &Settings,
    budget: &Budget,
    rng: &mut R,
) -> (Star, Option<Vec<Config>>, u64) {
    let gamma = gamma_rrt_star(&p.bounds);
    let dim = p.bounds.iter().filter(|(lo, hi)| hi > lo).count().max(1);
    let mut t = Star {
        tree: Tree::new(&p.start),
        cost: vec![0.0],
        children: vec![Vec::new()],
    };
    let mut iters = 0u64;
    let mut path = t.reach_goal(p, s, 0, radius(gamma, dim, 2, s.range));
    while path.is_none() && !budget.done(iters) {
        iters += 1;
        let target = p.biased_sample(s.goal_bias, rng);
        let n = t.tree.nearest(&target);
        let Some(q) = p.extend(t.tree.node(n), &target, s.range) else {
            continue;
        };
        let r = radius(gamma, dim, t.tree.len() + 1, s.range);
        let mut near = t.tree.within(&q, r);
        if !near.contains(&n) {
            near.push(n);
        }
        let i = t.insert(p, q, n, &near);
        t.rewire(p, i, &near);
        path = t.reach_goal(p, s, i, r);
    }
    (t, path, iters)
}

/// The tree with cost-to-come per node and child lists, so a rewire can pass its cost
/// change down the subtree.
struct Star {
    tree: Tree,
    cost: Vec<f64>,
    children: Vec<Vec<usize>>,
}

impl Star {
    /// Adds `q` (reached from `nearest` by a valid edge) under the cheapest parent in `near`
    /// with a valid edge. Candidates are tried cheapest first and only while they beat the
    /// already-valid edge from `nearest`, so at most one edge check succeeds.
    fn insert<V: Validity>(
        &mut self,
        p: &Problem<V>,
        q: Config,
        nearest: usize,
        near: &[usize],
    ) -> usize {
        let mut best = (
            self.cost[nearest] + distance(self.tree.node(nearest), &q),
            nearest,
        );
        let mut cand: Vec<(f64, usize)> = near
            .iter()
            .filter(|&&j| j != nearest)
            .map(|&j| (self.cost[j] + distance(self.tree.node(j), &q), j))
            .filter(|&(c, _)| c < best.0 - EPS)
            .collect();
        cand.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (c, j) in cand {
            if p.edge_valid(self.tree.node(j), &q) {
                best = (c, j);
                break;
            }
        }
        let i = self.tree.add(&q, best.1);
        self.cost.push(best.0);
        self.children.push(Vec::new());
        self.children[best.1].push(i);
        i
    }

    /// Re-parents every node in `near` that is cheaper to reach through `i`.
    fn rewire<V: Validity>(&mut self, p: &Problem<V>, i: usize, near: &[usize]) {
        for &j in near {
            if Some(j) == self.tree.parent(i) || j == i {
                continue;
            }
            let c = self.cost[i] + distance(self.tree.node(i), self.tree.node(j));
            if c < self.cost[j] - EPS && p.edge_valid(self.tree.node(i), self.tree.node(j)) {
                self.reparent(j, i, c);
            }
        }
    }

    /// Moves `j` under `parent` at cost `c`, shifting the cost of `j`'s whole subtree.
    /// No cycle can form: a descendant of `j` costs at least cost(j) plus its distance, so it
    /// never offers `j` a cheaper route.
    fn reparent(&mut self, j: usize, parent: usize, c: f64) {
        if let Some(old) = self.tree.parent(j) {
            self.children[old].retain(|&x| x != j);
        }
        self.tree.set_parent(j, parent);
        self.children[parent].push(j);
        let delta = c - self.cost[j];
        let mut stack = vec![j];
        while let Some(k) = stack.pop() {
            self.cost[k] += delta;
            stack.extend_from_slice(&self.children[k]);
        }
    }

    /// When node `i` is the goal or sees it within `s.range` with a valid edge: the path to
    /// the goal through its cheapest valid parent among the nodes within `r` of it (`i`
    /// included). The last state is `p.goal` exactly.
    fn reach_goal<V: Validity>(
        &self,
        p: &Problem<V>,
        s: &Settings,
        i: usize,
        r: f64,
    ) -> Option<Vec<Config>> {
        let q = self.tree.node(i);
        let d = distance(q, &p.goal);
        if d < 1e-12 && i != 0 {
            // the new node is the goal; its parent was already chosen within r
            let mut path = self.tree.path_to(i);
            path.pop();
            path.push(p.goal.clone());
            return Some(path);
        }
        let sees_goal = d <= s.range && p.edge_valid(q, &p.goal);
        if !sees_goal {
            return None;
        }
        let mut best = (self.cost[i] + d, i);
        let mut cand: Vec<(f64, usize)> = self
            .tree
            .within(&p.goal, r)
            .into_iter()
            .filter(|&j| j != i)
            .map(|j| (self.cost[j] + distance(self.tree.node(j), &p.goal), j))
            .filter(|&(c, _)| c < best.0 - EPS)
            .collect();
        cand.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (c, j) in cand {
            if p.edge_valid(self.tree.node(j), &p.goal) {
                best = (c, j);
                break;
            }
        }
        let mut path = self.tree.path_to(best.1);
        path.push(p.goal.clone());
        Some(path)
    }
}

/// gamma = 2 (1 + 1/d)^(1/d) (mu / zeta_d)^(1/d) over the joints with a non-empty range
/// (mu: the box volume, zeta_d: the unit d-ball volume).
fn gamma_rrt_star(bounds: &[(f64, f64)]) -> f64 {
    let widths: Vec<f64> = bounds
        .iter()
        .map(|(lo, hi)| hi - lo)
        .filter(|&w| w > 0.0)
        .collect();
    let d = widths.len().max(1) as f64;
    let mu: f64 = widths.iter().product();
    2.0 * (1.0 + 1.0 / d).powf(1.0 / d) * (mu / unit_ball_volume(widths.len())).powf(1.0 / d)
}

/// Volume of the unit ball in `d` dimensions: zeta_0 = 1, zeta_1 = 2, zeta_d = zeta_{d-2} 2π/d.
fn unit_ball_volume(d: usize) -> f64 {
    let (mut z, mut k) = if d.is_multiple_of(2) {
        (1.0, 0)
    } else {
        (2.0, 1)
    };
    while k < d {
        k += 2;
        z *= std::f64::consts::TAU / k as f64;
    }
    z
}

/// r(n) = min(gamma (ln n / n)^(1/d), 3 * range), for n >= 2.
fn radius(gamma: f64, d: usize, n: usize, range: f64) -> f64 {
    let n = n.max(2) as f64;
    (gamma * (n.ln() / n).powf(1.0 / d as f64)).min(3.0 * range)
}

#[cfg(test)]
mod tests {
    use super::super::rrt::tests::{
        blocked_goal_fails, finds_a_detour, finds_path_deterministically, fixture, SETTINGS,
    };
    use super::super::space::{padded_box, path_length};
    use super::*;
    use rand::SeedableRng;
    use rand_pcg::Pcg64;

    #[test]
    fn rrt_star_finds_a_valid_deterministic_path() {
        finds_path_deterministically("rrt_star", plan);
    }

    #[test]
    fn rrt_star_finds_a_detour() {
        finds_a_detour("rrt_star", plan);
    }

    #[test]
    fn rrt_star_fails_on_a_goal_in_collision() {
        blocked_goal_fails("rrt_star", plan);
    }

    #[test]
    fn ball_volumes_and_radius() {
        assert!((unit_ball_volume(2) - std::f64::consts::PI).abs() < 1e-12);
        assert!((unit_ball_volume(3) - 4.0 / 3.0 * std::f64::consts::PI).abs() < 1e-12);
        assert!((unit_ball_volume(6) - std::f64::consts::PI.powi(3) / 6.0).abs() < 1e-12);
        // gamma = 2 (1 + 1/d)^(1/d) (mu / zeta_d)^(1/d), by hand: the unit square gives
        // 2 sqrt(1.5 / pi); the cube of side 2 gives 2 (4/3 * 8 / (4 pi / 3))^(1/3) =
        // 2 (8 / pi)^(1/3); a joint without range does not count as a dimension
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12 * b;
        let square = gamma_rrt_star(&[(0.0, 1.0), (0.0, 1.0)]);
        assert!(
            close(square, 2.0 * (1.5 / std::f64::consts::PI).sqrt()),
            "{square}"
        );
        let cube = gamma_rrt_star(&[(-1.0, 1.0); 3]);
        assert!(
            close(cube, 2.0 * (8.0 / std::f64::consts::PI).cbrt()),
            "{cube}"
        );
        let fixed = gamma_rrt_star(&[(0.0, 1.0), (0.5, 0.5), (0.0, 1.0)]);
        assert!(close(fixed, square), "{fixed}");
        let f = fixture();
        let g = gamma_rrt_star(&f.bounds);
        assert_eq!(radius(g, 6, 1000, 0.2), 3.0 * 0.2);
        // r(n) = gamma (ln n / n)^(1/d) below the cap
        let r = radius(square, 2, 10_000, 10.0);
        assert!(close(r, square * (10_000f64.ln() / 10_000.0).sqrt()), "{r}");
        assert!(radius(1.0, 6, 1_000_000, 0.2) < 0.6);
    }

    #[test]
    fn reported_cost_is_the_path_length() {
        let f = fixture();
        let p = f.problem(f.free_goal());
        let out = plan(
            &p,
            &SETTINGS,
            &Budget::iterations(20_000),
            &mut Pcg64::seed_from_u64(7),
        );
        let path = out.path.unwrap();
        let cost = out.info["cost"].as_f64().unwrap();
        assert!((cost - path_length(&path)).abs() < 1e-9);
        assert!(cost >= distance(&p.start, &p.goal) - 1e-9);
    }

    /// After rewiring, every node's cost is its parent's plus the edge, the child lists
    /// mirror the parent links, and every tree edge is valid.
    #[test]
    fn rewired_tree_stays_consistent() {
        let f = fixture();
        // a small box around the start, so the tree is dense enough to rewire often
        let mut p = f.problem(f.blocked_goal());
        let s = Settings {
            goal_bias: 0.0,
            ..SETTINGS
        };
        p.bounds = padded_box(std::slice::from_ref(&f.start), 0.4, &f.bounds);
        let (t, path, iters) = grow(
            &p,
            &s,
            &Budget::iterations(1500),
            &mut Pcg64::seed_from_u64(5),
        );
        assert!(path.is_none());
        assert_eq!(iters, 1500);
        let mut rewired = 0;
        for i in 1..t.tree.len() {
            let par = t.tree.parent(i).unwrap();
            let want = t.cost[par] + distance(t.tree.node(par), t.tree.node(i));
            assert!(
                (t.cost[i] - want).abs() < 1e-9,
                "node {i}: cost {} vs {want}",
                t.cost[i]
            );
            assert_eq!(t.children[par].iter().filter(|&&c| c == i).count(), 1);
            assert!(
                p.edge_valid(t.tree.node(par), t.tree.node(i)),
                "tree edge {par}-{i} invalid"
            );
            if par > i {
                rewired += 1;
            }
        }
        let listed: usize = t.children.iter().map(Vec::len).sum();
        assert_eq!(listed, t.tree.len() - 1);
        eprintln!(
            "rrt_star: {} nodes, {rewired} with a later parent",
            t.tree.len()
        );
        assert!(rewired > 0, "expected some rewiring to a later node");
    }
}
