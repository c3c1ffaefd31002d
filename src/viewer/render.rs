//! The wgpu renderer: turns a [`DrawList`] and a [`Camera`] into an image in an offscreen
//! texture. The window shows that texture inside egui; `tapom render` reads it back into a
//! PNG. One renderer for both, so a screenshot is what the app shows.

use crate::draw::{normal_matrix, Camera, DrawList, MeshCache, Shape};
use glam::Vec3;
use wgpu::util::DeviceExt;

/// MSAA samples of the 3-D view.
pub const SAMPLES: u32 = 4;
/// The colour format of the rendered image (what egui samples and PNGs store).
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct FrameUniform {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    viewport: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct MeshVertex {
    position: [f32; 3],
    normal: [f32; 3],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct InstanceRaw {
    model: [[f32; 4]; 4],
    normal: [[f32; 3]; 3],
    color: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct LineRaw {
    a: [f32; 3],
    b: [f32; 3],
    color: [f32; 4],
    width: f32,
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct PolyVertex {
    position: [f32; 3],
    color: [f32; 4],
}

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

struct Target {
    size: (u32, u32),
    msaa: wgpu::TextureView,
    depth: wgpu::TextureView,
    resolve: wgpu::Texture,
    view: wgpu::TextureView,
}

pub struct Renderer {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    mesh_opaque: wgpu::RenderPipeline,
    mesh_transparent: wgpu::RenderPipeline,
    lines: wgpu::RenderPipeline,
    polygons: wgpu::RenderPipeline,
    uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// Cube, cylinder, sphere.
    units: [GpuMesh; 3],
    /// Uploaded [`MeshCache`] entries, same ids.
    meshes: Vec<GpuMesh>,
    target: Option<Target>,
}

/// An adapter and device without a window: a GPU when there is one, else Mesa's software
/// Vulkan (lavapipe) or GL (llvmpipe). The error says what to install.
pub fn offscreen_device() -> Result<(wgpu::Device, wgpu::Queue, wgpu::AdapterInfo), String> {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::default(),
        force_fallback_adapter: false,
        compatible_surface: None,
        ..Default::default()
    }))
    .map_err(|e| {
        format!(
            "no graphics adapter ({e}); on a machine without a GPU install Mesa's software \
             Vulkan (Debian: apt-get install mesa-vulkan-drivers libvulkan1) or set \
             WGPU_BACKEND=gl"
        )
    })?;
    let info = adapter.get_info();
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("tapom"),
        ..Default::default()
    }))
    .map_err(|e| format!("cannot open the graphics device {}: {e}", info.name))?;
    Ok((device, queue, info))
}

fn upload(device: &wgpu::Device, vertices: &[MeshVertex], indices: &[u32]) -> GpuMesh {
    GpuMesh {
        vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh vertices"),
            contents: bytemuck::cast_slice(vertices),
            usage: wgpu::BufferUsages::VERTEX,
        }),
        indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh indices"),
            contents: bytemuck::cast_slice(indices),
            usage: wgpu::BufferUsages::INDEX,
        }),
        count: indices.len() as u32,
    }
}

fn cube() -> (Vec<MeshVertex>, Vec<u32>) {
    let mut v = Vec::new();
    let mut i = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let mut n = [0.0; 3];
            n[axis] = sign;
            let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = v.len() as u32;
            for (a, b) in [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)] {
                let mut p = [0.0; 3];
                p[axis] = 0.5 * sign;
                p[u] = a;
                p[w] = b;
                v.push(MeshVertex {
                    position: p,
                    normal: n,
                });
            }
            i.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    (v, i)
}

fn cylinder(segments: u32) -> (Vec<MeshVertex>, Vec<u32>) {
    let mut v = Vec::new();
    let mut i = Vec::new();
    for k in 0..=segments {
        let a = k as f32 / segments as f32 * std::f32::consts::TAU;
        let (s, c) = a.sin_cos();
        for z in [-0.5, 0.5] {
            v.push(MeshVertex {
                position: [c, s, z],
                normal: [c, s, 0.0],
            });
        }
    }
    for k in 0..segments {
        let b = k * 2;
        i.extend([b, b + 2, b + 1, b + 1, b + 2, b + 3]);
    }
    for (z, nz) in [(-0.5f32, -1.0f32), (0.5, 1.0)] {
        let centre = v.len() as u32;
        v.push(MeshVertex {
            position: [0.0, 0.0, z],
            normal: [0.0, 0.0, nz],
        });
        for k in 0..=segments {
            let a = k as f32 / segments as f32 * std::f32::consts::TAU;
            v.push(MeshVertex {
                position: [a.cos(), a.sin(), z],
                normal: [0.0, 0.0, nz],
            });
        }
        for k in 0..segments {
            i.extend([centre, centre + 1 + k, centre + 2 + k]);
        }
    }
    (v, i)
}

