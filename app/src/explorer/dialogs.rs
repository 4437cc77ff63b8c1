//! File dialogs (rfd) that never block the UI. Natively each runs on its own
//! thread and answers with a path; in the browser the open dialog is rfd's
//! async one and answers with the file's name and contents. The UI polls.

use std::path::PathBuf;

/// What a chosen file is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(target_arch = "wasm32", allow(dead_code))]
pub enum Purpose {
    /// Open a scenario or mesh.
    Open,
    /// Save a screenshot (PNG).
    Screenshot,
    /// Save the history (CSV).
    History,
    /// Save the current state (VTK).
    Vtk,
    /// Save a checkpoint of the current state (for `spgcrack resume`).
    Checkpoint,
    /// Save the frames shown so far as an animated GIF.
    Gif,
}

/// The user's choice.
#[derive(Clone, Debug, PartialEq)]
pub enum Picked {
    /// A path on disk (native).
    #[cfg_attr(target_arch = "wasm32", allow(dead_code))]
    Path(PathBuf),
    /// A file's name and contents (browser).
    #[cfg_attr(not(target_arch = "wasm32"), allow(dead_code))]
    File {
        /// The file name.
        name: String,
        /// Its bytes.
        bytes: Vec<u8>,
    },
}

#[cfg(not(target_arch = "wasm32"))]
type Slot = std::sync::mpsc::Receiver<Option<Picked>>;
#[cfg(target_arch = "wasm32")]
type Slot = std::rc::Rc<std::cell::RefCell<Option<Option<Picked>>>>;

/// A dialog in flight.
pub struct Pending {
    purpose: Purpose,
    answer: Slot,
}

impl Pending {
    /// Opens the dialog for `purpose`.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn open(purpose: Purpose) -> Pending {
        let (tx, answer) = std::sync::mpsc::channel();
        let spawned = std::thread::Builder::new().name("spgcrack-dialog".into()).spawn({
            let tx = tx.clone();
            move || {
                let d = rfd::FileDialog::new();
                let path = match purpose {
                    Purpose::Open => d
                        .add_filter("Scenario, mesh or checkpoint", &["toml", "inp", "k", "key", "dyn", "ckpt"])
                        .set_title("Open a scenario (.toml), a mesh (.inp, .k, .key, .dyn) or a checkpoint (.ckpt)")
                        .pick_file(),
                    Purpose::Screenshot => d.add_filter("PNG", &["png"]).set_file_name("spgcrack.png").save_file(),
                    Purpose::History => d.add_filter("CSV", &["csv"]).set_file_name("history.csv").save_file(),
                    Purpose::Vtk => d.add_filter("VTK", &["vtu"]).set_file_name("frame.vtu").save_file(),
                    Purpose::Checkpoint => {
                        d.add_filter("Checkpoint", &["ckpt"]).set_file_name("spgcrack.ckpt").save_file()
                    }
                    Purpose::Gif => d.add_filter("GIF", &["gif"]).set_file_name("spgcrack.gif").save_file(),
                };
                let _ = tx.send(path.map(Picked::Path));
            }
        });
        if spawned.is_err() {
            let _ = tx.send(None);
        }
        Pending { purpose, answer }
    }

    /// Opens the browser's file picker (only [`Purpose::Open`] needs one there).
    #[cfg(target_arch = "wasm32")]
    pub fn open(purpose: Purpose) -> Pending {
        let answer: Slot = Default::default();
        let slot = std::rc::Rc::clone(&answer);
        wasm_bindgen_futures::spawn_local(async move {
            let file = rfd::AsyncFileDialog::new()
                .add_filter("Scenario, mesh or checkpoint", &["toml", "inp", "k", "key", "dyn", "ckpt"])
                .pick_file()
                .await;
            let picked = match file {
                Some(f) => Some(Picked::File { name: f.file_name(), bytes: f.read().await }),
                None => None,
            };
            *slot.borrow_mut() = Some(picked);
        });
        Pending { purpose, answer }
    }

    /// The answer once the user has chosen: `Some((purpose, choice or None if cancelled))`.
    pub fn poll(&self) -> Option<(Purpose, Option<Picked>)> {
        #[cfg(not(target_arch = "wasm32"))]
        return match self.answer.try_recv() {
            Ok(p) => Some((self.purpose, p)),
            Err(std::sync::mpsc::TryRecvError::Empty) => None,
            Err(std::sync::mpsc::TryRecvError::Disconnected) => Some((self.purpose, None)),
        };
        #[cfg(target_arch = "wasm32")]
        return self.answer.borrow_mut().take().map(|p| (self.purpose, p));
    }
}
