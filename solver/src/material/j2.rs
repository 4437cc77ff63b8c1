//! J2 (von Mises) elasto-plasticity with linear isotropic hardening, in hypo-elastic
//! rate form: the Cauchy stress is rotated objectively by the step's incremental
//! rotation (Hughes-Winget, done by the kernel), then updated by a radial return.
//!
//! Trial stress `sigma_tr = sigma* + lambda tr(de) I + 2 mu de` for the strain
//! increment `de = D dt`. With `s = dev sigma_tr`, `q = sqrt(3/2 s:s)` and the flow
//! stress `sigma_f = sigma_y + H eps_p`, a plastic step (`q > sigma_f`) has
//! `d eps_p = (q - sigma_f) / (3 mu + H)` and scales `s` by `1 - 3 mu d eps_p / q`.
//! In uniaxial stress the tangent after yield is `E H / (E + H)`.

use serde::{Deserialize, Serialize};

/// Material parameters as a scenario states them, in the scenario's units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialParams {
    /// Young's modulus E (Pa). Must be > 0. Steel: 190e9 to 210e9.
    pub youngs_modulus: f64,
    /// Poisson's ratio nu (dimensionless), 0 <= nu < 0.5. Steel: 0.3.
    pub poisson_ratio: f64,
    /// Mass density rho (kg/m^3). Must be > 0. Steel: 7850.
    pub density: f64,
    /// Initial yield stress sigma_y (Pa). Must be > 0.
    pub yield_stress: f64,
    /// Linear isotropic hardening modulus H (Pa): slope of the flow stress against
    /// effective plastic strain. 0 is perfect plasticity. Must be >= 0.
    #[serde(default)]
    pub hardening_modulus: f64,
}

impl MaterialParams {
    /// Shear wave speed `c_s = sqrt(mu / rho)` (m/s).
    pub fn shear_wave_speed(&self) -> f64 {
        (self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio)) / self.density).sqrt()
    }

    /// Rayleigh wave speed (m/s), the speed no crack tip exceeds: the root
    /// `x = (c_R / c_s)^2` in (0, 1) of the Rayleigh equation
    /// `(2 - x)^2 = 4 sqrt(1 - x) sqrt(1 - k x)`, `k = (c_s / c_p)^2 =
    /// (1 - 2 nu) / (2 (1 - nu))`, by bisection on [0.5, 1] (the root lies in
    /// [0.76, 0.92] for 0 <= nu < 0.5). METHOD.md's `c_s (0.862 + 1.14 nu) / (1 + nu)`
    /// approximates it to 1.4 % (0.13 % at nu = 0.3). 2829.6 m/s for the benchmarks' steel.
    pub fn rayleigh_wave_speed(&self) -> f64 {
        let nu = self.poisson_ratio;
        let k = (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu));
        let f = |x: f64| (2.0 - x).powi(2) - 4.0 * (1.0 - x).sqrt() * (1.0 - k * x).sqrt();
        // f < 0 just above 0 and f(1) = 1 > 0; f(0.5) < 0 for every nu in [0, 0.5).
        let (mut lo, mut hi) = (0.5, 1.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if f(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (0.5 * (lo + hi)).sqrt() * self.shear_wave_speed()
    }

    /// Checks the ranges; the error names the field, the value and the allowed range.
    pub fn validate(&self) -> Result<(), String> {
        let p = self;
        let checks: [(&str, f64, bool, &str); 5] = [
            ("youngs_modulus", p.youngs_modulus, p.youngs_modulus > 0.0, "> 0"),
            ("poisson_ratio", p.poisson_ratio, (0.0..0.5).contains(&p.poisson_ratio), "in [0, 0.5)"),
            ("density", p.density, p.density > 0.0, "> 0"),
            ("yield_stress", p.yield_stress, p.yield_stress > 0.0, "> 0"),
            ("hardening_modulus", p.hardening_modulus, p.hardening_modulus >= 0.0, ">= 0"),
        ];
        for (name, value, ok, range) in checks {
            if !ok || !value.is_finite() {
                return Err(format!("material.{name} = {value} is out of range: must be {range}"));
            }
        }
        Ok(())
    }
}

/// The J2 model with its derived constants, ready for the kernel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct J2 {
    /// Lame's first parameter lambda (Pa).
    pub lambda: f64,
    /// Shear modulus mu (Pa).
    pub mu: f64,
    /// Density (kg/m^3).
    pub density: f64,
    /// Initial yield stress (Pa).
    pub yield_stress: f64,
    /// Hardening modulus (Pa).
    pub hardening: f64,
}

impl J2 {
    /// Derives the constants from validated parameters.
    pub fn new(p: &MaterialParams) -> Self {
        let (e, nu) = (p.youngs_modulus, p.poisson_ratio);
        J2 {
            lambda: e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
            mu: e / (2.0 * (1.0 + nu)),
            density: p.density,
            yield_stress: p.yield_stress,
            hardening: p.hardening_modulus,
        }
    }

    /// Dilatational wave speed `sqrt((lambda + 2 mu) / rho)` (m/s), which bounds the
    /// explicit time step.
    pub fn wave_speed(&self) -> f64 {
        ((self.lambda + 2.0 * self.mu) / self.density).sqrt()
    }

