//! The fast checker against the parry reference on every bundled scene: the same valid /
//! invalid answer on uniform states and on states near contact, and certified edges that
//! the dense re-check never refuses. The benchmark (`cargo bench --bench collision`) runs
//! the same comparisons over a million states and a million edges; this is the CI-sized
//! run.

mod common;

use tapom::collision::samples::{near_contact_states, random_states, short_edges};
use tapom::collision::{MotionCheck, StateStatus};
use tapom::trajectory::dense_check;
use tapom::Scene;

fn bundled() -> Vec<Scene> {
    tapom::scene::scene_files(&common::root().join("scenes"))
        .into_iter()
        .map(|p| Scene::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display())))
        .collect()
}

#[test]
fn fast_and_reference_agree_on_every_state() {
    for scene in bundled() {
        let c = scene.checker();
        let reference = c.reference();
        let mut states = random_states(&c, 3000, 1);
        let near = near_contact_states(&c, 3000, 2);
        assert!(
            near.len() > 1000,
            "{}: {} near-contact states",
            scene.name,
            near.len()
        );
        let near_free = near.iter().filter(|q| reference.is_valid(q)).count();
        states.extend(near);
        let mut invalid = 0;
        let mut parry_wrong = 0;
        let mut ties = 0;
        let mut micro_ties = 0;
        for q in &states {
            let (fast, slow) = (c.check_state(q), reference.check_state(q));
            assert_eq!(c.is_valid(q), fast.is_valid());
            invalid += !slow.is_valid() as usize;
            if fast.is_valid() == slow.is_valid() {
                continue;
            }
            // Where the two disagree, parry is wrong: its GJK stops within 0.1 % on rounded
            // shapes (capsules, cylinders), so near contact its intersection test (and its
            // distance) can be off by a fraction of a millimetre; the fast checker's
            // kernels are closed-form there. Each disagreement is settled by an independent
            // f64 computation (dense sampling with its error bound) on the same poses.
            let StateStatus::Collision { a, b } = (if fast.is_valid() { &slow } else { &fast })
            else {
                panic!("{}: q = {q:?}: fast {fast}, reference {slow}", scene.name)
            };
            let (lower, upper) = common::independent_distance(&c, q, a, b)
                .unwrap_or_else(|| panic!("{}: q = {q:?}: fast {fast}, reference {slow}: no independent check for this pair", scene.name));
            let proven = if fast.is_valid() {
                lower > 0.0 && lower < 5e-3
            } else {
                upper < 0.0
            };
            // a tie: within 50 micrometres of contact, where the branch and bound cannot
            // settle a flat contact (a box face or a bar along a cylinder) in its budget, and
            // where the fast checker's f32 kinematics (a micrometre from the reference's f64
            // ones) can land on the other side
            let tie = lower > -5e-5 && upper < 5e-5;
            assert!(proven || tie, "{}: q = {q:?}: fast {fast}, reference {slow}, independent distance in [{lower}, {upper}]", scene.name);
            // within two micrometres of contact: below the precision of the f32 kinematics
            // (and of the independent search's bound), so either answer is right. The fast
            // checker decides there with its kernels in f64, parry with its GJK, and they
            // fall on different sides about as often as not
            let below_kinematics = lower > -2e-6 && upper < 2e-6;
            if tie && !proven {
                if below_kinematics {
                    micro_ties += 1;
                } else {
                    ties += 1;
                }
            }
            parry_wrong += 1;
        }
        println!("{}: {} states, {invalid} invalid, {near_free} near-contact free; {parry_wrong} where parry is off near contact ({ties} within 50 um, {micro_ties} more within 2 um)", scene.name, states.len());
        assert!(ties * 200 < states.len(), "{}: {ties} ties", scene.name);
        assert!(
            micro_ties * 100 < states.len(),
            "{}: {micro_ties} ties within 2 um",
            scene.name
        );
        // both kinds occur, so agreement is not trivial
        if !scene.parts.is_empty() {
            assert!(invalid > 0 && invalid < states.len(), "{}", scene.name);
        }
    }
}

/// Asserts that the dense re-check at 1e-4 rad finds no invalid state on the certified edge
/// a -> b.
fn assert_dense_free(scene: &Scene, c: &tapom::collision::Checker, a: &[f64], b: &[f64]) {
    let r = dense_check(c, &[a.to_vec(), b.to_vec()], 1e-4);
    assert!(
        r.valid,
        "{}: certified edge {a:?} -> {b:?} fails at {:?}",
        scene.name, r.first_invalid
    );
}

