//! Live plots (egui_plot): reaction forces and energies against time, in units
//! chosen from the magnitudes (N, kN, MN, GN; J, kJ, MJ, GJ).

use super::history::History;
use egui_plot::{Legend, Line, Plot};

/// The SI prefix that puts `max_abs` between 1 and 1000: `(scale, prefix)`.
pub fn unit_scale(max_abs: f64) -> (f64, &'static str) {
    for (e, p) in [(9, "G"), (6, "M"), (3, "k")] {
        if max_abs >= 10f64.powi(e) {
            return (10f64.powi(-e), p);
        }
    }
    (1.0, "")
}

fn max_abs(history: &History, names: &[&str]) -> f64 {
    names.iter().flat_map(|n| history.series(n, 1.0)).fold(0.0, |m, p| m.max(p[1].abs()))
}

/// Draws the reaction-force and energy plots side by side, `height` points tall.
pub fn show(ui: &mut egui::Ui, history: &History, height: f32) {
    let width = (ui.available_width() - 8.0) / 2.0;
    let reactions: Vec<&str> =
        history.header.iter().filter(|h| h.starts_with("reaction_")).map(String::as_str).collect();
    let fmax = max_abs(history, &reactions);
    // Components that stay near zero (unloaded directions) would only clutter the legend.
    let shown: Vec<&str> = reactions.into_iter().filter(|n| max_abs(history, &[n]) > 0.01 * fmax).collect();
    let (fs, fp) = unit_scale(fmax);
    let energies = [("kinetic_energy", "kinetic"), ("internal_energy", "internal"), ("external_work", "external work")];
    let (es, ep) = unit_scale(max_abs(history, &energies.map(|e| e.0)));
    ui.horizontal(|ui| {
        ui.vertical(|ui| {
            ui.set_width(width);
            ui.label(format!("Reaction force ({fp}N)"));
            Plot::new("reaction")
                .height(height)
                .legend(Legend::default())
                .x_axis_label("time (ms)")
                .allow_scroll(false)
                .show(ui, |p| {
                    for name in &shown {
                        p.line(Line::new(name.trim_start_matches("reaction_").to_string(), history.series(name, fs)));
                    }
                });
        });
        ui.vertical(|ui| {
            ui.set_width(width);
            ui.label(format!("Energy ({ep}J)"));
            Plot::new("energy")
                .height(height)
                .legend(Legend::default())
                .x_axis_label("time (ms)")
                .allow_scroll(false)
                .show(ui, |p| {
                    for (name, label) in energies {
                        p.line(Line::new(label, history.series(name, es)));
                    }
                });
        });
    });
}

#[cfg(test)]
mod tests {
    #[test]
    fn units_put_the_largest_value_between_one_and_a_thousand() {
        assert_eq!(super::unit_scale(0.5), (1.0, ""));
        assert_eq!(super::unit_scale(2.5e4), (1e-3, "k"));
        assert_eq!(super::unit_scale(7.0e7), (1e-6, "M"));
        assert_eq!(super::unit_scale(1.0e9), (1e-9, "G"));
    }
}
