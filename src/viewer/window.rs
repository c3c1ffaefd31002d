//! The winit window: hosts egui (egui-winit for input, egui-wgpu for drawing) and shows the
//! 3-D renderer's image in the app's central panel. Everything the user does goes through
//! [`App::ui`]; this file only moves input, frames and textures around.

use super::app::App;
use super::render::Renderer;
use std::sync::Arc;
use std::time::{Duration, Instant};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::{Window, WindowId};

struct Gfx {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    renderer: Renderer,
    egui_state: egui_winit::State,
    egui_renderer: egui_wgpu::Renderer,
    texture: Option<egui::TextureId>,
}

struct Handler {
    /// `TAPOM_VIEW_EXIT_AFTER` frames, then quit: lets tests and CI open a real window
    /// (under Xvfb) and check that it draws, without a person closing it.
    exit_after: Option<u64>,
    /// `TAPOM_VIEW_SCREENSHOT`: with `TAPOM_VIEW_EXIT_AFTER`, the last frame drawn into the
    /// window is also read back and written to this PNG. That is the app's own picture of
    /// itself, so tests can compare it with `screenshots/app-window.png`.
    screenshot: Option<std::path::PathBuf>,
    frames: u64,
    app: App,
    ctx: egui::Context,
    gfx: Option<Gfx>,
    error: Option<String>,
    next_repaint: Option<Instant>,
}

/// Opens the window on `app` and runs until the user quits.
pub fn run(mut app: App) -> Result<(), String> {
    #[cfg(unix)]
    if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
        return Err(
            "no display (neither DISPLAY nor WAYLAND_DISPLAY is set): use `tapom render \
                    SCENE --out FILE.png` for images without a window, or run the app under \
                    a virtual display: xvfb-run -a tapom view SCENE"
                .into(),
        );
    }
    let event_loop = EventLoop::new().map_err(|e| {
        format!(
            "cannot open the window system ({e}); without a display use `tapom render` or xvfb-run"
        )
    })?;
    let exit_after = std::env::var("TAPOM_VIEW_EXIT_AFTER")
        .ok()
        .and_then(|v| v.parse().ok());
    let screenshot = std::env::var_os("TAPOM_VIEW_SCREENSHOT")
        .filter(|_| exit_after.is_some())
        .map(std::path::PathBuf::from);
    if screenshot.is_some() {
        // every frame waits for the topology of the current revision, so the frame taken
        // shows the finished analysis however fast the machine is
        app.ctl.synchronous = true;
    }
    let mut h = Handler {
        exit_after,
        screenshot,
        frames: 0,
        app,
        ctx: egui::Context::default(),
        gfx: None,
        error: None,
        next_repaint: None,
    };
    event_loop
        .run_app(&mut h)
        .map_err(|e| format!("window event loop: {e}"))?;
    match h.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

