//! The SPG patch kernel: stabilized direct nodal integration over one patch.
//!
//! At every particle N (an integration point with volume V_N):
//! `F_N = I + sum_J u_J (x) grad Psi_J(X_N)` over its stencil, the same stress-point
//! update as the hexahedra (in lanes of 8 particles), and the internal force
//! `f_J += V_N P_N grad Psi_J(X_N)` (Eqs. 24, 26). The stabilization (METHOD.md 8.2)
//! penalises the defect `d_N = u_N - sum_J Psi_J(X_N) u_J` between a particle's
//! parameter and the field at its position, which vanishes for every linear field:
//! `f = (I - Phi)^T (k d + c d_dot)`, stored energy `k |d|^2 / 2`, dissipation
//! `c |d_dot|^2 dt`.
//!
//! With mean dilatation (the hexahedra's default) the volumetric strain increment
//! and the pressure are averaged over the whole patch, so the kernel makes three
//! passes over its groups of 8 particles: kinematics, stress update, forces.

use super::patch::{MAX_NODES, MAX_PER_AXIS, Patch};
use super::stencils::Group;
use crate::element::kernel::{
    KernelScratch, Lanes, PointJacobians, dilatation_sums, kinematics, nominal_stress, pressure_sums, update_stress,
};
use crate::material::J2;
use crate::math::{Vec3, madd};

/// What a patch reports besides its new state.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PatchOut {
    /// Stress work plus stabilization dissipation of the step (J).
    pub work: f64,
    /// Stored stabilization energy at the end of the step (J).
    pub stab_energy: f64,
    /// Smallest `det F` over the particles.
    pub min_jacobian: f64,
    /// The patch's critical step now (s): the reference one scaled by the cube
    /// root of the smallest particle Jacobian (compressed particles are stiffer).
    pub dt_critical: f64,
}

/// Advances a patch by `dt`; `u` and `v` are the global nodal displacements
/// (`t_{n+1}`) and velocities (`t_{n+1/2}`); `force` receives the force on each of the
/// patch's nodes, in the order of `patch.nodes`.
pub(crate) fn patch_step(
    patch: &mut Patch,
    u: &[Vec3],
    v: &[Vec3],
    mat: &J2,
    dt: f64,
    mean_dilatation: bool,
    scratch: &mut PatchScratch,
    force: &mut [Vec3],
) -> PatchOut {
    #[cfg(target_arch = "x86_64")]
    if crate::simd::wide_lanes() {
        #[allow(unsafe_code)]
        // SAFETY: wide_lanes() has checked at run time that the CPU has the
        // features patch_step_avx512 is compiled for.
        return unsafe { patch_step_avx512(patch, u, v, mat, dt, mean_dilatation, scratch, force) };
    }
    patch_step_portable(patch, u, v, mat, dt, mean_dilatation, scratch, force)
}

/// The kernel for the build's baseline target (AVX2 on x86_64).
#[inline(never)]
fn patch_step_portable(
    patch: &mut Patch,
    u: &[Vec3],
    v: &[Vec3],
    mat: &J2,
    dt: f64,
    mean_dilatation: bool,
    scratch: &mut PatchScratch,
    force: &mut [Vec3],
) -> PatchOut {
    patch_step_body(patch, u, v, mat, dt, mean_dilatation, scratch, force)
}

/// The kernel with AVX-512: a group's 8 lanes are one register. Same operations in
/// the same order, so the same bits as the portable kernel.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx512bw,avx2,fma")]
#[inline(never)]
fn patch_step_avx512(
    patch: &mut Patch,
    u: &[Vec3],
    v: &[Vec3],
    mat: &J2,
    dt: f64,
    mean_dilatation: bool,
    scratch: &mut PatchScratch,
    force: &mut [Vec3],
) -> PatchOut {
    patch_step_body(patch, u, v, mat, dt, mean_dilatation, scratch, force)
}

