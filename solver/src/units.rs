//! Consistent unit systems. The solver is unit-free: every number of a scenario
//! is in the scenario's system, and so is every result. A [`UnitSystem`] names
//! the system so that labels, defaults and plausibility checks can follow it.
//!
//! Each system is a table of base units (length, time, mass) and the derived
//! ones a user reads (force, stress, energy, velocity, density), each with its
//! symbol and its size in SI units.

use serde::{Deserialize, Serialize};

/// One unit: its symbol and its size in SI units (`1 symbol = si` SI units).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Unit {
    /// The symbol labels show ("mm", "MPa").
    pub symbol: &'static str,
    /// The unit's size in SI units (0.001 for mm).
    pub si: f64,
}

/// The units of one system, base and derived.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct UnitTable {
    /// Length.
    pub length: Unit,
    /// Time.
    pub time: Unit,
    /// Mass.
    pub mass: Unit,
    /// Force: mass x length / time^2.
    pub force: Unit,
    /// Stress and moduli: force / length^2.
    pub stress: Unit,
    /// Energy and work: force x length.
    pub energy: Unit,
    /// Velocity: length / time.
    pub velocity: Unit,
    /// Density: mass / length^3.
    pub density: Unit,
    /// Area (crack area): length^2.
    pub area: Unit,
}

const fn u(symbol: &'static str, si: f64) -> Unit {
    Unit { symbol, si }
}

/// A consistent unit system: the value of a scenario's `units`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum UnitSystem {
    /// m, kg, s, N, Pa, J.
    #[default]
    Si,
    /// mm, tonne, s, N, MPa, mJ (Abaqus and CalculiX decks, LS-DYNA's "mm-t-s").
    MmTS,
    /// mm, ms, kg, kN, GPa, J (LS-DYNA's common crash set).
    MmMsKg,
    /// mm, ms, g, N, MPa, mJ.
    MmMsG,
}

impl UnitSystem {
    /// Every system, in the order messages list them.
    pub const ALL: [UnitSystem; 4] = [UnitSystem::Si, UnitSystem::MmTS, UnitSystem::MmMsKg, UnitSystem::MmMsG];

    /// The name a scenario writes.
    pub fn name(self) -> &'static str {
        match self {
            UnitSystem::Si => "SI",
            UnitSystem::MmTS => "mm-t-s",
            UnitSystem::MmMsKg => "mm-ms-kg",
            UnitSystem::MmMsG => "mm-ms-g",
        }
    }

    /// The system's units.
    pub fn table(self) -> UnitTable {
        match self {
            UnitSystem::Si => UnitTable {
                length: u("m", 1.0),
                time: u("s", 1.0),
                mass: u("kg", 1.0),
                force: u("N", 1.0),
                stress: u("Pa", 1.0),
                energy: u("J", 1.0),
                velocity: u("m/s", 1.0),
                density: u("kg/m^3", 1.0),
                area: u("m^2", 1.0),
            },
            UnitSystem::MmTS => UnitTable {
                length: u("mm", 1e-3),
                time: u("s", 1.0),
                mass: u("t", 1e3),
                force: u("N", 1.0),
                stress: u("MPa", 1e6),
                energy: u("mJ", 1e-3),
                velocity: u("mm/s", 1e-3),
                density: u("t/mm^3", 1e12),
                area: u("mm^2", 1e-6),
            },
            UnitSystem::MmMsKg => UnitTable {
                length: u("mm", 1e-3),
                time: u("ms", 1e-3),
                mass: u("kg", 1.0),
                force: u("kN", 1e3),
                stress: u("GPa", 1e9),
                energy: u("J", 1.0),
                velocity: u("mm/ms", 1.0),
                density: u("kg/mm^3", 1e9),
                area: u("mm^2", 1e-6),
            },
            UnitSystem::MmMsG => UnitTable {
                length: u("mm", 1e-3),
                time: u("ms", 1e-3),
                mass: u("g", 1e-3),
                force: u("N", 1.0),
                stress: u("MPa", 1e6),
                energy: u("mJ", 1e-3),
                velocity: u("mm/ms", 1.0),
                density: u("g/mm^3", 1e6),
                area: u("mm^2", 1e-6),
            },
        }
    }

    /// The system and its units in one line, for headers and recordings:
    /// "mm-t-s (length mm, time s, mass t, force N, stress MPa, energy mJ, velocity mm/s, density t/mm^3)".
    pub fn describe(self) -> String {
        let t = self.table();
        format!(
            "{} (length {}, time {}, mass {}, force {}, stress {}, energy {}, velocity {}, density {})",
            self.name(),
            t.length.symbol,
            t.time.symbol,
            t.mass.symbol,
            t.force.symbol,
            t.stress.symbol,
            t.energy.symbol,
            t.velocity.symbol,
            t.density.symbol
        )
    }

    /// Reads a scenario's `units`: a system's name (any case), or a free-text
    /// value of earlier versions that starts with one ("SI (m, kg, s, Pa)").
    pub fn parse(text: &str) -> Result<UnitSystem, String> {
        let t = text.trim();
        let word = t.split(|c: char| c.is_whitespace() || c == '(' || c == ',').next().unwrap_or("");
        for s in UnitSystem::ALL {
            if t.eq_ignore_ascii_case(s.name()) || word.eq_ignore_ascii_case(s.name()) {
                return Ok(s);
            }
        }
        Err(format!("units = {t:?}: not a unit system; write one of {}", Self::names()))
    }

    /// The names, quoted, for messages.
    pub fn names() -> String {
        Self::ALL.iter().map(|s| format!("\"{}\"", s.name())).collect::<Vec<_>>().join(", ")
    }

    /// A warning when a steel-like or aluminium-like material looks given in
    /// another system: Young's modulus or density off by the classic factor of
    /// 1e3 or 1e6 (or more) from what a metal has in this system. `None` when
    /// plausible. Materials far from metals (rubber, foam) are not judged.
    pub fn plausibility(self, youngs_modulus: f64, density: f64) -> Option<String> {
        let t = self.table();
        let e_si = youngs_modulus * t.stress.si;
        let rho_si = density * t.density.si;
        // Engineering solids: E from about 1 MPa (rubber) to 1.2 TPa (diamond),
        // density from about 10 kg/m^3 (foam) to 23 000 kg/m^3 (osmium).
        let e_ok = (1e6..=1.2e12).contains(&e_si);
        let rho_ok = (10.0..=2.3e4).contains(&rho_si);
        if e_ok && rho_ok {
            return None;
        }
        Some(format!(
            "units = \"{}\": material.youngs_modulus = {youngs_modulus:e} {} and material.density = {density:e} {} \
             are {:.3e} Pa and {:.3e} kg/m^3 in SI, outside what solids have; are they in another unit system?",
            self.name(),
            t.stress.symbol,
            t.density.symbol,
            e_si,
            rho_si
        ))
    }
}

