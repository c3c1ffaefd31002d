//! What the viewer and `tapom render` draw, as plain data: instanced primitives, thick lines,
//! translucent polygons and meshes, in world coordinates with colours. Building it needs no
//! GPU, so what a layer shows is tested in the core; the wgpu renderer only turns a
//! [`DrawList`] into pixels.

pub mod camera;

pub use camera::Camera;

use crate::geometry::Primitive;
use crate::math::Pose;
use crate::scene::edit::Proposal;
use crate::scene::Scene;
use crate::topology::{LoopStatus, NodeId};
use crate::trace::Trace;
use glam::{Mat3, Mat4, Quat, Vec3};
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

/// Unit shapes the renderer instances (unit cube [-0.5, 0.5]^3, cylinder of radius 1 and
/// length 1 along z, sphere of radius 1), or a mesh from the [`MeshCache`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Shape {
    Cube,
    Cylinder,
    Sphere,
    Mesh(usize),
}

#[derive(Clone, Debug)]
pub struct Instance {
    pub shape: Shape,
    /// Unit shape to world, scale included.
    pub transform: Mat4,
    /// Linear RGBA; alpha < 1 is drawn in the transparent pass.
    pub color: [f32; 4],
}

#[derive(Clone, Copy, Debug)]
pub struct Line {
    pub a: Vec3,
    pub b: Vec3,
    pub color: [f32; 4],
    /// On screen, in pixels.
    pub width: f32,
}

/// A convex polygon (a channel), filled translucent.
#[derive(Clone, Debug)]
pub struct Polygon {
    pub points: Vec<Vec3>,
    pub color: [f32; 4],
}

/// Triangles: convex hulls of robot meshes, raw obstacle meshes, a robot's visual meshes.
#[derive(Clone, Debug, Default)]
pub struct MeshData {
    pub positions: Vec<[f32; 3]>,
    pub indices: Vec<u32>,
    /// One per position, or empty: then the renderer shades each face flat (hulls and
    /// scans, whose facets are what the user should see).
    pub normals: Vec<[f32; 3]>,
}

impl MeshData {
    /// The same triangles with smooth normals where neighbouring faces meet at less than
    /// `crease_deg`, and sharp edges elsewhere: how CAD exports of robot links look. Each
    /// corner gets the area-weighted normal of the faces around its vertex that lie within
    /// the crease angle of its own face, so corners are split (three vertices per face).
    pub fn smoothed(&self, crease_deg: f32) -> MeshData {
        let tri = |t: &[u32]| -> Option<[Vec3; 3]> {
            let g = |k: u32| self.positions.get(k as usize).map(|p| Vec3::from(*p));
            Some([g(t[0])?, g(t[1])?, g(t[2])?])
        };
        // per face: twice its area along its normal, the unit normal, corners, positions
        let faces: Vec<(Vec3, Vec3, [u32; 3], [Vec3; 3])> = self
            .indices
            .chunks_exact(3)
            .filter_map(|t| {
                let p = tri(t)?;
                let n = (p[1] - p[0]).cross(p[2] - p[0]);
                Some((n, n.normalize_or_zero(), [t[0], t[1], t[2]], p))
            })
            .collect();
        let mut around: Vec<Vec<u32>> = vec![Vec::new(); self.positions.len()];
        for (f, (_, _, t, _)) in faces.iter().enumerate() {
            for &k in t {
                around[k as usize].push(f as u32);
            }
        }
        let cos = crease_deg.to_radians().cos();
        let mut out = MeshData::default();
        for (_, own, t, p) in &faces {
            for (c, &k) in t.iter().enumerate() {
                let mut sum = Vec3::ZERO;
                for &g in &around[k as usize] {
                    let (m, unit, _, _) = &faces[g as usize];
                    if unit.dot(*own) >= cos {
                        sum += *m;
                    }
                }
                let normal = if sum.length_squared() > 0.0 {
                    sum.normalize()
                } else {
                    *own
                };
                out.indices.push(out.positions.len() as u32);
                out.positions.push(p[c].into());
                out.normals.push(normal.into());
            }
        }
        out
    }
}

/// One coloured part of a robot link's visual mesh, as the cache holds it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VisualPart {
    /// Into [`MeshCache::meshes`].
    pub mesh: usize,
    /// The material's colour, linear RGBA; `None`: the link's URDF colour or the robot's.
    pub color: Option<[f32; 4]>,
}

/// Meshes by name, appended only: the renderer uploads each once (ids never change).
#[derive(Default)]
pub struct MeshCache {
    pub meshes: Vec<Arc<MeshData>>,
    by_key: HashMap<String, usize>,
    /// Visual mesh files as read (scaled), or `None` when the file could not be read.
    visuals: HashMap<String, Option<Vec<VisualPart>>>,
    /// What could not be drawn as asked and why (a visual mesh that is missing or
    /// unreadable, drawn as its link's collision geometry instead); each said once. The app
    /// shows them and `tapom render` prints them.
    pub warnings: Vec<String>,
    warned: std::collections::HashSet<String>,
}

impl MeshCache {
    /// Records a warning unless the same one was recorded before.
    pub fn warn(&mut self, message: String) {
        if self.warned.insert(message.clone()) {
            self.warnings.push(message);
        }
    }

    /// A robot link's visual mesh file, read once and scaled, in coloured parts with smooth
    /// normals; `None` (with a warning, once) when it cannot be read.
    pub fn visual(&mut self, link: &str, file: &Path, scale: [f64; 3]) -> Option<&[VisualPart]> {
        let key = format!("{}|{scale:?}", file.display());
        if !self.visuals.contains_key(&key) {
            let parts = match crate::mesh::load_visual(file) {
                Ok(parts) => {
                    let mut out = Vec::new();
                    for (k, part) in parts.into_iter().enumerate() {
                        let mut m = part.mesh;
                        for p in &mut m.positions {
                            for (c, s) in p.iter_mut().zip(scale) {
                                *c *= s as f32;
                            }
                        }
                        let id = self.get_or(&format!("visual/{key}/{k}"), || m.smoothed(40.0));
                        out.push(VisualPart {
                            mesh: id,
                            color: part.color.map(srgba_to_linear),
                        });
                    }
                    Some(out)
                }
                Err(e) => {
                    self.warn(format!(
                        "link {link:?}: visual mesh {}: {e}; drawn as its collision geometry",
                        file.display()
                    ));
                    None
                }
            };
            self.visuals.insert(key.clone(), parts);
        }
        self.visuals[&key].as_deref()
    }

