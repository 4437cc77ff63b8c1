//! `spgcrack study particles`: how the particle count of the SPG patches carries a
//! sharp wave. An elastic steel bar 1 x 0.1 x 0.1 m (a quarter of a 0.2 x 0.2 m
//! section: symmetry planes y = 0 and z = 0), held at x = 0, its end x = 1 pulled
//! to 1 m/s within 20 us: a front about one element long runs to the held end and
//! back. Runs 10 x 1 x 1 hexahedra, the same mesh with every element enriched at
//! n = 2, 3, 4, and 80 x 8 x 8 hexahedra as the reference; writes the reaction
//! forces at both ends (CSV) and a plot of the held end's.

use super::plot::{Curve, plot};
use crate::commands::args::ThreadsArg;
use anyhow::Context;
use std::path::PathBuf;

/// Arguments of `spgcrack study particles`.
#[derive(Debug, Clone, clap::Args)]
pub struct ParticleStudyArgs {
    /// Output folder.
    #[arg(long, default_value = "out/particles", value_name = "DIR")]
    pub out: PathBuf,
    /// Solver threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
    /// No progress lines.
    #[arg(long)]
    pub quiet: bool,
}

/// The bar's mesh, enriched or not.
pub const BAR: [usize; 3] = [10, 1, 1];
/// The reference mesh: 8 times finer in every direction.
pub const FINE: [usize; 3] = [80, 8, 8];
/// Simulated time (s): the front's way to the held end and back, and a bit.
pub const END_TIME: f64 = 6e-4;
/// Samples of each history (every 5 us).
pub const SAMPLES: usize = 120;

/// Reaction-force histories of one run of the bar.
#[derive(Clone, Debug, PartialEq)]
pub struct WaveHistory {
    /// Sample times (s).
    pub time: Vec<f64>,
    /// x reaction at the held end x = 0 (N).
    pub held: Vec<f64>,
    /// x reaction at the pulled end x = 1 (N).
    pub pulled: Vec<f64>,
}

/// The scenario text of the bar meshed with `cells`, `n` particles per axis (the
/// enrichment itself is switched off: [`sharp_wave`] enriches every element).
fn scenario(cells: [usize; 3], n: usize) -> String {
    format!(
        r#"name = "sharp wave bar"
units = "SI (m, kg, s, Pa)"
[mesh]
generator = "block"
size = [1.0, 0.1, 0.1]
cells = {cells:?}
[material]
youngs_modulus = 200e9
poisson_ratio = 0.3
density = 7800.0
yield_stress = 1e12
hardening_modulus = 0.0
[[boundary]]
set = "xmin"
kind = "fixed"
components = ["x"]
[[boundary]]
set = "ymin"
kind = "fixed"
components = ["y"]
[[boundary]]
set = "zmin"
kind = "fixed"
components = ["z"]
[[boundary]]
set = "xmax"
components = ["x"]
velocity = 1.0
ramp_time = 2e-5
[time]
end_time = {END_TIME:e}
[enrichment]
enabled = false
particles_per_axis = {n}
"#
    )
}

/// Runs the bar meshed with `cells`, every element enriched with `particles` per
/// axis if given, on `threads` workers (default: all cores).
pub fn sharp_wave(cells: [usize; 3], particles: Option<usize>, threads: Option<usize>) -> anyhow::Result<WaveHistory> {
    let text = scenario(cells, particles.unwrap_or(4));
    let loaded = solver::scenario::from_text(&text, "sharp wave bar".into(), None, &[])?;
    let mut sim = solver::Simulation::new(&loaded, threads)?;
    if particles.is_some() {
        for e in 0..sim.model.mesh.elements.len() {
            sim.enrich_element(e)?;
        }
    }
    sim.reaction("xmin").context("no node set xmin")?;
    sim.reaction("xmax").context("no node set xmax")?;
    let time: Vec<f64> = (1..=SAMPLES).map(|k| END_TIME * k as f64 / SAMPLES as f64).collect();
    let force = |s: &solver::Simulation, set: &str| s.reaction(set).map_or(f64::NAN, |r| r[0]);
    let ends = sim.sample_at(&time, |s| [force(s, "xmin"), force(s, "xmax")])?;
    Ok(WaveHistory { time, held: ends.iter().map(|e| e[0]).collect(), pulled: ends.iter().map(|e| e[1]).collect() })
}

