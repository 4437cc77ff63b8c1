//! `spgcrack bench --subcycling [K]`: the jointed bars with `mesh.k = K` run
//! with `time.subcycling` off and on, back to back on the same machine, and
//! compared: steps, substeps, wall time, the speed-up and the energy balances.

use serde_json::json;
use solver::{PhaseTimes, Simulation};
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
    /// Where the stepping's wall time went (kernels, adaptivity and cracks).
    pub phases: PhaseTimes,
}

impl SubcyclingRun {
    /// The stepping's wall time outside the kernels, adaptivity and crack
    /// growth (s): kick, drift, assembly, sums, energies, re-balancing,
    /// waiting.
    pub fn rest_s(&self) -> f64 {
        self.wall_s - self.phases.kernels() - self.phases.structure
    }
}

/// The speed-up the pair would show if the subcycled run spent nothing
/// outside its kernels (patches and both hexahedron passes): the single-step
/// wall time over the subcycled kernels' time. Its patch kernels run about
/// as often as the single-step run's (both at the patches' stable step), so
/// a cheaper kernel moves both runs and this bound only a little.
pub fn kernel_bound(pair: &[SubcyclingRun; 2]) -> Option<f64> {
    let kernels = pair[1].phases.kernels();
    (kernels > 0.0).then(|| pair[0].wall_s / kernels)
}

/// Runs the jointed bars with `mesh.k = k` to `end_time` (s; the scenario's
/// 10 ms when `None`), the overrides `extra` applied to both (`key.path=value`;
/// `mesh.k`, `time.subcycling` and `time.end_time` are the bench's own), on
/// `threads`, `repeat` pairs of a run without and one
/// with subcycling, alternating (so a slow spell of a shared machine falls on
/// both). Every repetition must take the same steps to the same energies
/// (the runs are deterministic); a difference is an error.
pub fn subcycling_pairs(
    k: u8,
    end_time: Option<f64>,
    extra: &[String],
    threads: usize,
    repeat: u32,
) -> anyhow::Result<Vec<[SubcyclingRun; 2]>> {
    for set in extra {
        let key = set.split('=').next().unwrap_or("").trim();
        if ["mesh.k", "time.subcycling", "time.end_time"].contains(&key) {
            anyhow::bail!(
                "--set {set}: the bench sets {key} itself (mesh.k by --subcycling K, time.end_time by --end-time, time.subcycling both ways)"
            );
        }
    }
    let run = |subcycling: bool| -> anyhow::Result<SubcyclingRun> {
        let mut sets = extra.to_vec();
        sets.extend([format!("mesh.k={k}"), format!("time.subcycling={subcycling}")]);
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
            phases: sim.phase_times(),
        })
    };
    let mut pairs: Vec<[SubcyclingRun; 2]> = Vec::new();
    // Progress on standard error (a pair of the bars at k = 6 takes half a
    // minute to a minute); standard output keeps the report alone.
    let progress = |i: u32, subcycling: bool| -> anyhow::Result<SubcyclingRun> {
        eprint!("bench: pair {} of {repeat}, time.subcycling = {subcycling} ... ", i + 1);
        let r = run(subcycling).inspect_err(|_| eprintln!("failed"))?;
        eprintln!("{} steps, {} substeps, {:.2} s", r.steps, r.substeps, r.wall_s);
        Ok(r)
    };
    for i in 0..repeat {
        let pair = [progress(i, false)?, progress(i, true)?];
        if let Some(first) = pairs.first() {
            for (a, b) in first.iter().zip(&pair) {
                let same = (a.steps, a.substeps, a.energy_balance.to_bits(), a.enriched)
                    == (b.steps, b.substeps, b.energy_balance.to_bits(), b.enriched);
                anyhow::ensure!(
                    same,
                    "repetition {} of the subcycling = {} run differs from the first: {b:?} against {a:?}",
                    i + 1,
                    a.subcycling
                );
            }
        }
        pairs.push(pair);
    }
    Ok(pairs)
}

/// The fastest run of each kind over the pairs (the least disturbed), as a pair.
pub fn fastest(pairs: &[[SubcyclingRun; 2]]) -> [SubcyclingRun; 2] {
    let pick =
        |i: usize| pairs.iter().map(|p| p[i]).min_by(|a, b| a.wall_s.total_cmp(&b.wall_s)).expect("at least one pair");
    [pick(0), pick(1)]
}