    pub fn get_or(&mut self, key: &str, make: impl FnOnce() -> MeshData) -> usize {
        if let Some(&i) = self.by_key.get(key) {
            return i;
        }
        self.meshes.push(Arc::new(make()));
        self.by_key.insert(key.to_string(), self.meshes.len() - 1);
        self.meshes.len() - 1
    }
}

#[derive(Clone, Debug, Default)]
pub struct DrawList {
    pub instances: Vec<Instance>,
    pub lines: Vec<Line>,
    pub polygons: Vec<Polygon>,
    pub background: [f32; 4],
}

/// What can be shown, one switch per layer.
#[derive(Clone, Debug, PartialEq)]
pub struct Layers {
    pub grid: bool,
    pub obstacles: bool,
    /// Raw (unsegmented) obstacle meshes, translucent.
    pub meshes: bool,
    /// The robot as it looks (its URDF `<visual>` geometry and colours).
    pub robot: bool,
    /// The robot's collision geometry, what the checker tests (translucent over the robot
    /// when both are on).
    pub collision: bool,
    pub contacts: bool,
    pub loops: bool,
    pub channels: bool,
    pub graph: bool,
    pub paths: bool,
    pub keyframes: bool,
    pub trees: bool,
    pub trajectory: bool,
}

impl Default for Layers {
    fn default() -> Self {
        Layers {
            grid: true,
            obstacles: true,
            meshes: true,
            robot: true,
            collision: false,
            contacts: false,
            loops: false,
            channels: true,
            graph: false,
            paths: true,
            keyframes: true,
            trees: true,
            trajectory: true,
        }
    }
}

impl Layers {
    pub const NAMES: [&'static str; 13] = [
        "grid",
        "obstacles",
        "meshes",
        "robot",
        "collision",
        "contacts",
        "loops",
        "channels",
        "graph",
        "paths",
        "keyframes",
        "trees",
        "trajectory",
    ];

    pub fn none() -> Layers {
        Layers {
            grid: false,
            obstacles: false,
            meshes: false,
            robot: false,
            collision: false,
            contacts: false,
            loops: false,
            channels: false,
            graph: false,
            paths: false,
            keyframes: false,
            trees: false,
            trajectory: false,
        }
    }

    pub fn get_mut(&mut self, name: &str) -> Option<&mut bool> {
        Some(match name {
            "grid" => &mut self.grid,
            "obstacles" => &mut self.obstacles,
            "meshes" => &mut self.meshes,
            "robot" => &mut self.robot,
            "collision" => &mut self.collision,
            "contacts" => &mut self.contacts,
            "loops" => &mut self.loops,
            "channels" => &mut self.channels,
            "graph" => &mut self.graph,
            "paths" => &mut self.paths,
            "keyframes" => &mut self.keyframes,
            "trees" => &mut self.trees,
            "trajectory" => &mut self.trajectory,
            _ => return None,
        })
    }

    /// `obstacles,channels,...` (the `--layers` argument); "all" turns everything on.
    pub fn parse(s: &str) -> Result<Layers, String> {
        let mut l = Layers::none();
        for name in s.split(',').map(str::trim).filter(|n| !n.is_empty()) {
            if name == "all" {
                for n in Layers::NAMES {
                    *l.get_mut(n).unwrap_or(&mut false) = true;
                }
                continue;
            }
            match l.get_mut(name) {
                Some(b) => *b = true,
                None => {
                    return Err(format!(
                        "unknown layer {name:?}; use all or some of: {}",
                        Layers::NAMES.join(", ")
                    ))
                }
            }
        }
        Ok(l)
    }
}

impl Layers {
    /// Which of the robot's geometries these layers show, for every robot drawn (the pose,
    /// ghost keyframes, the trajectory): the collision layer alone shows collision shapes.
    pub fn robot_geometry(&self) -> RobotGeometry {
        match (self.robot, self.collision) {
            (true, true) => RobotGeometry::Both,
            (false, true) => RobotGeometry::Collision,
            _ => RobotGeometry::Visual,
        }
    }
}

/// A robot's visual geometry, its collision geometry, or both: the collision shapes inside a
/// faint ghost of the visual meshes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RobotGeometry {
    Visual,
    Collision,
    Both,
}

/// How a robot is coloured: as it looks (its materials' colours; `base` for what has none,
/// and its alpha for all), or in one colour (ghost keyframes, a pose in collision), so the
/// colour says what it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Paint {
    Look { base: [f32; 4] },
    Tint([f32; 4]),
}

/// The collision shapes when drawn with the robot's look: orange, inside a faint ghost of
/// the visual meshes. (A translucent overlay instead flickers: hulls lie within a millimetre
/// of the visual surface over much of a link, and the two depth-fight.)
pub const COLLISION_OVERLAY: [f32; 4] = [0.95, 0.45, 0.1, 1.0];
/// The opacity of the visual meshes around the collision shapes.
pub const GHOST_ALPHA: f32 = 0.3;

/// What to emphasise: the UI's selection and hover state.
#[derive(Clone, Debug, Default)]
pub struct Highlight {
    /// [`Scene::parts`] indices.
    pub parts: Vec<usize>,
    /// Index into `trace.paths`.
    pub path: Option<usize>,
    pub channel: Option<usize>,
    /// Index into `trace.loops`.
    pub loop_index: Option<usize>,
    /// Index into the view's proposals.
    pub proposal: Option<usize>,
}

/// Linear RGB (the image is sRGB-encoded): a dark slate.
/// The robot at a pose the user looks at (start, a slider pose, the trajectory).
pub const ROBOT_COLOR: [f32; 4] = [0.75, 0.78, 0.85, 1.0];

