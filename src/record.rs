//! The rerun recorder (feature `rerun`): an [`Observer`] that turns the planner's events into a
//! `.rrd` recording. No planner code knows about rerun; this module is the only place that
//! does, and it only reads events, the scene and the final trajectory.
//!
//! Entity paths (stable, so scripts and CI can check them):
//! - `scene/obstacles/<obstacle>/{boxes,cylinders,spheres}`, `scene/robot_start`, `scene/robot_goal`
//! - `topology/contacts/<n>`, `topology/contact_graph/<n>`, `topology/loops/<i>`,
//!   `topology/channels/<id>` (+ `/normal`, `/weight`), `topology/channel_graph/<a>-<b>` (3-D),
//!   `topology/graph` (graph nodes and edges, P* in red), `topology/paths`, `topology/best_path`
//! - on the `step` timeline: `low_level/keyframes/c<ch>/k<i>`, `low_level/trees/c<ch>/k<k>`,
//!   `low_level/merges/c<ch>/<a>-<b>`, `low_level/priorities`, `low_level/segments`
//! - on the `trajectory_time` timeline: `trajectory/robot`, `trajectory/clearance`,
//!   `trajectory/joints/<joint>`
//!
//! Every recording carries a blueprint (see [`blueprint`]) so it opens on the 3-D scene beside
//! the channel graph, the ranked paths, the trajectory's scalars and the low-level log.

use crate::collision::Checker;
use crate::events::{Event, Observer};
use crate::geometry::Primitive;
use crate::math::Pose;
use crate::scene::Scene;
use crate::topology::{LoopStatus, NodeId};
use crate::trajectory::Trajectory;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

fn v3(p: &nalgebra::Vector3<f64>) -> [f32; 3] {
    [p.x as f32, p.y as f32, p.z as f32]
}

fn a3(p: [f64; 3]) -> [f32; 3] {
    [p[0] as f32, p[1] as f32, p[2] as f32]
}

fn quat(p: &Pose) -> rerun::Quaternion {
    let q = p.rotation.into_inner();
    rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32])
}

/// The object's centre at configuration `q`: where trees, keyframes and graph nodes are drawn.
fn object_centre(scene: &Scene, q: &[f64]) -> [f32; 3] {
    v3(&scene.object_pose(q).translation.vector)
}

/// A colour per index: the viewer's palette (`draw::PALETTE_SRGB`).
fn palette(i: usize) -> rerun::Color {
    let c = crate::draw::PALETTE_SRGB[i % crate::draw::PALETTE_SRGB.len()];
    rerun::Color::from_rgb(c[0], c[1], c[2])
}

/// A loop's colour by status, as the viewer draws it.
fn status_color(s: LoopStatus) -> rerun::Color {
    let c = crate::draw::loop_color_srgb(s);
    rerun::Color::from_rgb(c[0], c[1], c[2])
}

pub struct Recorder {
    rec: rerun::RecordingStream,
    scene: Scene,
    step: i64,
    /// Node positions of the channel graph (start, goal and channel centres).
    nodes: HashMap<NodeId, [f32; 3]>,
    paths_table: Vec<String>,
    /// The channel graph as logged so far (node ids, labels; edges), for `topology/graph`.
    graph_nodes: Vec<(String, String)>,
    graph_edges: Vec<(String, String)>,
    best_nodes: Vec<String>,
    /// Object centre of each keyframe seen, by (channel, index), to draw merges.
    keyframe_centres: HashMap<(usize, usize), [f32; 3]>,
    /// Per channel, the keyframe indices Select kept: local trees, merges and priorities
    /// number the kept keyframes.
    selected: HashMap<usize, Vec<usize>>,
}

/// The layout a recording opens on: the 3-D scene (obstacles, topology, keyframes, trees and
/// the animated robot) on the left; the channel graph, the ranked paths, the trajectory's
/// clearance and joints, and the stage/segment log on the right.
pub fn blueprint() -> rerun::blueprint::Blueprint {
    use rerun::blueprint::{
        Blueprint, GraphView, Horizontal, Spatial3DView, TextDocumentView, TextLogView,
        TimeSeriesView, Vertical,
    };
    Blueprint::new(
        Horizontal::new([
            Spatial3DView::new("scene")
                .with_origin("/")
                .with_contents([
                    "/scene/**",
                    "/topology/**",
                    "/low_level/**",
                    "/trajectory/robot/**",
                ])
                .into(),
            Vertical::new([
                GraphView::new("channel graph")
                    .with_origin("/topology/graph")
                    .into(),
                TextDocumentView::new("ranked paths")
                    .with_origin("/topology/paths")
                    .into(),
                TimeSeriesView::new("clearance and joints")
                    .with_origin("/trajectory")
                    .into(),
                TextLogView::new("stages and segments")
                    .with_contents(["/stages", "/low_level/segments", "/low_level/priorities"])
                    .into(),
            ])
            .with_row_shares([0.3, 0.2, 0.3, 0.2])
            .into(),
        ])
        .with_column_shares([0.62, 0.38]),
    )
}

