//! The explicit hex8 kernel: one element's stress update and internal force for one
//! step, with the 8 Gauss points as the lanes of every array so that the loops over
//! them vectorise (structure of arrays inside the element).
//!
//! Kinematics (total Lagrangian, hypo-elastic rate form):
//! - `F = I + sum_I u_I (x) dN_I/dX` at `t_{n+1}`, `Fdot = sum_I v_I (x) dN_I/dX`
//!   with the mid-step velocity `v^{n+1/2}`;
//! - the velocity gradient on the mid-step configuration `L = Fdot F_{n+1/2}^-1`,
//!   `F_{n+1/2} = F - dt/2 Fdot`, strain increment `de = sym(L) dt`, spin `W = skew(L) dt`;
//! - Hughes-Winget rotation `R = (I - W/2)^-1 (I + W/2)`: `sigma* = R sigma R^T`. For a
//!   rigid rotation increment this is exactly that rotation and `de = 0` (incremental
//!   objectivity), which the objectivity test checks to round-off.
//!
//! Mean dilatation (B-bar): the volumetric part of `de` is replaced by its volume
//! average over the element and the pressure by its average, so that the internal
//! force `f_I = sum_q dV0_q (dev sigma_q + pbar I) cof(F_q) dN_I/dX` stays
//! work-conjugate to `de_bar` (`J F^-T = cof F`).

use super::hex8::HEX_FACES;
use crate::material::J2;
use crate::math::{self, Vec3, madd};

/// One value per Gauss point of an element.
pub type Lanes = [f64; 8];

/// An element's reference data, precomputed once: `grad[a][i][q] = dN_a/dX_i` at
/// Gauss point `q`, and the reference volume `dv0[q]` of each point.
#[derive(Clone, Debug)]
pub(crate) struct RefElement {
    pub grad: [[Lanes; 3]; 8],
    pub dv0: Lanes,
}

impl RefElement {
    /// Builds the reference data from the element's reference coordinates.
    pub fn new(x: &[Vec3; 8]) -> Option<Self> {
        let (g, dv0) = super::hex8::reference_gradients(x)?;
        let mut grad = [[[0.0; 8]; 3]; 8];
        for (q, gq) in g.iter().enumerate() {
            for a in 0..8 {
                for i in 0..3 {
                    grad[a][i][q] = gq[a][i];
                }
            }
        }
        Some(RefElement { grad, dv0 })
    }
}

/// Row-sum mass (kg) that Gauss-point volumes `dv0` (m^3) give each corner of a
/// hexahedron, at `density` (kg/m^3).
pub(crate) fn corner_masses(dv0: &Lanes, density: f64) -> [f64; 8] {
    let mut m = [0.0; 8];
    for (q, xi) in super::GAUSS_POINTS.iter().enumerate() {
        let n = super::shape_functions(*xi);
        for a in 0..8 {
            m[a] += density * dv0[q] * n[a];
        }
    }
    m
}

/// Material state at an element's Gauss points: Cauchy stress (Voigt) and effective
/// plastic strain.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct GaussState {
    pub stress: [Lanes; 6],
    pub eps_p: Lanes,
}

/// Working arrays of the kernel, reused from element to element (every entry is
/// overwritten before it is read), so no call spends time zeroing them.
#[derive(Clone, Debug, Default)]
pub(crate) struct KernelScratch {
    pub h: [[Lanes; 3]; 3],
    pub hd: [[Lanes; 3]; 3],
    pub de: [Lanes; 6],
    pub om: [Lanes; 3],
    pub cof: [[Lanes; 3]; 3],
    pub pw: [[Lanes; 3]; 3],
}

/// What the kernel reports besides the new state.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct KernelOut {
    /// Internal force on the 8 nodes (N).
    pub force: [[f64; 3]; 8],
    /// Stress work done in this step (J).
    pub energy: f64,
    /// Current volume over largest face area (m), for the stable step.
    pub char_length: f64,
    /// Smallest Jacobian `det F` over the Gauss points and the mid-step configuration.
    pub min_jacobian: f64,
}

