//! Collision checking with known answers: touching, overlapping and 1 mm apart, self-collision,
//! and the certified edge check against a dense one.

mod common;

use rand::{Rng, SeedableRng};
use tapom::collision::{MotionCheck, StateStatus, Who};
use tapom::trajectory::dense_check;
use tapom::Scene;

fn slider(obstacle_x: f64) -> (tempfile::TempDir, Scene) {
    let dir = common::temp_files(&[
        ("slider.urdf", common::SLIDER_URDF),
        ("s.toml", &common::slider_scene(obstacle_x, 0.0, 0.0)),
    ]);
    let scene = Scene::load(dir.path().join("s.toml")).expect("slider scene loads");
    (dir, scene)
}

#[test]
fn touching_overlapping_and_separated() {
    // cart faces at q +- 0.25, block faces at 0.75 and 1.25
    let (_d, scene) = slider(1.0);
    let c = scene.checker();
    let hit = |q: f64| c.check_state(&[q]);
    assert_eq!(
        hit(0.5),
        StateStatus::Collision {
            a: Who::Link("cart".into()),
            b: Who::Obstacle("wall/block".into())
        },
        "touching counts as contact"
    );
    assert!(!hit(0.501).is_valid(), "1 mm overlap");
    assert!(hit(0.499).is_valid(), "1 mm gap");
    assert!(hit(-1.0).is_valid());
    assert!(!hit(1.0).is_valid(), "fully inside");
    assert!(
        (c.clearance(&[0.499]) - 0.001).abs() < 1e-5,
        "clearance {}",
        c.clearance(&[0.499])
    );
    // out of limits is reported as such
    assert!(matches!(hit(2.5), StateStatus::OutOfLimits { .. }));
    assert!(matches!(hit(f64::NAN), StateStatus::NotFinite { .. }));
}

#[test]
fn edges_through_an_obstacle_are_rejected_by_both_modes() {
    let (_d, scene) = slider(1.0);
    let c = scene.checker();
    // from -1 to 1.9 the cart passes through the block; 0 -> 0.49 stays 1 cm short
    for mode in [
        MotionCheck::Discrete { resolution: 1e-3 },
        MotionCheck::CERTIFIED,
    ] {
        assert!(!c.motion_valid(&[-1.0], &[1.9], mode), "{mode:?}");
        assert!(c.motion_valid(&[0.0], &[0.49], mode), "{mode:?}");
        assert!(
            !c.motion_valid(&[0.0], &[0.5], mode),
            "{mode:?}: ends touching"
        );
    }
    // the block is thinner than a coarse step: a coarse discrete check misses it, certified does not
    let (_d, thin) = {
        let dir = common::temp_files(&[
            ("slider.urdf", common::SLIDER_URDF),
            (
                "s.toml",
                &common::slider_scene(1.0, 0.0, 0.0).replace(
                    "size = [0.5, 0.5, 0.5]\nxyz",
                    "size = [0.01, 0.5, 0.5]\nxyz",
                ),
            ),
        ]);
        let s = Scene::load(dir.path().join("s.toml")).unwrap();
        (dir, s)
    };
    let c = thin.checker();
    // cart (half 0.25) over a 1 cm plate at x = 1: collides for q in [0.745, 1.255]
    // states at 0.7 and 1.4 both miss it
    assert!(
        c.motion_valid(&[0.0], &[1.4], MotionCheck::Discrete { resolution: 0.7 }),
        "coarse steps jump over"
    );
    assert!(!c.motion_valid(&[0.0], &[1.4], MotionCheck::Discrete { resolution: 0.01 }));
    assert!(!c.motion_valid(&[0.0], &[1.4], MotionCheck::CERTIFIED));
}

