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
}

#[derive(Default)]
struct Gate {
    state: Mutex<GateState>,
    wake: Condvar,
}

impl Gate {
    fn update(&self, f: impl FnOnce(&mut GateState)) {
        if let Ok(mut s) = self.state.lock() {
            f(&mut s);
        }
        self.wake.notify_all();
    }

    /// Blocks until the event may pass; false when the run was stopped.
    fn pass(&self) -> bool {
        let Ok(mut s) = self.state.lock() else {
            return false;
        };
        loop {
            if s.stopped {
                return false;
            }
            if s.running {
                return true;
            }
            if s.permits > 0 {
                s.permits -= 1;
                return true;
            }
            s = match self.wake.wait(s) {
                Ok(s) => s,
                Err(_) => return false,
            };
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
        let mut params = params.with_iteration_budgets();
        params.time_limit = UNLIMITED_S;
        // a stepped run is for watching TAPOM's stages: the direct probe would end most runs
        // before the high level is shown
        params.direct_probe_iters = 0;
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
        std::thread::Builder::new()
            .name("tapom-planner".into())
            .spawn(move || {
                let checker = scene.checker();
                let mut obs = GateObserver { gate: g, out: tx };
                let report = plan(&scene, &checker, &params, &opts, &mut obs);
                let _ = rtx.send(report);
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
    use crate::collision::MotionCheck;
    use crate::planning::PlannerKind;

    fn window() -> Scene {
        Scene::load(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/window.toml")).unwrap()
    }

    fn opts() -> PlanOptions {
        PlanOptions {
            planner: PlannerKind::Tapom,
            seed: 0,
            motion: MotionCheck::CERTIFIED,
            smooth: true,
            recheck_resolution: 1e-3,
            cancel: None,
        }
    }

    #[test]
    fn each_step_lets_exactly_one_event_through() {
        let scene = window();
        let params = scene.params.clone();
        let mut s = Stepper::spawn(scene, params, opts()).unwrap();
        // paused: nothing arrives
        assert!(s.next_event(Duration::from_millis(200)).is_none());
        for i in 0..5 {
            s.step(1);
            let e = s.next_event(Duration::from_secs(20));
            assert!(e.is_some(), "step {i} gave no event");
            if i == 0 {
                assert!(matches!(e, Some(Event::Segments { .. })), "{e:?}");
            }
            // and no second one
            assert!(s.next_event(Duration::from_millis(100)).is_none());
        }
        assert_eq!(s.received, 5);
        assert!(s.report().is_none());
    }

    #[test]
    fn run_reaches_the_end_and_matches_an_ungated_plan() {
        let scene = window();
        let params = scene.params.clone();
        let mut s = Stepper::spawn(scene.clone(), params.clone(), opts()).unwrap();
        s.run();
        let mut n = 0;
        while s.report().is_none() {
            n += s.poll().len();
            std::thread::sleep(Duration::from_millis(20));
        }
        n += s.poll().len();
        let report = s.report().unwrap().clone();
        assert!(report.success, "{:?}", report.info);
        // the same seed without the gate gives the same event count
        let mut c = crate::events::Collector::default();
        let checker = scene.checker();
        let mut params = params;
        params.b_min_iters = 300;
        params.direct_probe_iters = 0;
        let direct = plan(&scene, &checker, &params, &opts(), &mut c);
        assert!(direct.success);
        assert_eq!(n, c.events.len());
        assert_eq!(report.waypoints, direct.waypoints);
    }

    #[test]
    fn stop_ends_a_paused_run() {
        let scene = window();
        let params = scene.params.clone();
        let mut s = Stepper::spawn(scene, params, opts()).unwrap();
        s.step(3);
        std::thread::sleep(Duration::from_millis(100));
        s.stop();
        let t = std::time::Instant::now();
        while s.report().is_none() {
            assert!(t.elapsed() < Duration::from_secs(60), "worker did not stop");
            std::thread::sleep(Duration::from_millis(20));
        }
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
