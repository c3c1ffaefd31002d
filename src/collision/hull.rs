//! The hull kernel of the fast checker: support points of a convex hull by hill climbing
//! over its vertex graph, and a GJK (Gilbert, Johnson and Keerthi) run in f32 between a hull
//! or a cylinder and another hull, a cylinder, a box, or a point or segment swept by a
//! radius (ball, capsule). A decision whose f32 run stalls runs again in f64 ([`gjk_sure`]).
//!
//! parry's GJK scans every vertex of a `ConvexPolyhedron` for each support point. Here a
//! support point starts from the highest vertex along the centre of the direction's cell in
//! a cube map made at load (or from the vertex found last for that shape, where that is
//! higher already) and climbs to a neighbour while one is higher along the direction: on a
//! convex polytope whose vertex graph is the edge graph of a triangulation of its surface, a
//! vertex with no higher neighbour is the highest of all (the cone of its edges contains
//! the polytope). Each hull's graph is checked against a full scan at load, over many
//! directions; a hull that fails (or that has a vertex on no edge) is scanned linearly.
//!
//! The GJK only decides where it is sure by more than `narrow::BAND`: apart when a support
//! certificate (the support point y of the difference set K towards the origin along n
//! gives min over K of k.n = y.n, a lower bound on the distance) exceeds the radii by the
//! band; in contact when a point of K (the closest point of the current simplex) is within
//! the radii minus the band, or when a tetrahedron of points of K holds the origin with
//! every face more than the band away. Everything else goes on to parry, as before. The
//! first support point, taken along the line from one shape's centre to the other's, is a
//! certificate too: shapes well apart along that line are done with two support points.

use super::kernels::Core;
use super::narrow::BAND;
use glam::{Mat3A, Vec3A};
use parry3d::shape::SharedShape;

/// A convex hull's vertices (in the shape's frame) and vertex graph (compressed rows).
#[derive(Clone, Debug)]
pub struct Hull {
    pub pts: Vec<Vec3A>,
    adj_start: Vec<u32>,
    adj: Vec<u32>,
    /// Hill climbing on the graph is proven (at load) to give the scan's maximum.
    climb: bool,
    /// Where to start climbing, per cell of a cube map of directions: the highest vertex
    /// along the cell's centre direction ([`CELLS`] by [`CELLS`] cells on each face).
    starts: Vec<u32>,
    /// The box around the vertices in the shape's frame (centre, half extents): the
    /// closed-form kernels bound the hull's distance by the box's, which rules out most
    /// pairs whose spheres overlap before any GJK (`narrow::Placed::around`).
    pub bx: (Vec3A, Vec3A),
}

/// Cells along each edge of the cube map of climbing starts: 6 * 8 * 8 directions, each
/// within about 20 degrees of any direction in its cell (the test holds them to that), so a
/// climb from there takes a step or two where a stale hint (the last state's) took many.
const CELLS: usize = 8;

/// The cube map cell of direction `d`: its face (the largest component and its sign) and the
/// other two components over the largest, each in [-1, 1], cut into [`CELLS`].
#[inline]
fn cell(d: Vec3A) -> usize {
    let a = d.abs();
    let (face, u, v, m) = if a.x >= a.y && a.x >= a.z {
        (if d.x >= 0.0 { 0 } else { 1 }, d.y, d.z, a.x)
    } else if a.y >= a.z {
        (if d.y >= 0.0 { 2 } else { 3 }, d.x, d.z, a.y)
    } else {
        (if d.z >= 0.0 { 4 } else { 5 }, d.x, d.y, a.z)
    };
    if m.is_nan() || m <= 0.0 {
        return 0; // zero or NaN: any start
    }
    let at = |t: f32| (((t / m + 1.0) * 0.5 * CELLS as f32) as usize).min(CELLS - 1);
    (face * CELLS + at(u)) * CELLS + at(v)
}

/// The centre direction of cube map cell `c` (the inverse of [`cell`] at cell centres).
fn cell_direction(c: usize) -> Vec3A {
    let (face, rest) = (c / (CELLS * CELLS), c % (CELLS * CELLS));
    let mid = |i: usize| (i as f32 + 0.5) / CELLS as f32 * 2.0 - 1.0;
    let (u, v) = (mid(rest / CELLS), mid(rest % CELLS));
    let s = if face % 2 == 0 { 1.0 } else { -1.0 };
    match face / 2 {
        0 => Vec3A::new(s, u, v),
        1 => Vec3A::new(u, s, v),
        _ => Vec3A::new(u, v, s),
    }
}

