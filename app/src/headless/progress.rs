//! The progress of a run on stderr: simulated time, steps/s and ETA. On a
//! terminal an `indicatif` bar redrawn in place (at most 5 times a second);
//! elsewhere (logs, CI) a plain line every tenth of the run, which a bar cannot
//! give a log.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::time::Instant;

/// Bar positions per run: the bar counts simulated time in thousandths.
const TICKS: u64 = 1000;

pub(crate) struct Progress {
    end: f64,
    start: Instant,
    last_decile: i32,
    /// The terminal's bar (`None` off a terminal or when disabled).
    bar: Option<ProgressBar>,
    enabled: bool,
}

impl Progress {
    /// Progress to the simulated time `end_time` (s); `enabled: false` prints nothing.
    pub fn new(end_time: f64, enabled: bool) -> Self {
        let bar = (enabled && std::io::stderr().is_terminal()).then(|| {
            let style = ProgressStyle::with_template("[{bar:20}] {percent:>3}%  {msg}  ETA {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("#>-");
            ProgressBar::with_draw_target(Some(TICKS), ProgressDrawTarget::stderr_with_hz(5)).with_style(style)
        });
        Progress { end: end_time, start: Instant::now(), last_decile: -1, bar, enabled }
    }

    /// Reports the state after a step: simulated time (s) and steps taken.
    pub fn update(&mut self, time: f64, step: u64) {
        if !self.enabled {
            return;
        }
        let frac = (time / self.end).clamp(0.0, 1.0);
        if let Some(bar) = &self.bar {
            let ticks = (frac * TICKS as f64) as u64;
            if ticks != bar.position() {
                bar.set_position(ticks);
                bar.set_message(self.describe(time, step));
            }
            return;
        }
        let decile = (frac * 10.0) as i32;
        if decile <= self.last_decile && frac < 1.0 {
            return;
        }
        self.last_decile = decile;
        let wall = self.start.elapsed().as_secs_f64();
        let eta = if frac > 0.0 { wall * (1.0 - frac) / frac } else { f64::NAN };
        let _ = writeln!(std::io::stderr(), "{:5.1}%  {}  ETA {eta:.1} s", frac * 100.0, self.describe(time, step));
    }

    /// Time, step and rate as the line shows them.
    fn describe(&self, time: f64, step: u64) -> String {
        let rate = step as f64 / self.start.elapsed().as_secs_f64().max(1e-9);
        format!("t = {time:.4e} / {:.4e} s  step {step}  {rate:.0} steps/s", self.end)
    }

    /// Ends the bar (a terminal's line stays).
    pub fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish();
        }
    }
}
