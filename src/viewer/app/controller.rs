//! The app's state and actions, without any UI: the document and the selection, the live
//! topology job, the planner run being stepped, the pose being checked and the
//! auto-segmentation job. Panels read it and call its actions, so what an action does (the
//! undo step, the plan it resets, the status line it leaves) is decided here once, whichever
//! button or shortcut called it.

use super::segment_job::{Progress, SegmentJob};
use crate::collision::{Checker, MotionCheck};
use crate::events::Observer;
use crate::planning::stepper::Stepper;
use crate::planning::{PlanOptions, PlannerKind};
use crate::scene::edit::{PartRef, SceneDoc};
use crate::scene::file::{ObstacleSpec, PartSpec, QuerySpec};
use crate::segment::SegmentParams;
use crate::trace::Trace;
use std::sync::mpsc::Receiver;
use std::time::Duration;

/// The high level recomputed in the background after an edit.
struct TopologyJob {
    revision: u64,
    /// The obstacles and query it analyses: a result is still the current one when the
    /// document has moved on only in what the scene does not hold (pending proposals).
    input: (Vec<ObstacleSpec>, QuerySpec),
    rx: Receiver<Trace>,
}

/// A planner run being stepped, and what it has shown so far.
pub(super) struct PlanRun {
    pub(super) stepper: Stepper,
    pub(super) trace: Trace,
    /// Events per second while running (the speed slider); at the maximum the gate is open.
    pub(super) running: bool,
    permits: f64,
    /// What the trajectory layer shows and plays: the timed motion's samples, or the
    /// waypoints when the path has no timing (`draw::drawn_trajectory`).
    pub(super) trajectory: Option<Vec<Vec<f64>>>,
    /// Samples per second of `trajectory` when it is timed: playback is then real time.
    pub(super) rate: Option<f64>,
    pub(super) summary: Option<String>,
}

/// Which query configuration the pose panel edits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PoseTarget {
    Start,
    Goal,
}

pub struct Controller {
    pub doc: SceneDoc,
    /// Selected parts, as [`crate::scene::Scene::parts`] indices of the current revision.
    pub selection: Vec<usize>,
    /// The obstacle being worked on: where "Add" puts new parts (`None`: a new obstacle) and
    /// what Auto-segment segments when it has a mesh.
    pub add_to: Option<usize>,
    /// The live topology of the current revision (from its own analysis run).
    pub topology: Trace,
    topology_revision: u64,
    /// The obstacles and query `topology` was computed from.
    topology_input: Option<(Vec<ObstacleSpec>, QuerySpec)>,
    topology_job: Option<TopologyJob>,
    pub(super) plan: Option<PlanRun>,
    pub planner: PlannerKind,
    pub seed: u64,
    /// Events per second when running.
    pub speed: f64,
    pub scrub: f64,
    pub playing: bool,
    pub pose: Vec<f64>,
    pub pose_target: PoseTarget,
    checker: Option<(u64, Checker)>,
    /// Last error or notice, shown in the status line.
    pub status: Option<(bool, String)>,
    /// Wait for background topology results inside `ui` (tests: deterministic frames).
    pub synchronous: bool,
    /// What Auto-segment runs with.
    pub segment_params: SegmentParams,
    segment_job: Option<SegmentJob>,
    /// The stages of the running (or the last) segmentation and the obstacle it was for.
    pub segment_progress: Option<(String, Progress)>,
}

impl Controller {
    pub fn new(doc: SceneDoc) -> Controller {
        let pose = doc.scene().start.clone();
        // segmenting a scan: new parts go to the first obstacle that has a raw mesh
        let add_to = doc.scene().obstacles.iter().position(|o| o.mesh.is_some());
        let mut c = Controller {
            doc,
            selection: Vec::new(),
            add_to,
            topology: Trace::default(),
            topology_revision: u64::MAX,
            topology_input: None,
            topology_job: None,
            plan: None,
            planner: PlannerKind::Tapom,
            seed: 0,
            speed: 20.0,
            scrub: 0.0,
            playing: false,
            pose,
            pose_target: PoseTarget::Start,
            checker: None,
            status: None,
            synchronous: false,
            segment_params: SegmentParams::default(),
            segment_job: None,
            segment_progress: None,
        };
        c.refresh_topology();
        c
    }

