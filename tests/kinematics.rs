//! Forward and inverse kinematics of the bundled robots against the reference numbers of
//! robots.md, and IK round trips (numeric and closed form, every branch).

mod common;

use nalgebra::{UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use tapom::math::pose_error;
use tapom::robot::ik::{numeric, ur, SolverKind};
use tapom::robot::{IkSolver, Robot};

fn ur5e() -> Robot {
    Robot::from_urdf(&common::root().join("assets/robots/ur5e.urdf"), "tool0").expect("ur5e loads")
}

fn irb4600() -> Robot {
    Robot::from_urdf(
        &common::root().join("assets/robots/abb_irb4600_60_205.urdf"),
        "tool0",
    )
    .expect("irb4600 loads")
}

fn random_q(robot: &Robot, rng: &mut impl Rng) -> Vec<f64> {
    robot
        .limits()
        .iter()
        .map(|&(lo, hi)| rng.random_range(lo.max(-3.1)..=hi.min(3.1)))
        .collect()
}

#[test]
fn ur5e_zero_pose_matches_reference() {
    let r = ur5e();
    assert_eq!(r.dof(), 6);
    assert_eq!(
        r.joint_names(),
        [
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint"
        ]
    );
    let t = r.fk_tip(&[0.0; 6]).translation.vector;
    assert!(
        (t - Vector3::new(0.8172, 0.2329, 0.0628)).norm() < 1e-6,
        "tool0 at {t:?}"
    );
}

#[test]
fn ur5e_fk_is_rz_pi_times_dh() {
    let r = ur5e();
    let rz = nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::identity(),
        UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::PI),
    );
    let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
    for _ in 0..1000 {
        let q = random_q(&r, &mut rng);
        let dh = rz * ur::fk(&ur::UrParams::UR5E, &[q[0], q[1], q[2], q[3], q[4], q[5]]);
        let (dp, dr) = pose_error(&dh, &r.fk_tip(&q));
        assert!(dp < 1e-6 && dr < 1e-6, "q {q:?}: {dp} m, {dr} rad");
    }
}

#[test]
fn irb4600_zero_pose_matches_reference() {
    let r = irb4600();
    let t = r.fk_tip(&[0.0; 6]).translation.vector;
    assert!(
        (t - Vector3::new(1.270, 0.0, 1.570)).norm() < 1e-6,
        "tool0 at {t:?}"
    );
    // tool0 z (approach) points along the base x axis at q = 0
    let z = r.fk_tip(&[0.0; 6]).rotation * Vector3::z();
    assert!((z - Vector3::x()).norm() < 1e-9);
}

#[test]
fn auto_ik_picks_the_closed_form_models() {
    let s = IkSolver::new(&ur5e(), "auto").unwrap();
    assert!(
        matches!(s.kind, SolverKind::Analytic { preset: "ur5e", .. }),
        "{}",
        s.name()
    );
    let s = IkSolver::new(&irb4600(), "auto").unwrap();
    assert!(
        matches!(
            s.kind,
            SolverKind::Analytic {
                preset: "irb4600_60_205",
                ..
            }
        ),
        "{}",
        s.name()
    );
    // a preset that does not fit is refused
    let e = IkSolver::new(&ur5e(), "ur10").unwrap_err();
    assert!(e.contains("do not match"), "{e}");
    assert!(IkSolver::new(&ur5e(), "kuka")
        .unwrap_err()
        .contains("unknown IK solver"));
}