/// Volumetric treatment of the hexahedron.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Volumetric {
    /// Mean dilatation (B-bar): no volumetric locking in plastic flow.
    #[default]
    MeanDilatation,
    /// Plain 2x2x2 integration of everything; locks in near-incompressible flow.
    Full,
}

/// Advances one element by a step of `dt`: `x` and `u` are the nodes' positions and
/// displacements at `t_{n+1}`, `v` their velocities at `t_{n+1/2}`; `scratch` is
/// working memory whose contents on entry do not matter.
#[inline(never)]
pub(crate) fn hex8_step(
    re: &RefElement,
    x: &[Vec3; 8],
    u: &[Vec3; 8],
    v: &[Vec3; 8],
    gs: &mut GaussState,
    mat: &J2,
    dt: f64,
    volumetric: Volumetric,
    scratch: &mut KernelScratch,
) -> KernelOut {
    let KernelScratch { h, hd, .. } = scratch;
    // 1. Displacement gradient H and its rate at every Gauss point.
    for i in 0..3 {
        for j in 0..3 {
            // Accumulators stay in registers across the 8 nodes.
            let mut sh = [0.0; 8];
            let mut sd = [0.0; 8];
            for a in 0..8 {
                let (ua, va) = (u[a][i], v[a][i]);
                let g = &re.grad[a][j];
                for q in 0..8 {
                    sh[q] = madd(ua, g[q], sh[q]);
                    sd[q] = madd(va, g[q], sd[q]);
                }
            }
            h[i][j] = sh;
            hd[i][j] = sd;
        }
    }

    let points = update_points(scratch, &re.dv0, gs, mat, dt, volumetric == Volumetric::MeanDilatation);
    let pw = &scratch.pw;

    let mut force = [[0.0; 3]; 8];
    for a in 0..8 {
        let ga = &re.grad[a];
        for i in 0..3 {
            let mut acc = [0.0; 8];
            for j in 0..3 {
                for q in 0..8 {
                    acc[q] = madd(pw[i][j][q], ga[j][q], acc[q]);
                }
            }
            force[a][i] = lane_sum(&acc);
        }
    }
    KernelOut {
        force,
        energy: points.work,
        char_length: points.volume / max_face_area(x),
        min_jacobian: points.min_jacobian,
    }
}

/// What [`update_points`] reports.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PointsOut {
    /// Stress work of the step over all points (J).
    pub work: f64,
    /// Smallest `det F` (end and mid step) over the points.
    pub min_jacobian: f64,
    /// Current volume of the points, `sum dV0 J` (m^3).
    pub volume: f64,
}

/// The stress-point update shared by Gauss points and SPG particles: from the
/// displacement gradient `scratch.h` and its rate `scratch.hd` at 8 points (lanes)
/// with reference volumes `dv0`, the mid-step kinematics, Hughes-Winget rotation,
/// J2 update and stress work; leaves the weighted nominal stress
/// `dv0 sigma~ cof(F)` in `scratch.pw`, so a node's force is `sum_q pw_q grad_q`.
/// Lanes with `dv0 = 0` (padding) contribute nothing. The SPG patches use the
/// pieces ([`kinematics`], [`update_stress`], [`nominal_stress`]) with averages over
/// the whole patch.
#[inline(never)]
pub(crate) fn update_points(
    scratch: &mut KernelScratch,
    dv0: &Lanes,
    gs: &mut GaussState,
    mat: &J2,
    dt: f64,
    mean_dilatation: bool,
) -> PointsOut {
    let kin = kinematics(scratch, dt);
    let dil_avg = mean_dilatation.then(|| {
        let (vol, dil) = dilatation_sums(&scratch.de, dv0, &kin.jm);
        dil / vol
    });
    let work = update_stress::<false>(&scratch.de, &scratch.om, dv0, &kin.jm, gs, mat, dil_avg);
    let (vol, pres) = pressure_sums(gs, dv0, &kin.jac);
    nominal_stress(&mut scratch.pw, &scratch.cof, dv0, gs, mean_dilatation.then(|| pres / (3.0 * vol)));
    PointsOut { work, min_jacobian: kin.min_jacobian(), volume: vol }
}