/// What a recording holds: rows per entity path of the recording store, and the entity paths
/// of its blueprint store (empty without a blueprint).
#[derive(Debug, Default, Clone, serde::Serialize)]
pub struct Contents {
    pub rows: BTreeMap<String, usize>,
    pub blueprint: Vec<String>,
}

impl Contents {
    /// Sorts decoded messages by store.
    pub fn from_messages(
        msgs: impl IntoIterator<Item = rerun::log::LogMsg>,
    ) -> Result<Contents, String> {
        let mut c = Contents::default();
        for msg in msgs {
            if let rerun::log::LogMsg::ArrowMsg(store, arrow) = msg {
                let chunk = rerun::log::Chunk::from_arrow_msg(&arrow).map_err(|e| e.to_string())?;
                let path = chunk.entity_path().to_string();
                match store.kind() {
                    rerun::StoreKind::Recording => {
                        *c.rows.entry(path).or_default() += chunk.num_rows();
                    }
                    rerun::StoreKind::Blueprint => {
                        if !c.blueprint.contains(&path) {
                            c.blueprint.push(path);
                        }
                    }
                }
            }
        }
        Ok(c)
    }

    /// Decodes an `.rrd` file with rerun's own reader (same version as the writer).
    pub fn read(path: &Path) -> Result<Contents, String> {
        let f = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let msgs =
            rerun::external::re_log_encoding::DecoderApp::decode_lazy(std::io::BufReader::new(f))
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| format!("{}: not a readable recording: {e}", path.display()))?;
        Contents::from_messages(msgs)
    }

    /// Number of entity paths that satisfy `f`.
    pub fn count(&self, f: impl Fn(&str) -> bool) -> usize {
        self.rows.keys().filter(|k| f(k)).count()
    }
}

impl Recorder {
    /// A recorder writing to `path` (an `.rrd` file).
    pub fn to_file(scene: &Scene, path: &Path) -> Result<Recorder, String> {
        let rec = rerun::RecordingStreamBuilder::new("tapom")
            .with_blueprint(blueprint())
            .save(path)
            .map_err(|e| format!("{}: cannot write recording: {e}", path.display()))?;
        Ok(Recorder::with_stream(scene, rec))
    }

    /// A recorder streaming to a running viewer at `addr` (e.g. `rerun+http://127.0.0.1:9876/proxy`).
    pub fn connect(scene: &Scene, addr: &str) -> Result<Recorder, String> {
        let rec = rerun::RecordingStreamBuilder::new("tapom")
            .with_blueprint(blueprint())
            .connect_grpc_opts(addr.to_string())
            .map_err(|e| format!("cannot connect to {addr}: {e}"))?;
        Ok(Recorder::with_stream(scene, rec))
    }

    /// A recorder into memory, for tests.
    pub fn to_memory(scene: &Scene) -> Result<(Recorder, rerun::sink::MemorySinkStorage), String> {
        let (rec, storage) = rerun::RecordingStreamBuilder::new("tapom")
            .with_blueprint(blueprint())
            .memory()
            .map_err(|e| e.to_string())?;
        Ok((Recorder::with_stream(scene, rec), storage))
    }

    fn with_stream(scene: &Scene, rec: rerun::RecordingStream) -> Recorder {
        let mut nodes = HashMap::new();
        nodes.insert(NodeId::Start, object_centre(scene, &scene.start));
        nodes.insert(NodeId::Goal, object_centre(scene, &scene.goal));
        let r = Recorder {
            rec,
            scene: scene.clone(),
            step: 0,
            nodes,
            paths_table: Vec::new(),
            graph_nodes: vec![
                ("start".into(), "start".into()),
                ("goal".into(), "goal".into()),
            ],
            graph_edges: Vec::new(),
            best_nodes: Vec::new(),
            keyframe_centres: HashMap::new(),
            selected: HashMap::new(),
        };
        r.log_scene();
        r
    }

