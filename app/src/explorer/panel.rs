//! The side panel: scenario picker, run controls, parameters and view options.

use super::{Explorer, Resolution};
use crate::render::{Clip, Colormap, ColourRange, ParticleColour, ViewPreset};
use crate::session::{Command, Source, Thresholds};
use egui::{Color32, RichText, Slider, SliderClamping};

impl Explorer {
    pub(super) fn side_panel(&mut self, ui: &mut egui::Ui) {
        ui.add_space(4.0);
        self.scenario_picker(ui);
        ui.separator();
        self.run_controls(ui);
        if let Some(e) = self.status.as_ref().and_then(|s| s.error.clone()) {
            ui.label(RichText::new(e).color(Color32::from_rgb(220, 60, 60)));
        }
        if let Some(m) = self.status.as_ref().and_then(|s| s.message.clone()) {
            ui.label(m);
        }
        ui.separator();
        self.parameters(ui);
        ui.separator();
        self.view_options(ui);
    }

    fn scenario_picker(&mut self, ui: &mut egui::Ui) {
        ui.heading("Scenario");
        let current = self.status.as_ref().map_or_else(String::new, |s| s.name.clone());
        let mut chosen = None;
        egui::ComboBox::from_id_salt("scenario").width(260.0).selected_text(&current).show_ui(ui, |ui| {
            for (name, text) in solver::scenario::BUILTINS {
                let title = text.lines().find_map(|l| l.strip_prefix("name = ")).unwrap_or(name).trim_matches('"');
                if ui.selectable_label(self.source.origin == format!("built-in {name}"), title).clicked() {
                    chosen = Source::builtin(name);
                }
            }
        });
        if let Some(s) = chosen {
            self.open(s);
        }
        ui.label(RichText::new(&self.source.origin).small().weak());
        ui.horizontal(|ui| {
            let field = ui.add(
                egui::TextEdit::singleline(&mut self.path_input)
                    .hint_text("path to .toml, .inp or .k")
                    .desired_width(200.0),
            );
            let enter = field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
            if (ui.button("Load").clicked() || enter) && !self.path_input.trim().is_empty() {
                let path = std::path::PathBuf::from(self.path_input.trim());
                self.open_path(&path);
            }
        });
    }

    fn run_controls(&mut self, ui: &mut egui::Ui) {
        let running = self.status.as_ref().is_some_and(|s| s.running);
        let finished = self.status.as_ref().is_some_and(|s| s.finished);
        // Space runs and pauses, as in a player, unless a widget has the keyboard,
        // and `.` takes one step of a paused run, as the Step button does.
        let keys = !ui.ctx().egui_wants_keyboard_input();
        let space = keys && ui.input(|i| i.key_pressed(egui::Key::Space));
        let period = keys && ui.input(|i| i.key_pressed(egui::Key::Period));
        ui.horizontal(|ui| {
            // A pause also holds over a restart or an opened file: they start paused.
            if running {
                if ui.button("Pause").on_hover_text("Space").clicked() || space {
                    self.send(Command::Pause);
                    self.run_on_restart = false;
                }
            } else if ui.add_enabled(!finished, egui::Button::new("Run")).on_hover_text("Space").clicked()
                || (space && !finished)
            {
                self.send(Command::Run);
                self.run_on_restart = true;
            }
            let step = ui.add_enabled(!running && !finished, egui::Button::new("Step")).on_hover_text(".");
            if step.clicked() || (period && !running && !finished) {
                self.send(Command::Step);
                self.run_on_restart = false;
            }
            if ui.button("Restart").clicked() {
                // A running run runs again; a paused one (or one started
                // paused) stays paused; a finished one starts paused.
                self.run_on_restart = running || (!finished && self.run_on_restart);
                self.restart();
            }
        });
        ui.horizontal(|ui| {
            let before = (self.speed_limited, self.speed_ms_per_s);
            ui.checkbox(&mut self.speed_limited, "Limit speed");
            ui.add_enabled(
                self.speed_limited,
                Slider::new(&mut self.speed_ms_per_s, 0.01..=100.0).logarithmic(true).suffix(" ms/s"),
            );
            if before != (self.speed_limited, self.speed_ms_per_s) {
                let speed = self.speed_limited.then_some(self.speed_ms_per_s * 1e-3);
                self.send(Command::SetSpeed(speed));
            }
        });
    }

