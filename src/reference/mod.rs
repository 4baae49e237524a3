//! f64 CPU references that the GPU output is tested against.
//!
//! * [`brdf`]: an f64 mirror of `shaders/brdf.wgsl` (every model, guard and clamp), plus the
//!   quadratures of accuracy.md §9 (NDF normalisation, weak white furnace, directional albedo).
//! * [`lights`]: an f64 mirror of `shaders/lights.wgsl` (the incident light of each kind) and
//!   KHR_lights_punctual's spot falloff from the specification's angles.
//! * [`render`]: a CPU ray tracer for analytic scenes (built-in sphere, plane and cube, and the
//!   emitter spheres of lights) that shades exactly as the lighting pass does, with the GPU's
//!   camera, and the comparison helpers of accuracy.md §7 (silhouette mask, relative RMSE, max
//!   absolute error, energy ratio).
//! * [`environment`]: environment lighting in f64: the map as a piecewise-constant light, the
//!   exact reflected radiance by Monte Carlo with multiple importance sampling (and its own
//!   standard error), and the single-scattering albedo that compensation divides by. The ray
//!   tracer uses it for scenes with `environment.map` and for `render.multiscatter`.
//! * [`post`]: the post passes in f64 (resampling, the bright pass, the exact Gaussian), the
//!   references of `kiln bench`'s bloom and shafts rows, compared with [`render::compare_rgb`].
//! * [`tonemap`]: the display transform of the tone-map pass (every operator, the LDR path and
//!   the sRGB encoding), with which `kiln diff` shows linear images to FLIP.
//!
//! Nothing here touches wgpu: both parts run on any machine, and their own unit tests are CPU
//! only. The GPU tests that use them are `tests/brdf.rs` and `tests/reference_sphere.rs`.

pub mod brdf;
pub mod environment;
pub mod lights;
pub mod post;
pub mod render;
pub mod tonemap;
