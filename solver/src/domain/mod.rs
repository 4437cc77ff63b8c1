//! Running one domain of a partitioned mesh, as one MPI rank does (issue 20):
//! the same step on a part of the mesh, its halo's forces traded with the
//! domains beside it every step, so the run has the same bits for any number
//! of domains.
//!
//! - Each domain keeps its elements ([`crate::partition`] chooses them) and
//!   every node they touch, in global order; the [`Model`] it steps is
//!   [`Model::restrict`]ed to them.
//! - A node that other domains' elements touch too (a halo node) takes its
//!   force from every element at it, summed in global slot order as a
//!   one-domain run sums it: the domains send each other the element force
//!   slots at their shared nodes ([`Plan`]), and every domain at the node
//!   then updates it with the same bits. No second exchange is needed.
//! - Energies and works are summed exactly ([`crate::exact`]), the stable
//!   step is a minimum: both the same whatever the split.
//! - A rank gathers its owned nodes and its elements to rank 0, which keeps
//!   the whole model ([`Simulation::gather`]) and writes the same outputs a
//!   one-rank run writes.
//!
//! - SPG patches live on their element's domain (`simulation/adapt_domains.rs`):
//!   the domains trade their due elements, so every domain knows every patch
//!   in the one-domain order (`Link::patch_elements`), applies the mass
//!   changes of the others' patches at its own nodes, and counts their
//!   corners as fine nodes; a halo node then sums its hexahedron slots by
//!   element, then its patch slots by patch, as a one-domain run
//!   (`Plan::rekey`). Particles belong to one domain and need no halo.
//!
//! - Cracks: every domain runs the same crack pass over the same crack data
//!   and mesh geometry, the particles' damage traded where it reads them
//!   (`simulation/crack_domains.rs`).
//! - Re-balance: when enrichment has made one domain too costly, the domains
//!   split the mesh again by cost and trade their states
//!   (`simulation/rebalance.rs`).
//!
//! The communication is behind [`Comm`]: the app implements it with MPI,
//! [`threads::ThreadComm`] with threads in one process (for tests). Not yet
//! distributed: the mesh itself (every rank builds the whole model before
//! keeping its part). A
//! domain's checkpoint is its own snapshot, with its record of the run's
//! patches; the app writes one per rank and a manifest.

mod gather;
mod plan;
pub mod threads;

pub(crate) use gather::merge;
pub use plan::Plan;
pub(crate) use plan::REMOTE;

use crate::element::kernel::KernelOut;
use crate::exact::ExactSum;
use crate::model::Model;

/// What a domain needs from the others. Every domain calls the same
/// methods in the same order (collectives), so an implementation may block
/// until all have.
pub trait Comm: Send {
    /// This domain's index, `0 .. size`.
    fn rank(&self) -> usize;
    /// Domains in all.
    fn size(&self) -> usize;
    /// Sends `send[i]` to domain `peers[i]` and fills the `i`-th piece of
    /// `recv` (`recv` is cut into pieces of `recv_lens[i]` values, one per
    /// peer, in order; the lengths agreed beforehand) with what it sent here.
    fn exchange(&mut self, peers: &[u32], send: &[Vec<f64>], recv: &mut [f64], recv_lens: &[usize]);
    /// Each sum becomes the sum over all domains (exactly).
    fn sum_exact(&mut self, sums: &mut [&mut ExactSum]);
    /// Each value becomes its minimum over all domains.
    fn min(&mut self, values: &mut [f64]);
    /// Domain 0 gets every domain's bytes, in domain order (its own first);
    /// the others get nothing.
    fn gather(&mut self, bytes: Vec<u8>) -> Vec<Vec<u8>>;
    /// Every domain gets every domain's bytes, in domain order.
    fn all_gather(&mut self, bytes: Vec<u8>) -> Vec<Vec<u8>>;
}

