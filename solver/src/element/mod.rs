//! Finite elements: the trilinear hexahedron, its quadrature and its explicit kernel.

pub(crate) mod critical;
pub(crate) mod hex8;
pub(crate) mod kernel;

pub use hex8::{GAUSS_POINTS, HEX_FACES, NODE_XI, shape_functions, shape_gradients_xi};
pub use kernel::{Lanes, Volumetric};
