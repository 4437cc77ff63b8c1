//! Rendering without a window: a headless wgpu device (any adapter, software
//! rasterisers such as Mesa's lavapipe included), the scene drawn by the same
//! [`SceneRenderer`] the window uses, read back as RGBA and written as PNG.

use super::{Camera, Scene, SceneRenderer};
use std::path::Path;

/// A device for offscreen pictures.
pub struct Offscreen {
    device: wgpu::Device,
    queue: wgpu::Queue,
    renderer: SceneRenderer,
    /// The adapter's name and backend, for reports.
    pub adapter: String,
}

impl Offscreen {
    /// Opens the first adapter wgpu offers (no surface, no display needed).
    pub fn new() -> Result<Offscreen, String> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter =
            pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default())).map_err(|e| {
                format!(
                    "no graphics adapter for offscreen rendering ({e}); on Debian, \
                     `apt-get install mesa-vulkan-drivers libvulkan1` gives a software one"
                )
            })?;
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("spgcrack offscreen"),
            required_limits: wgpu::Limits::downlevel_webgl2_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| format!("cannot open the graphics device {}: {e}", info.name))?;
        let renderer = SceneRenderer::new(&device, super::gpu::PICTURE_FORMAT);
        Ok(Offscreen { device, queue, renderer, adapter: format!("{} ({:?})", info.name, info.backend) })
    }

    /// Renders `scene` at `size` pixels and returns tightly packed RGBA rows.
    pub fn render(&mut self, scene: &Scene, camera: &Camera, size: [u32; 2]) -> Result<Vec<u8>, String> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        self.renderer.render(&self.device, &self.queue, &mut encoder, scene, camera, size);
        self.queue.submit([encoder.finish()]);
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(format!("the renderer failed on {}: {e}", self.adapter));
        }
        let (_, _, rgba) = self.renderer.read_back(&self.device, &self.queue)?;
        Ok(rgba)
    }
}

/// Writes RGBA rows as a PNG, atomically (temporary name, then rename).
pub fn write_png(path: &Path, size: [u32; 2], rgba: &[u8]) -> std::io::Result<()> {
    solver::io::write_atomic(path, &super::png::encode(size, rgba)?)
}
