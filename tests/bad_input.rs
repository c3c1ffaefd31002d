//! Every kind of bad input gives an error that names the file, the field and the value, a
//! non-zero exit code, and never a panic.

mod common;

use common::{path_str, tapom, temp_files, SLIDER_URDF};

const UR5E_SCENE: &str = r#"name = "bad"
[robot]
urdf = "UR5E"
tip = "tool0"
[object]
shape = "box"
size = [0.6, 0.04, 0.04]
grasp = { xyz = [0.25, 0, 0.05] }
[[obstacles]]
name = "wall"
[[obstacles.parts]]
name = "plate"
shape = "box"
size = [0.05, 1.0, 1.0]
xyz = [1.5, 0, 0.5]
[query]
start = [0.0811, -2.2468, 1.9743, -1.2983, -1.5708, -3.0605]
goal = [-0.3488, -1.8673, 1.7891, -1.4926, -1.5708, -1.9196]
"#;

fn ur5e_scene() -> String {
    UR5E_SCENE.replace(
        "UR5E",
        &path_str(&common::root().join("assets/robots/ur5e.urdf")),
    )
}

/// Runs `tapom info` on a scene text and returns (exit code, stderr).
fn info_of(scene: &str, extra: &[(&str, &str)]) -> (i32, String) {
    let mut files = vec![("scene.toml", scene)];
    files.extend_from_slice(extra);
    let dir = temp_files(&files);
    let out = tapom()
        .arg("info")
        .arg(dir.path().join("scene.toml"))
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked"), "panic: {err}");
    (out.status.code().unwrap_or(-1), err)
}

/// The error must name the file and contain each of `needles`.
fn assert_error(scene: &str, needles: &[&str]) {
    assert_error_with(scene, &[], needles)
}

fn assert_error_with(scene: &str, extra: &[(&str, &str)], needles: &[&str]) {
    let (code, err) = info_of(scene, extra);
    assert_eq!(code, 2, "exit code for {needles:?}; stderr: {err}");
    assert!(
        err.contains(".toml") || err.contains(".urdf") || err.contains(".srdf"),
        "no file named: {err}"
    );
    for n in needles {
        assert!(err.contains(n), "{n:?} missing from: {err}");
    }
}

