//! Roadmap baselines: PRM (Kavraki, Švestka, Latombe and Overmars 1996) and Lazy PRM (Bohlin
//! and Kavraki 2000), both in the k-nearest form: every vertex is joined to its `s.prm_k`
//! nearest earlier vertices. Start and goal are ordinary vertices (0 and 1), connected the
//! same way as samples.
//!
//! They stand for the multi-query family: the roadmap does not grow towards the goal, so
//! they show what uniform coverage costs on problems whose difficulty is one narrow passage.
//! PRM checks every roadmap edge as it is added, which is where its time goes; Lazy PRM
//! checks only the edges of candidate shortest paths, which is the usual remedy. Both return
//! the shortest path in their roadmap by edge length (Dijkstra), so their first path tends
//! to be shorter than a tree planner's, though it is not optimal.
//!
//! Everything is in vectors indexed by vertex and edge number, and ties in the search break
//! by index, so a seed gives one roadmap and one path.

use super::budget::Budget;
use super::kdtree::KdTree;
use super::problem::{Problem, RawPlan, Settings};
use super::space::{distance, sample, Config};
use super::validity::Validity;
use rand::Rng;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Samples Lazy PRM adds between searches. Small enough that the roadmap does not overshoot
/// much once a path exists, large enough that the searches (Dijkstra plus the edge checks on
/// each candidate path) are few compared with the samples.
const LAZY_BATCH: u64 = 100;

/// PRM: valid samples become vertices, each joined to its `s.prm_k` nearest vertices by
/// every edge that is valid. One iteration per sample (valid or not). The batch is a single
/// sample: the union-find test for start and goal in one component is O(α(n)), so it runs
/// after every vertex and the roadmap stops growing the moment they connect. Then Dijkstra
/// over edge lengths gives the path. An invalid start or goal never becomes a vertex, so the
/// search runs out its budget. info: `vertices`, `edges`.
pub fn plan<V: Validity, R: Rng>(
    p: &Problem<V>,
    s: &Settings,
    budget: &Budget,
    rng: &mut R,
) -> RawPlan {
    let mut rm = Roadmap::new(p.start.len());
    let mut uf = UnionFind::default();
    let add = |rm: &mut Roadmap, uf: &mut UnionFind, q: Config| -> usize {
        let near = rm.kd.k_nearest(&q, s.prm_k);
        let v = rm.add_vertex(q);
        uf.push();
        for j in near {
            if p.edge_valid(&rm.verts[v], &rm.verts[j]) {
                rm.add_edge(v, j, EdgeState::Valid);
                uf.union(v, j);
            }
        }
        v
    };
    let s = p
        .valid(&p.start)
        .then(|| add(&mut rm, &mut uf, p.start.clone()));
    let g = p
        .valid(&p.goal)
        .then(|| add(&mut rm, &mut uf, p.goal.clone()));
    let mut iters = 0u64;
    let connected =
        |uf: &mut UnionFind| matches!((s, g), (Some(s), Some(g)) if uf.find(s) == uf.find(g));
    while !connected(&mut uf) && !budget.done(iters) {
        iters += 1;
        let q = sample(&p.bounds, rng);
        if p.valid(&q) {
            add(&mut rm, &mut uf, q);
        }
    }
    let path = match (s, g) {
        (Some(s), Some(g)) if connected(&mut uf) => {
            rm.shortest(s, g).map(|(vs, _)| rm.configs(&vs, p))
        }
        _ => None,
    };
    finish(path, iters, &rm)
}

