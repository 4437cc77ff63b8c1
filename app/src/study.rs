//! `spgcrack study convergence`: the jointed bars at several mesh sizes, their
//! reaction-force histories in one CSV and one plot (paper Fig. 13).

use crate::cli::{RunArgs, StudyArgs};
use anyhow::{Context, anyhow, bail};
use plotters::prelude::*;
use std::path::Path;

/// The font the plots use (DejaVu Sans, assets/fonts, its licence beside it).
const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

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
            rerun: Default::default(),
        };
        crate::run::run(&run).with_context(|| format!("jointed bars, k = {k}"))?;
        series.push((k, read_force(&dir.join("history.csv"))?));
        initiations.push(first_initiation(&dir.join("summary.json"))?);
    }
    // CSV: time and one force column per mesh; frames fall on the same times.
    let mut csv = String::from("time");
    for (k, _) in &series {
        csv.push_str(&format!(",reaction_right_end_x_k{k}"));
    }
    csv.push('\n');
    let rows = series.iter().map(|(_, s)| s.len()).min().unwrap_or(0);
    for r in 0..rows {
        csv.push_str(&format!("{:e}", series[0].1[r].0));
        for (_, s) in &series {
            csv.push_str(&format!(",{:e}", s[r].1));
        }
        csv.push('\n');
    }
    solver::io::write_atomic(&args.out.join("convergence.csv"), csv.as_bytes())?;
    plot(&args.out.join("convergence.png"), &series, &initiations)?;
    if !args.quiet {
        eprintln!(
            "wrote {} and {}",
            args.out.join("convergence.csv").display(),
            args.out.join("convergence.png").display()
        );
    }
    Ok(())
}

/// `(time, reaction_right_end_x)` of a history file.
fn read_force(path: &Path) -> anyhow::Result<Vec<(f64, f64)>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "reaction_right_end_x")
        .ok_or_else(|| anyhow!("{}: no reaction_right_end_x column", path.display()))?;
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            Ok((v[0].parse::<f64>()?, v[col].parse::<f64>()?))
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

/// Draws the force histories (MN against ms) to a PNG, written atomically, with a
/// dashed vertical line at each mesh's first crack initiation (s) where it has one.
pub fn plot(path: &Path, series: &[(usize, Vec<(f64, f64)>)], initiations: &[Option<f64>]) -> anyhow::Result<()> {
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    let (w, h) = (1200u32, 700u32);
    let mut buf = vec![0u8; (w * h * 3) as usize];
    let (mut t1, mut f0, mut f1) = (0.0f64, 0.0f64, 0.0f64);
    for (_, s) in series {
        for &(t, f) in s {
            t1 = t1.max(1e3 * t);
            f0 = f0.min(1e-6 * f);
            f1 = f1.max(1e-6 * f);
        }
    }
    let pad = 0.05 * (f1 - f0).max(1e-9);
    // Room above the curves for the legend.
    let top = f1 + 6.0 * pad;
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e:?}"))?;
        let mut chart = ChartBuilder::on(&root)
            .caption("Jointed bars: reaction force at the pulled end", ("sans-serif", 28))
            .margin(20)
            .x_label_area_size(60)
            .y_label_area_size(90)
            .build_cartesian_2d(0.0..t1.max(1e-9), (f0 - pad)..top)
            .map_err(|e| anyhow!("{e:?}"))?;
        chart
            .configure_mesh()
            .x_desc("time (ms)")
            .y_desc("reaction force (MN)")
            .label_style(("sans-serif", 18))
            .axis_desc_style(("sans-serif", 22))
            .draw()
            .map_err(|e| anyhow!("{e:?}"))?;
        let colors = [RGBColor(31, 119, 180), RGBColor(214, 39, 40), RGBColor(44, 160, 44), RGBColor(148, 103, 189)];
        for (i, (k, s)) in series.iter().enumerate() {
            let c = colors[i % colors.len()];
            let elements = 2 * 15 * k * k * k;
            chart
                .draw_series(LineSeries::new(s.iter().map(|&(t, f)| (1e3 * t, 1e-6 * f)), c.stroke_width(2)))
                .map_err(|e| anyhow!("{e:?}"))?
                .label(match initiations.get(i).copied().flatten() {
                    Some(t) => format!("k = {k} ({elements} elements), crack at {:.2} ms (dashed)", 1e3 * t),
                    None => format!("k = {k} ({elements} elements), no crack"),
                })
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3)));
            if let Some(t) = initiations.get(i).copied().flatten() {
                let dashes = (0..40).map(|j| {
                    let y = |q: f64| f0 - pad + (top - f0 + pad) * q / 40.0;
                    PathElement::new(vec![(1e3 * t, y(j as f64)), (1e3 * t, y(j as f64 + 0.5))], c.stroke_width(1))
                });
                chart.draw_series(dashes).map_err(|e| anyhow!("{e:?}"))?;
            }
        }
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 20))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| anyhow!("{e:?}"))?;
        root.present().map_err(|e| anyhow!("{e:?}"))?;
    }
    let mut png_bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png_bytes, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.write_header()?.write_image_data(&buf)?;
    }
    solver::io::write_atomic(path, &png_bytes)?;
    Ok(())
}