/// Everything one picture shows: the app's view and `tapom render` both compose from this,
/// so they draw the same layers in the same order.
pub struct View<'a> {
    pub scene: &'a Scene,
    /// What the last run reported (the live topology, or a planner's events).
    pub trace: &'a Trace,
    pub layers: &'a Layers,
    pub highlight: &'a Highlight,
    /// Waypoints and the fractional waypoint index the robot is drawn at; when present (and
    /// the trajectory layer is on) the robot is drawn there instead of at `pose`.
    pub trajectory: Option<(&'a [Vec<f64>], f64)>,
    pub pose: &'a [f64],
    pub pose_paint: Paint,
    /// Segmentation proposals the user has not accepted or rejected yet (drawn with the
    /// obstacles layer).
    pub proposals: &'a [Proposal],
}

pub const BACKGROUND: [f32; 4] = [0.012, 0.014, 0.02, 1.0];

/// Pending segmentation proposals: a translucent green no obstacle of the palette has, so
/// they read as "not yet part of the scene" over the scan and the accepted parts.
pub const PROPOSAL_COLOR: [f32; 4] = [0.25, 0.9, 0.45, 0.45];
/// The proposal under the pointer in the list.
pub const PROPOSAL_HOVER_COLOR: [f32; 4] = [1.0, 0.85, 0.3, 0.6];

/// One colour per obstacle (and per keyframe in recordings), sRGB: the viewer and the rerun
/// recorder use the same table, so an obstacle has one colour everywhere.
pub const PALETTE_SRGB: [[u8; 3]; 8] = [
    [78, 121, 167],
    [242, 142, 43],
    [225, 87, 89],
    [118, 183, 178],
    [89, 161, 79],
    [237, 201, 72],
    [176, 122, 161],
    [156, 117, 95],
];

/// A loop's colour by status, sRGB: green channel, grey degenerate, orange non-planar, olive
/// artifact, red blocked, purple composite, blue-grey duplicate.
pub fn loop_color_srgb(s: LoopStatus) -> [u8; 3] {
    match s {
        LoopStatus::Channel => [40, 200, 80],
        LoopStatus::Degenerate => [150, 150, 150],
        LoopStatus::NonPlanar => [220, 130, 40],
        LoopStatus::Artifact => [120, 120, 90],
        LoopStatus::Blocked => [230, 60, 60],
        LoopStatus::Composite => [140, 100, 220],
        LoopStatus::Duplicate => [110, 140, 170],
    }
}

/// sRGB bytes to the renderer's linear RGBA.
pub fn linear(c: [u8; 3]) -> [f32; 4] {
    let f = |u: u8| srgb_to_linear(u as f32 / 255.0);
    [f(c[0]), f(c[1]), f(c[2]), 1.0]
}

fn srgb_to_linear(x: f32) -> f32 {
    if x <= 0.04045 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

/// A material colour as files give it (sRGB RGBA in [0, 1]: URDF `rgba`, MTL `Kd`, COLLADA
/// `diffuse`, shown on screen as written, as RViz shows them) to the renderer's linear RGBA.
pub fn srgba_to_linear(c: [f32; 4]) -> [f32; 4] {
    [
        srgb_to_linear(c[0]),
        srgb_to_linear(c[1]),
        srgb_to_linear(c[2]),
        c[3],
    ]
}

pub fn palette(i: usize) -> [f32; 4] {
    linear(PALETTE_SRGB[i % PALETTE_SRGB.len()])
}

pub fn loop_color(s: LoopStatus) -> [f32; 4] {
    linear(loop_color_srgb(s))
}

fn v(p: [f64; 3]) -> Vec3 {
    Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32)
}

fn mat(p: &Pose) -> Mat4 {
    let t = p.translation.vector;
    let q = p.rotation;
    Mat4::from_rotation_translation(
        Quat::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32),
        Vec3::new(t.x as f32, t.y as f32, t.z as f32),
    )
}

/// A box around the obstacles, the robot base and the object at start and goal: what a
/// default camera frames.
pub fn scene_bounds(scene: &Scene) -> (Vec3, Vec3) {
    let mut min = Vec3::splat(f32::INFINITY);
    let mut max = Vec3::splat(f32::NEG_INFINITY);
    let mut add = |c: Vec3, r: f32| {
        min = min.min(c - Vec3::splat(r));
        max = max.max(c + Vec3::splat(r));
    };
    for p in &scene.parts {
        let t = p.pose.translation.vector;
        add(v([t.x, t.y, t.z]), p.primitive.bounding_radius() as f32);
    }
    let b = scene.base.translation.vector;
    add(v([b.x, b.y, b.z]), 0.2);
    for q in [&scene.start, &scene.goal] {
        let c = crate::topology::object_center(scene, q);
        add(v([c.x, c.y, c.z]), scene.object.length as f32 * 0.5);
    }
    (min, max)
}

/// Where a graph node is drawn: its channel's centre, or the object's centre at start / goal.
pub fn node_position(scene: &Scene, trace: &Trace, n: NodeId) -> Vec3 {
    match n {
        NodeId::Start => v(crate::topology::object_center(scene, &scene.start).into()),
        NodeId::Goal => v(crate::topology::object_center(scene, &scene.goal).into()),
        NodeId::Channel(i) => trace
            .channel(i)
            .map(|c| v(c.aperture.center))
            .unwrap_or(Vec3::ZERO),
    }
}

impl DrawList {
    pub fn new() -> DrawList {
        DrawList {
            background: BACKGROUND,
            ..Default::default()
        }
    }