/// The pair's wall times split by a two-cost model: the single-step run
/// costs `N_s (H + P)` and the subcycled one `N_c H + N_f P` (steps `N`,
/// substeps `N_f`), `H` a step of everything that takes one step per coarse
/// step (the hexahedra away from the patches) and `P` one of everything a
/// fine substep repeats (patch kernels, interface hexahedra, fine nodes).
/// A model: the steps before the first enrichment cost `H` alone in both runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostSplit {
    /// `H` (s).
    pub coarse_s: f64,
    /// `P` (s).
    pub substep_s: f64,
    /// The speed-up if a substep cost nothing: `N_s / N_c`.
    pub limit: f64,
    /// `N_s`, `N_c` and `N_f`.
    counts: [f64; 3],
}

impl CostSplit {
    /// Solves the model for the pair; `None` without substeps beyond the
    /// steps, or when the wall times fit no positive `H` and `P` (noise).
    pub fn of(pair: &[SubcyclingRun; 2]) -> Option<Self> {
        let [one, sub] = pair;
        let (n_s, n_c, n_f) = (one.steps as f64, sub.steps as f64, sub.substeps as f64);
        if !(n_f > n_c && n_c > 0.0 && n_s > 0.0) {
            return None;
        }
        let per_step = one.wall_s / n_s;
        let substep_s = (sub.wall_s - n_c * per_step) / (n_f - n_c);
        let coarse_s = per_step - substep_s;
        (substep_s > 0.0 && coarse_s > 0.0).then_some(CostSplit {
            coarse_s,
            substep_s,
            limit: n_s / n_c,
            counts: [n_s, n_c, n_f],
        })
    }

    /// The substep cost `P` (s) at which the speed-up would be `goal`
    /// (`None` above [`Self::limit`]): `P / H = (N_s - goal N_c) / (goal N_f - N_s)`.
    pub fn substep_for(&self, goal: f64) -> Option<f64> {
        let [n_s, n_c, n_f] = self.counts;
        let ratio = (n_s - goal * n_c) / (goal * n_f - n_s);
        (goal < self.limit && ratio > 0.0).then_some(ratio * self.coarse_s)
    }
}

