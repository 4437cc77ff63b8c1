//! `spgcrack study robustness`: the notched plate under small physical
//! perturbations (the step's cfl, the particles' cfl, a 1e-6 jitter of the
//! interior nodes), and how far its crack outcomes spread: a CSV of the runs, a
//! plot of their crack areas, and a min / median / max table.

use super::plot::{Curve, plot};
use crate::commands::args::ThreadsArg;
use anyhow::Context;
use solver::Simulation;
use solver::mesh::PlateParams;
use solver::scenario::MeshSpec;
use std::path::PathBuf;

/// Arguments of `spgcrack study robustness`.
#[derive(Debug, Clone, clap::Args)]
pub struct RobustnessArgs {
    /// The scenario (a notched-plate mesh).
    #[arg(long, default_value = "notched_plate", value_name = "SCENARIO")]
    pub scenario: String,
    /// `key.path=value` overrides applied to every run before its perturbation.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Output folder.
    #[arg(long, default_value = "out/robustness", value_name = "DIR")]
    pub out: PathBuf,
    /// Solver threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
    /// No progress lines (the table is still printed).
    #[arg(long)]
    pub quiet: bool,
}

/// One perturbed run: its label and the overrides that make it.
struct Variant {
    label: String,
    overrides: Vec<String>,
}

/// The perturbations, each parameter moved alone: three values of each (the
/// plate's own cfl 0.9 and particle cfl 0.8 among them, so two runs are the
/// scenario itself).
fn variants() -> Vec<Variant> {
    let v = |label: &str, o: &[String]| Variant { label: label.to_string(), overrides: o.to_vec() };
    let mut out = Vec::new();
    for cfl in ["0.7", "0.8", "0.9"] {
        out.push(v(&format!("time.cfl = {cfl}"), &[format!("time.cfl={cfl}")]));
    }
    for cfl in ["0.6", "0.7", "0.8"] {
        out.push(v(&format!("particle_cfl = {cfl}"), &[format!("enrichment.particle_cfl={cfl}")]));
    }
    for seed in 1..=3 {
        out.push(v(
            &format!("jitter 1e-6 seed {seed}"),
            &["mesh.jitter=1e-6".to_string(), format!("mesh.jitter_seed={seed}")],
        ));
    }
    out
}

/// What one run gave.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The perturbation.
    pub label: String,
    /// Steps taken.
    pub steps: u64,
    /// First enrichment (s).
    pub first_enrichment: Option<f64>,
    /// First crack initiation (s).
    pub first_crack: Option<f64>,
    /// First merge of two cracks (s).
    pub merge: Option<f64>,
    /// Crack area at the end (m^2).
    pub area: f64,
    /// Enriched elements at the end.
    pub enriched: usize,
    /// Cracks at the end.
    pub cracks: usize,
    /// Whether a crack starts within an element and a half of each notch tip.
    pub both_tips: bool,
    /// Fastest crack-tip advance (m/s).
    pub max_tip_speed: f64,
    /// `(time ms, crack area m^2)` every output interval.
    pub area_history: Vec<(f64, f64)>,
}

/// Runs one variant of the scenario to its end.
fn run_one(args: &RobustnessArgs, variant: &Variant) -> anyhow::Result<Outcome> {
    let mut overrides = args.overrides.clone();
    overrides.extend(variant.overrides.iter().cloned());
    let loaded = solver::scenario::load(&args.scenario, &overrides)?;
    let MeshSpec::NotchedPlate(plate) = &loaded.scenario.mesh.spec else {
        anyhow::bail!("{}: the robustness study needs a notched_plate mesh", loaded.origin);
    };
    let tips = notch_tips(plate);
    let mut sim = Simulation::new(&loaded, args.threads.count())?;
    let end = loaded.scenario.time.end_time;
    let interval = loaded.scenario.frame_interval();
    let mut area_history = vec![(0.0, 0.0)];
    let mut next = interval;
    sim.advance_to(end, |s| {
        if s.state.time >= next || s.state.time >= end {
            area_history.push((1e3 * s.state.time, s.state.cracks.iter().map(|c| c.area()).sum()));
            next = solver::next_frame_time(s.state.time, interval);
        }
    })
    .with_context(|| format!("{}: {}", loaded.origin, variant.label))?;
    let cracks = &sim.state.cracks;
    let (dx, dy) = (plate.width / plate.cells[0] as f64, plate.height / plate.cells[1] as f64);
    let both_tips = tips.iter().all(|tip| {
        cracks.iter().any(|c| {
            c.triangles.first().is_some_and(|t| {
                let centre = [(t[0][0] + t[1][0] + t[2][0]) / 3.0, (t[0][1] + t[1][1] + t[2][1]) / 3.0];
                (centre[0] - tip[0]).abs() < 1.5 * dx && (centre[1] - tip[1]).abs() < 1.5 * dy
            })
        })
    });
    Ok(Outcome {
        label: variant.label.clone(),
        steps: sim.state.step,
        first_enrichment: sim.state.enrichment.first_time,
        first_crack: cracks.iter().map(|c| c.initiation_time).reduce(f64::min),
        merge: cracks.iter().filter_map(|c| c.merge_time).reduce(f64::min),
        area: cracks.iter().map(|c| c.area()).sum(),
        enriched: sim.enriched_elements(),
        cracks: cracks.len(),
        both_tips,
        max_tip_speed: cracks.iter().map(|c| c.max_tip_speed).fold(0.0, f64::max),
        area_history,
    })
}

