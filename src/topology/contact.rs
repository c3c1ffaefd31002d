//! The contact graph G_Oseg: a node per sub-obstacle, an edge per pair in contact (distance at
//! most `contact_tolerance`, overlap included), labelled with the pair's one contact point.
//!
//! The point is the centroid of parry's contact manifold (a face patch gives its centre, an
//! edge its midpoint), or the midpoint of the closest points when the manifold is empty; so
//! each pair gets exactly one point, as the paper's segmentation requires. Candidate pairs
//! come from the obstacle BVH, so thousands of parts stay fast.

use crate::collision::ObstacleShape;
use nalgebra::Vector3;
use parry3d::bounding_volume::{Aabb, BoundingVolume};
use parry3d::partitioning::Bvh;
use parry3d::query::{ContactManifold, DefaultQueryDispatcher, PersistentQueryDispatcher};

#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    pub a: usize,
    pub b: usize,
    /// World contact point.
    pub point: Vector3<f64>,
    /// Signed distance between the parts (negative: overlap).
    pub distance: f64,
}

#[derive(Clone, Debug, Default)]
pub struct ContactGraph {
    pub nodes: usize,
    pub contacts: Vec<Contact>,
    /// Per node: (neighbour, contact index), sorted by neighbour.
    pub adjacency: Vec<Vec<(usize, usize)>>,
}

impl ContactGraph {
    pub fn neighbours(&self, n: usize) -> impl Iterator<Item = usize> + '_ {
        self.adjacency[n].iter().map(|&(m, _)| m)
    }

    pub fn adjacent(&self, a: usize, b: usize) -> bool {
        self.contact_between(a, b).is_some()
    }

    pub fn contact_between(&self, a: usize, b: usize) -> Option<&Contact> {
        self.adjacency[a]
            .binary_search_by_key(&b, |&(m, _)| m)
            .ok()
            .map(|i| &self.contacts[self.adjacency[a][i].1])
    }

    /// Builds the graph from `parts` and the BVH over them (as the collision model holds).
    pub fn build(parts: &[ObstacleShape], bvh: &Bvh, tolerance: f64) -> ContactGraph {
        let tol = tolerance as f32;
        let mut contacts = Vec::new();
        let mut manifolds: Vec<ContactManifold<(), ()>> = Vec::new();
        for (i, pi) in parts.iter().enumerate() {
            let aabb: Aabb = pi.shape.compute_aabb(&pi.pose).loosened(tol);
            let mut cands: Vec<usize> = bvh
                .intersect_aabb(&aabb)
                .map(|l| l as usize)
                .filter(|&j| j > i)
                .collect();
            cands.sort_unstable();
            for j in cands {
                let pj = &parts[j];
                if let Some(c) = contact_of(pi, pj, tol, &mut manifolds) {
                    contacts.push(Contact {
                        a: i,
                        b: j,
                        point: c.0,
                        distance: c.1,
                    });
                }
            }
        }
        let mut adjacency = vec![Vec::new(); parts.len()];
        for (k, c) in contacts.iter().enumerate() {
            adjacency[c.a].push((c.b, k));
            adjacency[c.b].push((c.a, k));
        }
        for a in &mut adjacency {
            a.sort_unstable();
        }
        ContactGraph {
            nodes: parts.len(),
            contacts,
            adjacency,
        }
    }
}

/// Centroid of the points of a regular grid over the two AABBs' intersection that lie inside
/// both shapes: exact for axis-aligned boxes (the overlap is that box), within the grid
/// spacing otherwise. None when the overlap is thinner than the grid.
fn overlap_centroid(a: &ObstacleShape, b: &ObstacleShape) -> Option<Vector3<f64>> {
    let ba = a.shape.compute_aabb(&a.pose);
    let bb = b.shape.compute_aabb(&b.pose);
    let lo = ba.mins.max(bb.mins);
    let hi = ba.maxs.min(bb.maxs);
    if (hi - lo).min_element() <= 0.0 {
        return None;
    }
    const N: usize = 12;
    let mut sum = Vector3::zeros();
    let mut n = 0usize;
    let step = (hi - lo) / N as f32;
    for i in 0..N {
        for j in 0..N {
            for k in 0..N {
                let p = lo + step * glam::Vec3::new(i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5);
                // a point on the boundary counts as inside
                if a.shape.distance_to_point(&a.pose, p, true) <= 1e-6
                    && b.shape.distance_to_point(&b.pose, p, true) <= 1e-6
                {
                    sum += to_na(p);
                    n += 1;
                }
            }
        }
    }
    (n > 0).then(|| sum / n as f64)
}