    /// Every layer of a view: grid, obstacles, topology, planner state, then the robot on the
    /// trajectory or at the view's pose.
    pub fn compose(v: &View, cache: &mut MeshCache) -> DrawList {
        let mut list = DrawList::new();
        if v.layers.grid {
            list.grid();
        }
        list.obstacles(v.scene, v.layers, v.highlight, cache);
        if v.layers.obstacles {
            list.proposals(v.proposals, v.highlight.proposal, cache);
        }
        list.topology(v.scene, v.trace, v.layers, v.highlight);
        list.planner(v.scene, v.trace, v.layers, cache);
        match v.trajectory {
            Some((points, at)) if v.layers.trajectory => {
                list.trajectory(v.scene, points, at, v.layers.robot_geometry(), cache);
            }
            _ => {
                if v.layers.robot || v.layers.collision {
                    let g = v.layers.robot_geometry();
                    list.robot(v.scene, v.pose, v.pose_paint, g, cache);
                }
            }
        }
        list
    }

    pub fn line(&mut self, a: Vec3, b: Vec3, color: [f32; 4], width: f32) {
        self.lines.push(Line { a, b, color, width });
    }

    pub fn polyline(&mut self, pts: &[Vec3], closed: bool, color: [f32; 4], width: f32) {
        for w in pts.windows(2) {
            self.line(w[0], w[1], color, width);
        }
        if closed && pts.len() > 2 {
            self.line(pts[pts.len() - 1], pts[0], color, width);
        }
    }

    pub fn sphere(&mut self, c: Vec3, r: f32, color: [f32; 4]) {
        self.instances.push(Instance {
            shape: Shape::Sphere,
            transform: Mat4::from_scale_rotation_translation(Vec3::splat(r), Quat::IDENTITY, c),
            color,
        });
    }

    /// A primitive at a world pose. Capsules become a cylinder and two spheres; convex
    /// hulls go through the cache under `key`.
    pub fn primitive(
        &mut self,
        pose: &Pose,
        prim: &Primitive,
        color: [f32; 4],
        cache: &mut MeshCache,
        key: &str,
    ) {
        let m = mat(pose);
        let push = |list: &mut DrawList, shape, scale: Vec3, offset: Mat4| {
            list.instances.push(Instance {
                shape,
                transform: m * offset * Mat4::from_scale(scale),
                color,
            })
        };
        match prim {
            Primitive::Box { size } => push(self, Shape::Cube, v(*size), Mat4::IDENTITY),
            Primitive::Cylinder { radius, length } => {
                let r = *radius as f32;
                push(
                    self,
                    Shape::Cylinder,
                    Vec3::new(r, r, *length as f32),
                    Mat4::IDENTITY,
                )
            }
            Primitive::Sphere { radius } => push(
                self,
                Shape::Sphere,
                Vec3::splat(*radius as f32),
                Mat4::IDENTITY,
            ),
            Primitive::Capsule { radius, length } => {
                let (r, l) = (*radius as f32, *length as f32);
                push(self, Shape::Cylinder, Vec3::new(r, r, l), Mat4::IDENTITY);
                for s in [-0.5, 0.5] {
                    push(
                        self,
                        Shape::Sphere,
                        Vec3::splat(r),
                        Mat4::from_translation(Vec3::new(0.0, 0.0, s * l)),
                    );
                }
            }
            Primitive::ConvexHull { points } => {
                let id = cache.get_or(key, || hull_mesh(points));
                push(self, Shape::Mesh(id), Vec3::ONE, Mat4::IDENTITY);
            }
        }
    }

    /// A raw mesh from the cache at identity (obstacle meshes are in world coordinates).
    pub fn mesh(&mut self, id: usize, color: [f32; 4]) {
        self.instances.push(Instance {
            shape: Shape::Mesh(id),
            transform: Mat4::IDENTITY,
            color,
        });
    }

    /// The ground grid: 0.1 m cells over 4 x 4 m, 1 m lines brighter, on z = 0.
    pub fn grid(&mut self) {
        for i in -20..=20 {
            let x = i as f32 * 0.1;
            let c = if i % 10 == 0 {
                [0.12, 0.12, 0.14, 1.0]
            } else {
                [0.04, 0.042, 0.05, 1.0]
            };
            self.line(Vec3::new(x, -2.0, 0.0), Vec3::new(x, 2.0, 0.0), c, 1.0);
            self.line(Vec3::new(-2.0, x, 0.0), Vec3::new(2.0, x, 0.0), c, 1.0);
        }
        // the world axes
        self.line(Vec3::ZERO, Vec3::X * 0.3, [0.9, 0.2, 0.2, 1.0], 2.5);
        self.line(Vec3::ZERO, Vec3::Y * 0.3, [0.2, 0.8, 0.2, 1.0], 2.5);
        self.line(Vec3::ZERO, Vec3::Z * 0.3, [0.25, 0.4, 0.95, 1.0], 2.5);
    }

    /// Obstacle parts (selected ones brightened) and, when on, raw meshes translucent.
    pub fn obstacles(
        &mut self,
        scene: &Scene,
        layers: &Layers,
        hl: &Highlight,
        cache: &mut MeshCache,
    ) {
        if layers.obstacles {
            for (i, p) in scene.parts.iter().enumerate() {
                let mut c = palette(p.obstacle);
                if hl.parts.contains(&i) {
                    c = [1.0, 0.85, 0.3, 1.0];
                }
                self.primitive(&p.pose, &p.primitive, c, cache, &format!("part/{i}"));
            }
        }
        if layers.meshes {
            for (oi, o) in scene.obstacles.iter().enumerate() {
                let Some(path) = &o.mesh else { continue };
                let key = format!("mesh/{}", path.display());
                let id = cache.get_or(&key, || {
                    crate::mesh::load_triangles(path).unwrap_or_default()
                });
                let mut c = palette(oi);
                c[3] = 0.35;
                self.mesh(id, c);
            }
        }
    }

    /// Segmentation proposals, translucent; `hover` (an index into `proposals`) highlighted.
    /// The editor checked each proposal's shape when it took it, so none is skipped here in
    /// practice.
    pub fn proposals(
        &mut self,
        proposals: &[Proposal],
        hover: Option<usize>,
        cache: &mut MeshCache,
    ) {
        for (i, p) in proposals.iter().enumerate() {
            let Ok((prim, pose)) =
                crate::scene::load::placed_part(std::path::Path::new("<proposal>"), "", &p.spec)
            else {
                continue;
            };
            let c = if hover == Some(i) {
                PROPOSAL_HOVER_COLOR
            } else {
                PROPOSAL_COLOR
            };
            self.primitive(&pose, &prim, c, cache, &format!("proposal/{i}"));
        }
    }

