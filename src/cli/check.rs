//! `tapom check`: dense re-check of a trajectory against a scene, in tapom's format or as a
//! ROS JointTrajectory: collisions and joint limits along the motion, velocity and
//! acceleration limits where the file has times.

use std::path::Path;
use tapom::planning::timing::Limits;
use tapom::trajectory::{
    certified_check_motion, check_limits, dense_check, dense_check_motion, OnInvalid, Trajectory,
};
use tapom::{Error, Scene};

pub struct Args {
    pub resolution: f64,
    /// Prove the motion free with the certified check instead of sampling it.
    pub certified: bool,
    pub any_endpoints: bool,
    pub limit_tolerance: f64,
    pub json: bool,
}

pub fn run(scene_path: &Path, traj_path: &Path, a: &Args) -> Result<i32, Error> {
    let cl = Path::new("<command line>");
    if !(a.resolution.is_finite() && a.resolution > 0.0) {
        return Err(Error::field(
            cl,
            "--resolution",
            a.resolution,
            "must be a finite number > 0",
        ));
    }
    if !(a.limit_tolerance.is_finite() && a.limit_tolerance >= 0.0) {
        return Err(Error::field(
            cl,
            "--limit-tolerance",
            a.limit_tolerance,
            "must be a finite number >= 0 (a share of the limit)",
        ));
    }
    let scene = Scene::load(scene_path)?;
    let (traj, ros) = Trajectory::load_any(traj_path)?;
    traj.validate(traj_path, &scene)?;
    let checker = scene.checker();
    // a path without velocities runs straight between its points: the original re-check;
    // with them, the polynomial a joint trajectory controller runs between samples
    let report = if a.certified {
        certified_check_motion(&checker, &traj, OnInvalid::Stop, None)
            .map(|(r, _)| r)
            .unwrap_or_else(|| unreachable!("no deadline"))
    } else if traj.velocities.is_some() {
        dense_check_motion(&checker, &traj, a.resolution, OnInvalid::Stop, None)
            .map(|(r, _)| r)
            .unwrap_or_else(|| unreachable!("no deadline"))
    } else {
        dense_check(&checker, &traj.points, a.resolution)
    };
    let limits = Limits::of(&scene.robot, scene.params.joint_acceleration);
    let violation = check_limits(&traj, &limits, a.limit_tolerance);
    let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-6);
    let starts = close(&traj.points[0], &scene.start);
    let ends = close(
        traj.points.last().map(|v| v.as_slice()).unwrap_or(&[]),
        &scene.goal,
    );
    let endpoints_ok = a.any_endpoints || (starts && ends);
    let limits_ok = violation.is_none();
    let valid = report.valid && endpoints_ok && limits_ok;
    let duration = traj
        .times
        .as_ref()
        .and_then(|t| Some(t.last()? - t.first()?));
    let interpolation = match (&traj.velocities, &traj.accelerations) {
        (Some(_), Some(_)) => "quintic",
        (Some(_), None) => "cubic",
        _ => "linear",
    };
    if a.json {
        let out = serde_json::json!({
            "valid": valid, "collision_free": report.valid,
            "starts_at_start": starts, "ends_at_goal": ends,
            "format": if ros { "joint_trajectory" } else { "tapom" },
            "interpolation": interpolation,
            "points": traj.points.len(), "joint_path_length": traj.joint_path_length(),
            "duration_s": duration,
            "states_checked": report.states_checked,
            "mode": if a.certified { "certified" } else { "dense" },
            "resolution": (!a.certified).then_some(a.resolution),
            "first_invalid": report.first_invalid,
            "limits_checked": traj.times.is_some(), "within_limits": limits_ok,
            "limit_tolerance": a.limit_tolerance, "limit_violation": violation,
            "velocity_limits": limits.velocity, "acceleration_limits": limits.acceleration,
        });
        println!("{}", serde_json::to_string_pretty(&out).unwrap_or_default());
    } else {
        let how = if a.certified {
            "certified".to_string()
        } else {
            format!("at {} rad", a.resolution)
        };
        println!(
            "{}{} points, joint path length {:.4} rad, {} states checked {how} ({interpolation} between points)",
            if ros { "JointTrajectory: " } else { "" },
            traj.points.len(),
            traj.joint_path_length(),
            report.states_checked,
        );
        if let Some(bad) = &report.first_invalid {
            let why = if bad.status.is_valid() {
                "not proven free: the motion comes within 10 um of contact or of a joint limit here"
                    .to_string()
            } else {
                bad.status.to_string()
            };
            println!(
                "INVALID at segment {} (s = {:.6}): {why}",
                bad.segment, bad.s
            );
            println!("  q = {:?}", bad.q);
        } else {
            println!("collision-free and within joint limits");
        }
        match (&violation, duration) {
            (Some(v), _) => println!(
                "INVALID: joint {} {} {:.6} at {} {} exceeds the limit {} (+{} %)",
                v.joint,
                v.quantity,
                v.value,
                v.at,
                v.index,
                v.limit,
                a.limit_tolerance * 100.0
            ),
            (None, Some(d)) if traj.velocities.is_some() => println!(
                "duration {d:.3} s, velocities and accelerations within the limits (+{} %)",
                a.limit_tolerance * 100.0
            ),
            (None, Some(d)) => println!(
                "duration {d:.3} s, mean velocities within the limits (+{} %; no velocities listed, so accelerations are not checked)",
                a.limit_tolerance * 100.0
            ),
            (None, None) => println!("no times: velocity and acceleration limits not checked"),
        }
        if !starts {
            println!(
                "{}the first point is not query.start",
                if a.any_endpoints {
                    "note: "
                } else {
                    "INVALID: "
                }
            );
        }
        if !ends {
            println!(
                "{}the last point is not query.goal",
                if a.any_endpoints {
                    "note: "
                } else {
                    "INVALID: "
                }
            );
        }
    }
    Ok(if valid { 0 } else { 1 })
}
