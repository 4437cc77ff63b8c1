//! `spgcrack shot`: runs a scenario headless to a time and writes a picture of
//! the 3D view, through the same renderer as the window, with no display.

use crate::commands::args::{ScenarioArgs, ThreadsArg};
use crate::headless::progress::Progress;
use crate::render::{Camera, Scene, ViewOptions, ViewPreset, offscreen};
use anyhow::Context;
use solver::{Frame, Simulation};
use std::path::PathBuf;

/// Arguments of `spgcrack shot`.
#[derive(Debug, Clone, clap::Args)]
pub struct ShotArgs {
    /// The scenario and its overrides.
    #[command(flatten)]
    pub input: ScenarioArgs,
    /// Simulated time (s) of the picture.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = crate::commands::args::finite_seconds)]
    pub at: f64,
    /// The PNG to write.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
    /// Picture size in pixels, WxH.
    #[arg(long, default_value = "1280x800", value_parser = crate::commands::args::parse_size)]
    pub size: [u32; 2],
    /// View direction.
    #[arg(long, value_enum, default_value_t = ViewArg::Iso)]
    pub view: ViewArg,
    /// Displacement magnification.
    #[arg(long, default_value_t = 1.0)]
    pub magnification: f64,
    /// Draw element edges.
    #[arg(long)]
    pub edges: bool,
    /// Solver threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
    /// No progress line.
    #[arg(long)]
    pub quiet: bool,
    /// Memory limit, as for `run` [default: the memory available at the start].
    #[arg(long, value_name = "SIZE", value_parser = solver::memory::parse_size)]
    pub max_memory: Option<u64>,
}

/// The view directions `--view` offers (those of [`ViewPreset`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ViewArg {
    /// From +x, +y, +z.
    Iso,
    /// Looking along -z.
    Front,
    /// Looking along -y from above.
    Top,
    /// Looking along -x.
    Side,
}

impl ViewArg {
    /// The renderer's preset.
    pub fn preset(self) -> ViewPreset {
        match self {
            ViewArg::Iso => ViewPreset::Iso,
            ViewArg::Front => ViewPreset::Front,
            ViewArg::Top => ViewPreset::Top,
            ViewArg::Side => ViewPreset::Side,
        }
    }
}

/// Runs `args.input.scenario` to `args.at` and writes the picture.
pub fn shot(args: &ShotArgs) -> anyhow::Result<()> {
    let loaded = solver::scenario::load(&args.input.scenario, &args.input.overrides)?;
    let end = loaded.scenario.time.end_time;
    if !(args.at >= 0.0 && args.at <= end) {
        anyhow::bail!("--at {}: must be in [0, {end}] s (the scenario's time.end_time)", args.at);
    }
    let view = args.view.preset();
    if !(args.magnification >= 0.0 && args.magnification.is_finite()) {
        anyhow::bail!("--magnification {}: must be a finite number >= 0", args.magnification);
    }
    let max_memory = args.max_memory.unwrap_or_else(solver::memory::default_limit);
    let mut sim = Simulation::new_within(&loaded, args.threads.count(), max_memory)?;
    sim.check_steps(solver::DEFAULT_MAX_STEPS).map_err(|e| anyhow::anyhow!("{}: {e}", loaded.origin))?;
    let mut progress = Progress::new(args.at, !args.quiet);
    sim.advance_to(args.at, |s| progress.update(s.state.time, s.state.step))
        .with_context(|| format!("{} stopped before t = {} s", loaded.origin, args.at))?;
    progress.finish();
    let frame = Frame::capture(&sim);
    let options = ViewOptions { magnification: args.magnification as f32, edges: args.edges, ..ViewOptions::default() };
    let scene = Scene::build(&frame, &options);
    let (lo, hi) = frame.bounds();
    let camera = Camera::fit(lo, hi, view, args.size[0] as f32 / args.size[1] as f32);
    let mut gpu = offscreen::Offscreen::new().map_err(anyhow::Error::msg)?;
    let rgba = gpu.render(&scene, &camera, args.size).map_err(anyhow::Error::msg)?;
    offscreen::write_png(&args.out, args.size, &rgba)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    if !args.quiet {
        eprintln!(
            "{}: t = {:.4e} s, {} steps, {} enriched elements, {} particles, {} crack triangles -> {} ({})",
            loaded.scenario.name,
            frame.time,
            frame.step,
            frame.enriched_elements(),
            frame.particles.reference.len(),
            frame.crack_triangles(),
            args.out.display(),
            gpu.adapter
        );
    }
    Ok(())
}
