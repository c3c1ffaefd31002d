//! Time of the high level (`topology::analyze`) on every bundled scene and on generated
//! scaffolds of 1000+ parts (`cargo bench --no-default-features --bench topology`). Prints
//! the split per stage once per scene before criterion's timing.
//!
//! `edit_recompute` is what the desktop app does after each edit of a bundled scene: move a
//! part by 1 mm, re-validate (`Scene::with_obstacles`), build the checker and rerun the
//! analysis. It runs on a background thread, so it bounds how soon the view shows the new
//! channels, not the frame rate.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::path::Path;
use tapom::events::NullObserver;
use tapom::scene::generate;
use tapom::{topology, Scene};

fn scenes() -> Vec<Scene> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let paths = tapom::scene::scene_files(&root.join("scenes"));
    let mut out: Vec<Scene> = paths
        .into_iter()
        .filter_map(|p| Scene::load(&p).ok())
        .collect();
    let urdf = root.join("assets/robots/ur5e.urdf");
    for n in [(4, 4, 4), (6, 6, 6)] {
        let mut s = Scene::from_file(
            &root.join("generated.toml"),
            generate::scaffold(urdf.clone(), n, 1.0, 0.05),
        )
        .expect("scaffold");
        s.name = format!("scaffold_{}x{}x{}_{}parts", n.0, n.1, n.2, s.parts.len());
        out.push(s);
    }
    out
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("topology");
    for scene in scenes() {
        let checker = scene.checker();
        let t = topology::analyze(&scene, &checker, &scene.params, 0, &mut NullObserver);
        let split: Vec<String> = t
            .timings
            .iter()
            .map(|(k, v)| format!("{k} {:.1} ms", v * 1e3))
            .collect();
        println!(
            "{}: {} parts, {} contacts, {} loops, {} channels, {} paths | {}",
            scene.name,
            scene.parts.len(),
            t.contacts.contacts.len(),
            t.loops.len(),
            t.channels.len(),
            t.paths.len(),
            split.join(", ")
        );
        g.bench_function(BenchmarkId::from_parameter(&scene.name), |b| {
            b.iter(|| {
                topology::analyze(&scene, &checker, &scene.params, 0, &mut NullObserver)
                    .channels
                    .len()
            })
        });
    }
    g.finish();
}

fn edit_recompute(c: &mut Criterion) {
    let mut g = c.benchmark_group("edit_recompute");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for path in tapom::scene::scene_files(&root.join("scenes")) {
        let Ok(scene) = Scene::load(&path) else {
            continue;
        };
        if scene.file.obstacles.iter().all(|o| o.parts.is_empty()) {
            continue;
        }
        let mut step = 0u64;
        g.bench_function(BenchmarkId::from_parameter(&scene.name), |b| {
            b.iter(|| {
                step += 1;
                let mut obstacles = scene.file.obstacles.clone();
                if let Some(p) = obstacles.iter_mut().find_map(|o| o.parts.first_mut()) {
                    p.xyz[0] += if step.is_multiple_of(2) { 1e-3 } else { -1e-3 };
                }
                let edited = scene
                    .with_obstacles(&obstacles, &scene.file.query)
                    .expect("a 1 mm move stays valid");
                let checker = edited.checker();
                topology::analyze(&edited, &checker, &edited.params, 0, &mut NullObserver)
                    .channels
                    .len()
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(2));
    targets = bench, edit_recompute
}
criterion_main!(benches);
