//! The exact test of one pair of shapes, and lower bounds on their distance.
//!
//! Each parry shape is reduced once, at load, to a [`ShapeKind`]; per state it is placed in
//! the world as a [`Placed`]: a core (point, segment or box) swept by a radius. Balls,
//! capsules and boxes are their own cores, so their distance is exact. A cylinder is held
//! between two capsules, the one around it (a lower bound on its distance) and the one
//! inside it (a proof of contact); hulls have no core.
//!
//! [`decide`] answers a pair where its f32 kernels are sure by more than [`BAND`]. Within
//! that thin band, a pair of shapes that are their own cores is settled by the same kernels
//! in f64. A cylinder between its two capsules, and hulls, go to the GJK of `hull.rs` (a
//! cylinder there is its own support map, flat ends and all), and what it leaves within the
//! band to parry's own intersection test. The fast checker and the parry reference
//! therefore differ only near contact, where parry's GJK is the less exact of the two
//! (`tests/fast_checker.rs` settles each such state independently).

use super::kernels::{
    core_distance, core_distance_f64, core_distance_feet, core_distance_to, Core, Obb,
};
use glam::{Mat3A, Vec3A};
use parry3d::shape::SharedShape;

/// Width of the band around contact in which the kernels' answer is not trusted and parry
/// decides (metres): a few times the kernels' f32 rounding at a few metres from the origin.
/// The certified edge check keeps a larger clearance (1e-5 m by default), so every state of
/// a certified edge is one the kernels decide.
pub const BAND: f32 = 5e-6;

/// A shape as the kernels see it, in the shape's own frame (parry's conventions: capsule
/// segment as given, cylinder axis local y).
#[derive(Clone, Copy, Debug)]
pub enum ShapeKind {
    Ball {
        r: f32,
    },
    Capsule {
        a: Vec3A,
        b: Vec3A,
        r: f32,
    },
    Cuboid {
        half: Vec3A,
    },
    Cylinder {
        half_height: f32,
        r: f32,
    },
    /// Convex hulls and anything else: parry only.
    Other,
}

impl ShapeKind {
    pub fn of(shape: &SharedShape) -> ShapeKind {
        if let Some(b) = shape.as_ball() {
            ShapeKind::Ball { r: b.radius }
        } else if let Some(c) = shape.as_capsule() {
            ShapeKind::Capsule {
                a: c.segment.a.into(),
                b: c.segment.b.into(),
                r: c.radius,
            }
        } else if let Some(c) = shape.as_cuboid() {
            ShapeKind::Cuboid {
                half: c.half_extents.into(),
            }
        } else if let Some(c) = shape.as_cylinder() {
            ShapeKind::Cylinder {
                half_height: c.half_height,
                r: c.radius,
            }
        } else {
            ShapeKind::Other
        }
    }
}

/// A shape placed in the world for one state.
#[derive(Clone, Copy, Debug)]
pub struct Placed {
    /// Core of a shape that contains this one (the shape itself unless a cylinder).
    pub outer: Core,
    /// Core of a shape inside this one (the same as `outer` unless a cylinder); `None` when
    /// there is none worth testing (hulls, flat cylinders).
    pub inner: Option<Core>,
    pub radius: f32,
    /// The outer shape is the shape itself, so a negative distance proves contact.
    pub exact: bool,
    /// No kernel at all (a shape parry alone knows).
    pub opaque: bool,
    /// `outer` only bounds the shape from outside, by a margin nobody knows (a hull's box):
    /// its distance is a lower bound to be raised by a certificate, never a decision of
    /// contact.
    pub loose: bool,
    /// For a cylinder: two more balls around it, each centred on one end of its axis and
    /// reaching the rim of the other end. Beyond a flat face the enclosing capsule is a
    /// radius too long; the ball centred on the far end is within r^2 / 4h of the face.
    pub end_balls: Option<[(Vec3A, f32); 2]>,
}

