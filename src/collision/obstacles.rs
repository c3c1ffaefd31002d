//! The scene's obstacles compiled for the fast checker: struct-of-arrays by primitive kind,
//! eight obstacles a lane group, so one query "which obstacles come within r of this
//! point?" is a handful of SIMD instructions per eight boxes. Every distance is the exact
//! distance from the point to the primitive, so a query with a sphere's radius is an exact
//! sphere-primitive overlap test, and a query with an inflated radius is the clearance
//! test of the certified edge check. Hulls (and anything without a closed form) are lanes
//! of bounding spheres: their candidates go on to the exact test like every other.

use super::kernels::point_box_local;
use super::narrow::{Placed, ShapeKind};
use super::spheres::enclosing;
use glam::{Mat3A, Vec3A};
use parry3d::shape::SharedShape;
use wide::f32x8;

const L: usize = 8;

/// One obstacle part, placed (obstacles never move).
#[derive(Clone)]
pub struct Obstacle {
    pub pose: parry3d::math::Pose,
    pub shape: SharedShape,
    pub placed: Placed,
    /// Exact distance from a point to this primitive, for the per-sphere tests.
    geom: PointGeom,
}

#[derive(Clone, Copy)]
enum PointGeom {
    Ball {
        c: Vec3A,
        r: f32,
    },
    Box {
        c: Vec3A,
        rt: Mat3A,
        half: Vec3A,
    },
    Segment {
        a: Vec3A,
        d: Vec3A,
        r: f32,
    },
    /// Distance to the bounding sphere (a lower bound).
    Bound {
        c: Vec3A,
        r: f32,
    },
}

impl Obstacle {
    /// Distance from `p` to the obstacle (0 or less inside): exact for balls, boxes and
    /// capsules, a lower bound for cylinders (their enclosing capsule) and hulls (their
    /// bounding sphere).
    #[inline]
    pub fn point_distance(&self, p: Vec3A) -> f32 {
        match self.geom {
            PointGeom::Ball { c, r } | PointGeom::Bound { c, r } => (p - c).length() - r,
            PointGeom::Box { c, rt, half } => point_box_local(rt * (p - c), half),
            PointGeom::Segment { a, d, r } => {
                let t = ((p - a).dot(d) / d.length_squared().max(1e-30)).clamp(0.0, 1.0);
                (p - (a + d * t)).length() - r
            }
        }
    }
}

#[derive(Default, Clone)]
struct Lanes<const N: usize> {
    /// `N` attributes per obstacle, each a run of lane groups.
    data: Vec<[f32x8; N]>,
    ids: Vec<u32>,
    /// Per lane group: the box around its obstacles (min, max), tested before the lanes.
    boxes: Vec<(Vec3A, Vec3A)>,
}

impl<const N: usize> Lanes<N> {
    fn push(&mut self, id: u32, attrs: [f32; N], pad: [f32; N], aabb: (Vec3A, Vec3A)) {
        let k = self.ids.len();
        if k.is_multiple_of(L) {
            self.data.push(pad.map(f32x8::splat));
            self.boxes.push(aabb);
        }
        let last = self.boxes.len() - 1;
        let b = &mut self.boxes[last];
        *b = (b.0.min(aabb.0), b.1.max(aabb.1));
        let g = k / L;
        for (lane, &value) in self.data[g].iter_mut().zip(&attrs) {
            let mut arr = lane.to_array();
            arr[k % L] = value;
            *lane = f32x8::from(arr);
        }
        self.ids.push(id);
    }
}

/// Is `p` within `r` of the box (min, max)?
#[inline]
fn near_box(p: Vec3A, r: f32, b: &(Vec3A, Vec3A)) -> bool {
    let d = (b.0 - p).max(p - b.1).max(Vec3A::ZERO);
    d.length_squared() <= r * r
}

