//! `spgcrack bench`: times whole explicit steps of a block of hexahedra in plastic
//! flow (every Gauss point on the yield surface and loading), on one thread and on
//! several, and prints element-cycles per second. Compare the two numbers of one
//! run; absolute timings on a shared machine are noisy.

use serde_json::json;
use solver::Simulation;
use solver::scenario::LoadedScenario;
use std::time::Instant;

/// Arguments of `spgcrack bench`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// Approximate number of elements (a cube of n^3) [default: 8000; 512 with --particles].
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=10_000_000))]
    pub elements: Option<u64>,
    /// Steps to time.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub steps: u64,
    /// Repetitions of each measurement; the fastest counts [default: 5; 1
    /// with --subcycling, whose pairs then alternate: off, on, off, on, ...].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub repeat: Option<u32>,
    /// Threads of the parallel measurement [default: all cores]; 1 thread is always measured too.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Time SPG particles instead: every element enriched with N^3 particles (2, 3 or 4).
    #[arg(long, value_name = "N", num_args = 0..=1, default_missing_value = "4", value_parser = clap::value_parser!(u8).range(2..=4))]
    pub particles: Option<u8>,
    /// Time subcycling instead: the jointed bars with `mesh.k = K` (1 to 100,
    /// default 4) to their end, with `time.subcycling` false and then true.
    /// Takes a while: k = 6 is a minute or two.
    #[arg(long, value_name = "K", num_args = 0..=1, default_missing_value = "4", value_parser = clap::value_parser!(u8).range(1..=100), conflicts_with = "particles")]
    pub subcycling: Option<u8>,
    /// End time of the `--subcycling` runs (s) [default: the scenario's, 10 ms].
    #[arg(long, requires = "subcycling", value_parser = super::args::positive_seconds)]
    pub end_time: Option<f64>,
    /// `key.path=value` overrides of both `--subcycling` runs, e.g.
    /// `enrichment.mass=cells` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE", requires = "subcycling")]
    pub sets: Vec<String>,
}

/// One measurement.
#[derive(Debug, Clone, Copy)]
pub struct Measurement {
    /// Threads used.
    pub threads: usize,
    /// Element-cycles (elements x steps) per second.
    pub element_cycles_per_s: f64,
    /// Fraction of Gauss points that flowed plastically in the last step.
    pub plastic_fraction: f64,
}

/// A block of about `elements` hexahedra in uniaxial plastic flow along x; with
/// `particles = Some(n)` every element is an SPG patch of `n^3` particles.
pub fn plastic_block(elements: u64, threads: usize) -> anyhow::Result<Simulation> {
    plastic_block_with(elements, threads, None)
}

/// [`plastic_block`] with an optional enrichment of every element.
pub fn plastic_block_with(elements: u64, threads: usize, particles: Option<u8>) -> anyhow::Result<Simulation> {
    let (loaded, rate) = block_scenario(elements, particles)?;
    let mut sim = Simulation::new(&loaded, Some(threads))?;
    set_plastic_flow(&mut sim, rate);
    if particles.is_some() {
        for e in 0..sim.model.mesh.elements.len() {
            sim.enrich_element(e)?;
        }
    }
    Ok(sim)
}

/// The scenario of [`plastic_block`] (a cube of about `elements` unit
/// hexahedra, its far face pulled) and its stretching rate (1/s).
pub(crate) fn block_scenario(elements: u64, particles: Option<u8>) -> anyhow::Result<(LoadedScenario, f64)> {
    let n = ((elements as f64).cbrt().round() as usize).max(1);
    // Stable step of unit cubes (0.9 of 0.73 L / c at nu = 0.3, the cube's own
    // critical step), and a stretching rate of 1e-5 strain per step, kept up by
    // pulling the far face so the flow never stops.
    let (e, nu, rho): (f64, f64, f64) = (190e9, 0.3, 7850.0);
    let c = (e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu)) / rho).sqrt();
    let rate = 1e-5 / (0.66 / c);
    let pull = rate * n as f64;
    let text = format!(
        r#"
name = "bench block"
units = "SI"
[mesh]
generator = "block"
size = [{n}.0, {n}.0, {n}.0]
cells = [{n}, {n}, {n}]
[material]
youngs_modulus = 190e9
poisson_ratio = 0.3
density = 7850.0
yield_stress = 250e6
hardening_modulus = 200e6
[[boundary]]
set = "xmin"
kind = "fixed"
components = ["x"]
[[boundary]]
set = "xmax"
components = ["x"]
velocity = {pull:e}
[time]
end_time = 1.0
[enrichment]
enabled = false
particles_per_axis = {n_particles}
"#,
        n_particles = particles.unwrap_or(4)
    );
    Ok((solver::scenario::from_text(&text, "bench".into(), None, &[])?, rate))
}

/// Stress on the yield surface and a stretching velocity field at `rate`
/// (1/s): every Gauss point flows. On a whole block or on one domain of it.
pub(crate) fn set_plastic_flow(sim: &mut Simulation, rate: f64) {
    sim.set_uniform_stress([250e6, 0.0, 0.0, 0.0, 0.0, 0.0]);
    for (v, x) in sim.state.v.iter_mut().zip(&sim.model.mesh.nodes) {
        *v = [rate * x[0], -0.5 * rate * x[1], -0.5 * rate * x[2]];
    }
}

