//! Public robot descriptions (issue 15): the `scenes/robots/` scenes (example-robot-data's
//! mesh robots, found through ROS_PACKAGE_PATH) beside the bundled `window` scene with the
//! primitive UR5e (`cargo bench --no-default-features --bench robots`), one thread:
//!
//! - state checks per second, fast checker and `checker.reference()` (parry) in the same run,
//!   on uniform states and on states near contact (as benches/collision.rs);
//! - RRT-Connect through the window over 10 seeds: the search alone (as VAMP and OMPL time
//!   it) and the whole `plan()` (search, shortcutting, dense re-check), median and p90 in ms;
//! - numeric IK for the 7-DOF arms: queries per second and the round-trip rate.
//!
//! A scene that does not load (package missing) is listed as skipped. With
//! `TAPOM_BENCH_STATES_ONLY` set, only the state check rates run; with
//! `TAPOM_BENCH_NO_REFERENCE`, only the fast checker's, repeated (for a profile); with
//! `TAPOM_BENCH_SCENE=name`, only the scenes whose name holds it; with
//! `TAPOM_BENCH_PLAN_ONLY`, only the RRT-Connect table (for a profile of planning). A plain `main`, not
//! criterion: the inputs are fixed per scene and timed whole.

use rand::{Rng, SeedableRng};
use std::path::Path;
use std::time::Instant;
use tapom::collision::samples::{near_contact_states, random_states};
use tapom::collision::MotionCheck;
use tapom::events::NullObserver;
use tapom::planning::validity::CheckerSpace;
use tapom::planning::{self, rrt_connect, Budget, PlanOptions, PlannerKind, Problem, Settings};
use tapom::Scene;

/// Items per second: the best of three timed passes over `items` (the machine is shared).
fn rate<T>(items: &[T], mut f: impl FnMut(&T) -> bool) -> f64 {
    let mut best = f64::INFINITY;
    let mut sink = 0usize;
    for _ in 0..3 {
        let t = Instant::now();
        for x in items {
            sink += f(std::hint::black_box(x)) as usize;
        }
        best = best.min(t.elapsed().as_secs_f64());
    }
    std::hint::black_box(sink);
    items.len() as f64 / best.max(1e-12)
}

fn m(x: f64) -> String {
    if x >= 1e6 {
        format!("{:.2} M", x / 1e6)
    } else {
        format!("{:.1} k", x / 1e3)
    }
}

