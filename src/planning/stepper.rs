//! Runs a planner on a worker thread and lets a user walk through it event by event.
//!
//! The planner itself knows nothing about stepping: it only talks to an [`Observer`]. The
//! worker's observer is a gate that blocks the planner thread on every event until the user
//! allows it through (Step lets one event pass, Run lets all pass, Pause closes the gate
//! again), then hands the event to the caller over a channel. So the UI thread never waits
//! for the planner, and "Step advances one event" holds exactly: one permit, one event.

use super::budget::CancelToken;
use super::{plan, PlanOptions, PlanReport};
use crate::error::Result;
use crate::events::{Event, Observer};
use crate::params::PlannerParams;
use crate::scene::Scene;
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

#[derive(Default)]
struct GateState {
    /// Events still allowed through while paused.
    permits: u64,
    running: bool,
    /// Reset: everything passes and nothing is forwarded, so the worker ends quickly.
    stopped: bool,
    /// The planner thread is blocked in [`Gate::pass`], waiting for a permit.
    parked: bool,
    /// Events the gate has let through (and the observer forwarded) so far.
    passed: u64,
    /// `plan` has returned and its report was sent.
    finished: bool,
}

#[derive(Default)]
struct Gate {
    state: Mutex<GateState>,
    /// Wakes the planner thread (a permit, Run, Stop).
    wake: Condvar,
    /// Wakes whoever waits for the planner thread to park or finish
    /// ([`Stepper::wait_parked`]).
    changed: Condvar,
}

impl Gate {
    fn update(&self, f: impl FnOnce(&mut GateState)) {
        if let Ok(mut s) = self.state.lock() {
            f(&mut s);
        }
        self.wake.notify_all();
        self.changed.notify_all();
    }

    /// Blocks until the event may pass; false when the run was stopped.
    fn pass(&self) -> bool {
        let Ok(mut s) = self.state.lock() else {
            return false;
        };
        loop {
            if s.stopped {
                s.parked = false;
                return false;
            }
            if s.running || s.permits > 0 {
                if !s.running {
                    s.permits -= 1;
                }
                s.parked = false;
                return true;
            }
            if !s.parked {
                s.parked = true;
                self.changed.notify_all();
            }
            s = match self.wake.wait(s) {
                Ok(s) => s,
                Err(_) => return false,
            };
        }
    }

    /// Counts an event the observer has handed on. Called after the send, so an event the
    /// gate counts is already in the channel.
    fn forwarded(&self) {
        if let Ok(mut s) = self.state.lock() {
            s.passed += 1;
        }
    }
}

struct GateObserver {
    gate: Arc<Gate>,
    out: Sender<Event>,
}

impl Observer for GateObserver {
    fn event(&mut self, e: &Event) {
        if self.gate.pass() {
            let _ = self.out.send(e.clone());
            self.gate.forwarded();
        }
    }
}

/// "No time limit" for a stepped run (about four months; `Instant` arithmetic needs a finite
/// number). Reset stops a run through its cancel token instead.
const UNLIMITED_S: f64 = 1e7;

/// A planner run on its own thread, gated by the user.
pub struct Stepper {
    gate: Arc<Gate>,
    events: Receiver<Event>,
    reports: Receiver<PlanReport>,
    cancel: CancelToken,
    report: Option<PlanReport>,
    /// Events received so far.
    pub received: usize,
}