    /// The robot's links and the grasped object at `q`. A link is drawn as it looks when
    /// all its visual geometry can be drawn, and as its collision geometry otherwise (no
    /// `<visual>`, or a visual mesh missing: the cache warns once).
    pub fn robot(
        &mut self,
        scene: &Scene,
        q: &[f64],
        paint: Paint,
        geometry: RobotGeometry,
        cache: &mut MeshCache,
    ) {
        if q.len() != scene.robot.dof() {
            return;
        }
        let (Paint::Look { base: plain } | Paint::Tint(plain)) = paint;
        let alpha = plain[3];
        // the visual meshes' paint: a ghost of it around the collision shapes
        let look = match (geometry, paint) {
            (RobotGeometry::Both, Paint::Look { mut base }) => {
                base[3] *= GHOST_ALPHA;
                Paint::Look { base }
            }
            (RobotGeometry::Both, Paint::Tint(mut c)) => {
                c[3] *= GHOST_ALPHA;
                Paint::Tint(c)
            }
            _ => paint,
        };
        let frames = scene.robot.fk_all(q);
        for (l, link) in scene.robot.links.iter().enumerate() {
            let at = scene.base * frames[l];
            let visual =
                geometry != RobotGeometry::Collision && self.link_visual(link, &at, look, cache);
            let collision_color = match geometry {
                RobotGeometry::Both if visual => {
                    let mut c = COLLISION_OVERLAY;
                    c[3] = c[3].min(alpha);
                    Some(c)
                }
                _ if !visual => Some(plain),
                _ => None,
            };
            if let Some(c) = collision_color {
                for (k, (local, prim)) in link.collision.iter().enumerate() {
                    let pose = at * local;
                    self.primitive(&pose, prim, c, cache, &format!("link/{l}/{k}"));
                }
            }
        }
        let obj = scene.object_pose(q) * scene.object.shape_offset;
        let mut oc = [0.95, 0.75, 0.2, alpha];
        if alpha >= 1.0 {
            oc[3] = 1.0;
        }
        self.primitive(&obj, &scene.object.primitive, oc, cache, "object");
    }

    /// A link's `<visual>` elements at the link pose `at`; `false` (nothing drawn) when it
    /// has none or one of its meshes cannot be drawn.
    fn link_visual(
        &mut self,
        link: &crate::robot::Link,
        at: &Pose,
        paint: Paint,
        cache: &mut MeshCache,
    ) -> bool {
        use crate::robot::VisualGeometry;
        if link.visual.is_empty() {
            return false;
        }
        let color = |own: Option<[f32; 4]>, urdf: Option<[f32; 4]>| -> [f32; 4] {
            match paint {
                Paint::Tint(c) => c,
                Paint::Look { base } => {
                    let mut c = own.or(urdf.map(srgba_to_linear)).unwrap_or(base);
                    c[3] *= base[3];
                    c
                }
            }
        };
        // every mesh first, so a link is never half drawn
        let mut meshes: Vec<Vec<VisualPart>> = Vec::new();
        for vis in &link.visual {
            if let VisualGeometry::Mesh {
                filename,
                file,
                scale,
            } = &vis.geometry
            {
                let parts = match file {
                    Some(f) => cache.visual(&link.name, f, *scale).map(<[_]>::to_vec),
                    None => {
                        cache.warn(format!(
                            "link {:?}: visual mesh {filename:?} not found (looked next to the URDF, its parent folders and ROS_PACKAGE_PATH); drawn as its collision geometry",
                            link.name
                        ));
                        None
                    }
                };
                match parts {
                    Some(p) => meshes.push(p),
                    None => return false,
                }
            }
        }
        let mut meshes = meshes.into_iter();
        for (k, vis) in link.visual.iter().enumerate() {
            let pose = at * vis.origin;
            match &vis.geometry {
                VisualGeometry::Primitive(p) => {
                    let key = format!("visual/{}/{k}", link.name);
                    self.primitive(&pose, p, color(None, vis.color), cache, &key);
                }
                VisualGeometry::Mesh { .. } => {
                    let m = mat(&pose);
                    for part in meshes.next().unwrap_or_default() {
                        self.instances.push(Instance {
                            shape: Shape::Mesh(part.mesh),
                            transform: m,
                            color: color(part.color, vis.color),
                        });
                    }
                }
            }
        }
        true
    }