    /// Logs primitives at world poses under `path`, one entity per primitive kind.
    fn log_primitives(
        &self,
        path: &str,
        items: &[(Pose, &Primitive)],
        color: rerun::Color,
        is_static: bool,
    ) {
        let (mut bc, mut bh, mut bq) = (Vec::new(), Vec::new(), Vec::new());
        let (mut cc, mut cl, mut cr, mut cq) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let (mut sc, mut sr) = (Vec::new(), Vec::new());
        let (mut kt, mut kl, mut kr, mut kq) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (pose, prim) in items {
            let c = v3(&pose.translation.vector);
            match prim {
                Primitive::Box { size } => {
                    bc.push(c);
                    bh.push([
                        size[0] as f32 * 0.5,
                        size[1] as f32 * 0.5,
                        size[2] as f32 * 0.5,
                    ]);
                    bq.push(quat(pose));
                }
                Primitive::Cylinder { radius, length } => {
                    cc.push(c);
                    cl.push(*length as f32);
                    cr.push(*radius as f32);
                    cq.push(quat(pose));
                }
                Primitive::Sphere { radius } => {
                    sc.push(c);
                    sr.push(*radius as f32);
                }
                Primitive::Capsule { radius, length } => {
                    // rerun's capsule starts at its translation and runs along +z
                    let base = pose * nalgebra::Point3::new(0.0, 0.0, -length * 0.5);
                    kt.push([base.x as f32, base.y as f32, base.z as f32]);
                    kl.push(*length as f32);
                    kr.push(*radius as f32);
                    kq.push(quat(pose));
                }
                Primitive::ConvexHull { points } => {
                    let pts: Vec<[f32; 3]> = points
                        .iter()
                        .map(|p| {
                            v3(
                                &(pose * nalgebra::Point3::from(nalgebra::Vector3::from(*p)))
                                    .coords,
                            )
                        })
                        .collect();
                    sc.extend(pts.iter().copied());
                    sr.extend(std::iter::repeat_n(0.005, pts.len()));
                }
            }
        }
        let log = |sub: &str, a: &dyn rerun::AsComponents| {
            let p = format!("{path}/{sub}");
            let _ = if is_static {
                self.rec.log_static(p, a)
            } else {
                self.rec.log(p, a)
            };
        };
        if !bc.is_empty() {
            log(
                "boxes",
                &rerun::Boxes3D::from_centers_and_half_sizes(bc, bh)
                    .with_quaternions(bq)
                    .with_colors([color])
                    .with_fill_mode(rerun::FillMode::Solid),
            );
        }
        if !cc.is_empty() {
            log(
                "cylinders",
                &rerun::Cylinders3D::from_lengths_and_radii(cl, cr)
                    .with_centers(cc)
                    .with_quaternions(cq)
                    .with_colors([color])
                    .with_fill_mode(rerun::FillMode::Solid),
            );
        }
        if !sc.is_empty() {
            log(
                "spheres",
                &rerun::Ellipsoids3D::from_centers_and_radii(sc, sr)
                    .with_colors([color])
                    .with_fill_mode(rerun::FillMode::Solid),
            );
        }
        if !kt.is_empty() {
            log(
                "capsules",
                &rerun::Capsules3D::from_lengths_and_radii(kl, kr)
                    .with_translations(kt)
                    .with_quaternions(kq)
                    .with_colors([color]),
            );
        }
    }

    /// Robot links and the object at configuration `q`.
    fn log_robot(&self, path: &str, q: &[f64], color: rerun::Color, is_static: bool) {
        let frames = self.scene.robot.fk_all(q);
        let mut items: Vec<(Pose, &Primitive)> = Vec::new();
        for (l, link) in self.scene.robot.links.iter().enumerate() {
            for (local, prim) in &link.collision {
                items.push((self.scene.base * frames[l] * local, prim));
            }
        }
        let obj = self.scene.object_pose(q) * self.scene.object.shape_offset;
        items.push((obj, &self.scene.object.primitive));
        self.log_primitives(path, &items, color, is_static);
    }

