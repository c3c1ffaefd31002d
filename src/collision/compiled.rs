//! The fast checker: a scene's collision model compiled once, at load, into flat arrays,
//! and the state and certified edge checks that run on it with no allocation.
//!
//! A state check is forward kinematics into a reused workspace, then, per body shape, one
//! SIMD query of its bounding sphere against the obstacle lanes; only obstacles that come
//! that close are tested against the shape's fitted spheres, and only pairs whose spheres
//! touch go to the exact test (closed-form kernels, parry in the band around contact). Self
//! collision runs the same ladder over the pairs left after pruning.
//!
//! The answer is exact for the model's shapes: the spheres contain their shapes, so they
//! only decide what needs the exact test; the exact test is closed form (in f64 within
//! `narrow::BAND` of contact), a GJK for cylinders near their rim and for hulls, and
//! parry's (behind a distance certificate) for what the GJK leaves within the band. It
//! differs from the reference checker only near contact, where parry's GJK is off.

use super::hull::{self, Hull, Side};
use super::kernels::{point_segment_t, Core};
use super::kinematics::{Chain, Frame};
use super::model::CollisionModel;
use super::motion_bounds;
use super::narrow::{
    certificate_pays, decide, fallback_intersects, lower_bound_rim, lower_bound_to,
    parry_lower_bound, Placed, ShapeKind, BAND,
};
use super::obstacles::ObstacleSet;
use super::spheres::{enclosing_spheres, fit, Sphere};
use crate::robot::Robot;
use glam::{Mat3A, Vec3A};
use parry3d::shape::SharedShape;
use std::cell::RefCell;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};

/// Numbers the compiled models of a process, so that a thread's workspace (shared by every
/// model the thread checks on) knows whose clearances it holds.
static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// One shape of a body, with its spheres (in the shape's frame) and motion bounds.
#[derive(Clone)]
pub struct CShape {
    pub body: usize,
    /// The shape's frame in its key link's frame (fixed joints and the body offset folded in).
    pub local: Frame,
    pub shape: SharedShape,
    pub kind: ShapeKind,
    /// Range in [`Compiled::spheres`].
    pub spheres: std::ops::Range<usize>,
    /// One sphere around all of them.
    pub bound: Sphere,
    /// Per joint: speed bound of any point of the shape (the largest of its spheres').
    pub rates: Vec<f32>,
    /// Whether the shape moves at all (a base link does not).
    pub moves: bool,
    /// The degrees of freedom that move it, from the base to its link.
    pub dofs: Vec<usize>,
}

/// A self-collision pair of shapes, with the joints that move one relative to the other.
#[derive(Clone, Debug)]
pub struct ShapePair {
    pub a: usize,
    pub b: usize,
    /// Per joint: speed bound of the pair's relative motion (0 for joints both hang from).
    pub rates: Vec<f32>,
}

/// Where a state collides: a body against an obstacle part, or two bodies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hit {
    Obstacle { body: usize, obstacle: usize },
    SelfPair { a: usize, b: usize },
}

#[derive(Clone)]
pub struct Compiled {
    pub shapes: Vec<CShape>,
    pub spheres: Vec<Sphere>,
    /// Per sphere: its shape.
    pub sphere_shape: Vec<u32>,
    /// Per sphere, per joint (row-major): speed bounds.
    pub sphere_rates: Vec<f32>,
    pub obstacles: ObstacleSet,
    pub pairs: Vec<ShapePair>,
    /// Per body: the chain's key link it rides on.
    pub body_link: Vec<usize>,
    pub chain: Chain,
    dof: usize,
    /// Body pairs dropped from the self-collision checks: proven never to collide within
    /// the joint limits.
    pub pruned: Vec<(usize, usize)>,
    /// Per shape: its hull, for the hull kernel (`hull.rs`), when it is a convex polyhedron.
    pub hulls: Vec<Option<Hull>>,
    /// Per body: its shapes (consecutive in [`Compiled::shapes`]) and, when there are
    /// several, one sphere around all of theirs in its key link's frame. A mesh body made
    /// of several convex pieces (a gripper finger of four) is then ruled out against an
    /// obstacle or another body by one test instead of one per piece.
    pub body_shapes: Vec<std::ops::Range<usize>>,
    pub body_bound: Vec<Option<Sphere>>,
    /// Runs of [`Compiled::pairs`] that join the same two bodies: (body a, body b, range).
    pub pair_groups: Vec<(usize, usize, std::ops::Range<usize>)>,
    /// This model's number, which keys the thread's kept clearances (`kept.rs`). Edit a
    /// clone, never a model that has been checked on: a clone takes a new number.
    id: ModelId,
}

/// A compiled model's number in this process. A clone takes a new one, so that a clone
/// whose public fields are then edited (a test's hulls) never reads blocks kept for the
/// model it came from.
#[derive(Debug, PartialEq, Eq)]
struct ModelId(u64);

impl ModelId {
    fn new() -> ModelId {
        ModelId(NEXT_ID.fetch_add(1, Ordering::Relaxed))
    }
}

impl Clone for ModelId {
    fn clone(&self) -> ModelId {
        ModelId::new()
    }
}

/// How far below the distance a clearance's GJK bound may stop, relative to the distance.
/// A clearance only decides whether an interval of a certified edge is split, and GJK
/// closes its last fraction of the gap slowly (a hull's face against a box's): stopping
/// within a quarter of the distance measured 0.8x the Jaco's RRT-Connect time, for 1 %
/// more states evaluated.
const LOWER_REL: f32 = 0.25;

/// The other shape of a hull kernel query.
#[derive(Clone, Copy)]
enum Other {
    Shape(usize),
    Obstacle(usize),
}

/// Scratch memory of one thread: link frames, shape poses, placed shapes and world sphere
/// centres, computed lazily per state.
///
/// What is computed for a state is stamped with that state's number (`epoch`, raised by
/// every [`Compiled::pose`]), so posing a new state invalidates everything at once without
/// touching the per-shape arrays: the check of a state that needs two shapes pays for two.
#[derive(Default)]
pub struct Workspace {
    frames: Vec<Frame>,
    /// The posed state's number; a stamp equal to it marks a value computed for this state.
    epoch: u32,
    /// Per shape: world rotation and position (f32), and parry's pose of it when asked.
    rot: Vec<Mat3A>,
    pos: Vec<Vec3A>,
    pose: Vec<Option<parry3d::math::Pose>>,
    bound_c: Vec<Vec3A>,
    /// Per shape: the state its frame, parry pose, placed shape and sphere centres were
    /// computed for.
    frame_at: Vec<u32>,
    pose_at: Vec<u32>,
    placed_at: Vec<u32>,
    spheres_at: Vec<u32>,
    placed: Vec<Option<Placed>>,
    sphere_c: Vec<Vec3A>,
    /// Per shape: the hull vertex its last support point was found at (kept across states:
    /// the hill climb starts there).
    hint: Vec<u32>,
    q: Vec<f64>,
    delta: Vec<f64>,
    /// World axes of the revolute joints at the posed state, and per sphere and joint the
    /// distance of the sphere's farthest point from that axis at the sweep's two ends (two
    /// blocks: end, start).
    axes: Vec<Option<(Vec3A, Vec3A)>>,
    axis_d: Vec<f32>,
    sphere_travel: Vec<f32>,
    shape_travel: Vec<f32>,
    pair_travel: Vec<f32>,
    /// Evaluated states of the edge being certified (their parameter), their clearances
    /// (one block per state: spheres, then self pairs), the intervals left to certify, and
    /// candidate obstacles of one query.
    evals: Vec<f64>,
    clear_arena: Vec<f32>,
    /// Item lists (sphere k, or spheres + pair i) of the intervals, one run each.
    items: Vec<u32>,
    queue: VecDeque<(usize, usize, std::ops::Range<usize>)>,
    cands: Vec<u32>,
    /// The shapes whose travel a sweep tightens (those of the items that fail it whole),
    /// and a mark per shape while they are listed.
    tight: Vec<u32>,
    tight_mark: Vec<bool>,
    /// Clearance blocks of states proven free (the ends of proven sweeps), per model: a
    /// planner's next edge often starts at one (`kept.rs`).
    kept: super::kept::Kept,
}

