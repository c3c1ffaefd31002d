//! The high level on the bundled test scenes, with hand-computed answers: contact points,
//! channel counts, areas, centres, normals, rejection reasons, and the CLI output.

mod common;

use nalgebra::Vector3;
use tapom::events::{Collector, Event, NullObserver};
use tapom::scene::generate;
use tapom::topology::{self, LoopStatus, NodeId, Topology};
use tapom::Scene;

fn run(scene: &Scene, seed: u64) -> Topology {
    topology::analyze(
        scene,
        &scene.checker(),
        &scene.params,
        seed,
        &mut NullObserver,
    )
}

fn load(name: &str) -> (Scene, Topology) {
    let scene = Scene::load(common::scene_path(name)).unwrap();
    let t = run(&scene, 1);
    (scene, t)
}

fn close(a: Vector3<f64>, b: [f64; 3], tol: f64) -> bool {
    (a - Vector3::from(b)).norm() < tol
}

fn statuses(t: &Topology) -> Vec<LoopStatus> {
    t.loops.iter().map(|l| l.status).collect()
}

fn count(t: &Topology, s: LoopStatus) -> usize {
    t.loops.iter().filter(|l| l.status == s).count()
}

#[test]
fn window_has_one_channel_of_the_right_size_and_normal() {
    let (_, t) = load("window.toml");
    assert_eq!(t.segment_names.len(), 4);
    assert_eq!(t.contacts.contacts.len(), 4);
    // the top bar's underside meets the left post's top face in a 0.05 x 0.05 patch
    let top = t
        .segment_names
        .iter()
        .position(|n| n == "frame/top")
        .unwrap();
    let left = t
        .segment_names
        .iter()
        .position(|n| n == "frame/left")
        .unwrap();
    let c = t
        .contacts
        .contact_between(top, left)
        .expect("top touches left");
    assert!(close(c.point, [0.55, 0.225, 0.65], 1e-6), "{:?}", c.point);
    assert_eq!(statuses(&t), vec![LoopStatus::Channel]);
    assert_eq!(t.channels.len(), 1);
    let ch = &t.channels[0];
    // contact points at y = +-0.225, z = 0.25 / 0.65: a 0.45 x 0.40 rectangle
    assert!((ch.area - 0.18).abs() < 1e-6, "area {}", ch.area);
    assert!(close(ch.center, [0.55, 0.0, 0.45], 1e-6), "{:?}", ch.center);
    // the start (object at x = 0.2) is on the negative side
    assert!(
        close(ch.plane.normal, [1.0, 0.0, 0.0], 1e-6),
        "{:?}",
        ch.plane.normal
    );
    assert!((ch.inscribed_radius - 0.2).abs() < 1e-6);
    assert!((ch.thickness - 0.05).abs() < 1e-6);
    // the free opening between the bars' inner faces: 0.40 x 0.40
    assert_aperture(ch, 0.16, 0.2, [0.55, 0.0, 0.45]);
    // a 0.04 x 0.04 rod: the channel is far larger than its cross-section
    assert_eq!(t.w_pass[0], 1.0);
    assert!(t.w_reach[0] > 0.0 && t.w_reach[0] <= 1.0);
    assert!((t.weights[0] - (1.0 * t.w_reach[0] + 2.0 * t.w_pass[0])).abs() < 1e-12);
    assert_eq!(
        t.best_path().unwrap().nodes,
        vec![NodeId::Start, NodeId::Channel(0), NodeId::Goal]
    );
}

#[test]
fn grid_of_windows_gives_four_channels_and_composites() {
    let (_, t) = load("window_grid.toml");
    assert_eq!(t.channels.len(), 4);
    assert_eq!(
        count(&t, LoopStatus::Composite),
        2,
        "each row's union of two windows"
    );
    assert_eq!(t.loops.len(), 6);
    let mut want = vec![
        [0.55, 0.0, 0.45],
        [0.55, 0.0, 0.9],
        [0.55, 0.45, 0.45],
        [0.55, 0.45, 0.9],
    ];
    for c in &t.channels {
        let i = want
            .iter()
            .position(|w| close(c.center, *w, 1e-6))
            .unwrap_or_else(|| panic!("unexpected centre {:?}", c.center));
        want.remove(i);
    }
    for c in &t.channels {
        assert!((c.area - 0.18).abs() < 1e-6);
        assert!(close(c.plane.normal, [1.0, 0.0, 0.0], 1e-6));
    }
    for l in t.loops.iter().filter(|l| l.status == LoopStatus::Composite) {
        assert!(
            l.reason.contains("contains the opening of channel"),
            "{}",
            l.reason
        );
    }
}

