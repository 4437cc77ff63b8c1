//! An SPG patch: the particles of one enriched element (METHOD.md section 4), their
//! GMF shape functions over the element's corner nodes and particles, their material
//! state, and their share of the lumped masses (Eq. 22).

use super::stencils::Stencils;
use super::symmetry::Symmetry;
use super::visibility::visible;
use crate::element::kernel::{GaussState, Lanes};
use crate::element::{NODE_XI, shape_functions};
use crate::math::{self, Vec3};
use crate::meshfree::{Prior, gmf};
use crate::scenario::{EnrichmentParams, MassRule, PriorKind};
use std::sync::Arc;

/// Largest particle count per axis.
pub(crate) const MAX_PER_AXIS: usize = 4;
/// Largest node count of a patch: 8 corners and 4^3 particles.
pub(crate) const MAX_NODES: usize = 8 + MAX_PER_AXIS * MAX_PER_AXIS * MAX_PER_AXIS;

/// One enriched element.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct Patch {
    /// The element it replaces.
    pub element: u32,
    /// Global node indices: the 8 corners, then the particles.
    pub nodes: Vec<u32>,
    /// Reference positions of `nodes` (m).
    pub x0: Vec<Vec3>,
    /// Isoparametric coordinates of the particles in the element.
    pub xi: Vec<Vec3>,
    /// Reference volume of each particle (m^3).
    pub volume: f64,
    /// Reference particle spacing (m).
    pub spacing: f64,
    /// Particle state (stress, plastic strain) in groups of 8 lanes (the last
    /// group padded): particle `p` is lane `p % 8` of group `p / 8`.
    pub state: Vec<GaussState>,
    /// Displacement gradient `H = F - I` at the particles after the last step, per
    /// group (lanes): the kernel advances it by `dt Hdot` instead of summing
    /// `u (x) grad Psi` again. Valid only while `h_valid`.
    pub h: Vec<[[Lanes; 3]; 3]>,
    /// Whether `h` matches the current displacements (false after the shape
    /// functions change).
    pub h_valid: bool,
    /// Particle volumes in the same groups, 0 in padding lanes.
    pub dv0: Vec<Lanes>,
    /// Shape functions, masses and stable step: shared with the uncut patches
    /// of elements of the same shape, rebuilt when a crack cuts this one.
    pub basis: Basis,
    /// Crack triangles cutting the element (reference coordinates).
    pub cracks: Vec<[Vec3; 3]>,
    /// The defect the stabilization acts on (m), per group (lanes, 3
    /// components): `d_N = u_N - sum_J Psi_J(X_N) u_J` when the patch is made,
    /// then advanced by `dt d_dot` each step (as `u^{n+1} = u^n + dt v`), so a
    /// crack's new shape functions do not change it and a cut stores no
    /// stabilization energy (METHOD.md 8.2). Valid only while `defect_valid`.
    pub defect: Vec<[Lanes; 3]>,
    /// Whether `defect` has been set (false until the kernel or a cut first
    /// computes it from the displacements).
    pub defect_valid: bool,
    /// `State::structure_version` when the shape functions were last built: what
    /// depends on them (crack-face stencils) is current while it stays.
    pub revision: u64,
}

/// A quadrature point on a particle's cell face.
struct FacePoint {
    /// Its reference position (m).
    xf: Vec3,
    /// Its share of the face's outward area vector (m^2).
    da: Vec3,
    /// The element's trilinear shape functions there.
    sf: [f64; 8],
    /// Whether it lies on the element's own boundary.
    on_boundary: bool,
}

/// [`MassRule::Cells`]: the weight of a cell's particle, as a fraction of the
/// cell's volume. With [`CELL_MASS_FACE`] on each of the 24 face points (2x2
/// Gauss points a face, at `+-1/sqrt 3` of the half-widths) the rule
/// integrates every cubic exactly over a box cell: 1 and `x^2` fix the two
/// weights, and the odd terms vanish by symmetry.
const CELL_MASS_CENTRE: f64 = 0.4;

/// [`MassRule::Cells`]: the weight of each of a cell's 24 face points.
const CELL_MASS_FACE: f64 = 0.025;

/// One particle's part of [`Patch::build_shape_functions`].
struct ParticleCell {
    /// Shape functions of the patch's nodes at the particle.
    psi: Vec<f64>,
    /// Each node's shape function averaged over the cell by the mass rule
    /// (`int_cell Psi_J dV / V_N`; at the particle alone for Eq. 22).
    mass_psi: Vec<f64>,
    /// `int_{dOmega_N} Psi_J n dA` over the particle's cell, per node (m^2).
    flux: Vec<Vec3>,
    /// The cell's volume (m^3).
    volume: f64,
    /// Whether any of its points fell back to Shepard functions.
    shepard: bool,
}

