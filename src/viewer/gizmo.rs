//! Our own move / rotate / resize handles (no gizmo crate supports egui 0.37): three axis
//! handles drawn over the 3-D view at the selected part. Dragging a handle moves the part
//! along that axis, turns it about that axis, or resizes it along it (the part's own axes).
//! Pure screen-space geometry, so it is tested without a window.

use crate::draw::Camera;
use crate::math::Pose;
use crate::scene::file::PartSpec;
use egui::{Color32, Stroke};
use glam::{Vec2, Vec3};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GizmoMode {
    Move,
    Rotate,
    Scale,
}

/// A drag in progress: which part and handle, the part as it was, how far the pointer went.
#[derive(Clone, Debug)]
pub struct GizmoDrag {
    pub part: usize,
    pub axis: usize,
    pub start: PartSpec,
    /// Where the button went down (screen points).
    pub origin: egui::Pos2,
    /// The handles when the drag began: pixels map to metres with these, so the part follows
    /// the pointer even as perspective changes the handles' length on screen.
    pub handles: Handles,
    pub moved: egui::Vec2,
}

/// Handle geometry in view pixels (origin top left of the view).
#[derive(Clone, Debug)]
pub struct Handles {
    pub centre: Vec2,
    pub ends: [Vec2; 3],
    pub axes: [Vec3; 3],
    /// World length of a handle (metres).
    pub length: f32,
}

const COLORS: [Color32; 3] = [
    Color32::from_rgb(235, 70, 70),
    Color32::from_rgb(90, 210, 90),
    Color32::from_rgb(80, 130, 245),
];

/// The handles of a part at `pose`: world axes to move and rotate, the part's axes to resize.
pub fn handles(camera: &Camera, pose: &Pose, mode: GizmoMode, w: f32, h: f32) -> Handles {
    let t = pose.translation.vector;
    let c = Vec3::new(t.x as f32, t.y as f32, t.z as f32);
    let axes = match mode {
        GizmoMode::Move | GizmoMode::Rotate => [Vec3::X, Vec3::Y, Vec3::Z],
        GizmoMode::Scale => {
            let r = pose.rotation.to_rotation_matrix();
            let m = r.matrix();
            [0, 1, 2].map(|k| Vec3::new(m[(0, k)] as f32, m[(1, k)] as f32, m[(2, k)] as f32))
        }
    };
    let length = camera.distance * 0.12;
    let centre = camera.project(c, w, h).unwrap_or(Vec2::new(-1e4, -1e4));
    let ends = axes.map(|a| {
        camera
            .project(c + a * length, w, h)
            .unwrap_or(Vec2::new(-1e4, -1e4))
    });
    Handles {
        centre,
        ends,
        axes,
        length,
    }
}

pub fn paint(painter: &egui::Painter, offset: egui::Vec2, hs: &Handles, mode: GizmoMode) {
    let p = |v: Vec2| egui::pos2(v.x, v.y) + offset;
    for (end, color) in hs.ends.iter().zip(COLORS) {
        painter.line_segment([p(hs.centre), p(*end)], Stroke::new(3.0, color));
        match mode {
            GizmoMode::Move => {
                painter.circle_filled(p(*end), 6.0, color);
            }
            GizmoMode::Rotate => {
                painter.circle_stroke(p(*end), 7.0, Stroke::new(2.5, color));
            }
            GizmoMode::Scale => {
                painter.rect_filled(
                    egui::Rect::from_center_size(p(*end), egui::vec2(11.0, 11.0)),
                    0.0,
                    color,
                );
            }
        }
    }
    painter.circle_filled(p(hs.centre), 3.0, Color32::WHITE);
}

/// The handle under the pointer (its end knob, or near its shaft).
pub fn hit(hs: &Handles, at: egui::Pos2) -> Option<usize> {
    let p = Vec2::new(at.x, at.y);
    let mut best: Option<(f32, usize)> = None;
    for k in 0..3 {
        let (a, b) = (hs.centre, hs.ends[k]);
        let ab = b - a;
        let t = ((p - a).dot(ab) / ab.length_squared().max(1e-9)).clamp(0.0, 1.0);
        let d = (a + ab * t - p).length();
        let knob = (b - p).length();
        let score = if knob < 10.0 { knob - 100.0 } else { d };
        if (knob < 10.0 || (d < 6.0 && t > 0.25)) && best.is_none_or(|(s, _)| score < s) {
            best = Some((score, k));
        }
    }
    best.map(|(_, k)| k)
}