#[test]
fn certified_edges_pass_the_dense_recheck() {
    for scene in bundled() {
        let c = scene.checker();
        let edges = short_edges(&c, 150, 0.1, 3);
        let mut accepted = 0;
        for (a, b) in &edges {
            if c.motion_valid(a, b, MotionCheck::CERTIFIED) {
                accepted += 1;
                assert_dense_free(&scene, &c, a, b);
            }
        }
        println!(
            "{}: {accepted} of {} certified edges re-checked densely",
            scene.name,
            edges.len()
        );
        assert!(accepted > 0, "{}", scene.name);
    }
}

/// The cause of the one re-check failure in BENCHMARKS.md. The dense re-check used parry's
/// intersection test, and on rounded shapes parry's GJK stops early: near contact it
/// reports contact for shapes that are apart (and its distance can be millimetres too
/// large). This edge of `window` (found by a seeded search near the state where parry's
/// distance was furthest off) passes the upper arm 20 micrometres from the frame's bottom
/// bar; the old certified check accepted it and the old re-check refused it. The fast
/// checker's closed-form capsule-box kernel is exact there, so its certified check and its
/// re-check agree.
#[test]
fn parry_reports_contact_where_there_is_none_and_the_fast_checks_agree() {
    use tapom::collision::Who;
    let scene = Scene::load(common::scene_path("window.toml")).unwrap();
    let c = scene.checker();
    let a = [
        3.2300988144729397,
        -2.9490692807070045,
        2.157747729424884,
        -2.632356649081615,
        -0.6135283041098697,
        -2.1716848418444217,
    ];
    let b = [
        3.295313404572203,
        -2.8859478321594896,
        2.2027713458492832,
        -2.594699614436145,
        -0.5843418603032716,
        -2.204083371879062,
    ];
    let (arm, bar) = (
        Who::Link("upper_arm_link".into()),
        Who::Obstacle("frame/bottom".into()),
    );
    let reference = c.reference();
    assert!(reference.is_valid(&a) && reference.is_valid(&b));
    // the old re-check (parry's intersection test) refuses a state of the edge
    let n = 4000;
    let at = |s: f64| -> Vec<f64> { a.iter().zip(&b).map(|(x, y)| x + (y - x) * s).collect() };
    let refused = (0..=n)
        .map(|k| k as f64 / n as f64)
        .find(|&s| !reference.is_valid(&at(s)));
    let s = refused.expect("parry refuses a state of this edge");
    // that state is free, proven in f64 (and parry's own distance query says so too)
    let (lower, upper) = common::independent_distance(&c, &at(s), &arm, &bar).unwrap();
    assert!(lower > 0.0, "distance in [{lower}, {upper}]");
    assert!(reference.distance_between(&at(s), &arm, &bar).unwrap() > 0.0);
    assert!(c.is_valid(&at(s)));
    // the fast checks agree with each other on the whole edge
    let certified = c.motion_valid(&a, &b, MotionCheck::CERTIFIED);
    let dense = dense_check(&c, &[a.to_vec(), b.to_vec()], 1e-4).valid;
    assert!(dense, "the exact re-check accepts the edge");
    assert!(certified, "the certified check accepts it too");
    println!(
        "refused by parry at s = {s}: distance in [{lower}, {upper}]; fast certified {certified}"
    );
}

