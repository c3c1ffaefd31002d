//! The left panel: the segmentation tools (add, duplicate, delete, group, snap, gizmo mode),
//! the scene tree (a part, or an obstacle by its mesh, is selected here), Auto-segment
//! (`segment_panel.rs`), and the selected part's fields and names.

use super::App;
use crate::scene::edit::PartRef;
use crate::viewer::gizmo::GizmoMode;

impl App {
    pub(super) fn scene_panel(&mut self, ui: &mut egui::Ui) {
        ui.heading("Segmentation");
        let names = self.ctl.doc.obstacle_names();
        ui.horizontal(|ui| {
            let current = match self.ctl.add_to {
                Some(i) if i < names.len() => names[i].clone(),
                _ => "a new obstacle".to_string(),
            };
            egui::ComboBox::new("add to", "new parts go here")
                .selected_text(current)
                .show_ui(ui, |ui| {
                    for (i, n) in names.iter().enumerate() {
                        ui.selectable_value(&mut self.ctl.add_to, Some(i), n);
                    }
                    ui.selectable_value(&mut self.ctl.add_to, None, "a new obstacle");
                });
        });
        ui.horizontal_wrapped(|ui| {
            for shape in ["box", "cylinder", "sphere"] {
                if ui.button(format!("Add {shape}")).clicked() {
                    self.add_part(shape);
                }
            }
        });
        let any = !self.ctl.selection.is_empty();
        ui.horizontal_wrapped(|ui| {
            if ui
                .add_enabled(any, egui::Button::new("Duplicate"))
                .clicked()
            {
                self.ctl.duplicate_selected();
            }
            if ui.add_enabled(any, egui::Button::new("Delete")).clicked() {
                self.ctl.delete_selected();
            }
            if ui.add_enabled(any, egui::Button::new("Group")).clicked() {
                self.ctl.group_selected();
            }
            if ui
                .add_enabled(self.ctl.selection.len() == 1, egui::Button::new("Snap"))
                .on_hover_text("move the part until it touches its nearest neighbour")
                .clicked()
            {
                self.ctl.snap_selected();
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
        let mut clicked_obstacle = None;
        for (oi, o) in self.ctl.doc.scene().obstacles.iter().enumerate() {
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
                    // the scan itself: selects the obstacle, for Auto-segment
                    if let Some(m) = &o.mesh {
                        let on = self.ctl.add_to == Some(oi) && self.ctl.selection.is_empty();
                        let name = m
                            .file_name()
                            .map(|f| f.to_string_lossy())
                            .unwrap_or_default();
                        if ui
                            .selectable_label(on, format!("mesh {name}"))
                            .on_hover_text("select the obstacle to auto-segment its mesh")
                            .clicked()
                        {
                            clicked_obstacle = Some(oi);
                        }
                    }
                    for &pi in &o.parts {
                        let p = &self.ctl.doc.scene().parts[pi];
                        let label = format!("{} ({})", p.name, p.primitive.kind());
                        let r = ui.selectable_label(self.ctl.selection.contains(&pi), label);
                        if r.clicked() {
                            clicked = Some((pi, ui.input(|i| i.modifiers.shift)));
                        }
                    }
                });
        }
        if let Some((pi, add)) = clicked {
            self.ctl.select(pi, add);
        }
        if let Some(oi) = clicked_obstacle {
            self.ctl.select_obstacle(oi);
        }
        self.segment_panel(ui);
        ui.separator();
        if let [one] = self.ctl.selection[..] {
            self.part_fields(ui, one);
        } else if self.ctl.selection.len() > 1 {
            ui.label(format!("{} parts selected", self.ctl.selection.len()));
        } else {
            ui.weak("click a part (here or in the view) to edit it");
        }
    }

    pub(super) fn part_fields(&mut self, ui: &mut egui::Ui, index: usize) {
        let Some(r) = self.ctl.doc.part_ref(index) else {
            return;
        };
        let Some(spec) = self.ctl.doc.part(r).cloned() else {
            return;
        };
        ui.strong(self.ctl.doc.label_of(r));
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
            self.ctl.set_part(index, "edit", s);
        }
    }

    /// Text fields for the part's and its obstacle's names, applied on Enter or when the
    /// field loses focus (a rename is one undo step).
    pub(super) fn name_fields(&mut self, ui: &mut egui::Ui, index: usize, r: PartRef) {
        let part_name = self
            .ctl
            .doc
            .part(r)
            .and_then(|p| p.name.clone())
            .unwrap_or_else(|| r.part.to_string());
        let obstacle_name = self.ctl.doc.obstacles()[r.obstacle].name.clone();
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
            self.ctl.rename_part(r, pn.trim());
            self.names = None;
        }
        if rename_obstacle {
            self.ctl.rename_obstacle(r.obstacle, on.trim());
            self.names = None;
        }
    }
}
