//! The run as the explorer holds it: per branch, every history row the session
//! recorded and the frames it showed, so the timeline scrubs back without
//! recomputation and the plots draw a branch over its faded parent.

use solver::Frame;
use std::sync::Arc;

/// Memory the kept frames may hold together (B): 256 MB.
pub const FRAME_BUDGET: u64 = 256 << 20;

/// Frames kept per run at most: one per end time / this of simulated time.
const FRAMES_PER_RUN: f64 = 400.0;

/// One branch of the run: the main one, or one started from a snapshot of another.
#[derive(Clone, Debug)]
pub struct Branch {
    /// Its name ("main", "kink 90 @ 28.0 ms").
    pub name: String,
    /// The branch it started from (`None`: the main one).
    pub parent: Option<usize>,
    /// The simulated time it starts at (s; 0 for the main one).
    pub start: f64,
    /// Its history rows from t = 0 (the parent's up to `start`), in time order.
    pub rows: Vec<Vec<f64>>,
    /// The frames shown, in time order, from t = 0 (shared with the parent up
    /// to `start`); the newest is always kept.
    pub frames: Vec<Arc<Frame>>,
}

impl Branch {
    fn main() -> Self {
        Branch { name: "main".into(), parent: None, start: 0.0, rows: Vec::new(), frames: Vec::new() }
    }
}

/// The branches of the current run.
#[derive(Clone, Debug)]
pub struct History {
    /// Column names (as in `history.csv`).
    pub header: Vec<String>,
    /// The unit system of the values.
    pub units: solver::units::UnitSystem,
    /// The branches, in the order they started; the first is the main one.
    pub branches: Vec<Branch>,
    /// The branch the solver runs (the newest).
    pub live: usize,
    /// The branch shown.
    pub viewed: usize,
    /// Simulated time between kept frames (s); doubles when they pass the budget.
    spacing: f64,
    /// Memory budget of the frames (B).
    budget: u64,
}

impl Default for History {
    fn default() -> Self {
        History {
            header: Vec::new(),
            units: solver::units::UnitSystem::default(),
            branches: vec![Branch::main()],
            live: 0,
            viewed: 0,
            spacing: 0.0,
            budget: FRAME_BUDGET,
        }
    }
}

/// Memory a frame holds apart from its shared topology (B).
pub fn frame_bytes(f: &Frame) -> u64 {
    let p = &f.particles;
    let crack_vertices: usize = f.cracks.iter().map(|c| c.reference.len()).sum();
    (f.displacement.len() * 12
        + f.velocity.len() * 12
        + f.element_strain.len() * 4
        + f.element_stress.len() * 24
        + f.enriched.len()
        + f.cracked.len()
        + p.reference.len() * (12 + 12 + 12 + 24 + 4 + 4 + 4 + 4)
        + crack_vertices * 36
        + f.history.len() * 8
        + std::mem::size_of::<Frame>()) as u64
}

impl History {
    /// Forgets everything and takes a new header and unit system (a restart);
    /// frames are kept about every `end_time` / 400 (s) within `budget` (B).
    pub fn reset(&mut self, header: &[String], units: solver::units::UnitSystem, end_time: f64, budget: u64) {
        *self = History {
            header: header.to_vec(),
            units,
            spacing: end_time / FRAMES_PER_RUN,
            budget,
            ..History::default()
        };
    }

    /// The branch shown.
    pub fn viewed_branch(&self) -> &Branch {
        &self.branches[self.viewed]
    }

    /// The shown branch's rows.
    pub fn rows(&self) -> &[Vec<f64>] {
        &self.viewed_branch().rows
    }

    /// The shown branch's parent's rows after the branch starts (drawn faded).
    pub fn parent_rows(&self) -> &[Vec<f64>] {
        let b = self.viewed_branch();
        match b.parent {
            Some(p) => {
                let rows = &self.branches[p].rows;
                &rows[rows.partition_point(|r| r[0] <= b.start)..]
            }
            None => &[],
        }
    }

    /// A branch starts at simulated time `t` (s) from `parent` (whose past up
    /// to `t` must be the live branch's: see [`Self::shares_past`]), named
    /// `name`: it takes the parent's rows and frames up to `t`, and becomes
    /// the live and the shown branch.
    pub fn branch_at(&mut self, t: f64, name: &str, parent: usize) {
        let from = &self.branches[parent];
        let rows = from.rows[..from.rows.partition_point(|r| r[0] <= t)].to_vec();
        let frames = from.frames[..from.frames.partition_point(|f| f.time <= t)].to_vec();
        let same = self.branches.iter().filter(|b| b.name == name || b.name.starts_with(&format!("{name} ("))).count();
        let name = if same == 0 { name.to_string() } else { format!("{name} ({})", same + 1) };
        self.branches.push(Branch { name, parent: Some(parent), start: t, rows, frames });
        self.live = self.branches.len() - 1;
        self.viewed = self.live;
    }

