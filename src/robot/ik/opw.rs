//! Closed-form inverse kinematics for ortho-parallel 6R arms with a spherical
//! wrist ("OPW" arms: ABB IRB, KUKA KR, Fanuc and most other industrial
//! arms), after Brandstötter, Angerer & Hofbaur, *An analytical solution of
//! the inverse kinematics problem of industrial serial manipulators with an
//! ortho-parallel basis and a spherical wrist* (2014).
//!
//! # Model
//!
//! Seven lengths describe the arm in the model's zero pose, which is the
//! arm standing straight up with the tool pointing up (+z):
//!
//! * `c1`: height of joint 2 above the base, `a1`: its forward offset from
//!   axis 1, `b`: its sideways (y) offset;
//! * `c2`: length of the upper arm (joint 2 -> joint 3, along z at zero);
//! * `c3`: forearm length (joint 3 -> wrist centre, along z at zero) and
//!   `a2`: the forearm's perpendicular offset (along x at zero);
//! * `c4`: wrist centre -> tool flange, along the last axis.
//!
//! Axis 1 is z, axes 2 and 3 are y (after joint 1), the wrist is
//! `Rz(θ4)·Ry(θ5)·Rz(θ6)` about a common centre. So, in model angles θ:
//!
//! ```text
//! C = Rz(θ1)·[(a1, b, c1) + Ry(θ2)·(0, 0, c2) + Ry(θ2+θ3)·(a2, 0, c3)]
//! R = Rz(θ1)·Ry(θ2+θ3)·Rz(θ4)·Ry(θ5)·Rz(θ6),   p = C + c4·R·ẑ
//! ```
//!
//! # Joint convention
//!
//! The robot's own joint values `q` (as in its URDF) map to the model angles
//! by
//!
//! ```text
//! θ_i = sign_i · q_i − offset_i        q_i = sign_i · (θ_i + offset_i)
//! ```
//!
//! (signs are ±1). This is the convention of the ROS-Industrial
//! `opw_kinematics` parameter sets, so their `offsets` / `sign_corrections`
//! can be used verbatim. For the ABB IRB 4600 (offset₃ = −π/2) it gives
//! `θ3 = q3 + π/2`: at `q = 0` the ABB forearm is horizontal, while the
//! model's zero pose has it vertical. The unit tests check [`fk`] against the
//! IRB 4600 URDF chain to 1e-9.
//!
//! # Why the closed form works
//!
//! The spherical wrist decouples position from orientation: the wrist centre
//! `C = p − c4·ẑ_tool` depends on θ1..θ3 only.
//!
//! 1. **θ1** – after joint 1 the centre has y coordinate `b`: two solutions,
//!    arm "forward" (centre at `+√(ρ² − b²)` in the rotated x) or "backward"
//!    (at `−√(ρ² − b²)`), where ρ is the centre's distance from axis 1.
//! 2. **θ2, θ3** – a planar 2R problem from joint 2 with links `c2` and
//!    `k = √(a2² + c3²)` (the forearm, bent by `ψ3 = atan2(a2, c3)`): law of
//!    cosines, "elbow up / down".
//! 3. **θ4, θ5, θ6** – ZYZ Euler angles of `(Rz(θ1)·Ry(θ2+θ3))ᵀ·R`, "wrist
//!    flip": `(θ4, θ5, θ6)` and `(θ4+π, −θ5, θ6+π)`. They are extracted
//!    one after the other (θ4, then θ5 from the remainder, then θ6) so that
//!    the decomposition is exact even near `θ5 = 0`. At `sin θ5 ≈ 0` only
//!    `θ4 ± θ6` is defined: q6 is set to 0 and a single wrist solution is
//!    returned.
//!
//! At most 2 × 2 × 2 = 8 branches; arm branches out of reach are dropped,
//! and an unreachable target yields an empty `Vec` (never NaN, no panic).

use crate::math::wrap_pi;
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::FRAC_PI_2;

/// OPW parameters (metres) plus the joint convention
/// `θ_i = signs[i]·q_i − offsets[i]` (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OpwParams {
    pub a1: f64,
    pub a2: f64,
    pub b: f64,
    pub c1: f64,
    pub c2: f64,
    pub c3: f64,
    pub c4: f64,
    pub offsets: [f64; 6],
    /// +1 or -1.
    pub signs: [f64; 6],
}

impl OpwParams {
    /// ABB IRB 4600-60/2.05.
    pub const IRB4600_60_205: Self = Self {
        a1: 0.175,
        a2: -0.175,
        b: 0.0,
        c1: 0.495,
        c2: 0.900,
        c3: 0.960,
        c4: 0.135,
        offsets: [0.0, 0.0, -FRAC_PI_2, 0.0, 0.0, 0.0],
        signs: [1.0; 6],
    };

