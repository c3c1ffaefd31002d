//! An incremental k-d tree over configurations of any dimension, for nearest-neighbour
//! queries once trees pass a few thousand nodes (a linear scan is quadratic overall).
//! Points are only inserted, never removed; random sampling keeps it reasonably balanced.
//!
//! The points live once, in one flat buffer (`dim` values each) that the index refers to:
//! a search tree's nodes are this buffer, not a copy of it.

#[derive(Clone, Debug, Default)]
pub struct KdTree {
    dim: usize,
    data: Vec<f64>,
    /// Per point: (left child, right child); u32::MAX = none.
    children: Vec<(u32, u32)>,
}

const NONE: u32 = u32::MAX;

/// Trees smaller than this answer nearest queries by a linear scan.
pub const SCAN_BELOW: usize = 256;

impl KdTree {
    pub fn new(dim: usize) -> KdTree {
        KdTree {
            dim,
            data: Vec::new(),
            children: Vec::new(),
        }
    }

    pub fn len(&self) -> usize {
        self.children.len()
    }

    pub fn is_empty(&self) -> bool {
        self.children.is_empty()
    }

    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Every point, `dim` values each, in insertion order.
    pub fn data(&self) -> &[f64] {
        &self.data
    }

    /// Point `i`.
    #[inline]
    pub fn point(&self, i: usize) -> &[f64] {
        &self.data[i * self.dim..(i + 1) * self.dim]
    }

    /// Inserts `p`; its index is the insertion order.
    pub fn insert(&mut self, p: &[f64]) -> usize {
        debug_assert_eq!(p.len(), self.dim);
        let idx = self.children.len();
        self.data.extend_from_slice(p);
        self.children.push((NONE, NONE));
        if idx == 0 {
            return 0;
        }
        let mut node = 0usize;
        let mut depth = 0usize;
        loop {
            let axis = depth % self.dim;
            let go_left = p[axis] < self.data[node * self.dim + axis];
            let next = if go_left {
                self.children[node].0
            } else {
                self.children[node].1
            };
            if next == NONE {
                if go_left {
                    self.children[node].0 = idx as u32;
                } else {
                    self.children[node].1 = idx as u32;
                }
                return idx;
            }
            node = next as usize;
            depth += 1;
        }
    }

    /// The child on `q`'s side of `node`'s splitting plane, the other child, and the signed
    /// distance from the plane (every search descends the near side first).
    fn sides(&self, node: usize, depth: usize, q: &[f64]) -> (u32, u32, f64) {
        let axis = depth % self.dim;
        let diff = q[axis] - self.data[node * self.dim + axis];
        let (l, r) = self.children[node];
        if diff < 0.0 {
            (l, r, diff)
        } else {
            (r, l, diff)
        }
    }

    /// Squared distance between two points (the sum in coordinate order, as [`scan`]'s).
    pub(super) fn d2(a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
    }

    /// Index of the nearest point (None when empty). Below [`SCAN_BELOW`] points a linear
    /// scan of the flat buffer beats the tree's branchy descent (`benches/nearest.rs`).
    pub fn nearest(&self, q: &[f64]) -> Option<usize> {
        if self.is_empty() {
            return None;
        }
        if self.len() < SCAN_BELOW {
            return Some(self.scan(q));
        }
        self.nearest_by_search(q)
    }

    /// Index of the nearest point by the tree search, whatever the size.
    pub fn nearest_by_search(&self, q: &[f64]) -> Option<usize> {
        if self.is_empty() {
            return None;
        }
        let mut best = (0usize, f64::INFINITY);
        self.search(0, 0, q, &mut best);
        Some(best.0)
    }

    /// The nearest point by a scan of every point (the lowest index on ties).
    pub fn scan(&self, q: &[f64]) -> usize {
        scan(&self.data, self.dim, q, 0..self.len()).1
    }

    fn search(&self, node: usize, depth: usize, q: &[f64], best: &mut (usize, f64)) {
        let d = Self::d2(q, self.point(node));
        if d < best.1 {
            *best = (node, d);
        }
        let (near, far, diff) = self.sides(node, depth, q);
        if near != NONE {
            self.search(near as usize, depth + 1, q, best);
        }
        if far != NONE && diff * diff < best.1 {
            self.search(far as usize, depth + 1, q, best);
        }
    }

    /// Indices of the `k` nearest points, nearest first.
    pub fn k_nearest(&self, q: &[f64], k: usize) -> Vec<usize> {
        let mut all: Vec<(f64, usize)> = Vec::new();
        if !self.is_empty() && k > 0 {
            self.search_k(0, 0, q, k, &mut all);
        }
        all.into_iter().map(|(_, i)| i).collect()
    }

