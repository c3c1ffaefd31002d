//! The one event stream every stage reports through. The viewer (stepping the planner) and
//! the rerun recorder (recording everything) are two observers of the same events, so
//! neither needs hooks inside the algorithms. Stages emit plain data only (no GUI or
//! recording types).

use crate::topology::{LoopStatus, NodeId};
use serde::Serialize;

/// A channel's free aperture, in the world.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ApertureInfo {
    /// Outer boundary.
    pub polygon: Vec<[f64; 3]>,
    pub area: f64,
    /// Centre of the inscribed circle.
    pub center: [f64; 3],
    pub inscribed_radius: f64,
    pub thickness: f64,
}

/// Something a stage did that a user may want to see.
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum Event {
    /// A stage began ("contact_graph", "loops", ..., "keyframes", "connection", "search", ...).
    StageStarted { stage: String },
    /// A stage ended after `seconds`.
    StageFinished { stage: String, seconds: f64 },
    /// Free-form progress text.
    Message { text: String },

    // --- high level (topology) ---
    /// The sub-obstacles O_seg, as `obstacle/part` names (graph node order).
    Segments { names: Vec<String> },
    /// An edge of the contact graph with its contact point.
    Contact {
        a: String,
        b: String,
        point: [f64; 3],
    },
    /// A candidate loop and what became of it.
    Loop {
        index: usize,
        segments: Vec<String>,
        points: Vec<[f64; 3]>,
        status: LoopStatus,
        reason: String,
        channel: Option<usize>,
    },
    /// An accepted channel.
    Channel {
        id: usize,
        center: [f64; 3],
        normal: [f64; 3],
        polygon: Vec<[f64; 3]>,
        area: f64,
        inscribed_radius: f64,
        thickness: f64,
        /// The free opening the loop goes around (what the planner aims at).
        aperture: ApertureInfo,
    },
    /// A channel's node weight.
    ChannelWeight {
        id: usize,
        w_reach: f64,
        w_pass: f64,
        weight: f64,
    },
    /// A kept edge of the channel graph.
    GraphEdge {
        from: NodeId,
        to: NodeId,
        xi: f64,
        distance: f64,
        weight: f64,
    },
    /// A high-level path with its score, `rank` 0 being P*.
    Path {
        rank: usize,
        nodes: Vec<NodeId>,
        score: f64,
    },

    // --- low level ---
    /// The low level starts on a high-level path (`rank` 0 is P*, higher ranks are fallbacks).
    HighLevelPath { rank: usize, nodes: Vec<NodeId> },
    /// A keyframe of a channel (IK solution of a sampled channel pose, collision-free).
    Keyframe {
        channel: usize,
        index: usize,
        q: Vec<f64>,
    },
    /// A passage: the Cartesian push from keyframe `index` of a channel through the opening
    /// (joint states, entry first); `full` when the object got entirely through.
    Push {
        channel: usize,
        index: usize,
        points: Vec<Vec<f64>>,
        full: bool,
    },
    /// Select kept these keyframe indices of a channel.
    Selected { channel: usize, indices: Vec<usize> },
    /// A local RRT grown from a keyframe (a passage has two: at its entry and its exit):
    /// its nodes and parent links. `tree` numbers the channel's trees (what `Merge` names).
    LocalTree {
        channel: usize,
        keyframe: usize,
        tree: usize,
        nodes: Vec<Vec<f64>>,
        parents: Vec<Option<usize>>,
    },
    /// Two local trees (by `tree` number) of a channel connected and were merged.
    Merge { channel: usize, a: usize, b: usize },
    /// A keyframe's priority (node count of its merged tree).
    Priority {
        channel: usize,
        keyframe: usize,
        score: usize,
    },
    /// One BiRRT segment attempt between two keyframes (`start`, `goal` or `c<channel>k<index>`).
    Segment {
        from: String,
        to: String,
        budget: String,
        success: bool,
        iterations: u64,
    },
    /// The raw path found, before smoothing.
    RawPath { points: Vec<Vec<f64>> },

    // --- automatic segmentation
    /// A proposed part of a scanned obstacle, with its fit error (m) over the scan.
    SegmentPart {
        obstacle: String,
        part: String,
        shape: String,
        rms: f64,
        max: f64,
    },
}

/// Receives events. Implementations may block (a stepping viewer does), which pauses the
/// emitting stage: that is how "step the planner" works.
pub trait Observer {
    fn event(&mut self, event: &Event);
}

/// Discards everything.
#[derive(Default)]
pub struct NullObserver;

impl Observer for NullObserver {
    fn event(&mut self, _: &Event) {}
}

/// Keeps every event, for tests and for writing a recording after the fact.
#[derive(Default)]
pub struct Collector {
    pub events: Vec<Event>,
}

impl Observer for Collector {
    fn event(&mut self, event: &Event) {
        self.events.push(event.clone());
    }
}

/// Forwards every event to several observers (e.g. a progress bar and a recorder).
pub struct Fanout<'a>(pub Vec<&'a mut dyn Observer>);

impl Observer for Fanout<'_> {
    fn event(&mut self, event: &Event) {
        for o in self.0.iter_mut() {
            o.event(event);
        }
    }
}

/// Times a stage and emits its start and end.
pub fn stage<T>(obs: &mut dyn Observer, name: &str, f: impl FnOnce(&mut dyn Observer) -> T) -> T {
    obs.event(&Event::StageStarted { stage: name.into() });
    let t = std::time::Instant::now();
    let out = f(obs);
    obs.event(&Event::StageFinished {
        stage: name.into(),
        seconds: t.elapsed().as_secs_f64(),
    });
    out
}
