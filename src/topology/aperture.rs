//! The channel's free aperture: the opening a loop goes around, not the polygon of its
//! contact points (`interpretation.md`, "Beyond the paper").
//!
//! The loop's parts are cut with the loop plane. Each cut of a convex part is a convex
//! polygon; their union (each grown by the contact tolerance, so parts that touch within it
//! close the ring) encloses holes. The hole the loop goes around, minus every other part
//! crossing the plane there, is the free region. Its largest piece is the aperture, with its
//! area, its inscribed circle (the pole of inaccessibility: where keyframes aim) and a
//! triangulation for uniform sampling.
//!
//! Why it matters: four big boxes around a small hole touch at the centres of their shared
//! faces, far out in the wall, so the contact polygon is mostly wall; and three boards that
//! meet at a corner give a contact triangle that bounds no hole at all (in the nerve of the
//! parts that triangle is filled). The aperture tells both apart from a real opening.

use super::channel::{convex_hull, Plane};
use crate::geometry::Primitive;
use crate::math::Pose;
use geo::algorithm::buffer::{BufferStyle, LineJoin};
use geo::{
    Area, BooleanOps, BoundingRect, Buffer, Coord, LineString, MultiPolygon, Polygon,
    TriangulateEarcut,
};
use nalgebra::{Point3, Vector2, Vector3};
use rand::Rng;

/// Vertices per circle when a round cut (cylinder, sphere, capsule) becomes a polygon: the
/// inscribed 96-gon misses 0.07 % of the disc's area.
const CIRCLE_VERTICES: usize = 96;

/// The cut of a convex primitive with the plane: a convex polygon in plane coordinates,
/// counter-clockwise, or None when the plane misses the part (or only grazes it).
pub fn section(prim: &Primitive, pose: &Pose, plane: &Plane) -> Option<Vec<Vector2<f64>>> {
    let world = |p: Vector3<f64>| pose.transform_point(&Point3::from(p)).coords;
    let mut pts: Vec<Vector2<f64>> = Vec::new();
    match prim {
        Primitive::Sphere { radius } => disc(&world(Vector3::zeros()), *radius, plane, &mut pts),
        Primitive::Box { size } => {
            let h = Vector3::new(size[0], size[1], size[2]) * 0.5;
            let v: Vec<Vector3<f64>> = (0..8)
                .map(|i| {
                    world(Vector3::new(
                        if i & 1 == 0 { -h.x } else { h.x },
                        if i & 2 == 0 { -h.y } else { h.y },
                        if i & 4 == 0 { -h.z } else { h.z },
                    ))
                })
                .collect();
            // the twelve edges join corners that differ in one coordinate
            let edges: Vec<(usize, usize)> = (0..8)
                .flat_map(|i| [1, 2, 4].map(|b| (i, i ^ b)))
                .filter(|(i, j)| i < j)
                .collect();
            cut_edges(&v, &edges, plane, &mut pts);
        }
        Primitive::Cylinder { radius, length } => {
            prism(*radius, *length, &world, plane, &mut pts);
        }
        Primitive::Capsule { radius, length } => {
            prism(*radius, *length, &world, plane, &mut pts);
            for z in [-0.5 * length, 0.5 * length] {
                disc(&world(Vector3::new(0.0, 0.0, z)), *radius, plane, &mut pts);
            }
        }
        Primitive::ConvexHull { points } => {
            // the cut of conv(P) is the hull of the cuts of all segments between points on
            // the two sides of the plane (and the points on it)
            let v: Vec<Vector3<f64>> = points
                .iter()
                .map(|p| world(Vector3::new(p[0], p[1], p[2])))
                .collect();
            let edges: Vec<(usize, usize)> = (0..v.len())
                .flat_map(|i| (i + 1..v.len()).map(move |j| (i, j)))
                .collect();
            cut_edges(&v, &edges, plane, &mut pts);
        }
    }
    let hull = convex_hull(&pts);
    (hull.len() >= 3 && super::channel::area_centroid(&hull).0 > 1e-12).then_some(hull)
}