/// The largest travel of a shape or self pair over the sweep (as last computed in `ws`).
#[inline]
fn max_travel(ws: &Workspace) -> f64 {
    ws.shape_travel
        .iter()
        .chain(&ws.pair_travel)
        .cloned()
        .fold(0.0f32, f32::max) as f64
}

/// The kernels' lower bound and rim ([`lower_bound_rim`]) for a clearance, or none
/// (-inf, inf) where a shape has no kernel, or only a hull's box: the hull's GJK, which
/// follows, is done with its first support points where the box is clear by the horizon,
/// and where it is not the box's bound is wasted (measured: the mesh robots' plans were
/// 1-3 % slower with it). The state check uses the box ([`Compiled::shapes_touch`]).
#[inline]
fn kernel_bound(a: &Placed, b: &Placed, horizon: f32) -> (f32, f32) {
    if a.loose || b.loose {
        return (f32::NEG_INFINITY, f32::INFINITY);
    }
    lower_bound_rim(a, b, horizon).unwrap_or((f32::NEG_INFINITY, f32::INFINITY))
}

/// Shape `s` as placed by [`Compiled::place`] for the posed state.
#[inline]
fn placed_of(ws: &Workspace, s: usize) -> &Placed {
    ws.placed[s].as_ref().expect("placed for this state")
}

thread_local! {
    static WORKSPACE: RefCell<Workspace> = RefCell::new(Workspace::default());
}

/// Runs `f` with this thread's workspace (one per thread, grown once, reused by every check).
pub fn with_workspace<T>(f: impl FnOnce(&mut Workspace) -> T) -> T {
    WORKSPACE.with(|w| match w.try_borrow_mut() {
        Ok(mut ws) => f(&mut ws),
        // re-entered (a check from inside a check): a fresh one, rare and correct
        Err(_) => f(&mut Workspace::default()),
    })
}

/// Forgets the clearances this thread kept for proven states (`kept.rs`), so that what
/// follows evaluates the states a fresh thread would.
pub fn forget_kept() {
    with_workspace(|ws| ws.kept.forget());
}

/// A motion through joint space, parameterised by s in [0, 1], that the certified check can
/// prove free: its end points, its state at any s, and a bound on each joint's speed
/// |dq_j/ds| over the whole of it. A straight edge is one; a timed trajectory's polynomial
/// segment (`trajectory.rs`) is another.
pub trait Sweep {
    fn start(&self) -> &[f64];
    fn end(&self) -> &[f64];
    /// The state at `s`, written into `q` (cleared first).
    fn at(&self, s: f64, q: &mut Vec<f64>);
    /// Per joint, a bound on |dq_j/ds| over s in [0, 1], written into `out` (cleared first).
    fn speed_bounds(&self, out: &mut Vec<f64>);
}

/// The straight joint-space edge a -> b.
pub struct Straight<'a> {
    pub a: &'a [f64],
    pub b: &'a [f64],
}

impl Sweep for Straight<'_> {
    fn start(&self) -> &[f64] {
        self.a
    }
    fn end(&self) -> &[f64] {
        self.b
    }
    fn at(&self, s: f64, q: &mut Vec<f64>) {
        q.clear();
        q.extend(self.a.iter().zip(self.b).map(|(x, y)| x + (y - x) * s));
    }
    fn speed_bounds(&self, out: &mut Vec<f64>) {
        out.clear();
        out.extend(self.a.iter().zip(self.b).map(|(x, y)| (y - x).abs()));
    }
}

/// Shapes with more spheres than this test each obstacle near them with one kernel bound
/// before their spheres' distances (the certified check's clearances).
const KERNEL_FIRST_SPHERES: usize = 4;

/// The point of a kernel core nearest to `p`, where the GJK's first direction from a shape
/// centred at `p` points: towards a long bar's or a wall's nearest point rather than its
/// centre, so the first support points' certificate is nearly the distance.
#[inline]
fn nearest(c: &Core, p: Vec3A) -> Vec3A {
    match *c {
        Core::Point(q) => q,
        Core::Segment(a, b) => a + (b - a) * point_segment_t(p, a, b).1,
        Core::Box(o) => o.c + o.axes * o.to_local(p).clamp(-o.half, o.half),
    }
}

/// A placed cylinder as a GJK side (its own support map, no radius apart); `None` for any
/// other shape, or a cylinder too short to have an axis.
#[inline]
fn cylinder_side(p: &Placed) -> Option<Side<'static>> {
    p.end_balls?;
    let Core::Segment(a, b) = p.outer else {
        return None;
    };
    let half = 0.5 * (b - a);
    let h = half.length();
    (h > 1e-9).then(|| Side::Cylinder {
        c: 0.5 * (a + b),
        u: half / h,
        h,
        r: p.radius,
    })
}

/// A placed shape that is not a hull as a GJK side, with the radius that sweeps it: a
/// cylinder, or a shape the kernels hold exactly (ball, capsule, box); `None` otherwise.
#[inline]
fn kernel_side(p: &Placed) -> Option<(Side<'static>, f32)> {
    if p.exact && !p.opaque {
        return Some((Side::Core(p.outer), p.radius));
    }
    cylinder_side(p).map(|c| (c, 0.0))
}

