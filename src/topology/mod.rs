//! High-level planning (paper Sec. III, Algorithm 1): the contact graph of the segmented
//! obstacles, its loops, the channels they bound, node and edge weights, the channel graph
//! and the scored BFS paths. Every stage reports through the observer.

pub mod aperture;
pub mod channel;
pub mod contact;
pub mod extract;
pub mod graph;
pub mod loops;
pub mod nerve;
pub mod sampling;
pub mod weights;

pub use channel::Channel;
pub use contact::ContactGraph;
pub use extract::{LoopRecord, LoopStatus};
pub use graph::{ChannelGraph, GraphEdge, GraphNode, NodeId, ScoredPath};

use crate::collision::Checker;
use crate::events::{stage, Event, Observer};
use crate::params::PlannerParams;
use crate::planning::Budget;
use crate::scene::Scene;
use nalgebra::Vector3;
use rand::SeedableRng;
use serde_json::{json, Value};

/// Everything the high level found.
#[derive(Clone, Debug)]
pub struct Topology {
    pub segment_names: Vec<String>,
    pub contacts: ContactGraph,
    pub loops: Vec<LoopRecord>,
    /// The loop enumeration hit `loop_steps` somewhere (some long loops may be missing).
    pub loops_truncated: bool,
    pub channels: Vec<Channel>,
    pub w_reach: Vec<f64>,
    pub w_pass: Vec<f64>,
    /// w_v = alpha w_reach + beta w_pass.
    pub weights: Vec<f64>,
    pub graph: ChannelGraph,
    /// Ranked best first; `paths[0]` is P*.
    pub paths: Vec<ScoredPath>,
    /// The BFS hit `max_paths` (longer paths may be missing).
    pub paths_truncated: bool,
    /// Seconds per stage.
    pub timings: Vec<(String, f64)>,
    /// The stage in which the time limit ran out ([`analyze_within`]); that stage's result
    /// is partial and the later ones did not run (no weights beyond it, no edges, no paths).
    pub out_of_time: Option<&'static str>,
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// The object's centre at configuration q (the start and goal node positions).
pub fn object_center(scene: &Scene, q: &[f64]) -> Vector3<f64> {
    scene.object_pose(q).translation.vector
}

/// Pose-sampling settings for a scene.
pub fn pose_sampling(scene: &Scene, p: &PlannerParams) -> sampling::PoseSampling {
    sampling::PoseSampling {
        tilt: p.pose_tilt,
        object_length: scene.object.length,
        attempts_per_pose: 20,
    }
}

/// Runs Algorithm 1 on `scene` with parameters `p`: one function per stage of the paper,
/// each timed once (`Topology::timings`) and reported through the observer.
pub fn analyze(
    scene: &Scene,
    checker: &Checker,
    p: &PlannerParams,
    seed: u64,
    obs: &mut dyn Observer,
) -> Topology {
    analyze_within(scene, checker, p, seed, &Budget::unlimited(), obs)
}

/// [`analyze`] within a time limit, so that the high level counts against a planning run's
/// limit like every other stage: the budget is checked between stages and inside the ones
/// whose cost grows with the scene (one aperture per loop, IK samples per channel, edge
/// samples per pair). Where it runs out, [`Topology::out_of_time`] names the stage.
pub fn analyze_within(
    scene: &Scene,
    checker: &Checker,
    p: &PlannerParams,
    seed: u64,
    budget: &Budget,
    obs: &mut dyn Observer,
) -> Topology {
    let mut timings = Vec::new();
    let mut out_of_time: Option<&'static str> = None;
    // marks `name` as where the time ran out when it has (and no earlier stage did)
    let mut late = |name: &'static str, cut_short: bool| {
        if out_of_time.is_none() && (cut_short || budget.expired()) {
            out_of_time = Some(name);
        }
        out_of_time.is_some()
    };
    let names: Vec<String> = scene.parts.iter().map(|p| p.name.clone()).collect();
    obs.event(&Event::Segments {
        names: names.clone(),
    });
    let contacts = timed(&mut timings, "contact_graph", || {
        stage(obs, "contact_graph", |obs| {
            contact_graph(checker, p, &names, obs)
        })
    });
    let start_c = object_center(scene, &scene.start);
    let goal_c = object_center(scene, &scene.goal);
    let (loops, channels, truncated) = if late("loops", false) {
        (Vec::new(), Vec::new(), false)
    } else {
        let (loops, channels, truncated, cut) = timed(&mut timings, "loops_and_channels", || {
            stage(obs, "loops", |obs| {
                loops_and_channels(scene, checker, p, &contacts, &names, &start_c, budget, obs)
            })
        });
        late("loops", cut);
        (loops, channels, truncated)
    };
    let (w_reach, w_pass, node_w) = if late("node_weights", false) {
        let zeros = vec![0.0; channels.len()];
        (zeros.clone(), zeros.clone(), zeros)
    } else {
        let (w, cut) = timed(&mut timings, "node_weights", || {
            stage(obs, "node_weights", |obs| {
                node_weights(scene, checker, p, &channels, seed, budget, obs)
            })
        });
        late("node_weights", cut);
        w
    };
    let stop_graph = late("channel_graph", false);
    // past the limit the graph gets its nodes only: no edge is sampled
    let graph_budget = if stop_graph {
        Budget::seconds(0.0)
    } else {
        *budget
    };
    let (graph, cut) = timed(&mut timings, "channel_graph", || {
        stage(obs, "channel_graph", |obs| {
            channel_graph(
                scene,
                checker,
                p,
                &channels,
                &node_w,
                (start_c, goal_c),
                seed,
                &graph_budget,
                obs,
            )
        })
    });
    late("channel_graph", cut && !stop_graph);
    let (paths, paths_truncated) = if late("paths", false) {
        (Vec::new(), false)
    } else {
        timed(&mut timings, "paths", || {
            stage(obs, "paths", |obs| ranked_paths(&graph, p, obs))
        })
    };
    Topology {
        segment_names: names,
        contacts,
        loops,
        loops_truncated: truncated,
        channels,
        w_reach,
        w_pass,
        weights: node_w,
        graph,
        paths,
        paths_truncated,
        timings,
        out_of_time,
    }
}

