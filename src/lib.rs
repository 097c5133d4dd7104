//! dermis: real-time texture-space subsurface scattering for human skin, after d'Eon and Luebke
//! (GPU Gems 3, chapter 14), on wgpu.
//!
//! - [`skin`]: the optics in plain Rust (profiles as sums of Gaussians, dipole fits, blur kernels,
//!   the KSK specular and its tables). No GPU types.
//! - [`scene`]: meshes (glTF, OBJ, the built-in head and test meshes), lights, camera, scene files.
//! - [`ibl`]: image-based lighting in plain Rust (spherical harmonics of an environment, its
//!   prefiltered specular, ambient occlusion by rays against the mesh).
//! - [`gpu`]: device, adapter choice, readback, timestamp timing.
//! - [`render`]: the skin renderer, one module per pass with its WGSL beside it.
//! - [`reference`]: the exact object-space convolution on the CPU, and the measured error of the
//!   texture-space result against it.
//! - `viewer` (feature `viewer`): the interactive window (`dermis view`): orbit camera, lights,
//!   egui panel.
//! - `cli` (feature `cli`): the commands.
//!
//! `cargo build --lib --no-default-features` builds the renderer without the window, egui,
//! argument parsing, progress bars or plots.

#[cfg(feature = "cli")]
pub mod cli;
pub mod gpu;
pub mod ibl;
pub mod io;
pub mod ranges;
pub mod reference;
pub mod render;
pub mod scene;
pub mod skin;
#[cfg(feature = "viewer")]
pub mod viewer;
