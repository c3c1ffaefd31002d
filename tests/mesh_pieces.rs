//! Robot collision meshes as they are: an OBJ with several objects (`o`) or groups (`g`), as
//! VHACD writes them, is one convex hull per piece, so a ball in the gap between two pieces
//! is free, for the fast checker and the parry reference alike.

mod common;

use tapom::collision::{StateStatus, Who};
use tapom::geometry::Primitive;
use tapom::Scene;

/// The 8 corners of the box [x0, x1] x [-0.2, 0.2] x [-0.2, 0.2], as OBJ `v` lines.
fn box_vertices(x0: f64, x1: f64) -> String {
    let mut s = String::new();
    for z in [-0.2, 0.2] {
        for (x, y) in [(x0, -0.2), (x1, -0.2), (x1, 0.2), (x0, 0.2)] {
            s += &format!("v {x} {y} {z}\n");
        }
    }
    s
}

/// The 12 triangles of a box whose corners are OBJ vertices `b + 1 ..= b + 8`.
fn box_faces(b: usize) -> String {
    let quads = [
        [1, 4, 3, 2],
        [5, 6, 7, 8],
        [1, 2, 6, 5],
        [2, 3, 7, 6],
        [3, 4, 8, 7],
        [4, 1, 5, 8],
    ];
    quads
        .iter()
        .map(|q| {
            let [a, c, d, e] = q.map(|i| i + b);
            format!("f {a} {c} {d}\nf {a} {d} {e}\n")
        })
        .collect()
}

/// Two 0.4 m boxes along x, [-0.5, -0.1] and [0.1, 0.5], with a 0.2 m gap around x = 0;
/// as two `o` objects (`split`) or as one plain mesh.
fn two_boxes(split: bool) -> String {
    let (o1, o2) = if split {
        ("o piece_0\n", "o piece_1\n")
    } else {
        ("", "")
    };
    format!(
        "# two boxes\n{o1}{}{}{o2}{}{}",
        box_vertices(-0.5, -0.1),
        box_faces(0),
        box_vertices(0.1, 0.5),
        box_faces(8)
    )
}

/// The slider robot with the two-box OBJ as its cart, and a ball of radius 0.05 at x = 1.
fn scene(obj: &str) -> (tempfile::TempDir, Scene) {
    let urdf = common::SLIDER_URDF.replace(
        "<box size=\"0.5 0.5 0.5\"/>",
        "<mesh filename=\"meshes/cart.obj\"/>",
    );
    let toml = r#"name = "pieces"
[robot]
urdf = "slider.urdf"
tip = "tool"
[object]
shape = "box"
size = [0.25, 0.0625, 0.0625]
grasp = { xyz = [0, 0, 0.25] }
[[obstacles]]
name = "ball"
[[obstacles.parts]]
name = "ball"
shape = "sphere"
radius = 0.05
xyz = [1, 0, 0]
[query]
start = [-1]
goal = [-1.5]
"#;
    let dir = common::temp_files(&[
        ("slider.urdf", urdf.as_str()),
        ("meshes/cart.obj", obj),
        ("s.toml", toml),
    ]);
    let scene = Scene::load(dir.path().join("s.toml")).expect("scene loads");
    (dir, scene)
}

fn hit() -> StateStatus {
    StateStatus::Collision {
        a: Who::Link("cart".into()),
        b: Who::Obstacle("ball/ball".into()),
    }
}

#[test]
fn a_ball_in_the_gap_between_two_pieces_is_free() {
    let (_d, scene) = scene(&two_boxes(true));
    let cart = &scene.robot.links[scene.robot.link_index("cart").unwrap()];
    assert_eq!(cart.collision.len(), 2, "one hull per piece");
    for (_, p) in &cart.collision {
        let Primitive::ConvexHull { points } = p else {
            panic!("not a hull: {p:?}")
        };
        assert_eq!(points.len(), 8);
    }
    assert_eq!(cart.meshes.len(), 1);
    assert_eq!(cart.meshes[0].piece_vertices, vec![8, 8]);
    assert_eq!(cart.meshes[0].degenerate_pieces, 0);

    let c = scene.checker();
    let r = c.reference();
    // the ball (x = 1, r = 0.05) is in the gap at q = 1 (0.05 from each piece), inside the
    // second piece at q = 0.7 (piece [0.8, 1.2]) and the first at q = 1.3; it is 1 cm clear
    // of a piece at q = 0.96 and 1.04, 1 cm into one at q = 0.94 and 1.06
    for (q, free) in [
        (1.0, true),
        (0.96, true),
        (1.04, true),
        (0.94, false),
        (1.06, false),
        (0.7, false),
        (1.3, false),
        (-1.0, true),
    ] {
        let fast = c.check_state(&[q]);
        let reference = r.check_state(&[q]);
        assert_eq!(fast, reference, "q = {q}: fast and reference differ");
        if free {
            assert!(fast.is_valid(), "q = {q}: {fast}");
        } else {
            assert_eq!(fast, hit(), "q = {q}");
        }
        assert_eq!(c.is_valid(&[q]), r.is_valid(&[q]), "q = {q}");
    }
    // clearance in the gap: 0.1 to each piece minus the ball's radius
    for clearance in [c.clearance(&[1.0]), r.clearance(&[1.0])] {
        assert!((clearance - 0.05).abs() < 1e-4, "clearance {clearance}");
    }
}

