//! RRT-Connect (Kuffner and LaValle 2000): two trees, one from each end, each step extends
//! one tree towards a random sample and then greedily connects the other to the new node.
//! TAPOM's BiRRT segments are this planner under a budget.
//!
//! The loop allocates nothing: the sample and the new state are scratch buffers made once
//! per solve (OMPL's RRTConnect does the same), and the trees keep their nodes in one flat
//! buffer each. Each extension is one motion check, which covers the new state.

use super::budget::Budget;
use super::problem::{Problem, RawPlan, Settings};
use super::space::{distance, sample_into, Config};
use super::tree::Tree;
use super::validity::Validity;
use rand::Rng;

enum Step {
    Trapped,
    Advanced(usize),
    Reached(usize),
}

/// One step of tree `t` towards `target`, from `from` when the caller knows the tree's
/// nearest node to it, else from the nearest.
fn extend<V: Validity>(
    p: &Problem<V>,
    range: f64,
    t: &mut Tree,
    target: &[f64],
    from: Option<usize>,
    scratch: &mut Config,
) -> Step {
    let n = from.unwrap_or_else(|| t.nearest(target));
    if !p.extend_into(t.node(n), target, range, scratch) {
        return Step::Trapped;
    }
    let reached = distance(scratch, target) < 1e-9;
    let i = t.add(scratch, n);
    if reached {
        Step::Reached(i)
    } else {
        Step::Advanced(i)
    }
}

fn connect<V: Validity>(
    p: &Problem<V>,
    range: f64,
    t: &mut Tree,
    target: &[f64],
    budget: &Budget,
    iters: &mut u64,
    scratch: &mut Config,
) -> Option<usize> {
    // After a step that advanced, the new node is the tree's nearest to the target: it lies
    // `range` closer to it than the node it grew from, which was nearer than every other.
    // So only the first step asks the k-d tree (the same nodes as asking every time; in a
    // narrow passage a connection advances many steps, and those queries were most of a
    // long run's time).
    let mut from = None;
    loop {
        match extend(p, range, t, target, from, scratch) {
            Step::Reached(i) => return Some(i),
            Step::Advanced(i) => {
                from = Some(i);
                *iters += 1;
                if budget.expired() {
                    return None;
                }
            }
            Step::Trapped => return None,
        }
    }
}

/// A BiRRT search that can be resumed: its two trees survive between calls, so a segment
/// that failed within one budget continues from where it stopped when given a larger one
/// (TAPOM's retries and its start -> goal fallback spend nothing twice).
pub struct BiRrt {
    ta: Tree,
    tb: Tree,
    swapped: bool,
    /// Iterations run so far, over every call.
    pub iterations: u64,
    /// The direct edge was tried (once per search).
    direct_tried: bool,
    scratch: (Config, Config, Config),
}

impl BiRrt {
    pub fn new(a: &[f64], b: &[f64]) -> BiRrt {
        BiRrt {
            ta: Tree::new(a),
            tb: Tree::new(b),
            swapped: false,
            iterations: 0,
            direct_tried: false,
            scratch: (Vec::new(), Vec::new(), Vec::new()),
        }
    }

    /// A search from `a` to the end of `chain`, whose second tree starts as the whole chain
    /// (each state's parent the next one): it may join the chain anywhere, and its path then
    /// follows the chain to its end. TAPOM joins a passage this way, wherever along its pull
    /// back the open space reaches it.
    pub fn to_chain(a: &[f64], chain: &[Config]) -> BiRrt {
        let last = chain.len() - 1;
        let mut tb = Tree::new(&chain[last]);
        let mut parent = 0;
        for q in chain[..last].iter().rev() {
            parent = tb.add(q, parent);
        }
        BiRrt {
            tb,
            ..BiRrt::new(a, &chain[last])
        }
    }

    /// Tree sizes (from a, from b).
    pub fn sizes(&self) -> (usize, usize) {
        if self.swapped {
            (self.tb.len(), self.ta.len())
        } else {
            (self.ta.len(), self.tb.len())
        }
    }

    /// Grows the trees until they meet or `budget` ends; its iteration count is this call's
    /// (not the total). Returns the path a -> b.
    pub fn run<V: Validity, R: Rng>(
        &mut self,
        p: &Problem<V>,
        s: &Settings,
        bounds: &[(f64, f64)],
        budget: &Budget,
        rng: &mut R,
    ) -> Option<Vec<Config>> {
        if !self.direct_tried {
            self.direct_tried = true;
            let (a, b) = (self.ta.node(0).to_vec(), self.tb.node(0).to_vec());
            if p.edge_valid(&a, &b) {
                return Some(if self.swapped { vec![b, a] } else { vec![a, b] });
            }
        }
        let mut iters = 0u64;
        let (qr, qn, scratch) = &mut self.scratch;
        let result = loop {
            if budget.done(iters) {
                break None;
            }
            iters += 1;
            sample_into(bounds, rng, qr);
            let new = match extend(p, s.range, &mut self.ta, qr, None, scratch) {
                Step::Trapped => None,
                Step::Advanced(i) | Step::Reached(i) => Some(i),
            };
            if let Some(i) = new {
                qn.clear();
                qn.extend_from_slice(self.ta.node(i));
                if let Some(j) = connect(p, s.range, &mut self.tb, qn, budget, &mut iters, scratch)
                {
                    let mut pa = self.ta.path_to(i);
                    let mut pb = self.tb.path_to(j);
                    pb.reverse();
                    pa.extend(pb.into_iter().skip(1));
                    if self.swapped {
                        pa.reverse();
                    }
                    break Some(pa);
                }
            }
            std::mem::swap(&mut self.ta, &mut self.tb);
            self.swapped = !self.swapped;
        };
        self.iterations += iters;
        result
    }
}

