//! The scenario's parameter structs. Every physical field states its unit; the
//! scenario's `units` note says which unit system its numbers are in (the solver
//! assumes none, it only needs them consistent).

use crate::Num;
use crate::material::MaterialParams;
use crate::mesh::{BarsParams, BlockParams, PlateParams};
use serde::{Deserialize, Serialize};

/// Everything about a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Human-readable name.
    pub name: String,
    /// What the scenario models and where its numbers come from.
    #[serde(default)]
    pub description: String,
    /// The consistent unit system every number is in: `"SI"` (default),
    /// `"mm-t-s"`, `"mm-ms-kg"` or `"mm-ms-g"` ([`crate::units`]). The solver is
    /// unit-free; labels, defaults and the plausibility check follow this.
    #[serde(default)]
    pub units: crate::units::UnitSystem,
    /// The mesh: a generator with its parameters, or a file, and an optional jitter.
    pub mesh: MeshSection,
    /// The material.
    pub material: MaterialParams,
    /// Boundary conditions on node sets.
    #[serde(default)]
    pub boundary: Vec<BoundarySpec>,
    /// Time stepping.
    pub time: TimeParams,
    /// Output frames.
    #[serde(default)]
    pub output: OutputParams,
    /// Element formulation.
    #[serde(default)]
    pub element: ElementParams,
    /// h-adaptive SPG enrichment.
    #[serde(default)]
    pub enrichment: EnrichmentParams,
    /// Crack initiation and growth.
    #[serde(default)]
    pub crack: CrackParams,
}

/// The `[mesh]` table: where the mesh comes from, and a small seeded perturbation
/// of its interior nodes (for robustness studies).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeshSection {
    /// The generator and its parameters, or a file.
    #[serde(flatten)]
    pub spec: MeshSpec,
    /// Relative jitter of the interior node coordinates (dimensionless), in [0, 0.01].
    /// Default 0. Each node not on the body's surface moves by `jitter * h` times a
    /// seeded uniform random vector in `[-1, 1]^3`, `h` the cube root of the
    /// smallest element volume; surface nodes (notch faces included) stay, so the
    /// geometry and the loads do not change. `spgcrack study robustness` uses 1e-6.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub jitter: f64,
    /// Seed of the jitter's random numbers (any integer >= 0). Default 1.
    #[serde(default = "default_jitter_seed", skip_serializing_if = "is_default_seed")]
    pub jitter_seed: u64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

fn default_jitter_seed() -> u64 {
    1
}

fn is_default_seed(s: &u64) -> bool {
    *s == default_jitter_seed()
}

/// Where the mesh comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "generator", rename_all = "snake_case")]
pub enum MeshSpec {
    /// A box of equal hexahedra.
    Block(BlockParams),
    /// The offset double-notched plate benchmark.
    NotchedPlate(PlateParams),
    /// The lap-jointed bars benchmark.
    JointedBars(BarsParams),
    /// A mesh file (`.inp` or `.k`), relative to the scenario file.
    File {
        /// Path of the mesh file.
        path: String,
    },
}

impl MeshSpec {
    /// Hexahedra a generator makes, known before the mesh is built (`None` for
    /// a mesh file: its count is known once it is read).
    pub fn element_count(&self) -> Option<u64> {
        match self {
            MeshSpec::Block(p) => Some(p.element_count()),
            MeshSpec::NotchedPlate(p) => Some(p.element_count()),
            MeshSpec::JointedBars(p) => Some(p.element_count()),
            MeshSpec::File { .. } => None,
        }
    }
}

/// A displacement direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// x
    X,
    /// y
    Y,
    /// z
    Z,
}

/// What a boundary condition prescribes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundaryKind {
    /// Zero velocity (and so zero displacement) in the given components.
    Fixed,
    /// The given velocity, constant or ramped from zero.
    #[default]
    Velocity,
}

/// A boundary condition on the nodes of a named set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundarySpec {
    /// Name of the node set.
    pub set: String,
    /// `fixed` or `velocity`.
    #[serde(default)]
    pub kind: BoundaryKind,
    /// The components it prescribes, e.g. `["y"]`.
    pub components: Vec<Axis>,
    /// Prescribed velocity (m/s) for `velocity`; must be 0 or absent for `fixed`.
    #[serde(default)]
    pub velocity: f64,
    /// Time (s) over which the velocity ramps linearly from zero; 0 applies it at once.
    #[serde(default)]
    pub ramp_time: f64,
}

