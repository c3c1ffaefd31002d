//! The desktop app driven through its UI (egui_kittest, no window), and the renderer checked
//! on real pixels (offscreen; Mesa's lavapipe in CI). Needs the `viewer` feature.
//!
//! Rendering tests skip with a printed reason when there is no graphics adapter; with
//! `TAPOM_CI=1` (set by `.ci/run`, which installs mesa-vulkan-drivers) they fail instead.

mod common;

use egui_kittest::kittest::{NodeT, Queryable};
use egui_kittest::Harness;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use tapom::draw::{Camera, DrawList, MeshCache};
use tapom::viewer::app::App;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A bundled scene copied to a temporary folder with its relative paths made absolute, so
/// saving never touches the repository.
fn copy_scene(name: &str) -> (tempfile::TempDir, PathBuf) {
    let text = std::fs::read_to_string(root().join("scenes").join(name)).unwrap();
    let assets = root().join("assets");
    let text = text.replace("\"../assets", &format!("\"{}", assets.display()));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    (dir, path)
}

fn harness(path: &Path) -> Harness<'static, App> {
    let mut app = App::open(path).unwrap();
    app.ctl.synchronous = true;
    Harness::builder()
        .with_size(egui::vec2(1500.0, 1100.0))
        .with_max_steps(40)
        .build_ui_state(|ui, app: &mut App| app.ui(ui), app)
}

fn channel_areas(app: &App) -> Vec<f64> {
    app.ctl.topology.channels.iter().map(|c| c.area).collect()
}

#[test]
fn adding_a_part_adds_it_to_the_scene_and_undo_removes_it() {
    let (_d, path) = copy_scene("window.toml");
    let mut h = harness(&path);
    h.run();
    assert_eq!(h.state().ctl.doc.scene().parts.len(), 4);
    h.get_by_label("Add box").click();
    h.run();
    let scene = h.state().ctl.doc.scene();
    assert_eq!(scene.parts.len(), 5);
    assert_eq!(scene.parts[4].name, "obstacle1/box1");
    assert_eq!(scene.parts[4].primitive.kind(), "box");
    assert_eq!(h.state().ctl.selection, vec![4]);
    assert!(h.state().ctl.doc.dirty());
    // the title says so
    assert!(h.query_by_label("window (unsaved)").is_some());
    h.get_by_label("Undo").click();
    h.run();
    assert_eq!(h.state().ctl.doc.scene().parts.len(), 4);
    assert!(!h.state().ctl.doc.dirty());
    h.get_by_label("Redo").click();
    h.run();
    assert_eq!(h.state().ctl.doc.scene().parts.len(), 5);
}

#[test]
fn editing_a_part_changes_the_channel_table() {
    let (_d, path) = copy_scene("window.toml");
    let mut h = harness(&path);
    h.run();
    let before = channel_areas(h.state());
    assert_eq!(before.len(), 1);
    // the contact polygon of the four bars: 0.45 m between the top and bottom contacts
    // times 0.40 m between the side bars' contacts
    assert!((before[0] - 0.18).abs() < 1e-6, "{before:?}");
    let label = format!("{:.4}", before[0]);
    assert!(h.query_by_label(&label).is_some(), "table shows {label}");
    // select the top bar in the scene tree and lower it by 5 cm with its z field (it then
    // overlaps the side bars, whose contacts move down with it)
    h.get_by_label("frame/top (box)").click();
    h.run();
    assert_eq!(h.state().ctl.selection, vec![0]);
    h.get_by_label("z").set_value_accesskit(0.625);
    h.run();
    assert!((h.state().ctl.doc.scene().parts[0].pose.translation.z - 0.625).abs() < 1e-9);
    let after = channel_areas(h.state());
    assert_eq!(after.len(), 1);
    // what the core computes for the same edit, and clearly smaller than before
    let edited = {
        let scene = tapom::Scene::load(&path).unwrap();
        let mut obstacles = scene.file.obstacles.clone();
        obstacles[0].parts[0].xyz[2] = 0.625;
        scene.with_obstacles(&obstacles, &scene.file.query).unwrap()
    };
    let topo = tapom::topology::analyze(
        &edited,
        &edited.checker(),
        &edited.params,
        0,
        &mut tapom::events::NullObserver,
    );
    assert!(
        (after[0] - topo.channels[0].area).abs() < 1e-12,
        "{after:?}"
    );
    assert!(before[0] - after[0] > 0.01, "{before:?} -> {after:?}");
    let label = format!("{:.4}", after[0]);
    assert!(h.query_by_label(&label).is_some(), "table shows {label}");
    // one undo step for the edit
    assert_eq!(h.state().ctl.doc.undo_label(), Some("edit frame/top"));
}

#[test]
fn segmenting_the_scan_into_four_boxes_gives_the_window_channel_and_saves() {
    let (_d, path) = copy_scene("segment.toml");
    let mut h = harness(&path);
    h.run();
    assert_eq!(h.state().ctl.doc.scene().parts.len(), 0);
    assert!(h.state().ctl.topology.channels.is_empty());
    // the four bars of the scan, as a user would type them
    let bars = [
        ([0.55, 0.0, 0.675], [0.05, 0.5, 0.05]),
        ([0.55, 0.0, 0.225], [0.05, 0.5, 0.05]),
        ([0.55, 0.225, 0.45], [0.05, 0.05, 0.4]),
        ([0.55, -0.225, 0.45], [0.05, 0.05, 0.4]),
    ];
    for (xyz, size) in bars {
        h.get_by_label("Add box").click();
        h.run();
        for (k, n) in ["x", "y", "z"].iter().enumerate() {
            h.get_by_label(n).set_value_accesskit(xyz[k]);
            h.run();
        }
        for (k, n) in ["size x", "size y", "size z"].iter().enumerate() {
            h.get_by_label(n).set_value_accesskit(size[k]);
            h.run();
        }
    }
    let app = h.state();
    let names: Vec<&str> = app
        .ctl
        .doc
        .scene()
        .parts
        .iter()
        .map(|p| p.name.as_str())
        .collect();
    assert_eq!(names, ["gate/box1", "gate/box2", "gate/box3", "gate/box4"]);
    // the same channel as the hand-made window scene
    let window = tapom::Scene::load(root().join("scenes/window.toml")).unwrap();
    let topo = tapom::topology::analyze(
        &window,
        &window.checker(),
        &window.params,
        0,
        &mut tapom::events::NullObserver,
    );
    let areas = channel_areas(app);
    assert_eq!(areas.len(), 1);
    assert!((areas[0] - topo.channels[0].area).abs() < 1e-9, "{areas:?}");
    h.get_by_label("Save").click();
    h.run();
    assert!(!h.state().ctl.doc.dirty());
    let saved = tapom::Scene::load(&path).unwrap();
    assert_eq!(saved.parts.len(), 4);
    assert_eq!(
        saved.obstacles[0].mesh.as_deref().map(|m| m.exists()),
        Some(true)
    );
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("# The segmentation tutorial"), "{text}");
}