#[inline(always)]
fn patch_step_body(
    patch: &mut Patch,
    u: &[Vec3],
    v: &[Vec3],
    mat: &J2,
    dt: f64,
    mean_dilatation: bool,
    scratch: &mut PatchScratch,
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
    let np = patch.particle_count();
    let groups = patch.state.len();
    let PatchScratch { kernel: scratch, kin, sums_v, sums_u, pw_all, t_all } = scratch;
    // The symmetric path's stencil sums, all groups at once: of the velocities
    // (`Hdot` and `sum Psi v`), and of the displacements where `H` or the
    // defect must be summed afresh.
    let sym = patch.basis.symmetry.as_deref();
    if let Some(sym) = sym {
        sym.stencil_sums(&vl[..nn], &mut sums_v.grads[..groups], &mut sums_v.sums[..groups]);
        if !patch.h_valid || !patch.defect_valid {
            sym.stencil_sums(&ul[..nn], &mut sums_u.grads[..groups], &mut sums_u.sums[..groups]);
        }
    }
    let mut out = PatchOut { min_jacobian: f64::INFINITY, ..Default::default() };
    let (k_s, c_s) = (patch.basis.stab_k, patch.basis.stab_c);
    let h_valid = patch.h_valid;
    // Pass 1, per group: H, Hdot and the point kinematics, kept for the later
    // passes; the patch's volume-averaged dilatation (mean dilatation over the
    // whole element, as the hexahedra do, so the patch carries one volumetric
    // constraint like the element it replaces).
    let (mut vol_m, mut dil) = (0.0, 0.0);
    let stencils = &*patch.basis.stencils;
    for g in 0..groups {
        let cols = stencils.group(g);
        if sym.is_some() {
            scratch.hd = sums_v.grads[g];
            scratch.h = if h_valid {
                let hn = &patch.h[g];
                std::array::from_fn(|i| {
                    std::array::from_fn(|j| std::array::from_fn(|q| madd(dt, scratch.hd[i][j][q], hn[i][j][q])))
                })
            } else {
                sums_u.grads[g]
            };
        } else {
            group_gradients(&cols, &ul, &vl, h_valid.then_some(&patch.h[g]), dt, scratch);
        }
        patch.h[g] = scratch.h;
        // The defect's rate `d_dot = v_N - sum Psi_J v_J`; the defect advances
        // by `dt d_dot` (it is set from the displacements once, METHOD.md 8.2).
        let dd = match sym {
            Some(_) => own_minus(&vl[..nn], &sums_v.sums[g], g, np),
            None => group_defect(&cols, &vl, g, np),
        };
        let e = &mut patch.defect[g];
        if patch.defect_valid {
            for i in 0..3 {
                for q in 0..8 {
                    e[i][q] = madd(dt, dd[i][q], e[i][q]);
                }
            }
        } else if sym.is_some() {
            *e = own_minus(&ul[..nn], &sums_u.sums[g], g, np);
        } else {
            *e = group_defect(&cols, &ul, g, np);
        }
        let jacobians = kinematics(scratch, dt);
        let (vm, di) = dilatation_sums(&scratch.de, &patch.dv0[g], &jacobians.jm);
        vol_m += vm;
        dil += di;
        out.min_jacobian = out.min_jacobian.min(jacobians.min_jacobian());
        kin[g] = Kinematics { de: scratch.de, om: scratch.om, cof: scratch.cof, dd, jacobians };
    }
    patch.defect_valid = true;
    // Pass 2: the stress update of every group; the patch's average pressure.
    let dil_avg = mean_dilatation.then(|| dil / vol_m);
    let (mut vol, mut pres) = (0.0, 0.0);
    for g in 0..groups {
        let k = &kin[g];
        let (dv0, gs) = (&patch.dv0[g], &mut patch.state[g]);
        out.work += update_stress::<true>(&k.de, &k.om, dv0, &k.jacobians.jm, gs, mat, dil_avg);
        let (v, p) = pressure_sums(gs, dv0, &k.jacobians.jac);
        vol += v;
        pres += p;
    }
    let p_avg = mean_dilatation.then(|| pres / (3.0 * vol));
    // Pass 3, per group: nominal stress, stabilization, forces. The dense path
    // keeps the force accumulators' 8 lanes over all groups (one horizontal sum
    // per node and component at the end instead of one per group); the
    // symmetric one collects the groups' stresses and tractions and sums them
    // all at once.
    // (A local array: with the accumulators in `PatchScratch` the force loop
    // was not vectorised, 2.7x slower.)
    let mut fll = if sym.is_none() { Some([[[0.0; 8]; 3]; MAX_NODES]) } else { None };
    for g in 0..groups {
        nominal_stress(&mut scratch.pw, &kin[g].cof, &patch.dv0[g], &patch.state[g], p_avg);
        let mut t = [[0.0; 8]; 3];
        if k_s > 0.0 || c_s > 0.0 {
            let (d, dd) = (&patch.defect[g], &kin[g].dd);
            let mut energy = [0.0; 8];
            let mut dissipation = [0.0; 8];
            for q in 0..8 {
                for i in 0..3 {
                    t[i][q] = k_s * d[i][q] + c_s * dd[i][q];
                    energy[q] += d[i][q] * d[i][q];
                    dissipation[q] += dd[i][q] * dd[i][q];
                }
            }
            out.stab_energy += 0.5 * k_s * energy.iter().sum::<f64>();
            out.work += c_s * dt * dissipation.iter().sum::<f64>();
            for q in 0..(np - 8 * g).min(8) {
                for i in 0..3 {
                    fl[8 + 8 * g + q][i] += t[i][q];
                }
            }
        }
        match &mut fll {
            Some(fll) => accumulate_forces(&stencils.group(g), &scratch.pw, &t, fll),
            None => (pw_all[g], t_all[g]) = (scratch.pw, t),
        }
    }
    if let Some(fll) = &fll {
        for (fk, acc) in fl[..nn].iter_mut().zip(fll) {
            for i in 0..3 {
                let a = &acc[i];
                fk[i] += ((a[0] + a[4]) + (a[2] + a[6])) + ((a[1] + a[5]) + (a[3] + a[7]));
            }
        }
    } else if let Some(sym) = sym {
        sym.add_forces(&pw_all[..groups], &t_all[..groups], &mut fl[..nn]);
    }
    patch.h_valid = true;
    out.dt_critical = patch.basis.dt_critical * crate::math::cbrt(out.min_jacobian.clamp(0.0, 1.0));

    force[..nn].copy_from_slice(&fl[..nn]);
    out
}