impl Handler {
    fn init(&mut self, el: &ActiveEventLoop) -> Result<Gfx, String> {
        let attrs = Window::default_attributes()
            .with_title(format!("tapom — {}", self.app.ctl.doc.path().display()))
            .with_inner_size(winit::dpi::LogicalSize::new(1400.0, 860.0));
        let window = Arc::new(
            el.create_window(attrs)
                .map_err(|e| format!("cannot create a window: {e}"))?,
        );
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(
                Box::new(el.owned_display_handle()),
            ));
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| format!("cannot draw into the window: {e}"))?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::default(),
            force_fallback_adapter: false,
            compatible_surface: Some(&surface),
            ..Default::default()
        }))
        .map_err(|e| {
            format!(
                "no graphics adapter for the window ({e}); without a GPU install \
                 mesa-vulkan-drivers or set WGPU_BACKEND=gl"
            )
        })?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("tapom window"),
            ..Default::default()
        }))
        .map_err(|e| format!("cannot open the graphics device: {e}"))?;
        let size = window.inner_size();
        let mut config = surface
            .get_default_config(&adapter, size.width.max(1), size.height.max(1))
            .ok_or("the window surface is not supported by the adapter")?;
        // egui-wgpu draws into a linear or sRGB target alike; prefer sRGB where offered
        let caps = surface.get_capabilities(&adapter);
        if let Some(f) = caps.formats.iter().find(|f| f.is_srgb()) {
            config.format = *f;
        }
        if self.screenshot.is_some() {
            if !caps.usages.contains(wgpu::TextureUsages::COPY_SRC) {
                return Err(
                    "TAPOM_VIEW_SCREENSHOT: this window's frames cannot be read back".into(),
                );
            }
            config.usage |= wgpu::TextureUsages::COPY_SRC;
        }
        surface.configure(&device, &config);
        let egui_state = egui_winit::State::new(
            self.ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(device.limits().max_texture_dimension_2d as usize),
        );
        let egui_renderer = egui_wgpu::Renderer::new(
            &device,
            config.format,
            egui_wgpu::RendererOptions::default(),
        );
        Ok(Gfx {
            window,
            surface,
            config,
            renderer: Renderer::new(device, queue),
            egui_state,
            egui_renderer,
            texture: None,
        })
    }

    fn frame(&mut self) {
        let Some(g) = &mut self.gfx else { return };
        let raw = g.egui_state.take_egui_input(&g.window);
        let app = &mut self.app;
        app.viewport_texture = g.texture;
        let mut out = self.ctx.run_ui(raw, |ui| app.ui(ui));
        g.egui_state
            .handle_platform_output(&g.window, out.platform_output);

        // the 3-D view at the size the central panel has now
        let list = app.draw_list();
        g.renderer
            .render(&list, &app.camera, app.viewport_px, &app.mesh_cache);
        let device = g.renderer.device.clone();
        let queue = g.renderer.queue.clone();
        if let Some(view) = g.renderer.view() {
            match g.texture {
                Some(id) => g.egui_renderer.update_egui_texture_from_wgpu_texture(
                    &device,
                    view,
                    wgpu::FilterMode::Linear,
                    id,
                ),
                None => {
                    g.texture = Some(g.egui_renderer.register_native_texture(
                        &device,
                        view,
                        wgpu::FilterMode::Linear,
                    ))
                }
            }
        }

        let prims = self
            .ctx
            .tessellate(std::mem::take(&mut out.shapes), out.pixels_per_point);
        // egui's texture changes are applied on every path (a skipped frame included) and the
        // delta cleared, as egui requires
        let mut textures = std::mem::take(&mut out.textures_delta);
        for (id, deltas) in &textures.set {
            for delta in deltas {
                g.egui_renderer.update_texture(&device, &queue, *id, delta);
            }
        }
        let finish = |g: &mut Gfx, textures: &mut egui::TexturesDelta| {
            for id in &textures.free {
                g.egui_renderer.free_texture(id);
            }
            textures.clear();
        };
        let frame = match g.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            other => {
                if matches!(
                    other,
                    wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost
                ) {
                    g.surface.configure(&device, &g.config);
                }
                finish(g, &mut textures);
                g.window.request_redraw();
                return;
            }
        };
        let view = frame
            .texture
            .create_view(&wgpu::TextureViewDescriptor::default());
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [g.config.width, g.config.height],
            pixels_per_point: out.pixels_per_point,
        };
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("egui"),
        });
        let cmds = g
            .egui_renderer
            .update_buffers(&device, &queue, &mut encoder, &prims, &screen);
        {
            let mut pass = encoder
                .begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("egui"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: None,
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                })
                .forget_lifetime();
            g.egui_renderer.render(&mut pass, &prims, &screen);
        }
        queue.submit(cmds.into_iter().chain([encoder.finish()]));
        if let Some(path) = &self.screenshot {
            if self.exit_after == Some(self.frames + 1) {
                let saved =
                    super::render::read_texture(&device, &queue, &frame.texture).and_then(|img| {
                        // a window has no transparency: RGB, as a screen grab would be
                        image::DynamicImage::ImageRgba8(img)
                            .to_rgb8()
                            .save(path)
                            .map_err(|e| e.to_string())
                    });
                match saved {
                    Ok(()) => eprintln!("wrote the last frame to {}", path.display()),
                    Err(e) => {
                        self.error = Some(format!("TAPOM_VIEW_SCREENSHOT {}: {e}", path.display()))
                    }
                }
            }
        }
        g.window.pre_present_notify();
        queue.present(frame);
        finish(g, &mut textures);
        self.frames += 1;
        if self.exit_after.is_some_and(|n| self.frames >= n) {
            self.app.quit = true;
            eprintln!(
                "drew {} frames, quitting (TAPOM_VIEW_EXIT_AFTER)",
                self.frames
            );
        }
        if self.exit_after.is_some() {
            g.window.request_redraw();
        }
        let delay = out
            .viewport_output
            .get(&egui::ViewportId::ROOT)
            .map(|v| v.repaint_delay)
            .unwrap_or(Duration::MAX);
        self.next_repaint = if delay.is_zero() {
            g.window.request_redraw();
            None
        } else if delay < Duration::from_secs(3600) {
            Some(Instant::now() + delay)
        } else {
            None
        };
    }
}

impl ApplicationHandler for Handler {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.gfx.is_some() {
            return;
        }
        match self.init(el) {
            Ok(g) => {
                g.window.request_redraw();
                self.gfx = Some(g);
            }
            Err(e) => {
                self.error = Some(e);
                el.exit();
            }
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(g) = &mut self.gfx else { return };
        let response = g.egui_state.on_window_event(&g.window, &event);
        match event {
            WindowEvent::CloseRequested => {
                // unsaved changes: the app asks first; the dialog sets `quit`
                self.app.request_close();
                g.window.request_redraw();
            }
            WindowEvent::Resized(size) => {
                g.config.width = size.width.max(1);
                g.config.height = size.height.max(1);
                g.surface.configure(&g.renderer.device, &g.config);
                g.window.request_redraw();
            }
            WindowEvent::RedrawRequested => self.frame(),
            _ => {}
        }
        if response.repaint {
            if let Some(g) = &self.gfx {
                g.window.request_redraw();
            }
        }
        if self.app.quit {
            el.exit();
        }
    }

    fn about_to_wait(&mut self, el: &ActiveEventLoop) {
        if self.app.quit {
            el.exit();
            return;
        }
        if let (Some(t), Some(g)) = (self.next_repaint, &self.gfx) {
            if Instant::now() >= t {
                self.next_repaint = None;
                g.window.request_redraw();
            } else {
                el.set_control_flow(winit::event_loop::ControlFlow::WaitUntil(t));
            }
        }
    }
}
