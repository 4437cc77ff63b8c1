//! `spgcrack resume`: continues a run from a checkpoint, bit for bit as the run
//! would have gone on, or with changed thresholds as a branch of it.

use crate::commands::args::RunControlArgs;
use crate::commands::run::{CheckpointArgs, Leg, RunReport, drive};
use crate::outputs::recording_args::RerunArgs;
use anyhow::{Context, bail};
use solver::{Model, RunParams, Simulation};
use std::path::PathBuf;

/// Arguments of `spgcrack resume`.
#[derive(Debug, Clone, clap::Args)]
pub struct ResumeArgs {
    /// The checkpoint (.ckpt) to continue from.
    #[arg(value_name = "FILE.ckpt")]
    pub checkpoint: PathBuf,
    /// Change a value that is safe to change mid-run (crack.*,
    /// enrichment.adapt_threshold, time.end_time, output.*); repeatable.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub overrides: Vec<String>,
    /// End time, output folder, VTK frames, threads, progress.
    #[command(flatten)]
    pub control: RunControlArgs,
    /// Checkpoints of the resumed run.
    #[command(flatten)]
    pub checkpoints: CheckpointArgs,
    /// Rerun output.
    #[command(flatten)]
    pub rerun: RerunArgs,
}

/// Continues the run of `args.checkpoint`.
pub fn resume(args: &ResumeArgs) -> anyhow::Result<RunReport> {
    if args.checkpoint.to_string_lossy().ends_with(crate::commands::run::MANIFEST_SUFFIX) {
        return resume_ranks(args);
    }
    if let Some(n) = crate::cli::launched_ranks(|name| std::env::var(name).ok()).filter(|&n| n > 1) {
        bail!(
            "{}: a checkpoint of a run in one process, resumed on {n} MPI ranks: resume it without mpirun (a run over ranks checkpoints as t_<time>.mpi.json)",
            args.checkpoint.display()
        );
    }
    let ck = solver::io::checkpoint::read(&args.checkpoint)?;
    let (loaded, changed) = scenario_of(args, &ck)?;
    let threads = args.control.threads.count();
    let mut sim = Simulation::from_model(Model::new(&loaded)?, RunParams::new(&loaded.scenario), threads)?;
    restore_checked(&mut sim, ck, changed, &args.checkpoint)?;
    if !args.control.quiet {
        eprintln!("resuming {} at t = {:e} s (step {})", args.checkpoint.display(), sim.state.time, sim.state.step);
    }
    drive(&mut sim, &loaded, &leg(args, 1))
}

/// The scenario of checkpoint `ck` with `args`' changes (`--set`,
/// `--end-time`), and whether there are any.
fn scenario_of(
    args: &ResumeArgs,
    ck: &solver::io::checkpoint::Checkpoint,
) -> anyhow::Result<(solver::scenario::LoadedScenario, bool)> {
    crate::session::check_resume_overrides(&args.overrides).map_err(anyhow::Error::msg)?;
    let mut overrides = args.overrides.clone();
    if let Some(t) = args.control.end_time {
        overrides.push(format!("time.end_time={t:e}"));
    }
    let loaded = solver::scenario::from_text(&ck.scenario_text, ck.origin.clone(), ck.base_dir.clone(), &overrides)?;
    Ok((loaded, !overrides.is_empty()))
}

/// Restores `sim` (a whole run, or one rank's domain) from checkpoint `ck`
/// read from `file`: the same mesh (by digest), the checkpoint's parameters
/// unless the scenario was `changed`, and an end time still ahead.
fn restore_checked(
    sim: &mut Simulation,
    ck: solver::io::checkpoint::Checkpoint,
    changed: bool,
    file: &std::path::Path,
) -> anyhow::Result<()> {
    let digest = sim.mesh_digest();
    if digest != ck.mesh_digest {
        bail!(
            "{}: the mesh of {} is not the one the checkpoint was taken on (digest {digest:016x}, the checkpoint's {:016x}): was the mesh file changed?",
            file.display(),
            ck.origin,
            ck.mesh_digest
        );
    }
    let mut snapshot = ck.snapshot;
    if changed {
        // The changed scenario's parameters replace the checkpoint's.
        snapshot.params = sim.params.clone();
    }
    let time = snapshot.time();
    sim.restore(snapshot).with_context(|| format!("{}", file.display()))?;
    if time >= sim.params.end_time {
        bail!(
            "{}: the checkpoint is at t = {time:e} s, at or past the end time {:e} s (give a later --end-time)",
            file.display(),
            sim.params.end_time
        );
    }
    Ok(())
}

/// How the resumed run writes its outputs (`out/resumed` unless `--out`).
fn leg(args: &ResumeArgs, ranks: usize) -> Leg<'_> {
    let out = args.control.out.clone().unwrap_or_else(|| PathBuf::from("out/resumed"));
    Leg::new(out, &args.control, ranks, args.checkpoints, &args.rerun)
}

/// Continues a run over several MPI ranks from its manifest: each rank
/// restores its own domain's checkpoint, on as many ranks as wrote them.
fn resume_ranks(args: &ResumeArgs) -> anyhow::Result<RunReport> {
    let path = &args.checkpoint;
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let manifest: crate::commands::run::Manifest =
        serde_json::from_str(&text).with_context(|| format!("{}: not a checkpoint manifest", path.display()))?;
    #[cfg(feature = "mpi")]
    if let Some(world) = crate::distributed::world().filter(|w| w.size == manifest.ranks && w.size > 1) {
        return resume_domain(args, &manifest, world);
    }
    let launched = crate::cli::launched_ranks(|name| std::env::var(name).ok()).unwrap_or(1);
    bail!(
        "{}: a checkpoint of a run over {} MPI ranks, resumed on {launched}: resume it with `mpirun -np {} spgcrack resume` (a build with the mpi feature)",
        path.display(),
        manifest.ranks,
        manifest.ranks
    )
}

/// This rank's part of [`resume_ranks`].
#[cfg(feature = "mpi")]
fn resume_domain(
    args: &ResumeArgs,
    manifest: &crate::commands::run::Manifest,
    world: crate::distributed::World,
) -> anyhow::Result<RunReport> {
    let dir = args.checkpoint.parent().unwrap_or(std::path::Path::new("."));
    let piece = dir.join(manifest.pieces.get(world.rank).context("the manifest lists fewer pieces than ranks")?);
    let ck = solver::io::checkpoint::read(&piece)?;
    let (loaded, changed) = scenario_of(args, &ck)?;
    let whole = Model::new(&loaded)?;
    let threads = args.control.threads.count();
    let params = RunParams::new(&loaded.scenario);
    let mut local = crate::distributed::domain(&whole, params.clone(), threads, args.control.rebalance)?;
    restore_checked(&mut local, ck, changed, &piece)?;
    let (t, step) = (local.state.time, local.state.step);
    if t != manifest.time || step != manifest.step {
        bail!(
            "{}: this piece is at t = {t:e} s (step {step}), the manifest {} at t = {:e} s (step {}): the pieces of one checkpoint, t_<time>_rR.ckpt, go with their own t_<time>.mpi.json",
            piece.display(),
            args.checkpoint.display(),
            manifest.time,
            manifest.step
        );
    }
    if !args.control.quiet && world.rank == 0 {
        eprintln!("resuming {} at t = {t:e} s (step {step}) on {} ranks", args.checkpoint.display(), world.size);
    }
    crate::distributed::drive_ranks(local, whole, params, &loaded, &leg(args, world.size), world)
}
