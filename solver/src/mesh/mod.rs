//! Meshes of 8-node hexahedra: the data, its checks, and the structured generators
//! of the benchmarks. File import lives in `io`.

mod generate;

pub use generate::{BarsParams, BlockParams, MAX_GENERATED_ELEMENTS, PlateParams};

use crate::element::hex8::{BadElement, check_element};
use crate::math::Vec3;
use std::collections::BTreeMap;

/// A hexahedral mesh in the reference configuration (struct of arrays).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Reference coordinates of the nodes.
    pub nodes: Vec<Vec3>,
    /// Connectivity: 8 node indices per element, in hex8 order.
    pub elements: Vec<[u32; 8]>,
    /// Named node sets (node indices, sorted, unique), used by boundary conditions.
    pub node_sets: BTreeMap<String, Vec<u32>>,
    /// Named element sets (element indices, sorted, unique).
    pub element_sets: BTreeMap<String, Vec<u32>>,
}

impl Mesh {
    /// The reference coordinates of an element's corners.
    pub fn element_coords(&self, e: usize) -> [Vec3; 8] {
        self.elements[e].map(|n| self.nodes[n as usize])
    }

    /// Checks every element; the first bad one is returned with its index.
    pub fn check_elements(&self) -> Result<(), (usize, BadElement)> {
        for (e, conn) in self.elements.iter().enumerate() {
            check_element(conn, &self.element_coords(e)).map_err(|b| (e, b))?;
        }
        Ok(())
    }

    /// Smallest and largest reference coordinates.
    pub fn bounding_box(&self) -> (Vec3, Vec3) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in &self.nodes {
            for i in 0..3 {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        }
        (lo, hi)
    }

    /// Adds (or replaces) a node set, sorting and de-duplicating it.
    pub fn insert_node_set(&mut self, name: &str, mut nodes: Vec<u32>) {
        nodes.sort_unstable();
        nodes.dedup();
        self.node_sets.insert(name.to_string(), nodes);
    }

    /// Adds (or replaces) an element set, sorting and de-duplicating it.
    pub fn insert_element_set(&mut self, name: &str, mut elements: Vec<u32>) {
        elements.sort_unstable();
        elements.dedup();
        self.element_sets.insert(name.to_string(), elements);
    }

    /// Faces that belong to exactly one element (the free surface, including both
    /// faces of a zero-thickness notch), as `(element, local face)` pairs in element order.
    pub fn boundary_faces(&self) -> Vec<(u32, u8)> {
        use crate::element::HEX_FACES;
        let mut count: std::collections::HashMap<[u32; 4], u32> = std::collections::HashMap::new();
        let key = |conn: &[u32; 8], f: &[usize; 4]| {
            let mut k = f.map(|a| conn[a]);
            k.sort_unstable();
            k
        };
        for conn in &self.elements {
            for f in &HEX_FACES {
                *count.entry(key(conn, f)).or_insert(0) += 1;
            }
        }
        let mut out = Vec::new();
        for (e, conn) in self.elements.iter().enumerate() {
            for (i, f) in HEX_FACES.iter().enumerate() {
                if count[&key(conn, f)] == 1 {
                    out.push((e as u32, i as u8));
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_block_has_the_surface_faces_of_a_box() {
        let m = BlockParams { size: [3.0, 2.0, 1.0], cells: [3, 2, 1], origin: [0.0; 3] }.build();
        assert_eq!(m.elements.len(), 6);
        // 2 (3*2) + 2 (3*1) + 2 (2*1) faces.
        assert_eq!(m.boundary_faces().len(), 12 + 6 + 4);
        assert_eq!(m.check_elements(), Ok(()));
    }
}
