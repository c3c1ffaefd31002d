//! The planner controls of the right panel: planner and seed, Plan / Step / Run / Pause /
//! Reset, the speed, what the run has shown so far, its event log and the trajectory player.

use super::App;
use crate::planning::PlannerKind;
use egui::RichText;

impl App {
    pub(super) fn planner_panel(&mut self, ui: &mut egui::Ui) {
        egui::CollapsingHeader::new("Planner")
            .default_open(true)
            .show(ui, |ui| {
                ui.horizontal(|ui| {
                    egui::ComboBox::new("planner kind", "planner")
                        .selected_text(self.ctl.planner.name())
                        .show_ui(ui, |ui| {
                            for k in PlannerKind::ALL {
                                ui.selectable_value(&mut self.ctl.planner, k, k.name());
                            }
                        });
                    let l = ui.label("seed");
                    ui.add(egui::DragValue::new(&mut self.ctl.seed))
                        .labelled_by(l.id);
                });
                ui.horizontal(|ui| {
                    if ui.button("Plan").clicked() {
                        self.ctl.plan();
                    }
                    if ui.button("Step").clicked() {
                        self.ctl.step();
                    }
                    if ui.button("Run").clicked() {
                        self.ctl.run();
                    }
                    if ui.button("Pause").clicked() {
                        self.ctl.pause();
                    }
                    if ui.button("Reset").clicked() {
                        self.ctl.reset_plan();
                    }
                });
                ui.add(
                    egui::Slider::new(&mut self.ctl.speed, 1.0..=1000.0)
                        .logarithmic(true)
                        .text("events/s (max: no pause)"),
                );
                let Some(p) = &self.ctl.plan else {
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
                let rate = p.rate;
                if let Some(n) = n {
                    ui.horizontal(|ui| {
                        let label = if self.ctl.playing { "Stop" } else { "Play" };
                        if ui.button(label).clicked() {
                            self.ctl.playing = !self.ctl.playing;
                            if self.ctl.scrub >= (n - 1) as f64 {
                                self.ctl.scrub = 0.0;
                            }
                        }
                        let top = (n.max(2) - 1) as f64;
                        let slider = egui::Slider::new(&mut self.ctl.scrub, 0.0..=top);
                        ui.add(match rate {
                            // a timed motion: the slider reads in seconds
                            Some(hz) => slider
                                .custom_formatter(move |v, _| format!("{:.2}", v / hz))
                                .custom_parser(move |s| {
                                    s.trim().parse::<f64>().ok().map(|t| t * hz)
                                })
                                .text("s"),
                            None => slider.text("waypoint"),
                        });
                    });
                }
            });
    }
}
