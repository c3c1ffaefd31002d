//! Synthetic scans: the welded surface of a union of primitives, with the defects real scans
//! have (noise, holes, missing faces). Tests and benchmarks segment them and compare against
//! the primitives they were made from, which is the hand-computed answer.
//!
//! The surface is extracted by naive surface nets from the union's signed distance, so
//! members that touch or overlap share one welded surface, as a scanner would see them, and
//! not a pile of separate closed boxes (which would make segmentation trivial).

use crate::draw::MeshData;
use crate::geometry::Primitive;
use crate::math::Pose;
use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};

/// A primitive placed in the world, as the scan's ground truth.
#[derive(Clone, Debug)]
pub struct Solid {
    pub primitive: Primitive,
    pub pose: Pose,
}

/// How to scan.
#[derive(Clone, Debug)]
pub struct ScanSpec {
    /// Grid step of the surface extraction (about the triangle edge length).
    pub step: f64,
    /// Each vertex moves by up to this much along each axis (uniform noise).
    pub noise: f64,
    /// Round holes punched into the surface: (count, radius).
    pub holes: (usize, f64),
    /// Share of triangles dropped at random (missing faces).
    pub drop_share: f64,
    pub seed: u64,
}

impl Default for ScanSpec {
    fn default() -> Self {
        ScanSpec {
            step: 0.005,
            noise: 0.0,
            holes: (0, 0.0),
            drop_share: 0.0,
            seed: 1,
        }
    }
}

/// Signed distance to one primitive (negative inside). Exact for boxes, spheres and capped
/// cylinders, which is all the scans use.
pub fn signed_distance(solid: &Solid, p: &Point3<f64>) -> f64 {
    let l = solid.pose.inverse_transform_point(p);
    match &solid.primitive {
        Primitive::Box { size } => {
            let q = Vector3::new(
                l.x.abs() - size[0] * 0.5,
                l.y.abs() - size[1] * 0.5,
                l.z.abs() - size[2] * 0.5,
            );
            let outside = Vector3::new(q.x.max(0.0), q.y.max(0.0), q.z.max(0.0)).norm();
            outside + q.x.max(q.y).max(q.z).min(0.0)
        }
        Primitive::Sphere { radius } => l.coords.norm() - radius,
        Primitive::Cylinder { radius, length } => {
            let dr = (l.x * l.x + l.y * l.y).sqrt() - radius;
            let dz = l.z.abs() - length * 0.5;
            let outside = (dr.max(0.0).powi(2) + dz.max(0.0).powi(2)).sqrt();
            outside + dr.max(dz).min(0.0)
        }
        Primitive::Capsule { radius, length } => {
            let z = l.z.clamp(-length * 0.5, length * 0.5);
            (l.coords - Vector3::new(0.0, 0.0, z)).norm() - radius
        }
        Primitive::ConvexHull { .. } => f64::INFINITY,
    }
}

fn union_distance(solids: &[Solid], p: &Point3<f64>) -> f64 {
    solids
        .iter()
        .map(|s| signed_distance(s, p))
        .fold(f64::INFINITY, f64::min)
}

/// World-space bounds of a solid.
fn bounds(s: &Solid) -> ([f64; 3], [f64; 3]) {
    let r = s.pose.rotation.to_rotation_matrix();
    let m = r.matrix();
    let half: [f64; 3] = match &s.primitive {
        Primitive::Box { size } => {
            std::array::from_fn(|k| (0..3).map(|j| m[(k, j)].abs() * size[j] * 0.5).sum())
        }
        Primitive::Sphere { radius } => [*radius; 3],
        Primitive::Cylinder { radius, length } | Primitive::Capsule { radius, length } => {
            let cap = if matches!(s.primitive, Primitive::Capsule { .. }) {
                *radius
            } else {
                0.0
            };
            std::array::from_fn(|k| {
                let a = m[(k, 2)].abs();
                a * (length * 0.5 + cap) + radius * (1.0 - a * a).max(0.0).sqrt()
            })
        }
        Primitive::ConvexHull { .. } => [0.0; 3],
    };
    let c = s.pose.translation.vector;
    (
        [c.x - half[0], c.y - half[1], c.z - half[2]],
        [c.x + half[0], c.y + half[1], c.z + half[2]],
    )
}

