//! The plane-hexahedron cut (Eqs. 33-34): the intersections of a plane with the 12
//! edges of an element, ordered around a point of the plane inside the element, and
//! the triangle fan through that point.

use crate::math::{self, Vec3};

/// The 12 edges of a hexahedron as local node pairs.
pub const HEX_EDGES: [[usize; 2]; 12] =
    [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4], [0, 4], [1, 5], [2, 6], [3, 7]];

/// A plane section of an element.
#[derive(Clone, Debug, PartialEq)]
pub struct CutPolygon {
    /// The section's corners, ordered counter-clockwise about the normal (3 to 6;
    /// more only for strongly warped elements).
    pub points: Vec<Vec3>,
    /// For each point, the edge (index into [`HEX_EDGES`]) it lies on, or the
    /// corner `8 + a` when it was snapped onto corner `a`.
    pub on: Vec<usize>,
    /// The fan's centre (the point the plane was given through).
    pub centre: Vec3,
    /// The unit normal.
    pub normal: Vec3,
}

impl CutPolygon {
    /// The triangle fan `(centre, p_i, p_{i+1})`.
    pub fn triangles(&self) -> Vec<[Vec3; 3]> {
        let n = self.points.len();
        (0..n).map(|i| [self.centre, self.points[i], self.points[(i + 1) % n]]).collect()
    }

    /// Area of the polygon by the shoelace formula about its first point (m^2),
    /// independent of the fan's centre.
    pub fn area(&self) -> f64 {
        let p0 = self.points[0];
        let mut s = [0.0; 3];
        for w in self.points[1..].windows(2) {
            s = math::add(s, math::cross(math::sub(w[0], p0), math::sub(w[1], p0)));
        }
        0.5 * math::dot(s, self.normal).abs()
    }
}

/// Cuts the hexahedron with corners `x` by the plane through `centre` with normal
/// `normal`. Intersections within `1e-9` of the element's size from a corner snap to
/// the corner, and coincident points are merged, so no sliver or duplicate appears.
/// `None` when the plane misses the element or touches it in fewer than 3 points.
pub fn cut_hexahedron(x: &[Vec3; 8], centre: Vec3, normal: Vec3) -> Option<CutPolygon> {
    let nl = math::norm(normal);
    if !(nl > 0.0) {
        return None;
    }
    let n = math::scale(normal, 1.0 / nl);
    let size = math::norm(math::sub(x[6], x[0])).max(math::norm(math::sub(x[7], x[1])));
    let tol = 1e-9 * size;
    let s: [f64; 8] = std::array::from_fn(|a| math::dot(math::sub(x[a], centre), n));
    let mut points: Vec<Vec3> = Vec::with_capacity(6);
    let mut on: Vec<usize> = Vec::with_capacity(6);
    let mut push = |p: Vec3, tag: usize| {
        if points.iter().all(|q| math::norm(math::sub(*q, p)) > tol) {
            points.push(p);
            on.push(tag);
        }
    };
    for (k, &[a, b]) in HEX_EDGES.iter().enumerate() {
        let (sa, sb) = (s[a], s[b]);
        if sa.abs() <= tol {
            push(x[a], 8 + a);
        }
        if sb.abs() <= tol {
            push(x[b], 8 + b);
        }
        if (sa > tol && sb < -tol) || (sa < -tol && sb > tol) {
            let lambda = sa / (sa - sb);
            push(math::add(x[a], math::scale(math::sub(x[b], x[a]), lambda)), k);
        }
    }
    if points.len() < 3 {
        return None;
    }
    // Order about the centre in the plane.
    let e1 = {
        let t = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
        let c = math::cross(n, t);
        math::scale(c, 1.0 / math::norm(c))
    };
    let e2 = math::cross(n, e1);
    let mut order: Vec<(f64, usize)> = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let d = math::sub(*p, centre);
            (math::dot(d, e2).atan2(math::dot(d, e1)), i)
        })
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0));
    Some(CutPolygon {
        points: order.iter().map(|&(_, i)| points[i]).collect(),
        on: order.iter().map(|&(_, i)| on[i]).collect(),
        centre,
        normal: n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> [Vec3; 8] {
        crate::element::NODE_XI.map(|c| [0.5 * (c[0] + 1.0), 0.5 * (c[1] + 1.0), 0.5 * (c[2] + 1.0)])
    }

    #[test]
    fn an_axis_plane_cuts_a_cube_in_a_unit_square() {
        let p = cut_hexahedron(&cube(), [0.5, 0.3, 0.6], [0.0, 0.0, 1.0]).expect("cuts");
        assert_eq!(p.points.len(), 4);
        assert!((p.area() - 1.0).abs() < 1e-14);
        let fan: f64 = p
            .triangles()
            .iter()
            .map(|t| 0.5 * math::norm(math::cross(math::sub(t[1], t[0]), math::sub(t[2], t[0]))))
            .sum();
        assert!((fan - 1.0).abs() < 1e-14);
    }

    #[test]
    fn the_diagonal_plane_gives_a_hexagon_and_a_corner_plane_snaps() {
        let p = cut_hexahedron(&cube(), [0.5; 3], [1.0, 1.0, 1.0]).expect("cuts");
        assert_eq!(p.points.len(), 6);
        // Regular hexagon of side sqrt(2)/2: area 3 sqrt(3)/2 * s^2.
        assert!((p.area() - 3.0 * 3f64.sqrt() / 4.0).abs() < 1e-12);
        // Through corners 1, 3, 4 (x + y + z = 1): a triangle with its corners snapped.
        let t = cut_hexahedron(&cube(), [1.0 / 3.0; 3], [1.0, 1.0, 1.0]).expect("cuts");
        assert_eq!(t.points.len(), 3);
        assert!(t.on.iter().all(|&k| k >= 8), "{:?}", t.on);
        assert!(cut_hexahedron(&cube(), [2.0, 0.0, 0.0], [1.0, 0.0, 0.0]).is_none());
    }
}