    /// Whether branch `b` up to simulated time `t` (s) is the live branch's
    /// past: the two are one, or `t` comes before they parted (before either
    /// left their newest common ancestor). Only then can the solver's
    /// snapshots start a branch there.
    pub fn shares_past(&self, b: usize, t: f64) -> bool {
        // Each ancestor of `i` (itself included) with the earliest start on the way to it.
        let chain = |mut i: usize| {
            let mut parted = f64::INFINITY;
            let mut out = vec![(i, parted)];
            while let Some(p) = self.branches[i].parent {
                parted = parted.min(self.branches[i].start);
                out.push((p, parted));
                i = p;
            }
            out
        };
        let ours = chain(b);
        chain(self.live).into_iter().find_map(|(i, live_parted)| {
            ours.iter().find(|(j, _)| *j == i).map(|(_, b_parted)| t <= live_parted.min(*b_parted))
        }) == Some(true)
    }

    /// Appends rows to the live branch, skipping any not later than its last (a re-sent row).
    pub fn extend(&mut self, rows: impl IntoIterator<Item = Vec<f64>>) {
        let live = &mut self.branches[self.live].rows;
        for r in rows {
            if live.last().is_none_or(|l| r[0] > l[0]) {
                live.push(r);
            }
        }
    }

    /// Keeps `frame`, just shown, in the live branch: it replaces the newest
    /// when that came less than the spacing after the one before it. Past the
    /// budget the spacing doubles and every branch is thinned to it.
    pub fn push_frame(&mut self, frame: Arc<Frame>) {
        let frames = &mut self.branches[self.live].frames;
        if frames.last().is_some_and(|l| frame.time <= l.time) {
            return;
        }
        let n = frames.len();
        if n >= 2 && frames[n - 1].time - frames[n - 2].time < self.spacing {
            frames[n - 1] = frame;
        } else {
            frames.push(frame);
        }
        while self.frame_memory() > self.budget && self.spacing > 0.0 {
            let before: usize = self.branches.iter().map(|b| b.frames.len()).sum();
            self.spacing *= 2.0;
            for b in &mut self.branches {
                thin(&mut b.frames, self.spacing);
            }
            if self.branches.iter().map(|b| b.frames.len()).sum::<usize>() == before {
                break;
            }
        }
    }

    /// Memory the kept frames hold (B), each counted once however many
    /// branches share it.
    pub fn frame_memory(&self) -> u64 {
        let mut seen = std::collections::HashSet::new();
        self.branches
            .iter()
            .flat_map(|b| &b.frames)
            .filter(|f| seen.insert(Arc::as_ptr(f)))
            .map(|f| frame_bytes(f))
            .sum()
    }

    /// The shown branch's newest kept frame at or before simulated time `t`
    /// (s); its first if none is.
    pub fn frame_at(&self, t: f64) -> Option<&Arc<Frame>> {
        let frames = &self.viewed_branch().frames;
        let i = frames.partition_point(|f| f.time <= t);
        frames.get(i.saturating_sub(1))
    }

    /// `[time in ms, column * scale]` points of `rows`' column `name`.
    fn points(&self, rows: &[Vec<f64>], name: &str, scale: f64) -> Vec<[f64; 2]> {
        let ms = self.units.table().time.si * 1e3;
        match self.column(name) {
            Some(c) => rows.iter().map(|r| [r[0] * ms, r[c] * scale]).collect(),
            None => Vec::new(),
        }
    }

    /// `[time in ms, column * scale]` points of the shown branch's column `name`.
    pub fn series(&self, name: &str, scale: f64) -> Vec<[f64; 2]> {
        self.points(self.rows(), name, scale)
    }

    /// `[time in ms, column * scale]` points of the shown branch's parent's
    /// column `name` after the branch starts.
    pub fn parent_series(&self, name: &str, scale: f64) -> Vec<[f64; 2]> {
        self.points(self.parent_rows(), name, scale)
    }

    /// Index of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The shown branch's rows as CSV text (header line, then one line per row, full precision).
    pub fn to_csv(&self) -> String {
        let mut s = solver::io::units_comment(self.units);
        s.push_str(&self.header.join(","));
        s.push('\n');
        for r in self.rows() {
            let line: Vec<String> = r.iter().map(|v| format!("{v:e}")).collect();
            s.push_str(&line.join(","));
            s.push('\n');
        }
        s
    }
}

