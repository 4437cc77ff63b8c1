//! A solver session: one simulation, the commands that steer it, and the updates
//! it publishes. It owns no thread: the native explorer drives it from a solver
//! thread ([`solver_thread`]), the browser and the UI tests from the UI's
//! own frame loop, both through [`Session::apply`] and [`Session::advance`].

pub mod launch;
#[cfg(not(target_arch = "wasm32"))]
pub mod solver_thread;
mod source;
pub mod timeline;

pub use source::{DEFAULT_BENCHMARK, Source};

use solver::scenario::LoadedScenario;
use solver::{Frame, FrameBuilder, Simulation};
use std::path::PathBuf;
use std::sync::Arc;
use web_time::{Duration, Instant};

/// How much work one [`Session::advance`] call may do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Budget {
    /// Step until this much wall time has passed (the native thread, the browser).
    Wall(Duration),
    /// Exactly this many steps (tests, for reproducible pictures).
    Steps(u32),
    /// Until this much wall time has passed or this many steps are taken (the
    /// browser: the cap keeps a frame short when the page's clock stands still
    /// while code runs, as under headless Chromium's virtual time).
    WallOrSteps(Duration, u32),
}

/// A command from the UI to the solver.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Start or continue stepping.
    Run,
    /// Stop stepping.
    Pause,
    /// Take one step, then pause.
    Step,
    /// Build a new simulation from this scenario and these `--set` overrides; it
    /// starts paused or running as `run` says.
    Restart {
        /// The scenario.
        source: Source,
        /// `key.path=value` overrides.
        overrides: Vec<String>,
        /// Start stepping at once.
        run: bool,
    },
    /// Change the crack-path controls while running: the thresholds and the kink limit.
    SetThresholds(Thresholds),
    /// Limit the stepping to this much simulated time per wall second (s/s); `None`: as fast as possible.
    SetSpeed(Option<f64>),
    /// Write the current state as a VTK file (`.vtu`).
    ExportVtk(PathBuf),
    /// Write a checkpoint of the current state (`.ckpt`), for `spgcrack resume`.
    SaveCheckpoint(PathBuf),
    /// Go back to the newest snapshot at or before simulated time `at` (s) and
    /// run on from there as a new branch, with `thresholds` (`None`: those in
    /// effect at the snapshot). The history after it is dropped; the update
    /// says where the branch starts and names it.
    Branch {
        /// Simulated time to go back to (s).
        at: f64,
        /// The branch's crack-path controls.
        thresholds: Option<Thresholds>,
    },
}

/// The crack-path controls the explorer changes while running.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thresholds {
    /// Enrichment threshold on average plastic strain (-).
    pub adapt: f64,
    /// Crack threshold on cone damage (-).
    pub crack: f64,
    /// Largest angle between a grown cut and the principal stress (degrees).
    pub kink_deg: f64,
}

impl Thresholds {
    /// Those of `params`.
    pub fn of(params: &solver::RunParams) -> Self {
        Thresholds {
            adapt: params.enrichment.adapt_threshold,
            crack: params.crack.threshold,
            kink_deg: params.crack.max_kink_deg,
        }
    }

    /// What `self` changes from `before`, short ("kink 90", "crack 0.02,
    /// adapt 0.005"); "unchanged" when nothing.
    pub fn describe_change(&self, before: &Thresholds) -> String {
        let fields = [
            ("kink", self.kink_deg, before.kink_deg),
            ("crack", self.crack, before.crack),
            ("adapt", self.adapt, before.adapt),
        ];
        let parts: Vec<String> = fields
            .into_iter()
            .filter(|(_, new, old)| new != old)
            .map(|(name, new, _)| format!("{name} {new}"))
            .collect();
        if parts.is_empty() { "unchanged".into() } else { parts.join(", ") }
    }
}

/// Where a branch starts and what it is called.
#[derive(Clone, Debug, PartialEq)]
pub struct BranchStart {
    /// The snapshot's simulated time (s).
    pub at: f64,
    /// A name saying what changed and where ("kink 90 @ 28.0 ms").
    pub name: String,
}

