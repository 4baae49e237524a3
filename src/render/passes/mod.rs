//! One module per pass; each has a WGSL file of the same stem in `shaders/`.

pub mod bloom;
pub mod composite;
pub mod inspect;
pub mod pbr_forward;
pub mod shafts;
pub mod tonemap;
