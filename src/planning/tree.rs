//! A search tree in joint space: nodes stored in the k-d tree's flat buffer, parent links
//! beside them. Nearest queries, the planners' hottest call after the checker, go to a
//! linear scan while the tree is small, then to a forest of static k-d trees with boxed
//! cells ([`super::forest`]) over the same buffer. On the crowded trees that planners grow
//! in front of narrow passages it answers 5x (`pd`'s long runs) to 45x faster than kiddo's
//! incremental tree did; on nodes spread as uniformly as the queries it is 1.5-1.8x slower
//! (`benches/nearest.rs`), where the queries cost little either way. The incremental k-d
//! tree still answers the radius queries of EST and RRT*.

use super::forest::Forest;
use super::kdtree::{KdTree, SCAN_BELOW};
use super::space::Config;

#[derive(Debug)]
pub struct Tree {
    kd: KdTree,
    forest: Forest,
    /// Parent of each node (`u32::MAX` for the root).
    parent: Vec<u32>,
}

const ROOT: u32 = u32::MAX;

impl Tree {
    pub fn new(root: &[f64]) -> Tree {
        let mut kd = KdTree::new(root.len());
        kd.insert(root);
        let mut forest = Forest::new(root.len());
        forest.grow(kd.data());
        Tree {
            kd,
            forest,
            parent: vec![ROOT],
        }
    }

    pub fn len(&self) -> usize {
        self.parent.len()
    }

    pub fn is_empty(&self) -> bool {
        self.parent.is_empty()
    }

    /// Node `i`'s configuration.
    #[inline]
    pub fn node(&self, i: usize) -> &[f64] {
        self.kd.point(i)
    }

    pub fn parent(&self, i: usize) -> Option<usize> {
        let p = self.parent[i];
        (p != ROOT).then_some(p as usize)
    }

    /// Moves node `i` under `parent` (RRT*'s rewiring).
    pub fn set_parent(&mut self, i: usize, parent: usize) {
        self.parent[i] = parent as u32;
    }

    pub fn add(&mut self, q: &[f64], parent: usize) -> usize {
        let i = self.kd.insert(q);
        self.forest.grow(self.kd.data());
        self.parent.push(parent as u32);
        i
    }

    pub fn nearest(&self, q: &[f64]) -> usize {
        let found = if self.len() < SCAN_BELOW {
            Some(self.kd.scan(q))
        } else {
            self.forest.nearest(self.kd.data(), q)
        };
        found.unwrap_or(0)
    }

    pub fn k_nearest(&self, q: &[f64], k: usize) -> Vec<usize> {
        self.kd.k_nearest(q, k)
    }

    pub fn within(&self, q: &[f64], r: f64) -> Vec<usize> {
        self.kd.within(q, r)
    }

    /// Configurations from the root to node `i`.
    pub fn path_to(&self, i: usize) -> Vec<Config> {
        let mut out = vec![self.node(i).to_vec()];
        let mut k = i;
        while let Some(p) = self.parent(k) {
            out.push(self.node(p).to_vec());
            k = p;
        }
        out.reverse();
        out
    }

    /// Every node, as configurations (for events and drawing).
    pub fn configs(&self) -> Vec<Config> {
        (0..self.len()).map(|i| self.node(i).to_vec()).collect()
    }

    /// Every node's parent (for events and drawing).
    pub fn parents(&self) -> Vec<Option<usize>> {
        (0..self.len()).map(|i| self.parent(i)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The nearest node is the scan's at every size, in the robots' dimensions and others.
    #[test]
    fn nearest_agrees_with_a_scan_in_every_dimension() {
        for dim in [2, 5, 6, 7] {
            let mut rng = rand_pcg::Pcg64::seed_from_u64(dim as u64);
            let mut pt = || -> Vec<f64> { (0..dim).map(|_| rng.random_range(-3.0..3.0)).collect() };
            let mut t = Tree::new(&pt());
            for n in 1..2000 {
                let q = pt();
                let parent = t.nearest(&q);
                assert_eq!(parent, t.kd.scan(&q), "dim {dim}, {n} nodes");
                t.add(&q, parent);
            }
        }
    }
}