/// The part after a drag of `drag.moved` pixels on its handle.
pub fn apply(drag: &GizmoDrag, mode: GizmoMode) -> PartSpec {
    let hs = &drag.handles;
    let k = drag.axis;
    let mut s = drag.start.clone();
    let screen = hs.ends[k] - hs.centre;
    let len = screen.length();
    if len < 1.0 {
        return s;
    }
    let unit = screen / len;
    let moved = Vec2::new(drag.moved.x, drag.moved.y);
    let metres = (moved.dot(unit) / len * hs.length) as f64;
    match mode {
        GizmoMode::Move => {
            let a = hs.axes[k];
            s.xyz[0] += a.x as f64 * metres;
            s.xyz[1] += a.y as f64 * metres;
            s.xyz[2] += a.z as f64 * metres;
        }
        GizmoMode::Scale => {
            let min = 1e-3;
            match s.shape.as_str() {
                "box" => {
                    if let Some(size) = &mut s.size {
                        size[k] = (size[k] + metres).max(min);
                    }
                }
                "cylinder" if k == 2 => {
                    if let Some(l) = &mut s.length {
                        *l = (*l + metres).max(min);
                    }
                }
                _ => {
                    if let Some(r) = &mut s.radius {
                        *r = (*r + metres * 0.5).max(min * 0.5);
                    }
                }
            }
        }
        GizmoMode::Rotate => {
            let perp = Vec2::new(-unit.y, unit.x);
            let angle = (moved.dot(perp) * 0.01) as f64;
            let a = hs.axes[k];
            let axis = nalgebra::Unit::new_normalize(nalgebra::Vector3::new(
                a.x as f64, a.y as f64, a.z as f64,
            ));
            let turn = nalgebra::UnitQuaternion::from_axis_angle(&axis, angle);
            let (r, p, y) = (turn * crate::math::rpy(s.rpy)).euler_angles();
            s.rpy = [r, p, y];
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn part() -> PartSpec {
        crate::scene::edit::new_part("box", "b".into(), [0.5, 0.0, 0.5]).unwrap()
    }

    fn setup(mode: GizmoMode) -> (Handles, GizmoDrag) {
        let cam = Camera::default();
        let pose = crate::math::pose([0.5, 0.0, 0.5], [0.0; 3]);
        let hs = handles(&cam, &pose, mode, 800.0, 600.0);
        let drag = GizmoDrag {
            part: 0,
            axis: 2,
            start: part(),
            origin: egui::Pos2::ZERO,
            handles: hs.clone(),
            moved: egui::Vec2::ZERO,
        };
        (hs, drag)
    }

    #[test]
    fn dragging_the_z_handle_by_its_length_moves_one_handle_length() {
        let (hs, mut drag) = setup(GizmoMode::Move);
        let screen = hs.ends[2] - hs.centre;
        drag.moved = egui::vec2(screen.x, screen.y);
        let s = apply(&drag, GizmoMode::Move);
        assert!(
            (s.xyz[2] - (0.5 + hs.length as f64)).abs() < 1e-5,
            "{:?}",
            s.xyz
        );
        assert!((s.xyz[0] - 0.5).abs() < 1e-9 && s.xyz[1].abs() < 1e-9);
        // the knob is hit, the empty middle of the view is not
        let end = egui::pos2(hs.ends[2].x, hs.ends[2].y);
        assert_eq!(hit(&hs, end), Some(2));
        assert_eq!(hit(&hs, egui::pos2(5.0, 5.0)), None);
    }

    #[test]
    fn scale_and_rotate() {
        let (hs, mut drag) = setup(GizmoMode::Scale);
        let screen = hs.ends[2] - hs.centre;
        drag.moved = egui::vec2(-screen.x * 10.0, -screen.y * 10.0);
        let s = apply(&drag, GizmoMode::Scale);
        // shrinking a lot stops at 1 mm instead of a zero or negative size
        assert_eq!(s.size.unwrap()[2], 1e-3);
        let (hs, mut drag) = setup(GizmoMode::Rotate);
        let screen = hs.ends[2] - hs.centre;
        let perp = egui::vec2(-screen.y, screen.x) / screen.length();
        drag.moved = perp * 100.0;
        let s = apply(&drag, GizmoMode::Rotate);
        assert!((s.rpy[2] - 1.0).abs() < 1e-6, "{:?}", s.rpy);
        assert!(s.rpy[0].abs() < 1e-9 && s.rpy[1].abs() < 1e-9);
    }
}
