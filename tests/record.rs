//! The rerun recording of a planning run holds the scene, the topology, the low level and the
//! trajectory under the documented entity paths (feature `rerun`).
#![cfg(feature = "rerun")]

mod common;

use std::collections::HashMap;
use tapom::collision::MotionCheck;
use tapom::planning::{self, PlanOptions, PlannerKind};
use tapom::record::Recorder;
use tapom::Scene;

#[test]
fn a_planning_run_is_recorded_under_stable_paths() {
    // RERUN=off would silently disable logging
    std::env::remove_var("RERUN");
    let scene = Scene::load(common::scene_path("window_grid.toml")).unwrap();
    let checker = scene.checker();
    let mut params = scene.params.clone();
    params.b_min_iters = 300;
    let (mut rec, storage) = Recorder::to_memory(&scene).unwrap();
    let opts = PlanOptions {
        planner: PlannerKind::Tapom,
        seed: 2,
        motion: MotionCheck::CERTIFIED,
        smooth: true,
        recheck_resolution: 1e-4,
    };
    let report = planning::plan(&scene, &checker, &params, &opts, &mut rec);
    assert!(report.success);
    let traj = report.trajectory.as_ref().unwrap();
    rec.log_trajectory(traj, &checker);
    rec.finish().unwrap();

    // rows per entity path
    let mut rows: HashMap<String, usize> = HashMap::new();
    for msg in storage.take() {
        if let rerun::log::LogMsg::ArrowMsg(_, arrow) = msg {
            let chunk = rerun::log::Chunk::from_arrow_msg(&arrow).unwrap();
            *rows.entry(chunk.entity_path().to_string()).or_default() += chunk.num_rows();
        }
    }
    let has = |p: &str| rows.contains_key(p);
    let count = |f: &dyn Fn(&str) -> bool| rows.keys().filter(|k| f(k)).count();
    assert!(
        has("/scene/obstacles/grid/boxes"),
        "{:?}",
        rows.keys().collect::<Vec<_>>()
    );
    assert!(has("/scene/robot_start/capsules") && has("/scene/robot_goal/boxes"));
    let topo = tapom::topology::analyze(
        &scene,
        &checker,
        &params,
        2,
        &mut tapom::events::NullObserver,
    );
    // one entity per channel (plus its normal and weight below it)
    assert_eq!(
        count(&|k| k.starts_with("/topology/channels/") && k.matches('/').count() == 3),
        topo.channels.len()
    );
    assert_eq!(
        count(&|k| k.starts_with("/topology/loops/")),
        topo.loops.len()
    );
    assert_eq!(
        count(&|k| k.starts_with("/topology/contacts/")),
        topo.contacts.contacts.len()
    );
    assert!(has("/topology/paths") && has("/topology/best_path"));
    assert!(count(&|k| k.starts_with("/low_level/keyframes/")) > 0);
    assert!(count(&|k| k.starts_with("/low_level/trees/")) > 0);
    assert!(has("/low_level/segments"));
    // one trajectory point per waypoint
    assert_eq!(rows["/trajectory/robot/capsules"], traj.points.len());
    assert_eq!(rows["/trajectory/clearance"], traj.points.len());
    assert_eq!(count(&|k| k.starts_with("/trajectory/joints/")), 6);
}