    /// What the 3-D view shows now: the trace of the planner run when there is one, else
    /// the live topology.
    pub fn trace(&self) -> &Trace {
        match &self.plan {
            Some(p) => &p.trace,
            None => &self.topology,
        }
    }

    pub fn is_planning(&self) -> bool {
        self.plan.is_some()
    }

    /// Events the stepped planner has delivered so far.
    pub fn plan_events(&self) -> usize {
        self.plan.as_ref().map_or(0, |p| p.trace.count)
    }

    /// Waits until the stepped planner is parked at its gate, waiting for a permit, and
    /// returns how many events it has let through ([`Stepper::wait_parked`]); `None` without
    /// a paused run. Lets a test know that no further event can come, without sleeping.
    pub fn wait_planner_parked(&self, timeout: Duration) -> Option<u64> {
        self.plan.as_ref()?.stepper.wait_parked(timeout)
    }

    pub fn trajectory(&self) -> Option<&[Vec<f64>]> {
        self.plan.as_ref()?.trajectory.as_deref()
    }

    /// True while the topology of the current revision is still being computed.
    pub fn topology_pending(&self) -> bool {
        self.topology_revision != self.doc.revision()
    }

    /// Anything running in the background that the UI should repaint for.
    pub fn busy(&self) -> bool {
        self.topology_job.is_some()
            || self.segment_job.is_some()
            || self.playing
            || self.plan.as_ref().is_some_and(|p| p.summary.is_none())
    }

    pub fn set_error(&mut self, e: impl std::fmt::Display) {
        self.status = Some((true, e.to_string()));
    }

    pub fn notice(&mut self, s: impl Into<String>) {
        self.status = Some((false, s.into()));
    }

    /// Whether a topology result is the current scene's: the same obstacles and query.
    fn is_current(&self, input: &(Vec<ObstacleSpec>, QuerySpec)) -> bool {
        let file = &self.doc.scene().file;
        input.0 == file.obstacles && input.1 == file.query
    }

    /// Starts (or collects) the background analysis of the current revision. A revision
    /// that changed only the pending proposals keeps the topology it has: proposals are not
    /// part of the scene until accepted.
    pub fn refresh_topology(&mut self) {
        let rev = self.doc.revision();
        if let Some(job) = &self.topology_job {
            let got = if self.synchronous {
                job.rx.recv_timeout(Duration::from_secs(120)).ok()
            } else {
                job.rx.try_recv().ok()
            };
            if let Some(trace) = got {
                let job = self.topology_job.take().expect("matched above");
                if job.revision == rev || self.is_current(&job.input) {
                    self.topology = trace;
                    self.topology_revision = rev;
                    self.topology_input = Some(job.input);
                }
            }
        }
        if self.topology_revision != rev && self.topology_job.is_none() {
            if self
                .topology_input
                .as_ref()
                .is_some_and(|i| self.is_current(i))
            {
                self.topology_revision = rev;
                return;
            }
            let scene = self.doc.scene().clone();
            let input = (scene.file.obstacles.clone(), scene.file.query.clone());
            let (tx, rx) = std::sync::mpsc::channel();
            std::thread::spawn(move || {
                let mut trace = Trace::default();
                let checker = scene.checker();
                crate::topology::analyze(&scene, &checker, &scene.params, 0, &mut trace);
                let _ = tx.send(trace);
            });
            self.topology_job = Some(TopologyJob {
                revision: rev,
                input,
                rx,
            });
            if self.synchronous {
                self.refresh_topology();
            }
        }
    }

    fn checker(&mut self) -> &Checker {
        let rev = self.doc.revision();
        if self.checker.as_ref().is_none_or(|(r, _)| *r != rev) {
            self.checker = Some((rev, self.doc.scene().checker()));
        }
        &self.checker.as_ref().expect("set above").1
    }

    /// Validity of the pose panel's configuration, with the colliding pair named.
    pub fn pose_status(&mut self) -> crate::collision::StateStatus {
        let q = self.pose.clone();
        self.checker().check_state(&q)
    }

    pub fn after_edit(&mut self, r: crate::Result<()>) {
        match r {
            Ok(()) => {
                self.reset_plan();
                self.status = None;
            }
            Err(e) => self.set_error(e),
        }
    }

    fn selected_refs(&self) -> Vec<PartRef> {
        self.selection
            .iter()
            .filter_map(|&i| self.doc.part_ref(i))
            .collect()
    }

