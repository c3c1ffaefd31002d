//! State and edge checks per second on every bundled scene (`cargo bench --no-default-features
//! --bench collision`). Compare with the anchor: a vectorised sphere checker reaches about
//! 1.2-1.7 million single-state checks per second per core for a UR5.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use tapom::collision::MotionCheck;
use tapom::Scene;

fn scenes() -> Vec<Scene> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let paths = tapom::scene::scene_files(&dir);
    paths
        .into_iter()
        .filter_map(|p| Scene::load(&p).ok())
        .collect()
}

fn samples(scene: &Scene, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let limits = scene.robot.limits();
    (0..n)
        .map(|_| {
            limits
                .iter()
                .map(|&(lo, hi)| rng.random_range(lo.max(-3.2)..hi.min(3.2)))
                .collect()
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    for scene in scenes() {
        let checker = scene.checker();
        let qs = samples(&scene, 1000, 1);
        let mut g = c.benchmark_group(format!("state_check/{}", scene.name));
        g.throughput(Throughput::Elements(qs.len() as u64));
        g.bench_function(BenchmarkId::from_parameter("random"), |b| {
            b.iter(|| qs.iter().filter(|q| checker.is_valid(black_box(q))).count())
        });
        g.finish();

        // short edges from valid states, like a planner's extend steps (0.1 rad max-norm)
        let mut rng = rand_pcg::Pcg64::seed_from_u64(2);
        let mut edges = Vec::new();
        for q in samples(&scene, 20_000, 3) {
            if edges.len() == 200 {
                break;
            }
            if !checker.is_valid(&q) {
                continue;
            }
            let r: Vec<f64> = q.iter().map(|v| v + rng.random_range(-0.1..0.1)).collect();
            edges.push((q, r));
        }
        let mut g = c.benchmark_group(format!("edge_check/{}", scene.name));
        g.throughput(Throughput::Elements(edges.len() as u64));
        for (label, mode) in [
            ("discrete_5e-3", MotionCheck::Discrete { resolution: 5e-3 }),
            ("certified", MotionCheck::CERTIFIED),
        ] {
            g.bench_function(BenchmarkId::from_parameter(label), |b| {
                b.iter(|| {
                    edges
                        .iter()
                        .filter(|(a, e)| checker.motion_valid(a, e, mode))
                        .count()
                })
            });
        }
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
