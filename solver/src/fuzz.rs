//! Fuzz targets: one entry point per input format, fed arbitrary bytes.
//!
//! Each returns `Ok` with a one-line description of the valid model (or node
//! list) it built, or `Err` with the refusal; neither may panic, hang or take
//! unbounded memory. cargo-fuzz runs them under libFuzzer (`fuzz/`, nightly),
//! and `tests/tests/fuzz.rs` runs them on stable as seeded property tests over
//! the corpus in `fuzz/corpus/`.

use crate::Model;
use crate::scenario::{self, MeshSpec};
use std::path::Path;

/// Memory a fuzzed model may take (B): models of up to about 19 000 elements
/// are built, larger ones must be refused by the estimate.
pub const FUZZ_MAX_MEMORY: u64 = 64 << 20;

/// Separates a scenario from its overrides in a fuzz input: the lines after it
/// are `--set` values, one per line.
pub const OVERRIDES_MARKER: &str = "\n#--set\n";

/// A scenario TOML with overrides: parsed, overridden, validated and, for a
/// generated mesh, built into a model within [`FUZZ_MAX_MEMORY`]. Mesh files
/// are not opened (the fuzzer must not read the file system).
pub fn scenario_toml(data: &[u8]) -> Result<String, String> {
    let text = std::str::from_utf8(data).map_err(|e| format!("fuzz.toml: not UTF-8: {e}"))?;
    let (toml, sets) = text.split_once(OVERRIDES_MARKER).unwrap_or((text, ""));
    let overrides: Vec<String> = sets.lines().filter(|l| !l.trim().is_empty()).map(str::to_owned).collect();
    let loaded = scenario::from_text(toml, "fuzz.toml".into(), None, &overrides).map_err(|e| e.to_string())?;
    if matches!(loaded.scenario.mesh.spec, MeshSpec::File { .. }) {
        return Ok("a valid scenario on a mesh file (not opened)".into());
    }
    let model = Model::new_within(&loaded, FUZZ_MAX_MEMORY).map_err(|e| e.to_string())?;
    describe(&model)
}

/// An Abaqus/CalculiX `.inp` text: parsed, and built into a model with the
/// tension bar's material when it has elements.
pub fn inp(data: &[u8]) -> Result<String, String> {
    mesh_file(data, "fuzz.inp")
}

/// An LS-DYNA `.k` text, as [`inp`].
pub fn kfile(data: &[u8]) -> Result<String, String> {
    mesh_file(data, "fuzz.k")
}

/// A node list CSV (`spgcrack shape-functions --nodes`): parsed, and the GMF
/// shape functions evaluated at the nodes' centroid, which must be finite and
/// sum to one.
pub fn nodes_csv(data: &[u8]) -> Result<String, String> {
    let text = std::str::from_utf8(data).map_err(|e| format!("fuzz.csv: not UTF-8: {e}"))?;
    let nodes = crate::io::read_nodes_csv(text, Path::new("fuzz.csv")).map_err(|e| e.to_string())?;
    let n = nodes.len() as f64;
    let c = [0, 1, 2].map(|k| nodes.iter().map(|p| p[k]).sum::<f64>() / n);
    let s = crate::meshfree::gmf(&nodes, c, crate::meshfree::Prior::Uniform).map_err(|e| e.to_string())?;
    let sum: f64 = s.psi.iter().sum();
    if s.psi.iter().any(|p| !p.is_finite()) || (sum - 1.0).abs() > 1e-6 {
        return Err(format!("fuzz.csv: shape functions not a partition of unity (sum {sum})"));
    }
    Ok(format!("{} nodes, partition of unity to {:.1e}", nodes.len(), (sum - 1.0).abs()))
}

/// The tension bar without boundary conditions: the material a fuzzed mesh
/// gets, parsed once for all inputs.
fn mesh_scenario() -> &'static scenario::Scenario {
    static SCENARIO: std::sync::OnceLock<scenario::Scenario> = std::sync::OnceLock::new();
    SCENARIO.get_or_init(|| {
        let mut s = scenario::load("tension_bar", &[]).expect("the built-in tension bar loads").scenario;
        s.boundary.clear();
        s
    })
}

fn mesh_file(data: &[u8], name: &str) -> Result<String, String> {
    let text = std::str::from_utf8(data).map_err(|e| format!("{name}: not UTF-8: {e}"))?;
    let mesh = crate::io::read_mesh_text(text, Path::new(name)).map_err(|e| e.to_string())?;
    let model = Model::from_mesh(mesh, mesh_scenario()).map_err(|e| e.to_string())?;
    describe(&model)
}

/// Checks what a valid model must be, and says what it is.
fn describe(model: &Model) -> Result<String, String> {
    // Nodes of no element (a file may list them) keep zero mass and stay put;
    // every node of an element has a finite, positive mass.
    let mut used = vec![false; model.mesh.nodes.len()];
    model.mesh.elements.iter().flatten().for_each(|&n| used[n as usize] = true);
    let bad_mass = (0..used.len()).find(|&n| {
        let m = model.base_mass[n];
        !m.is_finite() || m < 0.0 || (used[n] && m == 0.0)
    });
    if let Some(n) = bad_mass {
        return Err(format!("node {n} has mass {} in a model that was accepted", model.base_mass[n]));
    }
    let total = model.total_mass();
    if !(total.is_finite() && total > 0.0) {
        return Err(format!("total mass {total} in a model that was accepted"));
    }
    Ok(format!("{} elements, {} nodes, {total:.3e} kg", model.mesh.elements.len(), model.mesh.nodes.len()))
}
