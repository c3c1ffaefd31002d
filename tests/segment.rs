//! Automatic segmentation: scans (the bundled `gate_scan.obj` and welded scans generated from
//! known primitives) become parts whose topology is the hand-segmented one.

mod common;

use nalgebra::Vector3;
use std::path::Path;
use tapom::events::{Event, NullObserver, Observer};
use tapom::scene::file::PartSpec;
use tapom::segment::{self, synth, SegmentParams, Segmentation};
use tapom::topology::{self, Topology};
use tapom::Scene;

/// window.toml's robot, object and query with one mesh obstacle `mesh` (absolute path).
fn mesh_scene(mesh: &Path) -> String {
    let text = std::fs::read_to_string(common::scene_path("window.toml")).unwrap();
    let head = text.split("[[obstacles]]").next().unwrap();
    let query = &text[text.find("[query]").unwrap()..];
    let head = head.replace(
        "../assets",
        &common::root().join("assets").to_string_lossy(),
    );
    format!(
        "{head}# a scanned obstacle\n[[obstacles]]\nname = \"scan\"\nmesh = {:?}\n\n{query}",
        mesh.to_string_lossy()
    )
}

/// Segments `mesh` as the only obstacle of a window-like scene and loads the result.
fn segmented(mesh: &tapom::draw::MeshData, params: &SegmentParams) -> (Scene, Segmentation) {
    segmented_with(mesh, params, |text| text.to_string())
}

/// The scene's goal set to its start: for structures that the window's goal (the rod pushed
/// 0.3 m past the opening) would run into.
fn goal_at_start(text: &str) -> String {
    let start = text.lines().find(|l| l.starts_with("start =")).unwrap();
    let goal = text.lines().find(|l| l.starts_with("goal =")).unwrap();
    text.replace(goal, &start.replace("start", "goal"))
}

fn specs(s: &Segmentation) -> Vec<&PartSpec> {
    s.parts().map(|p| &p.spec).collect()
}

/// [`segmented`], with the scene's text changed by `edit` first.
fn segmented_with(
    mesh: &tapom::draw::MeshData,
    params: &SegmentParams,
    edit: impl Fn(&str) -> String,
) -> (Scene, Segmentation) {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("scan.obj");
    synth::write_obj(mesh, &obj, "test scan").unwrap();
    let path = dir.path().join("s.toml");
    std::fs::write(&path, edit(&mesh_scene(&obj))).unwrap();
    let scene = Scene::load(&path).unwrap();
    let (obstacles, reports) = segment::scene::fill(
        &scene.file.obstacles,
        &path,
        params,
        false,
        &mut NullObserver,
    )
    .unwrap();
    assert_eq!(reports.len(), 1);
    let text = tapom::scene::edit::rewrite(
        &path,
        &std::fs::read_to_string(&path).unwrap(),
        &[],
        &obstacles,
        &scene.file.query,
    )
    .unwrap();
    std::fs::write(&path, text).unwrap();
    let scene = Scene::load(&path).unwrap();
    (scene, reports.into_iter().next().unwrap().segmentation)
}

fn topo(scene: &Scene) -> Topology {
    topology::analyze(scene, &scene.checker(), &scene.params, 1, &mut NullObserver)
}

fn shapes(s: &Segmentation) -> Vec<String> {
    let mut v: Vec<String> = s.parts().map(|p| p.spec.shape.clone()).collect();
    v.sort();
    v
}

fn within(x: f64, want: f64, share: f64) -> bool {
    (x - want).abs() <= share * want.abs()
}

/// The fitted box nearest to `centre` has this size (any axis order) within `tol`.
fn has_box(s: &Segmentation, size: [f64; 3], centre: [f64; 3], tol: f64) -> bool {
    let mut want = size;
    want.sort_by(f64::total_cmp);
    s.parts().any(|p| {
        let Some(mut got) = p.spec.size else {
            return false;
        };
        got.sort_by(f64::total_cmp);
        let c = Vector3::from(p.spec.xyz) - Vector3::from(centre);
        // a bar's length depends on which neighbour got the shared corner
        (0..2).all(|k| (got[k] - want[k]).abs() <= tol) && c.norm() <= 0.05 + tol
    })
}

fn frame_scan(noise: f64) -> tapom::draw::MeshData {
    synth::scan(
        &synth::named("frame").unwrap(),
        &synth::ScanSpec {
            step: 0.005,
            noise,
            seed: 1,
            ..Default::default()
        },
    )
}