impl Hull {
    /// The hull of a parry shape, when it is a convex polyhedron.
    pub fn of(shape: &SharedShape) -> Option<Hull> {
        let poly = shape.as_convex_polyhedron()?;
        let pts: Vec<Vec3A> = poly.points().iter().map(|&p| p.into()).collect();
        if pts.is_empty() {
            return None;
        }
        // every edge of the triangulated surface (parry keeps the edges it merges between
        // coplanar triangles in `edges()`, flagged, so this is the triangulation's graph)
        let mut nb: Vec<Vec<u32>> = vec![Vec::new(); pts.len()];
        for e in poly.edges() {
            let [a, b] = e.vertices;
            if a == b || a as usize >= pts.len() || b as usize >= pts.len() {
                continue;
            }
            if !nb[a as usize].contains(&b) {
                nb[a as usize].push(b);
            }
            if !nb[b as usize].contains(&a) {
                nb[b as usize].push(a);
            }
        }
        let mut adj_start = Vec::with_capacity(pts.len() + 1);
        let mut adj = Vec::new();
        for n in &nb {
            adj_start.push(adj.len() as u32);
            adj.extend_from_slice(n);
        }
        adj_start.push(adj.len() as u32);
        let starts = (0..6 * CELLS * CELLS)
            .map(|c| scan(&pts, cell_direction(c)))
            .collect();
        let (lo, hi) = pts.iter().fold(
            (Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        );
        // half extents rounded up, so that the f32 box holds every vertex
        let half = (hi - lo) * 0.5;
        let bx = (
            (lo + hi) * 0.5,
            half + (half + (lo.abs() + hi.abs())) * 1e-6,
        );
        let mut hull = Hull {
            pts,
            adj_start,
            adj,
            climb: nb.iter().all(|n| !n.is_empty()),
            starts,
            bx,
        };
        hull.climb = hull.climb && hull.climbing_matches_scan();
        Some(hull)
    }

    /// Hill climbing from every few vertices, along many directions, reaches a vertex as high
    /// as the scan's (to rounding).
    fn climbing_matches_scan(&self) -> bool {
        let n = self.pts.len();
        let mut dirs = Vec::new();
        // a spiral over the sphere, and the axes
        let k = 400;
        for i in 0..k {
            let z = 1.0 - 2.0 * (i as f32 + 0.5) / k as f32;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = i as f32 * 2.399_963;
            dirs.push(Vec3A::new(r * phi.cos(), r * phi.sin(), z));
        }
        for a in [Vec3A::X, Vec3A::Y, Vec3A::Z] {
            dirs.push(a);
            dirs.push(-a);
        }
        let scale = self.pts.iter().map(|p| p.length()).fold(0.0, f32::max);
        for (i, d) in dirs.iter().enumerate() {
            let best = self.pts.iter().map(|p| p.dot(*d)).fold(f32::MIN, f32::max);
            let start = (i * 7919) % n;
            let got = self.pts[self.climb_from(*d, start as u32) as usize].dot(*d);
            if got < best - 1e-6 * (1.0 + scale) {
                return false;
            }
        }
        true
    }

    /// The vertex highest along `d` (local frame), climbing from `start`.
    #[inline]
    fn climb_from(&self, d: Vec3A, start: u32) -> u32 {
        let mut v = start;
        let mut best = self.pts[v as usize].dot(d);
        // a bound on steps: a climb never revisits a vertex (each step strictly rises)
        for _ in 0..self.pts.len() {
            let (s, e) = (
                self.adj_start[v as usize] as usize,
                self.adj_start[v as usize + 1] as usize,
            );
            let mut next = v;
            for &u in &self.adj[s..e] {
                let x = self.pts[u as usize].dot(d);
                if x > best {
                    best = x;
                    next = u;
                }
            }
            if next == v {
                break;
            }
            v = next;
        }
        v
    }

    /// The vertex highest along `d` (local frame); `hint` is where to start and is left at
    /// the answer.
    #[inline]
    pub fn support_index(&self, d: Vec3A, hint: &mut u32) -> u32 {
        let v = if self.climb {
            // the cube map's start, or the hint where that is higher already (a GJK run's
            // directions settle, and its last support point is then the nearer start)
            let mut start = self.starts[cell(d)];
            if (*hint as usize) < self.pts.len()
                && self.pts[*hint as usize].dot(d) > self.pts[start as usize].dot(d)
            {
                start = *hint;
            }
            self.climb_from(d, start)
        } else {
            scan(&self.pts, d)
        };
        *hint = v;
        v
    }
}

/// The vertex of `pts` highest along `d`, by a scan.
fn scan(pts: &[Vec3A], d: Vec3A) -> u32 {
    let mut best = (f32::MIN, 0u32);
    for (i, p) in pts.iter().enumerate() {
        let x = p.dot(d);
        if x > best.0 {
            best = (x, i as u32);
        }
    }
    best.1
}

/// One side of a GJK query, placed in the world.
pub enum Side<'a> {
    /// A hull at rotation `m` and position `t`, with its climbing hint.
    Hull {
        hull: &'a Hull,
        m: Mat3A,
        t: Vec3A,
        hint: &'a mut u32,
    },
    /// A kernel core (the shape is the core swept by a radius, given apart).
    Core(Core),
    /// A solid cylinder, flat ends and all: centre `c`, unit axis `u`, half height `h`,
    /// radius `r` (it has no radius apart: its own support point is exact). The kernels hold
    /// a cylinder only between two capsules, and near its rim they cannot tell which it is.
    Cylinder { c: Vec3A, u: Vec3A, h: f32, r: f32 },
}

impl Side<'_> {
    /// The point of the side highest along world direction `d`.
    #[inline]
    fn support(&mut self, d: Vec3A) -> Vec3A {
        match self {
            Side::Hull { hull, m, t, hint } => {
                let local = m.transpose() * d;
                let i = hull.support_index(local, hint);
                *t + *m * hull.pts[i as usize]
            }
            Side::Core(c) => match c {
                Core::Point(p) => *p,
                Core::Segment(a, b) => {
                    if a.dot(d) >= b.dot(d) {
                        *a
                    } else {
                        *b
                    }
                }
                Core::Box(o) => {
                    let l = o.axes.transpose() * d;
                    let s = Vec3A::new(
                        if l.x >= 0.0 { o.half.x } else { -o.half.x },
                        if l.y >= 0.0 { o.half.y } else { -o.half.y },
                        if l.z >= 0.0 { o.half.z } else { -o.half.z },
                    );
                    o.c + o.axes * s
                }
            },
            Side::Cylinder { c, u, h, r } => {
                let along = u.dot(d);
                let end = if along >= 0.0 {
                    *c + *u * *h
                } else {
                    *c - *u * *h
                };
                // the rim point of that end's disk highest along d (the disk's centre when
                // d is within 1e-7 rad of the axis: the disk is then as high to 1e-7 r).
                // Squared to the axis twice: near the axis, the first pass leaves rounding
                // along it that the scaling to the rim would blow up.
                let mut across = d - *u * along;
                across -= *u * u.dot(across);
                let len2 = across.length_squared();
                if len2 > 1e-14 * d.length_squared() {
                    end + across * (*r / len2.sqrt())
                } else {
                    end
                }
            }
        }
    }
}

