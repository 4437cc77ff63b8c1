//! The parameters the side panel edits, read from a scenario and turned back
//! into `--set` overrides. Thresholds apply while running; the rest need a restart.

use solver::scenario::{BoundaryKind, MeshSpec, Scenario};

/// What the mesh-resolution slider means for the scenario's mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Resolution {
    /// A generated plate or block: every cell count (and the notch geometry) times this factor.
    Factor(usize),
    /// The jointed bars: elements across each bar (k).
    BarsK(usize),
    /// A mesh file: fixed.
    Fixed,
}

/// The editable parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    /// Enrichment threshold on average plastic strain (-).
    pub adapt_threshold: f64,
    /// Crack threshold on cone damage (-).
    pub crack_threshold: f64,
    /// Largest angle between a grown cut and the maximum principal stress (degrees, 0 to 90).
    pub max_kink_deg: f64,
    /// Particles per axis of an enriched element (2 to 6).
    pub particles_per_axis: usize,
    /// Initial yield stress, in the scenario's stress unit.
    pub yield_stress: f64,
    /// Loading speed, in the scenario's velocity unit: the magnitude of every
    /// non-zero prescribed velocity.
    pub velocity: f64,
    /// The scenario's unit system (what the panel labels its values in).
    pub units: solver::units::UnitSystem,
    /// Mesh resolution.
    pub resolution: Resolution,
}

/// How the panel shows a stress: MPa for SI (a yield stress in Pa has too many
/// digits), the system's own unit otherwise. `(symbol, displayed per scenario unit)`.
pub fn stress_display(units: solver::units::UnitSystem) -> (&'static str, f64) {
    let t = units.table();
    if t.stress.si == 1.0 { ("MPa", 1e-6) } else { (t.stress.symbol, 1.0) }
}

/// How the explorer shows `field`'s values: stresses as [`stress_display`]
/// says, the rest in the field's own unit. `(symbol, displayed per scenario unit)`.
pub fn field_display(field: solver::Field, units: solver::units::UnitSystem) -> (&'static str, f64) {
    match field.quantity() {
        solver::field::Quantity::Stress => stress_display(units),
        _ => (field.unit(units), 1.0),
    }
}

impl Params {
    /// The parameters of `sc` (resolution factor 1 for generated meshes).
    pub fn of(sc: &Scenario) -> Params {
        let velocity = sc
            .boundary
            .iter()
            .filter(|b| b.kind == BoundaryKind::Velocity)
            .map(|b| b.velocity.abs())
            .fold(0.0, f64::max);
        Params {
            adapt_threshold: sc.enrichment.adapt_threshold,
            crack_threshold: sc.crack.threshold,
            max_kink_deg: sc.crack.max_kink_deg,
            particles_per_axis: sc.enrichment.particles_per_axis,
            yield_stress: sc.material.yield_stress,
            velocity,
            units: sc.units,
            resolution: match &sc.mesh.spec {
                MeshSpec::Block(_) | MeshSpec::NotchedPlate(_) => Resolution::Factor(1),
                MeshSpec::JointedBars(b) => Resolution::BarsK(b.k),
                MeshSpec::File { .. } => Resolution::Fixed,
            },
        }
    }

    /// Whether going from `applied` to `self` needs a restart (anything but the
    /// thresholds and the kink limit).
    pub fn needs_restart(&self, applied: &Params) -> bool {
        self.particles_per_axis != applied.particles_per_axis
            || self.yield_stress != applied.yield_stress
            || self.velocity != applied.velocity
            || self.resolution != applied.resolution
            || self.units != applied.units
    }

