//! Closed-form distances between the "cores" the fast checker reduces every shape to: a
//! point (ball), a segment (capsule, and the axis of a cylinder) or a box, each swept by a
//! radius. These are the kernels of the narrow phase: short, branch-light f32 code with no
//! iteration, so a state check near obstacles costs tens of nanoseconds per pair instead of
//! a GJK run.
//!
//! Every function returns an exact distance (up to rounding) except [`box_box`], whose
//! positive values are a lower bound (the best of the 15 separating axes) and whose negative
//! values prove overlap. That is all the checker needs: a positive value proves freedom, a
//! negative one proves contact, and certification only ever needs lower bounds.
//!
//! The same kernels exist in f64 ([`double`], [`core_distance_f64`]) for the few pairs the
//! f32 ones put within rounding of contact: evaluated on the same placed cores, their sign
//! is exact for the shapes as placed, where parry's GJK (asked there before) was not.

use glam::{Mat3A, Vec3A};

/// A box: centre, orientation (columns are its local axes in the world) and half extents.
#[derive(Clone, Copy, Debug)]
pub struct Obb {
    pub c: Vec3A,
    pub axes: Mat3A,
    pub half: Vec3A,
}

impl Obb {
    /// A world point in the box frame.
    #[inline]
    pub fn to_local(&self, p: Vec3A) -> Vec3A {
        self.axes.transpose() * (p - self.c)
    }
}

/// The core of a shape; the shape is the core swept by a radius.
#[derive(Clone, Copy, Debug)]
pub enum Core {
    Point(Vec3A),
    Segment(Vec3A, Vec3A),
    Box(Obb),
}

