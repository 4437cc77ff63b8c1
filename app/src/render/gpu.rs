//! The wgpu side of the 3D view: draws a [`Scene`] into its own multisampled
//! picture (with depth), which the window blits into egui's render pass from a
//! paint callback and the offscreen path reads back to a PNG. One renderer for both.

use super::camera::Camera;
use super::scene::{LineVertex, MeshVertex, PointInstance, Scene};
use bytemuck::{Pod, Zeroable};

/// The picture's format: sRGB-encoded values in a plain 8-bit texture.
pub const PICTURE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Samples per pixel of the picture (anti-aliasing).
pub const MSAA_SAMPLES: u32 = 4;
/// Background colour (sRGB, 0-1).
pub const BACKGROUND: [f64; 3] = [0.87, 0.885, 0.905];

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    eye_dir: [f32; 4],
    right: [f32; 4],
    up: [f32; 4],
    light: [f32; 4],
}

/// A vertex buffer that grows to fit.
struct GrowingBuffer {
    buffer: wgpu::Buffer,
    capacity: u64,
    len: u32,
    label: &'static str,
}

impl GrowingBuffer {
    fn new(device: &wgpu::Device, label: &'static str) -> Self {
        let capacity = 1 << 16;
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: capacity,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        GrowingBuffer { buffer, capacity, len: 0, label }
    }

    fn upload<T: Pod>(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, data: &[T]) {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        if bytes.len() as u64 > self.capacity {
            self.capacity = (bytes.len() as u64).next_power_of_two();
            self.buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(self.label),
                size: self.capacity,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
        }
        if !bytes.is_empty() {
            queue.write_buffer(&self.buffer, 0, bytes);
        }
        self.len = data.len() as u32;
    }
}

/// The picture's textures at one size.
struct Targets {
    size: [u32; 2],
    msaa: wgpu::TextureView,
    depth: wgpu::TextureView,
    resolved: wgpu::Texture,
    resolved_view: wgpu::TextureView,
    blit_group: wgpu::BindGroup,
}

/// Draws scenes. Create one per device; `blit_format` is the format of the pass
/// that [`Self::blit`] draws into (egui's target format).
pub struct SceneRenderer {
    mesh: wgpu::RenderPipeline,
    points: wgpu::RenderPipeline,
    lines: wgpu::RenderPipeline,
    blit: wgpu::RenderPipeline,
    globals: wgpu::Buffer,
    globals_group: wgpu::BindGroup,
    blit_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    triangles: GrowingBuffer,
    instances: GrowingBuffer,
    line_vertices: GrowingBuffer,
    targets: Option<Targets>,
    drawn: Option<(u64, Camera, [u32; 2])>,
}

fn vertex_layout<'a>(
    stride: usize,
    step_mode: wgpu::VertexStepMode,
    attributes: &'a [wgpu::VertexAttribute],
) -> wgpu::VertexBufferLayout<'a> {
    wgpu::VertexBufferLayout { array_stride: stride as u64, step_mode, attributes }
}

/// The uniform buffer of [`Globals`], its layout and bind group.
fn globals(device: &wgpu::Device) -> (wgpu::BindGroupLayout, wgpu::Buffer, wgpu::BindGroup) {
    let globals_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("spgcrack globals"),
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
    let globals = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("spgcrack globals"),
        size: std::mem::size_of::<Globals>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let globals_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("spgcrack globals"),
        layout: &globals_layout,
        entries: &[wgpu::BindGroupEntry { binding: 0, resource: globals.as_entire_binding() }],
    });
    (globals_layout, globals, globals_group)
}