impl BoundarySpec {
    /// The prescribed velocity (m/s) at time `t` (s).
    pub fn velocity_at(&self, t: f64) -> f64 {
        match self.kind {
            BoundaryKind::Fixed => 0.0,
            BoundaryKind::Velocity if self.ramp_time > 0.0 => self.velocity * (t / self.ramp_time).clamp(0.0, 1.0),
            BoundaryKind::Velocity => self.velocity,
        }
    }
}

/// Time stepping.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeParams {
    /// Simulated end time (s). Must be > 0.
    pub end_time: f64,
    /// Fraction of the stable step taken, in [0.001, 1]. Default 0.9. The stable step is
    /// the smallest element's critical step on its own (`V_e / A_max / c` times a
    /// factor per element shape: 0.73 for a cube at Poisson's ratio 0.3), which
    /// bounds the mesh's.
    #[serde(default = "default_cfl")]
    pub cfl: f64,
    /// Subcycling (default true): the nodes of the SPG patches take `2^k`
    /// substeps of between a half and the whole of their own stable step
    /// within each step of the hexahedra, and so do the hexahedra that touch
    /// them (Belytschko, Yen and Mullen's nodal partition; ARCHITECTURE.md
    /// "Subcycling"); the hexahedra's step is then their own stable step or
    /// `2^k` of the substep, whichever costs less. False: the whole body
    /// takes the patches' step once one element is enriched.
    #[serde(default = "default_subcycling")]
    pub subcycling: bool,
}

fn default_cfl() -> f64 {
    0.9
}

fn default_subcycling() -> bool {
    true
}

/// Output frames: one `history.csv` row per frame, VTK every `--vtk-every` frames.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputParams {
    /// Simulated time between frames (s); 0 means 100 frames over the run.
    pub interval: f64,
    /// Most frames a run may ask for (`time.end_time / interval`), >= 1. Default
    /// 100000 (about 30 MB of `history.csv`); raise it for finer histories.
    pub max_frames: u64,
}

impl Default for OutputParams {
    fn default() -> Self {
        OutputParams { interval: 0.0, max_frames: 100_000 }
    }
}

/// Element formulation.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ElementParams {
    /// Volumetric treatment: `mean_dilatation` (B-bar, default) or `full` (plain
    /// 2x2x2 integration, which locks in plastic flow; for comparison only).
    pub volumetric: crate::element::Volumetric,
}

/// h-adaptive SPG enrichment (section 4 of METHOD.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnrichmentParams {
    /// Whether elements are enriched at all.
    pub enabled: bool,
    /// Element damage (mean effective plastic strain, dimensionless) at which an
    /// element is enriched. Paper: 0.0035. Must be > 0 and <= `crack.threshold`.
    pub adapt_threshold: f64,
    /// Particles per axis in an enriched element (n, giving n^3 particles): 2, 3 or 4.
    /// Paper: 4.
    pub particles_per_axis: usize,
    /// Steps between adaptivity and crack-growth checks (>= 1). Keep it 1:
    /// the plate's cracks are not converged in the time between checks (two
    /// cracks at every step's checks, four in most runs at every 2nd
    /// subcycled step, METHOD.md 8.5).
    pub check_interval: usize,
    /// Prior of the GMF shape functions: `gaussian` (default; every node of the
    /// element is seen, so each particle is strictly inside their hull), `spline`
    /// (cubic B-spline of support `support_factor` x spacing) or `uniform`.
    pub prior: PriorKind,
    /// Locality gamma of the Gaussian prior, `beta = gamma / spacing^2`, in [0.5, 10].
    /// Default 3.
    pub gamma: f64,
    /// Kernel support of the spline prior as a multiple of the particle spacing, in
    /// [1, 4]. Default 2. Near the element's faces a support this small leaves
    /// particles on the hull of what they see (Shepard fallback, counted).
    pub support_factor: f64,
    /// Stiffness of the SPG stabilization, as a fraction of `(lambda + 2 mu) V / s^2`
    /// per particle (dimensionless, >= 0). Default 10: it puts the particles' odd-even
    /// modes above the elastic modes the mesh carries (at 0.1 some sat below a free
    /// bar's first bending mode) and costs 1-2 % of the particle step. See
    /// docs/METHOD.md section 8.2.
    pub stabilization: f64,
    /// Damping of the stabilization as a fraction of critical (dimensionless, >= 0).
    /// Default 0.2.
    pub stabilization_damping: f64,
    /// Fraction of each patch's critical step (power iteration on the patch's own
    /// stiffness and Eq. 22 masses, recomputed when a crack changes them) used as
    /// the particles' step, in (0, 1]. Default 0.8. For an uncut patch the critical
    /// step is about 0.42, 0.35 and 0.30 s / c for n = 2, 3, 4 (the corner nodes'
    /// Eq. 22 masses are small); `tests/tests/spg_verification.rs` checks it.
    pub particle_cfl: f64,
    /// How a patch's lumped masses `M_I = int rho Psi_I dV` (the row sums of
    /// its consistent mass) are integrated: `nodal` (default; Eq. 22 as the
    /// paper writes it, `sum_N rho Psi_I(X_N) V_N`) or `cells` (over each
    /// particle's cell by its particle and its 24 face points). Read when a
    /// patch's shape functions are built. See [`MassRule`].
    pub mass: MassRule,
}

