//! The 3D view: colormaps, the orbit camera, the scene geometry built from a
//! [`solver::Frame`], and the wgpu renderer shared by the window (through an egui
//! paint callback) and the offscreen `spgcrack shot` path.

pub mod camera;
pub mod colormap;
#[cfg(not(target_arch = "wasm32"))]
pub mod gif;
pub mod gpu;
#[cfg(not(target_arch = "wasm32"))]
pub mod offscreen;
pub mod pick;
pub mod png;
pub mod scene;

pub use camera::{Camera, ViewPreset};
pub use colormap::Colormap;
pub use gpu::SceneRenderer;
pub use scene::{Clip, ColourRange, Part, ParticleColour, Scene, ViewOptions};
