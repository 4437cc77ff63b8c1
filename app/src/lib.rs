//! The spgcrack program: the explorer (egui/wgpu), the command line, the headless
//! runner, offscreen pictures, Rerun recordings and the benchmark. The numerics
//! live in `solver`. The browser build (wasm32) has the explorer, the session and
//! the renderer; everything that needs threads, files or a terminal is native only.

/// The program's version and the git commit it was built from, as
/// `spgcrack --version`, `summary.json` and recordings show it: "0.2.0 (1a2b3c4d5e6f)".
pub const VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), " (", env!("SPGCRACK_GIT_COMMIT"), ")");

pub mod explorer;
pub mod outputs;
pub mod render;
pub mod session;
#[cfg(target_arch = "wasm32")]
pub mod web;

#[cfg(not(target_arch = "wasm32"))]
pub mod cli;
#[cfg(not(target_arch = "wasm32"))]
pub mod commands;
#[cfg(all(feature = "mpi", not(target_arch = "wasm32")))]
pub mod distributed;
#[cfg(not(target_arch = "wasm32"))]
mod headless;