    fn parameters(&mut self, ui: &mut egui::Ui) {
        ui.heading("Parameters");
        let before = (self.params.adapt_threshold, self.params.crack_threshold, self.params.max_kink_deg);
        let p = &mut self.params;
        // A strain threshold: logarithmic from 1e-4 to `max`.
        let threshold = |ui: &mut egui::Ui, label: &str, value: &mut f64, max: f64| {
            ui.label(label);
            ui.add(Slider::new(value, 1e-4..=max).logarithmic(true).max_decimals(5).clamping(SliderClamping::Edits));
        };
        threshold(ui, "Adaptivity threshold (plastic strain)", &mut p.adapt_threshold, 0.05);
        threshold(ui, "Crack threshold (damage)", &mut p.crack_threshold, 0.1);
        ui.label("Crack kink limit (from principal stress)");
        ui.add(
            Slider::new(&mut p.max_kink_deg, 0.0..=90.0)
                .suffix(" deg")
                .max_decimals(1)
                .clamping(SliderClamping::Always),
        )
        .on_hover_text("0: cracks grow normal to the maximum principal stress; 90: along the damage, as in the paper");
        if before != (p.adapt_threshold, p.crack_threshold, p.max_kink_deg) {
            // The crack threshold may not fall below the adaptivity threshold.
            if p.crack_threshold < p.adapt_threshold {
                p.crack_threshold = p.adapt_threshold;
            }
            let (adapt, crack, kink_deg) = (p.adapt_threshold, p.crack_threshold, p.max_kink_deg);
            self.applied.adapt_threshold = adapt;
            self.applied.crack_threshold = crack;
            self.applied.max_kink_deg = kink_deg;
            self.send(Command::SetThresholds(Thresholds { adapt, crack, kink_deg }));
        }
        let p = &mut self.params;
        ui.label("Particles per axis (restart)");
        ui.add(Slider::new(&mut p.particles_per_axis, 2..=6).clamping(SliderClamping::Edits));
        // The unit system: a bare .inp or .k deck's numbers do not say theirs.
        ui.label("Units (restart)");
        let mut units = p.units;
        egui::ComboBox::from_id_salt("units").width(110.0).selected_text(units.name()).show_ui(ui, |ui| {
            for s in solver::units::UnitSystem::ALL {
                ui.selectable_value(&mut units, s, s.name());
            }
        });
        if units != p.units {
            p.set_units(units);
        }
        // Ranges are those of steel-like metals (50 to 1000 MPa, 0.1 to 50 m/s),
        // shown in the scenario's units.
        let units = p.units.table();
        let (stress_symbol, shown_per_unit) = super::params::stress_display(p.units);
        let per_pa = shown_per_unit / units.stress.si;
        ui.label("Yield stress (restart)");
        let mut shown = p.yield_stress * shown_per_unit;
        let slider = Slider::new(&mut shown, 50e6 * per_pa..=1000e6 * per_pa).suffix(format!(" {stress_symbol}"));
        if ui.add(slider.clamping(SliderClamping::Edits)).changed() {
            p.yield_stress = shown / shown_per_unit;
        }
        ui.label("Loading velocity (restart)");
        let per_mps = 1.0 / units.velocity.si;
        ui.add(
            Slider::new(&mut p.velocity, 0.1 * per_mps..=50.0 * per_mps)
                .logarithmic(true)
                .suffix(format!(" {}", units.velocity.symbol))
                .clamping(SliderClamping::Edits),
        );
        ui.label("Mesh resolution (restart)");
        match &mut p.resolution {
            Resolution::Factor(f) => {
                ui.add(Slider::new(f, 1..=3).prefix("x").clamping(SliderClamping::Edits));
            }
            Resolution::BarsK(k) => {
                ui.add(Slider::new(k, 2..=8).suffix(" elements across").clamping(SliderClamping::Edits));
            }
            Resolution::Fixed => {
                ui.label(RichText::new("fixed by the mesh file").weak());
            }
        }
        if self.params.needs_restart(&self.applied) {
            ui.horizontal(|ui| {
                ui.label(RichText::new("Changes need a restart.").color(Color32::from_rgb(230, 160, 40)));
                if ui.button("Restart now").clicked() {
                    self.run_on_restart |= self.status.as_ref().is_some_and(|s| s.running);
                    self.restart();
                }
            });
        }
    }

