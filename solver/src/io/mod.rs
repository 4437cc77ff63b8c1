//! Files in and out: mesh import (Abaqus/CalculiX `.inp`, LS-DYNA `.k`), node
//! lists (CSV), VTK output and the history CSV. None of it runs inside the step loop.

mod history;
mod inp;
mod kfile;
mod nodes_csv;
mod raw_mesh;
mod vtk;

pub use history::{HistoryWriter, units_comment};
pub use inp::read_inp;
pub use kfile::read_kfile;
pub use nodes_csv::{MAX_CSV_NODES, read_nodes_csv};
pub mod checkpoint;

pub use raw_mesh::MeshFileError;
pub use vtk::{Cells, Field, PvdWriter, write_pvtu, write_vtu};

use crate::mesh::Mesh;
use std::path::Path;

/// The extensions of the mesh files [`read_mesh_file`] reads: Abaqus/CalculiX
/// (`.inp`) and LS-DYNA (`.k`, `.key`, `.dyn`).
pub const MESH_EXTENSIONS: [&str; 4] = ["inp", "k", "key", "dyn"];

/// Reads a mesh file, choosing the format by extension (`.inp`, `.k`, `.key`, `.dyn`).
pub fn read_mesh_file(path: &Path) -> Result<Mesh, MeshFileError> {
    let text =
        std::fs::read_to_string(path).map_err(|e| MeshFileError::new(path, None, format!("cannot read: {e}")))?;
    read_mesh_text(&text, path)
}

/// Parses a mesh file's text, choosing the format by the extension of `path`
/// (which errors name): for meshes that arrive without a file system (the browser).
pub fn read_mesh_text(text: &str, path: &Path) -> Result<Mesh, MeshFileError> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let text = text.to_string();
    match ext.as_str() {
        "inp" => read_inp(&text, path),
        "k" | "key" | "dyn" => read_kfile(&text, path),
        _ => Err(MeshFileError::new(
            path,
            None,
            format!("unknown mesh format '.{ext}': expected .inp (Abaqus/CalculiX) or .k/.key/.dyn (LS-DYNA)"),
        )),
    }
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a
/// rename, so a reader never sees a half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}
