//! The running simulation: the fixed model, the run parameters, the state it
//! advances, and the scratch the step pipeline works in (state apart from
//! scratch, so a frame or a snapshot is a plain copy).
//!
//! - `mod.rs`: the struct, its construction and read-outs;
//! - [`step`]: the step pipeline (METHOD.md section 6);
//! - [`adapt`]: the h-adaptivity that enriches elements with particles;
//! - [`cracks`]: crack initiation and growth, calling the maths of [`crate::crack`].

mod adapt;
mod adapt_domains;
mod crack_domains;
mod cracks;
mod error;
mod params;
mod phases;
mod rebalance;
mod snapshot;
mod state;
mod step;

pub(crate) use crack_domains::ConePoint;
pub use error::SolverError;
pub use params::RunParams;
pub use phases::PhaseTimes;
pub use snapshot::Snapshot;
pub(crate) use state::NO_PATCH;
pub use state::{Energies, EnrichmentRecord, State};

use crate::element::kernel::{GaussState, KernelOut};
use crate::exact::ExactSum;
use crate::math::{self, Vec3};
use crate::model::Model;
use crate::scenario::{LoadedScenario, ScenarioError};
use crate::spg::kernel::PatchOut;

/// Default of `--max-steps`: 1e8 steps, about three days at the plate's 400 steps/s.
pub const DEFAULT_MAX_STEPS: u64 = 100_000_000;

/// Chunk of nodes for deterministic partial sums: fixed, not tied to thread count.
pub(crate) const NODE_CHUNK: usize = 2048;
/// Chunk of elements for deterministic partial reductions.
const ELEM_CHUNK: usize = 1024;

/// What one SPG particle's step costs against one hexahedron's (B-bar, 8 Gauss
/// points): `spgcrack bench --threads 1` 680 ns per element-cycle, `bench
/// --particles 4 --threads 1` 175 ns per particle-cycle, fastest of 5 each,
/// run back to back (2026-12-15, this project's 2-core machine, AVX-512, the
/// fused patch kernel; before it 573 and 244 ns, 0.43).
pub const PARTICLE_COST: f64 = 0.26;

/// One chunk's share of the element reductions.
#[derive(Clone, Copy, Debug, Default)]
struct ElemPartial {
    /// Stress work of the chunk's elements over the step (J), exactly.
    work: ExactSum,
    /// Smallest `factor_e L_e` (m).
    len: f64,
    /// The first inverted element and its Jacobian.
    bad: Option<(usize, f64)>,
}

/// Chunk of elements a substep's loops over the interface hexahedra take as one
/// piece of work (small: those hexahedra are a band of a few hundred).
pub(crate) const INTERFACE_CHUNK: usize = 64;
const _: () = assert!(ELEM_CHUNK.is_multiple_of(INTERFACE_CHUNK), "an element chunk is whole interface chunks");

/// The indices whose flag is set, by fixed chunks of the flagged array (nodes
/// by `NODE_CHUNK`, elements by `INTERFACE_CHUNK`): what a substep visits.
#[derive(Debug, Default)]
pub(crate) struct ByChunk {
    /// The flagged indices, ascending.
    items: Vec<u32>,
    /// Where each chunk starts in `items`, then the end (`chunks + 1` entries).
    starts: Vec<u32>,
}

impl ByChunk {
    /// The indices whose `flags` are set, by chunks of `chunk`.
    pub fn set(&mut self, flags: &[bool], chunk: usize) {
        self.items.clear();
        self.items.extend((0..flags.len() as u32).filter(|&n| flags[n as usize]));
        let items = &self.items;
        self.starts.clear();
        self.starts.extend(
            (0..=flags.len().div_ceil(chunk)).map(|c| items.partition_point(|&n| (n as usize) < c * chunk) as u32),
        );
    }

    /// The flagged indices of chunk `c` (indices `c * chunk ..`).
    pub fn in_chunk(&self, c: usize) -> &[u32] {
        &self.items[self.starts[c] as usize..self.starts[c + 1] as usize]
    }

    /// The flagged indices of chunks `c0..c1`.
    pub fn in_chunks(&self, c0: usize, c1: usize) -> &[u32] {
        &self.items[self.starts[c0] as usize..self.starts[c1] as usize]
    }

    /// How many indices are flagged.
    pub fn len(&self) -> usize {
        self.items.len()
    }
}