/// Self pairs pruned at load never collide: no sampled configuration within the limits puts
/// them in contact (the reference checker, on the unpruned model, says so), and the proof
/// does drop pairs on both robots (the object is held clear of the UR's two last wrist
/// links, the ABB's joint limits keep its forearm and wrist off its upper arm). The bundled ABB ignore file
/// (`tapom robot`'s) already disables those two link pairs, so `bt` is loaded here with a
/// shorter, hand-written list that leaves them to the proof.
#[test]
fn pruned_self_pairs_never_collide() {
    use tapom::collision::Who;
    let abb = common::root().join("assets/robots/abb_irb4600_60_205.urdf");
    let bt = std::fs::read_to_string(common::scene_path("bt.toml"))
        .unwrap()
        .replace(
            "urdf = \"../assets/robots/abb_irb4600_60_205.urdf\"",
            &format!(
                "urdf = \"{}\"\nignore_file = \"hand.ignore.toml\"",
                common::path_str(&abb)
            ),
        );
    let hand = r#"pairs = [
    ["base_link", "link_1"], ["base_link", "link_2"], ["link_1", "link_2"],
    ["link_1", "link_3"], ["link_2", "link_3"], ["link_3", "link_4"], ["link_3", "link_5"],
    ["link_3", "link_6"], ["link_4", "link_5"], ["link_4", "link_6"], ["link_5", "link_6"],
]
"#;
    let dir = common::temp_files(&[("bt.toml", &bt), ("hand.ignore.toml", hand)]);
    for (path, expect) in [
        (
            common::scene_path("window.toml"),
            vec![("wrist_1_link", "object"), ("wrist_2_link", "object")],
        ),
        (
            dir.path().join("bt.toml"),
            vec![
                ("link_2", "link_4"),
                ("link_2", "link_5"),
                ("link_2", "link_6"),
                ("link_5", "object"),
            ],
        ),
    ] {
        let name = path.display().to_string();
        let scene = Scene::load(&path).unwrap();
        let c = scene.checker();
        let pruned: Vec<(String, String)> = c
            .compiled
            .pruned
            .iter()
            .map(|&(a, b)| {
                (
                    c.model.bodies[a].name.clone(),
                    c.model.bodies[b].name.clone(),
                )
            })
            .collect();
        let want: Vec<(String, String)> = expect
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect();
        assert_eq!(pruned, want, "{name}");
        let who = |n: &str| {
            if n == "object" {
                Who::Object
            } else {
                Who::Link(n.into())
            }
        };
        let reference = c.reference();
        for q in random_states(&c, 20_000, 9) {
            for (a, b) in &pruned {
                let d = reference.distance_between(&q, &who(a), &who(b)).unwrap();
                assert!(d > 0.0, "{name}: {a} and {b} at distance {d} at {q:?}");
            }
        }
    }
}

/// Walks of short certified edges, each from the last accepted end (as RRT-Connect's
/// connect steps are), where the certified check reuses the clearances it kept for that
/// end: every edge it accepts passes the dense re-check at 1e-4 rad (the kept values are
/// lower bounds of the start's clearances, whatever edge they were capped for), and it
/// evaluates fewer states than fresh checks of the same edges.
///
/// A fresh check may decide an edge differently only where one of the two gives up near
/// contact and the other does not: a kept value capped for another edge splits the
/// intervals differently, and the bisection stops after `max_steps` states or within
/// `min_clearance` of contact. That is rare (none of these 1 368 edges when this was
/// written); more than one in a hundred would mean kept values much weaker than fresh
/// ones.
#[test]
fn edges_from_kept_ends_pass_the_dense_recheck_with_fewer_states() {
    use rand::{Rng, SeedableRng};
    use tapom::collision::compiled::forget_kept;
    let (mut edges, mut differ) = (0, 0);
    for scene in bundled() {
        let c = scene.checker();
        let reference = c.reference();
        let limits = c.robot.limits();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        // six walks of twelve steps from free states near contact, each step from the last
        // accepted end
        let starts: Vec<Vec<f64>> = near_contact_states(&c, 40, 5)
            .into_iter()
            .filter(|q| reference.is_valid(q))
            .take(6)
            .collect();
        forget_kept();
        let before = c.counters().states;
        let mut walked = Vec::new();
        for start in starts {
            let mut q = start;
            for _ in 0..12 {
                let next: Vec<f64> = q
                    .iter()
                    .zip(&limits)
                    .map(|(v, &(lo, hi))| (v + rng.random_range(-0.1..0.1)).clamp(lo, hi))
                    .collect();
                let ok = c.motion_valid(&q, &next, MotionCheck::CERTIFIED);
                walked.push((q.clone(), next.clone(), ok));
                if ok {
                    q = next;
                }
            }
        }
        let kept_states = c.counters().states - before;
        // the same edges again, each checked fresh
        let before = c.counters().states;
        for (a, b, ok) in &walked {
            forget_kept();
            if c.motion_valid(a, b, MotionCheck::CERTIFIED) != *ok {
                differ += 1;
                println!("{}: {a:?} -> {b:?} decided differently", scene.name);
            }
        }
        let fresh_states = c.counters().states - before;
        edges += walked.len();
        let accepted = walked.iter().filter(|e| e.2).count();
        assert!(accepted > 0, "{}", scene.name);
        assert!(
            kept_states < fresh_states,
            "{}: {kept_states} states with kept ends, {fresh_states} without",
            scene.name
        );
        for (a, b, _) in walked.iter().filter(|e| e.2) {
            assert_dense_free(&scene, &c, a, b);
        }
        println!(
            "{}: {accepted} of {} edges accepted, {kept_states} states with kept ends against {fresh_states}",
            scene.name,
            walked.len()
        );
    }
    assert!(
        differ * 100 <= edges,
        "{differ} of {edges} edges decided differently"
    );
}