#[test]
fn cube_frame_has_exactly_its_six_faces() {
    let (_, t) = load("cube_frame.toml");
    assert_eq!(t.segment_names.len(), 12);
    assert_eq!(
        t.contacts.contacts.len(),
        24,
        "each corner joins 3 bars pairwise"
    );
    assert_eq!(t.channels.len(), 6);
    // 8 corner triangles: degenerate or blocked
    let corner = t
        .loops
        .iter()
        .filter(|l| l.segments.len() == 3)
        .collect::<Vec<_>>();
    assert_eq!(corner.len(), 8);
    assert!(corner
        .iter()
        .all(|l| matches!(l.status, LoopStatus::Degenerate | LoopStatus::Blocked)));
    // every other rejected loop goes around two or three faces: non-planar
    for l in t.loops.iter().filter(|l| l.segments.len() > 4) {
        assert_eq!(l.status, LoopStatus::NonPlanar, "{:?}", l.segments);
    }
    assert!(
        t.loops
            .iter()
            .any(|l| l.segments.len() == 6 && l.status == LoopStatus::NonPlanar),
        "skew hexagons are found and rejected"
    );
    // faces: contact points at the bar centre lines, 0.45 m apart
    let (c, h) = ([0.7, 0.0, 0.45], 0.225);
    let mut want = vec![
        [c[0] - h, c[1], c[2]],
        [c[0] + h, c[1], c[2]],
        [c[0], c[1] - h, c[2]],
        [c[0], c[1] + h, c[2]],
        [c[0], c[1], c[2] - h],
        [c[0], c[1], c[2] + h],
    ];
    for ch in &t.channels {
        assert!((ch.area - 0.2025).abs() < 1e-6, "area {}", ch.area);
        assert!((ch.inscribed_radius - 0.225).abs() < 1e-6);
        let i = want
            .iter()
            .position(|w| close(ch.center, *w, 1e-6))
            .unwrap_or_else(|| panic!("unexpected centre {:?}", ch.center));
        want.remove(i);
        // the normal is the axis from the cube centre to the face
        let axis = (ch.center - Vector3::from(c)).normalize();
        assert!((ch.plane.normal.dot(&axis).abs() - 1.0).abs() < 1e-6);
    }
}

#[test]
fn table_has_no_loop() {
    let (_, t) = load("table.toml");
    assert_eq!(t.contacts.contacts.len(), 4, "each leg touches the top");
    assert!(t.loops.is_empty());
    assert!(t.channels.is_empty());
    // the only path left is the direct one
    assert_eq!(t.paths.len(), 1);
    assert_eq!(
        t.best_path().unwrap().nodes,
        vec![NodeId::Start, NodeId::Goal]
    );
}

#[test]
fn shelf_has_two_openings() {
    let (_, t) = load("shelf.toml");
    assert_eq!(t.channels.len(), 2);
    assert_eq!(count(&t, LoopStatus::Composite), 1);
    let mut areas: Vec<f64> = t.channels.iter().map(|c| c.area).collect();
    areas.sort_by(|a, b| a.partial_cmp(b).unwrap());
    // boards' end faces touch the side panels in patches centred at the board mid-depth:
    // openings 0.50 wide, 0.35 (upper) and 0.43 (lower) between contact heights
    assert!((areas[0] - 0.5 * 0.35).abs() < 1e-6, "{areas:?}");
    assert!((areas[1] - 0.5 * 0.43).abs() < 1e-6, "{areas:?}");
    for c in &t.channels {
        assert!(
            (c.thickness - 0.3).abs() < 1e-6,
            "the boards are 0.3 m deep"
        );
        assert!((c.center.x - 0.65).abs() < 1e-6);
    }
    // the free openings between the boards' and sides' inner faces: 0.50 wide, 0.40 (lower,
    // z 0.25-0.65) and 0.32 (upper, z 0.68-1.00) high
    let mut by_height: Vec<_> = t.channels.iter().collect();
    by_height.sort_by(|a, b| a.aperture.center.z.total_cmp(&b.aperture.center.z));
    assert_aperture(by_height[0], 0.5 * 0.4, 0.2, [0.65, 0.0, 0.45]);
    assert_aperture(by_height[1], 0.5 * 0.32, 0.16, [0.65, 0.0, 0.84]);
}

