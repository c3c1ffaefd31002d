//! The robot as it looks: visual meshes of every format read with their materials' colours,
//! placed where the URDF puts them, and a link whose visual mesh is missing drawn as its
//! collision geometry with one warning. The fixture (`tests/fixtures/look/`) is small enough
//! to check by hand: see the comments in its files.

mod common;

use common::{root, temp_files};
use glam::Vec3;
use tapom::draw::{
    srgba_to_linear, DrawList, Instance, MeshCache, MeshData, Paint, RobotGeometry, Shape,
    COLLISION_OVERLAY, ROBOT_COLOR,
};
use tapom::robot::VisualGeometry;
use tapom::Scene;

fn look() -> Scene {
    Scene::load(root().join("tests/fixtures/look/look.toml")).expect("the fixture loads")
}

fn mesh(name: &str) -> std::path::PathBuf {
    root().join("tests/fixtures/look/meshes").join(name)
}

/// World-space bounds of a mesh instance.
fn bounds(i: &Instance, cache: &MeshCache) -> (Vec3, Vec3) {
    let Shape::Mesh(k) = i.shape else {
        panic!("not a mesh: {:?}", i.shape)
    };
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for p in &cache.meshes[k].positions {
        let w = i.transform.transform_point3(Vec3::from(*p));
        lo = lo.min(w);
        hi = hi.max(w);
    }
    (lo, hi)
}

fn close(a: Vec3, b: [f32; 3]) -> bool {
    (a - Vec3::from(b)).abs().max_element() < 1e-5
}

#[test]
fn visual_meshes_are_read_with_their_colours() {
    let stl = tapom::mesh::load_visual(&mesh("base.stl")).expect("stl");
    assert_eq!(stl.len(), 1);
    assert_eq!(stl[0].mesh.indices.len(), 36);
    assert_eq!(stl[0].color, None);

    // the OBJ: two cubes, one material each (MTL Kd, and d for the blue one's alpha)
    let obj = tapom::mesh::load_visual(&mesh("arm.obj")).expect("obj");
    let colors: Vec<_> = obj.iter().map(|p| p.color).collect();
    assert_eq!(
        colors,
        vec![Some([1.0, 0.0, 0.0, 1.0]), Some([0.0, 0.0, 1.0, 0.5])]
    );
    assert!(obj.iter().all(|p| p.mesh.indices.len() == 36));

    // the COLLADA pyramid: a quad and four triangles (a polylist) is 6 triangles, in
    // metres, placed by its node (5 cm up, turned 90 degrees about z: the 10 cm side along y)
    let dae = tapom::mesh::load_visual(&mesh("hand.dae")).expect("dae");
    assert_eq!(dae.len(), 1);
    assert_eq!(dae[0].color, Some([0.0, 1.0, 0.0, 1.0]));
    assert_eq!(dae[0].mesh.indices.len(), 18);
    assert_eq!(dae[0].mesh.positions.len(), 5);
    let (lo, hi) = dae[0]
        .mesh
        .positions
        .iter()
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(Vec3::from(*p)), hi.max(Vec3::from(*p)))
        });
    assert!(close(lo, [-0.02, -0.05, 0.05]), "{lo}");
    assert!(close(hi, [0.02, 0.05, 0.15]), "{hi}");
}

