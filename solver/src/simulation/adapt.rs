//! h-adaptivity (METHOD.md section 4): elements whose damage (mean plastic strain of
//! their Gauss points, Eq. 28) reaches the threshold switch to SPG patches. The
//! switch transfers kinematics and internal variables (Eqs. 29-30), replaces the
//! element's lumped mass by the Eq. 22 masses (total mass is conserved exactly since
//! `sum Psi = 1`), and restores the momentum with a uniform velocity correction of
//! the new particles.

use super::{NO_PATCH, Simulation, SolverError};
use crate::element::shape_functions;
use crate::math::{self, Vec3};
use crate::spg::patch::{Basis, BasisKey, Patch, basis_key};

impl Simulation {
    /// Enriches every element past the adaptivity threshold; returns how many.
    pub(crate) fn adapt(&mut self) -> Result<usize, SolverError> {
        let p = &self.params.enrichment;
        if !p.enabled || !self.state.step.is_multiple_of(p.check_interval as u64) {
            return Ok(0);
        }
        let threshold = p.adapt_threshold;
        // A buffer kept between calls: checking allocates nothing.
        let mut due = std::mem::take(&mut self.adapt_due);
        due.clear();
        due.extend(
            (0..self.model.mesh.elements.len())
                .filter(|&e| self.state.patch_of[e] == NO_PATCH && self.element_plastic_strain(e) >= threshold),
        );
        if self.link.is_some() {
            return self.adapt_domains(due);
        }
        // Shape functions (the costly part) for the shapes not seen before, one
        // element of each (the first in element order) in parallel; every due
        // element then takes its shape's basis. The particles get their global
        // indices in element order, so the result does not depend on the thread
        // count. Installed one by one in that order.
        let count = due.len();
        let np = self.model.particles_per_axis.pow(3);
        let base = self.state.u.len();
        if count > 0 {
            let particles = (base - self.model.mesh.nodes.len() + count * np) as u64;
            let needed = crate::memory::estimate(self.model.mesh.elements.len() as u64, particles);
            let what = || format!("{count} more SPG patches ({particles} particles in all)");
            if let Err(reason) = crate::memory::check(what, needed, self.max_memory) {
                self.adapt_due = due;
                return Err(SolverError::Memory { reason, time: self.state.time });
            }
        }
        let result = if count > 0 {
            let keys: Vec<BasisKey> = due.iter().map(|&e| self.basis_key(e)).collect();
            let fresh: Vec<usize> =
                (0..count).filter(|&i| !keys[..i].contains(&keys[i]) && !self.bases.contains_key(&keys[i])).collect();
            let this = &*self;
            let built: Vec<Result<Basis, SolverError>> = {
                use crate::par::*;
                fresh.par_iter().map(|&i| this.prepare_patch(due[i], 0, None).map(|p| p.basis())).collect()
            };
            let stored = fresh.iter().zip(built).try_for_each(|(&i, b)| {
                b.map(|b| {
                    self.bases.insert(keys[i], b);
                })
            });
            stored.and_then(|()| {
                let scale = self.momentum_scale();
                (0..count).try_for_each(|i| {
                    let b = self.bases.get(&keys[i]);
                    let p = self.prepare_patch(due[i], (base + i * np) as u32, b)?;
                    self.install_patch(due[i], p, scale);
                    Ok(())
                })
            })
        } else {
            Ok(())
        };
        self.adapt_due = due;
        result?;
        if count > 0 {
            self.rebuild_assembly();
        }
        Ok(count)
    }

    /// Replaces element `e` by a patch of particles and rebuilds the assembly
    /// table (forces and the stable step are the caller's: the step's pass after
    /// adaptivity and crack growth, or [`Self::enrich_element`]).
    pub(crate) fn enrich(&mut self, e: usize) -> Result<(), SolverError> {
        let key = self.basis_key(e);
        if !self.bases.contains_key(&key) {
            let b = self.prepare_patch(e, 0, None)?.basis();
            self.bases.insert(key, b);
        }
        if self.link.is_some() {
            return Err(SolverError::Distributed {
                reason: "enriching one chosen element is for a whole model, not one domain of many".into(),
            });
        }
        let scale = self.momentum_scale();
        let b = self.bases.get(&key);
        let patch = self.prepare_patch(e, self.state.u.len() as u32, b)?;
        self.install_patch(e, patch, scale);
        self.rebuild_assembly();
        Ok(())
    }