/// The aperture's area and inscribed radius within 1 % of the hand-computed hole, and its
/// inscribed circle's centre in the plane of the hole (only checked along the plane's
/// normal and where the circle is unique).
fn assert_aperture(c: &topology::Channel, area: f64, radius: f64, centre: [f64; 3]) {
    let a = &c.aperture;
    assert!(
        (a.area - area).abs() <= 0.01 * area,
        "aperture area {} != {area}",
        a.area
    );
    assert!(
        (a.inscribed_radius - radius).abs() <= 0.01 * radius,
        "inscribed radius {} != {radius}",
        a.inscribed_radius
    );
    let off = a.center - Vector3::from(centre);
    assert!(
        off.dot(&c.plane.normal).abs() < 1e-6,
        "centre {:?} off the plane of {centre:?}",
        a.center
    );
    // a square hole has one inscribed circle; a slot or rectangle a segment of them
    let along = off - c.plane.normal * off.dot(&c.plane.normal);
    let slack = (a.extents.0.max(a.extents.1) - radius).max(0.0) + 0.01 * radius;
    assert!(along.norm() <= slack, "centre {:?} vs {centre:?}", a.center);
}

/// A scene with window.toml's robot, object and query, and these obstacles.
fn scene_with(obstacles: &str) -> Scene {
    let text = std::fs::read_to_string(common::scene_path("window.toml")).unwrap();
    let head = &text[..text.find("[[obstacles]]").unwrap()];
    let tail = &text[text.find("[query]").unwrap()..];
    let full = format!("{head}{obstacles}\n{tail}").replace(
        "../assets",
        &common::root().join("assets").to_string_lossy(),
    );
    let dir = common::temp_files(&[("s.toml", &full)]);
    Scene::load(dir.path().join("s.toml")).unwrap()
}

fn parts(list: &[(&str, &str)]) -> String {
    let mut s = String::from("[[obstacles]]\nname = \"o\"\n");
    for (name, body) in list {
        s += &format!("[[obstacles.parts]]\nname = \"{name}\"\n{body}\n");
    }
    s
}

/// Four big boxes around a 0.2 m square hole, built the natural way: they touch at the
/// centres of their shared faces, far out in the wall, so the paper's contact polygon
/// (0.7 x 0.2) is mostly wall. The aperture is the hole.
#[test]
fn a_wall_of_big_boxes_around_a_small_hole_is_one_channel_of_the_holes_size() {
    let scene = scene_with(&parts(&[
        (
            "top",
            "shape = \"box\"\nsize = [0.1, 1.2, 0.5]\nxyz = [0.55, 0.0, 0.8]",
        ),
        (
            "bottom",
            "shape = \"box\"\nsize = [0.1, 1.2, 0.5]\nxyz = [0.55, 0.0, 0.1]",
        ),
        (
            "left",
            "shape = \"box\"\nsize = [0.1, 0.5, 0.2]\nxyz = [0.55, 0.35, 0.45]",
        ),
        (
            "right",
            "shape = \"box\"\nsize = [0.1, 0.5, 0.2]\nxyz = [0.55, -0.35, 0.45]",
        ),
    ]));
    let t = run(&scene, 1);
    assert_eq!(
        statuses(&t),
        vec![LoopStatus::Channel],
        "{:?}",
        t.loops[0].reason
    );
    let c = &t.channels[0];
    assert!(
        (c.area - 0.7 * 0.2).abs() < 1e-6,
        "contact polygon {}",
        c.area
    );
    assert!(close(c.plane.normal, [1.0, 0.0, 0.0], 1e-6));
    assert!((c.thickness - 0.1).abs() < 1e-6);
    assert_aperture(c, 0.04, 0.1, [0.55, 0.0, 0.45]);
    assert!(close(c.aperture.center, [0.55, 0.0, 0.45], 1e-3));
    // the rod (0.04 square) fits with room: full passability
    assert_eq!(t.w_pass[0], 1.0);
    assert_eq!(
        t.best_path().unwrap().nodes,
        vec![NodeId::Start, NodeId::Channel(0), NodeId::Goal]
    );
}