/// A domain's tie to the others: its plan, its communicator, and buffers
/// for the force exchange.
pub(crate) struct Link {
    pub plan: Plan,
    /// In a mutex only so a `Simulation` is `Sync` (its parallel loops share
    /// it); reached through `get_mut`, never locked.
    comm: std::sync::Mutex<Box<dyn Comm>>,
    send: Vec<Vec<f64>>,
    /// What comes back, flat: triplets, the peers' in peer order.
    recv: Vec<f64>,
    recv_lens: Vec<usize>,
    /// The global element of every patch of the run, in patch order (the
    /// order a one-domain run installs them): the same on every domain.
    pub patch_elements: Vec<u32>,
    /// Every global element's index in `patch_elements`, or `NO_PATCH`.
    pub global_patch: Vec<u32>,
    /// Local nodes that are corners of other domains' patches: fine nodes
    /// here too, in the order their patches came.
    pub remote_corners: Vec<u32>,
    /// Nodes of the whole mesh (particles not counted).
    pub global_nodes: usize,
    /// The whole model: its mesh's geometry is what the crack pass reads on
    /// every domain, and a re-balance cuts the new domains from it.
    pub(crate) whole: std::sync::Arc<Model>,
    /// Re-partition when the most loaded domain costs more than this times
    /// the mean (-; below 1: never). See `simulation/rebalance.rs`.
    pub rebalance_above: f64,
    /// Re-partitions so far.
    pub rebalances: usize,
    /// Every global element's crack, or `NO_CRACK`: the same on every domain.
    pub crack_of: Vec<u32>,
    /// Cone points fetched in this crack pass, by global element.
    pub(crate) cone_cache: std::collections::HashMap<u32, Vec<crate::simulation::ConePoint>>,
}

impl Link {
    /// The tie of `plan`'s domain of the mesh of `whole`.
    pub fn new(plan: Plan, comm: Box<dyn Comm>, whole: &Model) -> Self {
        let elements = whole.mesh.elements.len();
        let mut link = Link {
            plan,
            comm: std::sync::Mutex::new(comm),
            send: Vec::new(),
            recv: Vec::new(),
            recv_lens: Vec::new(),
            patch_elements: Vec::new(),
            global_patch: vec![crate::simulation::NO_PATCH; elements],
            remote_corners: Vec::new(),
            global_nodes: whole.mesh.nodes.len(),
            whole: std::sync::Arc::new(whole.clone()),
            rebalance_above: 0.0,
            rebalances: 0,
            crack_of: vec![crate::crack::NO_CRACK; elements],
            cone_cache: Default::default(),
        };
        link.size_exchange();
        link
    }

    /// Makes `plan` this domain's, with buffers for its exchange.
    pub(crate) fn set_plan(&mut self, plan: Plan) {
        self.plan = plan;
        self.size_exchange();
    }

    /// Sizes the exchange buffers for `self.plan`.
    fn size_exchange(&mut self) {
        let plan = &self.plan;
        self.send = plan.send_slots.iter().map(|s| vec![0.0; 3 * s.len()]).collect();
        self.recv = vec![0.0; 3 * plan.received()];
        self.recv_lens = plan.recv_counts.iter().map(|&c| 3 * c).collect();
    }

    /// Records the run's patches (global elements in patch order), this
    /// domain's corners of the others' (local nodes) and the run's cracks, as
    /// after a restore.
    pub(crate) fn set_patches(
        &mut self,
        patch_elements: Vec<u32>,
        remote_corners: Vec<u32>,
        cracks: &[crate::crack::Crack],
    ) {
        self.crack_of.fill(crate::crack::NO_CRACK);
        for c in cracks {
            for &e in &c.elements {
                self.crack_of[e as usize] = c.id;
            }
        }
        self.global_patch.fill(crate::simulation::NO_PATCH);
        for (i, &e) in patch_elements.iter().enumerate() {
            self.global_patch[e as usize] = i as u32;
        }
        self.patch_elements = patch_elements;
        self.remote_corners = remote_corners;
    }

    /// The communicator.
    pub fn comm(&mut self) -> &mut dyn Comm {
        // A poisoned mutex still holds a usable communicator.
        match self.comm.get_mut() {
            Ok(c) => c.as_mut(),
            Err(p) => p.into_inner().as_mut(),
        }
    }