/// Runs `f` and records its wall time under `name`.
fn timed<T>(timings: &mut Vec<(String, f64)>, name: &str, f: impl FnOnce() -> T) -> T {
    let t = std::time::Instant::now();
    let out = f();
    timings.push((name.to_string(), t.elapsed().as_secs_f64()));
    out
}

/// Stage 1: the contact graph G_Oseg of the scene's parts.
fn contact_graph(
    checker: &Checker,
    p: &PlannerParams,
    names: &[String],
    obs: &mut dyn Observer,
) -> ContactGraph {
    let g = ContactGraph::build(
        &checker.model.obstacles,
        &checker.model.bvh,
        p.contact_tolerance,
    );
    for c in &g.contacts {
        obs.event(&Event::Contact {
            a: names[c.a].clone(),
            b: names[c.b].clone(),
            point: arr(&c.point),
        });
    }
    g
}

/// Stages 2 and 3: the loops (chordless cycles) and ExtractChannels, with each channel's
/// aperture. Returns the loop records, the channels and whether the loop search was cut.
#[allow(clippy::too_many_arguments)]
fn loops_and_channels(
    scene: &Scene,
    checker: &Checker,
    p: &PlannerParams,
    contacts: &ContactGraph,
    names: &[String],
    start_c: &Vector3<f64>,
    budget: &Budget,
    obs: &mut dyn Observer,
) -> (Vec<LoopRecord>, Vec<Channel>, bool, bool) {
    let (cycles, truncated) = loops::chordless_cycles(
        contacts,
        loops::LoopSearch {
            max_len: p.max_loop_len,
            steps_per_node: p.loop_steps,
        },
    );
    let parts: Vec<_> = scene
        .parts
        .iter()
        .map(|p| (p.primitive.clone(), p.pose))
        .collect();
    let nerve = nerve::Nerve::build(contacts, &checker.model.obstacles, p.contact_tolerance);
    let (loops, channels, cut) = extract::extract(
        cycles,
        contacts,
        &nerve,
        &parts,
        start_c,
        scene.object.min_half_width(),
        p,
        budget,
    );
    for (i, l) in loops.iter().enumerate() {
        obs.event(&Event::Loop {
            index: i,
            segments: l.segments.iter().map(|&s| names[s].clone()).collect(),
            points: l.points.iter().map(arr).collect(),
            status: l.status,
            reason: l.reason.clone(),
            channel: l.channel,
        });
    }
    for c in &channels {
        obs.event(&Event::Channel {
            id: c.id,
            center: arr(&c.center),
            normal: arr(&c.plane.normal),
            polygon: c.polygon_world().iter().map(arr).collect(),
            area: c.area,
            inscribed_radius: c.inscribed_radius,
            thickness: c.thickness,
            aperture: c.aperture_info(),
        });
    }
    (loops, channels, truncated, cut)
}