impl Serialize for UnitSystem {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for UnitSystem {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        UnitSystem::parse(&text).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
    }

    #[test]
    fn derived_units_are_products_of_the_base_ones() {
        for s in UnitSystem::ALL {
            let t = s.table();
            let (l, tm, m) = (t.length.si, t.time.si, t.mass.si);
            assert!(close(t.force.si, m * l / (tm * tm)), "{}: force", s.name());
            assert!(close(t.stress.si, t.force.si / (l * l)), "{}: stress", s.name());
            assert!(close(t.energy.si, t.force.si * l), "{}: energy", s.name());
            assert!(close(t.velocity.si, l / tm), "{}: velocity", s.name());
            assert!(close(t.density.si, m / (l * l * l)), "{}: density", s.name());
            assert!(close(t.area.si, l * l), "{}: area", s.name());
        }
    }

    #[test]
    fn names_and_old_free_text_parse_and_others_are_refused_with_the_list() {
        assert_eq!(UnitSystem::parse("SI"), Ok(UnitSystem::Si));
        assert_eq!(UnitSystem::parse("SI (m, kg, s, Pa)"), Ok(UnitSystem::Si));
        assert_eq!(UnitSystem::parse("mm-t-s"), Ok(UnitSystem::MmTS));
        assert_eq!(UnitSystem::parse("MM-MS-KG"), Ok(UnitSystem::MmMsKg));
        assert_eq!(UnitSystem::parse("mm-ms-g (mm, ms, g)"), Ok(UnitSystem::MmMsG));
        let e = UnitSystem::parse("furlongs").expect_err("refused");
        assert!(e.contains("\"SI\", \"mm-t-s\", \"mm-ms-kg\", \"mm-ms-g\""), "{e}");
    }

    #[test]
    fn steel_is_plausible_in_its_own_units_and_flagged_in_the_wrong_ones() {
        assert_eq!(UnitSystem::Si.plausibility(190e9, 7850.0), None);
        assert_eq!(UnitSystem::MmTS.plausibility(190e3, 7.85e-9), None);
        assert_eq!(UnitSystem::MmMsKg.plausibility(190.0, 7.85e-6), None);
        assert_eq!(UnitSystem::MmMsG.plausibility(190e3, 7.85e-3), None);
        // Steel's SI numbers under mm-t-s: E 1e6 too large, density 1e12 too large.
        assert!(UnitSystem::MmTS.plausibility(190e9, 7850.0).is_some_and(|w| w.contains("another unit system")));
        // mm-t-s numbers under SI.
        assert!(UnitSystem::Si.plausibility(190e3, 7.85e-9).is_some());
    }
}
