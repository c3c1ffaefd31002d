//! Closed-form inverse kinematics for the Universal Robots family
//! (UR3/5/10 and the e-Series).
//!
//! # Model
//!
//! All UR arms share one kinematic structure, described by the standard
//! Denavit–Hartenberg table of the UR parameter sheet:
//!
//! | joint | theta | d    | a    | alpha  |
//! |-------|-------|------|------|--------|
//! | 1     | q1    | d1   | 0    | +pi/2  |
//! | 2     | q2    | 0    | a2   | 0      |
//! | 3     | q3    | 0    | a3   | 0      |
//! | 4     | q4    | d4   | 0    | +pi/2  |
//! | 5     | q5    | d5   | 0    | -pi/2  |
//! | 6     | q6    | d6   | 0    | 0      |
//!
//! with `A_i = Rz(theta_i) · Tz(d_i) · Tx(a_i) · Rx(alpha_i)`. The joint
//! values are used as DH angles directly (no offsets, no sign flips): this is
//! the convention of the UR controller and of the ROS-Industrial URDFs.
//!
//! # Frames and the base correction
//!
//! [`fk`] and [`ik`] work between the *DH base frame* and the *DH flange
//! frame 6*. Frame 6 is exactly the URDF `tool0` frame, but the URDF
//! `base_link` is the DH base turned half a turn about z (REP-103 wants x
//! pointing away from the cable side). Hence, for every `q`:
//!
//! ```text
//! T_base_link_tool0(q) = Rz(pi) · ur::fk(p, q)
//! ```
//!
//! so a target given in `base_link` must be pre-multiplied by
//! `Rz(pi)` (its own inverse) before calling [`ik`]. The unit tests check this
//! relation against the UR5e URDF chain to 1e-9.
//!
//! # Why the closed form works
//!
//! UR arms have no spherical wrist, but joints 2, 3 and 4 are parallel (their
//! axes are all `z1`). Everything that moves along `z1` is therefore fixed by
//! joint 1 alone, which decouples the problem:
//!
//! 1. **q1** – the point `p05 = p - d6·z6` (origin of frame 5) has a constant
//!    component `d4` along `z1 = (sin q1, -cos q1, 0)`. This is a
//!    line-tangent-to-circle problem with two solutions ("shoulder left /
//!    right"); none if `p05` lies inside the cylinder of radius `d4` around
//!    axis 1.
//! 2. **q5, q6** – expressed in frame 6, the axis `z1` reads
//!    `(cos q6·sin q5, -sin q6·sin q5, cos q5)`. Its z component gives q5 (two
//!    signs: "wrist up / down") and its x/y components give q6. When
//!    `sin q5 ≈ 0` the axes of joints 4 and 6 coincide, only `q4 + q6` is
//!    determined, and q6 is set to 0 (a single solution is emitted for that
//!    shoulder branch instead of two identical ones).
//! 3. **q2, q3, q4** – with q1, q5, q6 known, `T14 = A1⁻¹ · T · A6⁻¹ · A5⁻¹`
//!    is a planar 2R chain (`a2`, `a3`) followed by a rotation about `z1`:
//!    the law of cosines gives q3 ("elbow up / down"), then q2, and the
//!    remaining angle of `T14` about `z1` gives `q2 + q3 + q4`.
//!
//! That is 2 × 2 × 2 = 8 branches at most. Branches whose planar distance is
//! out of reach are dropped silently; a target that is out of reach yields an
//! empty `Vec` (never NaN, never a panic).

use crate::math::wrap_pi;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::FRAC_PI_2;

/// DH lengths of a UR arm, in metres, as on the UR parameter sheet
/// (`a2`, `a3` are negative on all UR models).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UrParams {
    pub d1: f64,
    pub a2: f64,
    pub a3: f64,
    pub d4: f64,
    pub d5: f64,
    pub d6: f64,
}

