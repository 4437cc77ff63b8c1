//! Crack-face stencils: the nodal weights that move a crack triangle's vertices
//! with the body on each side of the crack, so a viewer draws the opening.

use crate::math::{self, Vec3};

/// The weights that move one crack triangle's vertices with the body, per side.
#[derive(Clone, Debug, PartialEq)]
pub struct CrackFaceStencil {
    /// The crack's id.
    pub crack: u32,
    /// The triangle in the reference configuration (m).
    pub triangle: [Vec3; 3],
    /// `(node, weight)` lists: vertices 0, 1, 2 on the `+` side, then on the `-` side.
    /// Empty where the approximation failed (the displacement is then NaN).
    pub weights: [Vec<(u32, f64)>; 6],
}

/// `sum w_i u_i` over a stencil (NaN for an empty one).
pub fn stencil_displacement(weights: &[(u32, f64)], u: &[Vec3]) -> Vec3 {
    if weights.is_empty() {
        return [f64::NAN; 3];
    }
    let mut d = [0.0; 3];
    for &(node, w) in weights {
        d = math::add(d, math::scale(u[node as usize], w));
    }
    d
}