/// Where the plane crosses the edges (i, j) of a polytope with vertices `v`.
fn cut_edges(
    v: &[Vector3<f64>],
    edges: &[(usize, usize)],
    plane: &Plane,
    out: &mut Vec<Vector2<f64>>,
) {
    let d: Vec<f64> = v.iter().map(|p| plane.distance(p)).collect();
    for (i, p) in v.iter().enumerate() {
        if d[i].abs() < 1e-12 {
            out.push(plane.project(p));
        }
    }
    for &(i, j) in edges {
        if (d[i] < 0.0 && d[j] > 0.0) || (d[i] > 0.0 && d[j] < 0.0) {
            let t = d[i] / (d[i] - d[j]);
            out.push(plane.project(&(v[i] + (v[j] - v[i]) * t)));
        }
    }
}

/// A cylinder of `radius` and `length` along local z as a prism on two inscribed polygons.
fn prism(
    radius: f64,
    length: f64,
    world: &dyn Fn(Vector3<f64>) -> Vector3<f64>,
    plane: &Plane,
    out: &mut Vec<Vector2<f64>>,
) {
    let n = CIRCLE_VERTICES;
    let mut v = Vec::with_capacity(2 * n);
    for z in [-0.5 * length, 0.5 * length] {
        for k in 0..n {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            v.push(world(Vector3::new(radius * a.cos(), radius * a.sin(), z)));
        }
    }
    let mut edges = Vec::with_capacity(3 * n);
    for k in 0..n {
        edges.push((k, n + k)); // side lines
        edges.push((k, (k + 1) % n)); // bottom cap
        edges.push((n + k, n + (k + 1) % n)); // top cap
    }
    cut_edges(&v, &edges, plane, out);
}

/// The cut of a ball: a disc, as an inscribed polygon.
fn disc(c: &Vector3<f64>, radius: f64, plane: &Plane, out: &mut Vec<Vector2<f64>>) {
    let d = plane.distance(c);
    if d.abs() >= radius {
        return;
    }
    let r = (radius * radius - d * d).sqrt();
    let c2 = plane.project(c);
    for k in 0..CIRCLE_VERTICES {
        let a = std::f64::consts::TAU * k as f64 / CIRCLE_VERTICES as f64;
        out.push(c2 + Vector2::new(a.cos(), a.sin()) * r);
    }
}

/// The free opening of one channel, in its plane's coordinates.
#[derive(Clone, Debug)]
pub struct Aperture {
    /// Outer boundary, counter-clockwise about the normal.
    pub polygon: Vec<Vector2<f64>>,
    /// Other parts standing inside the opening (clockwise rings).
    pub holes: Vec<Vec<Vector2<f64>>>,
    pub area: f64,
    /// Centre of the inscribed circle, in plane coordinates.
    pub center2: Vector2<f64>,
    /// The same centre in the world.
    pub center: Vector3<f64>,
    pub inscribed_radius: f64,
    /// Extent of the loop's parts along the normal.
    pub thickness: f64,
    /// Half-size along the plane's u and v axes (of the outer boundary's bounding box).
    pub extents: (f64, f64),
    /// Triangles covering the region, with cumulative areas, for uniform sampling.
    triangles: Vec<[Vector2<f64>; 3]>,
    cumulative: Vec<f64>,
}

impl Aperture {
    /// Outer boundary in the world.
    pub fn polygon_world(&self, plane: &Plane) -> Vec<Vector3<f64>> {
        self.polygon.iter().map(|q| plane.lift(q)).collect()
    }

    /// A point uniform over the region (holes excluded).
    pub fn sample<R: Rng>(&self, rng: &mut R) -> Vector2<f64> {
        let total = self.cumulative.last().copied().unwrap_or(0.0);
        if total <= 0.0 {
            return self.center2;
        }
        let pick = rng.random_range(0.0..total);
        let k = self
            .cumulative
            .partition_point(|&c| c <= pick)
            .min(self.triangles.len() - 1);
        let [a, b, c] = self.triangles[k];
        let (mut r1, mut r2): (f64, f64) = (rng.random(), rng.random());
        if r1 + r2 > 1.0 {
            r1 = 1.0 - r1;
            r2 = 1.0 - r2;
        }
        a + (b - a) * r1 + (c - a) * r2
    }