impl Placed {
    pub fn new(kind: &ShapeKind, pose: &parry3d::math::Pose) -> Placed {
        Placed::at(
            kind,
            Mat3A::from_quat(pose.rotation),
            pose.translation.into(),
        )
    }

    /// The shape with its frame at rotation `m` and position `t` in the world.
    #[inline]
    pub fn at(kind: &ShapeKind, m: Mat3A, t: Vec3A) -> Placed {
        let exact = |outer: Core, radius: f32| Placed {
            outer,
            inner: Some(outer),
            radius,
            exact: true,
            opaque: false,
            loose: false,
            end_balls: None,
        };
        match *kind {
            ShapeKind::Ball { r } => exact(Core::Point(t), r),
            ShapeKind::Capsule { a, b, r } => exact(Core::Segment(t + m * a, t + m * b), r),
            ShapeKind::Cuboid { half } => exact(
                Core::Box(Obb {
                    c: t,
                    axes: m,
                    half,
                }),
                0.0,
            ),
            ShapeKind::Cylinder { half_height, r } => {
                let axis = m.y_axis;
                let outer = Core::Segment(t - axis * half_height, t + axis * half_height);
                let inner = (half_height > r).then(|| {
                    let h = half_height - r;
                    Core::Segment(t - axis * h, t + axis * h)
                });
                let reach = (4.0 * half_height * half_height + r * r).sqrt();
                Placed {
                    outer,
                    inner,
                    radius: r,
                    exact: false,
                    opaque: false,
                    loose: false,
                    end_balls: Some([
                        (t - axis * half_height, reach),
                        (t + axis * half_height, reach),
                    ]),
                }
            }
            ShapeKind::Other => Placed {
                outer: Core::Point(t),
                inner: None,
                radius: 0.0,
                exact: false,
                opaque: true,
                loose: false,
                end_balls: None,
            },
        }
    }

    /// A shape inside the box of centre `c` and half extents `half` in its frame (a hull:
    /// [`crate::collision::hull::Hull::bx`]), with that frame at rotation `m` and position
    /// `t`. The kernels rule it out wherever the box is clear; elsewhere it is left to the
    /// hull kernel (the GJK), as an opaque shape is.
    #[inline]
    pub fn around(c: Vec3A, half: Vec3A, m: Mat3A, t: Vec3A) -> Placed {
        Placed {
            outer: Core::Box(Obb {
                c: t + m * c,
                axes: m,
                half,
            }),
            inner: None,
            radius: 0.0,
            exact: false,
            opaque: false,
            loose: true,
            end_balls: None,
        }
    }
}

/// How close to contact the kernels' lower bound must be before a certificate is worth
/// its cost: where a cylinder's bounds (enclosing capsule, end balls) are loosest, around
/// the rim, they fall short by a fraction of its radius; unbounded when a shape has no
/// kernel; 0 for exact pairs. Only a cost trade: every bound used is a true one.
#[inline]
pub fn slack(a: &Placed, b: &Placed) -> f32 {
    if a.opaque || b.opaque || a.loose || b.loose {
        return f32::INFINITY;
    }
    let one = |p: &Placed| if p.exact { 0.0 } else { 0.3 * p.radius };
    one(a) + one(b)
}

/// A lower bound on the distance between two placed shapes (0 or less: they may touch);
/// `None` when one of them has no kernel.
#[inline]
pub fn lower_bound(a: &Placed, b: &Placed) -> Option<f32> {
    lower_bound_to(a, b, f32::INFINITY)
}

/// [`lower_bound`] where it is under `horizon`; past it, any lower bound of at least
/// `horizon` (the kernels stop early: a caller that needs no more than `horizon` pays for
/// no more).
#[inline]
pub fn lower_bound_to(a: &Placed, b: &Placed, horizon: f32) -> Option<f32> {
    bound::<false>(a, b, horizon).map(|(d, _)| d)
}

