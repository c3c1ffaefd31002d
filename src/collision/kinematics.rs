//! Forward kinematics compiled for the fast checker: the world rotation matrix and position
//! of every link that moves, in one parents-first pass into a reused buffer, in f32 with
//! glam's SIMD matrices and no quaternions. A revolute joint about a coordinate axis (the
//! usual URDF case) costs one `sin_cos` and a mix of two matrix columns; only general axes
//! pay for Rodrigues' formula. Fixed joints are folded in at load. The result matches
//! `Robot::fk_all` (f64 nalgebra) to about a micrometre at the tip (tested below), far
//! inside the certified check's default clearance of 10 micrometres, which is what keeps
//! f32 rounding from ever letting a colliding edge through.

use crate::math::Pose;
use crate::robot::{JointKind, Robot};
use glam::{Mat3A, Vec3A};

/// Joints whose sines and cosines [`Chain::world`] computes in one SIMD call (more: one
/// scalar call each).
const LANES: usize = 8;

#[derive(Clone, Copy, Debug)]
enum Axis {
    /// Coordinate axis 0, 1, 2, with a sign.
    Coord(usize, f32),
    General(Vec3A),
}

#[derive(Clone, Copy, Debug)]
enum Motion {
    Fixed,
    Revolute { dof: usize, axis: Axis },
    Prismatic { dof: usize, axis: Vec3A },
}

#[derive(Clone, Copy, Debug)]
struct Step {
    parent: Option<usize>,
    /// The joint origin in the parent link frame.
    rot: Mat3A,
    trans: Vec3A,
    motion: Motion,
}

/// A link frame in the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub rot: Mat3A,
    pub pos: Vec3A,
}

impl Frame {
    pub const IDENTITY: Frame = Frame {
        rot: Mat3A::IDENTITY,
        pos: Vec3A::ZERO,
    };

