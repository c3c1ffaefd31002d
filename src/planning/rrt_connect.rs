//! RRT-Connect (Kuffner and LaValle 2000): two trees, one from each end, each step extends
//! one tree towards a random sample and then greedily connects the other to the new node.
//! TAPOM's BiRRT segments are this planner under a budget.

use super::budget::Budget;
use super::problem::{Problem, RawPlan};
use super::space::{distance, sample, Config};
use super::tree::Tree;
use rand::Rng;

enum Step {
    Trapped,
    Advanced(usize),
    Reached(usize),
}

fn extend(p: &Problem, t: &mut Tree, target: &[f64]) -> Step {
    let n = t.nearest(target);
    match p.extend(&t.nodes[n], target) {
        None => Step::Trapped,
        Some(q) => {
            let reached = distance(&q, target) < 1e-9;
            let i = t.add(q, n);
            if reached {
                Step::Reached(i)
            } else {
                Step::Advanced(i)
            }
        }
    }
}

fn connect(
    p: &Problem,
    t: &mut Tree,
    target: &[f64],
    budget: &Budget,
    iters: &mut u64,
) -> Option<usize> {
    loop {
        match extend(p, t, target) {
            Step::Reached(i) => return Some(i),
            Step::Advanced(_) => {
                *iters += 1;
                if budget.expired() {
                    return None;
                }
            }
            Step::Trapped => return None,
        }
    }
}

/// Grows trees from `a` and `b` until they meet or the budget ends; samples in `bounds`.
/// Returns the path a -> b and the iteration count; also the final tree sizes.
pub fn bi_rrt<R: Rng>(
    p: &Problem,
    a: &[f64],
    b: &[f64],
    bounds: &[(f64, f64)],
    budget: &Budget,
    rng: &mut R,
) -> (Option<Vec<Config>>, u64, (usize, usize)) {
    if p.edge_valid(a, b) {
        return (Some(vec![a.to_vec(), b.to_vec()]), 0, (1, 1));
    }
    let mut ta = Tree::new(a.to_vec());
    let mut tb = Tree::new(b.to_vec());
    let mut swapped = false;
    let mut iters = 0u64;
    while !budget.done(iters) {
        iters += 1;
        let qr = sample(bounds, rng);
        let new = match extend(p, &mut ta, &qr) {
            Step::Trapped => None,
            Step::Advanced(i) | Step::Reached(i) => Some(i),
        };
        if let Some(i) = new {
            let q = ta.nodes[i].clone();
            if let Some(j) = connect(p, &mut tb, &q, budget, &mut iters) {
                let mut pa = ta.path_to(i);
                let mut pb = tb.path_to(j);
                pb.reverse();
                pa.extend(pb.into_iter().skip(1));
                if swapped {
                    pa.reverse();
                }
                let sizes = if swapped {
                    (tb.len(), ta.len())
                } else {
                    (ta.len(), tb.len())
                };
                return (Some(pa), iters, sizes);
            }
        }
        std::mem::swap(&mut ta, &mut tb);
        swapped = !swapped;
    }
    let sizes = if swapped {
        (tb.len(), ta.len())
    } else {
        (ta.len(), tb.len())
    };
    (None, iters, sizes)
}

/// The baseline: RRT-Connect from start to goal over the whole joint space.
pub fn plan<R: Rng>(p: &Problem, budget: &Budget, rng: &mut R) -> RawPlan {
    let (path, iterations, (na, nb)) = bi_rrt(p, &p.start, &p.goal, &p.bounds, budget, rng);
    RawPlan::search(
        path,
        iterations,
        &[("start_tree", na.into()), ("goal_tree", nb.into())],
    )
}
