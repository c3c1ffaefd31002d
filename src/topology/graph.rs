//! The channel graph G_ch (nodes: start, goal, channels; weighted edges) and the high-level
//! search: BFS over simple paths with at most L_max edges, scored by the paper's
//! W(P) = (sum_{i<g} w_{v_i} w_{e(i,i+1)} + w_{v_g}) / |P|^gamma.

use nalgebra::Vector3;
use serde::{Serialize, Serializer};
use std::collections::{HashMap, VecDeque};

/// A node of the channel graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum NodeId {
    Start,
    Channel(usize),
    Goal,
}

impl Serialize for NodeId {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            NodeId::Start => s.serialize_str("start"),
            NodeId::Goal => s.serialize_str("goal"),
            NodeId::Channel(i) => s.serialize_u64(*i as u64),
        }
    }
}

impl std::fmt::Display for NodeId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NodeId::Start => write!(f, "start"),
            NodeId::Goal => write!(f, "goal"),
            NodeId::Channel(i) => write!(f, "{i}"),
        }
    }
}

#[derive(Clone, Debug)]
pub struct GraphNode {
    pub id: NodeId,
    /// w_v (1 for start and goal).
    pub weight: f64,
    pub center: Vector3<f64>,
}

#[derive(Clone, Debug, Serialize)]
pub struct GraphEdge {
    pub from: NodeId,
    pub to: NodeId,
    pub xi: f64,
    pub distance: f64,
    pub weight: f64,
}

#[derive(Clone, Debug, Default)]
pub struct ChannelGraph {
    pub nodes: Vec<GraphNode>,
    /// Kept edges (w_e > epsilon), undirected.
    pub edges: Vec<GraphEdge>,
}

#[derive(Clone, Debug, Serialize)]
pub struct ScoredPath {
    pub nodes: Vec<NodeId>,
    pub score: f64,
}

impl ChannelGraph {
    pub fn node(&self, id: NodeId) -> Option<&GraphNode> {
        self.nodes.iter().find(|n| n.id == id)
    }

    pub fn edge_weight(&self, a: NodeId, b: NodeId) -> Option<f64> {
        self.edges
            .iter()
            .find(|e| (e.from == a && e.to == b) || (e.from == b && e.to == a))
            .map(|e| e.weight)
    }

    /// The paper's score of a path given as node ids (start first, goal last).
    pub fn score(&self, path: &[NodeId], gamma: f64) -> f64 {
        Index::new(self).score(path, gamma)
    }

    /// Every simple start -> goal path with at most `l_max` edges (breadth first, at most
    /// `max_paths`), scored and sorted best first; ties go to the shorter path, then to the
    /// lexicographically smaller.
    /// `max_paths` also bounds the partial paths held, so a dense graph cannot blow up; the
    /// second value says whether that bound cut the search short.
    pub fn ranked_paths(
        &self,
        l_max: usize,
        gamma: f64,
        max_paths: usize,
    ) -> (Vec<ScoredPath>, bool) {
        let index = Index::new(self);
        let mut out = Vec::new();
        let mut truncated = false;
        let mut queue: VecDeque<Vec<NodeId>> = VecDeque::from([vec![NodeId::Start]]);
        'search: while let Some(path) = queue.pop_front() {
            let last = *path.last().unwrap_or(&NodeId::Start);
            if path.len() > l_max {
                continue; // already l_max edges
            }
            for &n in index.neighbours(last) {
                if path.contains(&n) {
                    continue;
                }
                if out.len() + queue.len() >= max_paths {
                    truncated = true;
                    break 'search;
                }
                let mut p = path.clone();
                p.push(n);
                if n == NodeId::Goal {
                    let score = index.score(&p, gamma);
                    out.push(ScoredPath { nodes: p, score });
                } else if p.len() <= l_max {
                    queue.push_back(p); // room for at least one more edge
                }
            }
        }
        out.sort_by(|a, b| {
            b.score
                .partial_cmp(&a.score)
                .unwrap_or(std::cmp::Ordering::Equal)
                .then(a.nodes.len().cmp(&b.nodes.len()))
                .then(a.nodes.cmp(&b.nodes))
        });
        (out, truncated)
    }
}

/// Adjacency and weights by node, so the search does no linear scans.
struct Index {
    weight: HashMap<NodeId, f64>,
    edge: HashMap<(NodeId, NodeId), f64>,
    adjacency: HashMap<NodeId, Vec<NodeId>>,
}