impl Compiled {
    pub fn new(model: &CollisionModel, robot: &Robot) -> Compiled {
        let dof = robot.dof();
        let mut shapes = Vec::new();
        let mut spheres = Vec::new();
        let mut sphere_rates = Vec::new();
        let mut body_link = Vec::new();
        let mut body_shapes: Vec<std::ops::Range<usize>> = Vec::new();
        let chain = Chain::new(robot, &model.base);
        // joints each body hangs from, base first
        let chain_dofs = |link: usize| -> Vec<usize> {
            robot
                .chain_to(link)
                .into_iter()
                .filter_map(|j| robot.joint_dof[j])
                .collect()
        };
        for (bi, body) in model.bodies.iter().enumerate() {
            let (key, link_offset) = chain.anchor(body.link);
            body_link.push(key);
            let first = shapes.len();
            for s in &body.shapes {
                let in_link = crate::math::to_parry(&body.offset) * s.local;
                let fitted = fit(&s.shape);
                let start = spheres.len();
                let m = glam::Mat3A::from_quat(in_link.rotation);
                let t: Vec3A = in_link.translation.into();
                let mut max_rates = vec![0.0f32; dof];
                for sp in &fitted {
                    // the sphere's centre in the link frame, for its motion bound
                    let c_link = t + m * sp.c;
                    let rates = motion_bounds::sphere_rates(
                        robot,
                        body.link,
                        nalgebra::Vector3::new(c_link.x as f64, c_link.y as f64, c_link.z as f64),
                        sp.r as f64,
                    );
                    for (j, r) in rates.iter().enumerate() {
                        // f32 rounding of the centre: a micrometre on the bound
                        let r = (*r as f32) * (1.0 + 1e-6) + 1e-6;
                        sphere_rates.push(r);
                        max_rates[j] = max_rates[j].max(r);
                    }
                    spheres.push(*sp);
                }
                let bound = enclosing_spheres(&fitted);
                let moves = max_rates.iter().any(|&r| r > 0.0);
                let shape_local = Frame {
                    rot: Mat3A::from_quat(s.local.rotation.normalize()),
                    pos: s.local.translation.into(),
                };
                shapes.push(CShape {
                    body: bi,
                    local: link_offset
                        .mul(&Frame::from_pose(&body.offset))
                        .mul(&shape_local),
                    shape: s.shape.clone(),
                    kind: ShapeKind::of(&s.shape),
                    spheres: start..spheres.len(),
                    bound,
                    rates: max_rates,
                    moves,
                    dofs: chain_dofs(body.link),
                });
            }
            body_shapes.push(first..shapes.len());
        }
        let mut pairs = Vec::new();
        for &(ba, bb) in &model.self_pairs {
            let (ca, cb) = (
                chain_dofs(model.bodies[ba].link),
                chain_dofs(model.bodies[bb].link),
            );
            for sa in body_shapes[ba].clone() {
                for sb in body_shapes[bb].clone() {
                    let rates = (0..dof)
                        .map(|j| {
                            if ca.contains(&j) && cb.contains(&j) {
                                0.0 // both move together: no relative motion from j
                            } else {
                                shapes[sa].rates[j] + shapes[sb].rates[j]
                            }
                        })
                        .collect();
                    pairs.push(ShapePair {
                        a: sa,
                        b: sb,
                        rates,
                    });
                }
            }
        }
        let obstacles = ObstacleSet::new(
            model
                .obstacles
                .iter()
                .map(|o| (o.pose, o.shape.clone()))
                .collect(),
        );
        let sphere_shape = shapes
            .iter()
            .enumerate()
            .flat_map(|(i, s)| s.spheres.clone().map(move |_| i as u32))
            .collect();
        let hulls = shapes.iter().map(|s| Hull::of(&s.shape)).collect();
        let body_bound = body_shapes
            .iter()
            .map(|mine| {
                (mine.len() > 1).then(|| {
                    // each shape's bounding sphere in the key link's frame, then one around
                    // them all
                    let in_link: Vec<Sphere> = mine
                        .clone()
                        .map(|i| {
                            let sh: &CShape = &shapes[i];
                            Sphere {
                                c: sh.local.pos + sh.local.rot * sh.bound.c,
                                r: sh.bound.r,
                            }
                        })
                        .collect();
                    enclosing_spheres(&in_link)
                })
            })
            .collect();
        let mut c = Compiled {
            body_shapes,
            body_bound,
            pair_groups: Vec::new(),
            hulls,
            shapes,
            spheres,
            sphere_shape,
            sphere_rates,
            obstacles,
            pairs,
            body_link,
            chain,
            dof,
            pruned: Vec::new(),
            id: ModelId::new(),
        };
        // self pairs that can never collide within the joint limits go (proven, prune.rs)
        let never = super::prune::prove_pairs(&c, robot);
        let pairs = std::mem::take(&mut c.pairs);
        for (p, never) in pairs.into_iter().zip(never) {
            if never {
                c.pruned.push((c.shapes[p.a].body, c.shapes[p.b].body));
            } else {
                c.pairs.push(p);
            }
        }
        for (i, p) in c.pairs.iter().enumerate() {
            let bodies = (c.shapes[p.a].body, c.shapes[p.b].body);
            match c.pair_groups.last_mut() {
                Some((a, b, range)) if (*a, *b) == bodies => range.end = i + 1,
                _ => c.pair_groups.push((bodies.0, bodies.1, i..i + 1)),
            }
        }
        c
    }

    /// A sphere around every shape of body `b` at the posed state: its sphere around its
    /// shapes, or its one shape's bounding sphere.
    #[inline]
    fn reach(&self, ws: &mut Workspace, b: usize) -> (Vec3A, f32) {
        if let Some(sphere) = self.body_sphere(ws, b) {
            return sphere;
        }
        let s = self.body_shapes[b].start;
        self.frame(ws, s);
        (ws.bound_c[s], self.shapes[s].bound.r)
    }

    /// The world centre and radius of body `b`'s sphere around its shapes, when it has
    /// several (at the posed state).
    #[inline]
    fn body_sphere(&self, ws: &Workspace, b: usize) -> Option<(Vec3A, f32)> {
        let s = self.body_bound[b]?;
        let f = &ws.frames[self.body_link[b]];
        Some((f.pos + f.rot * s.c, s.r))
    }

    /// Sets up `ws` for configuration `q`: link frames now, each shape's frame (and
    /// bounding centre) when first asked, so a state that needs two shapes poses two.
    #[inline]
    pub fn pose(&self, ws: &mut Workspace, q: &[f64]) {
        self.chain.world(q, &mut ws.frames);
        let n = self.shapes.len();
        if ws.frame_at.len() < n {
            // first use (or a bigger model): grown once
            ws.rot.resize(n, Mat3A::IDENTITY);
            ws.pos.resize(n, Vec3A::ZERO);
            ws.bound_c.resize(n, Vec3A::ZERO);
            ws.pose.resize(n, None);
            ws.placed.resize(n, None);
            ws.hint.resize(n, 0);
            for stamps in [
                &mut ws.frame_at,
                &mut ws.pose_at,
                &mut ws.placed_at,
                &mut ws.spheres_at,
            ] {
                stamps.resize(n, 0);
            }
        }
        if ws.sphere_c.len() < self.spheres.len() {
            ws.sphere_c.resize(self.spheres.len(), Vec3A::ZERO);
        }
        // a new state: every stamp is now stale (stamps start at 0, states at 1)
        ws.epoch = ws.epoch.wrapping_add(1);
        if ws.epoch == 0 {
            for stamps in [
                &mut ws.frame_at,
                &mut ws.pose_at,
                &mut ws.placed_at,
                &mut ws.spheres_at,
            ] {
                stamps.fill(0);
            }
            ws.epoch = 1;
        }
    }

