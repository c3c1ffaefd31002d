//! TAPOM's low level (paper Sec. IV, Algorithms 2 and 3): keyframes sampled in the channels of
//! the high-level path, Select, local RRTs per keyframe merged when they connect,
//! Prioritize by merged tree size, then BiRRT connection of keyframe sequences with a budget
//! that starts at B_min and grows by kappa after every connected segment. When P* cannot be
//! connected, the next high-level paths are tried before giving up.

use super::budget::Budget;
use super::problem::{Problem, RawPlan, Settings};
use super::rrt_connect::bi_rrt;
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
    rng: &mut R,
) -> Vec<Config> {
    let ch = &topo.channels[channel];
    let s = crate::topology::pose_sampling(scene, params);
    let mut out: Vec<Config> = Vec::new();
    let attempts = params.n_key * 40;
    let mut hint = scene.start.clone();
    for _ in 0..attempts {
        if out.len() >= params.n_key {
            break;
        }
        let poses = sampling::sample_channel_poses(ch, p.validity.checker, &s, 1, rng);
        let Some(pose) = poses.first() else { continue };
        let target = scene.tip_target_for_object(pose);
        for q in scene.ik.solve(&scene.robot, &target, Some(&hint), rng) {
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

/// Keyframes with their priority for one channel.
struct ChannelKeys {
    channel: usize,
    keys: Vec<Config>,
    /// Merged tree size per key (the priority).
    score: Vec<usize>,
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
    overall: &Budget,
    rng: &mut R,
    obs: &mut dyn Observer,
) -> Result<Prepared, String> {
    let hl = &topo.paths[rank];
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
    let mut per_channel: Vec<ChannelKeys> = Vec::new();
    stage(obs, "keyframes", |obs| {
        for &c in &channels {
            let all = keyframes(scene, p, topo, c, params, rng);
            for (i, q) in all.iter().enumerate() {
                obs.event(&Event::Keyframe {
                    channel: c,
                    index: i,
                    q: q.clone(),
                });
            }
            if all.is_empty() {
                return Err(format!(
                    "channel {c}: no collision-free keyframe in {} channel-pose samples",
                    params.n_key * 40
                ));
            }
            let kept = select(&all, params.n_select);
            obs.event(&Event::Selected {
                channel: c,
                indices: kept.clone(),
            });
            per_channel.push(ChannelKeys {
                channel: c,
                keys: kept.iter().map(|&i| all[i].clone()).collect(),
                score: vec![],
            });
        }
        Ok(())
    })?;
    stage(obs, "local_trees", |obs| {
        for ck in &mut per_channel {
            let bounds = padded_box(&ck.keys, params.local_pad, &p.bounds);
            let trees: Vec<Tree> = ck
                .keys
                .iter()
                .map(|k| {
                    local_tree(
                        p,
                        k,
                        &bounds,
                        params.local_iters,
                        params.range,
                        overall,
                        rng,
                    )
                })
                .collect();
            for (k, t) in trees.iter().enumerate() {
                obs.event(&Event::LocalTree {
                    channel: ck.channel,
                    keyframe: k,
                    nodes: t.configs(),
                    parents: t.parents(),
                });
            }
            let mut uf: Vec<usize> = (0..trees.len()).collect();
            for a in 0..trees.len() {
                for b in a + 1..trees.len() {
                    if find(&mut uf, a) != find(&mut uf, b)
                        && trees_connect(p, &trees[a], &trees[b])
                    {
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
            for (k, t) in trees.iter().enumerate() {
                *size.entry(find(&mut uf, k)).or_default() += t.len();
            }
            ck.score = (0..trees.len()).map(|k| size[&find(&mut uf, k)]).collect();
            for (k, &s) in ck.score.iter().enumerate() {
                obs.event(&Event::Priority {
                    channel: ck.channel,
                    keyframe: k,
                    score: s,
                });
            }
        }
    });
    // keyframe sequences: one keyframe per channel, best summed score first
    let mut seqs: Vec<(usize, Vec<usize>)> = vec![(0, vec![])];
    for ck in &per_channel {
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
    if variant.prioritize {
        seqs.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
    }
    Ok(Prepared {
        rank,
        channels: per_channel,
        sequences: seqs.into_iter().map(|(_, s)| s).collect(),
    })
}

/// Segment results by (high-level rank, from, to): keyframes are sampled per high-level path,
/// so a label like `c0k1` only names the same configuration within one path.
type SegmentCache = HashMap<(usize, String, String), Result<Vec<Config>, u64>>;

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
        let mut points: Vec<(Option<(usize, usize)>, Config)> = vec![(None, p.start.clone())];
        for (ci, &k) in seq.iter().enumerate() {
            points.push((
                Some((prep.channels[ci].channel, k)),
                prep.channels[ci].keys[k].clone(),
            ));
        }
        points.push((None, p.goal.clone()));
        let mut level = 0i32;
        let mut path: Vec<Config> = vec![p.start.clone()];
        let mut ok = true;
        for w in points.windows(2) {
            let (from, to) = (label(w[0].0, "start"), label(w[1].0, "goal"));
            let units = (base * params.kappa.powi(level)).round() as u64;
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
            let seg = match cache.get(&key) {
                Some(Ok(s)) => Some(s.clone()),
                Some(Err(spent)) if *spent >= units => None,
                _ => {
                    let settings = Settings::of(params);
                    let (res, it, _) =
                        bi_rrt(p, &settings, &w[0].1, &w[1].1, &p.bounds, &budget, rng);
                    *iterations += it;
                    obs.event(&Event::Segment {
                        from: from.clone(),
                        to: to.clone(),
                        budget: text,
                        success: res.is_some(),
                        iterations: it,
                    });
                    // a failure cut short by the overall limit says nothing about the segment
                    if res.is_some() || !overall.expired() {
                        cache.insert(key, res.clone().ok_or(units));
                    }
                    res
                }
            };
            match seg {
                Some(s) => {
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

/// Runs the low level on the ranked high-level paths of `topo`: P* first, then its fallbacks.
/// When a full pass over all of them connects nothing and time is left, another pass runs
/// with every budget multiplied by kappa (segments that failed are retried only with a larger
/// budget), until the overall limit.
#[allow(clippy::too_many_arguments)]
pub fn plan<R: Rng>(
    scene: &Scene,
    topo: &Topology,
    p: &Problem<CheckerSpace<'_>>,
    params: &PlannerParams,
    variant: Variant,
    overall: &Budget,
    rng: &mut R,
    obs: &mut dyn Observer,
) -> RawPlan {
    let mut iterations = 0u64;
    let mut info = serde_json::Map::new();
    let n_hl = topo.paths.len().min(params.max_hl_paths.max(1));
    if n_hl == 0 {
        info.insert(
            "failure".into(),
            "no high-level path joins start and goal (no channel-graph route)".into(),
        );
        return RawPlan {
            path: None,
            iterations,
            failed_stage: Some("high_level".into()),
            info,
        };
    }
    let mut prepared: Vec<Option<Result<Prepared, String>>> = (0..n_hl).map(|_| None).collect();
    let mut cache = SegmentCache::new();
    let base = if params.b_min_iters > 0 {
        params.b_min_iters as f64
    } else {
        params.b_min * 1e3
    };
    let mut round = 0i32;
    loop {
        for (rank, slot) in prepared.iter_mut().enumerate() {
            if overall.expired() {
                break;
            }
            if slot.is_none() {
                *slot = Some(prepare(
                    scene, topo, p, params, variant, rank, overall, rng, obs,
                ));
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
                    base * params.kappa.powi(round),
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
                    serde_json::json!(topo.paths[prep.rank].nodes),
                );
                info.insert("rounds".into(), (round + 1).into());
                info.insert("sequences".into(), prep.sequences.len().into());
                if prep.rank > 0 {
                    info.insert(
                        "fallback".into(),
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
        }
        let any_ready = prepared.iter().any(|x| matches!(x, Some(Ok(_))));
        if overall.expired() || !any_ready || round > 30 {
            break;
        }
        round += 1;
    }
    info.insert("rounds".into(), (round + 1).into());
    let keyframe_failures: Vec<String> = prepared
        .iter()
        .filter_map(|x| match x {
            Some(Err(e)) => Some(e.clone()),
            _ => None,
        })
        .collect();
    let (stage_name, why) = if prepared.iter().all(|x| matches!(x, Some(Err(_)))) {
        ("keyframes", keyframe_failures.join("; "))
    } else {
        ("connection", format!("no keyframe sequence connected end to end within the time limit ({} pass(es) with growing budgets)", round + 1))
    };
    info.insert("failure".into(), why.into());
    RawPlan {
        path: None,
        iterations,
        failed_stage: Some(stage_name.into()),
        info,
    }
}
