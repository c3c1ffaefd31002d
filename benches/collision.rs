//! Checks per second of the fast checker beside the parry reference, on every bundled scene
//! (`cargo bench --no-default-features --bench collision`), one thread:
//!
//! - state checks on uniform states and on states near contact (a planner's states in a
//!   narrow passage);
//! - certified edges of up to 0.1 rad from free states, and discrete edges at 5e-3 rad.
//!
//! `-- --soundness N` instead runs the property checks at scale: N uniform plus N
//! near-contact states per scene against the reference, N certified 0.1 rad edges per scene
//! against the dense re-check at 1e-4 rad (`tests/fast_checker.rs` is the CI-sized run), and
//! N / 10 timed cubics per scene (the certified re-check of a timed motion,
//! `trajectory::certified_check_motion`) against the dense re-check of the same curve. A
//! plain `main`, not criterion: the inputs are fixed per scene and timed whole.
//! `TAPOM_BENCH_SCENE=name` runs only the scenes whose file name holds it, `TAPOM_BENCH_ONLY=
//! random|near|certified|discrete` only that column, and `TAPOM_BENCH_NO_REFERENCE=1` leaves
//! the parry reference out, and `TAPOM_BENCH_PASSES=N` times N passes instead of 3 (for
//! profiling the fast checker alone).

use rand::{Rng, SeedableRng};
use std::time::Instant;
use tapom::collision::samples::{near_contact_states, random_states, short_edges};
use tapom::collision::{Checker, MotionCheck};
use tapom::trajectory::{certified_check_motion, dense_check, dense_check_motion, OnInvalid};
use tapom::Scene;

fn scenes() -> Vec<Scene> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    tapom::scene::scene_files(&dir)
        .into_iter()
        .filter(|p| {
            // TAPOM_BENCH_SCENE: only the scenes whose file name holds it (for profiling)
            let only = std::env::var("TAPOM_BENCH_SCENE").unwrap_or_default();
            p.file_stem()
                .is_some_and(|n| n.to_string_lossy().contains(&only))
        })
        .filter_map(|p| Scene::load(&p).ok())
        .collect()
}

