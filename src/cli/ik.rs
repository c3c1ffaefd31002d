//! `tapom ik`: every IK solution for a pose, with its validity. Handy when writing a scene's
//! start and goal.

use super::fmt3;
use rand::SeedableRng;
use std::path::Path;
use tapom::math::pose;
use tapom::{Error, Scene};

pub fn run(
    path: &Path,
    xyz: [f64; 3],
    rpy: [f64; 3],
    object: bool,
    seed: u64,
    as_json: bool,
) -> Result<i32, Error> {
    let cl = Path::new("<command line>");
    if let Some(v) = xyz.iter().chain(&rpy).find(|v| !v.is_finite()) {
        return Err(Error::field(cl, "--xyz/--rpy", v, "must be finite numbers"));
    }
    let scene = Scene::load(path)?;
    let checker = scene.checker();
    let world = pose(xyz, rpy);
    let target = if object {
        scene.tip_target_for_object(&world)
    } else {
        scene.base.inverse() * world
    };
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let sols = scene
        .ik
        .solve_accepting(&scene.robot, &target, Some(&scene.start), &mut rng, |q| {
            checker.is_valid(q)
        });
    let rows: Vec<_> = sols.iter().map(|q| (q, checker.check_state(q))).collect();
    if as_json {
        let v: Vec<_> = rows.iter().map(|(q, st)| serde_json::json!({"q": q, "valid": st.is_valid(), "status": st.to_string()})).collect();
        println!(
            "{}",
            serde_json::to_string_pretty(
                &serde_json::json!({"solver": scene.ik.name(), "solutions": v})
            )
            .unwrap_or_default()
        );
    } else {
        println!(
            "{} solutions ({}) for {} xyz {} rpy {}",
            rows.len(),
            scene.ik.name(),
            if object { "object" } else { "tip" },
            fmt3(xyz),
            fmt3(rpy)
        );
        for (q, st) in &rows {
            let qs: Vec<String> = q.iter().map(|v| format!("{v:.4}")).collect();
            println!("  [{}]  {}", qs.join(", "), st);
        }
    }
    // success means a configuration the planner could use: valid, not only reachable
    Ok(if rows.iter().any(|(_, st)| st.is_valid()) {
        0
    } else {
        1
    })
}
