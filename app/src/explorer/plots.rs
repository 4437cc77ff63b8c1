//! Live plots (egui_plot): reaction forces, energies, the crack area and the
//! largest crack-tip speed against time, converted from the scenario's unit
//! system to SI and shown with the prefix that suits their magnitude (mN to
//! GN; mJ to GJ; mm² to km²), values on both axes and a read-out on hover.

use super::format::three_digits;
use super::history::History;
use egui::{Color32, RichText};
use egui_plot::{AxisHints, Line, Plot};

/// The colours of a plot's series, in order (Tableau 10's first four, light enough for the dark theme).
pub const SERIES: [Color32; 4] = [
    Color32::from_rgb(78, 148, 222),
    Color32::from_rgb(240, 140, 50),
    Color32::from_rgb(90, 190, 90),
    Color32::from_rgb(230, 85, 85),
];
/// The colour of a branch's parent's curves.
const PARENT: Color32 = Color32::from_gray(150);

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

/// Draws the plots side by side, `height` points tall: reaction forces,
/// energies, the crack area and the largest crack-tip speed (with its bound,
/// the crack speed limit), each against time in ms.
/// `reactions`: `(set, history column)` of each set's loaded direction;
/// `speed_limit`: the crack-tip speed limit (the scenario's velocity unit);
/// `cursor`: a simulated time to mark (s, the scenario's unit), the one the
/// timeline shows.
pub fn show(
    ui: &mut egui::Ui,
    history: &History,
    reactions: &[(String, String)],
    speed_limit: f64,
    height: f32,
    cursor: Option<f64>,
) {
    // Four plots and the three gaps between them fill the width.
    let gap = ui.spacing().item_spacing.x;
    let width = ((ui.available_width() - 3.0 * gap) / 4.0 - 1.0).max(60.0);
    let columns: Vec<&str> = reactions.iter().map(|(_, c)| c.as_str()).collect();
    let units = history.units.table();
    // Each curve, then the parent's after a branch (faded, all under one
    // name, so the legend stays short).
    let with_parent = |label: String, column: &str, scale: f64| {
        let parent = history.parent_series(column, scale);
        let mut lines = vec![(label, history.series(column, scale), false)];
        if !parent.is_empty() {
            lines.push(("parent".to_string(), parent, true));
        }
        lines
    };
    // The SI prefix that suits the largest value of `names`, times `si` (the unit's SI factor).
    let scale = |names: &[&str], si: f64| {
        let (s, p) = unit_scale(max_abs(history, names) * si);
        (s * si, p)
    };
    let (fs, fp) = scale(&columns, units.force.si);
    let forces: Vec<PlotLine> = reactions
        .iter()
        .flat_map(|(set, c)| with_parent(format!("{set} {}", c.rsplit('_').next().unwrap_or("")), c, fs))
        .collect();
    let energies = [("kinetic_energy", "kinetic"), ("internal_energy", "internal"), ("external_work", "external work")];
    let (es, ep) = scale(&energies.map(|e| e.0), units.energy.si);
    let energy: Vec<PlotLine> = energies.iter().flat_map(|(n, label)| with_parent(label.to_string(), n, es)).collect();
    // Areas go by the square of the length prefix: the plate's 1e-4 m^2 reads as 100 mm^2.
    let area_si = units.length.si * units.length.si;
    let (area_scale, area_unit) = area_unit(max_abs(history, &["crack_area"]) * area_si);
    let area = with_parent("area".into(), "crack_area", area_scale * area_si);
    let (vs, vp) = scale(&["tip_speed"], units.velocity.si);
    let speed = with_parent("largest tip speed".into(), "tip_speed", vs);
    let bound = (speed_limit > 0.0).then_some(speed_limit * vs);
    let cursor = cursor.map(|t| t * units.time.si * 1e3);
    ui.horizontal(|ui| {
        plot(ui, "reaction", "Reaction force", &format!("{fp}N"), [width, height], forces, cursor, None);
        plot(ui, "energy", "Energy", &format!("{ep}J"), [width, height], energy, cursor, None);
        plot(ui, "crack_area", "Crack area", area_unit, [width, height], area, cursor, None);
        plot(ui, "tip_speed", "Crack-tip speed", &format!("{vp}m/s"), [width, height], speed, cursor, bound);
    });
}

