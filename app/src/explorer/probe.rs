//! Probes: an element or a particle clicked in the 3D view, its id, position and
//! every field's value; pinned, its plastic strain, von Mises stress and damage
//! are recorded from then on, frame by frame, plotted and exported as CSV.
//!
//! An element that gets enriched keeps its probe: from then on the probe reads
//! its particles (each field's mean over them). A particle is followed by its
//! element and reference position, which never change.

use super::format::significant;
use super::params::field_display;
use crate::render::Part;
use solver::{Field, Frame};

/// What a probe reads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// An element (0-based).
    Element(u32),
    /// A particle: its element and its reference position (the scenario's unit).
    Particle {
        /// The element it enriches.
        element: u32,
        /// Its reference position.
        reference: [f32; 3],
    },
}

/// What a probe read from one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Reading {
    /// Its name and what it reads now: "element 12 (hexahedron)",
    /// "element 12 (its 64 particles)", "particle 5 of element 12".
    pub what: String,
    /// Its reference position (mean of its nodes or particles; the scenario's length unit).
    pub reference: [f32; 3],
    /// Its displacement (the same mean).
    pub displacement: [f32; 3],
    /// Every field's value, in [`Field::ALL`]'s order, in the scenario's units.
    pub values: [f32; 8],
}

impl Reading {
    /// Where it is drawn at displacement magnification `s`.
    pub fn position(&self, s: f32) -> [f32; 3] {
        [0, 1, 2].map(|k| self.reference[k] + s * self.displacement[k])
    }

    /// The value of `field`.
    pub fn value(&self, field: Field) -> f32 {
        self.values[Field::ALL.iter().position(|f| *f == field).unwrap_or(0)]
    }
}

/// The fields a pinned probe records.
pub const RECORDED: [Field; 3] = [Field::PlasticStrain, Field::VonMises, Field::Damage];

/// A pinned probe and its record.
#[derive(Clone, Debug, PartialEq)]
pub struct Pinned {
    /// What it reads.
    pub target: Target,
    /// Its name ("element 12", "particle 5 of element 12").
    pub name: String,
    /// `[time (s), plastic strain, von Mises, damage]` from each frame since it
    /// was pinned, in time order.
    pub samples: Vec<[f64; 4]>,
}

/// The explorer's probes: the one selected and the pinned ones.
#[derive(Clone, Debug, Default)]
pub struct Probes {
    /// The probe clicked last, if any.
    pub selected: Option<Target>,
    /// The pinned probes.
    pub pinned: Vec<Pinned>,
    /// Which recorded field the probe plot shows (an index into [`RECORDED`]).
    pub plotted: usize,
}

impl Target {
    /// The target of a picked part of `frame` (a crack face probes nothing).
    pub fn of(part: Part, frame: &Frame) -> Option<Target> {
        match part {
            Part::Element(e) => Some(Target::Element(e)),
            Part::Particle(i) => {
                let p = &frame.particles;
                let i = i as usize;
                Some(Target::Particle { element: *p.element.get(i)?, reference: *p.reference.get(i)? })
            }
            Part::Crack => None,
        }
    }

    /// Its short name ("element 12", "particle 5 of element 12"), the particle
    /// numbered as in `frame`.
    pub fn name(&self, frame: &Frame) -> String {
        match *self {
            Target::Element(e) => format!("element {e}"),
            Target::Particle { element, .. } => match self.particle_index(frame) {
                Some(i) => format!("particle {i} of element {element}"),
                None => format!("a particle of element {element}"),
            },
        }
    }

    fn particle_index(&self, frame: &Frame) -> Option<usize> {
        let Target::Particle { element, reference } = *self else { return None };
        let p = &frame.particles;
        (0..p.reference.len()).find(|&i| p.element[i] == element && p.reference[i] == reference)
    }

    /// What it reads in `frame`; `None` where it is not (an element past the
    /// mesh, a particle the frame has not got: another run or an earlier time).
    pub fn read(&self, frame: &Frame) -> Option<Reading> {
        let topo = &frame.topology;
        let p = &frame.particles;
        // The mean reference position and displacement of `points` (reference, displacement) pairs.
        let mean = |points: &mut dyn Iterator<Item = ([f32; 3], [f32; 3])>| {
            let (mut x, mut u, mut n) = ([0.0f32; 3], [0.0f32; 3], 0.0f32);
            for (a, b) in points {
                (0..3).for_each(|k| (x[k], u[k]) = (x[k] + a[k], u[k] + b[k]));
                n += 1.0;
            }
            (x.map(|c| c / n), u.map(|c| c / n))
        };
        match *self {
            Target::Particle { element, .. } => {
                let i = self.particle_index(frame)?;
                let values = Field::ALL.map(|f| frame.particle_value(f, i));
                let (reference, displacement) = (p.reference[i], p.displacement[i]);
                Some(Reading { what: format!("particle {i} of element {element}"), reference, displacement, values })
            }
            Target::Element(e) => {
                let e = e as usize;
                let conn = topo.elements.get(e)?;
                let kind = frame.element_value(Field::Kind, e);
                let own: Vec<usize> = (0..p.reference.len()).filter(|&i| p.element[i] as usize == e).collect();
                if frame.enriched[e] && !own.is_empty() {
                    // Its particles' means.
                    let n = own.len() as f32;
                    let values = Field::ALL.map(|f| match f {
                        Field::Kind => kind,
                        f => own.iter().map(|&i| frame.particle_value(f, i)).sum::<f32>() / n,
                    });
                    let (reference, displacement) = mean(&mut own.iter().map(|&i| (p.reference[i], p.displacement[i])));
                    let what =
                        format!("element {e} ({}, its {} particles)", solver::field::kind::name(kind), own.len());
                    return Some(Reading { what, reference, displacement, values });
                }
                let (reference, displacement) =
                    mean(&mut conn.iter().map(|&n| (topo.nodes[n as usize], frame.displacement[n as usize])));
                // A nodal field: the mean over its corners.
                let values = Field::ALL.map(|f| {
                    let nodal: Option<f32> = conn.iter().map(|&n| frame.node_value(f, n as usize)).sum();
                    nodal.map_or_else(|| frame.element_value(f, e), |s| s / 8.0)
                });
                Some(Reading {
                    what: format!("element {e} ({})", solver::field::kind::name(kind)),
                    reference,
                    displacement,
                    values,
                })
            }
        }
    }
}

