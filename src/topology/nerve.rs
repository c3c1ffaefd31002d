//! The nerve of the parts, up to triangles: which 3-loops of the contact graph bound no hole.
//!
//! Each part is a convex set. In the nerve, three parts that touch pairwise span a filled
//! triangle when they also share a point (within the contact tolerance): by the nerve
//! theorem their union then has no hole, so the loop around them is the paper's
//! "multi-contact artifact" (a board, a side panel and the back of a shelf meeting at a
//! corner), even where a plane through its contact points cuts a free pocket out of the
//! corner. Such a loop is never a channel, and never makes a real opening look composite.
//!
//! Longer loops are not filled by sums of such triangles on purpose: a shelf compartment's
//! front opening is the sum of the four board-side-back corner triangles around it (the back
//! closes the compartment into a pocket), yet it is the opening a rod must pass to get in.

use super::contact::ContactGraph;
use crate::collision::ObstacleShape;
use glam::Vec3;

/// The filled triangles of the contact graph.
#[derive(Clone, Debug, Default)]
pub struct Nerve {
    /// Part triples (sorted) that share a point.
    pub filled: Vec<[usize; 3]>,
}

/// A point within `tol` of all `shapes`, by cyclic projection onto each shape grown by
/// `tol` (for convex sets it converges to a common point when there is one), from `start`.
fn common_point(shapes: &[&ObstacleShape], start: Vec3, tol: f32) -> Option<Vec3> {
    let mut p = start;
    for _ in 0..200 {
        let before = p;
        for s in shapes {
            let q = s.shape.project_point(&s.pose, p, true).point;
            let d = (p - q).length();
            if d > tol {
                // onto the shape grown by tol
                p = q + (p - q) * (tol / d);
            }
        }
        let worst = shapes
            .iter()
            .map(|s| s.shape.distance_to_point(&s.pose, p, true))
            .fold(0.0f32, f32::max);
        if worst <= tol * 1.001 {
            return Some(p);
        }
        if (p - before).length() < 1e-7 {
            return None; // stalled away from the intersection: there is none
        }
    }
    None
}

impl Nerve {
    /// Finds the filled triangles of `g` over `parts` (the checker's obstacle shapes).
    pub fn build(g: &ContactGraph, parts: &[ObstacleShape], tol: f64) -> Nerve {
        let tol = (tol as f32).max(1e-6);
        let mut filled = Vec::new();
        for a in 0..g.nodes {
            for b in g.neighbours(a).filter(|&b| b > a) {
                for c in g.neighbours(b).filter(|&c| c > b && g.adjacent(a, c)) {
                    let pts = [(a, b), (b, c), (a, c)]
                        .map(|(x, y)| g.contact_between(x, y).map(|k| k.point));
                    let mut start = Vec3::ZERO;
                    for p in pts.iter().flatten() {
                        start += Vec3::new(p.x as f32, p.y as f32, p.z as f32) / 3.0;
                    }
                    if common_point(&[&parts[a], &parts[b], &parts[c]], start, tol).is_some() {
                        filled.push([a, b, c]);
                    }
                }
            }
        }
        Nerve { filled }
    }

    /// Is the loop three parts that share a point (a filled triangle of the nerve)?
    pub fn fills(&self, cycle: &[usize]) -> bool {
        if cycle.len() != 3 {
            return false;
        }
        let mut t = [cycle[0], cycle[1], cycle[2]];
        t.sort_unstable();
        self.filled.binary_search(&t).is_ok()
    }
}
