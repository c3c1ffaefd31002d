//! Auto-segment, in the left panel under the scene tree: for the selected obstacle's mesh,
//! the segmentation's parameters and the button that runs it in the background
//! (`segment_job.rs`); its stages as they finish; then the proposed parts (drawn
//! translucent in the 3-D view), each with its shape, size and fit error, to accept, reject
//! or edit one at a time or all at once. Each of those is one undo step of the document
//! ([`crate::scene::edit::SceneDoc::propose`] and the methods after it).

use super::App;
use crate::scene::file::PartSpec;

/// What a click in the proposal list asks for, applied after the list is drawn.
enum Action {
    Accept(usize),
    Reject(usize),
    Edit(usize),
    AcceptAll,
    RejectAll,
}

/// A part's size as the list shows it, in metres.
fn size_text(p: &PartSpec) -> String {
    match (p.size, p.radius, p.length) {
        (Some(s), _, _) => format!("{:.3} x {:.3} x {:.3} m", s[0], s[1], s[2]),
        (None, Some(r), Some(l)) => format!("r {r:.3}, length {l:.3} m"),
        (None, Some(r), None) => format!("r {r:.3} m"),
        _ => "-".into(),
    }
}

impl App {
    /// Shown when the selected obstacle has a mesh, while a segmentation runs, and while
    /// proposals are pending; otherwise it takes no room at all.
    pub(super) fn segment_panel(&mut self, ui: &mut egui::Ui) {
        let target = self.ctl.segment_target();
        if target.is_none() && self.ctl.doc.proposals().is_empty() && !self.ctl.segmenting() {
            self.proposal_hover = None;
            return;
        }
        ui.separator();
        let title = match target {
            Some(i) => format!("Auto-segment {}", self.ctl.doc.obstacles()[i].name),
            None => "Auto-segment".to_string(),
        };
        egui::CollapsingHeader::new(title)
            .id_salt("auto-segment")
            .default_open(true)
            .show(ui, |ui| {
                if let Some(i) = target {
                    self.segment_controls(ui, i);
                }
                self.segment_progress(ui);
                self.proposal_list(ui);
            });
    }

    /// The parameters and the Auto-segment button.
    fn segment_controls(&mut self, ui: &mut egui::Ui, obstacle: usize) {
        let p = &mut self.ctl.segment_params;
        egui::Grid::new("segment params")
            .num_columns(2)
            .show(ui, |ui| {
                let l = ui
                    .label("tolerance mm")
                    .on_hover_text("the RMS distance a part may keep from the scan");
                let mut mm = p.tolerance * 1e3;
                let r = ui
                    .add(
                        egui::DragValue::new(&mut mm)
                            .speed(0.1)
                            .range(0.1..=100.0)
                            .max_decimals(2),
                    )
                    .labelled_by(l.id);
                if r.changed() {
                    p.tolerance = mm * 1e-3;
                }
                ui.end_row();
                let l = ui.label("method").on_hover_text(
                    "boxes: the solid covered by the largest boxes (members); vhacd: convex pieces",
                );
                egui::ComboBox::from_id_salt("segment_method")
                    .selected_text(p.method.name())
                    .show_ui(ui, |ui| {
                        for m in crate::segment::Method::ALL {
                            ui.selectable_value(&mut p.method, m, m.name());
                        }
                    })
                    .response
                    .labelled_by(l.id);
                ui.end_row();
                let l = ui
                    .label("max pieces")
                    .on_hover_text("the most pieces the mesh is cut into before merging");
                ui.add(egui::DragValue::new(&mut p.max_pieces).range(1..=512))
                    .labelled_by(l.id);
                ui.end_row();
                let l = ui
                    .label("resolution")
                    .on_hover_text("voxels along the mesh's longest side when cutting it");
                ui.add(egui::DragValue::new(&mut p.resolution).range(8..=512))
                    .labelled_by(l.id);
                ui.end_row();
            });
        let running = self.ctl.segmenting();
        if ui
            .add_enabled(!running, egui::Button::new("Auto-segment"))
            .on_hover_text("propose boxes, cylinders and spheres that cover the mesh")
            .clicked()
        {
            self.ctl.auto_segment(obstacle);
        }
    }

    /// The running (or last) segmentation's stages: each finished one with its time, the
    /// running one with a spinner.
    fn segment_progress(&mut self, ui: &mut egui::Ui) {
        let Some((name, progress)) = &self.ctl.segment_progress else {
            return;
        };
        let running = self.ctl.segmenting();
        ui.horizontal_wrapped(|ui| {
            if running {
                ui.spinner();
                ui.label(format!("segmenting {name}:"));
            } else {
                ui.label(format!("{name}:"));
            }
            for (stage, seconds) in &progress.finished {
                ui.weak(format!("{stage} {seconds:.2} s"));
            }
            if let Some(stage) = &progress.running {
                ui.label(format!("{stage}..."));
            }
        });
        for m in &progress.messages {
            ui.weak(m);
        }
    }

    /// The pending proposals with their fit errors and what can be done with them.
    fn proposal_list(&mut self, ui: &mut egui::Ui) {
        let proposals = self.ctl.doc.proposals().to_vec();
        self.proposal_hover = None;
        if proposals.is_empty() {
            return;
        }
        let mut action = None;
        ui.horizontal(|ui| {
            ui.strong(format!("{} proposed parts", proposals.len()));
            if ui.button("Accept all").clicked() {
                action = Some(Action::AcceptAll);
            }
            if ui.button("Reject all").clicked() {
                action = Some(Action::RejectAll);
            }
        });
        for (i, p) in proposals.iter().enumerate() {
            let row = ui.vertical(|ui| {
                ui.horizontal_wrapped(|ui| {
                    ui.label(format!("{}/{}", p.obstacle, p.name()));
                    ui.label(&p.spec.shape);
                    ui.weak(size_text(&p.spec));
                });
                ui.horizontal_wrapped(|ui| {
                    ui.label(format!("rms {:.1} mm", p.rms * 1e3))
                        .on_hover_text("root mean square distance of the scan from the part");
                    ui.label(format!("90 % within {:.1} mm", p.q90 * 1e3))
                        .on_hover_text("90 % of the scan's samples on the part are this close to it");
                    ui.label(format!("max {:.1} mm", p.max * 1e3)).on_hover_text(
                        "the largest distance of the scan from the part (a sample facing into it counts 5 cm)",
                    );
                    if ui.small_button("Accept").clicked() {
                        action = Some(Action::Accept(i));
                    }
                    if ui.small_button("Reject").clicked() {
                        action = Some(Action::Reject(i));
                    }
                    if ui
                        .small_button("Edit part")
                        .on_hover_text("accept it and select it, to move, turn or resize it")
                        .clicked()
                    {
                        action = Some(Action::Edit(i));
                    }
                });
            });
            if row.response.contains_pointer() {
                self.proposal_hover = Some(i);
            }
        }
        if action.is_some() {
            self.proposal_hover = None;
        }
        match action {
            Some(Action::Accept(i)) => {
                self.ctl.accept_proposal(i);
            }
            Some(Action::Reject(i)) => self.ctl.reject_proposal(i),
            Some(Action::Edit(i)) => self.ctl.edit_proposal(i),
            Some(Action::AcceptAll) => self.ctl.accept_all_proposals(),
            Some(Action::RejectAll) => self.ctl.reject_all_proposals(),
            None => {}
        }
    }
}
