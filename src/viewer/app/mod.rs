//! The desktop app's state and UI, independent of the window: the window feeds it egui
//! frames and renders the [`DrawList`] it asks for; UI tests drive the same `App` through
//! egui_kittest without any window or GPU.
//!
//! Layout: a menu bar, the scene tree with part editing on the left, the inspector (layers,
//! channel table, paths, loops, planner controls, robot pose) on the right, the 3-D view in
//! the middle, a status line at the bottom.

use super::gizmo::{self, GizmoDrag, GizmoMode};
use crate::collision::{Checker, MotionCheck};
use crate::draw::{Camera, DrawList, Highlight, Layers, MeshCache};
use crate::events::Observer;
use crate::planning::stepper::Stepper;
use crate::planning::{PlanOptions, PlannerKind};
use crate::scene::edit::{PartRef, SceneDoc};
use crate::scene::file::PartSpec;
use crate::scene::Scene;
use crate::trace::Trace;
use egui::{Color32, RichText};
use std::path::PathBuf;
use std::sync::mpsc::Receiver;
use std::time::Duration;

/// The high level recomputed in the background after an edit.
struct TopologyJob {
    revision: u64,
    rx: Receiver<Trace>,
}

/// A planner run being stepped, and what it has shown so far.
struct PlanRun {
    stepper: Stepper,
    trace: Trace,
    /// Events per second while running (the speed slider); at the maximum the gate is open.
    running: bool,
    permits: f64,
    trajectory: Option<Vec<Vec<f64>>>,
    summary: Option<String>,
}

/// Which query configuration the pose panel edits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PoseTarget {
    Start,
    Goal,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Confirm {
    Quit,
    Open,
}

pub struct App {
    pub doc: SceneDoc,
    /// Selected parts, as [`crate::scene::Scene::parts`] indices of the current revision.
    pub selection: Vec<usize>,
    pub camera: Camera,
    pub layers: Layers,
    pub mesh_cache: MeshCache,
    /// The live topology of the current revision (from its own analysis run).
    pub topology: Trace,
    topology_revision: u64,
    topology_job: Option<TopologyJob>,
    plan: Option<PlanRun>,
    pub planner: PlannerKind,
    pub seed: u64,
    /// Events per second when running.
    pub speed: f64,
    pub scrub: f64,
    pub playing: bool,
    /// Clicked path (index into the trace's ranked paths).
    pub path_highlight: Option<usize>,
    pub channel_highlight: Option<usize>,
    loop_hover: Option<usize>,
    pub gizmo_mode: GizmoMode,
    drag: Option<GizmoDrag>,
    /// Where "Add" puts new parts: an obstacle index, or `None` for a new obstacle.
    pub add_to: Option<usize>,
    /// The name fields being typed (part, obstacle) and the part they belong to.
    names: Option<(usize, String, String)>,
    pub pose: Vec<f64>,
    pub pose_target: PoseTarget,
    checker: Option<(u64, Checker)>,
    /// Last error or notice, shown in the status line.
    pub status: Option<(bool, String)>,
    /// Size in physical pixels the 3-D view wants; the window renders at this size.
    pub viewport_px: (u32, u32),
    /// Where the 3-D view is on screen (points), for mapping clicks to rays.
    pub viewport_rect: egui::Rect,
    /// The rendered 3-D image, registered with egui by the window.
    pub viewport_texture: Option<egui::TextureId>,
    confirm: Option<Confirm>,
    open_path: String,
    pending_open: Option<PathBuf>,
    /// Set when the user confirmed quitting; the window closes.
    pub quit: bool,
    /// Wait for background topology results inside `ui` (tests: deterministic frames).
    pub synchronous: bool,
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.3}")).unwrap_or_else(|| "-".into())
}

impl App {
    pub fn new(doc: SceneDoc) -> App {
        let pose = doc.scene().start.clone();
        let camera = framing(doc.scene());
        let open_path = doc.path().display().to_string();
        let mut app = App {
            doc,
            selection: Vec::new(),
            camera,
            layers: Layers::default(),
            mesh_cache: MeshCache::default(),
            topology: Trace::default(),
            topology_revision: u64::MAX,
            topology_job: None,
            plan: None,
            planner: PlannerKind::Tapom,
            seed: 0,
            speed: 20.0,
            scrub: 0.0,
            playing: false,
            path_highlight: None,
            channel_highlight: None,
            loop_hover: None,
            gizmo_mode: GizmoMode::Move,
            drag: None,
            add_to: None,
            names: None,
            pose,
            pose_target: PoseTarget::Start,
            checker: None,
            status: None,
            viewport_px: (800, 600),
            viewport_rect: egui::Rect::NOTHING,
            viewport_texture: None,
            confirm: None,
            open_path,
            pending_open: None,
            quit: false,
            synchronous: false,
        };
        // segmenting a scan: new parts go to the first obstacle that has a raw mesh
        app.add_to = app
            .doc
            .scene()
            .obstacles
            .iter()
            .position(|o| o.mesh.is_some());
        app.refresh_topology();
        app
    }

