//! # spgcrack solver
//!
//! Explicit dynamics of elasto-plastic solids on 8-node hexahedra, enriched
//! h-adaptively with Smoothed Particle Galerkin particles where plastic strain builds
//! up, with cracks grown as triangle surfaces (docs/METHOD.md). This crate is the
//! numerics only: no GUI, no rendering, no Rerun.
//!
//! Entry points: [`scenario::load`] a scenario, build a [`Simulation`], call
//! [`Simulation::step`] or [`Simulation::advance_to`]. The steps they take depend
//! on the scenario alone: where and how often a caller stops never changes them.
//! A [`FrameBuilder`] takes [`Frame`]s, what viewers draw.
//!
//! ```
//! use solver::{FrameBuilder, Simulation, scenario};
//!
//! // The built-in tension bar to 2 ms (a `--set` override), on one thread.
//! let loaded = scenario::load("tension_bar", &["time.end_time=2e-3".to_string()])?;
//! let mut sim = Simulation::new(&loaded, Some(1))?;
//! sim.advance_to(sim.params.end_time, |_| {})?;
//! let frame = FrameBuilder::new(&sim).capture(&sim);
//! assert_eq!(frame.time, 2e-3); // the end time is landed on exactly
//! // Kinetic plus internal energy is the work the pulled end did (0.26 % off
//! // here: the kinetic energy is that of the last half step).
//! let e = sim.state.energy;
//! assert!(((e.kinetic + e.internal) / e.external - 1.0).abs() < 1e-2);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! `solver/examples/quickstart.rs` is the same as a program
//! (`cargo run --release -p solver --example quickstart`).

pub mod crack;
pub mod domain;
pub mod element;
pub mod exact;
pub mod field;
mod frame;
pub mod fuzz;
pub mod io;
pub mod material;
pub mod math;
pub mod memory;
pub mod mesh;
pub mod meshfree;
mod model;
mod output;
mod par;
pub mod partition;
pub mod scenario;
pub mod simd;
mod simulation;
mod spg;
pub mod units;

pub use field::Field;
pub use frame::{Frame, FrameBuilder, FrameCrack, FrameParticles, FrameTopology};
pub use model::Model;
pub use output::{history_header, history_values, next_frame_time};
pub use simulation::{
    DEFAULT_MAX_STEPS, Energies, EnrichmentRecord, PARTICLE_COST, PhaseTimes, RunParams, Simulation, Snapshot,
    SolverError, State,
};

/// A number as a message shows it: plain for ordinary magnitudes, in exponent
/// form for tiny or huge ones (1e-308, not 308 zeros).
pub(crate) struct Num(pub(crate) f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || (1e-4..1e6).contains(&a) || !a.is_finite() {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}