impl Index {
    fn new(g: &ChannelGraph) -> Index {
        let weight = g.nodes.iter().map(|n| (n.id, n.weight)).collect();
        let mut edge = HashMap::new();
        let mut adjacency: HashMap<NodeId, Vec<NodeId>> = HashMap::new();
        for e in &g.edges {
            edge.insert((e.from, e.to), e.weight);
            edge.insert((e.to, e.from), e.weight);
            adjacency.entry(e.from).or_default().push(e.to);
            adjacency.entry(e.to).or_default().push(e.from);
        }
        for v in adjacency.values_mut() {
            v.sort();
        }
        Index {
            weight,
            edge,
            adjacency,
        }
    }

    fn neighbours(&self, a: NodeId) -> &[NodeId] {
        self.adjacency.get(&a).map(|v| v.as_slice()).unwrap_or(&[])
    }

    fn score(&self, path: &[NodeId], gamma: f64) -> f64 {
        let w = |id: &NodeId| self.weight.get(id).copied().unwrap_or(0.0);
        let mut sum: f64 = path
            .windows(2)
            .map(|p| w(&p[0]) * self.edge.get(&(p[0], p[1])).copied().unwrap_or(0.0))
            .sum();
        if let Some(last) = path.last() {
            sum += w(last);
        }
        sum / (path.len() as f64).powf(gamma)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// start - 0 - goal, start - 1 - goal, start - 0 - 1 - goal, and a direct start - goal
    /// edge, with weights chosen by hand.
    fn graph() -> ChannelGraph {
        let node = |id, weight| GraphNode {
            id,
            weight,
            center: Vector3::zeros(),
        };
        let edge = |from, to, weight| GraphEdge {
            from,
            to,
            xi: 1.0,
            distance: 1.0 / weight,
            weight,
        };
        ChannelGraph {
            nodes: vec![
                node(NodeId::Start, 1.0),
                node(NodeId::Channel(0), 2.5),
                node(NodeId::Channel(1), 1.5),
                node(NodeId::Goal, 1.0),
            ],
            edges: vec![
                edge(NodeId::Start, NodeId::Channel(0), 2.0),
                edge(NodeId::Channel(0), NodeId::Goal, 4.0),
                edge(NodeId::Start, NodeId::Channel(1), 3.0),
                edge(NodeId::Channel(1), NodeId::Goal, 1.0),
                edge(NodeId::Channel(0), NodeId::Channel(1), 0.5),
                edge(NodeId::Start, NodeId::Goal, 0.4),
            ],
        }
    }

    #[test]
    fn scores_by_hand() {
        let g = graph();
        use NodeId::*;
        // (1*2 + 2.5*4 + 1) / 3^3 = 13 / 27
        assert!((g.score(&[Start, Channel(0), Goal], 3.0) - 13.0 / 27.0).abs() < 1e-12);
        // (1*3 + 1.5*1 + 1) / 27 = 5.5 / 27
        assert!((g.score(&[Start, Channel(1), Goal], 3.0) - 5.5 / 27.0).abs() < 1e-12);
        // (1*0.4 + 1) / 2^3 = 1.4 / 8
        assert!((g.score(&[Start, Goal], 3.0) - 0.175).abs() < 1e-12);
        // (1*2 + 2.5*0.5 + 1.5*1 + 1) / 4^3 = 5.75 / 64
        assert!((g.score(&[Start, Channel(0), Channel(1), Goal], 3.0) - 5.75 / 64.0).abs() < 1e-12);
        // (1*3 + 1.5*0.5 + 2.5*4 + 1) / 64 = 14.75 / 64
        assert!(
            (g.score(&[Start, Channel(1), Channel(0), Goal], 3.0) - 14.75 / 64.0).abs() < 1e-12
        );
    }

    #[test]
    fn bfs_finds_every_simple_path_and_ranks_them() {
        use NodeId::*;
        let g = graph();
        let (paths, truncated) = g.ranked_paths(4, 3.0, 1000);
        assert!(!truncated);
        let got: Vec<Vec<NodeId>> = paths.iter().map(|p| p.nodes.clone()).collect();
        assert_eq!(
            got,
            vec![
                vec![Start, Channel(0), Goal],             // 0.4815
                vec![Start, Channel(1), Channel(0), Goal], // 0.2305
                vec![Start, Channel(1), Goal],             // 0.2037
                vec![Start, Goal],                         // 0.175
                vec![Start, Channel(0), Channel(1), Goal], // 0.0898
            ]
        );
        // L_max = 2 edges drops the two three-edge paths
        assert_eq!(g.ranked_paths(2, 3.0, 1000).0.len(), 3);
        // a tight bound stops the search and says so
        let (few, cut) = g.ranked_paths(4, 3.0, 3);
        assert!(cut && few.len() < 5);
        // gamma = 0 favours the longest sum
        assert_eq!(
            g.ranked_paths(4, 0.0, 1000).0[0].nodes,
            vec![Start, Channel(1), Channel(0), Goal]
        );
    }
}