/// A square frame of four cylinders (radius 0.03): the uprights' end caps rest on the
/// rails. The hole between the surfaces is 0.3 x 0.3.
#[test]
fn a_frame_of_cylinders_has_the_holes_aperture() {
    let rail = |z: f64| {
        format!(
            "shape = \"cylinder\"\nradius = 0.03\nlength = 0.42\nxyz = [0.55, 0.0, {z}]\nrpy = [1.5707963267948966, 0, 0]"
        )
    };
    let post = |y: f64| {
        format!("shape = \"cylinder\"\nradius = 0.03\nlength = 0.3\nxyz = [0.55, {y}, 0.45]")
    };
    let scene = scene_with(&parts(&[
        ("top", &rail(0.63)),
        ("bottom", &rail(0.27)),
        ("left", &post(0.18)),
        ("right", &post(-0.18)),
    ]));
    let t = run(&scene, 1);
    assert_eq!(t.contacts.contacts.len(), 4);
    assert_eq!(
        statuses(&t),
        vec![LoopStatus::Channel],
        "{:?}",
        t.loops[0].reason
    );
    let c = &t.channels[0];
    assert!(
        close(c.plane.normal, [1.0, 0.0, 0.0], 1e-3),
        "{:?}",
        c.plane.normal
    );
    assert_aperture(c, 0.09, 0.15, [0.55, 0.0, 0.45]);
}

/// The bundled shelf with a back panel that touches all five boards: every board, side and
/// the back meet at corners, giving six board-side-back triangles. Three parts with a common
/// point bound no hole, so those are artifacts, and they no longer make the two real
/// compartment openings "composite".
#[test]
fn a_shelf_with_a_back_panel_gives_exactly_its_two_openings() {
    let text = std::fs::read_to_string(common::scene_path("shelf.toml")).unwrap();
    let back = "[[obstacles.parts]]\nname = \"back\"\nshape = \"box\"\nsize = [0.03, 0.56, 0.81]\nxyz = [0.815, 0.0, 0.625]\n\n[query]";
    let text = text.replacen("[query]", back, 1).replace(
        "../assets",
        &common::root().join("assets").to_string_lossy(),
    );
    let dir = common::temp_files(&[("s.toml", &text)]);
    let scene = Scene::load(dir.path().join("s.toml")).unwrap();
    let t = run(&scene, 1);
    assert_eq!(t.segment_names.len(), 6);
    assert_eq!(count(&t, LoopStatus::Artifact), 6, "{:?}", statuses(&t));
    for l in t.loops.iter().filter(|l| l.status == LoopStatus::Artifact) {
        assert_eq!(l.segments.len(), 3);
        assert!(l.reason.contains("no hole"), "{}", l.reason);
    }
    assert_eq!(t.channels.len(), 2, "{:?}", statuses(&t));
    assert_eq!(
        count(&t, LoopStatus::Composite),
        1,
        "the union of both compartments"
    );
    for c in &t.channels {
        assert!(
            close(c.plane.normal, [1.0, 0.0, 0.0], 1e-6)
                || close(c.plane.normal, [-1.0, 0.0, 0.0], 1e-6)
        );
    }
    let mut by_height: Vec<_> = t.channels.iter().collect();
    by_height.sort_by(|a, b| a.aperture.center.z.total_cmp(&b.aperture.center.z));
    assert_aperture(by_height[0], 0.5 * 0.4, 0.2, [0.65, 0.0, 0.45]);
    assert_aperture(by_height[1], 0.5 * 0.32, 0.16, [0.65, 0.0, 0.84]);
}

#[test]
fn slot_is_one_thin_wide_channel() {
    let (_, t) = load("slot.toml");
    assert_eq!(t.channels.len(), 1);
    let c = &t.channels[0];
    assert!(
        (c.area - 0.08).abs() < 1e-6,
        "0.8 x 0.1 between contact points: {}",
        c.area
    );
    assert!((c.inscribed_radius - 0.05).abs() < 1e-6);
    assert!((c.thickness - 0.1).abs() < 1e-6);
    assert!(close(c.center, [0.55, 0.0, 0.45], 1e-6));
    // the free slot between the blocks' inner faces: 0.6 x 0.1
    assert_aperture(c, 0.06, 0.05, [0.55, 0.0, 0.45]);
    assert_eq!(t.w_pass[0], 1.0, "0.05 m >= the rod's 0.02 m half-width");
}