impl UrParams {
    pub const UR3: Self = Self {
        d1: 0.1519,
        a2: -0.24365,
        a3: -0.21325,
        d4: 0.11235,
        d5: 0.08535,
        d6: 0.0819,
    };
    pub const UR5: Self = Self {
        d1: 0.089159,
        a2: -0.425,
        a3: -0.39225,
        d4: 0.10915,
        d5: 0.09465,
        d6: 0.0823,
    };
    pub const UR10: Self = Self {
        d1: 0.1273,
        a2: -0.612,
        a3: -0.5723,
        d4: 0.163941,
        d5: 0.1157,
        d6: 0.0922,
    };
    pub const UR3E: Self = Self {
        d1: 0.15185,
        a2: -0.24355,
        a3: -0.2132,
        d4: 0.13105,
        d5: 0.08535,
        d6: 0.0921,
    };
    pub const UR5E: Self = Self {
        d1: 0.1625,
        a2: -0.425,
        a3: -0.3922,
        d4: 0.1333,
        d5: 0.0997,
        d6: 0.0996,
    };
    pub const UR10E: Self = Self {
        d1: 0.1807,
        a2: -0.6127,
        a3: -0.57155,
        d4: 0.17415,
        d5: 0.11985,
        d6: 0.11655,
    };
    pub const UR16E: Self = Self {
        d1: 0.1807,
        a2: -0.4784,
        a3: -0.36,
        d4: 0.17415,
        d5: 0.11985,
        d6: 0.11655,
    };

    /// `(name, params)` for every preset: "ur3", "ur5", "ur10", "ur3e",
    /// "ur5e", "ur10e", "ur16e".
    pub fn presets() -> &'static [(&'static str, UrParams)] {
        static PRESETS: [(&str, UrParams); 7] = [
            ("ur3", UrParams::UR3),
            ("ur5", UrParams::UR5),
            ("ur10", UrParams::UR10),
            ("ur3e", UrParams::UR3E),
            ("ur5e", UrParams::UR5E),
            ("ur10e", UrParams::UR10E),
            ("ur16e", UrParams::UR16E),
        ];
        &PRESETS
    }
}

/// DH twist angles `alpha_i`, common to every UR model.
const ALPHA: [f64; 6] = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];

/// How far (dimensionless for cosines, m² for the shoulder test) a target may
/// lie beyond the reachable boundary and still be clamped onto it. Covers
/// rounding only: the resulting pose error is far below a nanometre.
const REACH_TOL: f64 = 1e-10;

/// Below this `|sin q5|` the wrist is treated as singular and q6 is fixed
/// to 0. The orientation error this introduces is of the same order (rad).
const WRIST_SING_TOL: f64 = 1e-10;

/// One standard DH transform `Rz(theta) · Tz(d) · Tx(a) · Rx(alpha)`.
fn dh(theta: f64, d: f64, a: f64, alpha: f64) -> Isometry3<f64> {
    let (s, c) = theta.sin_cos();
    Isometry3::from_parts(
        Translation3::new(a * c, a * s, d),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha),
    )
}

/// Forward kinematics: DH base frame -> DH frame 6 (flange, = URDF `tool0`).
///
/// Standard DH with alpha = [pi/2, 0, 0, pi/2, -pi/2, 0],
/// a = [0, a2, a3, 0, 0, 0], d = [d1, 0, 0, d4, d5, d6], theta = q.
/// The URDF `base_link -> tool0` transform is `Rz(pi) · fk(p, q)`.
pub fn fk(p: &UrParams, q: &[f64; 6]) -> Isometry3<f64> {
    let a = [0.0, p.a2, p.a3, 0.0, 0.0, 0.0];
    let d = [p.d1, 0.0, 0.0, p.d4, p.d5, p.d6];
    (0..6).fold(Isometry3::identity(), |t, i| {
        t * dh(q[i], d[i], a[i], ALPHA[i])
    })
}