/// The Jacobians of 8 points: at the mid-step (`jm`) and at `t_{n+1}` (`jac`).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PointJacobians {
    pub jm: Lanes,
    pub jac: Lanes,
}

impl PointJacobians {
    /// The smallest of both.
    #[inline(always)]
    pub fn min_jacobian(&self) -> f64 {
        self.jac.iter().chain(self.jm.iter()).fold(f64::INFINITY, |m, &j| m.min(j))
    }
}

/// Step 2 of the point update: from `scratch.h` and `scratch.hd`, the mid-step
/// velocity gradient's strain increment `scratch.de` and spin `scratch.om`, and the
/// cofactor of `F` in `scratch.cof`.
#[inline(always)]
pub(crate) fn kinematics(scratch: &mut KernelScratch, dt: f64) -> PointJacobians {
    let KernelScratch { h, hd, de, om, cof, .. } = scratch;
    let mut jm = [0.0; 8];
    let mut jac = [0.0; 8];
    let half_dt = 0.5 * dt;
    for q in 0..8 {
        let mut f = [[0.0; 3]; 3];
        let mut fm = [[0.0; 3]; 3];
        let mut fd = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                let id = if i == j { 1.0 } else { 0.0 };
                f[i][j] = id + h[i][j][q];
                fd[i][j] = hd[i][j][q];
                fm[i][j] = f[i][j] - half_dt * fd[i][j];
            }
        }
        let cm = cofactor(&fm);
        let det_m = fm[0][0] * cm[0][0] + fm[0][1] * cm[0][1] + fm[0][2] * cm[0][2];
        let inv_det_m = 1.0 / det_m;
        // L = Fdot Fm^-1, Fm^-1 = cof(Fm)^T / det.
        let mut l = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                l[i][j] = (fd[i][0] * cm[j][0] + fd[i][1] * cm[j][1] + fd[i][2] * cm[j][2]) * inv_det_m;
            }
        }
        de[0][q] = l[0][0] * dt;
        de[1][q] = l[1][1] * dt;
        de[2][q] = l[2][2] * dt;
        de[3][q] = (l[0][1] + l[1][0]) * half_dt;
        de[4][q] = (l[1][2] + l[2][1]) * half_dt;
        de[5][q] = (l[2][0] + l[0][2]) * half_dt;
        om[0][q] = (l[2][1] - l[1][2]) * half_dt;
        om[1][q] = (l[0][2] - l[2][0]) * half_dt;
        om[2][q] = (l[1][0] - l[0][1]) * half_dt;
        jm[q] = det_m;
        let c = cofactor(&f);
        jac[q] = f[0][0] * c[0][0] + f[0][1] * c[0][1] + f[0][2] * c[0][2];
        for i in 0..3 {
            for j in 0..3 {
                cof[i][j][q] = c[i][j];
            }
        }
    }
    PointJacobians { jm, jac }
}

/// Step 3 (mean dilatation): `(sum dV0 J_m, sum dV0 J_m tr de)` over 8 points; the
/// average volumetric increment of a set of points is the ratio of the totals.
#[inline(always)]
pub(crate) fn dilatation_sums(de: &[Lanes; 6], dv0: &Lanes, jm: &Lanes) -> (f64, f64) {
    let (mut vol_m, mut dil) = (0.0, 0.0);
    for q in 0..8 {
        let w = dv0[q] * jm[q];
        vol_m += w;
        dil += w * (de[0][q] + de[1][q] + de[2][q]);
    }
    (vol_m, dil)
}