    fn view_options(&mut self, ui: &mut egui::Ui) {
        ui.heading("View");
        let o = &mut self.view.options;
        ui.horizontal(|ui| {
            ui.label("Magnification");
            ui.add(Slider::new(&mut o.magnification, 0.0..=50.0).logarithmic(true).suffix(" x"));
        });
        ui.horizontal(|ui| {
            ui.checkbox(&mut o.particles, "Particles");
            ui.checkbox(&mut o.cracks, "Cracks");
            ui.checkbox(&mut o.edges, "Edges");
        });
        ui.horizontal(|ui| {
            ui.label("Field");
            let before = o.field;
            egui::ComboBox::from_id_salt("field").selected_text(o.field.label()).show_ui(ui, |ui| {
                for f in solver::Field::ALL {
                    ui.selectable_value(&mut o.field, f, f.label());
                }
            });
            if o.field != before {
                // The field's own map (cool-warm for a signed one), and its own range.
                *o = o.with_field(o.field);
                o.range = ColourRange::Auto;
            }
        });
        ui.horizontal(|ui| {
            ui.label("Particles by");
            ui.selectable_value(&mut o.particle_colour, ParticleColour::Field, "field");
            ui.selectable_value(&mut o.particle_colour, ParticleColour::Group, "group");
        });
        ui.horizontal(|ui| {
            ui.label("Colormap");
            for c in Colormap::ALL {
                ui.selectable_value(&mut o.colormap, c, c.name());
            }
        });
        ui.horizontal(|ui| {
            let mut fixed = matches!(o.range, ColourRange::Fixed(..));
            ui.checkbox(&mut fixed, "Fixed range");
            // Turned on: start from what is shown now (a pass over the frame, once).
            let starting = fixed && o.range == ColourRange::Auto;
            let shown =
                if starting { self.frame.as_ref().map_or((0.0, 0.01), |f| o.colour_range(f)) } else { (0.0, 0.01) };
            match (fixed, &mut o.range) {
                (true, ColourRange::Fixed(lo, hi)) => {
                    let speed = (*hi - *lo).abs().max(1e-3) as f64 * 0.01;
                    ui.add(egui::DragValue::new(lo).speed(speed).range(f32::MIN..=*hi));
                    ui.add(egui::DragValue::new(hi).speed(speed).range(*lo..=f32::MAX));
                }
                (true, r) => *r = ColourRange::Fixed(shown.0, shown.1),
                (false, r) => *r = ColourRange::Auto,
            }
        });
        // The section plane: its axis, and where it cuts within the body.
        let bounds = self.frame.as_ref().map(|f| f.bounds());
        let length = self.frame.as_ref().map_or("m", |f| f.topology.units.table().length.symbol);
        ui.horizontal(|ui| {
            let mut on = o.clip.is_some();
            ui.checkbox(&mut on, "Section")
                .on_hover_text("Cut the body and look inside: the part beyond the plane goes");
            match (on, &mut o.clip, bounds) {
                (true, None, Some((lo, hi))) => {
                    // Start in the middle of z, across the thickness.
                    o.clip = Some(Clip { axis: 2, value: 0.5 * (lo[2] + hi[2]) });
                }
                (false, c, _) => *c = None,
                _ => {}
            }
            if let (Some(c), Some((lo, hi))) = (&mut o.clip, bounds) {
                for (k, name) in ["x", "y", "z"].iter().enumerate() {
                    if ui.selectable_label(c.axis == k, *name).clicked() && c.axis != k {
                        *c = Clip { axis: k, value: 0.5 * (lo[k] + hi[k]) };
                    }
                }
                let (a, b) = (lo[c.axis], hi[c.axis]);
                ui.add(Slider::new(&mut c.value, a..=b).max_decimals(4).suffix(format!(" {length}")));
            }
        });
        ui.horizontal(|ui| {
            for (preset, name) in ViewPreset::ALL {
                if ui.button(name).clicked()
                    && let Some(f) = self.frame.clone()
                {
                    self.view.reset(&f, preset);
                }
            }
            if ui.button("particles").on_hover_text("Zoom to the SPG particles").clicked()
                && let Some(f) = self.frame.clone()
            {
                self.view.focus_particles(&f);
            }
        });
        ui.label(
            RichText::new(
                "Drag: orbit · shift/right drag: pan · scroll: zoom · double-click: reset · click: probe · Esc: clear",
            )
            .small()
            .weak(),
        );
    }
}