fn sphere(rings: u32, segments: u32) -> (Vec<MeshVertex>, Vec<u32>) {
    let mut v = Vec::new();
    let mut i = Vec::new();
    for r in 0..=rings {
        let phi = r as f32 / rings as f32 * std::f32::consts::PI;
        for k in 0..=segments {
            let th = k as f32 / segments as f32 * std::f32::consts::TAU;
            let p = [phi.sin() * th.cos(), phi.sin() * th.sin(), phi.cos()];
            v.push(MeshVertex {
                position: p,
                normal: p,
            });
        }
    }
    let row = segments + 1;
    for r in 0..rings {
        for k in 0..segments {
            let a = r * row + k;
            i.extend([a, a + row, a + 1, a + 1, a + row, a + row + 1]);
        }
    }
    (v, i)
}

/// An indexed mesh with its own normals (robot visual meshes: `MeshData::smoothed`).
fn smooth(m: &crate::draw::MeshData) -> (Vec<MeshVertex>, Vec<u32>) {
    let v = m
        .positions
        .iter()
        .zip(&m.normals)
        .map(|(p, n)| MeshVertex {
            position: *p,
            normal: *n,
        })
        .collect();
    let n = m.positions.len() as u32;
    (v, m.indices.iter().copied().filter(|&i| i < n).collect())
}

/// Flat-shaded triangles of an indexed mesh (every face gets its own normal).
fn faceted(positions: &[[f32; 3]], indices: &[u32]) -> (Vec<MeshVertex>, Vec<u32>) {
    let mut v = Vec::new();
    for t in indices.chunks_exact(3) {
        let get = |k: u32| Vec3::from(positions.get(k as usize).copied().unwrap_or([0.0; 3]));
        let (a, b, c) = (get(t[0]), get(t[1]), get(t[2]));
        let n = (b - a).cross(c - a).normalize_or_zero();
        for p in [a, b, c] {
            v.push(MeshVertex {
                position: p.into(),
                normal: n.into(),
            });
        }
    }
    let i = (0..v.len() as u32).collect();
    (v, i)
}

