//! The final crack surfaces of a run: `cracks_reference.{obj,vtu}` (the triangles as
//! stored, reference configuration) and `cracks_deformed.{obj,vtu}` (both faces of
//! every triangle, each placed by the approximation of its own side, so the
//! opening shows). All written atomically.

use solver::Simulation;
use solver::io::{Cells, Field, write_atomic, write_vtu};
use solver::math::Vec3;
use std::fmt::Write as _;
use std::path::Path;

fn obj(triangles: &[[Vec3; 3]]) -> String {
    let mut s = String::from("# spgcrack crack surfaces\n");
    for t in triangles {
        for v in t {
            let _ = writeln!(s, "v {:e} {:e} {:e}", v[0], v[1], v[2]);
        }
    }
    for i in 0..triangles.len() {
        let b = 3 * i + 1;
        let _ = writeln!(s, "f {} {} {}", b, b + 1, b + 2);
    }
    s
}

fn vtu(path: &Path, units: solver::units::UnitSystem, triangles: &[[Vec3; 3]], ids: &[f64]) -> std::io::Result<()> {
    let points: Vec<Vec3> = triangles.iter().flatten().copied().collect();
    let cells: Vec<[u32; 3]> = (0..triangles.len() as u32).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
    write_vtu(
        path,
        units,
        &points,
        Cells::Triangles(&cells),
        &[],
        &[Field { name: "crack", components: 1, values: ids }],
    )
}

/// Writes the four files into `dir`.
pub(crate) fn write(dir: &Path, sim: &Simulation) -> std::io::Result<()> {
    let mut reference = Vec::new();
    let mut ref_ids = Vec::new();
    for c in &sim.state.cracks {
        reference.extend_from_slice(&c.triangles);
        ref_ids.extend(std::iter::repeat_n(c.id as f64, c.triangles.len()));
    }
    let mut deformed = Vec::new();
    let mut def_ids = Vec::new();
    for (id, plus, minus) in sim.deformed_crack_faces() {
        deformed.push(plus);
        // The other face with the opposite orientation.
        deformed.push([minus[0], minus[2], minus[1]]);
        def_ids.extend([id as f64, id as f64]);
    }
    write_atomic(&dir.join("cracks_reference.obj"), obj(&reference).as_bytes())?;
    write_atomic(&dir.join("cracks_deformed.obj"), obj(&deformed).as_bytes())?;
    vtu(&dir.join("cracks_reference.vtu"), sim.model.units, &reference, &ref_ids)?;
    vtu(&dir.join("cracks_deformed.vtu"), sim.model.units, &deformed, &def_ids)
}
