//! The 3-D view's input: orbit, pan and zoom, click to pick a part, gizmo drags on the
//! selected part, and the loop under the pointer. The view's pixels come from the window,
//! which renders [`App::draw_list`] into `viewport_texture`.

use super::App;
use crate::viewer::gizmo::{self, GizmoDrag, GizmoMode};
use egui::Color32;

impl App {
    pub(super) fn viewport(&mut self, ui: &mut egui::Ui) {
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
        let handles = match self.ctl.selection[..] {
            [one] => self
                .ctl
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
            if let (Some(hs), Some(p), [one]) = (&handles, origin, &self.ctl.selection[..]) {
                if let Some(axis) = gizmo::hit(hs, local(p)) {
                    if let Some(r) = self.ctl.doc.part_ref(*one) {
                        if let Some(spec) = self.ctl.doc.part(r).cloned() {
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
                    self.ctl.set_part(g.part, label, spec);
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
            self.ctl.doc.end_group();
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
                    self.ctl.doc.scene(),
                    [o.x as f64, o.y as f64, o.z as f64],
                    [d.x as f64, d.y as f64, d.z as f64],
                );
                let add = ui.input(|i| i.modifiers.shift);
                match hit {
                    Some((i, _)) => self.ctl.select(i, add),
                    None if !add => self.ctl.selection.clear(),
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
    pub(super) fn loop_at(&self, p: glam::Vec2, w: f32, h: f32) -> Option<(usize, String)> {
        let mut best: Option<(f32, usize)> = None;
        for (i, l) in self.ctl.trace().loops.iter().enumerate() {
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
        let l = &self.ctl.trace().loops[i];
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
}
