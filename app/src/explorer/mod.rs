//! The explorer: an eframe/egui window with the 3D view, a side panel of
//! scenario, parameters, run controls and view options, live plots and a status
//! bar. The solver runs elsewhere ([`Driver`]): on its own thread natively, inline
//! within a step or time budget in the browser and in the UI tests.

mod dialogs;
mod driver;
mod format;
mod fps;
#[cfg(not(target_arch = "wasm32"))]
pub mod gif_export;
mod history;
#[cfg(not(target_arch = "wasm32"))]
mod native;
mod panel;
pub mod params;
pub mod plots;
pub mod probe;
mod probe_window;
mod screenshot;
mod timeline_bar;
mod view3d;

pub use driver::Driver;
pub use format::three_digits;
pub use history::{History, frame_bytes};
#[cfg(not(target_arch = "wasm32"))]
pub use native::{ExploreArgs, run_native};
pub use params::{Params, Resolution, stress_display};
pub use screenshot::AutoShot;

use crate::session::{Budget, Command, Source, Status};
use dialogs::{Pending, Picked, Purpose};
use egui::RichText;
use fps::Fps;
use screenshot::{ShotOutcome, ShotTarget};
use solver::Frame;
use std::sync::{Arc, Mutex};

/// What the panel describes, kept to go back to when an opened scenario is
/// refused.
struct PanelState {
    /// The scenario as chosen (no panel overrides).
    source: Source,
    /// Its parameters.
    base: solver::scenario::Scenario,
    /// The panel's values.
    params: Params,
    /// The values the run was built with.
    applied: Params,
}

/// The explorer's state.
pub struct Explorer {
    driver: Driver,
    /// The scenario as chosen (no panel overrides).
    source: Source,
    base: solver::scenario::Scenario,
    /// The parameters on the panel.
    pub params: Params,
    /// The parameters the current run was built with.
    applied: Params,
    run_on_restart: bool,
    frame: Option<Arc<Frame>>,
    status: Option<Status>,
    /// The run's history.
    pub history: History,
    view: view3d::View3d,
    speed_limited: bool,
    speed_ms_per_s: f64,
    dialog: Option<Pending>,
    notice: Arc<Mutex<Option<String>>>,
    fps: Fps,
    auto_shot: Option<AutoShot>,
    auto_shot_state: ShotOutcome,
    has_renderer: bool,
    /// The panel's path field (where no file dialog is available).
    path_input: String,
    /// The simulated time the timeline shows (s); `None`: the newest frame,
    /// following the run.
    view_time: Option<f64>,
    /// The branch a branch just asked for starts from (the one shown then).
    branch_parent: Option<usize>,
    /// `--set` overrides from the command line for keys the panel does not show;
    /// kept for restarts of the same scenario (the panel's own values follow them).
    base_overrides: Vec<String>,
    /// While an opened scenario's restart is pending: what to go back to if it
    /// fails, and the failed-restart count it is judged against.
    pending_open: Option<(Box<PanelState>, u64)>,
    /// The probe clicked and the pinned ones.
    pub probes: probe::Probes,
    /// Whether a GIF export runs.
    gif_busy: Arc<std::sync::atomic::AtomicBool>,
}

impl Explorer {
    /// An explorer on `session` (built from `source`, no overrides), driven by `driver`.
    /// `render_state` is egui-wgpu's (the window's or a test's); without one the 3D view says so.
    pub fn new(driver: Driver, source: Source, render_state: Option<&egui_wgpu::RenderState>) -> Result<Self, String> {
        let base = solver::scenario::from_text(&source.text, source.origin.clone(), source.base_dir.clone(), &[])
            .map_err(|e| e.to_string())?
            .scenario;
        if let Some(rs) = render_state {
            view3d::register(rs);
        }
        let params = Params::of(&base);
        Ok(Explorer {
            driver,
            source,
            applied: params.clone(),
            params,
            base,
            run_on_restart: true,
            frame: None,
            status: None,
            history: History::default(),
            view: view3d::View3d::default(),
            speed_limited: false,
            speed_ms_per_s: 1.0,
            dialog: None,
            notice: Arc::new(Mutex::new(None)),
            fps: Fps::default(),
            auto_shot: None,
            auto_shot_state: Arc::new(Mutex::new(None)),
            has_renderer: render_state.is_some(),
            path_input: String::new(),
            view_time: None,
            branch_parent: None,
            base_overrides: Vec::new(),
            pending_open: None,
            probes: probe::Probes::default(),
            gif_busy: Arc::default(),
        })
    }