/// What the session reports with each frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Status {
    /// Scenario name.
    pub name: String,
    /// The scenario text, overrides applied.
    pub text: String,
    /// Simulated end time (s).
    pub end_time: f64,
    /// Stepping now.
    pub running: bool,
    /// Reached the end time.
    pub finished: bool,
    /// The last error (a failed restart, a failed step, a failed export), readable.
    pub error: Option<String>,
    /// The last message that is not an error (e.g. an export written).
    pub message: Option<String>,
    /// Steps per wall second over the last advance calls.
    pub steps_per_second: f64,
    /// Current thresholds: adaptivity, crack (-).
    pub thresholds: (f64, f64),
    /// Restarts refused so far (a scenario that did not load): lets the UI tell
    /// that its latest restart failed.
    pub failed_restarts: u64,
    /// Simulated times of the snapshots a branch can start from (s).
    pub snapshots: Vec<f64>,
}

/// What the session publishes: the latest frame, the history rows recorded since
/// the last update (none are lost when updates are merged), and the status.
#[derive(Clone, Debug)]
pub struct Update {
    /// The current state.
    pub frame: Arc<Frame>,
    /// History rows since the previous update, in time order.
    pub rows: Vec<Vec<f64>>,
    /// True when this update starts a new run (the UI clears its plots).
    pub restarted: bool,
    /// When this update starts a branch: where, and its name. Rows after its
    /// time belong to the parent.
    pub branched: Option<BranchStart>,
    /// The status.
    pub status: Status,
}

impl Update {
    /// Folds `newer` into `self` (latest frame and status win, rows accumulate).
    pub fn merge(&mut self, newer: Update) {
        if newer.restarted {
            *self = newer;
            return;
        }
        if let Some(b) = newer.branched {
            self.rows.retain(|r| r[0] <= b.at);
            self.branched = Some(b);
        }
        self.rows.extend(newer.rows);
        self.frame = newer.frame;
        self.status = newer.status;
    }
}

/// The `--set` keys a resume may change, as prefixes: what decides the rest of
/// the run, not what the model or the state were built with.
pub const RESUME_SAFE_KEYS: [&str; 4] = ["crack.", "enrichment.adapt_threshold", "time.end_time", "output."];

/// Refuses an override of a key outside [`RESUME_SAFE_KEYS`], naming it.
pub fn check_resume_overrides(overrides: &[String]) -> Result<(), String> {
    for o in overrides {
        let key = o.split_once('=').map_or(o.as_str(), |(k, _)| k).trim();
        if !RESUME_SAFE_KEYS.iter().any(|p| key == p.trim_end_matches('.') || key.starts_with(p)) {
            return Err(format!(
                "--set {key}: cannot change on resume: the model or the state in the checkpoint was built with it (allowed: crack.*, enrichment.adapt_threshold, time.end_time, output.*)"
            ));
        }
    }
    Ok(())
}

/// Puts `sim` (built from the checkpoint's scenario with `overrides`) in the
/// state of the checkpoint `bytes`: the mesh must be the one it was taken on,
/// and the overrides safe mid-run; with overrides, the scenario's parameters
/// replace the checkpoint's.
fn resume_from(
    sim: &mut Simulation,
    bytes: &[u8],
    loaded: &LoadedScenario,
    overrides: &[String],
) -> Result<(), String> {
    check_resume_overrides(overrides)?;
    let c = solver::io::checkpoint::decode(bytes).map_err(|e| format!("{}: {e}", loaded.origin))?;
    if c.mesh_digest != sim.model.mesh_digest() {
        return Err(format!(
            "{}: the mesh is not the one the checkpoint was taken on (was the mesh file changed?)",
            loaded.origin
        ));
    }
    let mut snapshot = c.snapshot;
    if !overrides.is_empty() {
        snapshot.params = solver::RunParams::new(&loaded.scenario);
    }
    sim.restore(snapshot).map_err(|e| format!("{}: {e}", loaded.origin))
}

/// Snapshots the timeline takes over a run (one every end time / this).
const SNAPSHOTS_PER_RUN: f64 = 25.0;

/// History rows recorded per scenario output interval (for smooth plots).
const ROWS_PER_FRAME_INTERVAL: f64 = 4.0;

