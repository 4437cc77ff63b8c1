//! Screenshots of the window: the Save screenshot button (a file natively, a
//! download in the browser) and the command line's `--screenshot` at a
//! simulated time.

use super::Explorer;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// A screenshot the command line asked for: taken once the simulated time passes `at`, then the window closes.
#[derive(Clone, Debug)]
pub struct AutoShot {
    /// The PNG to write.
    pub path: PathBuf,
    /// Simulated time (s) to wait for.
    pub at: f64,
    /// Zoom to the particles first.
    pub focus: bool,
}

/// Where a screenshot goes.
pub(super) enum ShotTarget {
    /// A PNG file (native).
    #[cfg_attr(target_arch = "wasm32", allow(dead_code))]
    File(PathBuf),
    /// A browser download with this name.
    #[cfg_attr(not(target_arch = "wasm32"), allow(dead_code))]
    Download(&'static str),
}

impl ShotTarget {
    /// Encodes RGBA rows as PNG and stores them; says what was written.
    fn write(&self, size: [u32; 2], rgba: &[u8]) -> Result<String, String> {
        let png = crate::render::png::encode(size, rgba).map_err(|e| format!("cannot encode the screenshot: {e}"))?;
        match self {
            ShotTarget::File(path) => solver::io::write_atomic(path, &png)
                .map(|()| path.display().to_string())
                .map_err(|e| format!("cannot write {}: {e}", path.display())),
            #[cfg(target_arch = "wasm32")]
            ShotTarget::Download(name) => {
                crate::web::page::download(name, &png, "image/png").map(|()| name.to_string())
            }
            #[cfg(not(target_arch = "wasm32"))]
            ShotTarget::Download(name) => Err(format!("{name}: downloads are for the browser build")),
        }
    }
}

/// Where a screenshot callback leaves its outcome.
pub(super) type ShotOutcome = Arc<Mutex<Option<Result<(), String>>>>;

impl Explorer {
    pub(super) fn screenshot(&self, ctx: &egui::Context, target: ShotTarget, done: Option<ShotOutcome>) {
        let notice = Arc::clone(&self.notice);
        ctx.request_screenshot(move |image| {
            let [w, h] = image.size;
            let rgba: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
            let r = target.write([w as u32, h as u32], &rgba);
            if let Ok(mut n) = notice.lock() {
                *n = Some(match &r {
                    Ok(what) => format!("saved {what}"),
                    Err(e) => e.clone(),
                });
            }
            if let Some(done) = done
                && let Ok(mut d) = done.lock()
            {
                *d = Some(r.map(|_| ()));
            }
        });
    }

    pub(super) fn auto_shot(&mut self, ctx: &egui::Context) {
        let Some(shot) = self.auto_shot.clone() else { return };
        let result = self.auto_shot_state.lock().ok().and_then(|mut s| s.take());
        if let Some(r) = result {
            match r {
                Ok(()) => eprintln!(
                    "screenshot {} at t = {:.4e} s; UI average {:.1} frames/s",
                    shot.path.display(),
                    self.frame.as_ref().map_or(0.0, |f| f.time),
                    self.average_fps()
                ),
                Err(e) => eprintln!("error: {e}"),
            }
            self.auto_shot = None;
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            return;
        }
        let reached = self.frame.as_ref().is_some_and(|f| f.time >= shot.at)
            || self.status.as_ref().is_some_and(|s| s.finished || s.error.is_some());
        if reached && !self.auto_shot_pending() {
            if shot.focus
                && let Some(f) = self.frame.clone()
            {
                self.view.focus_particles(&f);
            }
            self.screenshot(ctx, ShotTarget::File(shot.path.clone()), Some(Arc::clone(&self.auto_shot_state)));
            if let Ok(mut s) = self.auto_shot_state.lock() {
                *s = None;
            }
            if let Some(s) = self.auto_shot.as_mut() {
                s.at = f64::INFINITY;
            }
        }
    }

    fn auto_shot_pending(&self) -> bool {
        self.auto_shot.as_ref().is_some_and(|s| s.at.is_infinite())
    }
}