#[test]
fn the_robot_is_drawn_as_it_looks_and_a_missing_mesh_as_its_collision_box() {
    let scene = look();
    let links: Vec<&str> = scene.robot.links.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(links, ["base", "arm", "hand", "tip"]);
    // the missing mesh is located at load (not found) and does not stop the scene loading
    match &scene.robot.links[3].visual[0].geometry {
        VisualGeometry::Mesh { filename, file, .. } => {
            assert_eq!(filename, "meshes/gone.stl");
            assert_eq!(file, &None);
        }
        other => panic!("{other:?}"),
    }
    let summary = tapom::robot::visual::VisualSummary::of(&scene.robot.links);
    assert_eq!(
        (summary.links, summary.meshes, summary.primitives),
        (4, 4, 0)
    );
    assert_eq!(
        summary.missing,
        vec![("tip".to_string(), "meshes/gone.stl".to_string())]
    );
    // the URDF colour, by name from the robot's materials
    assert_eq!(
        scene.robot.links[0].visual[0].color,
        Some([0.5, 0.5, 0.5, 1.0])
    );

    let mut cache = MeshCache::default();
    let mut list = DrawList::new();
    let base = ROBOT_COLOR;
    let q = [0.0, 0.0, 0.0];
    list.robot(
        &scene,
        &q,
        Paint::Look { base },
        RobotGeometry::Visual,
        &mut cache,
    );
    let meshes: Vec<&Instance> = list
        .instances
        .iter()
        .filter(|i| matches!(i.shape, Shape::Mesh(_)))
        .collect();
    // base (STL, the URDF grey), arm (red, blue), hand (green)
    assert_eq!(meshes.len(), 4);
    let grey = srgba_to_linear([0.5, 0.5, 0.5, 1.0]);
    assert_eq!(meshes[0].color, grey);
    assert_eq!(meshes[1].color, [1.0, 0.0, 0.0, 1.0]);
    assert_eq!(meshes[2].color, [0.0, 0.0, 1.0, 0.5]);
    assert_eq!(meshes[3].color, [0.0, 1.0, 0.0, 1.0]);
    // where the URDF puts them at q = 0: the base cube 0.1 up, the arm at z = 0.2, the hand
    // at z = 0.5 with its x doubled by the mesh scale
    let (lo, hi) = bounds(meshes[0], &cache);
    assert!(
        close(lo, [-0.1, -0.1, 0.0]) && close(hi, [0.1, 0.1, 0.2]),
        "{lo} {hi}"
    );
    let (lo, hi) = bounds(meshes[1], &cache);
    assert!(
        close(lo, [-0.05, -0.05, 0.2]) && close(hi, [0.05, 0.05, 0.3]),
        "{lo} {hi}"
    );
    let (lo, hi) = bounds(meshes[2], &cache);
    assert!(
        close(lo, [-0.05, -0.05, 0.35]) && close(hi, [0.05, 0.05, 0.45]),
        "{lo} {hi}"
    );
    let (lo, hi) = bounds(meshes[3], &cache);
    assert!(
        close(lo, [-0.04, -0.05, 0.55]) && close(hi, [0.04, 0.05, 0.65]),
        "{lo} {hi}"
    );
    // the tip's mesh is missing: its collision box in the base colour, and one warning
    let boxes: Vec<&Instance> = list
        .instances
        .iter()
        .filter(|i| i.shape == Shape::Cube)
        .collect();
    assert_eq!(boxes.len(), 2, "the tip's box and the object");
    assert_eq!(boxes[0].color, base);
    let tip = boxes[0].transform.transform_point3(Vec3::ZERO);
    assert!(close(tip, [0.0, 0.0, 0.75]), "{tip}");
    assert_eq!(cache.warnings.len(), 1, "{:?}", cache.warnings);
    assert!(
        cache.warnings[0].contains("\"tip\"") && cache.warnings[0].contains("meshes/gone.stl"),
        "{}",
        cache.warnings[0]
    );

    // turning joint 1 by 90 degrees turns the hand's long side (x, after the scale) onto y
    let n = cache.meshes.len();
    let mut turned = DrawList::new();
    let q = [std::f64::consts::FRAC_PI_2, 0.0, 0.0];
    turned.robot(
        &scene,
        &q,
        Paint::Look { base },
        RobotGeometry::Visual,
        &mut cache,
    );
    let hand = turned
        .instances
        .iter()
        .find(|i| i.color == [0.0, 1.0, 0.0, 1.0])
        .expect("the hand");
    let (lo, hi) = bounds(hand, &cache);
    assert!(
        close(lo, [-0.05, -0.04, 0.55]) && close(hi, [0.05, 0.04, 0.65]),
        "{lo} {hi}"
    );
    // each file is read once, and the warning is not repeated
    assert_eq!(cache.meshes.len(), n);
    assert_eq!(cache.warnings.len(), 1);

    // the collision layer with the look: every link's boxes in the collision colour (the
    // tip's box is its look already) inside a ghost of the meshes, and a tint colours the
    // ghost alike
    let mut both = DrawList::new();
    let red = [0.9, 0.1, 0.1, 1.0];
    both.robot(
        &scene,
        &[0.0; 3],
        Paint::Tint(red),
        RobotGeometry::Both,
        &mut cache,
    );
    let overlay = both
        .instances
        .iter()
        .filter(|i| i.color == COLLISION_OVERLAY)
        .count();
    assert_eq!(overlay, 3);
    assert!(both
        .instances
        .iter()
        .filter(|i| matches!(i.shape, Shape::Mesh(_)))
        .all(|i| i.color == [0.9, 0.1, 0.1, tapom::draw::GHOST_ALPHA]));
}