/// Runs Auto-segment on the gate of `scenes/segment.toml` through the UI and waits for its
/// proposals: on the job's own channel, with a ceiling (`wait_segmentation`), not on a quiet
/// interval. Returns them.
fn auto_segment_gate(h: &mut Harness<'static, App>) -> Vec<tapom::scene::edit::Proposal> {
    // the gate is selected by its mesh in the scene tree
    h.get_by_label("mesh gate_scan.obj").click();
    h.run();
    assert_eq!(h.state().ctl.segment_target(), Some(0));
    assert!(h.query_by_label("Auto-segment gate").is_some());
    h.get_by_label("Auto-segment").click();
    // a few frames only: while the job runs its spinner repaints without end
    h.run_steps(2);
    // the job may already have been collected by a frame; otherwise wait for it
    if h.state().ctl.segmenting() {
        assert!(
            h.state_mut()
                .ctl
                .wait_segmentation(Duration::from_secs(300)),
            "no segmentation result within 300 s"
        );
    }
    h.run();
    assert!(!h.state().ctl.segmenting());
    let (is_err, msg) = h.state().ctl.status.clone().unwrap();
    assert!(!is_err, "{msg}");
    h.state().ctl.doc.proposals().to_vec()
}

/// The channel areas (m^2) of the live topology, once it is the current revision's.
fn live_channels(h: &Harness<App>) -> Vec<f64> {
    assert!(!h.state().ctl.topology_pending());
    channel_areas(h.state())
}

/// Auto-segment on the scanned gate: four box proposals listed with their fit errors and
/// the stages that made them; Accept all is one undo step that gives the gate its four parts
/// and the live topology its channel; Ctrl+Z takes the parts back out and the proposals
/// back in, Ctrl+Shift+Z the other way.
#[test]
fn auto_segment_proposes_the_gate_bars_and_accept_all_is_one_undo_step() {
    let (_d, path) = copy_scene("segment.toml");
    let mut h = harness(&path);
    h.run();
    let props = auto_segment_gate(&mut h);
    assert_eq!(props.len(), 4, "{props:?}");
    assert!(props.iter().all(|p| p.spec.shape == "box"), "{props:?}");
    assert!(props
        .iter()
        .all(|p| p.source == "gate" && p.obstacle == "gate"));
    for p in &props {
        // each listed with its shape, size and fit error in mm (a noisy scan: never 0)
        assert!(p.rms > 0.0 && p.max >= p.rms, "{p:?}");
        let s = p.spec.size.unwrap();
        for label in [
            format!("gate/{}", p.name()),
            format!("{:.3} x {:.3} x {:.3} m", s[0], s[1], s[2]),
            format!("rms {:.1} mm", p.rms * 1e3),
            format!("max {:.1} mm", p.max * 1e3),
        ] {
            assert!(h.get_all_by_label(&label).count() >= 1, "{label} listed");
        }
    }
    assert_eq!(h.get_all_by_label("box").count(), 4);
    // exactly what the core's segmentation of the gate proposes, and its stages as they
    // finished, in order, each shown
    let mut events = tapom::events::Collector { events: Vec::new() };
    let seg = tapom::segment::scene::segment_obstacle(
        &h.state().ctl.doc.obstacles()[0],
        &path,
        "obstacles[0]",
        &tapom::segment::SegmentParams::default(),
        &mut events,
    )
    .unwrap();
    let core: Vec<_> = seg
        .parts()
        .map(|p| (p.spec.clone(), p.fit.rms, p.fit.max))
        .collect();
    let app: Vec<_> = props
        .iter()
        .map(|p| (p.spec.clone(), p.rms, p.max))
        .collect();
    assert_eq!(app, core);
    let stages: Vec<&str> = events
        .events
        .iter()
        .filter_map(|e| match e {
            tapom::events::Event::StageFinished { stage, .. } => Some(stage.as_str()),
            _ => None,
        })
        .collect();
    assert_eq!(stages.first(), Some(&"mesh"));
    assert!(stages.contains(&"decomposition") && stages.contains(&"fitting"));
    let (name, progress) = h.state().ctl.segment_progress.clone().unwrap();
    assert_eq!(name, "gate");
    let shown: Vec<&str> = progress.finished.iter().map(|(s, _)| s.as_str()).collect();
    assert_eq!(shown, stages);
    assert_eq!(progress.parts, 4);
    for (stage, seconds) in &progress.finished {
        assert!(h
            .query_by_label(&format!("{stage} {seconds:.2} s"))
            .is_some());
    }
    // proposals are neither in the scene nor in its topology, nor unsaved changes
    assert!(h.state().ctl.doc.scene().parts.is_empty());
    assert!(live_channels(&h).is_empty());
    assert!(!h.state().ctl.doc.dirty());
    assert_eq!(h.state().ctl.doc.undo_label(), Some("auto-segment gate"));

    h.get_by_label("Accept all").click();
    h.run();
    let specs: Vec<_> = props.iter().map(|p| p.spec.clone()).collect();
    let doc = &h.state().ctl.doc;
    assert_eq!(doc.obstacles().len(), 1);
    assert_eq!(doc.obstacles()[0].parts, specs);
    let names: Vec<&str> = doc.scene().parts.iter().map(|p| p.name.as_str()).collect();
    let want: Vec<String> = props.iter().map(|p| format!("gate/{}", p.name())).collect();
    assert_eq!(names, want);
    assert!(doc.proposals().is_empty());
    assert_eq!(doc.undo_label(), Some("accept 4 proposals"));
    // the live topology of the accepted parts: the frame's opening
    let areas = live_channels(&h);
    assert_eq!(areas.len(), 1, "{areas:?}");
    assert!(h.query_by_label_contains("4 parts, 1 channels").is_some());

    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run();
    let doc = &h.state().ctl.doc;
    assert!(doc.obstacles()[0].parts.is_empty());
    assert!(doc.scene().parts.is_empty());
    assert_eq!(doc.proposals(), props.as_slice());
    assert_eq!(doc.redo_label(), Some("accept 4 proposals"));
    assert!(live_channels(&h).is_empty());
    assert_eq!(h.get_all_by_label("box").count(), 4);

    h.key_press_modifiers(
        egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
        egui::Key::Z,
    );
    h.run();
    let doc = &h.state().ctl.doc;
    assert_eq!(doc.obstacles()[0].parts, specs);
    assert!(doc.proposals().is_empty());
    assert_eq!(live_channels(&h), areas);
}