/// Calls `f(id)` for each set bit of `mask` in group `g`, stopping when it returns true.
#[inline]
fn each(mask: u32, g: usize, ids: &[u32], f: &mut impl FnMut(u32) -> bool) -> bool {
    let mut m = mask;
    while m != 0 {
        let lane = m.trailing_zeros() as usize;
        m &= m - 1;
        if let Some(&id) = ids.get(g * L + lane) {
            if f(id) {
                return true;
            }
        }
    }
    false
}

/// Obstacles in lanes by kind.
#[derive(Clone, Default)]
pub struct ObstacleSet {
    pub parts: Vec<Obstacle>,
    /// centre, radius (balls, and bounding spheres of hulls)
    balls: Lanes<4>,
    /// centre, rotation transposed (rows), half extents
    boxes: Lanes<15>,
    /// start, direction, radius (capsules, and cylinders as their enclosing capsule when
    /// asked for candidates; the exact test sorts out the ends)
    segments: Lanes<7>,
    /// centre, unit axis, half height, radius
    cylinders: Lanes<8>,
}

/// A far-away pad value: a lane without an obstacle never matches.
const FAR: f32 = 1e18;

impl ObstacleSet {
    pub fn new(parts: Vec<(parry3d::math::Pose, SharedShape)>) -> ObstacleSet {
        let mut set = ObstacleSet::default();
        // lanes are filled in a space-filling-curve order, so a lane group's obstacles lie
        // together and its box rules out the group at once for most queries
        let aabbs: Vec<(Vec3A, Vec3A)> = parts
            .iter()
            .map(|(pose, shape)| {
                let a = shape.compute_aabb(pose);
                (a.mins.into(), a.maxs.into())
            })
            .collect();
        let (lo, hi) = aabbs.iter().fold(
            (Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY)),
            |(lo, hi), b| (lo.min(b.0), hi.max(b.1)),
        );
        let morton = |b: &(Vec3A, Vec3A)| -> u64 {
            let c = ((0.5 * (b.0 + b.1) - lo) / (hi - lo).max(Vec3A::splat(1e-6)))
                .clamp(Vec3A::ZERO, Vec3A::ONE)
                * 1023.0;
            let spread = |x: u64| {
                let mut v = x & 0x3ff;
                v = (v | (v << 16)) & 0x30000ff;
                v = (v | (v << 8)) & 0x300f00f;
                v = (v | (v << 4)) & 0x30c30c3;
                (v | (v << 2)) & 0x9249249
            };
            spread(c.x as u64) | (spread(c.y as u64) << 1) | (spread(c.z as u64) << 2)
        };
        let mut order: Vec<usize> = (0..parts.len()).collect();
        order.sort_by_key(|&i| morton(&aabbs[i]));
        let mut placed_parts: Vec<Option<Obstacle>> = vec![None; parts.len()];
        for i in order {
            let (pose, shape) = parts[i].clone();
            let aabb = aabbs[i];
            let id = i as u32;
            let kind = ShapeKind::of(&shape);
            let placed = Placed::new(&kind, &pose);
            let t: Vec3A = pose.translation.into();
            let m = Mat3A::from_quat(pose.rotation);
            let geom = match kind {
                ShapeKind::Ball { r } => {
                    set.balls
                        .push(id, [t.x, t.y, t.z, r], [FAR, FAR, FAR, 0.0], aabb);
                    PointGeom::Ball { c: t, r }
                }
                ShapeKind::Cuboid { half } => {
                    let rt = m.transpose();
                    let c0 = rt.x_axis;
                    let c1 = rt.y_axis;
                    let c2 = rt.z_axis;
                    // rt * v = c0 * v.x + c1 * v.y + c2 * v.z: store rt's columns
                    set.boxes.push(
                        id,
                        [
                            t.x, t.y, t.z, c0.x, c0.y, c0.z, c1.x, c1.y, c1.z, c2.x, c2.y, c2.z,
                            half.x, half.y, half.z,
                        ],
                        [
                            FAR, FAR, FAR, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0,
                            0.0,
                        ],
                        aabb,
                    );
                    PointGeom::Box { c: t, rt, half }
                }
                ShapeKind::Capsule { a, b, r } => {
                    let (a, b) = (t + m * a, t + m * b);
                    let d = b - a;
                    set.segments.push(
                        id,
                        [a.x, a.y, a.z, d.x, d.y, d.z, r],
                        [FAR, FAR, FAR, 0.0, 0.0, 0.0, 0.0],
                        aabb,
                    );
                    PointGeom::Segment { a, d, r }
                }
                ShapeKind::Cylinder { half_height, r } => {
                    let u = m.y_axis;
                    set.cylinders.push(
                        id,
                        [t.x, t.y, t.z, u.x, u.y, u.z, half_height, r],
                        [FAR, FAR, FAR, 0.0, 1.0, 0.0, 0.0, 0.0],
                        aabb,
                    );
                    // per-sphere tests use the enclosing capsule: a lower bound
                    let a = t - u * half_height;
                    PointGeom::Segment {
                        a,
                        d: u * (2.0 * half_height),
                        r,
                    }
                }
                ShapeKind::Other => {
                    let bs = bounding_sphere(&pose, &shape);
                    set.balls.push(
                        id,
                        [bs.0.x, bs.0.y, bs.0.z, bs.1],
                        [FAR, FAR, FAR, 0.0],
                        aabb,
                    );
                    PointGeom::Bound { c: bs.0, r: bs.1 }
                }
            };
            placed_parts[i] = Some(Obstacle {
                pose,
                shape,
                placed,
                geom,
            });
        }
        set.parts = placed_parts.into_iter().flatten().collect();
        set
    }

    pub fn len(&self) -> usize {
        self.parts.len()
    }

    pub fn is_empty(&self) -> bool {
        self.parts.is_empty()
    }

    /// Calls `f(id)` for every obstacle within distance `r` of `p` (exact distance to the
    /// primitive; bounding sphere for hulls), until `f` returns true; returns whether it did.
    #[inline]
    pub fn within(&self, p: Vec3A, r: f32, mut f: impl FnMut(u32) -> bool) -> bool {
        let (px, py, pz) = (f32x8::splat(p.x), f32x8::splat(p.y), f32x8::splat(p.z));
        let zero = f32x8::splat(0.0);
        let rr = f32x8::splat(r);
        for (g, b) in self.boxes.data.iter().enumerate() {
            if !near_box(p, r, &self.boxes.boxes[g]) {
                continue;
            }
            let (dx, dy, dz) = (px - b[0], py - b[1], pz - b[2]);
            // local = rt * d, rt stored by columns
            let lx = b[3] * dx + b[6] * dy + b[9] * dz;
            let ly = b[4] * dx + b[7] * dy + b[10] * dz;
            let lz = b[5] * dx + b[8] * dy + b[11] * dz;
            let ox = (lx.abs() - b[12]).max(zero);
            let oy = (ly.abs() - b[13]).max(zero);
            let oz = (lz.abs() - b[14]).max(zero);
            let d2 = ox * ox + oy * oy + oz * oz;
            let mask = d2.simd_le(rr * rr).to_bitmask();
            if mask != 0 && each(mask, g, &self.boxes.ids, &mut f) {
                return true;
            }
        }
        for (g, b) in self.balls.data.iter().enumerate() {
            if !near_box(p, r, &self.balls.boxes[g]) {
                continue;
            }
            let (dx, dy, dz) = (px - b[0], py - b[1], pz - b[2]);
            let d2 = dx * dx + dy * dy + dz * dz;
            let lim = rr + b[3];
            let mask = d2.simd_le(lim * lim).to_bitmask();
            if mask != 0 && each(mask, g, &self.balls.ids, &mut f) {
                return true;
            }
        }
        for (g, b) in self.segments.data.iter().enumerate() {
            if !near_box(p, r, &self.segments.boxes[g]) {
                continue;
            }
            let (wx, wy, wz) = (px - b[0], py - b[1], pz - b[2]);
            let dd = b[3] * b[3] + b[4] * b[4] + b[5] * b[5];
            let t = ((wx * b[3] + wy * b[4] + wz * b[5]) / dd.max(f32x8::splat(1e-30)))
                .max(zero)
                .min(f32x8::splat(1.0));
            let (ex, ey, ez) = (wx - b[3] * t, wy - b[4] * t, wz - b[5] * t);
            let d2 = ex * ex + ey * ey + ez * ez;
            let lim = rr + b[6];
            let mask = d2.simd_le(lim * lim).to_bitmask();
            if mask != 0 && each(mask, g, &self.segments.ids, &mut f) {
                return true;
            }
        }
        for (g, b) in self.cylinders.data.iter().enumerate() {
            if !near_box(p, r, &self.cylinders.boxes[g]) {
                continue;
            }
            let (wx, wy, wz) = (px - b[0], py - b[1], pz - b[2]);
            let y = wx * b[3] + wy * b[4] + wz * b[5];
            let radial2 = (wx * wx + wy * wy + wz * wz - y * y).max(zero);
            let dr = (radial2.sqrt() - b[7]).max(zero);
            let dy = (y.abs() - b[6]).max(zero);
            let d2 = dr * dr + dy * dy;
            let mask = d2.simd_le(rr * rr).to_bitmask();
            if mask != 0 && each(mask, g, &self.cylinders.ids, &mut f) {
                return true;
            }
        }
        false
    }

    /// Is any obstacle within `r` of `p`?
    #[inline]
    pub fn any_within(&self, p: Vec3A, r: f32) -> bool {
        self.within(p, r, |_| true)
    }
}

