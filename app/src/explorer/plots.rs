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
/// `reactions`: `(set, history column)` of each set's loaded direction.
pub fn show(ui: &mut egui::Ui, history: &History, reactions: &[(String, String)], height: f32) {
    let width = (ui.available_width() - 8.0) / 2.0;
    let columns: Vec<&str> = reactions.iter().map(|(_, c)| c.as_str()).collect();
    let units = history.units.table();
    let (fs, fp) = unit_scale(max_abs(history, &columns) * units.force.si);
    let fs = fs * units.force.si;
    let energies = [("kinetic_energy", "kinetic"), ("internal_energy", "internal"), ("external_work", "external work")];
    let (es, ep) = unit_scale(max_abs(history, &energies.map(|e| e.0)) * units.energy.si);
    let es = es * units.energy.si;
    let forces: Vec<(String, Vec<[f64; 2]>)> = reactions
        .iter()
        .map(|(set, c)| (format!("{set} {}", c.rsplit('_').next().unwrap_or("")), history.series(c, fs)))
        .collect();
    let energy: Vec<(String, Vec<[f64; 2]>)> =
        energies.iter().map(|(n, label)| (label.to_string(), history.series(n, es))).collect();
    ui.horizontal(|ui| {
        plot(ui, "reaction", &format!("Reaction force ({fp}N)"), [width, height], forces);
        plot(ui, "energy", &format!("Energy ({ep}J)"), [width, height], energy);
    });
}

/// One titled plot of named lines against time in ms, `size` points.
fn plot(ui: &mut egui::Ui, id: &str, title: &str, size: [f32; 2], lines: Vec<(String, Vec<[f64; 2]>)>) {
    ui.vertical(|ui| {
        ui.set_width(size[0]);
        ui.label(title);
        Plot::new(id).height(size[1]).legend(Legend::default()).x_axis_label("time (ms)").allow_scroll(false).show(
            ui,
            |p| {
                for (name, points) in lines {
                    p.line(Line::new(name, points));
                }
            },
        );
    });
}

#[cfg(test)]
mod tests {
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
