//! The timeline under the 3D view: the branch shown, a slider over the frames
//! it showed (scrubbing shows them at once; nothing is recomputed), a way back
//! to the running branch's newest frame, and "Branch from here".

use super::Explorer;
use crate::session::{Command, Thresholds};
use egui::Slider;

impl Explorer {
    pub(super) fn timeline_bar(&mut self, ui: &mut egui::Ui) {
        let (Some(live), Some(status)) = (self.frame.clone(), self.status.as_ref()) else { return };
        let snapshots = status.snapshots.clone();
        let ms = live.topology.units.table().time.si * 1e3;
        ui.horizontal(|ui| {
            self.branch_picker(ui);
            let h = &self.history;
            let end =
                if h.viewed == h.live { live.time } else { h.viewed_branch().frames.last().map_or(0.0, |f| f.time) };
            let before = self.view_time.unwrap_or(end).min(end) * ms;
            let mut t_ms = before;
            ui.spacing_mut().slider_width = (ui.available_width() - 420.0).max(120.0);
            let slider = Slider::new(&mut t_ms, 0.0..=end * ms).text("shown (ms)").max_decimals(3);
            let r = ui
                .add_enabled(end > 0.0, slider)
                .on_hover_text("Scrub back through the frames shown (nothing is recomputed); the plots mark the time");
            // The slider rounds to its decimals on its own, which is no scrub.
            if r.changed() && (t_ms - before).abs() > 1e-3 {
                let t = t_ms / ms;
                self.view_time = (t < end).then_some(t);
            }
            let back = self.is_looking_back();
            if ui.add_enabled(back, egui::Button::new("Follow run")).clicked() {
                self.history.viewed = self.history.live;
                self.view_time = None;
            }
            self.branch_button(ui, &snapshots, self.view_time.unwrap_or(end), ms);
        });
    }

    /// Picks the branch shown (once there is more than one).
    fn branch_picker(&mut self, ui: &mut egui::Ui) {
        let h = &self.history;
        if h.branches.len() < 2 {
            return;
        }
        // The solver's branch says what the solver does with it.
        let state = match &self.status {
            Some(s) if s.finished => "finished",
            Some(s) if s.error.is_some() => "stopped",
            Some(s) if s.running => "running",
            _ => "paused",
        };
        let label = |i: usize| {
            let b = &h.branches[i];
            if i == h.live { format!("{} ({state})", b.name) } else { b.name.clone() }
        };
        let mut viewed = h.viewed;
        egui::ComboBox::from_label("Branch").selected_text(label(viewed)).width(180.0).show_ui(ui, |ui| {
            for i in 0..h.branches.len() {
                ui.selectable_value(&mut viewed, i, label(i));
            }
        });
        if viewed != self.history.viewed {
            self.history.viewed = viewed;
            self.view_time = None;
        }
    }

    /// "Branch from here": back to the newest snapshot at or before `t` (s),
    /// with the panel's thresholds, as a new branch.
    fn branch_button(&mut self, ui: &mut egui::Ui, snapshots: &[f64], t: f64, ms: f64) {
        let from = snapshots.iter().rev().find(|s| **s <= t).copied();
        let shared = from.is_some_and(|s| self.history.shares_past(self.history.viewed, s));
        let hover = match from {
            Some(s) if shared => format!(
                "Goes back to the snapshot at {:.3} ms (the newest at or before the time shown), applies the panel's thresholds and runs on as a new branch",
                s * ms
            ),
            Some(_) => {
                "This branch's snapshots after it parted from the running one are gone: pick the running branch".into()
            }
            None => "No snapshot at or before this time yet".into(),
        };
        let text = match from {
            Some(s) => format!("Branch from {:.2} ms", s * ms),
            None => "Branch from here".into(),
        };
        let clicked = ui.add_enabled(shared, egui::Button::new(text)).on_hover_text(hover).clicked();
        if let (true, Some(at)) = (clicked, from) {
            let p = &self.params;
            let thresholds =
                Thresholds { adapt: p.adapt_threshold, crack: p.crack_threshold, kink_deg: p.max_kink_deg };
            self.branch_parent = Some(self.history.viewed);
            self.send(Command::Branch { at, thresholds: Some(thresholds) });
            self.applied.adapt_threshold = thresholds.adapt;
            self.applied.crack_threshold = thresholds.crack;
            self.applied.max_kink_deg = thresholds.kink_deg;
        }
    }
}
