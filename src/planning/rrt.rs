//! RRT (LaValle 1998), the plain single-tree baseline: one tree grown from the start towards
//! uniform samples, with a fraction `s.goal_bias` of the samples replaced by the goal. Each
//! sample extends the nearest node by at most `s.range` (`Problem::extend`), and the search
//! ends as soon as a new node sees the goal with a valid edge.
//!
//! It is here to show what a single unidirectional tree costs on the same problems as
//! RRT-Connect and TAPOM: it has no second tree and no greedy connect, so in narrow passages
//! it relies on the goal bias alone to finish.

use super::budget::Budget;
use super::problem::{Problem, RawPlan, Settings};
use super::tree::Tree;
use super::validity::Validity;
use rand::Rng;

/// RRT from `p.start` to `p.goal`. One iteration per sample. An invalid start fails at once
/// (no edge from it can be trusted, as `edge_valid` assumes its first state was checked);
/// an invalid goal is never connected, because every edge to it checks its end state, so the
/// search runs out its budget. info: `tree` (node count).
pub fn plan<V: Validity, R: Rng>(
    p: &Problem<V>,
    s: &Settings,
    budget: &Budget,
    rng: &mut R,
) -> RawPlan {
    if !p.valid(&p.start) {
        let mut out = RawPlan::failed("search", 0);
        out.info.insert("tree".into(), 0.into());
        return out;
    }
    let mut tree = Tree::new(&p.start);
    let mut iters = 0u64;
    let mut path = p.reach_goal(&tree, 0, s.range);
    while path.is_none() && !budget.done(iters) {
        iters += 1;
        let target = p.biased_sample(s.goal_bias, rng);
        let n = tree.nearest(&target);
        let Some(q) = p.extend(tree.node(n), &target, s.range) else {
            continue;
        };
        let i = tree.add(&q, n);
        path = p.reach_goal(&tree, i, s.range);
    }
    RawPlan::search(path, iters, &[("tree", tree.len().into())])
}

/// The fixture and checks shared by the baseline planners' tests (`rrt`, `prm`, `est`,
/// `rrt_star`): the bundled window scene, a free goal a short move from the start, a goal in
/// collision, and the path and determinism assertions.
#[cfg(test)]
pub(crate) mod tests {
    use super::super::budget::Budget;
    use super::super::problem::{Problem, RawPlan, Settings};
    use super::super::space::{padded_box, Config};
    use super::super::validity::CheckerSpace;
    use crate::collision::{Checker, MotionCheck};
    use crate::scene::Scene;
    use rand::SeedableRng;
    use rand_pcg::Pcg64;
    use std::time::Instant;

    /// A baseline under test, on the fixture's (leaked, so `'static`) checker.
    pub(crate) type Planner =
        fn(&Problem<CheckerSpace<'static>>, &Settings, &Budget, &mut Pcg64) -> RawPlan;

    /// The settings the baselines' tests run with.
    pub(crate) const SETTINGS: Settings = Settings {
        range: 0.2,
        goal_bias: 0.05,
        prm_k: 10,
    };

    pub(crate) struct Fixture {
        pub checker: Checker,
        pub start: Config,
        pub bounds: Vec<(f64, f64)>,
    }

    /// The fixture, leaked: one window scene's checker per test, kept for the process.
    pub(crate) fn fixture() -> &'static Fixture {
        Box::leak(Box::new(make_fixture()))
    }

