//! The running simulation: the model, the state it advances, and the scratch the
//! step pipeline works in (state apart from scratch, so a frame is a plain copy).
//!
//! One step (METHOD.md section 6), central difference with a variable step:
//! 1. velocities `v^{n+1/2} = v^{n-1/2} - dt_n M^-1 f_int^n` on free components,
//!    the prescribed velocity at `t_{n+1/2}` on the others (their reaction does the
//!    external work);
//! 2. displacements `u^{n+1} = u^n + dt_{n+1/2} v^{n+1/2}`;
//! 3. the element kernel at every element in parallel (stress update, internal
//!    force, stress work, characteristic length), into per-element buffers;
//! 4. assembly of nodal forces in a fixed order (per node, over its element
//!    corners), so the result is bitwise the same on any number of threads;
//! 5. the next stable step `dt = cfl * min_e factor_e L_e / c` (`Model::step_factor`).

use crate::element::kernel::{GaussState, KernelOut, KernelScratch, hex8_step};
use crate::math::Vec3;
use crate::model::Model;
use crate::par::*;
use crate::scenario::{LoadedScenario, ScenarioError};
use crate::spg::kernel::{PatchOut, patch_step};
use crate::spg::patch::Patch;

/// Numerical trouble that stops a run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolverError {
    /// An element turned inside out.
    #[error(
        "element {element} inverted at t = {time:.6e} s (det F = {jacobian:.3e}): the mesh is too distorted; try a smaller time.cfl or a finer mesh"
    )]
    InvertedElement {
        /// 1-based element number.
        element: usize,
        /// Simulated time (s).
        time: f64,
        /// The offending Jacobian.
        jacobian: f64,
    },
    /// A NaN or infinity appeared.
    #[error("{what} became {value} at t = {time:.6e} s (step {step})")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// Its value.
        value: f64,
        /// Simulated time (s).
        time: f64,
        /// Step number.
        step: u64,
    },
    /// Shape functions of a patch could not be built.
    #[error("SPG shape functions at t = {time:.6e} s: {reason}")]
    Approximation {
        /// What failed, naming element and particle.
        reason: String,
        /// Simulated time (s).
        time: f64,
    },
    /// Enrichment would take more memory than the limit.
    #[error("enrichment at t = {time:.6e} s: {reason}")]
    Memory {
        /// The estimate and the limit ([`crate::memory::check`]).
        reason: String,
        /// Simulated time (s).
        time: f64,
    },
    /// The thread pool could not be built.
    #[error("cannot start {threads} worker threads: {reason}")]
    Threads {
        /// Requested count.
        threads: usize,
        /// Why.
        reason: String,
    },
}

/// Energies (J) of the whole body.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energies {
    /// Kinetic energy at the last half step.
    pub kinetic: f64,
    /// Stress work: elastic energy plus plastic dissipation.
    pub internal: f64,
    /// Work done by the prescribed boundaries (their reactions).
    pub external: f64,
}

/// What the solver advances.
#[derive(Clone, Debug)]
pub struct State {
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// Nodal displacements at `time` (m).
    pub u: Vec<Vec3>,
    /// Nodal velocities at the last half step (m/s).
    pub v: Vec<Vec3>,
    /// Nodal internal forces at `time` (N).
    pub force: Vec<Vec3>,
    /// Energies.
    pub energy: Energies,
    /// The step the next call will take (s), before any clamping.
    pub dt: f64,
    /// The last step taken (s); 0 before the first.
    pub dt_prev: f64,
    pub(crate) gauss: Vec<GaussState>,
    /// Stress work (with stabilization dissipation) since the start (J).
    pub(crate) stress_work: f64,
    /// Stored stabilization energy of the patches now (J).
    pub(crate) stab_energy: f64,
    /// The SPG patches, in the order elements were enriched.
    pub(crate) patches: Vec<Patch>,
    /// For each element, the index of its patch, or `NO_PATCH`.
    pub(crate) patch_of: Vec<u32>,
    /// Enrichment record.
    pub enrichment: EnrichmentRecord,
    /// The cracks, in order of initiation.
    pub cracks: Vec<crate::crack::Crack>,
    /// For each element, the crack that cuts it, or `u32::MAX`.
    pub(crate) crack_of: Vec<u32>,
    /// Counts changes of the approximation's structure (a patch installed or
    /// rebuilt, a crack cut): what a viewer caches per structure is valid while it stays.
    pub structure_version: u64,
}

