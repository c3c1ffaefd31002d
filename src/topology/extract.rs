//! ExtractChannels: turn candidate loops into channels, or reject each with a reason.
//! Loops are processed smallest first (node count, then polygon area), so a union of windows
//! meets the windows it contains after they were accepted.

use super::channel::{self, Channel, Plane};
use super::contact::ContactGraph;
use crate::collision::Checker;
use crate::geometry::Primitive;
use crate::math::Pose;
use crate::params::PlannerParams;
use nalgebra::{Vector2, Vector3};
use serde::Serialize;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LoopStatus {
    Channel,
    Degenerate,
    NonPlanar,
    Blocked,
    Composite,
    Duplicate,
}

impl LoopStatus {
    pub fn as_str(&self) -> &'static str {
        match self {
            LoopStatus::Channel => "channel",
            LoopStatus::Degenerate => "degenerate",
            LoopStatus::NonPlanar => "non_planar",
            LoopStatus::Blocked => "blocked",
            LoopStatus::Composite => "composite",
            LoopStatus::Duplicate => "duplicate",
        }
    }
}

#[derive(Clone, Debug)]
pub struct LoopRecord {
    /// Sub-obstacles in cycle order.
    pub segments: Vec<usize>,
    /// Contact points in cycle order.
    pub points: Vec<Vector3<f64>>,
    pub status: LoopStatus,
    /// Why it was rejected (or a short summary when accepted).
    pub reason: String,
    pub channel: Option<usize>,
}

/// Extent of a primitive at `pose` along the world direction `n`.
pub fn extent_along(prim: &Primitive, pose: &Pose, n: &Vector3<f64>) -> f64 {
    let nl = pose.rotation.inverse() * n;
    match prim {
        Primitive::Box { size } => {
            size[0] * nl.x.abs() + size[1] * nl.y.abs() + size[2] * nl.z.abs()
        }
        Primitive::Cylinder { radius, length } => {
            length * nl.z.abs() + 2.0 * radius * (1.0 - nl.z * nl.z).max(0.0).sqrt()
        }
        Primitive::Sphere { radius } => 2.0 * radius,
        Primitive::Capsule { radius, length } => length * nl.z.abs() + 2.0 * radius,
        Primitive::ConvexHull { points } => {
            let d: Vec<f64> = points
                .iter()
                .map(|p| p[0] * nl.x + p[1] * nl.y + p[2] * nl.z)
                .collect();
            d.iter().cloned().fold(f64::MIN, f64::max) - d.iter().cloned().fold(f64::MAX, f64::min)
        }
    }
}

/// The loop's polygon and plane before any filtering.
struct Candidate {
    cycle: Vec<usize>,
    points: Vec<Vector3<f64>>,
    plane: Plane,
    polygon: Vec<Vector2<f64>>,
    area: f64,
    center: Vector3<f64>,
}

fn candidate(cycle: Vec<usize>, g: &ContactGraph, start_point: &Vector3<f64>) -> Candidate {
    let n = cycle.len();
    let points: Vec<Vector3<f64>> = (0..n)
        .filter_map(|i| {
            g.contact_between(cycle[i], cycle[(i + 1) % n])
                .map(|c| c.point)
        })
        .collect();
    let mut plane = Plane::fit(&points);
    // the start side is negative
    if plane.distance(start_point) > 0.0 {
        plane.flip();
    }
    let proj: Vec<Vector2<f64>> = points.iter().map(|p| plane.project(p)).collect();
    let polygon = channel::convex_hull(&proj);
    let (area, c2) = if polygon.len() >= 3 {
        channel::area_centroid(&polygon)
    } else {
        (
            0.0,
            proj.iter().sum::<Vector2<f64>>() / proj.len().max(1) as f64,
        )
    };
    let center = plane.lift(&c2);
    Candidate {
        cycle,
        points,
        plane,
        polygon,
        area,
        center,
    }
}