/// The three pipelines that draw into the MSAA picture: lit triangles,
/// particle sprites (instanced), lines.
fn scene_pipelines(
    device: &wgpu::Device,
    shader: &wgpu::ShaderModule,
    globals_layout: &wgpu::BindGroupLayout,
) -> [wgpu::RenderPipeline; 3] {
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("spgcrack scene"),
        bind_group_layouts: &[Some(globals_layout)],
        immediate_size: 0,
    });
    let depth = |write: bool| wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(write),
        depth_compare: Some(wgpu::CompareFunction::LessEqual),
        stencil: wgpu::StencilState::default(),
        bias: wgpu::DepthBiasState::default(),
    };
    let pipeline = |label: &str,
                    vs: &str,
                    fs: &str,
                    buffers: &[Option<wgpu::VertexBufferLayout>],
                    topology: wgpu::PrimitiveTopology| {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(label),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: shader,
                entry_point: Some(vs),
                compilation_options: Default::default(),
                buffers,
            },
            primitive: wgpu::PrimitiveState { topology, cull_mode: None, ..Default::default() },
            depth_stencil: Some(depth(true)),
            multisample: wgpu::MultisampleState { count: MSAA_SAMPLES, ..Default::default() },
            fragment: Some(wgpu::FragmentState {
                module: shader,
                entry_point: Some(fs),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: PICTURE_FORMAT,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    };
    let mesh_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Unorm8x4];
    let point_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32, 2 => Unorm8x4];
    let line_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Unorm8x4];
    let mesh = pipeline(
        "spgcrack mesh",
        "vs_mesh",
        "fs_mesh",
        &[Some(vertex_layout(std::mem::size_of::<MeshVertex>(), wgpu::VertexStepMode::Vertex, &mesh_attrs))],
        wgpu::PrimitiveTopology::TriangleList,
    );
    let points = pipeline(
        "spgcrack points",
        "vs_point",
        "fs_point",
        &[Some(vertex_layout(std::mem::size_of::<PointInstance>(), wgpu::VertexStepMode::Instance, &point_attrs))],
        wgpu::PrimitiveTopology::TriangleList,
    );
    let lines = pipeline(
        "spgcrack lines",
        "vs_line",
        "fs_line",
        &[Some(vertex_layout(std::mem::size_of::<LineVertex>(), wgpu::VertexStepMode::Vertex, &line_attrs))],
        wgpu::PrimitiveTopology::LineList,
    );
    [mesh, points, lines]
}

/// The pipeline that copies the resolved picture into egui's pass (`blit_format`),
/// its bind group layout and its sampler.
fn blit_pipeline(
    device: &wgpu::Device,
    shader: &wgpu::ShaderModule,
    blit_format: wgpu::TextureFormat,
) -> (wgpu::RenderPipeline, wgpu::BindGroupLayout, wgpu::Sampler) {
    let blit_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("spgcrack blit"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ],
    });
    let blit_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("spgcrack blit"),
        bind_group_layouts: &[Some(&blit_layout)],
        immediate_size: 0,
    });
    let blit = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("spgcrack blit"),
        layout: Some(&blit_pipeline_layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_blit"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: shader,
            entry_point: Some(if blit_format.is_srgb() { "fs_blit_srgb" } else { "fs_blit" }),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: blit_format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    });
    let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("spgcrack blit"),
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        ..Default::default()
    });
    (blit, blit_layout, sampler)
}

