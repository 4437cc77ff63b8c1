//! Smoothed Particle Galerkin enrichment (METHOD.md sections 3 and 4): patches of
//! particles that replace an element's Gauss points, their GMF shape functions,
//! the stabilized direct nodal integration kernel, and the switch from a hexahedron
//! to a patch.

pub(crate) mod kernel;
pub(crate) mod patch;
pub(crate) mod stencils;
pub(crate) mod symmetry;
pub(crate) mod visibility;