/// Default of `--max-steps`: 1e8 steps, about three days at the plate's 400 steps/s.
pub const DEFAULT_MAX_STEPS: u64 = 100_000_000;

/// `patch_of` value of an element that is not enriched.
pub(crate) const NO_PATCH: u32 = u32::MAX;

/// What the h-adaptivity has done so far.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EnrichmentRecord {
    /// Simulated time of the first enrichment (s).
    pub first_time: Option<f64>,
    /// Largest momentum defect of a switch before its correction, relative to the
    /// enriched element's momentum scale `sum m |v|` (dimensionless).
    pub max_momentum_defect: f64,
    /// Largest change of total momentum over a switch after the correction, relative
    /// to the body's momentum scale (dimensionless).
    pub max_momentum_change: f64,
    /// Particles whose shape functions fell back to Shepard functions.
    pub shepard_points: usize,
}

/// Chunk of nodes for deterministic partial sums: fixed, not tied to thread count.
pub(crate) const NODE_CHUNK: usize = 2048;
/// Chunk of elements for deterministic partial reductions.
const ELEM_CHUNK: usize = 1024;

/// One chunk's share of the element reductions.
#[derive(Clone, Copy, Debug, Default)]
struct ElemPartial {
    work: f64,
    len: f64,
    bad: Option<(usize, f64)>,
}

