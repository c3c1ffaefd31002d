//! The robot pose panel: joint sliders, the pose's validity (with the colliding pair), and
//! setting the query's start or goal from it.

use super::controller::PoseTarget;
use super::App;
use egui::Color32;

impl App {
    pub(super) fn pose_panel(&mut self, ui: &mut egui::Ui) {
        egui::CollapsingHeader::new("Robot pose")
            .default_open(false)
            .show(ui, |ui| {
                ui.horizontal(|ui| {
                    if ui.button("Load start").clicked() {
                        self.ctl.pose = self.ctl.doc.scene().start.clone();
                        self.ctl.pose_target = PoseTarget::Start;
                    }
                    if ui.button("Load goal").clicked() {
                        self.ctl.pose = self.ctl.doc.scene().goal.clone();
                        self.ctl.pose_target = PoseTarget::Goal;
                    }
                });
                let names = self.ctl.doc.scene().robot.joint_names();
                let limits = self.ctl.doc.scene().robot.limits();
                for (k, (name, (lo, hi))) in names.iter().zip(limits).enumerate() {
                    // continuous joints have no finite limits: one turn either way
                    let tau = std::f64::consts::TAU;
                    let (lo, hi) = if lo.is_finite() && hi.is_finite() && lo < hi {
                        (lo, hi)
                    } else {
                        (-tau, tau)
                    };
                    if let Some(v) = self.ctl.pose.get_mut(k) {
                        ui.add(egui::Slider::new(v, lo..=hi).text(name));
                    }
                }
                let st = self.ctl.pose_status();
                if st.is_valid() {
                    ui.colored_label(Color32::from_rgb(110, 210, 120), "valid");
                } else {
                    ui.colored_label(Color32::from_rgb(240, 90, 90), st.to_string());
                }
                ui.horizontal(|ui| {
                    if ui.button("Set start from pose").clicked() {
                        self.ctl.set_query(Some(self.ctl.pose.clone()), None);
                    }
                    if ui.button("Set goal from pose").clicked() {
                        self.ctl.set_query(None, Some(self.ctl.pose.clone()));
                    }
                });
            });
    }
}
