//! Cracks (METHOD.md section 5) as plain data and the functions on it:
//! element-local triangulated surfaces in the reference configuration, the
//! plane cut of an element, the damage measures that decide initiation and
//! growth, and the kink limit. What calls them on a running simulation is
//! `simulation::cracks`.

pub(crate) mod cut;
pub(crate) mod damage;
mod front;
pub(crate) mod kink;
mod stencil;

pub use cut::{CutPolygon, HEX_EDGES, cut_hexahedron};
pub use front::{Crack, FrontSegment, point_segment_distance, triangle_area};
pub use stencil::{CrackFaceStencil, stencil_displacement};

/// `crack_of` value of an element no crack cuts.
pub(crate) const NO_CRACK: u32 = u32::MAX;