/// Grows trees from `a` and `b` until they meet or the budget ends; samples in `bounds`.
/// Returns the path a -> b and the iteration count; also the final tree sizes.
pub fn bi_rrt<V: Validity, R: Rng>(
    p: &Problem<V>,
    s: &Settings,
    a: &[f64],
    b: &[f64],
    bounds: &[(f64, f64)],
    budget: &Budget,
    rng: &mut R,
) -> (Option<Vec<Config>>, u64, (usize, usize)) {
    let mut search = BiRrt::new(a, b);
    let path = search.run(p, s, bounds, budget, rng);
    (path, search.iterations, search.sizes())
}

/// The baseline: RRT-Connect from start to goal over the whole joint space.
pub fn plan<V: Validity, R: Rng>(
    p: &Problem<V>,
    s: &Settings,
    budget: &Budget,
    rng: &mut R,
) -> RawPlan {
    let (path, iterations, (na, nb)) = bi_rrt(p, s, &p.start, &p.goal, &p.bounds, budget, rng);
    RawPlan::search(
        path,
        iterations,
        &[("start_tree", na.into()), ("goal_tree", nb.into())],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::validity::{AllValid, Counting, Discs, MotionValidity};
    use rand::SeedableRng;

    fn square() -> Vec<(f64, f64)> {
        vec![(-5.0, 5.0), (-5.0, 5.0)]
    }

    #[test]
    fn on_an_all_valid_space_the_direct_edge_is_the_path() {
        let p = Problem {
            validity: Counting::<AllValid>::default(),
            start: vec![-4.0, -4.0],
            goal: vec![4.0, 4.0],
            bounds: square(),
        };
        let s = Settings {
            range: 0.5,
            goal_bias: 0.0,
            prm_k: 5,
        };
        let out = plan(
            &p,
            &s,
            &Budget::iterations(100),
            &mut rand_pcg::Pcg64::seed_from_u64(1),
        );
        assert_eq!(out.path, Some(vec![p.start.clone(), p.goal.clone()]));
        assert_eq!((p.validity.motions.get(), p.validity.states.get()), (1, 0));
    }

    /// A wall of discs with one gap: the path goes through the gap, every edge of it is
    /// valid, no step is longer than the range, and a seed gives one path.
    #[test]
    fn threads_the_gap_in_a_wall_of_discs() {
        let mut discs = Vec::new();
        // from y = -5.2 to 5.2 (beyond the bounds), discs 0.4 apart overlapping
        for k in -13..=13 {
            let y = k as f64 * 0.4;
            if y.abs() > 0.3 {
                discs.push(([0.0, y], 0.21));
            }
        }
        let world = Discs { discs };
        let p = Problem {
            validity: Counting {
                inner: &world,
                states: Default::default(),
                motions: Default::default(),
            },
            start: vec![-3.0, 2.0],
            goal: vec![3.0, 2.5],
            bounds: square(),
        };
        assert!(!p.edge_valid(&p.start, &p.goal));
        let s = Settings {
            range: 0.3,
            goal_bias: 0.0,
            prm_k: 5,
        };
        let run = |seed| {
            plan(
                &p,
                &s,
                &Budget::iterations(20_000),
                &mut rand_pcg::Pcg64::seed_from_u64(seed),
            )
        };
        let out = run(3);
        let path = out.path.clone().expect("a path through the gap");
        assert_eq!(
            (path[0].clone(), path[path.len() - 1].clone()),
            (p.start.clone(), p.goal.clone())
        );
        for w in path.windows(2) {
            assert!(world.motion_valid(&w[0], &w[1]));
            assert!(distance(&w[0], &w[1]) <= s.range + 1e-12);
        }
        // it crosses x = 0 through the gap (|y| < 0.4 - 0.21)
        let crossing = path
            .windows(2)
            .find(|w| w[0][0] < 0.0 && w[1][0] >= 0.0)
            .unwrap();
        let y = crossing[0][1]
            + (crossing[1][1] - crossing[0][1]) * (-crossing[0][0])
                / (crossing[1][0] - crossing[0][0]);
        assert!(y.abs() < 0.19, "{crossing:?}");
        // one motion check per extension, never a separate state check
        assert_eq!(p.validity.states.get(), 0);
        assert_eq!(run(3).path, out.path);
    }
}