/// Area centroid of a contact patch given by its corner points (a face patch), the midpoint
/// of a segment (an edge contact), or the point itself.
fn patch_centroid(pts: &[Vector3<f64>]) -> Vector3<f64> {
    let mean = pts.iter().sum::<Vector3<f64>>() / pts.len() as f64;
    if pts.len() < 3 {
        return mean;
    }
    let plane = super::channel::Plane::fit(pts);
    let hull =
        super::channel::convex_hull(&pts.iter().map(|p| plane.project(p)).collect::<Vec<_>>());
    if hull.len() < 3 {
        return hull.iter().map(|q| plane.lift(q)).sum::<Vector3<f64>>() / hull.len().max(1) as f64;
    }
    let (area, c) = super::channel::area_centroid(&hull);
    if area < 1e-12 {
        return mean;
    }
    plane.lift(&c)
}

fn to_na(v: glam::Vec3) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// (contact point, signed distance) of two parts within `tol`, or None.
fn contact_of(
    a: &ObstacleShape,
    b: &ObstacleShape,
    tol: f32,
    manifolds: &mut Vec<ContactManifold<(), ()>>,
) -> Option<(Vector3<f64>, f64)> {
    let d = parry3d::query::distance(&a.pose, a.shape.as_ref(), &b.pose, b.shape.as_ref())
        .ok()?
        .distance;
    if d > tol {
        return None;
    }
    if d <= 0.0 {
        // overlapping (not just touching): the centre of the overlap volume
        if let Some(c) = overlap_centroid(a, b) {
            let depth =
                parry3d::query::contact(&a.pose, a.shape.as_ref(), &b.pose, b.shape.as_ref(), 0.0)
                    .ok()
                    .flatten()
                    .map(|c| c.dist as f64)
                    .unwrap_or(0.0);
            return Some((c, depth));
        }
    }
    let pos12 = a.pose.inv_mul(&b.pose);
    manifolds.clear();
    let mut ws = None;
    let got = DefaultQueryDispatcher.contact_manifolds(
        &pos12,
        a.shape.as_ref(),
        b.shape.as_ref(),
        tol,
        manifolds,
        &mut ws,
    );
    let mut pts: Vec<Vector3<f64>> = Vec::new();
    let mut depth = f64::INFINITY;
    if got.is_ok() {
        for m in manifolds.iter() {
            for p in &m.points {
                // world points on both surfaces; the contact is their midpoint
                let p1 = a.pose.transform_point(p.local_p1);
                let p2 = a.pose.transform_point(pos12.transform_point(p.local_p2));
                let mid = (to_na(p1) + to_na(p2)) * 0.5;
                depth = depth.min(p.dist as f64);
                // parry may repeat a point; keep each once
                if !pts.iter().any(|q| (q - mid).norm() < 1e-6) {
                    pts.push(mid);
                }
            }
        }
    }
    if !pts.is_empty() {
        return Some((patch_centroid(&pts), depth.min(d as f64)));
    }
    // no manifold (unsupported pair or only touching within tolerance): closest points
    let closest =
        parry3d::query::closest_points(&a.pose, a.shape.as_ref(), &b.pose, b.shape.as_ref(), tol);
    let point = match closest {
        Ok(parry3d::query::ClosestPoints::WithinMargin(p1, p2)) => {
            Some(((to_na(p1) + to_na(p2)) * 0.5, d as f64))
        }
        Ok(parry3d::query::ClosestPoints::Intersecting) => {
            parry3d::query::contact(&a.pose, a.shape.as_ref(), &b.pose, b.shape.as_ref(), tol)
                .ok()
                .flatten()
                .map(|c| ((to_na(c.point1) + to_na(c.point2)) * 0.5, c.dist as f64))
        }
        _ => None,
    };
    // the pair is within tolerance (the distance said so): it keeps its edge even when no
    // query above gives a point (e.g. two cylinders touching by a cap's rim), with the point
    // where each part's projection of the other's nearest point meets
    point.or_else(|| {
        let pb = b.pose.translation;
        let on_a = a.shape.project_point(&a.pose, pb, true).point;
        let on_b = b.shape.project_point(&b.pose, on_a, true).point;
        Some(((to_na(on_a) + to_na(on_b)) * 0.5, d as f64))
    })
}
