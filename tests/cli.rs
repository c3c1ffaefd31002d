//! The command line end to end: `info`, `check` and `ik` on the bundled window scene.

mod common;

use common::{scene_path, tapom, tapom_json, temp_files};
use std::ffi::OsString;
use tapom::trajectory::Trajectory;
use tapom::Scene;

#[test]
fn info_json_reports_robot_object_and_query() {
    let v = tapom_json([
        OsString::from("info"),
        "--json".into(),
        scene_path("window.toml").into(),
    ]);
    assert_eq!(v["robot"]["dof"], 6);
    assert_eq!(v["robot"]["tip"], "tool0");
    assert_eq!(v["robot"]["ik"], "closed-form UR (ur5e)");
    assert_eq!(v["parts"], 4);
    assert_eq!(v["start"]["valid"], true);
    assert_eq!(v["goal"]["valid"], true);
    // the goal puts the object centre at (0.64, 0, 0.45), through the window
    let c = &v["goal"]["object"]["xyz"];
    for (i, want) in [0.64, 0.0, 0.45].iter().enumerate() {
        assert!(
            (c[i].as_f64().unwrap() - want).abs() < 1e-3,
            "object centre {c}"
        );
    }
}

#[test]
fn check_accepts_a_free_path_and_reports_the_first_collision() {
    let scene = Scene::load(scene_path("window.toml")).unwrap();
    let names = scene.robot.joint_names();
    // a small free wiggle around the start and back
    let mut mid = scene.start.clone();
    mid[5] += 0.3;
    let free = Trajectory {
        joint_names: names.clone(),
        points: vec![scene.start.clone(), mid.clone(), scene.start.clone()],
        ..Default::default()
    };
    // straight from start to goal: the rod sweeps through the frame's left bar
    let straight = Trajectory {
        joint_names: names,
        points: vec![scene.start.clone(), scene.goal.clone()],
        times: Some(vec![0.0, 2.0]),
        ..Default::default()
    };
    let dir = temp_files(&[]);
    free.save(&dir.path().join("free.json")).unwrap();
    straight.save(&dir.path().join("straight.json")).unwrap();

    let run = |f: &str, extra: &[&str]| {
        let out = tapom()
            .arg("check")
            .arg(scene_path("window.toml"))
            .arg(dir.path().join(f))
            .args(extra)
            .output()
            .unwrap();
        (
            out.status.code().unwrap(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
        )
    };
    let (code, text) = run("free.json", &["--any-endpoints", "--json"]);
    assert_eq!(code, 0, "{text}");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["collision_free"], true);
    // 0.3 rad twice at 1e-4 rad: 6000 states plus the first
    assert_eq!(v["states_checked"], 6001);
    // the free path does not reach the goal: without --any-endpoints it is not a solution
    let (code, text) = run("free.json", &[]);
    assert_eq!(code, 1);
    assert!(text.contains("not query.goal"), "{text}");

    let (code, text) = run("straight.json", &["--json"]);
    assert_eq!(code, 1, "{text}");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let bad = &v["first_invalid"];
    assert_eq!(bad["segment"], 0);
    let s = bad["s"].as_f64().unwrap();
    assert!(s > 0.0 && s < 1.0, "{bad}");
    assert_eq!(bad["status"]["status"], "collision");
    // every state before the reported one was fine: re-check the prefix
    let checker = scene.checker();
    let q_before: Vec<f64> = scene
        .start
        .iter()
        .zip(&scene.goal)
        .map(|(a, b)| a + (b - a) * (s - 2e-4))
        .collect();
    assert!(checker.is_valid(&q_before));
    let prefix = tapom::trajectory::dense_check(&checker, &[scene.start.clone(), q_before], 1e-4);
    assert!(prefix.valid, "{:?}", prefix.first_invalid);
}

#[test]
fn ik_lists_every_branch_with_validity() {
    let mut args: Vec<OsString> = vec!["ik".into(), scene_path("window.toml").into()];
    args.extend(
        [
            "--object", "--xyz", "0.64", "0", "0.45", "--rpy", "3.14159", "0", "0", "--json",
        ]
        .map(OsString::from),
    );
    let v = tapom_json(args);
    let sols = v["solutions"].as_array().unwrap();
    assert_eq!(sols.len(), 8);
    assert_eq!(sols.iter().filter(|s| s["valid"] == true).count(), 2, "{v}");
}