/// One simulation and its steering.
pub struct Session {
    loaded: LoadedScenario,
    sim: Simulation,
    frames: FrameBuilder,
    threads: Option<usize>,
    running: bool,
    error: Option<String>,
    message: Option<String>,
    speed: Option<f64>,
    speed_anchor: Option<(Instant, f64)>,
    row_interval: f64,
    next_row: f64,
    rows: Vec<Vec<f64>>,
    restarted: bool,
    rate: f64,
    dirty: bool,
    failed_restarts: u64,
    /// Snapshots to go back to.
    timeline: timeline::Timeline,
    /// The snapshot interval set by [`Self::set_timeline`] (s), kept over
    /// restarts (`None`: the scenario's end time / 25).
    timeline_interval: Option<f64>,
    branched: Option<BranchStart>,
}

impl Session {
    /// Builds a session on `source` with `overrides`, paused, `threads` solver threads (`None`: all cores).
    pub fn new(source: &Source, overrides: &[String], threads: Option<usize>) -> Result<Session, String> {
        let loaded =
            solver::scenario::from_text(&source.text, source.origin.clone(), source.base_dir.clone(), overrides)
                .map_err(|e| e.to_string())?;
        let mut sim = match &source.mesh_text {
            None => Simulation::new(&loaded, threads).map_err(|e| e.to_string())?,
            Some((name, text)) => {
                let mesh = solver::io::read_mesh_text(text, std::path::Path::new(name)).map_err(|e| e.to_string())?;
                let model = solver::Model::from_mesh(mesh, &loaded.scenario).map_err(|e| e.to_string())?;
                let params = solver::RunParams::new(&loaded.scenario);
                Simulation::from_model(model, params, threads).map_err(|e| format!("{name}: {e}"))?
            }
        };
        if let Some(bytes) = &source.checkpoint {
            resume_from(&mut sim, bytes, &loaded, overrides)?;
        }
        sim.check_steps(solver::DEFAULT_MAX_STEPS).map_err(|e| format!("{}: {e}", loaded.origin))?;
        let frames = FrameBuilder::new(&sim);
        let row_interval = loaded.scenario.frame_interval() / ROWS_PER_FRAME_INTERVAL;
        let rows = vec![solver::history_values(&sim)];
        let loaded_end = sim.params.end_time;
        let mut session = Session {
            loaded,
            sim,
            frames,
            threads,
            running: false,
            error: None,
            message: None,
            speed: None,
            speed_anchor: None,
            row_interval,
            next_row: row_interval,
            rows,
            restarted: true,
            rate: 0.0,
            dirty: true,
            failed_restarts: 0,
            timeline: timeline::Timeline::new(loaded_end / SNAPSHOTS_PER_RUN, timeline::DEFAULT_BUDGET),
            timeline_interval: None,
            branched: None,
        };
        session.snapshot_if_due();
        Ok(session)
    }

