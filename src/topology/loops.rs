//! Candidate loops: the chordless simple cycles of the contact graph with 3 to
//! `max_loop_len` nodes. A minimum cycle basis would miss faces (a cube frame has 7
//! independent cycles but 6 faces plus many non-face cycles), so cycles are enumerated
//! directly: from each start node, depth-first over higher-numbered nodes only (each cycle is
//! found from its smallest node, in one direction), with iterative deepening so short cycles
//! come first and a per-node step budget so large scaffolds stay fast.

use super::contact::ContactGraph;

/// Enumeration limits.
#[derive(Clone, Copy, Debug)]
pub struct LoopSearch {
    pub max_len: usize,
    /// DFS steps per start node and depth, summed over depths.
    pub steps_per_node: usize,
}

/// A cycle as node indices, starting at its smallest node, second node smaller than last.
pub type Cycle = Vec<usize>;

/// Every chordless cycle of length 3..=max_len (within the budget), shortest first, each
/// length in discovery order.
pub fn chordless_cycles(g: &ContactGraph, search: LoopSearch) -> (Vec<Cycle>, bool) {
    let mut out = Vec::new();
    let mut truncated = false;
    for s in 0..g.nodes {
        let mut budget = search.steps_per_node;
        for len in 3..=search.max_len.max(3) {
            let mut path = vec![s];
            if !dfs(g, s, len, &mut path, &mut out, &mut budget) {
                truncated = true;
                break;
            }
        }
    }
    out.sort_by_key(|c| c.len());
    (out, truncated)
}

/// Extends `path` to cycles of exactly `len` nodes. Returns false when the budget ran out.
fn dfs(
    g: &ContactGraph,
    s: usize,
    len: usize,
    path: &mut Vec<usize>,
    out: &mut Vec<Cycle>,
    budget: &mut usize,
) -> bool {
    let last = *path.last().unwrap_or(&s);
    for v in g.neighbours(last) {
        if *budget == 0 {
            return false;
        }
        *budget -= 1;
        if v <= s || path.contains(&v) {
            continue;
        }
        // no chord from v to the interior of the path (everything but `last` and the start)
        if path
            .get(1..path.len().saturating_sub(1))
            .unwrap_or(&[])
            .iter()
            .any(|&u| g.adjacent(u, v))
        {
            continue;
        }
        let closes = path.len() >= 2 && g.adjacent(v, s);
        if path.len() + 1 == len {
            // a cycle closes at v; count each cycle once (second node < last node)
            if closes && path.len() >= 2 && path[1] < v {
                let mut c = path.clone();
                c.push(v);
                out.push(c);
            }
            continue;
        }
        if closes {
            continue; // any longer path through v would have the chord v-s
        }
        path.push(v);
        let ok = dfs(g, s, len, path, out, budget);
        path.pop();
        if !ok {
            return false;
        }
    }
    true
}