/// What a patch's shape functions give, fixed while its reference shape is and
/// no crack cuts it: reused for every element of the same shape (a generated mesh
/// has few shapes), which saves the GMF solves and lets patches share tables.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct Basis {
    /// Shape functions and smoothed gradients at the particles, with the 8
    /// particles of a group as lanes (padding lanes 0), each group over the
    /// nodes its particles see: in an uncut patch every node (Gaussian prior),
    /// in a cut one about half. Lanes let the kernel vectorise like the
    /// hexahedron's. Shared (`Arc`) by the uncut patches of elements of the
    /// same shape, so the kernel streams one table through the cache instead
    /// of one per patch.
    pub stencils: Arc<Stencils>,
    /// The tables' mirror-symmetric form, for an uncut box patch with an even
    /// particle count per axis: the kernel then sums its stencils through it
    /// (METHOD.md 8.2, "The kernel's symmetric path").
    pub symmetry: Option<Arc<Symmetry>>,
    /// Reference volume of each particle's cell (m^3).
    pub cell_volume: Vec<f64>,
    /// The patch's Eq. 22 mass on each local node (kg).
    pub mass: Vec<f64>,
    /// Particles whose shape functions fell back to Shepard functions.
    pub shepard_points: usize,
    /// Nodes dropped from the approximation for a negligible mass (next to cracks).
    pub weak_nodes: usize,
    /// Critical time step of the patch alone in its reference state (s), from the
    /// largest eigenvalue of `M^-1 K` (power iteration, `Patch::stable_step`).
    pub dt_critical: f64,
    /// Stabilization stiffness per particle (N/m).
    pub stab_k: f64,
    /// Stabilization damping per particle (N s/m).
    pub stab_c: f64,
}

/// The lattice indices `[i, j, k]` of an element's `n^3` particles, in particle
/// order: for even `n` by mirror orbits (group `o` of 8 particles is orbit `o`,
/// lane `t` its member mirrored by `t`, bit `b` flipping axis `b`: the layout
/// of the kernel's symmetric path, `super::symmetry`), for odd `n` row by row.
pub(crate) fn lattice_order(n: usize) -> Vec<[usize; 3]> {
    if n % 2 == 1 {
        return (0..n * n * n).map(|p| [p % n, (p / n) % n, p / (n * n)]).collect();
    }
    let h = n / 2;
    let flip = |i: usize, t: usize, b: usize| if t >> b & 1 == 1 { n - 1 - i } else { i };
    (0..h * h * h)
        .flat_map(|o| {
            let r = [o % h, (o / h) % h, o / (h * h)];
            (0..8).map(move |t| std::array::from_fn(|b| flip(r[b], t, b)))
        })
        .collect()
}

/// An element's shape and size for [`Basis`] reuse: the particle count per axis,
/// its size `ln cbrt(V)` in steps of 2^-36 (offset so that round sizes such as 1
/// or 0.5 sit between steps, not on a rounding edge where round-off would split
/// them), and its corners relative to corner 0 in units of `2^-40` of the size.
/// Elements equal up to round-off of their coordinates match (or, rarely, miss:
/// then the basis is built again); elements of one shape but different sizes do
/// not, since gradients, volumes, masses and steps scale with the size.
pub(crate) type BasisKey = (usize, i64, [[i64; 3]; 7]);

/// The [`BasisKey`] of an element with corners `x`, volume `volume` (m^3) and `n`
/// particles per axis.
pub(crate) fn basis_key(x: &[Vec3; 8], volume: f64, n: usize) -> BasisKey {
    let size = math::cbrt(volume);
    let unit = size * (-40f64).exp2();
    let corners = std::array::from_fn(|a| std::array::from_fn(|c| ((x[a + 1][c] - x[0][c]) / unit).round() as i64));
    (n, (math::ln(volume) / 3.0 * 36f64.exp2() + 0.37).round() as i64, corners)
}

impl Patch {
    /// This patch's [`Basis`] (its shape functions must be built): the tables
    /// are shared, not copied.
    pub fn basis(&self) -> Basis {
        self.basis.clone()
    }

    /// Takes the shape functions, masses and step of `b`, built for an element of
    /// the same [`BasisKey`], instead of building them.
    pub fn use_basis(&mut self, b: &Basis) {
        let groups = self.particle_count().div_ceil(8);
        self.h = vec![[[[0.0; 8]; 3]; 3]; groups];
        self.h_valid = false;
        self.basis = b.clone();
        for (p, &v) in b.cell_volume.iter().enumerate() {
            self.dv0[p / 8][p % 8] = v;
        }
    }

    /// Number of particles.
    pub fn particle_count(&self) -> usize {
        self.nodes.len() - 8
    }

    /// Global node index of particle `p`.
    pub fn particle_node(&self, p: usize) -> u32 {
        self.nodes[8 + p]
    }

    /// Reference position of particle `p` (m).
    pub fn particle_x0(&self, p: usize) -> Vec3 {
        self.x0[8 + p]
    }

    /// Effective plastic strain of particle `p` (-).
    pub fn particle_plastic_strain(&self, p: usize) -> f64 {
        self.state[p / 8].eps_p[p % 8]
    }

    /// Cauchy stress of particle `p` (Voigt `[xx, yy, zz, xy, yz, zx]`).
    pub fn particle_stress(&self, p: usize) -> [f64; 6] {
        let g = &self.state[p / 8];
        std::array::from_fn(|c| g.stress[c][p % 8])
    }

    /// Reference volume of particle `p`'s cell (m^3).
    pub fn cell_volume(&self, p: usize) -> f64 {
        self.basis.cell_volume[p]
    }

    /// Displacement gradient `H = F - I` at particle `p` after the last step
    /// (`None` before the kernel has run on the current shape functions).
    pub fn displacement_gradient(&self, p: usize) -> Option<math::Mat3> {
        let h = self.h.get(p / 8)?;
        Some(std::array::from_fn(|i| std::array::from_fn(|j| h[i][j][p % 8])))
    }

