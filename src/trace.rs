//! Everything a run has reported so far, kept in the order it arrived: the viewer's model of
//! "where the planner is". It is an [`Observer`], so the stepping viewer, `tapom render` and
//! the live topology recompute all fill it from the same event stream the recorder reads.

use crate::events::{Event, Observer};
use crate::topology::{LoopStatus, NodeId};
use std::collections::HashMap;

#[derive(Clone, Debug)]
pub struct TraceLoop {
    pub segments: Vec<String>,
    pub points: Vec<[f64; 3]>,
    pub status: LoopStatus,
    pub reason: String,
    pub channel: Option<usize>,
}

#[derive(Clone, Debug, Default)]
pub struct TraceChannel {
    pub id: usize,
    pub center: [f64; 3],
    pub normal: [f64; 3],
    pub polygon: Vec<[f64; 3]>,
    pub area: f64,
    pub inscribed_radius: f64,
    pub thickness: f64,
    pub aperture: crate::events::ApertureInfo,
    pub w_reach: Option<f64>,
    pub w_pass: Option<f64>,
    pub weight: Option<f64>,
}

#[derive(Clone, Debug)]
pub struct TraceTree {
    pub channel: usize,
    /// Index among the channel's *selected* keyframes (as the LocalTree event numbers them).
    pub keyframe: usize,
    /// The channel's tree number (a passage has two trees: entry and exit).
    pub tree: usize,
    pub nodes: Vec<Vec<f64>>,
    pub parents: Vec<Option<usize>>,
}

#[derive(Clone, Debug)]
pub struct TraceSegment {
    pub from: String,
    pub to: String,
    pub budget: String,
    pub success: bool,
    pub iterations: u64,
}

#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// Events seen.
    pub count: usize,
    /// One line per event, for the event log.
    pub log: Vec<String>,
    /// Stages in order with their duration once finished.
    pub stages: Vec<(String, Option<f64>)>,
    pub segment_names: Vec<String>,
    pub contacts: Vec<(String, String, [f64; 3])>,
    pub loops: Vec<TraceLoop>,
    /// Passages' pushes: (channel, keyframe, joint states).
    pub pushes: Vec<(usize, usize, Vec<Vec<f64>>)>,
    pub channels: Vec<TraceChannel>,
    pub graph_edges: Vec<(NodeId, NodeId, f64)>,
    /// Ranked high-level paths with their scores; `paths[0]` is P*.
    pub paths: Vec<(Vec<NodeId>, f64)>,
    /// The path the low level works on (rank, nodes).
    pub high_level: Option<(usize, Vec<NodeId>)>,
    /// Sampled keyframes: (channel, index, q).
    pub keyframes: Vec<(usize, usize, Vec<f64>)>,
    /// Select's choice per channel (indices into that channel's sampled keyframes).
    pub selected: HashMap<usize, Vec<usize>>,
    pub trees: Vec<TraceTree>,
    pub merges: Vec<(usize, usize, usize)>,
    pub priorities: Vec<(usize, usize, usize)>,
    pub segments: Vec<TraceSegment>,
    pub raw_path: Option<Vec<Vec<f64>>>,
    pub last: Option<Event>,
}

impl Trace {
    /// The stage running now (started, not finished).
    pub fn current_stage(&self) -> Option<&str> {
        self.stages
            .iter()
            .rev()
            .find(|(_, t)| t.is_none())
            .map(|(s, _)| s.as_str())
    }

    pub fn channel(&self, id: usize) -> Option<&TraceChannel> {
        self.channels.iter().find(|c| c.id == id)
    }

    /// The sampled keyframe behind a tree's (channel, selected index).
    pub fn selected_keyframe(&self, channel: usize, selected: usize) -> Option<&[f64]> {
        let index = *self.selected.get(&channel)?.get(selected)?;
        self.keyframes
            .iter()
            .find(|(c, i, _)| *c == channel && *i == index)
            .map(|(_, _, q)| q.as_slice())
    }
}

fn fmt_nodes(nodes: &[NodeId]) -> String {
    nodes
        .iter()
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join(" -> ")
}

/// One line that says what an event was.
pub fn describe(e: &Event) -> String {
    match e {
        Event::StageStarted { stage } => format!("stage {stage} started"),
        Event::StageFinished { stage, seconds } => {
            format!("stage {stage} finished in {seconds:.3} s")
        }
        Event::Message { text } => text.clone(),
        Event::Segments { names } => format!("{} sub-obstacles", names.len()),
        Event::Contact { a, b, .. } => format!("contact {a} - {b}"),
        Event::Loop {
            index,
            status,
            reason,
            ..
        } => {
            if reason.is_empty() {
                format!("loop {index}: {}", status.as_str())
            } else {
                format!("loop {index}: {} ({reason})", status.as_str())
            }
        }
        Event::Channel {
            id,
            area,
            inscribed_radius,
            ..
        } => format!("channel {id}: area {area:.4} m^2, inscribed radius {inscribed_radius:.3} m"),
        Event::ChannelWeight { id, weight, .. } => format!("channel {id}: weight {weight:.3}"),
        Event::GraphEdge {
            from, to, weight, ..
        } => {
            format!("graph edge {from} - {to} (weight {weight:.3})")
        }
        Event::Path { rank, nodes, score } => {
            format!("path #{rank}: {} (score {score:.3})", fmt_nodes(nodes))
        }
        Event::HighLevelPath { rank, nodes } => {
            format!("low level on path #{rank}: {}", fmt_nodes(nodes))
        }
        Event::Keyframe { channel, index, .. } => format!("keyframe {index} in channel {channel}"),
        Event::Push {
            channel,
            index,
            points,
            full,
        } => format!(
            "push from keyframe {index} through channel {channel}: {} states{}",
            points.len(),
            if *full { ", all the way" } else { "" }
        ),
        Event::Selected { channel, indices } => {
            format!(
                "select kept {} keyframes of channel {channel}",
                indices.len()
            )
        }
        Event::LocalTree {
            channel,
            keyframe,
            nodes,
            ..
        } => format!(
            "local tree of keyframe {keyframe} (channel {channel}): {} nodes",
            nodes.len()
        ),
        Event::Merge { channel, a, b } => format!("channel {channel}: trees {a} and {b} merged"),
        Event::Priority {
            channel,
            keyframe,
            score,
        } => format!("channel {channel}: keyframe {keyframe} priority {score}"),
        Event::Segment {
            from,
            to,
            budget,
            success,
            iterations,
        } => format!(
            "segment {from} -> {to} {} after {iterations} iterations (budget {budget})",
            if *success { "connected" } else { "failed" }
        ),
        Event::RawPath { points } => format!("raw path with {} waypoints", points.len()),
        Event::SegmentPart {
            obstacle,
            part,
            shape,
            rms,
            max,
        } => format!(
            "{obstacle}/{part}: {shape}, fit rms {:.1} mm, max {:.1} mm",
            rms * 1e3,
            max * 1e3
        ),
    }
}