/// Keeps the first frame, each one at least `spacing` (s) after the last kept,
/// and the newest. The rule reads the frames in order, so branches that share
/// their first frames keep the same of them.
fn thin(frames: &mut Vec<Arc<Frame>>, spacing: f64) {
    let Some(newest) = frames.last().map(|f| f.time) else { return };
    let mut last_kept = f64::NEG_INFINITY;
    frames.retain(|f| {
        let keep = f.time - last_kept >= spacing || f.time == newest;
        if keep {
            last_kept = f.time;
        }
        keep
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(time: f64, particles: usize) -> Arc<Frame> {
        let topology = Arc::new(solver::FrameTopology {
            nodes: Vec::new(),
            quads: Vec::new(),
            quad_element: Vec::new(),
            elements: Vec::new(),
            face_neighbors: Vec::new(),
            crack_speed_limit: 0.0,
            history_header: Vec::new(),
            units: solver::units::UnitSystem::Si,
            reaction_columns: Vec::new(),
        });
        let particles_of = solver::FrameParticles { reference: vec![[0.0; 3]; particles], ..Default::default() };
        Arc::new(Frame {
            topology,
            time,
            step: 0,
            dt: 0.0,
            substeps: 1,
            displacement: Vec::new(),
            element_strain: Vec::new(),
            enriched: Vec::new(),
            cracked: Vec::new(),
            element_stress: Vec::new(),
            velocity: Vec::new(),
            particles: particles_of,
            cracks: Vec::new(),
            history: Vec::new(),
            crack_area: 0.0,
        })
    }

    #[test]
    fn rows_keep_time_order_and_series_scale_to_milliseconds() {
        let mut h = History::default();
        h.reset(&["time".into(), "f".into()], solver::units::UnitSystem::Si, 1.0, FRAME_BUDGET);
        h.extend([vec![0.0, 1.0], vec![1e-3, 2.0], vec![1e-3, 9.0], vec![2e-3, 3.0]]);
        assert_eq!(h.series("f", 0.5), vec![[0.0, 0.5], [1.0, 1.0], [2.0, 1.5]]);
        assert!(h.series("missing", 1.0).is_empty());
        let units =
            "# units: SI (length m, time s, mass kg, force N, stress Pa, energy J, velocity m/s, density kg/m^3)\n";
        assert_eq!(h.to_csv(), format!("{units}time,f\n0e0,1e0\n1e-3,2e0\n2e-3,3e0\n"));
    }

    #[test]
    fn a_branch_shares_its_parents_past_and_shows_the_parent_after_it() {
        let mut h = History::default();
        h.reset(&["time".into(), "f".into()], solver::units::UnitSystem::Si, 4.0, FRAME_BUDGET);
        h.extend((0..5).map(|i| vec![i as f64, 10.0 * i as f64]));
        for i in 0..5 {
            h.push_frame(frame(i as f64, 1));
        }
        h.branch_at(2.0, "kink 90 @ 2000.0 ms", 0);
        h.extend([vec![3.0, -1.0]]);
        h.push_frame(frame(3.0, 1));
        assert_eq!((h.live, h.viewed), (1, 1));
        assert_eq!(h.series("f", 1.0), vec![[0.0, 0.0], [1e3, 10.0], [2e3, 20.0], [3e3, -1.0]]);
        assert_eq!(h.parent_series("f", 1.0), vec![[3e3, 30.0], [4e3, 40.0]]);
        // The frames up to 2 s are the parent's own, not copies.
        assert!(Arc::ptr_eq(&h.branches[0].frames[2], &h.branches[1].frames[2]));
        assert_eq!(h.frame_at(2.5).map(|f| f.time), Some(2.0));
        assert_eq!(h.frame_at(-1.0).map(|f| f.time), Some(0.0));
        h.viewed = 0;
        assert!(h.parent_rows().is_empty());
        assert_eq!(h.frame_at(9.0).map(|f| f.time), Some(4.0));
        // Main shares the running branch's past up to 2 s only.
        assert!(h.shares_past(0, 2.0) && !h.shares_past(0, 2.5) && h.shares_past(1, 3.0));
        // A second branch of the same name gets a number; it starts from main.
        h.branch_at(1.0, "kink 90 @ 2000.0 ms", 0);
        assert_eq!(h.branches[2].name, "kink 90 @ 2000.0 ms (2)");
        assert_eq!(h.branches[2].parent, Some(0));
        assert_eq!(h.series("f", 1.0), vec![[0.0, 0.0], [1e3, 10.0]]);
        assert!(!h.shares_past(1, 1.5) && h.shares_past(1, 1.0));
    }

    #[test]
    fn frames_thin_to_the_budget_and_keep_the_first_and_newest() {
        let mut h = History::default();
        let one = frame_bytes(&frame(0.0, 1000));
        // Room for 20 frames; 400 come, 1 s apart at the start spacing of 1 s.
        h.reset(&["time".into()], solver::units::UnitSystem::Si, 400.0, 20 * one);
        for i in 0..400 {
            h.push_frame(frame(i as f64, 1000));
            assert!(h.frame_memory() <= 20 * one, "{} frames held at {i}", h.branches[0].frames.len());
        }
        let times: Vec<f64> = h.branches[0].frames.iter().map(|f| f.time).collect();
        assert_eq!(times.first(), Some(&0.0));
        assert_eq!(times.last(), Some(&399.0));
        assert!(times.len() >= 10, "{times:?}");
        let widest = times.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
        assert!(widest <= 40.0, "evenly spread: {times:?}");
    }
}