    /// Runs `f` on the GJK's sides for shape `s` and `other` (placed at the posed state), the
    /// direction from one to the other and the sum of their radii: `None` unless one of them
    /// is a hull or a cylinder and the other one too, or a shape the kernels hold exactly (a
    /// ball, capsule or box).
    #[inline]
    fn with_sides<R>(
        &self,
        ws: &mut Workspace,
        s: usize,
        other: Other,
        f: impl FnOnce(&mut Side, &mut Side, Vec3A, f32) -> R,
    ) -> Option<R> {
        let o_hull = match other {
            Other::Shape(b) => self.hulls[b].as_ref(),
            Other::Obstacle(_) => None,
        };
        let o_cylinder = match other {
            Other::Shape(b) => matches!(self.shapes[b].kind, ShapeKind::Cylinder { .. }),
            // only a cylinder's placed shape has end balls
            Other::Obstacle(o) => self.obstacles.parts[o].placed.end_balls.is_some(),
        };
        let s_hull = self.hulls[s].as_ref();
        let s_cylinder = matches!(self.shapes[s].kind, ShapeKind::Cylinder { .. });
        if s_hull.is_none() && o_hull.is_none() && !s_cylinder && !o_cylinder {
            return None;
        }
        self.frame(ws, s);
        let (mut ha, mut hb) = (ws.hint[s], 0u32);
        let mut radius = 0.0;
        let mut a = match s_hull {
            Some(h) => Side::Hull {
                hull: h,
                m: ws.rot[s],
                t: ws.pos[s],
                hint: &mut ha,
            },
            None => {
                self.place(ws, s);
                let (side, r) = kernel_side(placed_of(ws, s))?;
                radius += r;
                side
            }
        };
        let (b_centre, b_side) = match other {
            Other::Shape(b) => {
                self.frame(ws, b);
                hb = ws.hint[b];
                match o_hull {
                    Some(h) => (
                        ws.bound_c[b],
                        Side::Hull {
                            hull: h,
                            m: ws.rot[b],
                            t: ws.pos[b],
                            hint: &mut hb,
                        },
                    ),
                    None => {
                        self.place(ws, b);
                        let p = placed_of(ws, b);
                        let (side, r) = kernel_side(p)?;
                        radius += r;
                        (nearest(&p.outer, ws.bound_c[s]), side)
                    }
                }
            }
            Other::Obstacle(o) => {
                let p = &self.obstacles.parts[o].placed;
                let (side, r) = kernel_side(p)?;
                radius += r;
                (nearest(&p.outer, ws.bound_c[s]), side)
            }
        };
        let mut b = b_side;
        let out = f(&mut a, &mut b, b_centre - ws.bound_c[s], radius);
        ws.hint[s] = ha;
        if let Other::Shape(b) = other {
            if o_hull.is_some() {
                ws.hint[b] = hb;
            }
        }
        Some(out)
    }

    /// Rounding scale of a hull kernel query: how far its shapes are from the origin.
    #[inline]
    fn scale(&self, ws: &Workspace, s: usize, other: Other) -> f32 {
        ws.pos[s].length()
            + match other {
                Other::Shape(b) => ws.pos[b].length(),
                Other::Obstacle(o) => self.obstacles.parts[o].pose.translation.length(),
            }
    }

    /// Poses shape `s` at the current state, once.
    #[inline]
    fn frame(&self, ws: &mut Workspace, s: usize) {
        if ws.frame_at[s] == ws.epoch {
            return;
        }
        let sh = &self.shapes[s];
        let f = ws.frames[self.body_link[sh.body]].mul(&sh.local);
        ws.rot[s] = f.rot;
        ws.pos[s] = f.pos;
        ws.bound_c[s] = f.pos + f.rot * sh.bound.c;
        ws.frame_at[s] = ws.epoch;
    }

    /// parry's pose of shape `s` (for the fallback tests), made when first asked.
    #[inline]
    fn parry_pose(&self, ws: &mut Workspace, s: usize) -> parry3d::math::Pose {
        self.frame(ws, s);
        if ws.pose_at[s] != ws.epoch {
            ws.pose[s] = Some(parry3d::math::Pose::from_parts(
                ws.pos[s].into(),
                glam::Quat::from_mat3a(&ws.rot[s]).normalize(),
            ));
            ws.pose_at[s] = ws.epoch;
        }
        ws.pose[s].expect("stamped with this state")
    }

    #[inline]
    fn sphere_centres(&self, ws: &mut Workspace, s: usize) {
        if ws.spheres_at[s] == ws.epoch {
            return;
        }
        self.frame(ws, s);
        let (m, t) = (ws.rot[s], ws.pos[s]);
        for k in self.shapes[s].spheres.clone() {
            ws.sphere_c[k] = t + m * self.spheres[k].c;
        }
        ws.spheres_at[s] = ws.epoch;
    }

    /// Places shape `s` for the kernels at the posed state, once; [`placed_of`] reads it
    /// (by reference: a placed shape is a few hundred bytes, and copies of it were a
    /// measurable part of a state check).
    #[inline]
    fn place(&self, ws: &mut Workspace, s: usize) {
        if ws.placed_at[s] == ws.epoch {
            return;
        }
        self.frame(ws, s);
        let (m, t) = (ws.rot[s], ws.pos[s]);
        ws.placed[s] = Some(match &self.hulls[s] {
            Some(h) => Placed::around(h.bx.0, h.bx.1, m, t),
            None => Placed::at(&self.shapes[s].kind, m, t),
        });
        ws.placed_at[s] = ws.epoch;
    }

    /// Does shape `s` touch obstacle `o` at the posed state?
    #[inline]
    fn shape_hits_obstacle(&self, ws: &mut Workspace, s: usize, o: usize) -> bool {
        let sh = &self.shapes[s];
        let ob = &self.obstacles.parts[o];
        self.place(ws, s);
        if let Some(hit) = decide(placed_of(ws, s), &ob.placed) {
            return hit;
        }
        // left open (near contact, or a hull): the spheres may still rule it out before parry
        if sh.spheres.len() > 1 {
            self.sphere_centres(ws, s);
            let near = sh
                .spheres
                .clone()
                .any(|k| ob.point_distance(ws.sphere_c[k]) <= self.spheres[k].r + BAND);
            if !near {
                return false;
            }
        }
        if let Some(Some(hit)) = self.with_sides(ws, s, Other::Obstacle(o), hull::decide) {
            return hit;
        }
        let p = self.parry_pose(ws, s);
        fallback_intersects(&p, &sh.shape, &ob.pose, &ob.shape)
    }

