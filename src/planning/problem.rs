//! What every planner is given (a validity checker, start, goal and sampling bounds) and
//! what it returns, so TAPOM and the baselines are compared on equal terms. How a planner
//! searches (its step, goal bias, roadmap degree) is in [`Settings`], apart from the
//! problem, as in OMPL and VAMP.

use super::space::{distance, sample_into, steer_into, Config};
use super::tree::Tree;
use super::validity::Validity;
use rand::Rng;

/// Search settings shared by the planners.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Largest extension step (rad).
    pub range: f64,
    /// Fraction of samples replaced by the goal (single-tree planners).
    pub goal_bias: f64,
    /// Neighbours per roadmap vertex (PRM).
    pub prm_k: usize,
}

impl Settings {
    pub fn of(params: &crate::params::PlannerParams) -> Settings {
        Settings {
            range: params.range,
            goal_bias: params.goal_bias,
            prm_k: params.prm_k,
        }
    }
}

/// A planning query on a validity checker `V`.
pub struct Problem<V> {
    pub validity: V,
    pub start: Config,
    pub goal: Config,
    /// Sampling bounds per joint (the joint limits).
    pub bounds: Vec<(f64, f64)>,
}

impl<V: Validity> Problem<V> {
    pub fn valid(&self, q: &[f64]) -> bool {
        self.validity.is_valid(q)
    }

    /// Is the motion a -> b valid (`b` checked, `a` assumed valid)?
    pub fn edge_valid(&self, a: &[f64], b: &[f64]) -> bool {
        self.validity.motion_valid(a, b)
    }

    /// Steers from `from` towards `to` by at most `range` into `out`; true when it moved and
    /// the motion is valid (the motion check covers the new state).
    pub fn extend_into(&self, from: &[f64], to: &[f64], range: f64, out: &mut Config) -> bool {
        steer_into(from, to, range, out);
        distance(from, out) >= 1e-12 && self.edge_valid(from, out)
    }

    /// [`Problem::extend_into`] into a new vector: the new state when the motion is valid.
    pub fn extend(&self, from: &[f64], to: &[f64], range: f64) -> Option<Config> {
        let mut q = Vec::with_capacity(from.len());
        self.extend_into(from, to, range, &mut q).then_some(q)
    }

    /// [`Problem::biased_sample_into`] into a new vector.
    pub fn biased_sample<R: Rng>(&self, goal_bias: f64, rng: &mut R) -> Config {
        let mut q = Vec::with_capacity(self.bounds.len());
        self.biased_sample_into(goal_bias, rng, &mut q);
        q
    }

    /// A uniform sample, or the goal with probability `goal_bias`, into `out`.
    pub fn biased_sample_into<R: Rng>(&self, goal_bias: f64, rng: &mut R, out: &mut Config) {
        if rng.random::<f64>() < goal_bias {
            out.clear();
            out.extend_from_slice(&self.goal);
        } else {
            sample_into(&self.bounds, rng, out);
        }
    }

    /// The path start -> goal through tree node `i`, if `i` is the goal itself or sees it
    /// within `range` with a valid edge. The last state is the goal exactly.
    pub fn reach_goal(&self, tree: &Tree, i: usize, range: f64) -> Option<Vec<Config>> {
        let q = tree.node(i);
        let d = distance(q, &self.goal);
        let at_goal = d < 1e-12 && i != 0;
        let sees_goal = at_goal || (d <= range && self.edge_valid(q, &self.goal));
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
