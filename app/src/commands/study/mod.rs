//! Studies that run several simulations and compare them in one CSV and one plot.

mod convergence;
pub mod particles;
mod plot;
pub mod robustness;

pub use convergence::{ConvergenceArgs, convergence};
pub use particles::{ParticleStudyArgs, particles};
pub use robustness::{RobustnessArgs, robustness};