/// The quadrature of a patch's lumped masses `M_I = int rho Psi_I dV`.
///
/// Both rules give the patch the element's whole mass (the shape functions sum
/// to 1 at every point) and differ in how it is shared out. At the particles
/// alone (`nodal`) a corner node gets 0.04 of its share by a fine quadrature
/// (0.0070 against 0.179 kg in a bars element of 83 mm, n = 4): its function
/// is small at every particle and large between them and the corner. Its tiny
/// mass sets the patch's stable step (about 0.30 s / c for n = 4).
/// `cells` gets 0.85 of the corner's share and a step 4.3 times as long.
/// docs/METHOD.md section 8.5 has the numbers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MassRule {
    /// Eq. 22: `M_I = sum_N rho Psi_I(X_N) V_N`, the particles as the points.
    #[default]
    Nodal,
    /// `M_I = sum_N rho V_N (0.4 Psi_I(X_N) + 0.025 sum_f Psi_I(x_f))` over the
    /// particle and the 24 face points `x_f` (2x2 Gauss points a face) of each
    /// particle's cell: exact for cubic functions over a box cell, and the
    /// points are those the smoothed gradients use, so it takes no more
    /// shape-function solves.
    Cells,
}

/// The prior weight function of the GMF approximation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PriorKind {
    /// `exp(-gamma r^2 / s^2)`.
    #[default]
    Gaussian,
    /// Cubic B-spline of `r / (support_factor s)`.
    Spline,
    /// `1`.
    Uniform,
}

impl Default for EnrichmentParams {
    fn default() -> Self {
        EnrichmentParams {
            enabled: true,
            adapt_threshold: 0.0035,
            particles_per_axis: 4,
            check_interval: 1,
            prior: PriorKind::Gaussian,
            gamma: 3.0,
            support_factor: 2.0,
            stabilization: 10.0,
            stabilization_damping: 0.2,
            particle_cfl: 0.8,
            mass: MassRule::Nodal,
        }
    }
}

/// Crack initiation and propagation (section 5 of METHOD.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CrackParams {
    /// Whether cracks initiate and grow.
    pub enabled: bool,
    /// Non-local damage (effective plastic strain) that initiates and advances a
    /// crack. Paper: 0.004. Must be > 0.
    pub threshold: f64,
    /// Temperature of the damage-centre weights `exp(D / tau)` (Eq. 31), > 0.
    /// Default 0.001: the paper's 1 puts the centre at the element centroid for
    /// damage of order 0.004, so cracks could only run along element rows; with
    /// 0.001 the weights span a factor of about e^4 over an element and the centre
    /// follows the damage (the notched plate's cracks turn towards each other). Far
    /// past the threshold it follows the single most damaged particle, often on a
    /// shear band; `max_kink_deg` bounds how far the cut turns with it. Checked
    /// again with the crack-speed limit (2026-12): with 1 the plate's cracks still
    /// run along element rows and do not link by 70 ms; 0.0005 and 0.001 link at
    /// 46.9 and 47.0 ms, so 0.001 stays.
    pub tau: f64,
    /// Non-local averaging radius r_c as a fraction of the element size, in (0, 1].
    pub nonlocal_radius: f64,
    /// Opening angle of the front's search cone (degrees), in (0, 180]. Paper: 150.
    pub cone_angle_deg: f64,
    /// Radius of the search cone as a multiple of the element size, > 0. Default 1.
    pub cone_radius: f64,
    /// Largest angle (degrees) between a grown cut's normal and the maximum
    /// principal stress direction at the next element's damage centre, in [0, 90].
    /// The paper's plane (through the front segment and the damage centre) is turned
    /// about the segment to this limit when it deviates more, so a crack cannot run
    /// along the load (damage alone spreads in every direction through a yielding
    /// ligament). 0: mode I growth; 90: the paper's plane unchanged. Default 20:
    /// with the crack-speed limit (2026-12) the notched plate's cracks link at 47.0
    /// ms with 20, at 51.8 ms with 45 and at 53.5 ms with 90, where they also run
    /// along the load up and down the ligament (138 enriched elements and 5100 m^2
    /// of crack against 74 and 2660 m^2 with 20). The limit was chosen while cracks
    /// could jump (then: 45 ms with 20, a loop at 52 ms with 90); it still serves.
    pub max_kink_deg: f64,
    /// Largest crack-tip speed (m/s), > 0; `inf` gives the paper's unlimited rule.
    /// Default (absent): the material's Rayleigh wave speed, the root of the
    /// Rayleigh equation (`MaterialParams::rayleigh_wave_speed`; about
    /// `c_s (0.862 + 1.14 nu) / (1 + nu)`, `c_s = sqrt(mu / rho)`): 2829.6 m/s for
    /// the benchmarks' steel. A front segment born at `t_0` cuts the next element only
    /// once `t - t_0 >= d / max_speed`, `d` the distance from the segment to that
    /// element's damage centre (METHOD.md section 5, "Crack speed"). Without it a
    /// yielded ligament was crossed one element per step, at 9 to 30 km/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed: Option<f64>,
}