    pub fn open(path: &std::path::Path) -> crate::Result<App> {
        Ok(App::new(SceneDoc::open(path)?))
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

    fn set_error(&mut self, e: impl std::fmt::Display) {
        self.status = Some((true, e.to_string()));
    }

    fn notice(&mut self, s: impl Into<String>) {
        self.status = Some((false, s.into()));
    }

    /// Starts (or collects) the background analysis of the current revision.
    fn refresh_topology(&mut self) {
        let rev = self.doc.revision();
        if let Some(job) = &self.topology_job {
            let got = if self.synchronous {
                job.rx.recv_timeout(Duration::from_secs(120)).ok()
            } else {
                job.rx.try_recv().ok()
            };
            if let Some(trace) = got {
                if job.revision == rev {
                    self.topology = trace;
                    self.topology_revision = rev;
                }
                self.topology_job = None;
            }
        }
        if self.topology_revision != rev && self.topology_job.is_none() {
            let scene = self.doc.scene().clone();
            let (tx, rx) = std::sync::mpsc::channel();
            std::thread::spawn(move || {
                let mut trace = Trace::default();
                let checker = scene.checker();
                crate::topology::analyze(&scene, &checker, &scene.params, 0, &mut trace);
                let _ = tx.send(trace);
            });
            self.topology_job = Some(TopologyJob { revision: rev, rx });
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

    fn after_edit(&mut self, r: crate::Result<()>) {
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

    /// Adds a part of `shape` at the camera target to the "Add to" obstacle (the selected
    /// part's, by default) or to a new obstacle; selects it.
    pub fn add_part(&mut self, shape: &str) {
        let obstacle = self.add_to.filter(|&i| i < self.doc.obstacles().len());
        let t = self.camera.target;
        let at = [t.x as f64, t.y as f64, t.z as f64];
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

    pub fn undo(&mut self) {
        if let Some(l) = self.doc.undo() {
            self.selection.retain(|&i| i < self.doc.scene().parts.len());
            self.reset_plan();
            self.notice(format!("undid {l}"));
        }
    }

    pub fn redo(&mut self) {
        if let Some(l) = self.doc.redo() {
            self.selection.retain(|&i| i < self.doc.scene().parts.len());
            self.reset_plan();
            self.notice(format!("redid {l}"));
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

    pub fn plan(&mut self) {
        self.reset_plan();
        let scene = self.doc.scene().clone();
        let params = scene.params.clone();
        let opts = PlanOptions {
            planner: self.planner,
            seed: self.seed,
            motion: MotionCheck::CERTIFIED,
            smooth: true,
            recheck_resolution: 1e-4,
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
    fn pump_planner(&mut self, dt: f64) {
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
                p.trajectory = r.trajectory.as_ref().map(|t| t.points.clone());
                p.running = false;
                if p.trajectory.is_some() {
                    self.scrub = 0.0;
                }
            }
        }
    }

    /// The scene as the 3-D view shows it now.
    pub fn draw_list(&mut self) -> DrawList {
        let pose_color = if self.pose_status().is_valid() {
            crate::draw::ROBOT_COLOR
        } else {
            [0.95, 0.35, 0.35, 1.0]
        };
        let highlight = Highlight {
            parts: self.selection.clone(),
            path: self.path_highlight,
            channel: self.channel_highlight,
            loop_index: self.loop_hover,
        };
        // `self.trace()` would borrow all of self; the mesh cache is borrowed mutably beside it
        let trace = match &self.plan {
            Some(p) => &p.trace,
            None => &self.topology,
        };
        let view = crate::draw::View {
            scene: self.doc.scene(),
            trace,
            layers: &self.layers,
            highlight: &highlight,
            trajectory: self
                .plan
                .as_ref()
                .and_then(|p| p.trajectory.as_deref())
                .map(|t| (t, self.scrub)),
            pose: &self.pose,
            pose_color,
        };
        DrawList::compose(&view, &mut self.mesh_cache)
    }

    /// One frame of UI, drawn into the root `ui` of the window (or of a test harness).
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        let ctx = &ctx;
        let dt = ctx.input(|i| i.stable_dt as f64).min(0.1);
        self.refresh_topology();
        self.pump_planner(dt);
        if self.playing {
            if let Some(n) = self.trajectory().map(|t| t.len()) {
                self.scrub += dt * 10.0;
                if self.scrub >= (n - 1) as f64 {
                    self.scrub = (n - 1) as f64;
                    self.playing = false;
                }
            }
        }
        if let Some(path) = self.pending_open.take() {
            self.open_now(&path);
        }
        self.shortcuts(ctx);
        self.menu(ui);
        self.status_line(ui);
        egui::Panel::left("scene")
            .default_size(280.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.scene_panel(ui));
            });
        egui::Panel::right("inspect")
            .default_size(380.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.inspect_panel(ui));
            });
        egui::CentralPanel::no_frame().show(ui, |ui| self.viewport(ui));
        self.confirm_dialog(ctx);
        if !ctx.input(|i| i.pointer.any_down()) && self.drag.is_none() {
            self.doc.end_group();
        }
        let busy = self.topology_job.is_some()
            || self.playing
            || self.plan.as_ref().is_some_and(|p| p.summary.is_none());
        if busy {
            ctx.request_repaint_after(Duration::from_millis(30));
        }
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        use egui::{Key, KeyboardShortcut, Modifiers};
        let undo = KeyboardShortcut::new(Modifiers::COMMAND, Key::Z);
        let redo = KeyboardShortcut::new(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
        let redo_y = KeyboardShortcut::new(Modifiers::COMMAND, Key::Y);
        let save = KeyboardShortcut::new(Modifiers::COMMAND, Key::S);
        let dup = KeyboardShortcut::new(Modifiers::COMMAND, Key::D);
        if ctx.input_mut(|i| i.consume_shortcut(&redo) || i.consume_shortcut(&redo_y)) {
            self.redo();
        }
        if ctx.input_mut(|i| i.consume_shortcut(&undo)) {
            self.undo();
        }
        if ctx.input_mut(|i| i.consume_shortcut(&save)) {
            self.save();
        }
        if ctx.input_mut(|i| i.consume_shortcut(&dup)) {
            self.duplicate_selected();
        }
        if ctx.input(|i| i.key_pressed(Key::Delete)) {
            self.delete_selected();
        }
        if ctx.input(|i| i.key_pressed(Key::G)) {
            self.gizmo_mode = GizmoMode::Move;
        }
        if ctx.input(|i| i.key_pressed(Key::R)) {
            self.gizmo_mode = GizmoMode::Rotate;
        }
        if ctx.input(|i| i.key_pressed(Key::S)) {
            self.gizmo_mode = GizmoMode::Scale;
        }
    }

    fn menu(&mut self, ui: &mut egui::Ui) {
        egui::Panel::top("menu").show(ui, |ui| {
            egui::MenuBar::new().ui(ui, |ui| {
                ui.menu_button("File", |ui| {
                    ui.label("Open a scene file:");
                    ui.text_edit_singleline(&mut self.open_path);
                    if ui.button("Open").clicked() {
                        self.request_open(PathBuf::from(self.open_path.clone()));
                        ui.close();
                    }
                    ui.separator();
                    ui.label("Bundled scenes:");
                    for p in crate::scene::scene_files(&bundled_dir()) {
                        let name = p
                            .file_stem()
                            .map(|s| s.to_string_lossy().to_string())
                            .unwrap_or_default();
                        if ui.button(name).clicked() {
                            self.request_open(p);
                            ui.close();
                        }
                    }
                    ui.separator();
                    if ui.button("Save  (Ctrl+S)").clicked() {
                        self.save();
                        ui.close();
                    }
                    if ui.button("Quit").clicked() {
                        self.request_close();
                        ui.close();
                    }
                });
                ui.menu_button("Edit", |ui| {
                    if self.undo_redo_buttons(ui, true) {
                        ui.close();
                    }
                });
                ui.separator();
                let title = format!(
                    "{}{}",
                    self.doc.scene().name,
                    if self.doc.dirty() { " (unsaved)" } else { "" }
                );
                ui.label(RichText::new(title).strong());
                ui.separator();
                self.undo_redo_buttons(ui, false);
                if ui.button("Save").clicked() {
                    self.save();
                }
            });
        });
    }

    /// Undo and Redo buttons. `named` puts the edit into the label (the Edit menu); otherwise
    /// it is the tooltip (the tool bar). True when one was clicked.
    fn undo_redo_buttons(&mut self, ui: &mut egui::Ui, named: bool) -> bool {
        let mut clicked = false;
        for redo in [false, true] {
            let verb = if redo { "Redo" } else { "Undo" };
            let label = if redo {
                self.doc.redo_label()
            } else {
                self.doc.undo_label()
            }
            .map(|l| format!("{verb} {l}"));
            let text = match (&label, named) {
                (Some(l), true) => l.clone(),
                _ => verb.to_string(),
            };
            let mut r = ui.add_enabled(label.is_some(), egui::Button::new(text));
            if let Some(l) = &label {
                r = r.on_hover_text(l);
            }
            if r.clicked() {
                if redo {
                    self.redo();
                } else {
                    self.undo();
                }
                clicked = true;
            }
        }
        clicked
    }

    fn status_line(&mut self, ui: &mut egui::Ui) {
        egui::Panel::bottom("status").show(ui, |ui| {
            ui.horizontal(|ui| {
                let t = self.trace();
                ui.label(format!(
                    "{} parts, {} channels, {} paths",
                    self.doc.scene().parts.len(),
                    t.channels.len(),
                    t.paths.len()
                ));
                if self.topology_pending() {
                    ui.spinner();
                    ui.label("recomputing topology");
                }
                ui.separator();
                match &self.status {
                    Some((true, s)) => {
                        ui.colored_label(Color32::from_rgb(240, 90, 90), s);
                    }
                    Some((false, s)) => {
                        ui.label(s);
                    }
                    None => {
                        ui.weak("left-drag: orbit, right-drag: pan, wheel: zoom, click: select");
                    }
                }
            });
        });
    }

    fn scene_panel(&mut self, ui: &mut egui::Ui) {
        ui.heading("Segmentation");
        let names = self.doc.obstacle_names();
        ui.horizontal(|ui| {
            let current = match self.add_to {
                Some(i) if i < names.len() => names[i].clone(),
                _ => "a new obstacle".to_string(),
            };
            egui::ComboBox::new("add to", "new parts go here")
                .selected_text(current)
                .show_ui(ui, |ui| {
                    for (i, n) in names.iter().enumerate() {
                        ui.selectable_value(&mut self.add_to, Some(i), n);
                    }
                    ui.selectable_value(&mut self.add_to, None, "a new obstacle");
                });
        });
        ui.horizontal_wrapped(|ui| {
            for shape in ["box", "cylinder", "sphere"] {
                if ui.button(format!("Add {shape}")).clicked() {
                    self.add_part(shape);
                }
            }
        });
        let any = !self.selection.is_empty();
        ui.horizontal_wrapped(|ui| {
            if ui
                .add_enabled(any, egui::Button::new("Duplicate"))
                .clicked()
            {
                self.duplicate_selected();
            }
            if ui.add_enabled(any, egui::Button::new("Delete")).clicked() {
                self.delete_selected();
            }
            if ui.add_enabled(any, egui::Button::new("Group")).clicked() {
                self.group_selected();
            }
            if ui
                .add_enabled(self.selection.len() == 1, egui::Button::new("Snap"))
                .on_hover_text("move the part until it touches its nearest neighbour")
                .clicked()
            {
                self.snap_selected();
            }
        });
        ui.horizontal(|ui| {
            ui.label("Gizmo:");
            ui.selectable_value(&mut self.gizmo_mode, GizmoMode::Move, "Move (G)");
            ui.selectable_value(&mut self.gizmo_mode, GizmoMode::Rotate, "Rotate (R)");
            ui.selectable_value(&mut self.gizmo_mode, GizmoMode::Scale, "Scale (S)");
        });
        ui.separator();
        let mut clicked: Option<(usize, bool)> = None;
        for (oi, o) in self.doc.scene().obstacles.iter().enumerate() {
            let header = match &o.mesh {
                Some(m) => format!(
                    "{} ({} parts, mesh {})",
                    o.name,
                    o.parts.len(),
                    m.file_name()
                        .map(|f| f.to_string_lossy())
                        .unwrap_or_default()
                ),
                None => format!("{} ({} parts)", o.name, o.parts.len()),
            };
            egui::CollapsingHeader::new(header)
                .id_salt(("obstacle", oi))
                .default_open(true)
                .show(ui, |ui| {
                    for &pi in &o.parts {
                        let p = &self.doc.scene().parts[pi];
                        let label = format!("{} ({})", p.name, p.primitive.kind());
                        let r = ui.selectable_label(self.selection.contains(&pi), label);
                        if r.clicked() {
                            clicked = Some((pi, ui.input(|i| i.modifiers.shift)));
                        }
                    }
                });
        }
        if let Some((pi, add)) = clicked {
            self.select(pi, add);
        }
        ui.separator();
        if let [one] = self.selection[..] {
            self.part_fields(ui, one);
        } else if self.selection.len() > 1 {
            ui.label(format!("{} parts selected", self.selection.len()));
        } else {
            ui.weak("click a part (here or in the view) to edit it");
        }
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

    fn part_fields(&mut self, ui: &mut egui::Ui, index: usize) {
        let Some(r) = self.doc.part_ref(index) else {
            return;
        };
        let Some(spec) = self.doc.part(r).cloned() else {
            return;
        };
        ui.strong(self.doc.label_of(r));
        self.name_fields(ui, index, r);
        let mut s = spec.clone();
        let field = |ui: &mut egui::Ui, name: &str, v: &mut f64, speed: f64| {
            ui.horizontal(|ui| {
                let l = ui.label(name);
                ui.add(egui::DragValue::new(v).speed(speed).max_decimals(4))
                    .labelled_by(l.id);
            });
        };
        egui::Grid::new("part fields")
            .num_columns(3)
            .show(ui, |ui| {
                for (k, n) in ["x", "y", "z"].iter().enumerate() {
                    field(ui, n, &mut s.xyz[k], 0.005);
                }
                ui.end_row();
                for (k, n) in ["roll", "pitch", "yaw"].iter().enumerate() {
                    field(ui, n, &mut s.rpy[k], 0.01);
                }
                ui.end_row();
                if let Some(size) = &mut s.size {
                    for (k, n) in ["size x", "size y", "size z"].iter().enumerate() {
                        field(ui, n, &mut size[k], 0.002);
                    }
                    ui.end_row();
                }
                if let Some(rad) = &mut s.radius {
                    field(ui, "radius", rad, 0.002);
                }
                if let Some(len) = &mut s.length {
                    field(ui, "length", len, 0.002);
                }
                ui.end_row();
            });
        if s != spec {
            self.set_part(index, "edit", s);
        }
    }

    /// Text fields for the part's and its obstacle's names, applied on Enter or when the
    /// field loses focus (a rename is one undo step).
    fn name_fields(&mut self, ui: &mut egui::Ui, index: usize, r: PartRef) {
        let part_name = self
            .doc
            .part(r)
            .and_then(|p| p.name.clone())
            .unwrap_or_else(|| r.part.to_string());
        let obstacle_name = self.doc.obstacles()[r.obstacle].name.clone();
        if self.names.as_ref().is_none_or(|(i, _, _)| *i != index) {
            self.names = Some((index, part_name.clone(), obstacle_name.clone()));
        }
        let Some((_, mut pn, mut on)) = self.names.clone() else {
            return;
        };
        let (mut rename_part, mut rename_obstacle) = (false, false);
        ui.horizontal(|ui| {
            let l = ui.label("part name");
            let resp = ui
                .add(egui::TextEdit::singleline(&mut pn).desired_width(120.0))
                .labelled_by(l.id);
            rename_part = resp.lost_focus() && pn != part_name;
        });
        ui.horizontal(|ui| {
            let l = ui.label("obstacle name");
            let resp = ui
                .add(egui::TextEdit::singleline(&mut on).desired_width(120.0))
                .labelled_by(l.id);
            rename_obstacle = resp.lost_focus() && on != obstacle_name;
        });
        self.names = Some((index, pn.clone(), on.clone()));
        if rename_part {
            let res = self.doc.rename_part(r, pn.trim());
            self.names = None;
            self.after_edit(res);
        }
        if rename_obstacle {
            let res = self.doc.rename_obstacle(r.obstacle, on.trim());
            self.names = None;
            self.after_edit(res);
        }
    }

    fn inspect_panel(&mut self, ui: &mut egui::Ui) {
        egui::CollapsingHeader::new("Layers")
            .default_open(true)
            .show(ui, |ui| {
                ui.horizontal_wrapped(|ui| {
                    for name in Layers::NAMES {
                        if let Some(b) = self.layers.get_mut(name) {
                            ui.checkbox(b, name);
                        }
                    }
                });
            });
        self.planner_panel(ui);
        self.channel_table(ui);
        self.paths_list(ui);
        self.loops_list(ui);
        self.pose_panel(ui);
    }

    fn channel_table(&mut self, ui: &mut egui::Ui) {
        let channels = self.trace().channels.clone();
        egui::CollapsingHeader::new(format!("Channels ({})", channels.len()))
            .id_salt("channels")
            .default_open(true)
            .show(ui, |ui| {
                egui::Grid::new("channel table")
                    .striped(true)
                    .num_columns(9)
                    .show(ui, |ui| {
                        for h in [
                            "id",
                            "area m^2",
                            "r_in m",
                            "open m^2",
                            "open r_in m",
                            "thick m",
                            "w_reach",
                            "w_pass",
                            "weight",
                        ] {
                            ui.strong(h);
                        }
                        ui.end_row();
                        for c in &channels {
                            let on = self.channel_highlight == Some(c.id);
                            if ui.selectable_label(on, format!("c{}", c.id)).clicked() {
                                self.channel_highlight = (!on).then_some(c.id);
                            }
                            ui.label(format!("{:.4}", c.area));
                            ui.label(format!("{:.3}", c.inscribed_radius));
                            ui.label(format!("{:.4}", c.aperture.area));
                            ui.label(format!("{:.3}", c.aperture.inscribed_radius));
                            ui.label(format!("{:.3}", c.thickness));
                            ui.label(fmt_opt(c.w_reach));
                            ui.label(fmt_opt(c.w_pass));
                            ui.label(fmt_opt(c.weight));
                            ui.end_row();
                        }
                    });
            });
    }

    fn paths_list(&mut self, ui: &mut egui::Ui) {
        let paths = self.trace().paths.clone();
        egui::CollapsingHeader::new(format!("High-level paths ({})", paths.len()))
            .id_salt("paths")
            .default_open(true)
            .show(ui, |ui| {
                for (i, (nodes, score)) in paths.iter().enumerate().take(50) {
                    let text = format!(
                        "{}#{i} score {score:.3}: {}",
                        if i == 0 { "P* " } else { "" },
                        nodes
                            .iter()
                            .map(|n| n.to_string())
                            .collect::<Vec<_>>()
                            .join(" -> ")
                    );
                    let on = self.path_highlight == Some(i);
                    if ui.selectable_label(on, text).clicked() {
                        self.path_highlight = (!on).then_some(i);
                    }
                }
            });
    }

    fn loops_list(&mut self, ui: &mut egui::Ui) {
        let n = self.trace().loops.len();
        egui::CollapsingHeader::new(format!("Loops ({n})"))
            .id_salt("loops")
            .default_open(false)
            .show(ui, |ui| {
                if !self.layers.loops {
                    ui.weak("turn on the loops layer to see them in the view");
                }
                let mut hover = None;
                for (i, l) in self.trace().loops.iter().enumerate().take(300) {
                    let [r, g, b] = crate::draw::loop_color_srgb(l.status);
                    let color = Color32::from_rgb(r, g, b);
                    let r = ui
                        .colored_label(
                            color,
                            format!("{i}: {} [{}]", l.status.as_str(), l.segments.join(", ")),
                        )
                        .on_hover_text(if l.reason.is_empty() {
                            "accepted as a channel".to_string()
                        } else {
                            l.reason.clone()
                        });
                    if r.hovered() {
                        hover = Some(i);
                    }
                }
                if hover.is_some() {
                    self.loop_hover = hover;
                }
            });
    }

    fn planner_panel(&mut self, ui: &mut egui::Ui) {
        egui::CollapsingHeader::new("Planner")
            .default_open(true)
            .show(ui, |ui| {
                ui.horizontal(|ui| {
                    egui::ComboBox::new("planner kind", "planner")
                        .selected_text(self.planner.name())
                        .show_ui(ui, |ui| {
                            for k in PlannerKind::ALL {
                                ui.selectable_value(&mut self.planner, k, k.name());
                            }
                        });
                    let l = ui.label("seed");
                    ui.add(egui::DragValue::new(&mut self.seed))
                        .labelled_by(l.id);
                });
                ui.horizontal(|ui| {
                    if ui.button("Plan").clicked() {
                        self.plan();
                    }
                    if ui.button("Step").clicked() {
                        self.step();
                    }
                    if ui.button("Run").clicked() {
                        self.run();
                    }
                    if ui.button("Pause").clicked() {
                        self.pause();
                    }
                    if ui.button("Reset").clicked() {
                        self.reset_plan();
                    }
                });
                ui.add(
                    egui::Slider::new(&mut self.speed, 1.0..=1000.0)
                        .logarithmic(true)
                        .text("events/s (max: no pause)"),
                );
                let Some(p) = &self.plan else {
                    ui.weak("Plan starts the planner paused before its first event.");
                    return;
                };
                let t = &p.trace;
                ui.label(format!(
                    "{} events, stage: {}",
                    t.count,
                    t.current_stage()
                        .unwrap_or(if p.summary.is_some() { "done" } else { "-" })
                ));
                if let Some(l) = t.log.last() {
                    ui.label(RichText::new(l).monospace());
                }
                if let Some(s) = t.segments.last() {
                    ui.label(format!(
                        "current segment {} -> {}: budget {}, {}",
                        s.from,
                        s.to,
                        s.budget,
                        if s.success { "connected" } else { "failed" }
                    ));
                }
                ui.label(format!(
                    "{} keyframes, {} local trees, {} merges, {} segments",
                    t.keyframes.len(),
                    t.trees.len(),
                    t.merges.len(),
                    t.segments.len()
                ));
                if let Some(s) = &p.summary {
                    ui.strong(s);
                }
                egui::CollapsingHeader::new("Event log")
                    .default_open(false)
                    .show(ui, |ui| {
                        egui::ScrollArea::vertical()
                            .max_height(160.0)
                            .stick_to_bottom(true)
                            .show(ui, |ui| {
                                for l in t.log.iter().rev().take(400).rev() {
                                    ui.monospace(l);
                                }
                            });
                    });
                let n = p.trajectory.as_ref().map(|t| t.len());
                if let Some(n) = n {
                    ui.horizontal(|ui| {
                        let label = if self.playing { "Stop" } else { "Play" };
                        if ui.button(label).clicked() {
                            self.playing = !self.playing;
                            if self.scrub >= (n - 1) as f64 {
                                self.scrub = 0.0;
                            }
                        }
                        ui.add(
                            egui::Slider::new(&mut self.scrub, 0.0..=(n.max(2) - 1) as f64)
                                .text("waypoint"),
                        );
                    });
                }
            });
    }

    fn pose_panel(&mut self, ui: &mut egui::Ui) {
        egui::CollapsingHeader::new("Robot pose")
            .default_open(false)
            .show(ui, |ui| {
                ui.horizontal(|ui| {
                    if ui.button("Load start").clicked() {
                        self.pose = self.doc.scene().start.clone();
                        self.pose_target = PoseTarget::Start;
                    }
                    if ui.button("Load goal").clicked() {
                        self.pose = self.doc.scene().goal.clone();
                        self.pose_target = PoseTarget::Goal;
                    }
                });
                let names = self.doc.scene().robot.joint_names();
                let limits = self.doc.scene().robot.limits();
                for (k, (name, (lo, hi))) in names.iter().zip(limits).enumerate() {
                    // continuous joints have no finite limits: one turn either way
                    let tau = std::f64::consts::TAU;
                    let (lo, hi) = if lo.is_finite() && hi.is_finite() && lo < hi {
                        (lo, hi)
                    } else {
                        (-tau, tau)
                    };
                    if let Some(v) = self.pose.get_mut(k) {
                        ui.add(egui::Slider::new(v, lo..=hi).text(name));
                    }
                }
                let st = self.pose_status();
                if st.is_valid() {
                    ui.colored_label(Color32::from_rgb(110, 210, 120), "valid");
                } else {
                    ui.colored_label(Color32::from_rgb(240, 90, 90), st.to_string());
                }
                ui.horizontal(|ui| {
                    if ui.button("Set start from pose").clicked() {
                        let r = self.doc.set_query(Some(self.pose.clone()), None);
                        self.after_edit(r);
                    }
                    if ui.button("Set goal from pose").clicked() {
                        let r = self.doc.set_query(None, Some(self.pose.clone()));
                        self.after_edit(r);
                    }
                });
            });
    }

    fn viewport(&mut self, ui: &mut egui::Ui) {
        let rect = ui.available_rect_before_wrap();
        self.viewport_rect = rect;
        let ppp = ui.ctx().pixels_per_point();
        self.viewport_px = (
            ((rect.width() * ppp).round() as u32).max(1),
            ((rect.height() * ppp).round() as u32).max(1),
        );
        let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        let painter = ui.painter_at(rect);
        match self.viewport_texture {
            Some(id) => {
                painter.image(
                    id,
                    rect,
                    egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                    Color32::WHITE,
                );
            }
            None => {
                painter.rect_filled(rect, 0.0, Color32::from_rgb(28, 30, 36));
                painter.text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    "3-D view",
                    egui::FontId::proportional(14.0),
                    Color32::GRAY,
                );
            }
        }
        let (w, h) = (rect.width(), rect.height());
        let local = |p: egui::Pos2| (p - rect.min).to_pos2();
        // gizmo handles of the single selected part
        let handles = match self.selection[..] {
            [one] => self
                .doc
                .scene()
                .parts
                .get(one)
                .map(|p| gizmo::handles(&self.camera, &p.pose, self.gizmo_mode, w, h)),
            _ => None,
        };
        if let Some(hs) = &handles {
            gizmo::paint(&painter, rect.min.to_vec2(), hs, self.gizmo_mode);
        }
        let pointer = response.interact_pointer_pos().or(response.hover_pos());
        if response.drag_started_by(egui::PointerButton::Primary) {
            // hit-test where the button went down: a drag starts only after a few pixels
            let origin = ui.input(|i| i.pointer.press_origin()).or(pointer);
            if let (Some(hs), Some(p), [one]) = (&handles, origin, &self.selection[..]) {
                if let Some(axis) = gizmo::hit(hs, local(p)) {
                    if let Some(r) = self.doc.part_ref(*one) {
                        if let Some(spec) = self.doc.part(r).cloned() {
                            self.drag = Some(GizmoDrag {
                                part: *one,
                                axis,
                                start: spec,
                                origin: p,
                                handles: hs.clone(),
                                moved: egui::Vec2::ZERO,
                            });
                        }
                    }
                }
            }
        }
        if response.dragged() {
            let d = response.drag_delta();
            match &mut self.drag {
                Some(g) if response.dragged_by(egui::PointerButton::Primary) => {
                    // measured from where the button went down, so the few pixels before
                    // egui calls it a drag count too
                    if let Some(p) = pointer {
                        g.moved = p - g.origin;
                    }
                    let g = g.clone();
                    let spec = gizmo::apply(&g, self.gizmo_mode);
                    let label = match self.gizmo_mode {
                        GizmoMode::Move => "move",
                        GizmoMode::Rotate => "rotate",
                        GizmoMode::Scale => "resize",
                    };
                    self.set_part(g.part, label, spec);
                }
                _ => {
                    if response.dragged_by(egui::PointerButton::Primary) {
                        self.camera.orbit(d.x, d.y);
                    } else {
                        self.camera.pan(d.x, d.y, h);
                    }
                }
            }
        }
        if response.drag_stopped() {
            self.drag = None;
            self.doc.end_group();
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.camera.zoom(scroll / 50.0);
            }
        }
        if response.clicked() {
            if let Some(p) = pointer {
                let lp = local(p);
                let (o, d) = self.camera.ray(lp.x, lp.y, w, h);
                let hit = crate::scene::edit::pick(
                    self.doc.scene(),
                    [o.x as f64, o.y as f64, o.z as f64],
                    [d.x as f64, d.y as f64, d.z as f64],
                );
                let add = ui.input(|i| i.modifiers.shift);
                match hit {
                    Some((i, _)) => self.select(i, add),
                    None if !add => self.selection.clear(),
                    None => {}
                }
            }
        }
        // hovering a loop in the view names it and says why it was rejected
        self.loop_hover = None;
        if self.layers.loops {
            if let Some(p) = response.hover_pos() {
                let lp = local(p);
                if let Some((i, text)) = self.loop_at(glam::Vec2::new(lp.x, lp.y), w, h) {
                    self.loop_hover = Some(i);
                    response.clone().on_hover_text_at_pointer(text);
                }
            }
        }
    }

    /// Where a world point shows in the 3-D view (screen points), if in front of the camera.
    pub fn screen_pos(&self, p: glam::Vec3) -> Option<egui::Pos2> {
        let r = self.viewport_rect;
        let v = self.camera.project(p, r.width(), r.height())?;
        Some(r.min + egui::vec2(v.x, v.y))
    }

    /// The loop drawn nearest to a pixel (within 6 px) with its status and reason.
    fn loop_at(&self, p: glam::Vec2, w: f32, h: f32) -> Option<(usize, String)> {
        let mut best: Option<(f32, usize)> = None;
        for (i, l) in self.trace().loops.iter().enumerate() {
            let pts: Vec<glam::Vec2> = l
                .points
                .iter()
                .filter_map(|q| {
                    self.camera.project(
                        glam::Vec3::new(q[0] as f32, q[1] as f32, q[2] as f32),
                        w,
                        h,
                    )
                })
                .collect();
            for k in 0..pts.len() {
                let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
                let ab = b - a;
                let t = ((p - a).dot(ab) / ab.length_squared().max(1e-9)).clamp(0.0, 1.0);
                let d = (a + ab * t - p).length();
                if d < 6.0 && best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, i));
                }
            }
        }
        let (_, i) = best?;
        let l = &self.trace().loops[i];
        let why = if l.reason.is_empty() {
            match l.channel {
                Some(c) => format!("channel c{c}"),
                None => String::new(),
            }
        } else {
            l.reason.clone()
        };
        Some((i, format!("loop {i}: {} {why}", l.status.as_str())))
    }

    /// The window's close button: asks first when there are unsaved changes.
    pub fn request_close(&mut self) {
        if self.doc.dirty() {
            self.confirm = Some(Confirm::Quit);
        } else {
            self.quit = true;
        }
    }

    fn request_open(&mut self, path: PathBuf) {
        self.pending_open = None;
        if self.doc.dirty() {
            self.open_path = path.display().to_string();
            self.confirm = Some(Confirm::Open);
        } else {
            self.pending_open = Some(path);
        }
    }

    fn open_now(&mut self, path: &std::path::Path) {
        match SceneDoc::open(path) {
            Ok(doc) => {
                let synchronous = self.synchronous;
                let texture = self.viewport_texture;
                *self = App::new(doc);
                self.synchronous = synchronous;
                self.viewport_texture = texture;
                self.notice(format!("opened {}", path.display()));
            }
            Err(e) => self.set_error(e),
        }
    }

    fn confirm_dialog(&mut self, ctx: &egui::Context) {
        let Some(kind) = self.confirm else { return };
        let mut close = false;
        egui::Window::new("Unsaved changes")
            .collapsible(false)
            .resizable(false)
            .anchor(egui::Align2::CENTER_CENTER, egui::vec2(0.0, 0.0))
            .show(ctx, |ui| {
                ui.label(format!(
                    "{} has unsaved changes.",
                    self.doc.path().display()
                ));
                ui.horizontal(|ui| {
                    let go = |app: &mut App| match kind {
                        Confirm::Quit => app.quit = true,
                        Confirm::Open => {
                            app.pending_open = Some(PathBuf::from(app.open_path.clone()))
                        }
                    };
                    if ui.button("Save").clicked() {
                        self.save();
                        if !self.doc.dirty() {
                            go(self);
                        }
                        close = true;
                    }
                    if ui.button("Discard changes").clicked() {
                        go(self);
                        close = true;
                    }
                    if ui.button("Cancel").clicked() {
                        close = true;
                    }
                });
            });
        if close {
            self.confirm = None;
        }
    }
}

/// Where the bundled scenes are: `scenes/` next to the working folder, or in the source tree.
pub fn bundled_dir() -> PathBuf {
    let here = PathBuf::from("scenes");
    if here.is_dir() {
        here
    } else {
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes"))
    }
}

/// A camera that sees the obstacles, the robot base and the start and goal.
pub fn framing(scene: &Scene) -> Camera {
    let (min, max) = crate::draw::scene_bounds(scene);
    Camera::framing(min, max)
}