#[test]
fn self_collision_of_a_folding_arm() {
    let scene_toml = r#"name = "fold"
[robot]
urdf = "folder.urdf"
tip = "l2"
[object]
shape = "cylinder"
radius = 0.01
length = 0.05
grasp = { xyz = [0.45, 0, 0] }
[query]
start = [0, 0]
goal = [0, 0]
"#;
    let dir = common::temp_files(&[("folder.urdf", common::FOLDER_URDF), ("f.toml", scene_toml)]);
    let scene = Scene::load(dir.path().join("f.toml")).unwrap();
    let c = scene.checker();
    // l0 and l2 are not adjacent: only that pair (and the object vs l0, l1) is checked
    assert!(c.check_state(&[0.0, 0.0]).is_valid());
    // fold l1 back (pi - 0.3) and l2 forward again onto l0
    let st = c.check_state(&[2.9, 2.9]);
    assert!(
        matches!(&st, StateStatus::Collision { a: Who::Link(a), b: Who::Link(b) } if a == "l0" && b == "l2"),
        "{st:?}"
    );
    // adjacent links overlapping at their joint are never reported
    assert!(c.check_state(&[0.0, 1.5]).is_valid());
}

#[test]
fn ur5e_self_collision_and_ignore_list() {
    let scene = Scene::load(common::scene_path("window.toml")).unwrap();
    let c = scene.checker();
    let names = |i: usize| c.model.bodies[i].name.clone();
    let pairs: Vec<(String, String)> = c
        .model
        .self_pairs
        .iter()
        .map(|&(a, b)| (names(a), names(b)))
        .collect();
    let has = |a: &str, b: &str| {
        pairs
            .iter()
            .any(|(x, y)| (x == a && y == b) || (x == b && y == a))
    };
    assert!(
        has("upper_arm_link", "wrist_3_link"),
        "wrist_3 vs upper arm stays checked"
    );
    assert!(!has("forearm_link", "upper_arm_link"), "adjacent");
    // ur5e.ignore.toml is `tapom robot`'s: the pair in contact at the default pose goes,
    // the pairs that collide in some sampled configurations stay
    assert!(
        !has("wrist_1_link", "wrist_3_link"),
        "from ur5e.ignore.toml (default pose)"
    );
    for (a, b) in [
        ("shoulder_link", "wrist_2_link"),
        ("shoulder_link", "wrist_1_link"),
        ("base_link_inertia", "wrist_1_link"),
    ] {
        assert!(has(a, b), "{a}-{b} collides in 3-9 % of samples: checked");
    }
    assert!(!has("wrist_3_link", "object"), "the object's own tip group");
    assert!(has("forearm_link", "object"));
    // the elbow folded and the wrist turned back so the tool flange meets the forearm
    let st = c.check_state(&[
        -1.9357,
        -2.7476,
        1.9743,
        2.3442,
        std::f64::consts::FRAC_PI_2,
        -1.9357,
    ]);
    // exactly that pair, and nothing else
    let StateStatus::Collision {
        a: Who::Link(a),
        b: Who::Link(b),
    } = &st
    else {
        panic!("{st:?}");
    };
    let mut pair = [a.as_str(), b.as_str()];
    pair.sort_unstable();
    assert_eq!(pair, ["forearm_link", "wrist_3_link"], "{st:?}");
}

/// Certified edges must never contain a colliding state at 1e-4 rad: 40 accepted edges per
/// scene, each re-checked densely. (Certified is conservative, so it may reject free edges;
/// the rejections are only counted for the failure message.)
#[test]
fn certified_edges_have_no_colliding_state_at_1e4() {
    // the UR5e with the rod, the ABB with a 1 m beam and with a 0.6 m tile, the UR5e with a
    // 0.7 m rebar in a cage: edges around start and goal, where obstacles are close
    for (name, seed) in [("window", 11), ("bt", 12), ("ci", 13), ("ra", 14)] {
        let scene = Scene::load(common::scene_path(&format!("{name}.toml"))).unwrap();
        let c = scene.checker();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        let (mut accepted, mut rejected, mut tried) = (0, 0, 0);
        while accepted < 40 && tried < 4000 {
            tried += 1;
            let centre = if tried % 2 == 0 {
                &scene.start
            } else {
                &scene.goal
            };
            let a: Vec<f64> = centre
                .iter()
                .map(|v| v + rng.random_range(-0.4..0.4))
                .collect();
            if !c.is_valid(&a) {
                continue;
            }
            let b: Vec<f64> = a
                .iter()
                .map(|v| v + rng.random_range(-0.25..0.25))
                .collect();
            if !c.is_valid(&b) {
                continue;
            }
            if c.motion_valid(&a, &b, MotionCheck::CERTIFIED) {
                accepted += 1;
                let report = dense_check(&c, &[a.clone(), b.clone()], 1e-4);
                assert!(
                    report.valid,
                    "{name}: certified edge {a:?} -> {b:?} has an invalid state: {:?}",
                    report.first_invalid
                );
            } else {
                rejected += 1;
            }
        }
        assert!(
            accepted >= 40,
            "{name}: only {accepted} certified edges in {tried} tries ({rejected} rejected)"
        );
    }
}

