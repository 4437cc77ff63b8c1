//! Reproducibility: the same scenario gives bitwise the same history on 1 and 2
//! threads, and twice on the same thread count.

use solver::{Simulation, history_values};
use tests::simulation;

fn run(threads: usize) -> (Vec<Vec<u64>>, Vec<u64>) {
    run_with(threads, false)
}

fn run_with(threads: usize, subcycling: bool) -> (Vec<Vec<u64>>, Vec<u64>) {
    // To 35 ms: past the first enrichment (28 ms), so patches are in the check.
    let sets = ["time.end_time=0.035".into(), format!("time.subcycling={subcycling}")];
    let loaded = solver::scenario::load("notched_plate", &sets).expect("built-in");
    let mut sim: Simulation = simulation(&loaded, Some(threads));
    let mut rows = Vec::new();
    for k in 1..=35 {
        sim.advance_to(k as f64 * 1e-3, |_| {}).expect("run");
        rows.push(history_values(&sim).iter().map(|v| v.to_bits()).collect());
    }
    assert!(sim.particle_count() > 0, "the plate should have particles by 35 ms");
    if subcycling {
        assert!(sim.state.substeps > 4 * sim.state.step, "{} substeps in {} steps", sim.state.substeps, sim.state.step);
    }
    let u = sim.state.u.iter().flatten().map(|v| v.to_bits()).collect();
    (rows, u)
}

#[test]
fn one_and_two_threads_give_bitwise_identical_results() {
    let (h1, u1) = run(1);
    let (h2, u2) = run(2);
    let (h1b, _) = run(1);
    assert_eq!(h1, h1b, "two runs on one thread differ");
    assert_eq!(h1.len(), h2.len());
    for (k, (a, b)) in h1.iter().zip(&h2).enumerate() {
        assert_eq!(a, b, "history row {k} differs between 1 and 2 threads");
    }
    assert_eq!(u1, u2, "final displacements differ between 1 and 2 threads");
    // The AVX-512 and the portable particle kernels give the same bits (on a CPU
    // without AVX-512 both runs take the portable path).
    solver::simd::set_wide_lanes(false);
    let (h_portable, u_portable) = run(2);
    solver::simd::set_wide_lanes(true);
    assert_eq!(h_portable, h2, "history differs between the portable and the AVX-512 kernels");
    assert_eq!(u_portable, u2, "displacements differ between the portable and the AVX-512 kernels");
    // And the run did something: the plate is loaded.
    let reaction = f64::from_bits(h1.last().expect("rows")[7]);
    assert!(reaction.abs() > 1e9, "reaction_top_y = {reaction}");
}

#[test]
fn subcycled_runs_are_bitwise_identical_on_one_and_two_threads() {
    let (h1, u1) = run_with(1, true);
    let (h2, u2) = run_with(2, true);
    for (k, (a, b)) in h1.iter().zip(&h2).enumerate() {
        assert_eq!(a, b, "history row {k} differs between 1 and 2 threads");
    }
    assert_eq!(u1, u2, "final displacements differ between 1 and 2 threads");
    // Subcycling changes the run: it is not the single-step one.
    assert_ne!(u1, run(2).1, "subcycled and single-step displacements");
}