    /// Selects part `index`; with `add` it toggles the part in a multi-selection.
    pub fn select(&mut self, index: usize, add: bool) {
        if let Some(p) = self.doc.scene().parts.get(index) {
            self.add_to = Some(p.obstacle);
        }
        if add {
            if let Some(k) = self.selection.iter().position(|&i| i == index) {
                self.selection.remove(k);
            } else {
                self.selection.push(index);
            }
        } else {
            self.selection = vec![index];
        }
    }

    /// Makes obstacle `index` the one worked on (no part selected).
    pub fn select_obstacle(&mut self, index: usize) {
        self.add_to = Some(index);
        self.selection.clear();
    }

    /// Adds a part of `shape` at `at` to the "Add to" obstacle (the selected part's, by
    /// default) or to a new obstacle; selects it.
    pub fn add_part(&mut self, shape: &str, at: [f64; 3]) {
        let obstacle = self.add_to.filter(|&i| i < self.doc.obstacles().len());
        match self.doc.add_part(obstacle, shape, at) {
            Ok(r) => {
                self.selection = self.doc.part_index(r).into_iter().collect();
                self.add_to = Some(r.obstacle);
                self.after_edit(Ok(()));
            }
            Err(e) => self.set_error(e),
        }
    }

    pub fn delete_selected(&mut self) {
        let refs = self.selected_refs();
        if refs.is_empty() {
            return;
        }
        let r = self.doc.delete_parts(&refs);
        self.selection.clear();
        self.after_edit(r);
    }

    pub fn duplicate_selected(&mut self) {
        let refs = self.selected_refs();
        if refs.is_empty() {
            return;
        }
        match self.doc.duplicate(&refs, [0.0, 0.1, 0.0]) {
            Ok(copies) => {
                self.selection = copies
                    .iter()
                    .filter_map(|r| self.doc.part_index(*r))
                    .collect();
                self.after_edit(Ok(()));
            }
            Err(e) => self.set_error(e),
        }
    }

    pub fn group_selected(&mut self) {
        let refs = self.selected_refs();
        let names = self.doc.obstacle_names();
        let name = crate::scene::edit::fresh_name("group", &names);
        match self.doc.group(&refs, &name) {
            Ok(oi) => {
                self.selection = self.doc.scene().obstacles[oi].parts.clone();
                self.after_edit(Ok(()));
            }
            Err(e) => self.set_error(e),
        }
    }

    pub fn snap_selected(&mut self) {
        let Some(r) = self.selected_refs().first().copied() else {
            return;
        };
        let tol = self.doc.scene().params.contact_tolerance;
        match self.doc.snap(r, tol * 0.5) {
            Ok(0.0) => self.notice("already touching (or nothing to snap to)"),
            Ok(d) => {
                self.after_edit(Ok(()));
                self.notice(format!("moved {d:.4} m to touch its neighbour"));
            }
            Err(e) => self.set_error(e),
        }
    }

    /// The scene's obstacles and query now, to tell afterwards whether a step changed them.
    fn scene_input(&self) -> (Vec<ObstacleSpec>, QuerySpec) {
        let file = &self.doc.scene().file;
        (file.obstacles.clone(), file.query.clone())
    }

    pub fn undo(&mut self) {
        let before = self.scene_input();
        if let Some(l) = self.doc.undo() {
            self.after_travel(&before);
            self.notice(format!("undid {l}"));
        }
    }

    pub fn redo(&mut self) {
        let before = self.scene_input();
        if let Some(l) = self.doc.redo() {
            self.after_travel(&before);
            self.notice(format!("redid {l}"));
        }
    }

    /// After an undo or redo: the selection within the parts there are now, and the plan
    /// dropped when the scene itself changed (a step of the proposals alone keeps it).
    fn after_travel(&mut self, before: &(Vec<ObstacleSpec>, QuerySpec)) {
        self.selection.retain(|&i| i < self.doc.scene().parts.len());
        if !self.is_current(before) {
            self.reset_plan();
        }
    }

    pub fn save(&mut self) {
        match self.doc.save() {
            Ok(()) => self.notice(format!("saved {}", self.doc.path().display())),
            Err(e) => self.set_error(e),
        }
    }

    /// Replaces a part's fields (numeric fields and gizmo); one undo step per drag.
    pub fn set_part(&mut self, index: usize, label: &str, spec: PartSpec) {
        let Some(r) = self.doc.part_ref(index) else {
            return;
        };
        let label = format!("{label} {}", self.doc.label_of(r));
        let res = self.doc.set_part(r, &label, spec);
        self.after_edit(res);
    }

