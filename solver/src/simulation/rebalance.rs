//! Re-balancing a distributed run (issue 20). Enrichment moves the work: a
//! patch costs its particles, the fine level its substeps
//! ([`Simulation::element_costs`]). After each structure change the domains
//! compare their costs; when the most loaded costs more than
//! `Link::rebalance_above` times the mean, they split the mesh again by the
//! current costs (recursive coordinate bisection) and each takes its new part
//! of the whole state, elements, nodes, patches and particles with all they
//! carry. Nothing a run computes depends on the split, so it goes on with the
//! same bits.

use super::{ELEM_CHUNK, ElemPartial, NO_PATCH, Simulation, SolverError};
use crate::domain::{Plan, merge};
use crate::exact::ExactSum;
use crate::partition::{centroids, rcb};
use std::sync::Arc;

impl Simulation {
    /// Re-partitions if the domains' costs are out of balance (see the
    /// module); every domain calls it together. Returns whether it did.
    pub(crate) fn rebalance_if_due(&mut self) -> Result<bool, SolverError> {
        let Some(link) = &self.link else { return Ok(false) };
        let limit = link.rebalance_above;
        if !(limit >= 1.0) || link.plan.size < 2 {
            return Ok(false);
        }
        let costs = self.element_costs();
        let mut total = ExactSum::new();
        costs.iter().for_each(|&c| total.add(c));
        let link = self.link.as_mut().expect("a domain");
        let mut most = [-total.value()];
        link.comm().min(&mut most);
        link.comm().sum_exact(&mut [&mut total]);
        let (most, mean) = (-most[0], total.value() / link.plan.size as f64);
        if !(most > limit * mean) {
            return Ok(false);
        }
        let mine: Vec<(u32, f64)> = link.plan.elements.iter().copied().zip(costs).collect();
        let whole = Arc::clone(&link.whole);
        let (rank, size) = (link.plan.rank, link.plan.size);
        let mut weights = vec![0.0; whole.mesh.elements.len()];
        for (e, c) in self.trade(&mine)?.into_iter().flatten() {
            weights[e as usize] = c;
        }
        let partition = rcb(&centroids(&whole.mesh), &weights, size)
            .map_err(|e| SolverError::Distributed { reason: format!("re-balancing: {e}") })?;
        let plan = Plan::new(&whole.mesh, &partition, rank);
        let moved = plan.elements != self.link.as_ref().expect("a domain").plan.elements;
        if !self.any_domain(moved) {
            return Ok(false); // the costs cannot be split better
        }
        self.repartition(plan)?;
        Ok(true)
    }

    /// Takes `plan`'s part of the whole state, which every domain sends
    /// every other (every domain calls it together, each with its own plan
    /// of one partition).
    fn repartition(&mut self, plan: Plan) -> Result<(), SolverError> {
        let bad = |e: String| SolverError::Distributed { reason: format!("re-balancing: {e}") };
        let bytes = postcard::to_allocvec(&self.piece(true)).map_err(|e| bad(e.to_string()))?;
        let link = self.link.as_mut().expect("a domain");
        let pieces = link.comm().all_gather(bytes);
        let whole = Arc::clone(&link.whole);
        let np = self.model.particles_per_axis.pow(3);
        let (nn_all, ne_all) = (whole.mesh.nodes.len(), whole.mesh.elements.len());
        let m = merge(&pieces, nn_all, ne_all, link.patch_elements.len(), np)?;

        // Local numbering: the plan's nodes, then its patches' particles in patch order.
        let mut order: Vec<usize> = plan.nodes.iter().map(|&n| n as usize).collect();
        let mut local = vec![u32::MAX; m.u.len()];
        for (i, &n) in plan.nodes.iter().enumerate() {
            local[n as usize] = i as u32;
        }
        let mut patches = Vec::new();
        let mut patch_of = vec![NO_PATCH; plan.elements.len()];
        for mut p in m.patches {
            let Ok(e) = plan.elements.binary_search(&p.element) else { continue };
            for &g in &p.nodes[8..] {
                local[g as usize] = order.len() as u32;
                order.push(g as usize);
            }
            for n in &mut p.nodes {
                *n = local[*n as usize];
            }
            p.element = e as u32;
            patch_of[e] = patches.len() as u32;
            patches.push(p);
        }
        let mut remote_corners = Vec::new();
        for &e in &link.patch_elements {
            if plan.elements.binary_search(&e).is_err() {
                let corners = whole.mesh.elements[e as usize].iter();
                remote_corners.extend(corners.filter_map(|n| plan.nodes.binary_search(n).ok().map(|i| i as u32)));
            }
        }
        let st = &mut self.state;
        st.u = order.iter().map(|&g| m.u[g]).collect();
        st.v = order.iter().map(|&g| m.v[g]).collect();
        st.force = order.iter().map(|&g| m.force[g]).collect();
        st.mass = order.iter().map(|&g| m.mass[g]).collect();
        st.fine = order.iter().map(|&g| m.fine[g]).collect();
        st.inv_mass = st.mass.iter().map(|&m| crate::math::inverse_mass(m)).collect();
        st.gauss = plan.elements.iter().map(|&e| m.gauss[e as usize].clone()).collect();
        st.crack_of = plan.elements.iter().map(|&e| link.crack_of[e as usize]).collect();
        st.patch_of = patch_of;
        self.adopt_plan(plan);
        // An uncut patch shares its shape's tables again.
        for p in patches.iter_mut().filter(|p| p.cracks.is_empty()) {
            let key = self.basis_key(p.element as usize);
            let b = self.bases.get(&key).ok_or_else(|| bad(format!("no basis for element {}", p.element + 1)))?;
            p.basis.stencils = Arc::clone(&b.stencils);
        }
        self.state.patches = patches;
        let link = self.link.as_mut().expect("a domain");
        link.remote_corners = remote_corners;
        link.rebalances += 1;
        let version = self.state.structure_version;
        self.rebuild_assembly();
        self.state.structure_version = version;
        Ok(())
    }

    /// Makes `plan` this domain's: its part of the whole model, the exchange
    /// it trades, scratch of its size (the state is the caller's).
    pub(super) fn adopt_plan(&mut self, plan: Plan) {
        let link = self.link.as_mut().expect("a domain");
        self.model = link.whole.restrict(&plan);
        link.set_plan(plan);
        let ne = self.model.mesh.elements.len();
        self.elem_out = vec![Default::default(); ne];
        self.elem_partial = vec![ElemPartial::default(); ne.div_ceil(ELEM_CHUNK)];
        self.interface = vec![false; ne];
        self.adapt_due = Vec::with_capacity(ne);
    }

    /// The plan of the partition whose parts `elements` are (each domain's
    /// elements, global, in domain order), when they cover the whole mesh
    /// once and differ from this domain's now.
    pub(super) fn plan_of_parts(&self, elements: &[Vec<u32>]) -> Option<Plan> {
        let link = self.link.as_ref()?;
        let ne = link.whole.mesh.elements.len();
        let mut part = vec![u32::MAX; ne];
        for (d, es) in elements.iter().enumerate() {
            for &e in es {
                *part.get_mut(e as usize)? = d as u32;
            }
        }
        if part.contains(&u32::MAX) || elements.len() != link.plan.size {
            return None;
        }
        let partition = crate::partition::Partition { part, parts: elements.len() };
        let plan = Plan::new(&link.whole.mesh, &partition, link.plan.rank);
        (plan.elements != link.plan.elements).then_some(plan)
    }
}
