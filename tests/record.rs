//! The rerun recording of a planning run holds the scene, the topology, the low level and the
//! trajectory under the documented entity paths (feature `rerun`).
#![cfg(feature = "rerun")]

mod common;

use tapom::planning::{self, PlanOptions, PlannerKind};
use tapom::record::{Contents, Recorder};
use tapom::Scene;

#[test]
fn a_planning_run_is_recorded_under_stable_paths() {
    // RERUN=off would silently disable logging
    std::env::remove_var("RERUN");
    let scene = Scene::load(common::scene_path("window_grid.toml")).unwrap();
    let checker = scene.checker();
    let mut params = scene.params.clone();
    params.b_min_iters = 300;
    // TAPOM's own stages, which this test expects in the recording (the direct probe would
    // end this easy run before the high level)
    params.direct_probe_iters = 0;
    let (mut rec, storage) = Recorder::to_memory(&scene).unwrap();
    let opts = PlanOptions::new(PlannerKind::Tapom, 2);
    let report = planning::plan(&scene, &checker, &params, &opts, &mut rec);
    assert!(report.success);
    let traj = report.trajectory.as_ref().unwrap();
    rec.log_trajectory(traj, &checker);
    rec.finish().unwrap();

    // rows per entity path
    let contents = Contents::from_messages(storage.take()).unwrap();
    let rows = &contents.rows;
    // the blueprint travels with the recording: a viewport, its containers and views
    assert!(
        contents.blueprint.iter().any(|p| p == "/viewport"),
        "{:?}",
        contents.blueprint
    );
    assert!(
        contents
            .blueprint
            .iter()
            .filter(|p| p.starts_with("/view/"))
            .count()
            >= 5
    );
    assert!(rows.contains_key("/topology/graph"));
    let has = |p: &str| rows.contains_key(p);
    let count = |f: &dyn Fn(&str) -> bool| rows.keys().filter(|k| f(k)).count();
    assert!(
        has("/scene/obstacles/grid/boxes"),
        "{:?}",
        rows.keys().collect::<Vec<_>>()
    );
    assert!(has("/scene/robot_start/capsules") && has("/scene/robot_goal/boxes"));
    let topo = tapom::topology::analyze(
        &scene,
        &checker,
        &params,
        2,
        &mut tapom::events::NullObserver,
    );
    // one entity per channel (plus its normal and weight below it)
    assert_eq!(
        count(&|k| k.starts_with("/topology/channels/") && k.matches('/').count() == 3),
        topo.channels.len()
    );
    assert_eq!(
        count(&|k| k.starts_with("/topology/loops/")),
        topo.loops.len()
    );
    assert_eq!(
        count(&|k| k.starts_with("/topology/contacts/")),
        topo.contacts.contacts.len()
    );
    // one contact-graph edge per contact (every contact is between two named parts)
    assert_eq!(
        count(&|k| k.starts_with("/topology/contact_graph/")),
        topo.contacts.contacts.len()
    );
    assert!(has("/topology/paths") && has("/topology/best_path"));
    assert!(has("/low_level/priorities"));
    assert!(count(&|k| k.starts_with("/low_level/keyframes/")) > 0);
    assert!(count(&|k| k.starts_with("/low_level/trees/")) > 0);
    assert!(has("/low_level/segments"));
    // one trajectory point per waypoint
    assert_eq!(rows["/trajectory/robot/capsules"], traj.points.len());
    assert_eq!(rows["/trajectory/clearance"], traj.points.len());
    assert_eq!(count(&|k| k.starts_with("/trajectory/joints/")), 6);
}