#[test]
fn smoothing_keeps_creases_and_blends_gentle_bends() {
    // a cube: every face meets its neighbours at 90 degrees, so each corner keeps its face's
    // normal
    let stl = tapom::mesh::load_visual(&mesh("base.stl")).expect("stl");
    let s = stl[0].mesh.smoothed(40.0);
    assert_eq!(s.positions.len(), 36);
    for t in s.indices.chunks_exact(3) {
        let p: Vec<Vec3> = t
            .iter()
            .map(|&k| Vec3::from(s.positions[k as usize]))
            .collect();
        let face = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        for &k in t {
            let n = Vec3::from(s.normals[k as usize]);
            assert!((n - face).length() < 1e-6, "{n} vs {face}");
        }
    }
    // two triangles folded by 20 degrees along a shared edge: the edge's corners get the
    // mean normal, the far corners their own
    let a = 10f32.to_radians();
    let tent = MeshData {
        positions: vec![
            [0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [a.cos(), 0.5, a.sin()],
            [-a.cos(), 0.5, a.sin()],
        ],
        indices: vec![0, 2, 1, 0, 1, 3],
        ..Default::default()
    };
    let s = tent.smoothed(40.0);
    // output corners: face one is (0, 2, 1), face two (0, 1, 3)
    let n = |k: usize| Vec3::from(s.normals[k]);
    for shared in [0, 2, 3, 4] {
        assert!((n(shared) - Vec3::Z).length() < 1e-6, "{}", n(shared));
    }
    assert!(
        (n(1) - Vec3::new(-a.sin(), 0.0, a.cos())).length() < 1e-6,
        "{}",
        n(1)
    );
    assert!(
        (n(5) - Vec3::new(a.sin(), 0.0, a.cos())).length() < 1e-6,
        "{}",
        n(5)
    );
}

#[test]
fn bad_visual_input_is_refused_or_reported_with_the_file() {
    // a material colour out of range is a URDF error naming the link and the material
    let urdf = std::fs::read_to_string(root().join("tests/fixtures/look/look.urdf")).unwrap();
    let bad = urdf.replace("0.5 0.5 0.5 1", "0.5 0.5 2 1");
    let dir = temp_files(&[("look.urdf", &bad)]);
    let e = tapom::robot::Robot::from_urdf(&dir.path().join("look.urdf"), "tip")
        .expect_err("rgba beyond 1");
    let msg = e.to_string();
    assert!(
        msg.contains("look.urdf") && msg.contains("\"base\"") && msg.contains("rgba"),
        "{msg}"
    );
    // a COLLADA index beyond its positions names the geometry; drawing it warns and falls
    // back to the link's collision box
    let dae = std::fs::read_to_string(mesh("hand.dae")).unwrap();
    let broken = dae.replace("3 0 0 0 4 0</p>", "3 0 0 0 9 0</p>");
    let dir = temp_files(&[("hand.dae", &broken)]);
    let e = tapom::mesh::load_visual(&dir.path().join("hand.dae")).expect_err("index 9");
    assert!(e.contains("pyramid-mesh") && e.contains("index 9"), "{e}");
    let mut cache = MeshCache::default();
    assert!(cache
        .visual("hand", &dir.path().join("hand.dae"), [1.0; 3])
        .is_none());
    assert!(
        cache.warnings[0].contains("hand.dae"),
        "{:?}",
        cache.warnings
    );
}

#[test]
fn info_and_robot_say_which_visual_meshes_are_missing() {
    let expected = "4 links with visual geometry: 4 meshes, 0 primitives; not found, drawn as \
                    collision geometry: tip (meshes/gone.stl)";
    let fixture = root().join("tests/fixtures/look");
    let info = common::tapom()
        .args(["info", &common::path_str(&fixture.join("look.toml"))])
        .output()
        .unwrap();
    assert!(info.status.success());
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(text.contains(&format!("look: {expected}")), "{text}");
    let robot = common::tapom()
        .args(["robot", &common::path_str(&fixture.join("look.urdf"))])
        .args(["--tip", "tip", "--dry-run", "--samples", "200"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&robot.stdout);
    assert!(
        robot.status.success(),
        "{}",
        String::from_utf8_lossy(&robot.stderr)
    );
    assert!(
        text.contains(&format!("look (drawn only): {expected}")),
        "{text}"
    );
}