/// The window scene's hand-segmented channel: what a scan of the same frame must give.
fn window_channel() -> (f64, f64) {
    let scene = Scene::load(common::scene_path("window.toml")).unwrap();
    let t = topo(&scene);
    assert_eq!(t.channels.len(), 1);
    (t.channels[0].area, t.channels[0].aperture.area)
}

fn assert_one_window_channel(t: &Topology) {
    let (area, aperture) = window_channel();
    assert_eq!(
        t.channels.len(),
        1,
        "{:?}",
        t.loops
            .iter()
            .map(|l| (l.status, &l.reason))
            .collect::<Vec<_>>()
    );
    let c = &t.channels[0];
    assert!(
        within(c.area, area, 0.05),
        "area {} vs window {area}",
        c.area
    );
    assert!(
        within(c.aperture.area, aperture, 0.05),
        "aperture {} vs window {aperture}",
        c.aperture.area
    );
    assert!(
        c.plane.normal.x.abs() > 0.999,
        "normal {:?}",
        c.plane.normal
    );
}

#[test]
fn the_bundled_gate_scan_becomes_four_bars_with_the_windows_channel() {
    // scenes/segment.toml in a temporary folder, its paths made absolute
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("segment.toml");
    let text = std::fs::read_to_string(common::scene_path("segment.toml"))
        .unwrap()
        .replace(
            "../assets",
            &common::root().join("assets").to_string_lossy(),
        );
    std::fs::write(&out, &text).unwrap();
    let scene = Scene::load(&out).unwrap();
    let (obstacles, reports) = segment::scene::fill(
        &scene.file.obstacles,
        &out,
        &SegmentParams::default(),
        false,
        &mut NullObserver,
    )
    .unwrap();
    let seg = &reports[0].segmentation;
    assert_eq!(seg.obstacles.len(), 1, "the four bars touch: one obstacle");
    assert_eq!(shapes(seg), vec!["box"; 4]);
    for (size, centre) in [
        ([0.05, 0.5, 0.05], [0.55, 0.0, 0.675]),
        ([0.05, 0.5, 0.05], [0.55, 0.0, 0.225]),
        ([0.05, 0.05, 0.4], [0.55, 0.225, 0.45]),
        ([0.05, 0.05, 0.4], [0.55, -0.225, 0.45]),
    ] {
        assert!(
            has_box(seg, size, centre, 0.004),
            "no bar like {size:?} at {centre:?}: {:#?}",
            seg.parts().map(|p| &p.spec).collect::<Vec<_>>()
        );
    }
    // the scan's bars are separate closed boxes, so their faces inside the frame's corners
    // are samples too, facing into the other bar (they count as 5 cm off): the best 90 % of
    // each bar's samples are within its noise
    for p in seg.parts() {
        assert!(p.fit.trimmed < 0.002 && p.fit.q90 < 0.003, "{p:?}");
    }
    // the segmented scene: one channel, the hand-segmented window's within 5 %
    let text =
        tapom::scene::edit::rewrite(&out, &text, &[], &obstacles, &scene.file.query).unwrap();
    assert!(
        text.starts_with("# The segmentation tutorial"),
        "the comments stay"
    );
    std::fs::write(&out, text).unwrap();
    let segmented = Scene::load(&out).unwrap();
    let t = topo(&segmented);
    assert_one_window_channel(&t);
    // the parts touch where the bars do: the four corners
    assert_eq!(t.contacts.contacts.len(), 4);
}

#[test]
fn a_welded_frame_scan_with_noise_gives_the_window() {
    let mesh = frame_scan(0.002);
    let (scene, seg) = segmented(&mesh, &SegmentParams::default());
    assert_eq!(
        shapes(&seg),
        vec!["box"; 4],
        "{:#?}",
        seg.parts().map(|p| &p.spec).collect::<Vec<_>>()
    );
    assert_one_window_channel(&topo(&scene));
}

#[test]
fn a_scan_with_holes_and_missing_faces_still_gives_the_window() {
    let mesh = synth::scan(
        &synth::named("frame").unwrap(),
        &synth::ScanSpec {
            step: 0.005,
            noise: 0.003,
            holes: (8, 0.012),
            drop_share: 0.03,
            seed: 11,
        },
    );
    let (scene, seg) = segmented(&mesh, &SegmentParams::default());
    assert_eq!(
        shapes(&seg),
        vec!["box"; 4],
        "{:#?}",
        seg.parts().map(|p| &p.spec).collect::<Vec<_>>()
    );
    assert_one_window_channel(&topo(&scene));
}

