//! `spgcrack shot`: runs a scenario headless to a time and writes a picture of
//! the 3D view, through the same renderer as the window, with no display; or,
//! with `--from --to --every`, a picture every interval (numbered PNGs, and an
//! animated GIF with `--gif`).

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
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = crate::commands::args::finite_seconds, required_unless_present = "from", conflicts_with = "from")]
    pub at: Option<f64>,
    /// An animation: the first picture's simulated time (s); with --to and --every.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = crate::commands::args::finite_seconds, requires_all = ["to", "every"])]
    pub from: Option<f64>,
    /// An animation: the last picture's simulated time (s).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = crate::commands::args::finite_seconds, requires = "from")]
    pub to: Option<f64>,
    /// An animation: simulated time between pictures (s), above 0.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = crate::commands::args::finite_seconds, requires = "from")]
    pub every: Option<f64>,
    /// The PNG to write; for an animation, the folder of numbered PNGs
    /// (`frame_0000.png`, ...).
    #[arg(long, value_name = "FILE.png|DIR")]
    pub out: PathBuf,
    /// For an animation: also write it as an animated GIF (10 pictures per second).
    #[arg(long, value_name = "FILE.gif", requires = "from")]
    pub gif: Option<PathBuf>,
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
    /// The field to colour by: plastic_strain, von_mises, pressure,
    /// max_principal, damage, displacement, velocity or kind.
    #[arg(long, default_value = "plastic_strain", value_parser = parse_field)]
    pub field: solver::Field,
    /// Colour the field over this fixed range, LO:HI, in the field's unit
    /// [default: 0 to each picture's largest; symmetric about 0 for pressure
    /// and max_principal]; a movie's colours then mean the same throughout.
    #[arg(long, value_name = "LO:HI", value_parser = parse_range)]
    pub range: Option<(f32, f32)>,
    /// A section plane, AXIS=VALUE (`z=0.25`): the body beyond it (coordinate
    /// above VALUE, in the scenario's length unit) is cut away, so the cut
    /// face shows the field inside.
    #[arg(long, value_name = "AXIS=VALUE", value_parser = crate::render::Clip::parse)]
    pub clip: Option<crate::render::Clip>,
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

/// `--field NAME`: one of [`solver::Field::ALL`]'s names; the error lists them.
fn parse_field(s: &str) -> Result<solver::Field, String> {
    solver::Field::from_name(s)
}

/// `LO:HI`, two finite numbers with `LO < HI` (negative for a signed field).
fn parse_range(s: &str) -> Result<(f32, f32), String> {
    let parsed =
        s.split_once(':').and_then(|(a, b)| Some((a.trim().parse::<f32>().ok()?, b.trim().parse::<f32>().ok()?)));
    match parsed {
        Some((lo, hi)) if lo.is_finite() && hi.is_finite() && lo < hi => Ok((lo, hi)),
        _ => Err(format!("{s:?}: expected LO:HI with LO < HI, e.g. 0:0.05 or -3e8:3e8")),
    }
}

/// The simulated times of the pictures: `--at`, or `--from` to `--to` every
/// `--every` (the last within a thousandth of an interval of `--to`), each
/// checked against the scenario's end time `end` (s).
pub fn picture_times(args: &ShotArgs, end: f64) -> anyhow::Result<Vec<f64>> {
    let within = |name: &str, t: f64| {
        if t >= 0.0 && t <= end {
            Ok(t)
        } else {
            Err(anyhow::anyhow!("--{name} {t}: must be in [0, {end}] s (the scenario's time.end_time)"))
        }
    };
    match (args.at, args.from, args.to, args.every) {
        (Some(at), ..) => Ok(vec![within("at", at)?]),
        (None, Some(from), Some(to), Some(every)) => {
            let (from, to) = (within("from", from)?, within("to", to)?);
            if to < from {
                anyhow::bail!("--to {to}: must not be before --from {from}");
            }
            if !(every > 0.0) {
                anyhow::bail!("--every {every}: must be above 0 s");
            }
            let count = ((to - from) / every + 1e-3).floor() as usize + 1;
            if count > 10_000 {
                anyhow::bail!("--every {every}: {count} pictures from {from} to {to} s; at most 10000");
            }
            Ok((0..count).map(|i| (from + i as f64 * every).min(to)).collect())
        }
        _ => anyhow::bail!("give --at, or --from, --to and --every"),
    }
}