/// The stabilization defects `d = u_N - sum_J Psi_J(X_N) u_J` of the patch's
/// particles (m) with its current shape functions, per group (lanes), from the
/// global nodal displacements `u`.
pub(crate) fn patch_defects(patch: &Patch, u: &[Vec3]) -> Vec<[Lanes; 3]> {
    let mut ul = [[0.0; 3]; MAX_NODES];
    for (k, &n) in patch.nodes.iter().enumerate() {
        ul[k] = u[n as usize];
    }
    let stencils = &patch.basis.stencils;
    (0..patch.state.len()).map(|g| group_defect(&stencils.group(g), &ul, g, patch.particle_count())).collect()
}

/// The displacement gradient `H` and its rate `Hdot` at the 8 particles of a
/// group (lanes) into `scratch.h` and `scratch.hd`, from the group's columns
/// `cols` and the patch's nodal displacements `ul` and velocities `vl`.
/// With the group's `H` of the last step (`h_prev`), `H_{n+1} = H_n + dt Hdot`
/// (as `u^{n+1} = u^n + dt v`) halves the work, and the nine components of
/// `Hdot` accumulate at once (nine independent chains keep the floating-point
/// units busy; one direction at a time waited on latency); otherwise both are
/// summed from the nodes. Inlined into both builds of the kernel (portable and
/// AVX-512).
#[inline(always)]
fn group_gradients(
    cols: &Group,
    ul: &[Vec3; MAX_NODES],
    vl: &[Vec3; MAX_NODES],
    h_prev: Option<&[[Lanes; 3]; 3]>,
    dt: f64,
    scratch: &mut KernelScratch,
) {
    if let Some(h_prev) = h_prev {
        // One gradient direction at a time: its three sums (six AVX2
        // registers) stay in registers over the nodes instead of spilling all
        // nine; each sum takes the same terms in the same order either way.
        for j in 0..3 {
            let mut sd = [[0.0; 8]; 3];
            for (gk, &k) in cols.grad.chunks_exact(3).zip(cols.node) {
                let (gr, vk) = (&gk[j], &vl[k as usize]);
                for i in 0..3 {
                    for q in 0..8 {
                        sd[i][q] = madd(vk[i], gr[q], sd[i][q]);
                    }
                }
            }
            for i in 0..3 {
                let hn = &h_prev[i][j];
                scratch.h[i][j] = std::array::from_fn(|q| madd(dt, sd[i][q], hn[q]));
                scratch.hd[i][j] = sd[i];
            }
        }
    } else {
        for j in 0..3 {
            let mut sh = [[0.0; 8]; 3];
            let mut sd = [[0.0; 8]; 3];
            for (gk, &k) in cols.grad.chunks_exact(3).zip(cols.node) {
                let (gr, uk, vk) = (&gk[j], &ul[k as usize], &vl[k as usize]);
                for i in 0..3 {
                    for q in 0..8 {
                        sh[i][q] = madd(uk[i], gr[q], sh[i][q]);
                        sd[i][q] = madd(vk[i], gr[q], sd[i][q]);
                    }
                }
            }
            for i in 0..3 {
                scratch.h[i][j] = sh[i];
                scratch.hd[i][j] = sd[i];
            }
        }
    }
}