    /// Contacts, loops, channels, the channel graph and the ranked paths, from the trace.
    pub fn topology(&mut self, scene: &Scene, trace: &Trace, layers: &Layers, hl: &Highlight) {
        let centre = |name: &str| {
            scene
                .parts
                .iter()
                .find(|p| p.name == name)
                .map(|p| mat(&p.pose).w_axis.truncate())
        };
        if layers.contacts {
            for (a, b, p) in &trace.contacts {
                let p = v(*p);
                // contact points lie on or inside the parts' surfaces: big enough to show
                self.sphere(p, 0.035, [0.95, 0.25, 0.25, 1.0]);
                for c in [centre(a), centre(b)].into_iter().flatten() {
                    self.line(c, p, [0.95, 0.45, 0.45, 1.0], 1.5);
                }
            }
        }
        if layers.loops {
            for (i, l) in trace.loops.iter().enumerate() {
                let pts: Vec<Vec3> = l.points.iter().map(|p| v(*p)).collect();
                let w = if hl.loop_index == Some(i) { 5.0 } else { 2.0 };
                self.polyline(&pts, true, loop_color(l.status), w);
            }
        }
        if layers.channels {
            for c in &trace.channels {
                let on = hl.channel == Some(c.id);
                let color = if on {
                    [1.0, 0.8, 0.2, 0.55]
                } else {
                    [0.25, 0.65, 1.0, 0.38]
                };
                let pts: Vec<Vec3> = c.polygon.iter().map(|p| v(*p)).collect();
                self.polygons.push(Polygon {
                    points: pts.clone(),
                    color,
                });
                self.polyline(
                    &pts,
                    true,
                    [0.45, 0.8, 1.0, 1.0],
                    if on { 3.5 } else { 2.0 },
                );
                let centre = v(c.center);
                let n = v(c.normal).normalize_or_zero();
                let len = (c.inscribed_radius as f32).max(0.05) * 1.2;
                self.arrow(centre, n * len, [0.45, 0.8, 1.0, 1.0], 2.5);
                // the free opening the planner aims at, over the paper's contact polygon
                let open: Vec<Vec3> = c.aperture.polygon.iter().map(|p| v(*p)).collect();
                self.polyline(
                    &open,
                    true,
                    [0.98, 0.78, 0.24, 1.0],
                    if on { 3.0 } else { 2.0 },
                );
            }
        }
        if layers.graph {
            for (a, b, _) in &trace.graph_edges {
                self.line(
                    node_position(scene, trace, *a),
                    node_position(scene, trace, *b),
                    [0.95, 0.6, 0.2, 1.0],
                    1.5,
                );
            }
            for n in [NodeId::Start, NodeId::Goal] {
                self.sphere(node_position(scene, trace, n), 0.02, [0.95, 0.6, 0.2, 1.0]);
            }
            for c in &trace.channels {
                self.sphere(v(c.aperture.center), 0.015, [0.95, 0.6, 0.2, 1.0]);
            }
        }
        if layers.paths {
            // P* (or the clicked path) drawn last, on top, in red
            let chosen = hl.path.unwrap_or(0);
            for (i, (nodes, _)) in trace.paths.iter().enumerate() {
                if i == chosen {
                    continue;
                }
                if hl.path.is_none() && i > 4 {
                    break;
                }
                let pts: Vec<Vec3> = nodes
                    .iter()
                    .map(|n| node_position(scene, trace, *n))
                    .collect();
                self.polyline(&pts, false, [0.75, 0.55, 0.85, 0.9], 1.5);
            }
            if let Some((nodes, _)) = trace.paths.get(chosen) {
                let pts: Vec<Vec3> = nodes
                    .iter()
                    .map(|n| node_position(scene, trace, *n))
                    .collect();
                self.polyline(&pts, false, [0.95, 0.15, 0.15, 1.0], 4.0);
            }
        }
    }

    /// An arrow from `p` along `d`: a shaft and two barbs.
    pub fn arrow(&mut self, p: Vec3, d: Vec3, color: [f32; 4], width: f32) {
        let tip = p + d;
        self.line(p, tip, color, width);
        let side = d.any_orthonormal_vector() * d.length() * 0.15;
        self.line(tip, tip - d * 0.25 + side, color, width);
        self.line(tip, tip - d * 0.25 - side, color, width);
    }

    /// Keyframes as ghost robots, local trees and merges as object-centre graphs, the
    /// BiRRT segments, the raw path.
    pub fn planner(
        &mut self,
        scene: &Scene,
        trace: &Trace,
        layers: &Layers,
        cache: &mut MeshCache,
    ) {
        let centre = |q: &[f64]| v(crate::topology::object_center(scene, q).into());
        if layers.keyframes {
            for (ch, i, q) in &trace.keyframes {
                let kept = trace.selected.get(ch).is_some_and(|s| s.contains(i));
                let c = if kept {
                    [0.55, 0.9, 0.55, 0.28]
                } else {
                    [0.7, 0.7, 0.75, 0.12]
                };
                if kept || !trace.selected.contains_key(ch) {
                    self.robot(scene, q, Paint::Tint(c), layers.robot_geometry(), cache);
                }
                self.sphere(centre(q), 0.012, [0.55, 0.9, 0.55, 1.0]);
            }
        }
        if layers.trees {
            for t in &trace.trees {
                let pts: Vec<Vec3> = t.nodes.iter().map(|q| centre(q)).collect();
                for (i, p) in t.parents.iter().enumerate() {
                    if let Some(p) = p {
                        self.line(pts[*p], pts[i], [0.4, 0.85, 0.9, 0.9], 1.0);
                    }
                }
            }
            for (ch, a, b) in &trace.merges {
                if let (Some(qa), Some(qb)) = (
                    trace.selected_keyframe(*ch, *a),
                    trace.selected_keyframe(*ch, *b),
                ) {
                    self.line(centre(qa), centre(qb), [0.95, 0.95, 0.3, 1.0], 3.0);
                }
            }
            let named = |s: &str| -> Option<Vec3> {
                match s {
                    "start" => Some(centre(&scene.start)),
                    "goal" => Some(centre(&scene.goal)),
                    other => {
                        let rest = other.strip_prefix('c')?;
                        let (c, k) = rest.split_once('k')?;
                        let (c, k): (usize, usize) = (c.parse().ok()?, k.parse().ok()?);
                        trace.selected_keyframe(c, k).map(centre)
                    }
                }
            };
            for (i, s) in trace.segments.iter().enumerate() {
                if let (Some(a), Some(b)) = (named(&s.from), named(&s.to)) {
                    let last = i + 1 == trace.segments.len();
                    let color = if s.success {
                        [0.3, 0.95, 0.4, 1.0]
                    } else {
                        [0.95, 0.3, 0.3, 1.0]
                    };
                    self.line(a, b, color, if last { 4.0 } else { 2.0 });
                }
            }
        }
        if layers.trajectory {
            if let Some(raw) = &trace.raw_path {
                let pts: Vec<Vec3> = raw.iter().map(|q| centre(q)).collect();
                self.polyline(&pts, false, [0.95, 0.8, 0.25, 1.0], 3.0);
            }
        }
    }

