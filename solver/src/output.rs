//! The per-frame numbers a run reports: the `history.csv` columns, shared by the
//! headless runner, the explorer's plots and the recordings.

use crate::simulation::Simulation;

/// The first multiple of `interval` (> 0) after `t` (>= 0): when the next history
/// row or frame is due. A frame is taken at the first step that reaches or
/// passes it (METHOD.md section 6); one step passing several multiples gives one
/// frame. No loop, so a tiny interval cannot hang a caller.
pub fn next_frame_time(t: f64, interval: f64) -> f64 {
    let next = ((t / interval).floor() + 1.0) * interval;
    if next <= t { next + interval } else { next } // rounding put the multiple on t itself
}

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

#[cfg(test)]
mod tests {
    use super::next_frame_time;

    #[test]
    fn the_next_frame_time_is_the_first_multiple_past_now() {
        assert_eq!(next_frame_time(0.0, 0.5), 0.5);
        assert_eq!(next_frame_time(0.49, 0.5), 0.5);
        assert_eq!(next_frame_time(0.5, 0.5), 1.0);
        assert_eq!(next_frame_time(1.7, 0.5), 2.0);
        // 3 * 0.1 is 0.30000000000000004: 0.3 has not passed the third frame time.
        assert_eq!(next_frame_time(0.3, 0.1), 3.0 * 0.1);
        assert_eq!(next_frame_time(3.0 * 0.1, 0.1), 4.0 * 0.1);
    }
}
