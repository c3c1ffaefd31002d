//! TAPOM's low level (paper Sec. IV, Algorithms 2 and 3): keyframes sampled in the channels of
//! the high-level path, Select, local RRTs per keyframe merged when they connect,
//! Prioritize by merged tree size, then BiRRT connection of keyframe sequences with a budget
//! that starts at B_min and grows by kappa after every connected segment. When P* cannot be
//! connected, the next high-level paths are tried before giving up.

use super::budget::Budget;
use super::problem::{Problem, RawPlan, Settings};
use super::push::{sample_passage, Anchor, Passage, PushSettings};
use super::rrt_connect::BiRrt;
use super::space::{distance, padded_box, sample_into, Config};
use super::tree::Tree;
use super::validity::CheckerSpace;
use crate::events::{stage, Event, Observer};
use crate::params::PlannerParams;
use crate::scene::Scene;
use crate::topology::{sampling, NodeId, Topology};
use rand::Rng;
use std::collections::HashMap;

/// Which parts of TAPOM run (the paper's ablations switch them off).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Variant {
    pub prioritize: bool,
}

/// Farthest-point sampling down to `n`: start from the two farthest configurations, then add
/// the one farthest from everything kept. Returns indices into `qs`, in the order kept.
pub fn select(qs: &[Config], n: usize) -> Vec<usize> {
    if qs.len() <= n {
        return (0..qs.len()).collect();
    }
    let mut best = (0, 0, -1.0);
    for i in 0..qs.len() {
        for j in i + 1..qs.len() {
            let d = distance(&qs[i], &qs[j]);
            if d > best.2 {
                best = (i, j, d);
            }
        }
    }
    let mut kept = vec![best.0, best.1];
    kept.truncate(n);
    let mut min_d: Vec<f64> = qs
        .iter()
        .map(|q| {
            kept.iter()
                .map(|&k| distance(q, &qs[k]))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    while kept.len() < n {
        let (i, _) = min_d
            .iter()
            .enumerate()
            .filter(|(i, _)| !kept.contains(i))
            .fold(
                (usize::MAX, -1.0),
                |acc, (i, &d)| if d > acc.1 { (i, d) } else { acc },
            );
        if i == usize::MAX {
            break;
        }
        kept.push(i);
        for (k, q) in qs.iter().enumerate() {
            min_d[k] = min_d[k].min(distance(q, &qs[i]));
        }
    }
    kept
}

/// Keyframes of one channel: IK solutions of sampled channel poses that are collision-free,
/// up to `n_key`, within `n_key * 40` pose samples.
pub fn keyframes<R: Rng>(
    scene: &Scene,
    p: &Problem<CheckerSpace<'_>>,
    topo: &Topology,
    channel: usize,
    params: &PlannerParams,
    overall: &Budget,
    rng: &mut R,
) -> Vec<Config> {
    let ch = &topo.channels[channel];
    let s = crate::topology::pose_sampling(scene, params);
    let mut out: Vec<Config> = Vec::new();
    let attempts = params.n_key * 40;
    let mut hint = scene.start.clone();
    for _ in 0..attempts {
        if out.len() >= params.n_key || overall.expired() {
            break;
        }
        let poses = sampling::sample_channel_poses(ch, p.validity.checker, &s, 1, overall, rng);
        let Some(pose) = poses.first() else { continue };
        let target = scene.tip_target_for_object(pose);
        let sols = scene
            .ik
            .solve_accepting(&scene.robot, &target, Some(&hint), rng, |q| p.valid(q));
        for q in sols {
            if out.len() < params.n_key
                && p.valid(&q)
                && !out.iter().any(|k| distance(k, &q) < 1e-6)
            {
                hint = q.clone();
                out.push(q);
            }
        }
    }
    out
}

/// Passages through one channel: up to `n_key` pushed through, within `n_key * 4` samples
/// (each an entry keyframe and a push), the first entry seeded by `hint`; every other one
/// runs through `target` when the route's start or goal holds the object in the opening.
#[allow(clippy::too_many_arguments)]
pub fn passages<R: Rng>(
    scene: &Scene,
    p: &Problem<CheckerSpace<'_>>,
    ch: &crate::topology::Channel,
    sign: f64,
    hint: &[f64],
    target: Option<Anchor<'_>>,
    params: &PlannerParams,
    overall: &Budget,
    rng: &mut R,
) -> Vec<Passage> {
    let settings = PushSettings::default();
    let mut out: Vec<Passage> = Vec::new();
    let mut hint = hint.to_vec();
    for attempt in 0..params.n_key * 4 {
        if out.len() >= params.n_key || overall.expired() {
            break;
        }
        let along = target.filter(|_| attempt % 2 == 0);
        if let Some(pass) = sample_passage(scene, p, ch, sign, &hint, along, &settings, rng) {
            if !out.iter().any(|k| distance(k.entry(), pass.entry()) < 1e-6) {
                hint = pass.entry().clone();
                out.push(pass);
            }
        }
    }
    out
}

/// Local RRT rooted at `root`, sampling in `bounds`, for `iters` iterations of steps of
/// at most `range`.
pub fn local_tree<R: Rng>(
    p: &Problem<CheckerSpace<'_>>,
    root: &[f64],
    bounds: &[(f64, f64)],
    iters: usize,
    range: f64,
    budget: &Budget,
    rng: &mut R,
) -> Tree {
    let mut t = Tree::new(root);
    let (mut qr, mut qn) = (Vec::new(), Vec::new());
    for it in 0..iters {
        if budget.done(it as u64) {
            break;
        }
        sample_into(bounds, rng, &mut qr);
        let n = t.nearest(&qr);
        if p.extend_into(t.node(n), &qr, range, &mut qn) {
            t.add(&qn, n);
        }
    }
    t
}

fn find(parent: &mut [usize], x: usize) -> usize {
    let mut r = x;
    while parent[r] != r {
        r = parent[r];
    }
    let mut y = x;
    while parent[y] != r {
        let next = parent[y];
        parent[y] = r;
        y = next;
    }
    r
}

/// Tries to join two trees by the straight edge between their closest nodes.
fn trees_connect(p: &Problem<CheckerSpace<'_>>, a: &Tree, b: &Tree) -> bool {
    let (small, big) = if a.len() <= b.len() { (a, b) } else { (b, a) };
    let mut best = (0, 0, f64::INFINITY);
    for i in 0..small.len() {
        let q = small.node(i);
        let j = big.nearest(q);
        let d = distance(q, big.node(j));
        if d < best.2 {
            best = (i, j, d);
        }
    }
    best.2.is_finite() && p.edge_valid(small.node(best.0), big.node(best.1))
}

/// Keyframes with their priority for one channel. Each key is a passage (entry keyframe,
/// push, exit keyframe), or a plain keyframe (a passage of one state) where no push got
/// through.
struct ChannelKeys {
    channel: usize,
    keys: Vec<Passage>,
    /// Merged tree size per key (the priority).
    score: Vec<usize>,
}

/// Does configuration `q` hold the object in channel `ch`'s opening, lined up with its
/// normal (within 10 deg), with some of it inside the wall's band?
fn holds_in_opening(scene: &Scene, ch: &crate::topology::Channel, q: &Config) -> bool {
    let pose = scene.object_pose(q);
    let axis = pose.rotation * nalgebra::Vector3::x();
    let band = ch.plane.distance(&pose.translation.vector).abs()
        <= 0.5 * ch.aperture.thickness + 0.5 * scene.object.length;
    band && axis.dot(&ch.plane.normal).abs() > 10f64.to_radians().cos()
}

fn label(c: Option<(usize, usize)>, end: &str) -> String {
    c.map(|(ch, k)| format!("c{ch}k{k}"))
        .unwrap_or_else(|| end.to_string())
}

/// The keyframes of one high-level path, ready for connection.
struct Prepared {
    rank: usize,
    channels: Vec<ChannelKeys>,
    /// Keyframe index per channel, in the order sequences are tried.
    sequences: Vec<Vec<usize>>,
}

/// Keyframes, Select, local trees, merging and Prioritize for one high-level path; Err names
/// the channel without keyframes.
#[allow(clippy::too_many_arguments)]
fn prepare<R: Rng>(
    scene: &Scene,
    topo: &Topology,
    p: &Problem<CheckerSpace<'_>>,
    params: &PlannerParams,
    variant: Variant,
    rank: usize,
    route: &[NodeId],
    straight_only: bool,
    overall: &Budget,
    rng: &mut R,
    obs: &mut dyn Observer,
) -> Result<Prepared, String> {
    let hl = crate::topology::ScoredPath {
        nodes: route.to_vec(),
        score: topo.paths.get(rank).map(|p| p.score).unwrap_or(0.0),
    };
    obs.event(&Event::HighLevelPath {
        rank,
        nodes: hl.nodes.clone(),
    });
    let channels: Vec<usize> = hl
        .nodes
        .iter()
        .filter_map(|n| {
            if let NodeId::Channel(c) = n {
                Some(*c)
            } else {
                None
            }
        })
        .collect();
    let mut per_channel = stage(obs, "keyframes", |obs| {
        route_keys(
            scene,
            topo,
            p,
            params,
            &hl.nodes,
            &channels,
            straight_only,
            overall,
            rng,
            obs,
        )
    })?;
    stage(obs, "local_trees", |obs| {
        local_trees_and_priorities(p, params, &mut per_channel, overall, rng, obs)
    });
    let sequences = key_sequences(&per_channel, variant.prioritize);
    Ok(Prepared {
        rank,
        channels: per_channel,
        sequences,
    })
}

/// Pull-backs tried from the goal (or start) before a route through its own channel is
/// prepared: the pull-back is nearly deterministic (IK tracking of a straight line), so a
/// second try is only for the tracker's random restarts.
const STRAIGHT_TRIES: usize = 2;

/// Keyframes stage: the keys of every channel of a route, in route order (passages, else the
/// paper's keyframes), then Select. Err names a channel without keys. With `straight_only`
/// (a route through the channel the goal or start holds the object in), a channel is first
/// asked for a straight pull-back from that state with a clear entry, and the route is
/// refused before any other sampling when there is none: such a route is only worth its
/// passes when the object comes straight out.
#[allow(clippy::too_many_arguments)]
fn route_keys<R: Rng>(
    scene: &Scene,
    topo: &Topology,
    p: &Problem<CheckerSpace<'_>>,
    params: &PlannerParams,
    route: &[NodeId],
    channels: &[usize],
    straight_only: bool,
    overall: &Budget,
    rng: &mut R,
    obs: &mut dyn Observer,
) -> Result<Vec<ChannelKeys>, String> {
    // where the route comes from and goes to, for the direction of each push
    let position = |n: &NodeId| match n {
        NodeId::Start => crate::topology::object_center(scene, &p.start),
        NodeId::Goal => crate::topology::object_center(scene, &p.goal),
        NodeId::Channel(i) => topo.channels[*i].aperture.center,
    };
    let mut per_channel: Vec<ChannelKeys> = Vec::new();
    let mut hint = p.start.clone();
    for (pos, &c) in channels.iter().enumerate() {
        let ch = &topo.channels[c];
        // route[pos + 1] is this channel; its neighbours on the route set the side
        let (prev, next) = (position(&route[pos]), position(&route[pos + 2]));
        let sign = if (next - prev).dot(&ch.plane.normal) >= 0.0 {
            1.0
        } else {
            -1.0
        };
        // a start or goal that holds the object in this opening, lined up with it (an
        // insertion or an extraction): half the passages are made from that very state
        let inserted = |n: &NodeId, q: &Config| {
            matches!(n, NodeId::Start | NodeId::Goal) && holds_in_opening(scene, ch, q)
        };
        let target = if inserted(&route[pos + 2], &p.goal) {
            Some(Anchor::Goal(&p.goal))
        } else if inserted(&route[pos], &p.start) {
            Some(Anchor::Start(&p.start))
        } else {
            None
        };
        if straight_only {
            let settings = PushSettings::default();
            let straight = target.is_some()
                && (0..STRAIGHT_TRIES).any(|_| {
                    !overall.expired()
                        && sample_passage(scene, p, ch, sign, &hint, target, &settings, rng)
                            .is_some_and(|k| k.anchored && k.clear_entry)
                });
            if !straight {
                return Err(format!(
                    "channel {c}: no straight pull-back with a clear entry from the state that holds the object in it"
                ));
            }
        }
        let mut all = passages(scene, p, ch, sign, &hint, target, params, overall, rng);
        let pushed = all.len();
        if all.is_empty() {
            all = keyframes(scene, p, topo, c, params, overall, rng)
                .into_iter()
                .map(|q| Passage {
                    path: vec![q],
                    full: false,
                    clear_entry: false,
                    anchored: false,
                })
                .collect();
        }
        for (i, k) in all.iter().enumerate() {
            obs.event(&Event::Keyframe {
                channel: c,
                index: i,
                q: k.entry().clone(),
            });
            if k.path.len() > 1 {
                obs.event(&Event::Push {
                    channel: c,
                    index: i,
                    points: k.path.clone(),
                    full: k.full,
                });
            }
        }
        if all.is_empty() {
            return Err(format!(
                "channel {c}: no push through it and no collision-free keyframe in {} \
                     channel-pose samples",
                params.n_key * 40
            ));
        }
        obs.event(&Event::Message {
            text: format!(
                "channel {c}: {pushed} passage(s) pushed through ({} with a clear entry), {} key(s)",
                all.iter().filter(|k| k.clear_entry).count(),
                all.len()
            ),
        });
        // Select among the best passages there are: anchored ones with a clear entry (they
        // end at the goal, or begin at the start, and BiRRT joins them in open space), else
        // any with a clear entry (one whose pull back stopped inside the opening leaves
        // BiRRT the narrow part again), else all
        let tiers: [&dyn Fn(&Passage) -> bool; 2] = [
            &|k: &Passage| k.anchored && k.clear_entry,
            &|k: &Passage| k.clear_entry,
        ];
        let pool: Vec<usize> = tiers
            .iter()
            .map(|f| (0..all.len()).filter(|&i| f(&all[i])).collect::<Vec<_>>())
            .find(|v| !v.is_empty())
            .unwrap_or_else(|| (0..all.len()).collect());
        let entries: Vec<Config> = pool.iter().map(|&i| all[i].entry().clone()).collect();
        let kept: Vec<usize> = select(&entries, params.n_select)
            .into_iter()
            .map(|j| pool[j])
            .collect();
        obs.event(&Event::Selected {
            channel: c,
            indices: kept.clone(),
        });
        let keys: Vec<Passage> = kept.iter().map(|&i| all[i].clone()).collect();
        hint = keys[0].exit().clone();
        per_channel.push(ChannelKeys {
            channel: c,
            keys,
            score: vec![],
        });
    }
    Ok(per_channel)
}

/// Local trees stage: a local RRT at every entry and exit of a channel's keys, merged when
/// they connect, and each key's priority (the node count of its trees' groups).
fn local_trees_and_priorities<R: Rng>(
    p: &Problem<CheckerSpace<'_>>,
    params: &PlannerParams,
    per_channel: &mut [ChannelKeys],
    overall: &Budget,
    rng: &mut R,
    obs: &mut dyn Observer,
) {
    for ck in per_channel.iter_mut() {
        // one tree at each entry, and one at each exit of a pushed passage
        let mut roots: Vec<(usize, &Config)> = Vec::new();
        for (k, key) in ck.keys.iter().enumerate() {
            roots.push((k, key.entry()));
            if key.path.len() > 1 {
                roots.push((k, key.exit()));
            }
        }
        let ends: Vec<Config> = roots.iter().map(|(_, q)| (*q).clone()).collect();
        let bounds = padded_box(&ends, params.local_pad, &p.bounds);
        // a passage's two trees share the keyframe's iterations
        let per_tree = |k: usize| {
            if ck.keys[k].path.len() > 1 {
                params.local_iters.div_ceil(2)
            } else {
                params.local_iters
            }
        };
        let trees: Vec<Tree> = roots
            .iter()
            .map(|(k, q)| local_tree(p, q, &bounds, per_tree(*k), params.range, overall, rng))
            .collect();
        for (t_i, t) in trees.iter().enumerate() {
            obs.event(&Event::LocalTree {
                channel: ck.channel,
                keyframe: roots[t_i].0,
                tree: t_i,
                nodes: t.configs(),
                parents: t.parents(),
            });
        }
        let mut uf: Vec<usize> = (0..trees.len()).collect();
        for a in 0..trees.len() {
            for b in a + 1..trees.len() {
                if find(&mut uf, a) != find(&mut uf, b) && trees_connect(p, &trees[a], &trees[b]) {
                    let (ra, rb) = (find(&mut uf, a), find(&mut uf, b));
                    uf[rb] = ra;
                    obs.event(&Event::Merge {
                        channel: ck.channel,
                        a,
                        b,
                    });
                }
            }
        }
        let mut size: HashMap<usize, usize> = HashMap::new();
        for (t_i, t) in trees.iter().enumerate() {
            *size.entry(find(&mut uf, t_i)).or_default() += t.len();
        }
        // a key's priority: the merged components its trees belong to
        ck.score = (0..ck.keys.len())
            .map(|k| {
                let mut comps: Vec<usize> = (0..trees.len())
                    .filter(|&t_i| roots[t_i].0 == k)
                    .map(|t_i| find(&mut uf, t_i))
                    .collect();
                comps.sort_unstable();
                comps.dedup();
                comps.iter().map(|c| size[c]).sum()
            })
            .collect();
        for (k, &s) in ck.score.iter().enumerate() {
            obs.event(&Event::Priority {
                channel: ck.channel,
                keyframe: k,
                score: s,
            });
        }
    }
}

/// Key sequences: one key per channel in route order, every combination (at most 20 000,
/// the highest summed priorities kept), best summed priority first when `prioritize`.
fn key_sequences(per_channel: &[ChannelKeys], prioritize: bool) -> Vec<Vec<usize>> {
    // keyframe sequences: one keyframe per channel, best summed score first
    let mut seqs: Vec<(usize, Vec<usize>)> = vec![(0, vec![])];
    for ck in per_channel {
        let mut next = Vec::new();
        for (s, seq) in &seqs {
            for k in 0..ck.keys.len() {
                let mut v = seq.clone();
                v.push(k);
                next.push((s + ck.score[k], v));
            }
        }
        if next.len() > 20_000 {
            next.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
            next.truncate(20_000);
        }
        seqs = next;
    }
    if prioritize {
        seqs.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
    }
    seqs.into_iter().map(|(_, s)| s).collect()
}

/// A segment's BiRRT: connected, or its trees and the budget (units) it has had so far, to
/// resume when a later pass grants it more.
enum SegmentState {
    Connected(Vec<Config>),
    Open { search: Box<BiRrt>, granted: u64 },
}

/// A stop of a route: its key (channel, index; none for start and goal) and its states (one,
/// or a passage's).
type Stop<'a> = (Option<(usize, usize)>, &'a [Config]);

/// Segment results by (high-level rank, from, to): keyframes are sampled per high-level path,
/// so a label like `c0k1` only names the same configuration within one path.
type SegmentCache = HashMap<(usize, String, String), SegmentState>;

/// The share of a pass's segment budget that each segment of `route` gets:
/// `route_decay`^(c - 1) for a route through c channels.
fn route_share(params: &PlannerParams, route: &[NodeId]) -> f64 {
    let channels = route
        .iter()
        .filter(|n| matches!(n, NodeId::Channel(_)))
        .count();
    params
        .route_decay
        .powi(channels.saturating_sub(1).min(i32::MAX as usize) as i32)
}

/// One pass of BiRRT connection over the sequences of a prepared path; budgets start at
/// `base` units (iterations or milliseconds) and grow by kappa per connected segment.
#[allow(clippy::too_many_arguments)]
fn connect_pass<R: Rng>(
    prep: &Prepared,
    p: &Problem<CheckerSpace<'_>>,
    params: &PlannerParams,
    base: f64,
    overall: &Budget,
    cache: &mut SegmentCache,
    iterations: &mut u64,
    rng: &mut R,
    obs: &mut dyn Observer,
) -> Option<Vec<Config>> {
    for seq in &prep.sequences {
        if overall.expired() {
            return None;
        }
        // stops in route order: start, each key's passage (entry .. exit), goal
        let start_stop = vec![p.start.clone()];
        let goal_stop = vec![p.goal.clone()];
        let mut stops: Vec<Stop<'_>> = vec![(None, &start_stop)];
        for (ci, &k) in seq.iter().enumerate() {
            stops.push((
                Some((prep.channels[ci].channel, k)),
                &prep.channels[ci].keys[k].path,
            ));
        }
        stops.push((None, &goal_stop));
        let mut level = 0i32;
        let mut path: Vec<Config> = vec![p.start.clone()];
        let mut ok = true;
        for w in stops.windows(2) {
            let (from, to) = (label(w[0].0, "start"), label(w[1].0, "goal"));
            let (a, b) = (&w[0].1[w[0].1.len() - 1], &w[1].1[0]);
            let units = ((base * params.kappa.powi(level)).round() as u64).max(1);
            let (budget, text) = if params.b_min_iters > 0 {
                (
                    Budget::iterations(units).within(overall),
                    format!("{units} iterations"),
                )
            } else {
                (
                    Budget::seconds(units as f64 / 1e3).within(overall),
                    format!("{:.3} s", units as f64 / 1e3),
                )
            };
            let key = (prep.rank, from.clone(), to.clone());
            // a passage is joined anywhere along it (see `BiRrt::to_chain`): the segment ends
            // at the passage's exit
            let state = cache.entry(key).or_insert_with(|| SegmentState::Open {
                search: Box::new(if w[1].1.len() > 1 {
                    BiRrt::to_chain(a, w[1].1)
                } else {
                    BiRrt::new(a, b)
                }),
                granted: 0,
            });
            let seg = match state {
                SegmentState::Connected(s) => Some(s.clone()),
                // it failed with at least this budget already
                SegmentState::Open { granted, .. } if *granted >= units => None,
                SegmentState::Open { search, granted } => {
                    // iteration budgets resume the same trees with only what is new; time
                    // budgets (b_min_iters = 0) grant the whole new budget again
                    let budget = if params.b_min_iters > 0 {
                        Budget::iterations(units - *granted).within(overall)
                    } else {
                        budget
                    };
                    let before = search.iterations;
                    let settings = Settings::of(params);
                    let res = search.run(p, &settings, &p.bounds, &budget, rng);
                    let it = search.iterations - before;
                    *iterations += it;
                    obs.event(&Event::Segment {
                        from: from.clone(),
                        to: to.clone(),
                        budget: text,
                        success: res.is_some(),
                        iterations: it,
                    });
                    // a failure cut short by the overall limit says nothing about the segment
                    if !overall.expired() {
                        *granted = units;
                    }
                    if let Some(r) = &res {
                        *state = SegmentState::Connected(r.clone());
                    }
                    res
                }
            };
            match seg {
                Some(s) => {
                    // it ends at the stop's last state (a passage's exit)
                    path.extend(s.into_iter().skip(1));
                    level += 1;
                }
                None => {
                    ok = false;
                    break;
                }
            }
        }
        if ok {
            return Some(path);
        }
    }
    None
}

/// The start -> goal BiRRT that keeps TAPOM from ever solving less than RRT-Connect: its
/// trees persist, so each call (the probe before the high level, then a catch-up after every
/// step of the passes) continues the same search.
///
/// It draws from a random stream of its own, seeded like RRT-Connect's: its calls together are
/// RRT-Connect's run with the same seed, draw for draw, however much the passes between them
/// draw. So TAPOM solves a seed no later than RRT-Connect's iterations on it plus the passes
/// run meanwhile, and whether a change to the passes wins a seed is not decided by which
/// samples it leaves to the direct search.
pub struct Direct {
    search: BiRrt,
    rng: rand_pcg::Pcg64,
    /// State checks the direct search has made (the checker counts them), over every call.
    work: u64,
}

/// The smallest share the direct search gets when it catches up, in iterations: below this
/// a call costs more in bookkeeping than it searches.
const MIN_CATCH_UP: u64 = 64;

impl Direct {
    pub fn new(p: &Problem<CheckerSpace<'_>>, seed: u64) -> Direct {
        use rand::SeedableRng;
        Direct {
            search: BiRrt::new(&p.start, &p.goal),
            rng: rand_pcg::Pcg64::seed_from_u64(seed),
            work: 0,
        }
    }

    /// Runs the direct search until it has made `direct_share` times as many state checks as the rest of the run
    /// (the high level, keyframes, pushes, local trees and BiRRT segments: everything the
    /// checker counted that was not the direct search). Work is counted in state checks, not
    /// seconds, so the schedule is the same on every run of a seed; a state check is most of
    /// what each stage costs. Called after every step of the passes, it keeps TAPOM within
    /// about 1 + 1 / `direct_share` times RRT-Connect's work on any seed, wherever the passes
    /// do not help: "about", because the passes run one step ahead of each catch-up, a
    /// catch-up converts checks to iterations at the average cost so far, IK is not a state
    /// check, and under a time limit a slow step can use time that the direct search is owed.
    pub fn catch_up(
        &mut self,
        p: &Problem<CheckerSpace<'_>>,
        params: &PlannerParams,
        overall: &Budget,
        iterations: &mut u64,
        obs: &mut dyn Observer,
    ) -> Option<Vec<Config>> {
        let owed = |d: &Direct| d.other_checks(p) as f64 * params.direct_share - d.work as f64;
        if params.direct_share <= 0.0 || owed(self) <= 0.0 || overall.expired() {
            return None;
        }
        // with no probe, nothing says yet what an iteration costs: a first small share
        // measures it (taking one check per iteration would overshoot several times over)
        if self.search.iterations == 0 {
            let first = Budget::iterations(MIN_CATCH_UP).within(overall);
            if let Some(path) = self.run(p, params, &first, iterations, obs) {
                return Some(path);
            }
        }
        let owed = owed(self);
        if owed <= 0.0 || overall.expired() {
            return None;
        }
        // the direct search's own cost per iteration so far converts checks to iterations
        let per_iteration = (self.work as f64 / self.search.iterations.max(1) as f64).max(1.0);
        let n = ((owed / per_iteration).ceil() as u64).max(MIN_CATCH_UP);
        self.run(
            p,
            params,
            &Budget::iterations(n).within(overall),
            iterations,
            obs,
        )
    }

    /// Iterations run so far, over every call.
    pub fn iterations(&self) -> u64 {
        self.search.iterations
    }

    /// State checks made so far, over every call.
    pub fn work(&self) -> u64 {
        self.work
    }

    /// State checks the rest of the run has made so far (the high level, keyframes, pushes,
    /// local trees, segments): everything the checker counted that was not this search.
    pub fn other_checks(&self, p: &Problem<CheckerSpace<'_>>) -> u64 {
        p.validity
            .checker
            .counters()
            .states
            .saturating_sub(self.work)
    }

    /// Grows the direct search within `budget`; reports it as a segment start -> goal.
    pub fn run(
        &mut self,
        p: &Problem<CheckerSpace<'_>>,
        params: &PlannerParams,
        budget: &Budget,
        iterations: &mut u64,
        obs: &mut dyn Observer,
    ) -> Option<Vec<Config>> {
        stage(obs, "fallback", |obs| {
            let before = self.search.iterations;
            let checks = p.validity.checker.counters().states;
            let res = self
                .search
                .run(p, &Settings::of(params), &p.bounds, budget, &mut self.rng);
            self.work += p.validity.checker.counters().states - checks;
            let it = self.search.iterations - before;
            *iterations += it;
            obs.event(&Event::Segment {
                from: "start".into(),
                to: "goal".into(),
                budget: match budget.max_iters {
                    Some(n) => format!("{n} iterations (fallback)"),
                    None => "the time left (fallback)".into(),
                },
                success: res.is_some(),
                iterations: it,
            });
            res
        })
    }
}

/// Runs the low level on the routes of `topo`: the channels the goal or start holds the object
/// in, alone, first (when not already among the others), then P*, its fallbacks and its
/// channels alone.
/// `direct` is the start -> goal search the caller probed before the high level. After every
/// step of a pass (a route's keys and local trees, then its connection) it catches up to
/// `direct_share` times the state checks of everything else ([`Direct::catch_up`]), so
/// TAPOM solves whatever RRT-Connect solves, at worst after about twice its work. When a
/// full pass connects nothing, another runs with every budget multiplied by kappa (segments
/// resume their trees with only the new iterations), until the overall limit.
/// With no high-level path, or no keyframes anywhere, all the time goes to the direct BiRRT.
#[allow(clippy::too_many_arguments)]
pub fn plan<R: Rng>(
    scene: &Scene,
    topo: &Topology,
    p: &Problem<CheckerSpace<'_>>,
    params: &PlannerParams,
    variant: Variant,
    overall: &Budget,
    direct: &mut Direct,
    rng: &mut R,
    obs: &mut dyn Observer,
) -> RawPlan {
    let mut iterations = 0u64;
    let mut info = serde_json::Map::new();
    let fallback = |path: Option<Vec<Config>>,
                    why: String,
                    iterations: u64,
                    mut info: serde_json::Map<String, serde_json::Value>| {
        info.insert("fallback".into(), why.clone().into());
        let failed = path.is_none();
        if failed {
            info.insert(
                "failure".into(),
                format!("{why}; the start -> goal BiRRT found no path within the time limit")
                    .into(),
            );
        }
        RawPlan {
            path,
            iterations,
            failed_stage: failed.then(|| "fallback".into()),
            info,
        }
    };
    let n_hl = topo.paths.len().min(params.max_hl_paths.max(1));
    // the routes tried: the best ranked paths, then each channel of P* alone (innermost
    // first). A passage is one straight push, so the one through P*'s last opening often
    // threads the openings before it too (a compartment's front and a hole in its back,
    // two walls on one axis), where joining keyframes between them would be hard.
    let mut routes: Vec<Vec<NodeId>> = topo.paths[..n_hl].iter().map(|p| p.nodes.clone()).collect();
    if let Some(best) = topo.paths.first() {
        for n in best.nodes.iter().rev() {
            if let NodeId::Channel(_) = n {
                let single = vec![NodeId::Start, *n, NodeId::Goal];
                if !routes.contains(&single) {
                    routes.push(single);
                }
            }
        }
    }
    let n_star_routes = routes.len();
    // then each channel that the goal or the start holds the object in (an insertion, an
    // extraction), alone: its passage is made from that state, and a route that misses the
    // channel would leave its hardest part (threading the goal's own opening) to one BiRRT
    // segment. A compartment's back hole is such a channel while P* ends at its front.
    for (c, ch) in topo.channels.iter().enumerate() {
        if holds_in_opening(scene, ch, &p.goal) || holds_in_opening(scene, ch, &p.start) {
            let single = vec![NodeId::Start, NodeId::Channel(c), NodeId::Goal];
            if !routes.contains(&single) {
                routes.push(single);
            }
        }
    }
    if n_hl == 0 {
        let path = direct.run(p, params, overall, &mut iterations, obs);
        return fallback(
            path,
            "no high-level path joins start and goal (no channel-graph route)".into(),
            iterations,
            info,
        );
    }
    // the goal's (or start's) own channels go first: a straight pull-back out of one, with a
    // clear entry, is the strongest evidence of a route there is, and two pull-backs refuse
    // one without it before anything else is sampled. Tried after P*'s routes, each of which
    // the direct search catches up with, `compartment` paid about three times over for its
    // winning route (BENCHMARKS.md).
    let order: Vec<usize> = (n_star_routes..routes.len())
        .chain(0..n_star_routes)
        .collect();
    let mut prepared: Vec<Option<Result<Prepared, String>>> =
        (0..routes.len()).map(|_| None).collect();
    let mut cache = SegmentCache::new();
    let base = if params.b_min_iters > 0 {
        params.b_min_iters as f64
    } else {
        params.b_min * 1e3
    };
    let mut round = 0i32;
    let beside = |round: i32| {
        format!(
            "no keyframe sequence connected in {} pass(es); the start -> goal BiRRT beside them did",
            round + 1
        )
    };
    loop {
        let round_start = direct.other_checks(p);
        for &rank in &order {
            let slot = &mut prepared[rank];
            if overall.expired() {
                break;
            }
            if slot.is_none() {
                let mut prep = prepare(
                    scene,
                    topo,
                    p,
                    params,
                    variant,
                    rank,
                    &routes[rank],
                    rank >= n_star_routes,
                    overall,
                    rng,
                    obs,
                );
                // the goal's (or start's) own channel is worth a route of its own only when
                // the object comes straight out of it from that state, all the way and clear
                // of the wall; otherwise its passes would only cost time
                if rank >= n_star_routes {
                    if let Ok(pr) = &prep {
                        let straight = pr
                            .channels
                            .iter()
                            .all(|ck| ck.keys.iter().any(|k| k.anchored && k.clear_entry));
                        if !straight {
                            prep = Err(format!(
                                "route {rank}: no straight pull-back from the goal or start through its channel"
                            ));
                        }
                    }
                }
                *slot = Some(prep);
                if let Some(path) = direct.catch_up(p, params, overall, &mut iterations, obs) {
                    return fallback(Some(path), beside(round), iterations, info);
                }
            }
            let Some(Ok(prep)) = slot else {
                continue;
            };
            info.insert(
                "keyframes".into(),
                prep.channels
                    .iter()
                    .map(|c| c.keys.len())
                    .collect::<Vec<_>>()
                    .into(),
            );
            let found = stage(obs, "connection", |obs| {
                connect_pass(
                    prep,
                    p,
                    params,
                    base * params.kappa.powi(round) * route_share(params, &routes[rank]),
                    overall,
                    &mut cache,
                    &mut iterations,
                    rng,
                    obs,
                )
            });
            if let Some(path) = found {
                info.insert("high_level_rank".into(), prep.rank.into());
                info.insert(
                    "high_level_path".into(),
                    serde_json::json!(routes[prep.rank]),
                );
                info.insert("rounds".into(), (round + 1).into());
                info.insert("sequences".into(), prep.sequences.len().into());
                if prep.rank >= n_star_routes {
                    info.insert(
                        "high_level_fallback".into(),
                        "the channel the goal or start holds the object in, alone, pulled straight out of it (tried before P*)".into(),
                    );
                } else if prep.rank >= n_hl {
                    info.insert(
                        "high_level_fallback".into(),
                        "P* did not connect; one of its channels alone did".into(),
                    );
                } else if prep.rank > 0 {
                    info.insert(
                        "high_level_fallback".into(),
                        format!("P* did not connect; high-level path {} did", prep.rank).into(),
                    );
                }
                return RawPlan {
                    path: Some(path),
                    iterations,
                    failed_stage: None,
                    info,
                };
            }
            if let Some(path) = direct.catch_up(p, params, overall, &mut iterations, obs) {
                return fallback(Some(path), beside(round), iterations, info);
            }
        }
        info.insert("rounds".into(), (round + 1).into());
        if overall.expired() {
            break;
        }
        let any_ready = prepared.iter().any(|x| matches!(x, Some(Ok(_))));
        if !any_ready {
            // no high-level path has keyframes: everything left goes to the direct search
            let why: Vec<String> = prepared
                .iter()
                .filter_map(|x| match x {
                    Some(Err(e)) => Some(e.clone()),
                    _ => None,
                })
                .collect();
            let path = direct.run(p, params, overall, &mut iterations, obs);
            return fallback(
                path,
                format!("no keyframes on any high-level path ({})", why.join("; ")),
                iterations,
                info,
            );
        }
        // the direct search has caught up after every step; a pass that could do nothing
        // more (every segment's budget spent) leaves it the rest of the time
        if direct.other_checks(p) == round_start {
            let path = direct.run(p, params, overall, &mut iterations, obs);
            return fallback(path, beside(round), iterations, info);
        }
        if overall.expired() {
            break;
        }
        round += 1;
    }
    info.insert(
        "failure".into(),
        format!("no keyframe sequence connected end to end within the time limit ({} pass(es) with growing budgets), nor the start -> goal BiRRT beside them", round + 1).into(),
    );
    RawPlan {
        path: None,
        iterations,
        failed_stage: Some("connection".into()),
        info,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A route through c channels gets route_decay^(c - 1) of the segment budget; a route
    /// through none (start -> goal) or one gets all of it.
    #[test]
    fn route_share_halves_per_channel_past_the_first() {
        let params = PlannerParams::default();
        assert_eq!(params.route_decay, 0.5);
        let route = |c: usize| {
            let mut r = vec![NodeId::Start];
            r.extend((0..c).map(NodeId::Channel));
            r.push(NodeId::Goal);
            r
        };
        let got: Vec<f64> = (0..4).map(|c| route_share(&params, &route(c))).collect();
        assert_eq!(got, vec![1.0, 1.0, 0.5, 0.25]);
        let paper = PlannerParams {
            route_decay: 1.0,
            ..Default::default()
        };
        assert_eq!(route_share(&paper, &route(3)), 1.0);
    }
}