/// The kernels, written once and instantiated twice: in f32 ([`single`], what every check
/// runs) and in f64 ([`double`], the tie-break within [`super::narrow::BAND`] of contact,
/// where the f32 kernels' rounding could give the wrong sign). `$f` is the float, `$v` and
/// `$m` glam's vector and matrix of that precision.
macro_rules! kernels {
    ($f:ty, $v:ty, $m:ty) => {
        /// Distance from a point (in the box frame) to a box of half extents `h` centred at the
        /// origin; 0 inside.
        #[inline]
        pub fn point_box_local(p: $v, h: $v) -> $f {
            (p.abs() - h).max(<$v>::ZERO).length()
        }

        #[inline]
        pub fn point_segment(p: $v, a: $v, b: $v) -> $f {
            point_segment_t(p, a, b).0
        }

        /// [`point_segment`] and the parameter of the closest point on the segment.
        #[inline]
        pub fn point_segment_t(p: $v, a: $v, b: $v) -> ($f, $f) {
            let d = b - a;
            let len2 = d.length_squared();
            let t = if len2 > 0.0 {
                ((p - a).dot(d) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            ((p - (a + d * t)).length(), t)
        }

        /// Distance between segments p0-p1 and q0-q1 (closest points of two segments, clamped;
        /// Ericson, Real-Time Collision Detection 5.1.9).
        #[inline]
        pub fn segment_segment(p0: $v, p1: $v, q0: $v, q1: $v) -> $f {
            segment_segment_st(p0, p1, q0, q1).0
        }

        /// [`segment_segment`] and the parameters of the closest points on the two segments.
        #[inline]
        pub fn segment_segment_st(p0: $v, p1: $v, q0: $v, q1: $v) -> ($f, $f, $f) {
            let d1 = p1 - p0;
            let d2 = q1 - q0;
            let r = p0 - q0;
            let a = d1.length_squared();
            let e = d2.length_squared();
            let f = d2.dot(r);
            const TINY: $f = 1e-12;
            let (s, t);
            if a <= TINY && e <= TINY {
                return (r.length(), 0.0, 0.0);
            }
            if a <= TINY {
                s = 0.0;
                t = (f / e).clamp(0.0, 1.0);
            } else {
                let c = d1.dot(r);
                if e <= TINY {
                    t = 0.0;
                    s = (-c / a).clamp(0.0, 1.0);
                } else {
                    let b = d1.dot(d2);
                    let denom = a * e - b * b;
                    let mut s0 = if denom > TINY * a * e {
                        ((b * f - c * e) / denom).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let mut t0 = (b * s0 + f) / e;
                    if t0 < 0.0 {
                        t0 = 0.0;
                        s0 = (-c / a).clamp(0.0, 1.0);
                    } else if t0 > 1.0 {
                        t0 = 1.0;
                        s0 = ((b - c) / a).clamp(0.0, 1.0);
                    }
                    s = s0;
                    t = t0;
                }
            }
            (((p0 + d1 * s) - (q0 + d2 * t)).length(), s, t)
        }

        /// Exact distance from the segment a-b (in the box frame) to the box of half extents `h`:
        /// the squared distance along the segment is convex and piecewise quadratic, with a break
        /// wherever a coordinate crosses a face plane, so it is minimised piece by piece.
        #[inline]
        pub fn segment_box_local(a: $v, b: $v, h: $v) -> $f {
            segment_box_local_to(a, b, h, <$f>::INFINITY)
        }

        /// [`segment_box_local`], or a lower bound of at least `cutoff` when the distance is
        /// that large: the gap between the box and the segment's bounding box, which
        /// settles most pairs that come near only by their bounding spheres before the
        /// piecewise minimisation.
        #[inline]
        pub fn segment_box_local_to(a: $v, b: $v, h: $v, cutoff: $f) -> $f {
            segment_box_local_t(a, b, h, cutoff).0
        }

        /// [`segment_box_local_to`] and the parameter of the segment's closest point (NaN
        /// when it stopped at the cutoff).
        #[inline]
        pub fn segment_box_local_t(a: $v, b: $v, h: $v, cutoff: $f) -> ($f, $f) {
            let gap = (a.min(b) - h).max(-(a.max(b) + h)).max(<$v>::ZERO).length();
            if gap >= cutoff {
                return (gap, <$f>::NAN);
            }
            let d = b - a;
            let (aa, dd, hh) = (a.to_array(), d.to_array(), h.to_array());
            let mut breaks = [0.0; 8];
            let mut n = 1;
            for k in 0..3 {
                if dd[k] != 0.0 {
                    for plane in [-hh[k], hh[k]] {
                        let t = (plane - aa[k]) / dd[k];
                        if t > 0.0 && t < 1.0 {
                            breaks[n] = t;
                            n += 1;
                        }
                    }
                }
            }
            breaks[n] = 1.0;
            n += 1;
            // insertion sort of at most 8 values
            for i in 1..n {
                let mut j = i;
                while j > 0 && breaks[j - 1] > breaks[j] {
                    breaks.swap(j - 1, j);
                    j -= 1;
                }
            }
            let f = |t: $f| -> $f {
                let mut s = 0.0;
                for k in 0..3 {
                    let x = aa[k] + t * dd[k];
                    let over = x.abs() - hh[k];
                    if over > 0.0 {
                        s += over * over;
                    }
                }
                s
            };
            let (f0, f1) = (f(0.0), f(1.0));
            let (mut best, mut arg) = if f0 <= f1 { (f0, 0.0) } else { (f1, 1.0) };
            for w in breaks[..n].windows(2) {
                let (t0, t1) = (w[0], w[1]);
                if t1 <= t0 {
                    continue;
                }
                // on this piece each coordinate is beyond the same face (or inside) throughout
                let tm = 0.5 * (t0 + t1);
                let (mut qa, mut qb) = (0.0, 0.0);
                for k in 0..3 {
                    let x = aa[k] + tm * dd[k];
                    let off = if x > hh[k] {
                        aa[k] - hh[k]
                    } else if x < -hh[k] {
                        aa[k] + hh[k]
                    } else {
                        continue;
                    };
                    // (off + t d)^2 = d^2 t^2 + 2 off d t + off^2
                    qa += dd[k] * dd[k];
                    qb += 2.0 * off * dd[k];
                }
                if qa > 0.0 {
                    let t = (-qb / (2.0 * qa)).clamp(t0, t1);
                    let ft = f(t);
                    if ft < best {
                        (best, arg) = (ft, t);
                    }
                }
            }
            (best.sqrt(), arg)
        }

        /// Separation of two boxes: the largest gap over the 15 separating axes. Positive: the boxes
        /// are apart by at least this much (a lower bound on their distance). Zero or negative: no
        /// axis separates them, so they overlap (the separating axis theorem is complete for boxes).
        /// `cutoff`: the axes stop once one of them separates the boxes by that much (the
        /// value is then still a lower bound, of at least `cutoff`).
        #[inline]
        pub fn box_box(a: (&$v, &$m, &$v), b: (&$v, &$m, &$v), cutoff: $f) -> $f {
            let (a_c, a_axes, a_half) = a;
            let (b_c, b_axes, b_half) = b;
            // rotation of b in a's frame, with a small term against parallel edges
            let at = a_axes.transpose();
            let r = at * *b_axes;
            let t = at * (*b_c - *a_c);
            let rr = [
                r.x_axis.to_array(),
                r.y_axis.to_array(),
                r.z_axis.to_array(),
            ];
            // m[i][j] = a_i . b_j = r.col(j)[i]
            let m = |i: usize, j: usize| rr[j][i];
            const PAR: $f = 1e-6;
            let mut abs = [[0.0; 3]; 3];
            for (i, row) in abs.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    *v = m(i, j).abs() + PAR;
                }
            }
            let ha = a_half.to_array();
            let hb = b_half.to_array();
            let tt = t.to_array();
            let mut best = <$f>::NEG_INFINITY;
            for i in 0..3 {
                let rb = hb[0] * abs[i][0] + hb[1] * abs[i][1] + hb[2] * abs[i][2];
                best = best.max(tt[i].abs() - ha[i] - rb);
            }
            if best >= cutoff {
                return best;
            }
            for j in 0..3 {
                let ra = ha[0] * abs[0][j] + ha[1] * abs[1][j] + ha[2] * abs[2][j];
                let tj = tt[0] * m(0, j) + tt[1] * m(1, j) + tt[2] * m(2, j);
                best = best.max(tj.abs() - ra - hb[j]);
            }
            if best >= cutoff {
                return best;
            }
            for i in 0..3 {
                let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
                for j in 0..3 {
                    let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
                    let len2 = 1.0 - m(i, j) * m(i, j);
                    if len2 < 1e-6 {
                        continue; // parallel edges: the face axes decide
                    }
                    let tl = tt[i2] * m(i1, j) - tt[i1] * m(i2, j);
                    let ra = ha[i1] * abs[i2][j] + ha[i2] * abs[i1][j];
                    let rb = hb[j1] * abs[i][j2] + hb[j2] * abs[i][j1];
                    best = best.max((tl.abs() - ra - rb) / len2.sqrt());
                }
            }
            best
        }
    };
}

/// The f32 kernels.
pub mod single {
    use glam::{Mat3A, Vec3A};
    kernels!(f32, Vec3A, Mat3A);
}

/// The same kernels in f64: exact to about 1e-15 m for the shapes as placed, so their sign
/// decides a pair that the f32 kernels put within rounding of contact.
pub mod double {
    use glam::{DMat3, DVec3};
    kernels!(f64, DVec3, DMat3);
}

pub use single::{
    point_box_local, point_segment, point_segment_t, segment_box_local, segment_segment,
};

/// Separation of two boxes (f32): see [`single::box_box`].
#[inline]
pub fn box_box(a: &Obb, b: &Obb) -> f32 {
    single::box_box(
        (&a.c, &a.axes, &a.half),
        (&b.c, &b.axes, &b.half),
        f32::INFINITY,
    )
}

/// Distance between two cores: exact for every pair but box-box (see [`box_box`]).
#[inline]
pub fn core_distance(a: &Core, b: &Core) -> f32 {
    core_distance_to(a, b, f32::INFINITY)
}

/// [`core_distance`] where it is under `cutoff`; past it, any lower bound of at least
/// `cutoff` (a caller that only compares with `cutoff` needs no more, and the box kernels
/// stop early).
#[inline]
pub fn core_distance_to(a: &Core, b: &Core, cutoff: f32) -> f32 {
    distance_and_feet::<false>(a, b, cutoff).0
}

/// How far beyond an end of its segment a core's closest point lies: the cosine between the
/// segment's outward direction at that end and `w`, the way to the other core's closest
/// point. 0 for a foot inside the segment (then `w` is perpendicular to it); 1 where it is
/// not known (a degenerate segment, touching cores, a kernel stopped at its cutoff).
#[inline]
fn beyond(t: f32, d: Vec3A, w: Vec3A) -> f32 {
    if t > 0.0 && t < 1.0 {
        return 0.0;
    }
    let out = if t <= 0.0 { -d } else { d };
    let n = (out.length_squared() * w.length_squared()).sqrt();
    if n > 0.0 && t.is_finite() {
        (out.dot(w) / n).max(0.0)
    } else {
        1.0
    }
}

/// [`core_distance_to`], and for each core that is a segment how far beyond its ends the
/// closest point lies ([`beyond`]; 0 for points and boxes). A cylinder's kernel is its
/// enclosing capsule, whose distance is the cylinder's own wherever the capsule's closest
/// point is on the cylinder's side, i.e. where this is 0: then a certificate from parry
/// cannot raise it.
#[inline]
pub fn core_distance_feet(a: &Core, b: &Core, cutoff: f32) -> (f32, f32, f32) {
    distance_and_feet::<true>(a, b, cutoff)
}

/// The one body of [`core_distance_to`] (`FEET` false: the ends are not looked at, and
/// read 0) and [`core_distance_feet`].
#[inline(always)]
fn distance_and_feet<const FEET: bool>(a: &Core, b: &Core, cutoff: f32) -> (f32, f32, f32) {
    let beyond = |t: f32, d: Vec3A, w: Vec3A| if FEET { beyond(t, d, w) } else { 0.0 };
    let point_seg = |p: Vec3A, s0: Vec3A, s1: Vec3A| {
        let (d, t) = point_segment_t(p, s0, s1);
        (d, beyond(t, s1 - s0, p - (s0 + (s1 - s0) * t)))
    };
    let seg_box = |s0: &Vec3A, s1: &Vec3A, o: &Obb| {
        let (la, lb) = (o.to_local(*s0), o.to_local(*s1));
        let (d, t) = single::segment_box_local_t(la, lb, o.half, cutoff);
        if !FEET {
            return (d, 0.0);
        }
        let foot = la + (lb - la) * t;
        (d, beyond(t, lb - la, foot.clamp(-o.half, o.half) - foot))
    };
    match (a, b) {
        (Core::Point(p), Core::Point(q)) => ((*p - *q).length(), 0.0, 0.0),
        (Core::Point(p), Core::Segment(s0, s1)) => {
            let (d, x) = point_seg(*p, *s0, *s1);
            (d, 0.0, x)
        }
        (Core::Segment(s0, s1), Core::Point(p)) => {
            let (d, x) = point_seg(*p, *s0, *s1);
            (d, x, 0.0)
        }
        (Core::Segment(p0, p1), Core::Segment(q0, q1)) => {
            let (d, s, t) = single::segment_segment_st(*p0, *p1, *q0, *q1);
            if !FEET {
                return (d, 0.0, 0.0);
            }
            let (c1, c2) = (*p0 + (*p1 - *p0) * s, *q0 + (*q1 - *q0) * t);
            (
                d,
                beyond(s, *p1 - *p0, c2 - c1),
                beyond(t, *q1 - *q0, c1 - c2),
            )
        }
        (Core::Point(p), Core::Box(o)) | (Core::Box(o), Core::Point(p)) => {
            (point_box_local(o.to_local(*p), o.half), 0.0, 0.0)
        }
        (Core::Segment(s0, s1), Core::Box(o)) => {
            let (d, x) = seg_box(s0, s1, o);
            (d, x, 0.0)
        }
        (Core::Box(o), Core::Segment(s0, s1)) => {
            let (d, x) = seg_box(s0, s1, o);
            (d, 0.0, x)
        }
        (Core::Box(a), Core::Box(b)) => (
            single::box_box((&a.c, &a.axes, &a.half), (&b.c, &b.axes, &b.half), cutoff),
            0.0,
            0.0,
        ),
    }
}

/// [`core_distance`] in f64, from the same (f32) cores: the exact distance between the
/// shapes as placed, without the f32 kernels' rounding. Box-box is the separating-axis
/// gap, a lower bound: its guard against parallel edges (1e-6 on each axis cosine) can
/// read a gap of under a micrometre per metre of box as contact, and the f32 axes are
/// orthonormal only to about 1e-7.
pub fn core_distance_f64(a: &Core, b: &Core) -> f64 {
    use glam::{DMat3, DVec3};
    let v = |p: &Vec3A| DVec3::new(p.x as f64, p.y as f64, p.z as f64);
    let m = |r: &Mat3A| DMat3::from_cols(v(&r.x_axis), v(&r.y_axis), v(&r.z_axis));
    let local = |o: &Obb, p: &Vec3A| m(&o.axes).transpose() * (v(p) - v(&o.c));
    match (a, b) {
        (Core::Point(p), Core::Point(q)) => (v(p) - v(q)).length(),
        (Core::Point(p), Core::Segment(s0, s1)) | (Core::Segment(s0, s1), Core::Point(p)) => {
            double::point_segment(v(p), v(s0), v(s1))
        }
        (Core::Segment(p0, p1), Core::Segment(q0, q1)) => {
            double::segment_segment(v(p0), v(p1), v(q0), v(q1))
        }
        (Core::Point(p), Core::Box(o)) | (Core::Box(o), Core::Point(p)) => {
            double::point_box_local(local(o, p), v(&o.half))
        }
        (Core::Segment(s0, s1), Core::Box(o)) | (Core::Box(o), Core::Segment(s0, s1)) => {
            double::segment_box_local(local(o, s0), local(o, s1), v(&o.half))
        }
        (Core::Box(a), Core::Box(b)) => double::box_box(
            (&v(&a.c), &m(&a.axes), &v(&a.half)),
            (&v(&b.c), &m(&b.axes), &v(&b.half)),
            f64::INFINITY,
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn v(x: f32, y: f32, z: f32) -> Vec3A {
        Vec3A::new(x, y, z)
    }

    /// Brute-force distance between two sampled point sets: an upper bound that tends to the
    /// true distance as the sampling gets dense.
    fn sampled_segment_box(a: Vec3A, b: Vec3A, h: Vec3A) -> f32 {
        (0..=20_000)
            .map(|i| point_box_local(a + (b - a) * (i as f32 / 20_000.0), h))
            .fold(f32::INFINITY, f32::min)
    }

    #[test]
    fn segment_box_matches_dense_sampling() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(4);
        let h = v(0.3, 0.1, 0.05);
        for _ in 0..300 {
            let mut p = || {
                v(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                )
            };
            let (a, b) = (p(), p());
            let exact = segment_box_local(a, b, h);
            let sampled = sampled_segment_box(a, b, h);
            assert!(exact <= sampled + 1e-6, "{exact} > sampled {sampled}");
            assert!(
                sampled - exact < 2e-4,
                "{exact} vs sampled {sampled} for {a} {b}"
            );
        }
        // through the box: 0; parallel to a face 0.2 above it: 0.2
        assert_eq!(
            segment_box_local(v(-1.0, 0.0, 0.0), v(1.0, 0.0, 0.0), h),
            0.0
        );
        let d = segment_box_local(v(-1.0, 0.3, 0.0), v(1.0, 0.3, 0.0), h);
        assert!((d - 0.2).abs() < 1e-6, "{d}");
        // past a corner: the segment from (0.5, 0.3, 0) to (0.5, 0.3, 1) is sqrt(0.2^2+0.2^2) away
        let d = segment_box_local(v(0.5, 0.3, 0.0), v(0.5, 0.3, 1.0), h);
        assert!((d - 0.08f32.sqrt()).abs() < 1e-6, "{d}");
    }

    /// Below its cutoff `core_distance_to` is `core_distance`; past it, a lower bound that is
    /// still at least the cutoff, for every kind of pair.
    #[test]
    fn a_cutoff_changes_nothing_below_it() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(12);
        let (mut early, mut n) = (0, 0);
        for _ in 0..20_000 {
            let (ka, kb) = (rng.random_range(0..3u32), rng.random_range(0..3u32));
            let cutoff = rng.random_range(0.0f32..0.6);
            let mut r = || rng.random_range(-1.0f32..1.0);
            let mut core = |kind: u32| -> Core {
                let p = v(r(), r(), r());
                match kind {
                    0 => Core::Point(p),
                    1 => Core::Segment(p, p + 0.5 * v(r(), r(), r())),
                    _ => Core::Box(Obb {
                        c: p,
                        axes: rot(v(r(), r(), r()) + v(0.0, 0.0, 1e-3), 3.0 * r()),
                        half: v(0.3 * r().abs() + 0.01, 0.2 * r().abs() + 0.01, 0.05),
                    }),
                }
            };
            let (a, b) = (core(ka), core(kb));
            let (full, cut) = (core_distance(&a, &b), core_distance_to(&a, &b, cutoff));
            n += 1;
            if full < cutoff {
                assert_eq!(cut, full, "{a:?} {b:?} cutoff {cutoff}");
            } else {
                assert!(
                    cut >= cutoff && cut <= full + 1e-6,
                    "{cut} for {full}, cutoff {cutoff}"
                );
                early += (cut < full) as usize;
            }
        }
        // the early answers are not just the full ones
        assert!(early * 20 > n, "{early} of {n} stopped early");
    }

    #[test]
    fn segment_segment_known_answers() {
        // skew perpendicular segments 1 apart
        let d = segment_segment(
            v(-1.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(0.0, -1.0, 1.0),
            v(0.0, 1.0, 1.0),
        );
        assert!((d - 1.0).abs() < 1e-6);
        // parallel, overlapping in projection, 0.5 apart
        let d = segment_segment(
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(0.5, 0.5, 0.0),
            v(2.0, 0.5, 0.0),
        );
        assert!((d - 0.5).abs() < 1e-6);
        // collinear, end to end with a gap of 0.25
        let d = segment_segment(
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(1.25, 0.0, 0.0),
            v(2.0, 0.0, 0.0),
        );
        assert!((d - 0.25).abs() < 1e-6);
        // degenerate segments are points
        let d = segment_segment(
            v(0.0, 0.0, 0.0),
            v(0.0, 0.0, 0.0),
            v(0.0, 3.0, 4.0),
            v(0.0, 3.0, 4.0),
        );
        assert!((d - 5.0).abs() < 1e-6);
    }

    fn rot(axis: Vec3A, angle: f32) -> Mat3A {
        Mat3A::from_axis_angle(axis.normalize().into(), angle)
    }

    #[test]
    fn box_box_separation_is_a_lower_bound_and_exact_on_faces() {
        let a = Obb {
            c: Vec3A::ZERO,
            axes: Mat3A::IDENTITY,
            half: v(0.5, 0.5, 0.5),
        };
        // face to face, 0.3 apart
        let b = Obb {
            c: v(1.3, 0.2, 0.0),
            axes: Mat3A::IDENTITY,
            half: v(0.5, 0.5, 0.5),
        };
        assert!((box_box(&a, &b) - 0.3).abs() < 1e-5);
        // overlapping by 0.1
        let b = Obb {
            c: v(0.9, 0.0, 0.0),
            ..b
        };
        assert!(box_box(&a, &b) < 0.0);
        // against parry's exact GJK distance for random poses: never above it, and it says
        // "overlap" exactly when parry's intersection test does
        let mut rng = rand_pcg::Pcg64::seed_from_u64(9);
        let mut agree = 0;
        for _ in 0..2000 {
            let mut r = || rng.random_range(-1.0f32..1.0);
            let axes = rot(v(r(), r(), r()) + v(0.0, 0.0, 1e-3), 3.0 * r());
            let b = Obb {
                c: v(1.5 * r(), 1.5 * r(), 1.5 * r()),
                axes,
                half: v(0.6 * r().abs() + 0.05, 0.2, 0.1),
            };
            let sep = box_box(&a, &b);
            let pa = parry3d::math::Pose::IDENTITY;
            let pb = parry3d::math::Pose::from_parts(b.c.into(), glam::Quat::from_mat3a(&b.axes));
            let ca = parry3d::shape::Cuboid::new(a.half.into());
            let cb = parry3d::shape::Cuboid::new(b.half.into());
            let hit = parry3d::query::intersection_test(&pa, &ca, &pb, &cb)
                .unwrap()
                .intersecting;
            let pos12 = pa.inv_mul(&pb);
            let exact = parry3d::query::details::distance_support_map_support_map(&pos12, &ca, &cb);
            if sep > 1e-5 {
                assert!(!hit);
                assert!(sep <= exact + 1e-5, "lower bound {sep} above GJK {exact}");
            }
            if sep < -1e-5 {
                assert!(hit, "sep {sep} but parry sees no contact");
            }
            agree += ((sep <= 0.0) == hit) as usize;
        }
        assert!(agree >= 1998, "sign agrees with parry on {agree} of 2000");
    }
}
