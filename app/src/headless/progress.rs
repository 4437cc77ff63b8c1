//! A one-line progress report on stderr: simulated time, steps/s and ETA. Redrawn in
//! place on a terminal; elsewhere (logs, CI) a line every tenth of the run.

use std::io::{IsTerminal, Write};
use std::time::Instant;

pub(crate) struct Progress {
    end: f64,
    start: Instant,
    last_draw: Instant,
    last_decile: i32,
    tty: bool,
    enabled: bool,
}

impl Progress {
    pub fn new(end_time: f64, enabled: bool) -> Self {
        let now = Instant::now();
        Progress {
            end: end_time,
            start: now,
            last_draw: now,
            last_decile: -1,
            tty: std::io::stderr().is_terminal(),
            enabled,
        }
    }

    pub fn update(&mut self, time: f64, step: u64) {
        if !self.enabled {
            return;
        }
        let frac = (time / self.end).clamp(0.0, 1.0);
        let decile = (frac * 10.0) as i32;
        let due = if self.tty { self.last_draw.elapsed().as_secs_f64() > 0.2 } else { decile > self.last_decile };
        if !due && frac < 1.0 {
            return;
        }
        self.last_draw = Instant::now();
        self.last_decile = decile;
        let wall = self.start.elapsed().as_secs_f64();
        let rate = step as f64 / wall.max(1e-9);
        let eta = if frac > 0.0 { wall * (1.0 - frac) / frac } else { f64::NAN };
        let bar: String = (0..20).map(|i| if (i as f64) < frac * 20.0 { '#' } else { '-' }).collect();
        let line = format!(
            "[{bar}] {:5.1}%  t = {:.4e} / {:.4e} s  step {step}  {rate:.0} steps/s  ETA {eta:.1} s",
            frac * 100.0,
            time,
            self.end
        );
        let mut err = std::io::stderr();
        if self.tty {
            let _ = write!(err, "\r{line}\x1b[K");
        } else {
            let _ = writeln!(err, "{line}");
        }
    }

    pub fn finish(&mut self) {
        if self.enabled && self.tty {
            let _ = writeln!(std::io::stderr());
        }
    }
}