    /// The trajectory's object-centre curve and the robot at waypoint position `at`
    /// (fractional: interpolated between waypoints).
    pub fn trajectory(
        &mut self,
        scene: &Scene,
        points: &[Vec<f64>],
        at: f64,
        geometry: RobotGeometry,
        cache: &mut MeshCache,
    ) {
        if points.is_empty() {
            return;
        }
        let pts: Vec<Vec3> = points
            .iter()
            .map(|q| v(crate::topology::object_center(scene, q).into()))
            .collect();
        self.polyline(&pts, false, [1.0, 0.85, 0.3, 1.0], 3.0);
        let q = interpolate(points, at);
        let base = [0.85, 0.85, 0.9, 1.0];
        self.robot(scene, &q, Paint::Look { base }, geometry, cache);
    }
}

/// Samples per second of a timed motion as the viewer plays it back and draws it.
pub const PLAYBACK_RATE: f64 = 30.0;

/// What the trajectory layer draws for a planner's result: the timed motion sampled at
/// [`PLAYBACK_RATE`] when there is one (the spline the arm runs, which bends between the
/// waypoints, and one sample per 1/30 s so playback is in real time), with that rate;
/// otherwise the waypoints, and `None`.
pub fn drawn_trajectory(
    report: &crate::planning::PlanReport,
) -> Option<(Vec<Vec<f64>>, Option<f64>)> {
    if let Some(m) = &report.motion {
        let samples: Vec<Vec<f64>> = m.sample(PLAYBACK_RATE).into_iter().map(|s| s.q).collect();
        if samples.len() >= 2 {
            return Some((samples, Some(PLAYBACK_RATE)));
        }
    }
    report.trajectory.as_ref().map(|t| (t.points.clone(), None))
}

/// The configuration at fractional waypoint index `at` (clamped).
pub fn interpolate(points: &[Vec<f64>], at: f64) -> Vec<f64> {
    let n = points.len();
    if n == 1 {
        return points[0].clone();
    }
    let at = at.clamp(0.0, (n - 1) as f64);
    let i = (at.floor() as usize).min(n - 2);
    let s = at - i as f64;
    points[i]
        .iter()
        .zip(&points[i + 1])
        .map(|(a, b)| a + (b - a) * s)
        .collect()
}

/// A convex hull's triangles (parry's hull of the points).
pub fn hull_mesh(points: &[[f64; 3]]) -> MeshData {
    let pts: Vec<Vec3> = points.iter().map(|p| v(*p)).collect();
    if pts.len() < 4 {
        return MeshData::default();
    }
    let (vs, tris) = parry3d::transformation::convex_hull(&pts);
    MeshData {
        positions: vs.iter().map(|p| [p.x, p.y, p.z]).collect(),
        indices: tris.iter().flatten().copied().collect(),
        ..Default::default()
    }
}