impl Default for CrackParams {
    fn default() -> Self {
        CrackParams {
            enabled: true,
            threshold: 0.004,
            tau: 0.001,
            nonlocal_radius: 0.5,
            cone_angle_deg: 150.0,
            cone_radius: 1.0,
            max_kink_deg: 20.0,
            max_speed: None,
        }
    }
}

fn check(ok: bool, name: &str, value: impl std::fmt::Display, range: &str) -> Result<(), String> {
    if ok { Ok(()) } else { Err(format!("{name} = {value} is out of range: must be {range}")) }
}

impl Scenario {
    /// Checks every parameter's range; the error names the parameter, its value and
    /// the allowed range. Node sets are checked when the mesh is built.
    pub fn validate(&self) -> Result<(), String> {
        self.material.validate()?;
        let m = &self.mesh;
        check((0.0..=0.01).contains(&m.jitter), "mesh.jitter", m.jitter, "in [0, 0.01]")?;
        match &m.spec {
            MeshSpec::Block(p) => p.validate()?,
            MeshSpec::NotchedPlate(p) => p.validate()?,
            MeshSpec::JointedBars(p) => p.validate()?,
            MeshSpec::File { path } => check(!path.is_empty(), "mesh.path", "\"\"", "a file path")?,
        }
        let t = &self.time;
        check(t.end_time > 0.0 && t.end_time.is_finite(), "time.end_time", Num(t.end_time), "> 0")?;
        check(t.cfl >= 1e-3 && t.cfl <= 1.0, "time.cfl", Num(t.cfl), "in [0.001, 1]")?;
        let o = &self.output;
        check(o.interval >= 0.0 && o.interval.is_finite(), "output.interval", Num(o.interval), ">= 0")?;
        check(o.max_frames >= 1, "output.max_frames", o.max_frames, ">= 1")?;
        let frames = t.end_time / self.frame_interval();
        check(
            frames <= o.max_frames as f64,
            "output.interval",
            Num(o.interval),
            &format!(
                "at least time.end_time / output.max_frames = {:e} s ({frames:.3e} frames asked for, at most output.max_frames = {}; raise it to allow more)",
                t.end_time / o.max_frames as f64,
                o.max_frames
            ),
        )?;
        for (i, b) in self.boundary.iter().enumerate() {
            let name = format!("boundary.{i}");
            check(!b.components.is_empty(), &format!("{name}.components"), "[]", "a non-empty list of x, y, z")?;
            check(b.velocity.is_finite(), &format!("{name}.velocity"), b.velocity, "finite")?;
            check(b.ramp_time >= 0.0, &format!("{name}.ramp_time"), b.ramp_time, ">= 0")?;
            if b.kind == BoundaryKind::Fixed {
                check(b.velocity == 0.0, &format!("{name}.velocity"), b.velocity, "0 for a fixed boundary")?;
            }
        }
        let e = &self.enrichment;
        let c = &self.crack;
        check(e.adapt_threshold > 0.0, "enrichment.adapt_threshold", e.adapt_threshold, "> 0")?;
        check(c.threshold > 0.0, "crack.threshold", c.threshold, "> 0")?;
        check(
            e.adapt_threshold <= c.threshold,
            "enrichment.adapt_threshold",
            e.adapt_threshold,
            &format!("<= crack.threshold ({})", c.threshold),
        )?;
        check(
            (2..=4).contains(&e.particles_per_axis),
            "enrichment.particles_per_axis",
            e.particles_per_axis,
            "2, 3 or 4",
        )?;
        check(e.check_interval >= 1, "enrichment.check_interval", e.check_interval, ">= 1")?;
        check((1.0..=4.0).contains(&e.support_factor), "enrichment.support_factor", e.support_factor, "in [1, 4]")?;
        check((0.5..=10.0).contains(&e.gamma), "enrichment.gamma", e.gamma, "in [0.5, 10]")?;
        check(e.stabilization >= 0.0, "enrichment.stabilization", e.stabilization, ">= 0")?;
        check(e.stabilization_damping >= 0.0, "enrichment.stabilization_damping", e.stabilization_damping, ">= 0")?;
        check(e.particle_cfl > 0.0 && e.particle_cfl <= 1.0, "enrichment.particle_cfl", e.particle_cfl, "in (0, 1]")?;
        check(c.tau > 0.0, "crack.tau", c.tau, "> 0")?;
        check(
            c.nonlocal_radius > 0.0 && c.nonlocal_radius <= 1.0,
            "crack.nonlocal_radius",
            c.nonlocal_radius,
            "in (0, 1]",
        )?;
        check(
            c.cone_angle_deg > 0.0 && c.cone_angle_deg <= 180.0,
            "crack.cone_angle_deg",
            c.cone_angle_deg,
            "in (0, 180]",
        )?;
        check(c.cone_radius > 0.0, "crack.cone_radius", c.cone_radius, "> 0")?;
        check((0.0..=90.0).contains(&c.max_kink_deg), "crack.max_kink_deg", c.max_kink_deg, "in [0, 90]")?;
        if let Some(v) = c.max_speed {
            check(v > 0.0, "crack.max_speed", v, "> 0 (m/s; inf for no limit)")?;
        }
        Ok(())
    }

