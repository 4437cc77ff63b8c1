//! The headless runner behind `spgcrack run`: steps a scenario to its end time and
//! writes `history.csv` (a row per frame), `summary.json` and VTK frames.

use crate::commands::args::{RunControlArgs, ScenarioArgs};
use crate::headless::progress::Progress;
use crate::outputs::recording_args::RerunArgs;
use anyhow::Context;
use solver::scenario::LoadedScenario;
use solver::{Simulation, SolverError, history_header, history_values};
use std::path::PathBuf;
use std::time::Instant;

#[cfg(feature = "rerun")]
use crate::outputs::recording::Recorder;

/// Arguments of `spgcrack run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// The scenario and its overrides.
    #[command(flatten)]
    pub input: ScenarioArgs,
    /// End time, output folder, VTK frames, threads, progress.
    #[command(flatten)]
    pub control: RunControlArgs,
    /// Refuse a run estimated to take more steps than this (end time over the
    /// initial stable step; enriched elements make the real count larger).
    #[arg(long, default_value_t = solver::DEFAULT_MAX_STEPS, value_name = "N")]
    pub max_steps: u64,
    /// Refuse a mesh, and stop enrichment, whose estimated memory is above this
    /// size (8GiB, 500MB, 2e9) [default: the memory available at the start].
    #[arg(long, value_name = "SIZE", value_parser = solver::memory::parse_size)]
    pub max_memory: Option<u64>,
    /// Checkpoints.
    #[command(flatten)]
    pub checkpoints: CheckpointArgs,
    /// Rerun output.
    #[command(flatten)]
    pub rerun: RerunArgs,
}

/// Checkpoint flags of `run` and `resume`.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct CheckpointArgs {
    /// Write a checkpoint to OUT/checkpoints/ at the first frame at or past each
    /// multiple of this simulated time (s); Ctrl-C writes one too [default: none].
    #[arg(long, value_name = "SECONDS", value_parser = crate::commands::args::positive_seconds)]
    pub checkpoint_every: Option<f64>,
    /// Checkpoints to keep: older ones are deleted.
    #[arg(long, default_value_t = 3, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub keep: u32,
}

impl Default for CheckpointArgs {
    fn default() -> Self {
        CheckpointArgs { checkpoint_every: None, keep: 3 }
    }
}

impl RunArgs {
    /// The defaults of `spgcrack run SCENARIO`, for callers in code (the
    /// studies, `spgcrack --rerun-save`).
    pub fn new(scenario: &str) -> Self {
        RunArgs {
            input: ScenarioArgs { scenario: scenario.into(), overrides: Vec::new() },
            control: RunControlArgs::default(),
            max_steps: solver::DEFAULT_MAX_STEPS,
            max_memory: None,
            checkpoints: CheckpointArgs::default(),
            rerun: RerunArgs::default(),
        }
    }

    /// These arguments with `--set` overrides added.
    pub fn with_overrides(mut self, overrides: impl IntoIterator<Item = String>) -> Self {
        self.input.overrides.extend(overrides);
        self
    }
}

/// Without the `rerun` feature: asking for a recording is an error.
#[cfg(not(feature = "rerun"))]
struct Recorder;

#[cfg(not(feature = "rerun"))]
impl Recorder {
    fn start(
        args: &crate::outputs::recording_args::RerunArgs,
        _: &solver::scenario::LoadedScenario,
        _: &solver::Frame,
    ) -> anyhow::Result<Option<Recorder>> {
        if args.any() { anyhow::bail!("this spgcrack was built without the `rerun` feature") } else { Ok(None) }
    }
    fn log(&mut self, _: &solver::Frame) -> anyhow::Result<()> {
        Ok(())
    }
    fn finish(self) -> anyhow::Result<()> {
        Ok(())
    }
}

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
    /// The columns of `history.csv`.
    pub header: Vec<String>,
    /// Its rows, one per frame, as written.
    pub history: Vec<Vec<f64>>,
    /// Simulated time of the first crack's initiation (s), if one started.
    pub first_crack: Option<f64>,
}

