//! `spgcrack resume`: continues a run from a checkpoint, bit for bit as the run
//! would have gone on, or with changed thresholds as a branch of it.

use crate::commands::args::ThreadsArg;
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
    /// Simulated end time (s), overriding time.end_time.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = crate::commands::args::positive_seconds)]
    pub end_time: Option<f64>,
    /// Output folder [default: `out/resumed`].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write a VTK frame every N output frames (0: none).
    #[arg(long, default_value_t = 10, value_name = "N")]
    pub vtk_every: usize,
    /// Solver threads.
    #[command(flatten)]
    pub threads: ThreadsArg,
    /// No progress line.
    #[arg(long)]
    pub quiet: bool,
    /// Checkpoints of the resumed run.
    #[command(flatten)]
    pub checkpoints: CheckpointArgs,
    /// Rerun output.
    #[command(flatten)]
    pub rerun: RerunArgs,
}

/// Refuses an override of a key not safe mid-run
/// ([`crate::session::RESUME_SAFE_KEYS`]), naming it.
pub fn check_overrides(overrides: &[String]) -> anyhow::Result<()> {
    crate::session::check_resume_overrides(overrides).map_err(anyhow::Error::msg)
}

/// Continues the run of `args.checkpoint`.
pub fn resume(args: &ResumeArgs) -> anyhow::Result<RunReport> {
    let ck = solver::io::checkpoint::read(&args.checkpoint)?;
    check_overrides(&args.overrides)?;
    let mut overrides = args.overrides.clone();
    if let Some(t) = args.end_time {
        overrides.push(format!("time.end_time={t:e}"));
    }
    let loaded = solver::scenario::from_text(&ck.scenario_text, ck.origin.clone(), ck.base_dir.clone(), &overrides)?;
    let model = Model::new(&loaded)?;
    let digest = model.mesh_digest();
    if digest != ck.mesh_digest {
        bail!(
            "{}: the mesh of {} is not the one the checkpoint was taken on (digest {digest:016x}, the checkpoint's {:016x}): was the mesh file changed?",
            args.checkpoint.display(),
            ck.origin,
            ck.mesh_digest
        );
    }
    let threads = args.threads.count();
    let mut sim = Simulation::from_model(model, RunParams::new(&loaded.scenario), threads)?;
    let mut snapshot = ck.snapshot;
    if !overrides.is_empty() {
        // The changed scenario's parameters replace the checkpoint's.
        snapshot.params = RunParams::new(&loaded.scenario);
    }
    let time = snapshot.time();
    sim.restore(snapshot).with_context(|| format!("{}", args.checkpoint.display()))?;
    if time >= sim.params.end_time {
        bail!(
            "{}: the checkpoint is at t = {time:e} s, at or past the end time {:e} s (give a later --end-time)",
            args.checkpoint.display(),
            sim.params.end_time
        );
    }
    if !args.quiet {
        eprintln!("resuming {} at t = {time:e} s (step {})", args.checkpoint.display(), sim.state.step);
    }
    let leg = Leg {
        out: args.out.clone().unwrap_or_else(|| PathBuf::from("out/resumed")),
        vtk_every: args.vtk_every,
        quiet: args.quiet,
        threads,
        checkpoints: args.checkpoints,
        rerun: &args.rerun,
    };
    drive(&mut sim, &loaded, &leg)
}

#[cfg(test)]
mod tests {
    #[test]
    fn only_the_safe_keys_may_change() {
        for ok in
            ["crack.threshold=0.1", "crack.max_kink_deg=90", "enrichment.adapt_threshold=0.002", "time.end_time=1"]
        {
            assert!(super::check_overrides(&[ok.to_string()]).is_ok(), "{ok}");
        }
        for bad in ["material.yield_stress=1", "enrichment.particles_per_axis=2", "time.cfl=0.5", "mesh.k=5"] {
            let e = super::check_overrides(&[bad.to_string()]).expect_err(bad).to_string();
            assert!(e.contains(bad.split('=').next().unwrap_or_default()) && e.contains("allowed"), "{e}");
        }
    }
}