impl SceneRenderer {
    /// Builds the pipelines.
    pub fn new(device: &wgpu::Device, blit_format: wgpu::TextureFormat) -> SceneRenderer {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("spgcrack scene"),
            source: wgpu::ShaderSource::Wgsl(include_str!("scene.wgsl").into()),
        });
        let (globals_layout, globals, globals_group) = globals(device);
        let [mesh, points, lines] = scene_pipelines(device, &shader, &globals_layout);
        let (blit, blit_layout, sampler) = blit_pipeline(device, &shader, blit_format);
        SceneRenderer {
            mesh,
            points,
            lines,
            blit,
            globals,
            globals_group,
            blit_layout,
            sampler,
            triangles: GrowingBuffer::new(device, "spgcrack triangles"),
            instances: GrowingBuffer::new(device, "spgcrack particles"),
            line_vertices: GrowingBuffer::new(device, "spgcrack lines"),
            targets: None,
            drawn: None,
        }
    }

    /// Like [`Self::render`], but does nothing if the picture already shows scene
    /// `generation` from `camera` at `size` (a software rasteriser spends most of a
    /// frame's time here; an unchanged view costs only the blit).
    pub fn render_if_changed(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        (scene, generation): (&Scene, u64),
        camera: &Camera,
        size: [u32; 2],
    ) {
        let key = Some((generation, *camera, size));
        if self.drawn == key {
            return;
        }
        // A turned camera re-draws the buffers already on the GPU.
        let same_scene = self.drawn.is_some_and(|d| d.0 == generation);
        self.draw(device, queue, encoder, (!same_scene).then_some(scene), camera, size);
        self.drawn = key;
    }

    fn targets(&mut self, device: &wgpu::Device, size: [u32; 2]) -> &Targets {
        let size = [size[0].max(1), size[1].max(1)];
        if self.targets.as_ref().is_none_or(|t| t.size != size) {
            let texture = |label, format, samples, usage| {
                device.create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
                    mip_level_count: 1,
                    sample_count: samples,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage,
                    view_formats: &[],
                })
            };
            let view = |t: &wgpu::Texture| t.create_view(&wgpu::TextureViewDescriptor::default());
            let msaa = texture("spgcrack msaa", PICTURE_FORMAT, MSAA_SAMPLES, wgpu::TextureUsages::RENDER_ATTACHMENT);
            let depth = texture("spgcrack depth", DEPTH_FORMAT, MSAA_SAMPLES, wgpu::TextureUsages::RENDER_ATTACHMENT);
            let resolved = texture(
                "spgcrack picture",
                PICTURE_FORMAT,
                1,
                wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
            );
            let resolved_view = view(&resolved);
            let blit_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("spgcrack blit"),
                layout: &self.blit_layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&resolved_view) },
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&self.sampler) },
                ],
            });
            self.targets =
                Some(Targets { size, msaa: view(&msaa), depth: view(&depth), resolved, resolved_view, blit_group });
        }
        self.targets.as_ref().expect("just set")
    }

    /// Draws `scene` seen by `camera` into the picture (`size` in pixels), recording into `encoder`.
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        camera: &Camera,
        size: [u32; 2],
    ) {
        self.draw(device, queue, encoder, Some(scene), camera, size);
        self.drawn = None;
    }

    /// Uploads `scene` (if given; else draws what was uploaded last) and draws it.
    fn draw(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        scene: Option<&Scene>,
        camera: &Camera,
        size: [u32; 2],
    ) {
        let aspect = size[0].max(1) as f32 / size[1].max(1) as f32;
        let (right, up) = camera.axes();
        let back = camera.back();
        let g = Globals {
            view_proj: camera.view_projection(aspect).to_cols_array_2d(),
            eye_dir: [back.x, back.y, back.z, 2e-3 * camera.distance],
            right: [right.x, right.y, right.z, 0.0],
            up: [up.x, up.y, up.z, 0.0],
            light: {
                // A head light above and left of the eye, so faces at different angles differ.
                let l = (back + 0.6 * up - 0.4 * right).normalize();
                [l.x, l.y, l.z, 0.0]
            },
        };
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&g));
        if let Some(scene) = scene {
            self.triangles.upload(device, queue, &scene.triangles);
            self.instances.upload(device, queue, &scene.points);
            self.line_vertices.upload(device, queue, &scene.lines);
        }
        self.targets(device, size);
        let t = self.targets.as_ref().expect("targets exist");
        let [r, gg, b] = BACKGROUND;
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("spgcrack scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &t.msaa,
                resolve_target: Some(&t.resolved_view),
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color { r, g: gg, b, a: 1.0 }),
                    store: wgpu::StoreOp::Discard,
                },
                depth_slice: None,
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &t.depth,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                stencil_ops: None,
            }),
            ..Default::default()
        });
        pass.set_bind_group(0, &self.globals_group, &[]);
        if self.triangles.len > 0 {
            pass.set_pipeline(&self.mesh);
            pass.set_vertex_buffer(0, self.triangles.buffer.slice(..));
            pass.draw(0..self.triangles.len, 0..1);
        }
        if self.instances.len > 0 {
            pass.set_pipeline(&self.points);
            pass.set_vertex_buffer(0, self.instances.buffer.slice(..));
            pass.draw(0..6, 0..self.instances.len);
        }
        if self.line_vertices.len > 0 {
            pass.set_pipeline(&self.lines);
            pass.set_vertex_buffer(0, self.line_vertices.buffer.slice(..));
            pass.draw(0..self.line_vertices.len, 0..1);
        }
    }

    /// Draws the last picture into `pass` (egui's, its viewport set to the view's rect).
    pub fn blit(&self, pass: &mut wgpu::RenderPass<'_>) {
        if let Some(t) = &self.targets {
            pass.set_pipeline(&self.blit);
            pass.set_bind_group(0, &t.blit_group, &[]);
            pass.draw(0..3, 0..1);
        }
    }

    /// Copies the last picture to the CPU as tightly packed RGBA rows (waits for the GPU).
    pub fn read_back(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<(u32, u32, Vec<u8>), String> {
        let t = self.targets.as_ref().ok_or("nothing rendered yet")?;
        let [w, h] = t.size;
        let row = 4 * w;
        let padded = row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("spgcrack read back"),
            size: padded as u64 * h as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        encoder.copy_texture_to_buffer(
            t.resolved.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(padded), rows_per_image: Some(h) },
            },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
        queue.submit([encoder.finish()]);
        let slice = buffer.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        device
            .poll(wgpu::PollType::Wait { submission_index: None, timeout: Some(std::time::Duration::from_secs(60)) })
            .map_err(|e| format!("the GPU did not finish: {e}"))?;
        rx.recv().map_err(|e| e.to_string())?.map_err(|e| format!("cannot read the picture back: {e}"))?;
        let data = slice.get_mapped_range().map_err(|e| format!("cannot read the picture back: {e}"))?;
        let mut out = Vec::with_capacity((row * h) as usize);
        for y in 0..h as usize {
            out.extend_from_slice(&data[y * padded as usize..y * padded as usize + row as usize]);
        }
        drop(data);
        buffer.unmap();
        for px in out.chunks_exact_mut(4) {
            px[3] = 255;
        }
        Ok((w, h, out))
    }
}