/// Reject one proposal, then Ctrl+Z brings it back in its place; Edit part accepts one and
/// selects it for the gizmo and the fields; each is one undo step.
#[test]
fn a_rejected_proposal_comes_back_on_undo_and_edit_selects_the_accepted_part() {
    let (_d, path) = copy_scene("segment.toml");
    let mut h = harness(&path);
    h.run();
    let props = auto_segment_gate(&mut h);
    assert_eq!(props.len(), 4, "{props:?}");

    h.get_all_by_label("Reject").nth(1).unwrap().click();
    h.run();
    let mut rest = props.clone();
    rest.remove(1);
    assert_eq!(h.state().ctl.doc.proposals(), rest.as_slice());
    let label = format!("reject {}", props[1].name());
    assert_eq!(h.state().ctl.doc.undo_label(), Some(label.as_str()));
    assert_eq!(h.get_all_by_label("box").count(), 3);
    assert!(h.state().ctl.doc.scene().parts.is_empty());
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run();
    assert_eq!(h.state().ctl.doc.proposals(), props.as_slice());
    assert_eq!(h.get_all_by_label("box").count(), 4);

    // Edit part: accepted and selected, its fields shown for editing
    h.get_all_by_label("Edit part").nth(2).unwrap().click();
    h.run();
    let doc = &h.state().ctl.doc;
    assert_eq!(doc.obstacles()[0].parts, [props[2].spec.clone()]);
    let label = format!("accept {}", props[2].name());
    assert_eq!(doc.undo_label(), Some(label.as_str()));
    assert_eq!(h.state().ctl.selection, vec![0]);
    assert!(h
        .query_by_label(&format!("gate/{}", props[2].name()))
        .is_some());
    let x = h.get_by_label("x");
    assert_eq!(
        x.accesskit_node().numeric_value(),
        Some(props[2].spec.xyz[0])
    );
    // the field edits the accepted part (one more undo step)
    x.set_value_accesskit(0.6);
    h.run();
    assert_eq!(h.state().ctl.doc.obstacles()[0].parts[0].xyz[0], 0.6);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run();
    assert!(h.state().ctl.doc.scene().parts.is_empty());
    assert_eq!(h.state().ctl.doc.proposals(), props.as_slice());
    assert!(h.state().ctl.selection.is_empty());
}

#[test]
fn step_advances_one_event() {
    let (_d, path) = copy_scene("window.toml");
    let mut h = harness(&path);
    h.run();
    h.get_by_label("Plan").click();
    h.run_steps(2);
    assert!(h.state().ctl.is_planning());
    // paused before the first event: the planner thread is parked at its gate with nothing
    // let through (a state of the worker, not a quiet interval)
    let deadline = Duration::from_secs(120);
    assert_eq!(h.state().ctl.wait_planner_parked(deadline), Some(0));
    h.run_steps(2);
    assert_eq!(h.state().ctl.plan_events(), 0);
    for n in 1..=3 {
        h.get_by_label("Step").click();
        h.run_steps(1);
        // one event let through, and parked again waiting for the next permit: every event
        // it let through is already delivered, so a second one cannot follow
        assert_eq!(h.state().ctl.wait_planner_parked(deadline), Some(n as u64));
        h.run_steps(2);
        assert_eq!(h.state().ctl.plan_events(), n, "step {n}");
    }
    // the first events are the high level's: sub-obstacles, then the contact graph stage
    let log = &h.state().ctl.trace().log;
    assert_eq!(log[0], "4 sub-obstacles");
    assert_eq!(log[1], "stage contact_graph started");
    // Run plays the rest and ends with a trajectory to scrub
    h.state_mut().ctl.speed = 1000.0;
    h.get_by_label("Run").click();
    let t = Instant::now();
    while h.state().ctl.trajectory().is_none() {
        assert!(t.elapsed() < Duration::from_secs(120), "no trajectory");
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(20));
    }
    h.run_steps(2);
    assert!(h.query_by_label("Play").is_some());
    let n = h.state().ctl.trajectory().unwrap().len();
    assert!(n >= 2);
    // Reset drops the run
    h.get_by_label("Reset").click();
    h.run_steps(2);
    assert!(!h.state().ctl.is_planning());
}

fn press(h: &Harness<App>, pos: egui::Pos2, pressed: bool) {
    h.event(egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers: egui::Modifiers::NONE,
    });
}

#[test]
fn clicking_a_part_in_the_view_selects_it_and_the_gizmo_moves_it() {
    let (_d, path) = copy_scene("window.toml");
    let mut h = harness(&path);
    h.run();
    // click the middle of the left bar's front face (seen from the default camera)
    let centre = glam::Vec3::new(0.55, 0.225, 0.45);
    let at = h.state().screen_pos(centre).unwrap();
    assert!(h.state().viewport_rect.contains(at));
    h.hover_at(at);
    h.run();
    press(&h, at, true);
    h.run();
    press(&h, at, false);
    h.run();
    assert_eq!(h.state().ctl.selection, vec![2], "frame/left is part 2");
    // clicking empty space clears the selection
    let sky = h.state().viewport_rect.left_top() + egui::vec2(10.0, 10.0);
    h.hover_at(sky);
    press(&h, sky, true);
    h.run();
    press(&h, sky, false);
    h.run();
    assert!(h.state().ctl.selection.is_empty());
    // select it again in the tree, then drag its z handle (move mode) by the handle's length
    h.get_by_label("frame/left (box)").click();
    h.run();
    let len = h.state().camera.distance * 0.12;
    let knob = h.state().screen_pos(centre + glam::Vec3::Z * len).unwrap();
    let base = h.state().screen_pos(centre).unwrap();
    h.hover_at(knob);
    h.run();
    press(&h, knob, true);
    h.run();
    let target = knob + (knob - base);
    for k in 1..=10 {
        h.hover_at(knob + (target - knob) * (k as f32 / 10.0));
        h.run();
    }
    press(&h, target, false);
    h.run();
    let z = h.state().ctl.doc.scene().parts[2].pose.translation.z;
    assert!(
        (z - (0.45 + len as f64)).abs() < 1e-3,
        "z = {z}, expected {}",
        0.45 + len
    );
    // the whole drag is one undo step, and Ctrl+Z takes it back
    assert_eq!(h.state().ctl.doc.undo_label(), Some("move frame/left"));
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run();
    assert!((h.state().ctl.doc.scene().parts[2].pose.translation.z - 0.45).abs() < 1e-12);
    assert!(h.state().ctl.doc.undo_label().is_none());
}