/// A simulation: model, run parameters, state and scratch.
pub struct Simulation {
    /// The fixed data.
    pub model: Model,
    /// What the run is asked to do: read by every step, editable between steps.
    pub params: RunParams,
    /// The evolving data.
    pub state: State,
    pub(crate) elem_out: Vec<KernelOut>,
    elem_partial: Vec<ElemPartial>,
    /// Per chunk of `NODE_CHUNK` nodes, a share of a nodal sum (exact, so
    /// the total has the same bits however the nodes are split).
    pub(crate) partial: Vec<ExactSum>,
    /// Force slots of the patches, `8 + n^3` per patch in patch order.
    pub(crate) patch_force: Vec<Vec3>,
    pub(crate) patch_out: Vec<PatchOut>,
    /// Elements found due for enrichment (reused buffer).
    pub(crate) adapt_due: Vec<usize>,
    /// Whether each node is fine: a patch's node, which takes the substeps of a
    /// subcycled step (set with the patches, [`Self::resize_scratch`]).
    pub(crate) fine_now: Vec<bool>,
    /// The fine nodes by `NODE_CHUNK` (set with `fine_now`): a substep visits
    /// these alone.
    pub(crate) fine_nodes: ByChunk,
    /// Whether each element is a hexahedron with a fine node: it takes the
    /// substeps too.
    pub(crate) interface: Vec<bool>,
    /// The interface hexahedra by `INTERFACE_CHUNK` (set with `interface`).
    pub(crate) interface_elements: ByChunk,
    /// Whether a prescribed component is on a fine node (set with `fine_now`):
    /// if not, a substep kicks and drifts its nodes in one pass.
    pub(crate) prescribed_fine: bool,
    /// Memory limit of the run (B): enrichment that would need more stops the
    /// run with [`SolverError::Memory`].
    pub max_memory: u64,
    /// The uncut bases built so far, by element shape (a generated mesh has one or
    /// a handful of shapes; an irregular mesh one per enriched element).
    pub(crate) bases: std::collections::HashMap<crate::spg::patch::BasisKey, crate::spg::patch::Basis>,
    /// This simulation's tie to the other domains when it is one domain of a
    /// distributed run ([`Self::distributed`]); `None` for a whole model.
    pub(crate) link: Option<crate::domain::Link>,
    /// Wall time by phase so far (observed, never read by the solver).
    pub(crate) phases: PhaseTimes,
    /// Always `Some` between calls; an `Option` so `in_pool` can lend it out.
    #[cfg(feature = "parallel")]
    pool: Option<rayon::ThreadPool>,
}

impl Simulation {
    /// Builds the simulation of a scenario. `threads`: worker threads for the element
    /// loop (`None`: all cores; results are identical for any count).
    /// Refuses a mesh that would need more memory than is available now.
    pub fn new(loaded: &LoadedScenario, threads: Option<usize>) -> Result<Self, ScenarioError> {
        Self::new_within(loaded, threads, crate::memory::default_limit())
    }

    /// [`Self::new`] with a memory limit (B, `--max-memory`), checked for the
    /// mesh before it is built and for each enrichment before its particles
    /// are made.
    pub fn new_within(loaded: &LoadedScenario, threads: Option<usize>, max_memory: u64) -> Result<Self, ScenarioError> {
        let model = Model::new_within(loaded, max_memory)?;
        let mut sim = Self::from_model(model, RunParams::new(&loaded.scenario), threads)
            .map_err(|e| ScenarioError { origin: loaded.origin.clone(), message: e.to_string() })?;
        sim.max_memory = max_memory;
        Ok(sim)
    }

    /// Builds a simulation around a model, at rest and stress-free.
    pub fn from_model(model: Model, params: RunParams, threads: Option<usize>) -> Result<Self, SolverError> {
        Self::from_model_linked(model, params, threads, None)
    }