/// w_reach, w_pass and w_v per channel.
type NodeWeights = (Vec<f64>, Vec<f64>, Vec<f64>);

/// Stage 4: node weights w_v = alpha w_reach + beta w_pass. Returns (w_reach, w_pass, w_v).
fn node_weights(
    scene: &Scene,
    checker: &Checker,
    p: &PlannerParams,
    channels: &[Channel],
    seed: u64,
    budget: &Budget,
    obs: &mut dyn Observer,
) -> (NodeWeights, bool) {
    let sampling = pose_sampling(scene, p);
    let min_hw = scene.object.min_half_width();
    let cross = weights::object_cross_section(scene);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let (mut wr, mut wp, mut wv) = (Vec::new(), Vec::new(), Vec::new());
    let mut cut = false;
    for c in channels {
        // w_reach costs IK per sample; past the limit the rest get weight 0
        if cut || budget.expired() {
            cut = true;
            wr.push(0.0);
            wp.push(0.0);
            wv.push(0.0);
            continue;
        }
        let r = weights::w_reach(
            scene,
            checker,
            c,
            &sampling,
            p.reach_samples,
            budget,
            &mut rng,
        );
        let s = weights::w_pass(c, min_hw, cross);
        let w = p.alpha * r + p.beta * s;
        obs.event(&Event::ChannelWeight {
            id: c.id,
            w_reach: r,
            w_pass: s,
            weight: w,
        });
        wr.push(r);
        wp.push(s);
        wv.push(w);
        cut |= budget.expired();
    }
    ((wr, wp, wv), cut)
}

/// Stage 5: the channel graph: start, the channels and goal, with the edges whose weight
/// w_e = xi / d passes epsilon.
#[allow(clippy::too_many_arguments)]
fn channel_graph(
    scene: &Scene,
    checker: &Checker,
    p: &PlannerParams,
    channels: &[Channel],
    node_w: &[f64],
    (start_c, goal_c): (Vector3<f64>, Vector3<f64>),
    seed: u64,
    budget: &Budget,
    obs: &mut dyn Observer,
) -> (ChannelGraph, bool) {
    let min_hw = scene.object.min_half_width();
    let mut nodes = vec![graph::GraphNode {
        id: NodeId::Start,
        weight: 1.0,
        center: start_c,
    }];
    nodes.extend(channels.iter().map(|c| graph::GraphNode {
        id: NodeId::Channel(c.id),
        weight: node_w[c.id],
        // the graph's distances run between openings, not contact-polygon centres
        center: c.aperture.center,
    }));
    nodes.push(graph::GraphNode {
        id: NodeId::Goal,
        weight: 1.0,
        center: goal_c,
    });
    let endpoint = |id: NodeId| match id {
        NodeId::Start => weights::Endpoint::Point(start_c),
        NodeId::Goal => weights::Endpoint::Point(goal_c),
        NodeId::Channel(i) => weights::Endpoint::Channel(&channels[i]),
    };
    let mut edges = Vec::new();
    let mut cut = false;
    'pairs: for i in 0..nodes.len() {
        for j in i + 1..nodes.len() {
            // each pair costs edge samples (IK and collision checks)
            if budget.expired() {
                cut = true;
                break 'pairs;
            }
            let (a, b) = (nodes[i].id, nodes[j].id);
            let d = (nodes[i].center - nodes[j].center).norm().max(1e-9);
            // xi <= 1, so w_e <= 1 / d: far pairs cannot pass epsilon and are not sampled
            if 1.0 / d <= p.epsilon {
                continue;
            }
            // one stream per pair: results do not depend on which pairs were skipped
            let mut rng = rand_pcg::Pcg64::new(
                seed as u128 ^ 0x9e37_79b9_7f4a_7c15_f39c_c060_5ced_c834,
                ((i as u128) << 64) | j as u128 | 1,
            );
            let Some(xi) = weights::xi(
                checker,
                &endpoint(a),
                &endpoint(b),
                min_hw,
                p.edge_samples,
                p.epsilon * d,
                budget,
                &mut rng,
            ) else {
                continue;
            };
            let w = xi / d;
            if w > p.epsilon {
                let e = GraphEdge {
                    from: a,
                    to: b,
                    xi,
                    distance: d,
                    weight: w,
                };
                obs.event(&Event::GraphEdge {
                    from: a,
                    to: b,
                    xi,
                    distance: d,
                    weight: w,
                });
                edges.push(e);
            }
        }
    }
    // an xi cut short by the budget dropped its edge
    cut |= budget.expired();
    (ChannelGraph { nodes, edges }, cut)
}

