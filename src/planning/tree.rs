//! A search tree in joint space: nodes, parent links and a k-d tree for nearest queries.

use super::kdtree::KdTree;
use super::space::Config;

#[derive(Clone, Debug)]
pub struct Tree {
    pub nodes: Vec<Config>,
    pub parent: Vec<Option<usize>>,
    kd: KdTree,
}

impl Tree {
    pub fn new(root: Config) -> Tree {
        let mut kd = KdTree::new(root.len());
        kd.insert(root.clone());
        Tree {
            nodes: vec![root],
            parent: vec![None],
            kd,
        }
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    pub fn add(&mut self, q: Config, parent: usize) -> usize {
        self.kd.insert(q.clone());
        self.nodes.push(q);
        self.parent.push(Some(parent));
        self.nodes.len() - 1
    }

    pub fn nearest(&self, q: &[f64]) -> usize {
        self.kd.nearest(q).unwrap_or(0)
    }

    pub fn k_nearest(&self, q: &[f64], k: usize) -> Vec<usize> {
        self.kd.k_nearest(q, k)
    }

    pub fn within(&self, q: &[f64], r: f64) -> Vec<usize> {
        self.kd.within(q, r)
    }

    /// Configurations from the root to node `i`.
    pub fn path_to(&self, i: usize) -> Vec<Config> {
        let mut out = vec![self.nodes[i].clone()];
        let mut k = i;
        while let Some(p) = self.parent[k] {
            out.push(self.nodes[p].clone());
            k = p;
        }
        out.reverse();
        out
    }
}
