//! `tapom bench` end to end: the files it writes, their columns, summary numbers recomputed
//! from the runs table, OMPL logs parsed back, plots as PNG, and shards merged into the
//! same set of runs.

mod common;

use common::{root, tapom};
use std::path::Path;
use tapom::bench::ompl;
use tapom::bench::output::{read_runs, Summary};
use tapom::bench::stats::percentile;
use tapom::bench::Run;

const COLUMNS: &str = "scene,planner,seed,success,time_s,cpu_s,collision_checks,waypoints,joint_path_length,failed_stage,trial,time_limit_s,total_s,simplify_s,iterations,raw_waypoints,recheck_s,checks_per_s,route";

fn bench(out: &Path, extra: &[&str]) -> std::process::Output {
    let o = tapom()
        .current_dir(root())
        .args(["bench", "scenes/window.toml", "scenes/table.toml"])
        .args(["--planners", "tapom,rrt-connect,prm", "--trials", "2"])
        .args(["--time-limit", "3", "--jobs", "2", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .expect("run tapom bench");
    assert!(
        o.status.success(),
        "bench failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn png_size(p: &Path) -> (u32, u32) {
    let b = std::fs::read(p).expect("read png");
    assert_eq!(
        &b[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        p.display()
    );
    assert_eq!(&b[12..16], b"IHDR");
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

/// Checks every output of a bench in `out` that ran `scenes` x `planners` x `trials` at
/// `limit` seconds, and returns its runs.
fn check_outputs(
    out: &Path,
    scenes: &[&str],
    planners: &[&str],
    trials: u32,
    limit: f64,
) -> Vec<Run> {
    // runs.csv: the documented columns, one row per (scene, planner, trial)
    let csv_text = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(csv_text.lines().next(), Some(COLUMNS));
    let runs = read_runs(&out.join("runs.csv")).unwrap();
    assert_eq!(runs.len(), scenes.len() * planners.len() * trials as usize);
    for s in scenes {
        for p in planners {
            let mut seeds: Vec<u64> = runs
                .iter()
                .filter(|r| r.scene == *s && r.planner == *p)
                .map(|r| r.seed)
                .collect();
            seeds.sort();
            assert_eq!(seeds, (0..trials as u64).collect::<Vec<_>>(), "{s} {p}");
        }
    }
    for r in &runs {
        assert_eq!(r.seed, r.trial as u64, "seed = S0 + trial with S0 = 0");
        assert_eq!(r.time_limit_s, limit);
        assert_eq!(r.success, r.failed_stage.is_empty(), "{r:?}");
        assert_eq!(
            r.success,
            r.waypoints.is_some() && r.joint_path_length.is_some()
        );
        assert!(
            r.time_s >= 0.0 && r.total_s >= r.time_s && r.cpu_s > 0.0,
            "{r:?}"
        );
        assert!(r.collision_checks > 0);
        if !r.success && matches!(r.failed_stage.as_str(), "search" | "connection") {
            // a failed search gave up at its share of the limit (the rest is kept for
            // smoothing and the re-check), within scheduling slack
            assert!(
                r.time_s > tapom::planning::SEARCH_SHARE * limit - 0.1 && r.time_s < 3.0 * limit,
                "{r:?}"
            );
        }
    }

    // summary.json: the paper's metrics recomputed from the CSV
    let s: Summary =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s.cells.len(), scenes.len() * planners.len());
    assert_eq!(s.info.trials, trials);
    for c in &s.cells {
        let rs: Vec<_> = runs
            .iter()
            .filter(|r| r.scene == c.scene && r.planner == c.planner)
            .collect();
        assert_eq!(c.trials, rs.len());
        let ok: Vec<_> = rs.iter().filter(|r| r.success).collect();
        assert_eq!(c.successes, ok.len());
        assert!((c.success_rate - ok.len() as f64 / rs.len() as f64).abs() < 1e-12);
        let at_limit: Vec<f64> = rs
            .iter()
            .map(|r| {
                if r.success {
                    r.time_s
                } else {
                    limit.max(r.time_s)
                }
            })
            .collect();
        let avg = at_limit.iter().sum::<f64>() / at_limit.len() as f64;
        assert!((c.avg_time_s - avg).abs() < 1e-9, "{c:?}");
        match c.avg_success_time_s {
            Some(t) => {
                let m = ok.iter().map(|r| r.time_s).sum::<f64>() / ok.len() as f64;
                assert!((t - m).abs() < 1e-9);
            }
            None => assert!(ok.is_empty()),
        }
        assert!((c.median_time_s - percentile(&at_limit, 0.5)).abs() < 1e-9);
        assert!((c.p90_time_s - percentile(&at_limit, 0.9)).abs() < 1e-9);
    }
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert_eq!(md.matches("| planner | success |").count(), scenes.len());
    for p in planners {
        assert!(md.contains(&format!("| {p} | ")), "{p}: {md}");
    }

    // OMPL logs parse back and hold the CSV's numbers
    for scene in scenes {
        let text = std::fs::read_to_string(out.join("ompl").join(format!("{scene}.log"))).unwrap();
        let log = ompl::parse(&text).unwrap_or_else(|e| panic!("{scene}.log: {e}"));
        assert_eq!(log.library, "tapom");
        assert_eq!(log.experiment, *scene);
        assert_eq!(log.time_limit_s, limit);
        assert_eq!(log.runs_per_planner, trials as usize);
        let names: Vec<&str> = log.planners.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, planners);
        for p in &log.planners {
            assert!(p
                .properties
                .iter()
                .any(|(n, t)| n == "solution_length" && t == "REAL"));
            let times = p.column("time").unwrap();
            let solved = p.column("solved").unwrap();
            let seeds = p.column("seed").unwrap();
            let rs: Vec<_> = runs
                .iter()
                .filter(|r| r.scene == *scene && r.planner == p.name)
                .collect();
            assert_eq!(times.len(), rs.len());
            for (i, r) in rs.iter().enumerate() {
                let t: f64 = times[i].unwrap().parse().unwrap();
                assert!((t - r.time_s).abs() < 1e-9);
                assert_eq!(solved[i], Some(if r.success { "1" } else { "0" }));
                assert_eq!(seeds[i], Some(r.seed.to_string().as_str()));
            }
        }
    }

    // plots: one per scene and one of all, one row per scene
    let (w1, h1) = png_size(&out.join("plots").join(format!("{}.png", scenes[0])));
    let (w2, h2) = png_size(&out.join("plots").join("all.png"));
    assert_eq!((w1, w2), (1500, 1500));
    assert_eq!(h2, scenes.len() as u32 * h1);
    runs
}

#[test]
fn bench_writes_every_output_and_the_numbers_agree() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("full");
    let o = bench(&out, &[]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("## window") && stdout.contains("## table"),
        "{stdout}"
    );
    let runs = check_outputs(
        &out,
        &["window", "table"],
        &["tapom", "rrt-connect", "prm"],
        2,
        3.0,
    );

    // two shards cover the same runs, and merge joins them
    let s0 = dir.path().join("s0");
    let s1 = dir.path().join("s1");
    bench(&s0, &["--shard", "0/2"]);
    bench(&s1, &["--shard", "1/2"]);
    let (n0, n1) = (
        read_runs(&s0.join("runs.csv")).unwrap().len(),
        read_runs(&s1.join("runs.csv")).unwrap().len(),
    );
    assert_eq!((n0, n1), (6, 6));
    let merged = dir.path().join("merged");
    let o = tapom()
        .args(["bench", "merge"])
        .arg(&s0)
        .arg(&s1)
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let key = |r: &Run| (r.scene.clone(), r.planner.clone(), r.seed);
    let mut a: Vec<_> = runs.iter().map(key).collect();
    let mut b: Vec<_> = read_runs(&merged.join("runs.csv"))
        .unwrap()
        .iter()
        .map(key)
        .collect();
    a.sort();
    b.sort();
    assert_eq!(a, b);
    let ms: Summary =
        serde_json::from_str(&std::fs::read_to_string(merged.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(ms.info.shard, "merged");
    assert_eq!(ms.cells.len(), 6);
    assert!(ms.cells.iter().all(|c| c.trials == 2));
    assert!(merged.join("ompl/window.log").exists() && merged.join("plots/all.png").exists());
    // merging a folder with itself is refused: the runs overlap
    let o = tapom()
        .args(["bench", "merge"])
        .arg(&s0)
        .arg(&s0)
        .arg("--out")
        .arg(dir.path().join("bad"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("overlap"));
}

#[test]
fn sweeps_label_variants_and_bad_arguments_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let o = tapom()
        .current_dir(root())
        .args([
            "bench",
            "scenes/window.toml",
            "--planners",
            "tapom",
            "--trials",
            "1",
        ])
        .args([
            "--time-limit",
            "5",
            "--sweep",
            "alpha=0.5,2",
            "--param",
            "gamma=2",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let runs = read_runs(&out.join("runs.csv")).unwrap();
    let labels: Vec<&str> = runs.iter().map(|r| r.planner.as_str()).collect();
    assert_eq!(labels, ["tapom alpha=0.5", "tapom alpha=2"]);
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("overrides gamma=2"), "{md}");

    for (args, needle) in [
        (vec!["--shard", "2/2"], "--shard"),
        (vec!["--planners", "rrt-conect"], "rrt-conect"),
        (vec!["--param", "alpah=1"], "alpah"),
        (vec!["--param", "n_key=2.5"], "whole number"),
        (vec!["--sweep", "alpha="], "at least one value"),
        (vec!["--time-limit", "0"], "--time-limit"),
        (vec!["--trials", "0"], "--trials"),
    ] {
        let o = tapom()
            .current_dir(root())
            .args(["bench", "scenes/window.toml", "--out"])
            .arg(dir.path().join("never"))
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    assert!(!dir.path().join("never").exists(), "bad input wrote output");
    // a scene that does not exist is named
    let o = tapom()
        .args(["bench", "no/such.toml", "--out"])
        .arg(dir.path().join("never"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no/such.toml"));
}

/// The acceptance run, `tapom bench scenes/*.toml --trials 2 --time-limit 5`, which
/// `.ci/run` makes before the tests and points `TAPOM_BENCH_DIR` at; skipped without it.
#[test]
fn the_ci_bench_of_every_scene_and_planner_is_complete() {
    let Some(dir) = std::env::var_os("TAPOM_BENCH_DIR") else {
        assert!(
            std::env::var_os("TAPOM_CI").is_none(),
            "TAPOM_CI is set but TAPOM_BENCH_DIR is not: .ci/run runs the bench first"
        );
        eprintln!("skipping: TAPOM_BENCH_DIR is not set (run `tapom bench scenes/*.toml --trials 2 --time-limit 5 --out DIR` and set it to DIR)");
        return;
    };
    let files = tapom::scene::scene_files(&root().join("scenes"));
    let stems: Vec<String> = files
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    let scenes: Vec<&str> = stems.iter().map(String::as_str).collect();
    let planners: Vec<&str> = tapom::planning::PlannerKind::ALL
        .iter()
        .map(|k| k.name())
        .collect();
    let runs = check_outputs(Path::new(&dir), &scenes, &planners, 2, 5.0);
    // the bundled scenes are all solvable. TAPOM solves at least 90 % of its runs within
    // 5 s (BENCHMARKS.md: 20/20 at 10 s on every paper and hard scene), and never fewer
    // than RRT-Connect over the whole bench; it solves the two hard scenes with a single
    // opening every time (about 0.1 s each), where RRT-Connect fails most 10 s runs
    let solved = |planner: &str, scene: Option<&str>| {
        runs.iter()
            .filter(|r| r.planner == planner && r.success)
            .filter(|r| scene.is_none_or(|s| r.scene == s))
            .count()
    };
    let (tapom, rrtc) = (solved("tapom", None), solved("rrt-connect", None));
    eprintln!(
        "tapom solved {tapom}, rrt-connect {rrtc} of {} runs within 5 s",
        2 * scenes.len()
    );
    assert!(
        tapom as f64 >= 0.9 * (2 * scenes.len()) as f64,
        "tapom solved {tapom} of {}",
        2 * scenes.len()
    );
    assert!(tapom >= rrtc, "tapom {tapom} < rrt-connect {rrtc}");
    for hard in ["deep_hole", "double_wall"] {
        assert_eq!(solved("tapom", Some(hard)), 2, "{hard}");
    }
}
