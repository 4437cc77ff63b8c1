//! The 8-node trilinear hexahedron: shape functions, 2x2x2 Gauss quadrature and the
//! reference-configuration gradients that the total-Lagrangian kernel stores.
//!
//! Node order is the one of Abaqus C3D8, LS-DYNA solids and VTK_HEXAHEDRON: nodes
//! 0-3 go counter-clockwise around the face `zeta = -1`, nodes 4-7 around `zeta = +1`.

use crate::math::{self, Mat3, Vec3};

/// Isoparametric coordinates of the 8 nodes.
pub const NODE_XI: [[f64; 3]; 8] = [
    [-1.0, -1.0, -1.0],
    [1.0, -1.0, -1.0],
    [1.0, 1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
    [1.0, -1.0, 1.0],
    [1.0, 1.0, 1.0],
    [-1.0, 1.0, 1.0],
];

/// Local node indices of the 6 faces, ordered so the normal points out of the element.
pub const HEX_FACES: [[usize; 4]; 6] =
    [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]];

const G: f64 = 0.577_350_269_189_625_8; // 1 / sqrt(3)

/// The 2x2x2 Gauss points (all weights are 1), in the order of [`NODE_XI`].
pub const GAUSS_POINTS: [[f64; 3]; 8] =
    [[-G, -G, -G], [G, -G, -G], [G, G, -G], [-G, G, -G], [-G, -G, G], [G, -G, G], [G, G, G], [-G, G, G]];

/// Trilinear shape functions `N_I(xi) = (1 + xi xi_I)(1 + eta eta_I)(1 + zeta zeta_I) / 8`.
pub fn shape_functions(xi: Vec3) -> [f64; 8] {
    let mut n = [0.0; 8];
    for (a, c) in NODE_XI.iter().enumerate() {
        n[a] = 0.125 * (1.0 + xi[0] * c[0]) * (1.0 + xi[1] * c[1]) * (1.0 + xi[2] * c[2]);
    }
    n
}

/// Gradients of the shape functions with respect to `xi`.
pub fn shape_gradients_xi(xi: Vec3) -> [Vec3; 8] {
    let mut g = [[0.0; 3]; 8];
    for (a, c) in NODE_XI.iter().enumerate() {
        let (p, q, r) = (1.0 + xi[0] * c[0], 1.0 + xi[1] * c[1], 1.0 + xi[2] * c[2]);
        g[a] = [0.125 * c[0] * q * r, 0.125 * p * c[1] * r, 0.125 * p * q * c[2]];
    }
    g
}

/// Jacobian `J_ij = dX_i / dxi_j` of the map from `xi` to `X` at a point.
pub fn jacobian(x: &[Vec3; 8], xi: Vec3) -> Mat3 {
    let dn = shape_gradients_xi(xi);
    let mut j = [[0.0; 3]; 3];
    for a in 0..8 {
        for r in 0..3 {
            for c in 0..3 {
                j[r][c] += x[a][r] * dn[a][c];
            }
        }
    }
    j
}

/// Why an element's geometry is not usable.
#[derive(Clone, Debug, PartialEq)]
pub enum BadElement {
    /// Two corners are the same node (a collapsed hexahedron).
    RepeatedNode(usize),
    /// The Jacobian determinant is zero or negative somewhere (inverted or flat).
    NonPositiveJacobian {
        /// The smallest determinant found at the corners and Gauss points.
        min_det: f64,
    },
    /// Its size or volume is not a finite number (coordinates near the limit
    /// of floating point, such as 1e308).
    Overflow,
}

impl std::fmt::Display for BadElement {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BadElement::RepeatedNode(a) => {
                write!(f, "degenerate element: node {} appears twice in its connectivity", a + 1)
            }
            BadElement::NonPositiveJacobian { min_det } => write!(
                f,
                "inverted or degenerate element: Jacobian determinant {min_det:.3e} <= 0 \
                 (check the node order: 1-4 counter-clockwise around one face, 5-8 above them)"
            ),
            BadElement::Overflow => {
                write!(
                    f,
                    "element too large: its size or volume overflows floating point (check the coordinates' units)"
                )
            }
        }
    }
}

