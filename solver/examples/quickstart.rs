//! The solver as a library: load a built-in scenario, run it, read its frames.
//!
//! `cargo run --release -p solver --example quickstart`

use solver::{FrameBuilder, Simulation, scenario};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The tension bar (1 x 0.1 x 0.1 m of steel pulled at 1 m/s), to 2 ms: it
    // yields at about 1.3 ms. Overrides are the command line's `--set`.
    let loaded = scenario::load("tension_bar", &["time.end_time=2e-3".to_string()])?;
    let mut sim = Simulation::new(&loaded, None)?;
    let mut frames = FrameBuilder::new(&sim);
    let end = sim.params.end_time;
    for quarter in 1..=4 {
        // Steps until the time reaches or passes the target: the targets never
        // shorten a step, so the run is the same whatever they are.
        sim.advance_to(end * f64::from(quarter) / 4.0, |_| {})?;
        let frame = frames.capture(&sim);
        let strain = frame.element_strain.iter().copied().fold(0.0f32, f32::max);
        let reaction = sim.reaction("xmax").map_or(0.0, |r| r[0]);
        println!(
            "t = {:.3} ms  step {:4}  reaction {:8.2} kN  largest plastic strain {strain:.2e}",
            frame.time * 1e3,
            frame.step,
            reaction * 1e-3
        );
    }
    let balance = sim.state.energy.balance_error();
    println!("energy balance (KE + IE - W_ext) / W_ext = {balance:.1e}");
    Ok(())
}