/// What a GJK run established about the cores' distance.
#[derive(Clone, Copy, Debug)]
pub struct Gjk {
    /// A proven lower bound on the distance between the cores (up to rounding; -inf when
    /// none was found).
    pub lower: f32,
    /// The distance between two points of the cores (an upper bound; 0 when they overlap).
    pub upper: f32,
    /// The origin lies in a tetrahedron of points of the difference set, at least this far
    /// from each of its faces (the cores overlap).
    pub inside: Option<f32>,
}

/// GJK between `a` and `b`, starting along `dir` (roughly from `a` towards `b`). Stops as
/// soon as the lower bound exceeds `stop_above` or the upper bound falls below
/// `stop_below` (the caller's decision is made), when the bounds meet within `tol` plus
/// `rel.0` of the upper bound less `rel.1` (a relative tolerance on the distance of the
/// shapes, whose cores are `rel.1` farther apart), or after a bounded number of iterations.
///
/// The run keeps its simplex in f32: see [`gjk_sure`] for the run that goes on in f64 where
/// f32 stalls.
pub fn gjk(
    a: &mut Side,
    b: &mut Side,
    dir: Vec3A,
    stop_above: f32,
    stop_below: f32,
    tol: f32,
    rel: (f32, f32),
) -> Gjk {
    single::run(a, b, start(dir), stop_above, stop_below, tol, rel).0
}

/// [`gjk`], run again with the simplex in f64 where it stalls undecided (the closest point
/// of the simplex stops getting closer) or runs out of iterations. The simplex's points are
/// differences of f32 support points, exact in f64. In f32, a thin triangle of points 0.4 m
/// apart passing within 0.1 mm of the origin (two mesh links nearly touching) had its
/// closest point off by about as much, and the next support point was a vertex the simplex
/// already had: 7 % of the mesh robots' hull pairs near contact went on to parry that way.
/// For decisions only: a lower bound from a stalled run is still a true one, and the f64
/// run's few micrometres more cost mesh robots' planning 2 %.
pub fn gjk_sure(
    a: &mut Side,
    b: &mut Side,
    dir: Vec3A,
    stop_above: f32,
    stop_below: f32,
    tol: f32,
) -> Gjk {
    let dir = start(dir);
    match single::run(a, b, dir, stop_above, stop_below, tol, (0.0, 0.0)) {
        (g, false) => g,
        (g, true) => {
            // both runs' lower bounds are true ones: keep the better
            let mut g64 = double::run(a, b, dir, stop_above, stop_below, tol, (0.0, 0.0)).0;
            g64.lower = g64.lower.max(g.lower);
            g64
        }
    }
}

/// A run's first direction: `dir`, or any where it is (nearly) zero.
#[inline]
fn start(dir: Vec3A) -> Vec3A {
    if dir.length_squared() > 1e-24 {
        dir
    } else {
        Vec3A::X
    }
}