impl Stepper {
    /// Starts planning the scene's query, paused before its first event. Refuses a start or
    /// goal that is in collision or out of limits, as `tapom plan` does.
    ///
    /// A gated run counts its segment budgets in iterations (`b_min_iters`, 300 unless the
    /// scene sets it) and has no overall time limit: the time a user spends looking at a
    /// paused step would otherwise use up second-based budgets, and the run would depend on
    /// how fast they click.
    pub fn spawn(scene: Scene, params: PlannerParams, mut opts: PlanOptions) -> Result<Stepper> {
        let mut params = params.for_watching();
        params.time_limit = UNLIMITED_S;
        params
            .validate()
            .map_err(|(k, v, r)| crate::Error::field(&scene.path, format!("planner.{k}"), v, r))?;
        scene.validate_query(&scene.checker())?;
        let cancel = CancelToken::new();
        opts.cancel = Some(cancel);
        let gate = Arc::new(Gate::default());
        let (tx, events) = std::sync::mpsc::channel();
        let (rtx, reports) = std::sync::mpsc::channel();
        let g = gate.clone();
        let g_done = gate.clone();
        std::thread::Builder::new()
            .name("tapom-planner".into())
            .spawn(move || {
                let checker = scene.checker();
                let mut obs = GateObserver { gate: g, out: tx };
                let report = plan(&scene, &checker, &params, &opts, &mut obs);
                let _ = rtx.send(report);
                g_done.update(|s| s.finished = true);
            })
            .map_err(|e| crate::Error::io(std::path::Path::new("<thread>"), "cannot start", e))?;
        Ok(Stepper {
            gate,
            events,
            reports,
            cancel,
            report: None,
            received: 0,
        })
    }

    /// Lets `n` more events through.
    pub fn step(&self, n: u64) {
        self.gate.update(|s| s.permits += n);
    }

    /// Lets everything through until [`Stepper::pause`].
    pub fn run(&self) {
        self.gate.update(|s| s.running = true);
    }

    pub fn pause(&self) {
        self.gate.update(|s| {
            s.running = false;
            s.permits = 0;
        });
    }

    pub fn is_running(&self) -> bool {
        self.gate.state.lock().map(|s| s.running).unwrap_or(false)
    }

    /// Waits until the planner thread is parked at the gate, waiting for a permit it does not
    /// have (paused, no permits left), and returns how many events it has let through: every
    /// one of them is already in the channel, and no further event can arrive before the next
    /// [`Stepper::step`] or [`Stepper::run`]. `None` when the run has finished, is running,
    /// was stopped, or did not park within `timeout`.
    ///
    /// This is how a test shows "Step let exactly one event through" without sleeping: the
    /// absence of a second event follows from the worker's state, not from a quiet interval.
    pub fn wait_parked(&self, timeout: Duration) -> Option<u64> {
        let deadline = std::time::Instant::now() + timeout;
        let mut s = self.gate.state.lock().ok()?;
        loop {
            if s.finished || s.stopped || s.running {
                return None;
            }
            if s.parked && s.permits == 0 {
                return Some(s.passed);
            }
            let left = deadline.checked_duration_since(std::time::Instant::now())?;
            s = self.gate.changed.wait_timeout(s, left).ok()?.0;
        }
    }

    /// Events that arrived since the last call, without waiting.
    pub fn poll(&mut self) -> Vec<Event> {
        let out: Vec<Event> = self.events.try_iter().collect();
        self.received += out.len();
        out
    }

    /// The next event, waiting at most `timeout` (tests and the headless stepper).
    pub fn next_event(&mut self, timeout: Duration) -> Option<Event> {
        match self.events.recv_timeout(timeout) {
            Ok(e) => {
                self.received += 1;
                Some(e)
            }
            Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => None,
        }
    }

    /// The planner's report once it has finished (every event has been let through).
    pub fn report(&mut self) -> Option<&PlanReport> {
        if self.report.is_none() {
            self.report = self.reports.try_recv().ok();
        }
        self.report.as_ref()
    }

    /// Stops the run: the planner's budget is cancelled and the gate opens without
    /// forwarding, so the worker thread ends on its own soon after.
    pub fn stop(&mut self) {
        self.cancel.cancel();
        self.gate.update(|s| s.stopped = true);
    }
}

