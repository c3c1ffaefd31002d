//! Nearest neighbours for a growing search tree: a forest of static k-d trees whose cells
//! keep their points' bounding boxes, rebuilt by the logarithmic method (Bentley and Saxe),
//! with the newest points scanned linearly.
//!
//! Why not an incremental k-d tree (ours, or kiddo's): a tree planner's queries are uniform
//! samples of the whole joint box, while its nodes crowd into the part of the box it has
//! explored. A query far outside the nodes' hull is as far from most cells as from its
//! nearest node when a cell is bounded only by the split planes above it, so such a search
//! visits a large share of the cells (`pd` RRT-Connect, seed 6: 85 % of a 5 s run went to
//! kiddo's queries). A cell's bounding box measures that distance, and prunes those cells.
//! Static trees can keep those boxes tight, and are balanced by construction; rebuilding
//! the trees of 256, 512, 1 024 ... points as they fill costs O(log n) rebuilds per point.

/// Points held back from the trees and scanned linearly; the smallest tree has this many.
const PENDING: usize = 256;
/// Most points in a leaf cell.
const LEAF: usize = 16;
const NONE: u32 = u32::MAX;

/// One static k-d tree over a set of points (a copy of them, in cell order).
#[derive(Clone, Debug)]
struct Static {
    /// The points' indices, in cell order.
    ids: Vec<u32>,
    /// The points' coordinates, in cell order (`dim` values each).
    coords: Vec<f64>,
    /// Per cell: the bounding box (`dim` lows, then `dim` highs).
    boxes: Vec<f64>,
    /// Per cell: its range of points in cell order, and its two children (NONE for a leaf).
    cells: Vec<Cell>,
}

#[derive(Clone, Copy, Debug)]
struct Cell {
    start: u32,
    end: u32,
    left: u32,
    right: u32,
    /// The split: points of the left child have `axis` at most `split`, the right's at
    /// least.
    axis: u32,
    split: f64,
}

impl Static {
    /// Builds the tree over points `ids` of `data` (`dim` values each).
    fn build(dim: usize, data: &[f64], mut ids: Vec<u32>) -> Static {
        let mut t = Static {
            ids: Vec::new(),
            coords: Vec::with_capacity(ids.len() * dim),
            boxes: Vec::new(),
            cells: Vec::with_capacity(2 * ids.len() / LEAF + 1),
        };
        let n = ids.len();
        t.split(dim, data, &mut ids, 0, n);
        for &i in &ids {
            let i = i as usize;
            t.coords.extend_from_slice(&data[i * dim..(i + 1) * dim]);
        }
        t.ids = ids;
        t
    }

    /// Makes the cell of `ids[start..end]` and its subtree; returns its number.
    fn split(
        &mut self,
        dim: usize,
        data: &[f64],
        ids: &mut [u32],
        start: usize,
        end: usize,
    ) -> u32 {
        let c = self.cells.len();
        self.cells.push(Cell {
            start: start as u32,
            end: end as u32,
            left: NONE,
            right: NONE,
            axis: 0,
            split: 0.0,
        });
        let at = |i: u32, d: usize| data[i as usize * dim + d];
        let b = self.boxes.len();
        self.boxes.extend(std::iter::repeat_n(f64::INFINITY, dim));
        self.boxes
            .extend(std::iter::repeat_n(f64::NEG_INFINITY, dim));
        for &i in &ids[start..end] {
            for d in 0..dim {
                let x = at(i, d);
                self.boxes[b + d] = self.boxes[b + d].min(x);
                self.boxes[b + dim + d] = self.boxes[b + dim + d].max(x);
            }
        }
        if end - start <= LEAF {
            return c as u32;
        }
        // split the widest side at the median
        let axis = (0..dim)
            .max_by(|&x, &y| {
                let wx = self.boxes[b + dim + x] - self.boxes[b + x];
                let wy = self.boxes[b + dim + y] - self.boxes[b + y];
                wx.total_cmp(&wy)
            })
            .unwrap_or(0);
        let mid = start + (end - start) / 2;
        ids[start..end]
            .select_nth_unstable_by(mid - start, |&x, &y| at(x, axis).total_cmp(&at(y, axis)));
        // the median's value, read before the children reorder their halves
        let split = at(ids[mid], axis);
        let left = self.split(dim, data, ids, start, mid);
        let right = self.split(dim, data, ids, mid, end);
        self.cells[c].left = left;
        self.cells[c].right = right;
        self.cells[c].axis = axis as u32;
        self.cells[c].split = split;
        c as u32
    }