/// `x_N - sum_J Psi_J(X_N) x_J` at group `g`'s particles (lanes; padding lanes
/// 0; the group's columns `cols`) for a nodal field `x` over the patch's
/// nodes, `np` particles in the patch: the stabilization defect for the
/// displacements, its rate for the velocities.
#[inline(always)]
fn group_defect(cols: &Group, x: &[Vec3; MAX_NODES], g: usize, np: usize) -> [Lanes; 3] {
    own_minus(x, &value_sums(cols, x), g, np)
}

/// `sum_J Psi_J(X_N) x_J` at a group's particles (lanes) over its columns
/// `cols`. (Its own function, returning the sums by value: with the sums
/// borrowed in the same function the loop kept them in memory and ran scalar;
/// on the bars, k = 6, the defect sums took 26 % of the kernel's samples
/// instead of 10 %.)
#[inline(always)]
fn value_sums(cols: &Group, x: &[Vec3; MAX_NODES]) -> [Lanes; 3] {
    let mut s = [[0.0; 8]; 3];
    for (pk, &k) in cols.psi.iter().zip(cols.node) {
        let xk = &x[k as usize];
        for i in 0..3 {
            for q in 0..8 {
                s[i][q] = madd(xk[i], pk[q], s[i][q]);
            }
        }
    }
    s
}

/// `x_N - s_N` at group `g`'s particles (lanes; padding lanes 0) for a nodal
/// field `x` and its stencil sums `s = sum_J Psi_J(X_N) x_J`, summed densely
/// ([`group_defect`]) or through the symmetry.
#[inline(always)]
fn own_minus(x: &[Vec3], s: &[Lanes; 3], g: usize, np: usize) -> [Lanes; 3] {
    std::array::from_fn(|i| std::array::from_fn(|q| if 8 * g + q < np { x[8 + 8 * g + q][i] - s[i][q] } else { 0.0 }))
}

