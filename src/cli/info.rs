//! `tapom info`: what a scene contains and whether its query is valid.

use super::{fmt3, xyz_rpy};
use serde_json::json;
use std::path::Path;
use tapom::{Error, Scene};

pub fn run(path: &Path, as_json: bool) -> Result<i32, Error> {
    let scene = Scene::load(path)?;
    let checker = scene.checker();
    let robot = &scene.robot;
    let joints: Vec<_> = robot
        .active
        .iter()
        .map(|&j| {
            let jt = &robot.joints[j];
            json!({"name": jt.name, "kind": format!("{:?}", jt.kind).to_lowercase(), "lower": jt.limits.0, "upper": jt.limits.1, "velocity": jt.velocity})
        })
        .collect();
    let state = |q: &[f64]| {
        let st = checker.check_state(q);
        let (txyz, trpy) = xyz_rpy(&scene.tip_pose(q));
        let (oxyz, orpy) = xyz_rpy(&scene.object_pose(q));
        (
            st,
            json!({"q": q, "valid": false, "tip": {"xyz": txyz, "rpy": trpy}, "object": {"xyz": oxyz, "rpy": orpy}}),
        )
    };
    let (st_start, mut j_start) = state(&scene.start);
    let (st_goal, mut j_goal) = state(&scene.goal);
    j_start["valid"] = json!(st_start.is_valid());
    j_goal["valid"] = json!(st_goal.is_valid());
    j_start["status"] = json!(st_start.to_string());
    j_goal["status"] = json!(st_goal.to_string());
    let obstacles: Vec<_> = scene
        .obstacles
        .iter()
        .map(|o| {
            let parts: Vec<_> = o
                .parts
                .iter()
                .map(|&i| {
                    let p = &scene.parts[i];
                    let (xyz, rpy) = xyz_rpy(&p.pose);
                    json!({"name": p.name, "shape": p.primitive.kind(), "geometry": format!("{:?}", p.primitive), "xyz": xyz, "rpy": rpy})
                })
                .collect();
            json!({"name": o.name, "parts": parts})
        })
        .collect();
    // self pairs the fast checker proved never to collide within the joint limits
    let pruned: Vec<String> = checker
        .compiled
        .pruned
        .iter()
        .map(|&(a, b)| {
            format!(
                "{}-{}",
                checker.model.bodies[a].name, checker.model.bodies[b].name
            )
        })
        .collect();
    let spheres = checker.compiled.spheres.len();
    // per link: its collision shapes, and the pieces and vertex counts of its mesh files
    let link_geometry: Vec<_> = robot
        .links
        .iter()
        .filter(|l| !l.collision.is_empty())
        .map(|l| {
            let meshes: Vec<_> = l
                .meshes
                .iter()
                .map(|m| {
                    let mut v = json!(m);
                    v["pieces"] = json!(m.hull_vertices.len());
                    v["vertices"] = json!(m.piece_vertices);
                    v
                })
                .collect();
            json!({"link": l.name, "shapes": l.collision.len(), "meshes": meshes})
        })
        .collect();
    if as_json {
        let out = json!({
            "scene": scene.name,
            "file": scene.path,
            "robot": {
                "name": robot.name, "urdf": robot.urdf, "dof": robot.dof(), "tip": robot.links[robot.tip].name,
                "ik": scene.ik.name(), "joints": joints,
                "links": robot.links.iter().map(|l| &l.name).collect::<Vec<_>>(),
                "collision_bodies": checker.model.bodies.iter().map(|b| &b.name).collect::<Vec<_>>(),
                "self_collision_pairs": checker.model.self_pairs.len(),
                "self_collision_pairs_pruned": pruned,
                "bounding_spheres": spheres,
                "link_geometry": link_geometry,
                "visual": tapom::robot::visual::VisualSummary::of(&robot.links),
            },
            "object": {"shape": scene.object.primitive.kind(), "length": scene.object.length, "half_width": scene.object.half_width, "geometry": format!("{:?}", scene.object.primitive)},
            "obstacles": obstacles,
            "parts": scene.parts.len(),
            "start": j_start,
            "goal": j_goal,
        });
        println!("{}", serde_json::to_string_pretty(&out).unwrap_or_default());
    } else {
        println!("scene     {} ({})", scene.name, scene.path.display());
        println!(
            "robot     {} from {}, {} joints, tip `{}`, IK {}",
            robot.name,
            robot.urdf.display(),
            robot.dof(),
            robot.links[robot.tip].name,
            scene.ik.name()
        );
        for &j in &robot.active {
            let jt = &robot.joints[j];
            println!(
                "  {:<22} {:<10} [{:>8.4}, {:>8.4}]  v_max {:.3}",
                jt.name,
                format!("{:?}", jt.kind).to_lowercase(),
                jt.limits.0,
                jt.limits.1,
                jt.velocity
            );
        }
        println!(
            "  {} collision bodies ({} bounding spheres), {} self-collision pairs, {} of them proven never to collide within the limits{}",
            checker.model.bodies.len(),
            spheres,
            checker.model.self_pairs.len(),
            pruned.len(),
            if pruned.is_empty() {
                String::new()
            } else {
                format!(" ({})", pruned.join(", "))
            }
        );
        for l in robot.links.iter().filter(|l| !l.meshes.is_empty()) {
            for m in &l.meshes {
                println!("  {:<22} {}", l.name, m.summary());
            }
        }
        println!(
            "  look: {}",
            tapom::robot::visual::VisualSummary::of(&robot.links).line()
        );
        println!(
            "object    {:?}, length {:.3} m",
            scene.object.primitive, scene.object.length
        );
        println!(
            "obstacles {} with {} parts",
            scene.obstacles.len(),
            scene.parts.len()
        );
        for o in &scene.obstacles {
            println!("  {:<16} {} parts", o.name, o.parts.len());
        }
        for (label, st, q) in [
            ("start", &st_start, &scene.start),
            ("goal", &st_goal, &scene.goal),
        ] {
            let (txyz, trpy) = xyz_rpy(&scene.tip_pose(q));
            let (oxyz, _) = xyz_rpy(&scene.object_pose(q));
            println!("{label:<9} {st}");
            println!("  q {:?}", q);
            println!(
                "  tip xyz {} rpy {}   object centre {}",
                fmt3(txyz),
                fmt3(trpy),
                fmt3(oxyz)
            );
        }
    }
    if let Err(e) = scene.validate_query(&checker) {
        eprintln!("error: {e}");
        return Ok(2);
    }
    Ok(0)
}
