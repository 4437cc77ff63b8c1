//! Command-line interface (clap). `spgcrack` with no command opens the explorer
//! on the default benchmark (the notched plate) and starts it running.

use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// Three-dimensional ductile crack propagation with h-adaptive meshfree-enriched FEM.
#[derive(Debug, Parser)]
#[command(name = "spgcrack", version = crate::VERSION, about, args_conflicts_with_subcommands = true)]
pub struct Cli {
    /// What to do; with none, opens the explorer on the notched-plate benchmark
    /// (or, with a --rerun flag, runs headless into the recording).
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Without a command: the scenario to open or record [default: notched_plate].
    #[arg(value_name = "SCENARIO")]
    pub scenario: Option<String>,
    /// Without a command: override a scenario value (repeatable).
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub overrides: Vec<String>,
    /// Without a command, with a --rerun flag: simulated end time (s).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = positive_seconds)]
    pub end_time: Option<f64>,
    /// Rerun output (without a command: a headless run).
    #[command(flatten)]
    pub rerun: RerunArgs,
}

pub use crate::recording_args::RerunArgs;

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Open the explorer window on a scenario (the default with no command).
    Explore(ExploreArgs),
    /// Run a scenario headless to a time and write a picture of the 3D view (no display needed).
    Shot(ShotArgs),
    /// Run a scenario without a window and write history.csv, summary.json and VTK files.
    Run(RunArgs),
    /// Time the hex8 elasto-plastic step on a generated block in plastic flow.
    Bench(BenchArgs),
    /// List the built-in scenarios.
    Scenarios,
    /// Print GMF shape functions and gradients of a node set at a point.
    ShapeFunctions(ShapeArgs),
    /// Studies that run several simulations.
    #[command(subcommand)]
    Study(Study),
}

/// The studies.
#[derive(Debug, Subcommand)]
pub enum Study {
    /// The jointed bars at k = 4, 5, 6 elements across: reaction-force histories (CSV, PNG).
    Convergence(StudyArgs),
    /// A sharp wave through a bar of hexahedra and of SPG patches with n = 2, 3, 4
    /// particles per axis, against a mesh 8 times finer (CSV, PNG).
    Particles(ParticleStudyArgs),
    /// The notched plate under small perturbations (time.cfl, particle_cfl, a 1e-6
    /// node jitter): crack times, area and their spread (CSV, PNG, table).
    Robustness(RobustnessArgs),
}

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
    /// Worker threads [default: all cores].
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// No progress lines (the table is still printed).
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `spgcrack study particles`.
#[derive(Debug, Clone, clap::Args)]
pub struct ParticleStudyArgs {
    /// Output folder.
    #[arg(long, default_value = "out/particles", value_name = "DIR")]
    pub out: PathBuf,
    /// Worker threads [default: all cores].
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// No progress lines.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `spgcrack study convergence`.
#[derive(Debug, Clone, clap::Args)]
pub struct StudyArgs {
    /// Mesh sizes (elements across each bar).
    #[arg(long, value_delimiter = ',', default_values_t = vec![4, 5, 6], value_parser = clap::value_parser!(usize))]
    pub ks: Vec<usize>,
    /// Simulated end time (s) [default: the scenario's 10 ms].
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = positive_seconds)]
    pub end_time: Option<f64>,
    /// Output folder.
    #[arg(long, default_value = "out/convergence", value_name = "DIR")]
    pub out: PathBuf,
    /// Worker threads [default: all cores].
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// No progress lines.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `spgcrack shape-functions`.
#[derive(Debug, Clone, clap::Args)]
pub struct ShapeArgs {
    /// CSV of node coordinates, one `x,y,z` per line (1D/2D: fewer columns).
    #[arg(long, value_name = "FILE.csv")]
    pub nodes: PathBuf,
    /// The evaluation point `x,y,z`.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub at: String,
    /// Prior weight: uniform, gaussian (beta = gamma / h^2) or spline (support A).
    #[arg(long, default_value = "uniform")]
    pub prior: String,
    /// Gaussian locality gamma.
    #[arg(long, default_value_t = 3.0)]
    pub gamma: f64,
    /// Gaussian length scale h (m).
    #[arg(long, default_value_t = 1.0)]
    pub h: f64,
    /// Spline support radius (m).
    #[arg(long, default_value_t = 1.0)]
    pub support: f64,
    /// JSON instead of CSV.
    #[arg(long)]
    pub json: bool,
}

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
    /// Solver threads [default: all cores].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// Save a screenshot of the window to this PNG once the simulated time passes --screenshot-at, then quit.
    #[arg(long, value_name = "FILE.png")]
    pub screenshot: Option<PathBuf>,
    /// Simulated time (s) for --screenshot [default: 0].
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0)]
    pub screenshot_at: f64,
    /// Window size in points, WxH.
    #[arg(long, default_value = "1400x900", value_parser = crate::shot::parse_size)]
    pub size: [u32; 2],
    /// For --screenshot: zoom to the SPG particles first.
    #[arg(long)]
    pub screenshot_focus: bool,
}

impl Default for ExploreArgs {
    fn default() -> Self {
        ExploreArgs {
            scenario: None,
            overrides: Vec::new(),
            paused: false,
            threads: None,
            screenshot: None,
            screenshot_at: 0.0,
            size: [1400, 900],
            screenshot_focus: false,
        }
    }
}