/// Lazy PRM: the roadmap is built with vertex checks only; its edges are assumed valid until
/// they lie on a shortest start-goal path. Then they are checked in path order, the first
/// invalid one is deleted and the search repeats; when no path is left, `LAZY_BATCH` more
/// samples are added. An edge found valid is remembered and never checked again. One
/// iteration per sample; the search between batches also stops at the deadline. info:
/// `vertices`, `edges` (not found invalid), `edges_checked`.
pub fn plan_lazy<V: Validity, R: Rng>(
    p: &Problem<V>,
    s: &Settings,
    budget: &Budget,
    rng: &mut R,
) -> RawPlan {
    let mut rm = Roadmap::new(p.start.len());
    let add = |rm: &mut Roadmap, q: Config| -> usize {
        let near = rm.kd.k_nearest(&q, s.prm_k);
        let v = rm.add_vertex(q);
        for j in near {
            rm.add_edge(v, j, EdgeState::Unknown);
        }
        v
    };
    let s = p.valid(&p.start).then(|| add(&mut rm, p.start.clone()));
    let g = p.valid(&p.goal).then(|| add(&mut rm, p.goal.clone()));
    let mut iters = 0u64;
    let mut checked = 0usize;
    let mut path = None;
    'grow: loop {
        if let (Some(s), Some(g)) = (s, g) {
            while let Some((vs, es)) = rm.shortest(s, g) {
                let mut all_valid = true;
                for e in es {
                    if rm.edges[e].state != EdgeState::Unknown {
                        continue;
                    }
                    let (a, b) = (rm.edges[e].a, rm.edges[e].b);
                    checked += 1;
                    if p.edge_valid(&rm.verts[a], &rm.verts[b]) {
                        rm.edges[e].state = EdgeState::Valid;
                    } else {
                        rm.edges[e].state = EdgeState::Invalid;
                        all_valid = false;
                        break;
                    }
                }
                if all_valid {
                    path = Some(rm.configs(&vs, p));
                    break 'grow;
                }
                if budget.expired() {
                    break 'grow;
                }
            }
        }
        if budget.done(iters) {
            break;
        }
        for _ in 0..LAZY_BATCH {
            if budget.done(iters) {
                break;
            }
            iters += 1;
            let q = sample(&p.bounds, rng);
            if p.valid(&q) {
                add(&mut rm, q);
            }
        }
    }
    let mut out = finish(path, iters, &rm);
    out.info.insert("edges_checked".into(), checked.into());
    out
}

fn finish(path: Option<Vec<Config>>, iterations: u64, rm: &Roadmap) -> RawPlan {
    let mut out = RawPlan {
        path,
        iterations,
        failed_stage: None,
        info: Default::default(),
    };
    out.info.insert("vertices".into(), rm.verts.len().into());
    let live = rm
        .edges
        .iter()
        .filter(|e| e.state != EdgeState::Invalid)
        .count();
    out.info.insert("edges".into(), live.into());
    if out.path.is_none() {
        out.failed_stage = Some("search".into());
    }
    out
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum EdgeState {
    Unknown,
    Valid,
    Invalid,
}

struct Edge {
    a: usize,
    b: usize,
    len: f64,
    state: EdgeState,
}

/// Vertices, undirected edges (with their check state) and per-vertex incidence lists.
struct Roadmap {
    kd: KdTree,
    verts: Vec<Config>,
    edges: Vec<Edge>,
    adj: Vec<Vec<usize>>,
}

impl Roadmap {
    fn new(dim: usize) -> Roadmap {
        Roadmap {
            kd: KdTree::new(dim),
            verts: Vec::new(),
            edges: Vec::new(),
            adj: Vec::new(),
        }
    }

    fn add_vertex(&mut self, q: Config) -> usize {
        self.kd.insert(&q);
        self.verts.push(q);
        self.adj.push(Vec::new());
        self.verts.len() - 1
    }

    fn add_edge(&mut self, a: usize, b: usize, state: EdgeState) {
        let e = self.edges.len();
        self.edges.push(Edge {
            a,
            b,
            len: distance(&self.verts[a], &self.verts[b]),
            state,
        });
        self.adj[a].push(e);
        self.adj[b].push(e);
    }

    /// Dijkstra from `s` to `g` over the edges not known invalid: the vertices and edges of
    /// the shortest path, or None when `g` is unreachable.
    fn shortest(&self, s: usize, g: usize) -> Option<(Vec<usize>, Vec<usize>)> {
        let mut dist = vec![f64::INFINITY; self.verts.len()];
        let mut via: Vec<Option<usize>> = vec![None; self.verts.len()];
        let mut heap = BinaryHeap::new();
        dist[s] = 0.0;
        heap.push(Entry(0.0, s));
        while let Some(Entry(d, v)) = heap.pop() {
            if d > dist[v] {
                continue;
            }
            if v == g {
                break;
            }
            for &e in &self.adj[v] {
                let edge = &self.edges[e];
                if edge.state == EdgeState::Invalid {
                    continue;
                }
                let w = if edge.a == v { edge.b } else { edge.a };
                let nd = d + edge.len;
                if nd < dist[w] {
                    dist[w] = nd;
                    via[w] = Some(e);
                    heap.push(Entry(nd, w));
                }
            }
        }
        if !dist[g].is_finite() {
            return None;
        }
        let (mut vs, mut es) = (vec![g], Vec::new());
        let mut v = g;
        while let Some(e) = via[v] {
            es.push(e);
            v = if self.edges[e].a == v {
                self.edges[e].b
            } else {
                self.edges[e].a
            };
            vs.push(v);
        }
        vs.reverse();
        es.reverse();
        Some((vs, es))
    }

    /// The configurations of a vertex path. Vertices 0 and 1 are `p.start` and `p.goal`
    /// themselves, so the ends are exact; a zero-edge path (start = goal vertex) cannot occur,
    /// as they are distinct vertices.
    fn configs<V: Validity>(&self, vs: &[usize], p: &Problem<V>) -> Vec<Config> {
        let mut path: Vec<Config> = vs.iter().map(|&v| self.verts[v].clone()).collect();
        debug_assert!(path.len() >= 2 && path[0] == p.start && path[path.len() - 1] == p.goal);
        path[0] = p.start.clone();
        let last = path.len() - 1;
        path[last] = p.goal.clone();
        path
    }
}

/// A heap entry ordered so that `BinaryHeap` pops the smallest distance first, ties by the
/// smaller vertex index.
#[derive(PartialEq)]
struct Entry(f64, usize);

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .0
            .total_cmp(&self.0)
            .then_with(|| other.1.cmp(&self.1))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Disjoint sets with union by size and path halving.
#[derive(Default)]
struct UnionFind {
    parent: Vec<usize>,
    size: Vec<usize>,
}

impl UnionFind {
    fn push(&mut self) {
        self.parent.push(self.parent.len());
        self.size.push(1);
    }

    fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] != x {
            self.parent[x] = self.parent[self.parent[x]];
            x = self.parent[x];
        }
        x
    }

    fn union(&mut self, a: usize, b: usize) {
        let (mut a, mut b) = (self.find(a), self.find(b));
        if a == b {
            return;
        }
        if self.size[a] < self.size[b] {
            std::mem::swap(&mut a, &mut b);
        }
        self.parent[b] = a;
        self.size[a] += self.size[b];
    }
}

