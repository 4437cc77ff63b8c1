//! The per-frame numbers a run reports: the `history.csv` columns, shared by the
//! headless runner, the explorer's plots and the recordings.

use crate::simulation::Simulation;

/// Column names of a history row for this model.
pub fn history_header(sim: &Simulation) -> Vec<String> {
    let mut h: Vec<String> = ["time", "step", "dt"].map(String::from).to_vec();
    for set in &sim.model.reaction_sets {
        for c in ["x", "y", "z"] {
            h.push(format!("reaction_{set}_{c}"));
        }
    }
    for c in [
        "kinetic_energy",
        "internal_energy",
        "external_work",
        "max_plastic_strain",
        "enriched_elements",
        "particles",
        "crack_triangles",
        "cracks",
        "crack_area",
        "tip_speed",
    ] {
        h.push(c.to_string());
    }
    h
}

/// The history row of the current state, in [`history_header`]'s order.
pub fn history_values(sim: &Simulation) -> Vec<f64> {
    let st = &sim.state;
    let mut v = vec![st.time, st.step as f64, st.dt_prev];
    for set in &sim.model.reaction_sets {
        let r = sim.reaction(set).unwrap_or([f64::NAN; 3]);
        v.extend_from_slice(&r);
    }
    let gauss = (0..sim.model.mesh.elements.len())
        .flat_map(|e| (0..8).map(move |q| (e, q)))
        .map(|(e, q)| sim.gauss_plastic_strain(e, q));
    let particles = sim.particles().into_iter().map(|(_, eps, _)| eps);
    let max_eps = gauss.chain(particles).fold(0.0, f64::max);
    v.extend_from_slice(&[
        st.energy.kinetic,
        st.energy.internal,
        st.energy.external,
        max_eps,
        sim.enriched_elements() as f64,
        sim.particle_count() as f64,
        st.cracks.iter().map(|c| c.triangles.len()).sum::<usize>() as f64,
        st.cracks.len() as f64,
        st.cracks.iter().map(|c| c.area()).sum::<f64>() + 0.0, // + 0.0: no -0 when empty
        st.cracks.iter().map(|c| c.tip_speed()).fold(0.0, f64::max),
    ]);
    v
}
