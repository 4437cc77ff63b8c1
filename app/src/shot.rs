//! `spgcrack shot`: runs a scenario headless to a time and writes a picture of
//! the 3D view, through the same renderer as the window, with no display.

use crate::cli::ShotArgs;
use crate::progress::Progress;
use crate::render::{Camera, Scene, ViewOptions, ViewPreset, offscreen};
use anyhow::Context;
use solver::{Frame, Simulation};

/// Parses `WxH` (each 16 to 8192 pixels).
pub fn parse_size(s: &str) -> Result<[u32; 2], String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("--size {s}: expected WIDTHxHEIGHT, e.g. 1280x800"))?;
    let p = |v: &str| -> Result<u32, String> {
        let n: u32 = v.trim().parse().map_err(|_| format!("--size {s}: `{v}` is not a whole number"))?;
        if (16..=8192).contains(&n) { Ok(n) } else { Err(format!("--size {s}: {n} is outside 16..=8192 pixels")) }
    };
    Ok([p(w)?, p(h)?])
}

/// Runs `args.scenario` to `args.at` and writes the picture.
pub fn shot(args: &ShotArgs) -> anyhow::Result<()> {
    let loaded = solver::scenario::load(&args.scenario, &args.overrides)?;
    let end = loaded.scenario.time.end_time;
    if !(args.at >= 0.0 && args.at <= end) {
        anyhow::bail!("--at {}: must be in [0, {end}] s (the scenario's time.end_time)", args.at);
    }
    let view = ViewPreset::from_name(&args.view)
        .with_context(|| format!("--view {}: allowed are iso, front, top, side", args.view))?;
    if !(args.magnification >= 0.0 && args.magnification.is_finite()) {
        anyhow::bail!("--magnification {}: must be a finite number >= 0", args.magnification);
    }
    let max_memory = args.max_memory.unwrap_or_else(solver::memory::default_limit);
    let mut sim = Simulation::new_within(&loaded, args.threads.map(usize::from), max_memory)?;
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