    /// Shape function `Psi_k` of local node `k` at particle `p`.
    pub fn psi(&self, p: usize, k: usize) -> f64 {
        self.basis.stencils.value(p, k)
    }

    /// A patch for an element with corner nodes `corners` at reference positions
    /// `corner_x0` and reference volume `element_volume`, `n` particles per axis whose
    /// global node indices start at `first_particle`. Shape functions are not built yet.
    pub fn new(
        element: u32,
        corners: &[u32; 8],
        corner_x0: &[Vec3; 8],
        element_volume: f64,
        n: usize,
        first_particle: u32,
    ) -> Self {
        let np = n * n * n;
        let mut nodes: Vec<u32> = corners.to_vec();
        let mut x0: Vec<Vec3> = corner_x0.to_vec();
        let mut xi = Vec::with_capacity(np);
        for [i, j, k] in lattice_order(n) {
            let c = [i, j, k].map(|m| -1.0 + (2 * m + 1) as f64 / n as f64);
            let sf = shape_functions(c);
            let mut p = [0.0; 3];
            for a in 0..8 {
                p = math::add(p, math::scale(corner_x0[a], sf[a]));
            }
            nodes.push(first_particle + xi.len() as u32);
            x0.push(p);
            xi.push(c);
        }
        let volume = element_volume / np as f64;
        let groups = np.div_ceil(8);
        let mut dv0 = vec![[0.0; 8]; groups];
        for p in 0..np {
            dv0[p / 8][p % 8] = volume;
        }
        Patch {
            element,
            nodes,
            x0,
            xi,
            volume,
            spacing: math::cbrt(volume),
            state: vec![GaussState::default(); groups],
            h: Vec::new(),
            h_valid: false,
            dv0,
            basis: Basis {
                cell_volume: Vec::with_capacity(np),
                mass: vec![0.0; 8 + np],
                dt_critical: f64::INFINITY,
                ..Basis::default()
            },
            cracks: Vec::new(),
            defect: vec![[[0.0; 8]; 3]; groups],
            defect_valid: false,
            revision: 0,
        }
    }

    /// The GMF prior of this patch.
    pub fn prior(&self, p: &EnrichmentParams) -> Prior {
        match p.prior {
            PriorKind::Gaussian => Prior::Gaussian { beta: p.gamma / (self.spacing * self.spacing) },
            PriorKind::Spline => Prior::Spline { support: p.support_factor * self.spacing },
            PriorKind::Uniform => Prior::Uniform,
        }
    }

    /// (Re)builds every particle's shape functions over the nodes it can see past
    /// the crack triangles, and the patch's lumped masses `M_I = int rho Psi_I dV` by
    /// `params.mass` (Eq. 22, `sum_N rho Psi_I(X_N) V_N`, by default).
    ///
    /// Gradients are smoothed over each particle's cell (stabilized conforming nodal
    /// integration, Chen et al. 2001): `grad Psi_J(X_N) = 1/V_N int_{dOmega_N} Psi_J n dA`
    /// over the cell `xi_N +- 1/n` of the isoparametric lattice, 2x2 Gauss points per
    /// cell face. Plain point gradients violate the integration constraint
    /// `sum_N V_N grad Psi_J = int_{dOmega} Psi_J n dA` (a uniform stress left interior
    /// particles ~20 % out of balance); the smoothed ones satisfy it (interior cell
    /// faces cancel), stay symmetric (same gradient for strain and force), and are
    /// exact for linear fields. On the element's own faces the GMF functions are the
    /// hexahedron's (weak Kronecker-delta), so the trilinear ones are used there. `V_N`
    /// is the cell's volume by the same quadrature.
    pub fn build_shape_functions(&mut self, params: &EnrichmentParams, density: f64) -> Result<(), String> {
        let prior = self.prior(params);
        let n = math::cbrt(self.particle_count() as f64).round() as usize;
        let nn = self.nodes.len();
        let groups = self.particle_count().div_ceil(8);
        self.h = vec![[[[0.0; 8]; 3]; 3]; groups];
        self.h_valid = false;
        let mut psi = vec![[0.0; 8]; groups * nn];
        let mut grad = vec![[0.0; 8]; groups * nn * 3];
        self.basis.shepard_points = 0;
        self.basis.cell_volume.clear();
        let cells = self.particle_cells(n, prior, params.mass)?;
        // The shape functions the masses integrate, in the layout of `psi`.
        let mut mass_psi = vec![[0.0; 8]; groups * nn];
        for (p, cell) in cells.into_iter().enumerate() {
            if cell.shepard {
                self.basis.shepard_points += 1;
            }
            let volume = cell.volume;
            self.basis.cell_volume.push(volume);
            let (g, q) = (p / 8, p % 8);
            for k in 0..nn {
                let gk = math::scale(cell.flux[k], 1.0 / volume);
                psi[g * nn + k][q] = cell.psi[k];
                mass_psi[g * nn + k][q] = cell.mass_psi[k];
                for j in 0..3 {
                    grad[(g * nn + k) * 3 + j][q] = gk[j];
                }
            }
        }
        for p in 0..self.particle_count() {
            self.dv0[p / 8][p % 8] = self.basis.cell_volume[p];
        }
        self.lump_masses(density, &mass_psi);
        self.prune_weak_nodes(density, &mut psi, &mut grad, &mut mass_psi);
        let uncut = self.cracks.is_empty();
        self.basis.symmetry = uncut.then(|| Symmetry::find(n, &self.x0, &psi, &grad)).flatten().map(Arc::new);
        self.basis.stencils = Arc::new(Stencils::from_dense(&psi, &grad, nn, groups));
        Ok(())
    }

