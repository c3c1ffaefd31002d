//! Time of automatic segmentation (`cargo bench --no-default-features --bench segment`) on
//! the bundled gate scan and on generated welded scans of 100 k+ triangles (the issue's
//! target: at most 1 s for 100 k triangles on one core; segmentation is single-threaded).
//! Prints each scan's size, the parts found and the split per stage before criterion's
//! timing.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::path::Path;
use tapom::draw::MeshData;
use tapom::events::{Event, NullObserver, Observer};
use tapom::segment::{segment, synth, Method, SegmentParams};

fn scans() -> Vec<(String, MeshData)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = vec![(
        "gate_scan".to_string(),
        tapom::mesh::load_triangles(&root.join("assets/meshes/gate_scan.obj")).expect("gate scan"),
    )];
    // steps chosen so each scan has about 100 k triangles or more
    for (name, step) in [
        ("frame", 0.0027),
        ("shelf", 0.0042),
        ("scaffold", 0.0022),
        ("frame_pipe_ball", 0.0025),
    ] {
        let spec = synth::ScanSpec {
            step,
            noise: 0.001,
            seed: 1,
            ..Default::default()
        };
        let mesh = synth::scan(&synth::named(name).expect("named scan"), &spec);
        out.push((format!("{name}_{}k_tris", mesh.indices.len() / 3000), mesh));
    }
    out
}

#[derive(Default)]
struct Stages(Vec<String>);
impl Observer for Stages {
    fn event(&mut self, e: &Event) {
        if let Event::StageFinished { stage, seconds } = e {
            self.0.push(format!("{stage} {:.1} ms", seconds * 1e3));
        }
    }
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("segment");
    g.sample_size(10);
    for (name, mesh) in scans() {
        // the default cut (boxes of voxels) and VHACD's convex pieces, the one it replaced,
        // on the same scan in the same run
        for method in Method::ALL {
            let params = SegmentParams {
                method,
                ..Default::default()
            };
            let mut stages = Stages::default();
            let s = segment(&mesh, &params, &name, &mut stages).expect("segments");
            let mut shapes: Vec<&str> = s.parts().map(|p| p.spec.shape.as_str()).collect();
            shapes.sort();
            println!(
                "{name} [{}]: {} triangles -> {} obstacle(s), {} part(s) {:?}, {:.3} s | {}",
                method.name(),
                s.triangles,
                s.obstacles.len(),
                shapes.len(),
                shapes,
                s.seconds,
                stages.0.join(", ")
            );
            g.bench_function(BenchmarkId::new(method.name(), &name), |b| {
                b.iter(|| {
                    segment(&mesh, &params, &name, &mut NullObserver)
                        .expect("segments")
                        .obstacles
                        .len()
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
