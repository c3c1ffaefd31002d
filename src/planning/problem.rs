//! What every planner is given (the same checker, bounds, motion check and step) and what it
//! returns, so TAPOM and the baselines are compared on equal terms.

use super::space::{distance, steer, Config};
use crate::collision::{Checker, MotionCheck};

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
    pub fn failed(stage: &str, iterations: u64) -> RawPlan {
        RawPlan {
            path: None,
            iterations,
            failed_stage: Some(stage.into()),
            info: Default::default(),
        }
    }
}
