//! Crack decisions in one domain of a distributed run (issue 20): every domain
//! runs the same crack pass over the same data, so all take the decisions a
//! one-domain run takes, in its order, and a crack grows across domains as it
//! grows in one.
//!
//! - The cracks (`State::cracks`, global element indices throughout) and the
//!   crack cutting each element (`Link::crack_of`) are the same on every
//!   domain; so is the mesh geometry the pass reads (`Link::whole`).
//! - What only an element's domain has, its particles' damage and stress, that
//!   domain computes and all-gathers when the pass needs it: its patches'
//!   initiation candidates; the cone points of the fronts' elements (for all
//!   active fronts at once, then again only for an element enriched or cut in
//!   the pass); the damage centre and non-local averages of an element a
//!   front grows into.
//! - A structure change is made on its element's domain and told to the others
//!   as far as it changes them: an enrichment as the adaptivity makes it
//!   (`adapt_domains`); a cut's new corner masses (every domain changes its own
//!   corners as a one-domain run does) and Shepard points. Then every domain
//!   computes its forces again.
//!
//! Without a domain link every accessor here reads the simulation's own data,
//! so the one-domain pass is the same code.

use super::adapt_domains::Due;
use super::{NO_PATCH, Simulation, SolverError};
use crate::crack::NO_CRACK;
use crate::crack::damage::NonLocal;
use crate::element::{GAUSS_POINTS, shape_functions};
use crate::math::{self, Vec3};

/// A point of an element for a search cone: reference position (m), damage
/// (-) and volume (m^3).
pub(crate) type ConePoint = (Vec3, f64, f64);

/// An initiation candidate: non-local damage (-), global element, damage
/// centre (m) and the non-local averages there.
pub(crate) type Candidate = (f64, usize, Vec3, NonLocal);

/// What a cut changes on the other domains: the patch's Eq. 22 masses at its
/// corners before and after (kg), and its Shepard points after.
type Recut = Result<([f64; 8], [f64; 8], usize), String>;

impl Simulation {
    /// This domain's index of global element `e` (`e` itself without a link).
    fn local_element(&self, e: usize) -> Option<usize> {
        match &self.link {
            Some(l) => l.plan.elements.binary_search(&(e as u32)).ok(),
            None => Some(e),
        }
    }

    /// The global index of this domain's element `e`.
    fn global_element(&self, e: usize) -> usize {
        self.link.as_ref().map_or(e, |l| l.plan.elements[e] as usize)
    }

    /// The crack cutting global element `e`, or `NO_CRACK`.
    pub(super) fn crack_at(&self, e: usize) -> u32 {
        match &self.link {
            Some(l) => l.crack_of[e],
            None => self.state.crack_of[e],
        }
    }

    /// Records that crack `id` cuts global element `e`.
    pub(super) fn mark_cut(&mut self, e: usize, id: u32) {
        if let Some(le) = self.local_element(e) {
            self.state.crack_of[le] = id;
        }
        if let Some(l) = &mut self.link {
            l.crack_of[e] = id;
        }
    }

    /// Face neighbours of global element `e` (global; `u32::MAX` on the surface).
    pub(super) fn faces_at(&self, e: usize) -> [u32; 6] {
        self.whole_model().face_neighbors[e]
    }

    /// Reference corner positions of global element `e` (m).
    pub(super) fn corners_at(&self, e: usize) -> [Vec3; 8] {
        self.whole_model().mesh.element_coords(e)
    }

    /// Reference volume of global element `e` (m^3).
    pub(super) fn volume_at(&self, e: usize) -> f64 {
        self.whole_model().element_volume(e)
    }

    /// Whether global element `e` is enriched.
    pub(super) fn enriched_at(&self, e: usize) -> bool {
        match &self.link {
            Some(l) => l.global_patch[e] != NO_PATCH,
            None => self.state.patch_of[e] != NO_PATCH,
        }
    }

    /// The cone points of this domain's element `e`: its particles, or its
    /// Gauss points while it is a hexahedron.
    pub(super) fn own_cone_points(&self, e: usize) -> Vec<ConePoint> {
        match self.state.patch_of[e] {
            NO_PATCH => {
                let x = self.model.mesh.element_coords(e);
                let v = self.model.element_volume(e) / 8.0;
                GAUSS_POINTS
                    .iter()
                    .enumerate()
                    .map(|(q, xi)| {
                        let sf = shape_functions(*xi);
                        let at = (0..8).fold([0.0; 3], |p, a| math::add(p, math::scale(x[a], sf[a])));
                        (at, self.gauss_plastic_strain(e, q), v)
                    })
                    .collect()
            }
            i => {
                let patch = &self.state.patches[i as usize];
                (0..patch.particle_count())
                    .map(|p| (patch.particle_x0(p), patch.particle_plastic_strain(p), patch.cell_volume(p)))
                    .collect()
            }
        }
    }

