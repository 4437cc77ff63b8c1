//! The UI's frame-rate meter.

use web_time::Instant;

/// Frame-rate meter of the UI.
#[derive(Default)]
pub(super) struct Fps {
    last: Option<Instant>,
    /// Frames per second, smoothed.
    pub rate: f64,
    frames: u64,
    first: Option<Instant>,
}

impl Fps {
    pub fn tick(&mut self) {
        let now = Instant::now();
        if let Some(last) = self.last {
            let dt = now.duration_since(last).as_secs_f64();
            if dt > 0.0 {
                self.rate = if self.rate > 0.0 { 0.9 * self.rate + 0.1 / dt } else { 1.0 / dt };
            }
        }
        self.first.get_or_insert(now);
        self.frames += 1;
        self.last = Some(now);
    }

    pub fn average(&self) -> f64 {
        match (self.first, self.last) {
            (Some(a), Some(b)) if b > a => (self.frames - 1) as f64 / b.duration_since(a).as_secs_f64(),
            _ => 0.0,
        }
    }
}
