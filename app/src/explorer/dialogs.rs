//! File dialogs (rfd) that never block the UI: each runs on its own thread and
//! hands its answer back through a channel the UI polls every frame.

use std::path::PathBuf;
use std::sync::mpsc::{Receiver, TryRecvError, channel};

/// What a chosen path is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Purpose {
    /// Open a scenario or mesh.
    Open,
    /// Save a screenshot (PNG).
    Screenshot,
    /// Save the history (CSV).
    History,
    /// Save the current state (VTK).
    Vtk,
}

/// A dialog in flight.
pub struct Pending {
    purpose: Purpose,
    answer: Receiver<Option<PathBuf>>,
}

impl Pending {
    /// Opens the dialog for `purpose`.
    pub fn open(purpose: Purpose) -> Pending {
        let (tx, answer) = channel();
        let spawned = std::thread::Builder::new().name("spgcrack-dialog".into()).spawn(move || {
            let d = rfd::FileDialog::new();
            let path = match purpose {
                Purpose::Open => d
                    .add_filter("Scenario or mesh", &["toml", "inp", "k"])
                    .set_title("Open a scenario (.toml) or a mesh (.inp, .k)")
                    .pick_file(),
                Purpose::Screenshot => d.add_filter("PNG", &["png"]).set_file_name("spgcrack.png").save_file(),
                Purpose::History => d.add_filter("CSV", &["csv"]).set_file_name("history.csv").save_file(),
                Purpose::Vtk => d.add_filter("VTK", &["vtu"]).set_file_name("frame.vtu").save_file(),
            };
            let _ = tx.send(path);
        });
        if spawned.is_err() {
            let (tx, rx) = channel();
            let _ = tx.send(None);
            return Pending { purpose, answer: rx };
        }
        Pending { purpose, answer }
    }

    /// The answer once the user has chosen: `Some((purpose, path or None if cancelled))`.
    pub fn poll(&self) -> Option<(Purpose, Option<PathBuf>)> {
        match self.answer.try_recv() {
            Ok(p) => Some((self.purpose, p)),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => Some((self.purpose, None)),
        }
    }
}