#[test]
fn urdf_meshes_become_convex_hulls() {
    // a ROS-style description: package:// paths to an STL and an OBJ next to the URDF
    let dir = temp_files(&[(
        "my_robot/meshes/cart.obj",
        "v -0.25 -0.25 -0.25\nv 0.25 -0.25 -0.25\nv 0.25 0.25 -0.25\nv -0.25 0.25 -0.25\nv -0.25 -0.25 0.25\nv 0.25 -0.25 0.25\nv 0.25 0.25 0.25\nv -0.25 0.25 0.25\nf 1 2 3\nf 1 3 4\nf 5 6 7\nf 5 7 8\n",
    )]);
    // binary STL of a tetrahedron for the tool link
    let tri = |a: [f32; 3], b: [f32; 3], c: [f32; 3]| stl_io::Triangle {
        normal: stl_io::Normal::new([0.0, 0.0, 1.0]),
        vertices: [
            stl_io::Vertex::new(a),
            stl_io::Vertex::new(b),
            stl_io::Vertex::new(c),
        ],
    };
    let (p0, p1, p2, p3) = (
        [0.0, 0.0, 0.0],
        [0.1, 0.0, 0.0],
        [0.0, 0.1, 0.0],
        [0.0, 0.0, 0.1],
    );
    let mesh = [
        tri(p0, p1, p2),
        tri(p0, p1, p3),
        tri(p0, p2, p3),
        tri(p1, p2, p3),
    ];
    let mut f = std::fs::File::create(dir.path().join("my_robot/meshes/tool.stl")).unwrap();
    stl_io::write_stl(&mut f, mesh.iter()).unwrap();
    let urdf = common::SLIDER_URDF
        .replace("<box size=\"0.5 0.5 0.5\"/>", "<mesh filename=\"package://my_robot/meshes/cart.obj\"/>")
        .replace("<link name=\"tool\"/>", "<link name=\"tool\"><collision><geometry><mesh filename=\"package://my_robot/meshes/tool.stl\" scale=\"2 2 2\"/></geometry></collision></link>");
    std::fs::create_dir_all(dir.path().join("my_robot/urdf")).unwrap();
    std::fs::write(dir.path().join("my_robot/urdf/slider.urdf"), urdf).unwrap();
    let robot =
        tapom::robot::Robot::from_urdf(&dir.path().join("my_robot/urdf/slider.urdf"), "tool")
            .expect("mesh URDF loads");
    let cart = &robot.links[robot.link_index("cart").unwrap()];
    let tapom::geometry::Primitive::ConvexHull { points } = &cart.collision[0].1 else {
        panic!("cart is not a hull")
    };
    assert_eq!(points.len(), 8);
    let tool = &robot.links[robot.link_index("tool").unwrap()];
    let tapom::geometry::Primitive::ConvexHull { points } = &tool.collision[0].1 else {
        panic!("tool is not a hull")
    };
    let max = points.iter().map(|p| p[0]).fold(0.0, f64::max);
    assert!((max - 0.2).abs() < 1e-6, "scale applied: {max}");
}

