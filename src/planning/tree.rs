//! A search tree in joint space: nodes stored in the k-d tree's flat buffer, parent links
//! beside them. Nearest queries, the planners' hottest call after the checker, go to a
//! linear scan while the tree is small, then to kiddo's k-d tree for 6- and 7-joint robots
//! (three times faster than our own at a thousand nodes, `benches/nearest.rs`), which keeps
//! its own copy of the points in its buckets; other dimensions use our k-d tree.

use super::kdtree::{KdTree, SCAN_BELOW};
use super::space::Config;
use kiddo::{MutableKdTree, SquaredEuclidean};

/// kiddo's tree for the dimensions robots have; node indices as items.
enum Fast {
    D6(Box<MutableKdTree<f64, 6>>),
    D7(Box<MutableKdTree<f64, 7>>),
}

impl Fast {
    fn new(dim: usize) -> Option<Fast> {
        match dim {
            6 => Some(Fast::D6(Box::default())),
            7 => Some(Fast::D7(Box::default())),
            _ => None,
        }
    }

    /// Adds point `i`; false when kiddo refuses it (then the tree stops using kiddo).
    fn add(&mut self, q: &[f64], i: usize) -> bool {
        match self {
            Fast::D6(t) => q
                .try_into()
                .is_ok_and(|p: &[f64; 6]| t.add(p, i as u32).is_ok()),
            Fast::D7(t) => q
                .try_into()
                .is_ok_and(|p: &[f64; 7]| t.add(p, i as u32).is_ok()),
        }
    }

    fn nearest(&self, q: &[f64]) -> Option<usize> {
        Some(match self {
            Fast::D6(t) => {
                let p: &[f64; 6] = q.try_into().ok()?;
                t.query(p)
                    .nearest_one::<SquaredEuclidean<f64>>()
                    .execute()
                    .item as usize
            }
            Fast::D7(t) => {
                let p: &[f64; 7] = q.try_into().ok()?;
                t.query(p)
                    .nearest_one::<SquaredEuclidean<f64>>()
                    .execute()
                    .item as usize
            }
        })
    }
}

impl std::fmt::Debug for Fast {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("kiddo")
    }
}

#[derive(Debug)]
pub struct Tree {
    kd: KdTree,
    fast: Option<Fast>,
    /// Parent of each node (`u32::MAX` for the root).
    parent: Vec<u32>,
}

const ROOT: u32 = u32::MAX;

impl Tree {
    pub fn new(root: &[f64]) -> Tree {
        let mut kd = KdTree::new(root.len());
        kd.insert(root);
        let mut fast = Fast::new(root.len());
        if let Some(f) = &mut fast {
            if !f.add(root, 0) {
                fast = None;
            }
        }
        Tree {
            kd,
            fast,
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
        if let Some(f) = &mut self.fast {
            if !f.add(q, i) {
                self.fast = None;
            }
        }
        self.parent.push(parent as u32);
        i
    }

    pub fn nearest(&self, q: &[f64]) -> usize {
        let found = if self.len() < SCAN_BELOW {
            Some(self.kd.scan(q))
        } else if let Some(f) = &self.fast {
            f.nearest(q)
        } else {
            self.kd.nearest_by_search(q)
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

    /// The nearest node is the same through the scan, kiddo (6 and 7 joints) and our k-d
    /// tree (other dimensions), at every size.
    #[test]
    fn nearest_agrees_with_a_scan_in_every_dimension() {
        for dim in [2, 6, 7] {
            let mut rng = rand_pcg::Pcg64::seed_from_u64(dim as u64);
            let mut pt = || -> Vec<f64> { (0..dim).map(|_| rng.random_range(-3.0..3.0)).collect() };
            let mut t = Tree::new(&pt());
            for n in 1..2000 {
                let q = pt();
                let parent = t.nearest(&q);
                assert_eq!(parent, t.kd.scan(&q), "dim {dim}, {n} nodes");
                t.add(&q, parent);
            }
            assert_eq!(t.fast.is_some(), dim >= 6);
        }
    }
}