    /// One domain of a distributed run of `whole` (every domain calls it
    /// together, with the same arguments but its own `comm`): the part of the
    /// model `partition` gives domain `comm.rank()`, stepped with its halo's
    /// forces traded through `comm` every step (`crate::domain`). Its state
    /// gathered with [`Self::gather`] is a one-domain run's, bit for bit.
    pub fn distributed(
        whole: &Model,
        params: RunParams,
        threads: Option<usize>,
        partition: &crate::partition::Partition,
        comm: Box<dyn crate::domain::Comm>,
    ) -> Result<Self, SolverError> {
        if partition.part.len() != whole.mesh.elements.len() || partition.parts != comm.size() {
            return Err(SolverError::Distributed {
                reason: format!(
                    "the partition has {} elements in {} domains; the model has {} elements and the run {} domains",
                    partition.part.len(),
                    partition.parts,
                    whole.mesh.elements.len(),
                    comm.size()
                ),
            });
        }
        let plan = crate::domain::Plan::new(&whole.mesh, partition, comm.rank());
        let model = whole.restrict(&plan);
        Self::from_model_linked(model, params, threads, Some(crate::domain::Link::new(plan, comm, whole)))
    }

    fn from_model_linked(
        model: Model,
        params: RunParams,
        threads: Option<usize>,
        link: Option<crate::domain::Link>,
    ) -> Result<Self, SolverError> {
        let nn = model.mesh.nodes.len();
        let ne = model.mesh.elements.len();
        #[cfg(feature = "parallel")]
        let pool = {
            let t = threads.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .thread_name(|i| format!("spgcrack-solver-{i}"))
                .build()
                .map_err(|e| SolverError::Threads { threads: t, reason: e.to_string() })?;
            Some(pool)
        };
        // Without threads the count does not matter: the numbers are the same.
        #[cfg(not(feature = "parallel"))]
        let _ = threads;
        let state = State {
            time: 0.0,
            step: 0,
            u: vec![[0.0; 3]; nn],
            v: vec![[0.0; 3]; nn],
            force: vec![[0.0; 3]; nn],
            energy: Energies::default(),
            dt: 0.0,
            dt_prev: 0.0,
            dt_fine: f64::INFINITY,
            substep_log2: 0,
            fine: vec![false; nn],
            substeps: 0,
            gauss: vec![GaussState::default(); ne],
            stress_work: 0.0,
            stab_energy: 0.0,
            last_work: 0.0,
            interface_lag: 0.0,
            patches: Vec::new(),
            patch_of: vec![NO_PATCH; ne],
            enrichment: EnrichmentRecord::default(),
            cracks: Vec::new(),
            crack_of: vec![crate::crack::NO_CRACK; ne],
            inv_mass: model.base_mass.iter().map(|&m| crate::math::inverse_mass(m)).collect(),
            mass: model.base_mass.clone(),
            node_offsets: Vec::new(),
            node_entries: Vec::new(),
            structure_version: 0,
        };
        let mut sim = Simulation {
            model,
            params,
            state,
            elem_out: vec![KernelOut::default(); ne],
            elem_partial: vec![ElemPartial::default(); ne.div_ceil(ELEM_CHUNK)],
            patch_force: Vec::new(),
            patch_out: Vec::new(),
            adapt_due: Vec::with_capacity(ne),
            fine_now: vec![false; nn],
            fine_nodes: ByChunk::default(),
            interface_elements: ByChunk::default(),
            prescribed_fine: false,
            interface: vec![false; ne],
            max_memory: u64::MAX,
            bases: Default::default(),
            partial: vec![ExactSum::new(); nn.div_ceil(NODE_CHUNK)],
            link,
            phases: PhaseTimes::default(),
            #[cfg(feature = "parallel")]
            pool,
        };
        sim.rebuild_assembly();
        sim.state.structure_version = 0;
        // Forces and stable step of the initial configuration.
        sim.in_pool(|s| s.compute_forces(0.0))?;
        // The phases time the stepping, not the set-up.
        sim.phases = PhaseTimes::default();
        Ok(sim)
    }

    /// Wall time spent in the step's phases (the kernels, adaptivity and
    /// crack growth) since the simulation was made: an observation of the
    /// run, which it never changes. The kernel passes of the calls that
    /// change the body between steps (`drive`, `enrich_element`,
    /// `cut_with_plane`, `set_patch_cracks`) count too.
    pub fn phase_times(&self) -> PhaseTimes {
        self.phases
    }