    /// Orders the particles by the nodes they see past the cracks (a stable
    /// sort of their visibility, node by node), so that the groups of 8 of a
    /// cut patch lie on one side of its cracks wherever the counts allow and
    /// their stencils ([`Stencils`]) hold that side's nodes alone: a crack
    /// through the element halves them. Moves the particles' positions and
    /// state; their global nodes stay, so the caller moves the nodal data
    /// (`order[i]`: the particle now `i` was `order[i]`). `None` when the
    /// order is kept. Shape functions must be built again after it.
    pub fn order_by_visibility(&mut self) -> Option<Vec<usize>> {
        let np = self.particle_count();
        let masks: Vec<Vec<bool>> = (0..np).map(|p| self.seen_from(self.x0[8 + p])).collect();
        let mut order: Vec<usize> = (0..np).collect();
        order.sort_by(|&a, &b| masks[a].cmp(&masks[b]));
        if order.iter().enumerate().all(|(i, &p)| i == p) {
            return None;
        }
        let x0: Vec<Vec3> = order.iter().map(|&p| self.x0[8 + p]).collect();
        self.x0.splice(8.., x0);
        self.xi = order.iter().map(|&p| self.xi[p]).collect();
        let (state, defect) = (self.state.clone(), self.defect.clone());
        for (p, &o) in order.iter().enumerate() {
            let (g, q, go, qo) = (p / 8, p % 8, o / 8, o % 8);
            for c in 0..6 {
                self.state[g].stress[c][q] = state[go].stress[c][qo];
            }
            self.state[g].eps_p[q] = state[go].eps_p[qo];
            for i in 0..3 {
                self.defect[g][i][q] = defect[go][i][qo];
            }
        }
        Some(order)
    }

    /// Every particle's shape functions at its position, and the flux
    /// `int_{dOmega_N} Psi_J n dA` and volume of its cell (see
    /// [`Self::build_shape_functions`]); `n` particles per axis. In parallel
    /// (a cut patch is rebuilt inside the step), gathered in particle order, so
    /// the sums do not depend on the thread count.
    ///
    /// Each GMF solve is made once: a face point inside the element is shared by
    /// the two cells on either side of it, and when both particles see the same
    /// nodes (always, unless a crack hides some from one of them) its functions
    /// are the same, bit for bit (the same point and node set), so they are
    /// solved for once. That halves the solves of an uncut patch (n = 4: 640
    /// instead of 1216); each particle's visibility is tested once, not per point.
    fn particle_cells(&self, n: usize, prior: Prior, mass: MassRule) -> Result<Vec<ParticleCell>, String> {
        use crate::par::*;
        let nn = self.nodes.len();
        let np = self.particle_count();
        let particles: Vec<usize> = (0..np).collect();
        // The nodes each particle sees, and one id per distinct set.
        let masks: Vec<Vec<bool>> = particles.par_iter().map(|&p| self.seen_from(self.x0[8 + p])).collect();
        let mut mask_id = vec![0; np];
        for p in 1..np {
            mask_id[p] = (0..p).find(|&o| mask_id[o] == o && masks[o] == masks[p]).unwrap_or(p);
        }
        let faces: Vec<Vec<FacePoint>> = particles.par_iter().map(|&p| self.face_points(p, n)).collect();
        // The solves: each particle's own point, then its cell's inner face
        // points, a point with the same position and node set as an earlier
        // one taking that one's solve.
        let mut solves: Vec<(Vec3, usize, bool)> = Vec::new();
        let mut own = Vec::with_capacity(np);
        let mut at_face: Vec<Vec<usize>> = Vec::with_capacity(np);
        let mut index = std::collections::HashMap::new();
        for p in 0..np {
            own.push(solves.len());
            solves.push((self.x0[8 + p], p, false));
            at_face.push(
                faces[p]
                    .iter()
                    .map(|f| {
                        if f.on_boundary {
                            return usize::MAX;
                        }
                        *index.entry((f.xf.map(f64::to_bits), mask_id[p])).or_insert_with(|| {
                            solves.push((f.xf, p, true));
                            solves.len() - 1
                        })
                    })
                    .collect(),
            );
        }
        let solved: Vec<Result<(Vec<f64>, bool), String>> = solves
            .par_iter()
            .map(|&(x, p, face)| {
                let mut psi = vec![0.0; nn];
                let mut shepard = 0;
                self.eval_seen(x, &masks[p], None, prior, &mut psi, &mut shepard).map_err(|e| {
                    let what = if face { " cell face" } else { "" };
                    format!("element {}: particle {p}{what}: {e}", self.element + 1)
                })?;
                Ok((psi, shepard > 0))
            })
            .collect();
        let mut psi_face = vec![0.0; nn];
        let mut cells = Vec::with_capacity(np);
        for p in 0..np {
            let (psi_at, mut shepard) = solved[own[p]].clone()?;
            let mut flux = vec![[0.0; 3]; nn];
            let mut volume = 0.0;
            // The mass rule's weights, as fractions of the cell's volume.
            let (w_own, w_face) = match mass {
                MassRule::Nodal => (1.0, 0.0),
                MassRule::Cells => (CELL_MASS_CENTRE, CELL_MASS_FACE),
            };
            let mut mass_psi: Vec<f64> = psi_at.iter().map(|&v| w_own * v).collect();
            for (f, &s) in faces[p].iter().zip(&at_face[p]) {
                let psi = if s == usize::MAX {
                    let mut none = 0;
                    self.eval_seen(f.xf, &masks[p], Some(&f.sf), prior, &mut psi_face, &mut none)?;
                    &psi_face
                } else {
                    let (psi, fell_back) = solved[s].as_ref().map_err(|e| e.clone())?;
                    shepard |= *fell_back;
                    psi
                };
                for k in 0..nn {
                    if psi[k] != 0.0 {
                        flux[k] = math::add(flux[k], math::scale(f.da, psi[k]));
                        if w_face != 0.0 {
                            mass_psi[k] += w_face * psi[k];
                        }
                    }
                }
                volume += math::dot(f.xf, f.da) / 3.0;
            }
            cells.push(ParticleCell { psi: psi_at, mass_psi, flux, volume, shepard });
        }
        Ok(cells)
    }

