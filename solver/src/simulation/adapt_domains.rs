//! h-adaptivity in one domain of a distributed run (issue 20): every domain
//! enriches what a one-domain run enriches, in its order, with the same bits.
//!
//! - The domains trade their due elements: merged by global index, they are
//!   the one-domain run's due list, so the patches get their global order.
//! - A shape not seen before gets its basis from the element a one-domain run
//!   builds it from (the first due element of that shape); that element's
//!   domain builds it and every domain keeps every basis, for its own later
//!   patches of that shape.
//! - Installed in global order: a patch of this domain's element in full; a
//!   patch of another domain's element only where it changes this domain, the
//!   masses at its corners here (`-=` the element's share, `+=` the patch's,
//!   as a one-domain run does them), which become fine nodes.

use super::{Simulation, SolverError};
use crate::spg::patch::{Basis, BasisKey};

/// An element due for enrichment, as its domain tells the others.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub(super) struct Due {
    /// Global element index.
    element: u32,
    /// Its shape, for basis reuse.
    key: BasisKey,
    /// Its corner nodes, global indices.
    conn: [u32; 8],
    /// Its corners' lumped masses (kg), which the patch's replace.
    fe_mass: [f64; 8],
}

/// The bases a domain built for the shapes new in a check, or the first of
/// its elements whose basis failed (global index) and why.
type Built = Result<Vec<(BasisKey, Basis)>, (u32, String)>;

impl Simulation {
    /// [`Self::adapt`] of one domain: `due` are its elements past the
    /// threshold (local, ascending). Returns the patches made in all domains.
    pub(super) fn adapt_domains(&mut self, due: Vec<usize>) -> Result<usize, SolverError> {
        let result = self.adapt_domains_inner(&due);
        self.adapt_due = due;
        result
    }

    /// What the others need to know of this domain's element `e` due for enrichment.
    pub(super) fn due_of(&self, e: usize) -> Due {
        let plan = &self.link.as_ref().expect("a domain").plan;
        Due {
            element: plan.elements[e],
            key: self.basis_key(e),
            conn: self.model.mesh.elements[e].map(|n| plan.nodes[n as usize]),
            fe_mass: self.model.element_corner_masses(e),
        }
    }

    fn adapt_domains_inner(&mut self, due: &[usize]) -> Result<usize, SolverError> {
        let time = self.state.time;
        let np = self.model.particles_per_axis.pow(3);
        let mine: Vec<Due> = due.iter().map(|&e| self.due_of(e)).collect();
        let particles = (self.state.u.len() - self.model.mesh.nodes.len() + due.len() * np) as u64;
        // A domain holds its part and the whole model (`Link::whole`).
        let whole = self.link.as_ref().map_or(0, |l| l.whole.mesh.elements.len());
        let needed = crate::memory::estimate((self.model.mesh.elements.len() + whole) as u64, particles);
        let what = || format!("{} more SPG patches in this domain ({particles} particles in all)", due.len());
        let memory = crate::memory::check(what, needed, self.max_memory).err();
        // Every domain stops with the first domain's reason.
        if let Some(reason) = self.trade(&memory)?.into_iter().flatten().next() {
            return Err(SolverError::Memory { reason, time });
        }
        self.install_traded(&mine)
    }