    /// Do shapes `a` and `b` touch at the posed state?
    #[inline]
    pub(crate) fn shapes_touch(&self, ws: &mut Workspace, a: usize, b: usize) -> bool {
        let (sa, sb) = (&self.shapes[a], &self.shapes[b]);
        let reach = sa.bound.r + sb.bound.r + BAND;
        self.frame(ws, a);
        self.frame(ws, b);
        if (ws.bound_c[a] - ws.bound_c[b]).length_squared() > reach * reach {
            return false;
        }
        self.place(ws, a);
        self.place(ws, b);
        // closed-form kernels are cheaper than the fitted spheres; the spheres filter only
        // what would go to parry
        if let Some(hit) = decide(placed_of(ws, a), placed_of(ws, b)) {
            return hit;
        }
        if sa.spheres.len() > 1 || sb.spheres.len() > 1 {
            self.sphere_centres(ws, a);
            self.sphere_centres(ws, b);
            let near = sa.spheres.clone().any(|i| {
                sb.spheres.clone().any(|k| {
                    let r = self.spheres[i].r + self.spheres[k].r + BAND;
                    (ws.sphere_c[i] - ws.sphere_c[k]).length_squared() <= r * r
                })
            });
            if !near {
                return false;
            }
        }
        if let Some(Some(hit)) = self.with_sides(ws, a, Other::Shape(b), hull::decide) {
            return hit;
        }
        let (qa, qb) = (self.parry_pose(ws, a), self.parry_pose(ws, b));
        fallback_intersects(&qa, &sa.shape, &qb, &sb.shape)
    }

    /// A lower bound on the distance from shape `s` to obstacle `o` at the posed state: the
    /// kernels' bound, raised by a certificate (the GJK's, else parry's) where that can
    /// matter (below `horizon`, and within the kernels' slack: near a cylinder's end or a
    /// hull). Past `horizon` the bound may stop short of the distance: callers need no more.
    fn obstacle_lower_bound(&self, ws: &mut Workspace, s: usize, o: usize, horizon: f32) -> f32 {
        let ob = &self.obstacles.parts[o];
        self.place(ws, s);
        let pl = placed_of(ws, s);
        let (lb, rim) = kernel_bound(pl, &ob.placed, horizon);
        if certificate_pays(pl, &ob.placed, lb, rim, horizon) {
            let scale = self.scale(ws, s, Other::Obstacle(o));
            let gjk = |a: &mut Side, b: &mut Side, d, r| {
                hull::lower_bound(a, b, d, r, scale, horizon, LOWER_REL)
            };
            if let Some(h) = self.with_sides(ws, s, Other::Obstacle(o), gjk) {
                return lb.max(h);
            }
            let p = self.parry_pose(ws, s);
            lb.max(parry_lower_bound(
                &p,
                &self.shapes[s].shape,
                &ob.pose,
                &ob.shape,
            ))
        } else {
            lb
        }
    }

    /// A lower bound on the distance between shapes `a` and `b` at the posed state, at least
    /// `floor` (a bound already known): the kernels', raised by a certificate as in
    /// [`Compiled::obstacle_lower_bound`].
    pub(crate) fn pair_lower_bound(
        &self,
        ws: &mut Workspace,
        a: usize,
        b: usize,
        floor: f32,
        horizon: f32,
    ) -> f32 {
        self.place(ws, a);
        self.place(ws, b);
        let (pa, pb) = (placed_of(ws, a), placed_of(ws, b));
        let (lb, rim) = kernel_bound(pa, pb, horizon);
        let lb = floor.max(lb);
        if certificate_pays(pa, pb, lb, rim, horizon) {
            let scale = self.scale(ws, a, Other::Shape(b));
            let gjk = |x: &mut Side, y: &mut Side, d, r| {
                hull::lower_bound(x, y, d, r, scale, horizon, LOWER_REL)
            };
            if let Some(h) = self.with_sides(ws, a, Other::Shape(b), gjk) {
                return lb.max(h);
            }
            let (qa, qb) = (self.parry_pose(ws, a), self.parry_pose(ws, b));
            let (sa, sb) = (&self.shapes[a].shape, &self.shapes[b].shape);
            lb.max(parry_lower_bound(&qa, sa, &qb, sb))
        } else {
            lb
        }
    }

    /// The first collision at the posed state: bodies against obstacles first, then the
    /// self-collision pairs.
    #[inline]
    pub fn first_hit(&self, ws: &mut Workspace) -> Option<Hit> {
        for b in 0..self.body_shapes.len() {
            if let Some((c, r)) = self.body_sphere(ws, b) {
                if !self.obstacles.within(c, r + BAND, |_| true) {
                    continue; // no piece of this body comes near an obstacle
                }
            }
            if let Some(hit) = self.body_hits_obstacle(ws, b) {
                return Some(hit);
            }
        }
        for (ba, bb, range) in &self.pair_groups {
            // several shape pairs: the two bodies' spheres first (one pair is tested by
            // shapes_touch's own bounding spheres)
            if range.len() > 1 {
                let ((ca, ra), (cb, rb)) = (self.reach(ws, *ba), self.reach(ws, *bb));
                let reach = ra + rb + BAND;
                if (ca - cb).length_squared() > reach * reach {
                    continue;
                }
            }
            for p in &self.pairs[range.clone()] {
                if self.shapes_touch(ws, p.a, p.b) {
                    return Some(Hit::SelfPair {
                        a: self.shapes[p.a].body,
                        b: self.shapes[p.b].body,
                    });
                }
            }
        }
        None
    }

    /// The first obstacle that a shape of body `b` touches at the posed state.
    #[inline]
    fn body_hits_obstacle(&self, ws: &mut Workspace, b: usize) -> Option<Hit> {
        for s in self.body_shapes[b].clone() {
            self.frame(ws, s);
            let (c, r) = (ws.bound_c[s], self.shapes[s].bound.r + BAND);
            let mut found = None;
            self.obstacles.within(c, r, |o| {
                let hit = self.shape_hits_obstacle(ws, s, o as usize);
                if hit {
                    found = Some(o as usize);
                }
                hit
            });
            if let Some(o) = found {
                return Some(Hit::Obstacle {
                    body: self.shapes[s].body,
                    obstacle: o,
                });
            }
        }
        None
    }

