//! The probe window over the 3D view: what the clicked element or particle
//! reads now, Pin and Clear, and the pinned probes' records plotted.

use super::probe::{RECORDED, display};
use super::{Explorer, plots};
use egui::RichText;
use egui_plot::{Line, Plot};
use solver::{Field, Frame};

impl Explorer {
    /// Shows the probe window while a probe is selected or pinned.
    pub(super) fn probe_window(&mut self, ctx: &egui::Context, frame: &Frame) {
        let probes = &mut self.probes;
        if probes.selected.is_none() && probes.pinned.is_empty() {
            return;
        }
        let units = frame.topology.units;
        let length = units.table().length.symbol;
        let ms = units.table().time.si * 1e3;
        let mut open = true;
        let at = self.view.rect().left_top() + egui::vec2(12.0, 12.0);
        egui::Window::new("Probe").open(&mut open).default_pos(at).default_width(250.0).resizable(false).show(
            ctx,
            |ui| {
                if let Some(t) = probes.selected {
                    match t.read(frame) {
                        Some(r) => {
                            ui.strong(&r.what);
                            let x = r.position(1.0).map(|c| super::format::significant(c as f64, 4));
                            ui.label(format!("at ({}, {}, {}) {length}", x[0], x[1], x[2]));
                            ui.label(RichText::new(format!("t = {:.3} ms", frame.time * ms)).weak());
                            egui::Grid::new("probe values").num_columns(2).striped(true).show(ui, |ui| {
                                for f in Field::ALL {
                                    ui.label(f.label());
                                    ui.label(display(f, r.value(f), units));
                                    ui.end_row();
                                }
                            });
                        }
                        None => {
                            ui.label(format!("{} is not in this frame", t.name(frame)));
                        }
                    }
                    ui.horizontal(|ui| {
                        let pinned = probes.pinned.iter().any(|p| p.target == t);
                        if ui
                            .add_enabled(!pinned, egui::Button::new(if pinned { "Pinned" } else { "Pin" }))
                            .on_hover_text("Record its plastic strain, von Mises stress and damage from now on")
                            .clicked()
                        {
                            probes.pin(frame);
                        }
                        if ui.button("Clear").on_hover_text("Esc").clicked() {
                            probes.selected = None;
                        }
                    });
                } else {
                    ui.label(RichText::new("Click the body to probe it.").weak());
                }
                if probes.pinned.is_empty() {
                    return;
                }
                ui.separator();
                let mut remove = None;
                for (k, p) in probes.pinned.iter().enumerate() {
                    ui.horizontal(|ui| {
                        let colour = super::plots::SERIES[k % super::plots::SERIES.len()];
                        ui.label(RichText::new(format!("— {}", p.name)).color(colour));
                        if ui.small_button("x").on_hover_text("Unpin").clicked() {
                            remove = Some(k);
                        }
                    });
                }
                if let Some(k) = remove {
                    probes.pinned.remove(k);
                }
                ui.horizontal(|ui| {
                    for (k, f) in RECORDED.iter().enumerate() {
                        ui.selectable_value(&mut probes.plotted, k, f.label());
                    }
                });
                let field = RECORDED[probes.plotted.min(RECORDED.len() - 1)];
                let (unit, scale) = super::params::field_display(field, units);
                let unit = if unit.is_empty() { "-" } else { unit };
                Plot::new("probe plot")
                    .height(120.0)
                    .width(240.0)
                    .custom_x_axes(vec![plots::axis(egui_plot::AxisHints::new_x(), "time (ms)", 40.0)])
                    .custom_y_axes(vec![plots::axis(egui_plot::AxisHints::new_y(), unit, 14.0).min_thickness(44.0)])
                    .x_grid_spacer(egui_plot::uniform_grid_spacer(|g| plots::one_two_five(g, 6.0)))
                    .y_grid_spacer(egui_plot::uniform_grid_spacer(|g| plots::one_two_five(g, 2.5)))
                    .include_y(0.0)
                    .allow_scroll(false)
                    .show(ui, |plot| {
                        for (k, p) in probes.pinned.iter().enumerate() {
                            let column = 1 + probes.plotted.min(RECORDED.len() - 1);
                            let points: Vec<[f64; 2]> =
                                p.samples.iter().map(|r| [r[0] * ms, r[column] * scale]).collect();
                            plot.line(
                                Line::new(p.name.clone(), points)
                                    .color(super::plots::SERIES[k % super::plots::SERIES.len()])
                                    .width(1.5),
                            );
                        }
                    });
                ui.label(RichText::new("Export CSV writes them beside the history.").small().weak());
            },
        );
        if !open {
            probes.selected = None;
            probes.pinned.clear();
        }
    }
}
