//! The passes of the frame, in frame order. Each is `passes/<stem>.rs` with `shaders/<stem>.wgsl`
//! and provides, by convention:
//!
//! * `pub fn plan(frame: &mut PlanBuilder)`: pure, no GPU. Says whether the pass runs (or why
//!   not), which targets it writes and which it reads.
//! * `pub fn create(gpu: &PassGpu) -> Result<Box<dyn FramePass>, ShaderError>`: its long-lived
//!   pipelines, built from the shader library.
//!
//! Adding a pass is its two files plus its line in the list below, at its place in the frame
//! (the line declares its module too). A module may hold several passes of the frame that share one shader
//! (`user_post::user_before_tonemap`): each is named after its last path segment and reads the
//! module's shader. The inspector's view and the copy (the bandwidth floor `kiln bench`
//! measures against) are no passes of the frame: they live in `render/tools/`.

// A module holding several passes of the frame is declared here; a pass of its own module is
// declared by its line in the list below.
pub mod user_post;

/// The last segment of a pass's path: its name.
macro_rules! last_segment {
    ($module:ident) => {
        stringify!($module)
    };
    ($module:ident, $sub:ident) => {
        stringify!($sub)
    };
}

/// `pub mod` for a pass that is its own module; nothing for one of several in a module.
macro_rules! pass_module {
    ($module:ident) => {
        pub mod $module;
    };
    ($module:ident, $sub:ident) => {};
}

/// Declares the module and the [`PassId`] of every pass, in frame order.
macro_rules! frame_passes {
    ($($module:ident $(:: $sub:ident)? => $id:ident),+ $(,)?) => {
        $(pass_module!($module $(, $sub)?);)+

        /// A pass of the frame; `ALL` is the frame order.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum PassId {
            $($id),+
        }

        impl PassId {
            pub const ALL: &'static [PassId] = &[$(PassId::$id),+];

            /// The pass's name, as in reports and labels: its stem, or the last segment of its path.
            pub fn name(self) -> &'static str {
                match self {
                    $(PassId::$id => last_segment!($module $(, $sub)?)),+
                }
            }

            /// The pass's own shader file: its module's stem.
            pub fn shader(self) -> &'static str {
                match self {
                    $(PassId::$id => concat!(stringify!($module), ".wgsl")),+
                }
            }

            /// Position in the frame.
            pub fn index(self) -> usize {
                self as usize
            }

            pub(crate) fn plan(self, frame: &mut crate::render::plan::PlanBuilder) {
                match self {
                    $(PassId::$id => $module $(:: $sub)? ::plan(frame)),+
                }
            }

            pub(crate) fn create(
                self,
                gpu: &crate::render::pass::PassGpu,
            ) -> Result<Box<dyn crate::render::pass::FramePass>, crate::shaders::ShaderError> {
                match self {
                    $(PassId::$id => $module $(:: $sub)? ::create(gpu)),+
                }
            }
        }
    };
}

frame_passes! {
    background => Background,
    pbr_forward => PbrForward,
    depth_resolve => DepthResolve,
    shafts => Shafts,
    bloom => Bloom,
    composite => Composite,
    user_post::user_before_tonemap => UserBeforeTonemap,
    tonemap => Tonemap,
    user_post::user_after_tonemap => UserAfterTonemap,
}