    /// Is every state of the sweep free (a straight edge: [`Straight`])? Its start is
    /// assumed valid; its end is checked first. Returns the sweep's parameter `s` of a proven
    /// collision, or of the place where the clearance ran out (within `min_clearance` of
    /// contact, or after `max_steps` evaluated states), and the number of states evaluated.
    ///
    /// Bisection on clearances at the ends of each interval: a point of sphere i moves at
    /// most `T_i * len` over an interval of length `len` (its per-joint rates times the
    /// sweep's per-joint speed bounds; for a straight edge, the joint motion), so if its
    /// clearances at the two ends add up to more than that (plus twice `min_clearance`), it
    /// stays clear throughout. The rates hold in every configuration, so the bound holds on
    /// any curve whose joint speeds the sweep bounds, not only on straight edges. Each
    /// evaluated state serves both intervals it bounds, so an edge costs one state per split,
    /// and a state near contact uses the exact kernels' distance of its shape where the
    /// sphere is too fat.
    pub fn certified_sweep<S: Sweep + ?Sized>(
        &self,
        ws: &mut Workspace,
        sweep: &S,
        min_clearance: f64,
        max_steps: usize,
    ) -> (Option<f64>, u64) {
        let (a, b) = (sweep.start(), sweep.end());
        self.pose(ws, b);
        if self.first_hit(ws).is_some() {
            return (Some(1.0), 1);
        }
        sweep.speed_bounds(&mut ws.delta);
        self.load_time_travel(ws);
        let max_travel = max_travel(ws);
        if max_travel <= 0.0 {
            return (None, 1);
        }
        let m = min_clearance as f32;
        ws.clear_arena.clear();
        ws.evals.clear();
        // what can collide on this edge: spheres that move, and pairs that move apart
        ws.items.clear();
        for (k, &t) in ws.sphere_travel.iter().enumerate() {
            if t > 0.0 {
                ws.items.push(k as u32);
            }
        }
        let n = self.spheres.len();
        for (i, &t) in ws.pair_travel.iter().enumerate() {
            if t > 0.0 {
                ws.items.push((n + i) as u32);
            }
        }
        let all = 0..ws.items.len();
        // the end state is posed already; then the start (their clearances capped by the
        // load-time travel, which only makes them more than enough)
        if self.clearances(ws, m, 1.0, all.clone()).is_err() {
            return (Some(1.0), 1);
        }
        ws.evals.push(1.0);
        let block = self.spheres.len() + self.pairs.len();
        // the start's clearances: those kept when it was a proven end (the state's, whatever
        // edge they were capped for), else computed
        let reused = self.reuse_start(ws, a, block, all.clone());
        if !reused {
            self.pose(ws, a);
            if self.clearances(ws, m, 1.0, all.clone()).is_err() {
                return (Some(f64::MIN_POSITIVE), 2);
            }
        }
        ws.evals.push(0.0);
        let mut steps = if reused { 1 } else { 2 };
        // proven by its two ends alone: done; else the travel is tightened with both ends'
        // distances to the joint axes before any split
        let whole = self.interval_failing(ws, block, 0, 1.0, m, all.clone());
        if whole.is_empty() {
            self.keep_end(ws, b, block);
            return (None, steps);
        }
        // the shapes of the items that fail the whole edge: only they get tightened travel
        // (the others are clear on all of it, and every later interval tests a subset)
        let mut tight = std::mem::take(&mut ws.tight);
        tight.clear();
        ws.tight_mark.clear();
        ws.tight_mark.resize(self.shapes.len(), false);
        let n = self.spheres.len();
        for idx in whole {
            let it = ws.items[idx] as usize;
            let (x, y) = if it < n {
                let s = self.sphere_shape[it] as usize;
                (s, s)
            } else {
                (self.pairs[it - n].a, self.pairs[it - n].b)
            };
            for s in [x, y] {
                if !ws.tight_mark[s] {
                    ws.tight_mark[s] = true;
                    tight.push(s as u32);
                }
            }
        }
        ws.items.truncate(all.end);
        // both ends' axis distances (only edges that need a split pay for this): the posed
        // one first, then the other
        if reused {
            self.axis_distances(ws, 0, &tight);
            self.pose(ws, a);
            self.axis_distances(ws, 1, &tight);
        } else {
            self.axis_distances(ws, 1, &tight);
            self.pose(ws, b);
            self.axis_distances(ws, 0, &tight);
        }
        self.tighten_travel(ws, &tight);
        ws.tight = tight;
        let mut queue = std::mem::take(&mut ws.queue);
        queue.clear();
        queue.push_back((1, 0, all));
        let mut result = None;
        while let Some((e0, e1, items)) = queue.pop_front() {
            let (s0, s1) = (ws.evals[e0], ws.evals[e1]);
            let len = (s1 - s0) as f32;
            // the items this interval does not clear; the others are clear on all of it
            let failing = self.interval_failing(ws, e0 * block, e1 * block, len, m, items);
            if failing.is_empty() {
                continue;
            }
            let sm = 0.5 * (s0 + s1);
            // the give-up test on the failing items' tightened travel: an interval that still
            // fails when their travel over it is under 2 * min_clearance has both ends within
            // 4 * min_clearance of contact (for each of them), which is what min_clearance
            // refuses
            let travel = self.largest_travel(ws, failing.clone()) as f64;
            if travel * (s1 - s0) <= 2.0 * min_clearance || steps as usize >= max_steps {
                // too close to contact to prove anything finer, or out of steps
                result = Some(sm);
                break;
            }
            steps += 1;
            let mut q = std::mem::take(&mut ws.q);
            sweep.at(sm, &mut q);
            self.pose(ws, &q);
            ws.q = q;
            // this state bounds intervals half as long as this one: that is all it needs
            if self.clearances(ws, m, 0.5 * len, failing.clone()).is_err() {
                result = Some(sm);
                break;
            }
            let em = ws.evals.len();
            ws.evals.push(sm);
            queue.push_back((e0, em, failing.clone()));
            queue.push_back((em, e1, failing));
        }
        ws.queue = queue;
        if result.is_none() {
            self.keep_end(ws, b, block);
        }
        (result, steps)
    }

    /// Appends the clearance block kept for state `a` (`keep_end`) as its block, when there
    /// is one with a value for every item of this sweep (a self pair that did not move on
    /// the edge it was kept from, or a sphere of a shape that did not, has none). The
    /// values are lower bounds of `a`'s clearances, capped for another edge: where that cap
    /// was lower than this edge's, an interval may split once more than it would have, and
    /// where it was higher, once less.
    fn reuse_start(
        &self,
        ws: &mut Workspace,
        a: &[f64],
        block: usize,
        items: std::ops::Range<usize>,
    ) -> bool {
        let Some(kept) = ws.kept.get(self.id.0, a, block) else {
            return false;
        };
        if !ws.items[items]
            .iter()
            .all(|&it| kept[it as usize].is_finite())
        {
            return false;
        }
        ws.clear_arena.extend_from_slice(kept);
        true
    }

    /// Keeps the end state of a sweep proven free with its clearance block (the arena's
    /// first), for the sweeps that start there.
    fn keep_end(&self, ws: &mut Workspace, b: &[f64], block: usize) {
        ws.kept.keep(self.id.0, b, &ws.clear_arena[..block]);
    }

    /// The travel of every sphere, shape and self pair over the whole sweep from the
    /// load-time rates (valid in every configuration) and the sweep's speed bounds in
    /// `ws.delta`.
    fn load_time_travel(&self, ws: &mut Workspace) {
        let dof = self.dof;
        let travel = |rates: &[f32], delta: &[f64]| -> f32 {
            rates
                .iter()
                .zip(delta)
                .map(|(r, d)| r * d.abs() as f32)
                .sum::<f32>()
        };
        ws.sphere_travel.clear();
        for k in 0..self.spheres.len() {
            let t = travel(&self.sphere_rates[k * dof..(k + 1) * dof], &ws.delta);
            ws.sphere_travel.push(t);
        }
        ws.shape_travel.clear();
        for s in &self.shapes {
            let t = travel(&s.rates, &ws.delta);
            ws.shape_travel.push(t);
        }
        ws.pair_travel.clear();
        for p in &self.pairs {
            let t = travel(&p.rates, &ws.delta);
            ws.pair_travel.push(t);
        }
    }

