//! Studies that run several simulations and compare them in one CSV and one plot.

mod convergence;
pub mod particles;
mod plot;
pub mod robustness;

pub use convergence::convergence;
pub use particles::particles;
pub use robustness::robustness;
