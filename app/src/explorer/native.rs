//! The desktop entry point: `spgcrack` with no arguments and `spgcrack explore`.

use super::{AutoShot, Driver, Explorer};
use crate::commands::args::ThreadsArg;
use crate::session::{Command, Session, Source};
use std::path::PathBuf;

/// Arguments of `spgcrack explore`.
#[derive(Debug, Clone, clap::Args)]
pub struct ExploreArgs {
    /// A scenario file (.toml) or the name of a built-in [default: notched_plate].
    pub scenario: Option<String>,
    /// Override a scenario value (repeatable), as for `run`.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub overrides: Vec<String>,
    /// Open paused instead of running at once.
    #[arg(long)]
    pub paused: bool,
    /// Solver threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
    /// Save a screenshot of the window to this PNG once the simulated time passes --screenshot-at, then quit.
    #[arg(long, value_name = "FILE.png")]
    pub screenshot: Option<PathBuf>,
    /// Simulated time (s) for --screenshot [default: 0].
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0)]
    pub screenshot_at: f64,
    /// Window size in points, WxH.
    #[arg(long, default_value = "1400x900", value_parser = crate::commands::args::parse_size)]
    pub size: [u32; 2],
    /// For --screenshot: zoom to the SPG particles first.
    #[arg(long)]
    pub screenshot_focus: bool,
    /// Simulated time between the snapshots a branch can start from (s)
    /// [default: the end time / 25].
    #[arg(long, value_name = "SECONDS", value_parser = positive_seconds)]
    pub snapshot_every: Option<f64>,
    /// Memory the snapshots may hold (8GiB, 500MB); older ones are thinned.
    #[arg(long, value_name = "SIZE", value_parser = solver::memory::parse_size, default_value = "512MiB")]
    pub snapshot_memory: u64,
}

/// A simulated time above zero (s).
fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("{s:?}: expected a time above 0 in seconds, e.g. 0.002")),
    }
}

impl Default for ExploreArgs {
    fn default() -> Self {
        ExploreArgs {
            scenario: None,
            overrides: Vec::new(),
            paused: false,
            threads: ThreadsArg::default(),
            screenshot: None,
            screenshot_at: 0.0,
            size: [1400, 900],
            screenshot_focus: false,
            snapshot_every: None,
            snapshot_memory: crate::session::timeline::DEFAULT_BUDGET,
        }
    }
}

/// Opens the explorer window (`spgcrack` with no arguments, `spgcrack explore`).
pub fn run_native(args: &ExploreArgs) -> anyhow::Result<()> {
    let source = match &args.scenario {
        Some(name) => Source::resolve(name).map_err(anyhow::Error::msg)?,
        None => Source::default_benchmark(),
    };
    let threads = args.threads.count();
    let mut session = Session::new(&source, &args.overrides, threads).map_err(anyhow::Error::msg)?;
    session.set_timeline(args.snapshot_every, args.snapshot_memory);
    if !args.paused {
        session.apply(Command::Run);
    }
    let [w, h] = args.size;
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default().with_title("spgcrack").with_inner_size([w as f32, h as f32]),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    let shot =
        args.screenshot.clone().map(|path| AutoShot { path, at: args.screenshot_at, focus: args.screenshot_focus });
    let (overrides, paused) = (args.overrides.clone(), args.paused);
    eframe::run_native(
        "spgcrack",
        options,
        Box::new(move |cc| {
            let ctx = cc.egui_ctx.clone();
            let thread = crate::session::solver_thread::SolverThread::spawn(session, move || ctx.request_repaint())?;
            let app = Explorer::new(Driver::Thread(thread), source, cc.wgpu_render_state.as_ref())?
                .with_overrides(overrides)
                .started_paused(paused);
            Ok(Box::new(app.with_auto_shot(shot)))
        }),
    )
    .map_err(|e| {
        anyhow::anyhow!(
            "cannot open the explorer window: {e}\n\
             (no display? `spgcrack run SCENARIO` and `spgcrack shot SCENARIO` work headless, \
             or run the window under `xvfb-run -a`)"
        )
    })
}