/// A simulation: model, state and scratch.
pub struct Simulation {
    /// The fixed data (masses and the assembly table change when elements are enriched).
    pub model: Model,
    /// The evolving data.
    pub state: State,
    pub(crate) elem_out: Vec<KernelOut>,
    elem_partial: Vec<ElemPartial>,
    pub(crate) partial: Vec<f64>,
    /// Force slots of the patches, `8 + n^3` per patch in patch order.
    pub(crate) patch_force: Vec<Vec3>,
    pub(crate) patch_out: Vec<PatchOut>,
    /// Elements found due for enrichment (reused buffer).
    pub(crate) adapt_due: Vec<usize>,
    /// Memory limit of the run (B): enrichment that would need more stops the
    /// run with [`SolverError::Memory`].
    pub max_memory: u64,
    /// The uncut bases built so far, by element shape (a generated mesh has one or
    /// a handful of shapes; an irregular mesh one per enriched element).
    pub(crate) bases: std::collections::HashMap<crate::spg::patch::BasisKey, crate::spg::patch::Basis>,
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
        let mut sim = Self::from_model(model, threads)
            .map_err(|e| ScenarioError { origin: loaded.origin.clone(), message: e.to_string() })?;
        sim.max_memory = max_memory;
        Ok(sim)
    }

    /// Builds a simulation around a model, at rest and stress-free.
    pub fn from_model(model: Model, threads: Option<usize>) -> Result<Self, SolverError> {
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
            gauss: vec![GaussState::default(); ne],
            stress_work: 0.0,
            stab_energy: 0.0,
            patches: Vec::new(),
            patch_of: vec![NO_PATCH; ne],
            enrichment: EnrichmentRecord::default(),
            cracks: Vec::new(),
            crack_of: vec![crate::crack::growth::NO_CRACK; ne],
            structure_version: 0,
        };
        let mut sim = Simulation {
            model,
            state,
            elem_out: vec![KernelOut::default(); ne],
            elem_partial: vec![ElemPartial::default(); ne.div_ceil(ELEM_CHUNK)],
            patch_force: Vec::new(),
            patch_out: Vec::new(),
            adapt_due: Vec::with_capacity(ne),
            max_memory: u64::MAX,
            bases: Default::default(),
            partial: vec![0.0; nn.div_ceil(NODE_CHUNK)],
            #[cfg(feature = "parallel")]
            pool,
        };
        // Forces and stable step of the initial configuration.
        sim.in_pool(|s| s.elements(0.0))?;
        Ok(sim)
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

    /// The step the next call to [`Self::step`] takes (s): the stable step
    /// `state.dt`, except just before the scenario's end time, which is landed on
    /// exactly. When the end is less than two stable steps away, what is left is
    /// split into two equal steps, so no sliver of a step follows a full one.
    /// Nothing else sets dt: not an output frame, a viewer, a recording or a pause
    /// (METHOD.md section 6).
    pub fn next_dt(&self) -> f64 {
        let (dt, left) = (self.state.dt, self.model.end_time - self.state.time);
        if left <= 0.0 || left > 2.0 * dt {
            dt
        } else if left <= dt {
            left
        } else {
            0.5 * left
        }
    }

    fn step_inner(&mut self) -> Result<(), SolverError> {
        let dt = self.next_dt();
        let lands = dt == self.model.end_time - self.state.time;
        let dt_c = 0.5 * (self.state.dt_prev + dt);
        let t_half = self.state.time + 0.5 * dt;
        let model = &self.model;
        let st = &mut self.state;

        // 1-2. Free components: central difference. Then the prescribed ones.
        let update_v = |v: &mut [Vec3], f: &[Vec3]| {
            v.par_chunks_mut(NODE_CHUNK).zip(f.par_chunks(NODE_CHUNK)).enumerate().for_each(|(c, (vc, fc))| {
                let inv_mass = &model.inv_mass[c * NODE_CHUNK..];
                for i in 0..vc.len() {
                    for k in 0..3 {
                        vc[i][k] -= dt_c * inv_mass[i] * fc[i][k];
                    }
                }
            });
        };
        update_v(&mut st.v, &st.force);
        let mut w_ext = 0.0;
        for p in &model.prescribed {
            let (n, k) = (p.node as usize, p.axis as usize);
            let m = model.mass[n];
            // Undo the free update to recover v^{n-1/2}, then prescribe.
            let v_old = st.v[n][k] + dt_c * model.inv_mass[n] * st.force[n][k];
            let v_new = model.boundaries[p.boundary as usize].velocity_at(t_half);
            st.v[n][k] = v_new;
            // Reaction R = m (v_new - v_old) / dt_c + f; work R * mean velocity * dt_c.
            w_ext += 0.5 * m * (v_new * v_new - v_old * v_old) + st.force[n][k] * 0.5 * (v_new + v_old) * dt_c;
        }
        st.energy.external += w_ext;
        let update_u = |u: &mut [Vec3], v: &[Vec3], partial: &mut [f64]| {
            u.par_chunks_mut(NODE_CHUNK)
                .zip(v.par_chunks(NODE_CHUNK))
                .zip(partial.par_iter_mut())
                .enumerate()
                .for_each(|(c, ((uc, vc), ke))| {
                    let base = c * NODE_CHUNK;
                    let mut sum = 0.0;
                    for i in 0..uc.len() {
                        let m = model.mass[base + i];
                        for k in 0..3 {
                            uc[i][k] += dt * vc[i][k];
                            sum += 0.5 * m * vc[i][k] * vc[i][k];
                        }
                    }
                    *ke = sum;
                });
        };
        update_u(&mut st.u, &st.v, &mut self.partial);
        st.energy.kinetic = self.partial.iter().sum();
        // Landing on the end time: exactly it, whatever the rounding of the sum.
        st.time = if lands { model.end_time } else { st.time + dt };
        st.step += 1;
        st.dt_prev = dt;

        // 3-5, then h-adaptivity: new patches need forces and a stable step at once.
        self.elements(dt)?;
        let changed = self.adapt()? + self.grow_cracks()?;
        if changed > 0 {
            self.elements(0.0)?;
        }
        Ok(())
    }

    /// Steps still to take to the scenario's end time at the current stable step
    /// (a lower bound once elements are enriched: their steps are shorter).
    /// Infinite when the step has underflowed to zero.
    pub fn estimated_steps(&self) -> f64 {
        let left = (self.model.end_time - self.state.time).max(0.0);
        if left == 0.0 { 0.0 } else { left / self.state.dt }
    }

    /// Refuses a run estimated ([`Self::estimated_steps`]) to need more than
    /// `max` steps; the message has the estimate and says how to go on.
    pub fn check_steps(&self, max: u64) -> Result<(), String> {
        let steps = self.estimated_steps();
        if steps > max as f64 {
            return Err(format!(
                "time.end_time = {:e} s at the stable step {:.3e} s needs at least {steps:.3e} steps, more than --max-steps {max} (raise it, or shorten the run)",
                self.model.end_time, self.state.dt
            ));
        }
        Ok(())
    }

    /// Takes one step of [`Self::next_dt`].
    pub fn step(&mut self) -> Result<(), SolverError> {
        self.in_pool(|s| s.step_inner())
    }

    /// Steps until the time reaches or passes `time`, calling `each_step` after
    /// every step. `time` does not shorten a step (only the scenario's end time
    /// does), so where a caller stops, and how often, never changes the run.
    pub fn advance_to(&mut self, time: f64, mut each_step: impl FnMut(&Simulation) + Send) -> Result<(), SolverError> {
        self.in_pool(|s| {
            while s.state.time < time {
                s.step_inner()?;
                each_step(s);
            }
            Ok(())
        })
    }

    /// Runs the element kernels with the current displacements and velocities over a
    /// step of `dt`, assembles forces, and sets the next stable step.
    pub(crate) fn elements(&mut self, dt: f64) -> Result<(), SolverError> {
        let model = &self.model;
        let st = &mut self.state;
        let (u, v) = (&st.u, &st.v);
        let patch_of = &st.patch_of;
        let kernel = |gauss: &mut [GaussState], out: &mut [KernelOut]| {
            gauss.par_iter_mut().zip(out.par_iter_mut()).enumerate().with_min_len(64).for_each_init(
                KernelScratch::default,
                |scratch, (e, (gs, o))| {
                    if patch_of[e] != NO_PATCH {
                        *o = KernelOut { char_length: f64::INFINITY, min_jacobian: 1.0, ..Default::default() };
                        return;
                    }
                    let conn = &model.mesh.elements[e];
                    let mut xe = [[0.0; 3]; 8];
                    let mut ue = [[0.0; 3]; 8];
                    let mut ve = [[0.0; 3]; 8];
                    for a in 0..8 {
                        let n = conn[a] as usize;
                        ue[a] = u[n];
                        ve[a] = v[n];
                        let x0 = model.mesh.nodes[n];
                        xe[a] = [x0[0] + ue[a][0], x0[1] + ue[a][1], x0[2] + ue[a][2]];
                    }
                    *o = hex8_step(
                        &model.ref_elements[e],
                        &xe,
                        &ue,
                        &ve,
                        gs,
                        &model.material,
                        dt,
                        model.volumetric,
                        scratch,
                    );
                },
            );
        };
        let elem_out = &mut self.elem_out;
        let fe_slots = 8 * model.mesh.elements.len();
        let assemble = |force: &mut [Vec3], elem_out: &[KernelOut], patch_force: &[Vec3]| {
            force.par_iter_mut().enumerate().with_min_len(256).for_each(|(n, f)| {
                let mut s = [0.0; 3];
                let (a, b) = (model.node_offsets[n] as usize, model.node_offsets[n + 1] as usize);
                for &entry in &model.node_entries[a..b] {
                    let entry = entry as usize;
                    let fe = if entry < fe_slots {
                        &elem_out[entry / 8].force[entry % 8]
                    } else {
                        &patch_force[entry - fe_slots]
                    };
                    s[0] += fe[0];
                    s[1] += fe[1];
                    s[2] += fe[2];
                }
                *f = s;
            });
        };
        kernel(&mut st.gauss, elem_out);
        let slots = model.patch_slots();
        let mat = &model.material;
        let mean_dilatation = model.volumetric == crate::element::Volumetric::MeanDilatation;
        st.patches
            .par_iter_mut()
            .zip(self.patch_force.par_chunks_mut(slots))
            .zip(self.patch_out.par_iter_mut())
            .for_each_init(KernelScratch::default, |scratch, ((p, f), o)| {
                *o = patch_step(p, u, v, mat, dt, mean_dilatation, scratch, f)
            });
        assemble(&mut st.force, elem_out, &self.patch_force);
        // Per-chunk reductions in parallel, combined in chunk order: the same sums
        // on any number of threads.
        self.elem_partial.par_iter_mut().zip(self.elem_out.par_chunks(ELEM_CHUNK)).enumerate().for_each(
            |(c, (p, chunk))| {
                let mut r = ElemPartial { work: 0.0, len: f64::INFINITY, bad: None };
                for (i, o) in chunk.iter().enumerate() {
                    r.work += o.energy;
                    r.len = r.len.min(o.char_length * model.step_factor[c * ELEM_CHUNK + i]);
                    if !(o.min_jacobian > 0.0) && r.bad.is_none() {
                        r.bad = Some((c * ELEM_CHUNK + i, o.min_jacobian));
                    }
                }
                *p = r;
            },
        );
        let mut work = 0.0;
        let mut len = f64::INFINITY;
        for p in &self.elem_partial {
            work += p.work;
            len = len.min(p.len);
            if let Some((e, jacobian)) = p.bad {
                return Err(SolverError::InvertedElement { element: e + 1, time: st.time, jacobian });
            }
        }
        let wave = model.material.wave_speed();
        let mut dt_next = model.cfl * len / wave;
        let mut stab = 0.0;
        for (i, o) in self.patch_out.iter().enumerate() {
            work += o.work;
            stab += o.stab_energy;
            dt_next = dt_next.min(model.enrichment.particle_cfl * o.dt_critical);
            if !(o.min_jacobian > 0.0) {
                let element = st.patches[i].element as usize + 1;
                return Err(SolverError::InvertedElement { element, time: st.time, jacobian: o.min_jacobian });
            }
        }
        st.stress_work += work;
        st.stab_energy = stab;
        st.energy.internal = st.stress_work + st.stab_energy;
        for (what, value) in [("internal energy", st.energy.internal), ("kinetic energy", st.energy.kinetic)] {
            if !value.is_finite() {
                return Err(SolverError::NonFinite { what, value, time: st.time, step: st.step });
            }
        }
        st.dt = dt_next;
        Ok(())
    }

    /// Sets displacements and velocities directly and runs the element kernels over
    /// a step of `dt`, as if the body had moved that way: for tests that drive the
    /// kinematics (patch tests, objectivity). Time advances by `dt`.
    pub fn drive(&mut self, u: &[Vec3], v: &[Vec3], dt: f64) -> Result<(), SolverError> {
        self.state.u.copy_from_slice(u);
        self.state.v.copy_from_slice(v);
        self.state.time += dt;
        self.state.step += 1;
        self.in_pool(|s| s.elements(dt))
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
    /// boundary exerts, METHOD.md section 1.
    pub fn reaction(&self, set: &str) -> Option<Vec3> {
        let nodes = self.model.mesh.node_sets.get(set)?;
        let mut r = [0.0; 3];
        for &n in nodes {
            for k in 0..3 {
                r[k] += self.state.force[n as usize][k];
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

    /// Number of SPG particles.
    pub fn particle_count(&self) -> usize {
        self.state.patches.iter().map(|p| p.particles()).sum()
    }

    /// Every particle: current position (m), effective plastic strain, and the
    /// 1-based id of the element it belongs to.
    pub fn particles(&self) -> Vec<(Vec3, f64, u32)> {
        let mut out = Vec::with_capacity(self.particle_count());
        for p in &self.state.patches {
            for i in 0..p.particles() {
                let x0 = p.x0[8 + i];
                let u = self.state.u[p.nodes[8 + i] as usize];
                out.push(([x0[0] + u[0], x0[1] + u[1], x0[2] + u[2]], p.gauss[i / 8].eps_p[i % 8], p.element + 1));
            }
        }
        out
    }

    /// Cauchy stress (Pa, Voigt) of every particle, in the order of [`Self::particles`].
    pub fn particle_stresses(&self) -> Vec<[f64; 6]> {
        let mut out = Vec::with_capacity(self.particle_count());
        for p in &self.state.patches {
            for i in 0..p.particles() {
                let g = &p.gauss[i / 8];
                out.push([0, 1, 2, 3, 4, 5].map(|c| g.stress[c][i % 8]));
            }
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
            self.rebuild_assembly();
            self.in_pool(|s| s.elements(0.0))?;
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
        let gauss = st.gauss.iter().chain(st.patches.iter().flat_map(|p| p.gauss.iter()));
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
        for (m, v) in self.model.mass.iter().zip(&self.state.v) {
            for k in 0..3 {
                p[k] += m * v[k];
            }
        }
        p
    }
}
