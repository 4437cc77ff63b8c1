//! `summary.json`: the inputs echoed, the counts, the wall time and the final state.

use serde_json::json;
use solver::Simulation;
use solver::scenario::LoadedScenario;
use std::path::Path;

/// How fast a run (or a resumed leg of one) went.
pub(crate) struct Speed {
    /// Steps taken in it (a resumed run's earlier ones not counted).
    pub steps: u64,
    /// Its wall time (s).
    pub wall_secs: f64,
    /// Worker threads asked for (`None`: rayon's default).
    pub threads: Option<usize>,
    /// MPI ranks it ran over.
    pub ranks: usize,
    /// Times the ranks re-partitioned the mesh (`--rebalance`).
    pub rebalances: usize,
}

/// Writes `summary.json` of `sim` at `path`.
pub(crate) fn write(
    path: &Path,
    loaded: &LoadedScenario,
    sim: &Simulation,
    frames: usize,
    speed: Speed,
    status: &str,
) -> anyhow::Result<()> {
    let Speed { steps, wall_secs, threads, ranks, rebalances } = speed;
    let e = sim.state.energy;
    let reactions: serde_json::Map<String, serde_json::Value> =
        sim.model.reaction_sets.iter().map(|s| (s.clone(), json!(sim.reaction(s).unwrap_or([f64::NAN; 3])))).collect();
    let max_eps = (0..sim.model.mesh.elements.len()).map(|e| sim.element_plastic_strain(e)).fold(0.0, f64::max);
    let v = json!({
        "status": status,
        "scenario": {
            "origin": loaded.origin,
            "name": loaded.scenario.name,
            "units": loaded.scenario.units,
            "unit_table": loaded.scenario.units.table(),
            "warnings": loaded.scenario.warnings(),
            "parameters": loaded.scenario,
            "text": loaded.text,
        },
        "mesh": {
            "nodes": sim.model.mesh.nodes.len(),
            "elements": sim.model.mesh.elements.len(),
            "total_mass": sim.model.total_mass(),
        },
        "run": {
            "simulated_time": sim.state.time,
            "steps": sim.state.step,
            "subcycling": sim.params.subcycling,
            "substeps": sim.state.substeps,
            "frames": frames,
            "last_dt": sim.state.dt_prev,
            "wall_time_s": wall_secs,
            "steps_per_second": steps as f64 / wall_secs.max(1e-9),
            "threads": threads.unwrap_or_else(rayon_threads),
            "mpi_ranks": ranks,
            "mpi_rebalances": rebalances,
            "state_digest": format!("{:016x}", sim.state_digest()),
            "program": crate::VERSION,
        },
        "final": {
            "kinetic_energy": e.kinetic,
            "internal_energy": e.internal,
            "external_work": e.external,
            "energy_balance_error": e.balance_error(),
            "reactions": reactions,
            "max_element_plastic_strain": max_eps,
        },
        "enrichment": {
            "first_enrichment_time": sim.state.enrichment.first_time,
            "enriched_elements": sim.enriched_elements(),
            "particles": sim.particle_count(),
            "max_momentum_defect_before_correction": sim.state.enrichment.max_momentum_defect,
            "max_momentum_change": sim.state.enrichment.max_momentum_change,
            "shepard_points": sim.state.enrichment.shepard_points,
        },
        "cracks": sim.state.cracks.iter().map(|c| (c, bbox(c))).map(|(c, (lo, hi))| json!({
            "id": c.id,
            "initiation_time": c.initiation_time,
            "triangles": c.triangles.len(),
            "elements": c.elements.len(),
            "area": c.area(),
            "merged_with": c.merged_with,
            "merge_time": c.merge_time,
            "active_front_segments": c.front.iter().filter(|s| s.active).count(),
            "max_tip_speed": c.max_tip_speed,
            "mean_tip_speed": c.mean_tip_speed(),
            "bbox_min": lo,
            "bbox_max": hi,
            "initiation_element": c.elements.first().map(|e| e + 1),
            "surface_elements": c.elements.iter()
                .filter(|&&e| sim.model.face_neighbors[e as usize].contains(&u32::MAX))
                .map(|e| e + 1)
                .collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "crack_speed_limit": finite_or_null(sim.params.crack_speed_limit),
        "cracks_merged": sim.state.cracks.iter().any(|c| !c.merged_with.is_empty()),
    });
    let text = serde_json::to_string_pretty(&v)?;
    solver::io::write_atomic(path, text.as_bytes())?;
    Ok(())
}

/// The bounding box of a crack's triangles (reference configuration, m).
fn bbox(c: &solver::crack::Crack) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in c.triangles.iter().flatten() {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

/// JSON has no infinity: an unlimited crack speed is written as `null`.
fn finite_or_null(x: f64) -> serde_json::Value {
    if x.is_finite() { json!(x) } else { serde_json::Value::Null }
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
}
