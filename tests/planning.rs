//! The low level and the baselines on the bundled scenes: every returned path passes the
//! dense re-check, runs are reproducible by seed, and TAPOM's stages do what the paper says
//! (Select keeps the farthest keyframes, merged trees pool their nodes, budgets grow by kappa).

mod common;

use std::collections::HashMap;
use tapom::collision::MotionCheck;
use tapom::events::{Collector, Event, NullObserver};
use tapom::params::PlannerParams;
use tapom::planning::{self, tapom::select, PlanOptions, PlanReport, PlannerKind};
use tapom::trajectory::dense_check;
use tapom::Scene;

fn opts(planner: PlannerKind, seed: u64) -> PlanOptions {
    PlanOptions::new(planner, seed)
}

/// Iteration budgets so runs are reproducible; an overall limit these easy scenes never hit
/// (they solve in about a second).
/// The scene's parameters with the direct probe off, so that TAPOM's own stages (high level,
/// keyframes, passages, connection) are what these tests exercise.
fn params(scene: &Scene) -> PlannerParams {
    let mut p = scene.params.clone();
    p.b_min_iters = 300;
    p.time_limit = 30.0;
    p.direct_probe_iters = 0;
    // the passes alone: these tests are about them (the start -> goal search beside them
    // has tests of its own)
    p.direct_share = 0.0;
    p
}

/// The scene's query on its checker, certified motion checks (what `plan()` builds).
fn problem<'a>(
    scene: &Scene,
    checker: &'a tapom::collision::Checker,
) -> planning::Problem<planning::validity::CheckerSpace<'a>> {
    planning::Problem {
        validity: planning::validity::CheckerSpace {
            checker,
            motion: MotionCheck::CERTIFIED,
        },
        start: scene.start.clone(),
        goal: scene.goal.clone(),
        bounds: scene.robot.limits(),
    }
}

fn run(name: &str, planner: PlannerKind, seed: u64) -> (Scene, PlanReport, Collector) {
    let scene = Scene::load(common::scene_path(name)).unwrap();
    let checker = scene.checker();
    let mut obs = Collector::default();
    let r = planning::plan(
        &scene,
        &checker,
        &params(&scene),
        &opts(planner, seed),
        &mut obs,
    );
    (scene, r, obs)
}

fn assert_solved(scene: &Scene, r: &PlanReport) {
    assert!(
        r.success,
        "{} {}: stage {:?} {:?}",
        r.scene,
        r.planner,
        r.stage,
        r.info.get("failure")
    );
    assert_eq!(r.recheck_failures, 0);
    let t = r.trajectory.as_ref().unwrap();
    assert_eq!(t.points.first(), Some(&scene.start));
    assert_eq!(t.points.last(), Some(&scene.goal));
    let rep = dense_check(&scene.checker(), &t.points, 1e-4);
    assert!(rep.valid, "{:?}", rep.first_invalid);
    let times = t.times.as_ref().unwrap();
    assert_eq!(times.len(), t.points.len());
    // no joint faster than its URDF limit on any segment
    for (k, w) in t.points.windows(2).enumerate() {
        let dt = times[k + 1] - times[k];
        for (j, &ji) in scene.robot.active.iter().enumerate() {
            let v = (w[1][j] - w[0][j]).abs() / dt.max(1e-12);
            assert!(
                v <= scene.robot.joints[ji].velocity + 1e-9,
                "joint {j} at {v} rad/s"
            );
        }
    }
}

/// The basic scenes, both planners at seed 1. The paper's scenes are
/// `tapom_solves_every_paper_scene_through_its_keyframes`'s, the hard ones
/// `tapom_solves_the_hard_scenes_where_rrt_connect_does_not`'s; `segment` is a raw scan with
/// nothing to plan around until it is segmented (tests/viewer.rs does that).
#[test]
fn tapom_and_rrt_connect_solve_the_basic_scenes() {
    for name in [
        "window.toml",
        "window_grid.toml",
        "cube_frame.toml",
        "table.toml",
        "shelf.toml",
        "slot.toml",
    ] {
        for planner in [PlannerKind::Tapom, PlannerKind::RrtConnect] {
            let (scene, r, _) = run(name, planner, 1);
            assert_solved(&scene, &r);
        }
    }
}

/// The paper's scenes (Fig. 5, the real-world shelf, the slot family): TAPOM solves each
/// through its own keyframe route, not the start -> goal search beside it, with iteration
/// budgets at a fixed seed (the seed is one whose route is the keyframes'; the direct probe
/// is off). The time limit is far above what any of them needs.
#[test]
fn tapom_solves_every_paper_scene_through_its_keyframes() {
    // (scene, seed, channels on the route at that seed): rescue's channel graph has no edge from its one
    // channel to the goal (the goal holds the rod in the opening), so its P* is start -> goal.
    // ra's seed 4 took its two-channel P* while every route's segments had the same budget;
    // with half of it per segment there (`route_decay`), a route through one channel (9)
    // connects first
    for (name, seed, channels) in [
        ("bt.toml", 0, 1),
        ("pd.toml", 4, 1),
        ("ci.toml", 5, 1),
        ("rescue.toml", 1, 0),
        ("ra.toml", 4, 1),
        ("real_shelf.toml", 3, 1),
        ("slot_h30.toml", 0, 1),
        ("slot_h20.toml", 1, 1),
        ("slot_h15.toml", 1, 1),
    ] {
        let (scene, r, obs) = run(name, PlannerKind::Tapom, seed);
        assert_solved(&scene, &r);
        assert!(
            r.info.get("fallback").is_none(),
            "{name}: {:?}",
            r.info["fallback"]
        );
        let route = r.info["high_level_path"]
            .as_array()
            .unwrap_or_else(|| panic!("{name}: no keyframe route in {:?}", r.info));
        assert_eq!(
            route.len(),
            2 + channels,
            "{name}: start, {channels} channel(s), goal: {route:?}"
        );
        assert_eq!(route.first().unwrap(), "start");
        assert_eq!(route.last().unwrap(), "goal");
        // the route was connected stop by stop: for each consecutive pair of stops a BiRRT
        // segment between them (a key of channel c is `c<c>k<index>`) succeeded; segments
        // connected in an earlier sequence are reused, so they need not be the last attempts
        let segments: Vec<(&str, &str, bool)> = obs
            .events
            .iter()
            .filter_map(|e| match e {
                Event::Segment {
                    from, to, success, ..
                } => Some((from.as_str(), to.as_str(), *success)),
                _ => None,
            })
            .collect();
        let stop = |v: &serde_json::Value| match v {
            serde_json::Value::String(c) if c == "start" || c == "goal" => c.clone(),
            serde_json::Value::String(c) => format!("c{}k", c.trim_start_matches('c')),
            other => format!("c{other}k"),
        };
        for pair in route.windows(2) {
            let (a, b) = (stop(&pair[0]), stop(&pair[1]));
            assert!(
                segments
                    .iter()
                    .any(|s| s.2 && s.0.starts_with(&a) && s.1.starts_with(&b)),
                "{name}: no connected segment {a} -> {b} in {segments:?}"
            );
        }
    }
}