    /// `(name, params)` for every preset: "irb4600_60_205".
    pub fn presets() -> &'static [(&'static str, OpwParams)] {
        static PRESETS: [(&str, OpwParams); 1] = [("irb4600_60_205", OpwParams::IRB4600_60_205)];
        &PRESETS
    }
}

/// How far (dimensionless for the cosine, m² for the shoulder test) a target
/// may lie beyond the reachable boundary and still be clamped onto it.
/// Covers rounding only.
const REACH_TOL: f64 = 1e-10;

/// Below this `|sin θ5|` the wrist is treated as singular and q6 is fixed
/// to 0. The orientation error this introduces is of the same order (rad).
const WRIST_SING_TOL: f64 = 1e-10;

fn rz(a: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), a)
}

fn ry(a: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::y_axis(), a)
}

/// Forward kinematics: robot base -> tool0 (z of tool0 = approach
/// direction), joint values in the robot's own (URDF) convention.
pub fn fk(p: &OpwParams, q: &[f64; 6]) -> Isometry3<f64> {
    let t: [f64; 6] = std::array::from_fn(|i| p.signs[i] * q[i] - p.offsets[i]);
    let r1 = rz(t[0]);
    let r23 = ry(t[1] + t[2]);
    let centre = r1
        * (Vector3::new(p.a1, p.b, p.c1)
            + ry(t[1]) * Vector3::new(0.0, 0.0, p.c2)
            + r23 * Vector3::new(p.a2, 0.0, p.c3));
    let r = r1 * r23 * rz(t[3]) * ry(t[4]) * rz(t[5]);
    let pos = centre + r * Vector3::new(0.0, 0.0, p.c4);
    Isometry3::from_parts(
        Translation3::from(pos),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// Every IK branch (up to 8) reaching `target` (base -> tool0), joints in
/// the robot's convention, each wrapped to `(-pi, pi]`.
///
/// Branch order: arm forward/backward (2) × elbow (2) × wrist flip (2).
/// At a singular wrist (`sin θ5 ≈ 0`) q6 is set to 0 and one wrist solution
/// is returned per arm branch. Unreachable or non-finite targets give an
/// empty `Vec`.
pub fn ik(p: &OpwParams, target: &Isometry3<f64>) -> Vec<[f64; 6]> {
    let mut out = Vec::with_capacity(8);
    let r_target = target.rotation.to_rotation_matrix();
    let approach = r_target * Vector3::z();
    let c = target.translation.vector - approach * p.c4;

    // Step 1: θ1. In the frame after joint 1 the centre is at (±n, b, c.z).
    let n2 = c.x * c.x + c.y * c.y - p.b * p.b;
    // A NaN target (or parameter) ends here too.
    if n2.is_nan() || n2 <= -REACH_TOL {
        return out;
    }
    let n = n2.max(0.0).sqrt();
    let phi = c.y.atan2(c.x);
    let k = p.a2.hypot(p.c3);
    let psi3 = p.a2.atan2(p.c3);

    for cx in [n, -n] {
        let t1 = phi - p.b.atan2(cx);
        // Step 2: planar 2R from joint 2, angles measured from z towards x.
        let u = cx - p.a1;
        let v = c.z - p.c1;
        let cb = (u * u + v * v - p.c2 * p.c2 - k * k) / (2.0 * p.c2 * k);
        if cb.is_nan() || cb.abs() > 1.0 + REACH_TOL {
            continue;
        }
        let cb = cb.clamp(-1.0, 1.0);
        let sb = (1.0 - cb * cb).sqrt();
        for elbow in [1.0, -1.0] {
            let beta = (elbow * sb).atan2(cb);
            let t2 = u.atan2(v) - (k * elbow * sb).atan2(p.c2 + k * cb);
            let t3 = beta - psi3;
            // Step 3: wrist, ZYZ angles of the remaining rotation.
            let m = (rz(t1) * ry(t2 + t3)).transpose() * r_target;
            for (t4, t5, t6) in wrist(p, &m) {
                let theta = [t1, t2, t3, t4, t5, t6];
                let sol: [f64; 6] =
                    std::array::from_fn(|i| wrap_pi(p.signs[i] * (theta[i] + p.offsets[i])));
                if sol.iter().all(|x| x.is_finite()) {
                    out.push(sol);
                }
            }
        }
    }
    out
}

/// ZYZ decomposition `m = Rz(θ4)·Ry(θ5)·Rz(θ6)`: both flips, or one
/// solution with q6 = 0 at a singular wrist.
fn wrist(p: &OpwParams, m: &Rotation3<f64>) -> impl Iterator<Item = (f64, f64, f64)> {
    let mm = m.matrix();
    let s5 = mm[(0, 2)].hypot(mm[(1, 2)]);
    let mut sols = [(0.0, 0.0, 0.0); 2];
    let count = if s5 < WRIST_SING_TOL {
        // q6 = 0  <=>  θ6 = -offset6 (whatever the sign).
        let t6 = -p.offsets[5];
        let nn = m * rz(-t6); // = Rz(θ4)·Ry(θ5) with θ5 ∈ {0, π}
        let t4 = (-nn[(0, 1)]).atan2(nn[(1, 1)]);
        let rest = rz(-t4) * nn; // = Ry(θ5)
        sols[0] = (t4, rest[(0, 2)].atan2(rest[(2, 2)]), t6);
        1
    } else {
        for (s, flip) in sols.iter_mut().zip([1.0, -1.0]) {
            let t4 = (flip * mm[(1, 2)]).atan2(flip * mm[(0, 2)]);
            let rest = rz(-t4) * m; // = Ry(θ5)·Rz(θ6)
            let t5 = rest[(0, 2)].atan2(rest[(2, 2)]);
            let t6 = rest[(1, 0)].atan2(rest[(1, 1)]);
            *s = (t4, t5, t6);
        }
        2
    };
    sols.into_iter().take(count)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;
    use std::f64::consts::{PI, TAU};

    use super::super::test_chain::{chain_fk, check_branches, pose_err, same_mod_2pi, Joint};

    const X: Option<[f64; 3]> = Some([1.0, 0.0, 0.0]);
    const Y: Option<[f64; 3]> = Some([0.0, 1.0, 0.0]);
    const Z: Option<[f64; 3]> = Some([0.0, 0.0, 1.0]);

    /// base_link -> tool0 of the ABB IRB 4600-60/2.05 URDF.
    fn irb4600_chain() -> Vec<Joint> {
        let j = |xyz, axis| Joint {
            xyz,
            rpy: [0.0; 3],
            axis,
        };
        vec![
            j([0.0, 0.0, 0.495], Z),
            j([0.175, 0.0, 0.0], Y),
            j([0.0, 0.0, 0.900], Y),
            j([0.0, 0.0, 0.175], X),
            j([0.960, 0.0, 0.0], Y),
            j([0.135, 0.0, 0.0], X),
            Joint {
                xyz: [0.0; 3],
                rpy: [0.0, FRAC_PI_2, 0.0],
                axis: None,
            },
        ]
    }

    /// A made-up KUKA-like arm exercising b != 0, negative signs and
    /// offsets on several joints (opw_kinematics-style KR 6 conventions).
    const SKEWED: OpwParams = OpwParams {
        a1: 0.025,
        a2: -0.035,
        b: 0.05,
        c1: 0.4,
        c2: 0.315,
        c3: 0.365,
        c4: 0.08,
        offsets: [0.0, -FRAC_PI_2, 0.0, 0.0, 0.0, PI],
        signs: [-1.0, 1.0, 1.0, -1.0, 1.0, -1.0],
    };

    fn random_q(rng: &mut Pcg64) -> [f64; 6] {
        std::array::from_fn(|i| {
            let lim = if i < 3 { PI } else { TAU };
            rng.random_range(-lim..lim)
        })
    }

    /// Same arm joints (1-3) modulo 2π.
    fn same_mod_2pi_3(a: &[f64; 6], b: &[f64; 6]) -> bool {
        (0..3).all(|i| wrap_pi(a[i] - b[i]).abs() < 1e-9)
    }

    #[test]
    fn zero_pose_matches_urdf() {
        let expected = Vector3::new(1.270, 0.0, 1.570);
        let urdf = chain_fk(&irb4600_chain(), &[0.0; 6]);
        assert!((urdf.translation.vector - expected).norm() < 1e-9);
        let ours = fk(&OpwParams::IRB4600_60_205, &[0.0; 6]);
        assert!((ours.translation.vector - expected).norm() < 1e-9);
        // tool0 approaches along +x at the zero pose.
        assert!((ours.rotation * Vector3::z() - Vector3::x()).norm() < 1e-12);
    }

    #[test]
    fn fk_matches_urdf_chain() {
        let chain = irb4600_chain();
        let mut rng = Pcg64::seed_from_u64(11);
        for _ in 0..1000 {
            let q = random_q(&mut rng);
            let (dp, dr) = pose_err(&chain_fk(&chain, &q), &fk(&OpwParams::IRB4600_60_205, &q));
            assert!(dp < 1e-9 && dr < 1e-9, "q={q:?} dp={dp} dr={dr}");
        }
    }

    /// Round trip for one parameter set; returns the number of skipped
    /// near-singular samples.
    fn round_trip(p: &OpwParams, seed: u64, samples: usize) -> usize {
        let mut rng = Pcg64::seed_from_u64(seed);
        let mut skipped = 0;
        for _ in 0..samples {
            let q = random_q(&mut rng);
            let t = fk(p, &q);
            let theta: [f64; 6] = std::array::from_fn(|i| p.signs[i] * q[i] - p.offsets[i]);
            let centre = t.translation.vector - t.rotation * Vector3::z() * p.c4;
            let shoulder = (centre.x.powi(2) + centre.y.powi(2) - p.b * p.b)
                .max(0.0)
                .sqrt();
            let elbow = (theta[2] + p.a2.atan2(p.c3)).sin();
            if theta[4].sin().abs() < 1e-3 || elbow.abs() < 1e-3 || shoulder < 1e-3 {
                skipped += 1;
                continue;
            }
            check_branches(&ik(p, &t), |s| fk(p, s), &t, &q);
        }
        eprintln!("round trip: {samples} samples, {skipped} skipped as near-singular");
        skipped
    }

    #[test]
    fn round_trip_irb4600() {
        let skipped = round_trip(&OpwParams::IRB4600_60_205, 12, 5000);
        assert!(skipped < 50, "skipped {skipped} of 5000");
    }

    #[test]
    fn round_trip_signs_offsets_and_lateral_offset() {
        let skipped = round_trip(&SKEWED, 13, 5000);
        assert!(skipped < 50, "skipped {skipped} of 5000");
    }

    #[test]
    fn presets_round_trip() {
        assert_eq!(OpwParams::presets()[0].0, "irb4600_60_205");
        for (i, (name, p)) in OpwParams::presets().iter().enumerate() {
            let skipped = round_trip(p, 200 + i as u64, 1000);
            assert!(skipped < 10, "{name}: skipped {skipped}");
        }
    }

    #[test]
    fn generic_pose_has_eight_distinct_branches() {
        for p in [OpwParams::IRB4600_60_205, SKEWED] {
            let q = [0.3, -0.3, 1.0, 0.6, 0.7, 0.8];
            let t = fk(&p, &q);
            let sols = ik(&p, &t);
            assert_eq!(sols.len(), 8);
            for (i, a) in sols.iter().enumerate() {
                for b in &sols[i + 1..] {
                    assert!(!same_mod_2pi(a, b, 1e-6), "{a:?} == {b:?}");
                }
                let (dp, dr) = pose_err(&fk(&p, a), &t);
                assert!(dp < 1e-9 && dr < 1e-9);
            }
        }
    }

    #[test]
    fn unreachable_targets_give_empty() {
        let p = OpwParams::IRB4600_60_205;
        assert!(ik(&p, &Isometry3::translation(10.0, 0.0, 0.0)).is_empty());
        assert!(ik(&p, &Isometry3::translation(0.0, 0.0, -10.0)).is_empty());
        assert!(ik(&p, &Isometry3::translation(f64::NAN, 0.0, 0.0)).is_empty());
        // With b != 0 a wrist centre on axis 1 is unreachable.
        let on_axis = Isometry3::translation(0.0, 0.0, 0.8 + SKEWED.c4);
        assert!(ik(&SKEWED, &on_axis).is_empty());
    }

    #[test]
    fn singular_wrist_gives_finite_solutions_with_q6_zero() {
        for p in [OpwParams::IRB4600_60_205, SKEWED] {
            // θ5 = sign5·q5 − offset5 = 0 (and = π for the second pose).
            let q5_zero = p.offsets[4] * p.signs[4];
            let q5_pi = (PI + p.offsets[4]) * p.signs[4];
            for q in [
                [0.3, 0.4, -0.5, 0.6, q5_zero, 0.8],
                [-1.3, -0.2, 0.9, -2.0, q5_pi, 1.7],
            ] {
                let t = fk(&p, &q);
                let sols = ik(&p, &t);
                assert!(!sols.is_empty() && sols.len() <= 8);
                for s in &sols {
                    assert!(s.iter().all(|v| v.is_finite()));
                    let (dp, dr) = pose_err(&fk(&p, s), &t);
                    assert!(dp < 1e-9 && dr < 1e-9, "sol={s:?} dp={dp} dr={dr}");
                }
                // The arm branch of q keeps the wrist singular: exactly one
                // wrist solution there, with q6 = 0.
                let singular: Vec<_> = sols.iter().filter(|s| same_mod_2pi_3(s, &q)).collect();
                assert_eq!(singular.len(), 1, "{sols:?}");
                let t5 = p.signs[4] * singular[0][4] - p.offsets[4];
                assert!(t5.sin().abs() < 1e-9);
                assert_eq!(singular[0][5], 0.0);
            }
        }
    }
}