    /// Squared distance from `q` to cell `c`'s box, in D dimensions (D = 0: `q.len()`).
    #[inline(always)]
    fn box_d2<const D: usize>(&self, c: usize, q: &[f64]) -> f64 {
        let dim = if D == 0 { q.len() } else { D };
        let b = &self.boxes[c * 2 * dim..(c + 1) * 2 * dim];
        let mut s = 0.0;
        for d in 0..dim {
            let e = (b[d] - q[d]).max(q[d] - b[dim + d]).max(0.0);
            s += e * e;
        }
        s
    }

    /// Improves `best` (squared distance, index) with this tree's points. The search is
    /// written once for a constant dimension, so that its loops unroll for the robots' 6
    /// and 7 joints (and the toy worlds' 2 and 3), and for any other (D = 0).
    fn nearest(&self, q: &[f64], best: &mut (f64, u32)) {
        match q.len() {
            6 => self.nearest_in::<6>(q, best),
            7 => self.nearest_in::<7>(q, best),
            2 => self.nearest_in::<2>(q, best),
            3 => self.nearest_in::<3>(q, best),
            _ => self.nearest_in::<0>(q, best),
        }
    }

    fn nearest_in<const D: usize>(&self, q: &[f64], best: &mut (f64, u32)) {
        let dim = if D == 0 { q.len() } else { D };
        let q = &q[..dim];
        let d0 = self.box_d2::<D>(0, q);
        if d0 >= best.0 {
            return;
        }
        // depth first, nearer child first; a balanced tree of u32-indexed points is at most
        // 32 cells deep, and each level leaves at most one cell on the stack. A cell is
        // pushed with a cheap bound (its parent's box distance, and for the far child the
        // split plane's distance too); its own box is measured only once it is popped and
        // that bound has not pruned it, since the best may have improved in between.
        let mut stack = [(0.0f64, 0u32); 64];
        let mut top = 1;
        stack[0] = (d0, 0);
        while top > 0 {
            top -= 1;
            let (bound, c) = stack[top];
            if bound >= best.0 {
                continue;
            }
            let d = if c == 0 {
                d0
            } else {
                self.box_d2::<D>(c as usize, q)
            };
            if d >= best.0 {
                continue;
            }
            let cell = self.cells[c as usize];
            if cell.left == NONE {
                for k in cell.start as usize..cell.end as usize {
                    let p = &self.coords[k * dim..(k + 1) * dim];
                    let mut s = 0.0;
                    for d in 0..dim {
                        s += (p[d] - q[d]) * (p[d] - q[d]);
                    }
                    if s < best.0 || (s == best.0 && self.ids[k] < best.1) {
                        *best = (s, self.ids[k]);
                    }
                }
                continue;
            }
            // the child on the query's side of the split is searched first (pushed last);
            // the other lies beyond the split plane
            let off = q[cell.axis as usize] - cell.split;
            let (near, far) = if off <= 0.0 {
                (cell.left, cell.right)
            } else {
                (cell.right, cell.left)
            };
            let far_bound = d.max(off * off);
            if far_bound < best.0 {
                stack[top] = (far_bound, far);
                top += 1;
            }
            stack[top] = (d, near);
            top += 1;
        }
    }
}

/// The forest over points 0..n of a flat buffer that the caller owns and only appends to.
#[derive(Clone, Debug, Default)]
pub struct Forest {
    dim: usize,
    /// Largest first; sizes PENDING * 2^k, each size at most once.
    trees: Vec<Static>,
    /// Points below this index are in a tree; the others are scanned.
    indexed: usize,
}

impl Forest {
    pub fn new(dim: usize) -> Forest {
        Forest {
            dim,
            ..Forest::default()
        }
    }

    /// Takes in the points appended to `data` since the last call (`data` holds `dim`
    /// values per point): once PENDING of them wait, they become a tree, merged with the
    /// trees of their size.
    pub fn grow(&mut self, data: &[f64]) {
        let n = data.len() / self.dim.max(1);
        while n - self.indexed >= PENDING {
            let mut ids: Vec<u32> =
                (self.indexed as u32..(self.indexed + PENDING) as u32).collect();
            self.indexed += PENDING;
            while self.trees.last().is_some_and(|t| t.ids.len() <= ids.len()) {
                if let Some(t) = self.trees.pop() {
                    ids.extend_from_slice(&t.ids);
                }
            }
            self.trees.push(Static::build(self.dim, data, ids));
        }
    }