#[test]
fn same_seed_same_path_other_seed_other_path() {
    for planner in [PlannerKind::Tapom, PlannerKind::RrtConnect] {
        let (_, a, _) = run("window.toml", planner, 5);
        let (_, b, _) = run("window.toml", planner, 5);
        let (_, c, _) = run("window.toml", planner, 6);
        let pa = a.trajectory.unwrap().points;
        assert_eq!(pa, b.trajectory.unwrap().points, "{planner:?}");
        assert_ne!(pa, c.trajectory.unwrap().points, "{planner:?}");
    }
}

#[test]
fn select_keeps_the_two_farthest() {
    let qs: Vec<Vec<f64>> = vec![
        vec![0.0, 0.0],
        vec![0.1, 0.0],
        vec![5.0, 5.0],
        vec![0.0, 0.2],
        vec![-3.0, -3.0],
        vec![1.0, 1.0],
    ];
    let two = select(&qs, 2);
    assert_eq!(two, vec![2, 4]);
    // the third is the one farthest from both: (0, 0.2)? no: min distance to {2, 4} is largest for (1, 1)? check by hand
    let three = select(&qs, 3);
    let d = |a: &[f64], b: &[f64]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    let third = three[2];
    let score = |i: usize| d(&qs[i], &qs[2]).min(d(&qs[i], &qs[4]));
    for i in [0, 1, 3, 5] {
        assert!(score(third) >= score(i));
    }
    assert_eq!(select(&qs, 10).len(), 6);
}

#[test]
fn merged_trees_pool_their_nodes_and_budgets_grow_by_kappa() {
    let (_, r, obs) = run("window_grid.toml", PlannerKind::Tapom, 2);
    assert!(r.success);
    // connected through keyframes, not by the start -> goal search beside them
    let route = r.info["high_level_path"]
        .as_array()
        .expect("a keyframe route");
    let mut sizes: HashMap<(usize, usize), (usize, usize)> = HashMap::new(); // (channel, tree)
    let mut merges: Vec<(usize, usize, usize)> = Vec::new();
    let mut prio: HashMap<(usize, usize), usize> = HashMap::new();
    let mut budgets: Vec<(String, String, String, bool)> = Vec::new();
    for e in &obs.events {
        match e {
            Event::LocalTree {
                channel,
                keyframe,
                tree,
                nodes,
                parents,
            } => {
                assert_eq!(nodes.len(), parents.len());
                sizes.insert((*channel, *tree), (*keyframe, nodes.len()));
            }
            Event::Merge { channel, a, b } => merges.push((*channel, *a, *b)),
            Event::Priority {
                channel,
                keyframe,
                score,
            } => {
                prio.insert((*channel, *keyframe), *score);
            }
            Event::Segment {
                from,
                to,
                budget,
                success,
                ..
            } if !budget.contains("fallback") => {
                budgets.push((from.clone(), to.clone(), budget.clone(), *success))
            }
            _ => {}
        }
    }
    assert!(!sizes.is_empty());
    assert!(
        !merges.is_empty(),
        "no local trees merged: the pooling below is untested"
    );
    // priority = node count of the merged components the keyframe's trees belong to
    let mut channels: Vec<usize> = sizes.keys().map(|k| k.0).collect();
    channels.sort_unstable();
    channels.dedup();
    for &c in &channels {
        let trees: Vec<usize> = sizes.keys().filter(|k| k.0 == c).map(|k| k.1).collect();
        let mut comp: HashMap<usize, usize> = trees.iter().map(|&t| (t, t)).collect();
        fn root(comp: &HashMap<usize, usize>, mut t: usize) -> usize {
            while comp[&t] != t {
                t = comp[&t];
            }
            t
        }
        for &(mc, a, b) in &merges {
            if mc == c {
                let (ra, rb) = (root(&comp, a), root(&comp, b));
                comp.insert(rb, ra);
            }
        }
        let keys: std::collections::BTreeSet<usize> =
            trees.iter().map(|&t| sizes[&(c, t)].0).collect();
        for &k in &keys {
            let mut roots: Vec<usize> = trees
                .iter()
                .filter(|&&t| sizes[&(c, t)].0 == k)
                .map(|&t| root(&comp, t))
                .collect();
            roots.sort_unstable();
            roots.dedup();
            let want: usize = roots
                .iter()
                .map(|&rt| {
                    trees
                        .iter()
                        .filter(|&&t| root(&comp, t) == rt)
                        .map(|&t| sizes[&(c, t)].1)
                        .sum::<usize>()
                })
                .sum();
            assert_eq!(prio[&(c, k)], want, "channel {c} keyframe {k}");
        }
    }
    // the winning sequence: one segment per gap between start, the route's channels and the
    // goal, with budgets 300, 600, 1200, ... iterations (kappa = 2)
    let last_start = budgets.iter().rposition(|b| b.0 == "start").unwrap();
    let winning: Vec<&String> = budgets[last_start..].iter().map(|b| &b.2).collect();
    assert!(budgets[last_start..].iter().all(|b| b.3), "{budgets:?}");
    assert_eq!(
        winning.len(),
        route.len() - 1,
        "{winning:?} for route {route:?}"
    );
    assert_eq!(budgets.last().unwrap().1, "goal");
    for (i, got) in winning.iter().enumerate() {
        assert_eq!(got.as_str(), format!("{} iterations", 300 << i));
    }
}