/// Runs a scenario headless.
pub fn run(args: &RunArgs) -> anyhow::Result<RunReport> {
    let mut overrides = args.input.overrides.clone();
    if let Some(t) = args.control.end_time {
        overrides.push(format!("time.end_time={t:e}"));
    }
    let loaded = solver::scenario::load(&args.input.scenario, &overrides)?;
    let out = args.control.out.clone().unwrap_or_else(|| {
        let stem = std::path::Path::new(&args.input.scenario).file_stem().map(|s| s.to_string_lossy().into_owned());
        PathBuf::from("out").join(stem.unwrap_or_else(|| "run".into()))
    });
    #[cfg(feature = "mpi")]
    if let Some(world) = crate::distributed::world().filter(|w| w.size > 1) {
        return run_distributed(args, &loaded, out, world);
    }
    let threads = args.control.threads.count();
    let max_memory = args.max_memory.unwrap_or_else(solver::memory::default_limit);
    let mut sim = Simulation::new_within(&loaded, threads, max_memory)?;
    sim.check_steps(args.max_steps).map_err(|e| anyhow::anyhow!("{}: {e}", loaded.origin))?;
    let leg = Leg::new(out, &args.control, 1, args.checkpoints, &args.rerun);
    drive(&mut sim, &loaded, &leg)
}

/// `run` as one of several MPI ranks: the same outputs, from rank 0.
#[cfg(feature = "mpi")]
fn run_distributed(
    args: &RunArgs,
    loaded: &LoadedScenario,
    out: PathBuf,
    world: crate::distributed::World,
) -> anyhow::Result<RunReport> {
    let threads = args.control.threads.count();
    let max_memory = args.max_memory.unwrap_or_else(solver::memory::default_limit);
    let whole = solver::Model::new_within(loaded, max_memory)?;
    let params = solver::RunParams::new(&loaded.scenario);
    let mut local = crate::distributed::domain(&whole, params.clone(), threads, args.control.rebalance)
        .map_err(|e| anyhow::anyhow!("{}: {e:#}", loaded.origin))?;
    // Each rank's enrichment is checked against it (its checkpoints keep it).
    local.max_memory = max_memory;
    // Every rank decides alike: the stable step is global.
    local.check_steps(args.max_steps).map_err(|e| anyhow::anyhow!("{}: {e}", loaded.origin))?;
    let leg = Leg::new(out, &args.control, world.size, args.checkpoints, &args.rerun);
    crate::distributed::drive_ranks(local, whole, params, loaded, &leg, world)
}

/// What `drive` steps: a simulation of the whole model, or rank 0's domain of
/// a distributed run with the whole gathered into it when the outputs need it.
pub(crate) trait Stepper {
    /// The whole simulation, as the outputs read it: current after
    /// [`Self::sync`].
    fn whole(&self) -> &Simulation;
    /// Simulated time now (s).
    fn time(&self) -> f64 {
        self.whole().state.time
    }
    /// Steps to `time` (as [`Simulation::advance_to`]), calling `each_step`
    /// with the time and step count after every step.
    fn advance_to(&mut self, time: f64, each_step: &mut (dyn FnMut(f64, u64) + Send)) -> Result<(), SolverError>;
    /// The history row of the state now (every rank alike: a collective).
    fn history_row(&mut self) -> Vec<f64> {
        history_values(self.whole())
    }
    /// Makes [`Self::whole`] current (a gather over the ranks).
    fn sync(&mut self) -> Result<(), SolverError> {
        Ok(())
    }
    /// Whether to stop now for Ctrl-C (every rank alike).
    fn interrupted(&mut self) -> bool;
    /// This rank's domain, when the run is over several MPI ranks (its VTK
    /// piece).
    fn piece(&self) -> Option<&Simulation> {
        None
    }
    /// Called once every output is written (every rank alike): over MPI
    /// ranks, a barrier, so that no rank's error stops the others before
    /// their own pieces are written.
    fn finished(&mut self) {}
}

impl Stepper for Simulation {
    fn whole(&self) -> &Simulation {
        self
    }

    fn advance_to(&mut self, time: f64, each_step: &mut (dyn FnMut(f64, u64) + Send)) -> Result<(), SolverError> {
        Simulation::advance_to(self, time, |s| each_step(s.state.time, s.state.step))
    }