/// [`lower_bound_to`], and how much a cylinder's enclosing capsule may leave it short at
/// the pair's closest points: the cylinder's radius times how far beyond its flat end the
/// capsule's closest point lies (0 where that point is on the cylinder's side, and then
/// the bound is the cylinder's exact distance; 0 for exact shapes). A certificate from
/// parry can raise the bound by about that much and no more.
#[inline]
pub fn lower_bound_rim(a: &Placed, b: &Placed, horizon: f32) -> Option<(f32, f32)> {
    bound::<true>(a, b, horizon)
}

/// The one body of [`lower_bound_to`] (`RIM` false: the rim is not computed, and reads 0)
/// and [`lower_bound_rim`].
#[inline(always)]
fn bound<const RIM: bool>(a: &Placed, b: &Placed, horizon: f32) -> Option<(f32, f32)> {
    if a.opaque || b.opaque {
        return None;
    }
    let radii = a.radius + b.radius;
    // two exact shapes have no rim to look at
    let (core, beyond_a, beyond_b) = if RIM && !(a.exact && b.exact) {
        core_distance_feet(&a.outer, &b.outer, horizon + radii)
    } else {
        (
            core_distance_to(&a.outer, &b.outer, horizon + radii),
            0.0,
            0.0,
        )
    };
    let mut d = core - radii;
    // a loose box may leave its shape any distance short: always worth a certificate
    let rim = |p: &Placed, beyond: f32| match (p.exact, p.loose) {
        (_, true) => f32::INFINITY,
        (true, false) => 0.0,
        (false, false) => p.radius * beyond,
    };
    let rim = rim(a, beyond_a) + rim(b, beyond_b);
    if d >= horizon {
        return Some((d, rim));
    }
    // a cylinder near its flat ends: the end balls are tighter there
    for (x, y) in [(a, b), (b, a)] {
        if let Some(balls) = &x.end_balls {
            for (c, r) in balls {
                let radii = r + y.radius;
                let e = core_distance_to(&Core::Point(*c), &y.outer, horizon + radii) - radii;
                d = d.max(e);
            }
        }
    }
    Some((d, rim))
}

/// Is a certificate (the GJK of `hull.rs`, or parry's where that cannot run) worth its
/// cost for a pair whose kernels give `lb` (with `rim` from [`lower_bound_rim`]) when the
/// caller needs no more than `horizon`? Only below the horizon and the kernels' slack, and
/// only where the capsule may leave a cylinder short by more than a twentieth of the bound
/// (a hundredth of a millimetre near contact). A trade of cost only: every bound used is a
/// true one.
#[inline]
pub fn certificate_pays(a: &Placed, b: &Placed, lb: f32, rim: f32, horizon: f32) -> bool {
    lb < horizon && lb < slack(a, b) && rim > (0.05 * lb).max(1e-5)
}

/// Do the two shapes intersect? `Some` when the kernels are sure: by more than [`BAND`] in
/// f32, or, for two shapes that are their own cores (balls, capsules, boxes, and a cylinder
/// whose closest point is on its side), by the f64 kernels within the band; `None` for a
/// cylinder near its rim, which the GJK of `hull.rs` (then parry) decides.
#[inline]
pub fn decide(a: &Placed, b: &Placed) -> Option<bool> {
    // exact below twice the band, which is all the comparisons below need
    let (d, rim) = lower_bound_rim(a, b, 2.0 * BAND)?;
    if d > BAND {
        return Some(false);
    }
    // No rim: two shapes that are their own cores, or a cylinder whose capsule's closest
    // point is on the cylinder's side, where it is its capsule (`lower_bound_rim`): the
    // capsule distance is its distance, and an overlap of the capsule, whose closest point
    // on the axis is then inside it, is an overlap of the cylinder.
    if rim == 0.0 {
        if d < -BAND {
            return Some(true);
        }
        // within rounding of contact: the same cores in f64 settle it. parry would be
        // asked here otherwise, and its GJK is less exact on rounded shapes than the
        // closed forms (see `tests/fast_checker.rs`), and a hundred times slower
        let radii = (a.radius + b.radius) as f64;
        return Some(core_distance_f64(&a.outer, &b.outer) - radii <= 0.0);
    }
    let (ia, ib) = (a.inner?, b.inner?);
    let d_in = core_distance(&ia, &ib) - a.radius - b.radius;
    (d_in < -BAND).then_some(true)
}