/// Items per second: the best of three timed passes over `items` (the machine is shared).
fn rate<T>(items: &[T], mut f: impl FnMut(&T) -> bool) -> f64 {
    let mut best = f64::INFINITY;
    let mut sink = 0usize;
    // TAPOM_BENCH_PASSES: more passes, for a profiler to see the timed part
    let passes = std::env::var("TAPOM_BENCH_PASSES")
        .ok()
        .and_then(|p| p.parse().ok())
        .unwrap_or(3usize);
    for _ in 0..passes {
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

fn throughput(scenes: &[Scene]) {
    println!(
        "{:<12} | {:>22} | {:>22} | {:>22} | {:>22} | certified edges",
        "states/s",
        "random: fast / parry",
        "near: fast / parry",
        "certified 0.1 rad",
        "discrete 5e-3 rad"
    );
    let cert = MotionCheck::CERTIFIED;
    let disc = MotionCheck::Discrete { resolution: 5e-3 };
    for scene in scenes {
        let c: Checker = scene.checker();
        let r = c.reference();
        let random = random_states(&c, 20_000, 1);
        let near = near_contact_states(&c, 20_000, 2);
        let edges = short_edges(&c, 2_000, 0.1, 3);
        // for profiling: TAPOM_BENCH_ONLY=random|near|certified|discrete times only that
        // column, TAPOM_BENCH_NO_REFERENCE=1 leaves parry out (its columns print 0)
        let only = std::env::var("TAPOM_BENCH_ONLY").unwrap_or_default();
        let reference = std::env::var_os("TAPOM_BENCH_NO_REFERENCE").is_none();
        let want = |col: &str| only.is_empty() || only == col;
        let time = |col: &str, run: &mut dyn FnMut() -> f64| if want(col) { run() } else { 0.0 };
        // the same for parry's column
        let parry = |col: &str, run: &mut dyn FnMut() -> f64| {
            if reference {
                time(col, run)
            } else {
                0.0
            }
        };
        let fr = time("random", &mut || rate(&random, |q| c.is_valid(q)));
        let rr = parry("random", &mut || rate(&random[..4000], |q| r.is_valid(q)));
        let near_ref = &near[..4000.min(near.len())];
        let fne = time("near", &mut || rate(&near, |q| c.is_valid(q)));
        let rne = parry("near", &mut || rate(near_ref, |q| r.is_valid(q)));
        let on = |a: &Vec<f64>, b: &Vec<f64>, mode| c.motion_valid(a, b, mode);
        let on_ref = |a: &Vec<f64>, b: &Vec<f64>, mode| r.motion_valid(a, b, mode);
        let fc = time("certified", &mut || rate(&edges, |(a, b)| on(a, b, cert)));
        let rc = parry("certified", &mut || {
            rate(&edges[..200], |(a, b)| on_ref(a, b, cert))
        });
        let fd = time("discrete", &mut || rate(&edges, |(a, b)| on(a, b, disc)));
        let rd = parry("discrete", &mut || {
            rate(&edges[..200], |(a, b)| on_ref(a, b, disc))
        });
        // evaluated states per certified edge (the end state included), and how many it
        // proves free
        c.reset_counters();
        let free = edges
            .iter()
            .filter(|(a, b)| c.motion_valid(a, b, cert))
            .count();
        let per_edge = c.counters().states as f64 / edges.len() as f64;
        println!(
            "{:<12} | {:>9} / {:>7} {:>4.0}x | {:>9} / {:>7} {:>4.0}x | {:>9} / {:>7} {:>4.0}x | {:>9} / {:>7} {:>4.0}x | {:>5.1} states/edge, {:>4} of {} free",
            scene.name,
            m(fr),
            m(rr),
            fr / rr,
            m(fne),
            m(rne),
            fne / rne,
            m(fc),
            m(rc),
            fc / rc,
            m(fd),
            m(rd),
            fd / rd,
            per_edge,
            free,
            edges.len()
        );
    }
}

fn soundness(scenes: &[Scene], n: usize) {
    let (mut states, mut disagree, mut edges, mut accepted, mut refused) = (0, 0, 0, 0, 0);
    let (mut total_curves, mut total_curves_acc, mut total_curves_bad) = (0, 0, 0);
    for scene in scenes {
        let c = scene.checker();
        let r = c.reference();
        let mut qs = random_states(&c, n, 11);
        qs.extend(near_contact_states(&c, n, 12));
        let d = qs.iter().filter(|q| c.is_valid(q) != r.is_valid(q)).count();
        let es = short_edges(&c, n, 0.1, 13);
        let mut acc = 0;
        let mut bad = 0;
        for (a, b) in &es {
            if c.motion_valid(a, b, MotionCheck::CERTIFIED) {
                acc += 1;
                if !dense_check(&c, &[a.clone(), b.clone()], 1e-4).valid {
                    bad += 1;
                    println!(
                        "  {}: certified edge refused densely: {a:?} -> {b:?}",
                        scene.name
                    );
                }
            }
        }
        // timed cubics between the same end points: end velocities (per unit of the
        // segment's time) of up to twice each joint's motion plus 0.05 rad, so the curve
        // bows away from its chord by up to about half the chord
        let mut rng = rand_pcg::Pcg64::seed_from_u64(14);
        let (mut curves, mut curves_acc, mut curves_bad) = (0, 0, 0);
        for (a, b) in es.iter().take((es.len() / 10).max(1)) {
            let mut vel = || -> Vec<f64> {
                a.iter()
                    .zip(b)
                    .map(|(x, y)| {
                        (y - x) * rng.random_range(-2.0..2.0) + rng.random_range(-0.05..0.05)
                    })
                    .collect()
            };
            let tr = tapom::trajectory::Trajectory {
                joint_names: c.robot.joint_names(),
                points: vec![a.clone(), b.clone()],
                times: Some(vec![0.0, 1.0]),
                velocities: Some(vec![vel(), vel()]),
                accelerations: None,
            };
            curves += 1;
            let certified = certified_check_motion(&c, &tr, OnInvalid::Stop, None)
                .is_some_and(|(r, _)| r.valid);
            if certified {
                curves_acc += 1;
                let dense = dense_check_motion(&c, &tr, 1e-4, OnInvalid::Stop, None)
                    .is_some_and(|(r, _)| r.valid);
                if !dense {
                    curves_bad += 1;
                    println!("  {}: certified cubic refused densely: {tr:?}", scene.name);
                }
            }
        }
        println!(
            "{:<12} {} states, {} answered differently by parry; {} edges, {} certified, {} refused by the dense re-check; {} cubics, {} certified, {} refused by the dense re-check",
            scene.name,
            qs.len(),
            d,
            es.len(),
            acc,
            bad,
            curves,
            curves_acc,
            curves_bad
        );
        total_curves += curves;
        total_curves_acc += curves_acc;
        total_curves_bad += curves_bad;
        states += qs.len();
        disagree += d;
        edges += es.len();
        accepted += acc;
        refused += bad;
    }
    println!(
        "all scenes: {states} states, {disagree} answered differently by parry (near contact, where parry's GJK is off: see tests/fast_checker.rs); {edges} edges, {accepted} certified, {refused} refused by the dense re-check at 1e-4 rad; {total_curves} timed cubics, {total_curves_acc} certified, {total_curves_bad} refused by the dense re-check"
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scenes = scenes();
    if let Some(i) = args.iter().position(|a| a == "--soundness") {
        let n = args
            .get(i + 1)
            .and_then(|s| s.parse().ok())
            .unwrap_or(70_000);
        soundness(&scenes, n);
    } else if !args.iter().any(|a| a == "--list") {
        throughput(&scenes);
    }
}