/// Every IK branch (up to 8) reaching `target` (DH base -> DH flange), each
/// joint wrapped to `(-pi, pi]`.
///
/// Branch order: shoulder (2) × wrist (2) × elbow (2). At a singular wrist
/// (`sin q5 ≈ 0`) q6 is set to 0 and one wrist solution is returned per
/// shoulder branch; at an exact elbow singularity the two elbow branches
/// coincide and both are returned. Unreachable or non-finite targets give an
/// empty `Vec`.
pub fn ik(p: &UrParams, target: &Isometry3<f64>) -> Vec<[f64; 6]> {
    let mut out = Vec::with_capacity(8);
    let rot = target.rotation.to_rotation_matrix();
    let m = rot.matrix();
    let x6 = m.column(0);
    let y6 = m.column(1);
    let z6 = m.column(2);
    let pos = target.translation.vector;

    // Step 1: q1 from the origin of frame 5, whose offset along z1 is d4.
    let p05 = pos - z6 * p.d6;
    let n2 = p05.x * p05.x + p05.y * p05.y - p.d4 * p.d4;
    // A NaN target (or parameter) ends here too.
    if n2.is_nan() || n2 <= -REACH_TOL {
        return out;
    }
    let n = n2.max(0.0).sqrt();
    let phi = p05.y.atan2(p05.x);

    for shoulder in [1.0, -1.0] {
        let q1 = phi + p.d4.atan2(shoulder * n);
        let (s1, c1) = q1.sin_cos();
        // Components of z1 = (s1, -c1, 0) in the flange frame.
        let zx = x6[0] * s1 - x6[1] * c1; // cos q6 · sin q5
        let zy = y6[0] * s1 - y6[1] * c1; // -sin q6 · sin q5
        let zz = z6[0] * s1 - z6[1] * c1; // cos q5
        let s5 = zx.hypot(zy);

        // Step 2: wrist branches (q5, q6).
        let mut wrists = [(0.0, 0.0); 2];
        let n_wrists = if s5 < WRIST_SING_TOL {
            // Joints 4 and 6 are aligned: choose q6 = 0, so zx = sin q5.
            wrists[0] = (zx.atan2(zz), 0.0);
            1
        } else {
            for (w, sign) in wrists.iter_mut().zip([1.0, -1.0]) {
                *w = ((sign * s5).atan2(zz), (-sign * zy).atan2(sign * zx));
            }
            2
        };

        for &(q5, q6) in &wrists[..n_wrists] {
            // Step 3: planar 2R (a2, a3) plus a rotation about z1.
            let t14 = dh(q1, p.d1, 0.0, ALPHA[0]).inverse()
                * target
                * dh(q6, p.d6, 0.0, ALPHA[5]).inverse()
                * dh(q5, p.d5, 0.0, ALPHA[4]).inverse();
            let x = t14.translation.vector.x;
            let y = t14.translation.vector.y;
            let c3 = (x * x + y * y - p.a2 * p.a2 - p.a3 * p.a3) / (2.0 * p.a2 * p.a3);
            if c3.is_nan() || c3.abs() > 1.0 + REACH_TOL {
                continue;
            }
            let c3 = c3.clamp(-1.0, 1.0);
            let s3 = (1.0 - c3 * c3).sqrt();
            let r14 = t14.rotation.to_rotation_matrix();
            let q234 = r14[(1, 0)].atan2(r14[(0, 0)]);
            for elbow in [1.0, -1.0] {
                let q3 = (elbow * s3).atan2(c3);
                let q2 = y.atan2(x) - (p.a3 * elbow * s3).atan2(p.a2 + p.a3 * c3);
                let q4 = q234 - q2 - q3;
                let sol = [q1, q2, q3, q4, q5, q6].map(wrap_pi);
                if sol.iter().all(|v| v.is_finite()) {
                    out.push(sol);
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;
    use std::f64::consts::{PI, TAU};

    use super::super::test_chain::{chain_fk, check_branches, pose_err, rot, same_mod_2pi, Joint};

    fn fixed(xyz: [f64; 3], rpy: [f64; 3]) -> Joint {
        Joint {
            xyz,
            rpy,
            axis: None,
        }
    }

    fn revolute_z(xyz: [f64; 3], rpy: [f64; 3]) -> Joint {
        Joint {
            xyz,
            rpy,
            axis: Some([0.0, 0.0, 1.0]),
        }
    }

    /// base_link -> tool0 of the ROS-Industrial UR5e description.
    fn ur5e_chain() -> Vec<Joint> {
        vec![
            fixed([0.0; 3], [0.0, 0.0, PI]),
            revolute_z([0.0, 0.0, 0.1625], [0.0; 3]),
            revolute_z([0.0; 3], [FRAC_PI_2, 0.0, 0.0]),
            revolute_z([-0.425, 0.0, 0.0], [0.0; 3]),
            revolute_z([-0.3922, 0.0, 0.1333], [0.0; 3]),
            revolute_z([0.0, -0.0997, 0.0], [FRAC_PI_2, 0.0, 0.0]),
            revolute_z([0.0, 0.0996, 0.0], [FRAC_PI_2, PI, PI]),
            fixed([0.0; 3], [0.0, -FRAC_PI_2, -FRAC_PI_2]),
            fixed([0.0; 3], [FRAC_PI_2, 0.0, FRAC_PI_2]),
        ]
    }

    fn rz_pi() -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::identity(), rot([0.0, 0.0, 1.0], PI))
    }

    fn random_q(rng: &mut Pcg64) -> [f64; 6] {
        std::array::from_fn(|i| {
            let lim = if i == 2 { PI } else { TAU };
            rng.random_range(-lim..lim)
        })
    }

    #[test]
    fn zero_pose_matches_urdf() {
        let q = [0.0; 6];
        let expected = Vector3::new(0.8172, 0.2329, 0.0628);
        let urdf = chain_fk(&ur5e_chain(), &q);
        assert!((urdf.translation.vector - expected).norm() < 1e-9);
        let ours = rz_pi() * fk(&UrParams::UR5E, &q);
        assert!((ours.translation.vector - expected).norm() < 1e-9);
    }

    #[test]
    fn fk_matches_urdf_chain() {
        let chain = ur5e_chain();
        let mut rng = Pcg64::seed_from_u64(1);
        for _ in 0..1000 {
            let q = random_q(&mut rng);
            let (dp, dr) = pose_err(&chain_fk(&chain, &q), &(rz_pi() * fk(&UrParams::UR5E, &q)));
            assert!(dp < 1e-9 && dr < 1e-9, "q={q:?} dp={dp} dr={dr}");
        }
    }

    /// Runs the round trip for one parameter set, returns the number of
    /// skipped (near-singular) samples.
    fn round_trip(p: &UrParams, seed: u64, samples: usize) -> usize {
        let mut rng = Pcg64::seed_from_u64(seed);
        let mut skipped = 0;
        for _ in 0..samples {
            let q = random_q(&mut rng);
            let t = fk(p, &q);
            let p05 = t.translation.vector - t.rotation * Vector3::z() * p.d6;
            let shoulder = (p05.x * p05.x + p05.y * p05.y - p.d4 * p.d4)
                .max(0.0)
                .sqrt();
            if q[4].sin().abs() < 1e-3 || q[2].sin().abs() < 1e-3 || shoulder < 1e-3 {
                skipped += 1;
                continue;
            }
            check_branches(&ik(p, &t), |s| fk(p, s), &t, &q);
        }
        eprintln!("round trip: {samples} samples, {skipped} skipped as near-singular");
        skipped
    }

    #[test]
    fn round_trip_ur5e() {
        let skipped = round_trip(&UrParams::UR5E, 2, 5000);
        assert!(skipped < 50, "skipped {skipped} of 5000");
    }

    #[test]
    fn round_trip_all_presets() {
        assert_eq!(UrParams::presets().len(), 7);
        for (i, (name, p)) in UrParams::presets().iter().enumerate() {
            let skipped = round_trip(p, 100 + i as u64, 5000);
            assert!(skipped < 50, "{name}: skipped {skipped} of 5000");
        }
    }

    #[test]
    fn generic_pose_has_eight_distinct_branches() {
        let q = [0.4, -1.1, 1.3, -0.9, 1.2, 0.3];
        let t = fk(&UrParams::UR5E, &q);
        let sols = ik(&UrParams::UR5E, &t);
        assert_eq!(sols.len(), 8);
        for (i, a) in sols.iter().enumerate() {
            for b in &sols[i + 1..] {
                assert!(!same_mod_2pi(a, b, 1e-6), "{a:?} == {b:?}");
            }
            let (dp, dr) = pose_err(&fk(&UrParams::UR5E, a), &t);
            assert!(dp < 1e-9 && dr < 1e-9);
        }
        // Most random reachable poses of a UR also have all 8 branches.
        let mut rng = Pcg64::seed_from_u64(3);
        let eight = (0..1000)
            .filter(|_| ik(&UrParams::UR5E, &fk(&UrParams::UR5E, &random_q(&mut rng))).len() == 8)
            .count();
        eprintln!("{eight} of 1000 random UR5e poses have 8 branches");
        assert!(eight > 500, "only {eight} of 1000 had 8 branches");
    }

    #[test]
    fn unreachable_targets_give_empty() {
        let p = UrParams::UR5E;
        let far = Isometry3::translation(10.0, 0.0, 0.0);
        assert!(ik(&p, &far).is_empty());
        // Flange pointing down with the wrist centre on axis 1: inside the
        // d4 cylinder, no shoulder solution.
        let down = Isometry3::from_parts(
            Translation3::new(0.0, 0.0, 0.3 + p.d6),
            rot([1.0, 0.0, 0.0], PI),
        );
        assert!(ik(&p, &down).is_empty());
        let nan = Isometry3::translation(f64::NAN, 0.0, 0.0);
        assert!(ik(&p, &nan).is_empty());
    }

    #[test]
    fn singular_wrist_gives_finite_solutions_with_q6_zero() {
        let p = UrParams::UR5E;
        for q in [
            [0.3, -1.0, 1.4, -0.5, 0.0, 0.7],
            [-2.0, -0.6, -1.8, 2.5, PI, -1.2],
        ] {
            let t = fk(&p, &q);
            let sols = ik(&p, &t);
            assert!(!sols.is_empty());
            for s in &sols {
                assert!(s.iter().all(|v| v.is_finite()));
                let (dp, dr) = pose_err(&fk(&p, s), &t);
                assert!(dp < 1e-9 && dr < 1e-9, "sol={s:?} dp={dp} dr={dr}");
            }
            // The shoulder branch of q keeps the wrist singular: q6 = 0
            // there and q4 + q6 absorbs the original q4 + q6.
            let singular: Vec<_> = sols
                .iter()
                .filter(|s| wrap_pi(s[0] - q[0]).abs() < 1e-9 && s[4].sin().abs() < 1e-9)
                .collect();
            assert!(!singular.is_empty());
            assert!(singular.iter().all(|s| s[5] == 0.0));
        }
    }

    #[test]
    fn wrap_range() {
        for x in [-3.0 * PI, -PI, -1e-300, 0.0, PI, 3.0 * PI, 7.0, -7.0] {
            let y = wrap_pi(x);
            assert!(y > -PI && y <= PI, "{x} -> {y}");
            assert!((y - x).rem_euclid(TAU).min(TAU - (y - x).rem_euclid(TAU)) < 1e-12);
        }
        assert_eq!(wrap_pi(-PI), PI);
    }
}