/// The GJK loop and its simplex in one precision: `V` the vector type, `S` its scalar,
/// `FLAT` the thinness below which a tetrahedron counts as flat.
macro_rules! gjk_in {
    ($name:ident, $v:ty, $s:ty, $flat:expr, $widen:expr, $narrow:expr) => {
        mod $name {
            use super::{Gjk, Side};
            use glam::Vec3A;

            type V = $v;
            type S = $s;
            const FLAT: S = $flat;
            /// A tetrahedron's faces (three vertices) with the vertex opposite each.
            const FACES: [(usize, usize, usize, usize); 4] =
                [(0, 1, 2, 3), (0, 1, 3, 2), (0, 2, 3, 1), (1, 2, 3, 0)];

            #[inline(always)]
            fn widen(v: Vec3A) -> V {
                ($widen)(v)
            }

            #[inline(always)]
            fn narrow(v: V) -> Vec3A {
                ($narrow)(v)
            }

            /// One GJK run; true with it when it stalled short of a decision, or ran out of
            /// iterations.
            #[inline]
            pub(super) fn run(
                a: &mut Side,
                b: &mut Side,
                dir: Vec3A,
                stop_above: f32,
                stop_below: f32,
                tol: f32,
                rel: (f32, f32),
            ) -> (Gjk, bool) {
                let mut simplex = [V::ZERO; 4];
                simplex[0] = widen(a.support(dir)) - widen(b.support(-dir));
                let mut n = 1;
                let mut x = simplex[0];
                // that point is K's highest along `dir`, so -x.dir is a certificate along
                // -dir (K = A - B lies that way when `dir` points from A towards B): shapes
                // well apart along the line of their centres are done with two supports
                let back = narrow(widen(dir).normalize());
                let mut lower = -(x.dot(widen(back)) as f32);
                let len0 = x.length() as f32;
                // the caller's decision is made, or the bounds have met
                let done = |lower: f32, len: f32| {
                    lower > stop_above || len - lower <= tol + rel.0 * (len - rel.1).max(0.0)
                };
                if done(lower, len0) {
                    let g = Gjk {
                        lower,
                        upper: len0,
                        inside: None,
                    };
                    return (g, false);
                }
                // the point of K = A - B lowest along the (f32) unit direction `nrm`, in this
                // run's precision, and its certificate (`nrm` is unit to rounding: a few
                // 1e-8 m at a metre, within the callers' allowance)
                let mut support = |nrm: Vec3A| -> (V, f32) {
                    let y = widen(a.support(-nrm)) - widen(b.support(nrm));
                    (y, y.dot(widen(nrm)) as f32)
                };
                for _ in 0..64 {
                    let len_s = x.length();
                    let len = len_s as f32;
                    if len < stop_below {
                        let g = Gjk {
                            lower,
                            upper: len,
                            inside: None,
                        };
                        return (g, false);
                    }
                    if len_s <= 1e-12 {
                        // the origin on the simplex: contact, but with no margin to prove it
                        let g = Gjk {
                            lower: lower.max(0.0),
                            upper: 0.0,
                            inside: Some(0.0),
                        };
                        return (g, false);
                    }
                    let nrm = narrow(x / len_s);
                    // support of K = A - B towards the origin
                    let (y, cert) = support(nrm);
                    lower = lower.max(cert);
                    if done(lower, len) {
                        let g = Gjk {
                            lower,
                            upper: len,
                            inside: None,
                        };
                        return (g, false);
                    }
                    simplex[n] = y;
                    n += 1;
                    match closest(&mut simplex, &mut n) {
                        // no progress (rounding near a face of the simplex): as close as it
                        // gets in this precision
                        Some(p) if p.length_squared() >= len_s * len_s => {
                            // one more certificate, along the direction it found
                            let pl = p.length();
                            if pl > 1e-12 {
                                let nrm = narrow(p / pl);
                                lower = lower.max(support(nrm).1);
                            }
                            let g = Gjk {
                                lower,
                                upper: len,
                                inside: None,
                            };
                            return (g, lower <= stop_above);
                        }
                        Some(p) => x = p,
                        None => {
                            let g = Gjk {
                                lower: lower.max(0.0),
                                upper: 0.0,
                                inside: Some(tetra_margin(&simplex) as f32),
                            };
                            return (g, false);
                        }
                    }
                }
                let g = Gjk {
                    lower,
                    upper: x.length() as f32,
                    inside: None,
                };
                (g, true)
            }

            /// How far the origin is inside the tetrahedron (the least distance to a face
            /// plane; only called when it is inside).
            fn tetra_margin(s: &[V; 4]) -> S {
                let mut m = S::INFINITY;
                for (i, j, k, l) in FACES {
                    let nrm = (s[j] - s[i]).cross(s[k] - s[i]);
                    let len = nrm.length();
                    if len <= 1e-20 {
                        return 0.0;
                    }
                    let nrm = nrm / len;
                    // signed distance of the origin on the side of the fourth vertex
                    let side = (s[l] - s[i]).dot(nrm);
                    let o = -s[i].dot(nrm);
                    let d = if side >= 0.0 { o } else { -o };
                    m = m.min(d);
                }
                m.max(0.0)
            }

            /// The point of the simplex nearest the origin, and the simplex reduced to the smallest
            /// face holding it; `None` when the origin is inside a tetrahedron.
            #[inline]
            fn closest(s: &mut [V; 4], n: &mut usize) -> Option<V> {
                match *n {
                    1 => Some(s[0]),
                    2 => Some(closest_segment(s, n)),
                    3 => Some(closest_triangle(s, n)),
                    _ => closest_tetra(s, n),
                }
            }

            fn closest_segment(s: &mut [V; 4], n: &mut usize) -> V {
                let (a, b) = (s[0], s[1]);
                let ab = b - a;
                let t = -a.dot(ab);
                if t <= 0.0 {
                    *n = 1;
                    return a;
                }
                let den = ab.length_squared();
                if t >= den {
                    s[0] = b;
                    *n = 1;
                    return b;
                }
                a + ab * (t / den)
            }

            /// Closest point of triangle s[0..3] to the origin (Ericson, Real-Time Collision
            /// Detection 5.1.5), reducing the simplex to the feature holding it.
            fn closest_triangle(s: &mut [V; 4], n: &mut usize) -> V {
                let (a, b, c) = (s[0], s[1], s[2]);
                let ab = b - a;
                let ac = c - a;
                let ap = -a;
                let d1 = ab.dot(ap);
                let d2 = ac.dot(ap);
                if d1 <= 0.0 && d2 <= 0.0 {
                    *n = 1;
                    return a;
                }
                let bp = -b;
                let d3 = ab.dot(bp);
                let d4 = ac.dot(bp);
                if d3 >= 0.0 && d4 <= d3 {
                    s[0] = b;
                    *n = 1;
                    return b;
                }
                let vc = d1 * d4 - d3 * d2;
                if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
                    let v = d1 / (d1 - d3);
                    *n = 2;
                    return a + ab * v;
                }
                let cp = -c;
                let d5 = ab.dot(cp);
                let d6 = ac.dot(cp);
                if d6 >= 0.0 && d5 <= d6 {
                    s[0] = c;
                    *n = 1;
                    return c;
                }
                let vb = d5 * d2 - d1 * d6;
                if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
                    let w = d2 / (d2 - d6);
                    s[1] = c;
                    *n = 2;
                    return a + ac * w;
                }
                let va = d3 * d6 - d5 * d4;
                if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
                    let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
                    s[0] = b;
                    s[1] = c;
                    *n = 2;
                    return b + (c - b) * w;
                }
                let den = 1.0 / (va + vb + vc);
                if !den.is_finite() {
                    // degenerate (collinear) triangle: the best of its edges
                    let mut best = (S::INFINITY, [a, b]);
                    for (p, q) in [(a, b), (a, c), (b, c)] {
                        let mut e = [p, q, V::ZERO, V::ZERO];
                        let mut m = 2;
                        let x = closest_segment(&mut e, &mut m);
                        if x.length_squared() < best.0 {
                            best = (x.length_squared(), [e[0], e[1]]);
                            *n = m;
                        }
                    }
                    s[0] = best.1[0];
                    s[1] = best.1[1];
                    return closest(s, n).unwrap_or(V::ZERO);
                }
                let v = vb * den;
                let w = vc * den;
                a + ab * v + ac * w
            }

            /// Closest point of the tetrahedron s[0..4] to the origin: the nearest of the faces
            /// whose plane separates the origin from the fourth vertex; `None` when no face
            /// does (and the tetrahedron is not flat).
            fn closest_tetra(s: &mut [V; 4], n: &mut usize) -> Option<V> {
                let pts = *s;
                let mut best: Option<(S, [V; 4], usize, V)> = None;
                let mut flat = false;
                for every in [false, true] {
                    for (i, j, k, l) in FACES {
                        let (a, b, c, d) = (pts[i], pts[j], pts[k], pts[l]);
                        let nrm = (b - a).cross(c - a);
                        let sp = (-a).dot(nrm);
                        let sd = (d - a).dot(nrm);
                        // (first pass, when no face separates the origin) the fourth vertex
                        // within `FLAT` of this face's plane, for the distance to it
                        if !every && best.is_none() {
                            flat |= sd * sd
                                <= FLAT * FLAT * nrm.length_squared() * (d - a).length_squared();
                        }
                        // the origin outside this face (or, second pass, any face)
                        if every || sp * sd < 0.0 || sd == 0.0 {
                            let mut f = [a, b, c, V::ZERO];
                            let mut m = 3;
                            let x = closest_triangle(&mut f, &mut m);
                            let d2 = x.length_squared();
                            if best.as_ref().is_none_or(|bst| d2 < bst.0) {
                                best = Some((d2, f, m, x));
                            }
                        }
                    }
                    // No face separates the origin: it is inside, unless the tetrahedron is
                    // (nearly) flat. On round shapes GJK's points crowd near the closest
                    // point, and in so thin a tetrahedron the signs of `sd` and `sp` may be
                    // rounding, so that every face seems to hold the origin in. Then the
                    // nearest of all its faces.
                    if best.is_some() || !flat {
                        break;
                    }
                }
                let (_, f, m, x) = best?;
                *s = f;
                *n = m;
                Some(x)
            }
        }
    };
}

