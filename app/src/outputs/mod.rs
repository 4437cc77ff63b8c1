//! What a run writes: VTK frames (also the explorer's Export VTK, in the
//! browser too), and, natively, `summary.json`, the final crack surfaces and
//! the Rerun recording with its flags.

#[cfg(not(target_arch = "wasm32"))]
pub(crate) mod crack_output;
#[cfg(all(feature = "rerun", not(target_arch = "wasm32")))]
pub mod recording;
#[cfg(not(target_arch = "wasm32"))]
pub mod recording_args;
#[cfg(not(target_arch = "wasm32"))]
pub(crate) mod summary;
pub(crate) mod vtk_frames;
