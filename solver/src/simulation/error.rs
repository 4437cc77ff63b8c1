//! What stops a run.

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
    /// A snapshot does not fit the model it is restored into.
    #[error("the snapshot does not fit the model: {reason}")]
    Snapshot {
        /// What does not fit.
        reason: String,
    },
    /// A distributed run (one domain per MPI rank) cannot do this.
    #[error("{reason}")]
    Distributed {
        /// What, and what to do instead.
        reason: String,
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
