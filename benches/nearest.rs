//! Nearest-neighbour queries as a tree planner makes them (`cargo bench --no-default-features
//! --bench nearest`): insert a random 6-D configuration, query the nearest of the next
//! sample, repeat. The planners' k-d tree (with its linear scan below
//! `kdtree::SCAN_BELOW` points), the same tree forced to search, a plain scan, kiddo's
//! mutable tree (fixed dimension 6), and the planners' `Tree`, which scans while small and
//! asks its forest of boxed k-d trees beyond (`planning::forest`), at tree sizes a planner
//! reaches. A second table crowds the nodes into a corner of the joint box (a tenth of each
//! joint's range) while the queries stay uniform over the whole box, as a tree planner's
//! samples are while its tree is stuck in front of a narrow passage.

use kiddo::{MutableKdTree, SquaredEuclidean};
use rand::{Rng, SeedableRng};
use std::time::Instant;
use tapom::planning::kdtree::KdTree;
use tapom::planning::tree::Tree;

const DIM: usize = 6;

/// `n` points uniform in a box of `share` of [-2 pi, 2 pi] per joint, at its low corner.
fn points(n: usize, seed: u64, share: f64) -> Vec<[f64; DIM]> {
    use std::f64::consts::TAU;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|_| std::array::from_fn(|_| -TAU + share * (rng.random_range(-TAU..TAU) + TAU)))
        .collect()
}

/// Nanoseconds per (insert + nearest query), over a run that grows the tree to `n`, its
/// nodes in `share` of the box (1: all of it), the queries uniform over all of it.
fn time_in(n: usize, share: f64, mut step: impl FnMut(&[f64; DIM], &[f64; DIM]) -> usize) -> f64 {
    let pts = points(n, 1, share);
    let qs = points(n, 2, 1.0);
    let t = Instant::now();
    let mut sink = 0;
    for (p, q) in pts.iter().zip(&qs) {
        sink += step(p, q);
    }
    std::hint::black_box(sink);
    t.elapsed().as_nanos() as f64 / n as f64
}

fn time(n: usize, step: impl FnMut(&[f64; DIM], &[f64; DIM]) -> usize) -> f64 {
    time_in(n, 1.0, step)
}

/// kiddo's mutable tree, as the planners used it before the forest.
fn kiddo_step() -> impl FnMut(&[f64; DIM], &[f64; DIM]) -> usize {
    let mut kt: MutableKdTree<f64, DIM> = MutableKdTree::default();
    let mut count = 0u32;
    move |p, q| {
        kt.add(p, count).expect("kiddo insert");
        count += 1;
        kt.query(q)
            .nearest_one::<SquaredEuclidean<f64>>()
            .execute()
            .item as usize
    }
}

/// The planners' `Tree`.
fn tree_step() -> impl FnMut(&[f64; DIM], &[f64; DIM]) -> usize {
    let mut tree: Option<Tree> = None;
    move |p, q| match &mut tree {
        None => {
            tree = Some(Tree::new(p));
            0
        }
        Some(t) => {
            let i = t.add(p, 0);
            i + t.nearest(q)
        }
    }
}

fn main() {
    println!(
        "{:>7} | {:>14} {:>14} {:>14} {:>14} {:>14}  (ns per insert + nearest)",
        "nodes", "tapom kd", "tapom search", "linear scan", "kiddo", "planning Tree"
    );
    for n in [100, 300, 1000, 3000, 10_000, 30_000] {
        let ours = time(n, |p, q| {
            thread_local!(static T: std::cell::RefCell<Option<KdTree>> = const { std::cell::RefCell::new(None) });
            T.with(|t| {
                let mut t = t.borrow_mut();
                let t = t.get_or_insert_with(|| KdTree::new(DIM));
                t.insert(p);
                t.nearest(q).unwrap_or(0)
            })
        });
        let mut kd = KdTree::new(DIM);
        let search = time(n, |p, q| {
            kd.insert(p);
            kd.nearest_by_search(q).unwrap_or(0)
        });
        let mut flat: Vec<[f64; DIM]> = Vec::new();
        let scan = time(n, |p, q| {
            flat.push(*p);
            let d2 = |a: &[f64; DIM]| a.iter().zip(q).map(|(x, y)| (x - y) * (x - y)).sum::<f64>();
            (0..flat.len())
                .min_by(|&a, &b| d2(&flat[a]).total_cmp(&d2(&flat[b])))
                .unwrap_or(0)
        });
        let kiddo = time(n, kiddo_step());
        let planner = time(n, tree_step());
        println!("{n:>7} | {ours:>14.0} {search:>14.0} {scan:>14.0} {kiddo:>14.0} {planner:>14.0}");
    }
    println!();
    println!(
        "{:>7} | {:>14} {:>14} {:>9}  (crowded nodes, uniform queries: ns per insert + nearest)",
        "nodes", "kiddo", "planning Tree", "ratio"
    );
    for n in [1000, 10_000, 100_000] {
        let kiddo = time_in(n, 0.1, kiddo_step());
        let planner = time_in(n, 0.1, tree_step());
        println!(
            "{n:>7} | {kiddo:>14.0} {planner:>14.0} {:>8.2}x",
            kiddo / planner
        );
    }
}