/// Runs `args.input.scenario` to each picture's time and writes the pictures.
pub fn shot(args: &ShotArgs) -> anyhow::Result<()> {
    let loaded = solver::scenario::load(&args.input.scenario, &args.input.overrides)?;
    let times = picture_times(args, loaded.scenario.time.end_time)?;
    let view = args.view.preset();
    if !(args.magnification >= 0.0 && args.magnification.is_finite()) {
        anyhow::bail!("--magnification {}: must be a finite number >= 0", args.magnification);
    }
    if let Some(g) = &args.gif
        && g.extension().is_none_or(|e| e != "gif")
    {
        anyhow::bail!("--gif {}: the file name must end in .gif", g.display());
    }
    let [w, h] = args.size;
    if args.gif.is_some() && (w > u16::MAX as u32 || h > u16::MAX as u32) {
        anyhow::bail!("--size {w}x{h}: a GIF is at most 65535 pixels on a side");
    }
    let animation = args.from.is_some();
    if animation {
        std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    }
    let max_memory = args.max_memory.unwrap_or_else(solver::memory::default_limit);
    let mut sim = Simulation::new_within(&loaded, args.threads.count(), max_memory)?;
    sim.check_steps(solver::DEFAULT_MAX_STEPS).map_err(|e| anyhow::anyhow!("{}: {e}", loaded.origin))?;
    let last = times.last().copied().unwrap_or(0.0);
    let mut progress = Progress::new(last, !args.quiet);
    let mut gpu = offscreen::Offscreen::new().map_err(anyhow::Error::msg)?;
    let range =
        args.range.map_or(crate::render::ColourRange::Auto, |(lo, hi)| crate::render::ColourRange::Fixed(lo, hi));
    let options = ViewOptions {
        magnification: args.magnification as f32,
        edges: args.edges,
        range,
        clip: args.clip,
        ..ViewOptions::default()
    }
    .with_field(args.field);
    if let Some(c) = args.clip {
        let (lo, hi) = Frame::capture(&sim).bounds();
        let (a, b) = (lo[c.axis], hi[c.axis]);
        if !(a..=b).contains(&c.value) {
            let unit = loaded.scenario.units.table().length.symbol;
            anyhow::bail!(
                "--clip {}={}: the body spans {} from {a} to {b} {unit}",
                c.axis_name(),
                c.value,
                c.axis_name()
            );
        }
    }
    // One camera for every picture of an animation: the first one's, so the body moves in a still frame.
    let mut camera = None;
    let mut gif = args.gif.as_ref().map(|_| crate::render::gif::GifFrames::new(w as u16, h as u16));
    let mut frame = None;
    for (i, &t) in times.iter().enumerate() {
        sim.advance_to(t, |s| progress.update(s.state.time, s.state.step))
            .with_context(|| format!("{} stopped before t = {t} s", loaded.origin))?;
        let f = Frame::capture(&sim);
        let scene = Scene::build(&f, &options);
        let camera = camera.get_or_insert_with(|| {
            let (lo, hi) = f.bounds();
            Camera::fit(lo, hi, view, w as f32 / h as f32)
        });
        let mut rgba = gpu.render(&scene, camera, args.size).map_err(anyhow::Error::msg)?;
        let path = if animation { args.out.join(format!("frame_{i:04}.png")) } else { args.out.clone() };
        offscreen::write_png(&path, args.size, &rgba).with_context(|| format!("cannot write {}", path.display()))?;
        if let Some(g) = &mut gif {
            g.push(&mut rgba).with_context(|| "cannot encode the GIF".to_string())?;
        }
        frame = Some(f);
    }
    progress.finish();
    if let (Some(g), Some(path)) = (gif, &args.gif) {
        let bytes = g.finish().with_context(|| "cannot encode the GIF".to_string())?;
        solver::io::write_atomic(path, &bytes).with_context(|| format!("cannot write {}", path.display()))?;
    }
    if !args.quiet
        && let Some(frame) = frame
    {
        let what = match (&args.gif, animation) {
            (Some(g), _) => format!("{} pictures in {} and {}", times.len(), args.out.display(), g.display()),
            (None, true) => format!("{} pictures in {}", times.len(), args.out.display()),
            (None, false) => args.out.display().to_string(),
        };
        eprintln!(
            "{}: t = {:.4e} s, {} steps, {} enriched elements, {} particles, {} crack triangles -> {what} ({})",
            loaded.scenario.name,
            frame.time,
            frame.step,
            frame.enriched_elements(),
            frame.particles.reference.len(),
            frame.crack_triangles(),
            gpu.adapter
        );
    }
    Ok(())
}
