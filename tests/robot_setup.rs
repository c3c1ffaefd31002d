//! `tapom robot`: the self-collision matrix by MoveIt Setup Assistant's rules on a robot whose
//! answers are known by hand (tests/fixtures/matrix.urdf), the ignore file and SRDF it
//! writes, and scenes that read them back (`robot.ignore_file`, `robot.srdf`).

mod common;

use common::{path_str, tapom, tapom_json, temp_files};
use tapom::collision::matrix::{self, Reason};
use tapom::robot::Robot;

const MATRIX_URDF: &str = include_str!("fixtures/matrix.urdf");

/// The fixture with the slider's range set.
fn urdf(lo: f64, hi: f64) -> String {
    MATRIX_URDF
        .replace("SLIDE_LO", &lo.to_string())
        .replace("SLIDE_HI", &hi.to_string())
}

fn matrix_for(lo: f64, hi: f64, samples: usize) -> matrix::Matrix {
    let dir = temp_files(&[("m.urdf", &urdf(lo, hi))]);
    let robot = Robot::from_urdf(&dir.path().join("m.urdf"), "far").expect("loads");
    matrix::compute(&robot, samples, 3)
}

fn verdict<'a>(m: &'a matrix::Matrix, a: &str, b: &str) -> &'a matrix::PairVerdict {
    m.pairs
        .iter()
        .find(|p| (p.link1 == a && p.link2 == b) || (p.link1 == b && p.link2 == a))
        .unwrap_or_else(|| panic!("no pair {a}-{b}"))
}

#[test]
fn every_rule_of_moveit_setup_assistant_on_a_hand_made_robot() {
    // slider over [-2, 2]: it touches a block whenever |x| >= 0.02, i.e. in 99 % of the range
    let m = matrix_for(-2.0, 2.0, 4000);
    assert_eq!(m.pairs.len(), 6, "4 links with geometry");
    for (a, b) in [("base", "arm"), ("arm", "slider"), ("slider", "far")] {
        assert_eq!(verdict(&m, a, b).reason, Some(Reason::Adjacent), "{a}-{b}");
    }
    let bs = verdict(&m, "base", "slider");
    assert_eq!(bs.reason, Some(Reason::Always));
    let frac = bs.collisions as f64 / 4000.0;
    assert!((frac - 0.99).abs() < 0.01, "collision fraction {frac}");
    // 2.4 m and more apart in every configuration: never, and proven, not only sampled
    for (a, b) in [("base", "far"), ("arm", "far")] {
        let v = verdict(&m, a, b);
        assert_eq!(v.reason, Some(Reason::Never), "{a}-{b}");
        assert_eq!(v.collisions, 0);
        assert!(v.proven, "{a}-{b} should be proven free over the joint box");
    }
    assert_eq!(m.default_pose, vec![0.0, 0.0, 0.0]);

    // over [-0.2, 0.2] the slider is free within 0.02 of the middle: 90 %, so it stays checked
    let m = matrix_for(-0.2, 0.2, 4000);
    let bs = verdict(&m, "base", "slider");
    assert_eq!(bs.reason, None, "checked");
    let frac = bs.collisions as f64 / 4000.0;
    assert!((frac - 0.90).abs() < 0.02, "collision fraction {frac}");

    // over [0.5, 2.5] the default pose clamps to 0.5, inside a block: in collision by design
    let m = matrix_for(0.5, 2.5, 500);
    assert_eq!(m.default_pose[1], 0.5);
    assert_eq!(verdict(&m, "base", "slider").reason, Some(Reason::Default));
}

#[test]
fn the_same_seed_gives_the_same_matrix() {
    let a = matrix_for(-0.2, 0.2, 1000);
    let b = matrix_for(-0.2, 0.2, 1000);
    let counts = |m: &matrix::Matrix| m.pairs.iter().map(|p| p.collisions).collect::<Vec<_>>();
    assert_eq!(counts(&a), counts(&b));
}

/// A scene for the fixture robot; `extra` goes into `[robot]`.
fn scene(extra: &str, start: &str) -> String {
    format!(
        r#"name = "matrix"
[robot]
urdf = "m.urdf"
tip = "far"
{extra}
[object]
shape = "box"
size = [0.2, 0.02, 0.02]
grasp = {{ xyz = [0, 0, 0.2] }}
[query]
start = [{start}]
goal = [0, 0, 0]
"#
    )
}

