//! Bounding spheres of a shape, fitted once at load, so that no point of the shape lies
//! outside their union. They are the broad phase of the fast checker: a sphere that is far
//! from everything proves its part of the shape is too, and only shapes whose spheres touch
//! something reach the exact test. They also carry the per-joint motion bounds of the
//! certified edge check (a sphere near the gripper moves less than one at the far end of a
//! beam).
//!
//! The fits trade count for tightness: a box gets a grid of near-cubic cells (at most
//! [`MAX_SPHERES`]), a capsule or cylinder a row along its axis, a hull slabs along its
//! longest extent. Each is proved to cover its shape in the tests below by sampling.

use super::narrow::ShapeKind;
use glam::Vec3A;
use parry3d::shape::SharedShape;

/// At most this many spheres per shape.
pub const MAX_SPHERES: usize = 32;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub c: Vec3A,
    pub r: f32,
}

/// Spheres whose union contains `shape`, in the shape's own frame.
pub fn fit(shape: &SharedShape) -> Vec<Sphere> {
    match ShapeKind::of(shape) {
        ShapeKind::Ball { r } => vec![Sphere { c: Vec3A::ZERO, r }],
        ShapeKind::Capsule { a, b, r } => row(a, b, r, r),
        ShapeKind::Cuboid { half } => box_grid(half),
        ShapeKind::Cylinder { half_height, r } => {
            let (a, b) = (
                Vec3A::new(0.0, -half_height, 0.0),
                Vec3A::new(0.0, half_height, 0.0),
            );
            if half_height <= r {
                // a disk: one sphere through its rim
                vec![Sphere {
                    c: Vec3A::ZERO,
                    r: (r * r + half_height * half_height).sqrt(),
                }]
            } else {
                // centres at the middle of equal slabs along the axis: each covers a slab of
                // half-width `step/2` and radius r; the end slabs reach the flat faces
                let n = ((2.0 * half_height / (2.0 * r)).ceil() as usize).clamp(1, MAX_SPHERES);
                let step = 2.0 * half_height / n as f32;
                let radius = (r * r + 0.25 * step * step).sqrt();
                (0..n)
                    .map(|k| Sphere {
                        c: a + (b - a) * ((k as f32 + 0.5) / n as f32),
                        r: radius,
                    })
                    .collect()
            }
        }
        ShapeKind::Other => hull_slabs(shape),
    }
}

/// Spheres on the segment a-b (endpoints included) covering the segment swept by `r`: a
/// point at axial offset at most step/2 from a centre and within r of the axis is within
/// sqrt(r^2 + step^2/4); the caps are centred on the endpoints. Centres are at most
/// `spacing` apart.
fn row(a: Vec3A, b: Vec3A, r: f32, spacing: f32) -> Vec<Sphere> {
    let len = (b - a).length();
    if len <= 1e-9 {
        return vec![Sphere { c: a, r }];
    }
    let gaps = ((len / spacing.max(1e-6)).ceil() as usize).clamp(1, MAX_SPHERES - 1);
    let step = len / gaps as f32;
    let radius = (r * r + 0.25 * step * step).sqrt();
    (0..=gaps)
        .map(|k| Sphere {
            c: a + (b - a) * (k as f32 / gaps as f32),
            r: radius,
        })
        .collect()
}

/// A grid of cells over the box, near-cubic with the thinnest extent as the side unless
/// that needs more than [`MAX_SPHERES`] cells; each cell's sphere is its circumsphere.
fn box_grid(half: Vec3A) -> Vec<Sphere> {
    let h = half.to_array();
    let thinnest = h.iter().cloned().fold(f32::INFINITY, f32::min).max(1e-6);
    let mut side = 2.0 * thinnest;
    // a hair under the ratio, so 0.6 / 0.04 is 15 cells and not 16 from rounding
    let count = |side: f32| h.map(|x| ((2.0 * x / side - 1e-4).ceil() as usize).max(1));
    let mut n = count(side);
    while n[0] * n[1] * n[2] > MAX_SPHERES {
        side *= 1.15;
        n = count(side);
    }
    let cell = Vec3A::new(h[0] / n[0] as f32, h[1] / n[1] as f32, h[2] / n[2] as f32);
    let r = cell.length();
    let mut out = Vec::with_capacity(n[0] * n[1] * n[2]);
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                let c = Vec3A::new(
                    -h[0] + cell.x * (2 * i + 1) as f32,
                    -h[1] + cell.y * (2 * j + 1) as f32,
                    -h[2] + cell.z * (2 * k + 1) as f32,
                );
                out.push(Sphere { c, r });
            }
        }
    }
    out
}