#[test]
fn counters_count() {
    let (_d, scene) = slider(1.0);
    let c = scene.checker();
    c.reset_counters();
    for i in 0..10 {
        c.is_valid(&[i as f64 * 0.01]);
    }
    assert_eq!(c.counters().states, 10);
    c.motion_valid(&[0.0], &[0.1], MotionCheck::Discrete { resolution: 0.01 });
    let s = c.counters();
    assert_eq!(s.motions, 1);
    assert_eq!(s.states, 20, "10 + 10 states on the edge (end included)");
}

/// The slider's motion between two points as a timed cubic (positions and velocities, 1 s):
/// q(tau) = a + v0 tau + (3d - 2 v0 - v1) tau^2 + (v0 + v1 - 2d) tau^3 with d = b - a.
fn cubic(a: f64, b: f64, v0: f64, v1: f64) -> tapom::trajectory::Trajectory {
    tapom::trajectory::Trajectory {
        joint_names: vec!["slide".into()],
        points: vec![vec![a], vec![b]],
        times: Some(vec![0.0, 1.0]),
        velocities: Some(vec![vec![v0], vec![v1]]),
        accelerations: None,
    }
}

/// The certified re-check of a timed motion follows the curve, not the chord between its
/// points. The block's near face is at 0.75, so the cart touches it at q = 0.5, and the chord
/// 0 -> 0.3 is free. Arriving at 0.3 at -3 rad/s, the cubic first overshoots to 0.678 (at
/// tau = 0.722), through the block: both re-checks refuse it, the certified one at a state in
/// collision. Arriving at -0.5 rad/s, it peaks at 0.336, 16 cm short: both accept it, the
/// certified one in a small fraction of the dense one's states. Past the joint limit (2 m):
/// from 1.5 to 1.9 at -3 rad/s the cubic peaks at 2.26 m, out of limits, with no obstacle
/// anywhere near; both refuse it, and say why.
#[test]
fn the_certified_motion_check_follows_the_curve_between_samples() {
    use tapom::trajectory::{certified_check_motion, dense_check_motion, OnInvalid};
    let (_d, scene) = slider(1.0);
    let c = scene.checker();
    assert!(c.motion_valid(&[0.0], &[0.3], MotionCheck::CERTIFIED));
    let certified = |tr| {
        certified_check_motion(&c, tr, OnInvalid::Stop, None)
            .unwrap()
            .0
    };
    let dense = |tr| {
        dense_check_motion(&c, tr, 1e-4, OnInvalid::Stop, None)
            .unwrap()
            .0
    };

    let through = cubic(0.0, 0.3, 0.0, -3.0);
    let (cr, dr) = (certified(&through), dense(&through));
    assert!(!cr.valid && !dr.valid);
    let bad = cr.first_invalid.unwrap();
    assert_eq!(bad.segment, 0);
    assert!(
        matches!(bad.status, StateStatus::Collision { .. }),
        "{:?}",
        bad.status
    );
    // where the cubic is inside the block: q > 0.5, which the cubic passes for tau in
    // (0.43, 0.96) (roots of 3.9 t^2 - 3.6 t^3 = 0.5)
    assert!(bad.q[0] > 0.5 && bad.s > 0.4 && bad.s < 0.97, "{bad:?}");

    let short = cubic(0.0, 0.3, 0.0, -0.5);
    let (cr, dr) = (certified(&short), dense(&short));
    assert!(cr.valid, "{:?}", cr.first_invalid);
    assert!(dr.valid, "{:?}", dr.first_invalid);
    assert!(
        cr.states_checked * 20 < dr.states_checked,
        "certified {} states, dense {}",
        cr.states_checked,
        dr.states_checked
    );

    let (_d2, far) = slider(-3.0);
    let c = far.checker();
    let over = cubic(1.5, 1.9, 0.0, -3.0);
    let cr = certified_check_motion(&c, &over, OnInvalid::Stop, None)
        .unwrap()
        .0;
    let dr = dense_check_motion(&c, &over, 1e-4, OnInvalid::Stop, None)
        .unwrap()
        .0;
    assert!(!dr.valid);
    let bad = cr.first_invalid.expect("the certified check refuses it");
    assert!(
        matches!(bad.status, StateStatus::OutOfLimits { .. }),
        "{:?}",
        bad.status
    );
    assert!(bad.q[0] > 2.0, "{bad:?}");
    // a straight edge between the same points stays within limits
    assert!(c.motion_valid(&[1.5], &[1.9], MotionCheck::CERTIFIED));
}