/// Normal matrix of an instance transform (inverse transpose of its linear part).
pub fn normal_matrix(m: &Mat4) -> Mat3 {
    Mat3::from_mat4(*m).inverse().transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn window() -> Scene {
        Scene::load(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/window.toml")).unwrap()
    }

    #[test]
    fn layers_parse() {
        let l = Layers::parse("obstacles, channels").unwrap();
        assert!(l.obstacles && l.channels && !l.grid && !l.robot);
        let all = Layers::parse("all").unwrap();
        assert!(all.trees && all.meshes && all.grid);
        let e = Layers::parse("obstacles,chanels").unwrap_err();
        assert!(e.contains("\"chanels\""), "{e}");
    }

    #[test]
    fn the_window_draws_four_bars_and_one_channel() {
        let scene = window();
        let mut trace = Trace::default();
        crate::topology::analyze(&scene, &scene.checker(), &scene.params, 0, &mut trace);
        let mut cache = MeshCache::default();
        let mut list = DrawList::new();
        let layers = Layers::parse("obstacles,channels").unwrap();
        list.obstacles(&scene, &layers, &Highlight::default(), &mut cache);
        list.topology(&scene, &trace, &layers, &Highlight::default());
        assert_eq!(list.instances.len(), 4);
        assert!(list.instances.iter().all(|i| i.shape == Shape::Cube));
        // the top bar: a 0.05 x 0.5 x 0.05 cube at (0.55, 0, 0.675)
        let top = list.instances[0].transform;
        let (s, _, t) = top.to_scale_rotation_translation();
        assert!((s - Vec3::new(0.05, 0.5, 0.05)).length() < 1e-6);
        assert!((t - Vec3::new(0.55, 0.0, 0.675)).length() < 1e-6);
        assert_eq!(list.polygons.len(), 1);
        // the channel lies in the window's plane x = 0.55, within the opening
        for p in &list.polygons[0].points {
            assert!((p.x - 0.55).abs() < 0.03, "{p}");
            assert!(p.y.abs() <= 0.251 && (p.z - 0.45).abs() <= 0.251, "{p}");
        }
    }

    #[test]
    fn proposals_are_drawn_translucent_with_the_obstacles_layer() {
        let scene = window();
        let proposal = |shape: &str, xyz, size, radius| Proposal {
            source: "frame".into(),
            obstacle: "frame".into(),
            spec: crate::scene::file::PartSpec {
                name: Some(format!("{shape}1")),
                shape: shape.into(),
                size,
                radius,
                length: None,
                xyz,
                rpy: [0.0; 3],
            },
            rms: 0.001,
            q90: 0.0015,
            max: 0.002,
        };
        let proposals = [
            proposal("box", [0.3, 0.2, 0.1], Some([0.1, 0.2, 0.3]), None),
            proposal("sphere", [0.0, 0.6, 0.2], None, Some(0.05)),
        ];
        let trace = Trace::default();
        let draw = |layers: &Layers, hover| {
            let view = View {
                scene: &scene,
                trace: &trace,
                layers,
                highlight: &Highlight {
                    proposal: hover,
                    ..Default::default()
                },
                trajectory: None,
                pose: &scene.start,
                pose_paint: Paint::Look { base: ROBOT_COLOR },
                proposals: &proposals,
            };
            DrawList::compose(&view, &mut MeshCache::default())
        };
        let list = draw(&Layers::parse("obstacles").unwrap(), Some(1));
        // the four bars, opaque, then the two proposals over them
        assert_eq!(list.instances.len(), 6);
        assert!(list.instances[..4].iter().all(|i| i.color[3] == 1.0));
        let (b, s) = (&list.instances[4], &list.instances[5]);
        assert_eq!((b.shape, b.color), (Shape::Cube, PROPOSAL_COLOR));
        assert_eq!((s.shape, s.color), (Shape::Sphere, PROPOSAL_HOVER_COLOR));
        // alpha below 1: the renderer's translucent pass, so the scan shows through
        assert!(b.color[3] < 1.0 && s.color[3] < 1.0);
        let (size, _, at) = b.transform.to_scale_rotation_translation();
        assert!((size - Vec3::new(0.1, 0.2, 0.3)).length() < 1e-6, "{size}");
        assert!((at - Vec3::new(0.3, 0.2, 0.1)).length() < 1e-6, "{at}");
        // nothing hovered: both in the proposal colour; obstacles off: none drawn
        let list = draw(&Layers::parse("obstacles").unwrap(), None);
        assert_eq!(list.instances[5].color, PROPOSAL_COLOR);
        assert!(draw(&Layers::parse("grid").unwrap(), None)
            .instances
            .is_empty());
    }

    #[test]
    fn robot_draws_every_link_shape_and_the_object() {
        let scene = window();
        let mut cache = MeshCache::default();
        let mut list = DrawList::new();
        let (white, g) = (Paint::Tint([1.0; 4]), RobotGeometry::Collision);
        list.robot(&scene, &scene.start, white, g, &mut cache);
        let shapes: usize = scene.robot.links.iter().map(|l| l.collision.len()).sum();
        assert!(
            list.instances.len() > shapes,
            "{} <= {shapes}",
            list.instances.len()
        );
        // drawn twice: the hull meshes are made once
        let n = cache.meshes.len();
        list.robot(&scene, &scene.goal, white, g, &mut cache);
        assert_eq!(cache.meshes.len(), n);
        // a wrong-length configuration draws nothing rather than panicking
        let before = list.instances.len();
        list.robot(&scene, &[0.0; 2], white, g, &mut cache);
        assert_eq!(list.instances.len(), before);
    }

    #[test]
    fn the_collision_layer_draws_the_checked_shapes_over_the_look() {
        // the bundled UR5e's visuals are its capsules again, in named colours it never
        // defines: drawn in the base colour, one instance per shape as the collision ones
        let scene = window();
        let mut cache = MeshCache::default();
        let count = |g: RobotGeometry, cache: &mut MeshCache| {
            let mut list = DrawList::new();
            list.robot(
                &scene,
                &scene.start,
                Paint::Look { base: ROBOT_COLOR },
                g,
                cache,
            );
            list.instances
        };
        let visual = count(RobotGeometry::Visual, &mut cache);
        let collision = count(RobotGeometry::Collision, &mut cache);
        let both = count(RobotGeometry::Both, &mut cache);
        let visual_elements: usize = scene.robot.links.iter().map(|l| l.visual.len()).sum();
        assert_eq!(visual_elements, 7);
        assert_eq!(visual.len(), collision.len());
        // both: the look as a ghost, then every collision shape (the object once)
        assert_eq!(both.len(), 2 * visual.len() - 1);
        let overlay = both.iter().filter(|i| i.color == COLLISION_OVERLAY).count();
        assert_eq!(overlay, visual.len() - 1);
        let ghosts = both.iter().filter(|i| i.color[3] == GHOST_ALPHA).count();
        assert_eq!(ghosts, visual.len() - 1);
        assert!(visual.iter().all(|i| i.color[3] == 1.0));
        // the layers pick the geometry
        let mut l = Layers::none();
        l.collision = true;
        assert_eq!(l.robot_geometry(), RobotGeometry::Collision);
        l.robot = true;
        assert_eq!(l.robot_geometry(), RobotGeometry::Both);
        assert_eq!(Layers::default().robot_geometry(), RobotGeometry::Visual);
        assert!(!Layers::default().collision);
        assert!(Layers::parse("all").unwrap().collision);
    }

    #[test]
    fn the_drawn_trajectory_is_the_timed_motion_at_the_playback_rate() {
        use crate::planning::{self, PlanOptions, PlannerKind};
        let scene = window();
        let checker = scene.checker();
        let opts = PlanOptions::new(PlannerKind::RrtConnect, 3);
        let params = scene.params.clone();
        let r = planning::plan(
            &scene,
            &checker,
            &params,
            &opts,
            &mut crate::events::NullObserver,
        );
        assert!(r.success);
        let duration = r.duration_s.unwrap();
        let (samples, rate) = drawn_trajectory(&r).unwrap();
        assert_eq!(rate, Some(PLAYBACK_RATE));
        // one sample per 1/30 s from 0, and the end
        let n = (duration * PLAYBACK_RATE).floor() as usize + 2;
        assert!(
            samples.len() == n || samples.len() == n - 1,
            "{} vs {n}",
            samples.len()
        );
        assert_eq!(samples.first(), Some(&scene.start));
        let last = samples.last().unwrap();
        assert!(last
            .iter()
            .zip(&scene.goal)
            .all(|(a, b)| (a - b).abs() < 1e-9));
        // the motion is what was checked: every sample is valid
        assert!(samples.iter().all(|q| checker.is_valid(q)));
        // without a timed motion, the waypoints
        let mut untimed = r.clone();
        untimed.motion = None;
        let (points, rate) = drawn_trajectory(&untimed).unwrap();
        assert_eq!(rate, None);
        assert_eq!(points, r.trajectory.as_ref().unwrap().points);
    }

    #[test]
    fn interpolate_between_waypoints() {
        let pts = vec![vec![0.0, 0.0], vec![1.0, 2.0], vec![2.0, 2.0]];
        assert_eq!(interpolate(&pts, 0.5), vec![0.5, 1.0]);
        assert_eq!(interpolate(&pts, 2.0), vec![2.0, 2.0]);
        assert_eq!(interpolate(&pts, 9.0), vec![2.0, 2.0]);
        assert_eq!(interpolate(&pts, -1.0), vec![0.0, 0.0]);
    }
}