#[test]
fn the_good_scene_is_fine() {
    let (code, err) = info_of(&ur5e_scene(), &[]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn malformed_toml() {
    assert_error(
        &ur5e_scene().replace("tip = \"tool0\"", "tip = \"tool0"),
        &["scene.toml", "line"],
    );
}

#[test]
fn missing_field() {
    assert_error(
        &ur5e_scene().replace("tip = \"tool0\"\n", ""),
        &["scene.toml", "missing field `tip`"],
    );
}

#[test]
fn unknown_field() {
    assert_error(
        &ur5e_scene().replace("tip = \"tool0\"", "tip = \"tool0\"\ncolour = 3"),
        &["unknown field `colour`"],
    );
    assert_error(
        &ur5e_scene().replace("[query]", "[planner]\nalpah = 1.0\n[query]"),
        &["unknown field `alpah`"],
    );
}

#[test]
fn missing_urdf() {
    assert_error(
        &ur5e_scene().replace(
            &path_str(&common::root().join("assets/robots/ur5e.urdf")),
            "nope.urdf",
        ),
        &["robot.urdf", "nope.urdf", "does not exist"],
    );
}

#[test]
fn urdf_not_a_chain() {
    // two movable joints off the base: the second branch is not on the chain to the tip
    let urdf = r#"<robot name="fork">
      <link name="base"/><link name="a"/><link name="b"/>
      <joint name="ja" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="jb" type="revolute"><parent link="base"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    </robot>"#;
    let scene = ur5e_scene()
        .replace(
            &path_str(&common::root().join("assets/robots/ur5e.urdf")),
            "fork.urdf",
        )
        .replace("tip = \"tool0\"", "tip = \"a\"");
    assert_error_with(
        &scene,
        &[("fork.urdf", urdf)],
        &["fork.urdf", "not a serial chain", "jb"],
    );
    // two roots
    let urdf2 = r#"<robot name="two"><link name="a"/><link name="b"/></robot>"#;
    let scene2 = scene.replace("fork.urdf", "two.urdf");
    assert_error_with(
        &scene2,
        &[("two.urdf", urdf2)],
        &["two.urdf", "one root link"],
    );
    // not XML at all
    assert_error_with(
        &scene.replace("fork.urdf", "junk.urdf"),
        &[("junk.urdf", "<robot")],
        &["junk.urdf", "not a valid URDF"],
    );
}

#[test]
fn unknown_tip_link() {
    assert_error(
        &ur5e_scene().replace("tip = \"tool0\"", "tip = \"gripper\""),
        &["robot.tip", "\"gripper\"", "tool0"],
    );
}

#[test]
fn unknown_link_in_ignore_pairs() {
    assert_error(
        &ur5e_scene().replace(
            "tip = \"tool0\"",
            "tip = \"tool0\"\nignore_pairs = [[\"wrist_9_link\", \"tool0\"]]",
        ),
        &["robot.ignore_pairs[0]", "wrist_9_link"],
    );
}

#[test]
fn wrong_joint_count() {
    assert_error(
        &ur5e_scene().replace("start = [0.0811, ", "start = ["),
        &["query.start", "needs 6 values", "shoulder_pan_joint"],
    );
}

#[test]
fn start_out_of_limits() {
    assert_error(
        &ur5e_scene().replace("1.9743, -1.2983", "3.5, -1.2983"),
        &["query.start", "elbow_joint", "3.5", "outside its limits"],
    );
}

#[test]
fn goal_in_collision() {
    // move the plate onto the robot
    assert_error(
        &ur5e_scene().replace("xyz = [1.5, 0, 0.5]", "xyz = [0.3, 0, 0.5]"),
        &["query.", "collides with obstacle `wall/plate`"],
    );
}

#[test]
fn nan_and_infinity() {
    assert_error(
        &ur5e_scene().replace("start = [0.0811,", "start = [nan,"),
        &["query.start[0]", "NaN", "finite"],
    );
    assert_error(
        &ur5e_scene().replace("xyz = [1.5, 0, 0.5]", "xyz = [1.5, inf, 0.5]"),
        &["obstacles[0].parts[0].xyz[1]", "inf", "finite"],
    );
    assert_error(
        &ur5e_scene().replace(
            "grasp = { xyz = [0.25, 0, 0.05] }",
            "grasp = { xyz = [0.25, 0, 0.05], rpy = [0, nan, 0] }",
        ),
        &["object.grasp.rpy[1]", "NaN"],
    );
}

#[test]
fn zero_and_negative_sizes() {
    assert_error(
        &ur5e_scene().replace("size = [0.05, 1.0, 1.0]", "size = [0.05, 0.0, 1.0]"),
        &["obstacles[0].parts[0].size[1]", "0.0", "> 0"],
    );
    assert_error(
        &ur5e_scene().replace("size = [0.6, 0.04, 0.04]", "size = [0.6, -0.04, 0.04]"),
        &["object.size[1]", "-0.04", "> 0"],
    );
    let sphere = ur5e_scene().replace(
        "shape = \"box\"\nsize = [0.05, 1.0, 1.0]",
        "shape = \"sphere\"\nradius = 0.0",
    );
    assert_error(&sphere, &["obstacles[0].parts[0].radius", "0.0"]);
    let cyl = ur5e_scene().replace(
        "shape = \"box\"\nsize = [0.05, 1.0, 1.0]",
        "shape = \"cylinder\"\nradius = 0.1",
    );
    assert_error(&cyl, &["obstacles[0].parts[0].length", "missing"]);
}

#[test]
fn huge_and_tiny_extents() {
    // found by a mutation run: a 1e30 m primitive passed validation and made parry's EPA
    // panic in the contact stage; lengths and coordinates are bounded now
    assert_error(
        &ur5e_scene().replace("size = [0.05, 1.0, 1.0]", "size = [0.05, 1e30, 1.0]"),
        &["obstacles[0].parts[0].size[1]", "1e30", "within"],
    );
    assert_error(
        &ur5e_scene().replace("xyz = [1.5, 0, 0.5]", "xyz = [1.5, 0, 2e4]"),
        &["obstacles[0].parts[0].xyz[2]", "20000", "within"],
    );
    assert_error(
        &ur5e_scene().replace("size = [0.6, 0.04, 0.04]", "size = [0.6, 1e-9, 0.04]"),
        &["object.size[1]", "within"],
    );
    // and the command that panicked before now refuses it cleanly
    let dir = temp_files(&[(
        "scene.toml",
        &ur5e_scene().replace("size = [0.05, 1.0, 1.0]", "size = [1e30, 1.0, 1.0]"),
    )]);
    let out = tapom()
        .arg("topology")
        .arg(dir.path().join("scene.toml"))
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        !err.contains("panicked") && err.contains("size[0]"),
        "{err}"
    );
}

#[test]
fn bad_ignore_file_and_srdf() {
    let scene =
        |extra: &str| ur5e_scene().replace("tip = \"tool0\"", &format!("tip = \"tool0\"\n{extra}"));
    // an ignore file entry naming a link the URDF does not have
    assert_error_with(
        &scene("ignore_file = \"mine.ignore.toml\""),
        &[(
            "mine.ignore.toml",
            "[[disable]]\nlink1 = \"shoulder_link\"\nlink2 = \"elbow_9\"\nreason = \"never\"\n",
        )],
        &["mine.ignore.toml", "disable[0].link2", "elbow_9"],
    );
    assert_error_with(
        &scene("ignore_file = \"mine.ignore.toml\""),
        &[(
            "mine.ignore.toml",
            "[[disable]]\nlink1 = \"shoulder_link\"\n",
        )],
        &["mine.ignore.toml", "link2"],
    );
    assert_error(
        &scene("srdf = \"nope.srdf\""),
        &["robot.srdf", "nope.srdf", "does not exist"],
    );
    assert_error_with(
        &scene("srdf = \"r.srdf\""),
        &[(
            "r.srdf",
            "<robot name=\"x\"><disable_collisions link1=\"shoulder_link\"/></robot>",
        )],
        &["r.srdf", "disable_collisions[0].link2", "missing"],
    );
    assert_error_with(
        &scene("srdf = \"r.srdf\""),
        &[(
            "r.srdf",
            "<robot name=\"x\"><disable_collisions link1=\"shoulder_link\"",
        )],
        &["r.srdf", "XML"],
    );
    assert_error_with(
        &scene("srdf = \"r.srdf\""),
        &[(
            "r.srdf",
            "<robot name=\"x\"><group name=\"arm\"/><disable_collisions link1=\"shoulder_link\" link2=\"wrist_7_link\" reason=\"Never\"/></robot>",
        )],
        &["r.srdf", "disable_collisions[0].link2", "wrist_7_link"],
    );
    // 100 000 nested elements: refused with the line, where roxmltree's recursion would
    // overflow the stack and abort without a message
    let deep = format!(
        "<robot name=\"x\">\n{}{}</robot>",
        "<g>".repeat(100_000),
        "</g>".repeat(100_000)
    );
    assert_error_with(
        &scene("srdf = \"r.srdf\""),
        &[("r.srdf", &deep)],
        &["r.srdf", "nested deeper than 256 levels (line 2)"],
    );
}

#[test]
fn unknown_shape_and_misused_field() {
    assert_error(
        &ur5e_scene().replace(
            "shape = \"box\"\nsize = [0.05",
            "shape = \"cone\"\nsize = [0.05",
        ),
        &["obstacles[0].parts[0].shape", "\"cone\""],
    );
    assert_error(
        &ur5e_scene().replace(
            "size = [0.05, 1.0, 1.0]",
            "size = [0.05, 1.0, 1.0]\nradius = 0.2",
        ),
        &["obstacles[0].parts[0].radius", "not used by a box"],
    );
}

#[test]
fn bad_planner_parameter() {
    assert_error(
        &ur5e_scene().replace("[query]", "[planner]\nkappa = 0.5\n[query]"),
        &["planner.kappa", "0.5"],
    );
}

#[test]
fn unsupported_version() {
    assert_error(&format!("version = 7\n{}", ur5e_scene()), &["version", "7"]);
}

#[test]
fn bad_urdf_geometry() {
    let urdf = SLIDER_URDF.replace("<box size=\"0.5 0.5 0.5\"/>", "<box size=\"0.5 0 0.5\"/>");
    let scene = common::slider_scene(1.0, 0.0, 0.0);
    assert_error_with(
        &scene,
        &[("slider.urdf", &urdf)],
        &["slider.urdf", "cart", "size y"],
    );
    let urdf = SLIDER_URDF.replace(
        "<box size=\"0.5 0.5 0.5\"/>",
        "<mesh filename=\"package://x/meshes/cart.stl\"/>",
    );
    assert_error_with(
        &scene,
        &[("slider.urdf", &urdf)],
        &["slider.urdf", "cart", "cart.stl", "not found"],
    );
}

#[test]
fn trajectory_errors() {
    let dir = temp_files(&[
        ("scene.toml", &ur5e_scene()),
        ("t.json", r#"{"joint_names": ["a"], "points": [[0]]}"#),
        ("bad.json", "{\"points\": "),
    ]);
    let run = |t: &str| {
        let out = tapom()
            .arg("check")
            .arg(dir.path().join("scene.toml"))
            .arg(dir.path().join(t))
            .output()
            .unwrap();
        (
            out.status.code().unwrap(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let (code, err) = run("t.json");
    assert_eq!(code, 2);
    assert!(
        err.contains("t.json") && err.contains("joint_names") && err.contains("shoulder_pan_joint"),
        "{err}"
    );
    let (code, err) = run("bad.json");
    assert_eq!(code, 2);
    assert!(err.contains("bad.json") && err.contains("EOF"), "{err}");
    let (code, err) = run("missing.json");
    assert_eq!(code, 2);
    assert!(
        err.contains("missing.json") && err.contains("cannot read"),
        "{err}"
    );
}

#[test]
fn obstacle_mesh_and_empty_obstacle() {
    let with_mesh = ur5e_scene().replace(
        "name = \"wall\"\n",
        "name = \"wall\"\nmesh = \"wall.stl\"\n",
    );
    assert_error_with(
        &with_mesh,
        &[("wall.stl", "not an stl")],
        &["obstacles[0].mesh", "wall.stl", "STL"],
    );
    assert_error(&with_mesh, &["obstacles[0].mesh", "does not exist"]);
    let empty = ur5e_scene().replace("[[obstacles.parts]]\nname = \"plate\"\nshape = \"box\"\nsize = [0.05, 1.0, 1.0]\nxyz = [1.5, 0, 0.5]\n", "");
    assert_error(&empty, &["obstacles[0].parts", "needs parts"]);
}