/// The two notch tips `(x, y)` (m) of a plate.
fn notch_tips(p: &PlateParams) -> [[f64; 2]; 2] {
    let (dx, dy) = (p.width / p.cells[0] as f64, p.height / p.cells[1] as f64);
    let depth = p.notch_depth_cells as f64 * dx;
    [[depth, p.left_notch_row as f64 * dy], [p.width - depth, p.right_notch_row as f64 * dy]]
}

/// Min, median and max of some values (`None` when there are none).
pub fn min_median_max(values: &[f64]) -> Option<(f64, f64, f64)> {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = match n {
        0 => return None,
        _ if n % 2 == 1 => v[n / 2],
        _ => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    };
    Some((v[0], median, v[n - 1]))
}

/// The study's table: one line per outcome, min / median / max and the spread
/// `(max - min) / median` in percent.
pub fn table(outcomes: &[Outcome]) -> String {
    type Metric = Box<dyn Fn(&Outcome) -> Option<f64>>;
    let rows: [(&str, f64, Metric); 5] = [
        ("first enrichment (ms)", 1e3, Box::new(|o| o.first_enrichment)),
        ("first crack (ms)", 1e3, Box::new(|o| o.first_crack)),
        ("merge (ms)", 1e3, Box::new(|o| o.merge)),
        ("final crack area (m^2)", 1.0, Box::new(|o| Some(o.area))),
        ("enriched elements", 1.0, Box::new(|o| Some(o.enriched as f64))),
    ];
    let mut s = format!("{:24} {:>10} {:>10} {:>10} {:>9}  runs\n", "", "min", "median", "max", "spread");
    for (name, scale, get) in &rows {
        let values: Vec<f64> = outcomes.iter().filter_map(get).map(|v| v * scale).collect();
        let missing = outcomes.len() - values.len();
        match min_median_max(&values) {
            Some((lo, mid, hi)) => s.push_str(&format!(
                "{name:24} {lo:>10.2} {mid:>10.2} {hi:>10.2} {:>8.2}%  {}{}\n",
                100.0 * (hi - lo) / mid.abs().max(f64::MIN_POSITIVE),
                values.len(),
                if missing > 0 { format!(" ({missing} without)") } else { String::new() }
            )),
            None => s.push_str(&format!("{name:24} {:>10}  none of {} runs\n", "-", outcomes.len())),
        }
    }
    let tips = outcomes.iter().filter(|o| o.both_tips).count();
    s.push_str(&format!("both notch tips cracked in {tips} of {} runs\n", outcomes.len()));
    s
}

/// Runs the study: `robustness.csv`, `robustness.png` and the table on stdout.
pub fn robustness(args: &RobustnessArgs) -> anyhow::Result<Vec<Outcome>> {
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    let mut outcomes = Vec::new();
    for v in variants() {
        let start = std::time::Instant::now();
        let o = run_one(args, &v)?;
        if !args.quiet {
            eprintln!(
                "{:24} {:6} steps, {:5.1} s: first crack {}, merge {}, area {:.0} m^2",
                o.label,
                o.steps,
                start.elapsed().as_secs_f64(),
                ms(o.first_crack),
                ms(o.merge),
                o.area
            );
        }
        outcomes.push(o);
    }
    let mut csv = String::from(
        "run,steps,first_enrichment,first_crack,merge_time,crack_area,enriched_elements,cracks,both_tips,max_tip_speed\n",
    );
    let opt = |x: Option<f64>| x.map(|t| format!("{t:e}")).unwrap_or_default();
    for o in &outcomes {
        csv.push_str(&format!(
            "{},{},{},{},{},{:e},{},{},{},{:e}\n",
            o.label,
            o.steps,
            opt(o.first_enrichment),
            opt(o.first_crack),
            opt(o.merge),
            o.area,
            o.enriched,
            o.cracks,
            o.both_tips,
            o.max_tip_speed
        ));
    }
    solver::io::write_atomic(&args.out.join("robustness.csv"), csv.as_bytes())?;
    let curves: Vec<Curve> = outcomes
        .iter()
        .map(|o| Curve {
            label: format!("{}: first crack {} ms", o.label, ms(o.first_crack)),
            points: o.area_history.clone(),
            marker: o.merge.map(|t| 1e3 * t),
        })
        .collect();
    plot(
        &args.out.join("robustness.png"),
        "Notched plate under small perturbations: crack area (merge dashed)",
        "crack area (m^2)",
        &curves,
    )?;
    print!("{}", table(&outcomes));
    if !args.quiet {
        eprintln!(
            "wrote {} and {}",
            args.out.join("robustness.csv").display(),
            args.out.join("robustness.png").display()
        );
    }
    Ok(outcomes)
}

fn ms(t: Option<f64>) -> String {
    t.map(|t| format!("{:.2}", 1e3 * t)).unwrap_or_else(|| "-".into())
}

#[cfg(test)]
mod tests {
    use super::min_median_max;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(min_median_max(&[3.0, 1.0, 2.0]), Some((1.0, 2.0, 3.0)));
        assert_eq!(min_median_max(&[4.0, 1.0, 2.0, 3.0]), Some((1.0, 2.5, 4.0)));
        assert_eq!(min_median_max(&[]), None);
    }
}
