//! The visibility criterion: a node is invisible from an evaluation point when the
//! segment between them crosses a crack triangle (reference configuration).

use crate::math::{self, Vec3};

/// Whether the segment `a`-`b` crosses the triangle `t`. Sides are half-open: a
/// point on the triangle's plane (within round-off) counts as on the side its
/// normal `(t1 - t0) x (t2 - t0)` points to, so an evaluation point or node that a
/// cut passes through belongs to one side and sees only that side, instead of
/// seeing across the crack from both. Where the segment meets the plane, the
/// triangle is closed (its edges and corners block), so a fan of triangles leaves
/// no gap along its shared edges.
pub fn segment_crosses_triangle(a: Vec3, b: Vec3, t: &[Vec3; 3]) -> bool {
    let e1 = math::sub(t[1], t[0]);
    let e2 = math::sub(t[2], t[0]);
    let n = math::cross(e1, e2);
    let ln = math::norm(n);
    if !(ln > 0.0) {
        return false; // degenerate triangle
    }
    let n = math::scale(n, 1.0 / ln);
    let tol = 1e-10 * (math::norm(e1) + math::norm(e2) + math::norm(math::sub(b, a)));
    let side = |p: Vec3| {
        let d = math::dot(math::sub(p, t[0]), n);
        if d.abs() <= tol { 0.0 } else { d }
    };
    let (da, db) = (side(a), side(b));
    if (da >= 0.0) == (db >= 0.0) {
        return false;
    }
    // The point where the segment meets the plane, in the triangle's coordinates.
    let x = math::add(a, math::scale(math::sub(b, a), da / (da - db)));
    let r = math::sub(x, t[0]);
    let (d11, d12, d22) = (math::dot(e1, e1), math::dot(e1, e2), math::dot(e2, e2));
    let (r1, r2) = (math::dot(r, e1), math::dot(r, e2));
    let det = d11 * d22 - d12 * d12;
    let u = (d22 * r1 - d12 * r2) / det;
    let v = (d11 * r2 - d12 * r1) / det;
    let eps = 1e-10;
    u >= -eps && v >= -eps && u + v <= 1.0 + eps
}

/// Whether `b` is visible from `a` past all `cracks`.
pub(crate) fn visible(a: Vec3, b: Vec3, cracks: &[[Vec3; 3]]) -> bool {
    cracks.iter().all(|t| !segment_crosses_triangle(a, b, t))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_segment_through_a_triangle_crosses_it_and_one_beside_it_does_not() {
        let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!(segment_crosses_triangle([0.2, 0.2, -1.0], [0.2, 0.2, 1.0], &t));
        assert!(!segment_crosses_triangle([0.8, 0.8, -1.0], [0.8, 0.8, 1.0], &t));
        assert!(!segment_crosses_triangle([0.2, 0.2, 0.5], [0.2, 0.2, 1.0], &t));
        assert!(!segment_crosses_triangle([0.2, 0.2, -1.0], [0.3, 0.3, -0.5], &t));
    }

    #[test]
    fn a_point_on_the_plane_sees_only_the_side_the_normal_points_to() {
        // Normal +z: a point on the plane belongs to the + side.
        let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let on = [0.2, 0.2, 1e-17];
        assert!(!segment_crosses_triangle(on, [0.3, 0.1, 1.0], &t));
        assert!(segment_crosses_triangle(on, [0.3, 0.1, -1.0], &t));
        assert!(segment_crosses_triangle([0.3, 0.1, -1.0], on, &t));
        // Through a shared edge of a fan and through a corner: blocked.
        assert!(segment_crosses_triangle([0.5, 0.5, -1.0], [0.5, 0.5, 1.0], &t));
        assert!(segment_crosses_triangle([0.0, 0.0, -1.0], [0.0, 0.0, 1.0], &t));
        // Beside the triangle in its plane, or outside it: not blocked.
        assert!(!segment_crosses_triangle([2.0, 0.0, 0.0], [3.0, 0.0, 0.0], &t));
        assert!(!segment_crosses_triangle([0.6, 0.6, -1.0], [0.6, 0.6, 1.0], &t));
    }
}