    pub fn rename_part(&mut self, r: PartRef, name: &str) {
        let res = self.doc.rename_part(r, name);
        self.after_edit(res);
    }

    pub fn rename_obstacle(&mut self, obstacle: usize, name: &str) {
        let res = self.doc.rename_obstacle(obstacle, name);
        self.after_edit(res);
    }

    pub fn set_query(&mut self, start: Option<Vec<f64>>, goal: Option<Vec<f64>>) {
        let res = self.doc.set_query(start, goal);
        self.after_edit(res);
    }

    // ------------------------------------------------------------ the planner

    pub fn plan(&mut self) {
        self.reset_plan();
        let scene = self.doc.scene().clone();
        let params = scene.params.clone();
        let opts = PlanOptions {
            planner: self.planner,
            seed: self.seed,
            motion: MotionCheck::CERTIFIED,
            smooth: true,
            recheck: crate::planning::Recheck::Certified,
            cancel: None,
        };
        match Stepper::spawn(scene, params, opts) {
            Ok(stepper) => {
                self.plan = Some(PlanRun {
                    stepper,
                    trace: Trace::default(),
                    running: false,
                    permits: 0.0,
                    trajectory: None,
                    rate: None,
                    summary: None,
                });
                self.notice(format!(
                    "{} ready: Step shows one event, Run plays them",
                    self.planner.name()
                ));
            }
            Err(e) => self.set_error(e),
        }
    }

    pub fn step(&mut self) {
        if self.plan.is_none() {
            self.plan();
        }
        if let Some(p) = &mut self.plan {
            p.running = false;
            p.stepper.pause();
            p.stepper.step(1);
        }
    }

    pub fn run(&mut self) {
        if self.plan.is_none() {
            self.plan();
        }
        if let Some(p) = &mut self.plan {
            p.running = true;
        }
    }

    pub fn pause(&mut self) {
        if let Some(p) = &mut self.plan {
            p.running = false;
            p.stepper.pause();
        }
    }

    pub fn reset_plan(&mut self) {
        self.plan = None;
        self.playing = false;
        self.scrub = 0.0;
    }

    /// Collects planner events and results; called every frame.
    pub fn pump_planner(&mut self, dt: f64) {
        let Some(p) = &mut self.plan else { return };
        if p.running {
            if self.speed >= 1000.0 {
                p.stepper.run();
            } else {
                p.permits += self.speed * dt;
                let whole = p.permits.floor();
                if whole >= 1.0 {
                    p.stepper.step(whole as u64);
                    p.permits -= whole;
                }
            }
        }
        for e in p.stepper.poll() {
            p.trace.event(&e);
        }
        if p.summary.is_none() {
            if let Some(r) = p.stepper.report() {
                p.summary = Some(if r.success {
                    format!(
                        "{}: path found in {:.2} s, {} waypoints",
                        r.planner, r.time_s, r.waypoints
                    )
                } else {
                    format!(
                        "{}: no path (stage {})",
                        r.planner,
                        r.stage.as_deref().unwrap_or("?")
                    )
                });
                let drawn = crate::draw::drawn_trajectory(r);
                p.rate = drawn.as_ref().and_then(|d| d.1);
                p.trajectory = drawn.map(|d| d.0);
                p.running = false;
                if p.trajectory.is_some() {
                    self.scrub = 0.0;
                }
            }
        }
    }

    /// Moves the trajectory's playback on by `dt` seconds: in real time along a timed
    /// motion, ten waypoints a second along untimed waypoints.
    pub fn advance_playback(&mut self, dt: f64) {
        if self.playing {
            let rate = self.plan.as_ref().and_then(|p| p.rate).unwrap_or(10.0);
            if let Some(n) = self.trajectory().map(|t| t.len()) {
                self.scrub += dt * rate;
                if self.scrub >= (n - 1) as f64 {
                    self.scrub = (n - 1) as f64;
                    self.playing = false;
                }
            }
        }
    }

    // ------------------------------------------------------------ auto-segmentation

    /// The obstacle Auto-segment works on: the current obstacle, when it has a mesh.
    pub fn segment_target(&self) -> Option<usize> {
        self.add_to.filter(|&i| {
            self.doc
                .obstacles()
                .get(i)
                .is_some_and(|o| o.mesh.is_some())
        })
    }

