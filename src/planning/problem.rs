//! What every planner is given (the same checker, bounds, motion check and step) and what it
//! returns, so TAPOM and the baselines are compared on equal terms.

use super::space::{distance, sample, steer, Config};
use super::tree::Tree;
use crate::collision::{Checker, MotionCheck};
use rand::Rng;

pub struct Problem<'a> {
    pub checker: &'a Checker,
    pub start: Config,
    pub goal: Config,
    /// Sampling bounds per joint (the joint limits).
    pub bounds: Vec<(f64, f64)>,
    pub motion: MotionCheck,
    /// Largest extension step (rad).
    pub range: f64,
    pub goal_bias: f64,
    pub prm_k: usize,
}

impl Problem<'_> {
    pub fn valid(&self, q: &[f64]) -> bool {
        self.checker.is_valid(q)
    }

    pub fn edge_valid(&self, a: &[f64], b: &[f64]) -> bool {
        self.checker.motion_valid(a, b, self.motion)
    }

    /// Steer from `from` towards `to` by at most `range`; the new state if the edge is valid.
    pub fn extend(&self, from: &[f64], to: &[f64]) -> Option<Config> {
        let q = steer(from, to, self.range);
        if distance(from, &q) < 1e-12 {
            return None;
        }
        (self.valid(&q) && self.edge_valid(from, &q)).then_some(q)
    }

    /// A uniform sample, or the goal with probability `goal_bias`.
    pub fn biased_sample<R: Rng>(&self, rng: &mut R) -> Config {
        if rng.random::<f64>() < self.goal_bias {
            self.goal.clone()
        } else {
            sample(&self.bounds, rng)
        }
    }

    /// The path start -> goal through tree node `i`, if `i` is the goal itself or sees it
    /// within `range` with a valid edge. The last state is the goal exactly.
    pub fn reach_goal(&self, tree: &Tree, i: usize) -> Option<Vec<Config>> {
        let q = &tree.nodes[i];
        let d = distance(q, &self.goal);
        let at_goal = d < 1e-12 && i != 0;
        let sees_goal = at_goal || (d <= self.range && self.edge_valid(q, &self.goal));
        if !sees_goal {
            return None;
        }
        let mut path = tree.path_to(i);
        if at_goal {
            path.pop();
        }
        path.push(self.goal.clone());
        Some(path)
    }
}

/// A planner's answer: the raw path (start to goal) or why there is none.
#[derive(Clone, Debug, Default)]
pub struct RawPlan {
    pub path: Option<Vec<Config>>,
    pub iterations: u64,
    /// The stage that failed when there is no path ("search", "keyframes", ...).
    pub failed_stage: Option<String>,
    /// Planner-specific numbers for the JSON report (tree sizes, keyframe counts, ...).
    pub info: serde_json::Map<String, serde_json::Value>,
}

impl RawPlan {
    /// The result of a search: failed in stage "search" when there is no path; `info` adds
    /// planner-specific numbers.
    pub fn search(
        path: Option<Vec<Config>>,
        iterations: u64,
        info: &[(&str, serde_json::Value)],
    ) -> RawPlan {
        let failed_stage = path.is_none().then(|| "search".to_string());
        let info = info
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect();
        RawPlan {
            path,
            iterations,
            failed_stage,
            info,
        }
    }

    pub fn failed(stage: &str, iterations: u64) -> RawPlan {
        RawPlan {
            path: None,
            iterations,
            failed_stage: Some(stage.into()),
            info: Default::default(),
        }
    }
}