    /// A point uniform in the inscribed disc (the part of the opening farthest from its rim).
    pub fn sample_disc<R: Rng>(&self, rng: &mut R) -> Vector2<f64> {
        let r = self.inscribed_radius * rng.random::<f64>().sqrt();
        let a = rng.random_range(0.0..std::f64::consts::TAU);
        self.center2 + Vector2::new(a.cos(), a.sin()) * r
    }

    /// Is `p` (plane coordinates) inside the region?
    pub fn contains(&self, p: &Vector2<f64>) -> bool {
        inside_ring(&self.polygon, p) && !self.holes.iter().any(|h| inside_ring(h, p))
    }
}

/// Why a loop has no aperture.
#[derive(Clone, Debug, PartialEq)]
pub enum NoAperture {
    /// The parts' cuts enclose no bounded free region: the loop bounds no hole.
    NoHole,
    /// The hole is there but other parts fill it.
    Filled,
}

/// The opening a loop goes around.
#[derive(Clone, Debug)]
pub struct Opening {
    /// The largest free piece (by inscribed radius).
    pub aperture: Aperture,
    /// The whole hole the loop's parts enclose, before other parts are taken out (outer
    /// boundary, plane coordinates): what "contains an accepted channel" is tested against.
    pub hole: Vec<Vector2<f64>>,
    /// Free pieces the other parts cut the hole into.
    pub pieces: usize,
}

fn to_geo(poly: &[Vector2<f64>]) -> Polygon<f64> {
    let mut ring: Vec<Coord<f64>> = poly.iter().map(|p| Coord { x: p.x, y: p.y }).collect();
    if let Some(&f) = ring.first() {
        ring.push(f);
    }
    Polygon::new(LineString::new(ring), vec![])
}

fn ring_of(ls: &LineString<f64>) -> Vec<Vector2<f64>> {
    let mut v: Vec<Vector2<f64>> = ls.coords().map(|c| Vector2::new(c.x, c.y)).collect();
    if v.len() > 1 && v.first() == v.last() {
        v.pop();
    }
    v
}

/// Signed area of a ring (positive: counter-clockwise).
fn signed_area(r: &[Vector2<f64>]) -> f64 {
    (0..r.len())
        .map(|i| {
            let (p, q) = (r[i], r[(i + 1) % r.len()]);
            p.x * q.y - q.x * p.y
        })
        .sum::<f64>()
        * 0.5
}

/// Even-odd point-in-ring test (any simple ring, convex or not).
pub fn inside_ring(ring: &[Vector2<f64>], p: &Vector2<f64>) -> bool {
    let mut inside = false;
    let n = ring.len();
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + n - 1) % n]);
        if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
            inside = !inside;
        }
    }
    inside
}

fn segment_distance(p: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    let e = b - a;
    let t = ((p - a).dot(&e) / e.norm_squared().max(1e-300)).clamp(0.0, 1.0);
    (p - (a + e * t)).norm()
}

/// Distance from `p` to the nearest boundary point of `poly` (outer ring and holes).
fn boundary_distance(poly: &Polygon<f64>, p: &Vector2<f64>) -> f64 {
    std::iter::once(poly.exterior())
        .chain(poly.interiors())
        .flat_map(|ls| ls.lines())
        .map(|l| {
            segment_distance(
                p,
                &Vector2::new(l.start.x, l.start.y),
                &Vector2::new(l.end.x, l.end.y),
            )
        })
        .fold(f64::INFINITY, f64::min)
}

/// Signed distance from `p` to the boundary of `poly`: positive inside, negative outside.
fn signed_boundary_distance(poly: &Polygon<f64>, p: &Vector2<f64>) -> f64 {
    let d = boundary_distance(poly, p);
    let inside = inside_ring(&ring_of(poly.exterior()), p)
        && !poly.interiors().iter().any(|h| inside_ring(&ring_of(h), p));
    if inside {
        d
    } else {
        -d
    }
}