    /// Sends the force slots of the shared nodes and sets each halo node's
    /// force from all its slots in global order: the hexahedra's `elem_out`,
    /// then the patches' `patch_force` (local slots as in `State::node_entries`).
    /// With `only`, the halo nodes it marks alone (a substep's fine nodes,
    /// whose slots alone were computed again).
    pub fn halo_forces(
        &mut self,
        elem_out: &[KernelOut],
        patch_force: &[[f64; 3]],
        force: &mut [[f64; 3]],
        only: Option<&[bool]>,
    ) {
        let fe_slots = 8 * elem_out.len();
        let slot = |s: usize| if s < fe_slots { &elem_out[s / 8].force[s % 8] } else { &patch_force[s - fe_slots] };
        for (buf, slots) in self.send.iter_mut().zip(&self.plan.send_slots) {
            for (b, &s) in buf.chunks_exact_mut(3).zip(slots) {
                b.copy_from_slice(slot(s as usize));
            }
        }
        let comm = match self.comm.get_mut() {
            Ok(c) => c,
            Err(p) => p.into_inner(),
        };
        comm.exchange(&self.plan.peers, &self.send, &mut self.recv, &self.recv_lens);
        let (plan, recv) = (&self.plan, &self.recv);
        for (i, &n) in plan.halo_nodes.iter().enumerate() {
            if only.is_some_and(|o| !o[n as usize]) {
                continue;
            }
            let mut s = [0.0; 3];
            for &src in &plan.halo_sources[plan.halo_offsets[i] as usize..plan.halo_offsets[i + 1] as usize] {
                let f: &[f64] = if src & REMOTE != 0 {
                    let at = 3 * (src & !REMOTE) as usize;
                    &recv[at..at + 3]
                } else {
                    slot(src as usize)
                };
                s[0] += f[0];
                s[1] += f[1];
                s[2] += f[2];
            }
            force[n as usize] = s;
        }
    }
}

impl Model {
    /// This model cut down to one domain of `plan`: its elements and their
    /// nodes, renumbered in global order. Masses are the whole mesh's (a node
    /// on the domain's edge keeps its other elements' shares); node and element
    /// sets keep their members in the domain; a face towards another domain
    /// counts as free (the crack pass reads the whole mesh's faces instead,
    /// `Link::whole`).
    pub fn restrict(&self, plan: &Plan) -> Model {
        let mut local_node = vec![u32::MAX; self.mesh.nodes.len()];
        for (i, &n) in plan.nodes.iter().enumerate() {
            local_node[n as usize] = i as u32;
        }
        let mut local_element = vec![u32::MAX; self.mesh.elements.len()];
        for (i, &e) in plan.elements.iter().enumerate() {
            local_element[e as usize] = i as u32;
        }
        let keep = |list: &Vec<u32>, map: &[u32]| -> Vec<u32> {
            list.iter().map(|&i| map[i as usize]).filter(|&i| i != u32::MAX).collect()
        };
        let mesh = crate::mesh::Mesh {
            nodes: plan.nodes.iter().map(|&n| self.mesh.nodes[n as usize]).collect(),
            elements: plan
                .elements
                .iter()
                .map(|&e| self.mesh.elements[e as usize].map(|n| local_node[n as usize]))
                .collect(),
            node_sets: self.mesh.node_sets.iter().map(|(k, v)| (k.clone(), keep(v, &local_node))).collect(),
            element_sets: self.mesh.element_sets.iter().map(|(k, v)| (k.clone(), keep(v, &local_element))).collect(),
        };
        let by_element = |e: &u32| *e as usize;
        Model {
            mesh,
            material: self.material,
            volumetric: self.volumetric,
            particles_per_axis: self.particles_per_axis,
            boundaries: self.boundaries.clone(),
            reaction_sets: self.reaction_sets.clone(),
            base_mass: plan.nodes.iter().map(|&n| self.base_mass[n as usize]).collect(),
            ref_shapes: self.ref_shapes.clone(),
            ref_of: plan.elements.iter().map(|e| self.ref_of[by_element(e)]).collect(),
            dv0: plan.elements.iter().map(|e| self.dv0[by_element(e)]).collect(),
            step_factor: plan.elements.iter().map(|e| self.step_factor[by_element(e)]).collect(),
            prescribed: self
                .prescribed
                .iter()
                .filter(|p| local_node[p.node as usize] != u32::MAX)
                .map(|p| crate::model::Prescribed { node: local_node[p.node as usize], ..*p })
                .collect(),
            face_neighbors: plan
                .elements
                .iter()
                .map(|e| {
                    self.face_neighbors[by_element(e)]
                        .map(|o| if o == u32::MAX { o } else { local_element[o as usize] })
                })
                .collect(),
            units: self.units,
        }
    }
}