/// The `rerun` command line (from `pip install rerun-sdk==0.36.3`), if present: `$TAPOM_RERUN_CLI`
/// or `rerun` on the PATH. CI sets `TAPOM_CI`, which turns a missing CLI into a failure.
fn rerun_cli() -> Option<std::path::PathBuf> {
    let cand = std::env::var_os("TAPOM_RERUN_CLI")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| "rerun".into());
    let ok = std::process::Command::new(&cand)
        .arg("--version")
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if ok {
        return Some(cand);
    }
    if std::env::var_os("TAPOM_CI").is_some() {
        panic!(
            "the rerun CLI ({}) is missing; .ci/run installs rerun-sdk==0.36.3",
            cand.display()
        );
    }
    eprintln!("skipping `rerun rrd verify`: no rerun CLI (pip install rerun-sdk==0.36.3, or set TAPOM_RERUN_CLI)");
    None
}

/// `tapom plan SCENE --rrd FILE` for every bundled scene: every scene is solved, and its file
/// decodes with rerun's reader, has the blueprint, one channel entity per channel `tapom
/// topology --json` reports, and one trajectory row per waypoint; the rerun CLI verifies it
/// when present.
///
/// The default seed with iteration budgets makes each run the same work on any machine, so
/// the 600 s limit is only a ceiling (over 30 times the slowest run here). Measured in the debug test build on
/// 2 cores, two scenes at a time: every scene under 1 s except ra (2-4 s) and pd (10-18 s
/// depending on the load; 9 s alone, 912 718 iterations).
#[test]
fn every_bundled_scene_records_a_file_that_reads_back() {
    std::env::remove_var("RERUN");
    let cli = rerun_cli();
    let dir = tempfile::tempdir().unwrap();
    let scenes = tapom::scene::scene_files(&common::root().join("scenes"));
    assert!(scenes.len() >= 6);
    let check = |scene: &std::path::Path| {
        let stem = scene.file_stem().unwrap().to_string_lossy().to_string();
        let file = dir.path().join(format!("{stem}.rrd"));
        let topo = common::tapom_json([
            std::ffi::OsStr::new("topology"),
            scene.as_os_str(),
            std::ffi::OsStr::new("--json"),
        ]);
        let channels = topo["channels"].as_array().unwrap().len();
        let t = std::time::Instant::now();
        let o = common::tapom()
            .arg("plan")
            .arg(scene)
            .args(["--json", "--time-limit", "600", "--rrd"])
            .arg(&file)
            .output()
            .unwrap();
        let wall = t.elapsed().as_secs_f64();
        let plan: serde_json::Value = serde_json::from_slice(&o.stdout)
            .unwrap_or_else(|e| panic!("{stem}: {e}: {}", String::from_utf8_lossy(&o.stderr)));
        eprintln!(
            "{stem}: success {}, planner {:.2} s, tapom plan {wall:.2} s",
            plan["success"], plan["time_s"]
        );
        assert_eq!(
            plan["success"], true,
            "{stem}: no path within 600 s (stage {}, {})",
            plan["stage"], plan["info"]
        );
        let c = Contents::read(&file).unwrap_or_else(|e| panic!("{stem}: {e}"));
        assert!(c.blueprint.iter().any(|p| p == "/viewport"), "{stem}");
        assert!(
            c.count(|k| k.starts_with("/scene/obstacles/")) > 0,
            "{stem}"
        );
        assert_eq!(
            c.count(|k| k.starts_with("/topology/channels/") && k.matches('/').count() == 3),
            channels,
            "{stem}"
        );
        let n = plan["waypoints"].as_u64().unwrap() as usize;
        assert!(n >= 2, "{stem}: {n} waypoints");
        assert_eq!(c.rows.get("/trajectory/robot/capsules"), Some(&n), "{stem}");
        assert_eq!(c.rows.get("/trajectory/clearance"), Some(&n), "{stem}");
        if let Some(cli) = &cli {
            let v = std::process::Command::new(cli)
                .args(["rrd", "verify"])
                .arg(&file)
                .output()
                .unwrap();
            assert!(
                v.status.success(),
                "{stem}: rerun rrd verify: {}{}",
                String::from_utf8_lossy(&v.stdout),
                String::from_utf8_lossy(&v.stderr)
            );
        }
        stem
    };
    // two at a time: the planner is single-threaded
    let results: Vec<String> = std::thread::scope(|s| {
        let check = &check;
        let (a, b): (Vec<_>, Vec<_>) = scenes.iter().enumerate().partition(|(i, _)| i % 2 == 0);
        let ha = s.spawn(move || a.iter().map(|(_, p)| check(p)).collect::<Vec<_>>());
        let hb = s.spawn(move || b.iter().map(|(_, p)| check(p)).collect::<Vec<_>>());
        let mut r = ha.join().unwrap();
        r.extend(hb.join().unwrap());
        r
    });
    // each check asserted its scene was solved and recorded
    assert_eq!(results.len(), scenes.len());
    eprintln!("recorded {} scenes, each with a trajectory", results.len());
}