/// Step 4: objective rotation, radial return and stress work (J) of 8 points, with
/// the volumetric increment replaced by `dil_avg` where given. Padding lanes
/// (`dv0 = 0`, no particle) keep their zero increment, by a select with
/// `SELECT` (the patch kernel: its lane loop then vectorises, 232 -> 195 ns per
/// particle-cycle) or a branch without (the hexahedron's, which had it before
/// and was not measured faster with the select). The same bits either way.
#[inline(always)]
pub(crate) fn update_stress<const SELECT: bool>(
    de: &[Lanes; 6],
    om: &[Lanes; 3],
    dv0: &Lanes,
    jm: &Lanes,
    gs: &mut GaussState,
    mat: &J2,
    dil_avg: Option<f64>,
) -> f64 {
    let mut work = [0.0; 8];
    let (mean, avg) = (dil_avg.is_some(), dil_avg.unwrap_or(0.0));
    for q in 0..8 {
        let mut d = [de[0][q], de[1][q], de[2][q], de[3][q], de[4][q], de[5][q]];
        if SELECT {
            let corr = (avg - (d[0] + d[1] + d[2])) * (1.0 / 3.0);
            let take = mean && dv0[q] > 0.0;
            for dc in &mut d[..3] {
                *dc = if take { *dc + corr } else { *dc };
            }
        } else if let Some(avg) = dil_avg.filter(|_| dv0[q] > 0.0) {
            let corr = (avg - (d[0] + d[1] + d[2])) * (1.0 / 3.0);
            d[0] += corr;
            d[1] += corr;
            d[2] += corr;
        }
        let s0 = [gs.stress[0][q], gs.stress[1][q], gs.stress[2][q], gs.stress[3][q], gs.stress[4][q], gs.stress[5][q]];
        let mut s = rotate_hughes_winget(&s0, [om[0][q], om[1][q], om[2][q]]);
        let s_rot = s;
        mat.update(&mut s, &mut gs.eps_p[q], &d);
        let mut p = 0.0;
        for c in 0..3 {
            p += (s_rot[c] + s[c]) * d[c];
        }
        for c in 3..6 {
            p += 2.0 * (s_rot[c] + s[c]) * d[c];
        }
        work[q] = 0.5 * p * dv0[q] * jm[q];
        for c in 0..6 {
            gs.stress[c][q] = s[c];
        }
    }
    lane_sum(&work)
}

/// Step 5 (B-bar): `(sum dV0 J, sum dV0 J tr sigma)` over 8 points on the current
/// configuration; the average pressure is `pres / (3 vol)`.
#[inline(always)]
pub(crate) fn pressure_sums(gs: &GaussState, dv0: &Lanes, jac: &Lanes) -> (f64, f64) {
    let (mut vol, mut pres) = (0.0, 0.0);
    for q in 0..8 {
        let w = dv0[q] * jac[q];
        vol += w;
        pres += w * (gs.stress[0][q] + gs.stress[1][q] + gs.stress[2][q]);
    }
    (vol, pres)
}

/// Step 6: the weighted nominal stress `P = dV0 sigma~ cof(F)` of 8 points, with the
/// pressure replaced by `p_avg` where given; a node's force is `sum_q P_q grad_q`.
#[inline(always)]
pub(crate) fn nominal_stress(
    pw: &mut [[Lanes; 3]; 3],
    cof: &[[Lanes; 3]; 3],
    dv0: &Lanes,
    gs: &GaussState,
    p_avg: Option<f64>,
) {
    for q in 0..8 {
        let s = [gs.stress[0][q], gs.stress[1][q], gs.stress[2][q], gs.stress[3][q], gs.stress[4][q], gs.stress[5][q]];
        let shift = p_avg.map_or(0.0, |p| p - (s[0] + s[1] + s[2]) * (1.0 / 3.0));
        let sm = [[s[0] + shift, s[3], s[5]], [s[3], s[1] + shift, s[4]], [s[5], s[4], s[2] + shift]];
        let w = dv0[q];
        for i in 0..3 {
            for j in 0..3 {
                pw[i][j][q] = w * (sm[i][0] * cof[0][j][q] + sm[i][1] * cof[1][j][q] + sm[i][2] * cof[2][j][q]);
            }
        }
    }
}

/// Sum of 8 lanes in a fixed order (pairwise), so results never depend on scheduling.
#[inline(always)]
fn lane_sum(a: &Lanes) -> f64 {
    ((a[0] + a[4]) + (a[2] + a[6])) + ((a[1] + a[5]) + (a[3] + a[7]))
}

