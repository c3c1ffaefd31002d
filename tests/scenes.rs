//! Every bundled scene (`scenes/*.toml`) loads, has a valid query and a stored witness
//! trajectory (`scenes/witnesses/<stem>.json`) that passes the same dense re-check as
//! `tapom check` (1e-4 rad, from query.start to query.goal). The paper's scenario scenes also
//! have at least one channel, and the set uses both bundled robots.

mod common;

use std::path::{Path, PathBuf};
use tapom::events::NullObserver;
use tapom::scene::scene_files;
use tapom::topology;
use tapom::trajectory::{dense_check, Trajectory};
use tapom::Scene;

/// The paper's scenario scenes (Fig. 5, the real-world shelf and the slot family).
const PAPER_SCENES: &[&str] = &[
    "bt",
    "pd",
    "ci",
    "rescue",
    "ra",
    "real_shelf",
    "slot_h30",
    "slot_h20",
    "slot_h15",
];

/// The hard scenes beside the paper's (issue 14): a deep hole, two walls on one axis, and a
/// compartment's front opening followed by a hole in its back.
const HARD_SCENES: &[&str] = &["deep_hole", "double_wall", "compartment"];

/// The scenes that existed before the paper scenes; they need witnesses too.
const BASIC_SCENES: &[&str] = &[
    "window",
    "window_grid",
    "cube_frame",
    "table",
    "shelf",
    "slot",
    // the segmentation tutorial of `tapom view` (a raw mesh, no parts yet)
    "segment",
];

fn scenes() -> Vec<PathBuf> {
    let files = scene_files(&common::root().join("scenes"));
    assert!(!files.is_empty(), "no scenes found");
    files
}

fn stem(p: &Path) -> String {
    p.file_stem().unwrap().to_string_lossy().into_owned()
}

fn witness_path(scene: &Path) -> PathBuf {
    common::root()
        .join("scenes")
        .join("witnesses")
        .join(format!("{}.json", stem(scene)))
}

fn close(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-6)
}

#[test]
fn every_expected_scene_is_there() {
    let stems: Vec<String> = scenes().iter().map(|p| stem(p)).collect();
    for name in PAPER_SCENES.iter().chain(BASIC_SCENES).chain(HARD_SCENES) {
        assert!(
            stems.iter().any(|s| s == name),
            "scenes/{name}.toml is missing"
        );
    }
}

#[test]
fn every_scene_has_a_witness() {
    for p in scenes() {
        let w = witness_path(&p);
        assert!(
            w.is_file(),
            "{} has no witness {}",
            p.display(),
            w.display()
        );
    }
}

#[test]
fn every_scene_loads_with_a_valid_query() {
    for p in scenes() {
        let scene = Scene::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let checker = scene.checker();
        scene
            .validate_query(&checker)
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(
            !scene.file.description.trim().is_empty(),
            "{} has no description",
            p.display()
        );
    }
}

#[test]
fn every_witness_passes_the_dense_recheck() {
    for p in scenes() {
        let scene = Scene::load(&p).unwrap();
        let w = witness_path(&p);
        let traj = Trajectory::load(&w).unwrap_or_else(|e| panic!("{}: {e}", w.display()));
        traj.validate(&w, &scene)
            .unwrap_or_else(|e| panic!("{}: {e}", w.display()));
        assert!(
            close(&traj.points[0], &scene.start),
            "{}: the witness does not start at query.start",
            w.display()
        );
        assert!(
            close(traj.points.last().unwrap(), &scene.goal),
            "{}: the witness does not end at query.goal",
            w.display()
        );
        let report = dense_check(&scene.checker(), &traj.points, 1e-4);
        assert!(
            report.valid,
            "{}: witness {} is invalid: {:?}",
            p.display(),
            w.display(),
            report.first_invalid
        );
        assert!(report.states_checked > 0);
    }
}

#[test]
fn paper_scenes_have_a_channel() {
    for name in PAPER_SCENES {
        let p = common::scene_path(&format!("{name}.toml"));
        let scene = Scene::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let topo = topology::analyze(
            &scene,
            &scene.checker(),
            &scene.params,
            0,
            &mut NullObserver,
        );
        assert!(
            !topo.channels.is_empty(),
            "{name}: topology finds no channel"
        );
        assert!(
            topo.best_path().is_some(),
            "{name}: no high-level path joins start and goal"
        );
    }
}

#[test]
fn both_bundled_robots_are_used() {
    let urdfs: Vec<String> = scenes()
        .iter()
        .map(|p| {
            let scene = Scene::load(p).unwrap();
            scene
                .robot
                .urdf
                .file_name()
                .unwrap()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    for robot in ["ur5e.urdf", "abb_irb4600_60_205.urdf"] {
        assert!(
            urdfs.iter().any(|u| u == robot),
            "no scene uses {robot}: {urdfs:?}"
        );
    }
}

/// Each hard scene's openings, from its dimensions: (aperture area m^2, inscribed radius m,
/// thickness m) of every channel the route needs, within 1 %.
#[test]
fn hard_scenes_have_their_openings_as_apertures() {
    // (aperture area, inscribed radius, thickness) of one opening
    type Opening = (f64, f64, f64);
    let want: &[(&str, &[Opening])] = &[
        ("deep_hole", &[(0.01, 0.05, 0.25)]),
        ("double_wall", &[(0.01, 0.05, 0.05), (0.01, 0.05, 0.05)]),
        // the back hole and the front opening (the compartment's other channels are loops
        // around its inside, cut at a slant)
        ("compartment", &[(0.01, 0.05, 0.12), (0.09, 0.15, 0.03)]),
    ];
    for (name, openings) in want {
        let p = common::scene_path(&format!("{name}.toml"));
        let scene = Scene::load(&p).unwrap();
        let topo = topology::analyze(
            &scene,
            &scene.checker(),
            &scene.params,
            0,
            &mut NullObserver,
        );
        for &(area, radius, thickness) in openings.iter() {
            let hit = topo.channels.iter().any(|c| {
                (c.aperture.area - area).abs() <= 0.01 * area
                    && (c.aperture.inscribed_radius - radius).abs() <= 0.01 * radius
                    && (c.thickness - thickness).abs() < 1e-6
            });
            assert!(
                hit,
                "{name}: no channel with aperture {area} m^2, r_in {radius} m, thickness {thickness} m"
            );
        }
        assert_eq!(
            topo.channels
                .iter()
                .filter(|c| c.plane.normal.x.abs() > 1.0 - 1e-9)
                .count(),
            openings.len(),
            "{name}: openings facing the robot"
        );
        assert!(topo.best_path().is_some(), "{name}: no high-level path");
    }
}
