//! VTK XML output for ParaView: `.vtu` unstructured grids (ASCII) and a `.pvd`
//! collection that indexes them by time. Every file is written atomically.

use super::write_atomic;
use crate::math::Vec3;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A named data array: `values.len() == components * count`.
pub struct Field<'a> {
    /// Array name as ParaView shows it.
    pub name: &'a str,
    /// Components per point or cell (1 scalar, 3 vector, 6 symmetric tensor).
    pub components: usize,
    /// The values, point- or cell-major.
    pub values: &'a [f64],
}

/// VTK cell kinds this writer emits.
#[derive(Clone, Copy, Debug)]
pub enum Cells<'a> {
    /// 8-node hexahedra (VTK_HEXAHEDRON, same node order as ours).
    Hex(&'a [[u32; 8]]),
    /// One vertex cell per point (VTK_VERTEX), for particles.
    Vertices,
    /// Triangles (VTK_TRIANGLE), for crack surfaces.
    Triangles(&'a [[u32; 3]]),
}

fn data_array(out: &mut String, f: &Field) {
    let _ = writeln!(
        out,
        "<DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"ascii\">",
        f.name, f.components
    );
    for chunk in f.values.chunks(f.components.max(1)) {
        for v in chunk {
            let _ = write!(out, "{v:e} ");
        }
        out.push('\n');
    }
    out.push_str("</DataArray>\n");
}

/// Writes one `.vtu` file; a comment after the XML declaration names the unit
/// system of its coordinates and fields (VTK itself has no units).
pub fn write_vtu(
    path: &Path,
    units: crate::units::UnitSystem,
    points: &[Vec3],
    cells: Cells,
    point_data: &[Field],
    cell_data: &[Field],
) -> std::io::Result<()> {
    let (n_cells, per, vtk_type) = match cells {
        Cells::Hex(h) => (h.len(), 8, 12),
        Cells::Vertices => (points.len(), 1, 1),
        Cells::Triangles(t) => (t.len(), 3, 5),
    };
    let mut s = String::with_capacity(64 * (points.len() + n_cells));
    s.push_str("<?xml version=\"1.0\"?>\n");
    let _ = writeln!(s, "<!-- spgcrack, units: {} -->", units.describe());
    s.push_str("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<UnstructuredGrid>\n");
    let _ = writeln!(s, "<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">", points.len(), n_cells);
    s.push_str("<Points>\n");
    let flat: Vec<f64> = points.iter().flatten().copied().collect();
    data_array(&mut s, &Field { name: "Points", components: 3, values: &flat });
    s.push_str("</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    match cells {
        Cells::Hex(h) => {
            for c in h {
                for n in c {
                    let _ = write!(s, "{n} ");
                }
                s.push('\n');
            }
        }
        Cells::Vertices => {
            for n in 0..points.len() {
                let _ = writeln!(s, "{n}");
            }
        }
        Cells::Triangles(t) => {
            for c in t {
                let _ = writeln!(s, "{} {} {}", c[0], c[1], c[2]);
            }
        }
    }
    s.push_str("</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    for c in 0..n_cells {
        let _ = writeln!(s, "{}", (c + 1) * per);
    }
    s.push_str("</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    for _ in 0..n_cells {
        let _ = writeln!(s, "{vtk_type}");
    }
    s.push_str("</DataArray>\n</Cells>\n<PointData>\n");
    for f in point_data {
        data_array(&mut s, f);
    }
    s.push_str("</PointData>\n<CellData>\n");
    for f in cell_data {
        data_array(&mut s, f);
    }
    s.push_str("</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    write_atomic(path, s.as_bytes())
}

/// Writes a parallel unstructured grid (`.pvtu`): the `pieces` (`.vtu` files
/// relative to it, one per MPI rank), each with the point and cell arrays
/// named in `point_data` and `cell_data` (name, components; all `Float64`),
/// as [`write_vtu`] writes them. Points on a domain's edge are in every piece
/// that touches them.
pub fn write_pvtu(
    path: &Path,
    units: crate::units::UnitSystem,
    pieces: &[String],
    point_data: &[(&str, usize)],
    cell_data: &[(&str, usize)],
) -> std::io::Result<()> {
    let mut s = String::from("<?xml version=\"1.0\"?>\n");
    let _ = writeln!(s, "<!-- spgcrack, units: {} -->", units.describe());
    s.push_str("<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<PUnstructuredGrid GhostLevel=\"0\">\n");
    let arrays = |s: &mut String, tag: &str, list: &[(&str, usize)]| {
        let _ = writeln!(s, "<{tag}>");
        for (name, components) in list {
            let _ = writeln!(s, "<PDataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"{components}\"/>");
        }
        let _ = writeln!(s, "</{tag}>");
    };
    arrays(&mut s, "PPointData", point_data);
    arrays(&mut s, "PCellData", cell_data);
    s.push_str("<PPoints>\n<PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>\n</PPoints>\n");
    for p in pieces {
        let _ = writeln!(s, "<Piece Source=\"{p}\"/>");
    }
    s.push_str("</PUnstructuredGrid>\n</VTKFile>\n");
    write_atomic(path, s.as_bytes())
}

/// A `.pvd` collection, rewritten (atomically) each time a dataset is added.
pub struct PvdWriter {
    path: PathBuf,
    entries: Vec<(f64, usize, String)>,
}

impl PvdWriter {
    /// A collection at `path`; dataset file names are stored relative to its folder.
    pub fn new(path: PathBuf) -> Self {
        PvdWriter { path, entries: Vec::new() }
    }

    /// Number of datasets added so far.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether no dataset was added yet.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Adds the dataset `file` (relative to the collection) as part `part` at `time`.
    pub fn add(&mut self, time: f64, part: usize, file: &str) -> std::io::Result<()> {
        self.entries.push((time, part, file.to_string()));
        let mut s =
            String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n");
        for (t, p, f) in &self.entries {
            let _ = writeln!(s, "<DataSet timestep=\"{t:e}\" part=\"{p}\" file=\"{f}\"/>");
        }
        s.push_str("</Collection>\n</VTKFile>\n");
        write_atomic(&self.path, s.as_bytes())
    }
}
