//! The renderer's error, in a module of its own so that a pass importing it imports nothing
//! else of the renderer.

use crate::render::pipelines::PipelineError;
use crate::render::plan::{LimitError, PlanError};
use crate::render::readback::ReadbackError;
use crate::render::textures::TextureError;
use crate::settings::HdrFormat;
use crate::shaders::ShaderError;

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    Shader(#[from] ShaderError),
    #[error(transparent)]
    Texture(#[from] TextureError),
    #[error(transparent)]
    Mesh(#[from] crate::gltf_import::GltfError),
    #[error(transparent)]
    Readback(#[from] ReadbackError),
    #[error(transparent)]
    Environment(crate::environment::EnvironmentError),
    #[error("the scene has {0} lights; the lighting pass takes at most {max}", max = crate::render::scene_gpu::MAX_LIGHTS)]
    TooManyLights(usize),
    #[error("target `{0}` cannot be inspected: it is multisampled or a depth buffer")]
    NotInspectable(String),
    #[error(transparent)]
    Plan(#[from] PlanError),
    #[error(transparent)]
    Pipeline(PipelineError),
    #[error("GPU error during {stage}: {message}")]
    Gpu { stage: &'static str, message: String },
    #[error(
        "render.hdr_format = {format:?}: {adapter} cannot render into that format (wgpu's GL backend renders into \
         no 32-bit float target); use rgba16_float, or a Vulkan, Metal or DX12 adapter"
    )]
    UnsupportedHdrFormat { format: HdrFormat, adapter: String },
    #[error("render.msaa = {msaa} with render.hdr_format = {format:?}: this adapter cannot multisample that format")]
    UnsupportedMultisample { msaa: u32, format: HdrFormat },
    #[error(
        "render.hdr_format = {format:?}: this adapter cannot blend into that format, and the scene has BLEND materials"
    )]
    UnsupportedBlend { format: HdrFormat },
    #[error(transparent)]
    Limits(#[from] LimitError),
    #[error(transparent)]
    Shadows(#[from] crate::render::shadow_plan::ShadowError),
    #[error("the GPU device was lost ({reason}); nothing more renders on it")]
    DeviceLost { reason: String },
}

impl From<PipelineError> for RenderError {
    fn from(e: PipelineError) -> Self {
        match e {
            PipelineError::Shader(e) => RenderError::Shader(e),
            e => RenderError::Pipeline(e),
        }
    }
}
