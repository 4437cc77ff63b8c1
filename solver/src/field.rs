//! The quantities a body is coloured by. One list for every view: the
//! explorer's 3D view, `spgcrack shot --field`, the VTK frames and the Rerun
//! recording. Values come from a [`crate::Frame`]: per element (its Gauss
//! points' mean, or its particles' once enriched), per particle, and per
//! boundary quad for the nodal fields (the mean of its corners).

use crate::math;
use crate::units::UnitSystem;

/// A field to colour by.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Field {
    /// Effective plastic strain (-).
    #[default]
    PlasticStrain,
    /// Von Mises equivalent stress (stress unit).
    VonMises,
    /// Pressure, `-tr(sigma)/3` (stress unit): positive in compression.
    Pressure,
    /// The largest principal stress (stress unit).
    MaxPrincipal,
    /// Non-local damage, the crack criterion's measure (-): the spline-weighted
    /// mean plastic strain about a particle (METHOD.md Eq. 32); for an element
    /// its plastic strain (Eq. 28, its particles' mean once enriched).
    Damage,
    /// Displacement magnitude (length unit).
    Displacement,
    /// Velocity magnitude (velocity unit).
    Velocity,
    /// Element kind: 0 hexahedron, 1 SPG patch, 2 cracked patch (-).
    Kind,
}

/// What a field's values are, for its unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// A pure number.
    Dimensionless,
    /// A stress.
    Stress,
    /// A length.
    Length,
    /// A velocity.
    Velocity,
}

impl Field {
    /// Every field, in the order the pickers list them.
    pub const ALL: [Field; 8] = [
        Field::PlasticStrain,
        Field::VonMises,
        Field::Pressure,
        Field::MaxPrincipal,
        Field::Damage,
        Field::Displacement,
        Field::Velocity,
        Field::Kind,
    ];

    /// The name on the command line and in file headers (`von_mises`).
    pub fn name(self) -> &'static str {
        match self {
            Field::PlasticStrain => "plastic_strain",
            Field::VonMises => "von_mises",
            Field::Pressure => "pressure",
            Field::MaxPrincipal => "max_principal",
            Field::Damage => "damage",
            Field::Displacement => "displacement",
            Field::Velocity => "velocity",
            Field::Kind => "kind",
        }
    }

    /// The name a person reads (`von Mises stress`).
    pub fn label(self) -> &'static str {
        match self {
            Field::PlasticStrain => "plastic strain",
            Field::VonMises => "von Mises stress",
            Field::Pressure => "pressure",
            Field::MaxPrincipal => "max principal stress",
            Field::Damage => "non-local damage",
            Field::Displacement => "displacement",
            Field::Velocity => "velocity",
            Field::Kind => "element kind",
        }
    }

    /// The field named `name` ([`Field::name`]); the error lists the names.
    pub fn from_name(name: &str) -> Result<Field, String> {
        Field::ALL.into_iter().find(|f| f.name() == name).ok_or_else(|| {
            let names: Vec<&str> = Field::ALL.iter().map(|f| f.name()).collect();
            format!("unknown field '{name}' (allowed: {})", names.join(", "))
        })
    }

    /// What its values are.
    pub fn quantity(self) -> Quantity {
        match self {
            Field::VonMises | Field::Pressure | Field::MaxPrincipal => Quantity::Stress,
            Field::Displacement => Quantity::Length,
            Field::Velocity => Quantity::Velocity,
            Field::PlasticStrain | Field::Damage | Field::Kind => Quantity::Dimensionless,
        }
    }

    /// Its unit's symbol in `units` (empty for a pure number).
    pub fn unit(self, units: UnitSystem) -> &'static str {
        let t = units.table();
        match self.quantity() {
            Quantity::Dimensionless => "",
            Quantity::Stress => t.stress.symbol,
            Quantity::Length => t.length.symbol,
            Quantity::Velocity => t.velocity.symbol,
        }
    }

    /// Whether it lives on the nodes (displacement, velocity), not on the
    /// elements and particles.
    pub fn nodal(self) -> bool {
        matches!(self, Field::Displacement | Field::Velocity)
    }

    /// Whether its sign matters, so that a colour scale centres on zero.
    pub fn diverging(self) -> bool {
        matches!(self, Field::Pressure | Field::MaxPrincipal)
    }

    /// Its value for a stress (Voigt `[xx, yy, zz, xy, yz, zx]`); `None` for a
    /// field that is not a function of the stress.
    pub fn of_stress(self, s: &[f64; 6]) -> Option<f64> {
        match self {
            Field::VonMises => Some(math::von_mises(s)),
            Field::Pressure => Some(-(s[0] + s[1] + s[2]) / 3.0),
            Field::MaxPrincipal => {
                let (values, _) = math::symmetric_eigen(&math::sym_to_mat(s));
                Some(values.into_iter().fold(f64::NEG_INFINITY, f64::max))
            }
            _ => None,
        }
    }
}