impl Renderer {
    pub fn new(device: wgpu::Device, queue: wgpu::Queue) -> Renderer {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../../shaders/scene.wgsl").into()),
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame"),
            size: std::mem::size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform.as_entire_binding(),
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let mesh_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
        let inst_attrs = wgpu::vertex_attr_array![
            2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4,
            6 => Float32x3, 7 => Float32x3, 8 => Float32x3, 9 => Float32x4
        ];
        let line_attrs = wgpu::vertex_attr_array![
            0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Float32
        ];
        let poly_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4];
        let mesh_buffers = [
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<MeshVertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &mesh_attrs,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<InstanceRaw>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &inst_attrs,
            }),
        ];
        let line_buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<LineRaw>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &line_attrs,
        })];
        let poly_buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<PolyVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &poly_attrs,
        })];
        let make = |label: &str,
                    vs: &str,
                    fs: &str,
                    buffers: &[Option<wgpu::VertexBufferLayout>],
                    blend: bool,
                    depth_write: bool| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH,
                    depth_write_enabled: Some(depth_write),
                    depth_compare: Some(wgpu::CompareFunction::LessEqual),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: SAMPLES,
                    ..Default::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: FORMAT,
                        blend: blend.then_some(wgpu::BlendState::ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let mesh_opaque = make("mesh", "vs_mesh", "fs_mesh", &mesh_buffers, false, true);
        let mesh_transparent = make(
            "mesh (translucent)",
            "vs_mesh",
            "fs_mesh",
            &mesh_buffers,
            true,
            false,
        );
        let lines = make("lines", "vs_line", "fs_flat", &line_buffers, true, true);
        let polygons = make("polygons", "vs_poly", "fs_flat", &poly_buffers, true, false);
        let (cv, ci) = cube();
        let (yv, yi) = cylinder(32);
        let (sv, si) = sphere(16, 24);
        let units = [
            upload(&device, &cv, &ci),
            upload(&device, &yv, &yi),
            upload(&device, &sv, &si),
        ];
        Renderer {
            device,
            queue,
            mesh_opaque,
            mesh_transparent,
            lines,
            polygons,
            uniform,
            bind_group,
            units,
            meshes: Vec::new(),
            target: None,
        }
    }

    fn ensure_target(&mut self, size: (u32, u32)) {
        if self.target.as_ref().is_some_and(|t| t.size == size) {
            return;
        }
        let extent = wgpu::Extent3d {
            width: size.0,
            height: size.1,
            depth_or_array_layers: 1,
        };
        let tex = |label, format, samples, usage| {
            self.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: extent,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let msaa = tex(
            "msaa colour",
            FORMAT,
            SAMPLES,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        let depth = tex(
            "depth",
            DEPTH,
            SAMPLES,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        let resolve = tex(
            "image",
            FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        self.target = Some(Target {
            size,
            msaa: msaa.create_view(&Default::default()),
            depth: depth.create_view(&Default::default()),
            view: resolve.create_view(&Default::default()),
            resolve,
        });
    }

    /// The rendered image (valid after [`Renderer::render`]).
    pub fn view(&self) -> Option<&wgpu::TextureView> {
        self.target.as_ref().map(|t| &t.view)
    }

    /// Draws `list` seen by `camera` into the image of `size` pixels.
    pub fn render(
        &mut self,
        list: &DrawList,
        camera: &Camera,
        size: (u32, u32),
        cache: &MeshCache,
    ) {
        let size = (size.0.max(1), size.1.max(1));
        self.ensure_target(size);
        while self.meshes.len() < cache.meshes.len() {
            let m = &cache.meshes[self.meshes.len()];
            let (v, i) = if m.normals.len() == m.positions.len() && !m.normals.is_empty() {
                smooth(m)
            } else {
                faceted(&m.positions, &m.indices)
            };
            self.meshes.push(upload(&self.device, &v, &i));
        }
        let aspect = size.0 as f32 / size.1 as f32;
        let frame = FrameUniform {
            view_proj: camera.view_proj(aspect).to_cols_array_2d(),
            eye: camera.eye().extend(1.0).into(),
            viewport: [size.0 as f32, size.1 as f32, 0.0, 0.0],
        };
        self.queue
            .write_buffer(&self.uniform, 0, bytemuck::bytes_of(&frame));

        // instances sorted into (translucent, shape) runs, one draw call per run
        let mut order: Vec<usize> = (0..list.instances.len()).collect();
        let key = |i: usize| {
            let inst = &list.instances[i];
            let t = inst.color[3] < 1.0;
            let s = match inst.shape {
                Shape::Cube => 0,
                Shape::Cylinder => 1,
                Shape::Sphere => 2,
                Shape::Mesh(m) => 3 + m,
            };
            (t, s)
        };
        order.sort_by_key(|&i| key(i));
        let raw: Vec<InstanceRaw> = order
            .iter()
            .map(|&i| {
                let inst = &list.instances[i];
                InstanceRaw {
                    model: inst.transform.to_cols_array_2d(),
                    normal: normal_matrix(&inst.transform).to_cols_array_2d(),
                    color: inst.color,
                }
            })
            .collect();
        let mut runs: Vec<((bool, usize), std::ops::Range<u32>)> = Vec::new();
        for (k, &i) in order.iter().enumerate() {
            let kk = key(i);
            match runs.last_mut() {
                Some((last, r)) if *last == kk => r.end = k as u32 + 1,
                _ => runs.push((kk, k as u32..k as u32 + 1)),
            }
        }
        let lines: Vec<LineRaw> = list
            .lines
            .iter()
            .map(|l| LineRaw {
                a: l.a.into(),
                b: l.b.into(),
                color: l.color,
                width: l.width,
            })
            .collect();
        let mut poly: Vec<PolyVertex> = Vec::new();
        for p in &list.polygons {
            for k in 1..p.points.len().saturating_sub(1) {
                for q in [p.points[0], p.points[k], p.points[k + 1]] {
                    poly.push(PolyVertex {
                        position: q.into(),
                        color: p.color,
                    });
                }
            }
        }
        let buffer = |label: &str, bytes: &[u8]| {
            (!bytes.is_empty()).then(|| {
                self.device
                    .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some(label),
                        contents: bytes,
                        usage: wgpu::BufferUsages::VERTEX,
                    })
            })
        };
        let inst_buf = buffer("instances", bytemuck::cast_slice(&raw));
        let line_buf = buffer("lines", bytemuck::cast_slice(&lines));
        let poly_buf = buffer("polygons", bytemuck::cast_slice(&poly));

        let Some(target) = &self.target else { return };
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        {
            let bg = list.background;
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("scene"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target.msaa,
                    depth_slice: None,
                    resolve_target: Some(&target.view),
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: bg[0] as f64,
                            g: bg[1] as f64,
                            b: bg[2] as f64,
                            a: bg[3] as f64,
                        }),
                        store: wgpu::StoreOp::Discard,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &target.depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &self.bind_group, &[]);
            let draw_runs = |pass: &mut wgpu::RenderPass, translucent: bool| {
                let Some(ib) = &inst_buf else { return };
                pass.set_vertex_buffer(1, ib.slice(..));
                for ((t, s), range) in &runs {
                    if *t != translucent {
                        continue;
                    }
                    let mesh = if *s < 3 {
                        &self.units[*s]
                    } else {
                        match self.meshes.get(*s - 3) {
                            Some(m) => m,
                            None => continue,
                        }
                    };
                    if mesh.count == 0 {
                        continue;
                    }
                    pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                    pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                    pass.draw_indexed(0..mesh.count, 0, range.clone());
                }
            };
            pass.set_pipeline(&self.mesh_opaque);
            draw_runs(&mut pass, false);
            if let Some(lb) = &line_buf {
                pass.set_pipeline(&self.lines);
                pass.set_vertex_buffer(0, lb.slice(..));
                pass.draw(0..6, 0..lines.len() as u32);
            }
            pass.set_pipeline(&self.mesh_transparent);
            draw_runs(&mut pass, true);
            if let Some(pb) = &poly_buf {
                pass.set_pipeline(&self.polygons);
                pass.set_vertex_buffer(0, pb.slice(..));
                pass.draw(0..poly.len() as u32, 0..1);
            }
        }
        self.queue.submit([encoder.finish()]);
    }

    /// Copies the last rendered image back to the CPU.
    pub fn read_image(&self) -> Result<image::RgbaImage, String> {
        let t = self.target.as_ref().ok_or("nothing rendered yet")?;
        read_texture(&self.device, &self.queue, &t.resolve)
    }
}