    /// The 24 quadrature points of particle `p`'s cell faces (`n` particles per
    /// axis): 2x2 Gauss points on each face, faces by axis and side.
    fn face_points(&self, p: usize, n: usize) -> Vec<FacePoint> {
        let corners: [Vec3; 8] = std::array::from_fn(|a| self.x0[a]);
        let g = 0.577_350_269_189_625_8;
        let c = self.xi[p];
        let h = 1.0 / n as f64;
        let mut out = Vec::with_capacity(24);
        for axis in 0..3 {
            for side in [-1.0, 1.0] {
                let (t1, t2) = ((axis + 1) % 3, (axis + 2) % 3);
                for (s1, s2) in [(-g, -g), (g, -g), (g, g), (-g, g)] {
                    let mut xi = c;
                    xi[axis] += side * h;
                    xi[t1] += s1 * h;
                    xi[t2] += s2 * h;
                    // Area vector: (dX/dxi_t1 x dX/dxi_t2) h^2, oriented outward.
                    let jac = crate::element::hex8::jacobian(&corners, xi);
                    let d1 = [jac[0][t1], jac[1][t1], jac[2][t1]];
                    let d2 = [jac[0][t2], jac[1][t2], jac[2][t2]];
                    let da = math::scale(math::cross(d1, d2), side * h * h);
                    let sf = shape_functions(xi);
                    let mut xf = [0.0; 3];
                    for a in 0..8 {
                        xf = math::add(xf, math::scale(corners[a], sf[a]));
                    }
                    let on_boundary = (xi[axis].abs() - 1.0).abs() < 1e-12;
                    out.push(FacePoint { xf, da, sf, on_boundary });
                }
            }
        }
        out
    }

    /// Which of the patch's nodes `from` sees past its crack triangles.
    fn seen_from(&self, from: Vec3) -> Vec<bool> {
        self.x0.iter().map(|xk| visible(from, *xk, &self.cracks)).collect()
    }

    /// Shape functions of the patch's nodes at `x` over the nodes `seen` marks:
    /// the trilinear ones when `x` is on the element's boundary (`boundary` holds
    /// them; unseen corners dropped and the rest renormalised), GMF otherwise.
    /// `shepard` counts fallbacks.
    fn eval_seen(
        &self,
        x: Vec3,
        seen: &[bool],
        boundary: Option<&[f64; 8]>,
        prior: Prior,
        out: &mut [f64],
        shepard: &mut usize,
    ) -> Result<(), String> {
        out.iter_mut().for_each(|v| *v = 0.0);
        if let Some(sf) = boundary {
            let mut sum = 0.0;
            for a in 0..8 {
                if seen[a] {
                    out[a] = sf[a];
                    sum += sf[a];
                }
            }
            if sum > 0.0 {
                out[..8].iter_mut().for_each(|v| *v /= sum);
            }
            return Ok(());
        }
        let mut nodes = Vec::with_capacity(self.nodes.len());
        let mut pos = Vec::with_capacity(self.nodes.len());
        for (k, xk) in self.x0.iter().enumerate() {
            if seen[k] {
                nodes.push(k);
                pos.push(*xk);
            }
        }
        let s = gmf(&pos, x, prior).map_err(|e| e.to_string())?;
        if s.shepard {
            *shepard += 1;
        }
        for (i, &k) in nodes.iter().enumerate() {
            out[k] = s.psi[i];
        }
        Ok(())
    }

    /// The `(node, shape function)` pairs of the approximation at `x` (non-zero
    /// ones); empty if it cannot be evaluated there.
    pub fn weights_at(&self, x: Vec3, params: &EnrichmentParams) -> Vec<(u32, f64)> {
        let mut psi = vec![0.0; self.nodes.len()];
        let mut shepard = 0;
        if self.eval_seen(x, &self.seen_from(x), None, self.prior(params), &mut psi, &mut shepard).is_err() {
            return Vec::new();
        }
        self.nodes.iter().zip(&psi).filter(|(_, p)| **p != 0.0).map(|(&n, &p)| (n, p)).collect()
    }