    /// Takes a screenshot at a simulated time, then closes the window.
    pub fn with_auto_shot(mut self, shot: Option<AutoShot>) -> Self {
        self.auto_shot = shot;
        self
    }

    /// The latest frame received.
    pub fn frame(&self) -> Option<&Arc<Frame>> {
        self.frame.as_ref()
    }

    /// The frame on screen: the latest, or the one the timeline scrubbed to
    /// in the branch shown.
    pub fn shown_frame(&self) -> Option<&Arc<Frame>> {
        let h = &self.history;
        if h.viewed == h.live && self.view_time.is_none() {
            return self.frame.as_ref();
        }
        h.frame_at(self.view_time.unwrap_or(f64::INFINITY)).or(self.frame.as_ref())
    }

    /// Whether the screen shows an earlier frame or another branch than the
    /// solver's newest.
    pub fn is_looking_back(&self) -> bool {
        self.view_time.is_some() || self.history.viewed != self.history.live
    }

    /// Where the point `x` of the body (as drawn, displacement magnified)
    /// shows in the 3D view (points), if in front of the eye.
    pub fn screen_position(&self, x: [f32; 3]) -> Option<egui::Pos2> {
        self.view.project(x)
    }

    /// The latest status received.
    pub fn status(&self) -> Option<&Status> {
        self.status.as_ref()
    }

    /// The message shown in the top bar, if any.
    pub fn notice(&self) -> Option<String> {
        self.notice.lock().ok().and_then(|n| n.clone())
    }

    /// The UI's average frame rate so far (frames per second).
    pub fn average_fps(&self) -> f64 {
        self.fps.average()
    }

    /// Sends a command to the solver.
    pub fn send(&mut self, command: Command) {
        self.driver.send(command);
    }

    /// Restarts on `source` (a new scenario: the panel takes its parameters). If
    /// the solver refuses it, the panel goes back to the run it still has.
    pub fn open(&mut self, source: Source) {
        match solver::scenario::from_text(&source.text, source.origin.clone(), source.base_dir.clone(), &[]) {
            Ok(l) => {
                if let Some(w) = l.scenario.warnings().first() {
                    self.set_notice(format!("warning: {}: {w}", l.origin));
                }
                let failed = self.status.as_ref().map_or(0, |s| s.failed_restarts);
                let old_base = std::mem::replace(&mut self.base, l.scenario);
                let old_source = std::mem::replace(&mut self.source, source);
                let old = PanelState {
                    source: old_source,
                    base: old_base,
                    params: self.params.clone(),
                    applied: self.applied.clone(),
                };
                self.pending_open = Some((Box::new(old), failed));
                self.params = Params::of(&self.base);
                self.base_overrides.clear();
                self.view.camera = None;
                self.restart();
            }
            Err(e) => self.set_notice(e.to_string()),
        }
    }

    /// The session starts paused (`--paused`, the page's `?paused`): so do a
    /// restart and an opened file, until the user runs it.
    pub fn started_paused(mut self, paused: bool) -> Self {
        self.run_on_restart = !paused;
        self
    }

