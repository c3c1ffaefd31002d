//! What recording costs (`cargo bench --no-default-features --features rerun --bench record`):
//! `tapom plan` with TAPOM on bundled scenes, once with no observer and once writing an `.rrd`
//! file (every event, the trajectory and the final flush included). Segment budgets are
//! counted in iterations (`b_min_iters`), so both runs of a seed do the same search and the
//! ratio is the recorder's cost alone. A plain `main`: each run is a full planning query.

use std::path::Path;
use std::time::Instant;
use tapom::events::NullObserver;
use tapom::planning::{self, PlanOptions, PlannerKind};
use tapom::record::Recorder;
use tapom::Scene;

fn main() {
    std::env::remove_var("RERUN");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("tapom-record-bench-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    println!(
        "{:<12} {:>5} {:>10} {:>10} {:>7} {:>10}",
        "scene", "seed", "plain s", "--rrd s", "ratio", "file kB"
    );
    let (mut plain_sum, mut rec_sum) = (0.0, 0.0);
    for name in [
        "window",
        "window_grid",
        "cube_frame",
        "shelf",
        "slot_h20",
        "rescue",
    ] {
        let Ok(scene) = Scene::load(root.join("scenes").join(format!("{name}.toml"))) else {
            continue;
        };
        let checker = scene.checker();
        let mut params = scene.params.clone();
        params.time_limit = 120.0;
        params.b_min_iters = 300;
        for seed in 0..3u64 {
            let opts = PlanOptions::new(PlannerKind::Tapom, seed);
            let t = Instant::now();
            let a = planning::plan(&scene, &checker, &params, &opts, &mut NullObserver);
            let plain = t.elapsed().as_secs_f64();

            let file = dir.join(format!("{name}-{seed}.rrd"));
            let t = Instant::now();
            let mut rec = match Recorder::to_file(&scene, &file) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("{e}");
                    return;
                }
            };
            let b = planning::plan(&scene, &checker, &params, &opts, &mut rec);
            if let Some(tr) = &b.trajectory {
                rec.log_trajectory(tr, &checker);
            }
            let _ = rec.finish();
            let recorded = t.elapsed().as_secs_f64();
            let kb = std::fs::metadata(&file).map(|m| m.len()).unwrap_or(0) as f64 / 1024.0;
            if a.iterations != b.iterations {
                println!(
                    "  (seed {seed}: the two runs searched differently: {} vs {} iterations)",
                    a.iterations, b.iterations
                );
            }
            plain_sum += plain;
            rec_sum += recorded;
            println!(
                "{name:<12} {seed:>5} {plain:>10.3} {recorded:>10.3} {:>7.2} {kb:>10.0}",
                recorded / plain.max(1e-9)
            );
        }
    }
    println!(
        "total        {:>16.3} {:>10.3} {:>7.2}",
        plain_sum,
        rec_sum,
        rec_sum / plain_sum.max(1e-9)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