#[test]
fn groups_split_like_objects_and_a_plain_obj_stays_one_hull() {
    // `g` lines instead of `o`: the same two pieces
    let (_d, scene_g) = scene(&two_boxes(true).replace("o piece", "g piece"));
    let cart = &scene_g.robot.links[scene_g.robot.link_index("cart").unwrap()];
    assert_eq!(cart.collision.len(), 2);
    let c = scene_g.checker();
    assert!(c.check_state(&[1.0]).is_valid());
    assert!(c.reference().check_state(&[1.0]).is_valid());

    // one plain mesh: one hull of all 16 vertices, which fills the gap as before
    let (_d, scene) = scene(&two_boxes(false));
    let cart = &scene.robot.links[scene.robot.link_index("cart").unwrap()];
    assert_eq!(cart.collision.len(), 1);
    assert_eq!(cart.meshes[0].piece_vertices, vec![16]);
    let c = scene.checker();
    assert_eq!(c.check_state(&[1.0]), hit());
    assert_eq!(c.reference().check_state(&[1.0]), hit());
}

#[test]
fn a_piece_without_a_hull_makes_the_file_one_hull() {
    // a third piece whose points lie on a line has no hull: the whole file is one hull,
    // which contains every piece (conservative, as before pieces were read)
    let obj = format!(
        "{}o line\nv 0 0 0.3\nv 0.1 0 0.3\nv 0.2 0 0.3\nf 17 18 19\n",
        two_boxes(true)
    );
    let (_d, scene) = scene(&obj);
    let cart = &scene.robot.links[scene.robot.link_index("cart").unwrap()];
    assert_eq!(cart.collision.len(), 1);
    assert_eq!(cart.meshes[0].degenerate_pieces, 1);
    assert_eq!(cart.meshes[0].piece_vertices, vec![19]);
    let c = scene.checker();
    assert_eq!(c.check_state(&[1.0]), hit());
    assert_eq!(c.reference().check_state(&[1.0]), hit());
}

#[test]
fn a_flat_piece_is_a_flat_hull_for_both_checkers() {
    // a square plate in the plane x = 0 across the gap: a hull of its own, with no volume
    let obj = format!(
        "{}o plate\nv 0 -0.1 -0.1\nv 0 0.1 -0.1\nv 0 0.1 0.1\nv 0 -0.1 0.1\nf 17 18 19\nf 17 19 20\n",
        two_boxes(true)
    );
    let (_d, scene) = scene(&obj);
    let cart = &scene.robot.links[scene.robot.link_index("cart").unwrap()];
    assert_eq!(cart.collision.len(), 3);
    assert_eq!(cart.meshes[0].piece_vertices, vec![8, 8, 4]);
    let c = scene.checker();
    let r = c.reference();
    // the plate cuts the ball at q in (0.95, 1.05)
    for (q, free) in [(1.0, false), (0.97, false), (1.04, false), (-1.0, true)] {
        let fast = c.check_state(&[q]);
        assert_eq!(fast, r.check_state(&[q]), "q = {q}");
        assert_eq!(fast.is_valid(), free, "q = {q}: {fast}");
    }
}

#[test]
fn info_reports_pieces_and_vertices_per_link() {
    let (d, _scene) = scene(&two_boxes(true));
    let v = common::tapom_json([
        std::ffi::OsString::from("info"),
        d.path().join("s.toml").into(),
        "--json".into(),
    ]);
    let geo = v["robot"]["link_geometry"]
        .as_array()
        .expect("link_geometry");
    let cart = geo
        .iter()
        .find(|l| l["link"] == "cart")
        .expect("cart listed");
    assert_eq!(cart["shapes"], 2, "{cart}");
    assert_eq!(cart["meshes"][0]["pieces"], 2, "{cart}");
    assert_eq!(cart["meshes"][0]["vertices"], serde_json::json!([8, 8]));
    let out = common::tapom()
        .args(["info".into(), d.path().join("s.toml")])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("mesh cart.obj: 2 hulls of 8 + 8 vertices"),
        "{text}"
    );
}
