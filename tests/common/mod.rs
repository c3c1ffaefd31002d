//! Helpers shared by the integration tests: temporary scenes and small test robots.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn scene_path(name: &str) -> PathBuf {
    root().join("scenes").join(name)
}

/// A one-joint robot: a prismatic joint along x carrying a 0.5 m cube, so collision answers
/// are exact binary fractions.
pub const SLIDER_URDF: &str = r#"<robot name="slider">
  <link name="base"/>
  <link name="cart">
    <collision><geometry><box size="0.5 0.5 0.5"/></geometry></collision>
  </link>
  <link name="tool"/>
  <joint name="slide" type="prismatic">
    <parent link="base"/><child link="cart"/><axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="tool_fixed" type="fixed">
    <parent link="cart"/><child link="tool"/><origin xyz="0 0 0.5"/>
  </joint>
</robot>"#;

/// A planar three-link arm (revolute about z) whose last link can fold back onto the first.
pub const FOLDER_URDF: &str = r#"<robot name="folder">
  <link name="l0"><collision><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/><geometry><capsule radius="0.05" length="0.5"/></geometry></collision></link>
  <link name="l1"><collision><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/><geometry><capsule radius="0.05" length="0.3"/></geometry></collision></link>
  <link name="l2"><collision><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/><geometry><capsule radius="0.05" length="0.4"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="l0"/><child link="l1"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-3.2" upper="3.2" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-3.2" upper="3.2" effort="1" velocity="1"/></joint>
</robot>"#;

/// Writes `files` (name, content) into a fresh temporary folder.
pub fn temp_files(files: &[(&str, &str)]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    for (name, content) in files {
        let p = dir.path().join(name);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).expect("mkdir");
        }
        std::fs::write(p, content).expect("write");
    }
    dir
}

/// A scene TOML for the slider robot with one obstacle box of `size` at `x`.
pub fn slider_scene(obstacle_x: f64, start: f64, goal: f64) -> String {
    format!(
        r#"name = "slider"
[robot]
urdf = "slider.urdf"
tip = "tool"
[object]
shape = "box"
size = [0.25, 0.0625, 0.0625]
grasp = {{ xyz = [0, 0, 0.25] }}
[[obstacles]]
name = "wall"
[[obstacles.parts]]
name = "block"
shape = "box"
size = [0.5, 0.5, 0.5]
xyz = [{obstacle_x}, 0, 0]
[query]
start = [{start}]
goal = [{goal}]
"#
    )
}

pub fn tapom() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_tapom"))
}

/// Runs `tapom` with `args`, requires exit code 0 (showing stderr otherwise) and parses its
/// standard output as one JSON object.
pub fn tapom_json<I, S>(args: I) -> serde_json::Value
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    let out = tapom().args(args).output().expect("tapom runs");
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

pub fn path_str(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}
