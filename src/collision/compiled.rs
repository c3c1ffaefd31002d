//! The fast checker: a scene's collision model compiled once, at load, into flat arrays,
//! and the state and certified edge checks that run on it with no allocation.
//!
//! A state check is forward kinematics into a reused workspace, then, per body shape, one
//! SIMD query of its bounding sphere against the obstacle lanes; only obstacles that come
//! that close are tested against the shape's fitted spheres, and only pairs whose spheres
//! touch go to the exact test (closed-form kernels, parry in the band around contact). Self
//! collision runs the same ladder over the pairs left after pruning.
//!
//! The answer is the reference checker's (parry on every pair): the spheres contain their
//! shapes, so they only decide what needs the exact test, and the exact test is parry's
//! wherever the kernels are not sure by a margin (`narrow::BAND`).

use super::kinematics::{Chain, Frame};
use super::model::CollisionModel;
use super::motion_bounds;
use super::narrow::{
    decide, fallback_intersects, lower_bound, parry_lower_bound, Placed, ShapeKind, BAND,
};
use super::obstacles::ObstacleSet;
use super::spheres::{enclosing_spheres, fit, Sphere};
use crate::robot::Robot;
use glam::{Mat3A, Vec3A};
use parry3d::shape::SharedShape;
use std::cell::RefCell;
use std::collections::VecDeque;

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
    /// Per sphere, per joint (row-major): speed bounds.
    pub sphere_rates: Vec<f32>,
    pub obstacles: ObstacleSet,
    pub pairs: Vec<ShapePair>,
    /// Per body: the chain's key link it rides on.
    pub body_link: Vec<usize>,
    pub chain: Chain,
    dof: usize,
}