impl Observer for Trace {
    fn event(&mut self, e: &Event) {
        self.count += 1;
        self.log.push(describe(e));
        match e {
            Event::StageStarted { stage } => self.stages.push((stage.clone(), None)),
            Event::StageFinished { stage, seconds } => {
                if let Some(s) = self
                    .stages
                    .iter_mut()
                    .rev()
                    .find(|(s, t)| s == stage && t.is_none())
                {
                    s.1 = Some(*seconds);
                }
            }
            Event::Message { .. } => {}
            Event::Segments { names } => self.segment_names = names.clone(),
            Event::Contact { a, b, point } => self.contacts.push((a.clone(), b.clone(), *point)),
            Event::Loop {
                segments,
                points,
                status,
                reason,
                channel,
                ..
            } => self.loops.push(TraceLoop {
                segments: segments.clone(),
                points: points.clone(),
                status: *status,
                reason: reason.clone(),
                channel: *channel,
            }),
            Event::Channel {
                id,
                center,
                normal,
                polygon,
                area,
                inscribed_radius,
                thickness,
                aperture,
            } => self.channels.push(TraceChannel {
                id: *id,
                center: *center,
                normal: *normal,
                polygon: polygon.clone(),
                area: *area,
                inscribed_radius: *inscribed_radius,
                thickness: *thickness,
                aperture: aperture.clone(),
                ..Default::default()
            }),
            Event::ChannelWeight {
                id,
                w_reach,
                w_pass,
                weight,
            } => {
                if let Some(c) = self.channels.iter_mut().find(|c| c.id == *id) {
                    c.w_reach = Some(*w_reach);
                    c.w_pass = Some(*w_pass);
                    c.weight = Some(*weight);
                }
            }
            Event::GraphEdge {
                from, to, weight, ..
            } => self.graph_edges.push((*from, *to, *weight)),
            Event::Path { nodes, score, .. } => self.paths.push((nodes.clone(), *score)),
            Event::HighLevelPath { rank, nodes } => self.high_level = Some((*rank, nodes.clone())),
            Event::Keyframe { channel, index, q } => {
                self.keyframes.push((*channel, *index, q.clone()))
            }
            Event::Push {
                channel,
                index,
                points,
                ..
            } => self.pushes.push((*channel, *index, points.clone())),
            Event::Selected { channel, indices } => {
                self.selected.insert(*channel, indices.clone());
            }
            Event::LocalTree {
                channel,
                keyframe,
                tree,
                nodes,
                parents,
            } => {
                // a tree is re-reported as it grows: keep the newest
                self.trees
                    .retain(|t| !(t.channel == *channel && t.tree == *tree));
                self.trees.push(TraceTree {
                    channel: *channel,
                    keyframe: *keyframe,
                    tree: *tree,
                    nodes: nodes.clone(),
                    parents: parents.clone(),
                });
            }
            Event::Merge { channel, a, b } => self.merges.push((*channel, *a, *b)),
            Event::Priority {
                channel,
                keyframe,
                score,
            } => self.priorities.push((*channel, *keyframe, *score)),
            Event::Segment {
                from,
                to,
                budget,
                success,
                iterations,
            } => self.segments.push(TraceSegment {
                from: from.clone(),
                to: to.clone(),
                budget: budget.clone(),
                success: *success,
                iterations: *iterations,
            }),
            Event::RawPath { points } => self.raw_path = Some(points.clone()),
            Event::SegmentPart { .. } => {}
        }
        self.last = Some(e.clone());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_topology_run_fills_the_trace() {
        let scene =
            crate::Scene::load(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/window.toml")).unwrap();
        let checker = scene.checker();
        let mut t = Trace::default();
        let topo = crate::topology::analyze(&scene, &checker, &scene.params, 0, &mut t);
        assert_eq!(t.channels.len(), topo.channels.len());
        assert_eq!(t.channels.len(), 1);
        let c = &t.channels[0];
        assert!((c.area - topo.channels[0].area).abs() < 1e-12);
        assert_eq!(c.weight, Some(topo.weights[0]));
        assert_eq!(t.contacts.len(), topo.contacts.contacts.len());
        assert_eq!(t.loops.len(), topo.loops.len());
        assert_eq!(t.paths.len(), topo.paths.len());
        assert_eq!(t.segment_names.len(), 4);
        assert!(t.current_stage().is_none());
        assert_eq!(t.log.len(), t.count);
    }
}
