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

pub mod crack;
pub mod element;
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
pub mod scenario;
pub mod simd;
mod simulation;
mod spg;
pub mod units;

pub use frame::{Frame, FrameBuilder, FrameCrack, FrameParticles, FrameTopology};
pub use model::Model;
pub use output::{history_header, history_values, next_frame_time};
pub use simulation::{DEFAULT_MAX_STEPS, Energies, EnrichmentRecord, RunParams, Simulation, SolverError, State};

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