/// `plan --joint-trajectory FILE --rate HZ` writes a ROS JointTrajectory that `tapom check`
/// reads back and accepts: samples every 1/rate s from 0, the last exactly at the end (the
/// plan's duration, to the nanosecond), the ends at rest on query.start and query.goal. The
/// `--out` file (every grid point) passes too, with the same duration.
#[test]
fn a_written_joint_trajectory_round_trips_through_check() {
    let dir = temp_files(&[]);
    let jt = dir.path().join("window_jt.json");
    let out = dir.path().join("window.json");
    let plan = tapom_json([
        OsString::from("plan"),
        scene_path("window.toml").into(),
        "--json".into(),
        "--out".into(),
        out.clone().into(),
        "--joint-trajectory".into(),
        jt.clone().into(),
        "--rate".into(),
        "50".into(),
    ]);
    let duration = plan["duration_s"].as_f64().unwrap();
    assert!(duration > 1.0, "{plan}");
    let text = std::fs::read_to_string(&jt).unwrap();
    let raw: serde_json::Value = serde_json::from_str(&text).unwrap();
    let pts = raw["points"].as_array().unwrap();
    assert_eq!(pts.len(), (duration * 50.0).floor() as usize + 2);
    assert_eq!(pts[1]["time_from_start"]["sec"], 0);
    assert_eq!(pts[1]["time_from_start"]["nanosec"], 20_000_000);
    let last = &pts[pts.len() - 1];
    let t_end = last["time_from_start"]["sec"].as_f64().unwrap()
        + last["time_from_start"]["nanosec"].as_f64().unwrap() * 1e-9;
    assert!((t_end - duration).abs() <= 5e-10, "{t_end} vs {duration}");
    assert!(last["velocities"]
        .as_array()
        .unwrap()
        .iter()
        .all(|v| v == 0.0));
    assert_eq!(raw["joint_names"].as_array().unwrap().len(), 6);
    for file in [&jt, &out] {
        let v = tapom_json([
            OsString::from("check"),
            scene_path("window.toml").into(),
            file.clone().into(),
            "--json".into(),
        ]);
        assert_eq!(v["valid"], true, "{v}");
        assert_eq!(v["within_limits"], true, "{v}");
        assert_eq!(v["interpolation"], "quintic");
        assert!((v["duration_s"].as_f64().unwrap() - duration).abs() < 1e-9);
        // the motion between samples is re-checked at 1e-4 rad: far more states than points
        assert!(v["states_checked"].as_u64().unwrap() > 10 * v["points"].as_u64().unwrap());
    }
    let v = tapom_json([
        OsString::from("check"),
        scene_path("window.toml").into(),
        jt.into(),
        "--json".into(),
    ]);
    assert_eq!(v["format"], "joint_trajectory");
}

/// One JointTrajectory point: time, positions, velocities, accelerations.
type Sample = (f64, Vec<f64>, Vec<f64>, Vec<f64>);

/// A JointTrajectory file as JSON text.
fn joint_trajectory(names: &[String], pts: &[Sample]) -> String {
    let points: Vec<serde_json::Value> = pts
        .iter()
        .map(|(t, q, v, a)| {
            let d = tapom::trajectory::RosDuration::from_secs(*t);
            serde_json::json!({"positions": q, "velocities": v, "accelerations": a,
                "time_from_start": {"sec": d.sec, "nanosec": d.nanosec}})
        })
        .collect();
    serde_json::json!({"joint_names": names, "points": points}).to_string()
}

/// `check` refuses a JointTrajectory that is too fast or collides, and names the problem:
/// the planned one replayed twice as fast (every velocity doubled, every acceleration
/// quadrupled: over the limits), and a slow straight move start -> goal through the
/// window's bar. Malformed files are bad input (exit 2) naming the field.
#[test]
fn check_refuses_a_joint_trajectory_over_the_limits_or_in_collision() {
    let dir = temp_files(&[]);
    let jt = dir.path().join("jt.json");
    let plan = tapom()
        .arg("plan")
        .arg(scene_path("window.toml"))
        .arg("--joint-trajectory")
        .arg(&jt)
        .output()
        .unwrap();
    assert_eq!(plan.status.code(), Some(0));
    let check = |file: &std::path::Path| {
        let o = tapom()
            .arg("check")
            .arg(scene_path("window.toml"))
            .arg(file)
            .output()
            .unwrap();
        (
            o.status.code().unwrap(),
            String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr),
        )
    };
    let traj = Trajectory::load(&jt).unwrap();
    let scene = Scene::load(scene_path("window.toml")).unwrap();
    let names = scene.robot.joint_names();
    let fast: Vec<_> = (0..traj.points.len())
        .map(|i| {
            (
                traj.times.as_ref().unwrap()[i] / 2.0,
                traj.points[i].clone(),
                traj.velocities.as_ref().unwrap()[i]
                    .iter()
                    .map(|v| v * 2.0)
                    .collect(),
                traj.accelerations.as_ref().unwrap()[i]
                    .iter()
                    .map(|a| a * 4.0)
                    .collect(),
            )
        })
        .collect();
    let f = dir.path().join("fast.json");
    std::fs::write(&f, joint_trajectory(&names, &fast)).unwrap();
    let (code, text) = check(&f);
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("collision-free"), "{text}");
    assert!(
        text.contains("INVALID: joint") && text.contains("exceeds the limit"),
        "{text}"
    );

    // 20 s from start to goal on a straight line: slow, but through the bar
    let zero = vec![0.0; 6];
    let straight = [
        (0.0, scene.start.clone(), zero.clone(), zero.clone()),
        (20.0, scene.goal.clone(), zero.clone(), zero.clone()),
    ];
    let f = dir.path().join("straight.json");
    std::fs::write(&f, joint_trajectory(&names, &straight)).unwrap();
    let (code, text) = check(&f);
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("INVALID at segment 0"), "{text}");
    assert!(text.contains("within the limits"), "{text}");

    let bad = [
        (
            joint_trajectory(
                &names,
                &[
                    (0.0, scene.start.clone(), zero.clone(), zero.clone()),
                    (0.0, scene.start.clone(), zero.clone(), zero.clone()),
                ],
            ),
            "`points[1].time_from_start`",
        ),
        (
            joint_trajectory(
                &names,
                &[
                    (0.0, scene.start.clone(), zero.clone(), zero.clone()),
                    (1.0, scene.start.clone(), vec![0.0; 5], zero.clone()),
                ],
            ),
            "`points[1].velocities`",
        ),
        (
            joint_trajectory(
                &names[..5],
                &[(0.0, scene.start[..5].to_vec(), vec![], vec![])],
            ),
            "`joint_names`",
        ),
    ];
    for (text, field) in bad {
        let f = dir.path().join("bad.json");
        std::fs::write(&f, text).unwrap();
        let (code, msg) = check(&f);
        assert_eq!(code, 2, "{msg}");
        assert!(msg.contains(field) && msg.contains("bad.json"), "{msg}");
    }
}