    /// Elastic trial step and radial return for one point. `s` is the objectively
    /// rotated Cauchy stress (Voigt `[xx, yy, zz, xy, yz, zx]`) on entry and the new
    /// stress on exit; `de` is the strain increment `D dt` in the same order (tensor
    /// shear components, not engineering). Written branch-free so the kernel's loop
    /// over Gauss points vectorises.
    #[inline(always)]
    pub fn update(&self, s: &mut [f64; 6], eps_p: &mut f64, de: &[f64; 6]) {
        let tr = de[0] + de[1] + de[2];
        let two_mu = 2.0 * self.mu;
        let mut t = [0.0; 6];
        for c in 0..3 {
            t[c] = s[c] + self.lambda * tr + two_mu * de[c];
        }
        for c in 3..6 {
            t[c] = s[c] + two_mu * de[c];
        }
        let p = (t[0] + t[1] + t[2]) * (1.0 / 3.0);
        let d = [t[0] - p, t[1] - p, t[2] - p];
        let ss = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + 2.0 * (t[3] * t[3] + t[4] * t[4] + t[5] * t[5]);
        let q = (1.5 * ss).sqrt();
        let flow = self.yield_stress + self.hardening * *eps_p;
        let over = q - flow;
        let plastic = over > 0.0;
        let deps = if plastic { over / (3.0 * self.mu + self.hardening) } else { 0.0 };
        let k = if plastic { 1.0 - 3.0 * self.mu * deps / q } else { 1.0 };
        for c in 0..3 {
            s[c] = p + k * d[c];
        }
        for c in 3..6 {
            s[c] = k * t[c];
        }
        *eps_p += deps;
    }
}

#[cfg(test)]
impl J2 {
    /// A steel that yields in the patch kernels' tests: E = 190 GPa, nu = 0.3,
    /// 7850 kg/m^3, yield stress 250 MPa, hardening modulus 100 MPa.
    pub(crate) fn yielding_steel() -> J2 {
        J2::new(&MaterialParams {
            youngs_modulus: 190e9,
            poisson_ratio: 0.3,
            density: 7850.0,
            yield_stress: 250e6,
            hardening_modulus: 100e6,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steel(h: f64) -> J2 {
        J2::new(&MaterialParams {
            youngs_modulus: 200e9,
            poisson_ratio: 0.3,
            density: 7850.0,
            yield_stress: 250e6,
            hardening_modulus: h,
        })
    }

    #[test]
    fn plastic_step_returns_exactly_to_the_hardened_yield_surface() {
        let m = steel(2e9);
        let mut s = [0.0; 6];
        let mut e = 0.0;
        m.update(&mut s, &mut e, &[0.01, -0.003, -0.003, 0.002, 0.0, 0.0]);
        assert!(e > 0.0);
        let q = crate::math::von_mises(&s);
        let flow = 250e6 + 2e9 * e;
        assert!((q - flow).abs() < 1e-6 * flow, "q = {q}, flow = {flow}");
    }

    #[test]
    fn elastic_step_is_hookes_law() {
        let m = steel(0.0);
        let mut s = [0.0; 6];
        let mut e = 0.0;
        m.update(&mut s, &mut e, &[1e-4, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(e, 0.0);
        assert!((s[0] - (m.lambda + 2.0 * m.mu) * 1e-4).abs() < 1e-3);
        assert!((s[1] - m.lambda * 1e-4).abs() < 1e-3);
    }

    /// Against Viktorov's approximation `c_s (0.862 + 1.14 nu) / (1 + nu)` (1.4 %
    /// at nu = 0, 0.1 % near 0.3 and 0.5) and the residual of the Rayleigh equation.
    #[test]
    fn rayleigh_speed_solves_the_rayleigh_equation_and_matches_viktorov() {
        let steel = |nu: f64| MaterialParams {
            youngs_modulus: 190e9,
            poisson_ratio: nu,
            density: 7850.0,
            yield_stress: 250e6,
            hardening_modulus: 0.0,
        };
        for (nu, tol) in [(0.0, 0.015), (0.1, 0.01), (0.2, 0.005), (0.3, 0.002), (0.4, 0.002), (0.49, 0.002)] {
            let p = steel(nu);
            let (c_r, c_s) = (p.rayleigh_wave_speed(), p.shear_wave_speed());
            let viktorov = c_s * (0.862 + 1.14 * nu) / (1.0 + nu);
            assert!((c_r / viktorov - 1.0).abs() < tol, "nu {nu}: {c_r} against {viktorov}");
            let (x, k) = ((c_r / c_s).powi(2), (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu)));
            let residual = (2.0 - x).powi(2) - 4.0 * (1.0 - x).sqrt() * (1.0 - k * x).sqrt();
            assert!(residual.abs() < 1e-12 && x > 0.7 && x < 0.95, "nu {nu}: x = {x}, residual {residual}");
        }
        let c_r = steel(0.3).rayleigh_wave_speed();
        assert!((c_r - 2829.6).abs() < 0.1, "{c_r}");
    }

    #[test]
    fn validation_names_the_field_and_range() {
        let mut p = MaterialParams {
            youngs_modulus: 1.0,
            poisson_ratio: 0.5,
            density: 1.0,
            yield_stress: 1.0,
            hardening_modulus: 0.0,
        };
        let e = p.validate().expect_err("nu = 0.5 is incompressible");
        assert!(e.contains("material.poisson_ratio = 0.5") && e.contains("[0, 0.5)"), "{e}");
        p.poisson_ratio = 0.3;
        p.hardening_modulus = -1.0;
        assert!(p.validate().expect_err("negative H").contains("hardening_modulus"));
    }
}