#[test]
fn a_loop_around_a_filled_panel_is_blocked() {
    let text = std::fs::read_to_string(common::scene_path("window.toml")).unwrap().replace(
        "[query]",
        "[[obstacles]]\nname = \"panel\"\n[[obstacles.parts]]\nname = \"glass\"\nshape = \"box\"\nsize = [0.02, 0.4, 0.4]\nxyz = [0.55, 0.0, 0.45]\n\n[query]",
    );
    let dir = common::temp_files(&[(
        "w.toml",
        &text.replace(
            "../assets",
            &common::root().join("assets").to_string_lossy(),
        ),
    )]);
    let scene = Scene::load(dir.path().join("w.toml")).unwrap();
    let t = run(&scene, 1);
    assert!(t.channels.is_empty(), "{:?}", statuses(&t));
    let frame = t
        .loops
        .iter()
        .find(|l| l.segments.len() == 4)
        .expect("the four bars still form a loop");
    assert_eq!(frame.status, LoopStatus::Blocked);
    assert!(frame.reason.contains("fill the hole"), "{}", frame.reason);
    // the panel touches every bar: bar-panel-bar triangles, whose three parts share the
    // panel's corner, so they bound no hole (artifacts)
    let triangles: Vec<_> = t.loops.iter().filter(|l| l.segments.len() == 3).collect();
    assert_eq!(triangles.len(), 4);
    assert!(
        triangles.iter().all(|l| l.status == LoopStatus::Artifact),
        "{:?}",
        statuses(&t)
    );
}

#[test]
fn too_narrow_for_the_object_is_blocked() {
    // a 0.03 m slot for a 0.04 m rod: the inscribed radius 0.015 < 0.02 half-width
    let text = std::fs::read_to_string(common::scene_path("slot.toml"))
        .unwrap()
        .replace(
            "size = [0.1, 1.0, 0.4]\nxyz = [0.55, 0.0, 0.7]",
            "size = [0.1, 1.0, 0.4]\nxyz = [0.55, 0.0, 0.63]",
        )
        .replace(
            "size = [0.1, 0.2, 0.1]\nxyz = [0.55, 0.4, 0.45]",
            "size = [0.1, 0.2, 0.03]\nxyz = [0.55, 0.4, 0.415]",
        )
        .replace(
            "size = [0.1, 0.2, 0.1]\nxyz = [0.55, -0.4, 0.45]",
            "size = [0.1, 0.2, 0.03]\nxyz = [0.55, -0.4, 0.415]",
        );
    assert_eq!(text.matches("0.415]").count(), 2);
    let dir = common::temp_files(&[(
        "s.toml",
        &text.replace(
            "../assets",
            &common::root().join("assets").to_string_lossy(),
        ),
    )]);
    let scene = Scene::load(dir.path().join("s.toml")).unwrap();
    let t = run(&scene, 1);
    // no free circle of the rod's half-width fits: the loop is blocked, not a channel
    assert!(t.channels.is_empty(), "{:?}", statuses(&t));
    assert_eq!(t.loops.len(), 1);
    assert_eq!(t.loops[0].status, LoopStatus::Blocked);
    assert!(
        t.loops[0].reason.contains("radius 0.0150 m")
            && t.loops[0].reason.contains("half-width 0.0200 m"),
        "{}",
        t.loops[0].reason
    );
}

#[test]
fn generated_grid_wall_has_one_channel_per_cell() {
    let file = generate::grid_wall(
        common::root().join("assets/robots/ur5e.urdf"),
        6,
        4,
        0.3,
        0.04,
        1.6,
    );
    let scene = Scene::from_file(&common::root().join("generated.toml"), file).unwrap();
    let t = run(&scene, 0);
    assert_eq!(t.segment_names.len(), 5 + 4 * 7);
    assert_eq!(t.channels.len(), 24);
    // per row, every pair of posts closes a loop: C(7, 2) = 21, of which 6 are cells
    assert_eq!(t.loops.len(), 4 * 21);
    assert_eq!(count(&t, LoopStatus::Composite), 4 * 15);
    for c in &t.channels {
        // contact points: post centre lines 0.34 apart, rail faces 0.30 apart
        assert!((c.area - 0.34 * 0.30).abs() < 1e-6, "{}", c.area);
    }
}