impl Drop for Stepper {
    fn drop(&mut self) {
        self.stop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::PlannerKind;

    fn window() -> Scene {
        Scene::load(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/window.toml")).unwrap()
    }

    fn opts() -> PlanOptions {
        PlanOptions::new(PlannerKind::Tapom, 0)
    }

    /// Generous: these are deadlines on conditions, never the proof of anything.
    const DEADLINE: Duration = Duration::from_secs(120);

    /// A one-joint slider whose cart (a 0.5 m cube on a prismatic joint along x, -2..2 m)
    /// must pass through a 0.5 m block at x = 0 to get from x = -1 to x = 1: both ends are
    /// valid, no path exists, and in one dimension there is no way around. With iteration
    /// budgets and a stepped run's unlimited time, TAPOM's passes go on for about 31
    /// doublings of 300 iterations (days), so only Stop can end the run.
    fn blocked_slider() -> (tempfile::TempDir, Scene) {
        let dir = tempfile::tempdir().unwrap();
        // the same one-joint cart as the integration tests' (tests/common)
        let urdf = include_str!("../../tests/fixtures/slider.urdf");
        let toml = r#"name = "blocked slider"
[robot]
urdf = "slider.urdf"
tip = "tool"
[object]
shape = "box"
size = [0.25, 0.0625, 0.0625]
grasp = { xyz = [0, 0, 0.25] }
[[obstacles]]
name = "wall"
[[obstacles.parts]]
name = "block"
shape = "box"
size = [0.5, 0.5, 0.5]
xyz = [0, 0, 0]
[query]
start = [-1]
goal = [1]
"#;
        std::fs::write(dir.path().join("slider.urdf"), urdf).unwrap();
        let path = dir.path().join("slider.toml");
        std::fs::write(&path, toml).unwrap();
        let scene = Scene::load(&path).unwrap();
        (dir, scene)
    }

    /// A run Stop ended: unsolved, and its report says it was cancelled.
    fn assert_stopped(report: &PlanReport) {
        assert!(!report.success);
        assert_eq!(
            report.info.get("cancelled"),
            Some(&true.into()),
            "{:?}",
            report.info
        );
    }

    /// Waits for the report with a generous deadline; panics naming `what` past it.
    fn wait_report(s: &mut Stepper, what: &str) -> PlanReport {
        if s.report.is_none() {
            match s.reports.recv_timeout(DEADLINE) {
                Ok(r) => s.report = Some(r),
                Err(e) => panic!("{what}: no report ({e})"),
            }
        }
        s.report.clone().unwrap()
    }

    #[test]
    fn each_step_lets_exactly_one_event_through() {
        let scene = window();
        let params = scene.params.clone();
        let mut s = Stepper::spawn(scene, params, opts()).unwrap();
        // paused before the first event: parked at the gate with nothing let through
        assert_eq!(s.wait_parked(DEADLINE), Some(0));
        assert!(s.poll().is_empty());
        for i in 1..=5u64 {
            s.step(1);
            let e = s.next_event(DEADLINE);
            assert!(e.is_some(), "step {i} gave no event");
            if i == 1 {
                assert!(matches!(e, Some(Event::Segments { .. })), "{e:?}");
            }
            // parked again, waiting for the next permit, with exactly i events let through
            // and all of them delivered: so no second event came from this step
            assert_eq!(s.wait_parked(DEADLINE), Some(i), "step {i}");
            assert!(s.poll().is_empty(), "step {i} let a second event through");
        }
        // three permits at once: three events, then parked again
        s.step(3);
        assert_eq!(s.wait_parked(DEADLINE), Some(8));
        assert_eq!(s.poll().len(), 3);
        assert_eq!(s.received, 8);
        assert!(s.report().is_none());
    }

    #[test]
    fn run_reaches_the_end_and_matches_an_ungated_plan() {
        let scene = window();
        let params = scene.params.clone();
        let mut s = Stepper::spawn(scene.clone(), params.clone(), opts()).unwrap();
        s.run();
        let report = wait_report(&mut s, "a run of the window scene");
        // the report is sent after the last event, so every event is in the channel now
        let n = s.received + s.poll().len();
        assert!(report.success, "{:?}", report.info);
        // the same seed without the gate gives the same event count
        let mut c = crate::events::Collector::default();
        let checker = scene.checker();
        let mut params = params;
        params.b_min_iters = 300;
        params.direct_probe_iters = 0;
        params.direct_share = 0.0;
        let direct = plan(&scene, &checker, &params, &opts(), &mut c);
        assert!(direct.success);
        assert_eq!(n, c.events.len());
        assert_eq!(report.waypoints, direct.waypoints);
        // and the same path, waypoint for waypoint
        assert_eq!(
            report.trajectory.as_ref().map(|t| &t.points),
            direct.trajectory.as_ref().map(|t| &t.points)
        );
    }

    /// Stop at the gate: the run is parked after three events of a query with no path, Stop
    /// opens the gate without forwarding, and the cancelled budget must then end the search
    /// (nothing else would: see [`blocked_slider`]).
    #[test]
    fn stop_ends_a_paused_run() {
        let (_dir, scene) = blocked_slider();
        let params = scene.params.clone();
        let mut s = Stepper::spawn(scene, params, opts()).unwrap();
        s.step(3);
        assert_eq!(s.wait_parked(DEADLINE), Some(3));
        let first = s.poll();
        assert!(
            matches!(
                &first[..],
                [
                    Event::Segments { .. },
                    Event::StageStarted { stage: a },
                    Event::StageFinished { stage: b, .. },
                ] if a == "contact_graph" && b == "contact_graph"
            ),
            "{first:?}"
        );
        s.stop();
        let report = wait_report(&mut s, "a stopped run");
        assert_stopped(&report);
        assert_eq!(report.waypoints, 0);
        // stopped in the high level, parked before its second stage: the cancelled budget
        // ends the run there, and the low level never ran
        let stage = report.stage.as_deref().unwrap_or("?");
        assert!(
            [
                "contact_graph",
                "loops",
                "node_weights",
                "channel_graph",
                "paths"
            ]
            .contains(&stage),
            "stage {stage}: {:?}",
            report.info
        );
        assert_eq!(report.iterations, 0);
        // nothing was forwarded after Stop
        assert!(s.poll().is_empty());
        assert_eq!(s.received, 3);
    }

    /// Stop in the middle of the search: the run plays freely until its first BiRRT segment
    /// has failed (so the planner is inside its passes, not at the gate), then Stop must end
    /// it through the cancel token alone.
    #[test]
    fn stop_ends_a_running_search_that_would_not_end() {
        let (_dir, scene) = blocked_slider();
        let params = scene.params.clone();
        let mut s = Stepper::spawn(scene, params, opts()).unwrap();
        s.run();
        let t = std::time::Instant::now();
        loop {
            match s.next_event(DEADLINE) {
                Some(Event::Segment { success, .. }) => {
                    assert!(!success, "a segment through the block connected");
                    break;
                }
                Some(_) => {}
                None => panic!("no segment event"),
            }
            assert!(t.elapsed() < DEADLINE, "no segment event");
        }
        assert!(s.report().is_none(), "the blocked query ended by itself");
        s.stop();
        let report = wait_report(&mut s, "a stopped search");
        assert_stopped(&report);
        // cut inside the low level's passes: a segment or the start -> goal search beside it
        let stage = report.stage.as_deref().unwrap_or("?");
        assert!(
            ["connection", "fallback"].contains(&stage),
            "stage {stage}: {:?}",
            report.info
        );
        assert!(report.iterations >= 300, "{}", report.iterations);
    }

    #[test]
    fn a_start_out_of_limits_is_refused() {
        let mut scene = window();
        scene.start[0] = 100.0;
        let params = scene.params.clone();
        let err = match Stepper::spawn(scene, params, opts()) {
            Err(e) => e.to_string(),
            Ok(_) => String::new(),
        };
        assert!(err.contains("query.start"), "{err}");
    }
}