/// Cofactor matrix `cof(A)_ij = d det(A) / d A_ij`, so `A^-1 = cof(A)^T / det A`.
#[inline(always)]
fn cofactor(m: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    [
        [
            m[1][1] * m[2][2] - m[1][2] * m[2][1],
            m[1][2] * m[2][0] - m[1][0] * m[2][2],
            m[1][0] * m[2][1] - m[1][1] * m[2][0],
        ],
        [
            m[0][2] * m[2][1] - m[0][1] * m[2][2],
            m[0][0] * m[2][2] - m[0][2] * m[2][0],
            m[0][1] * m[2][0] - m[0][0] * m[2][1],
        ],
        [
            m[0][1] * m[1][2] - m[0][2] * m[1][1],
            m[0][2] * m[1][0] - m[0][0] * m[1][2],
            m[0][0] * m[1][1] - m[0][1] * m[1][0],
        ],
    ]
}

/// `R s R^T` with the Cayley rotation of the half spin `a = omega / 2`:
/// `R = I + 2 / (1 + a.a) ([a]x + [a]x^2)`, exactly `(I - W/2)^-1 (I + W/2)`.
#[inline(always)]
fn rotate_hughes_winget(s: &[f64; 6], omega: Vec3) -> [f64; 6] {
    let a = [0.5 * omega[0], 0.5 * omega[1], 0.5 * omega[2]];
    let aa = a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
    let k = 2.0 / (1.0 + aa);
    // [a]x^2 = a a^T - (a.a) I.
    let r = [
        [1.0 + k * (a[0] * a[0] - aa), k * (-a[2] + a[0] * a[1]), k * (a[1] + a[0] * a[2])],
        [k * (a[2] + a[1] * a[0]), 1.0 + k * (a[1] * a[1] - aa), k * (-a[0] + a[1] * a[2])],
        [k * (-a[1] + a[2] * a[0]), k * (a[0] + a[2] * a[1]), 1.0 + k * (a[2] * a[2] - aa)],
    ];
    let m = [[s[0], s[3], s[5]], [s[3], s[1], s[4]], [s[5], s[4], s[2]]];
    let mut t = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            t[i][j] = r[i][0] * m[0][j] + r[i][1] * m[1][j] + r[i][2] * m[2][j];
        }
    }
    let e = |i: usize, j: usize| t[i][0] * r[j][0] + t[i][1] * r[j][1] + t[i][2] * r[j][2];
    [e(0, 0), e(1, 1), e(2, 2), e(0, 1), e(1, 2), e(2, 0)]
}

/// Largest face area of a hexahedron, each face measured as half the cross product of
/// its diagonals (exact for planar faces).
#[inline(always)]
pub(crate) fn max_face_area(x: &[Vec3; 8]) -> f64 {
    let mut m: f64 = 0.0;
    for f in &HEX_FACES {
        let d1 = math::sub(x[f[2]], x[f[0]]);
        let d2 = math::sub(x[f[3]], x[f[1]]);
        let c = math::cross(d1, d2);
        m = m.max(math::dot(c, c));
    }
    0.5 * m.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hughes_winget_rotation_matches_the_cayley_transform() {
        let omega = [0.3, -0.2, 0.5];
        // (I - W/2)^-1 (I + W/2), computed with the general inverse.
        let w = [[0.0, -omega[2], omega[1]], [omega[2], 0.0, -omega[0]], [-omega[1], omega[0], 0.0]];
        let mut a = [[0.0; 3]; 3];
        let mut b = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                let id = if i == j { 1.0 } else { 0.0 };
                a[i][j] = id - 0.5 * w[i][j];
                b[i][j] = id + 0.5 * w[i][j];
            }
        }
        let r = math::mul(&math::inverse(&a).expect("invertible").0, &b);
        let s = [1.0, 2.0, 3.0, 0.4, 0.5, 0.6];
        let expect = math::mat_to_sym(&math::mul(&math::mul(&r, &math::sym_to_mat(&s)), &math::transpose(&r)));
        let got = rotate_hughes_winget(&s, omega);
        for c in 0..6 {
            assert!((got[c] - expect[c]).abs() < 1e-14, "{got:?} vs {expect:?}");
        }
    }
}