/// Fraction of a grid of points in the polygon shrunk by `shrink` about its centre that lie
/// outside every sub-obstacle.
fn open_fraction(c: &Candidate, checker: &Checker, shrink: f64) -> f64 {
    let c2 = c.plane.project(&c.center);
    let poly: Vec<Vector2<f64>> = c.polygon.iter().map(|p| c2 + (p - c2) * shrink).collect();
    let (mut lo, mut hi) = (
        Vector2::repeat(f64::INFINITY),
        Vector2::repeat(f64::NEG_INFINITY),
    );
    for p in &poly {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let k = 9;
    let (mut inside, mut free) = (0usize, 0usize);
    for i in 0..k {
        for j in 0..k {
            let q = Vector2::new(
                lo.x + (hi.x - lo.x) * (i as f64 + 0.5) / k as f64,
                lo.y + (hi.y - lo.y) * (j as f64 + 0.5) / k as f64,
            );
            if !channel::contains(&poly, &q) {
                continue;
            }
            inside += 1;
            if checker.point_free(&c.plane.lift(&q)) {
                free += 1;
            }
        }
    }
    if inside == 0 {
        // a sliver: test its centre alone
        return if checker.point_free(&c.center) {
            1.0
        } else {
            0.0
        };
    }
    free as f64 / inside as f64
}

/// Classifies every cycle; returns the loop records and the accepted channels.
pub fn extract(
    cycles: Vec<Vec<usize>>,
    g: &ContactGraph,
    parts: &[(Primitive, Pose)],
    checker: &Checker,
    start_point: &Vector3<f64>,
    p: &PlannerParams,
) -> (Vec<LoopRecord>, Vec<Channel>) {
    let mut cands: Vec<Candidate> = cycles
        .into_iter()
        .map(|c| candidate(c, g, start_point))
        .collect();
    cands.sort_by(|a, b| {
        a.cycle
            .len()
            .cmp(&b.cycle.len())
            .then(
                a.area
                    .partial_cmp(&b.area)
                    .unwrap_or(std::cmp::Ordering::Equal),
            )
            .then(a.cycle.cmp(&b.cycle))
    });
    let mut loops = Vec::with_capacity(cands.len());
    let mut channels: Vec<Channel> = Vec::new();
    for c in cands {
        let diameter = channel::diameter(&c.polygon);
        let planarity = c
            .points
            .iter()
            .map(|q| c.plane.distance(q).abs())
            .fold(0.0, f64::max)
            / diameter.max(1e-12);
        let thickness = c
            .cycle
            .iter()
            .map(|&s| extent_along(&parts[s].0, &parts[s].1, &c.plane.normal))
            .sum::<f64>()
            / c.cycle.len() as f64;
        let (status, reason) = if c.polygon.len() < 3 || c.area < p.min_channel_area {
            (
                LoopStatus::Degenerate,
                format!(
                    "contact polygon area {:.3e} m^2 < min_channel_area {:.1e}",
                    c.area, p.min_channel_area
                ),
            )
        } else if planarity > p.planarity_tol {
            (
                LoopStatus::NonPlanar,
                format!(
                    "points leave the plane by {:.3} of the diameter > planarity_tol {}",
                    planarity, p.planarity_tol
                ),
            )
        } else {
            let open = open_fraction(&c, checker, 0.8);
            if open < p.min_open_fraction {
                (
                    LoopStatus::Blocked,
                    format!(
                        "only {:.0} % of the polygon is free < min_open_fraction {:.0} %",
                        open * 100.0,
                        p.min_open_fraction * 100.0
                    ),
                )
            } else if let Some(d) = channels.iter().find(|k| {
                // the same opening found through another loop: same plane, same centre and
                // same size (the size test keeps a union of three windows, centred on the
                // middle one, a composite rather than a duplicate)
                k.plane.normal.dot(&c.plane.normal).abs() >= 5f64.to_radians().cos()
                    && (k.center - c.center).norm() < 0.01
                    && (k.area - c.area).abs() <= 0.1 * k.area.max(c.area)
            }) {
                (
                    LoopStatus::Duplicate,
                    format!("same plane and centre as channel {}", d.id),
                )
            } else if let Some(k) = channels.iter().find(|k| {
                c.plane.distance(&k.center).abs() <= 0.5 * thickness + 1e-9
                    && channel::contains(&c.polygon, &c.plane.project(&k.center))
            }) {
                (
                    LoopStatus::Composite,
                    format!(
                        "contains the centre of channel {}: a union of smaller loops",
                        k.id
                    ),
                )
            } else {
                (LoopStatus::Channel, String::new())
            }
        };
        let mut rec = LoopRecord {
            segments: c.cycle.clone(),
            points: c.points.clone(),
            status,
            reason,
            channel: None,
        };
        if status == LoopStatus::Channel {
            let id = channels.len();
            let c2 = c.plane.project(&c.center);
            rec.channel = Some(id);
            rec.reason = format!("channel {id}");
            channels.push(Channel {
                id,
                loop_index: loops.len(),
                segments: c.cycle.clone(),
                inscribed_radius: channel::inscribed_radius(&c.polygon, &c2),
                plane: c.plane,
                polygon: c.polygon,
                center: c.center,
                area: c.area,
                thickness,
                diameter,
            });
        }
        loops.push(rec);
    }
    (loops, channels)
}
