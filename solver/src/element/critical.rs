//! The critical time step of one hexahedron on its own: `2 / omega_e`, with
//! `omega_e^2` the largest eigenvalue of `M_e^-1 K_e` for its linear-elastic
//! stiffness (2x2x2 points, mean dilatation or full) and its own row-sum masses.
//! By the element eigenvalue theorem no frequency of the assembled mesh exceeds the
//! largest `omega_e`, so the smallest element step bounds the mesh's critical step
//! from below. `V / A_max / c` (the usual characteristic length over the P-wave
//! speed) does not: a free cube's critical step is 0.73 of it for Poisson's ratio
//! 0.3 and 0.62 for 0.45 (its breathing mode), and a bar one element thick
//! is 0.80.

use super::Volumetric;
use super::kernel::RefElement;
use crate::math::Vec3;

/// Power-iteration steps. The Rayleigh quotient converges with the square of the
/// gap ratio: on 200 randomly distorted and stretched elements it was within 3e-11
/// of its 3000-step value after 20 steps and at round-off after 40. About 20 us
/// per element shape.
const ITERATIONS: usize = 60;
/// Factor on the power iteration's estimate (a lower bound) of `omega_e^2`: 0.5 %
/// off the step.
const MARGIN: f64 = 1.01;

/// `K_e u` for the element `re` with Lame constants `lambda`, `mu` (Pa): nodal
/// forces (N) for nodal displacements `u` (m).
fn stiffness_times(re: &RefElement, lambda: f64, mu: f64, volumetric: Volumetric, u: &[Vec3; 8]) -> [Vec3; 8] {
    let mut eps = [[[0.0; 3]; 3]; 8];
    let (mut theta, mut volume) = (0.0, 0.0);
    for (q, e) in eps.iter_mut().enumerate() {
        let mut h = [[0.0; 3]; 3];
        for (a, ua) in u.iter().enumerate() {
            for i in 0..3 {
                for j in 0..3 {
                    h[i][j] += ua[i] * re.grad[a][j][q];
                }
            }
        }
        for i in 0..3 {
            for j in 0..3 {
                e[i][j] = 0.5 * (h[i][j] + h[j][i]);
            }
        }
        theta += re.dv0[q] * (e[0][0] + e[1][1] + e[2][2]);
        volume += re.dv0[q];
    }
    let mut f = [[0.0; 3]; 8];
    for (q, e) in eps.iter_mut().enumerate() {
        let tr = e[0][0] + e[1][1] + e[2][2];
        if volumetric == Volumetric::MeanDilatation {
            // The point's volume change replaced by the element's mean; the mean
            // pressure is then uniform, so `sum_q dv B^T sigma` is the B-bar force.
            let shift = (theta / volume - tr) / 3.0;
            for (i, row) in e.iter_mut().enumerate() {
                row[i] += shift;
            }
        }
        let tr = e[0][0] + e[1][1] + e[2][2];
        for (a, fa) in f.iter_mut().enumerate() {
            for i in 0..3 {
                for j in 0..3 {
                    let s = 2.0 * mu * e[i][j] + if i == j { lambda * tr } else { 0.0 };
                    fa[i] += re.dv0[q] * s * re.grad[a][j][q];
                }
            }
        }
    }
    f
}

/// `omega_e^2` (1/s^2) of the element `re` (see the module doc), `density` in kg/m^3.
pub(crate) fn max_frequency_squared(
    re: &RefElement,
    lambda: f64,
    mu: f64,
    density: f64,
    volumetric: Volumetric,
) -> f64 {
    let mass = super::kernel::corner_masses(&re.dv0, density);
    // A start with a part in every mode (fixed, so the result is reproducible).
    let mut x: [Vec3; 8] =
        std::array::from_fn(|a| std::array::from_fn(|i| 1.0 + ((a * 3 + i) * 7919 % 13) as f64 / 13.0));
    let mut rayleigh = 0.0;
    for _ in 0..ITERATIONS {
        let kx = stiffness_times(re, lambda, mu, volumetric, &x);
        // Rayleigh quotient x.Kx / x.Mx, then x <- M^-1 K x, normalised in M.
        let (mut xkx, mut xmx, mut norm) = (0.0, 0.0, 0.0);
        for a in 0..8 {
            for i in 0..3 {
                xkx += x[a][i] * kx[a][i];
                xmx += mass[a] * x[a][i] * x[a][i];
                x[a][i] = kx[a][i] / mass[a];
                norm += mass[a] * x[a][i] * x[a][i];
            }
        }
        rayleigh = xkx / xmx;
        let scale = 1.0 / norm.sqrt();
        if !scale.is_finite() {
            break;
        }
        x.iter_mut().flatten().for_each(|v| *v *= scale);
    }
    MARGIN * rayleigh
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::element::NODE_XI;

    #[test]
    fn a_cubes_breathing_mode_sets_its_step() {
        // Mean dilatation: the breathing mode's stiffness is kappa V bbar bbar^T with
        // |bbar|^2 = 3 / (2 L^2) and masses rho L^3 / 8, so omega^2 = 12 kappa / (rho L^2).
        // It is the largest mode for nu = 0.3 and 0.45.
        let l = 0.5;
        let x = NODE_XI.map(|c| c.map(|v| 0.5 * l * (v + 1.0)));
        let re = RefElement::new(&x).expect("cube");
        let (e, rho) = (200e9, 7800.0);
        for nu in [0.3, 0.45] {
            let (lambda, mu) = (e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)), e / (2.0 * (1.0 + nu)));
            let kappa = lambda + 2.0 * mu / 3.0;
            let exact = 12.0 * kappa / (rho * l * l);
            let w2 = max_frequency_squared(&re, lambda, mu, rho, Volumetric::MeanDilatation);
            assert!((w2 / (MARGIN * exact) - 1.0).abs() < 1e-9, "nu = {nu}: {w2} vs {exact}");
        }
    }
}
