//! The plane-hexahedron cut (Eqs. 33-34): the intersections of a plane with the 12
//! edges of an element, ordered around a point of the plane inside the element, and
//! the triangle fan through that point.

use super::front::FrontSegment;
use crate::element::HEX_FACES;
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
            (math::atan2(math::dot(d, e2), math::dot(d, e1)), i)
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

/// An element cut for a crack: its triangles and the front segments they leave.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ElementCut {
    /// The fan of the cut polygon (reference coordinates, m).
    pub triangles: Vec<[Vec3; 3]>,
    /// The polygon's edges on faces with an element across them, except face
    /// `from`: where the crack can grow next.
    pub front: Vec<FrontSegment>,
}

/// The faces (indices into `HEX_FACES`) a polygon point lies on: the two faces of
/// its edge, or the three faces of its corner.
fn faces_of(tag: usize) -> Vec<usize> {
    let nodes: Vec<usize> = if tag < 12 { HEX_EDGES[tag].to_vec() } else { vec![tag - 8] };
    (0..6).filter(|&f| nodes.iter().all(|n| HEX_FACES[f].contains(n))).collect()
}

/// Cuts element `element` (corners `x`, face neighbours `neighbours`, `u32::MAX`
/// on the free surface) by the plane through `centre` normal to `normal`, the
/// crack arriving through face `from` (`None` for an initiation). The front
/// segments are dated `born` (s). `None` when the plane misses the element.
pub(crate) fn cut_element(
    element: u32,
    x: &[Vec3; 8],
    neighbours: &[u32; 6],
    centre: Vec3,
    normal: Vec3,
    from: Option<usize>,
    born: f64,
) -> Option<ElementCut> {
    let poly = cut_hexahedron(x, centre, normal)?;
    let n = poly.points.len();
    let mut front = Vec::new();
    for i in 0..n {
        let j = (i + 1) % n;
        let (fa, fb) = (faces_of(poly.on[i]), faces_of(poly.on[j]));
        let common: Vec<usize> = fa.into_iter().filter(|f| fb.contains(f)).collect();
        if common.len() != 1 || Some(common[0]) == from {
            continue;
        }
        let next = neighbours[common[0]];
        if next == u32::MAX {
            continue;
        }
        let (a, b) = (poly.points[i], poly.points[j]);
        let mut t = math::cross(poly.normal, math::sub(b, a));
        let m = math::scale(math::add(a, b), 0.5);
        if math::dot(t, math::sub(m, centre)) < 0.0 {
            t = math::scale(t, -1.0);
        }
        let outward = math::scale(t, 1.0 / math::norm(t));
        front.push(FrontSegment { a, b, element, next, outward, active: true, born, speed: 0.0 });
    }
    Some(ElementCut { triangles: poly.triangles(), front })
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

    #[test]
    fn a_cut_leaves_front_segments_only_where_an_element_is_across() {
        // Face order of HEX_FACES: z-, z+, y-, x+, y+, x- (see element::HEX_FACES).
        let all = [7, 7, 7, 7, 7, 7];
        let cut = cut_element(0, &cube(), &all, [0.5; 3], [0.0, 1.0, 0.0], None, 2.0).expect("cuts");
        assert_eq!(cut.triangles.len(), 4);
        // A y-normal plane crosses the four faces that are not y faces.
        assert_eq!(cut.front.len(), 4);
        for s in &cut.front {
            assert_eq!((s.element, s.next, s.born, s.active), (0, 7, 2.0, true));
            let mid = math::scale(math::add(s.a, s.b), 0.5);
            assert!(math::dot(s.outward, math::sub(mid, [0.5; 3])) > 0.0, "outward points away from the centre");
            assert!(s.outward[1].abs() < 1e-15, "in the plane");
        }
        let free = [u32::MAX; 6];
        assert!(cut_element(0, &cube(), &free, [0.5; 3], [0.0, 1.0, 0.0], None, 0.0).expect("cuts").front.is_empty());
    }
}
