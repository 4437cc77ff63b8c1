//! Snapshots: everything a [`Simulation`] needs to continue exactly, apart from
//! its model (which the scenario rebuilds): the run parameters, the state, and
//! the shape-function bases the next enrichments will reuse. A restored
//! simulation takes the same steps, bit for bit, as the one it was taken from
//! (`tests/tests/checkpoint.rs`).

use super::{RunParams, Simulation, SolverError, State};
use crate::spg::patch::{Basis, BasisKey};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// A simulation's run parameters, state and bases, as plain data.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Snapshot {
    /// The run parameters in effect (the explorer may have edited them). Stored
    /// as TOML text: the scenario's parameter types skip absent options, which
    /// only a self-describing format reads back.
    #[serde(with = "as_toml")]
    pub params: RunParams,
    /// The state. Patches that share a basis's tables hold empty ones here.
    pub state: State,
    /// The bases built so far, by key, in key order.
    bases: Vec<(BasisKey, Basis)>,
    /// Per patch, the index into `bases` of the basis whose tables it shares.
    shared: Vec<Option<u32>>,
    /// Memory limit of the run (B).
    max_memory: u64,
    /// One domain of a distributed run: what its link knows. `None` for a whole model.
    domain: Option<DomainRecord>,
}

/// What a domain's snapshot adds to its state (`crate::domain::Link`).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct DomainRecord {
    /// The global element of every patch of the run, in patch order.
    patch_elements: Vec<u32>,
    /// The local nodes that are corners of the other domains' patches.
    remote_corners: Vec<u32>,
    /// The domain's elements (global): re-balances move them.
    elements: Vec<u32>,
    /// Re-partitions so far.
    rebalances: usize,
}

impl Snapshot {
    /// Simulated time of the snapshot (s).
    pub fn time(&self) -> f64 {
        self.state.time
    }
}

impl Simulation {
    /// A snapshot of the run now: a copy, the simulation goes on unchanged.
    /// The tables shared between patches of one shape are stored once.
    pub fn snapshot(&self) -> Snapshot {
        let mut bases: Vec<(BasisKey, Basis)> = self.bases.iter().map(|(k, b)| (*k, b.clone())).collect();
        bases.sort_by_key(|b| b.0);
        let mut state = self.state.clone();
        let shared = state
            .patches
            .iter_mut()
            .map(|p| {
                let i = bases.iter().position(|(_, b)| Arc::ptr_eq(&b.stencils, &p.basis.stencils))?;
                p.basis.stencils = Arc::default();
                p.basis.symmetry = None;
                Some(i as u32)
            })
            .collect();
        let domain = self.link.as_ref().map(|l| DomainRecord {
            patch_elements: l.patch_elements.clone(),
            remote_corners: l.remote_corners.clone(),
            elements: l.plan.elements.clone(),
            rebalances: l.rebalances,
        });
        Snapshot { params: self.params.clone(), state, bases, shared, max_memory: self.max_memory, domain }
    }

    /// Continues from `snap`, taken from a simulation of the same model (same
    /// mesh, material and boundary conditions; the caller checks the mesh). Its
    /// parameters replace the current ones. Refuses a snapshot whose sizes do not
    /// fit the model. One domain of a distributed run takes the part it had
    /// when the snapshot was taken (a re-balance may have moved it): every
    /// domain restores its own snapshot together.
    pub fn restore(&mut self, snap: Snapshot) -> Result<(), SolverError> {
        let Snapshot { params, mut state, bases, shared, max_memory, domain } = snap;
        if self.link.is_some() {
            let parts = self.trade(&domain.as_ref().map(|d| d.elements.clone()))?;
            let parts: Option<Vec<Vec<u32>>> = parts.into_iter().collect();
            if let Some(plan) = parts.and_then(|p| self.plan_of_parts(&p)) {
                self.adopt_plan(plan);
            }
        }
        let (ne, nn) = (self.model.mesh.elements.len(), self.model.mesh.nodes.len());
        let np: usize = state.patches.iter().map(|p| p.particle_count()).sum();
        let misfit = |what: String| SolverError::Snapshot { reason: what };
        if state.gauss.len() != ne || state.patch_of.len() != ne || state.crack_of.len() != ne {
            return Err(misfit(format!("it has {} elements, the model {ne}", state.gauss.len())));
        }
        let nodes = nn + np;
        for (what, len) in
            [("displacements", state.u.len()), ("velocities", state.v.len()), ("masses", state.mass.len())]
        {
            if len != nodes {
                return Err(misfit(format!("{len} {what} for {nn} mesh nodes and {np} particles")));
            }
        }
        if shared.len() != state.patches.len() {
            return Err(misfit(format!("{} basis links for {} patches", shared.len(), state.patches.len())));
        }
        for (p, link) in state.patches.iter_mut().zip(&shared) {
            if let Some(i) = *link {
                let (_, b) = bases.get(i as usize).ok_or_else(|| misfit(format!("basis {i} of {}", bases.len())))?;
                p.basis.stencils = Arc::clone(&b.stencils);
                p.basis.symmetry.clone_from(&b.symmetry);
            }
        }
        match (&mut self.link, domain) {
            (Some(link), Some(DomainRecord { patch_elements, remote_corners, rebalances, .. })) => {
                let local = state.patches.len();
                let (ne_all, nn) = (link.global_patch.len(), self.model.mesh.nodes.len());
                if patch_elements.len() < local
                    || patch_elements.iter().any(|&e| e as usize >= ne_all)
                    || remote_corners.iter().any(|&n| n as usize >= nn)
                {
                    return Err(misfit(format!(
                        "its domain record ({} patches in all, {local} here) does not fit the mesh",
                        patch_elements.len()
                    )));
                }
                link.set_patches(patch_elements, remote_corners, &state.cracks);
                link.rebalances = rebalances;
            }
            (None, None) => {}
            (Some(_), None) => return Err(misfit("it is a whole model's, not a domain's".into())),
            (None, Some(_)) => return Err(misfit("it is one domain's of a distributed run".into())),
        }
        self.params = params;
        self.state = state;
        self.bases = bases.into_iter().collect();
        self.max_memory = max_memory;
        self.resize_scratch();
        Ok(())
    }
}

/// Serde of [`RunParams`] as a TOML string inside another format.
mod as_toml {
    use super::RunParams;
    use serde::de::Error as _;
    use serde::ser::Error as _;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(p: &RunParams, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&toml::to_string(p).map_err(S::Error::custom)?)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<RunParams, D::Error> {
        toml::from_str(&String::deserialize(d)?).map_err(D::Error::custom)
    }
}