    /// Runs `f` inside the simulation's thread pool. Entering a pool from outside
    /// queues a job (and the queue allocates a block every 63 entries), so the public
    /// stepping calls enter once and everything inside runs on the workers.
    pub(crate) fn in_pool<R: Send>(&mut self, f: impl FnOnce(&mut Self) -> R + Send) -> R {
        #[cfg(not(feature = "parallel"))]
        return f(self);
        #[cfg(feature = "parallel")]
        match self.pool.take() {
            Some(pool) => {
                let r = pool.install(|| f(self));
                self.pool = Some(pool);
                r
            }
            None => f(self),
        }
    }

    /// Cauchy stress (Pa, Voigt `[xx, yy, zz, xy, yz, zx]`) at Gauss point `q` of
    /// element `e`.
    pub fn gauss_stress(&self, e: usize, q: usize) -> [f64; 6] {
        let g = &self.state.gauss[e];
        [0, 1, 2, 3, 4, 5].map(|c| g.stress[c][q])
    }

    /// Sets the stress of every Gauss point (an initial stress state).
    pub fn set_uniform_stress(&mut self, s: [f64; 6]) {
        for g in &mut self.state.gauss {
            for c in 0..6 {
                g.stress[c] = [s[c]; 8];
            }
        }
    }

    /// Effective plastic strain at Gauss point `q` of element `e`.
    pub fn gauss_plastic_strain(&self, e: usize, q: usize) -> f64 {
        self.state.gauss[e].eps_p[q]
    }

    /// Element damage: the mean effective plastic strain of its Gauss points (Eq. 28).
    pub fn element_plastic_strain(&self, e: usize) -> f64 {
        self.state.gauss[e].eps_p.iter().sum::<f64>() / 8.0
    }

    /// Mean Cauchy stress of an element's Gauss points (Pa, Voigt order).
    pub fn element_stress(&self, e: usize) -> [f64; 6] {
        let g = &self.state.gauss[e];
        [0, 1, 2, 3, 4, 5].map(|c| g.stress[c].iter().sum::<f64>() / 8.0)
    }

    /// Sum of the internal forces on the nodes of a set (N): the reaction the
    /// boundary exerts, METHOD.md section 1. Summed exactly, so one domain of
    /// a distributed run adds its owned nodes' share alone and the domains'
    /// shares together give the same bits ([`Self::history_row`]).
    pub fn reaction(&self, set: &str) -> Option<Vec3> {
        self.reaction_sums(set).map(|r| r.map(|s| s.value()))
    }

    /// [`Self::reaction`] unrounded, over the nodes this domain owns.
    pub(crate) fn reaction_sums(&self, set: &str) -> Option<[ExactSum; 3]> {
        let nodes = self.model.mesh.node_sets.get(set)?;
        let owned = self.link.as_ref().map(|l| &l.plan.owned[..]);
        let mut r = [ExactSum::new(); 3];
        for &n in nodes.iter().filter(|&&n| owned.is_none_or(|o| o[n as usize])) {
            for k in 0..3 {
                r[k].add(self.state.force[n as usize][k]);
            }
        }
        Some(r)
    }

    /// Current positions `X + u` of the mesh nodes (m); particles: [`Self::particles`].
    pub fn positions(&self) -> Vec<Vec3> {
        self.model.mesh.nodes.iter().zip(&self.state.u).map(|(x, u)| [x[0] + u[0], x[1] + u[1], x[2] + u[2]]).collect()
    }

    /// Number of enriched elements.
    pub fn enriched_elements(&self) -> usize {
        self.state.patches.len()
    }

    /// Whether element `e` is enriched with particles.
    pub fn is_enriched(&self, e: usize) -> bool {
        self.state.patch_of[e] != NO_PATCH
    }

    /// Whether a crack cuts element `e`.
    pub fn is_cracked(&self, e: usize) -> bool {
        self.state.crack_of[e] != crate::crack::NO_CRACK
    }

    /// What every element costs per step, in hexahedron evaluations, the
    /// weights of [`crate::partition::rcb`]: 1 for a hexahedron, its particle
    /// count times [`PARTICLE_COST`] for an SPG patch; the patches and the
    /// hexahedra at them (the fine level) times the last step's substeps.
    pub fn element_costs(&self) -> Vec<f64> {
        let substeps = (1u64 << self.state.substep_log2) as f64;
        let mut w: Vec<f64> =
            (0..self.model.mesh.elements.len()).map(|e| if self.interface[e] { substeps } else { 1.0 }).collect();
        for p in &self.state.patches {
            w[p.element as usize] = p.particle_count() as f64 * PARTICLE_COST * substeps;
        }
        w
    }

