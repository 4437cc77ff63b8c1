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

mod adapt;
pub mod crack;
pub mod element;
mod frame;
pub mod io;
pub mod material;
pub mod math;
pub mod mesh;
pub mod meshfree;
mod model;
mod output;
mod par;
pub mod scenario;
pub mod simd;
mod simulation;
mod spg;

pub use frame::{Frame, FrameBuilder, FrameCrack, FrameParticles, FrameTopology};
pub use model::Model;
pub use output::{history_header, history_values};
pub use simulation::{Energies, EnrichmentRecord, Simulation, SolverError, State};
