//! What the solver advances: plain data, so a frame or a snapshot is a copy.

use crate::element::kernel::GaussState;
use crate::math::Vec3;
use crate::spg::patch::Patch;

/// Energies (J) of the whole body.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Energies {
    /// Kinetic energy at the last half step.
    pub kinetic: f64,
    /// Stress work: elastic energy plus plastic dissipation, at the last half
    /// step (`State::internal_energy`).
    pub internal: f64,
    /// Work done by the prescribed boundaries (their reactions).
    pub external: f64,
}

impl Energies {
    /// The energy balance error `(KE + IE - W) / |W|` (-); `W` of 0 counts as
    /// the smallest positive number, so it is finite.
    pub fn balance_error(&self) -> f64 {
        (self.kinetic + self.internal - self.external) / self.external.abs().max(f64::MIN_POSITIVE)
    }
}

/// What the solver advances.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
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
    /// The patches' stable step (s; infinite without patches). With subcycling
    /// `dt` is the hexahedra's and the patches' nodes take `2^k` substeps of
    /// at most this each step; without, `dt` is the smaller of the two.
    pub dt_fine: f64,
    /// `k` of the last step: its fine nodes took `2^k` substeps of `dt_prev / 2^k`.
    pub substep_log2: u32,
    /// Whether each node took the substeps in the last step (a patch's node).
    pub(crate) fine: Vec<bool>,
    /// Substeps of the fine nodes since the start: the sum of `2^k` over the
    /// steps (equal to `step` without subcycling).
    pub substeps: u64,
    pub(crate) gauss: Vec<GaussState>,
    /// Stress work (with stabilization dissipation) since the start (J).
    pub(crate) stress_work: f64,
    /// Stored stabilization energy of the patches now (J).
    pub(crate) stab_energy: f64,
    /// Stress work of the last evaluation of every element (J): the step of a
    /// coarse one, the last substep of a fine one. Half of it lies past the
    /// half step where the kinetic energy and the external work are taken.
    pub(crate) last_work: f64,
    /// Work the interface hexahedra took from their coarse nodes between the
    /// coarse nodes' half step and the fine nodes' (J; 0 without subcycling):
    /// in the stress work, not yet in the coarse nodes' kinetic energy.
    pub(crate) interface_lag: f64,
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
    /// Lumped nodal masses now (kg): the mesh's, with each enriched element's
    /// share replaced by its patch's Eq. 22 masses, particles included.
    pub mass: Vec<f64>,
    /// `1 / mass` (0 where the mass is 0).
    pub(crate) inv_mass: Vec<f64>,
    /// For node `n`, `node_entries[node_offsets[n]..node_offsets[n + 1]]` lists
    /// its force slots: `8 * element + local corner` of every hexahedron corner
    /// at it, then `8 * elements + patch * slots + local node` of every patch
    /// node. Rebuilt when patches change (`Simulation::rebuild_assembly`).
    pub(crate) node_offsets: Vec<u32>,
    pub(crate) node_entries: Vec<u32>,
    /// Counts changes of the approximation's structure (a patch installed or
    /// rebuilt, a crack cut): what a viewer caches per structure is valid while it stays.
    pub structure_version: u64,
}

impl State {
    /// The internal energy at the half step (J), where the kinetic energy (the
    /// velocities `v^{n+1/2}`) and the external work (to `t_{n+1/2}`) are: the
    /// stress work to `t_{n+1}` less half the last step's, plus the stored
    /// stabilization energy. A subcycled step's interface hexahedra took work
    /// from their coarse nodes also between those nodes' half step and the
    /// fine nodes' (`interface_lag`). Taken at `t_{n+1}` instead, the balance `KE + IE
    /// - W` would be off by half a step's work, an error of order `dt / t`.
    pub(crate) fn internal_energy(&self) -> f64 {
        self.stress_work - 0.5 * self.last_work - self.interface_lag + self.stab_energy
    }
}

/// `patch_of` value of an element that is not enriched.
pub(crate) const NO_PATCH: u32 = u32::MAX;

/// What the h-adaptivity has done so far.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnrichmentRecord {
    /// Simulated time of the first enrichment (s).
    pub first_time: Option<f64>,
    /// Largest momentum defect of a switch before its correction, relative to the
    /// enriched element's momentum scale `sum m |v|` (dimensionless).
    pub max_momentum_defect: f64,
    /// Largest change of total momentum over a switch after the correction (at
    /// the patch's nodes, the only ones whose masses or velocities change),
    /// relative to the body's momentum scale `sum m |v|` before the check that
    /// made the patch (dimensionless).
    pub max_momentum_change: f64,
    /// Particles whose shape functions fell back to Shepard functions.
    pub shepard_points: usize,
}
