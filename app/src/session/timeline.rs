//! The session's timeline: snapshots of the run kept in memory at a fixed
//! interval of simulated time, under a memory budget, so the explorer can go
//! back and branch. Each is a [`solver::Snapshot`] encoded as a checkpoint
//! file's bytes: its memory is known exactly, and saving one is writing it.

use solver::io::checkpoint::Checkpoint;

/// Default memory budget of the timeline (B): 512 MB.
pub const DEFAULT_BUDGET: u64 = 512 << 20;

/// Snapshots in time order, thinned when they pass the budget.
#[derive(Debug, Clone)]
pub struct Timeline {
    /// Simulated time between snapshots (s).
    pub interval: f64,
    /// Memory budget (B).
    pub budget: u64,
    /// `(time, encoded checkpoint)`, in time order.
    kept: Vec<(f64, Vec<u8>)>,
    /// The next time one is due (s).
    next: f64,
}

impl Timeline {
    /// A timeline taking a snapshot at the first step at or past each multiple
    /// of `interval` (s), within `budget` (B).
    pub fn new(interval: f64, budget: u64) -> Self {
        Timeline { interval, budget, kept: Vec::new(), next: 0.0 }
    }

    /// The snapshots' interval and budget change; those kept stay, and the
    /// next is due one interval after the newest.
    pub fn set(&mut self, interval: f64, budget: u64) {
        self.interval = interval;
        self.budget = budget;
        self.next = self.kept.last().map_or(0.0, |(t, _)| solver::next_frame_time(*t, interval));
    }

    /// Whether a snapshot is due at simulated time `t`.
    pub fn due(&self, t: f64) -> bool {
        t >= self.next
    }

    /// Keeps `c`, taken at time `t`; while the total passes the budget, drops
    /// the snapshot whose neighbours are closest (the first and the newest
    /// stay; the newest alone if it alone passes the budget).
    pub fn push(&mut self, t: f64, c: &Checkpoint) -> Result<(), String> {
        let bytes = solver::io::checkpoint::encode(c)?;
        self.kept.retain(|(s, _)| *s < t);
        self.kept.push((t, bytes));
        self.next = solver::next_frame_time(t, self.interval);
        // Over the budget: the snapshot between two others whose removal leaves
        // the smallest gap goes, again and again, which keeps them spread over
        // the run; the first and the newest stay (the newest alone if it alone
        // passes the budget).
        while self.bytes() > self.budget && self.kept.len() > 1 {
            let n = self.kept.len();
            let drop = (1..n - 1)
                .min_by(|&i, &j| {
                    let gap = |k: usize| self.kept[k + 1].0 - self.kept[k - 1].0;
                    gap(i).total_cmp(&gap(j))
                })
                .unwrap_or(0);
            self.kept.remove(drop);
        }
        Ok(())
    }

    /// Memory held (B).
    pub fn bytes(&self) -> u64 {
        self.kept.iter().map(|(_, b)| b.len() as u64).sum()
    }

    /// The times of the snapshots kept (s).
    pub fn times(&self) -> Vec<f64> {
        self.kept.iter().map(|(t, _)| *t).collect()
    }

    /// The newest snapshot at or before `t`: its time and checkpoint.
    pub fn at_or_before(&self, t: f64) -> Option<(f64, Result<Checkpoint, String>)> {
        let (time, bytes) = self.kept.iter().rev().find(|(s, _)| *s <= t)?;
        Some((*time, solver::io::checkpoint::decode(bytes)))
    }

    /// Forgets the snapshots after `t` (a branch replaces them) and takes the
    /// next one at the first multiple of the interval after `t`.
    pub fn truncate_after(&mut self, t: f64) {
        self.kept.retain(|(s, _)| *s <= t);
        self.next = solver::next_frame_time(t, self.interval);
    }
}