/// Drags the primary button from `from` to `to` in ten moves, as a user would.
fn drag(h: &mut Harness<App>, from: egui::Pos2, to: egui::Pos2) {
    h.hover_at(from);
    h.run();
    press(h, from, true);
    h.run();
    for k in 1..=10 {
        h.hover_at(from + (to - from) * (k as f32 / 10.0));
        h.run();
    }
    press(h, to, false);
    h.run();
}

fn left_bar(h: &Harness<App>) -> tapom::scene::file::PartSpec {
    let r = tapom::scene::edit::PartRef {
        obstacle: 0,
        part: 2,
    };
    h.state().ctl.doc.part(r).unwrap().clone()
}

/// The resize and rotate handles and a size field, each driven through the UI: the part
/// changes by what the drag or the field says, each is one undo step with its label, Ctrl+Z
/// gives back the exact part before it and Ctrl+Shift+Z (or Redo) the exact part after it.
#[test]
fn resize_and_rotate_drags_and_a_field_edit_are_one_undo_step_each() {
    let (_d, path) = copy_scene("window.toml");
    let mut h = harness(&path);
    h.run();
    h.get_by_label("frame/left (box)").click();
    h.run();
    assert_eq!(h.state().ctl.selection, vec![2]);
    let before = left_bar(&h);
    assert_eq!(before.size, Some([0.05, 0.05, 0.4]));
    assert_eq!(before.rpy, [0.0; 3]);
    let centre = glam::Vec3::new(0.55, 0.225, 0.45);
    let len = h.state().camera.distance * 0.12;
    let base = h.state().screen_pos(centre).unwrap();
    let knob = h.state().screen_pos(centre + glam::Vec3::Z * len).unwrap();

    // Scale: the z handle (the part's own z, here the world's) dragged out by its own length
    // on screen makes the bar one handle length taller
    h.get_by_label("Scale (S)").click();
    h.run();
    assert_eq!(h.state().gizmo_mode, tapom::viewer::gizmo::GizmoMode::Scale);
    drag(&mut h, knob, knob + (knob - base));
    let resized = left_bar(&h);
    let size = resized.size.unwrap();
    let want = 0.4 + len as f64;
    assert!(
        (size[2] - want).abs() < 1e-4,
        "size {size:?}, want z {want}"
    );
    assert_eq!([size[0], size[1]], [0.05, 0.05]);
    assert_eq!((resized.xyz, resized.rpy), (before.xyz, before.rpy));
    assert_eq!(h.state().ctl.doc.undo_label(), Some("resize frame/left"));
    // the scene the planner sees follows the document
    match &h.state().ctl.doc.scene().parts[2].primitive {
        tapom::geometry::Primitive::Box { size } => assert_eq!(size[2], resized.size.unwrap()[2]),
        p => panic!("{p:?}"),
    }
    // one step: Ctrl+Z gives back the bar exactly as it was, with nothing left to undo
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run();
    assert_eq!(left_bar(&h), before);
    assert_eq!(h.state().ctl.doc.undo_label(), None);
    assert_eq!(h.state().ctl.doc.redo_label(), Some("resize frame/left"));
    h.key_press_modifiers(
        egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
        egui::Key::Z,
    );
    h.run();
    assert_eq!(left_bar(&h), resized);
    assert_eq!(h.state().ctl.doc.redo_label(), None);

    // Rotate (R): the z knob dragged 50 px across its handle turns the bar 50 x 0.01 rad
    // about the world z axis
    h.key_press(egui::Key::R);
    h.run();
    assert_eq!(
        h.state().gizmo_mode,
        tapom::viewer::gizmo::GizmoMode::Rotate
    );
    let unit = (knob - base).normalized();
    let across = egui::vec2(-unit.y, unit.x);
    drag(&mut h, knob, knob + across * 50.0);
    let turned = left_bar(&h);
    assert!((turned.rpy[2] - 0.5).abs() < 1e-4, "rpy {:?}", turned.rpy);
    assert!(
        turned.rpy[0].abs() < 1e-9 && turned.rpy[1].abs() < 1e-9,
        "{:?}",
        turned.rpy
    );
    assert_eq!((turned.xyz, turned.size), (resized.xyz, resized.size));
    assert_eq!(h.state().ctl.doc.undo_label(), Some("rotate frame/left"));
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run();
    assert_eq!(left_bar(&h), resized);
    // the resize before it is still the next step back
    assert_eq!(h.state().ctl.doc.undo_label(), Some("resize frame/left"));
    h.key_press_modifiers(
        egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
        egui::Key::Z,
    );
    h.run();
    assert_eq!(left_bar(&h), turned);

    // a field edit: the size y DragValue, undone and redone with the toolbar's buttons
    h.get_by_label("size y").set_value_accesskit(0.07);
    h.run();
    let widened = left_bar(&h);
    assert_eq!(widened.size.unwrap()[1], 0.07);
    assert_eq!(
        (widened.size.unwrap()[0], widened.size.unwrap()[2]),
        (0.05, size[2])
    );
    assert_eq!((widened.xyz, widened.rpy), (turned.xyz, turned.rpy));
    assert_eq!(h.state().ctl.doc.undo_label(), Some("edit frame/left"));
    h.get_by_label("Undo").click();
    h.run();
    assert_eq!(left_bar(&h), turned);
    assert_eq!(h.state().ctl.doc.undo_label(), Some("rotate frame/left"));
    h.get_by_label("Redo").click();
    h.run();
    assert_eq!(left_bar(&h), widened);
    // and the scene the planner sees follows: the bar is 7 cm deep along its own y
    match &h.state().ctl.doc.scene().parts[2].primitive {
        tapom::geometry::Primitive::Box { size } => assert_eq!(size[1], 0.07),
        p => panic!("{p:?}"),
    }
}