/// `--rate` must be a positive number of samples per second: the error names the flag and
/// the value, before any planning.
#[test]
fn a_bad_rate_is_refused_with_the_flag_and_value() {
    let dir = temp_files(&[]);
    for (rate, shown) in [
        ("0", "0.0"),
        ("-5", "-5.0"),
        ("nan", "NaN"),
        ("1e9", "1000000000.0"),
    ] {
        let o = tapom()
            .arg("plan")
            .arg(scene_path("window.toml"))
            .arg("--joint-trajectory")
            .arg(dir.path().join("jt.json"))
            .args(["--rate", rate])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{rate}: {err}");
        assert!(
            err.contains("`--rate`") && err.contains(&format!("= {shown}:")),
            "{rate}: {err}"
        );
        assert!(!dir.path().join("jt.json").exists());
    }
}

/// `--recheck`: the certified re-check by default, the dense one on request (both named in
/// `info.recheck_mode`, the same path either way); a bad name or resolution exits 2 naming
/// the flag and the value. `tapom check --certified` proves the written motion and says so.
#[test]
fn the_recheck_is_certified_by_default_and_dense_on_request() {
    let dir = temp_files(&[]);
    let plan = |extra: &[&str]| {
        let mut args = vec![
            "plan".to_string(),
            scene_path("window.toml").display().to_string(),
            "--planner".into(),
            "rrt-connect".into(),
            "--json".into(),
        ];
        args.extend(extra.iter().map(|s| s.to_string()));
        tapom_json(args)
    };
    let out = dir.path().join("w.json");
    let out_s = out.display().to_string();
    let certified = plan(&["--out", &out_s]);
    assert_eq!(certified["info"]["recheck_mode"], "certified");
    let dense = plan(&["--recheck", "dense"]);
    assert_eq!(dense["info"]["recheck_mode"], "dense at 0.0001 rad");
    assert_eq!(certified["waypoints"], dense["waypoints"]);
    assert_eq!(certified["joint_path_length"], dense["joint_path_length"]);
    // the dense re-check samples tens of thousands of states; the certified one a few
    // thousand, the timed motion's included
    let (c, d) = (
        certified["collision_checks"].as_u64().unwrap(),
        dense["collision_checks"].as_u64().unwrap(),
    );
    assert!(c * 5 < d, "certified {c} state checks, dense {d}");

    let check = tapom_json([
        "check".to_string(),
        scene_path("window.toml").display().to_string(),
        out_s.clone(),
        "--certified".into(),
        "--json".into(),
    ]);
    assert_eq!(check["valid"], true);
    assert_eq!(check["mode"], "certified");
    assert!(check["resolution"].is_null());

    for (args, flag, shown) in [
        (vec!["--recheck", "sparse"], "`--recheck`", "= \"sparse\":"),
        (
            vec!["--recheck", "dense", "--recheck-resolution", "0"],
            "`--recheck-resolution`",
            "= 0.0:",
        ),
    ] {
        let o = tapom()
            .arg("plan")
            .arg(scene_path("window.toml"))
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(flag) && err.contains(shown), "{args:?}: {err}");
    }
}
