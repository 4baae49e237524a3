//! One module per pass; each has a WGSL file of the same stem in `shaders/`.

pub mod pbr_forward;
pub mod tonemap;