    /// The body's momentum scale `sum m |v|` (kg m/s) over the nodes, summed
    /// exactly (over every domain's owned nodes, so every domain calls it
    /// together): what [`EnrichmentRecord::max_momentum_change`] is relative to.
    ///
    /// [`EnrichmentRecord::max_momentum_change`]: super::EnrichmentRecord::max_momentum_change
    pub(super) fn momentum_scale(&mut self) -> f64 {
        let owned = self.link.as_ref().map(|l| &l.plan.owned[..]);
        let mut sum = crate::exact::ExactSum::new();
        for (n, (m, v)) in self.state.mass.iter().zip(&self.state.v).enumerate() {
            if owned.is_none_or(|o| o[n]) {
                sum.add(m * math::norm(*v));
            }
        }
        if let Some(link) = &mut self.link {
            link.comm().sum_exact(&mut [&mut sum]);
        }
        sum.value()
    }

    /// The shape of element `e` for basis reuse.
    pub(super) fn basis_key(&self, e: usize) -> BasisKey {
        let x = self.model.mesh.element_coords(e);
        basis_key(&x, self.model.element_volume(e), self.model.particles_per_axis)
    }

    /// Builds the patch that replaces element `e` (particles from global node index
    /// `first` on), with the element's state transferred, and its shape functions
    /// taken from `basis` (built for an element of the same shape) or built.
    pub(super) fn prepare_patch(&self, e: usize, first: u32, basis: Option<&Basis>) -> Result<Patch, SolverError> {
        let n = self.model.particles_per_axis;
        let conn = self.model.mesh.elements[e];
        let corner_x0 = self.model.mesh.element_coords(e);
        let mut patch = Patch::new(e as u32, &conn, &corner_x0, self.model.element_volume(e), n, first);
        patch.transfer_state(&self.state.gauss[e]);
        if let Some(b) = basis {
            patch.use_basis(b);
            return Ok(patch);
        }
        let density = self.model.material.density;
        patch
            .build_shape_functions(&self.params.enrichment, density)
            .map_err(|reason| SolverError::Approximation { reason, time: self.state.time })?;
        let (mat, p) = (&self.model.material, &self.params.enrichment);
        patch.basis.stab_k = p.stabilization * (mat.lambda + 2.0 * mat.mu) * patch.volume / patch.spacing.powi(2);
        patch.basis.stab_c = 2.0 * p.stabilization_damping * (patch.basis.stab_k * density * patch.volume).sqrt();
        patch.basis.dt_critical = patch.stable_step(mat.lambda, mat.mu);
        Ok(patch)
    }

    /// Puts a prepared patch in place of element `e`: particle kinematics, masses,
    /// momentum correction. `scale` (kg m/s) is the body's momentum scale
    /// ([`Self::momentum_scale`]) before the check that enriches it.
    pub(super) fn install_patch(&mut self, e: usize, mut patch: Patch, scale: f64) {
        self.state.structure_version += 1;
        patch.revision = self.state.structure_version;
        let conn = self.model.mesh.elements[e];
        debug_assert_eq!(patch.nodes[8] as usize, self.state.u.len());
        let st = &mut self.state;
        let mut p_before = [0.0; 3];
        let mut elem_scale = 0.0;
        let fe_mass = self.model.element_corner_masses(e);
        for a in 0..8 {
            let v = st.v[conn[a] as usize];
            p_before = math::add(p_before, math::scale(v, st.mass[conn[a] as usize]));
            elem_scale += fe_mass[a] * math::norm(v);
        }
        // Particle kinematics by the trilinear map (Eq. 29).
        for xi in &patch.xi {
            let sf = shape_functions(*xi);
            let (mut u, mut v) = ([0.0; 3], [0.0; 3]);
            for a in 0..8 {
                u = math::add(u, math::scale(st.u[conn[a] as usize], sf[a]));
                v = math::add(v, math::scale(st.v[conn[a] as usize], sf[a]));
            }
            st.u.push(u);
            st.v.push(v);
            st.force.push([0.0; 3]);
        }
        // Masses: the element's Gauss-point share out, Eq. 22 in.
        let mass = &mut st.mass;
        for a in 0..8 {
            mass[conn[a] as usize] -= fe_mass[a];
        }
        mass.resize(st.u.len(), 0.0);
        for (k, &node) in patch.nodes.iter().enumerate() {
            mass[node as usize] += patch.basis.mass[k];
        }
        let mut p_after = [0.0; 3];
        for &node in patch.nodes.iter() {
            p_after = math::add(p_after, math::scale(st.v[node as usize], mass[node as usize]));
        }
        let m_particles: f64 = patch.nodes[8..].iter().map(|&n| mass[n as usize]).sum();
        let defect: Vec3 = math::sub(p_before, p_after);
        let dv = math::scale(defect, 1.0 / m_particles);
        for &node in &patch.nodes[8..] {
            st.v[node as usize] = math::add(st.v[node as usize], dv);
        }
        // The body's momentum changes at the patch's nodes alone.
        let mut p_corrected = [0.0; 3];
        for &node in patch.nodes.iter() {
            p_corrected = math::add(p_corrected, math::scale(st.v[node as usize], mass[node as usize]));
        }
        st.inv_mass.resize(mass.len(), 0.0);
        for &node in patch.nodes.iter() {
            let m = mass[node as usize];
            st.inv_mass[node as usize] = crate::math::inverse_mass(m);
        }
        let rec = &mut st.enrichment;
        if elem_scale > 0.0 {
            rec.max_momentum_defect = rec.max_momentum_defect.max(math::norm(defect) / elem_scale);
        }
        if scale > 0.0 {
            let change = math::norm(math::sub(p_corrected, p_before)) / scale;
            rec.max_momentum_change = rec.max_momentum_change.max(change);
        }
        rec.first_time.get_or_insert(st.time);
        rec.shepard_points += patch.basis.shepard_points;
        st.patch_of[e] = st.patches.len() as u32;
        st.patches.push(patch);
    }

