//! GPU tools of the renderer that are no passes of the frame: the inspector's view of a target
//! (`inspect.rs` with `shaders/inspect.wgsl`), and the plain copy `kiln bench` measures the
//! bandwidth floor with (`copy.rs`). They record on demand, outside the frame plan.

pub mod copy;
pub mod inspect;
