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