/// The patch kernel's working arrays, made once per thread (`PATCH_SCRATCH`
/// in `simulation/step.rs`; not per patch: zeroed for every patch, memset
/// was 5 % of `bench --particles 4`'s samples); each patch overwrites what
/// it reads.
pub(crate) struct PatchScratch {
    /// The point kernel's scratch.
    pub kernel: KernelScratch,
    /// Each group's point kinematics, from the first pass to the others.
    kin: [Kinematics; MAX_GROUPS],
    /// The symmetric path's stencil sums of the velocities.
    sums_v: StencilSums,
    /// The symmetric path's stencil sums of the displacements.
    sums_u: StencilSums,
    /// The symmetric path's weighted nominal stresses, per group.
    pw_all: [[[Lanes; 3]; 3]; MAX_GROUPS],
    /// The symmetric path's stabilization tractions, per group.
    t_all: [[Lanes; 3]; MAX_GROUPS],
}

impl Default for PatchScratch {
    fn default() -> Self {
        PatchScratch {
            kernel: KernelScratch::default(),
            kin: [Kinematics::default(); MAX_GROUPS],
            sums_v: StencilSums::default(),
            sums_u: StencilSums::default(),
            pw_all: [[[[0.0; 8]; 3]; 3]; MAX_GROUPS],
            t_all: [[[0.0; 8]; 3]; MAX_GROUPS],
        }
    }
}

/// The symmetric path's stencil sums of one nodal field over all groups.
#[derive(Default)]
struct StencilSums {
    /// `sum_J x_J (x) grad Psi_J` per group.
    grads: [[[Lanes; 3]; 3]; MAX_GROUPS],
    /// `sum_J Psi_J x_J` per group.
    sums: [[Lanes; 3]; MAX_GROUPS],
}

/// Adds one group's nodal forces `f_k = sum_q (pw_q grad_k,q - Psi_k,q t_q)` to
/// the lane accumulators `fll` (the group's columns `cols`, nominal stress `pw`,
/// stabilization traction `t`).
#[inline(always)]
fn accumulate_forces(cols: &Group, pw: &[[Lanes; 3]; 3], t: &[Lanes; 3], fll: &mut [[Lanes; 3]; MAX_NODES]) {
    // Half a group (4 lanes, one AVX2 register) at a time, so that its
    // stresses and tractions stay in registers over the nodes; each lane's
    // sum takes the same terms in the same order either way.
    for half in [0, 4] {
        let p: [[[f64; 4]; 3]; 3] =
            std::array::from_fn(|i| std::array::from_fn(|j| std::array::from_fn(|q| pw[i][j][half + q])));
        let th: [[f64; 4]; 3] = std::array::from_fn(|i| std::array::from_fn(|q| t[i][half + q]));
        for ((gk, pk), &k) in cols.grad.chunks_exact(3).zip(cols.psi).zip(cols.node) {
            let fk = &mut fll[k as usize];
            for i in 0..3 {
                let acc = &mut fk[i];
                for q in 0..4 {
                    let a = &mut acc[half + q];
                    *a = madd(p[i][0][q], gk[0][half + q], *a);
                    *a = madd(p[i][1][q], gk[1][half + q], *a);
                    *a = madd(p[i][2][q], gk[2][half + q], *a);
                    *a = madd(-pk[half + q], th[i][q], *a);
                }
            }
        }
    }
}

/// Most particle groups of a patch.
const MAX_GROUPS: usize = (MAX_PER_AXIS * MAX_PER_AXIS * MAX_PER_AXIS).div_ceil(8);

/// One group's point kinematics, kept from the first pass to the others.
#[derive(Clone, Copy, Default)]
struct Kinematics {
    de: [Lanes; 6],
    om: [Lanes; 3],
    cof: [[Lanes; 3]; 3],
    /// The stabilization defect's rate `d_dot` (m/s).
    dd: [Lanes; 3],
    jacobians: PointJacobians,
}