/// Arguments of `spgcrack shot`.
#[derive(Debug, Clone, clap::Args)]
pub struct ShotArgs {
    /// A scenario file (.toml) or the name of a built-in.
    pub scenario: String,
    /// Override a scenario value (repeatable), as for `run`.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub overrides: Vec<String>,
    /// Simulated time (s) of the picture.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = finite_seconds)]
    pub at: f64,
    /// The PNG to write.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
    /// Picture size in pixels, WxH.
    #[arg(long, default_value = "1280x800", value_parser = crate::shot::parse_size)]
    pub size: [u32; 2],
    /// View direction: iso, front, top or side.
    #[arg(long, default_value = "iso")]
    pub view: String,
    /// Displacement magnification.
    #[arg(long, default_value_t = 1.0)]
    pub magnification: f64,
    /// Draw element edges.
    #[arg(long)]
    pub edges: bool,
    /// Solver threads [default: all cores].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// No progress line.
    #[arg(long)]
    pub quiet: bool,
    /// Memory limit, as for `run` [default: the memory available at the start].
    #[arg(long, value_name = "SIZE", value_parser = solver::memory::parse_size)]
    pub max_memory: Option<u64>,
}

/// Arguments of `spgcrack run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// A scenario file (.toml) or the name of a built-in (see `spgcrack scenarios`).
    pub scenario: String,
    /// Override a scenario value, e.g. --set material.yield_stress=300e6 (repeatable).
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub overrides: Vec<String>,
    /// Simulated end time (s), overriding time.end_time.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = positive_seconds)]
    pub end_time: Option<f64>,
    /// Output folder [default: `out/SCENARIO-NAME`].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write a VTK frame every N output frames (0: none).
    #[arg(long, default_value_t = 10, value_name = "N")]
    pub vtk_every: usize,
    /// Worker threads [default: all cores]. Results are identical for any count.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// No progress line.
    #[arg(long)]
    pub quiet: bool,
    /// Refuse a run estimated to take more steps than this (end time over the
    /// initial stable step; enriched elements make the real count larger).
    #[arg(long, default_value_t = solver::DEFAULT_MAX_STEPS, value_name = "N")]
    pub max_steps: u64,
    /// Refuse a mesh, and stop enrichment, whose estimated memory is above this
    /// size (8GiB, 500MB, 2e9) [default: the memory available at the start].
    #[arg(long, value_name = "SIZE", value_parser = solver::memory::parse_size)]
    pub max_memory: Option<u64>,
    /// Rerun output.
    #[command(flatten)]
    pub rerun: RerunArgs,
}

/// Arguments of `spgcrack bench`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// Approximate number of elements (a cube of n^3) [default: 8000; 512 with --particles].
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=10_000_000))]
    pub elements: Option<u64>,
    /// Steps to time.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub steps: u64,
    /// Repetitions of each measurement; the fastest counts.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub repeat: u32,
    /// Threads of the parallel measurement [default: all cores]; 1 thread is always measured too.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Time SPG particles instead: every element enriched with N^3 particles (2, 3 or 4).
    #[arg(long, value_name = "N", num_args = 0..=1, default_missing_value = "4", value_parser = clap::value_parser!(u8).range(2..=4))]
    pub particles: Option<u8>,
}

/// Runs the program with the process's arguments.
pub fn main() -> std::process::ExitCode {
    match run_cli(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

/// A time flag's value: a finite number of seconds > 0.
fn positive_seconds(v: &str) -> Result<f64, String> {
    match v.trim().parse::<f64>() {
        Ok(t) if t > 0.0 && t.is_finite() => Ok(t),
        _ => Err(format!("'{v}': must be a finite time > 0 (s)")),
    }
}

/// A time flag's value: a finite number of seconds (the range is checked later).
fn finite_seconds(v: &str) -> Result<f64, String> {
    match v.trim().parse::<f64>() {
        Ok(t) if t.is_finite() => Ok(t),
        _ => Err(format!("'{v}': must be a finite time (s)")),
    }
}

/// Runs a parsed command line.
pub fn run_cli(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        None if cli.rerun.any() => {
            let args = RunArgs {
                scenario: cli.scenario.unwrap_or_else(|| "notched_plate".into()),
                overrides: cli.overrides,
                end_time: cli.end_time,
                out: None,
                vtk_every: 0,
                threads: None,
                quiet: false,
                max_steps: solver::DEFAULT_MAX_STEPS,
                max_memory: None,
                rerun: cli.rerun,
            };
            crate::run::run(&args).map(|_| ())
        }
        None => crate::explorer::run_native(&ExploreArgs {
            scenario: cli.scenario,
            overrides: cli.overrides,
            ..ExploreArgs::default()
        }),
        Some(Command::Explore(args)) => crate::explorer::run_native(&args),
        Some(Command::Shot(args)) => crate::shot::shot(&args),
        Some(Command::Run(args)) => crate::run::run(&args).map(|_| ()),
        Some(Command::Bench(args)) => crate::bench::bench(&args),
        Some(Command::Study(Study::Convergence(args))) => crate::study::convergence(&args),
        Some(Command::Study(Study::Particles(args))) => crate::study::particles(&args),
        Some(Command::Study(Study::Robustness(args))) => crate::study::robustness(&args).map(|_| ()),
        Some(Command::ShapeFunctions(args)) => crate::shape_functions::shape_functions(&args),
        Some(Command::Scenarios) => {
            for (name, text) in solver::scenario::BUILTINS {
                let title = text.lines().find_map(|l| l.strip_prefix("name = ")).unwrap_or("").trim_matches('"');
                println!("{name:16} {title}");
            }
            Ok(())
        }
    }
}
