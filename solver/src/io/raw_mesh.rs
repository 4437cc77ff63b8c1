//! What the mesh readers share: ids as written in the file, with line numbers, turned
//! into a checked [`Mesh`] of indices.

use crate::element::hex8::check_element;
use crate::mesh::Mesh;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// A mesh file that cannot be used, with the place and the reason.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{}: {reason}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct MeshFileError {
    /// The file.
    pub path: PathBuf,
    /// 1-based line number, when the problem is on one line.
    pub line: Option<usize>,
    /// What is wrong, naming the offending value.
    pub reason: String,
}

impl MeshFileError {
    /// Builds an error.
    pub fn new(path: &Path, line: Option<usize>, reason: impl Into<String>) -> Self {
        MeshFileError { path: path.to_path_buf(), line, reason: reason.into() }
    }
}

/// A set as the file lists it: ids and the line each came from.
#[derive(Default)]
pub(crate) struct RawSet {
    pub ids: Vec<(u64, usize)>,
}

/// A mesh as the file writes it.
#[derive(Default)]
pub(crate) struct RawMesh {
    pub nodes: Vec<(u64, [f64; 3], usize)>,
    pub elements: Vec<(u64, [u64; 8], usize)>,
    pub node_sets: BTreeMap<String, RawSet>,
    pub element_sets: BTreeMap<String, RawSet>,
}

impl RawMesh {
    /// Resolves ids to indices and checks every element.
    pub fn finish(self, path: &Path) -> Result<Mesh, MeshFileError> {
        let err = |line: usize, r: String| MeshFileError::new(path, Some(line), r);
        let mut node_index = HashMap::with_capacity(self.nodes.len());
        let mut mesh = Mesh::default();
        for (id, x, line) in &self.nodes {
            if node_index.insert(*id, mesh.nodes.len() as u32).is_some() {
                return Err(err(*line, format!("node {id} is defined twice")));
            }
            mesh.nodes.push(*x);
        }
        if self.elements.is_empty() {
            return Err(MeshFileError::new(path, None, "no hexahedral elements found"));
        }
        let mut elem_index = HashMap::with_capacity(self.elements.len());
        for (id, conn, line) in &self.elements {
            if elem_index.insert(*id, mesh.elements.len() as u32).is_some() {
                return Err(err(*line, format!("element {id} is defined twice")));
            }
            let mut c = [0u32; 8];
            for (a, n) in conn.iter().enumerate() {
                c[a] =
                    *node_index.get(n).ok_or_else(|| err(*line, format!("element {id} refers to unknown node {n}")))?;
            }
            let x = c.map(|n| mesh.nodes[n as usize]);
            check_element(&c, &x).map_err(|b| err(*line, format!("element {id}: {b}")))?;
            mesh.elements.push(c);
        }
        for (name, set) in self.node_sets {
            let mut v = Vec::with_capacity(set.ids.len());
            for (id, line) in set.ids {
                v.push(*node_index.get(&id).ok_or_else(|| err(line, format!("set {name}: unknown node {id}")))?);
            }
            mesh.insert_node_set(&name, v);
        }
        for (name, set) in self.element_sets {
            let mut v = Vec::with_capacity(set.ids.len());
            for (id, line) in set.ids {
                v.push(*elem_index.get(&id).ok_or_else(|| err(line, format!("set {name}: unknown element {id}")))?);
            }
            mesh.insert_element_set(&name, v);
        }
        Ok(mesh)
    }
}

/// Parses an integer id field, naming it in the error.
pub(crate) fn parse_id(field: &str, what: &str) -> Result<u64, String> {
    let t = field.trim();
    t.parse::<u64>().map_err(|_| format!("{what}: expected a positive integer, found '{t}'"))
}

/// Parses a real field (Fortran `d` exponents accepted), naming it in the error.
pub(crate) fn parse_real(field: &str, what: &str) -> Result<f64, String> {
    let t = field.trim();
    let v = t.replace(['d', 'D'], "e").parse::<f64>().map_err(|_| format!("{what}: expected a number, found '{t}'"))?;
    if v.is_finite() { Ok(v) } else { Err(format!("{what}: '{t}' is not finite")) }
}