/// Inscribed circle of one free piece: the pole of inaccessibility (the inside point
/// farthest from the boundary), found to 0.1 % of the piece's size by branch and bound over
/// square cells (the polylabel algorithm): a cell of half-size h centred at c can hold no
/// point farther than d(c) + h sqrt 2, so cells that cannot beat the best are dropped.
fn inscribed_circle(poly: &Polygon<f64>) -> (Vector2<f64>, f64) {
    let Some(rect) = poly.bounding_rect() else {
        return (Vector2::zeros(), 0.0);
    };
    let (w, h) = (rect.width(), rect.height());
    let precision = (w.min(h) * 1e-3).max(1e-9);
    let cell = w.min(h).max(1e-12);
    let dist = |c: &Vector2<f64>| signed_boundary_distance(poly, c);
    // seeds: the area centroid and a grid of cells covering the box
    let centroid = {
        let r = ring_of(poly.exterior());
        super::channel::area_centroid(&r).1
    };
    let mut best = (centroid, dist(&centroid));
    // max-heap on the cell's bound d + h sqrt 2 (ordered by its bits: all bounds compared
    // are finite)
    struct Cell(f64, Vector2<f64>, f64, f64); // (bound, centre, half-size, distance)
    impl PartialEq for Cell {
        fn eq(&self, o: &Self) -> bool {
            self.0.total_cmp(&o.0).is_eq()
        }
    }
    impl Eq for Cell {}
    impl PartialOrd for Cell {
        fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(o))
        }
    }
    impl Ord for Cell {
        fn cmp(&self, o: &Self) -> std::cmp::Ordering {
            self.0.total_cmp(&o.0)
        }
    }
    let make = |c: Vector2<f64>, hs: f64| {
        let d = dist(&c);
        Cell(d + hs * std::f64::consts::SQRT_2, c, hs, d)
    };
    let mut queue = std::collections::BinaryHeap::new();
    let half = cell * 0.5;
    let mut x = rect.min().x;
    while x < rect.max().x {
        let mut y = rect.min().y;
        while y < rect.max().y {
            queue.push(make(Vector2::new(x + half, y + half), half));
            y += cell;
        }
        x += cell;
    }
    while let Some(Cell(bound, c, hs, d)) = queue.pop() {
        if d > best.1 {
            best = (c, d);
        }
        if bound - best.1 <= precision {
            continue;
        }
        let q = hs * 0.5;
        for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
            queue.push(make(c + Vector2::new(sx * q, sy * q), q));
        }
    }
    (best.0, best.1.max(0.0))
}

