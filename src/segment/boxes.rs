//! Decomposition of an obstacle's volume into boxes of voxels: the pieces that fitting,
//! merging and refinement then turn into boxes, cylinders and spheres.
//!
//! Site structures (boards, bars, tubes, panels) are unions of long members that meet at
//! T-junctions and corners. A convex decomposition (VHACD) cuts those where concavity is
//! greatest, which is across the junction, so one piece straddles a board and the side it
//! rests on. Here the solid is voxelised in the members' frame and covered greedily by the
//! largest boxes of solid voxels: a board grown from any of its voxels runs the board's full
//! length, because a box stops exactly where the solid ends. Each box then owns the surface
//! samples nearest to it.
//!
//! The solid comes from the samples' normals, not from ray parity or a flood fill: a voxel
//! near the surface is inside when the nearest sample's normal points away from it, and a
//! voxel far from every sample is inside when the outside cannot reach it. A scan's holes and
//! missing faces, up to the band's width, do not empty a member.

use super::fit::{self, Samples, Shape};
use nalgebra::{Matrix3, Rotation3, Vector3};
use std::collections::BTreeSet;

/// The decomposition of one obstacle.
pub struct Decomposition {
    /// Samples of each piece.
    pub pieces: Vec<Vec<u32>>,
    /// Pieces whose boxes touch.
    pub adjacency: BTreeSet<(usize, usize)>,
    /// Edge of a voxel (m).
    pub voxel: f64,
    /// Solid voxels no box covers (small bits: their samples go to the nearest box).
    pub leftover: usize,
    /// Whether the boxes run along the world axes (else along the dominant normals).
    pub world_frame: bool,
}

/// Most voxels a grid may hold; coarser voxels beyond it.
const MAX_VOXELS: f64 = 2.0e6;
/// Seeds tried per box.
const SEEDS: usize = 96;

