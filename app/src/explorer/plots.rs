//! Live plots (egui_plot): reaction forces and energies against time, converted
//! from the scenario's unit system to SI and shown with the prefix that suits
//! their magnitude (mN to GN; mJ to GJ).

use super::history::History;
use egui_plot::{Legend, Line, Plot};

/// The SI prefix that puts `max_abs` between 1 and 1000 (milli to giga):
/// `(scale, prefix)`.
pub fn unit_scale(max_abs: f64) -> (f64, &'static str) {
    for (e, p) in [(9, "G"), (6, "M"), (3, "k"), (0, "")] {
        if max_abs >= 10f64.powi(e) {
            return (10f64.powi(-e), p);
        }
    }
    if max_abs > 0.0 { (1e3, "m") } else { (1.0, "") }
}

fn max_abs(history: &History, names: &[&str]) -> f64 {
    names.iter().flat_map(|n| history.series(n, 1.0)).fold(0.0, |m, p| m.max(p[1].abs()))
}

/// Draws the reaction-force and energy plots side by side, `height` points tall.
/// `reactions`: `(set, history column)` of each set's loaded direction;
/// `cursor`: a simulated time to mark (s, the scenario's unit), the one the
/// timeline shows.
pub fn show(ui: &mut egui::Ui, history: &History, reactions: &[(String, String)], height: f32, cursor: Option<f64>) {
    let width = (ui.available_width() - 8.0) / 2.0;
    let columns: Vec<&str> = reactions.iter().map(|(_, c)| c.as_str()).collect();
    let units = history.units.table();
    let (fs, fp) = unit_scale(max_abs(history, &columns) * units.force.si);
    let fs = fs * units.force.si;
    let energies = [("kinetic_energy", "kinetic"), ("internal_energy", "internal"), ("external_work", "external work")];
    let (es, ep) = unit_scale(max_abs(history, &energies.map(|e| e.0)) * units.energy.si);
    let es = es * units.energy.si;
    // Each curve, then the parent's after a branch (faded, all under one
    // legend entry, so the legend stays small and leaves the curves visible).
    let with_parent = |label: String, column: &str, scale: f64| {
        let parent = history.parent_series(column, scale);
        let mut lines = vec![(label, history.series(column, scale), false)];
        if !parent.is_empty() {
            lines.push(("parent".to_string(), parent, true));
        }
        lines
    };
    let forces: Vec<PlotLine> = reactions
        .iter()
        .flat_map(|(set, c)| with_parent(format!("{set} {}", c.rsplit('_').next().unwrap_or("")), c, fs))
        .collect();
    let energy: Vec<PlotLine> = energies.iter().flat_map(|(n, label)| with_parent(label.to_string(), n, es)).collect();
    let cursor = cursor.map(|t| t * units.time.si * 1e3);
    ui.horizontal(|ui| {
        plot(ui, "reaction", &format!("Reaction force ({fp}N)"), [width, height], forces, cursor);
        plot(ui, "energy", &format!("Energy ({ep}J)"), [width, height], energy, cursor);
    });
}

/// Grid steps in a 1-2-5 sequence, the labelled one at least 3 minimal grid
/// spacings (24 points: egui_plot labels steps 20 points apart and more) apart. egui_plot's default steps go by powers of ten:
/// the plate's reactions (up to 450 GN) over a plot 120 points tall had lines
/// every 100 GN, 12 points apart, too close to label, and the next level,
/// 1000 GN, left only 0 in view.
fn one_two_five(input: egui_plot::GridInput) -> [f64; 3] {
    let least = 3.0 * input.base_step_size.abs();
    if !(least > 0.0 && least.is_finite()) {
        return [1.0, 10.0, 100.0];
    }
    let mag = 10f64.powf(least.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * mag).find(|s| *s >= least).unwrap_or(10.0 * mag);
    [step / 5.0, step, step * 5.0]
}

/// A named line of `[time in ms, value]` points; `true` for a parent's (faded).
type PlotLine = (String, Vec<[f64; 2]>, bool);

/// One titled plot of named lines against time in ms, `size` points, with a
/// vertical cursor at `cursor` (ms).
fn plot(ui: &mut egui::Ui, id: &str, title: &str, size: [f32; 2], lines: Vec<PlotLine>, cursor: Option<f64>) {
    ui.vertical(|ui| {
        ui.set_width(size[0]);
        ui.label(title);
        Plot::new(id)
            .height(size[1])
            .legend(Legend::default())
            .x_axis_label("time (ms)")
            .y_axis_min_width(44.0)
            .x_grid_spacer(egui_plot::uniform_grid_spacer(one_two_five))
            .y_grid_spacer(egui_plot::uniform_grid_spacer(one_two_five))
            .allow_scroll(false)
            .show(ui, |p| {
                for (name, points, faded) in lines {
                    let line = Line::new(name, points);
                    p.line(if faded { line.color(egui::Color32::from_gray(150)).width(1.0) } else { line });
                }
                if let Some(x) = cursor {
                    p.vline(egui_plot::VLine::new("shown", x).color(egui::Color32::from_rgb(230, 160, 40)).width(1.5));
                }
            });
    });
}

#[cfg(test)]
mod tests {
    #[test]
    fn grid_steps_go_one_two_five_and_leave_room_for_labels() {
        let steps =
            |base: f64| super::one_two_five(egui_plot::GridInput { bounds: (-500.0, 500.0), base_step_size: base });
        // About 1000 units over 130 points, 8-point minimal spacing: labels every 200.
        assert_eq!(steps(60.0), [40.0, 200.0, 1000.0]);
        assert_eq!(steps(0.3), [0.2, 1.0, 5.0]);
        assert_eq!(steps(2.5), [2.0, 10.0, 50.0]);
    }

    #[test]
    fn units_put_the_largest_value_between_one_and_a_thousand() {
        assert_eq!(super::unit_scale(0.5), (1e3, "m"));
        assert_eq!(super::unit_scale(5.0), (1.0, ""));
        assert_eq!(super::unit_scale(0.0), (1.0, ""));
        assert_eq!(super::unit_scale(2.5e4), (1e-3, "k"));
        assert_eq!(super::unit_scale(7.0e7), (1e-6, "M"));
        assert_eq!(super::unit_scale(1.0e9), (1e-9, "G"));
    }
}