    /// Drops nodes whose Eq. 22 mass in this patch is below `WEAK_NODE` of a
    /// particle's (next to a crack a corner can be seen by a few particles only,
    /// with a tiny weight: its tiny mass against a normal stiffness took the stable
    /// step down a hundredfold). Each particle hands a dropped node's value and
    /// gradient to its own node, which keeps the partition of unity and the zero
    /// strain of a translation; linear reproduction is given up for those nodes.
    fn prune_weak_nodes(&mut self, density: f64, psi: &mut [Lanes], grad: &mut [Lanes], mass_psi: &mut [Lanes]) {
        const WEAK_NODE: f64 = 0.01;
        let nn = self.nodes.len();
        let limit = WEAK_NODE * density * self.volume;
        let weak: Vec<usize> = (0..nn).filter(|&k| self.basis.mass[k] > 0.0 && self.basis.mass[k] < limit).collect();
        if weak.is_empty() {
            return;
        }
        for p in 0..self.particle_count() {
            let (g, q) = (p / 8, p % 8);
            let own = 8 + p;
            for &k in &weak {
                if k == own {
                    continue;
                }
                let v = std::mem::replace(&mut psi[g * nn + k][q], 0.0);
                psi[g * nn + own][q] += v;
                let m = std::mem::replace(&mut mass_psi[g * nn + k][q], 0.0);
                mass_psi[g * nn + own][q] += m;
                for j in 0..3 {
                    let gk = std::mem::replace(&mut grad[(g * nn + k) * 3 + j][q], 0.0);
                    grad[(g * nn + own) * 3 + j][q] += gk;
                }
            }
        }
        self.lump_masses(density, mass_psi);
        self.basis.weak_nodes += weak.len();
    }

    /// The patch's lumped masses `M_I = sum_N rho V_N mass_psi_I(N)` (kg) from
    /// each particle's mass-rule shape functions (`mass_psi`, laid out as
    /// `psi`) and its cell's volume.
    fn lump_masses(&mut self, density: f64, mass_psi: &[Lanes]) {
        let nn = self.nodes.len();
        self.basis.mass.iter_mut().for_each(|m| *m = 0.0);
        for p in 0..self.particle_count() {
            let (g, q) = (p / 8, p % 8);
            for k in 0..nn {
                self.basis.mass[k] += density * mass_psi[g * nn + k][q] * self.basis.cell_volume[p];
            }
        }
    }

    /// The critical step `2 / sqrt(max eig(M^-1 K))` of the patch on its own: its
    /// linear-elastic stiffness (smoothed gradients, Lame constants `lambda`, `mu`)
    /// plus the stabilization, against its own lumped masses (a lower bound on the
    /// masses its nodes have in the body, so the estimate errs safe). 60 power
    /// iterations from a fixed start vector, so the result is reproducible.
    /// Recomputed whenever the shape functions change (cracks move masses around).
    pub fn stable_step(&self, lambda: f64, mu: f64) -> f64 {
        let nn = self.nodes.len();
        let np = self.particle_count();
        let mut x: Vec<Vec3> =
            (0..nn).map(|k| [1.0 + (k % 7) as f64, 1.0 + (k % 5) as f64, 1.0 + (k % 3) as f64]).collect();
        let mut y = vec![[0.0; 3]; nn];
        let mut eig = 0.0;
        for _ in 0..60 {
            y.iter_mut().for_each(|v| *v = [0.0; 3]);
            for p in 0..np {
                let (g, q) = (p / 8, p % 8);
                let group = self.basis.stencils.group(g);
                let columns = || group.node.iter().enumerate().map(|(c, &k)| (c, k as usize));
                let grad = |c: usize| [0, 1, 2].map(|j| group.grad[3 * c + j][q]);
                let mut h = [[0.0; 3]; 3];
                for (c, k) in columns() {
                    let gk = grad(c);
                    for i in 0..3 {
                        for j in 0..3 {
                            h[i][j] += x[k][i] * gk[j];
                        }
                    }
                }
                let tr = h[0][0] + h[1][1] + h[2][2];
                let mut sig = [[0.0; 3]; 3];
                for i in 0..3 {
                    for j in 0..3 {
                        sig[i][j] = mu * (h[i][j] + h[j][i]) + if i == j { lambda * tr } else { 0.0 };
                    }
                }
                let v = self.basis.cell_volume[p];
                for (c, k) in columns() {
                    let gk = grad(c);
                    for i in 0..3 {
                        y[k][i] += v * (sig[i][0] * gk[0] + sig[i][1] * gk[1] + sig[i][2] * gk[2]);
                    }
                }
                let mut d = x[8 + p];
                for (c, k) in columns() {
                    d = math::sub(d, math::scale(x[k], group.psi[c][q]));
                }
                y[8 + p] = math::add(y[8 + p], math::scale(d, self.basis.stab_k));
                for (c, k) in columns() {
                    y[k] = math::sub(y[k], math::scale(d, self.basis.stab_k * group.psi[c][q]));
                }
            }
            let mut norm2 = 0.0;
            for k in 0..nn {
                let inv = math::inverse_mass(self.basis.mass[k]);
                y[k] = math::scale(y[k], inv);
                norm2 += math::dot(y[k], y[k]);
            }
            let xn = x.iter().map(|v| math::dot(*v, *v)).sum::<f64>().sqrt();
            let yn = norm2.sqrt();
            if !(yn > 0.0) {
                return f64::INFINITY;
            }
            eig = yn / xn;
            for k in 0..nn {
                x[k] = math::scale(y[k], 1.0 / yn);
            }
        }
        2.0 / eig.sqrt()
    }