/// Root-mean-square difference of the histories `f` and `r` (equal lengths),
/// relative to the largest magnitude in `r`; NaN if they are empty.
pub fn relative_rms(f: &[f64], r: &[f64]) -> f64 {
    let n = f.len().min(r.len());
    let peak = r.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    (f.iter().zip(r).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / n as f64).sqrt() / peak
}

/// [`relative_rms`] of `f` against `r` over both ends.
pub fn rms(f: &WaveHistory, r: &WaveHistory) -> f64 {
    relative_rms(&[&f.held[..], &f.pulled[..]].concat(), &[&r.held[..], &r.pulled[..]].concat())
}

/// Runs the study and writes `particles.csv` and `particles.png` into the output folder.
pub fn particles(args: &ParticleStudyArgs) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    let threads = args.threads.count();
    let cases: [(String, [usize; 3], Option<usize>); 5] = [
        ("hexahedra 80 x 8 x 8".into(), FINE, None),
        ("hexahedra 10 x 1 x 1".into(), BAR, None),
        ("10 x 1 x 1 patches, n = 2".into(), BAR, Some(2)),
        ("10 x 1 x 1 patches, n = 3".into(), BAR, Some(3)),
        ("10 x 1 x 1 patches, n = 4".into(), BAR, Some(4)),
    ];
    let mut runs = Vec::new();
    for (name, cells, n) in &cases {
        let clock = std::time::Instant::now();
        let h = sharp_wave(*cells, *n, threads).with_context(|| name.clone())?;
        if !args.quiet {
            eprintln!("{name}: {:.1} s", clock.elapsed().as_secs_f64());
        }
        runs.push(h);
    }
    let (fine, coarse) = (&runs[0], &runs[1]);
    let mut csv = String::from("time");
    for end in ["held", "pulled"] {
        for (_, cells, n) in &cases {
            let mesh = format!("{}x{}x{}", cells[0], cells[1], cells[2]);
            csv.push_str(&format!(",{end}_{}", n.map_or(format!("hex_{mesh}"), |n| format!("n{n}_{mesh}"))));
        }
    }
    csv.push('\n');
    for i in 0..SAMPLES {
        csv.push_str(&format!("{:e}", fine.time[i]));
        for r in &runs {
            csv.push_str(&format!(",{:e}", r.held[i]));
        }
        for r in &runs {
            csv.push_str(&format!(",{:e}", r.pulled[i]));
        }
        csv.push('\n');
    }
    solver::io::write_atomic(&args.out.join("particles.csv"), csv.as_bytes())?;
    let curves: Vec<Curve> = cases
        .iter()
        .zip(&runs)
        .enumerate()
        .map(|(i, ((name, _, _), r))| Curve {
            label: if i == 0 {
                format!("{name} (reference)")
            } else {
                format!("{name}: rms {:.1} % (both ends) against it", 100.0 * rms(r, fine))
            },
            points: r.time.iter().zip(&r.held).map(|(t, f)| (1e3 * t, -1e-3 * f)).collect(),
            marker: None,
        })
        .collect();
    plot(&args.out.join("particles.png"), "Sharp wave through a bar: force at the held end", "force (kN)", &curves)?;
    if !args.quiet {
        for ((name, _, n), r) in cases.iter().zip(&runs).skip(1) {
            let same = if n.is_some() {
                format!(", against the same hexahedra {:.2} %", 100.0 * rms(r, coarse))
            } else {
                String::new()
            };
            eprintln!("{name}: rms against 80 x 8 x 8 {:.2} %{same}", 100.0 * rms(r, fine));
        }
        eprintln!(
            "wrote {} and {}",
            args.out.join("particles.csv").display(),
            args.out.join("particles.png").display()
        );
    }
    Ok(())
}
