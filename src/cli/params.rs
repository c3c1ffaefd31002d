//! `--<param> value` overrides of every planner parameter, shared by the commands that plan.
//! Names are the scene's `[planner]` keys with `-` or `_` (`--contact-tolerance 0.002`).

use clap::Args;
use tapom::params::PlannerParams;

macro_rules! overrides {
    ($($field:ident : $ty:ty),* $(,)?) => {
        #[derive(Args, Debug, Default, Clone)]
        pub struct ParamOverrides {
            $(
                #[arg(long, alias = stringify!($field), help_heading = "Planner parameters (override the scene's [planner])")]
                pub $field: Option<$ty>,
            )*
        }

        impl ParamOverrides {
            pub fn apply(&self, p: &mut PlannerParams) {
                $( if let Some(v) = self.$field { p.$field = v; } )*
            }
        }
    };
}

overrides! {
    alpha: f64, beta: f64, gamma: f64, l_max: usize, epsilon: f64, contact_tolerance: f64,
    max_loop_len: usize, min_channel_area: f64, planarity_tol: f64,
    reach_samples: usize, edge_samples: usize, pose_tilt: f64, loop_steps: usize, max_paths: usize,
    n_key: usize, n_select: usize, local_pad: f64, local_iters: usize, kappa: f64, b_min: f64,
    time_limit: f64, motion_resolution: f64, b_min_iters: usize, direct_probe_iters: usize, direct_share: f64,
    max_hl_paths: usize, route_decay: f64,
    range: f64, goal_bias: f64, prm_k: usize, shortcut_iters: usize, joint_acceleration: f64,
}
