//! Planning throughput and where the time goes (`cargo bench --no-default-features --bench
//! planning`): for TAPOM and RRT-Connect on every bundled scene, over a few seeds, the mean
//! planning time, state checks per planning second, and the split per stage (high level,
//! keyframes, local trees, connection or search, smoothing, re-check). Then RRT-Connect's
//! search alone (what VAMP and OMPL time: no smoothing, no re-check) over 30 seeds per scene:
//! median and p90. Last, RRT-Connect's whole `plan()` (search, shortcutting, re-check and
//! the timed motion's re-check) on `window` and `slot_h30` over 100 seeds: the median per
//! stage and in all, what a user waits for. `TAPOM_BENCH_PLAN_ONLY=1` runs only that table.
//! A plain `main`, not criterion: each run is a full planning query.

use rand::SeedableRng;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;
use tapom::collision::MotionCheck;
use tapom::events::NullObserver;
use tapom::planning::validity::CheckerSpace;
use tapom::planning::{self, rrt_connect, Budget, PlanOptions, PlannerKind, Problem, Settings};
use tapom::Scene;

/// Milliseconds of RRT-Connect's search per seed, with the search's success.
fn search_ms<V: tapom::planning::validity::Validity>(
    p: &Problem<V>,
    s: &Settings,
    seeds: u64,
) -> Vec<(f64, bool)> {
    (0..seeds)
        .map(|seed| {
            let t = Instant::now();
            let r = rrt_connect::plan(
                p,
                s,
                &Budget::seconds(60.0),
                &mut rand_pcg::Pcg64::seed_from_u64(seed),
            );
            (t.elapsed().as_secs_f64() * 1e3, r.path.is_some())
        })
        .collect()
}

fn quantile(v: &[f64], q: f64) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    let x = q * (v.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    v[i] + (v[(i + 1).min(v.len() - 1)] - v[i]) * f
}

/// RRT-Connect's whole `plan()` over `seeds` seeds: the median of each stage and of the
/// whole, in milliseconds.
fn plan_stages(scene: &Scene, seeds: u64) {
    let checker = scene.checker();
    let mut params = scene.params.clone();
    params.time_limit = 60.0;
    let mut stages: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let mut solved = 0;
    for seed in 0..seeds {
        let opts = PlanOptions::new(PlannerKind::RrtConnect, seed);
        let t = Instant::now();
        let r = planning::plan(scene, &checker, &params, &opts, &mut NullObserver);
        stages
            .entry("total".into())
            .or_default()
            .push(t.elapsed().as_secs_f64() * 1e3);
        solved += r.success as usize;
        for (k, v) in r.stage_times {
            stages.entry(k).or_default().push(v * 1e3);
        }
    }
    let m = |k: &str| stages.get(k).map_or(f64::NAN, |v| quantile(v, 0.5));
    println!(
        "{:<14} {:>8.2} {:>8.2} {:>9.2} {:>8.2} {:>8.2} {:>5}/{:<3}",
        scene.name,
        m("total"),
        m("search"),
        m("smoothing"),
        m("recheck"),
        m("timing"),
        solved,
        seeds
    );
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let plan_table = || {
        println!(
            "{:<14} {:>8} {:>8} {:>9} {:>8} {:>8} {:>9}  (RRT-Connect's plan(), median ms, 100 seeds)",
            "scene", "total", "search", "smoothing", "recheck", "timing", "solved"
        );
        for name in ["window", "slot_h30"] {
            match Scene::load(root.join("scenes").join(format!("{name}.toml"))) {
                Ok(scene) => plan_stages(&scene, 100),
                Err(e) => println!("{name}: {e}"),
            }
        }
    };
    if std::env::var_os("TAPOM_BENCH_PLAN_ONLY").is_some() {
        plan_table();
        return;
    }
    let paths = tapom::scene::scene_files(&root.join("scenes"));
    let seeds: Vec<u64> = (0..3).collect();
    let mut paths_for_search = Vec::new();
    println!(
        "{:<14} {:<12} {:>7} {:>9} {:>14}  stage split (mean s)",
        "scene", "planner", "solved", "time s", "checks / s"
    );
    for path in paths {
        let Ok(scene) = Scene::load(&path) else {
            continue;
        };
        let checker = scene.checker();
        let mut params = scene.params.clone();
        params.time_limit = 60.0;
        for planner in [PlannerKind::Tapom, PlannerKind::RrtConnect] {
            let (mut solved, mut time, mut checks) = (0, 0.0, 0u64);
            let mut split: BTreeMap<String, f64> = BTreeMap::new();
            for &seed in &seeds {
                let opts = PlanOptions::new(planner, seed);
                let r = planning::plan(&scene, &checker, &params, &opts, &mut NullObserver);
                solved += r.success as usize;
                time += r.time_s;
                checks += r.collision_checks;
                for (k, v) in r.stage_times {
                    *split.entry(k).or_default() += v / seeds.len() as f64;
                }
            }
            // the topology sub-stages are summed into one "high_level" figure
            let high: f64 = [
                "contact_graph",
                "loops",
                "node_weights",
                "channel_graph",
                "paths",
            ]
            .iter()
            .filter_map(|k| split.remove(*k))
            .sum();
            if planner == PlannerKind::Tapom {
                split.insert("high_level".into(), high);
            }
            split.remove("low_level");
            if planner == PlannerKind::RrtConnect {
                paths_for_search.push(path.clone());
            }
            let text: Vec<String> = split.iter().map(|(k, v)| format!("{k} {v:.3}")).collect();
            println!(
                "{:<14} {:<12} {:>4}/{:<2} {:>9.3} {:>14.0}  {}",
                scene.name,
                planner.name(),
                solved,
                seeds.len(),
                time / seeds.len() as f64,
                checks as f64 / time.max(1e-9),
                text.join(", ")
            );
        }
    }
    println!();
    println!(
        "{:<14} {:>10} {:>10} {:>8}  (RRT-Connect search only, ms, 30 seeds)",
        "scene", "median", "p90", "solved"
    );
    for path in paths_for_search {
        let Ok(scene) = Scene::load(&path) else {
            continue;
        };
        let checker = scene.checker();
        let settings = Settings::of(&scene.params);
        let fast = Problem {
            validity: CheckerSpace {
                checker: &checker,
                motion: MotionCheck::CERTIFIED,
            },
            start: scene.start.clone(),
            goal: scene.goal.clone(),
            bounds: scene.robot.limits(),
        };
        let f = search_ms(&fast, &settings, 30);
        let ms: Vec<f64> = f.iter().map(|x| x.0).collect();
        let ok = f.iter().filter(|x| x.1).count();
        println!(
            "{:<14} {:>10.2} {:>10.2} {:>5}/{:<2}",
            scene.name,
            quantile(&ms, 0.5),
            quantile(&ms, 0.9),
            ok,
            f.len()
        );
    }
    println!();
    plan_table();
}