/// A world-space sphere around a shape.
fn bounding_sphere(pose: &parry3d::math::Pose, shape: &SharedShape) -> (Vec3A, f32) {
    if let Some(poly) = shape.as_convex_polyhedron() {
        let pts: Vec<Vec3A> = poly.points().iter().map(|&p| (*pose * p).into()).collect();
        let s = enclosing(&pts);
        return (s.c, s.r);
    }
    let bs = shape.compute_bounding_sphere(pose);
    (bs.center.into(), bs.radius * (1.0 + 1e-6))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// `within` finds exactly the obstacles whose parry distance to the point is at most r.
    #[test]
    fn lane_queries_match_parry_distances() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        let mut parts = Vec::new();
        for i in 0..29 {
            let axis = glam::Vec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                1.0,
            )
            .normalize();
            let pose = parry3d::math::Pose::from_parts(
                glam::Vec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                ),
                glam::Quat::from_axis_angle(axis, rng.random_range(-3.0..3.0)),
            );
            let shape = match i % 4 {
                0 => SharedShape::cuboid(0.3, 0.05, 0.1),
                1 => SharedShape::ball(0.2),
                2 => SharedShape::capsule(glam::Vec3::ZERO, glam::Vec3::new(0.0, 0.4, 0.0), 0.05),
                _ => SharedShape::cylinder(0.3, 0.06),
            };
            parts.push((pose, shape));
        }
        let set = ObstacleSet::new(parts.clone());
        for _ in 0..2000 {
            let p = glam::Vec3::new(
                rng.random_range(-1.5..1.5),
                rng.random_range(-1.5..1.5),
                rng.random_range(-1.5..1.5),
            );
            let r = rng.random_range(0.0..0.4);
            let mut found = vec![false; parts.len()];
            set.within(p.into(), r, |id| {
                found[id as usize] = true;
                false
            });
            for (i, (pose, shape)) in parts.iter().enumerate() {
                let d =
                    parry3d::query::PointQuery::distance_to_point(shape.as_ref(), pose, p, true);
                if (d - r).abs() > 1e-5 {
                    assert_eq!(
                        found[i],
                        d <= r,
                        "obstacle {i}: distance {d}, query radius {r}"
                    );
                }
                let pd = set.parts[i].point_distance(p.into());
                assert!(pd <= d + 1e-5, "point distance {pd} above {d}");
            }
        }
    }
}