    fn log_scene(&self) {
        // raw (unsegmented) obstacle meshes, translucent, as the viewer shows them
        for (oi, o) in self.scene.obstacles.iter().enumerate() {
            let Some(mesh) = o
                .mesh
                .as_ref()
                .and_then(|m| crate::mesh::load_triangles(m).ok())
            else {
                continue;
            };
            let c = crate::draw::PALETTE_SRGB[oi % crate::draw::PALETTE_SRGB.len()];
            let tris: Vec<[u32; 3]> = mesh
                .indices
                .chunks_exact(3)
                .map(|t| [t[0], t[1], t[2]])
                .collect();
            let _ = self.rec.log_static(
                format!("scene/obstacles/{}/mesh", o.name),
                &rerun::Mesh3D::new(mesh.positions)
                    .with_triangle_indices(tris)
                    .with_albedo_factor(rerun::datatypes::Rgba32::from_unmultiplied_rgba(
                        c[0], c[1], c[2], 90,
                    )),
            );
        }
        for (oi, o) in self.scene.obstacles.iter().enumerate() {
            let items: Vec<(Pose, &Primitive)> = o
                .parts
                .iter()
                .map(|&i| (self.scene.parts[i].pose, &self.scene.parts[i].primitive))
                .collect();
            self.log_primitives(
                &format!("scene/obstacles/{}", o.name),
                &items,
                palette(oi),
                true,
            );
        }
        self.log_robot(
            "scene/robot_start",
            &self.scene.start,
            rerun::Color::from_rgb(90, 200, 120),
            true,
        );
        self.log_robot(
            "scene/robot_goal",
            &self.scene.goal,
            rerun::Color::from_rgb(220, 120, 200),
            true,
        );
    }

    /// The final trajectory on the `trajectory_time` timeline, with clearance and joint values.
    pub fn log_trajectory(&self, traj: &Trajectory, checker: &Checker) {
        let times = traj
            .times
            .clone()
            .unwrap_or_else(|| (0..traj.points.len()).map(|i| i as f64).collect());
        let names = self.scene.robot.joint_names();
        for (q, t) in traj.points.iter().zip(times) {
            self.rec.set_duration_secs("trajectory_time", t);
            self.log_robot(
                "trajectory/robot",
                q,
                rerun::Color::from_rgb(240, 200, 60),
                false,
            );
            let _ = self.rec.log(
                "trajectory/clearance",
                &rerun::Scalars::single(checker.clearance(q)),
            );
            for (name, v) in names.iter().zip(q) {
                let _ = self.rec.log(
                    format!("trajectory/joints/{name}"),
                    &rerun::Scalars::single(*v),
                );
            }
        }
        self.rec.reset_time();
    }

    /// Flushes everything to the sink.
    pub fn finish(self) -> Result<(), String> {
        self.rec.flush_blocking().map_err(|e| e.to_string())
    }

    fn node_pos(&self, n: &NodeId) -> [f32; 3] {
        self.nodes.get(n).copied().unwrap_or([0.0; 3])
    }

    /// Re-logs the whole channel graph for rerun's graph view (it replaces the previous state
    /// on the `step` timeline, so stepping shows the graph grow), P*'s nodes in red.
    fn log_graph(&self) {
        let ids: Vec<&str> = self.graph_nodes.iter().map(|(n, _)| n.as_str()).collect();
        let labels: Vec<&str> = self.graph_nodes.iter().map(|(_, l)| l.as_str()).collect();
        let colors: Vec<rerun::Color> = ids
            .iter()
            .map(|n| {
                if self.best_nodes.iter().any(|b| b == n) {
                    rerun::Color::from_rgb(230, 40, 40)
                } else {
                    rerun::Color::from_rgb(78, 121, 167)
                }
            })
            .collect();
        let _ = self.rec.log(
            "topology/graph",
            &rerun::GraphNodes::new(ids)
                .with_labels(labels)
                .with_colors(colors),
        );
        let edges: Vec<(&str, &str)> = self
            .graph_edges
            .iter()
            .map(|(a, b)| (a.as_str(), b.as_str()))
            .collect();
        let _ = self.rec.log(
            "topology/graph",
            &rerun::GraphEdges::new(edges).with_undirected_edges(),
        );
    }
}