#[test]
fn a_frame_scanned_turned_away_from_the_world_axes_is_cut_along_its_own() {
    // the frame turned 25 degrees about the vertical through its centre: the boxes follow
    // the bars' faces, not the world's axes, and the opening is the window's
    let turn = nalgebra::Isometry3::rotation_wrt_point(
        nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, 25f64.to_radians()),
        nalgebra::Point3::new(0.55, 0.0, 0.45),
    );
    let mut frame = synth::named("frame").unwrap();
    for s in &mut frame {
        s.pose = turn * s.pose;
    }
    let mesh = synth::scan(
        &frame,
        &synth::ScanSpec {
            step: 0.005,
            noise: 0.002,
            seed: 5,
            ..Default::default()
        },
    );
    let params = SegmentParams::default();
    let (scene, seg) = segmented_with(&mesh, &params, goal_at_start);
    assert_eq!(shapes(&seg), vec!["box"; 4], "{:#?}", specs(&seg));
    for p in seg.parts() {
        assert!(
            (p.spec.rpy[2] - 25f64.to_radians()).abs() < 0.02
                || (p.spec.rpy[2] - 25f64.to_radians() + std::f64::consts::FRAC_PI_2).abs() < 0.02,
            "{:?}",
            p.spec
        );
        assert!(p.fit.q90 <= 2.0 * params.tolerance, "{:?}", p.fit);
    }
    let t = topo(&scene);
    assert_eq!(t.channels.len(), 1);
    let (_, aperture) = window_channel();
    let c = &t.channels[0];
    assert!(
        within(c.aperture.area, aperture, 0.05),
        "{}",
        c.aperture.area
    );
    let want = turn.rotation * Vector3::x();
    assert!(
        c.plane.normal.dot(&want).abs() > 0.999,
        "{:?}",
        c.plane.normal
    );
}

#[test]
fn a_scaffold_scan_gives_tubes_as_cylinders_and_its_two_openings() {
    let mesh = synth::scan(
        &synth::named("scaffold").unwrap(),
        &synth::ScanSpec {
            step: 0.005,
            noise: 0.002,
            seed: 1,
            ..Default::default()
        },
    );
    let (scene, seg) = segmented(&mesh, &SegmentParams::default());
    assert_eq!(
        shapes(&seg),
        vec!["cylinder"; 5],
        "{:#?}",
        seg.parts().map(|p| &p.spec).collect::<Vec<_>>()
    );
    for p in seg.parts() {
        let r = p.spec.radius.unwrap();
        assert!((r - 0.025).abs() < 0.002, "tube radius {r}");
    }
    let t = topo(&scene);
    assert_eq!(
        t.channels.len(),
        2,
        "{:?}",
        t.loops
            .iter()
            .map(|l| (l.status, &l.reason))
            .collect::<Vec<_>>()
    );
    // hand-computed: 0.55 between the standards' surfaces, 0.40 between the ledgers'
    for c in &t.channels {
        assert!(
            within(c.aperture.area, 0.55 * 0.40, 0.05),
            "{}",
            c.aperture.area
        );
        assert!(c.plane.normal.x.abs() > 0.999);
    }
}