    pub fn segmenting(&self) -> bool {
        self.segment_job.is_some()
    }

    /// Starts segmenting obstacle `obstacle`'s mesh on a background thread; its stages show
    /// as they finish and its parts become pending proposals when it is done.
    pub fn auto_segment(&mut self, obstacle: usize) {
        if self.segment_job.is_some() {
            return;
        }
        let Some(spec) = self.doc.obstacles().get(obstacle).cloned() else {
            return;
        };
        if let Err(e) = self.segment_params.validate() {
            self.set_error(e);
            return;
        }
        self.segment_progress = Some((spec.name.clone(), Progress::default()));
        self.notice(format!("segmenting {}", spec.name));
        self.segment_job = Some(SegmentJob::spawn(
            obstacle,
            spec,
            self.doc.path().to_path_buf(),
            self.segment_params.clone(),
        ));
    }

    /// Collects the segmentation's events, and its result once it is done; called every
    /// frame.
    pub fn pump_segmentation(&mut self) {
        let Some(job) = &mut self.segment_job else {
            return;
        };
        let done = job.poll();
        self.finish_segmentation(done);
    }

    /// Blocks until the running segmentation is done (or `timeout` passes) and takes its
    /// result as a frame would. True when it finished: tests wait on the job itself, not on
    /// a quiet interval.
    pub fn wait_segmentation(&mut self, timeout: Duration) -> bool {
        let Some(job) = &mut self.segment_job else {
            return false;
        };
        let done = job.wait(timeout);
        let finished = done.is_some();
        self.finish_segmentation(done);
        finished
    }

    /// Shows the job's progress; once it is `done`, ends the job and proposes its parts.
    fn finish_segmentation(&mut self, done: Option<crate::Result<crate::segment::Segmentation>>) {
        if let (Some(job), Some((_, p))) = (&self.segment_job, &mut self.segment_progress) {
            *p = job.progress.clone();
        }
        let Some(result) = done else { return };
        let Some(job) = self.segment_job.take() else {
            return;
        };
        let seg = match result {
            Ok(seg) => seg,
            Err(e) => {
                self.set_error(e);
                return;
            }
        };
        // the obstacle may have moved (or been renamed) while the job ran: its mesh is what
        // was segmented
        let now = self.doc.obstacles();
        let index = match now.get(job.obstacle) {
            Some(o) if o.mesh == job.spec.mesh => Some(job.obstacle),
            _ => now
                .iter()
                .position(|o| o.name == job.spec.name && o.mesh == job.spec.mesh),
        };
        let Some(index) = index else {
            self.set_error(format!(
                "{} changed while it was segmented; run Auto-segment again",
                job.spec.name
            ));
            return;
        };
        match self.doc.propose(index, &seg.obstacles) {
            Ok(n) => {
                self.notice(format!(
                    "{}: {n} parts proposed in {:.2} s; accept or reject them",
                    job.spec.name, seg.seconds
                ));
            }
            Err(e) => self.set_error(e),
        }
    }

    /// Accepts proposal `index` as a part; returns it as a [`crate::scene::Scene::parts`]
    /// index.
    pub fn accept_proposal(&mut self, index: usize) -> Option<usize> {
        match self.doc.accept(index) {
            Ok(r) => {
                self.after_edit(Ok(()));
                self.notice(format!("accepted {}", self.doc.label_of(r)));
                self.doc.part_index(r)
            }
            Err(e) => {
                self.set_error(e);
                None
            }
        }
    }

    /// Accepts proposal `index` and selects the part, so the gizmo and the fields edit it.
    pub fn edit_proposal(&mut self, index: usize) {
        if let Some(i) = self.accept_proposal(index) {
            self.select(i, false);
        }
    }

    pub fn accept_all_proposals(&mut self) {
        match self.doc.accept_all() {
            Ok(refs) => {
                self.after_edit(Ok(()));
                self.notice(format!("accepted {} parts", refs.len()));
            }
            Err(e) => self.set_error(e),
        }
    }

    pub fn reject_proposal(&mut self, index: usize) {
        if let Err(e) = self.doc.reject(index) {
            self.set_error(e);
        }
    }

    pub fn reject_all_proposals(&mut self) {
        if let Err(e) = self.doc.reject_all() {
            self.set_error(e);
        }
    }
}