    /// Writes block `block` of the axis distances: for every sphere of the moving shapes in
    /// `shapes` and every revolute joint that moves it, the distance of the sphere's
    /// farthest point from the joint's axis at the posed state.
    fn axis_distances(&self, ws: &mut Workspace, block: usize, shapes: &[u32]) {
        let (n, dof) = (self.spheres.len(), self.dof);
        ws.axis_d.resize(2 * n * dof, f32::INFINITY);
        self.chain.revolute_axes(&ws.frames, &mut ws.axes);
        for &s in shapes {
            let (s, sh) = (s as usize, &self.shapes[s as usize]);
            if !sh.moves {
                continue;
            }
            self.sphere_centres(ws, s);
            for k in sh.spheres.clone() {
                let (c, r) = (ws.sphere_c[k], self.spheres[k].r);
                for &j in &sh.dofs {
                    if let Some((o, a)) = ws.axes[j] {
                        ws.axis_d[(block * n + k) * dof + j] = (c - o).cross(a).length() + r;
                    }
                }
            }
        }
    }

    /// Tightens the travel bounds of the shapes in `shapes` (and of their spheres) with the
    /// axis distances at the sweep's two ends (written for those shapes), and every self
    /// pair's with its shapes'.
    ///
    /// A point's speed per unit of revolute joint j is its distance from j's axis. That
    /// distance changes only through the joints after j on the point's chain (the ones
    /// before move the axis and the point together, j turns the point about the axis), by
    /// at most A = sum over them of rate * speed bound per unit s. So over the sweep it is at
    /// most min(d0 + A s, d1 + A (1 - s)) <= (d0 + d1 + A) / 2, where d0, d1 are its values at
    /// the ends. The load-time rate (the largest over every configuration) stays the bound
    /// where that is smaller. A sphere's travel is the sum over its joints; a shape's, the
    /// largest of its spheres'; a pair's, at most the sum of its two shapes'.
    fn tighten_travel(&self, ws: &mut Workspace, shapes: &[u32]) {
        let (n, dof) = (self.spheres.len(), self.dof);
        for &s in shapes {
            let (s, sh) = (s as usize, &self.shapes[s as usize]);
            if !sh.moves {
                continue;
            }
            let mut shape_t = 0.0f32;
            for k in sh.spheres.clone() {
                let rates = &self.sphere_rates[k * dof..(k + 1) * dof];
                let mut t = ws.sphere_travel[k];
                // from the tip back: `after` is the drift of the distance to this axis
                let mut after = 0.0f32;
                for &j in sh.dofs.iter().rev() {
                    let speed = ws.delta[j].abs() as f32;
                    let mut rate = rates[j];
                    if ws.axes[j].is_some() {
                        let (d1, d0) = (ws.axis_d[k * dof + j], ws.axis_d[(n + k) * dof + j]);
                        // f32 kinematics: a micrometre, and rounding of the sum
                        let tight = (0.5 * (d0 + d1 + after)) * (1.0 + 1e-5) + 1e-5;
                        if tight < rate {
                            t -= (rate - tight) * speed;
                            rate = tight;
                        }
                    }
                    after += rate * speed;
                }
                let t = t.max(0.0);
                ws.sphere_travel[k] = t;
                shape_t = shape_t.max(t);
            }
            ws.shape_travel[s] = ws.shape_travel[s].min(shape_t);
        }
        for (i, p) in self.pairs.iter().enumerate() {
            let t = ws.shape_travel[p.a] + ws.shape_travel[p.b];
            ws.pair_travel[i] = ws.pair_travel[i].min(t);
        }
    }

    /// The largest travel of the items in `items` (spheres, then self pairs).
    #[inline]
    fn largest_travel(&self, ws: &Workspace, items: std::ops::Range<usize>) -> f32 {
        let n = self.spheres.len();
        ws.items[items]
            .iter()
            .map(|&it| {
                let it = it as usize;
                if it < n {
                    ws.sphere_travel[it]
                } else {
                    ws.pair_travel[it - n]
                }
            })
            .fold(0.0, f32::max)
    }

    /// The items (spheres, then self pairs) of `items` that the interval between the
    /// evaluated states at arena offsets `o0` and `o1` does not clear, appended to the item
    /// arena; their range there.
    #[inline]
    fn interval_failing(
        &self,
        ws: &mut Workspace,
        o0: usize,
        o1: usize,
        len: f32,
        m: f32,
        items: std::ops::Range<usize>,
    ) -> std::ops::Range<usize> {
        let start = ws.items.len();
        let n = self.spheres.len();
        for idx in items {
            let it = ws.items[idx] as usize;
            let t = if it < n {
                ws.sphere_travel[it]
            } else {
                ws.pair_travel[it - n]
            };
            let arena = &ws.clear_arena;
            if arena[o0 + it] + arena[o1 + it] <= t * len + 2.0 * m {
                ws.items.push(it as u32);
            }
        }
        start..ws.items.len()
    }