/// Finds the opening that the cuts `loop_cuts` enclose (grown by `tol` so that contacts
/// within the contact tolerance close the ring), choosing the hole that contains `hint`
/// (else the nearest one), and takes the other parts' cuts `others` out of it.
pub fn find(
    loop_cuts: &[Vec<Vector2<f64>>],
    others: &[Vec<Vector2<f64>>],
    tol: f64,
    hint: &Vector2<f64>,
    plane: &Plane,
    thickness: f64,
) -> Result<Opening, NoAperture> {
    let grow = tol.max(1e-7) * 1.01;
    // sharp (mitred) corners, so that growing and shrinking back gives the cut's corners
    let style = || BufferStyle::new(grow).line_join(LineJoin::Miter(0.2));
    let grown: Vec<MultiPolygon<f64>> = loop_cuts
        .iter()
        .map(|c| to_geo(c).buffer_with_style(style()))
        .collect();
    let ring = geo::unary_union(&grown);
    // every bounded free region of the ring, as a counter-clockwise outer boundary
    let holes: Vec<Vec<Vector2<f64>>> = ring
        .0
        .iter()
        .flat_map(|p| p.interiors().iter().map(ring_of))
        .map(|mut h| {
            if signed_area(&h) < 0.0 {
                h.reverse();
            }
            h
        })
        .filter(|h| signed_area(h) > 1e-12)
        .collect();
    let hole = holes
        .iter()
        .map(|h| {
            let d = if inside_ring(h, hint) {
                0.0
            } else {
                (0..h.len())
                    .map(|i| segment_distance(hint, &h[i], &h[(i + 1) % h.len()]))
                    .fold(f64::INFINITY, f64::min)
            };
            (d, h)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, h)| h.clone())
        .ok_or(NoAperture::NoHole)?;
    // back out to the parts' true surfaces, then take every part (the loop's own, undilated,
    // and the others) out of it
    let region = to_geo(&hole).buffer_with_style(style());
    let bbox = region.bounding_rect();
    let overlaps = |c: &Vec<Vector2<f64>>| {
        let Some(b) = bbox else { return false };
        let (lo, hi) = bounds(c);
        lo.x <= b.max().x && hi.x >= b.min().x && lo.y <= b.max().y && hi.y >= b.min().y
    };
    let solid: Vec<Polygon<f64>> = loop_cuts
        .iter()
        .chain(others.iter())
        .filter(|c| overlaps(c))
        .map(|c| to_geo(c))
        .collect();
    let free = if solid.is_empty() {
        region
    } else {
        region.difference(&geo::unary_union(&solid))
    };
    let total = signed_area(&hole).abs();
    let pieces: Vec<(Polygon<f64>, Vector2<f64>, f64)> = free
        .0
        .into_iter()
        .filter(|p| p.unsigned_area() > 1e-6 * total.max(1e-12))
        .map(|p| {
            let (c, r) = inscribed_circle(&p);
            (p, c, r)
        })
        .collect();
    let count = pieces.len();
    let (poly, center2, inscribed_radius) = pieces
        .into_iter()
        .max_by(|a, b| a.2.total_cmp(&b.2))
        .ok_or(NoAperture::Filled)?;
    let mut outer = ring_of(poly.exterior());
    if signed_area(&outer) < 0.0 {
        outer.reverse();
    }
    let inner: Vec<Vec<Vector2<f64>>> = poly.interiors().iter().map(ring_of).collect();
    let mut triangles = Vec::new();
    let mut cumulative = Vec::new();
    let mut acc = 0.0;
    for t in poly.earcut_triangles() {
        let [a, b, c] = [t.v1(), t.v2(), t.v3()].map(|c| Vector2::new(c.x, c.y));
        acc += ((b - a).x * (c - a).y - (b - a).y * (c - a).x).abs() * 0.5;
        triangles.push([a, b, c]);
        cumulative.push(acc);
    }
    let (lo, hi) = bounds(&outer);
    let aperture = Aperture {
        area: poly.unsigned_area(),
        polygon: outer,
        holes: inner,
        center: plane.lift(&center2),
        center2,
        inscribed_radius,
        thickness,
        extents: (0.5 * (hi.x - lo.x), 0.5 * (hi.y - lo.y)),
        triangles,
        cumulative,
    };
    Ok(Opening {
        aperture,
        hole,
        pieces: count,
    })
}

