//! The SPG patch kernel: stabilized direct nodal integration over one patch.
//!
//! At every particle N (an integration point with volume V_N):
//! `F_N = I + sum_J u_J (x) grad Psi_J(X_N)` over its stencil, the same stress-point
//! update as the hexahedra (in lanes of 8 particles), and the internal force
//! `f_J += V_N P_N grad Psi_J(X_N)` (Eqs. 24, 26). The stabilization (ARCHITECTURE.md)
//! penalises the defect `d_N = u_N - sum_J Psi_J(X_N) u_J` between a particle's
//! parameter and the field at its position, which vanishes for every linear field:
//! `f = (I - Phi)^T (k d + c d_dot)`, stored energy `k |d|^2 / 2`, dissipation
//! `c |d_dot|^2 dt`.

use super::patch::{MAX_NODES, Patch};
use crate::element::kernel::{KernelScratch, update_points};
use crate::material::J2;
use crate::math::{Vec3, fmadd};

/// What a patch reports besides its new state.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PatchOut {
    /// Stress work plus stabilization dissipation of the step (J).
    pub work: f64,
    /// Stored stabilization energy at the end of the step (J).
    pub stab_energy: f64,
    /// Smallest `det F` over the particles.
    pub min_jacobian: f64,
    /// Current particle spacing: cube root of the smallest current particle volume (m).
    pub spacing: f64,
}

/// Advances a patch by `dt`; `u` and `v` are the global nodal displacements
/// (`t_{n+1}`) and velocities (`t_{n+1/2}`); `force` receives the force on each of the
/// patch's nodes, in the order of `patch.nodes`.
#[inline(never)]
pub(crate) fn patch_step(
    patch: &mut Patch,
    u: &[Vec3],
    v: &[Vec3],
    mat: &J2,
    dt: f64,
    scratch: &mut KernelScratch,
    force: &mut [Vec3],
) -> PatchOut {
    let nn = patch.nodes.len();
    let mut ul = [[0.0; 3]; MAX_NODES];
    let mut vl = [[0.0; 3]; MAX_NODES];
    for (k, &n) in patch.nodes.iter().enumerate() {
        ul[k] = u[n as usize];
        vl[k] = v[n as usize];
    }
    let mut fl = [[0.0; 3]; MAX_NODES];
    let np = patch.particles();
    let mut out = PatchOut { min_jacobian: f64::INFINITY, ..Default::default() };
    for g in 0..patch.gauss.len() {
        // Gradients at the 8 particles of the group.
        for i in 0..3 {
            for j in 0..3 {
                scratch.h[i][j] = [0.0; 8];
                scratch.hd[i][j] = [0.0; 8];
            }
        }
        for q in 0..8 {
            let p = 8 * g + q;
            if p >= np {
                break;
            }
            let (a, b) = (patch.st_off[p] as usize, patch.st_off[p + 1] as usize);
            let mut hq = [[0.0; 3]; 3];
            let mut dq = [[0.0; 3]; 3];
            for s in a..b {
                let k = patch.st_node[s] as usize;
                let gr = patch.st_grad[s];
                for i in 0..3 {
                    for j in 0..3 {
                        hq[i][j] = fmadd(ul[k][i], gr[j], hq[i][j]);
                        dq[i][j] = fmadd(vl[k][i], gr[j], dq[i][j]);
                    }
                }
            }
            for i in 0..3 {
                for j in 0..3 {
                    scratch.h[i][j][q] = hq[i][j];
                    scratch.hd[i][j][q] = dq[i][j];
                }
            }
        }
        let pts = update_points(scratch, &patch.dv0[g], &mut patch.gauss[g], mat, dt, false);
        out.work += pts.work;
        out.min_jacobian = out.min_jacobian.min(pts.min_jacobian);
        // Forces: f_J += pw_N grad Psi_J(X_N), the same smoothed gradients.
        for q in 0..8 {
            let p = 8 * g + q;
            if p >= np {
                break;
            }
            let pw = &scratch.pw;
            let m = [0, 1, 2].map(|i| [0, 1, 2].map(|j| pw[i][j][q]));
            let (a, b) = (patch.st_off[p] as usize, patch.st_off[p + 1] as usize);
            for s in a..b {
                let k = patch.st_node[s] as usize;
                let gr = patch.st_grad[s];
                for i in 0..3 {
                    fl[k][i] += m[i][0] * gr[0] + m[i][1] * gr[1] + m[i][2] * gr[2];
                }
            }
        }
    }
    // Current spacing from the smallest current particle volume.
    out.spacing = (patch.volume * out.min_jacobian).max(0.0).cbrt();

    // Stabilization.
    let (k_s, c_s) = (patch.stab_k, patch.stab_c);
    if k_s > 0.0 || c_s > 0.0 {
        for p in 0..np {
            let (a, b) = (patch.st_off[p] as usize, patch.st_off[p + 1] as usize);
            let mut d = ul[8 + p];
            let mut dd = vl[8 + p];
            for s in a..b {
                let k = patch.st_node[s] as usize;
                let psi = patch.st_psi[s];
                for i in 0..3 {
                    d[i] -= psi * ul[k][i];
                    dd[i] -= psi * vl[k][i];
                }
            }
            let t = [0, 1, 2].map(|i| k_s * d[i] + c_s * dd[i]);
            for i in 0..3 {
                fl[8 + p][i] += t[i];
            }
            for s in a..b {
                let k = patch.st_node[s] as usize;
                let psi = patch.st_psi[s];
                for i in 0..3 {
                    fl[k][i] -= psi * t[i];
                }
            }
            out.stab_energy += 0.5 * k_s * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            out.work += c_s * (dd[0] * dd[0] + dd[1] * dd[1] + dd[2] * dd[2]) * dt;
        }
    }
    force[..nn].copy_from_slice(&fl[..nn]);
    out
}
