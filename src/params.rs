//! Every tunable number of the planner, with the defaults of the paper and of
//! `interpretation.md`. The scene's `[planner]` table overrides any of them (unknown keys are
//! an error, so a typo never silently falls back to a default); the command line overrides
//! the scene.

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerParams {
    // --- high level (paper Sec. III) ---
    /// Weight of reachability in the node weight.
    pub alpha: f64,
    /// Weight of passability in the node weight.
    pub beta: f64,
    /// Path-length penalty exponent in the path score.
    pub gamma: f64,
    /// Maximum number of edges of a high-level path.
    pub l_max: usize,
    /// Channel-graph edges are kept when w_e > epsilon.
    pub epsilon: f64,
    /// Two sub-obstacles closer than this (m) are in contact.
    pub contact_tolerance: f64,
    /// Longest loop (number of sub-obstacles) considered.
    pub max_loop_len: usize,
    /// Loops whose contact polygon is smaller (m^2) are degenerate.
    pub min_channel_area: f64,
    /// Non-planar when max point-plane distance > planarity_tol * polygon diameter.
    pub planarity_tol: f64,
    /// Sampled channel poses per channel for w_reach.
    pub reach_samples: usize,
    /// Sampled point pairs per channel-graph edge for xi.
    pub edge_samples: usize,
    /// Largest tilt (rad) of a sampled channel pose's long axis from its nominal direction.
    pub pose_tilt: f64,
    /// Depth-first steps per start node when enumerating loops (bounds large scenes).
    pub loop_steps: usize,
    /// Most high-level paths enumerated by the BFS.
    pub max_paths: usize,
    // --- low level (paper Sec. IV) ---
    /// Keyframes per channel.
    pub n_key: usize,
    /// Keyframes kept per channel by Select.
    pub n_select: usize,
    /// Padding (rad) of a channel's joint-space box for its local trees.
    pub local_pad: f64,
    /// Iterations of each local RRT.
    pub local_iters: usize,
    /// Budget growth factor after each connected segment.
    pub kappa: f64,
    /// First segment budget, seconds. The paper uses 20 s with OMPL's 0.01 rad range and a
    /// 600 s limit; tapom extends 0.2 rad per step and retries failed passes with budgets
    /// times kappa, so a small start (0.5 s) spends little on infeasible keyframe pairs and
    /// still grows to what a hard segment needs (measured in `cargo bench --bench planning`).
    pub b_min: f64,
    /// Overall planning time limit, seconds.
    pub time_limit: f64,
    /// When > 0, segment budgets count iterations (B_min = this many), which makes runs
    /// reproducible; otherwise they are seconds (`b_min`).
    pub b_min_iters: usize,
    /// Iterations of the start -> goal BiRRT that TAPOM runs before its high level (0: none);
    /// the same search then continues beside the keyframe passes.
    pub direct_probe_iters: usize,
    /// State checks the start -> goal BiRRT beside the passes gets per state check of
    /// everything else (the high level, keyframes, pushes, local trees, segments): it catches
    /// up after every step of a pass. 1 is an even split; more favours the direct search
    /// where the passes do not help, and delays the passes where they do. 0 runs the passes
    /// alone, with the direct search only once they can do nothing more (the paper's low
    /// level, for ablations and for tests of the passes).
    pub direct_share: f64,
    /// High-level paths tried, best first, before giving up (P* and its fallbacks).
    pub max_hl_paths: usize,
    /// A route through c channels gives each of its BiRRT segments route_decay^(c - 1) of
    /// the pass's budget (1: every route's segments alike, as in the paper). A route
    /// through more channels has more segments per pass, and on `pd` the three-channel
    /// route took most of the passes' iterations while one through a single channel won
    /// (BENCHMARKS.md, "Budgets by the route's channels").
    pub route_decay: f64,
    // --- sampling-based planners (TAPOM's trees and the baselines) ---
    /// Largest joint-space step (rad, Euclidean) of a tree extension.
    pub range: f64,
    /// Probability of sampling the goal (RRT, RRT*).
    pub goal_bias: f64,
    /// Neighbours per PRM vertex.
    pub prm_k: usize,
    /// Shortcutting attempts on a found path (0: none).
    pub shortcut_iters: usize,
    // --- collision ---
    /// Joint-space resolution (rad, max-norm) of discrete motion checks.
    pub motion_resolution: f64,
    // --- time parameterisation ---
    /// Acceleration limit (rad/s^2, m/s^2 for prismatic joints) of every joint whose URDF
    /// gives none (the URDF format has no acceleration attribute). 1.0 is MoveIt's default
    /// when joint_limits.yaml sets none.
    pub joint_acceleration: f64,
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            alpha: 1.0,
            beta: 2.0,
            gamma: 3.0,
            l_max: 4,
            epsilon: 0.25,
            contact_tolerance: 1e-3,
            max_loop_len: 8,
            min_channel_area: 1e-4,
            planarity_tol: 0.05,
            reach_samples: 32,
            edge_samples: 16,
            pose_tilt: 0.15,
            loop_steps: 200_000,
            max_paths: 100_000,
            n_key: 20,
            n_select: 6,
            local_pad: 0.3,
            local_iters: 300,
            kappa: 2.0,
            b_min: 0.5,
            time_limit: 600.0,
            b_min_iters: 300,
            direct_probe_iters: 4000,
            direct_share: 1.0,
            max_hl_paths: 3,
            route_decay: 0.5,
            range: 0.2,
            goal_bias: 0.05,
            prm_k: 10,
            shortcut_iters: 200,
            motion_resolution: 5e-3,
            joint_acceleration: 1.0,
        }
    }
}