    /// The cone points of global elements `es`, in order: from the cache of
    /// this pass, the others fetched from their domains (every domain calls it
    /// together with the same `es`).
    pub(super) fn cone_points(&mut self, es: &[u32]) -> Result<Vec<ConePoint>, SolverError> {
        if self.link.is_none() {
            return Ok(es.iter().flat_map(|&e| self.own_cone_points(e as usize)).collect());
        }
        let link = self.link.as_ref().expect("a domain");
        let mut missing: Vec<u32> = es.iter().copied().filter(|e| !link.cone_cache.contains_key(e)).collect();
        missing.sort_unstable();
        missing.dedup();
        if !missing.is_empty() {
            let mine: Vec<(u32, Vec<ConePoint>)> = missing
                .iter()
                .filter_map(|&e| self.local_element(e as usize).map(|le| (e, self.own_cone_points(le))))
                .collect();
            let all = self.trade(&mine)?;
            let link = self.link.as_mut().expect("a domain");
            link.cone_cache.extend(all.into_iter().flatten());
        }
        let cache = &self.link.as_ref().expect("a domain").cone_cache;
        es.iter()
            .map(|e| cache.get(e).cloned().ok_or_else(|| no_domain(*e)))
            .collect::<Result<Vec<_>, _>>()
            .map(|v| v.concat())
    }

    /// Forgets what the cone cache holds of global element `e` (it changed).
    fn forget_points(&mut self, e: usize) {
        if let Some(l) = &mut self.link {
            l.cone_cache.remove(&(e as u32));
        }
    }

    /// The damage centre of enriched global element `e` (Eq. 31) and the
    /// non-local averages there (Eq. 32), from its domain.
    pub(super) fn centre_at(&mut self, e: usize) -> Result<(Vec3, NonLocal), SolverError> {
        let mine = self.local_element(e).map(|le| {
            let xd = self.damage_centre(le);
            (xd, self.nonlocal(le, xd))
        });
        if self.link.is_none() {
            return mine.ok_or_else(|| no_domain(e as u32));
        }
        self.trade(&mine)?.into_iter().flatten().next().ok_or_else(|| no_domain(e as u32))
    }

    /// The initiation candidates (METHOD.md section 5): uncut patches on the
    /// body's surface whose non-local damage at their damage centre reaches
    /// `threshold`, from every domain, in patch order.
    pub(super) fn initiation_candidates(&mut self, threshold: f64) -> Result<Vec<Candidate>, SolverError> {
        let mut mine = Vec::new();
        for patch in &self.state.patches {
            let le = patch.element as usize;
            let e = self.global_element(le);
            if self.crack_at(e) != NO_CRACK || !self.faces_at(e).contains(&u32::MAX) {
                continue;
            }
            let xd = self.damage_centre(le);
            let at = self.nonlocal(le, xd);
            if at.damage >= threshold {
                mine.push((at.damage, e, xd, at));
            }
        }
        if self.link.is_none() {
            return Ok(mine);
        }
        Ok(self.trade(&mine)?.into_iter().flatten().collect())
    }

    /// Enriches global element `e` now (a front reaches it), on its domain,
    /// with every domain taking its share of the change.
    pub(super) fn enrich_at(&mut self, e: usize) -> Result<(), SolverError> {
        if self.link.is_none() {
            return self.enrich(e);
        }
        let mine: Vec<Due> = self.local_element(e).map(|le| self.due_of(le)).into_iter().collect();
        self.forget_points(e);
        self.install_traded(&mine).map(|_| ())
    }

    /// Gives enriched global element `e` the crack triangles `cracks` (its
    /// shape functions and masses rebuilt over what each point sees) on its
    /// domain, the others changing their masses at its corners alike. The
    /// forces are the caller's to compute again, once for all of a pass's cuts.
    pub(super) fn cut_patch(&mut self, e: usize, cracks: Vec<[Vec3; 3]>) -> Result<(), SolverError> {
        self.state.structure_version += 1;
        if self.link.is_none() {
            return self.recut(e, cracks).map(|_| ());
        }
        self.forget_points(e);
        let time = self.state.time;
        let here = self.local_element(e);
        let mine: Option<Recut> = here.map(|le| {
            self.recut(le, cracks).map_err(|err| match err {
                SolverError::Approximation { reason, .. } => reason,
                other => other.to_string(),
            })
        });
        let theirs = self.trade(&mine)?.into_iter().flatten().next().ok_or_else(|| no_domain(e as u32))?;
        let (before, after, shepard) = theirs.map_err(|reason| SolverError::Approximation { reason, time })?;
        if here.is_none() {
            let link = self.link.as_ref().expect("a domain");
            let st = &mut self.state;
            for (a, &n) in link.whole.mesh.elements[e].iter().enumerate() {
                if let Ok(n) = link.plan.nodes.binary_search(&n) {
                    st.mass[n] -= before[a];
                    st.mass[n] += after[a];
                    st.inv_mass[n] = math::inverse_mass(st.mass[n]);
                }
            }
            st.enrichment.shepard_points += shepard;
        }
        Ok(())
    }
}

/// A global element no domain has: the domains disagree on the mesh.
fn no_domain(e: u32) -> SolverError {
    SolverError::Distributed { reason: format!("no domain holds element {}, which a crack reads", e + 1) }
}