    /// Keeps command-line `--set` overrides for restarts of this scenario.
    pub fn with_overrides(mut self, overrides: Vec<String>) -> Self {
        if let Ok(l) = solver::scenario::from_text(
            &self.source.text,
            self.source.origin.clone(),
            self.source.base_dir.clone(),
            &overrides,
        ) {
            self.params = Params::of(&l.scenario);
            self.applied = self.params.clone();
        }
        self.base_overrides = overrides;
        self
    }

    /// Restarts with the panel's parameters (after any command-line overrides).
    pub fn restart(&mut self) {
        let mut overrides = self.base_overrides.clone();
        overrides.extend(self.params.overrides(&self.base));
        self.applied = self.params.clone();
        let run = self.run_on_restart;
        self.driver.send(Command::Restart { source: self.source.clone(), overrides, run });
    }

    /// Opens a scenario (`.toml`) or mesh (`.inp`, `.k`, `.key`, `.dyn`) file.
    pub fn open_path(&mut self, path: &std::path::Path) {
        match Source::from_file(path, &self.source) {
            Ok(s) => self.open(s),
            Err(e) => self.set_notice(e),
        }
    }

    fn set_notice(&self, text: String) {
        if let Ok(mut n) = self.notice.lock() {
            *n = Some(text);
        }
    }

    /// Takes what the solver published.
    fn receive(&mut self) {
        if let Some(u) = self.driver.poll() {
            if let Some((old, failed)) = self.pending_open.take() {
                if u.status.failed_restarts > failed && !u.restarted {
                    // Refused: the panel describes the run that goes on.
                    let PanelState { source, base, params, applied } = *old;
                    (self.source, self.base, self.params, self.applied) = (source, base, params, applied);
                } else if !u.restarted {
                    self.pending_open = Some((old, failed));
                }
            }
            if u.restarted {
                let t = &u.frame.topology;
                self.history.reset(&t.history_header, t.units, u.status.end_time, history::FRAME_BUDGET);
                self.view_time = None;
                self.probes.restart(&u.frame);
            }
            if let Some(b) = &u.branched {
                let parent = self.branch_parent.take().unwrap_or(self.history.live);
                self.history.branch_at(b.at, &b.name, parent);
                self.view_time = None;
                self.probes.branch_at(b.at);
            }
            self.history.extend(u.rows);
            self.history.push_frame(Arc::clone(&u.frame));
            self.probes.record(&u.frame);
            self.frame = Some(u.frame);
            self.status = Some(u.status);
        }
    }

    fn handle_dialog(&mut self, ctx: &egui::Context) {
        let Some((purpose, picked)) = self.dialog.as_ref().and_then(Pending::poll) else { return };
        self.dialog = None;
        let Some(picked) = picked else {
            if purpose == Purpose::Open {
                self.set_notice("no file chosen (or no file dialog here: type a path in the panel)".into());
            }
            return;
        };
        match (purpose, picked) {
            (Purpose::Open, Picked::Path(path)) => self.open_path(&path),
            (Purpose::Open, Picked::File { name, bytes }) => match Source::from_bytes(&name, &bytes, &self.source) {
                Ok(s) => self.open(s),
                Err(e) => self.set_notice(e),
            },
            (Purpose::Screenshot, Picked::Path(path)) => self.screenshot(ctx, ShotTarget::File(path), None),
            (Purpose::History, Picked::Path(path)) => {
                let mut r = solver::io::write_atomic(&path, self.history.to_csv().as_bytes()).map(|()| path.clone());
                let mut wrote = path.display().to_string();
                if r.is_ok() && !self.probes.pinned.is_empty() {
                    // The pinned probes beside it: history.csv -> history_probes.csv.
                    let probes = probe::probes_path(&path);
                    let csv = self.probes.to_csv(self.history.units);
                    r = solver::io::write_atomic(&probes, csv.as_bytes()).map(|()| probes.clone());
                    wrote = format!("{wrote} and {}", probes.display());
                }
                self.set_notice(match r {
                    Ok(_) => format!("wrote {wrote}"),
                    Err(e) => format!("cannot write {wrote}: {e}"),
                });
            }
            (Purpose::Vtk, Picked::Path(path)) => self.driver.send(Command::ExportVtk(path)),
            (Purpose::Checkpoint, Picked::Path(path)) => self.driver.send(Command::SaveCheckpoint(path)),
            #[cfg(not(target_arch = "wasm32"))]
            (Purpose::Gif, Picked::Path(path)) => self.export_gif(path),
            #[cfg(target_arch = "wasm32")]
            (Purpose::Gif, Picked::Path(_)) => {}
            (_, Picked::File { .. }) => {}
        }
    }