    /// Number of SPG particles.
    pub fn particle_count(&self) -> usize {
        self.state.patches.iter().map(|p| p.particle_count()).sum()
    }

    /// Every particle: current position (m), effective plastic strain, and the
    /// 1-based id of the element it belongs to.
    pub fn particles(&self) -> Vec<(Vec3, f64, u32)> {
        let mut out = Vec::with_capacity(self.particle_count());
        for p in &self.state.patches {
            for i in 0..p.particle_count() {
                let x = math::add(p.particle_x0(i), self.state.u[p.particle_node(i) as usize]);
                out.push((x, p.particle_plastic_strain(i), p.element + 1));
            }
        }
        out
    }

    /// Cauchy stress (Pa, Voigt) of every particle, in the order of [`Self::particles`].
    pub fn particle_stresses(&self) -> Vec<[f64; 6]> {
        let mut out = Vec::with_capacity(self.particle_count());
        for p in &self.state.patches {
            out.extend((0..p.particle_count()).map(|i| p.particle_stress(i)));
        }
        out
    }

    /// Element damage (Eq. 28 for a hexahedron; the particles' mean once enriched).
    pub fn element_damage(&self, e: usize) -> f64 {
        match self.state.patch_of[e] {
            NO_PATCH => self.element_plastic_strain(e),
            p => self.state.patches[p as usize].mean_plastic_strain(),
        }
    }

    /// Enriches element `e` now (as the adaptivity would), for tests and tools.
    pub fn enrich_element(&mut self, e: usize) -> Result<(), SolverError> {
        if self.state.patch_of[e] == NO_PATCH {
            self.enrich(e)?;
            self.in_pool(|s| s.compute_forces(0.0))?;
        }
        Ok(())
    }

    /// `f` of the state at each of `times` (ascending, s), stepping as far as the
    /// last one: linear between the two steps around each time, since steps do
    /// not land on the times (METHOD.md section 6). For histories of runs with
    /// different steps compared at the same times.
    pub fn sample_at<const N: usize>(
        &mut self,
        times: &[f64],
        f: impl Fn(&Simulation) -> [f64; N],
    ) -> Result<Vec<[f64; N]>, SolverError> {
        let mut before = (self.state.time, f(self));
        let mut now = before;
        let mut out = Vec::with_capacity(times.len());
        for &t in times {
            while self.state.time < t {
                before = now;
                self.step()?;
                now = (self.state.time, f(self));
            }
            let ((t0, f0), (t1, f1)) = (before, now);
            let w = if t1 > t0 { (t - t0).max(0.0) / (t1 - t0) } else { 1.0 };
            out.push(std::array::from_fn(|i| f0[i] + w * (f1[i] - f0[i])));
        }
        Ok(out)
    }

    /// A 64-bit FNV-1a hash of the state's bits: time, step, the next step, the
    /// nodal displacements, velocities and forces, every Gauss point's and
    /// particle's stress and plastic strain, and the crack triangles. Two runs
    /// with equal digests are, for every practical purpose, bit for bit the same
    /// (`summary.json` carries it, so runs can be compared without their files).
    pub fn state_digest(&self) -> u64 {
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        let mut eat = |x: f64| {
            for b in x.to_bits().to_le_bytes() {
                h = (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
            }
        };
        let st = &self.state;
        eat(st.time);
        eat(st.step as f64);
        eat(st.dt);
        for field in [&st.u, &st.v, &st.force] {
            field.iter().flatten().for_each(|&x| eat(x));
        }
        let gauss = st.gauss.iter().chain(st.patches.iter().flat_map(|p| p.state.iter()));
        for g in gauss {
            g.stress.iter().flatten().for_each(|&x| eat(x));
            g.eps_p.iter().for_each(|&x| eat(x));
        }
        for c in &st.cracks {
            c.triangles.iter().flatten().flatten().for_each(|&x| eat(x));
        }
        h
    }

    /// Total linear momentum (kg m/s).
    pub fn momentum(&self) -> Vec3 {
        let mut p = [0.0; 3];
        for (m, v) in self.state.mass.iter().zip(&self.state.v) {
            for k in 0..3 {
                p[k] += m * v[k];
            }
        }
        p
    }
}
