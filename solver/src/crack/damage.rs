//! The damage measures the crack decisions read (METHOD.md section 5), as
//! functions of a patch's particles: the damage centre (Eq. 31), the non-local
//! damage with its stress and deformation gradient (Eq. 32), the mean damage in
//! a front segment's search cone (Eq. 35), and the order of near-equal damages.

use super::front::FrontSegment;
use crate::math::{self, Vec3};
use crate::spg::patch::Patch;

/// Cubic B-spline weight of `q = r / radius` (0 beyond 1).
fn spline(q: f64) -> f64 {
    if q <= 0.5 {
        2.0 / 3.0 - 4.0 * q * q + 4.0 * q * q * q
    } else if q < 1.0 {
        4.0 / 3.0 * (1.0 - q).powi(3)
    } else {
        0.0
    }
}

/// Damage centre of a patch (Eq. 31, reference coordinates, m): particle
/// positions weighted by `exp(D / tau)` (shifted by the largest D for range).
pub(crate) fn damage_centre(patch: &Patch, tau: f64) -> Vec3 {
    let top = (0..patch.particle_count()).map(|p| patch.particle_plastic_strain(p)).fold(0.0, f64::max);
    let (mut sum, mut w) = ([0.0; 3], 0.0);
    for p in 0..patch.particle_count() {
        let k = math::exp((patch.particle_plastic_strain(p) - top) / tau);
        sum = math::add(sum, math::scale(patch.particle_x0(p), k));
        w += k;
    }
    math::scale(sum, 1.0 / w)
}

/// Spline-weighted particle averages about a point (Eq. 32).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct NonLocal {
    /// Non-local damage: mean effective plastic strain (-).
    pub damage: f64,
    /// Mean Cauchy stress (Voigt).
    pub stress: [f64; 6],
    /// Mean deformation gradient (-).
    pub f: math::Mat3,
}

/// [`NonLocal`] averages at `x` (reference, m) over a patch's particles within
/// `radius` (m), weighted by the cubic spline times the particle's cell volume.
/// Zero damage and stress, and the identity, where no particle is in reach.
pub(crate) fn nonlocal(patch: &Patch, radius: f64, x: Vec3) -> NonLocal {
    let (mut d, mut s, mut f, mut w) = (0.0, [0.0; 6], [[0.0; 3]; 3], 0.0);
    for p in 0..patch.particle_count() {
        let k = spline(math::norm(math::sub(patch.particle_x0(p), x)) / radius) * patch.cell_volume(p);
        if k == 0.0 {
            continue;
        }
        w += k;
        d += k * patch.particle_plastic_strain(p);
        let stress = patch.particle_stress(p);
        for c in 0..6 {
            s[c] += k * stress[c];
        }
        if let Some(h) = patch.displacement_gradient(p) {
            for i in 0..3 {
                for j in 0..3 {
                    f[i][j] += k * h[i][j];
                }
            }
        }
    }
    if w == 0.0 {
        return NonLocal { damage: 0.0, stress: [0.0; 6], f: math::IDENTITY };
    }
    let mut fm = math::IDENTITY;
    for i in 0..3 {
        for j in 0..3 {
            fm[i][j] += f[i][j] / w;
        }
    }
    NonLocal { damage: d / w, stress: s.map(|v| v / w), f: fm }
}

/// A front segment's search cone (Eq. 35): apex at the segment's midpoint, axis
/// `outward`, half opening `acos(cos_half)`, radius `radius` (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Cone {
    apex: Vec3,
    axis: Vec3,
    radius: f64,
    cos_half: f64,
}

impl Cone {
    /// The cone of `s` with opening `angle_deg` (degrees) and radius `radius` (m).
    pub fn of_segment(s: &FrontSegment, angle_deg: f64, radius: f64) -> Self {
        let apex = math::scale(math::add(s.a, s.b), 0.5);
        Cone { apex, axis: s.outward, radius, cos_half: math::cos((0.5 * angle_deg).to_radians()) }
    }

