//! Kiln: a workbench for real-time PBR materials and WGSL shaders.
//!
//! # Data flow
//!
//! ```text
//!  scene.toml, materials/*.toml, maps ──► scene::Scene (plain data, checked) ─┐
//!  shaders/*.wgsl ──► shaders::ShaderLibrary (#import, defines, naga) ───────┤
//!                                                                            ▼
//!                                     render::Renderer (wgpu) ──► Frame { named targets, report }
//!                                                                            │
//!                               app (egui workbench) ◄───────────────────────┤
//!                               export / cli (`kiln render`) ◄───────────────┘
//! ```
//!
//! Dependencies point one way, from the bottom up (checked by `tests/dependencies.rs`):
//!
//! 0. `toml_doc`, `assets`, `mesh`, `shaders` (naga, no wgpu), `settings` (plain data),
//!    `image_f32`, `atomic_file` (every file Kiln writes), `limits` (the per-file memory limit),
//!    `map_image` (maps decoded within it, and their mip chains);
//! 1. `material`, `gltf_import` (returns its own types), `environment` (maps as linear radiance,
//!    the orientation convention, spherical-harmonic irradiance);
//! 2. `scene`;
//! 3. `render` (wgpu, no egui), `reference` (the f64 references; knows the scene, not the GPU);
//! 4. `bench`, `export`, `compare` (`kiln diff` and the compare view), `batch` (sweeps), `fuzz`
//!    (the loaders under mutated inputs);
//! 5. `app` (egui), `cli`.
//!
//! `app` and `cli` read what the renderer returns and never reach into it.
//!
//! # Frame model
//!
//! The lighting pass writes pre-exposed linear radiance (radiance × 2^EV, clamped to the largest
//! finite f16) into an Rgba16Float target; the tone-map pass turns that into sRGB-encoded 8-bit
//! colour. `scene.exr` divides the exposure back out, so it holds scene units.

pub mod app;
pub mod assets;
pub mod atomic_file;
pub mod batch;
pub mod bench;
pub mod cli;
pub mod compare;
pub mod environment;
pub mod export;
pub mod fuzz;
pub mod gltf_import;
pub mod image_f32;
pub mod limits;
pub mod map_image;
pub mod material;
pub mod mesh;
pub mod reference;
pub mod render;
pub mod scene;
pub mod settings;
pub mod shaders;
pub mod toml_doc;
