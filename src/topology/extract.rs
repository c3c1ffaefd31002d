//! ExtractChannels: turn candidate loops into channels, or reject each with a reason.
//! Loops are processed smallest first (node count, then polygon area), so a union of windows
//! meets the windows it contains after they were accepted.
//!
//! The paper's contact polygon gives the loop's plane; whether the loop is a passage is
//! decided by its free aperture (`aperture.rs`): a loop whose parts enclose no hole in that
//! plane is a multi-contact artifact, one whose hole other parts fill, or that no circle of
//! the object's smallest half-width fits, is blocked.

use super::aperture::{self, NoAperture};
use super::channel::{self, Channel, Plane};
use super::contact::ContactGraph;
use super::nerve::Nerve;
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
    /// The parts' cuts with the loop plane enclose no hole (e.g. three parts with a common
    /// point): the paper's multi-contact artifact.
    Artifact,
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
            LoopStatus::Artifact => "artifact",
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

/// Classifies every cycle; returns the loop records and the accepted channels.
#[allow(clippy::too_many_arguments)]
pub fn extract(
    cycles: Vec<Vec<usize>>,
    g: &ContactGraph,
    nerve: &Nerve,
    parts: &[(Primitive, Pose)],
    start_point: &Vector3<f64>,
    object_half_width: f64,
    p: &PlannerParams,
    budget: &crate::planning::Budget,
) -> (Vec<LoopRecord>, Vec<Channel>, bool) {
    let radii: Vec<f64> = parts
        .iter()
        .map(|(prim, _)| prim.bounding_radius())
        .collect();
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
    let mut cut_short = false;
    for c in cands {
        // each candidate costs an aperture (plane cuts, unions, differences): the time limit
        // is checked between them, and what is left is reported as cut short
        if budget.expired() {
            cut_short = true;
            break;
        }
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
        let mut opening = None;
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
            let c2 = c.plane.project(&c.center);
            let cut = |s: usize| aperture::section(&parts[s].0, &parts[s].1, &c.plane);
            let cuts: Vec<_> = c.cycle.iter().filter_map(|&s| cut(s)).collect();
            // other parts whose bounding ball reaches the plane
            let others: Vec<_> = (0..parts.len())
                .filter(|s| !c.cycle.contains(s))
                .filter(|&s| c.plane.distance(&parts[s].1.translation.vector).abs() < radii[s])
                .filter_map(cut)
                .collect();
            match aperture::find(
                &cuts,
                &others,
                p.contact_tolerance,
                &c2,
                &c.plane,
                thickness,
            ) {
                Err(NoAperture::NoHole) => (
                    LoopStatus::Artifact,
                    "the parts' cuts with the loop plane enclose no hole (parts that share a \
                     common point bound no opening)"
                        .to_string(),
                ),
                Err(NoAperture::Filled) => (
                    LoopStatus::Blocked,
                    "other parts fill the hole the loop goes around".to_string(),
                ),
                Ok(o) if o.aperture.inscribed_radius < object_half_width => (
                    LoopStatus::Blocked,
                    format!(
                        "the widest free circle of the opening has radius {:.4} m < the object's \
                         smallest half-width {:.4} m",
                        o.aperture.inscribed_radius, object_half_width
                    ),
                ),
                // a free pocket in the plane, but the three parts meet at one corner (e.g. a
                // shelf's board, side and back)
                Ok(_) if nerve.fills(&c.cycle) => (
                    LoopStatus::Artifact,
                    "its three parts share a common point (a corner): a filled triangle of the \
                     parts' nerve, which goes around no hole"
                        .to_string(),
                ),
                Ok(o) => {
                    let ap = &o.aperture;
                    // an accepted opening inside this loop's hole (in its plane and band)
                    let inside = channels.iter().find(|k| {
                        c.plane.distance(&k.aperture.center).abs() <= 0.5 * thickness + 1e-9
                            && aperture::inside_ring(&o.hole, &c.plane.project(&k.aperture.center))
                    });
                    let composite = |k: &Channel| {
                        (
                            LoopStatus::Composite,
                            format!(
                                "its hole contains the opening of channel {}: a union of smaller \
                                 loops",
                                k.id
                            ),
                        )
                    };
                    if let (true, Some(k)) = (o.pieces > 1, inside) {
                        // other parts split the hole, and an accepted opening is one piece
                        composite(k)
                    } else if let Some(d) = channels.iter().find(|k| {
                        // the same opening found through another loop: same plane, same centre
                        // and same size (the size test keeps a union of three windows, centred
                        // on the middle one, a composite rather than a duplicate)
                        k.plane.normal.dot(&c.plane.normal).abs() >= 5f64.to_radians().cos()
                            && (k.aperture.center - ap.center).norm() < 0.01
                            && (k.aperture.area - ap.area).abs()
                                <= 0.1 * k.aperture.area.max(ap.area)
                    }) {
                        (
                            LoopStatus::Duplicate,
                            format!("same plane and opening as channel {}", d.id),
                        )
                    } else if let Some(k) = inside {
                        composite(k)
                    } else {
                        opening = Some(o);
                        (LoopStatus::Channel, String::new())
                    }
                }
            }
        };
        let mut rec = LoopRecord {
            segments: c.cycle.clone(),
            points: c.points.clone(),
            status,
            reason,
            channel: None,
        };
        if let Some(o) = opening {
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
                aperture: o.aperture,
                pieces: o.pieces,
            });
        }
        loops.push(rec);
    }
    (loops, channels, cut_short)
}