/// The certified re-check of a timed motion proves runs of segments as one sweep and splits
/// only runs it cannot prove, and finds the same failing segments as checking each one
/// alone. The cart oscillates, q(t) = 0.3 + 0.25 sin(2 pi t / 1.3) over 6 s in 300 quintic
/// segments, so it enters the block (q > 0.5, at 0.55 at most) on five crests. Every segment
/// whose motion reaches past 0.5 is reported, by both; the runs need fewer states.
#[test]
fn runs_of_segments_find_the_segments_that_fail_alone() {
    use tapom::trajectory::{certified_check_motion_in_runs, OnInvalid, Trajectory};
    let (_d, scene) = slider(1.0);
    let c = scene.checker();
    let n = 300;
    let w = std::f64::consts::TAU / 1.3;
    let t: Vec<f64> = (0..=n).map(|i| 6.0 * i as f64 / n as f64).collect();
    let tr = Trajectory {
        joint_names: vec!["slide".into()],
        points: t.iter().map(|t| vec![0.3 + 0.25 * (w * t).sin()]).collect(),
        times: Some(t.clone()),
        velocities: Some(t.iter().map(|t| vec![0.25 * w * (w * t).cos()]).collect()),
        accelerations: Some(
            t.iter()
                .map(|t| vec![-0.25 * w * w * (w * t).sin()])
                .collect(),
        ),
    };
    // by hand: a segment is in the block when the sine at some instant of it passes
    // (0.5 - 0.3) / 0.25 = 0.8; sampled finely (the quintic is within 1e-7 of the sine)
    let inside: Vec<usize> = (0..n)
        .filter(|&k| {
            (0..=200).any(|i| {
                let tt = t[k] + (t[k + 1] - t[k]) * i as f64 / 200.0;
                0.3 + 0.25 * (w * tt).sin() > 0.5 + 1e-6
            })
        })
        .collect();
    let crests = 1 + inside.windows(2).filter(|p| p[1] != p[0] + 1).count();
    assert_eq!(crests, 5, "{inside:?}");
    let states = |run| {
        let before = c.counters().states;
        let (rep, bad) =
            certified_check_motion_in_runs(&c, &tr, OnInvalid::NextSegment, None, run).unwrap();
        assert!(!rep.valid);
        (bad, c.counters().states - before)
    };
    let (alone, alone_states) = states(1);
    assert_eq!(alone, inside, "each segment alone");
    for run in [4, 32, 300] {
        let (bad, run_states) = states(run);
        assert_eq!(bad, inside, "runs of {run}");
        assert!(
            run_states < alone_states,
            "runs of {run}: {run_states} states, alone {alone_states}"
        );
    }
    // stopping at the first: the same segment, the first crest's first
    let first = |run| {
        certified_check_motion_in_runs(&c, &tr, OnInvalid::Stop, None, run)
            .unwrap()
            .0
            .first_invalid
            .unwrap()
            .segment
    };
    assert_eq!(first(1), inside[0]);
    assert_eq!(first(32), inside[0]);
}
