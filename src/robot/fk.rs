//! Forward kinematics: the pose of every link for a configuration, in one parents-first pass.

use super::model::{JointKind, Robot};
use crate::math::Pose;
use nalgebra::{Translation3, UnitQuaternion};

impl Robot {
    /// Pose of the joint's child frame relative to its parent link for joint value `v`.
    #[inline]
    pub fn joint_transform(&self, j: usize, v: f64) -> Pose {
        let joint = &self.joints[j];
        match joint.kind {
            JointKind::Fixed => joint.origin,
            JointKind::Revolute | JointKind::Continuous => {
                joint.origin * UnitQuaternion::from_axis_angle(&joint.axis, v)
            }
            JointKind::Prismatic => joint.origin * Translation3::from(joint.axis.into_inner() * v),
        }
    }

    /// Pose of every link in the robot's root frame. `q` has one value per active joint.
    pub fn fk_all(&self, q: &[f64]) -> Vec<Pose> {
        let mut out = Vec::with_capacity(self.links.len());
        self.fk_into(q, &mut out);
        out
    }

    /// Like [`Robot::fk_all`] into a reused buffer (hot path of the collision checker).
    pub fn fk_into(&self, q: &[f64], out: &mut Vec<Pose>) {
        debug_assert_eq!(q.len(), self.dof());
        out.clear();
        for link in &self.links {
            let p = match link.parent_joint {
                None => Pose::identity(),
                Some(j) => {
                    let v = self.joint_dof[j].map(|i| q[i]).unwrap_or(0.0);
                    out[self.joints[j].parent] * self.joint_transform(j, v)
                }
            };
            out.push(p);
        }
    }

    /// Pose of the tip link in the root frame.
    pub fn fk_tip(&self, q: &[f64]) -> Pose {
        let mut buf = Vec::with_capacity(self.links.len());
        self.fk_into(q, &mut buf);
        buf[self.tip]
    }

    /// Chain of joints (in order root -> link) that move `link`.
    pub fn chain_to(&self, link: usize) -> Vec<usize> {
        let mut chain = Vec::new();
        let mut l = link;
        while let Some(j) = self.links[l].parent_joint {
            chain.push(j);
            l = self.joints[j].parent;
        }
        chain.reverse();
        chain
    }
}