    /// Volume-weighted mean damage of the points inside: `(position, damage,
    /// volume)` each; 0 when none is.
    pub fn mean_damage(&self, points: impl IntoIterator<Item = (Vec3, f64, f64)>) -> f64 {
        let (mut sum, mut vol) = (0.0, 0.0);
        for (x, d, v) in points {
            let r = math::sub(x, self.apex);
            let l = math::norm(r);
            if l <= self.radius && (l == 0.0 || math::dot(r, self.axis) >= self.cos_half * l) {
                sum += d * v;
                vol += v;
            }
        }
        if vol > 0.0 { sum / vol } else { 0.0 }
    }
}

/// Relative difference below which two damages count as equal: the mirror
/// elements of a symmetric body (the plate's two layers) differ by round-off
/// only, and round-off must not pick the crack (a run in mm would pick the
/// other one than in m).
pub(crate) const DAMAGE_TIE: f64 = 1e-9;

/// Reorders `items`, sorted by decreasing damage, so that runs of damages
/// within [`DAMAGE_TIE`] (relative) of the run's first are in element order.
/// `key` gives an item's damage and element.
pub(crate) fn order_near_ties_by_element<T>(items: &mut [T], key: impl Fn(&T) -> (f64, usize)) {
    let mut start = 0;
    while start < items.len() {
        let lead = key(&items[start]).0;
        let mut end = start + 1;
        while end < items.len() && (lead - key(&items[end]).0) <= DAMAGE_TIE * lead.abs() {
            end += 1;
        }
        items[start..end].sort_by_key(|x| key(x).1);
        start = end;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn near_ties_go_by_element_and_real_differences_by_damage() {
        let mut v = vec![(0.005 * (1.0 + 1e-12), 7usize), (0.005, 3), (0.0049, 1), (0.0049 * (1.0 - 1e-12), 0)];
        order_near_ties_by_element(&mut v, |x| *x);
        assert_eq!(v.iter().map(|x| x.1).collect::<Vec<_>>(), [3, 7, 0, 1]);
    }

    #[test]
    fn the_spline_integrates_to_its_normalisation_and_vanishes_at_the_radius() {
        // The cubic B-spline of this scaling has integral 1/4 over q in [0, 1]
        // (11/48 + 1/48 from its two pieces) and is 0 from q = 1 on.
        let n = 100_000;
        let integral: f64 = (0..n).map(|i| spline((i as f64 + 0.5) / n as f64)).sum::<f64>() / n as f64;
        assert!((integral - 0.25).abs() < 1e-9, "{integral}");
        assert_eq!(spline(1.0), 0.0);
        assert!((spline(0.5) - 1.0 / 6.0).abs() < 1e-15);
    }

    #[test]
    fn the_cone_takes_points_ahead_within_its_radius_and_opening() {
        let s = FrontSegment {
            a: [0.0, -1.0, 0.0],
            b: [0.0, 1.0, 0.0],
            element: 0,
            next: 1,
            outward: [1.0, 0.0, 0.0],
            active: true,
            born: 0.0,
            speed: 0.0,
        };
        let cone = Cone::of_segment(&s, 90.0, 2.0);
        // Ahead on the axis (in), 40 degrees off (in), 50 degrees off (out),
        // behind (out), too far (out).
        let at = |deg: f64, r: f64| [r * math::cos(deg.to_radians()), r * math::sin(deg.to_radians()), 0.0];
        let pts = [(at(0.0, 1.0), 1.0, 1.0), (at(40.0, 1.0), 3.0, 1.0), (at(50.0, 1.0), 100.0, 1.0)];
        let far = [(at(180.0, 1.0), 100.0, 1.0), (at(0.0, 2.5), 100.0, 1.0)];
        assert_eq!(cone.mean_damage(pts.into_iter().chain(far)), 2.0);
        assert_eq!(cone.mean_damage([]), 0.0);
    }
}