    /// The same physical scenario with its numbers in the unit system `to`:
    /// moduli, density, velocities, times, lengths of a generated mesh and the
    /// crack-speed limit converted. A mesh file's coordinates are not touched:
    /// they are read in `to` (what choosing the units of a bare deck means).
    pub fn in_units(&self, to: crate::units::UnitSystem) -> Scenario {
        let (a, b) = (self.units.table(), to.table());
        let stress = a.stress.si / b.stress.si;
        let length = a.length.si / b.length.si;
        let time = a.time.si / b.time.si;
        let velocity = a.velocity.si / b.velocity.si;
        let mut s = self.clone();
        s.units = to;
        let m = &mut s.material;
        m.youngs_modulus *= stress;
        m.yield_stress *= stress;
        m.hardening_modulus *= stress;
        m.density *= a.density.si / b.density.si;
        for bc in &mut s.boundary {
            bc.velocity *= velocity;
            bc.ramp_time *= time;
        }
        s.time.end_time *= time;
        s.output.interval *= time;
        if let Some(v) = &mut s.crack.max_speed {
            *v *= velocity;
        }
        match &mut s.mesh.spec {
            MeshSpec::Block(p) => {
                p.size = p.size.map(|x| x * length);
                p.origin = p.origin.map(|x| x * length);
            }
            MeshSpec::NotchedPlate(p) => {
                p.width *= length;
                p.height *= length;
                p.thickness *= length;
            }
            MeshSpec::JointedBars(p) => {
                p.top_length *= length;
                p.bottom_length *= length;
                p.section *= length;
                p.overlap *= length;
            }
            MeshSpec::File { .. } => {}
        }
        s
    }

    /// What looks wrong without being invalid: a material off by the classic
    /// factor of 1e3 or more for the scenario's unit system
    /// ([`crate::units::UnitSystem::plausibility`]). The run goes on.
    pub fn warnings(&self) -> Vec<String> {
        self.units.plausibility(self.material.youngs_modulus, self.material.density).into_iter().collect()
    }

    /// The crack-tip speed limit (velocity unit of the scenario) in effect:
    /// `crack.max_speed`, or the material's Rayleigh wave speed.
    pub fn crack_speed_limit(&self) -> f64 {
        self.crack.max_speed.unwrap_or_else(|| self.material.rayleigh_wave_speed())
    }

    /// The output interval (s) in effect: the stated one, or end time / 100.
    pub fn frame_interval(&self) -> f64 {
        if self.output.interval > 0.0 { self.output.interval } else { self.time.end_time / 100.0 }
    }
}