    fn interrupted(&mut self) -> bool {
        crate::headless::interrupt::requested()
    }
}

/// How a run (or a resumed one) writes its outputs.
pub(crate) struct Leg<'a> {
    /// The output folder.
    pub out: PathBuf,
    /// A VTK frame every this many frames (0: none).
    pub vtk_every: usize,
    /// No progress line.
    pub quiet: bool,
    /// Worker threads asked for (for `summary.json`).
    pub threads: Option<usize>,
    /// MPI ranks the run is split over (1 without MPI; for `summary.json`).
    pub ranks: usize,
    /// Checkpoints.
    pub checkpoints: CheckpointArgs,
    /// Rerun output.
    pub rerun: &'a RerunArgs,
}

impl<'a> Leg<'a> {
    /// Into `out`, as `control` says, over `ranks` MPI ranks.
    pub fn new(
        out: PathBuf,
        control: &crate::commands::args::RunControlArgs,
        ranks: usize,
        checkpoints: CheckpointArgs,
        rerun: &'a RerunArgs,
    ) -> Self {
        let (vtk_every, quiet, threads) = (control.vtk_every, control.quiet, control.threads.count());
        Leg { out, vtk_every, quiet, threads, ranks, checkpoints, rerun }
    }
}

/// Steps `sim` from where it is to the scenario's end time, writing the
/// outputs into `leg.out`: `history.csv` (a row now and at every frame),
/// `summary.json`, VTK frames, crack surfaces, checkpoints and a recording.
pub(crate) fn drive(stepper: &mut dyn Stepper, loaded: &LoadedScenario, leg: &Leg) -> anyhow::Result<RunReport> {
    let (out, args) = (&leg.out, leg);
    let first_row = stepper.history_row();
    let sim = stepper.whole();
    // Steps before this leg (a resumed run's): not counted in its speed.
    let first_step = sim.state.step;
    let threads = leg.threads;
    let mut checkpoints = Checkpoints::new(out, leg.checkpoints, sim.state.time);
    // Only now that the inputs are good: no empty output folder for a bad scenario.
    std::fs::create_dir_all(out).with_context(|| format!("cannot create output folder {}", out.display()))?;
    let sc = &loaded.scenario;
    for w in sc.warnings() {
        eprintln!("warning: {}: {w}", loaded.origin);
    }
    let end = sim.params.end_time;
    let interval = sc.frame_interval();
    if !args.quiet {
        eprintln!(
            "{}: {} elements, {} nodes{}, dt = {:.3e} s, {} to t = {end:e} s -> {}",
            sc.name,
            sim.model.mesh.elements.len(),
            sim.model.mesh.nodes.len(),
            if leg.ranks > 1 { format!(" over {} MPI ranks", leg.ranks) } else { String::new() },
            sim.state.dt,
            loaded.origin,
            out.display()
        );
    }

    crate::headless::interrupt::install();
    let mut frames_out = solver::FrameBuilder::new(sim);
    let mut recorder = Recorder::start(args.rerun, loaded, &frames_out.capture(sim))?;
    let mut record = |sim: &Simulation, rec: &mut Option<Recorder>| -> anyhow::Result<()> {
        match rec {
            Some(r) => r.log(&frames_out.capture(sim)),
            None => Ok(()),
        }
    };
    record(sim, &mut recorder)?;
    let header = history_header(sim);
    let mut history = solver::io::HistoryWriter::create(&out.join("history.csv"), &header, sc.units)
        .with_context(|| format!("cannot write {}", out.join("history.csv").display()))?;
    let mut vtk = crate::outputs::vtk_frames::VtkFrames::new(out, args.vtk_every);
    let mut rows = vec![first_row];
    history.row(&rows[0])?;
    vtk.frame(Some(sim), stepper.piece())?;
    let mut frames = 1;
    let mut progress = Progress::new(end, !args.quiet);
    let start = Instant::now();
    let mut result = Ok(());
    let mut interrupted = false;
    // A frame at the first step that reaches or passes each multiple of the
    // interval (one frame when a step passes several), and at the end; the frame
    // times never shorten a step (METHOD.md section 6).
    let mut next_frame = solver::next_frame_time(sim.state.time, interval);
    while stepper.time() < end {
        if stepper.interrupted() {
            interrupted = true;
            if let Some(c) = checkpoints.as_mut() {
                c.write(stepper.piece().unwrap_or(stepper.whole()), loaded, args.quiet)?;
            }
            break;
        }
        if let Err(e) = stepper.advance_to(next_frame.min(end), &mut |t, step| progress.update(t, step)) {
            result = Err(e);
            break;
        }
        rows.push(stepper.history_row());
        history.row(&rows[rows.len() - 1])?;
        // The whole state only when something draws it (rank 0 of a run over
        // ranks gathers it then; the ranks decide alike, `distributed::follow`).
        if vtk.due() || recorder.is_some() {
            stepper.sync()?;
        }
        let sim = stepper.whole();
        vtk.frame(Some(sim), stepper.piece())?;
        record(sim, &mut recorder)?;
        frames += 1;
        next_frame = solver::next_frame_time(stepper.time(), interval);
        let now = stepper.time();
        if let Some(c) = checkpoints.as_mut().filter(|c| now >= c.next && now < end) {
            c.write(stepper.piece().unwrap_or(sim), loaded, args.quiet)?;
        }
    }
    progress.finish();
    stepper.sync()?;
    let sim = stepper.whole();
    let wall_secs = start.elapsed().as_secs_f64();
    history.finish()?;
    vtk.finish(Some(sim), stepper.piece())?;
    crate::outputs::crack_output::write(out, sim)?;
    let status = match &result {
        Ok(()) if interrupted => format!("interrupted at t = {:e} s", sim.state.time),
        Ok(()) => "completed".to_string(),
        Err(e) => format!("failed: {e}"),
    };
    crate::outputs::summary::write(
        &out.join("summary.json"),
        loaded,
        sim,
        frames,
        crate::outputs::summary::Speed {
            steps: sim.state.step - first_step,
            wall_secs,
            threads,
            ranks: leg.ranks,
            rebalances: stepper.piece().map_or(0, |p| p.rebalances()),
        },
        &status,
    )?;
    if let Some(r) = recorder {
        r.finish()?;
        if !args.quiet
            && let Some(p) = &args.rerun.rerun_save
        {
            eprintln!("recording: {} ({} bytes)", p.display(), std::fs::metadata(p).map_or(0, |m| m.len()));
        }
    }
    let (time, steps) = (sim.state.time, sim.state.step);
    let first_crack = sim.state.cracks.iter().map(|c| c.initiation_time).reduce(f64::min);
    stepper.finished();
    result.with_context(|| format!("{} stopped; what it computed so far is in {}", loaded.origin, out.display()))?;
    if interrupted {
        anyhow::bail!("interrupted at t = {time:e} s; what was computed so far is in {}", out.display());
    }
    if !args.quiet {
        let run = steps - first_step;
        eprintln!(
            "done: {run} steps in {wall_secs:.2} s ({:.0} steps/s), {frames} frames in {}",
            run as f64 / wall_secs.max(1e-9),
            out.display()
        );
    }
    Ok(RunReport { out: out.clone(), steps, frames, wall_secs, header, history: rows, first_crack })
}

