//! Collision meshes as they are: a concave mesh decomposed on request (VHACD, cached next to
//! the mesh by its hash), hulls bounded in vertex count, and volumes against the mesh's.

mod common;

use common::temp_files;
use std::path::Path;
use tapom::Scene;

/// A closed U: the polygon (0,0) (3,0) (3,3) (2,3) (2,1) (1,1) (1,3) (0,3) extruded over
/// z in [0, 1]. Area 7 (a 3x3 square less the 1x2 notch), so volume 7; its convex hull is
/// the 3x3x1 box, volume 9. One OBJ object: one piece.
fn u_obj() -> String {
    let poly = [
        (0.0, 0.0),
        (3.0, 0.0),
        (3.0, 3.0),
        (2.0, 3.0),
        (2.0, 1.0),
        (1.0, 1.0),
        (1.0, 3.0),
        (0.0, 3.0),
    ];
    let mut s = String::from("o u\n");
    for z in [0.0, 1.0] {
        for (x, y) in poly {
            s += &format!("v {x} {y} {z}\n");
        }
    }
    // top (z = 1, vertices 9..16) counter-clockwise seen from +z; bottom reversed
    let tris = [
        [1, 2, 5],
        [1, 5, 6],
        [2, 3, 4],
        [2, 4, 5],
        [1, 6, 7],
        [1, 7, 8],
    ];
    for t in tris {
        s += &format!("f {} {} {}\n", t[0] + 8, t[1] + 8, t[2] + 8);
        s += &format!("f {} {} {}\n", t[0], t[2], t[1]);
    }
    for i in 1..=8 {
        let j = i % 8 + 1;
        s += &format!("f {i} {j} {}\nf {i} {} {}\n", j + 8, j + 8, i + 8);
    }
    s
}

/// Points on a sphere of radius 1 as a mesh file (an OBJ of one face fan per 3 points is
/// enough: only the points and their hull matter).
fn ball_obj(n: usize) -> String {
    let mut s = String::from("o ball\n");
    for i in 0..n {
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
        let r = (1.0 - z * z).sqrt();
        let a = i as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
        s += &format!("v {} {} {z}\n", r * a.cos(), r * a.sin());
    }
    for i in (1..=n - 2).step_by(3) {
        s += &format!("f {i} {} {}\n", i + 1, i + 2);
    }
    s
}

const URDF: &str = r#"<robot name="u">
  <link name="base"/>
  <link name="arm">
    <collision><geometry><mesh filename="MESH" scale="0.1 0.1 0.1"/></geometry></collision>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="base"/><child link="arm"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>"#;

/// A scene with a ball of radius 0.03 at (x, y, z) and `extra` in `[robot]`.
fn scene(ball: [f64; 3], extra: &str) -> String {
    format!(
        r#"name = "u"
[robot]
urdf = "u.urdf"
tip = "arm"
{extra}
[object]
shape = "box"
size = [0.1, 0.02, 0.02]
grasp = {{ xyz = [0.15, 0.15, 0.6] }}
[[obstacles]]
name = "ball"
[[obstacles.parts]]
name = "b"
shape = "sphere"
radius = 0.03
xyz = [{}, {}, {}]
[query]
start = [0]
goal = [0]
"#,
        ball[0], ball[1], ball[2]
    )
}

fn load(dir: &Path, text: &str) -> Result<Scene, tapom::Error> {
    std::fs::write(dir.join("scene.toml"), text).expect("write scene");
    Scene::load(dir.join("scene.toml"))
}