/// Stage 6: the BFS paths from start to goal, ranked by the paper's score (P* first).
fn ranked_paths(
    graph: &ChannelGraph,
    p: &PlannerParams,
    obs: &mut dyn Observer,
) -> (Vec<ScoredPath>, bool) {
    let (paths, truncated) = graph.ranked_paths(p.l_max, p.gamma, p.max_paths);
    for (rank, sp) in paths.iter().enumerate() {
        obs.event(&Event::Path {
            rank,
            nodes: sp.nodes.clone(),
            score: sp.score,
        });
    }
    (paths, truncated)
}

impl Topology {
    /// P*, the best-scoring path.
    pub fn best_path(&self) -> Option<&ScoredPath> {
        self.paths.first()
    }

    /// The machine-readable summary printed by `tapom topology --json`.
    pub fn to_json(&self) -> Value {
        let name = |i: usize| self.segment_names[i].clone();
        json!({
            "segments": self.segment_names.len(),
            "contacts": self.contacts.contacts.iter().map(|c| json!({"a": name(c.a), "b": name(c.b), "point": arr(&c.point)})).collect::<Vec<_>>(),
            "loops": self.loops.iter().map(|l| {
                let mut v = json!({"segments": l.segments.iter().map(|&s| name(s)).collect::<Vec<_>>(), "status": l.status.as_str()});
                if let Some(c) = l.channel { v["channel"] = json!(c); } else { v["reason"] = json!(l.reason); }
                v
            }).collect::<Vec<_>>(),
            "loops_truncated": self.loops_truncated,
            "out_of_time": self.out_of_time,
            "channels": self.channels.iter().map(|c| json!({
                "id": c.id, "center": arr(&c.center), "normal": arr(&c.plane.normal), "area": c.area,
                "inscribed_radius": c.inscribed_radius, "thickness": c.thickness,
                "w_reach": self.w_reach[c.id], "w_pass": self.w_pass[c.id], "weight": self.weights[c.id],
                "segments": c.segments.iter().map(|&s| name(s)).collect::<Vec<_>>(),
                "polygon": c.polygon_world().iter().map(arr).collect::<Vec<_>>(),
                "aperture": c.aperture_info(),
                "pieces": c.pieces,
            })).collect::<Vec<_>>(),
            "edges": self.graph.edges,
            "paths": self.paths,
            "paths_truncated": self.paths_truncated,
            "best_path": self.best_path().map(|p| json!(p.nodes)).unwrap_or(Value::Null),
            "timings": self.timings.iter().map(|(k, v)| json!({"stage": k, "seconds": v})).collect::<Vec<_>>(),
        })
    }
}