/// A hull cut into slabs along its longest extent. The part of a convex hull inside a slab
/// is the hull of its vertices there and of the points where its edges cross the slab's
/// planes, so a sphere around those points covers it.
fn hull_slabs(shape: &SharedShape) -> Vec<Sphere> {
    let Some(poly) = shape.as_convex_polyhedron() else {
        // anything else parry knows: its bounding sphere
        let bs = shape.compute_local_bounding_sphere();
        return vec![Sphere {
            c: bs.center.into(),
            r: bs.radius,
        }];
    };
    let pts: Vec<Vec3A> = poly.points().iter().map(|&p| p.into()).collect();
    let (lo, hi) = pts.iter().fold(
        (Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let ext = (hi - lo).to_array();
    let axis = (0..3)
        .max_by(|&a, &b| ext[a].total_cmp(&ext[b]))
        .unwrap_or(0);
    let shortest = ext.iter().cloned().fold(f32::INFINITY, f32::min).max(1e-6);
    let slabs = ((ext[axis] / shortest).ceil() as usize).clamp(1, 8);
    let (x0, w) = (lo.to_array()[axis], ext[axis] / slabs as f32);
    let mut out = Vec::with_capacity(slabs);
    for s in 0..slabs {
        let (a, b) = (x0 + w * s as f32, x0 + w * (s + 1) as f32);
        let mut inside: Vec<Vec3A> = pts
            .iter()
            .copied()
            .filter(|p| {
                let x = p.to_array()[axis];
                x >= a && x <= b
            })
            .collect();
        for e in poly.edges() {
            let (p, q) = (pts[e.vertices[0] as usize], pts[e.vertices[1] as usize]);
            let (xp, xq) = (p.to_array()[axis], q.to_array()[axis]);
            for plane in [a, b] {
                if (xp - plane) * (xq - plane) < 0.0 {
                    inside.push(p + (q - p) * ((plane - xp) / (xq - xp)));
                }
            }
        }
        if inside.is_empty() {
            continue;
        }
        out.push(enclosing(&inside));
    }
    out
}

/// A sphere around points: centred on their box, radius the farthest point (not minimal,
/// but enough for a broad phase).
pub fn enclosing(points: &[Vec3A]) -> Sphere {
    let (lo, hi) = points.iter().fold(
        (Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let c = 0.5 * (lo + hi);
    let r = points.iter().map(|p| (*p - c).length()).fold(0.0, f32::max);
    // rounding of the farthest distance: never let a vertex fall outside
    Sphere {
        c,
        r: r * (1.0 + 1e-6) + 1e-7,
    }
}

/// One sphere around a set of spheres.
pub fn enclosing_spheres(spheres: &[Sphere]) -> Sphere {
    let (lo, hi) = spheres.iter().fold(
        (Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY)),
        |(lo, hi), s| (lo.min(s.c - s.r), hi.max(s.c + s.r)),
    );
    let c = 0.5 * (lo + hi);
    let r = spheres
        .iter()
        .map(|s| (s.c - c).length() + s.r)
        .fold(0.0, f32::max);
    Sphere {
        c,
        r: r * (1.0 + 1e-6) + 1e-7,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Every sampled point of the shape (inside and on its surface) lies in some sphere.
    fn covers(shape: &SharedShape) -> usize {
        let spheres = fit(shape);
        assert!(!spheres.is_empty() && spheres.len() <= MAX_SPHERES);
        let aabb = shape.compute_local_aabb();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let mut tested = 0;
        for _ in 0..40_000 {
            let p = glam::Vec3::new(
                rng.random_range(aabb.mins.x..=aabb.maxs.x),
                rng.random_range(aabb.mins.y..=aabb.maxs.y),
                rng.random_range(aabb.mins.z..=aabb.maxs.z),
            );
            // inside points, and their projections onto the surface
            let proj = shape.project_local_point(p, false);
            for q in [p, proj.point] {
                if !shape.contains_local_point(q) && q != proj.point {
                    continue;
                }
                tested += 1;
                let qa: Vec3A = q.into();
                assert!(
                    spheres.iter().any(|s| (qa - s.c).length() <= s.r + 1e-6),
                    "point {q} of the shape outside every sphere"
                );
            }
        }
        tested
    }

    #[test]
    fn fitted_spheres_cover_their_shapes() {
        let shapes = [
            SharedShape::ball(0.08),
            SharedShape::capsule(
                glam::Vec3::new(0.0, 0.0, -0.21),
                glam::Vec3::new(0.0, 0.0, 0.21),
                0.097,
            ),
            SharedShape::cuboid(0.3, 0.02, 0.02),
            SharedShape::cuboid(0.5, 0.05, 0.05),
            SharedShape::cuboid(0.3, 0.3, 0.0075),
            SharedShape::cylinder(0.35, 0.008),
            SharedShape::cylinder(0.01, 0.2),
            SharedShape::convex_hull(&[
                glam::Vec3::new(0.0, 0.0, 0.0),
                glam::Vec3::new(0.4, 0.05, 0.0),
                glam::Vec3::new(0.0, 0.1, 0.02),
                glam::Vec3::new(0.2, 0.0, 0.1),
                glam::Vec3::new(0.45, 0.1, 0.08),
            ])
            .unwrap(),
        ];
        for s in &shapes {
            assert!(covers(s) > 1000);
        }
    }

    #[test]
    fn a_long_bar_gets_a_row_of_tight_spheres() {
        // the 0.6 x 0.04 x 0.04 rod: 15 cubic cells, each sphere 0.0346 m
        let s = fit(&SharedShape::cuboid(0.3, 0.02, 0.02));
        assert_eq!(s.len(), 15);
        assert!((s[0].r - 0.02 * 3f32.sqrt()).abs() < 1e-6);
        // a 0.425 m capsule of radius 0.097: endpoints plus a sphere every radius
        let c = fit(&SharedShape::capsule(
            glam::Vec3::ZERO,
            glam::Vec3::new(0.425, 0.0, 0.0),
            0.097,
        ));
        assert_eq!(c.len(), 6);
        assert!(c[0].r < 0.097 * 1.12);
    }
}