    /// Appends to the arena a block with the clearance of the items in `items` (spheres:
    /// of their whole shape; self pairs) at the posed state, each capped at its travel over
    /// `scale` of the edge, the longest interval this state will bound: that is all any such
    /// interval needs. A sphere's clearance is against the obstacles. `Err` when the state
    /// is in collision (as far as those items tell).
    fn clearances(
        &self,
        ws: &mut Workspace,
        m: f32,
        scale: f32,
        items: std::ops::Range<usize>,
    ) -> Result<(), ()> {
        let base = ws.clear_arena.len();
        let n = self.spheres.len();
        ws.clear_arena
            .resize(base + n + self.pairs.len(), f32::INFINITY);
        let mut last_shape = usize::MAX;
        for idx in items.clone() {
            let it = ws.items[idx] as usize;
            if it >= n {
                break; // spheres come first in every item list
            }
            let s = self.sphere_shape[it] as usize;
            if s == last_shape {
                continue;
            }
            last_shape = s;
            let sh = &self.shapes[s];
            let horizon = ws.shape_travel[s] * scale + 2.0 * m;
            // the largest cap of its spheres' clearances: an obstacle at least that far
            // from the whole shape lowers none of them
            let mut sphere_cap = 0.0f32;
            for k in sh.spheres.clone() {
                let cap = ws.sphere_travel[k] * scale + 2.0 * m;
                ws.clear_arena[base + k] = cap;
                sphere_cap = sphere_cap.max(cap);
            }
            // a bar with many spheres (up to 32) tries one segment kernel per ball, capsule
            // or cylinder before its spheres' distances; for a few spheres, or against a
            // box (the costlier kernel), the spheres go first
            let kernel_first = sh.spheres.len() > KERNEL_FIRST_SPHERES
                && matches!(
                    sh.kind,
                    ShapeKind::Capsule { .. } | ShapeKind::Cylinder { .. }
                );
            if kernel_first {
                self.place(ws, s);
            }
            self.frame(ws, s);
            let (c, r) = (ws.bound_c[s], sh.bound.r + horizon);
            let mut hit = false;
            let mut cands = std::mem::take(&mut ws.cands);
            cands.clear();
            self.obstacles.within(c, r, |o| {
                cands.push(o);
                false
            });
            if !cands.is_empty() {
                self.sphere_centres(ws, s);
                let first = sh.spheres.start;
                let mut d = [0.0f32; super::spheres::MAX_SPHERES];
                for &o in &cands {
                    let ob = &self.obstacles.parts[o as usize];
                    if kernel_first
                        && !matches!(ob.placed.outer, Core::Box(_))
                        && lower_bound_to(placed_of(ws, s), &ob.placed, sphere_cap)
                            .is_some_and(|lb| lb >= sphere_cap)
                    {
                        continue;
                    }
                    // the spheres first; the exact kernel only where a sphere comes within
                    // its travel of this obstacle (further away, it changes nothing)
                    let mut near = false;
                    for k in sh.spheres.clone() {
                        let dk = ob.point_distance(ws.sphere_c[k]) - self.spheres[k].r;
                        d[k - first] = dk;
                        near |= dk < ws.sphere_travel[k] * scale + 2.0 * m;
                    }
                    if !near {
                        continue;
                    }
                    let lb = self.obstacle_lower_bound(ws, s, o as usize, horizon);
                    if lb <= BAND && self.shape_hits_obstacle(ws, s, o as usize) {
                        hit = true;
                        break;
                    }
                    // a point of the shape in sphere k is as far from this obstacle as
                    // the sphere is, and as the whole shape is
                    for k in sh.spheres.clone() {
                        let slot = &mut ws.clear_arena[base + k];
                        *slot = slot.min(d[k - first].max(lb));
                    }
                }
            }
            ws.cands = cands;
            if hit {
                return Err(());
            }
        }
        for idx in items {
            let it = ws.items[idx] as usize;
            if it < n {
                continue;
            }
            let i = it - n;
            let p = &self.pairs[i];
            let t = ws.pair_travel[i];
            let horizon = t * scale + 2.0 * m;
            let (sa, sb) = (&self.shapes[p.a], &self.shapes[p.b]);
            self.frame(ws, p.a);
            self.frame(ws, p.b);
            let mut lb = (ws.bound_c[p.a] - ws.bound_c[p.b]).length() - sa.bound.r - sb.bound.r;
            if lb < horizon {
                lb = self.pair_lower_bound(ws, p.a, p.b, lb, horizon);
                if lb <= BAND && self.shapes_touch(ws, p.a, p.b) {
                    return Err(());
                }
            }
            ws.clear_arena[base + n + i] = lb.min(horizon);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;
    use rand::{Rng, SeedableRng};

    /// A proven end's clearances are read by the next sweep from it on the same model, and
    /// never by a clone (which may be edited) or after they are forgotten: the start's
    /// clearances are then computed, one state more.
    #[test]
    fn kept_ends_serve_their_own_model_only() {
        let path = format!("{}/scenes/window.toml", env!("CARGO_MANIFEST_DIR"));
        let scene = Scene::load(path).unwrap();
        let c = &scene.checker().compiled;
        let copy = c.clone();
        assert_ne!(c.id, copy.id);
        let a = scene.start.clone();
        let b: Vec<f64> = a.iter().map(|v| v + 0.05).collect();
        let d: Vec<f64> = a.iter().map(|v| v + 0.1).collect();
        let mut ws = Workspace::default();
        let sweep = |m: &Compiled, ws: &mut Workspace, x: &[f64], y: &[f64]| {
            m.certified_sweep(ws, &Straight { a: x, b: y }, 1e-5, 20_000)
        };
        let (first, _) = sweep(c, &mut ws, &a, &b);
        assert_eq!(first, None, "a free edge from the start");
        // from the kept end on the clone: computed; on the model: read
        let (on_copy, copy_steps) = sweep(&copy, &mut ws, &b, &d);
        let (on_model, model_steps) = sweep(c, &mut ws, &b, &d);
        assert_eq!((on_copy, on_model), (None, None));
        assert_eq!(model_steps + 1, copy_steps);
        ws.kept.forget();
        let (_, forgotten_steps) = sweep(c, &mut ws, &b, &d);
        assert_eq!(forgotten_steps, copy_steps);
    }

    /// The travel bounds tightened with the ends' axis distances still bound how far every
    /// sphere moves between any two points of the edge, on long and short edges of both
    /// robots (sampled at 64 points; the sphere's centre moves no more than its points).
    #[test]
    fn tightened_travel_bounds_every_spheres_motion() {
        for name in ["window", "bt"] {
            let path = format!("{}/scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"));
            let scene = Scene::load(path).unwrap();
            let c = &scene.checker().compiled;
            let limits = scene.robot.limits();
            let mut rng = rand_pcg::Pcg64::seed_from_u64(21);
            let mut ws = Workspace::default();
            let (mut tighter, mut total) = (0usize, 0usize);
            for trial in 0..300 {
                let span = if trial % 2 == 0 { 0.1 } else { 1.0 };
                let a: Vec<f64> = limits
                    .iter()
                    .map(|&(lo, hi)| rng.random_range(lo..hi))
                    .collect();
                let b: Vec<f64> = a
                    .iter()
                    .zip(&limits)
                    .map(|(v, &(lo, hi))| (v + rng.random_range(-span..span)).clamp(lo, hi))
                    .collect();
                let edge = Straight { a: &a, b: &b };
                // the load-time travel, as certified_sweep computes it, then tightened
                edge.speed_bounds(&mut ws.delta);
                c.load_time_travel(&mut ws);
                let loose = ws.sphere_travel.clone();
                let every: Vec<u32> = (0..c.shapes.len() as u32).collect();
                c.pose(&mut ws, &b);
                c.axis_distances(&mut ws, 0, &every);
                c.pose(&mut ws, &a);
                c.axis_distances(&mut ws, 1, &every);
                c.tighten_travel(&mut ws, &every);
                // the centres along the edge
                let mut centres = Vec::new();
                let mut q = Vec::new();
                for i in 0..64 {
                    edge.at(i as f64 / 63.0, &mut q);
                    c.pose(&mut ws, &q);
                    for s in 0..c.shapes.len() {
                        c.sphere_centres(&mut ws, s);
                    }
                    centres.push(ws.sphere_c[..c.spheres.len()].to_vec());
                }
                for k in 0..c.spheres.len() {
                    total += 1;
                    tighter += (ws.sphere_travel[k] < 0.9 * loose[k]) as usize;
                    for i in 0..64 {
                        for j in i + 1..64 {
                            let moved = (centres[j][k] - centres[i][k]).length();
                            let bound = ws.sphere_travel[k] * (j - i) as f32 / 63.0;
                            assert!(
                                moved <= bound + 2e-5,
                                "{name}: sphere {k} moved {moved} > {bound} (loose {})",
                                loose[k] * (j - i) as f32 / 63.0
                            );
                        }
                    }
                }
            }
            // and the tightening does something
            assert!(
                tighter * 4 > total,
                "{name}: {tighter} of {total} tighter by 10 %"
            );
        }
    }
}