#[test]
fn generated_scaffold_finds_every_bay_face() {
    let file = generate::scaffold(
        common::root().join("assets/robots/ur5e.urdf"),
        (2, 2, 1),
        1.0,
        0.05,
    );
    let scene = Scene::from_file(&common::root().join("generated.toml"), file).unwrap();
    let t = run(&scene, 0);
    // faces of a 2 x 2 x 1 lattice: 2*2*2 + 2*3*1 + 3*2*1 = 20
    assert_eq!(t.channels.len(), 20);
    assert!(!t.loops_truncated);
}

#[test]
fn same_seed_same_result_and_events_match() {
    let scene = Scene::load(common::scene_path("window_grid.toml")).unwrap();
    let a = run(&scene, 7).to_json();
    let b = run(&scene, 7).to_json();
    let strip = |mut v: serde_json::Value| {
        v["timings"] = serde_json::Value::Null;
        v
    };
    assert_eq!(strip(a.clone()), strip(b));
    let c = strip(run(&scene, 8).to_json());
    assert_ne!(strip(a), c, "another seed samples other poses");

    let mut obs = Collector::default();
    let t = topology::analyze(&scene, &scene.checker(), &scene.params, 7, &mut obs);
    let n = |f: fn(&Event) -> bool| obs.events.iter().filter(|e| f(e)).count();
    assert_eq!(n(|e| matches!(e, Event::Segments { .. })), 1);
    assert_eq!(
        n(|e| matches!(e, Event::Contact { .. })),
        t.contacts.contacts.len()
    );
    assert_eq!(n(|e| matches!(e, Event::Loop { .. })), t.loops.len());
    assert_eq!(n(|e| matches!(e, Event::Channel { .. })), 4);
    assert_eq!(n(|e| matches!(e, Event::ChannelWeight { .. })), 4);
    assert_eq!(
        n(|e| matches!(e, Event::GraphEdge { .. })),
        t.graph.edges.len()
    );
    assert_eq!(n(|e| matches!(e, Event::Path { .. })), t.paths.len());
    assert_eq!(n(|e| matches!(e, Event::StageFinished { .. })), 5);
}

#[test]
fn cli_json_and_parameter_overrides() {
    let window = common::scene_path("window.toml");
    let topo = |extra: &[&str]| {
        let mut args: Vec<std::ffi::OsString> = vec!["topology".into(), "--json".into()];
        args.extend(extra.iter().map(|a| a.into()));
        args.push(window.clone().into());
        common::tapom_json(args)
    };
    let v = topo(&["--seed", "3"]);
    assert_eq!(v["segments"], 4);
    assert_eq!(v["channels"].as_array().unwrap().len(), 1);
    assert_eq!(v["loops"][0]["status"], "channel");
    assert_eq!(v["loops"][0]["channel"], 0);
    assert_eq!(v["best_path"], serde_json::json!(["start", 0, "goal"]));
    assert!(v["contacts"][0]["point"].as_array().unwrap().len() == 3);
    // every path's score is the formula applied to the printed weights
    let w = v["channels"][0]["weight"].as_f64().unwrap();
    let e = |a: &str, b: serde_json::Value| {
        v["edges"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["from"] == a && e["to"] == b)
            .unwrap()["weight"]
            .as_f64()
            .unwrap()
    };
    let want = (1.0 * e("start", serde_json::json!(0))
        + w * v["edges"]
            .as_array()
            .unwrap()
            .iter()
            .find(|x| x["from"] == 0 && x["to"] == "goal")
            .unwrap()["weight"]
            .as_f64()
            .unwrap()
        + 1.0)
        / 27.0;
    assert!((v["paths"][0]["score"].as_f64().unwrap() - want).abs() < 1e-12);

    // a loop needs 4 bars here: with max_loop_len 3 nothing is found
    let v = topo(&["--max-loop-len", "3"]);
    assert_eq!(v["loops"].as_array().unwrap().len(), 0);
    // a huge epsilon keeps no edge, so there is no path
    let v = topo(&["--epsilon", "1000"]);
    assert!(v["paths"].as_array().unwrap().is_empty());
    assert!(v["best_path"].is_null());
    // a bad override is an input error that names the flag
    let out = common::tapom()
        .args(["topology", "--goal-bias", "2"])
        .arg(common::scene_path("window.toml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--goal-bias") && err.contains("must be in [0, 1]"),
        "{err}"
    );
}