    /// Transfers the element's state to the particles (Eqs. 29-30): kinematics by
    /// the trilinear interpolation of the corners; stress and plastic strain first
    /// given to each corner from its closest Gauss point, then interpolated.
    pub fn transfer_state(&mut self, element_state: &GaussState) {
        for p in 0..self.particle_count() {
            let sf = shape_functions(self.xi[p]);
            let g = &mut self.state[p / 8];
            let q = p % 8;
            // Corner a's closest Gauss point is point a (same ordering as NODE_XI).
            debug_assert_eq!(NODE_XI.len(), 8);
            for c in 0..6 {
                g.stress[c][q] = (0..8).map(|a| sf[a] * element_state.stress[c][a]).sum();
            }
            g.eps_p[q] = (0..8).map(|a| sf[a] * element_state.eps_p[a]).sum();
        }
    }

    /// Mean effective plastic strain of the particles.
    pub fn mean_plastic_strain(&self) -> f64 {
        (0..self.particle_count()).map(|p| self.state[p / 8].eps_p[p % 8]).sum::<f64>() / self.particle_count() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube's corners moved by `shift`, in `NODE_XI` order.
    fn cube(shift: Vec3, stretch: f64) -> [Vec3; 8] {
        NODE_XI.map(|c| {
            [shift[0] + 0.5 * (c[0] + 1.0) * stretch, shift[1] + 0.5 * (c[1] + 1.0), shift[2] + 0.5 * (c[2] + 1.0)]
        })
    }

    fn built(x: &[Vec3; 8], n: usize) -> Patch {
        let volume = (x[6][0] - x[0][0]) * (x[6][1] - x[0][1]) * (x[6][2] - x[0][2]);
        let mut p = Patch::new(0, &[0, 1, 2, 3, 4, 5, 6, 7], x, volume, n, 8);
        p.build_shape_functions(&EnrichmentParams::default(), 7800.0).expect("builds");
        p
    }

    #[test]
    fn the_cell_mass_rule_integrates_cubics_over_a_box_cell() {
        // A box element, its particles' cells boxes too: the rule's points
        // (the particle, 0.4 of the cell's volume, and its 24 face points,
        // 0.025 each) against the exact integrals of monomials over the cell.
        let (lx, ly, lz) = (0.3, 0.5, 0.7);
        let x =
            NODE_XI.map(|c| [0.5 * (c[0] + 1.0) * lx + 0.1, 0.5 * (c[1] + 1.0) * ly - 0.2, 0.5 * (c[2] + 1.0) * lz]);
        let n = 4;
        let p = Patch::new(0, &[0, 1, 2, 3, 4, 5, 6, 7], &x, lx * ly * lz, n, 8);
        let half = [lx, ly, lz].map(|l| l / (2 * n) as f64);
        // Over [c - h, c + h]: int t^a dt.
        let exact_1d = |c: f64, h: f64, a: i32| ((c + h).powi(a + 1) - (c - h).powi(a + 1)) / (a + 1) as f64;
        for particle in [0, 21, 63] {
            let c = p.x0[8 + particle];
            let volume = 8.0 * half[0] * half[1] * half[2];
            let points: Vec<(Vec3, f64)> = std::iter::once((c, CELL_MASS_CENTRE))
                .chain(p.face_points(particle, n).into_iter().map(|f| (f.xf, CELL_MASS_FACE)))
                .collect();
            let rule = |e: [i32; 3]| {
                volume * points.iter().map(|(y, w)| w * (0..3).map(|j| y[j].powi(e[j])).product::<f64>()).sum::<f64>()
            };
            let exact = |e: [i32; 3]| (0..3).map(|j| exact_1d(c[j], half[j], e[j])).product::<f64>();
            for e in [[0, 0, 0], [1, 0, 0], [0, 2, 0], [1, 1, 0], [0, 1, 2], [3, 0, 0], [1, 1, 1], [0, 0, 3]] {
                let (r, x) = (rule(e), exact(e));
                assert!(
                    (r - x).abs() <= 1e-12 * x.abs().max(volume),
                    "particle {particle}, x^{e:?}: {r:e} against {x:e}"
                );
            }
            // Not a degree-4 rule: its x^4 is off (by the same centring, the error
            // is the pure fourth moment's).
            let (r, x) = (rule([4, 0, 0]), exact([4, 0, 0]));
            assert!((r - x).abs() > 1e-6 * x.abs(), "x^4 too: {r:e} {x:e}");
        }
    }

    #[test]
    fn cell_masses_give_the_corners_their_share_and_the_patch_a_longer_step() {
        // A jointed bars element at k = 6 (83.3 mm cube), n = 4, steel. The
        // reference: `int rho Psi_I dV` by a 24^3 midpoint rule over the element.
        let size = 0.5 / 6.0;
        let x = NODE_XI.map(|c| c.map(|v| 0.5 * (v + 1.0) * size));
        let volume = size * size * size;
        let density = 7850.0;
        let (e, nu) = (190e9f64, 0.3f64);
        let (lambda, mu) = (e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)), e / (2.0 * (1.0 + nu)));
        let build = |mass: MassRule| {
            let mut p = Patch::new(0, &[0, 1, 2, 3, 4, 5, 6, 7], &x, volume, 4, 8);
            let params = EnrichmentParams { mass, ..EnrichmentParams::default() };
            p.build_shape_functions(&params, density).expect("builds");
            p
        };
        let (nodal, cells) = (build(MassRule::Nodal), build(MassRule::Cells));
        let m = 24;
        let mut fine = vec![0.0; nodal.nodes.len()];
        for i in 0..m * m * m {
            let at = |k: usize| (k as f64 + 0.5) / m as f64 * size;
            let y = [at(i % m), at(i / m % m), at(i / (m * m))];
            for (k, w) in nodal.weights_at(y, &EnrichmentParams::default()) {
                fine[k as usize] += density * volume * w / (m * m * m) as f64;
            }
        }
        for (name, p) in [("nodal", &nodal), ("cells", &cells)] {
            let total: f64 = p.basis.mass.iter().sum();
            assert!((total - density * volume).abs() <= 1e-12 * density * volume, "{name}: {total} kg");
        }
        let corner = |masses: &[f64]| masses[..8].iter().sum::<f64>() / 8.0;
        let (cn, cc, cf) = (corner(&nodal.basis.mass), corner(&cells.basis.mass), corner(&fine));
        let mut held = nodal.clone();
        held.basis.mass = fine.clone();
        let (dt_n, dt_c, dt_f) =
            (nodal.stable_step(lambda, mu), cells.stable_step(lambda, mu), held.stable_step(lambda, mu));
        eprintln!(
            "corner mass: nodal {cn:.4e}, cells {cc:.4e}, fine {cf:.4e} kg; patch step {dt_n:.4e}, {dt_c:.4e}, {dt_f:.4e} s"
        );
        // Measured: 0.0070, 0.153 and 0.178 kg; 1.03, 4.41 and 4.70 us.
        assert!(cn < 0.1 * cf, "nodal corners {cn} kg");
        assert!((cc / cf - 1.0).abs() <= 0.2, "cell corners {cc} kg against {cf}");
        assert!((dt_c / dt_f - 1.0).abs() <= 0.1, "cells' step {dt_c} s against {dt_f}");
        assert!(dt_c > 4.0 * dt_n, "cells' step {dt_c} s, nodal {dt_n}");
    }

    #[test]
    fn elements_of_one_shape_share_a_key_and_their_shape_functions_agree() {
        // Far apart, so the coordinates round differently; the tables built from
        // each agree to round-off, which is what sharing one assumes.
        let (a, b) = (cube([0.0; 3], 1.0), cube([1234.5, -77.25, 3.0], 1.0));
        assert_eq!(basis_key(&a, 1.0, 3), basis_key(&b, 1.0, 3));
        assert_ne!(basis_key(&a, 1.0, 3), basis_key(&a, 1.0, 4));
        // Same shape, another size: gradients, volumes and masses differ.
        for scale in [2.0, 1.001] {
            let bigger = a.map(|p| p.map(|v| scale * v));
            assert_ne!(basis_key(&a, 1.0, 3), basis_key(&bigger, scale * scale * scale, 3), "scale {scale}");
        }
        assert_ne!(basis_key(&a, 1.0, 3), basis_key(&cube([0.0; 3], 1.001), 1.001, 3));
        // Volumes of one size up to round-off share a key, round ones included.
        for v in [1.0f64, 0.125, 3.7] {
            let near = v * (1.0 - f64::EPSILON);
            assert_eq!(basis_key(&a, v, 3).1, basis_key(&a, near, 3).1, "volume {v}");
        }
        let (pa, pb) = (built(&a, 3), built(&b, 3));
        let worst = |x: &[Lanes], y: &[Lanes]| {
            x.iter().zip(y).flat_map(|(u, v)| u.iter().zip(v).map(|(p, q)| (p - q).abs())).fold(0.0, f64::max)
        };
        let (sa, sb) = (&pa.basis.stencils, &pb.basis.stencils);
        assert_eq!(sa.node, sb.node, "the same columns");
        let (dpsi, dgrad) = (worst(&sa.psi, &sb.psi), worst(&sa.grad, &sb.grad));
        assert!(dpsi < 1e-10 && dgrad < 1e-8, "psi differs by {dpsi:e}, gradients by {dgrad:e} (1/m)");
        let dm = pa.basis.mass.iter().zip(&pb.basis.mass).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
        assert!(dm < 1e-10 * 7800.0, "masses differ by {dm:e} kg");
        // Taking the basis gives the same tables without building them.
        let mut pc = Patch::new(1, &[0, 1, 2, 3, 4, 5, 6, 7], &b, 1.0, 3, 8);
        pc.use_basis(&pa.basis());
        assert!(Arc::ptr_eq(&pc.basis.stencils, &pa.basis.stencils));
        assert_eq!(pc.basis.mass, pa.basis.mass);
        assert_eq!(pc.basis.cell_volume, pa.basis.cell_volume);
    }
}
