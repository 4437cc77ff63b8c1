//! Command-line interface (clap): the top-level parser and the dispatch. Each
//! command owns its arguments and its `run` (`crate::commands`, and
//! `crate::explorer::native` for the window); this file only wraps and
//! dispatches. `spgcrack` with no command opens the explorer on the default
//! benchmark (the notched plate) and starts it running.

use crate::commands::args::positive_seconds;
use crate::commands::bench::BenchArgs;
use crate::commands::resume::ResumeArgs;
use crate::commands::run::RunArgs;
use crate::commands::shape_functions::ShapeArgs;
use crate::commands::shot::ShotArgs;
use crate::commands::study::{ConvergenceArgs, ParticleStudyArgs, RobustnessArgs};
use crate::explorer::ExploreArgs;
use crate::outputs::recording_args::RerunArgs;
use clap::{Parser, Subcommand};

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

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Open the explorer window on a scenario (the default with no command).
    Explore(ExploreArgs),
    /// Run a scenario headless to a time and write a picture of the 3D view (no display needed).
    Shot(ShotArgs),
    /// Run a scenario without a window and write history.csv, summary.json and VTK files.
    Run(RunArgs),
    /// Continue a run from a checkpoint (.ckpt), optionally with changed thresholds.
    Resume(ResumeArgs),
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
    Convergence(ConvergenceArgs),
    /// A sharp wave through a bar of hexahedra and of SPG patches with n = 2, 3, 4
    /// particles per axis, against a mesh 8 times finer (CSV, PNG).
    Particles(ParticleStudyArgs),
    /// The notched plate under small perturbations (time.cfl, particle_cfl, a 1e-6
    /// node jitter): crack times, area and their spread (CSV, PNG, table).
    Robustness(RobustnessArgs),
}

/// Runs the program with the process's arguments.
pub fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let distributable = matches!(cli.command, Some(Command::Run(_) | Command::Bench(_) | Command::Resume(_)));
    #[cfg(feature = "mpi")]
    let _universe = match launched_ranks(|name| std::env::var(name).ok()) {
        Some(n) if n > 1 && !distributable => {
            eprintln!(
                "error: started as one of {n} MPI ranks: only `spgcrack run`, `resume` and `bench` run over several ranks"
            );
            return std::process::ExitCode::from(2);
        }
        launched => match crate::distributed::start(launched) {
            Ok(u) => u,
            Err(e) => {
                eprintln!("error: starting MPI: {e:#}");
                return std::process::ExitCode::from(2);
            }
        },
    };
    #[cfg(not(feature = "mpi"))]
    if let Err(e) = check_mpi_launch(|name| std::env::var(name).ok()) {
        let _ = distributable;
        eprintln!("error: {e:#}");
        return std::process::ExitCode::from(2);
    }
    match run_cli(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            #[cfg(feature = "mpi")]
            if let Some(w) = crate::distributed::world().filter(|w| w.size > 1) {
                // The other ranks may be waiting in a collective: stop them all.
                crate::distributed::abort(w, &format!("{e:#}"));
            }
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

/// Runs a parsed command line.
pub fn run_cli(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        None if cli.rerun.any() => {
            let scenario = cli.scenario.unwrap_or_else(|| crate::session::DEFAULT_BENCHMARK.into());
            let mut args = RunArgs { rerun: cli.rerun, ..RunArgs::new(&scenario) }.with_overrides(cli.overrides);
            args.control.end_time = cli.end_time;
            args.control.vtk_every = 0;
            crate::commands::run::run(&args).map(|_| ())
        }
        None => crate::explorer::run_native(&ExploreArgs {
            scenario: cli.scenario,
            overrides: cli.overrides,
            ..ExploreArgs::default()
        }),
        Some(Command::Explore(args)) => crate::explorer::run_native(&args),
        Some(Command::Shot(args)) => crate::commands::shot::shot(&args),
        Some(Command::Run(args)) => crate::commands::run::run(&args).map(|_| ()),
        Some(Command::Resume(args)) => crate::commands::resume::resume(&args).map(|_| ()),
        Some(Command::Bench(args)) => crate::commands::bench::bench(&args),
        Some(Command::Study(Study::Convergence(args))) => crate::commands::study::convergence(&args),
        Some(Command::Study(Study::Particles(args))) => crate::commands::study::particles(&args),
        Some(Command::Study(Study::Robustness(args))) => crate::commands::study::robustness(&args).map(|_| ()),
        Some(Command::ShapeFunctions(args)) => crate::commands::shape_functions::shape_functions(&args),
        Some(Command::Scenarios) => crate::commands::scenarios::list(),
    }
}

/// How many MPI ranks a launcher (`mpirun`, `mpiexec`) started this process
/// among, from the variables it sets (`var` reads one): Open MPI's
/// `OMPI_COMM_WORLD_SIZE`, MPICH's and Intel MPI's `PMI_SIZE`. `None` when no
/// launcher started it.
pub fn launched_ranks(var: impl Fn(&str) -> Option<String>) -> Option<usize> {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE"].iter().find_map(|name| var(name)?.trim().parse().ok())
}

/// Refuses to start as one of several MPI ranks in a build without the `mpi`
/// feature: every rank would run the whole scenario and write the same files
/// over each other. One rank (`mpirun -np 1`) runs as usual.
pub fn check_mpi_launch(var: impl Fn(&str) -> Option<String>) -> anyhow::Result<()> {
    match launched_ranks(var) {
        Some(n) if n > 1 => anyhow::bail!(
            "started as one of {n} MPI ranks, but this spgcrack was built without the `mpi` feature: every rank would run the whole scenario and write the same files. Build with `--features mpi`, or start one process without mpirun (it uses every core; --threads N sets how many)"
        ),
        _ => Ok(()),
    }
}