    /// Shape functions of enriched element `e` at its particle `p`: `(global node,
    /// Psi)` for every node with a non-zero value.
    pub fn patch_shape_functions(&self, e: usize, p: usize) -> Option<Vec<(u32, f64)>> {
        let patch = &self.state.patches[*self.state.patch_of.get(e).filter(|&&i| i != NO_PATCH)? as usize];
        if p >= patch.particle_count() {
            return None;
        }
        Some((0..patch.nodes.len()).map(|k| (patch.nodes[k], patch.psi(p, k))).filter(|(_, v)| *v != 0.0).collect())
    }

    /// Rebuilds the node-to-force-slot table and the scratch after patches changed.
    pub(crate) fn rebuild_assembly(&mut self) {
        self.state.structure_version += 1;
        let nn = self.state.u.len();
        let ne = self.model.mesh.elements.len();
        let slots = self.model.patch_slots();
        let mut count = vec![0u32; nn + 1];
        for (e, conn) in self.model.mesh.elements.iter().enumerate() {
            if self.state.patch_of[e] == NO_PATCH {
                for &n in conn {
                    count[n as usize + 1] += 1;
                }
            }
        }
        for p in &self.state.patches {
            for &n in &p.nodes {
                count[n as usize + 1] += 1;
            }
        }
        for n in 0..nn {
            count[n + 1] += count[n];
        }
        let mut fill = count.clone();
        let mut entries = vec![0u32; count[nn] as usize];
        let mut put = |n: u32, slot: usize| {
            entries[fill[n as usize] as usize] = slot as u32;
            fill[n as usize] += 1;
        };
        for (e, conn) in self.model.mesh.elements.iter().enumerate() {
            if self.state.patch_of[e] == NO_PATCH {
                for (a, &n) in conn.iter().enumerate() {
                    put(n, 8 * e + a);
                }
            }
        }
        for (i, p) in self.state.patches.iter().enumerate() {
            for (k, &n) in p.nodes.iter().enumerate() {
                put(n, 8 * ne + i * slots + k);
            }
        }
        self.state.node_offsets = count;
        self.state.node_entries = entries;
        // New nodes (particles) took no substeps before.
        self.state.fine.resize(nn, false);
        self.resize_scratch();
    }

    /// Sizes the scratch buffers for the current patches and nodes.
    pub(crate) fn resize_scratch(&mut self) {
        let slots = self.model.patch_slots();
        self.patch_force.resize(self.state.patches.len() * slots, [0.0; 3]);
        self.patch_out.resize(self.state.patches.len(), Default::default());
        self.partial.resize(self.state.u.len().div_ceil(super::NODE_CHUNK), crate::exact::ExactSum::new());
        // The levels: the patches' nodes are fine, and so is every hexahedron
        // with a fine node (it advances with the smallest step of its nodes).
        let nn = self.state.u.len();
        self.fine_now.clear();
        self.fine_now.resize(nn, false);
        for p in &self.state.patches {
            for &n in &p.nodes {
                self.fine_now[n as usize] = true;
            }
        }
        // In a domain, the corners of the other domains' patches too.
        for &n in self.link.iter().flat_map(|l| &l.remote_corners) {
            self.fine_now[n as usize] = true;
        }
        self.fine_nodes.set(&self.fine_now, super::NODE_CHUNK);
        self.prescribed_fine = self.model.prescribed.iter().any(|p| self.fine_now[p.node as usize]);
        let (fine, patch_of) = (&self.fine_now, &self.state.patch_of);
        self.interface.clear();
        self.interface.extend(
            self.model
                .mesh
                .elements
                .iter()
                .enumerate()
                .map(|(e, conn)| patch_of[e] == NO_PATCH && conn.iter().any(|&n| fine[n as usize])),
        );
        self.interface_elements.set(&self.interface, super::INTERFACE_CHUNK);
        self.relink();
    }
}