/// The kind codes of [`Field::Kind`].
pub mod kind {
    /// A plain hexahedron.
    pub const HEXAHEDRON: f32 = 0.0;
    /// An SPG patch (an enriched element).
    pub const PATCH: f32 = 1.0;
    /// A patch a crack cuts.
    pub const CRACKED: f32 = 2.0;
    /// The names of the codes, in code order.
    pub const NAMES: [&str; 3] = ["hexahedron", "SPG patch", "cracked patch"];

    /// The code of an element that is enriched or not, cracked or not.
    pub fn of(enriched: bool, cracked: bool) -> f32 {
        match (enriched, cracked) {
            (_, true) => CRACKED,
            (true, false) => PATCH,
            (false, false) => HEXAHEDRON,
        }
    }

    /// The name of code `code` (rounded; out-of-range codes clamp).
    pub fn name(code: f32) -> &'static str {
        NAMES[(code.round().max(0.0) as usize).min(2)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_a_wrong_one_lists_them_all() {
        for f in Field::ALL {
            assert_eq!(Field::from_name(f.name()), Ok(f));
        }
        let e = Field::from_name("stress").expect_err("not a field");
        for f in Field::ALL {
            assert!(e.contains(f.name()), "{e}");
        }
    }

    #[test]
    fn stress_measures_of_known_states() {
        // Uniaxial tension 100: von Mises 100, pressure -100/3, largest principal 100.
        let uni = [100.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let close = |a: Option<f64>, b: f64| (a.expect("a stress field") - b).abs() <= 1e-9 * b.abs().max(1.0);
        assert!(close(Field::VonMises.of_stress(&uni), 100.0));
        assert!(close(Field::Pressure.of_stress(&uni), -100.0 / 3.0));
        assert!(close(Field::MaxPrincipal.of_stress(&uni), 100.0));
        // Pure shear tau = 50 in xy: von Mises sqrt(3) tau, principal +-tau, no pressure.
        let shear = [0.0, 0.0, 0.0, 50.0, 0.0, 0.0];
        assert!(close(Field::VonMises.of_stress(&shear), 50.0 * 3f64.sqrt()));
        assert!(close(Field::Pressure.of_stress(&shear), 0.0));
        assert!(close(Field::MaxPrincipal.of_stress(&shear), 50.0));
        // Hydrostatic compression 30: pressure 30, no von Mises.
        let hydro = [-30.0, -30.0, -30.0, 0.0, 0.0, 0.0];
        assert!(close(Field::Pressure.of_stress(&hydro), 30.0));
        assert!(close(Field::VonMises.of_stress(&hydro), 0.0));
        assert_eq!(Field::Velocity.of_stress(&hydro), None);
    }

    #[test]
    fn units_follow_the_unit_system() {
        assert_eq!(Field::VonMises.unit(UnitSystem::Si), "Pa");
        assert_eq!(Field::VonMises.unit(UnitSystem::MmTS), "MPa");
        assert_eq!(Field::Velocity.unit(UnitSystem::Si), "m/s");
        assert_eq!(Field::PlasticStrain.unit(UnitSystem::Si), "");
    }
}