#[test]
fn a_shelf_scan_gives_its_six_boards_and_the_two_compartment_openings() {
    // the shelf scene's two sides and three boards with a back panel: boards meet the sides
    // at T-junctions and the back panel closes every compartment, where convex pieces
    // would straddle the junctions
    let truth = synth::named("shelf").unwrap();
    let mesh = synth::scan(
        &truth,
        &synth::ScanSpec {
            step: 0.006,
            noise: 0.002,
            seed: 3,
            ..Default::default()
        },
    );
    let (scene, seg) = segmented_with(&mesh, &SegmentParams::default(), goal_at_start);
    assert_eq!(shapes(&seg), vec!["box"; 6], "{:#?}", specs(&seg));
    for solid in &truth {
        let tapom::geometry::Primitive::Box { size } = solid.primitive else {
            unreachable!()
        };
        let centre: [f64; 3] = solid.pose.translation.vector.into();
        assert!(
            seg.parts().any(|p| {
                let got = p.spec.size.unwrap();
                let c = Vector3::from(p.spec.xyz) - Vector3::from(centre);
                (0..3).all(|k| (got[k] - size[k]).abs() <= 0.006) && c.norm() <= 0.006
            }),
            "no part is the board {size:?} at {centre:?}: {:#?}",
            specs(&seg)
        );
    }
    let t = topo(&scene);
    assert_eq!(
        t.channels.len(),
        2,
        "{:?}",
        t.loops
            .iter()
            .map(|l| (l.status, &l.reason))
            .collect::<Vec<_>>()
    );
    // hand-computed: 0.50 between the sides, 0.40 and 0.32 between the boards
    let mut apertures: Vec<f64> = t.channels.iter().map(|c| c.aperture.area).collect();
    apertures.sort_by(f64::total_cmp);
    assert!(within(apertures[0], 0.50 * 0.32, 0.05), "{apertures:?}");
    assert!(within(apertures[1], 0.50 * 0.40, 0.05), "{apertures:?}");
    for c in &t.channels {
        assert!(c.plane.normal.x.abs() > 0.999, "{:?}", c.plane.normal);
    }
}

#[test]
fn a_frame_with_a_pipe_and_a_ball_beside_it_finds_all_three_shapes() {
    let mesh = synth::scan(
        &synth::named("frame_pipe_ball").unwrap(),
        &synth::ScanSpec {
            step: 0.005,
            noise: 0.002,
            seed: 1,
            ..Default::default()
        },
    );
    let (scene, seg) = segmented(&mesh, &SegmentParams::default());
    assert_eq!(seg.obstacles.len(), 3, "frame, pipe and ball do not touch");
    assert_eq!(seg.obstacles[0].parts.len(), 4, "the frame is the largest");
    assert_eq!(
        shapes(&seg),
        ["box", "box", "box", "box", "cylinder", "sphere"]
    );
    let find = |shape: &str| -> PartSpec {
        seg.parts()
            .find(|p| p.spec.shape == shape)
            .unwrap()
            .spec
            .clone()
    };
    let pipe = find("cylinder");
    assert!((pipe.radius.unwrap() - 0.04).abs() < 0.002, "{pipe:?}");
    assert!((pipe.length.unwrap() - 0.6).abs() < 0.005, "{pipe:?}");
    assert!((Vector3::from(pipe.xyz) - Vector3::new(0.55, 0.5, 0.45)).norm() < 0.003);
    let ball = find("sphere");
    assert!((ball.radius.unwrap() - 0.08).abs() < 0.002, "{ball:?}");
    assert!((Vector3::from(ball.xyz) - Vector3::new(0.55, -0.5, 0.45)).norm() < 0.003);
    // three obstacles in the written scene, the frame keeping the mesh's name
    assert_eq!(scene.obstacles.len(), 3);
    assert_eq!(scene.obstacles[0].name, "scan");
    assert_one_window_channel(&topo(&scene));
}

#[test]
fn a_straight_bar_becomes_one_box_not_ten() {
    let bar = vec![synth::cuboid([1.2, 0.05, 0.05], [0.5, 0.0, 0.5])];
    let mesh = synth::scan(
        &bar,
        &synth::ScanSpec {
            step: 0.005,
            noise: 0.002,
            ..Default::default()
        },
    );
    let seg = segment::segment(&mesh, &SegmentParams::default(), "bar", &mut NullObserver).unwrap();
    assert_eq!(seg.obstacles.len(), 1);
    let parts: Vec<_> = seg.parts().collect();
    assert_eq!(parts.len(), 1, "{parts:#?}");
    let size = parts[0].spec.size.unwrap();
    assert!(
        (size[0] - 1.2).abs() < 0.004 && (size[1] - 0.05).abs() < 0.002,
        "{size:?}"
    );
    assert_eq!(
        parts[0].spec.rpy, [0.0; 3],
        "an axis-aligned bar is written axis-aligned"
    );
}

#[derive(Default)]
struct Log(Vec<Event>);
impl Observer for Log {
    fn event(&mut self, e: &Event) {
        self.0.push(e.clone());
    }
}