/// A planar two-link arm whose straight joint-space move from start to goal sweeps its last
/// link through a post; folding the last link passes beside it.
const FOLDER_DETOUR: &str = r#"name = "folder_detour"
[robot]
urdf = "folder.urdf"
tip = "l2"
[object]
shape = "cylinder"
radius = 0.01
length = 0.05
grasp = { xyz = [0.45, 0, 0] }
[[obstacles]]
name = "post"
[[obstacles.parts]]
name = "post"
shape = "box"
size = [0.1, 0.1, 0.3]
xyz = [1.35, 0, 0]
[query]
start = [-1.2, 0]
goal = [1.2, 0]
"#;

/// Every baseline and ablation, through `plan()` on the real checker, solves a scene that
/// needs a detour (the straight move collides), and its path passes the dense re-check. A
/// planner that gave up, or returned the straight move, fails this.
#[test]
fn every_planner_solves_a_scene_that_needs_a_detour() {
    let dir = common::temp_files(&[
        ("folder.urdf", common::FOLDER_URDF),
        ("f.toml", FOLDER_DETOUR),
    ]);
    let scene = Scene::load(dir.path().join("f.toml")).unwrap();
    let checker = scene.checker();
    assert!(!checker.motion_valid(&scene.start, &scene.goal, MotionCheck::CERTIFIED));
    assert!(
        !checker.check_state(&[0.0, 0.0]).is_valid(),
        "the post is in the way"
    );
    for planner in PlannerKind::ALL {
        let r = planning::plan(
            &scene,
            &checker,
            &params(&scene),
            &opts(planner, 3),
            &mut NullObserver,
        );
        assert_solved(&scene, &r);
        let t = r.trajectory.unwrap();
        assert!(t.points.len() >= 3, "{planner:?}: a detour has a via point");
        // the detour folds the last link while the first passes the post
        assert!(
            t.points.iter().any(|q| q[1].abs() > 0.3),
            "{planner:?}: {:?}",
            t.points
        );
    }
}

/// The module ablations differ from TAPOM where the paper says (Sec. "Module Ablation").
/// Without the high level TAPOM is a BiRRT: no topology is computed (no loop, channel or
/// keyframe event, no `high_level` in the report), and on a hard scene TAPOM solves within a
/// few thousand iterations, it fails its whole limit in the search stage.
#[test]
fn without_the_high_level_tapom_is_a_birrt_that_fails_the_hard_scene() {
    let (scene, r, _) = run("deep_hole.toml", PlannerKind::Tapom, 2);
    assert_solved(&scene, &r);
    assert!(r.iterations < 5_000, "{} iterations", r.iterations);
    let mut p = params(&scene);
    p.time_limit = 2.0;
    let mut obs = Collector::default();
    let ablated = planning::plan(
        &scene,
        &scene.checker(),
        &p,
        &opts(PlannerKind::TapomNoHighlevel, 2),
        &mut obs,
    );
    assert!(!ablated.success);
    assert_eq!(ablated.stage.as_deref(), Some("search"));
    assert_within_limit(&ablated, p.time_limit, planning::SEARCH_SHARE);
    assert!(ablated.high_level.is_none());
    assert!(
        ablated.iterations > r.iterations,
        "{} vs {}",
        ablated.iterations,
        r.iterations
    );
    assert!(!obs.events.iter().any(|e| matches!(
        e,
        Event::Loop { .. } | Event::Channel { .. } | Event::Keyframe { .. } | Event::Segment { .. }
    )));
}

/// Without prioritisation the key sequences are tried in the order they were sampled; with
/// it, the sequence of highest summed priority (merged-tree node counts) goes first. Same
/// seed, so both sample the same keyframes and trees: the Priority events agree, and the
/// first connection attempt goes to the top-priority keyframe in TAPOM and to keyframe 0 in
/// the ablation (over the seeds with several keyframes, at least one where those differ).
#[test]
fn without_prioritisation_the_first_attempt_ignores_the_priorities() {
    let (mut ordered, mut differed) = (0, 0);
    for seed in 0..8 {
        let mut firsts = Vec::new();
        let mut priorities = Vec::new();
        for planner in [PlannerKind::Tapom, PlannerKind::TapomNoPrioritize] {
            // one channel on the route, several keyframes (window's single passage has one)
            let (_, _, obs) = run("slot_h30.toml", planner, seed);
            // the first high-level path's priorities and its first attempt from the start
            let first = obs
                .events
                .iter()
                .position(|e| matches!(e, Event::Segment { .. }))
                .expect("a segment attempt");
            let prio: Vec<(usize, usize, usize)> = obs.events[..first]
                .iter()
                .filter_map(|e| match e {
                    Event::Priority {
                        channel,
                        keyframe,
                        score,
                    } => Some((*channel, *keyframe, *score)),
                    _ => None,
                })
                .collect();
            let Event::Segment { from, to, .. } = &obs.events[first] else {
                unreachable!()
            };
            assert_eq!(from, "start");
            firsts.push(to.clone());
            priorities.push(prio);
        }
        assert_eq!(
            priorities[0], priorities[1],
            "seed {seed}: same keyframes and trees"
        );
        let prio = &priorities[0];
        if prio.len() < 2 {
            // a single passage key: nothing to order at this seed
            continue;
        }
        ordered += 1;
        let channel = prio[0].0;
        // best score first, lowest index among equals (the sort is stable on the sequence)
        let best = prio
            .iter()
            .filter(|p| p.0 == channel)
            .max_by(|a, b| a.2.cmp(&b.2).then(b.1.cmp(&a.1)))
            .unwrap();
        assert_eq!(firsts[0], format!("c{channel}k{}", best.1), "seed {seed}");
        assert_eq!(firsts[1], format!("c{channel}k0"), "seed {seed}");
        differed += usize::from(firsts[0] != firsts[1]);
    }
    assert!(ordered >= 3, "only {ordered} seeds had several keyframes");
    assert!(
        differed > 0,
        "no seed where the priorities changed the order"
    );
}