/// FK(IK(FK(q))) == FK(q) for every branch, and one branch is q itself.
fn closed_form_round_trip(robot: Robot, n: usize, seed: u64) {
    let solver = IkSolver::new(&robot, "auto").unwrap();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let (mut found_self, mut total_branches) = (0, 0);
    for _ in 0..n {
        let q = random_q(&robot, &mut rng);
        let target = robot.fk_tip(&q);
        let sols = solver.solve(&robot, &target, Some(&q), &mut rng);
        assert!(!sols.is_empty(), "no IK for reachable q {q:?}");
        total_branches += sols.len();
        for s in &sols {
            let (dp, dr) = pose_error(&robot.fk_tip(s), &target);
            assert!(
                dp < 1e-6 && dr < 1e-6,
                "branch {s:?} of q {q:?}: {dp} m {dr} rad"
            );
            for (i, (v, (lo, hi))) in s.iter().zip(robot.limits()).enumerate() {
                assert!(*v >= lo && *v <= hi, "joint {i} = {v} outside [{lo}, {hi}]");
            }
        }
        if sols
            .iter()
            .any(|s| s.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-6))
        {
            found_self += 1;
        }
    }
    // near-singular samples may return q only up to the wrist's free angle
    assert!(
        found_self as f64 >= 0.99 * n as f64,
        "q itself among the branches in only {found_self}/{n}"
    );
    assert!(
        total_branches as f64 / n as f64 > 3.0,
        "few branches: {total_branches} for {n}"
    );
}

#[test]
fn ur5e_closed_form_round_trip() {
    closed_form_round_trip(ur5e(), 3000, 2);
}

#[test]
fn irb4600_closed_form_round_trip() {
    closed_form_round_trip(irb4600(), 3000, 3);
}

fn numeric_round_trip(robot: Robot, n: usize, seed: u64) {
    let solver = IkSolver::new(&robot, "numeric").unwrap();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut solved = 0;
    for _ in 0..n {
        let q = random_q(&robot, &mut rng);
        let target = robot.fk_tip(&q);
        let sols = solver.solve(&robot, &target, None, &mut rng);
        if let Some(s) = sols.first() {
            solved += 1;
            let (dp, dr) = pose_error(&robot.fk_tip(s), &target);
            assert!(
                dp < 1e-6 && dr < 1e-6,
                "numeric IK {s:?} for {q:?}: {dp} m {dr} rad"
            );
        }
    }
    assert!(
        solved as f64 >= 0.98 * n as f64,
        "numeric IK solved {solved}/{n}"
    );
}

#[test]
fn ur5e_numeric_round_trip() {
    numeric_round_trip(ur5e(), 2000, 4);
}

#[test]
fn irb4600_numeric_round_trip() {
    numeric_round_trip(irb4600(), 2000, 5);
}

#[test]
fn numeric_ik_respects_limits_and_seed() {
    let robot = ur5e();
    let target = robot.fk_tip(&[0.3, -1.2, 1.0, -1.4, -1.5, 0.2]);
    let solver = IkSolver::new(&robot, "numeric").unwrap();
    let a = solver.solve(
        &robot,
        &target,
        None,
        &mut rand_pcg::Pcg64::seed_from_u64(9),
    );
    let b = solver.solve(
        &robot,
        &target,
        None,
        &mut rand_pcg::Pcg64::seed_from_u64(9),
    );
    assert_eq!(a, b, "same seed, same solutions");
    // every solution reaches the target within the joint limits
    assert!(!a.is_empty());
    let limits = robot.limits();
    for q in &a {
        for (j, (&v, &(lo, hi))) in q.iter().zip(&limits).enumerate() {
            assert!(lo <= v && v <= hi, "joint {j}: {v} outside [{lo}, {hi}]");
        }
        let (dp, dr) = pose_error(&robot.fk_tip(q), &target);
        assert!(dp < 1e-6 && dr < 1e-6, "{dp} {dr}");
    }
    // from a seed next to the answer, one descent lands on it
    let near = [0.31, -1.21, 1.01, -1.41, -1.49, 0.21];
    let s = numeric::solve_from(&robot, &target, &near, &numeric::NumericParams::default())
        .expect("converges");
    let (dp, dr) = pose_error(&robot.fk_tip(&s), &target);
    assert!(dp < 1e-9 && dr < 1e-9);
    assert!(s
        .iter()
        .zip(&limits)
        .all(|(&v, &(lo, hi))| lo <= v && v <= hi));
    // an unreachable target gives nothing
    let far = nalgebra::Isometry3::translation(5.0, 0.0, 0.0);
    assert!(solver
        .solve(&robot, &far, None, &mut rand_pcg::Pcg64::seed_from_u64(1))
        .is_empty());
}