#[test]
fn every_stage_reports_through_the_event_stream() {
    let mut log = Log::default();
    let seg = segment::segment(
        &frame_scan(0.001),
        &SegmentParams::default(),
        "gate",
        &mut log,
    )
    .unwrap();
    let stages: Vec<&str> = log
        .0
        .iter()
        .filter_map(|e| match e {
            Event::StageFinished { stage, .. } => Some(stage.as_str()),
            _ => None,
        })
        .collect();
    assert_eq!(
        stages,
        [
            "mesh",
            "components",
            "decomposition",
            "fitting",
            "merging",
            "refinement",
            "contacts"
        ]
    );
    let parts: Vec<(&str, f64)> = log
        .0
        .iter()
        .filter_map(|e| match e {
            Event::SegmentPart { shape, rms, .. } => Some((shape.as_str(), *rms)),
            _ => None,
        })
        .collect();
    assert_eq!(parts.len(), seg.parts().count());
    for ((shape, rms), p) in parts.iter().zip(seg.parts()) {
        assert_eq!(*shape, p.spec.shape);
        assert_eq!(*rms, p.fit.rms);
    }
}

#[test]
fn bad_meshes_and_parameters_are_refused_with_the_reason() {
    let p = SegmentParams::default();
    let empty = tapom::draw::MeshData::default();
    let e = segment::segment(&empty, &p, "m", &mut NullObserver).unwrap_err();
    assert!(e.contains("no triangles"), "{e}");
    let mut nan = frame_scan(0.0);
    nan.positions[5][1] = f32::NAN;
    let e = segment::segment(&nan, &p, "m", &mut NullObserver).unwrap_err();
    assert!(e.contains("vertex 5") && e.contains("not finite"), "{e}");
    let flat = tapom::draw::MeshData {
        positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
        indices: vec![0, 1, 2],
        ..Default::default()
    };
    let e = segment::segment(&flat, &p, "m", &mut NullObserver).unwrap_err();
    assert!(e.contains("zero area"), "{e}");
    let bad = SegmentParams {
        tolerance: 0.0,
        ..Default::default()
    };
    let e = segment::segment(&frame_scan(0.0), &bad, "m", &mut NullObserver).unwrap_err();
    assert!(e.contains("tolerance") && e.contains('0'), "{e}");
    let bad = SegmentParams {
        resolution: 2,
        ..Default::default()
    };
    assert!(bad.validate().unwrap_err().contains("resolution"));
}

fn tapom(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_tapom"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn cli_segment_writes_a_loadable_scene_that_keeps_the_text_and_finds_the_mesh() {
    let dir = tempfile::tempdir().unwrap();
    // another folder than the input's: the relative paths are rebased
    let out = dir.path().join("nested").join("gate.toml");
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    let input = common::scene_path("segment.toml");
    let o = tapom(&[
        "segment",
        input.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = String::from_utf8_lossy(&o.stdout);
    assert!(report.contains("gate: 4 part(s)"), "{report}");
    assert!(report.contains("fit rms"), "{report}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("# The segmentation tutorial"));
    let scene = Scene::load(&out).unwrap();
    assert_eq!(scene.parts.len(), 4);
    assert!(scene.obstacles[0].mesh.is_some());
    // a second run has nothing left to fill unless asked to replace
    let again = tapom(&[
        "segment",
        out.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--replace"));
    let replaced = tapom(&[
        "segment",
        out.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--replace",
        "--json",
    ]);
    assert!(replaced.status.success());
    let v: serde_json::Value = serde_json::from_slice(&replaced.stdout).unwrap();
    assert_eq!(
        v["obstacles"][0]["found"][0]["parts"]
            .as_array()
            .unwrap()
            .len(),
        4
    );
    assert_eq!(Scene::load(&out).unwrap().parts.len(), 4);
}

#[test]
fn cli_segment_and_scan_refuse_bad_input_with_exit_2() {
    let window = common::scene_path("window.toml");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.toml");
    let o = tapom(&[
        "segment",
        window.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no obstacle has a mesh"));
    assert!(!out.exists(), "nothing written");
    let seg = common::scene_path("segment.toml");
    let o = tapom(&[
        "segment",
        seg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--tolerance=-1",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--tolerance") && err.contains("-1"), "{err}");
    let obj = dir.path().join("s.obj");
    let o = tapom(&["scan", "teapot", "--out", obj.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("teapot"));
    let o = tapom(&[
        "scan",
        "frame",
        "--out",
        obj.to_str().unwrap(),
        "--step",
        "0.01",
    ]);
    assert!(o.status.success());
    assert!(tapom::mesh::load_triangles(&obj).unwrap().indices.len() > 3000);
}
