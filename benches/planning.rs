//! Planning throughput and where the time goes (`cargo bench --no-default-features --bench
//! planning`): for TAPOM and RRT-Connect on every bundled scene, over a few seeds, the mean
//! planning time, state checks per planning second, and the split per stage (high level,
//! keyframes, local trees, connection or search, smoothing). A plain `main`, not criterion:
//! each run is a full planning query.

use std::collections::BTreeMap;
use std::path::Path;
use tapom::collision::MotionCheck;
use tapom::events::NullObserver;
use tapom::planning::{self, PlanOptions, PlannerKind};
use tapom::Scene;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let paths = tapom::scene::scene_files(&root.join("scenes"));
    let seeds: Vec<u64> = (0..3).collect();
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
                let opts = PlanOptions {
                    planner,
                    seed,
                    motion: MotionCheck::CERTIFIED,
                    smooth: true,
                    recheck_resolution: 1e-4,
                    cancel: None,
                };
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
}