#[test]
fn an_unreachable_goal_fails_with_its_stage() {
    // the slider's cart cannot pass the block between start (-1) and goal (1.9)
    let dir = common::temp_files(&[
        ("slider.urdf", common::SLIDER_URDF),
        ("s.toml", &common::slider_scene(1.0, -1.0, 1.9)),
    ]);
    let scene = Scene::load(dir.path().join("s.toml")).unwrap();
    let checker = scene.checker();
    let mut p = params(&scene);
    p.time_limit = 2.0;
    for planner in [PlannerKind::Tapom, PlannerKind::RrtConnect] {
        let r = planning::plan(&scene, &checker, &p, &opts(planner, 0), &mut NullObserver);
        assert!(!r.success);
        assert!(r.trajectory.is_none());
        assert_eq!(
            r.stage.as_deref(),
            Some(if planner == PlannerKind::Tapom {
                "connection"
            } else {
                "search"
            }),
            "{planner:?}"
        );
        if planner == PlannerKind::Tapom {
            assert!(
                r.info["failure"]
                    .as_str()
                    .is_some_and(|f| f.contains("nor the start -> goal BiRRT")),
                "{:?}",
                r.info
            );
        }
        // it used its time and kept to it: the report's own clock, within 5 % of the limit
        assert!(
            r.time_s <= 1.05 * p.time_limit && r.time_s >= planning::SEARCH_SHARE * p.time_limit,
            "{planner:?}: {} s for a {} s limit",
            r.time_s,
            p.time_limit
        );
    }
    // the CLI says so and exits 1
    let out = common::tapom()
        .args(["plan", "--planner", "rrt-connect", "--time-limit", "0.5"])
        .arg(dir.path().join("s.toml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout)
        .contains("stage `search` failed (the search ran out of time)"));
}

/// A wall of `n` x `n` square cells (bars crossing bars) 2 m in front of the window scene's
/// UR5e, out of its reach: (n+1)^2 choose-two squared chordless loops, each an aperture to
/// compute, so the high level alone takes seconds.
fn lattice_scene(n: usize) -> String {
    let urdf = common::root().join("assets/robots/ur5e.urdf");
    let mut t = format!(
        r#"name = "lattice"
[robot]
urdf = "{}"
tip = "tool0"
[object]
shape = "box"
size = [0.6, 0.04, 0.04]
grasp = {{ xyz = [0.25, 0, 0.05] }}
"#,
        urdf.display()
    );
    let side = 2.0;
    for i in 0..=n {
        let at = side * i as f64 / n as f64;
        t += &format!(
            "[[obstacles]]\nname = \"h{i}\"\n[[obstacles.parts]]\nshape = \"box\"\nsize = [0.04, {}, 0.04]\nxyz = [2.0, 0.0, {}]\n",
            side + 0.04,
            0.2 + at
        );
        t += &format!(
            "[[obstacles]]\nname = \"v{i}\"\n[[obstacles.parts]]\nshape = \"box\"\nsize = [0.04, 0.04, {}]\nxyz = [2.0, {}, {}]\n",
            side + 0.04,
            at - side / 2.0,
            0.2 + side / 2.0
        );
    }
    t + "[query]\nstart = [0.0811, -2.2468, 1.9743, -1.2983, -1.5708, -3.0605]\ngoal = [-0.3488, -1.8673, 1.7891, -1.4926, -1.5708, -1.9196]\n"
}

/// The run's own clock: within 5 % of the limit, and it used the time (it did not give up).
fn assert_within_limit(r: &PlanReport, limit: f64, share: f64) {
    assert!(
        r.time_s <= 1.05 * limit && r.time_s >= share * limit,
        "{}: {} s for a {limit} s limit (stage {:?}, stages {:?})",
        r.planner,
        r.time_s,
        r.stage,
        r.stage_times
    );
}

/// The high level counts against the time limit like every other stage: on a scene whose
/// loops alone take seconds, a 2 s run ends within 5 % of its limit, failed in stage
/// `loops`, and says so; the topology stops where its budget does.
#[test]
fn the_high_level_counts_against_the_time_limit() {
    let dir = common::temp_files(&[("lattice.toml", &lattice_scene(14))]);
    let scene = Scene::load(dir.path().join("lattice.toml")).unwrap();
    let checker = scene.checker();
    let mut p = params(&scene);
    p.time_limit = 2.0;
    let r = planning::plan(
        &scene,
        &checker,
        &p,
        &opts(PlannerKind::Tapom, 0),
        &mut NullObserver,
    );
    assert!(!r.success);
    assert_eq!(r.stage.as_deref(), Some("loops"), "{:?}", r.info);
    let why = r.info["failure"].as_str().unwrap();
    assert!(why.contains("ran out in the high level"), "{why}");
    assert_within_limit(&r, p.time_limit, planning::SEARCH_SHARE);
    // a budget that has already ended: the contact graph, then nothing
    let t = tapom::topology::analyze_within(
        &scene,
        &checker,
        &p,
        0,
        &planning::Budget::seconds(0.0),
        &mut NullObserver,
    );
    assert_eq!(t.out_of_time, Some("loops"));
    assert!(
        t.contacts.contacts.len() >= 169,
        "{}",
        t.contacts.contacts.len()
    );
    assert!(t.loops.is_empty() && t.channels.is_empty() && t.paths.is_empty());
    assert!(t.graph.edges.is_empty());
    // no limit: the same function finishes (on the small window it has one channel)
    let w = Scene::load(common::scene_path("window.toml")).unwrap();
    let t = tapom::topology::analyze_within(
        &w,
        &w.checker(),
        &w.params,
        0,
        &planning::Budget::unlimited(),
        &mut NullObserver,
    );
    assert_eq!((t.out_of_time, t.channels.len()), (None, 1));
    assert!(!t.paths.is_empty());
}

/// IK counts too: with ten million reach samples per channel (an IK solve each), the high
/// level's node weights run out, and the run ends within 5 % of its limit in that stage.
#[test]
fn ik_in_the_high_level_counts_against_the_time_limit() {
    let scene = Scene::load(common::scene_path("window.toml")).unwrap();
    let mut p = params(&scene);
    p.time_limit = 2.0;
    p.reach_samples = 10_000_000;
    let r = planning::plan(
        &scene,
        &scene.checker(),
        &p,
        &opts(PlannerKind::Tapom, 0),
        &mut NullObserver,
    );
    assert!(!r.success);
    assert_eq!(r.stage.as_deref(), Some("node_weights"), "{:?}", r.info);
    assert_within_limit(&r, p.time_limit, planning::SEARCH_SHARE);
}

/// Smoothing and the re-check count as well. Smoothing with a billion shortcut attempts
/// ends as soon as no edge is left to try, and the run returns a checked path within 5 %
/// (smoothing stops at its share of the limit otherwise: `smooth::shortcut` checks the
/// budget before every draw); a dense re-check at 1e-9 rad (billions of states) is replaced
/// by the certified per-edge check at once, and the run says so.
#[test]
fn smoothing_and_the_recheck_count_against_the_time_limit() {
    let dir = common::temp_files(&[
        ("folder.urdf", common::FOLDER_URDF),
        ("f.toml", FOLDER_DETOUR),
    ]);
    let scene = Scene::load(dir.path().join("f.toml")).unwrap();
    let checker = scene.checker();
    let mut p = params(&scene);
    p.time_limit = 2.0;
    p.shortcut_iters = 1_000_000_000;
    let r = planning::plan(
        &scene,
        &checker,
        &p,
        &opts(PlannerKind::RrtConnect, 0),
        &mut NullObserver,
    );
    assert_solved(&scene, &r);
    assert!(r.time_s <= 1.05 * p.time_limit, "{} s", r.time_s);
    // a billion draws end once every edge the path could still take has failed (each edge
    // is checked once): smoothing costs the path's distinct edges, not the draws
    let smoothing: f64 = r
        .stage_times
        .iter()
        .filter(|s| s.0 == "smoothing")
        .map(|s| s.1)
        .sum();
    assert!(smoothing < 0.25 * p.time_limit, "{:?}", r.stage_times);

    let mut p = params(&scene);
    p.time_limit = 2.0;
    let mut o = opts(PlannerKind::RrtConnect, 0);
    o.recheck = planning::Recheck::Dense { resolution: 1e-9 };
    let r = planning::plan(&scene, &checker, &p, &o, &mut NullObserver);
    assert!(r.success, "{:?}", r.info);
    assert!(
        r.info["recheck_mode"]
            .as_str()
            .is_some_and(|m| m.starts_with("certified per edge")),
        "{:?}",
        r.info
    );
    assert!(r.time_s <= 1.05 * p.time_limit, "{} s", r.time_s);
    // what it returned is sound: a dense re-check that fits says so
    let t = r.trajectory.unwrap();
    assert!(dense_check(&checker, &t.points, 1e-4).valid);
}

/// Cancel ends a run that would not end on its own: the slider's goal is unreachable and the
/// limit is a day. The test cancels when the run reports its first stage (an event, no
/// sleeping), then waits for the report: unsolved, marked cancelled, long before any limit.
#[test]
fn cancel_ends_a_run_that_would_not_end_on_its_own() {
    struct Forward(std::sync::mpsc::Sender<String>);
    impl tapom::events::Observer for Forward {
        fn event(&mut self, e: &Event) {
            if let Event::StageStarted { stage } = e {
                let _ = self.0.send(stage.clone());
            }
        }
    }
    let dir = common::temp_files(&[
        ("slider.urdf", common::SLIDER_URDF),
        ("s.toml", &common::slider_scene(1.0, -1.0, 1.9)),
    ]);
    for planner in [PlannerKind::RrtConnect, PlannerKind::Tapom] {
        let path = dir.path().join("s.toml");
        let token = tapom::planning::CancelToken::new();
        let (stages, staged) = std::sync::mpsc::channel();
        let (done, report) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let scene = Scene::load(path).unwrap();
            let mut p = params(&scene);
            p.time_limit = 86_400.0;
            let mut o = opts(planner, 0);
            o.cancel = Some(token);
            let r = planning::plan(&scene, &scene.checker(), &p, &o, &mut Forward(stages));
            let _ = done.send(r);
        });
        let wait = std::time::Duration::from_secs(120);
        let first = staged.recv_timeout(wait).expect("the run reports a stage");
        token.cancel();
        let r = report
            .recv_timeout(wait)
            .unwrap_or_else(|_| panic!("{planner:?}: cancel did not end the run"));
        assert!(!r.success, "{planner:?}");
        assert!(r.trajectory.is_none());
        assert_eq!(r.info["cancelled"], true, "{planner:?}: {:?}", r.info);
        assert!(
            r.info["failure"]
                .as_str()
                .unwrap()
                .starts_with("cancelled after"),
            "{:?}",
            r.info
        );
        assert!(r.time_s < 120.0, "{planner:?}: first stage {first}");
    }
}