/// The area unit for a largest area of `max_abs` (m^2): km² from a square
/// kilometre, m² from 0.01 m², else mm² (a crack's usual unit):
/// `(scale, unit)`, the scale from m^2.
fn area_unit(max_abs: f64) -> (f64, &'static str) {
    if max_abs >= 1e6 {
        (1e-6, "km²")
    } else if max_abs >= 1e-2 {
        (1.0, "m²")
    } else {
        (1e6, "mm²")
    }
}

/// A tick label: `value` with the decimals the tick step `step` needs to tell
/// neighbouring ticks apart (none for steps of 1 and more); from a million up,
/// and below a thousandth, in scientific notation with the mantissa digits
/// the step needs (`2.5e12`, not `2500000000000`).
pub fn tick_label(value: f64, step: f64) -> String {
    let step = step.abs();
    if value == 0.0 || !value.is_finite() || !(step > 0.0 && step.is_finite()) {
        return if value.is_finite() { "0".into() } else { value.to_string() };
    }
    // Decimals that write `x` exactly, to a millionth of it.
    let decimals_of = |x: f64| {
        (0..=12)
            .find(|&d| {
                let scaled = x * 10f64.powi(d);
                (scaled - scaled.round()).abs() <= 1e-6 * scaled
            })
            .unwrap_or(12) as usize
    };
    let magnitude = value.abs();
    if !(1e-3..1e6).contains(&magnitude) {
        let digits = decimals_of(step / 10f64.powf(magnitude.log10().floor()));
        return format!("{value:.digits$e}");
    }
    let decimals = decimals_of(step);
    format!("{value:.decimals$}")
}

/// Grid steps in a 1-2-5 sequence, the labelled one at least `spacings`
/// minimal grid spacings (egui_plot's 8 points each) apart: 2.5 (20 points)
/// leaves room for a label's height, 6 (48 points) for its width.
/// egui_plot's default steps go by powers of ten: the plate's reactions (up
/// to 450 GN) over a plot 120 points tall had lines every 100 GN, 12 points
/// apart, too close to label, and the next level, 1000 GN, left only 0 in view.
pub(super) fn one_two_five(input: egui_plot::GridInput, spacings: f64) -> [f64; 3] {
    let least = spacings * input.base_step_size.abs();
    if !(least > 0.0 && least.is_finite()) {
        return [1.0, 10.0, 100.0];
    }
    let mag = 10f64.powf(least.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * mag).find(|s| *s >= least).unwrap_or(10.0 * mag);
    [step / 5.0, step, step * 5.0]
}

/// An axis labelled `label`, its ticks by [`tick_label`], shown from
/// `spacing` points apart (fully from 1.5 times that).
pub(super) fn axis<'a>(hints: AxisHints<'a>, label: &str, spacing: f32) -> AxisHints<'a> {
    hints.label(label).formatter(|m, _| tick_label(m.value, m.step_size)).label_spacing(spacing..=1.5 * spacing)
}

/// A named line of `[time in ms, value]` points; `true` for a parent's (faded).
type PlotLine = (String, Vec<[f64; 2]>, bool);