#[test]
fn the_written_ignore_file_and_srdf_are_what_scenes_read() {
    let dir = temp_files(&[("m.urdf", &urdf(-2.0, 2.0))]);
    let d = dir.path();
    let ignore = d.join("m.ignore.toml");
    let srdf = d.join("mine.srdf");
    let report = tapom_json([
        "robot",
        &path_str(&d.join("m.urdf")),
        "--tip",
        "far",
        "--samples",
        "2000",
        "--srdf",
        &path_str(&srdf),
        "--json",
    ]);
    // written next to the URDF by default, where scenes look for it
    assert_eq!(
        report["ignore_file"].as_str(),
        Some(path_str(&ignore).as_str())
    );
    assert_eq!(report["dof"], 3);
    assert_eq!(report["joints"].as_array().map(|j| j.len()), Some(3));
    let text = std::fs::read_to_string(&ignore).expect("ignore file written");
    // 3 adjacent + always + 2 never = 6 disabled pairs, each with its reason
    assert_eq!(text.matches("[[disable]]").count(), 6, "{text}");
    assert!(text.contains("reason = \"always\""), "{text}");
    assert_eq!(text.matches("reason = \"never\"").count(), 2, "{text}");
    let srdf_text = std::fs::read_to_string(&srdf).expect("srdf written");
    assert_eq!(srdf_text.matches("<disable_collisions").count(), 6);
    assert!(srdf_text.contains("reason=\"Always\""));

    // q = (0, 1, 0) puts the slider inside a block: a collision for a scene without the
    // file, valid once the "always" pair is skipped (here through the default ignore file)
    let info = |scene_text: &str, name: &str| {
        std::fs::write(d.join(name), scene_text).expect("write scene");
        tapom_json(["info", &path_str(&d.join(name)), "--json"])
    };
    let with_default_file = info(&scene("", "0, 1, 0"), "a.toml");
    assert_eq!(
        with_default_file["start"]["valid"], true,
        "{with_default_file}"
    );
    std::fs::rename(&ignore, d.join("elsewhere.toml")).expect("move");
    std::fs::write(d.join("b.toml"), scene("", "0, 1, 0")).expect("write scene");
    let out = tapom()
        .args(["info", &path_str(&d.join("b.toml"))])
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("query.start") && err.contains("`base` collides with link `slider`"),
        "{err}"
    );
    // the SRDF alone does the same, as does the file named explicitly
    let via_srdf = info(&scene("srdf = \"mine.srdf\"", "0, 1, 0"), "c.toml");
    assert_eq!(via_srdf["start"]["valid"], true, "{via_srdf}");
    let via_file = info(
        &scene("ignore_file = \"elsewhere.toml\"", "0, 1, 0"),
        "d.toml",
    );
    assert_eq!(via_file["start"]["valid"], true, "{via_file}");
}

/// `tapom robot URDF --tip far --samples 100` with `extra` flags.
fn robot(urdf: &str, extra: &[&str]) -> std::process::Output {
    tapom()
        .args(["robot", urdf, "--tip", "far", "--samples", "100"])
        .args(extra)
        .output()
        .expect("runs")
}

#[test]
fn an_existing_ignore_file_is_not_replaced_without_force() {
    let dir = temp_files(&[
        ("m.urdf", &urdf(-2.0, 2.0)),
        ("m.ignore.toml", "pairs = []\n"),
    ]);
    let urdf_path = path_str(&dir.path().join("m.urdf"));
    let out = robot(&urdf_path, &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--out") && err.contains("--force"), "{err}");
    let kept = std::fs::read_to_string(dir.path().join("m.ignore.toml")).expect("kept");
    assert_eq!(kept, "pairs = []\n", "the user's file is untouched");
    // --dry-run writes nothing; --force replaces
    let out = robot(&urdf_path, &["--dry-run"]);
    assert_eq!(out.status.code(), Some(0));
    let out = robot(&urdf_path, &["--force"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.path().join("m.ignore.toml")).expect("written");
    assert!(text.contains("[[disable]]"));
    // bad input is named
    for (args, needle) in [
        (vec!["--tip", "nope"], "nope"),
        (vec!["--tip", "far", "--samples", "0"], "--samples"),
        (vec!["--tip", "far", "--ik", "ur99"], "--ik"),
    ] {
        let out = tapom()
            .arg("robot")
            .arg(&urdf_path)
            .args(&args)
            .arg("--dry-run")
            .output()
            .expect("runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle) && !err.contains("panicked"), "{err}");
    }
}

#[test]
fn the_bundled_ur5e_matrix() {
    let urdf = common::root().join("assets/robots/ur5e.urdf");
    let robot = Robot::from_urdf(&urdf, "tool0").expect("loads");
    let m = matrix::compute(&robot, 3000, 0);
    // every link with geometry on a serial chain: links - 1 adjacent pairs
    let links = robot
        .links
        .iter()
        .filter(|l| !l.collision.is_empty())
        .count();
    assert_eq!(links, 7);
    assert_eq!(m.count(Reason::Adjacent), links - 1);
    assert_eq!(m.pairs.len(), links * (links - 1) / 2);
    // with +-2 pi on most joints the arm folds onto itself: the forearm reaches the base
    // and the wrist reaches the shoulder, so those stay checked
    for (a, b) in [
        ("base_link_inertia", "forearm_link"),
        ("shoulder_link", "wrist_1_link"),
    ] {
        let v = verdict(&m, a, b);
        assert_eq!(v.reason, None, "{a}-{b}");
        assert!(v.collisions > 30, "{a}-{b}: {}", v.collisions);
    }
}