#[test]
fn cli_plan_writes_a_trajectory_that_check_accepts() {
    let dir = common::temp_files(&[]);
    let traj = dir.path().join("t.json");
    let mut args: Vec<std::ffi::OsString> = [
        "plan",
        "--json",
        "--seed",
        "4",
        "--b-min-iters",
        "300",
        // TAPOM's own route (the probe, or the search beside the passes, would connect this
        // easy window directly)
        "--direct-probe-iters",
        "0",
        "--direct-share",
        "0",
        "--out",
    ]
    .map(Into::into)
    .to_vec();
    args.push(traj.clone().into());
    args.push(common::scene_path("window.toml").into());
    let v = common::tapom_json(args);
    for k in [
        "scene",
        "planner",
        "seed",
        "success",
        "time_s",
        "collision_checks",
        "waypoints",
        "joint_path_length",
        "stage",
        "high_level",
        "info",
    ] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    assert_eq!(v["success"], true);
    assert_eq!(v["high_level"]["channels"], 1);
    let best = v["high_level"]["best_path"].as_array().unwrap();
    assert_eq!(best.first(), Some(&serde_json::json!("start")));
    assert_eq!(best.last(), Some(&serde_json::json!("goal")));
    // the high-level path the low level connected is one of the ranked ones (the same seed's
    // topology lists them)
    let route = v["info"]["high_level_path"].clone();
    assert!(route.is_array(), "{}", v["info"]);
    let window = common::scene_path("window.toml");
    let topo = common::tapom_json([
        std::ffi::OsStr::new("topology"),
        "--json".as_ref(),
        "--seed".as_ref(),
        "4".as_ref(),
        window.as_os_str(),
    ]);
    let ranked: Vec<&serde_json::Value> = topo["paths"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| &p["nodes"])
        .collect();
    assert!(ranked.contains(&&route), "{route} not in {ranked:?}");
    let out = common::tapom()
        .arg("check")
        .arg(common::scene_path("window.toml"))
        .arg(&traj)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    // an unknown planner is an input error
    let out = common::tapom()
        .args(["plan", "--planner", "bogus"])
        .arg(common::scene_path("slot.toml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("rrt-connect"));
}

/// A table has no loop, so no channel and no high-level route but start -> goal: TAPOM's
/// keyframe passes have nothing to connect, and the start -> goal search solves it (the
/// report says which happened).
#[test]
fn without_a_channel_tapom_still_solves_through_its_start_goal_search() {
    let (scene, r, _) = run("table.toml", PlannerKind::Tapom, 1);
    assert_solved(&scene, &r);
    let how = r
        .info
        .get("fallback")
        .and_then(|f| f.as_str())
        .unwrap_or_default()
        .to_string();
    let route = r.info.get("high_level_path").cloned();
    // the table has no loop at all, so no channel: P* is start -> goal
    assert_eq!(r.high_level.as_ref().unwrap()["channels"], 0);
    assert_eq!(
        r.high_level.as_ref().unwrap()["best_path"],
        serde_json::json!(["start", "goal"])
    );
    // and it was solved by the start -> goal BiRRT: as the route's one segment, or beside it
    assert!(
        how.contains("start -> goal BiRRT") || route == Some(serde_json::json!(["start", "goal"])),
        "{:?}",
        r.info
    );
}

/// With the default parameters an easy scene ends in the direct probe, before the high
/// level, within the probe's iterations.
#[test]
fn the_direct_probe_ends_easy_runs_before_the_high_level() {
    let scene = Scene::load(common::scene_path("slot_h30.toml")).unwrap();
    let mut p = scene.params.clone();
    p.time_limit = 30.0;
    assert_eq!(p.direct_probe_iters, 4000, "the documented default");
    let mut obs = Collector::default();
    let r = planning::plan(
        &scene,
        &scene.checker(),
        &p,
        &opts(PlannerKind::Tapom, 0),
        &mut obs,
    );
    assert_solved(&scene, &r);
    assert!(
        r.info["fallback"]
            .as_str()
            .is_some_and(|f| f.contains("direct probe")),
        "{:?}",
        r.info
    );
    assert!(r.iterations <= 1000, "{}", r.iterations);
    assert!(r.high_level.is_none());
    assert!(!obs
        .events
        .iter()
        .any(|e| matches!(e, Event::Segments { .. })));
}

/// The same seed gives a byte-identical trajectory file (segment budgets count iterations by
/// default): the issue's `tapom plan scenes/bt.toml --seed 7`, twice.
#[test]
fn the_same_seed_writes_the_same_trajectory_bytes() {
    let dir = common::temp_files(&[]);
    let mut files = Vec::new();
    for k in 0..2 {
        let out = dir.path().join(format!("t{k}.json"));
        let o = common::tapom()
            .args(["plan", "--seed", "7", "--out"])
            .arg(&out)
            .arg(common::scene_path("bt.toml"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
        files.push(std::fs::read(&out).unwrap());
    }
    assert!(!files[0].is_empty());
    assert!(files[0] == files[1], "two runs with seed 7 differ");
}

/// A passage through the window: the push moves the object straight along the channel's
/// normal (its centre on one line, its long axis on the normal), from before the wall to
/// through it, and every edge of it passes the dense re-check.
#[test]
fn a_passage_pushes_the_object_straight_through_the_window() {
    use tapom::planning::push::{sample_passage, PushSettings};
    let scene = Scene::load(common::scene_path("window.toml")).unwrap();
    let checker = scene.checker();
    let topo = tapom::topology::analyze(&scene, &checker, &scene.params, 0, &mut NullObserver);
    let ch = &topo.channels[0];
    let problem = problem(&scene, &checker);
    let mut rng = rand_pcg::Pcg64::new(3, 5);
    let s = PushSettings::default();
    // the first passage with a clear entry (the kind Select prefers)
    let mut found = None;
    for _ in 0..40 {
        if let Some(p) = sample_passage(&scene, &problem, ch, 1.0, &scene.start, None, &s, &mut rng)
        {
            if p.clear_entry {
                found = Some(p);
                break;
            }
        }
    }
    let pass = found.expect("a push with a clear entry through a 0.4 m window");
    assert!(pass.path.len() > 10);
    let n = ch.plane.normal;
    let centres: Vec<_> = pass
        .path
        .iter()
        .map(|q| scene.object_pose(q).translation.vector)
        .collect();
    let c0 = centres[0];
    for (q, c) in pass.path.iter().zip(&centres) {
        let off = c - c0;
        // on the line through the first centre along the normal (IK to 1 mm)
        assert!((off - n * off.dot(&n)).norm() < 1e-3, "{off:?}");
        let axis = scene.object_pose(q).rotation * nalgebra::Vector3::x();
        assert!(axis.dot(&n).abs() > 1.0 - 1e-6, "{axis:?}");
    }
    // the object goes from before the wall until its leading end is past the far face
    let along = |c: &nalgebra::Vector3<f64>| ch.plane.distance(c);
    let lead = along(&centres[centres.len() - 1]) + 0.5 * scene.object.length;
    assert!(lead >= 0.5 * ch.aperture.thickness, "{lead}");
    assert!(along(&centres[0]) < along(&centres[centres.len() - 1]));
    // the held end trails: the grip (0.25 m behind the centre on the rod, window.toml's
    // grasp) is behind the centre along the push in every state
    for q in &pass.path {
        let pose = scene.object_pose(q);
        let grip = pose * nalgebra::Point3::new(-0.25, 0.0, 0.0);
        assert!(
            along(&grip.coords) < along(&pose.translation.vector) - 0.2,
            "grip ahead of the centre"
        );
    }
    // and it starts clear of the wall: its leading end at most the margin past the near face
    let tail = along(&c0) + 0.5 * scene.object.length;
    assert!(
        tail <= -0.5 * ch.aperture.thickness + s.margin + 1e-3,
        "leading end {tail} at the start, near face {}",
        -0.5 * ch.aperture.thickness
    );
    let rep = dense_check(&checker, &pass.path, 1e-4);
    assert!(rep.valid, "{:?}", rep.first_invalid);
}

/// The hard scenes are what TAPOM is for: at a fixed seed, with iteration budgets, it solves
/// each one within a few thousand iterations, and RRT-Connect given 20 000 (about ten times
/// as many) solves none of them in two seeds (it fails most 10 s runs in BENCHMARKS.md).
#[test]
fn tapom_solves_the_hard_scenes_where_rrt_connect_does_not() {
    for name in ["deep_hole.toml", "double_wall.toml", "compartment.toml"] {
        let (scene, r, _) = run(name, PlannerKind::Tapom, 2);
        assert_solved(&scene, &r);
        assert!(
            r.info.contains_key("high_level_path"),
            "{name}: {:?}",
            r.info
        );
        assert!(r.iterations < 5_000, "{name}: {} iterations", r.iterations);
        let checker = scene.checker();
        let problem = problem(&scene, &checker);
        let settings = planning::Settings::of(&scene.params);
        for seed in 0..2 {
            let out = planning::rrt_connect::plan(
                &problem,
                &settings,
                &planning::Budget::iterations(20_000),
                &mut <rand_pcg::Pcg64 as rand::SeedableRng>::seed_from_u64(seed),
            );
            assert!(
                out.path.is_none(),
                "{name}: RRT-Connect seed {seed} solved it"
            );
        }
    }
}

/// Issue 15 item 7: the bundled cube_frame path runs without stops. The timed motion is the
/// spline (not the rest-to-rest fallback); at every interior waypoint the arm moves (speed
/// well above 0: it stops only at the ends); its grid samples are within the velocity and
/// acceleration limits and pass the dense re-check of the motion between them (the
/// polynomial `tapom check` runs); and it is faster than stopping at every waypoint within
/// the same limits.
#[test]
fn the_timed_path_of_a_bundled_scene_does_not_stop_at_its_waypoints() {
    use tapom::planning::timing::{chord_lengths, rest_to_rest, GeometricPath, Limits};
    use tapom::trajectory::{check_limits, dense_check_motion, OnInvalid};
    let (scene, r, _) = run("cube_frame.toml", PlannerKind::Tapom, 1);
    assert_solved(&scene, &r);
    let how = &r.info["timing"];
    let m = r.motion.as_ref().expect("a timed motion");
    assert!(
        matches!(m.path, GeometricPath::Spline(_)),
        "fell back: {how}"
    );
    let wp = &r.trajectory.as_ref().unwrap().points;
    assert!(wp.len() >= 3, "{} waypoints: no interior one", wp.len());
    let s = chord_lengths(wp);
    for (k, &sk) in s.iter().enumerate().take(wp.len() - 1).skip(1) {
        let st = m.at(m.time_at(sk));
        // the knot is passed exactly
        for (a, b) in st.q.iter().zip(&wp[k]) {
            assert!(
                (a - b).abs() < 1e-9,
                "waypoint {k}: {:?} vs {:?}",
                st.q,
                wp[k]
            );
        }
        let speed = st.qd.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(speed > 0.05, "waypoint {k}: speed {speed} rad/s");
    }
    let limits = Limits::of(&scene.robot, params(&scene).joint_acceleration);
    let names = scene.robot.joint_names();
    let samples = m.grid_trajectory(&names);
    for (i, (v, a)) in samples
        .velocities
        .as_ref()
        .unwrap()
        .iter()
        .zip(samples.accelerations.as_ref().unwrap())
        .enumerate()
    {
        for j in 0..v.len() {
            assert!(v[j].abs() <= limits.velocity[j] + 1e-9, "grid {i}: {v:?}");
            assert!(
                a[j].abs() <= limits.acceleration[j] + 1e-9,
                "grid {i}: {a:?}"
            );
        }
    }
    assert_eq!(
        check_limits(&samples, &limits, planning::LIMIT_TOLERANCE),
        None
    );
    let (rep, bad) = dense_check_motion(
        &scene.checker(),
        &samples,
        1e-4,
        OnInvalid::NextSegment,
        None,
    )
    .unwrap();
    assert!(rep.valid && bad.is_empty(), "{:?}", rep.first_invalid);
    let stops = rest_to_rest(wp, &limits).unwrap().duration();
    assert!(
        m.duration() < 0.95 * stops,
        "{} s vs {stops} s rest-to-rest",
        m.duration()
    );
    assert_eq!(r.duration_s, Some(m.duration()));
}

/// The certified re-check (the default) holds where it matters: the timed motion it accepted
/// on RRT-Connect's smoothed paths (a spline through the waypoints, not their straight
/// edges) passes the dense re-check at 1e-4 rad of the polynomial between its samples, on
/// scenes with rods through slots, windows and shelves, at three seeds each. The same runs
/// with `Recheck::DENSE` return the same waypoints (the re-check only accepts or refuses).
#[test]
fn what_the_certified_recheck_accepts_passes_the_dense_recheck() {
    use tapom::trajectory::{dense_check_motion, OnInvalid};
    for name in [
        "window.toml",
        "slot_h30.toml",
        "real_shelf.toml",
        "rescue.toml",
    ] {
        let scene = Scene::load(common::scene_path(name)).unwrap();
        let checker = scene.checker();
        let p = params(&scene);
        for seed in 0..3 {
            let r = planning::plan(
                &scene,
                &checker,
                &p,
                &opts(PlannerKind::RrtConnect, seed),
                &mut NullObserver,
            );
            assert_solved(&scene, &r);
            assert_eq!(r.info["recheck_mode"], "certified");
            let m = r.motion.as_ref().expect("a timed motion");
            let samples = m.grid_trajectory(&scene.robot.joint_names());
            let (rep, _) =
                dense_check_motion(&checker, &samples, 1e-4, OnInvalid::Stop, None).unwrap();
            assert!(rep.valid, "{name} seed {seed}: {:?}", rep.first_invalid);
            let mut o = opts(PlannerKind::RrtConnect, seed);
            o.recheck = planning::Recheck::DENSE;
            let d = planning::plan(&scene, &checker, &p, &o, &mut NullObserver);
            assert_solved(&scene, &d);
            assert_eq!(
                d.trajectory.as_ref().unwrap().points,
                r.trajectory.as_ref().unwrap().points,
                "{name} seed {seed}"
            );
        }
    }
}

/// TAPOM's start -> goal search draws from a stream of its own, seeded like RRT-Connect's, and
/// gets as many state checks as everything else (`direct_share` 1, the defaults otherwise).
/// So wherever it is what solves a seed, it has run exactly RRT-Connect's iterations for that
/// seed, and wherever the passes solve it first, it has run fewer: the passes drawing more or
/// less never changes which samples the direct search sees.
#[test]
fn tapoms_start_goal_search_is_rrt_connects_run_with_the_same_seed() {
    let scene = Scene::load(common::scene_path("pd.toml")).unwrap();
    let mut p = scene.params.clone();
    p.time_limit = 60.0;
    assert_eq!(p.direct_share, 1.0, "the documented default");
    let (mut by_direct, mut by_passes) = (0, 0);
    for seed in 0..5 {
        let plan = |planner| {
            planning::plan(
                &scene,
                &scene.checker(),
                &p,
                &opts(planner, seed),
                &mut NullObserver,
            )
        };
        let (t, r) = (plan(PlannerKind::Tapom), plan(PlannerKind::RrtConnect));
        assert_solved(&scene, &t);
        assert_solved(&scene, &r);
        let direct = &t.info["direct_search"];
        let iters = direct["iterations"].as_u64().unwrap();
        let how = t
            .info
            .get("fallback")
            .and_then(|f| f.as_str())
            .unwrap_or("");
        // every `fallback` of a solved run means the direct search found the path
        if t.info.contains_key("fallback") {
            by_direct += 1;
            assert_eq!(iters, r.iterations, "seed {seed}: {:?}", t.info);
        } else {
            by_passes += 1;
            assert!(iters < r.iterations, "seed {seed}: {iters} {:?}", t.info);
        }
        // past the probe, the high level and the passes made state checks of their own
        let others = direct["other_checks"].as_u64().unwrap();
        assert_eq!(
            others == 0,
            how.contains("direct probe"),
            "seed {seed}: {others}"
        );
    }
    // pd: some seeds go to each (seed 2 ends in the probe, seed 1 beside the passes)
    assert!(by_direct >= 2 && by_passes >= 1, "{by_direct} {by_passes}");
}