    /// Trades `mine` (this domain's elements due for enrichment) with the
    /// other domains' and enriches them all, in global order, each domain its
    /// share; returns how many (every domain calls it together).
    pub(super) fn install_traded(&mut self, mine: &[Due]) -> Result<usize, SolverError> {
        let time = self.state.time;
        let np = self.model.particles_per_axis.pow(3);
        let mut all: Vec<Due> = self.trade(&mine.to_vec())?.into_iter().flatten().collect();
        all.sort_unstable_by_key(|d| d.element);
        if all.is_empty() {
            return Ok(0);
        }

        // The new shapes' bases, from their first elements, built where those are.
        let local_of = |link: &crate::domain::Link, g: u32| link.plan.elements.binary_search(&g).ok();
        let fresh: Vec<usize> = (0..all.len())
            .filter(|&i| !all[..i].iter().any(|d| d.key == all[i].key) && !self.bases.contains_key(&all[i].key))
            .collect();
        let link = self.link.as_ref().expect("a domain");
        let ours: Vec<(usize, usize)> =
            fresh.iter().filter_map(|&i| local_of(link, all[i].element).map(|e| (i, e))).collect();
        let built: Vec<Result<Basis, SolverError>> = {
            use crate::par::*;
            let this = &*self;
            ours.par_iter().map(|&(_, e)| this.prepare_patch(e, 0, None).map(|p| p.basis())).collect()
        };
        let built: Built = ours
            .iter()
            .zip(built)
            .map(|(&(i, _), b)| match b {
                Ok(b) => Ok((all[i].key, b)),
                Err(SolverError::Approximation { reason, .. }) => Err((all[i].element, reason)),
                Err(other) => Err((all[i].element, other.to_string())),
            })
            .collect();
        let mut first_error: Option<(u32, String)> = None;
        for piece in self.trade(&built)? {
            match piece {
                Ok(bases) => self.bases.extend(bases),
                Err((e, reason)) => {
                    if first_error.as_ref().is_none_or(|f| e < f.0) {
                        first_error = Some((e, reason));
                    }
                }
            }
        }
        if let Some((_, reason)) = first_error {
            return Err(SolverError::Approximation { reason, time });
        }

        // Installed in global order.
        let scale = self.momentum_scale();
        let base = self.state.u.len();
        let mut made_here = 0;
        for d in &all {
            let link = self.link.as_ref().expect("a domain");
            if let Some(e) = local_of(link, d.element) {
                let b = self.bases.get(&d.key);
                let patch = self.prepare_patch(e, (base + made_here * np) as u32, b)?;
                self.install_patch(e, patch, scale);
                made_here += 1;
            } else {
                self.install_remote(d);
            }
            let link = self.link.as_mut().expect("a domain");
            link.global_patch[d.element as usize] = link.patch_elements.len() as u32;
            link.patch_elements.push(d.element);
        }
        // The records' maxima over the domains (the rest of them is the same everywhere).
        let rec = &mut self.state.enrichment;
        let mut maxima = [-rec.max_momentum_defect, -rec.max_momentum_change];
        let link = self.link.as_mut().expect("a domain");
        link.comm().min(&mut maxima);
        let rec = &mut self.state.enrichment;
        (rec.max_momentum_defect, rec.max_momentum_change) = (-maxima[0], -maxima[1]);
        self.rebuild_assembly();
        Ok(all.len())
    }

    /// What a patch of another domain's element changes here: the masses at
    /// its corners in this domain, in the order a one-domain run changes them.
    fn install_remote(&mut self, d: &Due) {
        let st = &mut self.state;
        st.structure_version += 1;
        let link = self.link.as_mut().expect("a domain");
        let basis = &self.bases[&d.key];
        for a in 0..8 {
            if let Ok(n) = link.plan.nodes.binary_search(&d.conn[a]) {
                st.mass[n] -= d.fe_mass[a];
                st.mass[n] += basis.mass[a];
                st.inv_mass[n] = crate::math::inverse_mass(st.mass[n]);
                link.remote_corners.push(n as u32);
            }
        }
        let rec = &mut st.enrichment;
        rec.first_time.get_or_insert(st.time);
        rec.shepard_points += basis.shepard_points;
    }

    /// Every domain's `mine`, in domain order (every domain calls it together).
    pub(crate) fn trade<T: serde::Serialize + serde::de::DeserializeOwned>(
        &mut self,
        mine: &T,
    ) -> Result<Vec<T>, SolverError> {
        let bad = |e: String| SolverError::Distributed { reason: format!("trading the enrichment: {e}") };
        let bytes = postcard::to_allocvec(mine).map_err(|e| bad(e.to_string()))?;
        let link = self.link.as_mut().expect("a domain");
        let pieces = link.comm().all_gather(bytes);
        pieces.iter().map(|b| postcard::from_bytes(b).map_err(|e| bad(e.to_string()))).collect()
    }
}

impl Simulation {
    /// A domain's assembly after its patches or its share of the others'
    /// changed: particles are owned by their patch's domain, and the halo's
    /// slots follow the patches (`Plan::rekey`). The corners of the other
    /// domains' patches are fine nodes (`resize_scratch`).
    pub(super) fn relink(&mut self) {
        let slots = self.model.patch_slots();
        let Some(link) = &mut self.link else { return };
        link.plan.owned.resize(self.state.u.len(), true);
        let (global, local) = (&link.global_patch, &self.state.patch_of);
        link.plan.rekey(global, local, slots);
    }
}
