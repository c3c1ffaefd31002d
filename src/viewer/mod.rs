//! The desktop app (`tapom view`) and offscreen screenshots (`tapom render`): winit window,
//! wgpu renderer, egui UI. Built only with the `viewer` feature; the core never imports it.
//!
//! - [`app`]: the UI state and panels (tested with egui_kittest, no window needed)
//! - [`gizmo`]: our move / rotate / resize handles
//! - [`render`]: the wgpu renderer of [`crate::draw::DrawList`]s, offscreen
//! - [`window`]: the winit event loop that hosts egui and the renderer

pub mod app;
pub mod gizmo;
pub mod render;
pub mod window;

use crate::draw::{Camera, DrawList, Highlight, Layers, MeshCache, Paint, View, ROBOT_COLOR};
use crate::planning::{PlanOptions, PlannerKind};
use crate::trace::Trace;
use crate::Scene;

/// What `tapom render` draws.
#[derive(Clone, Debug)]
pub struct RenderSpec {
    pub layers: Layers,
    pub size: (u32, u32),
    /// `None`: frame the scene.
    pub camera: Option<Camera>,
    /// Plan with TAPOM (this seed) to show keyframes, trees and the trajectory.
    pub seed: u64,
    /// Where along the trajectory the robot is drawn (0 = start, 1 = goal).
    pub at: f64,
}

/// Whether the layers need a planner run (keyframes, trees, trajectory) or only the topology.
pub fn needs_plan(l: &Layers) -> bool {
    l.keyframes || l.trees || l.trajectory
}

/// The draw list of a scene as `tapom render` shows it, with the planner's trace when the
/// layers ask for it. Returns the list and a note for the user (e.g. "no path found").
pub fn scene_draw_list(
    scene: &Scene,
    spec: &RenderSpec,
    cache: &mut MeshCache,
) -> (DrawList, Option<String>) {
    let checker = scene.checker();
    let mut trace = Trace::default();
    let mut note = None;
    let mut trajectory = None;
    if needs_plan(&spec.layers) {
        let opts = PlanOptions {
            planner: PlannerKind::Tapom,
            seed: spec.seed,
            motion: crate::collision::MotionCheck::CERTIFIED,
            smooth: true,
            recheck: crate::planning::Recheck::Certified,
            cancel: None,
        };
        match scene.validate_query(&checker) {
            Ok(()) => {
                // the same seed draws the same picture on any machine, and the picture shows
                // TAPOM's stages (as a stepped run in the app does)
                let params = scene.params.clone().for_watching();
                let report = crate::planning::plan(scene, &checker, &params, &opts, &mut trace);
                if !report.success {
                    note = Some(format!(
                        "the planner found no path (stage {}); drawing what it reached",
                        report.stage.as_deref().unwrap_or("?")
                    ));
                }
                trajectory = crate::draw::drawn_trajectory(&report).map(|d| d.0);
            }
            Err(e) => note = Some(format!("not planning: {e}")),
        }
    } else {
        crate::topology::analyze(scene, &checker, &scene.params, 0, &mut trace);
    }
    let at = |points: &Vec<Vec<f64>>| spec.at.clamp(0.0, 1.0) * (points.len().max(1) - 1) as f64;
    let list = DrawList::compose(
        &View {
            scene,
            trace: &trace,
            layers: &spec.layers,
            highlight: &Highlight::default(),
            trajectory: trajectory.as_ref().map(|p| (p.as_slice(), at(p))),
            pose: &scene.start,
            pose_paint: Paint::Look { base: ROBOT_COLOR },
            proposals: &[],
        },
        cache,
    );
    (list, note)
}

/// Renders a scene offscreen; the image and a note for the user.
pub fn render_scene(
    scene: &Scene,
    spec: &RenderSpec,
) -> Result<(image::RgbaImage, Option<String>), String> {
    let mut cache = MeshCache::default();
    let (list, mut note) = scene_draw_list(scene, spec, &mut cache);
    // what could not be drawn as asked (a visual mesh missing) goes with the note
    let lines: Vec<String> = note.into_iter().chain(cache.warnings.drain(..)).collect();
    note = (!lines.is_empty()).then(|| lines.join("\n"));
    let camera = spec.camera.unwrap_or_else(|| app::framing(scene));
    let (device, queue, _) = render::offscreen_device()?;
    let mut r = render::Renderer::new(device, queue);
    r.render(&list, &camera, spec.size, &cache);
    Ok((r.read_image()?, note))
}