/// The welded scan of the union of `solids`.
pub fn scan(solids: &[Solid], spec: &ScanSpec) -> MeshData {
    let h = spec.step;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for s in solids {
        let (a, b) = bounds(s);
        for k in 0..3 {
            lo[k] = lo[k].min(a[k] - 2.0 * h);
            hi[k] = hi[k].max(b[k] + 2.0 * h);
        }
    }
    let n: [usize; 3] = std::array::from_fn(|k| ((hi[k] - lo[k]) / h).ceil() as usize + 1);
    let at = |i: usize, j: usize, k: usize| {
        Point3::new(
            lo[0] + i as f64 * h,
            lo[1] + j as f64 * h,
            lo[2] + k as f64 * h,
        )
    };
    let gi = |i: usize, j: usize, k: usize| (k * n[1] + j) * n[0] + i;
    // distances at the grid points; far from every surface the exact value does not matter
    let mut d = vec![0.0f64; n[0] * n[1] * n[2]];
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                d[gi(i, j, k)] = union_distance(solids, &at(i, j, k));
            }
        }
    }
    // one vertex per cell that the surface crosses: the mean of its edge crossings, then
    // projected onto the surface by the distance's gradient
    let cells = [n[0] - 1, n[1] - 1, n[2] - 1];
    let ci = |i: usize, j: usize, k: usize| (k * cells[1] + j) * cells[0] + i;
    let mut vertex_of = vec![u32::MAX; cells[0] * cells[1] * cells[2]];
    let mut positions: Vec<Point3<f64>> = Vec::new();
    const CORNERS: [[usize; 3]; 8] = [
        [0, 0, 0],
        [1, 0, 0],
        [0, 1, 0],
        [1, 1, 0],
        [0, 0, 1],
        [1, 0, 1],
        [0, 1, 1],
        [1, 1, 1],
    ];
    const EDGES: [(usize, usize); 12] = [
        (0, 1),
        (2, 3),
        (4, 5),
        (6, 7),
        (0, 2),
        (1, 3),
        (4, 6),
        (5, 7),
        (0, 4),
        (1, 5),
        (2, 6),
        (3, 7),
    ];
    for k in 0..cells[2] {
        for j in 0..cells[1] {
            for i in 0..cells[0] {
                let v: [f64; 8] = std::array::from_fn(|c| {
                    d[gi(i + CORNERS[c][0], j + CORNERS[c][1], k + CORNERS[c][2])]
                });
                let inside = v.iter().filter(|x| **x < 0.0).count();
                if inside == 0 || inside == 8 {
                    continue;
                }
                let mut sum = Vector3::zeros();
                let mut count = 0.0;
                for (a, b) in EDGES {
                    if (v[a] < 0.0) != (v[b] < 0.0) {
                        let t = v[a] / (v[a] - v[b]);
                        let pa = at(i + CORNERS[a][0], j + CORNERS[a][1], k + CORNERS[a][2]);
                        let pb = at(i + CORNERS[b][0], j + CORNERS[b][1], k + CORNERS[b][2]);
                        sum += pa.coords + (pb - pa) * t;
                        count += 1.0;
                    }
                }
                let mut p = Point3::from(sum / count);
                for _ in 0..3 {
                    let e = 1e-4 * h;
                    let f = union_distance(solids, &p);
                    let g = Vector3::new(
                        union_distance(solids, &(p + Vector3::x() * e)) - f,
                        union_distance(solids, &(p + Vector3::y() * e)) - f,
                        union_distance(solids, &(p + Vector3::z() * e)) - f,
                    ) / e;
                    let g2 = g.norm_squared();
                    if g2 < 1e-12 {
                        break;
                    }
                    let step = g * (f / g2);
                    // a vertex stays near its cell (sharp edges would pull it away)
                    if step.norm() > h {
                        break;
                    }
                    p -= step;
                }
                vertex_of[ci(i, j, k)] = positions.len() as u32;
                positions.push(p);
            }
        }
    }
    // one quad per grid edge the surface crosses, between the four cells around that edge,
    // wound so that its normal points out of the solid
    let mut tris: Vec<[u32; 3]> = Vec::new();
    for k in 1..n[2] - 1 {
        for j in 1..n[1] - 1 {
            for i in 1..n[0] - 1 {
                let g = [i, j, k];
                let d0 = d[gi(i, j, k)];
                for a in 0..3 {
                    let mut g1 = g;
                    g1[a] += 1;
                    if g1[a] >= n[a] {
                        continue;
                    }
                    let d1 = d[gi(g1[0], g1[1], g1[2])];
                    if (d0 < 0.0) == (d1 < 0.0) {
                        continue;
                    }
                    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
                    let cell = |db: usize, dc: usize| {
                        let mut x = g;
                        x[b] -= db;
                        x[c] -= dc;
                        if x[0] >= cells[0] || x[1] >= cells[1] || x[2] >= cells[2] {
                            return u32::MAX;
                        }
                        vertex_of[ci(x[0], x[1], x[2])]
                    };
                    let q = [cell(1, 1), cell(0, 1), cell(0, 0), cell(1, 0)];
                    if q.contains(&u32::MAX) {
                        continue;
                    }
                    let q = if d0 < 0.0 {
                        q
                    } else {
                        [q[3], q[2], q[1], q[0]]
                    };
                    tris.push([q[0], q[1], q[2]]);
                    tris.push([q[0], q[2], q[3]]);
                }
            }
        }
    }
    // defects
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(spec.seed);
    let holes: Vec<Point3<f64>> = (0..spec.holes.0)
        .filter_map(|_| {
            positions
                .get(rng.random_range(0..positions.len().max(1)))
                .copied()
        })
        .collect();
    tris.retain(|t| {
        let c = Point3::from(
            (positions[t[0] as usize].coords
                + positions[t[1] as usize].coords
                + positions[t[2] as usize].coords)
                / 3.0,
        );
        let in_hole = holes.iter().any(|h| (h - c).norm() < spec.holes.1);
        let dropped = spec.drop_share > 0.0 && rng.random::<f64>() < spec.drop_share;
        !(in_hole || dropped)
    });
    for p in &mut positions {
        if spec.noise > 0.0 {
            for k in 0..3 {
                p[k] += rng.random_range(-spec.noise..=spec.noise);
            }
        }
    }
    // keep only the vertices a triangle uses
    let mut remap = vec![u32::MAX; positions.len()];
    let mut out = MeshData::default();
    for t in &tris {
        for &v in t {
            if remap[v as usize] == u32::MAX {
                remap[v as usize] = out.positions.len() as u32;
                let p = positions[v as usize];
                out.positions.push([p.x as f32, p.y as f32, p.z as f32]);
            }
            out.indices.push(remap[v as usize]);
        }
    }
    out
}