/// Copies a texture (RGBA or BGRA, 8 bits a channel, with `COPY_SRC` usage) back to the CPU
/// as RGBA: the offscreen target, or the window's frame for `TAPOM_VIEW_SCREENSHOT`.
pub fn read_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
) -> Result<image::RgbaImage, String> {
    use wgpu::TextureFormat as F;
    let bgra = match texture.format() {
        F::Rgba8Unorm | F::Rgba8UnormSrgb => false,
        F::Bgra8Unorm | F::Bgra8UnormSrgb => true,
        f => return Err(format!("cannot read back a {f:?} texture")),
    };
    let (w, h) = (texture.width(), texture.height());
    let row = w * 4;
    let padded =
        row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buf = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: (padded * h) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("readback"),
    });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buf,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    queue.submit([encoder.finish()]);
    let slice = buf.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| format!("waiting for the GPU: {e}"))?;
    rx.recv()
        .map_err(|e| e.to_string())?
        .map_err(|e| format!("reading the image back: {e}"))?;
    let data = slice
        .get_mapped_range()
        .map_err(|e| format!("reading the image back: {e}"))?;
    let mut pixels = Vec::with_capacity((row * h) as usize);
    for y in 0..h as usize {
        let start = y * padded as usize;
        pixels.extend_from_slice(&data[start..start + row as usize]);
    }
    drop(data);
    buf.unmap();
    if bgra {
        for p in pixels.chunks_exact_mut(4) {
            p.swap(0, 2);
        }
    }
    image::RgbaImage::from_raw(w, h, pixels).ok_or_else(|| "bad image size".into())
}