    fn make_fixture() -> Fixture {
        let scene =
            Scene::load(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/window.toml")).unwrap();
        Fixture {
            checker: scene.checker(),
            start: scene.start.clone(),
            bounds: scene.robot.limits(),
        }
    }

    impl Fixture {
        /// The start with the base turned by +0.6 rad and the last wrist joint by +0.5 rad.
        pub fn free_goal(&self) -> Config {
            let mut g = self.start.clone();
            g[0] += 0.6;
            g[5] += 0.5;
            assert!(self.checker.is_valid(&self.start), "start must be valid");
            assert!(self.checker.is_valid(&g), "free goal must be valid");
            g
        }

        /// The start with the shoulder lifted by 1.05 rad, which drives the wrist into the
        /// window's bottom bar.
        pub fn blocked_goal(&self) -> Config {
            let mut g = self.start.clone();
            g[1] += 1.05;
            assert!(
                !self.checker.is_valid(&g),
                "blocked goal must be in collision"
            );
            g
        }

        pub fn problem(&'static self, goal: Config) -> Problem<CheckerSpace<'static>> {
            Problem {
                validity: CheckerSpace {
                    checker: &self.checker,
                    motion: MotionCheck::Discrete { resolution: 0.01 },
                },
                start: self.start.clone(),
                goal,
                bounds: self.bounds.clone(),
            }
        }
    }

    /// Finds a path to the free goal in 20 000 iterations with seed 7, checks its ends and
    /// every edge, and checks that a second run with the same seed gives the same path.
    pub(crate) fn finds_path_deterministically(name: &str, planner: Planner) {
        let f = fixture();
        let p = f.problem(f.free_goal());
        let t0 = Instant::now();
        let a = planner(
            &p,
            &SETTINGS,
            &Budget::iterations(20_000),
            &mut Pcg64::seed_from_u64(7),
        );
        let dt = t0.elapsed().as_secs_f64();
        let path = a
            .path
            .clone()
            .unwrap_or_else(|| panic!("{name}: no path ({:?}, {:?})", a.failed_stage, a.info));
        eprintln!(
            "{name}: {} states, {} iterations, {dt:.3} s, info {:?}",
            path.len(),
            a.iterations,
            a.info
        );
        assert!(a.failed_stage.is_none());
        assert!(a.iterations <= 20_000);
        assert!(path.len() >= 2);
        assert_eq!(path[0], p.start, "{name}: path must start at the start");
        assert_eq!(
            path[path.len() - 1],
            p.goal,
            "{name}: path must end at the goal"
        );
        for (k, w) in path.windows(2).enumerate() {
            assert!(p.edge_valid(&w[0], &w[1]), "{name}: edge {k} invalid");
        }
        let b = planner(
            &p,
            &SETTINGS,
            &Budget::iterations(20_000),
            &mut Pcg64::seed_from_u64(7),
        );
        assert_eq!(b.path, a.path, "{name}: same seed, different path");
        assert_eq!(b.iterations, a.iterations);
        assert_eq!(b.info, a.info);
    }

    /// A goal the straight edge cannot reach: the shoulder lifted by 1.2 rad, past the
    /// states (about +1.0 to +1.1) where the wrist is in the window's bottom bar. Sampling is
    /// confined to the box around start and goal padded by 0.3 rad, so the roadmaps are
    /// dense enough and the test stays short; the path must go around the bar.
    pub(crate) fn finds_a_detour(name: &str, planner: Planner) {
        let f = fixture();
        let mut goal = f.start.clone();
        goal[1] += 1.2;
        let mut p = f.problem(goal);
        assert!(p.valid(&p.goal), "detour goal must be valid");
        assert!(
            !p.edge_valid(&p.start, &p.goal),
            "the direct edge must be blocked"
        );
        p.bounds = padded_box(&[p.start.clone(), p.goal.clone()], 0.3, &f.bounds);
        let t0 = Instant::now();
        let out = planner(
            &p,
            &SETTINGS,
            &Budget::iterations(20_000),
            &mut Pcg64::seed_from_u64(7),
        );
        let path = out
            .path
            .unwrap_or_else(|| panic!("{name}: no detour ({:?})", out.info));
        eprintln!(
            "{name} (detour): {} states, {} iterations, {:.3} s, info {:?}",
            path.len(),
            out.iterations,
            t0.elapsed().as_secs_f64(),
            out.info
        );
        assert!(path.len() >= 3);
        assert_eq!(path[0], p.start);
        assert_eq!(path[path.len() - 1], p.goal);
        for (k, w) in path.windows(2).enumerate() {
            assert!(
                p.edge_valid(&w[0], &w[1]),
                "{name}: detour edge {k} invalid"
            );
        }
    }

    /// A goal in collision: no path within 2000 iterations, and the failure is "search".
    pub(crate) fn blocked_goal_fails(name: &str, planner: Planner) {
        let f = fixture();
        let p = f.problem(f.blocked_goal());
        let t0 = Instant::now();
        let out = planner(
            &p,
            &SETTINGS,
            &Budget::iterations(2000),
            &mut Pcg64::seed_from_u64(3),
        );
        eprintln!(
            "{name} (blocked): {} iterations, {:.3} s, info {:?}",
            out.iterations,
            t0.elapsed().as_secs_f64(),
            out.info
        );
        assert!(
            out.path.is_none(),
            "{name}: found a path to a goal in collision"
        );
        assert_eq!(out.failed_stage.as_deref(), Some("search"));
        assert_eq!(out.iterations, 2000, "{name}: should use its whole budget");
    }

    #[test]
    fn rrt_finds_a_valid_deterministic_path() {
        finds_path_deterministically("rrt", super::plan);
    }

    #[test]
    fn rrt_finds_a_detour() {
        finds_a_detour("rrt", super::plan);
    }

    #[test]
    fn rrt_fails_on_a_goal_in_collision() {
        blocked_goal_fails("rrt", super::plan);
    }

    #[test]
    fn rrt_start_equal_to_goal() {
        let f = fixture();
        let p = f.problem(f.start.clone());
        let out = super::plan(
            &p,
            &SETTINGS,
            &Budget::iterations(10),
            &mut Pcg64::seed_from_u64(1),
        );
        assert_eq!(out.path, Some(vec![f.start.clone(), f.start.clone()]));
        assert_eq!(out.iterations, 0);
    }
}