    /// The simulation (read only).
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }

    /// Whether the session wants [`Self::advance`] calls (running and not finished).
    pub fn is_running(&self) -> bool {
        self.running && !self.finished()
    }

    fn finished(&self) -> bool {
        self.sim.state.time >= self.loaded.scenario.time.end_time
    }

    /// Applies a command. Errors (a scenario that does not load) become the status's error.
    pub fn apply(&mut self, command: Command) {
        self.dirty = true;
        match command {
            Command::Run => {
                self.running = true;
                self.speed_anchor = None;
            }
            Command::Pause => self.running = false,
            Command::Step => {
                self.running = false;
                self.step_once();
            }
            Command::Restart { source, overrides, run } => match Session::new(&source, &overrides, self.threads) {
                Ok(mut s) => {
                    s.set_timeline(self.timeline_interval, self.timeline.budget);
                    s.speed = self.speed;
                    s.running = run;
                    s.failed_restarts = self.failed_restarts;
                    *self = s;
                }
                Err(e) => {
                    self.error = Some(e);
                    self.failed_restarts += 1;
                }
            },
            Command::SetThresholds(t) => {
                if let Err(m) = self.set_thresholds(t) {
                    self.error = Some(m);
                }
            }
            Command::SetSpeed(speed) => {
                self.speed = speed.filter(|s| *s > 0.0 && s.is_finite());
                self.speed_anchor = None;
            }
            Command::ExportVtk(path) => match crate::outputs::vtk_frames::write_single(&path, &self.sim) {
                Ok(()) => self.message = Some(format!("wrote {}", path.display())),
                Err(e) => self.error = Some(format!("{}: {e}", path.display())),
            },
            Command::SaveCheckpoint(path) => self.save_checkpoint(&path),
            Command::Branch { at, thresholds } => self.branch(at, thresholds),
        }
    }

    /// Applies `t` from the next step on, if the scenario stays valid with it.
    fn set_thresholds(&mut self, t: Thresholds) -> Result<(), String> {
        let mut sc = self.loaded.scenario.clone();
        sc.enrichment.adapt_threshold = t.adapt;
        sc.crack.threshold = t.crack;
        sc.crack.max_kink_deg = t.kink_deg;
        sc.validate()?;
        self.sim.params.enrichment.adapt_threshold = t.adapt;
        self.sim.params.crack.threshold = t.crack;
        self.sim.params.crack.max_kink_deg = t.kink_deg;
        self.loaded.scenario = sc;
        Ok(())
    }

    /// [`Command::SaveCheckpoint`]: natively a file at `path`, in the browser a
    /// download named as its file name.
    fn save_checkpoint(&mut self, path: &std::path::Path) {
        #[cfg(not(target_arch = "wasm32"))]
        match solver::io::checkpoint::write(path, &self.checkpoint()) {
            Ok(bytes) => self.message = Some(format!("wrote {} ({:.1} MB)", path.display(), bytes as f64 / 1e6)),
            Err(e) => self.error = Some(e.to_string()),
        }
        #[cfg(target_arch = "wasm32")]
        {
            let name = path.file_name().map_or("spgcrack.ckpt".into(), |n| n.to_string_lossy().into_owned());
            let saved = solver::io::checkpoint::encode(&self.checkpoint()).and_then(|bytes| {
                crate::web::page::download(&name, &bytes, "application/octet-stream").map(|()| bytes.len())
            });
            match saved {
                Ok(n) => self.message = Some(format!("downloaded {name} ({:.1} MB)", n as f64 / 1e6)),
                Err(e) => self.error = Some(e),
            }
        }
    }

    /// A checkpoint of the current state.
    pub fn checkpoint(&self) -> solver::io::checkpoint::Checkpoint {
        solver::io::checkpoint::Checkpoint {
            program: crate::VERSION.to_string(),
            scenario_text: self.loaded.text.clone(),
            origin: self.loaded.origin.clone(),
            base_dir: self.loaded.base_dir.clone(),
            mesh_digest: self.sim.model.mesh_digest(),
            snapshot: self.sim.snapshot(),
        }
    }

    /// The snapshots kept.
    pub fn timeline(&self) -> &timeline::Timeline {
        &self.timeline
    }

    /// Snapshots every `interval` of simulated time (s; `None`: the end time
    /// / 25, also after restarts) within `budget` (B), from the next step on.
    pub fn set_timeline(&mut self, interval: Option<f64>, budget: u64) {
        self.timeline_interval = interval;
        let every = interval.unwrap_or(self.loaded.scenario.time.end_time / SNAPSHOTS_PER_RUN);
        self.timeline.set(every, budget);
    }

    /// [`Command::Branch`].
    fn branch(&mut self, t: f64, thresholds: Option<Thresholds>) {
        let Some((at, checkpoint)) = self.timeline.at_or_before(t) else {
            self.error = Some(format!("no snapshot at or before t = {t:.4e} s to branch from"));
            return;
        };
        let restored = checkpoint.and_then(|c| self.sim.restore(c.snapshot).map_err(|e| e.to_string()));
        if let Err(e) = restored {
            self.error = Some(format!("cannot branch at t = {at:e} s: {e}"));
            return;
        }
        self.error = None;
        // The snapshot's parameters are those of the run then; the scenario's
        // thresholds follow them, then the branch's own.
        let before = Thresholds::of(&self.sim.params);
        let thresholds = thresholds.unwrap_or(before);
        if let Err(e) = self.set_thresholds(before).and_then(|()| self.set_thresholds(thresholds)) {
            self.error = Some(format!("the branch's thresholds: {e}"));
        }
        self.timeline.truncate_after(at);
        self.rows = vec![solver::history_values(&self.sim)];
        self.next_row = solver::next_frame_time(at, self.row_interval);
        let ms = at * self.sim.model.units.table().time.si * 1e3;
        let name = format!("{} @ {ms:.1} ms", Thresholds::of(&self.sim.params).describe_change(&before));
        self.message = Some(format!("branched: {name}"));
        self.branched = Some(BranchStart { at, name });
    }

    /// Takes a snapshot if one is due.
    fn snapshot_if_due(&mut self) {
        let t = self.sim.state.time;
        if self.timeline.due(t) {
            let c = self.checkpoint();
            if let Err(e) = self.timeline.push(t, &c) {
                self.error = Some(format!("snapshot at t = {t:e} s: {e}"));
            }
        }
    }

    fn step_once(&mut self) -> bool {
        if self.finished() {
            return false;
        }
        let end = self.loaded.scenario.time.end_time;
        if let Err(e) = self.sim.step() {
            self.error = Some(format!("the solver stopped at t = {:.4e} s: {e}", self.sim.state.time));
            self.running = false;
            return false;
        }
        let t = self.sim.state.time;
        if t >= self.next_row || t >= end {
            self.rows.push(solver::history_values(&self.sim));
            self.next_row = solver::next_frame_time(t, self.row_interval);
        }
        self.snapshot_if_due();
        self.dirty = true;
        true
    }

    /// Steps within `budget` if running; returns whether anything changed.
    pub fn advance(&mut self, budget: Budget) -> bool {
        if !self.is_running() {
            if self.running && self.finished() {
                self.running = false;
                self.dirty = true;
            }
            return std::mem::take(&mut self.dirty);
        }
        let start = Instant::now();
        let anchor = *self.speed_anchor.get_or_insert((start, self.sim.state.time));
        let mut steps = 0u32;
        loop {
            if let Some(speed) = self.speed {
                let allowed = anchor.1 + speed * anchor.0.elapsed().as_secs_f64();
                if self.sim.state.time >= allowed {
                    break;
                }
            }
            if !self.step_once() {
                break;
            }
            steps += 1;
            let done = match budget {
                Budget::Wall(d) => start.elapsed() >= d,
                Budget::WallOrSteps(d, n) => start.elapsed() >= d || steps >= n,
                Budget::Steps(n) => steps >= n,
            };
            if done {
                break;
            }
        }
        let secs = start.elapsed().as_secs_f64();
        if steps > 0 && secs > 0.0 {
            let r = steps as f64 / secs;
            self.rate = if self.rate > 0.0 { 0.8 * self.rate + 0.2 * r } else { r };
        }
        if self.finished() {
            self.running = false;
        }
        std::mem::take(&mut self.dirty) || steps > 0
    }

    /// The update to publish now: a frame of the current state and the rows since the last one.
    pub fn update(&mut self) -> Update {
        let sc = &self.loaded.scenario;
        Update {
            frame: Arc::new(self.frames.capture(&self.sim)),
            rows: std::mem::take(&mut self.rows),
            restarted: std::mem::take(&mut self.restarted),
            branched: self.branched.take(),
            status: Status {
                name: sc.name.clone(),
                text: self.loaded.text.clone(),
                end_time: sc.time.end_time,
                running: self.is_running(),
                finished: self.finished(),
                error: self.error.clone(),
                message: self.message.clone(),
                steps_per_second: self.rate,
                thresholds: (self.sim.params.enrichment.adapt_threshold, self.sim.params.crack.threshold),
                failed_restarts: self.failed_restarts,
                snapshots: self.timeline.times(),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn only_the_safe_keys_may_change() {
        for ok in
            ["crack.threshold=0.1", "crack.max_kink_deg=90", "enrichment.adapt_threshold=0.002", "time.end_time=1"]
        {
            assert!(super::check_resume_overrides(&[ok.to_string()]).is_ok(), "{ok}");
        }
        for bad in ["material.yield_stress=1", "enrichment.particles_per_axis=2", "time.cfl=0.5", "mesh.k=5"] {
            let e = super::check_resume_overrides(&[bad.to_string()]).expect_err(bad);
            assert!(e.contains(bad.split('=').next().unwrap_or_default()) && e.contains("allowed"), "{e}");
        }
    }
}