#[test]
fn quitting_with_unsaved_changes_asks_first() {
    let (_d, path) = copy_scene("window.toml");
    let mut h = harness(&path);
    h.run();
    h.state_mut().request_close();
    h.run();
    assert!(h.state().quit, "nothing to save: quits at once");
    h.state_mut().quit = false;
    h.get_by_label("Add sphere").click();
    h.run();
    h.state_mut().request_close();
    h.run();
    assert!(!h.state().quit);
    assert!(h.query_by_label_contains("has unsaved changes").is_some());
    h.get_by_label("Cancel").click();
    h.run();
    assert!(!h.state().quit);
    h.state_mut().request_close();
    h.run();
    h.get_by_label("Discard changes").click();
    h.run();
    assert!(h.state().quit);
    // the file on disk is untouched
    assert_eq!(tapom::Scene::load(&path).unwrap().parts.len(), 4);
}

#[test]
fn renaming_a_part_and_grouping_parts() {
    let (_d, path) = copy_scene("window.toml");
    let mut h = harness(&path);
    h.run();
    assert!(!h.state().ctl.topology_pending());
    let areas = channel_areas(h.state());
    assert_eq!(areas.len(), 1);
    h.get_by_label("frame/top (box)").click();
    h.run();
    h.get_by_label("part name").focus();
    h.run();
    h.key_combination_modifiers(egui::Modifiers::COMMAND, &[egui::Key::A]);
    h.run();
    h.get_by_label("part name").type_text("lintel");
    h.run();
    h.key_press(egui::Key::Enter);
    h.run();
    assert_eq!(h.state().ctl.doc.scene().parts[0].name, "frame/lintel");
    assert_eq!(h.state().ctl.doc.undo_label(), Some("rename frame/top"));
    // shift-click adds the bottom bar to the selection; Group makes them one new obstacle
    h.get_by_label("frame/bottom (box)")
        .click_modifiers(egui::Modifiers::SHIFT);
    h.run();
    assert_eq!(h.state().ctl.selection, vec![0, 1]);
    h.get_by_label("Group").click();
    h.run();
    let obstacles: Vec<&str> = h
        .state()
        .ctl
        .doc
        .obstacles()
        .iter()
        .map(|o| o.name.as_str())
        .collect();
    assert_eq!(obstacles, ["frame", "group1"]);
    assert_eq!(h.state().ctl.doc.obstacles()[1].parts.len(), 2);
    // the window still has its channel, of the same area: grouping changes names, not
    // geometry (the topology shown is the grouped revision's)
    assert!(!h.state().ctl.topology_pending());
    let after = channel_areas(h.state());
    assert_eq!(after.len(), 1);
    // (f32 contact points, summed in another order: 1e-8 m^2 apart)
    assert!((after[0] - areas[0]).abs() < 1e-6, "{after:?} vs {areas:?}");
}

#[test]
fn an_invalid_edit_is_refused_with_the_reason() {
    let (_d, path) = copy_scene("window.toml");
    let mut h = harness(&path);
    h.run();
    h.get_by_label("frame/left (box)").click();
    h.run();
    h.get_by_label("size y").set_value_accesskit(0.0);
    h.run();
    let app = h.state();
    assert_eq!(
        app.ctl
            .doc
            .part(tapom::scene::edit::PartRef {
                obstacle: 0,
                part: 2
            })
            .unwrap()
            .size,
        Some([0.05, 0.05, 0.4])
    );
    let (is_err, msg) = app.ctl.status.clone().unwrap();
    assert!(is_err && msg.contains("size[1]"), "{msg}");
}

// ---------------------------------------------------------------- rendering

/// The offscreen device, or `None` (with the reason printed) where there is none and CI
/// does not require one.
fn gpu() -> Option<tapom::viewer::render::Renderer> {
    match tapom::viewer::render::offscreen_device() {
        Ok((device, queue, info)) => {
            eprintln!("rendering on {} ({:?})", info.name, info.backend);
            Some(tapom::viewer::render::Renderer::new(device, queue))
        }
        Err(e) => {
            if std::env::var_os("TAPOM_CI").is_some() {
                panic!("TAPOM_CI is set but there is no graphics adapter: {e}");
            }
            eprintln!("skipping: {e}");
            None
        }
    }
}

fn srgb(linear: f32) -> u8 {
    let c = if linear <= 0.003_130_8 {
        linear * 12.92
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    };
    (c.clamp(0.0, 1.0) * 255.0).round() as u8
}