fn quantile(v: &[f64], q: f64) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    let x = q * (v.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    v[i] + (v[(i + 1).min(v.len() - 1)] - v[i]) * f
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths = vec![root.join("scenes/window.toml")];
    paths.extend(tapom::scene::scene_files(&root.join("scenes/robots")));
    let mut scenes = Vec::new();
    for p in &paths {
        match Scene::load(p) {
            Ok(s) => scenes.push(s),
            Err(e) => println!("skipped {}: {e}", p.display()),
        }
    }
    println!(
        "{:<14} {:>6} {:>7} | {:>24} | {:>24}",
        "states/s", "bodies", "hull v", "random: fast / parry", "near: fast / parry"
    );
    // TAPOM_BENCH_SCENE: only the scenes whose name holds it
    if let Some(only) = std::env::var_os("TAPOM_BENCH_SCENE") {
        let only = only.to_string_lossy().into_owned();
        scenes.retain(|s| s.name.contains(&only));
    }
    let plan_only = std::env::var_os("TAPOM_BENCH_PLAN_ONLY").is_some();
    for scene in scenes.iter().filter(|_| !plan_only) {
        let c = scene.checker();
        let r = c.reference();
        let random = random_states(&c, 20_000, 1);
        let near = near_contact_states(&c, 20_000, 2);
        // TAPOM_BENCH_NO_REFERENCE: the fast checker alone (for a profile)
        let reference = std::env::var_os("TAPOM_BENCH_NO_REFERENCE").is_none();
        if !reference {
            // long enough to dominate a profile
            for _ in 0..20 {
                rate(&random, |q| c.is_valid(q));
                rate(&near, |q| c.is_valid(q));
            }
        }
        let (fr, rr) = (
            rate(&random, |q| c.is_valid(q)),
            if reference {
                rate(&random[..4000], |q| r.is_valid(q))
            } else {
                f64::NAN
            },
        );
        let (fne, rne) = (
            rate(&near, |q| c.is_valid(q)),
            if reference {
                rate(&near[..4000.min(near.len())], |q| r.is_valid(q))
            } else {
                f64::NAN
            },
        );
        let hull_vertices: usize = scene
            .robot
            .links
            .iter()
            .flat_map(|l| &l.meshes)
            .flat_map(|m| &m.piece_vertices)
            .sum();
        let bodies = scene
            .robot
            .links
            .iter()
            .filter(|l| !l.collision.is_empty())
            .count();
        println!(
            "{:<14} {:>6} {:>7} | {:>9} / {:>7} {:>5.1}x | {:>9} / {:>7} {:>5.1}x",
            scene.name,
            bodies,
            hull_vertices,
            m(fr),
            m(rr),
            fr / rr,
            m(fne),
            m(rne),
            fne / rne
        );
    }
    // TAPOM_BENCH_STATES_ONLY: the state check rates alone (a quick run)
    if std::env::var_os("TAPOM_BENCH_STATES_ONLY").is_some() {
        return;
    }
    println!();
    println!(
        "{:<14} {:>9} {:>9} {:>7} | {:>9} {:>9} {:>7}  (RRT-Connect, ms, 10 seeds)",
        "scene", "search", "p90", "solved", "plan()", "p90", "solved"
    );
    for scene in &scenes {
        let checker = scene.checker();
        let settings = Settings::of(&scene.params);
        let problem = Problem {
            validity: CheckerSpace {
                checker: &checker,
                motion: MotionCheck::CERTIFIED,
            },
            start: scene.start.clone(),
            goal: scene.goal.clone(),
            bounds: scene.robot.limits(),
        };
        let (mut search, mut search_ok) = (Vec::new(), 0);
        let (mut full, mut full_ok) = (Vec::new(), 0);
        let mut params = scene.params.clone();
        params.time_limit = 60.0;
        for seed in 0..10u64 {
            let t = Instant::now();
            let r = rrt_connect::plan(
                &problem,
                &settings,
                &Budget::seconds(60.0),
                &mut rand_pcg::Pcg64::seed_from_u64(seed),
            );
            search.push(t.elapsed().as_secs_f64() * 1e3);
            search_ok += r.path.is_some() as usize;
            let opts = PlanOptions::new(PlannerKind::RrtConnect, seed);
            let r = planning::plan(scene, &checker, &params, &opts, &mut NullObserver);
            full.push(r.time_s * 1e3);
            full_ok += r.success as usize;
        }
        println!(
            "{:<14} {:>9.2} {:>9.2} {:>4}/10 | {:>9.1} {:>9.1} {:>4}/10",
            scene.name,
            quantile(&search, 0.5),
            quantile(&search, 0.9),
            search_ok,
            quantile(&full, 0.5),
            quantile(&full, 0.9),
            full_ok
        );
    }
    println!();
    println!(
        "{:<14} {:>10} {:>12}  (numeric IK, no hint, restarts until collision-free)",
        "scene", "queries/s", "round trip"
    );
    for scene in scenes.iter().filter(|s| s.robot.dof() == 7) {
        let c = scene.checker();
        let limits = scene.robot.limits();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        let targets: Vec<_> = (0..300)
            .map(|_| loop {
                let q: Vec<f64> = limits
                    .iter()
                    .map(|&(lo, hi)| rng.random_range(lo..=hi))
                    .collect();
                if c.is_valid(&q) {
                    break scene.robot.fk_tip(&q);
                }
            })
            .collect();
        let t = Instant::now();
        let ok = targets
            .iter()
            .filter(|target| {
                scene
                    .ik
                    .solve_accepting(&scene.robot, target, None, &mut rng, |q| c.is_valid(q))
                    .iter()
                    .any(|q| c.is_valid(q))
            })
            .count();
        let secs = t.elapsed().as_secs_f64();
        println!(
            "{:<14} {:>10.0} {:>8}/{}",
            scene.name,
            targets.len() as f64 / secs,
            ok,
            targets.len()
        );
    }
}