    /// The point of `data` nearest to `q` (on exact ties, one of the nearest); None when
    /// `data` is empty. `data` must be what [`Forest::grow`] last saw, and `q` has `dim`
    /// values.
    pub fn nearest(&self, data: &[f64], q: &[f64]) -> Option<usize> {
        let dim = self.dim;
        debug_assert_eq!(q.len(), dim, "a query of the forest's dimension");
        let n = data.len() / dim.max(1);
        if n == 0 {
            return None;
        }
        let mut best = (f64::INFINITY, NONE);
        if self.indexed < n {
            let (s, i) = super::kdtree::scan(data, dim, q, self.indexed..n);
            if s < best.0 {
                best = (s, i as u32);
            }
        }
        for t in &self.trees {
            t.nearest(q, &mut best);
        }
        if best.1 == NONE {
            // every distance was NaN: any point will do
            return Some(0);
        }
        Some(best.1 as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn scan(data: &[f64], dim: usize, q: &[f64]) -> (f64, usize) {
        (0..data.len() / dim)
            .map(|i| {
                let s: f64 = data[i * dim..(i + 1) * dim]
                    .iter()
                    .zip(q)
                    .map(|(x, y)| (x - y) * (x - y))
                    .sum();
                (s, i)
            })
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
            .unwrap()
    }

    /// At every size, in 2, 6 and 7 dimensions, on uniform points and on points crowded
    /// into a corner with queries from the whole box (a planner's case), the nearest point
    /// is the scan's, at the same squared distance.
    #[test]
    fn the_nearest_point_is_the_scans() {
        for dim in [2usize, 6, 7] {
            for crowded in [false, true] {
                let mut rng = rand_pcg::Pcg64::seed_from_u64(dim as u64 + 10 * crowded as u64);
                let mut f = Forest::new(dim);
                let mut data = Vec::new();
                for n in 0..3000 {
                    let p: Vec<f64> = (0..dim)
                        .map(|_| {
                            let x: f64 = rng.random_range(-3.0..3.0);
                            if crowded {
                                -3.0 + 0.05 * (x + 3.0)
                            } else {
                                x
                            }
                        })
                        .collect();
                    data.extend_from_slice(&p);
                    f.grow(&data);
                    let q: Vec<f64> = (0..dim).map(|_| rng.random_range(-3.0..3.0)).collect();
                    let got = f.nearest(&data, &q).unwrap();
                    let (d2, want) = scan(&data, dim, &q);
                    let got_d2: f64 = data[got * dim..(got + 1) * dim]
                        .iter()
                        .zip(&q)
                        .map(|(x, y)| (x - y) * (x - y))
                        .sum();
                    assert_eq!(got_d2, d2, "dim {dim}, {} points", n + 1);
                    assert_eq!(got, want, "dim {dim}, {} points", n + 1);
                }
                // the logarithmic method: trees of distinct sizes, PENDING * 2^k, all but
                // fewer than PENDING points indexed
                let sizes: Vec<usize> = f.trees.iter().map(|t| t.ids.len()).collect();
                assert!(sizes.windows(2).all(|w| w[0] > w[1]), "{sizes:?}");
                assert_eq!(sizes.iter().sum::<usize>(), f.indexed);
                assert!(3000 - f.indexed < PENDING);
            }
        }
    }

    /// Every cell's box holds its points, a leaf has at most LEAF of them, and a cell's
    /// split plane has its left child's points on one side and its right child's on the other.
    #[test]
    fn cells_hold_their_points() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let dim = 6;
        let data: Vec<f64> = (0..1000 * dim)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        let t = Static::build(dim, &data, (0..1000).collect());
        for (c, cell) in t.cells.iter().enumerate() {
            let b = &t.boxes[c * 2 * dim..(c + 1) * 2 * dim];
            for k in cell.start as usize..cell.end as usize {
                for d in 0..dim {
                    let x = t.coords[k * dim + d];
                    assert!(b[d] <= x && x <= b[dim + d]);
                }
            }
            if cell.left == NONE {
                assert!(cell.end - cell.start <= LEAF as u32);
                continue;
            }
            // the split plane separates the children: the search bounds the far one by it
            let a = cell.axis as usize;
            let coords = &t.coords;
            let side = |child: u32| {
                let ch = t.cells[child as usize];
                (ch.start as usize..ch.end as usize).map(move |k| coords[k * dim + a])
            };
            assert!(side(cell.left).all(|x| x <= cell.split), "cell {c}");
            assert!(side(cell.right).all(|x| x >= cell.split), "cell {c}");
        }
    }
}