#[test]
fn a_red_box_is_red_where_it_projects_and_background_elsewhere() {
    let Some(mut r) = gpu() else { return };
    let mut list = DrawList::new();
    let mut cache = MeshCache::default();
    let pose = tapom::math::pose([0.0, 0.0, 0.5], [0.0; 3]);
    list.primitive(
        &pose,
        &tapom::geometry::Primitive::Box {
            size: [0.4, 0.4, 0.4],
        },
        [1.0, 0.0, 0.0, 1.0],
        &mut cache,
        "box",
    );
    let camera = Camera {
        target: glam::Vec3::new(0.0, 0.0, 0.5),
        yaw: 0.3,
        pitch: 0.4,
        distance: 2.0,
        fov_y: 45f32.to_radians(),
    };
    let (w, h) = (320u32, 240u32);
    r.render(&list, &camera, (w, h), &cache);
    let img = r.read_image().unwrap();
    assert_eq!(img.dimensions(), (w, h));
    // the box's projected outline from its 8 corners
    let mut lo = glam::Vec2::splat(f32::MAX);
    let mut hi = glam::Vec2::splat(f32::MIN);
    for k in 0..8 {
        let c = glam::Vec3::new(
            if k & 1 == 0 { -0.2 } else { 0.2 },
            if k & 2 == 0 { -0.2 } else { 0.2 },
            0.5 + if k & 4 == 0 { -0.2 } else { 0.2 },
        );
        let p = camera.project(c, w as f32, h as f32).unwrap();
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let bg = tapom::draw::BACKGROUND;
    let bg = [srgb(bg[0]), srgb(bg[1]), srgb(bg[2])];
    let (mut red, mut inside, mut background, mut outside) = (0, 0, 0, 0);
    for y in 0..h {
        for x in 0..w {
            let p = img.get_pixel(x, y).0;
            let (fx, fy) = (x as f32 + 0.5, y as f32 + 0.5);
            // well inside the centre third of the outline: the box's faces
            let c = (lo + hi) * 0.5;
            let half = (hi - lo) / 6.0;
            if (fx - c.x).abs() < half.x && (fy - c.y).abs() < half.y {
                inside += 1;
                if p[0] > 60 && p[1] < 10 && p[2] < 10 {
                    red += 1;
                }
            }
            // clearly outside the outline
            if fx < lo.x - 3.0 || fx > hi.x + 3.0 || fy < lo.y - 3.0 || fy > hi.y + 3.0 {
                outside += 1;
                if (0..3).all(|k| (p[k] as i32 - bg[k] as i32).abs() <= 2) {
                    background += 1;
                }
            }
        }
    }
    assert!(inside > 100 && outside > 1000, "{inside} {outside}");
    assert_eq!(red, inside, "every pixel inside the box is red");
    assert_eq!(
        background, outside,
        "every pixel outside is the background {bg:?}"
    );
}

/// The app's 3-D view draws pending proposals: with the gate's four proposals the picture
/// changes only where they project, there over a good share of the pixels, and towards the
/// proposals' green.
#[test]
fn pending_proposals_are_drawn_where_they_project() {
    let Some(mut r) = gpu() else { return };
    let (_d, path) = copy_scene("segment.toml");
    let mut app = App::open(&path).unwrap();
    let (w, h) = (480u32, 360u32);
    let mut shot = |app: &mut App| {
        let list = app.draw_list();
        r.render(&list, &app.camera, (w, h), &app.mesh_cache);
        r.read_image().unwrap()
    };
    let before = shot(&mut app);
    let gate = app.ctl.doc.obstacles()[0].clone();
    let seg = tapom::segment::scene::segment_obstacle(
        &gate,
        &path,
        "obstacles[0]",
        &tapom::segment::SegmentParams::default(),
        &mut tapom::events::NullObserver,
    )
    .unwrap();
    assert_eq!(app.ctl.doc.propose(0, &seg.obstacles).unwrap(), 4);
    let after = shot(&mut app);
    // the screen box of the proposals' corners
    let mut lo = glam::Vec2::splat(f32::MAX);
    let mut hi = glam::Vec2::splat(f32::MIN);
    for p in app.ctl.doc.proposals() {
        let pose = tapom::math::pose(p.spec.xyz, p.spec.rpy);
        let s = p.spec.size.unwrap();
        for k in 0..8 {
            let half = |i: usize| if k & (1 << i) == 0 { -0.5 } else { 0.5 } * s[i];
            let c = pose * nalgebra::Point3::new(half(0), half(1), half(2));
            let v = glam::Vec3::new(c.x as f32, c.y as f32, c.z as f32);
            let q = app.camera.project(v, w as f32, h as f32).unwrap();
            lo = lo.min(q);
            hi = hi.max(q);
        }
    }
    let (mut inside, mut changed_inside, mut changed_outside) = (0, 0, 0);
    let mut shift = [0i64; 3];
    for y in 0..h {
        for x in 0..w {
            let (a, b) = (before.get_pixel(x, y).0, after.get_pixel(x, y).0);
            let changed = (0..3).any(|k| (a[k] as i32 - b[k] as i32).abs() > 8);
            let (fx, fy) = (x as f32 + 0.5, y as f32 + 0.5);
            let within =
                fx >= lo.x - 2.0 && fx <= hi.x + 2.0 && fy >= lo.y - 2.0 && fy <= hi.y + 2.0;
            if within {
                inside += 1;
                if changed {
                    changed_inside += 1;
                    for k in 0..3 {
                        shift[k] += b[k] as i64 - a[k] as i64;
                    }
                }
            } else if changed {
                changed_outside += 1;
            }
        }
    }
    eprintln!(
        "proposals: {changed_inside} of {inside} px changed inside their screen box, \
         {changed_outside} outside; colour shift {shift:?}"
    );
    assert!(inside > 2000, "{inside} px in the box");
    // the four bars of a frame cover a third of its box (the opening is the rest)
    assert!(changed_inside * 10 > inside, "{changed_inside} of {inside}");
    assert_eq!(changed_outside, 0);
    assert!(
        shift[1] > shift[0] && shift[1] > shift[2] && shift[1] > 0,
        "{shift:?}"
    );
}

/// One README screenshot: the file name and the `tapom render` arguments after the scene.
struct Shot {
    file: String,
    scene: String,
    args: Vec<String>,
}

fn shots() -> Vec<Shot> {
    let text = std::fs::read_to_string(root().join("screenshots/shots.txt")).unwrap();
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| {
            let mut words = l.split_whitespace().map(String::from);
            Shot {
                file: words.next().unwrap(),
                scene: words.next().unwrap(),
                args: words.collect(),
            }
        })
        .collect()
}

/// How far (per channel, 0-255) a pixel may lie outside the colours around it in the other
/// image before it counts as different.
const TOLERANCE: i32 = 32;
/// Side of the square windows [`worst_window`] counts in, in pixels.
const WINDOW: u32 = 32;
/// The most differing pixels any window may hold for two images to show the same picture.
///
/// Derived from measured figures (lavapipe, 960x600, printed by the test): the render of each
/// shot equals its golden exactly (0 px); the same view half a pixel off, which blends every
/// edge differently, as another rasteriser would, reaches 31 px (window-topology); a thin
/// layer left out reaches at least 122 px (the grid), 158 px (the channel graph's nodes, the
/// thinnest topology layer), 186 px (the ranked paths), 400 px (the trees) and 457 px (the
/// contacts). 64 keeps a factor of two on each side.
const WINDOW_LIMIT: usize = 64;

