//! The headless runner behind `spgcrack run`: steps a scenario to its end time and
//! writes `history.csv` (a row per frame), `summary.json` and VTK frames.

use crate::cli::RunArgs;
use crate::progress::Progress;
use anyhow::Context;
use solver::{Simulation, history_header, history_values};
use std::path::PathBuf;
use std::time::Instant;

/// What a finished run reports.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// The output folder.
    pub out: PathBuf,
    /// Steps taken.
    pub steps: u64,
    /// Frames written to history.csv.
    pub frames: usize,
    /// Wall-clock time of the stepping (s).
    pub wall_secs: f64,
}

/// Runs a scenario headless.
pub fn run(args: &RunArgs) -> anyhow::Result<RunReport> {
    let mut overrides = args.overrides.clone();
    if let Some(t) = args.end_time {
        overrides.push(format!("time.end_time={t:e}"));
    }
    let loaded = solver::scenario::load(&args.scenario, &overrides)?;
    let out = args.out.clone().unwrap_or_else(|| {
        let stem = std::path::Path::new(&args.scenario).file_stem().map(|s| s.to_string_lossy().into_owned());
        PathBuf::from("out").join(stem.unwrap_or_else(|| "run".into()))
    });
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create output folder {}", out.display()))?;
    let threads = args.threads.map(usize::from);
    let mut sim = Simulation::new(&loaded, threads)?;
    let sc = &loaded.scenario;
    let end = sc.time.end_time;
    let interval = sc.frame_interval();
    if !args.quiet {
        eprintln!(
            "{}: {} elements, {} nodes, dt = {:.3e} s, {} to t = {end:e} s -> {}",
            sc.name,
            sim.model.mesh.elements.len(),
            sim.model.mesh.nodes.len(),
            sim.state.dt,
            loaded.origin,
            out.display()
        );
    }

    let header = history_header(&sim);
    let mut history = solver::io::HistoryWriter::create(&out.join("history.csv"), &header)
        .with_context(|| format!("cannot write {}", out.join("history.csv").display()))?;
    let mut vtk = crate::vtk_frames::VtkFrames::new(&out, args.vtk_every);
    history.row(&history_values(&sim))?;
    vtk.frame(&sim)?;
    let mut frames = 1;
    let mut progress = Progress::new(end, !args.quiet);
    let start = Instant::now();
    let mut result = Ok(());
    let mut k = 1u64;
    while sim.state.time < end {
        let target = (k as f64 * interval).min(end);
        k += 1;
        if let Err(e) = sim.advance_to(target, |s| progress.update(s.state.time, s.state.step)) {
            result = Err(e);
            break;
        }
        history.row(&history_values(&sim))?;
        vtk.frame(&sim)?;
        frames += 1;
    }
    progress.finish();
    let wall_secs = start.elapsed().as_secs_f64();
    history.finish()?;
    vtk.finish(&sim)?;
    crate::crack_output::write(&out, &sim)?;
    let status = match &result {
        Ok(()) => "completed".to_string(),
        Err(e) => format!("failed: {e}"),
    };
    crate::summary::write(&out.join("summary.json"), &loaded, &sim, frames, wall_secs, threads, &status)?;
    result.with_context(|| format!("{} stopped; what it computed so far is in {}", loaded.origin, out.display()))?;
    if !args.quiet {
        eprintln!(
            "done: {} steps in {wall_secs:.2} s ({:.0} steps/s), {frames} frames in {}",
            sim.state.step,
            sim.state.step as f64 / wall_secs.max(1e-9),
            out.display()
        );
    }
    Ok(RunReport { out, steps: sim.state.step, frames, wall_secs })
}