/// `tapom plan --connect ADDR` streams to a live rerun server: `rerun --save FILE --port P`
/// receives the stream and writes it; the file holds the same recording as `--rrd` would.
#[test]
fn connect_streams_a_run_to_a_live_viewer() {
    std::env::remove_var("RERUN");
    let Some(cli) = rerun_cli() else { return };
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("live.rrd");
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let mut server = std::process::Command::new(&cli);
    server
        .arg("--save")
        .arg(&file)
        .args(["--port", &port.to_string()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null());
    // A job started in the background by a shell without job control (`bash .ci/run &`)
    // inherits SIGINT ignored, and Python (the `rerun` wrapper) then keeps it ignored, so
    // the Ctrl-C below would never end it. The server gets the default action back.
    // SAFETY: between fork and exec, only the async-signal-safe signal() is called
    unsafe {
        use std::os::unix::process::CommandExt;
        server.pre_exec(|| {
            libc::signal(libc::SIGINT, libc::SIG_DFL);
            Ok(())
        });
    }
    let mut server = server.spawn().unwrap();
    let t0 = std::time::Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(t0.elapsed().as_secs() < 60, "rerun --save never listened");
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    let o = common::tapom()
        .args(["plan", "--json", "--connect"])
        .arg(format!("rerun+http://127.0.0.1:{port}/proxy"))
        .arg(common::scene_path("window.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let plan: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let n = plan["waypoints"].as_u64().unwrap() as usize;
    // rerun writes the file as data arrives: wait until it holds the whole trajectory (the
    // last thing tapom logs) before Ctrl-C ends the server, instead of hoping a pause is
    // long enough. The deadline is generous; reaching it fails the test.
    let complete = |c: &Contents| {
        c.rows.get("/trajectory/robot/capsules") == Some(&n)
            && c.rows.get("/trajectory/clearance") == Some(&n)
    };
    let t0 = std::time::Instant::now();
    loop {
        if Contents::read(&file).is_ok_and(|c| complete(&c)) {
            break;
        }
        assert!(
            t0.elapsed().as_secs() < 120,
            "rerun --save never wrote the whole run to {}",
            file.display()
        );
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    // SAFETY: kill sends a signal to the child we spawned; no memory is involved
    unsafe { libc::kill(server.id() as i32, libc::SIGINT) };
    let t0 = std::time::Instant::now();
    let exited = loop {
        if let Some(status) = server.try_wait().unwrap() {
            break status;
        }
        if t0.elapsed().as_secs() > 30 {
            let _ = server.kill();
            panic!("rerun --save did not exit within 30 s of SIGINT");
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    };
    // 130 (128 + SIGINT) is how rerun reports the interrupt it handled
    assert!(
        exited.success() || exited.code() == Some(130),
        "rerun --save exited with {exited}"
    );
    // the file as the server left it after a clean exit
    let c = Contents::read(&file).unwrap();
    assert!(c.blueprint.iter().any(|p| p == "/viewport"));
    assert!(c.count(|k| k.starts_with("/topology/channels/")) >= 1);
    assert!(complete(&c));
}