/// Prints the pairs (run with the overrides `sets`) as text or JSON: the
/// fastest run of each kind, their speed-up, and each pair's own speed-up.
pub fn report(
    k: u8,
    sets: &[String],
    threads: usize,
    pairs: &[[SubcyclingRun; 2]],
    as_json: bool,
) -> anyhow::Result<()> {
    let case = std::iter::once(format!("jointed_bars, mesh.k = {k}"))
        .chain(sets.iter().cloned())
        .collect::<Vec<_>>()
        .join(", ");
    let pair = &fastest(pairs);
    let speedup = pair[0].wall_s / pair[1].wall_s;
    let each: Vec<f64> = pairs.iter().map(|p| p[0].wall_s / p[1].wall_s).collect();
    let split = CostSplit::of(pair);
    let for_5x = split.and_then(|c| c.substep_for(5.0));
    if as_json {
        let run = |r: &SubcyclingRun| {
            let p = &r.phases;
            json!({ "steps": r.steps, "substeps": r.substeps, "wall_s": r.wall_s, "energy_balance": r.energy_balance, "enriched_elements": r.enriched,
                "phases_s": { "patch_kernels": p.patches, "hexahedra": p.hexahedra, "interface_hexahedra": p.interface, "adaptivity_and_cracks": p.structure, "rest": r.rest_s() } })
        };
        let model = split.map(|c| json!({ "coarse_step_s": c.coarse_s, "substep_s": c.substep_s, "speedup_limit": c.limit, "substep_s_for_5x": for_5x }));
        let v = json!({
            "case": case,
            "threads": threads,
            "single_step": run(&pair[0]),
            "subcycled": run(&pair[1]),
            "speedup": speedup,
            "repeat": pairs.len(),
            "speedup_each_pair": each,
            "speedup_if_only_kernels": kernel_bound(pair),
            "model": model,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    println!("{case}, {threads} threads, time.subcycling false then true:");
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
        let p = &r.phases;
        println!(
            "             of which patch kernels {:.2} s, hexahedra {:.2} s + interface hexahedra {:.2} s, adaptivity and cracks {:.2} s, the rest {:.2} s",
            p.patches,
            p.hexahedra,
            p.interface,
            p.structure,
            r.rest_s()
        );
    }
    if let [_] = pairs {
        println!(
            "  speed-up {speedup:.2}x (wall time, one run each: --repeat N alternates N pairs and keeps the fastest of each)"
        );
    } else {
        let (lo, hi) = each.iter().fold((f64::INFINITY, 0.0f64), |(l, h), &x| (l.min(x), h.max(x)));
        println!(
            "  speed-up {speedup:.2}x (the fastest of {} runs each, alternating; the pairs' own {lo:.2}x to {hi:.2}x)",
            pairs.len()
        );
    }
    if let Some(c) = split {
        println!(
            "  model N_s (H + P) and N_c H + N_f P: H = {:.3} ms a coarse step, P = {:.3} ms a substep; {:.1}x if a substep cost nothing",
            1e3 * c.coarse_s,
            1e3 * c.substep_s,
            c.limit
        );
        match for_5x {
            Some(p) => println!("  5x needs P <= {:.3} ms ({:.2}x less)", 1e3 * p, c.substep_s / p),
            None => println!("  5x is out of reach at these step counts"),
        }
    }
    if let Some(b) = kernel_bound(pair) {
        println!(
            "  {b:.2}x if the subcycled run spent nothing outside its kernels (its patch kernels run about as often as the single step's)"
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(subcycling: bool, steps: u64, substeps: u64, wall_s: f64) -> SubcyclingRun {
        SubcyclingRun {
            subcycling,
            steps,
            substeps,
            wall_s,
            energy_balance: 0.0,
            enriched: 1,
            phases: PhaseTimes::default(),
        }
    }

    #[test]
    fn the_kernel_bound_divides_the_single_step_time_by_the_subcycled_kernels() {
        let one = run(false, 1000, 1000, 40.0);
        let phases = PhaseTimes { patches: 6.0, hexahedra: 1.5, interface: 0.5, structure: 1.0 };
        let sub = SubcyclingRun { phases, ..run(true, 100, 1100, 10.0) };
        assert_eq!(kernel_bound(&[one, sub]), Some(5.0));
        assert_eq!(sub.rest_s(), 1.0);
        // Without a clock (the browser build) there is no bound.
        assert_eq!(kernel_bound(&[one, run(true, 100, 1100, 10.0)]), None);
    }

    #[test]
    fn the_cost_split_recovers_the_costs_a_pair_was_made_from() {
        // Made from H = 5 ms and P = 2 ms: 1000 (H + P) and 100 H + 1500 P.
        let (h, p) = (5e-3, 2e-3);
        let pair = [run(false, 1000, 1000, 1000.0 * (h + p)), run(true, 100, 1500, 100.0 * h + 1500.0 * p)];
        let c = CostSplit::of(&pair).expect("a split");
        assert!((c.coarse_s - h).abs() < 1e-12 && (c.substep_s - p).abs() < 1e-12, "{c:?}");
        assert_eq!(c.limit, 10.0);
        // At the P it names, the model's speed-up is the goal.
        let p5 = c.substep_for(5.0).expect("reachable");
        let speedup = 1000.0 * (h + p5) / (100.0 * h + 1500.0 * p5);
        assert!((speedup - 5.0).abs() < 1e-9, "{speedup}");
        assert_eq!(c.substep_for(10.0), None, "the limit itself needs P = 0");
        // Without substeps, or with times no positive costs fit, there is none.
        assert_eq!(CostSplit::of(&[run(false, 1000, 1000, 7.0), run(true, 100, 100, 0.7)]), None);
        assert_eq!(CostSplit::of(&[run(false, 1000, 1000, 1.0), run(true, 100, 1500, 9.0)]), None);
    }

    #[test]
    fn the_fastest_run_of_each_kind_is_kept_whichever_pair_it_is_in() {
        let pairs = [
            [run(false, 10, 10, 3.0), run(true, 2, 10, 1.0)],
            [run(false, 10, 10, 2.0), run(true, 2, 10, 1.5)],
            [run(false, 10, 10, 4.0), run(true, 2, 10, 0.8)],
        ];
        let [one, sub] = fastest(&pairs);
        assert_eq!((one.subcycling, one.wall_s, sub.subcycling, sub.wall_s), (false, 2.0, true, 0.8));
    }
}