#[test]
fn a_concave_mesh_decomposed_on_request_frees_its_notch_and_is_cached() {
    let dir = temp_files(&[
        ("u.obj", &u_obj()),
        ("u.urdf", &URDF.replace("MESH", "u.obj")),
    ]);
    let d = dir.path();
    // the notch of the U is x in [0.1, 0.2], y in [0.1, 0.3]: a ball of 0.03 at its middle
    let notch = [0.15, 0.22, 0.05];
    let one_hull = load(d, &scene(notch, "")).expect("scene loads");
    let m = &one_hull.robot.links[1].meshes[0];
    assert!((m.mesh_volume - 0.007).abs() < 1e-9, "{}", m.mesh_volume);
    assert!((m.hull_volume - 0.009).abs() < 1e-6, "{}", m.hull_volume);
    assert_eq!(m.hull_vertices, vec![8]);
    assert!(m.decomposition.is_none());
    assert!(
        !one_hull.checker().is_valid(&[0.0]),
        "one hull fills the notch"
    );

    let split = load(d, &scene(notch, "decompose = [\"arm\"]")).expect("scene loads");
    let m = split.robot.links[1].meshes[0].clone();
    let cache = m.decomposition.clone().expect("decomposed");
    assert!(
        cache.exists() && cache.parent() == Some(d),
        "{}",
        cache.display()
    );
    assert!(m.hull_vertices.len() >= 3, "{:?}", m.hull_vertices);
    // voxel hulls cover the solid and add at most a voxel's skin
    assert!(
        m.hull_volume >= 0.007 - 1e-6 && m.hull_volume < 0.0085,
        "{}",
        m.hull_volume
    );
    let c = split.checker();
    assert!(c.is_valid(&[0.0]), "the ball sits in the notch, free");
    // moved onto an arm of the U it collides again, decomposed or not
    assert!(!c.is_valid(&[0.1]), "the ball inside the right arm");

    // the second load reads the cache: a planted cache (one far cube) is what it gets
    let mut cube = String::from("o far\n");
    for p in 0..8 {
        cube += &format!(
            "v {} {} {}\n",
            50.0 + (p & 1) as f64,
            ((p >> 1) & 1) as f64,
            ((p >> 2) & 1) as f64
        );
    }
    cube += "f 1 2 3\nf 4 5 6\nf 7 8 1\n";
    std::fs::write(&cache, cube).expect("plant");
    let planted = load(d, &scene(notch, "decompose = [\"arm\"]")).expect("loads");
    let m2 = &planted.robot.links[1].meshes[0];
    assert_eq!(m2.decomposition.as_deref(), Some(cache.as_path()));
    assert_eq!(m2.hull_vertices, vec![8]);
    assert!(
        (m2.hull_volume - 1e-3).abs() < 1e-9,
        "the planted cube, scaled"
    );
    // an edited mesh gets a new decomposition, keyed by its new hash
    std::fs::write(d.join("u.obj"), u_obj() + "# edited\n").expect("edit");
    let edited = load(d, &scene(notch, "decompose = [\"arm\"]")).expect("loads");
    let m3 = &edited.robot.links[1].meshes[0];
    assert_ne!(m3.decomposition.as_deref(), Some(cache.as_path()));
    assert!(edited.checker().is_valid(&[0.0]));
}

#[test]
fn hulls_are_bounded_in_vertices_and_still_contain_the_mesh() {
    let dir = temp_files(&[
        ("ball.obj", &ball_obj(600)),
        ("u.urdf", &URDF.replace("MESH", "ball.obj")),
    ]);
    let d = dir.path();
    // 600 points on a sphere of radius 0.1: the exact hull keeps them all
    let exact = load(d, &scene([5.0, 0.0, 0.0], "max_hull_vertices = 1000")).expect("loads");
    let me = exact.robot.links[1].meshes[0].clone();
    assert_eq!(me.hull_vertices, vec![600]);
    let v_exact = me.hull_volume;
    assert!((v_exact - 4.18879e-3).abs() < 5e-5, "{v_exact}");
    for (bound, most) in [("", 64), ("max_hull_vertices = 16", 16)] {
        let s = load(d, &scene([5.0, 0.0, 0.0], bound)).expect("loads");
        let m = &s.robot.links[1].meshes[0];
        assert_eq!(m.hull_vertices.len(), 1);
        assert!(m.hull_vertices[0] <= most, "{:?}", m.hull_vertices);
        assert!(
            m.hull_volume >= v_exact,
            "contains: {} < {v_exact}",
            m.hull_volume
        );
        if most == 64 {
            assert!(
                m.hull_volume < 1.12 * v_exact,
                "{} vs {v_exact}",
                m.hull_volume
            );
        }
        // a ball whose surface is 1 mm outside the sphere of points is free with the exact
        // hull; the bounded one may only be larger, so a ball touching the points collides
        // with every hull
        let touching = load(d, &scene([0.125, 0.0, 0.0], bound)).expect("loads");
        assert!(!touching.checker().is_valid(&[0.0]));
    }
    let free = load(d, &scene([0.131, 0.0, 0.0], "max_hull_vertices = 1000")).expect("loads");
    assert!(free.checker().is_valid(&[0.0]));
    // bad bounds are refused
    let err = load(d, &scene([5.0, 0.0, 0.0], "max_hull_vertices = 4"))
        .map(|_| ())
        .expect_err("refused")
        .to_string();
    assert!(
        err.contains("robot.max_hull_vertices") && err.contains('4'),
        "{err}"
    );
    let err = load(d, &scene([5.0, 0.0, 0.0], "decompose = [\"hand\"]"))
        .map(|_| ())
        .expect_err("refused")
        .to_string();
    assert!(
        err.contains("robot.decompose[0]") && err.contains("hand"),
        "{err}"
    );
}