/// One titled plot of named lines against time in ms, `size` points, its y
/// axis in `unit`, with a vertical cursor at `cursor` (ms) and a dashed
/// horizontal bound at `bound`. Hovering reads off the nearest point.
#[allow(clippy::too_many_arguments)]
fn plot(
    ui: &mut egui::Ui,
    id: &str,
    title: &str,
    unit: &str,
    size: [f32; 2],
    lines: Vec<PlotLine>,
    cursor: Option<f64>,
    bound: Option<f64>,
) {
    ui.vertical(|ui| {
        ui.set_width(size[0]);
        // The title, then each series' name in its colour (a legend that
        // covers no curve); a branch's parent is the grey one.
        ui.horizontal_wrapped(|ui| {
            ui.label(format!("{title} ({unit})"));
            if lines.len() > 1 {
                for (k, (name, _, _)) in lines.iter().filter(|l| !l.2).enumerate() {
                    ui.label(RichText::new(format!("— {name}")).color(SERIES[k % SERIES.len()]).small());
                }
                if lines.iter().any(|l| l.2) {
                    ui.label(RichText::new("— parent").color(PARENT).small());
                }
            }
        });
        let plot = Plot::new(id)
            .height(size[1])
            .custom_x_axes(vec![axis(AxisHints::new_x(), "time (ms)", 40.0)])
            .custom_y_axes(vec![axis(AxisHints::new_y(), unit, 14.0).min_thickness(44.0)])
            .x_grid_spacer(egui_plot::uniform_grid_spacer(|g| one_two_five(g, 6.0)))
            .y_grid_spacer(egui_plot::uniform_grid_spacer(|g| one_two_five(g, 2.5)))
            .label_formatter(|hover| {
                let (name, p) = match hover {
                    egui_plot::HoverPosition::NearDataPoint { plot_name, position, .. } => (*plot_name, *position),
                    egui_plot::HoverPosition::Elsewhere { position } => ("", *position),
                };
                let head = if name.is_empty() { String::new() } else { format!("{name}\n") };
                Some(format!("{head}{} {unit}\nt = {:.3} ms", three_digits(p.y), p.x))
            })
            .include_y(0.0)
            .allow_scroll(false);
        plot.show(ui, |p| {
            let mut named = 0;
            for (name, points, faded) in lines {
                let line = Line::new(name, points);
                p.line(if faded {
                    line.color(PARENT).width(1.0)
                } else {
                    named += 1;
                    line.color(SERIES[(named - 1) % SERIES.len()]).width(1.5)
                });
            }
            if let Some(y) = bound {
                p.hline(
                    egui_plot::HLine::new("", y)
                        .color(Color32::from_rgb(200, 60, 60))
                        .style(egui_plot::LineStyle::dashed_loose()),
                );
            }
            if let Some(x) = cursor {
                p.vline(egui_plot::VLine::new("", x).color(Color32::from_rgb(230, 160, 40)).width(1.5));
            }
        });
    });
}

#[cfg(test)]
mod tests {
    #[test]
    fn grid_steps_go_one_two_five_and_leave_room_for_labels() {
        let steps = |base: f64, spacings: f64| {
            super::one_two_five(egui_plot::GridInput { bounds: (-500.0, 500.0), base_step_size: base }, spacings)
        };
        // About 1000 units over 130 points, 8-point minimal spacing: labels every 200.
        assert_eq!(steps(60.0, 3.0), [40.0, 200.0, 1000.0]);
        assert_eq!(steps(0.3, 3.0), [0.2, 1.0, 5.0]);
        assert_eq!(steps(2.5, 3.0), [2.0, 10.0, 50.0]);
        // 40 ms over 200 points along x, labels 48 points apart: every 10 ms.
        assert_eq!(steps(40.0 / 200.0 * 8.0, 6.0), [2.0, 10.0, 50.0]);
    }

    #[test]
    fn tick_labels_tell_neighbouring_ticks_apart_from_a_thousandth_to_a_trillion() {
        use super::tick_label;
        for exponent in -3..=12 {
            for mantissa in [1.0, 2.0, 2.5, 5.0, 7.5] {
                let value = mantissa * 10f64.powi(exponent);
                for step in [value / 5.0, value / 2.0, value] {
                    let (a, b) = (tick_label(value, step), tick_label(value + step, step));
                    let back: f64 = a.parse().unwrap_or_else(|_| panic!("{a:?} is a number"));
                    // Exact to a tenth of a step, short, and neighbours differ.
                    assert!((back - value).abs() <= 0.1 * step, "{value} step {step}: {a}");
                    assert!(a.len() <= 8, "{value} step {step}: {a} is too long");
                    assert_ne!(a, b, "{value} and the next tick, {step} on");
                }
            }
        }
        assert_eq!(tick_label(0.0, 0.2), "0");
        assert_eq!(tick_label(-400.0, 200.0), "-400");
        assert_eq!(tick_label(0.4, 0.2), "0.4");
        assert_eq!(tick_label(0.05, 0.05), "0.05");
        assert_eq!(tick_label(2.5e12, 5e11), "2.5e12");
        assert_eq!(tick_label(4e-4, 2e-4), "4e-4");
    }

    #[test]
    fn areas_take_square_kilometres_metres_or_millimetres() {
        assert_eq!(super::area_unit(1e-4), (1e6, "mm²"));
        assert_eq!(super::area_unit(0.02), (1.0, "m²"));
        assert_eq!(super::area_unit(99.2), (1.0, "m²"));
        assert_eq!(super::area_unit(3e6), (1e-6, "km²"));
        assert_eq!(super::area_unit(0.0), (1e6, "mm²"));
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
