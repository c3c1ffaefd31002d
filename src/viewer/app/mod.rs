//! The desktop app's state and UI, independent of the window: the window feeds it egui
//! frames and renders the [`DrawList`] it asks for; UI tests drive the same `App` through
//! egui_kittest without any window or GPU.
//!
//! Layout: a menu bar, the scene tree with part editing and Auto-segment on the left, the
//! inspector (layers, channel table, paths, loops, planner controls, robot pose) on the
//! right, the 3-D view in the middle, a status line at the bottom.
//!
//! [`Controller`] (`controller.rs`) holds the state and the actions: the document, the
//! selection, the live topology job, the planner run and the segmentation job
//! (`segment_job.rs`). Each panel has its own file and only draws and calls actions:
//! `menu.rs` (menu bar, status line, unsaved-changes dialog), `scene_panel.rs`,
//! `segment_panel.rs`, `topology_panel.rs`, `planner_panel.rs`, `pose_panel.rs` and
//! `viewport.rs` (the 3-D view's input). This file holds [`App`]: the controller plus what
//! only the view needs (camera, layers, highlights, the gizmo drag, dialogs), and the frame
//! loop.

mod controller;
mod menu;
mod planner_panel;
mod pose_panel;
mod scene_panel;
mod segment_job;
mod segment_panel;
mod topology_panel;
mod viewport;

pub use controller::{Controller, PoseTarget};
pub use segment_job::Progress;

use super::gizmo::{GizmoDrag, GizmoMode};
use crate::draw::{Camera, DrawList, Highlight, Layers, MeshCache};
use crate::scene::edit::SceneDoc;
use crate::scene::Scene;
use std::path::PathBuf;
use std::time::Duration;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Confirm {
    Quit,
    Open,
}

pub struct App {
    /// The state and actions; everything below is the view's own.
    pub ctl: Controller,
    pub camera: Camera,
    pub layers: Layers,
    pub mesh_cache: MeshCache,
    /// Clicked path (index into the trace's ranked paths).
    pub path_highlight: Option<usize>,
    pub channel_highlight: Option<usize>,
    loop_hover: Option<usize>,
    /// The proposal under the pointer in the Auto-segment list (drawn highlighted).
    proposal_hover: Option<usize>,
    pub gizmo_mode: GizmoMode,
    drag: Option<GizmoDrag>,
    /// The name fields being typed (part, obstacle) and the part they belong to.
    names: Option<(usize, String, String)>,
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
}

impl App {
    pub fn new(doc: SceneDoc) -> App {
        let camera = framing(doc.scene());
        let open_path = doc.path().display().to_string();
        App {
            ctl: Controller::new(doc),
            camera,
            layers: Layers::default(),
            mesh_cache: MeshCache::default(),
            path_highlight: None,
            channel_highlight: None,
            loop_hover: None,
            proposal_hover: None,
            gizmo_mode: GizmoMode::Move,
            drag: None,
            names: None,
            viewport_px: (800, 600),
            viewport_rect: egui::Rect::NOTHING,
            viewport_texture: None,
            confirm: None,
            open_path,
            pending_open: None,
            quit: false,
        }
    }

    pub fn open(path: &std::path::Path) -> crate::Result<App> {
        Ok(App::new(SceneDoc::open(path)?))
    }

    /// Adds a part of `shape` at the camera target to the "Add to" obstacle (the selected
    /// part's, by default) or to a new obstacle; selects it.
    pub fn add_part(&mut self, shape: &str) {
        let t = self.camera.target;
        self.ctl
            .add_part(shape, [t.x as f64, t.y as f64, t.z as f64]);
    }

    /// The scene as the 3-D view shows it now.
    pub fn draw_list(&mut self) -> DrawList {
        let pose_paint = if self.ctl.pose_status().is_valid() {
            crate::draw::Paint::Look {
                base: crate::draw::ROBOT_COLOR,
            }
        } else {
            // a pose in collision is all red, whatever the robot's colours
            crate::draw::Paint::Tint([0.95, 0.35, 0.35, 1.0])
        };
        let highlight = Highlight {
            parts: self.ctl.selection.clone(),
            path: self.path_highlight,
            channel: self.channel_highlight,
            loop_index: self.loop_hover,
            proposal: self.proposal_hover,
        };
        // `self.ctl.trace()` would borrow all of the controller; the mesh cache is borrowed
        // mutably beside it
        let trace = match &self.ctl.plan {
            Some(p) => &p.trace,
            None => &self.ctl.topology,
        };
        let view = crate::draw::View {
            scene: self.ctl.doc.scene(),
            trace,
            layers: &self.layers,
            highlight: &highlight,
            trajectory: self
                .ctl
                .plan
                .as_ref()
                .and_then(|p| p.trajectory.as_deref())
                .map(|t| (t, self.ctl.scrub)),
            pose: &self.ctl.pose,
            pose_paint,
            proposals: self.ctl.doc.proposals(),
        };
        let list = DrawList::compose(&view, &mut self.mesh_cache);
        for w in std::mem::take(&mut self.mesh_cache.warnings) {
            self.ctl.notice(w);
        }
        list
    }

    /// One frame of UI, drawn into the root `ui` of the window (or of a test harness).
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        let ctx = &ctx;
        let dt = ctx.input(|i| i.stable_dt as f64).min(0.1);
        self.ctl.refresh_topology();
        self.ctl.pump_planner(dt);
        self.ctl.pump_segmentation();
        self.ctl.advance_playback(dt);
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
            self.ctl.doc.end_group();
        }
        if self.ctl.busy() {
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
            self.ctl.redo();
        }
        if ctx.input_mut(|i| i.consume_shortcut(&undo)) {
            self.ctl.undo();
        }
        if ctx.input_mut(|i| i.consume_shortcut(&save)) {
            self.ctl.save();
        }
        if ctx.input_mut(|i| i.consume_shortcut(&dup)) {
            self.ctl.duplicate_selected();
        }
        if ctx.input(|i| i.key_pressed(Key::Delete)) {
            self.ctl.delete_selected();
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

    /// The window's close button: asks first when there are unsaved changes.
    pub fn request_close(&mut self) {
        if self.ctl.doc.dirty() {
            self.confirm = Some(Confirm::Quit);
        } else {
            self.quit = true;
        }
    }

    fn request_open(&mut self, path: PathBuf) {
        self.pending_open = None;
        if self.ctl.doc.dirty() {
            self.open_path = path.display().to_string();
            self.confirm = Some(Confirm::Open);
        } else {
            self.pending_open = Some(path);
        }
    }

    fn open_now(&mut self, path: &std::path::Path) {
        match SceneDoc::open(path) {
            Ok(doc) => {
                let synchronous = self.ctl.synchronous;
                let texture = self.viewport_texture;
                *self = App::new(doc);
                self.ctl.synchronous = synchronous;
                self.viewport_texture = texture;
                self.ctl.notice(format!("opened {}", path.display()));
            }
            Err(e) => self.ctl.set_error(e),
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