    /// Starts writing the frames shown so far to `path` as a GIF, on a thread
    /// of its own; the top bar follows it.
    #[cfg(not(target_arch = "wasm32"))]
    fn export_gif(&mut self, path: std::path::PathBuf) {
        let until = self.shown_frame().map_or(f64::INFINITY, |f| f.time);
        let frames: Vec<Arc<Frame>> =
            self.history.viewed_branch().frames.iter().filter(|f| f.time <= until).cloned().collect();
        let Some(camera) = self.view.camera else { return self.set_notice("nothing shown yet".into()) };
        let options = self.view.options;
        // The view's shape, 800 pixels wide.
        let r = self.view.rect();
        let size = [800, ((800.0 * r.height() / r.width().max(1.0)).round() as u32).clamp(16, 2000)];
        let (notice, busy) = (Arc::clone(&self.notice), Arc::clone(&self.gif_busy));
        let say = move |text: String| {
            if let Ok(mut n) = notice.lock() {
                *n = Some(text);
            }
        };
        busy.store(true, std::sync::atomic::Ordering::Relaxed);
        let spawned = std::thread::Builder::new().name("spgcrack-gif".into()).spawn(move || {
            let result = gif_export::export_gif(&frames, &camera, &options, size, &path, |done, total| {
                say(format!("writing {}: picture {done} of {total}", path.display()));
            });
            say(match result {
                Ok(n) => format!("wrote {} ({n} pictures)", path.display()),
                Err(e) => format!("GIF not written: {e}"),
            });
            busy.store(false, std::sync::atomic::Ordering::Relaxed);
        });
        if spawned.is_err() {
            self.gif_busy.store(false, std::sync::atomic::Ordering::Relaxed);
            self.set_notice("cannot start the GIF export".into());
        }
    }