    /// The overrides that turn `base` (the scenario as loaded) into these parameters.
    pub fn overrides(&self, base: &Scenario) -> Vec<String> {
        // Only what differs: a checkpoint's scenario reopened with an untouched
        // panel must give no override of what a resume may not change. In
        // another unit system the panel's stress and velocity are always new.
        let new_units = self.units != base.units;
        let mut o = Vec::new();
        let mut set = |differs: bool, o_: String| {
            if differs || new_units {
                o.push(o_);
            }
        };
        let (e, c) = (&base.enrichment, &base.crack);
        set(
            self.adapt_threshold != e.adapt_threshold,
            format!("enrichment.adapt_threshold={:e}", self.adapt_threshold),
        );
        set(self.crack_threshold != c.threshold, format!("crack.threshold={:e}", self.crack_threshold));
        set(self.max_kink_deg != c.max_kink_deg, format!("crack.max_kink_deg={:e}", self.max_kink_deg));
        set(
            self.particles_per_axis != e.particles_per_axis,
            format!("enrichment.particles_per_axis={}", self.particles_per_axis),
        );
        set(self.yield_stress != base.material.yield_stress, format!("material.yield_stress={:e}", self.yield_stress));
        for (i, b) in base.boundary.iter().enumerate() {
            if b.kind == BoundaryKind::Velocity && b.velocity != 0.0 {
                set(
                    self.velocity != b.velocity.abs(),
                    format!("boundary.{i}.velocity={:e}", b.velocity.signum() * self.velocity),
                );
            }
        }
        if self.units != base.units {
            o.extend(unit_overrides(base, self.units));
        }
        let list = |v: &[usize]| format!("[{}]", v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", "));
        match (&base.mesh.spec, self.resolution) {
            (MeshSpec::Block(m), Resolution::Factor(f)) if f != 1 => {
                o.push(format!("mesh.cells={}", list(&m.cells.map(|c| c * f))));
            }
            (MeshSpec::NotchedPlate(m), Resolution::Factor(f)) if f != 1 => {
                // Through the thickness the cell count stays: the notches are planar.
                o.push(format!("mesh.cells={}", list(&[m.cells[0] * f, m.cells[1] * f, m.cells[2]])));
                o.push(format!("mesh.notch_depth_cells={}", m.notch_depth_cells * f));
                o.push(format!("mesh.left_notch_row={}", m.left_notch_row * f));
                o.push(format!("mesh.right_notch_row={}", m.right_notch_row * f));
            }
            (MeshSpec::JointedBars(_), Resolution::BarsK(k)) => o.push(format!("mesh.k={k}")),
            _ => {}
        }
        o
    }
}

/// The overrides that put `base` into the unit system `to` (the same physics;
/// a mesh file's coordinates are read in `to`): `Scenario::in_units` as `--set`s.
/// The panel's own values (yield stress, velocity) come from the panel.
fn unit_overrides(base: &Scenario, to: solver::units::UnitSystem) -> Vec<String> {
    let c = base.in_units(to);
    let mut o = vec![
        format!("units=\"{}\"", to.name()),
        format!("material.youngs_modulus={:e}", c.material.youngs_modulus),
        format!("material.hardening_modulus={:e}", c.material.hardening_modulus),
        format!("material.density={:e}", c.material.density),
        format!("time.end_time={:e}", c.time.end_time),
        format!("output.interval={:e}", c.output.interval),
    ];
    for (i, b) in c.boundary.iter().enumerate() {
        o.push(format!("boundary.{i}.ramp_time={:e}", b.ramp_time));
    }
    if let Some(v) = c.crack.max_speed {
        o.push(format!("crack.max_speed={v:e}"));
    }
    let xs = |v: [f64; 3]| format!("[{:e}, {:e}, {:e}]", v[0], v[1], v[2]);
    match &c.mesh.spec {
        MeshSpec::Block(m) => o.extend([format!("mesh.size={}", xs(m.size)), format!("mesh.origin={}", xs(m.origin))]),
        MeshSpec::NotchedPlate(m) => o.extend([
            format!("mesh.width={:e}", m.width),
            format!("mesh.height={:e}", m.height),
            format!("mesh.thickness={:e}", m.thickness),
        ]),
        MeshSpec::JointedBars(m) => o.extend([
            format!("mesh.top_length={:e}", m.top_length),
            format!("mesh.bottom_length={:e}", m.bottom_length),
            format!("mesh.section={:e}", m.section),
            format!("mesh.overlap={:e}", m.overlap),
        ]),
        MeshSpec::File { .. } => {}
    }
    o
}