/// Times `steps` steps `repeat` times and keeps the fastest (the least disturbed
/// by other work on a shared machine).
fn measure(
    elements: u64,
    steps: u64,
    repeat: u32,
    threads: usize,
    particles: Option<u8>,
) -> anyhow::Result<(Measurement, usize)> {
    let mut sim = plastic_block_with(elements, threads, particles)?;
    // The points that are timed: Gauss points of hexahedra, or particles.
    let strains = |sim: &Simulation| -> Vec<f64> {
        match particles {
            None => (0..sim.model.mesh.elements.len())
                .flat_map(|e| (0..8).map(move |q| (e, q)))
                .map(|(e, q)| sim.gauss_plastic_strain(e, q))
                .collect(),
            Some(_) => sim.particles().into_iter().map(|p| p.1).collect(),
        }
    };
    let units = if particles.is_some() { sim.particle_count() } else { sim.model.mesh.elements.len() };
    sim.step()?; // warm-up
    let mut secs = f64::INFINITY;
    let mut before = Vec::new();
    for _ in 0..repeat {
        before = strains(&sim);
        let start = Instant::now();
        for _ in 0..steps {
            sim.step()?;
        }
        secs = secs.min(start.elapsed().as_secs_f64());
    }
    let after = strains(&sim);
    let flowed = after.iter().zip(&before).filter(|(a, b)| a > b).count();
    let m = Measurement {
        threads,
        element_cycles_per_s: (units as f64 * steps as f64) / secs,
        plastic_fraction: flowed as f64 / after.len().max(1) as f64,
    };
    Ok((m, units))
}

/// Runs the benchmark and prints the result.
pub fn bench(args: &BenchArgs) -> anyhow::Result<()> {
    let repeat = args.repeat.unwrap_or(5);
    let threads = args
        .threads
        .map(usize::from)
        .unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
    #[cfg(feature = "mpi")]
    if let Some(w) = crate::distributed::world().filter(|w| w.size > 1) {
        if args.particles.is_some() || args.subcycling.is_some() {
            anyhow::bail!(
                "--particles, --subcycling: these benchmarks run on one process only, not over {} MPI ranks (bench them without mpirun)",
                w.size
            );
        }
        return crate::distributed::bench(args.elements.unwrap_or(8000), args.steps, repeat, threads, args.json);
    }
    if let Some(k) = args.subcycling {
        let repeat = args.repeat.unwrap_or(1);
        let pairs = super::bench_subcycling::subcycling_pairs(k, args.end_time, &args.sets, threads, repeat)?;
        return super::bench_subcycling::report(k, &args.sets, threads, &pairs, args.json);
    }
    let p = args.particles;
    // 512 patches of 4^3 particles are 32768 particles, as many points as 4096
    // hexahedra, and far more than the caches hold.
    let elements = args.elements.unwrap_or(if p.is_some() { 512 } else { 8000 });
    let (one, ne) = measure(elements, args.steps, repeat, 1, p)?;
    let (many, _) = if threads > 1 { measure(elements, args.steps, repeat, threads, p)? } else { (one, ne) };
    if let Some(n) = p {
        let what = format!("SPG particles, {n}^3 per element, stabilized nodal integration, full explicit step");
        if args.json {
            let v = json!({
                "kernel": what,
                "particles": ne,
                "steps": args.steps,
                "repeat": repeat,
                "single_thread": { "particle_cycles_per_s": one.element_cycles_per_s, "ns_per_particle_cycle": 1e9 / one.element_cycles_per_s, "plastic_fraction": one.plastic_fraction },
                "parallel": { "threads": many.threads, "particle_cycles_per_s": many.element_cycles_per_s },
                "speedup": many.element_cycles_per_s / one.element_cycles_per_s,
            });
            println!("{}", serde_json::to_string_pretty(&v)?);
        } else {
            println!(
                "{what}: {ne} particles, {} steps, {:.0} % in plastic flow",
                args.steps,
                100.0 * one.plastic_fraction
            );
            println!(
                "  1 thread : {:8.3} M particle-cycles/s  ({:.0} ns per particle-cycle)",
                one.element_cycles_per_s / 1e6,
                1e9 / one.element_cycles_per_s
            );
            println!(
                "  {} threads: {:8.3} M particle-cycles/s  (speed-up {:.2}x)",
                many.threads,
                many.element_cycles_per_s / 1e6,
                many.element_cycles_per_s / one.element_cycles_per_s
            );
        }
        return Ok(());
    }
    let speedup = many.element_cycles_per_s / one.element_cycles_per_s;
    if args.json {
        let v = json!({
            "kernel": "hex8 B-bar J2, 8 Gauss points, full explicit step",
            "elements": ne,
            "steps": args.steps,
            "repeat": repeat,
            "single_thread": { "element_cycles_per_s": one.element_cycles_per_s, "ns_per_element_cycle": 1e9 / one.element_cycles_per_s, "plastic_fraction": one.plastic_fraction },
            "parallel": { "threads": many.threads, "element_cycles_per_s": many.element_cycles_per_s, "ns_per_element_cycle": 1e9 / many.element_cycles_per_s },
            "speedup": speedup,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "hex8 B-bar J2 step, {ne} elements, {} steps, {:.0} % of Gauss points in plastic flow",
            args.steps,
            100.0 * one.plastic_fraction
        );
        println!(
            "  1 thread : {:8.3} M element-cycles/s  ({:.0} ns per element-cycle)",
            one.element_cycles_per_s / 1e6,
            1e9 / one.element_cycles_per_s
        );
        println!(
            "  {} threads: {:8.3} M element-cycles/s  (speed-up {speedup:.2}x)",
            many.threads,
            many.element_cycles_per_s / 1e6
        );
    }
    Ok(())
}