/// The checkpoints of a run: `OUT/checkpoints/t_<time>.ckpt` at the first frame
/// at or past each multiple of the interval, the last `keep` kept. Over
/// several MPI ranks each rank writes its domain as `t_<time>_r<rank>.ckpt`
/// and rank 0 the manifest `t_<time>.mpi.json` that `resume` takes.
pub(crate) struct Checkpoints {
    dir: PathBuf,
    every: f64,
    keep: usize,
    /// The next time one is due (s).
    pub next: f64,
    /// The files of each checkpoint written, oldest first.
    written: std::collections::VecDeque<Vec<PathBuf>>,
    /// The time stamp of the last one written.
    last_stem: Option<String>,
}

/// The manifest of a checkpoint of a run over several MPI ranks.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct Manifest {
    /// Ranks the run was split over: it resumes on as many.
    pub ranks: usize,
    /// Simulated time of the checkpoint (s).
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// Each rank's checkpoint file, relative to the manifest, in rank order.
    pub pieces: Vec<String>,
    /// The program that wrote it.
    pub program: String,
}

/// The end of a manifest's file name.
pub(crate) const MANIFEST_SUFFIX: &str = ".mpi.json";

impl Checkpoints {
    /// `None` without `--checkpoint-every`; `time` is where the run starts.
    pub fn new(out: &std::path::Path, args: CheckpointArgs, time: f64) -> Option<Self> {
        let every = args.checkpoint_every?;
        let next = solver::next_frame_time(time, every);
        let dir = out.join("checkpoints");
        let keep = args.keep as usize;
        Some(Checkpoints { dir, every, keep, next, written: Default::default(), last_stem: None })
    }