impl Params {
    /// Switches the panel to the unit system `to`, converting its yield stress
    /// and velocity so that they mean the same.
    pub fn set_units(&mut self, to: solver::units::UnitSystem) {
        let (a, b) = (self.units.table(), to.table());
        self.yield_stress *= a.stress.si / b.stress.si;
        self.velocity *= a.velocity.si / b.velocity.si;
        self.units = to;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plate() -> solver::scenario::LoadedScenario {
        solver::scenario::load("notched_plate", &[]).expect("built-in")
    }

    #[test]
    fn the_overrides_of_unchanged_parameters_give_back_the_scenario() {
        for name in ["notched_plate", "jointed_bars", "tension_bar"] {
            let l = solver::scenario::load(name, &[]).expect("built-in");
            let p = Params::of(&l.scenario);
            let again = solver::scenario::from_text(&l.text, l.origin.clone(), None, &p.overrides(&l.scenario))
                .expect("valid overrides");
            assert_eq!(again.scenario, l.scenario, "{name}");
        }
    }

    #[test]
    fn only_changed_parameters_become_overrides() {
        // A reopened checkpoint's untouched panel asks for nothing a resume refuses.
        let l = plate();
        let mut p = Params::of(&l.scenario);
        assert!(p.overrides(&l.scenario).is_empty(), "{:?}", p.overrides(&l.scenario));
        p.max_kink_deg = 90.0;
        assert_eq!(p.overrides(&l.scenario), ["crack.max_kink_deg=9e1"]);
        crate::session::check_resume_overrides(&p.overrides(&l.scenario)).expect("a threshold may change on resume");
        p.particles_per_axis = 3;
        assert!(crate::session::check_resume_overrides(&p.overrides(&l.scenario)).is_err());
    }

    #[test]
    fn switching_units_in_the_panel_gives_the_same_physics() {
        let l = plate();
        let mut p = Params::of(&l.scenario);
        p.set_units(solver::units::UnitSystem::MmTS);
        assert!(p.needs_restart(&Params::of(&l.scenario)));
        let s = solver::scenario::from_text(&l.text, l.origin.clone(), None, &p.overrides(&l.scenario))
            .expect("valid")
            .scenario;
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs());
        assert_eq!(s.units, solver::units::UnitSystem::MmTS);
        assert!(close(s.material.yield_stress, 250.0) && close(s.material.youngs_modulus, 190e3));
        assert!(close(s.material.density, 7.85e-9));
        assert!(close(s.boundary[1].velocity, 5000.0) && close(s.time.end_time, 0.07));
        match s.mesh.spec {
            MeshSpec::NotchedPlate(m) => assert!(close(m.width, 135e3) && close(m.thickness, 15e3)),
            other => panic!("{other:?}"),
        }
        // Back to SI: the scenario as loaded.
        p.set_units(solver::units::UnitSystem::Si);
        let back = solver::scenario::from_text(&l.text, l.origin.clone(), None, &p.overrides(&l.scenario))
            .expect("valid")
            .scenario;
        assert!(close(back.material.yield_stress, 250e6) && back.units == solver::units::UnitSystem::Si);
    }

    #[test]
    fn a_doubled_plate_keeps_its_notches_where_they_were() {
        let l = plate();
        let mut p = Params::of(&l.scenario);
        p.resolution = Resolution::Factor(2);
        p.velocity = 2.0;
        let s = solver::scenario::from_text(&l.text, l.origin.clone(), None, &p.overrides(&l.scenario))
            .expect("valid")
            .scenario;
        let MeshSpec::NotchedPlate(m) = &s.mesh.spec else { panic!("still a plate") };
        let MeshSpec::NotchedPlate(m0) = &l.scenario.mesh.spec else { panic!("a plate") };
        assert_eq!(m.cells, [46, 68, 2]);
        let y = |row: usize, m: &solver::mesh::PlateParams| row as f64 * m.height / m.cells[1] as f64;
        assert_eq!(y(m.left_notch_row, m), y(m0.left_notch_row, m0));
        assert_eq!(y(m.right_notch_row, m), y(m0.right_notch_row, m0));
        assert_eq!(m.notch_depth_cells as f64 / m.cells[0] as f64, m0.notch_depth_cells as f64 / m0.cells[0] as f64);
        let v: Vec<f64> = s.boundary.iter().map(|b| b.velocity).collect();
        assert_eq!(v, vec![-2.0, 2.0]);
        assert!(p.needs_restart(&Params::of(&l.scenario)));
    }

    #[test]
    fn only_thresholds_change_without_a_restart() {
        let l = plate();
        let a = Params::of(&l.scenario);
        let mut b = a.clone();
        b.adapt_threshold *= 0.5;
        b.crack_threshold *= 2.0;
        b.max_kink_deg = 5.0;
        assert!(!b.needs_restart(&a));
        b.particles_per_axis = 3;
        assert!(b.needs_restart(&a));
    }
}
