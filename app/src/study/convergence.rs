//! `spgcrack study convergence`: the jointed bars at several mesh sizes, their
//! reaction-force histories in one CSV and one plot (paper Fig. 13).

use super::plot::{Curve, plot};
use crate::cli::{RunArgs, StudyArgs};
use anyhow::{Context, anyhow, bail};
use std::path::Path;

/// Runs the study and writes `convergence.csv` and `convergence.png` into the output folder.
pub fn convergence(args: &StudyArgs) -> anyhow::Result<()> {
    let ks = &args.ks;
    if ks.is_empty() {
        bail!("--ks needs at least one mesh size");
    }
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    let mut series: Vec<(usize, Vec<(f64, f64)>)> = Vec::new();
    let mut initiations = Vec::new();
    for &k in ks {
        let dir = args.out.join(format!("k{k}"));
        let run = RunArgs {
            scenario: "jointed_bars".into(),
            overrides: vec![format!("mesh.k={k}")],
            end_time: args.end_time,
            out: Some(dir.clone()),
            vtk_every: 0,
            threads: args.threads,
            quiet: args.quiet,
            max_steps: solver::DEFAULT_MAX_STEPS,
            max_memory: None,
            rerun: Default::default(),
        };
        crate::run::run(&run).with_context(|| format!("jointed bars, k = {k}"))?;
        series.push((k, read_force(&dir.join("history.csv"))?));
        initiations.push(first_initiation(&dir.join("summary.json"))?);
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

/// `(time, reaction_right_end_x)` of a history file.
fn read_force(path: &Path) -> anyhow::Result<Vec<(f64, f64)>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "reaction_right_end_x")
        .ok_or_else(|| anyhow!("{}: no reaction_right_end_x column", path.display()))?;
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            let field = |i: usize| v.get(i).ok_or_else(|| anyhow!("{}: short line {l:?}", path.display()));
            Ok((field(0)?.parse::<f64>()?, field(col)?.parse::<f64>()?))
        })
        .collect()
}

/// The earliest crack initiation time (s) a run's `summary.json` lists, if any.
fn first_initiation(path: &Path) -> anyhow::Result<Option<f64>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text).with_context(|| format!("{}", path.display()))?;
    let times = v["cracks"].as_array().into_iter().flatten().filter_map(|c| c["initiation_time"].as_f64());
    Ok(times.reduce(f64::min))
}
