//! The 3D view in the window: camera interaction, the paint callback that draws
//! the scene with [`SceneRenderer`], and the colorbar legend on top.

use crate::render::{Camera, Part, Scene, SceneRenderer, ViewOptions, ViewPreset};
use egui::{Color32, Rect, Sense, Stroke, pos2, vec2};
use solver::Frame;
use std::sync::Arc;

/// The view's state between frames.
pub struct View3d {
    /// The camera (fitted to the first frame).
    pub camera: Option<Camera>,
    /// What to draw.
    pub options: ViewOptions,
    scene: Arc<Scene>,
    generation: u64,
    built_for: Option<(usize, u64, f64, ViewOptions)>,
    aspect: f32,
    /// Where the view was last drawn (points).
    rect: Rect,
}

impl Default for View3d {
    fn default() -> Self {
        View3d {
            camera: None,
            options: ViewOptions::default(),
            scene: Arc::new(Scene::default()),
            generation: 0,
            built_for: None,
            aspect: 1.5,
            rect: Rect::NOTHING,
        }
    }
}

/// Registers the renderer with egui-wgpu (once per render state).
pub fn register(render_state: &egui_wgpu::RenderState) {
    // A GPU error is reported, not a crash: the view may then stay blank.
    render_state.device.on_uncaptured_error(std::sync::Arc::new(|e| eprintln!("error: graphics: {e}")));
    let renderer = SceneRenderer::new(&render_state.device, render_state.target_format);
    render_state.renderer.write().callback_resources.insert(renderer);
}

struct ViewCallback {
    scene: Arc<Scene>,
    generation: u64,
    camera: Camera,
    size: [u32; 2],
}

impl egui_wgpu::CallbackTrait for ViewCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(r) = resources.get_mut::<SceneRenderer>() {
            r.render_if_changed(device, queue, encoder, (&self.scene, self.generation), &self.camera, self.size);
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(r) = resources.get::<SceneRenderer>() {
            r.blit(pass);
        }
    }
}

impl View3d {
    /// Fits the camera to `frame` from `preset`.
    pub fn reset(&mut self, frame: &Frame, preset: ViewPreset) {
        let (lo, hi) = frame.bounds();
        self.camera = Some(Camera::fit(lo, hi, preset, self.aspect));
    }

    /// Fits the camera to the particles (the whole body if there are none), keeping the direction.
    pub fn focus_particles(&mut self, frame: &Frame) {
        let p = &frame.particles;
        if p.reference.is_empty() {
            return self.reset(frame, ViewPreset::Iso);
        }
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for (x, u) in p.reference.iter().zip(&p.displacement) {
            for k in 0..3 {
                lo[k] = lo[k].min(x[k] + u[k]);
                hi[k] = hi[k].max(x[k] + u[k]);
            }
        }
        let mut cam = Camera::fit(lo, hi, ViewPreset::Iso, self.aspect);
        if let Some(old) = self.camera {
            (cam.yaw, cam.pitch) = (old.yaw, old.pitch);
        }
        self.camera = Some(cam);
    }

    /// Where the view was last drawn (points).
    pub fn rect(&self) -> Rect {
        self.rect
    }

    /// Where the point `x` (the scenario's length unit, as drawn: magnified)
    /// shows on the screen (points), if in front of the eye.
    pub fn project(&self, x: [f32; 3]) -> Option<egui::Pos2> {
        let camera = self.camera?;
        let c = camera.view_projection(self.aspect) * glam::Vec3::from(x).extend(1.0);
        (c.w > 0.0).then(|| {
            let (nx, ny) = (c.x / c.w, c.y / c.w);
            self.rect.min + vec2((nx + 1.0) * 0.5 * self.rect.width(), (1.0 - ny) * 0.5 * self.rect.height())
        })
    }