/// The reference checker's answer for one pair, used in the band and for hulls: parry's
/// intersection test where the two AABBs overlap. An error (a pair parry does not support)
/// counts as contact, as in the reference checker.
#[inline]
pub fn parry_intersects(
    pa: &parry3d::math::Pose,
    sa: &SharedShape,
    pb: &parry3d::math::Pose,
    sb: &SharedShape,
) -> bool {
    use parry3d::bounding_volume::BoundingVolume;
    sa.compute_aabb(pa).intersects(&sb.compute_aabb(pb))
        && parry3d::query::intersection_test(pa, sa.as_ref(), pb, sb.as_ref())
            .map(|r| r.intersecting)
            .unwrap_or(true)
}

/// A proven lower bound on the distance between two convex shapes, for pairs the kernels
/// do not settle. parry's GJK distance is not one: it stops within 0.1 % of its own
/// estimate, and on rounded shapes (capsules, cylinders) it can stop early, millimetres
/// above the true distance (`tests/fast_checker.rs` measures up to 5 mm). So its closest
/// points only start Gilbert's algorithm on the difference set K = A - B: from a point x
/// of K, the support point y of K towards the origin gives the certificate y.x / |x| (no
/// point of K is nearer the origin along x), and x moves to the point of segment x-y
/// nearest the origin. Every certificate is a true lower bound, whatever the iteration
/// count; the best is kept. 0 when parry finds contact or a shape is not convex.
pub fn parry_lower_bound(
    pa: &parry3d::math::Pose,
    sa: &SharedShape,
    pb: &parry3d::math::Pose,
    sb: &SharedShape,
) -> f32 {
    use parry3d::query::ClosestPoints;
    let Ok(ClosestPoints::WithinMargin(p1, p2)) =
        parry3d::query::closest_points(pa, sa.as_ref(), pb, sb.as_ref(), f32::MAX)
    else {
        return 0.0;
    };
    let (Some(ma), Some(mb)) = (sa.as_support_map(), sb.as_support_map()) else {
        return 0.0;
    };
    let mut x = p1 - p2;
    let mut best = f32::NEG_INFINITY;
    for _ in 0..48 {
        let len = x.length();
        if len.is_nan() || len <= 1e-9 {
            break;
        }
        let n = x / len;
        // support of K = A - B towards the origin (direction -n)
        let y = ma.support_point(pa, -n) - mb.support_point(pb, n);
        let cert = y.dot(n);
        best = best.max(cert);
        if len - cert <= 1e-7 * (1.0 + len) {
            break;
        }
        // the point of segment x-y nearest the origin
        let d = y - x;
        let t = (-x.dot(d) / d.length_squared().max(1e-30)).clamp(0.0, 1.0);
        x += d * t;
    }
    // f32 rounding of the support points at a few metres from the origin
    (best - 1e-6 * (1.0 + pa.translation.length() + pb.translation.length())).max(0.0)
}