/// Writes a mesh as OBJ (what `tapom segment` and the app read).
pub fn write_obj(mesh: &MeshData, path: &std::path::Path, comment: &str) -> std::io::Result<()> {
    use std::io::Write;
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    for line in comment.lines() {
        writeln!(f, "# {line}")?;
    }
    for p in &mesh.positions {
        writeln!(f, "v {:.5} {:.5} {:.5}", p[0], p[1], p[2])?;
    }
    for t in mesh.indices.chunks_exact(3) {
        writeln!(f, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
    }
    f.flush()
}

/// A box solid.
pub fn cuboid(size: [f64; 3], xyz: [f64; 3]) -> Solid {
    Solid {
        primitive: Primitive::Box { size },
        pose: crate::math::pose(xyz, [0.0; 3]),
    }
}

/// A cylinder solid with axis local z turned by `rpy`.
pub fn tube(radius: f64, length: f64, xyz: [f64; 3], rpy: [f64; 3]) -> Solid {
    Solid {
        primitive: Primitive::Cylinder { radius, length },
        pose: crate::math::pose(xyz, rpy),
    }
}

/// A sphere solid.
pub fn ball(radius: f64, xyz: [f64; 3]) -> Solid {
    Solid {
        primitive: Primitive::Sphere { radius },
        pose: crate::math::pose(xyz, [0.0; 3]),
    }
}

/// The ground truth of the bundled test scans, by name: `frame` (the `window` scene's four
/// bars), `shelf` (the `shelf` scene's five boards and a back panel), `scaffold` (two
/// standards and three ledgers, 50 mm tubes) and `frame_pipe_ball` (the frame with a pipe and
/// a ball beside it).
pub fn named(name: &str) -> Option<Vec<Solid>> {
    use std::f64::consts::FRAC_PI_2;
    Some(match name {
        "frame" => vec![
            cuboid([0.05, 0.5, 0.05], [0.55, 0.0, 0.675]),
            cuboid([0.05, 0.5, 0.05], [0.55, 0.0, 0.225]),
            cuboid([0.05, 0.05, 0.4], [0.55, 0.225, 0.45]),
            cuboid([0.05, 0.05, 0.4], [0.55, -0.225, 0.45]),
        ],
        "shelf" => vec![
            cuboid([0.3, 0.03, 0.81], [0.65, 0.265, 0.625]),
            cuboid([0.3, 0.03, 0.81], [0.65, -0.265, 0.625]),
            cuboid([0.3, 0.5, 0.03], [0.65, 0.0, 0.235]),
            cuboid([0.3, 0.5, 0.03], [0.65, 0.0, 0.665]),
            cuboid([0.3, 0.5, 0.03], [0.65, 0.0, 1.015]),
            cuboid([0.03, 0.56, 0.81], [0.815, 0.0, 0.625]),
        ],
        "scaffold" => vec![
            tube(0.025, 1.2, [0.6, 0.3, 0.6], [0.0; 3]),
            tube(0.025, 1.2, [0.6, -0.3, 0.6], [0.0; 3]),
            tube(0.025, 0.6, [0.6, 0.0, 0.2], [FRAC_PI_2, 0.0, 0.0]),
            tube(0.025, 0.6, [0.6, 0.0, 0.65], [FRAC_PI_2, 0.0, 0.0]),
            tube(0.025, 0.6, [0.6, 0.0, 1.1], [FRAC_PI_2, 0.0, 0.0]),
        ],
        "frame_pipe_ball" => {
            let mut s = named("frame")?;
            s.push(tube(0.04, 0.6, [0.55, 0.5, 0.45], [0.0; 3]));
            s.push(ball(0.08, [0.55, -0.5, 0.45]));
            s
        }
        _ => return None,
    })
}