/// A field's value as the probe shows it: four significant digits in the
/// field's unit (stresses of an SI run in MPa), or the kind's name.
pub fn display(field: Field, value: f32, units: solver::units::UnitSystem) -> String {
    if field == Field::Kind {
        return solver::field::kind::name(value).to_string();
    }
    let (unit, scale) = field_display(field, units);
    let v = significant(value as f64 * scale, 4);
    if unit.is_empty() { v } else { format!("{v} {unit}") }
}

impl Probes {
    /// Selects what `part` of `frame` shows (a crack face: nothing).
    pub fn select(&mut self, part: Part, frame: &Frame) {
        self.selected = Target::of(part, frame);
    }

    /// Pins the selected probe (once).
    pub fn pin(&mut self, frame: &Frame) {
        if let Some(t) = self.selected
            && !self.pinned.iter().any(|p| p.target == t)
        {
            let mut pinned = Pinned { target: t, name: t.name(frame), samples: Vec::new() };
            record(&mut pinned, frame);
            self.pinned.push(pinned);
        }
    }

    /// Records `frame`, a new one of the run, in every pinned probe.
    pub fn record(&mut self, frame: &Frame) {
        for p in &mut self.pinned {
            record(p, frame);
        }
    }

    /// Esc: clears the selection; with none, the pinned probes too.
    pub fn clear(&mut self) {
        if self.selected.take().is_none() {
            self.pinned.clear();
        }
    }

    /// A restart: the records start again (the pins stay while the mesh has their element).
    pub fn restart(&mut self, frame: &Frame) {
        self.pinned.retain(|p| p.target.read(frame).is_some() || matches!(p.target, Target::Particle { .. }));
        for p in &mut self.pinned {
            p.samples.clear();
        }
        if self.selected.is_some_and(|t| matches!(t, Target::Element(e) if e as usize >= frame.enriched.len())) {
            self.selected = None;
        }
    }

    /// A branch starts at simulated time `t` (s): records after it were the other branch's.
    pub fn branch_at(&mut self, t: f64) {
        for p in &mut self.pinned {
            p.samples.retain(|r| r[0] <= t);
        }
    }

    /// The rings the view draws: the selected probe's (white) and the pinned
    /// ones' (in their plot colours), at displacement magnification `s`.
    pub fn markers(&self, frame: &Frame, s: f32) -> Vec<([f32; 3], egui::Color32)> {
        let pinned = self.pinned.iter().enumerate().filter_map(|(k, p)| {
            Some((p.target.read(frame)?.position(s), super::plots::SERIES[k % super::plots::SERIES.len()]))
        });
        let selected = self.selected.and_then(|t| t.read(frame)).map(|r| (r.position(s), egui::Color32::WHITE));
        pinned.chain(selected).collect()
    }

    /// The pinned probes' records as CSV: a units comment, a header, then a
    /// line per probe and frame (full precision).
    pub fn to_csv(&self, units: solver::units::UnitSystem) -> String {
        let mut s = solver::io::units_comment(units);
        s.push_str("probe,time,plastic_strain,von_mises,damage\n");
        for p in &self.pinned {
            for r in &p.samples {
                s.push_str(&format!("\"{}\",{:e},{:e},{:e},{:e}\n", p.name, r[0], r[1], r[2], r[3]));
            }
        }
        s
    }
}

/// Appends `frame`'s reading to `p` (if it reads anything there and the frame is newer).
fn record(p: &mut Pinned, frame: &Frame) {
    if p.samples.last().is_some_and(|l| frame.time <= l[0]) {
        return;
    }
    if let Some(r) = p.target.read(frame) {
        let [a, b, c] = RECORDED.map(|f| r.value(f) as f64);
        p.samples.push([frame.time, a, b, c]);
    }
}

/// Where Export CSV writes the pinned probes beside the history file `path`:
/// `history.csv` -> `history_probes.csv`.
pub fn probes_path(path: &std::path::Path) -> std::path::PathBuf {
    let stem = path.file_stem().map_or_else(|| "history".into(), |s| s.to_string_lossy().into_owned());
    path.with_file_name(format!("{stem}_probes.csv"))
}
