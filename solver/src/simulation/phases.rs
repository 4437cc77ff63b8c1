//! Wall time by phase of the step: the kernels against everything else, so
//! `spgcrack bench --subcycling` can say what bounds its speed-up. It observes
//! the run and never changes it: nothing in the solver reads it back, and it is
//! not part of the state (not checkpointed, not in the digest). In the browser
//! build (wasm32) there is no clock and the times stay 0.

/// Wall time (s) spent in each phase since the simulation was made (its
/// set-up's first force pass not included).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseTimes {
    /// The SPG patch kernels (s).
    pub patches: f64,
    /// The hexahedra's kernels over the whole mesh: once a step, and again
    /// after a structure change (s).
    pub hexahedra: f64,
    /// The interface hexahedra's kernels at a subcycled step's further
    /// substeps (s).
    pub interface: f64,
    /// h-adaptivity and crack growth, without the kernel passes they ask for
    /// (those count above) (s).
    pub structure: f64,
}

impl PhaseTimes {
    /// The kernels' time: patches and both hexahedron passes (s).
    pub fn kernels(&self) -> f64 {
        self.patches + self.hexahedra + self.interface
    }
}

/// A clock started at [`Stopwatch::start`].
pub(crate) struct Stopwatch {
    #[cfg(not(target_arch = "wasm32"))]
    start: std::time::Instant,
}

impl Stopwatch {
    /// Starts a clock.
    #[inline]
    pub fn start() -> Self {
        Stopwatch {
            #[cfg(not(target_arch = "wasm32"))]
            start: std::time::Instant::now(),
        }
    }

    /// Seconds since the start (0 without a clock).
    #[inline]
    pub fn seconds(&self) -> f64 {
        #[cfg(not(target_arch = "wasm32"))]
        return self.start.elapsed().as_secs_f64();
        #[cfg(target_arch = "wasm32")]
        0.0
    }
}
