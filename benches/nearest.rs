//! Nearest-neighbour queries as a tree planner makes them (`cargo bench --no-default-features
//! --bench nearest`): insert a random 6-D configuration, query the nearest of the next
//! sample, repeat. The planners' k-d tree (with its linear scan below
//! `kdtree::SCAN_BELOW` points), the same tree forced to search, a plain scan, kiddo's
//! mutable tree (fixed dimension 6), and the planners' `Tree`, which scans while small and
//! asks kiddo beyond, at tree sizes a planner reaches.

use kiddo::{MutableKdTree, SquaredEuclidean};
use rand::{Rng, SeedableRng};
use std::time::Instant;
use tapom::planning::kdtree::KdTree;
use tapom::planning::tree::Tree;

const DIM: usize = 6;

fn points(n: usize, seed: u64) -> Vec<[f64; DIM]> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            std::array::from_fn(|_| rng.random_range(-std::f64::consts::TAU..std::f64::consts::TAU))
        })
        .collect()
}

/// Nanoseconds per (insert + nearest query), over a run that grows the tree to `n`.
fn time(n: usize, mut step: impl FnMut(&[f64; DIM], &[f64; DIM]) -> usize) -> f64 {
    let pts = points(n, 1);
    let qs = points(n, 2);
    let t = Instant::now();
    let mut sink = 0;
    for (p, q) in pts.iter().zip(&qs) {
        sink += step(p, q);
    }
    std::hint::black_box(sink);
    t.elapsed().as_nanos() as f64 / n as f64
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
        let mut kt: MutableKdTree<f64, DIM> = MutableKdTree::default();
        let mut count = 0u32;
        let kiddo = time(n, |p, q| {
            kt.add(p, count).expect("kiddo insert");
            count += 1;
            kt.query(q)
                .nearest_one::<SquaredEuclidean<f64>>()
                .execute()
                .item as usize
        });
        let mut tree: Option<Tree> = None;
        let planner = time(n, |p, q| match &mut tree {
            None => {
                tree = Some(Tree::new(p));
                0
            }
            Some(t) => {
                let i = t.add(p, 0);
                i + t.nearest(q)
            }
        });
        println!("{n:>7} | {ours:>14.0} {search:>14.0} {scan:>14.0} {kiddo:>14.0} {planner:>14.0}");
    }
}
