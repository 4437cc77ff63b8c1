//! `spgcrack bench --subcycling [K]`: the jointed bars with `mesh.k = K` run
//! with `time.subcycling` off and on, back to back on the same machine, and
//! compared: steps, substeps, wall time, the speed-up and the energy balances.

use serde_json::json;
use solver::Simulation;
use std::time::Instant;

/// One run of the pair.
#[derive(Debug, Clone, Copy)]
pub struct SubcyclingRun {
    /// Whether the run subcycled.
    pub subcycling: bool,
    /// Steps taken (the coarse ones when subcycled).
    pub steps: u64,
    /// Substeps of the fine nodes (equal to `steps` without subcycling).
    pub substeps: u64,
    /// Wall time of the stepping (s).
    pub wall_s: f64,
    /// `(KE + IE - W) / W` at the end (-).
    pub energy_balance: f64,
    /// Enriched elements at the end.
    pub enriched: usize,
}

/// Runs the jointed bars with `mesh.k = k` to `end_time` (s; the scenario's
/// 10 ms when `None`) on `threads`, once without and once with subcycling.
pub fn subcycling_pair(k: u8, end_time: Option<f64>, threads: usize) -> anyhow::Result<[SubcyclingRun; 2]> {
    let run = |subcycling: bool| -> anyhow::Result<SubcyclingRun> {
        let mut sets = vec![format!("mesh.k={k}"), format!("time.subcycling={subcycling}")];
        if let Some(t) = end_time {
            sets.push(format!("time.end_time={t:e}"));
        }
        let loaded = solver::scenario::load("jointed_bars", &sets)?;
        let mut sim = Simulation::new(&loaded, Some(threads))?;
        let start = Instant::now();
        sim.advance_to(sim.params.end_time, |_| {})?;
        let wall_s = start.elapsed().as_secs_f64();
        let e = sim.state.energy;
        Ok(SubcyclingRun {
            subcycling,
            steps: sim.state.step,
            substeps: sim.state.substeps,
            wall_s,
            energy_balance: e.balance_error(),
            enriched: sim.enriched_elements(),
        })
    };
    Ok([run(false)?, run(true)?])
}

/// Prints the pair as text or JSON.
pub fn report(k: u8, threads: usize, pair: &[SubcyclingRun; 2], as_json: bool) -> anyhow::Result<()> {
    let speedup = pair[0].wall_s / pair[1].wall_s;
    if as_json {
        let run = |r: &SubcyclingRun| json!({ "steps": r.steps, "substeps": r.substeps, "wall_s": r.wall_s, "energy_balance": r.energy_balance, "enriched_elements": r.enriched });
        let v = json!({
            "case": format!("jointed_bars, mesh.k = {k}"),
            "threads": threads,
            "single_step": run(&pair[0]),
            "subcycled": run(&pair[1]),
            "speedup": speedup,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    println!("jointed bars, mesh.k = {k}, {threads} threads, time.subcycling false then true:");
    for r in pair {
        println!(
            "  {:<10} {:7} steps {:8} substeps {:8.2} s   energy balance {:+.3} %   {} enriched",
            if r.subcycling { "subcycled" } else { "one step" },
            r.steps,
            r.substeps,
            r.wall_s,
            100.0 * r.energy_balance,
            r.enriched
        );
    }
    println!("  speed-up {speedup:.2}x (wall time, one run each: compare on a quiet machine)");
    Ok(())
}