/// Checks an element: distinct nodes and a positive Jacobian at every corner and Gauss point.
pub fn check_element(conn: &[u32; 8], x: &[Vec3; 8]) -> Result<(), BadElement> {
    for a in 0..8 {
        if conn[..a].contains(&conn[a]) {
            return Err(BadElement::RepeatedNode(a));
        }
    }
    let scale = {
        let d = math::sub(x[6], x[0]);
        {
            let l2 = math::dot(d, d);
            (l2 * l2.sqrt()).max(f64::MIN_POSITIVE)
        }
    };
    let mut min_det = f64::INFINITY;
    for xi in NODE_XI.iter().chain(GAUSS_POINTS.iter()) {
        let det = math::det(&jacobian(x, *xi));
        if !det.is_finite() {
            return Err(BadElement::Overflow);
        }
        min_det = min_det.min(det);
    }
    if !scale.is_finite() {
        return Err(BadElement::Overflow);
    }
    // Relative to the element's size, so a tiny but valid element passes.
    if !(min_det > 1e-12 * scale) {
        return Err(BadElement::NonPositiveJacobian { min_det });
    }
    Ok(())
}

/// Reference gradients `dN_I/dX` at the 8 Gauss points and the Gauss weights times
/// `det J` (the reference volume each point stands for).
pub fn reference_gradients(x: &[Vec3; 8]) -> Option<([[Vec3; 8]; 8], [f64; 8])> {
    let mut grads = [[[0.0; 3]; 8]; 8];
    let mut dv = [0.0; 8];
    for (q, xi) in GAUSS_POINTS.iter().enumerate() {
        let (jinv, d) = math::inverse(&jacobian(x, *xi))?;
        if d <= 0.0 {
            return None;
        }
        let dn = shape_gradients_xi(*xi);
        for a in 0..8 {
            // dN/dX_i = sum_j dN/dxi_j dxi_j/dX_i, with dxi/dX = J^-1.
            for i in 0..3 {
                grads[q][a][i] = dn[a][0] * jinv[0][i] + dn[a][1] * jinv[1][i] + dn[a][2] * jinv[2][i];
            }
        }
        dv[q] = d;
    }
    Some((grads, dv))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_cube() -> [Vec3; 8] {
        NODE_XI.map(|c| [0.5 * (c[0] + 1.0), 0.5 * (c[1] + 1.0), 0.5 * (c[2] + 1.0)])
    }

    #[test]
    fn shape_functions_are_a_partition_of_unity_and_interpolate_nodes() {
        let n = shape_functions([0.3, -0.2, 0.7]);
        assert!((n.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        for (a, xi) in NODE_XI.iter().enumerate() {
            let n = shape_functions(*xi);
            for (b, v) in n.iter().enumerate() {
                assert_eq!(*v, if a == b { 1.0 } else { 0.0 });
            }
        }
    }

    #[test]
    fn unit_cube_has_unit_volume_and_exact_gradients_of_linear_fields() {
        let x = unit_cube();
        let (g, dv) = reference_gradients(&x).expect("valid");
        assert!((dv.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        // Gradient of the field f = X: sum_I X_I (x) dN_I/dX = identity.
        for gq in &g {
            for i in 0..3 {
                for j in 0..3 {
                    let s: f64 = (0..8).map(|a| x[a][i] * gq[a][j]).sum();
                    assert!((s - if i == j { 1.0 } else { 0.0 }).abs() < 1e-14);
                }
            }
        }
    }

    #[test]
    fn inverted_and_collapsed_elements_are_rejected() {
        let mut x = unit_cube();
        let conn = [0, 1, 2, 3, 4, 5, 6, 7];
        assert_eq!(check_element(&conn, &x), Ok(()));
        x.swap(4, 0);
        x.swap(5, 1);
        x.swap(6, 2);
        x.swap(7, 3);
        assert!(matches!(check_element(&conn, &x), Err(BadElement::NonPositiveJacobian { .. })));
        assert_eq!(check_element(&[0, 1, 2, 3, 4, 5, 6, 4], &unit_cube()), Err(BadElement::RepeatedNode(7)));
    }
}
