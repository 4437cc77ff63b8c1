//! The spgcrack program: command line, headless runner, benchmark. The explorer and
//! the Rerun output join this crate later; the numerics live in `solver`.

pub mod bench;
pub mod cli;
mod crack_output;
mod progress;
pub mod run;
pub mod shape_functions;
pub mod study;
mod summary;
mod vtk_frames;