impl PlannerParams {
    /// The first segment budget, in iterations, for runs that must not depend on wall time
    /// when the scene counts in seconds (`b_min_iters` = 0): stepped runs in the app and
    /// `tapom render`'s pictures.
    pub const REPRODUCIBLE_B_MIN_ITERS: usize = 300;

    /// These parameters with segment budgets counted in iterations: the scene's
    /// `b_min_iters` when it sets one, else [`PlannerParams::REPRODUCIBLE_B_MIN_ITERS`].
    pub fn with_iteration_budgets(mut self) -> PlannerParams {
        if self.b_min_iters == 0 {
            self.b_min_iters = Self::REPRODUCIBLE_B_MIN_ITERS;
        }
        self
    }

    /// These parameters for a run that is watched (a stepped run in the app, `tapom render`'s
    /// pictures): iteration budgets, so that a seed gives the same run on any machine, and no
    /// direct probe and no search beside the passes, either of which would end most runs
    /// before TAPOM's stages are shown.
    pub fn for_watching(self) -> PlannerParams {
        let mut p = self.with_iteration_budgets();
        p.direct_probe_iters = 0;
        p.direct_share = 0.0;
        p
    }

    /// Checks ranges; returns (field, value, reason) of the first bad one.
    pub fn validate(&self) -> Result<(), (&'static str, f64, &'static str)> {
        let pos = [
            ("contact_tolerance", self.contact_tolerance),
            ("min_channel_area", self.min_channel_area),
            ("planarity_tol", self.planarity_tol),
            ("local_pad", self.local_pad),
            ("b_min", self.b_min),
            ("time_limit", self.time_limit),
            ("motion_resolution", self.motion_resolution),
            ("range", self.range),
            ("joint_acceleration", self.joint_acceleration),
        ];
        let nonneg = [
            ("alpha", self.alpha),
            ("beta", self.beta),
            ("gamma", self.gamma),
            ("epsilon", self.epsilon),
            ("pose_tilt", self.pose_tilt),
            ("direct_share", self.direct_share),
        ];
        for (k, v) in nonneg {
            if !v.is_finite() || v < 0.0 {
                return Err((k, v, "must be a finite number >= 0"));
            }
        }
        for (k, v) in pos {
            if !v.is_finite() || v <= 0.0 {
                return Err((k, v, "must be a finite number > 0"));
            }
        }
        if !(self.goal_bias.is_finite() && (0.0..=1.0).contains(&self.goal_bias)) {
            return Err(("goal_bias", self.goal_bias, "must be in [0, 1]"));
        }
        if !(self.route_decay.is_finite() && self.route_decay > 0.0 && self.route_decay <= 1.0) {
            return Err(("route_decay", self.route_decay, "must be in (0, 1]"));
        }
        if !self.kappa.is_finite() || self.kappa < 1.0 {
            return Err(("kappa", self.kappa, "must be >= 1 (the paper's kappa >= 1)"));
        }
        for (k, v) in [
            ("l_max", self.l_max),
            ("max_loop_len", self.max_loop_len),
            ("n_key", self.n_key),
            ("n_select", self.n_select),
            ("reach_samples", self.reach_samples),
            ("edge_samples", self.edge_samples),
            ("loop_steps", self.loop_steps),
            ("max_paths", self.max_paths),
            ("max_hl_paths", self.max_hl_paths),
            ("prm_k", self.prm_k),
        ] {
            if v == 0 {
                return Err((k, 0.0, "must be at least 1"));
            }
        }
        if self.max_loop_len < 3 {
            return Err((
                "max_loop_len",
                self.max_loop_len as f64,
                "a loop needs at least 3 sub-obstacles",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The defaults pass, and a `route_decay` outside (0, 1] is refused by name and value.
    #[test]
    fn route_decay_must_be_in_zero_one() {
        assert_eq!(PlannerParams::default().validate(), Ok(()));
        for bad in [0.0, -0.5, 1.5, f64::NAN] {
            let p = PlannerParams {
                route_decay: bad,
                ..Default::default()
            };
            let (field, value, why) = p.validate().unwrap_err();
            assert_eq!((field, why), ("route_decay", "must be in (0, 1]"));
            assert!(value.is_nan() == bad.is_nan() && (bad.is_nan() || value == bad));
        }
        let one = PlannerParams {
            route_decay: 1.0,
            ..Default::default()
        };
        assert_eq!(one.validate(), Ok(()));
    }
}
