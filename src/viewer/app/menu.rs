//! The bars around the panels and the dialog over them: the menu bar (File, Edit, the
//! title, Undo / Redo / Save), the status line and the unsaved-changes dialog.

use super::{bundled_dir, App, Confirm};
use egui::{Color32, RichText};
use std::path::PathBuf;

impl App {
    pub(super) fn menu(&mut self, ui: &mut egui::Ui) {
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
                        self.ctl.save();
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
                    self.ctl.doc.scene().name,
                    if self.ctl.doc.dirty() {
                        " (unsaved)"
                    } else {
                        ""
                    }
                );
                ui.label(RichText::new(title).strong());
                ui.separator();
                self.undo_redo_buttons(ui, false);
                if ui.button("Save").clicked() {
                    self.ctl.save();
                }
            });
        });
    }

    /// Undo and Redo buttons. `named` puts the edit into the label (the Edit menu); otherwise
    /// it is the tooltip (the tool bar). True when one was clicked.
    pub(super) fn undo_redo_buttons(&mut self, ui: &mut egui::Ui, named: bool) -> bool {
        let mut clicked = false;
        for redo in [false, true] {
            let verb = if redo { "Redo" } else { "Undo" };
            let label = if redo {
                self.ctl.doc.redo_label()
            } else {
                self.ctl.doc.undo_label()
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
                    self.ctl.redo();
                } else {
                    self.ctl.undo();
                }
                clicked = true;
            }
        }
        clicked
    }

    pub(super) fn status_line(&mut self, ui: &mut egui::Ui) {
        egui::Panel::bottom("status").show(ui, |ui| {
            ui.horizontal(|ui| {
                let t = self.ctl.trace();
                ui.label(format!(
                    "{} parts, {} channels, {} paths",
                    self.ctl.doc.scene().parts.len(),
                    t.channels.len(),
                    t.paths.len()
                ));
                if self.ctl.topology_pending() {
                    ui.spinner();
                    ui.label("recomputing topology");
                }
                ui.separator();
                match &self.ctl.status {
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

    pub(super) fn confirm_dialog(&mut self, ctx: &egui::Context) {
        let Some(kind) = self.confirm else { return };
        let mut close = false;
        egui::Window::new("Unsaved changes")
            .collapsible(false)
            .resizable(false)
            .anchor(egui::Align2::CENTER_CENTER, egui::vec2(0.0, 0.0))
            .show(ctx, |ui| {
                ui.label(format!(
                    "{} has unsaved changes.",
                    self.ctl.doc.path().display()
                ));
                ui.horizontal(|ui| {
                    let go = |app: &mut App| match kind {
                        Confirm::Quit => app.quit = true,
                        Confirm::Open => {
                            app.pending_open = Some(PathBuf::from(app.open_path.clone()))
                        }
                    };
                    if ui.button("Save").clicked() {
                        self.ctl.save();
                        if !self.ctl.doc.dirty() {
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