    /// Writes one of `sim` now (a whole run, or this rank's domain of a run
    /// over several: then every rank calls it) and deletes the oldest beyond
    /// `keep`.
    pub fn write(&mut self, sim: &Simulation, loaded: &LoadedScenario, quiet: bool) -> anyhow::Result<()> {
        let stem = format!("t_{:.9}", sim.state.time);
        if self.last_stem.as_deref() == Some(&stem[..]) {
            // Taken already (a periodic one, then Ctrl-C before the next
            // step): written again, it would count twice and `--keep 1`
            // would delete it.
            return Ok(());
        }
        std::fs::create_dir_all(&self.dir).with_context(|| format!("cannot create {}", self.dir.display()))?;
        let domain = sim.domain_plan().map(|p| (p.rank, p.size));
        let name = |rank: usize| format!("{stem}_r{rank}.ckpt");
        let path = match domain {
            Some((rank, _)) => self.dir.join(name(rank)),
            None => self.dir.join(format!("{stem}.ckpt")),
        };
        let start = Instant::now();
        let checkpoint = solver::io::checkpoint::Checkpoint {
            program: crate::VERSION.to_string(),
            scenario_text: loaded.text.clone(),
            origin: loaded.origin.clone(),
            base_dir: loaded.base_dir.clone(),
            mesh_digest: sim.mesh_digest(),
            snapshot: sim.snapshot(),
        };
        let bytes = solver::io::checkpoint::write(&path, &checkpoint)?;
        let mut files = vec![path];
        if let Some((0, ranks)) = domain {
            let manifest = Manifest {
                ranks,
                time: sim.state.time,
                step: sim.state.step,
                pieces: (0..ranks).map(name).collect(),
                program: crate::VERSION.to_string(),
            };
            let at = self.dir.join(format!("{stem}{MANIFEST_SUFFIX}"));
            solver::io::write_atomic(&at, serde_json::to_string_pretty(&manifest)?.as_bytes())?;
            files.push(at);
        }
        if !quiet && domain.is_none_or(|(rank, _)| rank == 0) {
            let ms = start.elapsed().as_secs_f64() * 1e3;
            let shown = files[files.len() - 1].display();
            eprintln!("\ncheckpoint {shown} ({:.1} MB in {ms:.0} ms)", bytes as f64 / 1e6);
        }
        self.written.push_back(files);
        self.last_stem = Some(stem);
        while self.written.len() > self.keep {
            for old in self.written.pop_front().unwrap_or_default() {
                let _ = std::fs::remove_file(old);
            }
        }
        self.next = solver::next_frame_time(sim.state.time, self.every);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::{CheckpointArgs, Checkpoints};

    #[test]
    fn a_checkpoint_taken_twice_at_one_time_is_kept_once() {
        let dir = std::env::temp_dir().join(format!("spgcrack-ckpt-twice-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let loaded = solver::scenario::load("tension_bar", &[]).expect("a built-in");
        let sim = solver::Simulation::new(&loaded, Some(1)).expect("builds");
        let args = CheckpointArgs { checkpoint_every: Some(1e-3), keep: 1 };
        let mut c = Checkpoints::new(&dir, args, 0.0).expect("checkpoints on");
        // A periodic checkpoint, then Ctrl-C before the next step: the same state.
        c.write(&sim, &loaded, true).expect("writes");
        c.write(&sim, &loaded, true).expect("writes");
        let files: Vec<_> = std::fs::read_dir(dir.join("checkpoints")).expect("folder").collect();
        assert_eq!(files.len(), 1, "{files:?}");
        assert_eq!(c.written.len(), 1);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
