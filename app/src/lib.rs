//! The spgcrack program: the explorer (egui/wgpu), the command line, the headless
//! runner, offscreen pictures and the benchmark. The numerics live in `solver`.

pub mod bench;
pub mod cli;
mod crack_output;
pub mod explorer;
mod interrupt;
mod progress;
#[cfg(all(feature = "rerun", not(target_arch = "wasm32")))]
pub mod recording;
pub mod recording_args;
pub mod render;
pub mod run;
pub mod session;
pub mod shape_functions;
pub mod shot;
#[cfg(not(target_arch = "wasm32"))]
pub mod solver_thread;
pub mod study;
mod summary;
mod vtk_frames;