    pub fn from_pose(p: &Pose) -> Frame {
        let r = p.rotation.to_rotation_matrix();
        let m = r.matrix();
        let t = p.translation.vector;
        let v = |x: f64, y: f64, z: f64| Vec3A::new(x as f32, y as f32, z as f32);
        Frame {
            rot: Mat3A::from_cols(
                v(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
                v(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
                v(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
            ),
            pos: v(t.x, t.y, t.z),
        }
    }

    #[inline]
    pub fn mul(&self, o: &Frame) -> Frame {
        Frame {
            rot: self.rot * o.rot,
            pos: self.pos + self.rot * o.pos,
        }
    }
}

/// The robot's chain, compiled: only the root and the links right after a moving joint
/// ("key" links) are computed per state; every other link rides on its key link at a
/// constant offset (fixed joints are folded in at load).
#[derive(Clone, Debug)]
pub struct Chain {
    steps: Vec<Step>,
    base: Frame,
    /// Per robot link: its key link (an index into the computed frames) and its offset.
    anchor: Vec<(usize, Frame)>,
    /// Per degree of freedom of a revolute joint: the step whose frame it turns, and its
    /// axis in that frame (the same before and after the turn).
    revolute: Vec<Option<(usize, Vec3A)>>,
}

impl Chain {
    pub fn new(robot: &Robot, base: &Pose) -> Chain {
        let mut steps: Vec<Step> = Vec::new();
        let mut anchor: Vec<(usize, Frame)> = Vec::with_capacity(robot.links.len());
        let mut revolute = vec![None; robot.dof()];
        for link in &robot.links {
            let Some(j) = link.parent_joint else {
                anchor.push((steps.len(), Frame::IDENTITY));
                steps.push(Step {
                    parent: None,
                    rot: Mat3A::IDENTITY,
                    trans: Vec3A::ZERO,
                    motion: Motion::Fixed,
                });
                continue;
            };
            let joint = &robot.joints[j];
            // links are parents first, so the parent's anchor is known
            let (key, offset) = anchor[joint.parent];
            let origin = offset.mul(&Frame::from_pose(&joint.origin));
            let a = joint.axis.into_inner();
            let a = Vec3A::new(a.x as f32, a.y as f32, a.z as f32);
            let motion = match (joint.kind, robot.joint_dof[j]) {
                (JointKind::Fixed, _) | (_, None) => Motion::Fixed,
                (JointKind::Prismatic, Some(dof)) => Motion::Prismatic { dof, axis: a },
                (_, Some(dof)) => {
                    let arr = a.to_array();
                    let axis = (0..3)
                        .find(|&k| (arr[k].abs() - 1.0).abs() < 1e-7)
                        .map(|k| Axis::Coord(k, arr[k].signum()))
                        .unwrap_or(Axis::General(a));
                    Motion::Revolute { dof, axis }
                }
            };
            if let Motion::Revolute { dof, .. } = motion {
                revolute[dof] = Some((steps.len(), a));
            }
            if let Motion::Fixed = motion {
                anchor.push((key, origin));
            } else {
                anchor.push((steps.len(), Frame::IDENTITY));
                steps.push(Step {
                    parent: Some(key),
                    rot: origin.rot,
                    trans: origin.pos,
                    motion,
                });
            }
        }
        Chain {
            steps,
            base: Frame::from_pose(base),
            anchor,
            revolute,
        }
    }

    /// Per degree of freedom, the world axis of its revolute joint (a point on it and its
    /// unit direction) from the key frames of [`Chain::world`]; `None` for prismatic ones.
    #[inline]
    pub fn revolute_axes(&self, frames: &[Frame], out: &mut Vec<Option<(Vec3A, Vec3A)>>) {
        out.clear();
        out.extend(self.revolute.iter().map(|r| {
            r.map(|(step, a)| {
                let f = &frames[step];
                (f.pos, f.rot * a)
            })
        }));
    }

    /// Key link and constant offset of robot link `link`.
    pub fn anchor(&self, link: usize) -> (usize, Frame) {
        self.anchor[link]
    }

    /// World frame of every key link for configuration `q` (the base pose included); link
    /// `l` is at `out[anchor(l).0] * anchor(l).1`.
    #[inline]
    pub fn world(&self, q: &[f64], out: &mut Vec<Frame>) {
        out.clear();
        // every joint's sine and cosine at once, eight lanes per SIMD call: one scalar
        // `sin_cos` per joint was a third of the kinematics' time
        let mut sin = [0.0f32; LANES];
        let mut cos = [1.0f32; LANES];
        let batched = q.len() <= LANES;
        if batched {
            let mut x = [0.0f32; LANES];
            for (xi, &v) in x.iter_mut().zip(q) {
                *xi = v as f32;
            }
            let (s, c) = wide::f32x8::from(x).sin_cos();
            sin = s.to_array();
            cos = c.to_array();
        }
        for s in &self.steps {
            let parent = match s.parent {
                None => {
                    out.push(self.base);
                    continue;
                }
                Some(p) => out[p],
            };
            // parent * origin
            let mut rot = parent.rot * s.rot;
            let mut pos = parent.pos + parent.rot * s.trans;
            match s.motion {
                Motion::Fixed => {}
                Motion::Revolute { dof, axis } => match axis {
                    Axis::Coord(k, sign) => {
                        let (sn, cs) = if batched {
                            (sign * sin[dof], cos[dof])
                        } else {
                            (sign * q[dof] as f32).sin_cos()
                        };
                        let (c0, c1, c2) = (rot.x_axis, rot.y_axis, rot.z_axis);
                        match k {
                            0 => {
                                rot.y_axis = c1 * cs + c2 * sn;
                                rot.z_axis = c2 * cs - c1 * sn;
                            }
                            1 => {
                                rot.x_axis = c0 * cs - c2 * sn;
                                rot.z_axis = c0 * sn + c2 * cs;
                            }
                            _ => {
                                rot.x_axis = c0 * cs + c1 * sn;
                                rot.y_axis = c1 * cs - c0 * sn;
                            }
                        }
                    }
                    Axis::General(a) => {
                        rot *= Mat3A::from_axis_angle(a.into(), q[dof] as f32);
                    }
                },
                Motion::Prismatic { dof, axis } => {
                    pos += rot * (axis * q[dof] as f32);
                }
            }
            out.push(Frame { rot, pos });
        }
    }

    /// World frame of robot link `link` from the key frames of [`Chain::world`].
    pub fn link_frame(&self, frames: &[Frame], link: usize) -> Frame {
        let (key, off) = self.anchor[link];
        frames[key].mul(&off)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;
    use rand::{Rng, SeedableRng};

    #[test]
    fn matches_the_reference_kinematics_on_both_robots() {
        for name in ["window", "bt"] {
            let scene =
                Scene::load(format!("{}/scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"))).unwrap();
            let chain = Chain::new(&scene.robot, &scene.base);
            let mut rng = rand_pcg::Pcg64::seed_from_u64(8);
            let mut out = Vec::new();
            for _ in 0..500 {
                let q: Vec<f64> = scene
                    .robot
                    .limits()
                    .iter()
                    .map(|&(lo, hi)| rng.random_range(lo..hi))
                    .collect();
                chain.world(&q, &mut out);
                for (l, f) in scene.robot.fk_all(&q).iter().enumerate() {
                    let want = Frame::from_pose(&(scene.base * f));
                    let got = chain.link_frame(&out, l);
                    assert!(
                        (got.pos - want.pos).length() < 2e-6,
                        "link {l}: {}",
                        (got.pos - want.pos).length()
                    );
                    let d = got.rot - want.rot;
                    assert!(
                        d.x_axis.length() + d.y_axis.length() + d.z_axis.length() < 2e-6,
                        "link {l}"
                    );
                }
            }
        }
    }
}