/// Decomposes the samples `idx` into at most `max_boxes` boxes of solid voxels, `resolution`
/// voxels along the longest side.
pub fn decompose(s: &Samples, idx: &[u32], resolution: u32, max_boxes: usize) -> Decomposition {
    let (rot, world_frame) = frame(s, idx);
    let local: Vec<Vector3<f64>> = idx
        .iter()
        .map(|&i| rot.transpose() * s.p[i as usize])
        .collect();
    let normals: Vec<Vector3<f64>> = idx
        .iter()
        .map(|&i| rot.transpose() * s.n[i as usize])
        .collect();
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for p in &local {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let ext = hi - lo;
    let volume = ext.x.max(1e-3) * ext.y.max(1e-3) * ext.z.max(1e-3);
    let h = (ext.max() / resolution as f64)
        .max((volume / MAX_VOXELS).cbrt())
        .max(1e-4);
    // the solid from an even spread of the samples: a voxel's band reaches samples
    // 2.5 voxels away, so a spread about a voxel apart still fills it
    let positions: Vec<u32> = (0..idx.len() as u32).collect();
    let take = fit::spread(&positions, 60_000);
    let grid = Grid::solid(
        &take.iter().map(|&k| local[k as usize]).collect::<Vec<_>>(),
        &take
            .iter()
            .map(|&k| normals[k as usize])
            .collect::<Vec<_>>(),
        lo,
        h,
    );
    let boxes = grid.cover(max_boxes);
    let leftover = grid.count - boxes.iter().map(|b| b.fresh).sum::<usize>();

    // each sample goes to the box whose surface is nearest and faces its way: beside a
    // junction the face of the member the sample lies on and the end face of the one resting
    // there are equally near (within a voxel), but only the first looks the sample's way
    let shapes: Vec<Shape> = boxes
        .iter()
        .map(|b| {
            let lo_w = grid.origin + b.lo.map(|x| x as f64) * h;
            let hi_w = grid.origin + (b.hi.map(|x| x as f64) + Vector3::repeat(1.0)) * h;
            Shape::Box {
                center: rot.matrix() * ((lo_w + hi_w) * 0.5),
                rotation: rot,
                size: (hi_w - lo_w).into(),
            }
        })
        .collect();
    let mut pieces = vec![Vec::new(); shapes.len()];
    for &i in idx {
        let (p, n) = (&s.p[i as usize], &s.n[i as usize]);
        let best = (0..shapes.len())
            .map(|k| (k, fit::facing_distance(&shapes[k], p, n, h)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((k, _)) = best {
            pieces[k].push(i);
        }
    }
    let mut adjacency = BTreeSet::new();
    for a in 0..boxes.len() {
        for b in a + 1..boxes.len() {
            let touch = (0..3).all(|k| {
                boxes[a].lo[k] <= boxes[b].hi[k] + 1 && boxes[b].lo[k] <= boxes[a].hi[k] + 1
            });
            if touch {
                adjacency.insert((a, b));
            }
        }
    }
    // boxes inside the solid own no samples
    let (pieces, adjacency) = super::drop_empty(pieces, adjacency);
    Decomposition {
        pieces,
        adjacency,
        voxel: h,
        leftover,
        world_frame,
    }
}

/// The frame the boxes run along: the world's axes when the surface faces along them about
/// as well as along its own dominant normals (scans are usually taken in the world frame and
/// members built along its axes), else the dominant normals.
fn frame(s: &Samples, idx: &[u32]) -> (Rotation3<f64>, bool) {
    let world = Rotation3::identity();
    let idx = &*fit::spread(idx, 20_000);
    let Some(axes) = fit::dominant_frame(s, idx) else {
        return (world, true);
    };
    let own = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&axes));
    let aligned = |r: &Rotation3<f64>| -> f64 {
        let cos = 10f64.to_radians().cos();
        idx.iter()
            .filter(|&&i| {
                let n = r.transpose() * s.n[i as usize];
                n.amax() > cos
            })
            .map(|&i| s.w[i as usize])
            .sum()
    };
    if aligned(&world) >= 0.95 * aligned(&own) {
        (world, true)
    } else {
        (own, false)
    }
}

/// A box of voxels, both corners included, and how many solid voxels it newly covered.
#[derive(Clone, Copy, Debug)]
struct VoxelBox {
    lo: Vector3<i32>,
    hi: Vector3<i32>,
    fresh: usize,
}

/// The solid voxels, with a summed-volume table so that "is this box all solid" costs O(1).
struct Grid {
    origin: Vector3<f64>,
    n: [usize; 3],
    solid: Vec<bool>,
    count: usize,
    /// Summed-volume table of `solid`, (n+1)^3.
    table: Vec<u32>,
}

/// Share of a layer that must be solid for a box to grow by it.
const FILL: f64 = 0.9;

/// Boxes covering at least this share of the best's new voxels are as good as it.
const TIE: f64 = 0.9;

/// The axis along which a box of voxels is longest.
fn long_axis(b: &VoxelBox) -> usize {
    let e = b.hi - b.lo;
    (0..3).max_by_key(|&k| e[k]).expect("three axes")
}

/// A box's side layer holding fewer of its newly covered voxels than this share is peeled.
const PEEL: f64 = 0.5;

/// Voxels near the surface: within this many voxel edges of a sample.
const BAND: i32 = 2;

impl Grid {
    fn solid(local: &[Vector3<f64>], normals: &[Vector3<f64>], lo: Vector3<f64>, h: f64) -> Grid {
        let pad = BAND as f64 + 1.0;
        let origin = lo - Vector3::repeat(pad * h);
        let mut hi = lo;
        for p in local {
            hi = hi.sup(p);
        }
        let n = [0, 1, 2].map(|k| (((hi[k] - origin[k]) / h).ceil() + pad) as usize + 1);
        let len = n[0] * n[1] * n[2];
        let at = |x: usize, y: usize, z: usize| (z * n[1] + y) * n[0] + x;
        // nearest sample of each band voxel: squared distance and which side
        let mut near = vec![f32::INFINITY; len];
        let mut vote = vec![0f32; len];
        // in voxel units: the grid's padding keeps every neighbour of a sample's voxel
        // inside it, so the loop needs no bounds checks
        let r2v = (BAND as f32 + 0.5).powi(2);
        for (p, nrm) in local.iter().zip(normals) {
            let g = (p - origin) / h;
            let (gx, gy, gz) = (g.x as f32, g.y as f32, g.z as f32);
            let (nx, ny, nz) = (nrm.x as f32, nrm.y as f32, nrm.z as f32);
            let c = [gx as i32, gy as i32, gz as i32];
            for dz in -BAND..=BAND {
                let z = c[2] + dz;
                let ez = z as f32 + 0.5 - gz;
                for dy in -BAND..=BAND {
                    let y = c[1] + dy;
                    let ey = y as f32 + 0.5 - gy;
                    let row = (z as usize * n[1] + y as usize) * n[0];
                    for dx in -BAND..=BAND {
                        let x = c[0] + dx;
                        let ex = x as f32 + 0.5 - gx;
                        let d2 = ex * ex + ey * ey + ez * ez;
                        if d2 > r2v {
                            continue;
                        }
                        let j = row + x as usize;
                        near[j] = near[j].min(d2);
                        // the samples around vote, nearer ones louder, on which side of
                        // their tangent planes the centre lies: one noisy sample cannot
                        // flip a voxel
                        vote[j] += (ex * nx + ey * ny + ez * nz) / (d2 + 0.25);
                    }
                }
            }
        }
        // voxels away from the surface: outside when the grid's border reaches them
        let mut outside = vec![false; len];
        let mut stack: Vec<usize> = Vec::new();
        for z in 0..n[2] {
            for y in 0..n[1] {
                for x in 0..n[0] {
                    let border = x == 0
                        || y == 0
                        || z == 0
                        || x + 1 == n[0]
                        || y + 1 == n[1]
                        || z + 1 == n[2];
                    let j = at(x, y, z);
                    if border && near[j].is_infinite() {
                        outside[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        while let Some(j) = stack.pop() {
            let (x, y, z) = (j % n[0], (j / n[0]) % n[1], j / (n[0] * n[1]));
            let mut visit = |x: usize, y: usize, z: usize| {
                let k = at(x, y, z);
                if !outside[k] && near[k].is_infinite() {
                    outside[k] = true;
                    stack.push(k);
                }
            };
            if x > 0 {
                visit(x - 1, y, z);
            }
            if x + 1 < n[0] {
                visit(x + 1, y, z);
            }
            if y > 0 {
                visit(x, y - 1, z);
            }
            if y + 1 < n[1] {
                visit(x, y + 1, z);
            }
            if z > 0 {
                visit(x, y, z - 1);
            }
            if z + 1 < n[2] {
                visit(x, y, z + 1);
            }
        }
        let solid: Vec<bool> = (0..len)
            .map(|j| {
                if near[j].is_finite() {
                    vote[j] < 0.0
                } else {
                    !outside[j]
                }
            })
            .collect();
        let count = solid.iter().filter(|&&b| b).count();
        let table = summed(&solid, n);
        Grid {
            origin,
            n,
            solid,
            count,
            table,
        }
    }

    /// Solid voxels in the box (corners included).
    fn sum(&self, table: &[u32], lo: Vector3<i32>, hi: Vector3<i32>) -> u32 {
        box_sum(table, self.n, lo, hi)
    }

    /// Greedy cover: repeatedly the box of solid voxels that covers the most voxels not yet
    /// covered, trimmed to those voxels, until what is left is too small to be a member.
    fn cover(&self, max_boxes: usize) -> Vec<VoxelBox> {
        let n = self.n;
        let mut covered = vec![false; self.solid.len()];
        let mut boxes: Vec<VoxelBox> = Vec::new();
        // a member is at least a few voxels across and its volume a share of the whole
        let min_fresh = (self.count / 400).max(27);
        while boxes.len() < max_boxes {
            let open: Vec<bool> = self
                .solid
                .iter()
                .zip(&covered)
                .map(|(&s, &c)| s && !c)
                .collect();
            let open_table = summed(&open, n);
            let open_count = box_sum(
                &open_table,
                n,
                Vector3::zeros(),
                Vector3::new(n[0] as i32 - 1, n[1] as i32 - 1, n[2] as i32 - 1),
            ) as usize;
            if open_count < min_fresh {
                break;
            }
            let seeds: Vec<usize> = {
                let all: Vec<usize> = (0..open.len()).filter(|&j| open[j]).collect();
                let step = (all.len() / SEEDS).max(1);
                all.into_iter().step_by(step).collect()
            };
            let mut candidates: Vec<VoxelBox> = Vec::new();
            for &j in &seeds {
                let seed = Vector3::new(
                    (j % n[0]) as i32,
                    ((j / n[0]) % n[1]) as i32,
                    (j / (n[0] * n[1])) as i32,
                );
                for order in super::AXIS_ORDERS {
                    let (lo, hi) = self.grow(seed, order);
                    // thinner than two voxels: a misjudged skin, not a member
                    if (0..3).any(|k| hi[k] - lo[k] < 1) {
                        continue;
                    }
                    let fresh = self.sum(&open_table, lo, hi) as usize;
                    candidates.push(VoxelBox { lo, hi, fresh });
                }
            }
            // the most new voxels; among boxes within a tenth of that (a bar 6 voxels thick
            // and one 7 thick are the same bar), one along the first box's long axis, so that
            // at every L-corner the same family of members runs through (a frame's
            // horizontals, or its verticals, never a mix: the loops' contact points move)
            let top = candidates.iter().map(|c| c.fresh).max().unwrap_or(0);
            let along = |c: &VoxelBox| match boxes.first() {
                Some(f) => long_axis(c) == long_axis(f),
                None => false,
            };
            let best = candidates
                .iter()
                .filter(|c| c.fresh as f64 >= TIE * top as f64)
                .max_by_key(|c| (along(c), c.fresh))
                .map(|c| (c.fresh as u32, *c));
            let Some((fresh, mut b)) = best else { break };
            if (fresh as usize) < min_fresh {
                break;
            }
            // trim to the voxels it newly covers: peel every side whose layer holds few of
            // them (where it ran into a member already covered, or a few misjudged voxels
            // stick out past the solid), then cover what is left inside
            loop {
                let mut peeled = false;
                for a in 0..3 {
                    for top in [false, true] {
                        if b.hi[a] - b.lo[a] < 1 {
                            continue;
                        }
                        let (mut l, mut h) = (b.lo, b.hi);
                        if top {
                            l[a] = h[a];
                        } else {
                            h[a] = l[a];
                        }
                        let area = (h - l + Vector3::repeat(1)).iter().product::<i32>() as f64;
                        if (self.sum(&open_table, l, h) as f64) < PEEL * area {
                            if top {
                                b.hi[a] -= 1;
                            } else {
                                b.lo[a] += 1;
                            }
                            peeled = true;
                        }
                    }
                }
                if !peeled {
                    break;
                }
            }
            let mut fresh = 0;
            for z in b.lo.z..=b.hi.z {
                for y in b.lo.y..=b.hi.y {
                    for x in b.lo.x..=b.hi.x {
                        let j = (z as usize * n[1] + y as usize) * n[0] + x as usize;
                        if open[j] {
                            covered[j] = true;
                            fresh += 1;
                        }
                    }
                }
            }
            if fresh < min_fresh {
                break;
            }
            // peeled down to a skin: its voxels stay covered (so the cover moves on) but it
            // is no member
            if (0..3).all(|k| b.hi[k] > b.lo[k]) {
                b.fresh = fresh;
                boxes.push(b);
            }
        }
        boxes
    }

    /// The box grown from `seed` to the solid's end along each axis in turn (both ways).
    fn grow(&self, seed: Vector3<i32>, order: [usize; 3]) -> (Vector3<i32>, Vector3<i32>) {
        let (mut lo, mut hi) = (seed, seed);
        for &a in &order {
            while let Some(l) = self.step(lo, hi, a, -1) {
                lo[a] = l;
            }
            while let Some(h) = self.step(lo, hi, a, 1) {
                hi[a] = h;
            }
        }
        (lo, hi)
    }

    /// The box's new side when it grows along axis `a` (`dir` -1 or 1) by one solid layer,
    /// or by two when the first has a defect and the second is solid: one misjudged voxel
    /// on a line must not stop a bar.
    fn step(&self, lo: Vector3<i32>, hi: Vector3<i32>, a: usize, dir: i32) -> Option<i32> {
        let edge = if dir < 0 { lo[a] } else { hi[a] };
        let layer = |k: i32| -> Option<(Vector3<i32>, Vector3<i32>)> {
            let at = edge + dir * k;
            if at < 0 || at >= self.n[a] as i32 {
                return None;
            }
            let (mut l, mut h) = (lo, hi);
            l[a] = at;
            h[a] = at;
            Some((l, h))
        };
        let (l1, h1) = layer(1)?;
        if self.full(l1, h1) {
            return Some(edge + dir);
        }
        let (l2, h2) = layer(2)?;
        let (bl, bh) = (l1.inf(&l2), h1.sup(&h2));
        (self.full(l2, h2) && self.full_share(bl, bh, 0.5 + FILL * 0.5)).then_some(edge + 2 * dir)
    }

    /// Whether a layer the box grows by is solid enough: a scan's noise leaves a few
    /// voxels of a member's skin misjudged, which must not stop the box.
    fn full(&self, lo: Vector3<i32>, hi: Vector3<i32>) -> bool {
        self.full_share(lo, hi, FILL)
    }

    fn full_share(&self, lo: Vector3<i32>, hi: Vector3<i32>, share: f64) -> bool {
        let vol = (hi - lo + Vector3::repeat(1)).iter().product::<i32>() as f64;
        self.sum(&self.table, lo, hi) as f64 >= share * vol
    }
}

/// Summed-volume table of a grid of flags, (n+1)^3 with a zero border.
fn summed(flags: &[bool], n: [usize; 3]) -> Vec<u32> {
    let (sx, sy) = (n[0] + 1, n[1] + 1);
    let mut t = vec![0u32; sx * sy * (n[2] + 1)];
    let at = |x: usize, y: usize, z: usize| (z * sy + y) * sx + x;
    for z in 1..=n[2] {
        for y in 1..=n[1] {
            for x in 1..=n[0] {
                let v = flags[((z - 1) * n[1] + (y - 1)) * n[0] + (x - 1)] as u32;
                t[at(x, y, z)] = v
                    .wrapping_add(t[at(x - 1, y, z)])
                    .wrapping_add(t[at(x, y - 1, z)])
                    .wrapping_add(t[at(x, y, z - 1)])
                    .wrapping_sub(t[at(x - 1, y - 1, z)])
                    .wrapping_sub(t[at(x - 1, y, z - 1)])
                    .wrapping_sub(t[at(x, y - 1, z - 1)])
                    .wrapping_add(t[at(x - 1, y - 1, z - 1)]);
            }
        }
    }
    t
}

/// Flags set in the box `lo..=hi` (voxel indices), from a summed-volume table.
fn box_sum(t: &[u32], n: [usize; 3], lo: Vector3<i32>, hi: Vector3<i32>) -> u32 {
    let (sx, sy) = (n[0] + 1, n[1] + 1);
    let at = |x: i32, y: i32, z: i32| t[(z as usize * sy + y as usize) * sx + x as usize];
    let (x0, y0, z0) = (lo.x, lo.y, lo.z);
    let (x1, y1, z1) = (hi.x + 1, hi.y + 1, hi.z + 1);
    at(x1, y1, z1)
        .wrapping_sub(at(x0, y1, z1))
        .wrapping_sub(at(x1, y0, z1))
        .wrapping_sub(at(x1, y1, z0))
        .wrapping_add(at(x0, y0, z1))
        .wrapping_add(at(x0, y1, z0))
        .wrapping_add(at(x1, y0, z0))
        .wrapping_sub(at(x0, y0, z0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summed_volume_counts_a_box() {
        let n = [4, 3, 5];
        let mut flags = vec![false; 60];
        // solid: x 1..=2, y 0..=1, z 2..=4
        for z in 2..5 {
            for y in 0..2 {
                for x in 1..3 {
                    flags[(z * 3 + y) * 4 + x] = true;
                }
            }
        }
        let t = summed(&flags, n);
        assert_eq!(
            box_sum(&t, n, Vector3::new(0, 0, 0), Vector3::new(3, 2, 4)),
            12
        );
        assert_eq!(
            box_sum(&t, n, Vector3::new(1, 0, 2), Vector3::new(2, 1, 4)),
            12
        );
        assert_eq!(
            box_sum(&t, n, Vector3::new(2, 1, 3), Vector3::new(3, 2, 4)),
            2
        );
    }
}
