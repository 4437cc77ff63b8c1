//! Picking: which element face, particle or crack face of a [`Scene`] is
//! under a pixel, found on the CPU by projecting the scene as the GPU draws it
//! (the nearest triangle or sprite along the pixel's ray).

use super::camera::Camera;
use super::scene::{Part, Scene};
use glam::Vec3;

/// A scene projected once for one camera and view size, to pick in many times.
pub struct Picker<'a> {
    scene: &'a Scene,
    /// Each triangle vertex in pixels (x right, y down) and depth (0 near, 1 far);
    /// `None` behind the eye.
    vertices: Vec<Option<Vec3>>,
    /// Each sprite's centre in pixels and depth, and its radius in pixels.
    sprites: Vec<Option<(Vec3, f32)>>,
}

impl<'a> Picker<'a> {
    /// `scene` seen by `camera` in a view of `size` pixels (width, height).
    pub fn new(scene: &'a Scene, camera: &Camera, size: [f32; 2]) -> Self {
        let [w, h] = size;
        let m = camera.view_projection(w / h.max(1.0));
        let to_pixels = |p: Vec3| {
            let c = m * p.extend(1.0);
            (c.w > 0.0).then(|| {
                let n = c.truncate() / c.w;
                Vec3::new((n.x + 1.0) * 0.5 * w, (1.0 - n.y) * 0.5 * h, n.z)
            })
        };
        let vertices = scene.triangles.iter().map(|v| to_pixels(Vec3::from(v.position))).collect();
        let (right, _) = camera.axes();
        let eye = camera.back();
        // As the sprite shader draws it: a disc facing the eye, pushed towards it by its radius.
        let sprites = scene
            .points
            .iter()
            .map(|p| {
                let c = Vec3::from(p.centre) + p.radius * eye;
                let (a, b) = (to_pixels(c)?, to_pixels(c + p.radius * right)?);
                Some((a, (b.truncate() - a.truncate()).length()))
            })
            .collect();
        Picker { scene, vertices, sprites }
    }

    /// The nearest part under the pixel `pos` (pixels from the view's top left).
    pub fn pick(&self, pos: [f32; 2]) -> Option<Part> {
        let q = glam::Vec2::from(pos);
        let mut best: Option<(f32, Part)> = None;
        let mut offer = |depth: f32, part: Part| {
            if (0.0..=1.0).contains(&depth) && best.is_none_or(|(d, _)| depth < d) {
                best = Some((depth, part));
            }
        };
        for (t, part) in self.scene.triangle_part.iter().enumerate() {
            let [Some(a), Some(b), Some(c)] = [0, 1, 2].map(|k| self.vertices[3 * t + k]) else { continue };
            if let Some(depth) = depth_in_triangle(q, a, b, c) {
                offer(depth, *part);
            }
        }
        for (s, sprite) in self.sprites.iter().enumerate() {
            if let Some((c, r)) = sprite
                && (q - c.truncate()).length() <= *r
            {
                offer(c.z, Part::Particle(self.scene.point_particle[s]));
            }
        }
        best.map(|(_, p)| p)
    }
}

/// The depth at `q` of the screen triangle `a b c` (pixels, depth in z), if
/// `q` lies in it (either winding).
fn depth_in_triangle(q: glam::Vec2, a: Vec3, b: Vec3, c: Vec3) -> Option<f32> {
    let (a2, b2, c2) = (a.truncate(), b.truncate(), c.truncate());
    let area = (b2 - a2).perp_dot(c2 - a2);
    if area.abs() < 1e-12 {
        return None;
    }
    let u = (c2 - b2).perp_dot(q - b2) / area;
    let v = (a2 - c2).perp_dot(q - c2) / area;
    let w = 1.0 - u - v;
    (u >= 0.0 && v >= 0.0 && w >= 0.0).then_some(u * a.z + v * b.z + w * c.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::scene::{MeshVertex, PointInstance};
    use crate::render::{Camera, ViewPreset};

    fn triangle(z: f32) -> [MeshVertex; 3] {
        [[-1.0, -1.0, z], [1.0, -1.0, z], [0.0, 1.0, z]].map(|position| MeshVertex {
            position,
            normal: [0.0, 0.0, 1.0],
            colour: [0; 4],
        })
    }

    #[test]
    fn the_nearest_triangle_or_particle_under_the_pixel_is_picked() {
        // Two triangles facing the front camera, element 7 in front of element 3;
        // a particle off to the right.
        let mut scene = Scene::default();
        scene.triangles.extend(triangle(0.0));
        scene.triangles.extend(triangle(0.5));
        scene.triangle_part = vec![Part::Element(3), Part::Element(7)];
        scene.points.push(PointInstance { centre: [1.6, 0.0, 0.0], radius: 0.2, colour: [0; 4] });
        scene.point_particle.push(11);
        let camera = Camera::fit([-2.0, -2.0, 0.0], [2.0, 2.0, 0.5], ViewPreset::Front, 1.0);
        let size = [200.0, 200.0];
        let picker = Picker::new(&scene, &camera, size);
        let m = camera.view_projection(1.0);
        let pixel = |p: Vec3| {
            let n = m.project_point3(p);
            [(n.x + 1.0) * 100.0, (1.0 - n.y) * 100.0]
        };
        assert_eq!(picker.pick(pixel(Vec3::new(0.0, 0.0, 0.5))), Some(Part::Element(7)));
        assert_eq!(picker.pick(pixel(Vec3::new(1.6, 0.0, 0.0))), Some(Part::Particle(11)));
        assert_eq!(picker.pick(pixel(Vec3::new(-1.8, 1.8, 0.0))), None);
    }
}