gjk_in!(single, Vec3A, f32, 1e-4, |v: Vec3A| v, |v: Vec3A| v);
gjk_in!(
    double,
    glam::DVec3,
    f64,
    1e-9,
    |v: Vec3A| v.as_dvec3(),
    |v: glam::DVec3| v.as_vec3a()
);

/// The decision for a pair of cores swept by `radius` (their two radii together): `Some`
/// when the GJK is sure by more than the band, `None` when parry must decide.
#[inline]
pub fn decide(a: &mut Side, b: &mut Side, dir: Vec3A, radius: f32) -> Option<bool> {
    let g = gjk_sure(a, b, dir, radius + BAND, radius - BAND, 1e-6);
    if g.lower > radius + BAND {
        return Some(false);
    }
    if g.upper < radius - BAND {
        return Some(true);
    }
    if let Some(m) = g.inside {
        if m + radius > BAND {
            return Some(true);
        }
    }
    None
}

/// A proven lower bound on the distance between the shapes (cores swept by `radius`),
/// rounding of the support points at `scale` metres from the origin allowed for; 0 or less
/// when they may touch. Once it exceeds `enough` the run stops there: a caller that only
/// needs the clearance up to a horizon (the certified check) pays for no more. Below it, the
/// run stops once the bound is within `rel` of the distance (`rel` 0: to a micrometre).
#[inline]
pub fn lower_bound(
    a: &mut Side,
    b: &mut Side,
    dir: Vec3A,
    radius: f32,
    scale: f32,
    enough: f32,
    rel: f32,
) -> f32 {
    let rounding = 1e-6 * (1.0 + scale);
    let g = gjk(
        a,
        b,
        dir,
        enough + radius + rounding,
        f32::NEG_INFINITY,
        1e-6,
        (rel, radius),
    );
    if g.inside.is_some() {
        return 0.0;
    }
    g.lower - radius - rounding
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn random_hull(rng: &mut impl Rng, n: usize) -> SharedShape {
        let s = glam::Vec3::new(
            rng.random_range(0.02..0.2),
            rng.random_range(0.02..0.2),
            rng.random_range(0.02..0.2),
        );
        let pts: Vec<glam::Vec3> = (0..n)
            .map(|_| {
                glam::Vec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                ) * s
            })
            .collect();
        SharedShape::convex_hull(&pts).unwrap()
    }

    #[test]
    fn climbing_finds_the_scans_support() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(4);
        for _ in 0..50 {
            let n = rng.random_range(4..200);
            let h = Hull::of(&random_hull(&mut rng, n)).unwrap();
            assert!(h.climb, "a random hull's graph climbs");
            let mut hint = 0;
            for _ in 0..200 {
                let d = Vec3A::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                );
                let best = h.pts.iter().map(|p| p.dot(d)).fold(f32::MIN, f32::max);
                let got = h.pts[h.support_index(d, &mut hint) as usize].dot(d);
                assert!(got >= best - 1e-6, "{got} < {best}");
            }
        }
    }

    /// Every cube map cell's centre direction falls in that cell, every cell is some
    /// direction's, and a direction is within the cell's angular size of its centre: the
    /// cells tile the sphere of directions, so a climb starts near the top.
    #[test]
    fn cube_map_cells_tile_the_directions() {
        for c in 0..6 * CELLS * CELLS {
            assert_eq!(cell(cell_direction(c)), c, "cell {c}");
        }
        let mut rng = rand_pcg::Pcg64::seed_from_u64(9);
        let mut seen = vec![false; 6 * CELLS * CELLS];
        for _ in 0..200_000 {
            let d = Vec3A::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            let c = cell(d);
            assert!(c < seen.len());
            seen[c] = true;
            // the cell's centre direction is within its angular size of d (8 cells: at most
            // about 20 degrees at a face's corner)
            let e = cell_direction(c).normalize();
            assert!(e.dot(d.normalize()) > 0.93, "{d} in cell {c} of centre {e}");
        }
        assert!(seen.iter().all(|&s| s), "every cell is some direction's");
        assert_eq!(cell(Vec3A::ZERO), 0);
        assert_eq!(cell(Vec3A::splat(f32::NAN)), 0);
    }

    /// What the GJK tests against parry count over their random pairs.
    #[derive(Default)]
    struct Tally {
        total: usize,
        hits: usize,
        decided: usize,
        worst_gap: f32,
        parry_above: usize,
    }

    impl Tally {
        /// One pair, checked: the GJK's decision `ans` is parry's `truth` (where `compare`),
        /// its lower bound `lb` is not above parry's distance `dist`, and on a pair more than
        /// 1 mm apart the bound is positive and within `tight` of `upper()`, the distance of
        /// a pair of points of the shapes.
        #[allow(clippy::too_many_arguments)]
        fn pair(
            &mut self,
            kind: usize,
            ans: Option<bool>,
            truth: bool,
            compare: bool,
            lb: f32,
            dist: f32,
            tight: f32,
            upper: impl FnOnce() -> f32,
        ) {
            self.total += 1;
            self.hits += truth as usize;
            if let Some(ans) = ans {
                self.decided += 1;
                if compare {
                    assert_eq!(
                        ans, truth,
                        "kind {kind}: gjk {ans}, parry {truth}, distance {dist}"
                    );
                }
            }
            assert!(
                lb <= dist + 1e-5,
                "kind {kind}: lower bound {lb} > distance {dist}"
            );
            if !truth && dist > 1e-3 {
                let upper = upper();
                assert!(
                    lb > 0.0 && upper - lb < tight,
                    "kind {kind}: {lb} to {upper}, parry {dist}"
                );
                self.worst_gap = self.worst_gap.max(upper - lb);
                self.parry_above += (dist - upper > 1e-4) as usize;
            }
        }

        /// Prints the counts; between a tenth and nine tenths of the pairs touch, and at
        /// least 99.5 % are decided.
        fn finish(&self) {
            let Tally {
                total,
                hits,
                decided,
                worst_gap,
                parry_above,
            } = *self;
            println!(
                "{total} pairs, {hits} touching, {decided} decided; bounds apart by at most \
                 {worst_gap}; parry's distance 0.1 mm or more above the GJK's pair of points \
                 on {parry_above}"
            );
            assert!(
                hits > total / 10 && hits < total * 9 / 10,
                "{hits} of {total}"
            );
            assert!(
                decided * 1000 >= total * 995,
                "decided {decided} of {total}"
            );
        }
    }

    /// A hull's box holds every vertex, and the kernels' bound through it
    /// (`Placed::around`) never exceeds parry's distance: against another hull's box, a
    /// box, a ball and a capsule, at random poses. Where it says "apart" (the state
    /// check's fast exit) parry finds them apart too; it says so for a good share.
    #[test]
    fn a_hulls_box_bounds_its_distance() {
        use crate::collision::narrow::{decide as kernels_decide, lower_bound, Placed, ShapeKind};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        let mut apart = 0;
        for _ in 0..3000 {
            let n = rng.random_range(4..64);
            let sa = random_hull(&mut rng, n);
            let ha = Hull::of(&sa).unwrap();
            let (c, half) = ha.bx;
            for p in &ha.pts {
                let l = (*p - c).abs();
                assert!(l.cmple(half).all(), "{p} outside the box {c} +- {half}");
            }
            let sb = match rng.random_range(0..4) {
                0 => random_hull(&mut rng, 40),
                1 => SharedShape::cuboid(0.05, 0.02, 0.1),
                2 => SharedShape::ball(0.04),
                _ => SharedShape::capsule(
                    glam::Vec3::new(0.0, -0.1, 0.0),
                    glam::Vec3::new(0.0, 0.1, 0.0),
                    0.03,
                ),
            };
            let (pa, pb) = (
                crate::collision::random_pose(&mut rng, 0.3),
                crate::collision::random_pose(&mut rng, 0.3),
            );
            let (ma, ta) = (Mat3A::from_quat(pa.rotation), Vec3A::from(pa.translation));
            let (mb, tb) = (Mat3A::from_quat(pb.rotation), Vec3A::from(pb.translation));
            let a = Placed::around(c, half, ma, ta);
            let b = match Hull::of(&sb) {
                Some(hb) => Placed::around(hb.bx.0, hb.bx.1, mb, tb),
                None => Placed::at(&ShapeKind::of(&sb), mb, tb),
            };
            let dist = parry3d::query::distance(&pa, sa.as_ref(), &pb, sb.as_ref())
                .unwrap()
                .distance;
            let lb = lower_bound(&a, &b).unwrap();
            assert!(
                lb <= dist + 1e-6,
                "box bound {lb} above parry's distance {dist}"
            );
            match kernels_decide(&a, &b) {
                Some(false) => {
                    assert!(
                        dist > 0.0,
                        "the boxes say apart, parry's distance is {dist}"
                    );
                    apart += 1;
                }
                Some(true) => panic!("a box never proves contact"),
                None => {}
            }
        }
        // measured: 2 619 (the poses are spread over 0.6 m)
        assert!(apart > 2000, "{apart} of 3000 settled by the boxes");
    }

    /// Against parry's intersection test and distance: every decision matches, and the
    /// lower bound never exceeds parry's distance; hull-hull, hull-box, hull-ball and
    /// hull-capsule.
    #[test]
    fn gjk_agrees_with_parry() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(9);
        let mut tally = Tally::default();
        for _ in 0..6000 {
            let n = rng.random_range(4..64);
            let sa = random_hull(&mut rng, n);
            let ha = Hull::of(&sa).unwrap();
            let kind = rng.random_range(0..4);
            let sb = match kind {
                0 => random_hull(&mut rng, 40),
                1 => SharedShape::cuboid(
                    rng.random_range(0.01..0.2),
                    rng.random_range(0.01..0.2),
                    rng.random_range(0.01..0.2),
                ),
                2 => SharedShape::ball(rng.random_range(0.01..0.1)),
                _ => SharedShape::capsule(
                    glam::Vec3::new(0.0, -0.1, 0.0),
                    glam::Vec3::new(0.0, 0.1, 0.0),
                    rng.random_range(0.01..0.1),
                ),
            };
            let hb = Hull::of(&sb);
            let (pa, pb) = (
                crate::collision::random_pose(&mut rng, 0.3),
                crate::collision::random_pose(&mut rng, 0.3),
            );
            let (ma, ta) = (Mat3A::from_quat(pa.rotation), Vec3A::from(pa.translation));
            let (mb, tb) = (Mat3A::from_quat(pb.rotation), Vec3A::from(pb.translation));
            let (mut h1, mut h2) = (0u32, 0u32);
            let placed = crate::collision::narrow::Placed::at(
                &crate::collision::narrow::ShapeKind::of(&sb),
                mb,
                tb,
            );
            let radius = if hb.is_some() { 0.0 } else { placed.radius };
            let truth = parry3d::query::intersection_test(&pa, sa.as_ref(), &pb, sb.as_ref())
                .unwrap()
                .intersecting;
            let dist = parry3d::query::distance(&pa, sa.as_ref(), &pb, sb.as_ref())
                .unwrap()
                .distance;
            let (ans, lb, upper) = {
                let mut a = Side::Hull {
                    hull: &ha,
                    m: ma,
                    t: ta,
                    hint: &mut h1,
                };
                let mut b = match &hb {
                    Some(h) => Side::Hull {
                        hull: h,
                        m: mb,
                        t: tb,
                        hint: &mut h2,
                    },
                    None => Side::Core(placed.outer),
                };
                let ans = decide(&mut a, &mut b, tb - ta, radius);
                let lb = lower_bound(&mut a, &mut b, tb - ta, radius, 1.0, f32::INFINITY, 0.0);
                // stopped once past 1 cm: never above the full run, and at least 1 cm or
                // the full run's bound (the same iterates up to where it stops)
                let cut = lower_bound(&mut a, &mut b, tb - ta, radius, 1.0, 0.01, 0.0);
                assert!(
                    cut <= lb + 1e-5 && cut >= lb.min(0.01) - 1e-5,
                    "{cut} vs {lb}"
                );
                // the bounds meet: two points of the shapes that far apart
                let g = gjk(
                    &mut a,
                    &mut b,
                    tb - ta,
                    f32::INFINITY,
                    f32::NEG_INFINITY,
                    1e-6,
                    (0.0, 0.0),
                );
                // stopped within a quarter of the distance (the certified check's
                // clearances): still a bound, never above the full run's, and at least
                // three quarters of the distance between two points of the shapes
                let loose = lower_bound(&mut a, &mut b, tb - ta, radius, 1.0, f32::INFINITY, 0.25);
                assert!(loose <= lb + 1e-6, "{loose} above the full run's {lb}");
                if !truth && dist > 1e-3 {
                    let upper = g.upper - radius;
                    assert!(
                        loose >= 0.75 * upper - 2e-5,
                        "{loose} short of 3/4 of {upper}"
                    );
                }
                (ans, lb, g.upper - radius)
            };
            // tight: the upper bound is a pair of points (parry's own distance can be a few
            // millimetres above both, even on hulls: its GJK stops early)
            tally.pair(kind, ans, truth, true, lb, dist, 1e-5, || upper);
        }
        tally.finish();
    }

    /// A random cylinder's GJK side and its parry shape at a random pose.
    fn random_cylinder(
        rng: &mut impl Rng,
    ) -> (SharedShape, parry3d::math::Pose, Vec3A, Vec3A, f32, f32) {
        let (h, r) = (rng.random_range(0.005..0.3), rng.random_range(0.004..0.1));
        let pose = crate::collision::random_pose(rng, 0.3);
        let m = Mat3A::from_quat(pose.rotation);
        (
            SharedShape::cylinder(h, r),
            pose,
            Vec3A::from(pose.translation),
            m.y_axis,
            h,
            r,
        )
    }

    /// The cylinder's support point lies on the cylinder and is at least as high as any of
    /// 720 points around each rim (its highest points always lie on a rim).
    #[test]
    fn a_cylinders_support_point_is_its_highest() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(21);
        for _ in 0..200 {
            let (_, pose, c, u, h, r) = random_cylinder(&mut rng);
            let m = Mat3A::from_quat(pose.rotation);
            let mut side = Side::Cylinder { c, u, h, r };
            let mut dirs: Vec<Vec3A> = (0..50)
                .map(|_| {
                    Vec3A::new(
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                    )
                })
                .collect();
            // along the axis and square to it: the flat ends and the side
            dirs.extend([u, -u, m.x_axis, -m.z_axis]);
            for d in dirs {
                let p = side.support(d);
                let local = p - c;
                let axial = local.dot(u);
                let radial = (local - u * axial).length();
                assert!(
                    axial.abs() <= h + 1e-6 && radial <= r + 1e-6,
                    "{axial} {radial}"
                );
                let best = (0..720)
                    .flat_map(|k| {
                        let a = k as f32 * std::f32::consts::TAU / 720.0;
                        let rim = m.x_axis * (r * a.cos()) + m.z_axis * (r * a.sin());
                        [c + u * h + rim, c - u * h + rim]
                    })
                    .map(|q| q.dot(d))
                    .fold(f32::MIN, f32::max);
                assert!(p.dot(d) >= best - 1e-6, "{} < {best}", p.dot(d));
            }
        }
    }

    /// A cylinder against a cylinder, a hull, a box, a ball and a capsule: every decision
    /// matches parry's intersection test wherever parry is more than 0.1 mm from contact
    /// (nearer, parry's own GJK is the less exact of the two on round shapes), the lower
    /// bound never exceeds parry's distance, and nearly every pair is decided.
    #[test]
    fn gjk_with_cylinders_agrees_with_parry() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(22);
        let mut tally = Tally::default();
        for _ in 0..6000 {
            let (sa, pa, c, u, h, r) = random_cylinder(&mut rng);
            let kind = rng.random_range(0..5);
            let sb = match kind {
                0 => random_cylinder(&mut rng).0,
                1 => random_hull(&mut rng, 40),
                2 => SharedShape::cuboid(
                    rng.random_range(0.01..0.2),
                    rng.random_range(0.01..0.2),
                    rng.random_range(0.01..0.2),
                ),
                3 => SharedShape::ball(rng.random_range(0.01..0.1)),
                _ => SharedShape::capsule(
                    glam::Vec3::new(0.0, -0.1, 0.0),
                    glam::Vec3::new(0.0, 0.1, 0.0),
                    rng.random_range(0.01..0.1),
                ),
            };
            let pb = crate::collision::random_pose(&mut rng, 0.2);
            let (mb, tb) = (Mat3A::from_quat(pb.rotation), Vec3A::from(pb.translation));
            let hb = Hull::of(&sb);
            let placed = crate::collision::narrow::Placed::at(
                &crate::collision::narrow::ShapeKind::of(&sb),
                mb,
                tb,
            );
            let truth = parry3d::query::intersection_test(&pa, sa.as_ref(), &pb, sb.as_ref())
                .unwrap()
                .intersecting;
            let dist = parry3d::query::distance(&pa, sa.as_ref(), &pb, sb.as_ref())
                .unwrap()
                .distance;
            let near = parry3d::query::contact(&pa, sa.as_ref(), &pb, sb.as_ref(), 1e-4)
                .unwrap()
                .is_some();
            let mut hint = 0u32;
            let mut a = Side::Cylinder { c, u, h, r };
            let (mut b, radius) = match (&hb, kind) {
                (Some(hb), _) => (
                    Side::Hull {
                        hull: hb,
                        m: mb,
                        t: tb,
                        hint: &mut hint,
                    },
                    0.0,
                ),
                (None, 0) => (
                    Side::Cylinder {
                        c: tb,
                        u: mb.y_axis,
                        h: sb.as_cylinder().unwrap().half_height,
                        r: sb.as_cylinder().unwrap().radius,
                    },
                    0.0,
                ),
                (None, _) => (Side::Core(placed.outer), placed.radius),
            };
            let ans = decide(&mut a, &mut b, tb - c, radius);
            let lb = lower_bound(&mut a, &mut b, tb - c, radius, 1.0, f32::INFINITY, 0.0);
            // tight: the run's upper bound is a pair of points of the shapes (parry's own
            // distance can stop above both on round shapes). GJK converges slowly on round
            // shapes: in f32 its 64 iterations leave up to a few hundredths of a millimetre
            let upper = || {
                let g = gjk(
                    &mut a,
                    &mut b,
                    tb - c,
                    f32::INFINITY,
                    f32::NEG_INFINITY,
                    1e-6,
                    (0.0, 0.0),
                );
                g.upper - radius
            };
            tally.pair(
                kind,
                ans,
                truth,
                !near || dist > 1e-4,
                lb,
                dist,
                1e-4,
                upper,
            );
        }
        tally.finish();
    }
}