    fn search_k(
        &self,
        node: usize,
        depth: usize,
        q: &[f64],
        k: usize,
        best: &mut Vec<(f64, usize)>,
    ) {
        let d = Self::d2(q, self.point(node));
        if best.len() < k || d < best[best.len() - 1].0 {
            let pos = best.partition_point(|e| e.0 <= d);
            best.insert(pos, (d, node));
            best.truncate(k);
        }
        let (near, far, diff) = self.sides(node, depth, q);
        if near != NONE {
            self.search_k(near as usize, depth + 1, q, k, best);
        }
        if far != NONE && (best.len() < k || diff * diff < best[best.len() - 1].0) {
            self.search_k(far as usize, depth + 1, q, k, best);
        }
    }

    /// Indices of every point within `r`.
    pub fn within(&self, q: &[f64], r: f64) -> Vec<usize> {
        let mut out = Vec::new();
        if !self.is_empty() {
            self.search_r(0, 0, q, r * r, &mut out);
        }
        out
    }

    fn search_r(&self, node: usize, depth: usize, q: &[f64], r2: f64, out: &mut Vec<usize>) {
        if Self::d2(q, self.point(node)) <= r2 {
            out.push(node);
        }
        let (near, far, diff) = self.sides(node, depth, q);
        if near != NONE {
            self.search_r(near as usize, depth + 1, q, r2, out);
        }
        if far != NONE && diff * diff <= r2 {
            self.search_r(far as usize, depth + 1, q, r2, out);
        }
    }
}

/// The squared distance and index of the nearest of points `range` of `data` (`dim` values
/// each) to `q`: the lowest index on ties, the range's first when every distance is NaN.
/// Written once for a constant dimension, so that the loop unrolls for the robots' 6 and 7
/// joints and the toy worlds' 2 and 3 (the planners' scans of small trees and of the
/// forest's newest points: a sixth of the Jaco's RRT-Connect time went to nearest
/// neighbours). The sums run in coordinate order, as [`KdTree::d2`]'s.
pub(super) fn scan(
    data: &[f64],
    dim: usize,
    q: &[f64],
    range: std::ops::Range<usize>,
) -> (f64, usize) {
    match dim {
        6 => scan_in::<6>(data, dim, q, range),
        7 => scan_in::<7>(data, dim, q, range),
        2 => scan_in::<2>(data, dim, q, range),
        3 => scan_in::<3>(data, dim, q, range),
        _ => scan_in::<0>(data, dim, q, range),
    }
}

#[inline(always)]
fn scan_in<const D: usize>(
    data: &[f64],
    dim: usize,
    q: &[f64],
    range: std::ops::Range<usize>,
) -> (f64, usize) {
    let dim = if D == 0 { dim } else { D };
    let q = &q[..dim];
    let mut best = (f64::INFINITY, range.start);
    let points = &data[range.start * dim..range.end * dim];
    for (k, p) in points.chunks_exact(dim).enumerate() {
        let mut s = 0.0;
        for d in 0..dim {
            s += (p[d] - q[d]) * (p[d] - q[d]);
        }
        if s < best.0 {
            best = (s, range.start + k);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn matches_a_linear_scan() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        let mut t = KdTree::new(6);
        let pts: Vec<Vec<f64>> = (0..3000)
            .map(|_| (0..6).map(|_| rng.random_range(-3.0..3.0)).collect())
            .collect();
        for p in &pts {
            t.insert(p);
        }
        for _ in 0..200 {
            let q: Vec<f64> = (0..6).map(|_| rng.random_range(-3.0..3.0)).collect();
            let lin = (0..pts.len())
                .min_by(|&a, &b| {
                    KdTree::d2(&q, &pts[a])
                        .partial_cmp(&KdTree::d2(&q, &pts[b]))
                        .unwrap()
                })
                .unwrap();
            assert_eq!(t.nearest(&q), Some(lin));
            assert_eq!(t.nearest_by_search(&q), Some(lin));
            assert_eq!(t.scan(&q), lin);
            let mut order: Vec<usize> = (0..pts.len()).collect();
            order.sort_by(|&a, &b| {
                KdTree::d2(&q, &pts[a])
                    .partial_cmp(&KdTree::d2(&q, &pts[b]))
                    .unwrap()
            });
            assert_eq!(t.k_nearest(&q, 7), order[..7].to_vec());
            let r = 1.5;
            let mut w = t.within(&q, r);
            w.sort();
            let mut lw: Vec<usize> = (0..pts.len())
                .filter(|&i| KdTree::d2(&q, &pts[i]) <= r * r)
                .collect();
            lw.sort();
            assert_eq!(w, lw);
        }
    }
}