impl Observer for Recorder {
    fn event(&mut self, e: &Event) {
        self.step += 1;
        self.rec.set_time_sequence("step", self.step);
        let rec = &self.rec;
        match e {
            Event::Contact { a, b, point } => {
                let _ = rec.log(
                    format!("topology/contacts/{}", self.step),
                    &rerun::Points3D::new([a3(*point)])
                        .with_radii([0.012])
                        .with_colors([rerun::Color::from_rgb(230, 40, 40)]),
                );
                // the contact graph's edge: part centre -> contact point -> part centre
                let centre = |name: &str| {
                    self.scene
                        .parts
                        .iter()
                        .find(|p| p.name == name)
                        .map(|p| v3(&p.pose.translation.vector))
                };
                if let (Some(ca), Some(cb)) = (centre(a), centre(b)) {
                    let _ = rec.log(
                        format!("topology/contact_graph/{}", self.step),
                        &rerun::LineStrips3D::new([[ca, a3(*point), cb]])
                            .with_colors([rerun::Color::from_rgb(230, 120, 40)])
                            .with_labels([format!("{a} - {b}")]),
                    );
                }
            }
            Event::Loop {
                index,
                points,
                status,
                reason,
                ..
            } => {
                let mut strip: Vec<[f32; 3]> = points.iter().map(|p| a3(*p)).collect();
                if let Some(f) = strip.first().copied() {
                    strip.push(f);
                }
                let label = if reason.is_empty() {
                    status.as_str().to_string()
                } else {
                    format!("{}: {reason}", status.as_str())
                };
                let _ = rec.log(
                    format!("topology/loops/{index}"),
                    &rerun::LineStrips3D::new([strip])
                        .with_colors([status_color(*status)])
                        .with_labels([label]),
                );
            }
            Event::Channel {
                id,
                center,
                normal,
                polygon,
                area,
                inscribed_radius,
                thickness,
                aperture,
            } => {
                self.nodes.insert(NodeId::Channel(*id), a3(aperture.center));
                let mut strip: Vec<[f32; 3]> = polygon.iter().map(|p| a3(*p)).collect();
                if let Some(f) = strip.first().copied() {
                    strip.push(f);
                }
                let label = format!("channel {id}: area {area:.4} m2, r_in {inscribed_radius:.3} m, thickness {thickness:.3} m");
                let _ = rec.log(
                    format!("topology/channels/{id}"),
                    &rerun::LineStrips3D::new([strip])
                        .with_colors([rerun::Color::from_rgb(40, 180, 80)])
                        .with_labels([label]),
                );
                let n = [
                    normal[0] as f32 * 0.1,
                    normal[1] as f32 * 0.1,
                    normal[2] as f32 * 0.1,
                ];
                let _ = rec.log(
                    format!("topology/channels/{id}/normal"),
                    &rerun::Arrows3D::from_vectors([n]).with_origins([a3(*center)]),
                );
                // the free opening beside the paper's contact polygon
                let mut ring: Vec<[f32; 3]> = aperture.polygon.iter().map(|p| a3(*p)).collect();
                if let Some(f) = ring.first().copied() {
                    ring.push(f);
                }
                let label = format!(
                    "aperture {id}: area {:.4} m2, r_in {:.3} m",
                    aperture.area, aperture.inscribed_radius
                );
                let _ = rec.log(
                    format!("topology/channels/{id}/aperture"),
                    &rerun::LineStrips3D::new([ring])
                        .with_colors([rerun::Color::from_rgb(250, 200, 60)])
                        .with_labels([label]),
                );
                let _ = rec.log(
                    format!("topology/channels/{id}/aperture/center"),
                    &rerun::Points3D::new([a3(aperture.center)]).with_radii([0.01]),
                );
            }
            Event::ChannelWeight {
                id,
                w_reach,
                w_pass,
                weight,
            } => {
                let node = NodeId::Channel(*id).to_string();
                let label = format!("channel {node} (w_v {weight:.2})");
                match self.graph_nodes.iter_mut().find(|(n, _)| *n == node) {
                    Some(entry) => entry.1 = label,
                    None => self.graph_nodes.push((node, label)),
                }
                let _ = rec.log(
                    format!("topology/channels/{id}/weight"),
                    &rerun::TextDocument::new(format!(
                        "w_reach {w_reach:.3}, w_pass {w_pass:.3}, w_v {weight:.3}"
                    )),
                );
            }
            Event::GraphEdge {
                from,
                to,
                xi,
                distance,
                weight,
            } => {
                for n in [from, to] {
                    let id = n.to_string();
                    if !self.graph_nodes.iter().any(|(k, _)| *k == id) {
                        let label = match n {
                            NodeId::Channel(i) => format!("channel {i}"),
                            other => other.to_string(),
                        };
                        self.graph_nodes.push((id, label));
                    }
                }
                self.graph_edges.push((from.to_string(), to.to_string()));
                self.log_graph();
                let (a, b) = (self.node_pos(from), self.node_pos(to));
                let _ = rec.log(
                    format!("topology/channel_graph/{from}-{to}"),
                    &rerun::LineStrips3D::new([[a, b]])
                        .with_labels([format!("xi {xi:.2} d {distance:.2} w_e {weight:.2}")]),
                );
            }
            Event::Path { rank, nodes, score } => {
                let names: Vec<String> = nodes.iter().map(|n| n.to_string()).collect();
                self.paths_table
                    .push(format!("| {rank} | {score:.4} | {} |", names.join(" -> ")));
                let table = format!(
                    "| rank | score | nodes |\n|---|---|---|\n{}",
                    self.paths_table.join("\n")
                );
                let _ = rec.log("topology/paths", &rerun::TextDocument::from_markdown(table));
                if *rank == 0 {
                    self.best_nodes = names.clone();
                    self.log_graph();
                    let strip: Vec<[f32; 3]> = nodes.iter().map(|n| self.node_pos(n)).collect();
                    let _ = rec.log(
                        "topology/best_path",
                        &rerun::LineStrips3D::new([strip])
                            .with_radii([0.01])
                            .with_colors([rerun::Color::from_rgb(255, 40, 40)])
                            .with_labels([format!("P* score {score:.4}")]),
                    );
                }
            }
            Event::Keyframe { channel, index, q } => {
                self.keyframe_centres
                    .insert((*channel, *index), object_centre(&self.scene, q));
                self.log_robot(
                    &format!("low_level/keyframes/c{channel}/k{index}"),
                    q,
                    rerun::Color::from_unmultiplied_rgba(120, 160, 255, 90),
                    false,
                );
            }
            Event::Push {
                channel,
                index,
                points,
                full,
            } => {
                let strip: Vec<[f32; 3]> = points
                    .iter()
                    .map(|q| object_centre(&self.scene, q))
                    .collect();
                let _ = rec.log(
                    format!("low_level/pushes/c{channel}/k{index}"),
                    &rerun::LineStrips3D::new([strip])
                        .with_radii([0.004])
                        .with_colors([rerun::Color::from_rgb(60, 220, 120)])
                        .with_labels([format!(
                            "push k{index}: {} states{}",
                            points.len(),
                            if *full { ", all the way" } else { "" }
                        )]),
                );
            }
            Event::LocalTree {
                channel,
                keyframe,
                tree,
                nodes,
                parents,
            } => {
                let centre = |q: &Vec<f64>| object_centre(&self.scene, q);
                let strips: Vec<Vec<[f32; 3]>> = nodes
                    .iter()
                    .zip(parents)
                    .filter_map(|(q, p)| p.map(|p| vec![centre(&nodes[p]), centre(q)]))
                    .collect();
                let _ = rec.log(
                    format!("low_level/trees/c{channel}/k{keyframe}/t{tree}"),
                    &rerun::LineStrips3D::new(strips)
                        .with_radii([0.002])
                        .with_colors([palette(*keyframe)]),
                );
            }
            Event::Selected { channel, indices } => {
                self.selected.insert(*channel, indices.clone());
            }
            Event::Merge { channel, a, b } => {
                let centre = |k: &usize| {
                    let all = self.selected.get(channel).and_then(|s| s.get(*k))?;
                    self.keyframe_centres.get(&(*channel, *all))
                };
                let (pa, pb) = (centre(a), centre(b));
                if let (Some(pa), Some(pb)) = (pa, pb) {
                    let _ = rec.log(
                        format!("low_level/merges/c{channel}/{a}-{b}"),
                        &rerun::LineStrips3D::new([[*pa, *pb]])
                            .with_radii([0.004])
                            .with_colors([rerun::Color::from_rgb(250, 200, 0)])
                            .with_labels([format!("trees of k{a} and k{b} merged")]),
                    );
                }
            }
            Event::Priority {
                channel,
                keyframe,
                score,
            } => {
                let _ = rec.log(
                    "low_level/priorities",
                    &rerun::TextLog::new(format!(
                        "channel {channel} keyframe {keyframe}: priority {score} (merged tree size)"
                    )),
                );
            }
            Event::Segment {
                from,
                to,
                budget,
                success,
                iterations,
            } => {
                let _ = rec.log(
                    "low_level/segments",
                    &rerun::TextLog::new(format!(
                        "{from} -> {to}: budget {budget}, {iterations} iterations, {}",
                        if *success { "connected" } else { "failed" }
                    )),
                );
            }
            Event::StageFinished { stage, seconds } => {
                let _ = rec.log(
                    "stages",
                    &rerun::TextLog::new(format!("{stage} finished in {seconds:.3} s")),
                );
            }
            _ => {}
        }
    }
}
