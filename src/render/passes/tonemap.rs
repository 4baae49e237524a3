//! Tone-map pass: the display transform of the pre-exposed HDR image.
//!
//! Reads: `scene_hdr`. Writes: `final` (Rgba8Unorm holding sRGB-encoded values, the format egui
//! and 8-bit PNG both expect). Exposure was already applied in the lighting pass (pre-exposure);
//! this pass sanitises non-finite input, optionally emulates an LDR pipeline, maps, and encodes.
//! Formulas and sources are in the header of `shaders/tonemap.wgsl`.

use serde::{Deserialize, Serialize};

use crate::render::gpu_util::{fullscreen_pipeline, shader_module, texture_entry, uniform_buffer, uniform_entry};
use crate::shaders::{ShaderError, ShaderLibrary};

/// Tone-mapping operators.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Tonemapper {
    /// Clamp to [0, 1].
    None,
    /// c / (1 + c) per channel (Reinhard et al. 2002).
    Reinhard,
    /// Narkowicz 2016's fit of the ACES curve (brightens: 0.18 → 0.27).
    #[default]
    Aces,
    /// Stephen Hill's fit of ACES RRT+ODT, with its colour matrices.
    AcesHill,
    /// Khronos PBR Neutral: base colours stay true up to 0.76.
    Neutral,
    /// AgX (Sobotka), minimal fit.
    Agx,
}

impl Tonemapper {
    pub const ALL: [Tonemapper; 6] = [
        Tonemapper::None,
        Tonemapper::Reinhard,
        Tonemapper::Aces,
        Tonemapper::AcesHill,
        Tonemapper::Neutral,
        Tonemapper::Agx,
    ];

    /// `TONEMAP_*` in tonemap.wgsl.
    pub fn shader_id(self) -> u32 {
        match self {
            Tonemapper::None => 0,
            Tonemapper::Reinhard => 1,
            Tonemapper::Aces => 2,
            Tonemapper::AcesHill => 3,
            Tonemapper::Neutral => 4,
            Tonemapper::Agx => 5,
        }
    }
}

/// Settings of the tone-map pass (from a scene's `[post]` table).
#[derive(Debug, Clone, PartialEq)]
pub struct TonemapSettings {
    /// The operator (default: `aces`).
    pub tonemapper: Tonemapper,
    /// false: emulate an LDR pipeline, clamping and quantising to 8 bits first (default: true).
    pub hdr: bool,
}

impl Default for TonemapSettings {
    fn default() -> Self {
        TonemapSettings { tonemapper: Tonemapper::default(), hdr: true }
    }
}

pub const OUTPUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

pub mod gpu_data {
    use bytemuck::{Pod, Zeroable};

    /// Keep in sync with `TonemapUniforms` in shaders/tonemap.wgsl.
    #[repr(C)]
    #[derive(Debug, Clone, Copy, Pod, Zeroable)]
    pub struct TonemapUniforms {
        pub tonemapper: u32,
        pub hdr: u32,
        pub _pad: [u32; 2],
    }
}

pub fn uniforms(settings: &TonemapSettings) -> gpu_data::TonemapUniforms {
    let TonemapSettings { tonemapper, hdr } = settings;
    gpu_data::TonemapUniforms { tonemapper: tonemapper.shader_id(), hdr: *hdr as u32, _pad: [0; 2] }
}

pub struct TonemapPass {
    pub pipeline: wgpu::RenderPipeline,
    pub layout: wgpu::BindGroupLayout,
    pub uniforms: wgpu::Buffer,
}

impl TonemapPass {
    pub fn new(device: &wgpu::Device, shaders: &ShaderLibrary) -> Result<Self, ShaderError> {
        let shader = shaders.load("tonemap.wgsl", &[])?;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("tonemap"),
            entries: &[uniform_entry(0, wgpu::ShaderStages::FRAGMENT), texture_entry(1, false)],
        });
        let module = shader_module(device, "tonemap.wgsl", shader.composed.text);
        let pipeline = fullscreen_pipeline(device, "tonemap", &module, "fs_main", &[&layout], OUTPUT_FORMAT, None);
        let uniforms = uniform_buffer(device, "tonemap::uniforms", std::mem::size_of::<gpu_data::TonemapUniforms>());
        Ok(TonemapPass { pipeline, layout, uniforms })
    }
}