/// Where two images differ by more than antialiasing explains: a pixel counts when one of its
/// channels lies more than [`TOLERANCE`] outside the range that channel takes over the 3x3
/// neighbourhood of the same place in the other image, checked both ways. An edge blended
/// differently (other sample positions, a sub-pixel shift) mixes colours that are there in
/// the other image too, so it stays inside the range; a line or point that is missing is a
/// colour the other image has nowhere near.
fn mismatches(a: &image::RgbaImage, b: &image::RgbaImage) -> Vec<bool> {
    assert_eq!(a.dimensions(), b.dimensions());
    let (w, h) = a.dimensions();
    let explained = |a: &image::RgbaImage, b: &image::RgbaImage, x: u32, y: u32| {
        let p = a.get_pixel(x, y).0;
        let (mut lo, mut hi) = ([255u8; 3], [0u8; 3]);
        for qy in y.saturating_sub(1)..=(y + 1).min(h - 1) {
            for qx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
                let q = b.get_pixel(qx, qy).0;
                for k in 0..3 {
                    lo[k] = lo[k].min(q[k]);
                    hi[k] = hi[k].max(q[k]);
                }
            }
        }
        (0..3).all(|k| {
            let c = p[k] as i32;
            c >= lo[k] as i32 - TOLERANCE && c <= hi[k] as i32 + TOLERANCE
        })
    };
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            out.push(!explained(a, b, x, y) || !explained(b, a, x, y));
        }
    }
    out
}

/// The most differing pixels in any [`WINDOW`]-square window (windows every half a window,
/// so a cluster on a boundary is not split). A missing thin layer puts its pixels together (a
/// contact point, a graph node, a stretch of path); antialiasing noise is spread thinly along
/// every edge, which a count over the whole image would add up.
fn worst_window(mask: &[bool], w: u32, h: u32) -> usize {
    let mut worst = 0;
    for y0 in (0..h).step_by((WINDOW / 2) as usize) {
        for x0 in (0..w).step_by((WINDOW / 2) as usize) {
            let mut n = 0;
            for y in y0..(y0 + WINDOW).min(h) {
                for x in x0..(x0 + WINDOW).min(w) {
                    n += mask[(y * w + x) as usize] as usize;
                }
            }
            worst = worst.max(n);
        }
    }
    worst
}

/// Differing pixels in all, and in the worst window.
fn compare(a: &image::RgbaImage, b: &image::RgbaImage) -> (usize, usize) {
    let m = mismatches(a, b);
    let (w, h) = a.dimensions();
    (m.iter().filter(|d| **d).count(), worst_window(&m, w, h))
}

/// `tapom render SCENE --out PNG ARGS...`, read back.
fn render_png(dir: &Path, name: &str, scene: &str, args: &[String]) -> image::RgbaImage {
    let png = dir.join(name);
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_tapom"))
        .current_dir(root())
        .arg("render")
        .arg(scene)
        .arg("--out")
        .arg(&png)
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    image::open(&png).unwrap().to_rgba8()
}

/// The layers thin enough that a loose comparison would miss them; each must fail the
/// comparison when left out of a shot that draws it. (`loops` is not among them: an accepted
/// loop is drawn exactly under its channel's outline, so leaving it out changes nothing
/// visible in these shots.)
const THIN_LAYERS: [&str; 5] = ["grid", "contacts", "graph", "paths", "trees"];

/// Every README screenshot is what `tapom render` draws now, and the comparison is shown to
/// be tight enough: a render with one thin layer left out fails it, and the same view half a
/// pixel off (every edge antialiased differently) passes.
#[test]
fn readme_screenshots_match_what_tapom_render_draws() {
    if gpu().is_none() {
        return;
    }
    let out = tempfile::tempdir().unwrap();
    let list = shots();
    assert!(list.len() >= 3);
    let mut removed = 0;
    for s in list {
        if s.scene.starts_with("scenes/robots/") && common::example_robot_data(&s.file).is_none() {
            continue;
        }
        let golden = image::open(root().join("screenshots").join(&s.file))
            .unwrap()
            .to_rgba8();
        let got = render_png(out.path(), &s.file, &s.scene, &s.args);
        assert_eq!(got.dimensions(), golden.dimensions(), "{}", s.file);
        let (total, worst) = compare(&got, &golden);
        eprintln!(
            "{}: render vs golden: {total} px differ, at most {worst} in a {WINDOW}x{WINDOW} \
             window (limit {WINDOW_LIMIT})",
            s.file
        );
        assert!(
            worst <= WINDOW_LIMIT,
            "{}: {worst} differing pixels in one window ({total} in all)",
            s.file
        );

        // antialiasing noise passes: the framing camera moved by half a pixel each way
        if !s.args.iter().any(|a| a == "--camera") {
            let scene = tapom::Scene::load(root().join(&s.scene)).unwrap();
            let mut c = tapom::viewer::app::framing(&scene);
            c.pan(0.5, 0.5, golden.height() as f32);
            let mut args = s.args.clone();
            args.push("--camera".into());
            args.push(format!(
                "{},{},{},{},{},{}",
                c.yaw.to_degrees(),
                c.pitch.to_degrees(),
                c.distance,
                c.target.x,
                c.target.y,
                c.target.z
            ));
            let shifted = render_png(out.path(), &format!("shifted-{}", s.file), &s.scene, &args);
            let (total, worst) = compare(&shifted, &golden);
            eprintln!(
                "{}: half a pixel off: {total} px differ, at most {worst} in a window",
                s.file
            );
            assert!(
                worst <= WINDOW_LIMIT,
                "{}: half a pixel off: {worst}",
                s.file
            );
        }

        // and each thin layer it draws, left out, fails
        let at = s.args.iter().position(|a| a == "--layers").unwrap();
        let layers: Vec<&str> = s.args[at + 1].split(',').collect();
        for thin in layers.iter().filter(|l| THIN_LAYERS.contains(l)) {
            let mut args = s.args.clone();
            args[at + 1] = layers
                .iter()
                .filter(|l| *l != thin)
                .copied()
                .collect::<Vec<_>>()
                .join(",");
            let name = format!("no-{thin}-{}", s.file);
            let without = render_png(out.path(), &name, &s.scene, &args);
            let (total, worst) = compare(&without, &golden);
            eprintln!(
                "{}: without {thin}: {total} px differ, at most {worst} in a window",
                s.file
            );
            assert!(
                worst > WINDOW_LIMIT,
                "{}: leaving out {thin} passes the comparison ({worst} px in a window)",
                s.file
            );
            removed += 1;
        }
    }
    // contacts, graph and paths of window-topology, the trees of window-plan, the grids...
    assert!(removed >= 6, "{removed} layers left out");
}

