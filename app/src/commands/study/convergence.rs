//! `spgcrack study convergence`: the jointed bars at several mesh sizes, their
//! reaction-force histories in one CSV and one plot (paper Fig. 13).

use super::plot::{Curve, plot};
use crate::commands::args::{RunControlArgs, ThreadsArg};
use crate::commands::run::{RunArgs, RunReport};
use anyhow::{Context, anyhow, bail};
use std::path::PathBuf;

/// Arguments of `spgcrack study convergence`.
#[derive(Debug, Clone, clap::Args)]
pub struct ConvergenceArgs {
    /// Mesh sizes (elements across each bar).
    #[arg(long, value_delimiter = ',', default_values_t = vec![4, 5, 6], value_parser = clap::value_parser!(usize))]
    pub ks: Vec<usize>,
    /// Simulated end time (s) [default: the scenario's 10 ms].
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = crate::commands::args::positive_seconds)]
    pub end_time: Option<f64>,
    /// Output folder.
    #[arg(long, default_value = "out/convergence", value_name = "DIR")]
    pub out: PathBuf,
    /// Solver threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
    /// No progress lines.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs the study and writes `convergence.csv` and `convergence.png` into the output folder.
pub fn convergence(args: &ConvergenceArgs) -> anyhow::Result<()> {
    let ks = &args.ks;
    if ks.is_empty() {
        bail!("--ks needs at least one mesh size");
    }
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    let mut series: Vec<(usize, Vec<(f64, f64)>)> = Vec::new();
    let mut initiations = Vec::new();
    for &k in ks {
        let dir = args.out.join(format!("k{k}"));
        let control = RunControlArgs {
            end_time: args.end_time,
            out: Some(dir),
            vtk_every: 0,
            threads: args.threads,
            quiet: args.quiet,
            ..RunControlArgs::default()
        };
        let run = RunArgs { control, ..RunArgs::new("jointed_bars") }.with_overrides([format!("mesh.k={k}")]);
        let report = crate::commands::run::run(&run).with_context(|| format!("jointed bars, k = {k}"))?;
        series.push((k, force_history(&report)?));
        initiations.push(report.first_crack);
    }
    // CSV: a time and a force column per mesh (each mesh's frames fall on its own
    // steps, the first at or after each output time); shorter columns end blank.
    let mut csv = String::new();
    for (i, (k, _)) in series.iter().enumerate() {
        csv.push_str(&format!("{}time_k{k},reaction_right_end_x_k{k}", if i > 0 { "," } else { "" }));
    }
    csv.push('\n');
    let rows = series.iter().map(|(_, s)| s.len()).max().unwrap_or(0);
    for r in 0..rows {
        for (i, (_, s)) in series.iter().enumerate() {
            if i > 0 {
                csv.push(',');
            }
            if let Some((t, f)) = s.get(r) {
                csv.push_str(&format!("{t:e},{f:e}"));
            } else {
                csv.push(',');
            }
        }
        csv.push('\n');
    }
    solver::io::write_atomic(&args.out.join("convergence.csv"), csv.as_bytes())?;
    let curves: Vec<Curve> = series
        .iter()
        .zip(&initiations)
        .map(|((k, s), t)| Curve {
            label: match (2 * 15 * k * k * k, t) {
                (elements, Some(t)) => format!("k = {k} ({elements} elements), crack at {:.2} ms (dashed)", 1e3 * t),
                (elements, None) => format!("k = {k} ({elements} elements), no crack"),
            },
            points: s.iter().map(|&(t, f)| (1e3 * t, 1e-6 * f)).collect(),
            marker: t.map(|t| 1e3 * t),
        })
        .collect();
    plot(
        &args.out.join("convergence.png"),
        "Jointed bars: reaction force at the pulled end",
        "reaction force (MN)",
        &curves,
    )?;
    // Agreement with the finest mesh, before and after the first crack of any
    // mesh: rms difference relative to the finest mesh's largest force, on the
    // finest mesh's frame times (the others interpolated).
    if let (Some((kf, fine)), Some(t_crack)) = (series.last(), initiations.iter().flatten().copied().reduce(f64::min)) {
        let peak = fine.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
        for (k, s) in &series[..series.len() - 1] {
            let rms = |keep: &dyn Fn(f64) -> bool| {
                let d: Vec<f64> = fine.iter().filter(|p| keep(p.0)).map(|&(t, f)| interpolate(s, t) - f).collect();
                (d.iter().map(|x| x * x).sum::<f64>() / d.len().max(1) as f64).sqrt() / peak
            };
            println!(
                "k = {k} against k = {kf}: rms {:.2} % before the first crack ({:.2} ms), {:.2} % after (of the largest force {:.3e} N)",
                100.0 * rms(&|t| t < t_crack),
                1e3 * t_crack,
                100.0 * rms(&|t| t >= t_crack),
                peak
            );
        }
    }
    if !args.quiet {
        eprintln!(
            "wrote {} and {}",
            args.out.join("convergence.csv").display(),
            args.out.join("convergence.png").display()
        );
    }
    Ok(())
}

/// `s` (time-ordered `(t, f)`) at time `t`, linear between samples, held at the ends.
fn interpolate(s: &[(f64, f64)], t: f64) -> f64 {
    let i = s.partition_point(|p| p.0 < t);
    match (s.get(i.wrapping_sub(1)), s.get(i)) {
        (Some(a), Some(b)) if b.0 > a.0 => a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0),
        (_, Some(b)) => b.1,
        (Some(a), None) => a.1,
        (None, None) => f64::NAN,
    }
}

/// `(time, reaction_right_end_x)` of a run's history.
fn force_history(report: &RunReport) -> anyhow::Result<Vec<(f64, f64)>> {
    let col = report
        .header
        .iter()
        .position(|h| h == "reaction_right_end_x")
        .ok_or_else(|| anyhow!("{}: no reaction_right_end_x column", report.out.display()))?;
    Ok(report.history.iter().map(|row| (row[0], row[col])).collect())
}