/// Scratch memory of one thread: link frames, shape poses, placed shapes and world sphere
/// centres, computed lazily per state.
#[derive(Default)]
pub struct Workspace {
    frames: Vec<Frame>,
    /// Per shape: world rotation and position (f32), and parry's pose of it when asked.
    rot: Vec<Mat3A>,
    pos: Vec<Vec3A>,
    pose: Vec<Option<parry3d::math::Pose>>,
    bound_c: Vec<Vec3A>,
    placed: Vec<Option<Placed>>,
    sphere_c: Vec<Vec3A>,
    sphere_ready: Vec<bool>,
    q: Vec<f64>,
    delta: Vec<f64>,
    sphere_travel: Vec<f32>,
    shape_travel: Vec<f32>,
    pair_travel: Vec<f32>,
    queue: VecDeque<(f64, f64)>,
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

/// What certification of one state found.
enum Verdict {
    Free,
    Split,
    Collision,
}

impl Compiled {
    pub fn new(model: &CollisionModel, robot: &Robot) -> Compiled {
        let dof = robot.dof();
        let mut shapes = Vec::new();
        let mut spheres = Vec::new();
        let mut sphere_rates = Vec::new();
        let mut body_link = Vec::new();
        let mut body_shapes: Vec<Vec<usize>> = Vec::new();
        let chain = Chain::new(robot, &model.base);
        for (bi, body) in model.bodies.iter().enumerate() {
            let (key, link_offset) = chain.anchor(body.link);
            body_link.push(key);
            let mut mine = Vec::new();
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
                mine.push(shapes.len());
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
                });
            }
            body_shapes.push(mine);
        }
        // joints each body hangs from
        let chain_dofs = |link: usize| -> Vec<usize> {
            robot
                .chain_to(link)
                .into_iter()
                .filter_map(|j| robot.joint_dof[j])
                .collect()
        };
        let mut pairs = Vec::new();
        for &(ba, bb) in &model.self_pairs {
            let (ca, cb) = (
                chain_dofs(model.bodies[ba].link),
                chain_dofs(model.bodies[bb].link),
            );
            for &sa in &body_shapes[ba] {
                for &sb in &body_shapes[bb] {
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
        Compiled {
            shapes,
            spheres,
            sphere_rates,
            obstacles,
            pairs,
            body_link,
            chain,
            dof,
        }
    }

    /// Sets up `ws` for configuration `q`: link frames, shape frames, bounding centres.
    pub fn pose(&self, ws: &mut Workspace, q: &[f64]) {
        self.chain.world(q, &mut ws.frames);
        let n = self.shapes.len();
        ws.rot.resize(n, Mat3A::IDENTITY);
        ws.pos.resize(n, Vec3A::ZERO);
        ws.bound_c.resize(n, Vec3A::ZERO);
        ws.pose.clear();
        ws.pose.resize(n, None);
        ws.placed.clear();
        ws.placed.resize(n, None);
        ws.sphere_ready.clear();
        ws.sphere_ready.resize(n, false);
        ws.sphere_c.resize(self.spheres.len(), Vec3A::ZERO);
        for (i, s) in self.shapes.iter().enumerate() {
            let f = ws.frames[self.body_link[s.body]].mul(&s.local);
            let (m, t) = (f.rot, f.pos);
            ws.rot[i] = m;
            ws.pos[i] = t;
            ws.bound_c[i] = t + m * s.bound.c;
        }
    }

    /// parry's pose of shape `s` (for the fallback tests), made when first asked.
    #[inline]
    fn parry_pose(&self, ws: &mut Workspace, s: usize) -> parry3d::math::Pose {
        *ws.pose[s].get_or_insert_with(|| {
            parry3d::math::Pose::from_parts(
                ws.pos[s].into(),
                glam::Quat::from_mat3a(&ws.rot[s]).normalize(),
            )
        })
    }

    fn sphere_centres(&self, ws: &mut Workspace, s: usize) {
        if ws.sphere_ready[s] {
            return;
        }
        let (m, t) = (ws.rot[s], ws.pos[s]);
        for k in self.shapes[s].spheres.clone() {
            ws.sphere_c[k] = t + m * self.spheres[k].c;
        }
        ws.sphere_ready[s] = true;
    }

    #[inline]
    fn placed(&self, ws: &mut Workspace, s: usize) -> Placed {
        if let Some(p) = ws.placed[s] {
            return p;
        }
        let p = Placed::at(&self.shapes[s].kind, ws.rot[s], ws.pos[s]);
        ws.placed[s] = Some(p);
        p
    }

    /// Does shape `s` touch obstacle `o` at the posed state?
    fn shape_hits_obstacle(&self, ws: &mut Workspace, s: usize, o: usize) -> bool {
        let sh = &self.shapes[s];
        let ob = &self.obstacles.parts[o];
        let pl = self.placed(ws, s);
        if let Some(hit) = decide(&pl, &ob.placed) {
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
        let p = self.parry_pose(ws, s);
        fallback_intersects(&p, &sh.shape, &ob.pose, &ob.shape)
    }

    /// Do shapes `a` and `b` touch at the posed state?
    fn shapes_touch(&self, ws: &mut Workspace, a: usize, b: usize) -> bool {
        let (sa, sb) = (&self.shapes[a], &self.shapes[b]);
        let reach = sa.bound.r + sb.bound.r + BAND;
        if (ws.bound_c[a] - ws.bound_c[b]).length_squared() > reach * reach {
            return false;
        }
        let (pa, pb) = (self.placed(ws, a), self.placed(ws, b));
        // closed-form kernels are cheaper than the fitted spheres; the spheres filter only
        // what would go to parry
        if let Some(hit) = decide(&pa, &pb) {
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
        let (qa, qb) = (self.parry_pose(ws, a), self.parry_pose(ws, b));
        fallback_intersects(&qa, &sa.shape, &qb, &sb.shape)
    }

    /// The first collision at the posed state: bodies against obstacles first, then the
    /// self-collision pairs.
    pub fn first_hit(&self, ws: &mut Workspace) -> Option<Hit> {
        for s in 0..self.shapes.len() {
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
        for p in &self.pairs {
            if self.shapes_touch(ws, p.a, p.b) {
                return Some(Hit::SelfPair {
                    a: self.shapes[p.a].body,
                    b: self.shapes[p.b].body,
                });
            }
        }
        None
    }

    /// Is the straight edge a -> b free? `a` is assumed valid; `b` is checked first. Returns
    /// the parameter of a proven collision, or of the place where the clearance ran out
    /// (within `min_clearance` of contact, or after `max_steps` evaluated states), and the
    /// number of states evaluated.
    pub fn certified(
        &self,
        ws: &mut Workspace,
        a: &[f64],
        b: &[f64],
        min_clearance: f64,
        max_steps: usize,
    ) -> (Option<f64>, u64) {
        self.pose(ws, b);
        if self.first_hit(ws).is_some() {
            return (Some(1.0), 1);
        }
        let dof = self.dof;
        ws.delta.clear();
        ws.delta.extend(a.iter().zip(b).map(|(x, y)| y - x));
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
        let max_travel = ws
            .shape_travel
            .iter()
            .chain(&ws.pair_travel)
            .cloned()
            .fold(0.0f32, f32::max) as f64;
        if max_travel <= 0.0 {
            return (None, 1);
        }
        let min_clear = min_clearance as f32;
        let mut queue = std::mem::take(&mut ws.queue);
        queue.clear();
        queue.push_back((0.0, 1.0));
        let mut steps = 1u64;
        let mut result = None;
        while let Some((s0, s1)) = queue.pop_front() {
            if steps as usize > max_steps {
                result = Some(s0.max(f64::MIN_POSITIVE));
                break;
            }
            steps += 1;
            let h = 0.5 * (s1 - s0);
            let sm = s0 + h;
            ws.q.clear();
            ws.q.extend(a.iter().zip(&ws.delta).map(|(x, d)| x + d * sm));
            let q = std::mem::take(&mut ws.q);
            self.pose(ws, &q);
            ws.q = q;
            match self.certify(ws, h as f32, min_clear) {
                Verdict::Free => {}
                Verdict::Collision => {
                    result = Some(sm);
                    break;
                }
                Verdict::Split => {
                    if max_travel * h <= min_clearance {
                        // too close to contact to prove anything finer
                        result = Some(sm);
                        break;
                    }
                    queue.push_back((s0, sm));
                    queue.push_back((sm, s1));
                }
            }
        }
        ws.queue = queue;
        (result, steps)
    }

    /// Certifies the interval of half-length `h` (as a fraction of the edge) around the
    /// posed state: every moving point stays within its travel bound of where it is now, so
    /// a shape (or sphere) whose clearance beats its travel is free over the whole interval.
    fn certify(&self, ws: &mut Workspace, h: f32, min_clear: f32) -> Verdict {
        for s in 0..self.shapes.len() {
            let sh = &self.shapes[s];
            if !sh.moves {
                continue; // static shapes keep the clearance they have at the edge's start
            }
            let need = ws.shape_travel[s] * h + min_clear;
            let (c, r) = (ws.bound_c[s], sh.bound.r + need);
            let mut verdict = Verdict::Free;
            self.obstacles.within(c, r, |o| {
                let ob = &self.obstacles.parts[o as usize];
                if sh.spheres.len() > 1 {
                    self.sphere_centres(ws, s);
                    let clear = sh.spheres.clone().all(|k| {
                        ob.point_distance(ws.sphere_c[k]) - self.spheres[k].r
                            > ws.sphere_travel[k] * h + min_clear
                    });
                    if clear {
                        return false;
                    }
                }
                let pl = self.placed(ws, s);
                let mut lb = lower_bound(&pl, &ob.placed).unwrap_or(f32::NEG_INFINITY);
                if lb <= need && !(pl.exact && ob.placed.exact) {
                    let p = self.parry_pose(ws, s);
                    lb = lb.max(parry_lower_bound(&p, &sh.shape, &ob.pose, &ob.shape));
                }
                if lb > need {
                    return false;
                }
                if lb <= BAND && self.shape_hits_obstacle(ws, s, o as usize) {
                    verdict = Verdict::Collision;
                } else {
                    verdict = Verdict::Split;
                }
                true
            });
            if !matches!(verdict, Verdict::Free) {
                return verdict;
            }
        }
        for (i, p) in self.pairs.iter().enumerate() {
            let t = ws.pair_travel[i];
            if t <= 0.0 {
                continue;
            }
            let need = t * h + min_clear;
            let (sa, sb) = (&self.shapes[p.a], &self.shapes[p.b]);
            if (ws.bound_c[p.a] - ws.bound_c[p.b]).length() - sa.bound.r - sb.bound.r > need {
                continue;
            }
            let (pa, pb) = (self.placed(ws, p.a), self.placed(ws, p.b));
            let mut lb = lower_bound(&pa, &pb).unwrap_or(f32::NEG_INFINITY);
            if lb <= need && !(pa.exact && pb.exact) {
                let (qa, qb) = (self.parry_pose(ws, p.a), self.parry_pose(ws, p.b));
                lb = lb.max(parry_lower_bound(&qa, &sa.shape, &qb, &sb.shape));
            }
            if lb > need {
                continue;
            }
            if lb <= BAND && self.shapes_touch(ws, p.a, p.b) {
                return Verdict::Collision;
            }
            return Verdict::Split;
        }
        Verdict::Free
    }
}