#[test]
fn render_refuses_bad_arguments() {
    let bin = env!("CARGO_BIN_EXE_tapom");
    let cases: [(&[&str], &str); 5] = [
        (&["--layers", "obstacles,chanels"], "--layers"),
        (&["--size", "10x10"], "--size"),
        (&["--size", "big"], "--size"),
        (&["--camera", "1,2"], "--camera"),
        (&["--at", "2"], "--at"),
    ];
    for (args, field) in cases {
        let o = std::process::Command::new(bin)
            .current_dir(root())
            .args([
                "render",
                "scenes/window.toml",
                "--out",
                "/nonexistent/x.png",
            ])
            .args(args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(field), "{args:?}: {err}");
    }
}

// ---------------------------------------------------------------- the real window

fn have(program: &str) -> bool {
    std::process::Command::new("sh")
        .args(["-c", &format!("command -v {program}")])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// A real window under Xvfb draws 30 frames, and its last frame is the README's
/// `screenshots/app-window.png`: the app writes that frame itself (`TAPOM_VIEW_SCREENSHOT`,
/// read back from the window's surface), compared like the render shots. It is deterministic:
/// with a screenshot asked for, every frame waits for the background topology (so the
/// channel table and P* are there however slow the machine), nothing in the window animates
/// and Xvfb has no pointer over it; measured, runs of 30, 40 and 50 frames gave the same bytes.
#[test]
fn the_window_opens_and_draws_under_xvfb() {
    if !have("xvfb-run") {
        if std::env::var_os("TAPOM_CI").is_some() {
            panic!("TAPOM_CI is set but xvfb-run is missing (apt-get install xvfb)");
        }
        eprintln!("skipping: xvfb-run is not installed (apt-get install xvfb)");
        return;
    }
    if gpu().is_none() {
        return;
    }
    let mut shots = vec![("app-window.png", "scenes/window.toml")];
    // the app with a mesh robot as it looks
    if common::example_robot_data("app-panda.png").is_some() {
        shots.push(("app-panda.png", "scenes/robots/panda_window.toml"));
    }
    for (name, scene) in shots {
        app_window_matches(name, scene);
    }
}

/// Opens `scene` in a window under Xvfb and compares its last frame with screenshots/`name`.
fn app_window_matches(name: &str, scene: &str) {
    let xdg = tempfile::tempdir().unwrap();
    let shot = xdg.path().join(name);
    let o = std::process::Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1400x900x24"])
        .arg(env!("CARGO_BIN_EXE_tapom"))
        .args(["view", scene])
        .current_dir(root())
        .env("TAPOM_VIEW_EXIT_AFTER", "30")
        .env("TAPOM_VIEW_SCREENSHOT", &shot)
        .env("XDG_RUNTIME_DIR", xdg.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("drew 30 frames"), "{err}");
    let got = image::open(&shot).unwrap().to_rgba8();
    let golden = image::open(root().join("screenshots").join(name))
        .unwrap()
        .to_rgba8();
    assert_eq!(got.dimensions(), (1400, 860), "the window's inner size");
    assert_eq!(got.dimensions(), golden.dimensions());
    let (total, worst) = compare(&got, &golden);
    eprintln!(
        "{name}: window vs golden: {total} px differ, at most {worst} in a window \
         (limit {WINDOW_LIMIT})"
    );
    assert!(
        worst <= WINDOW_LIMIT,
        "the app window differs from screenshots/{name}: {worst} px in one window, \
         {total} in all"
    );
}

#[test]
fn without_a_display_view_says_what_to_do() {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_tapom"))
        .args(["view", "scenes/window.toml"])
        .current_dir(root())
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("tapom render") && err.contains("xvfb-run"),
        "{err}"
    );
    // a bad scene is named before any window opens
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_tapom"))
        .args(["view", "no/such.toml"])
        .current_dir(root())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no/such.toml"));
}

/// A mesh robot is drawn in its materials' colours where its links project (the fixture of
/// tests/look.rs: a grey STL base, a red and a blue OBJ cube, a green COLLADA pyramid), the
/// collision layer shows the checked boxes in orange there, and the missing visual mesh is
/// reported in the note.
#[test]
fn a_mesh_robot_is_drawn_in_its_materials_colours() {
    if gpu().is_none() {
        return;
    }
    let scene = tapom::Scene::load(root().join("tests/fixtures/look/look.toml")).unwrap();
    let camera = Camera {
        target: glam::Vec3::new(0.0, 0.0, 0.4),
        yaw: 0.3,
        pitch: 0.2,
        distance: 1.6,
        fov_y: 45f32.to_radians(),
    };
    let (w, h) = (320u32, 320u32);
    let render = |layers: &str| {
        let spec = tapom::viewer::RenderSpec {
            layers: tapom::draw::Layers::parse(layers).unwrap(),
            size: (w, h),
            camera: Some(camera),
            seed: 1,
            at: 0.0,
        };
        tapom::viewer::render_scene(&scene, &spec).unwrap()
    };
    let (look, note) = render("robot");
    let note = note.unwrap_or_default();
    assert!(
        note.contains("\"tip\"") && note.contains("gone.stl"),
        "{note}"
    );
    let at = |img: &image::RgbaImage, p: [f32; 3]| {
        let s = camera
            .project(glam::Vec3::from(p), w as f32, h as f32)
            .unwrap();
        img.get_pixel(s.x as u32, s.y as u32).0
    };
    let dominant =
        |px: [u8; 4], k: usize| (0..3).all(|j| j == k || px[k] as i32 > 3 * px[j] as i32 + 20);
    let red = at(&look, [0.0, 0.0, 0.25]);
    assert!(dominant(red, 0), "the red cube: {red:?}");
    let green = at(&look, [0.0, 0.0, 0.57]);
    assert!(dominant(green, 1), "the green pyramid: {green:?}");
    let grey = at(&look, [0.0, 0.0, 0.1]);
    let spread = grey[..3].iter().max().unwrap() - grey[..3].iter().min().unwrap();
    assert!(spread <= 2 && grey[0] > 40, "the grey base: {grey:?}");
    // the collision layer on: the orange box around the red cube hides it
    let (both, _) = render("robot,collision");
    let tinted = at(&both, [0.0, 0.0, 0.25]);
    assert!(
        tinted[1] as i32 > red[1] as i32 + 20 && tinted[0] > 100,
        "{red:?} -> {tinted:?}"
    );
}
