//! Cracks (METHOD.md section 5): element-local triangulated surfaces in the
//! reference configuration. This module holds the geometry; initiation and growth
//! build on it.

mod cut;
mod front;
pub(crate) mod growth;

pub use cut::{CutPolygon, HEX_EDGES, cut_hexahedron};
pub use front::{Crack, FrontSegment, triangle_area};
pub use growth::{CrackFaceStencil, stencil_displacement};