impl crate::Simulation {
    /// Whether any domain says `flag` (every domain calls it together); a
    /// whole model's own `flag`. For decisions all domains must take alike,
    /// such as stopping for Ctrl-C.
    pub fn any_domain(&mut self, flag: bool) -> bool {
        match &mut self.link {
            Some(link) => {
                let mut v = [if flag { 0.0 } else { 1.0 }];
                link.comm().min(&mut v);
                v[0] == 0.0
            }
            None => flag,
        }
    }

    /// This simulation's domain when it is one of a distributed run.
    pub fn domain_plan(&self) -> Option<&Plan> {
        self.link.as_ref().map(|l| &l.plan)
    }

    /// Re-partitions the run (after a structure change, when due) once the
    /// most loaded domain costs more than `above` times the mean (-, at
    /// least 1; below 1: never, the default). Every domain must be given the
    /// same. Nothing the run computes changes, only where. A whole model
    /// ignores it.
    pub fn set_rebalance(&mut self, above: f64) {
        if let Some(link) = &mut self.link {
            link.rebalance_above = above;
        }
    }

    /// [`Model::mesh_digest`] of the run's whole mesh (a domain's too, whatever
    /// part of it the domain has now): what a checkpoint records.
    pub fn mesh_digest(&self) -> u64 {
        self.whole_model().mesh_digest()
    }

    /// The run's whole model: a domain's copy of it ([`Link::whole`]), or
    /// the simulation's own model when it is not a domain.
    pub(crate) fn whole_model(&self) -> &Model {
        self.link.as_ref().map_or(&self.model, |l| &l.whole)
    }

    /// Re-partitions so far (0 for a whole model).
    pub fn rebalances(&self) -> usize {
        self.link.as_ref().map_or(0, |l| l.rebalances)
    }
}

impl crate::Simulation {
    /// Trades the halo's force slots once more and sums the halo nodes'
    /// forces again (to the same values): for timing one exchange (`spgcrack
    /// bench` under mpirun). Nothing without a domain link.
    pub fn exchange_halo(&mut self) {
        if let Some(link) = &mut self.link {
            link.halo_forces(&self.elem_out, &self.patch_force, &mut self.state.force, None);
        }
    }
}

impl crate::Simulation {
    /// The history row of the whole run ([`crate::history_values`]'s columns),
    /// from reductions over the domains: every domain calls it together, and
    /// it costs a few sums, not a gather. Reactions are exact sums over the
    /// owned nodes, the largest plastic strain a maximum; the rest is the same
    /// on every domain. Without a domain link it is `history_values`.
    pub fn history_row(&mut self) -> Vec<f64> {
        let mut row = crate::history_values(self);
        if self.link.is_none() {
            return row;
        }
        let mut sums: Vec<ExactSum> = (self.model.reaction_sets.iter())
            .flat_map(|set| self.reaction_sums(set).unwrap_or([ExactSum::new(); 3]))
            .collect();
        let header = crate::history_header(self);
        let column = |name: &str| header.iter().position(|h| h == name);
        let (max_eps, enriched, particles) =
            (column("max_plastic_strain"), column("enriched_elements"), column("particles"));
        let np = self.model.particles_per_axis.pow(3);
        let Some(link) = &mut self.link else { return row };
        // Every domain knows every patch (uncut patches all have n^3 particles).
        let patches = link.patch_elements.len();
        if let (Some(e), Some(p)) = (enriched, particles) {
            (row[e], row[p]) = (patches as f64, (patches * np) as f64);
        }
        let comm = link.comm();
        comm.sum_exact(&mut sums.iter_mut().collect::<Vec<_>>());
        for (i, s) in sums.iter().enumerate() {
            row[3 + i] = s.value();
        }
        if let Some(c) = max_eps {
            let mut v = [-row[c]];
            comm.min(&mut v);
            row[c] = -v[0];
        }
        row
    }
}
