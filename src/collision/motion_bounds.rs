//! How fast a point of the robot can move per unit motion of each joint, valid in every
//! configuration: the constants of the certified edge check. The displacement of a point
//! along a joint-space edge is at most `sum_j rate_j * |dq_j|`, because a revolute joint
//! moves a point at its distance from the joint's axis and a prismatic joint at 1.
//!
//! The bound is per sphere, not per link: walking from the sphere up the chain, the set of
//! places the sphere's centre can take in each joint frame is kept as a ball (a rotation
//! about an axis sweeps a ball into the ball around the axis point level with its centre,
//! grown by the centre's distance from the axis). A joint's rate is then the ball's largest
//! distance from that joint's axis. For parallel axes (a UR's shoulder, elbow and wrist 1)
//! and offsets along an axis (a UR's base height) this is far tighter than summing the
//! lengths of the chain, which is what the reference checker does per link.

use crate::robot::{JointKind, Robot};
use nalgebra::Vector3;

/// Per active joint: the largest speed of any point within `radius` of `centre` (given in
/// the frame of `link`) per unit of that joint's motion.
pub fn sphere_rates(robot: &Robot, link: usize, centre: Vector3<f64>, radius: f64) -> Vec<f64> {
    let mut rates = vec![0.0; robot.dof()];
    // the centre's reachable set in the current frame: a ball
    let (mut c, mut rho) = (centre, 0.0f64);
    let mut l = link;
    while let Some(j) = robot.links[l].parent_joint {
        let joint = &robot.joints[j];
        match joint.kind {
            JointKind::Fixed => {}
            JointKind::Revolute | JointKind::Continuous => {
                let a = joint.axis.into_inner();
                let along = c.dot(&a);
                let perp = (c - a * along).norm();
                if let Some(i) = robot.joint_dof[j] {
                    rates[i] = perp + rho + radius;
                }
                c = a * along;
                rho += perp;
            }
            JointKind::Prismatic => {
                let a = joint.axis.into_inner();
                if let Some(i) = robot.joint_dof[j] {
                    rates[i] = 1.0;
                }
                let (lo, hi) = joint.limits;
                c += a * (0.5 * (lo + hi));
                rho += 0.5 * (hi - lo).abs();
            }
        }
        // into the parent link's frame
        c = joint.origin.transform_point(&c.into()).coords;
        l = joint.parent;
    }
    rates
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;
    use rand::{Rng, SeedableRng};

    /// Finite differences of FK over random configurations never exceed the bounds.
    #[test]
    fn rates_bound_the_speed_of_points_on_both_robots() {
        for scene in ["window", "bt"] {
            let path = format!("{}/scenes/{scene}.toml", env!("CARGO_MANIFEST_DIR"));
            let scene = Scene::load(path).unwrap();
            let robot = &scene.robot;
            let mut rng = rand_pcg::Pcg64::seed_from_u64(2);
            let limits = robot.limits();
            for link in 0..robot.links.len() {
                let centre = Vector3::new(0.3, -0.1, 0.2);
                let rates = sphere_rates(robot, link, centre, 0.05);
                for _ in 0..200 {
                    let q: Vec<f64> = limits
                        .iter()
                        .map(|&(lo, hi)| rng.random_range(lo..hi))
                        .collect();
                    let j = rng.random_range(0..robot.dof());
                    let h = 1e-6;
                    let mut q2 = q.clone();
                    q2[j] += h;
                    let (a, b) = (robot.fk_all(&q)[link], robot.fk_all(&q2)[link]);
                    // the centre and a point on its sphere
                    for off in [Vector3::zeros(), Vector3::new(0.05, 0.0, 0.0)] {
                        let p = centre + off;
                        let v = (b.transform_point(&p.into()) - a.transform_point(&p.into()))
                            .norm()
                            / h;
                        assert!(
                            v <= rates[j] + 1e-6,
                            "{}: link {link} joint {j}: speed {v} above bound {}",
                            scene.name,
                            rates[j]
                        );
                    }
                }
            }
        }
    }
}
