//! The visibility criterion: a node is invisible from an evaluation point when the
//! segment between them crosses a crack triangle (reference configuration).

use crate::math::{self, Vec3};

/// Whether the open segment `a`-`b` crosses the triangle `t` (Moller-Trumbore).
/// Touching the triangle's plane at an end point does not count.
pub fn segment_crosses_triangle(a: Vec3, b: Vec3, t: &[Vec3; 3]) -> bool {
    let d = math::sub(b, a);
    let e1 = math::sub(t[1], t[0]);
    let e2 = math::sub(t[2], t[0]);
    let p = math::cross(d, e2);
    let det = math::dot(e1, p);
    let scale = math::norm(d) * math::norm(e1) * math::norm(e2);
    if det.abs() <= 1e-14 * scale {
        return false; // parallel to the plane
    }
    let inv = 1.0 / det;
    let s = math::sub(a, t[0]);
    let u = math::dot(s, p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let q = math::cross(s, e1);
    let v = math::dot(d, q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let t_param = math::dot(e2, q) * inv;
    t_param > 1e-12 && t_param < 1.0 - 1e-12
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
}
