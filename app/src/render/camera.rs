//! The orbit camera: a target point, yaw and pitch about it, a distance, and a
//! vertical field of view. Right-handed, y up, wgpu's depth range [0, 1].

use glam::{Mat4, Vec3};

/// Standard view directions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewPreset {
    /// From +x, +y, +z.
    Iso,
    /// Looking along -z (the x-y plane face on).
    Front,
    /// Looking along -y from above.
    Top,
    /// Looking along -x.
    Side,
}

impl ViewPreset {
    /// Every preset with its name, for menus and the command line.
    pub const ALL: [(ViewPreset, &'static str); 4] =
        [(ViewPreset::Iso, "iso"), (ViewPreset::Front, "front"), (ViewPreset::Top, "top"), (ViewPreset::Side, "side")];

    /// The preset named `name` (`iso`, `front`, `top`, `side`).
    pub fn from_name(name: &str) -> Option<ViewPreset> {
        Self::ALL.iter().find(|(_, n)| *n == name).map(|(v, _)| *v)
    }

    fn angles(self) -> (f32, f32) {
        use std::f32::consts::FRAC_PI_2;
        match self {
            ViewPreset::Iso => (0.6, 0.45),
            ViewPreset::Front => (0.0, 0.0),
            ViewPreset::Top => (0.0, FRAC_PI_2 - 1e-3),
            ViewPreset::Side => (FRAC_PI_2, 0.0),
        }
    }
}

/// An orbit camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// The point looked at (m).
    pub target: Vec3,
    /// Rotation about +y (rad); 0 looks along -z.
    pub yaw: f32,
    /// Elevation above the x-z plane (rad), in (-pi/2, pi/2).
    pub pitch: f32,
    /// Distance from the target (m).
    pub distance: f32,
    /// Vertical field of view (rad).
    pub fov_y: f32,
}

impl Camera {
    /// A camera that shows the box `lo..hi` whole from `preset` in a view of
    /// `aspect` (width / height), filling about 90 % of it.
    pub fn fit(lo: [f32; 3], hi: [f32; 3], preset: ViewPreset, aspect: f32) -> Camera {
        let (lo, hi) = (Vec3::from(lo), Vec3::from(hi));
        let radius = (0.5 * (hi - lo).length()).max(1e-6);
        let fov_y = 30f32.to_radians();
        let (yaw, pitch) = preset.angles();
        // Far enough for the bounding sphere, then closer until the box's
        // projection (not the sphere's) fills the view.
        let mut cam =
            Camera { target: 0.5 * (lo + hi), yaw, pitch, distance: 1.15 * radius / (0.5 * fov_y).sin(), fov_y };
        for _ in 0..4 {
            let m = cam.view_projection(aspect);
            let extent = (0..8)
                .map(|i| {
                    let p = Vec3::new([lo.x, hi.x][i & 1], [lo.y, hi.y][(i >> 1) & 1], [lo.z, hi.z][i >> 2]);
                    let q = m.project_point3(p);
                    q.x.abs().max(q.y.abs())
                })
                .fold(0.0f32, f32::max);
            if !(extent > 0.0) {
                break;
            }
            let d = cam.distance * extent / 0.9;
            cam.distance = d.max(1.05 * radius);
        }
        cam
    }

    /// Unit vector from the target to the eye.
    pub fn back(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Vec3::new(sy * cp, sp, cy * cp)
    }

    /// The eye position (m).
    pub fn eye(&self) -> Vec3 {
        self.target + self.distance * self.back()
    }

    /// Camera right and up axes in world space (unit).
    pub fn axes(&self) -> (Vec3, Vec3) {
        let back = self.back();
        let right = Vec3::Y.cross(back).try_normalize().unwrap_or(Vec3::X);
        (right, back.cross(right))
    }

    /// View-projection matrix for an aspect ratio (width / height).
    pub fn view_projection(&self, aspect: f32) -> Mat4 {
        let (_, up) = self.axes();
        let view = glam::camera::rh::view::look_at_mat4(self.eye(), self.target, up);
        let near = (0.01 * self.distance).max(1e-6);
        let far = 10.0 * self.distance + 1.0;
        glam::camera::rh::proj::directx::perspective(self.fov_y, aspect.max(1e-3), near, far) * view
    }

    /// Rotates by a drag of `dx`, `dy` (fractions of the view height).
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        let limit = std::f32::consts::FRAC_PI_2 - 1e-3;
        self.yaw -= 3.0 * dx;
        self.pitch = (self.pitch + 3.0 * dy).clamp(-limit, limit);
    }

    /// Moves the target by a drag of `dx`, `dy` (fractions of the view height).
    pub fn pan(&mut self, dx: f32, dy: f32) {
        let (right, up) = self.axes();
        let h = 2.0 * self.distance * (0.5 * self.fov_y).tan();
        self.target += h * (-dx * right + dy * up);
    }

    /// Zooms by `factor` (> 1 moves closer).
    pub fn zoom(&mut self, factor: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.distance = (self.distance / factor).max(1e-6);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_target_projects_to_the_centre_and_the_fitted_box_is_inside_the_view() {
        let (lo, hi) = ([0.0, 0.0, 0.0], [135.0, 200.0, 15.0]);
        for (preset, _) in ViewPreset::ALL {
            let cam = Camera::fit(lo, hi, preset, 1.0);
            let m = cam.view_projection(1.0);
            let c = m.project_point3(cam.target);
            assert!(c.x.abs() < 1e-5 && c.y.abs() < 1e-5, "{preset:?}: {c}");
            for i in 0..8 {
                let p = Vec3::new([lo[0], hi[0]][i & 1], [lo[1], hi[1]][(i >> 1) & 1], [lo[2], hi[2]][i >> 2]);
                let q = m.project_point3(p);
                assert!(q.x.abs() < 1.0 && q.y.abs() < 1.0 && q.z > 0.0 && q.z < 1.0, "{preset:?}: corner {p} -> {q}");
            }
            // ... and fills it: some corner reaches past 80 % of the half-width.
            let reach = (0..8)
                .map(|i| {
                    let p = Vec3::new([lo[0], hi[0]][i & 1], [lo[1], hi[1]][(i >> 1) & 1], [lo[2], hi[2]][i >> 2]);
                    let q = m.project_point3(p);
                    q.x.abs().max(q.y.abs())
                })
                .fold(0.0f32, f32::max);
            assert!(reach > 0.8, "{preset:?}: {reach}");
        }
    }

    #[test]
    fn front_view_has_x_to_the_right_and_y_up() {
        let cam = Camera::fit([0.0; 3], [1.0; 3], ViewPreset::Front, 1.0);
        let m = cam.view_projection(1.0);
        let o = m.project_point3(cam.target);
        assert!(m.project_point3(cam.target + Vec3::X * 0.1).x > o.x);
        assert!(m.project_point3(cam.target + Vec3::Y * 0.1).y > o.y);
    }
}