/// The axis-aligned bounds (min, max corner) of a 2-D point set.
fn bounds(points: &[Vector2<f64>]) -> (Vector2<f64>, Vector2<f64>) {
    points.iter().fold(
        (
            Vector2::repeat(f64::INFINITY),
            Vector2::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), p| (lo.inf(p), hi.sup(p)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};

    fn plane_z0() -> Plane {
        Plane {
            origin: Vector3::zeros(),
            normal: Vector3::z(),
            u: Vector3::x(),
            v: Vector3::y(),
        }
    }

    fn at(x: f64, y: f64, z: f64) -> Pose {
        Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::identity())
    }

    fn area(p: &[Vector2<f64>]) -> f64 {
        signed_area(p).abs()
    }

    #[test]
    fn cuts_of_each_primitive_have_the_hand_computed_area() {
        let pl = plane_z0();
        // a box cut across its middle: its x-y face
        let b = section(
            &Primitive::Box {
                size: [0.4, 0.2, 1.0],
            },
            &at(0.0, 0.0, 0.3),
            &pl,
        )
        .unwrap();
        assert!((area(&b) - 0.08).abs() < 1e-12);
        // the box's corner, tipped 45 degrees about x: the cut is 0.4 wide and 0.2 * sqrt 2
        let tipped = Isometry3::from_parts(
            Translation3::new(0.0, 0.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_4),
        );
        let c = section(
            &Primitive::Box {
                size: [0.4, 0.2, 0.2],
            },
            &tipped,
            &pl,
        )
        .unwrap();
        assert!((area(&c) - 0.4 * 0.2 * 2f64.sqrt()).abs() < 1e-12);
        // a sphere cut 0.06 from its centre: a disc of radius 0.08
        let s = section(&Primitive::Sphere { radius: 0.1 }, &at(0.0, 0.0, 0.06), &pl).unwrap();
        let disc = std::f64::consts::PI * 0.08 * 0.08;
        assert!((area(&s) - disc).abs() < 1e-3 * disc);
        // a cylinder lying in the plane: a 2r x length rectangle
        let lying = Isometry3::from_parts(
            Translation3::new(0.0, 0.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2),
        );
        let y = section(
            &Primitive::Cylinder {
                radius: 0.05,
                length: 1.0,
            },
            &lying,
            &pl,
        )
        .unwrap();
        assert!((area(&y) - 0.1).abs() < 1e-3 * 0.1);
        // a plane that misses the part gives nothing
        assert!(section(&Primitive::Sphere { radius: 0.1 }, &at(0.0, 0.0, 0.2), &pl).is_none());
    }

    /// Four big boxes around a small square hole: the aperture is the hole, whatever the
    /// boxes' size, and its inscribed circle is the hole's.
    #[test]
    fn a_wall_of_four_big_boxes_has_the_holes_aperture() {
        let pl = plane_z0();
        let a = 0.2; // hole side
        let big = 2.0;
        let boxes = [
            ([big, big, 0.1], at(0.0, 0.5 * a + 0.5 * big, 0.0)), // top, full width
            ([big, big, 0.1], at(0.0, -0.5 * a - 0.5 * big, 0.0)), // bottom
            ([big, a, 0.1], at(0.5 * a + 0.5 * big, 0.0, 0.0)),   // right
            ([big, a, 0.1], at(-0.5 * a - 0.5 * big, 0.0, 0.0)),  // left
        ];
        let cuts: Vec<_> = boxes
            .iter()
            .map(|(s, p)| section(&Primitive::Box { size: *s }, p, &pl).unwrap())
            .collect();
        let o = find(&cuts, &[], 1e-3, &Vector2::new(0.3, 0.4), &pl, 0.1).unwrap();
        assert_eq!(o.pieces, 1);
        assert!(
            (o.aperture.area - a * a).abs() < 1e-3 * a * a,
            "{}",
            o.aperture.area
        );
        assert!((o.aperture.inscribed_radius - 0.5 * a).abs() < 1e-3 * a);
        assert!(o.aperture.center2.norm() < 1e-3 * a);
        // every sample lies in the hole
        let mut rng = rand_pcg::Pcg64::new(1, 1);
        for _ in 0..200 {
            let p = o.aperture.sample(&mut rng);
            assert!(p.x.abs() <= 0.5 * a + 1e-9 && p.y.abs() <= 0.5 * a + 1e-9);
        }
        // a post through the middle of the hole cuts it in two pieces
        let post = section(
            &Primitive::Box {
                size: [0.02, 1.0, 1.0],
            },
            &at(0.0, 0.0, 0.0),
            &pl,
        )
        .unwrap();
        let o2 = find(&cuts, &[post], 1e-3, &Vector2::zeros(), &pl, 0.1).unwrap();
        assert_eq!(o2.pieces, 2);
        assert!((o2.aperture.area - 0.09 * 0.2).abs() < 1e-3 * 0.018);
        // a block filling it leaves nothing
        let plug = section(
            &Primitive::Box {
                size: [0.3, 0.3, 1.0],
            },
            &at(0.0, 0.0, 0.0),
            &pl,
        )
        .unwrap();
        assert_eq!(
            find(&cuts, &[plug], 1e-3, &Vector2::zeros(), &pl, 0.1).unwrap_err(),
            NoAperture::Filled
        );
    }

    /// Three boards that meet at one corner bound no hole.
    #[test]
    fn three_cuts_with_a_common_point_enclose_no_hole() {
        let tri = |c: Vector2<f64>, d: Vector2<f64>| {
            let n = Vector2::new(-d.y, d.x) * 0.02;
            vec![c - n, c + d - n, c + d + n, c + n]
        };
        let cuts = vec![
            tri(Vector2::zeros(), Vector2::new(1.0, 0.0)),
            tri(Vector2::zeros(), Vector2::new(0.0, 1.0)),
            tri(Vector2::zeros(), Vector2::new(-0.7, -0.7)),
        ];
        let e = find(&cuts, &[], 1e-3, &Vector2::new(0.1, 0.1), &plane_z0(), 0.0).unwrap_err();
        assert_eq!(e, NoAperture::NoHole);
    }
}
