//! `tapom check`: dense re-check of a trajectory against a scene.

use std::path::Path;
use tapom::trajectory::{dense_check, Trajectory};
use tapom::{Error, Scene};

pub fn run(
    scene_path: &Path,
    traj_path: &Path,
    resolution: f64,
    any_endpoints: bool,
    as_json: bool,
) -> Result<i32, Error> {
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(Error::field(
            Path::new("<command line>"),
            "--resolution",
            resolution,
            "must be a finite number > 0",
        ));
    }
    let scene = Scene::load(scene_path)?;
    let traj = Trajectory::load(traj_path)?;
    traj.validate(traj_path, &scene)?;
    let checker = scene.checker();
    let report = dense_check(&checker, &traj.points, resolution);
    let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-6);
    let starts = close(&traj.points[0], &scene.start);
    let ends = close(
        traj.points.last().map(|v| v.as_slice()).unwrap_or(&[]),
        &scene.goal,
    );
    let endpoints_ok = any_endpoints || (starts && ends);
    if as_json {
        let out = serde_json::json!({
            "valid": report.valid && endpoints_ok, "collision_free": report.valid,
            "starts_at_start": starts, "ends_at_goal": ends,
            "points": traj.points.len(), "joint_path_length": traj.joint_path_length(),
            "states_checked": report.states_checked, "resolution": resolution,
            "first_invalid": report.first_invalid,
        });
        println!("{}", serde_json::to_string_pretty(&out).unwrap_or_default());
    } else {
        println!(
            "{} points, joint path length {:.4} rad, {} states checked at {} rad",
            traj.points.len(),
            traj.joint_path_length(),
            report.states_checked,
            resolution
        );
        if let Some(bad) = &report.first_invalid {
            println!(
                "INVALID at segment {} (s = {:.6}): {}",
                bad.segment, bad.s, bad.status
            );
            println!("  q = {:?}", bad.q);
        } else {
            println!("collision-free and within joint limits");
        }
        if !starts {
            println!(
                "{}the first point is not query.start",
                if any_endpoints { "note: " } else { "INVALID: " }
            );
        }
        if !ends {
            println!(
                "{}the last point is not query.goal",
                if any_endpoints { "note: " } else { "INVALID: " }
            );
        }
    }
    Ok(if report.valid && endpoints_ok { 0 } else { 1 })
}