    /// Draws the whole UI (the window's and the tests' entry point).
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        self.fps.tick();
        let ctx = ui.ctx().clone();
        self.receive();
        self.handle_dialog(&ctx);
        self.auto_shot(&ctx);
        self.top_bar(ui);
        self.status_bar(ui);
        egui::Panel::left("controls").resizable(true).default_size(300.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| self.side_panel(ui));
        });
        egui::Panel::bottom("plots").resizable(false).show(ui, |ui| {
            let topology = self.frame.as_ref().map(|f| &f.topology);
            let reactions = topology.map_or(&[][..], |t| &t.reaction_columns[..]);
            let limit = topology.map_or(0.0, |t| t.crack_speed_limit);
            let cursor = self.is_looking_back().then(|| self.shown_frame().map(|f| f.time)).flatten();
            plots::show(ui, &self.history, reactions, limit, 160.0, cursor);
        });
        egui::Panel::bottom("timeline").resizable(false).show(ui, |ui| self.timeline_bar(ui));
        let shown = self.shown_frame().cloned();
        if ui.input(|i| i.key_pressed(egui::Key::Escape)) && ctx.memory(|m| m.focused().is_none()) {
            self.probes.clear();
        }
        egui::CentralPanel::no_frame().show(ui, |ui| match (&shown, self.has_renderer) {
            (Some(frame), true) => {
                let markers = self.probes.markers(frame, self.view.options.magnification);
                if let Some(part) = self.view.show(ui, frame, &markers) {
                    self.probes.select(part, frame);
                }
            }
            (_, false) => {
                ui.centered_and_justified(|ui| ui.label("The 3D view needs the wgpu renderer."));
            }
            (None, true) => {
                ui.centered_and_justified(|ui| ui.label("Starting the solver..."));
            }
        });
        if let Some(frame) = &shown {
            self.probe_window(&ctx, frame);
        }
        #[cfg(target_arch = "wasm32")]
        if let (Some(f), Some(st)) = (&self.frame, &self.status) {
            crate::web::page::set_status(&format!(
                "{} t = {:.3} ms, {:.0} steps/s, {} enriched, {} particles, {} cracks",
                st.name,
                f.time * 1e3,
                st.steps_per_second,
                f.enriched_elements(),
                f.particles.reference.len(),
                f.cracks.len()
            ));
        }
        if self.driver.is_inline_running() || self.dialog.is_some() || self.auto_shot.is_some() {
            ctx.request_repaint();
        } else if self.status.as_ref().is_some_and(|s| s.running) {
            // Between solver updates the view still turns smoothly under the mouse
            // (input repaints at once); this keeps the clock and plots ticking.
            ctx.request_repaint_after(std::time::Duration::from_millis(33));
        } else if self.gif_busy.load(std::sync::atomic::Ordering::Relaxed) {
            // The export's progress in the top bar.
            ctx.request_repaint_after(std::time::Duration::from_millis(100));
        }
    }

    fn top_bar(&mut self, ui: &mut egui::Ui) {
        egui::Panel::top("menu").show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.strong("spgcrack");
                ui.separator();
                let idle = self.dialog.is_none();
                // Ctrl+O and Ctrl+S (Cmd on macOS) as in any desktop program; in the
                // browser eframe keeps them from the page (no "save page as").
                let open_key = egui::KeyboardShortcut::new(egui::Modifiers::COMMAND, egui::Key::O);
                let save_key = egui::KeyboardShortcut::new(egui::Modifiers::COMMAND, egui::Key::S);
                let (open_pressed, save_pressed) =
                    ui.input_mut(|i| (i.consume_shortcut(&open_key), i.consume_shortcut(&save_key)));
                let open = ui
                    .add_enabled(idle, egui::Button::new("Open...").shortcut_text(ui.ctx().format_shortcut(&open_key)));
                if open.clicked() || (idle && open_pressed) {
                    self.dialog = Some(Pending::open(Purpose::Open));
                }
                #[cfg(not(target_arch = "wasm32"))]
                {
                    if ui.add_enabled(idle, egui::Button::new("Save screenshot...")).clicked() {
                        self.dialog = Some(Pending::open(Purpose::Screenshot));
                    }
                    if ui.add_enabled(idle, egui::Button::new("Export CSV...")).clicked() {
                        self.dialog = Some(Pending::open(Purpose::History));
                    }
                    if ui.add_enabled(idle, egui::Button::new("Export VTK...")).clicked() {
                        self.dialog = Some(Pending::open(Purpose::Vtk));
                    }
                    let busy = self.gif_busy.load(std::sync::atomic::Ordering::Relaxed);
                    if ui
                        .add_enabled(idle && !busy, egui::Button::new("Export GIF..."))
                        .on_hover_text("The frames shown so far, up to the time shown, as an animated GIF")
                        .clicked()
                    {
                        self.dialog = Some(Pending::open(Purpose::Gif));
                    }
                    let save =
                        egui::Button::new("Save checkpoint...").shortcut_text(ui.ctx().format_shortcut(&save_key));
                    if ui.add_enabled(idle, save).clicked() || (idle && save_pressed) {
                        self.dialog = Some(Pending::open(Purpose::Checkpoint));
                    }
                }
                #[cfg(target_arch = "wasm32")]
                {
                    if ui.button("Save screenshot").clicked() {
                        self.screenshot(ui.ctx(), ShotTarget::Download("spgcrack.png"), None);
                    }
                    if ui.button("Export CSV").clicked() {
                        let mut r =
                            crate::web::page::download("history.csv", self.history.to_csv().as_bytes(), "text/csv");
                        if r.is_ok() && !self.probes.pinned.is_empty() {
                            let csv = self.probes.to_csv(self.history.units);
                            r = crate::web::page::download("history_probes.csv", csv.as_bytes(), "text/csv");
                        }
                        self.set_notice(r.map_or_else(|e| e, |()| "downloaded history.csv".into()));
                    }
                    let save = egui::Button::new("Save checkpoint").shortcut_text(ui.ctx().format_shortcut(&save_key));
                    if ui
                        .add(save)
                        .on_hover_text(
                            "Download the current state (.ckpt): Open... continues it, here or in `spgcrack resume`",
                        )
                        .clicked()
                        || save_pressed
                    {
                        self.driver.send(Command::SaveCheckpoint("spgcrack.ckpt".into()));
                    }
                }
                let notice = self.notice.lock().ok().and_then(|n| n.clone());
                if let Some(n) = notice {
                    ui.separator();
                    ui.label(n);
                    if ui.small_button("x").clicked()
                        && let Ok(mut n) = self.notice.lock()
                    {
                        *n = None;
                    }
                }
            });
        });
    }

    fn status_bar(&mut self, ui: &mut egui::Ui) {
        egui::Panel::bottom("status").show(ui, |ui| {
            ui.horizontal(|ui| {
                let (Some(f), Some(s)) = (self.shown_frame(), &self.status) else {
                    ui.label("starting...");
                    return;
                };
                let state = if self.is_looking_back() {
                    "viewing"
                } else if s.error.is_some() {
                    "stopped"
                } else if s.finished {
                    "finished"
                } else if s.running {
                    "running"
                } else {
                    "paused"
                };
                let units = f.topology.units.table();
                let ms = units.time.si * 1e3;
                // The end time with three significant digits: a 0.02 ms run is not "0.0 ms".
                ui.label(format!("{state}  t = {:.3} / {} ms", f.time * ms, three_digits(s.end_time * ms)));
                if self.is_looking_back()
                    && let Some(live) = &self.frame
                {
                    let run = if s.finished {
                        "finished"
                    } else if s.running {
                        "running"
                    } else {
                        "paused"
                    };
                    ui.label(RichText::new(format!("(the run: {run} at t = {:.3} ms)", live.time * ms)).weak());
                }
                ui.separator();
                ui.label(match f.substeps {
                    1 => format!("dt = {:.3e} {}", f.dt, units.time.symbol),
                    n => format!("dt = {:.3e} {} (patches: {n} substeps)", f.dt, units.time.symbol),
                })
                .on_hover_text("The step of the hexahedra; with subcycling the SPG patches and the elements at them take that many substeps within it");
                ui.separator();
                ui.label(match &self.driver {
                    Driver::Inline { budget: Budget::Steps(n), .. } => format!("{n} steps/frame"),
                    _ => format!("{:.0} steps/s", s.steps_per_second),
                });
                ui.separator();
                ui.label(format!("step {}", f.step));
                ui.separator();
                ui.label(format!("{} enriched, {} particles", f.enriched_elements(), f.particles.reference.len()));
                ui.separator();
                let (cracks, triangles) = (f.cracks.len(), f.crack_triangles());
                ui.label(format!(
                    "{cracks} crack{}, {triangles} triangle{}, {} {}",
                    if cracks == 1 { "" } else { "s" },
                    if triangles == 1 { "" } else { "s" },
                    three_digits(f.crack_area),
                    units.area.symbol
                ));
                if !matches!(self.driver, Driver::Inline { budget: Budget::Steps(_), .. }) {
                    ui.separator();
                    ui.label(format!("UI {:.0} fps", self.fps.rate));
                }
            });
        });
    }
}

impl eframe::App for Explorer {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        Explorer::ui(self, ui);
    }
}
