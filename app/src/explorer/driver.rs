//! Where the solver runs for the explorer: its own thread natively, or inline
//! in the UI's frame loop within a budget (the browser, the UI tests).

use crate::session::{Budget, Command, Session, Update};

/// Where the solver runs.
pub enum Driver {
    /// On the native solver thread.
    #[cfg(not(target_arch = "wasm32"))]
    Thread(crate::session::solver_thread::SolverThread),
    /// In the UI's frame loop, within this budget per frame (the browser, tests).
    Inline {
        /// The session.
        session: Box<Session>,
        /// Work per UI frame.
        budget: Budget,
    },
}

impl Driver {
    pub(super) fn send(&mut self, command: Command) {
        match self {
            #[cfg(not(target_arch = "wasm32"))]
            Driver::Thread(t) => t.send(command),
            Driver::Inline { session, .. } => session.apply(command),
        }
    }

    pub(super) fn poll(&mut self) -> Option<Update> {
        match self {
            #[cfg(not(target_arch = "wasm32"))]
            Driver::Thread(t) => t.take(),
            Driver::Inline { session, budget } => session.advance(*budget).then(|| session.update()),
        }
    }

    pub(super) fn is_inline_running(&self) -> bool {
        match self {
            #[cfg(not(target_arch = "wasm32"))]
            Driver::Thread(_) => false,
            Driver::Inline { session, .. } => session.is_running(),
        }
    }
}