    /// Shows the view of `frame` filling `ui`'s remaining space, with a ring at
    /// each of `markers` (positions as drawn, and colours). Returns what a
    /// click picked, if anything was clicked.
    pub fn show(&mut self, ui: &mut egui::Ui, frame: &Frame, markers: &[([f32; 3], Color32)]) -> Option<Part> {
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        self.rect = rect;
        self.aspect = rect.width().max(1.0) / rect.height().max(1.0);
        if self.camera.is_none() || response.double_clicked() {
            self.reset(frame, ViewPreset::Iso);
        }
        let camera = self.camera.as_mut()?;
        let h = rect.height().max(1.0);
        let d = response.drag_delta() / h;
        let pan = response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
            || (response.dragged_by(egui::PointerButton::Primary) && ui.input(|i| i.modifiers.shift));
        if pan {
            camera.pan(d.x, d.y);
        } else if response.dragged_by(egui::PointerButton::Primary) {
            camera.orbit(d.x, d.y);
        }
        if response.hovered() {
            let (scroll, zoom) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
            camera.zoom(zoom * (scroll / 400.0).exp());
        }
        let camera = *camera;
        // The topology's address tells runs apart (a new run starts at step 0 too).
        let key = (Arc::as_ptr(&frame.topology) as usize, frame.step, frame.time, self.options);
        if self.built_for != Some(key) {
            let mut scene = Arc::try_unwrap(std::mem::take(&mut self.scene)).unwrap_or_default();
            scene.rebuild(frame, &self.options);
            self.scene = Arc::new(scene);
            self.built_for = Some(key);
            self.generation += 1;
        }
        let ppp = ui.ctx().pixels_per_point();
        let size = [(rect.width() * ppp).round().max(1.0) as u32, (rect.height() * ppp).round().max(1.0) as u32];
        ui.painter().add(egui_wgpu::Callback::new_paint_callback(
            rect,
            ViewCallback { scene: Arc::clone(&self.scene), generation: self.generation, camera, size },
        ));
        self.legend(ui, rect, frame);
        let painter = ui.painter_at(rect);
        for (x, colour) in markers {
            if let Some(p) = self.project(*x) {
                painter.circle_stroke(p, 7.0, Stroke::new(2.5, Color32::BLACK));
                painter.circle_stroke(p, 7.0, Stroke::new(1.5, *colour));
                painter.circle_filled(p, 1.5, *colour);
            }
        }
        let click = response.clicked().then(|| response.interact_pointer_pos()).flatten()?;
        let picker = crate::render::pick::Picker::new(&self.scene, &camera, [rect.width(), rect.height()]);
        picker.pick([click.x - rect.min.x, click.y - rect.min.y])
    }

    fn legend(&self, ui: &egui::Ui, view: Rect, frame: &Frame) {
        // The range the scene was just built with, not a second pass over the frame.
        let (lo, hi) = self.scene.range;
        let bar =
            Rect::from_min_size(view.right_top() + vec2(-74.0, 34.0), vec2(18.0, (view.height() * 0.4).min(260.0)));
        let painter = ui.painter_at(view);
        let font = egui::FontId::proportional(12.0);
        let ink = Color32::from_gray(20);
        let field = self.options.field;
        // Stresses of an SI run in MPa, as the panel and the probe give them.
        let (unit, scale) = super::params::field_display(field, frame.topology.units);
        let title = if unit.is_empty() { field.label().to_string() } else { format!("{} ({unit})", field.label()) };
        // A light card behind the legend, so its text reads over any body colour.
        let card = Rect::from_min_max(bar.left_top() - vec2(64.0, 26.0), bar.right_bottom() + vec2(62.0, 10.0));
        painter.rect_filled(card, 4.0, Color32::from_rgba_unmultiplied(235, 238, 242, 220));
        painter.text(bar.center_top() - vec2(0.0, 8.0), egui::Align2::CENTER_BOTTOM, title, font.clone(), ink);
        if field == solver::Field::Kind {
            // Three swatches instead of a scale.
            for (k, name) in solver::field::kind::NAMES.iter().enumerate() {
                let c = crate::render::scene::KIND_COLOURS[k];
                let y = bar.top() + 10.0 + 22.0 * k as f32;
                let sw = Rect::from_min_size(pos2(bar.left(), y - 7.0), vec2(14.0, 14.0));
                painter.rect_filled(sw, 2.0, Color32::from_rgb(c[0], c[1], c[2]));
                painter.text(pos2(sw.right() + 4.0, y), egui::Align2::LEFT_CENTER, *name, font.clone(), ink);
            }
            return;
        }
        let n = 48;
        for i in 0..n {
            let t = i as f32 / (n - 1) as f32;
            let c = self.options.colormap.sample(t);
            let y1 = bar.bottom() - bar.height() * i as f32 / n as f32;
            let y0 = bar.bottom() - bar.height() * (i + 1) as f32 / n as f32;
            painter.rect_filled(
                Rect::from_min_max(pos2(bar.left(), y0), pos2(bar.right(), y1)),
                0.0,
                Color32::from_rgb(c[0], c[1], c[2]),
            );
        }
        painter.rect_stroke(bar, 0.0, Stroke::new(1.0, Color32::from_gray(40)), egui::StrokeKind::Outside);
        for k in 0..=4 {
            let t = k as f32 / 4.0;
            let y = bar.bottom() - bar.height() * t;
            painter.text(
                pos2(bar.right() + 4.0, y),
                egui::Align2::LEFT_CENTER,
                crate::explorer::format::three_digits((lo + t * (hi - lo)) as f64 * scale),
                font.clone(),
                ink,
            );
        }
    }
}