#[cfg(test)]
mod tests {
    use super::super::rrt::tests::{
        blocked_goal_fails, finds_a_detour, finds_path_deterministically,
    };
    use super::*;

    #[test]
    fn prm_finds_a_valid_deterministic_path() {
        finds_path_deterministically("prm", plan);
    }

    #[test]
    fn prm_finds_a_detour() {
        finds_a_detour("prm", plan);
    }

    #[test]
    fn prm_fails_on_a_goal_in_collision() {
        blocked_goal_fails("prm", plan);
    }

    #[test]
    fn lazy_prm_finds_a_valid_deterministic_path() {
        finds_path_deterministically("lazy_prm", plan_lazy);
    }

    #[test]
    fn lazy_prm_finds_a_detour() {
        finds_a_detour("lazy_prm", plan_lazy);
    }

    #[test]
    fn lazy_prm_fails_on_a_goal_in_collision() {
        blocked_goal_fails("lazy_prm", plan_lazy);
    }

    #[test]
    fn dijkstra_takes_the_shorter_way_and_skips_invalid_edges() {
        let mut rm = Roadmap::new(2);
        for q in [[0.0, 0.0], [3.0, 0.0], [1.0, 1.0], [2.0, 1.0], [1.5, -3.0]] {
            rm.add_vertex(q.to_vec());
        }
        rm.add_edge(0, 2, EdgeState::Unknown);
        rm.add_edge(2, 3, EdgeState::Unknown);
        rm.add_edge(3, 1, EdgeState::Unknown);
        rm.add_edge(0, 4, EdgeState::Valid);
        rm.add_edge(4, 1, EdgeState::Valid);
        let (vs, es) = rm.shortest(0, 1).unwrap();
        assert_eq!(vs, vec![0, 2, 3, 1]);
        assert_eq!(es, vec![0, 1, 2]);
        rm.edges[1].state = EdgeState::Invalid;
        assert_eq!(rm.shortest(0, 1).unwrap().0, vec![0, 4, 1]);
        rm.edges[3].state = EdgeState::Invalid;
        assert!(rm.shortest(0, 1).is_none());
    }

    #[test]
    fn union_find_merges() {
        let mut uf = UnionFind::default();
        for _ in 0..6 {
            uf.push();
        }
        uf.union(0, 1);
        uf.union(2, 3);
        assert_ne!(uf.find(0), uf.find(3));
        uf.union(1, 3);
        assert_eq!(uf.find(0), uf.find(2));
        assert_ne!(uf.find(0), uf.find(5));
    }
}