/// The fallback decision for a pair the kernels leave open: free when a certificate
/// proves a gap, else parry's intersection test (which near contact can report contact
/// where there is a gap of up to a few millimetres on rounded shapes: a safe error).
#[inline]
pub fn fallback_intersects(
    pa: &parry3d::math::Pose,
    sa: &SharedShape,
    pb: &parry3d::math::Pose,
    sb: &SharedShape,
) -> bool {
    parry_intersects(pa, sa, pb, sb) && parry_lower_bound(pa, sa, pb, sb) <= 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::kernels::Core;
    use rand::{Rng, SeedableRng};

    fn shapes() -> Vec<SharedShape> {
        vec![
            SharedShape::ball(0.1),
            SharedShape::capsule(
                glam::Vec3::new(0.0, 0.0, -0.2),
                glam::Vec3::new(0.0, 0.0, 0.2),
                0.05,
            ),
            SharedShape::cuboid(0.3, 0.02, 0.02),
            SharedShape::cuboid(0.1, 0.2, 0.3),
            SharedShape::cylinder(0.35, 0.008),
            SharedShape::cylinder(0.2, 0.04),
        ]
    }

    /// Within the band around contact the f64 kernels decide, so a gap or an overlap of two
    /// micrometres (under `BAND`, a dozen f32 steps at a metre from the origin) is told
    /// apart for every exact pair of kinds and beside a cylinder's side, and a cylinder near
    /// its rim still goes to parry.
    #[test]
    fn the_band_is_decided_in_f64() {
        let at = |shape: &SharedShape, x: f32| {
            let pose = parry3d::math::Pose::from_translation(glam::Vec3::new(x, 0.2, 0.1));
            Placed::new(&ShapeKind::of(shape), &pose)
        };
        // each shape's reach along +x and -x from its centre
        let ball = (SharedShape::ball(0.1), 0.1);
        let capsule = (
            SharedShape::capsule(
                glam::Vec3::new(0.0, -0.2, 0.0),
                glam::Vec3::new(0.0, 0.2, 0.0),
                0.05,
            ),
            0.05,
        );
        let cuboid = (SharedShape::cuboid(0.3, 0.02, 0.02), 0.3);
        for (a, ra) in [&ball, &capsule, &cuboid] {
            for (b, rb) in [&ball, &capsule, &cuboid] {
                for (gap, hit) in [(2e-6f32, false), (-2e-6, true)] {
                    let (pa, pb) = (at(a, 1.0), at(b, 1.0 + ra + rb + gap));
                    let d = lower_bound(&pa, &pb).unwrap();
                    assert!(d.abs() <= BAND, "{d}: not in the band");
                    assert_eq!(decide(&pa, &pb), Some(hit), "gap {gap}");
                }
            }
        }
        // a cylinder beside its side is its capsule: decided in the band both ways, and
        // an overlap near its flat end (past the capsule inside it) is proven too
        let cylinder = SharedShape::cylinder(0.2, 0.05);
        let place = |shape: &SharedShape, x: f32, y: f32| {
            let pose = parry3d::math::Pose::from_translation(glam::Vec3::new(x, y, 0.1));
            Placed::new(&ShapeKind::of(shape), &pose)
        };
        let c = place(&cylinder, 1.0, 0.2);
        for (gap, hit) in [(2e-6f32, false), (-2e-6, true)] {
            let b = place(&ball.0, 1.0 + 0.05 + 0.1 + gap, 0.2);
            assert!(lower_bound(&c, &b).unwrap().abs() <= BAND);
            assert_eq!(decide(&c, &b), Some(hit), "gap {gap}");
        }
        let b = place(&ball.0, 1.0 + 0.05 + 0.1 - 1e-3, 0.2 + 0.19);
        assert!(lower_bound(&c, &b).unwrap() < 0.0);
        assert_eq!(decide(&c, &b), Some(true));
        // past the rim the capsule's cap is what the kernels see: parry decides
        let b = place(&ball.0, 1.0 + 0.06, 0.2 + 0.29);
        assert_eq!(decide(&c, &b), None);
    }

    /// A cylinder's bound is its exact distance wherever the other shape's closest point
    /// faces its side (rim 0, so no certificate is asked for), and is marked as possibly
    /// short beyond its flat ends, where the enclosing capsule's cap is what is measured.
    #[test]
    fn the_rim_tells_a_cylinders_side_from_its_ends() {
        let cylinder = SharedShape::cylinder(0.2, 0.05); // axis y, half height 0.2
        let ball = SharedShape::ball(0.1);
        let place = |shape: &SharedShape, p: glam::Vec3| {
            let pose = parry3d::math::Pose::from_translation(p);
            (pose, Placed::new(&ShapeKind::of(shape), &pose))
        };
        let (pc, c) = place(&cylinder, glam::Vec3::new(1.0, 0.2, 0.1));
        for (offset, side) in [
            (glam::Vec3::new(0.3, 0.05, 0.0), true),  // beside the side
            (glam::Vec3::new(0.0, 0.45, 0.0), false), // straight beyond the top face
            (glam::Vec3::new(0.2, 0.4, 0.0), false),  // past the rim
        ] {
            let (pb, b) = place(&ball, glam::Vec3::new(1.0, 0.2, 0.1) + offset);
            let exact = parry3d::query::distance(&pc, cylinder.as_ref(), &pb, ball.as_ref())
                .unwrap()
                .distance;
            let (lb, rim) = lower_bound_rim(&c, &b, f32::INFINITY).unwrap();
            assert!(lb <= exact + 1e-6, "{lb} above {exact}");
            if side {
                assert_eq!(rim, 0.0);
                assert!((lb - exact).abs() < 1e-5, "{lb} vs {exact}");
                assert!(!certificate_pays(&c, &b, lb, rim, f32::INFINITY));
            } else {
                assert!(rim > 0.0, "{offset}: rim {rim}");
            }
        }
        // beyond the flat face the capsule's cap is 0.05 short: a certificate pays there
        let (pb, b) = place(&ball, glam::Vec3::new(1.0, 0.2 + 0.2 + 0.1 + 0.01, 0.1));
        let (lb, rim) = lower_bound_rim(&c, &b, f32::INFINITY).unwrap();
        let exact = parry3d::query::distance(&pc, cylinder.as_ref(), &pb, ball.as_ref())
            .unwrap()
            .distance;
        assert!((exact - 0.01).abs() < 1e-4 && lb < exact, "{lb} {exact}");
        assert!(certificate_pays(&c, &b, lb, rim, f32::INFINITY));
    }

    /// The kernels' answer, where they give one, is parry's answer, except near contact
    /// where parry's GJK reports contact for shapes that are apart (the integration test
    /// `fast_checker` proves those gaps in f64); their lower bound never exceeds parry's
    /// distance, and the certificate never exceeds the kernels' exact distance.
    #[test]
    fn kernels_agree_with_parry_on_random_pairs() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
        let all = shapes();
        let (mut decided, mut parry_near_miss) = (0, 0);
        let n = 20_000;
        for _ in 0..n {
            let i = rng.random_range(0..all.len());
            let j = rng.random_range(0..all.len());
            let (pa, pb) = (
                crate::collision::random_pose(&mut rng, 0.4),
                crate::collision::random_pose(&mut rng, 0.4),
            );
            let (a, b) = (
                Placed::new(&ShapeKind::of(&all[i]), &pa),
                Placed::new(&ShapeKind::of(&all[j]), &pb),
            );
            let truth = parry_intersects(&pa, &all[i], &pb, &all[j]);
            let lb = lower_bound(&a, &b).unwrap();
            if let Some(ans) = decide(&a, &b) {
                decided += 1;
                if ans != truth {
                    assert!(
                        !ans && lb > 0.0 && lb < 6e-3,
                        "pair {i} {j}: kernels {ans}, parry {truth}, lower bound {lb}"
                    );
                    parry_near_miss += 1;
                }
            }
            if !truth {
                let d = parry3d::query::distance(&pa, all[i].as_ref(), &pb, all[j].as_ref())
                    .unwrap()
                    .distance;
                assert!(
                    lb <= d + 1e-5,
                    "lower bound {lb} above parry's distance {d} for pair {i} {j}"
                );
                let cert = parry_lower_bound(&pa, &all[i], &pb, &all[j]);
                let boxes = matches!((a.outer, b.outer), (Core::Box(_), Core::Box(_)));
                if a.exact && b.exact && !boxes {
                    // (box-box kernels give the SAT gap, itself only a lower bound)
                    assert!(
                        cert <= lb + 1e-5,
                        "certificate {cert} above the exact distance {lb}"
                    );
                }
            }
        }
        assert!(parry_near_miss < n / 200, "{parry_near_miss}");
        assert!(
            decided > n * 95 / 100,
            "kernels decided only {decided} of {n}"
        );
    }
}
