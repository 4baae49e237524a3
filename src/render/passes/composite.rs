//! Composite pass: adds bloom and sun shafts to the lit image.
//!
//! Reads: `scene_hdr`, and the outputs of the bloom and shafts passes that ran. Writes:
//! `post_hdr` (Rgba16Float), which the tone mapper and `final.exr` see. It runs only when a post
//! effect ran; otherwise the tone mapper reads `scene_hdr` directly. Variants by shader define
//! (BLOOM, SHAFTS), so it never binds an input that is not there. Shader: `shaders/composite.wgsl`.

use std::collections::HashMap;

use crate::render::gpu_util::{
    fullscreen_pipeline, linear_clamp_sampler, sampler_entry, shader_module, texture_entry, uniform_buffer,
    uniform_entry,
};
use crate::shaders::{ShaderError, ShaderLibrary};

pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

pub mod gpu_data {
    use bytemuck::{Pod, Zeroable};

    /// Keep in sync with `CompositeUniforms` in shaders/composite.wgsl.
    #[repr(C)]
    #[derive(Debug, Clone, Copy, Default, Pod, Zeroable)]
    pub struct CompositeUniforms {
        pub bloom_intensity: f32,
        pub shafts_intensity: f32,
        pub _pad: [f32; 2],
    }
}

/// Which inputs a composite variant adds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct CompositeKey {
    pub bloom: bool,
    pub shafts: bool,
}

pub struct CompositeVariant {
    pub pipeline: wgpu::RenderPipeline,
    pub layout: wgpu::BindGroupLayout,
}

pub struct CompositePass {
    variants: HashMap<CompositeKey, CompositeVariant>,
    pub sampler: wgpu::Sampler,
    pub uniforms: wgpu::Buffer,
}

impl CompositePass {
    pub fn new(device: &wgpu::Device) -> Self {
        CompositePass {
            variants: HashMap::new(),
            sampler: linear_clamp_sampler(device, "composite::linear_clamp"),
            uniforms: uniform_buffer(device, "composite::uniforms", std::mem::size_of::<gpu_data::CompositeUniforms>()),
        }
    }

    /// A copy with every variant built so far rebuilt from the current shader files.
    pub fn rebuilt(&self, device: &wgpu::Device, shaders: &ShaderLibrary) -> Result<Self, ShaderError> {
        let mut new =
            CompositePass { variants: HashMap::new(), sampler: self.sampler.clone(), uniforms: self.uniforms.clone() };
        for key in self.variants.keys() {
            new.variant(device, shaders, *key)?;
        }
        Ok(new)
    }

    pub fn variant(
        &mut self,
        device: &wgpu::Device,
        shaders: &ShaderLibrary,
        key: CompositeKey,
    ) -> Result<&CompositeVariant, ShaderError> {
        if !self.variants.contains_key(&key) {
            let mut defines = Vec::new();
            if key.bloom {
                defines.push("BLOOM");
            }
            if key.shafts {
                defines.push("SHAFTS");
            }
            let shader = shaders.load("composite.wgsl", &defines)?;
            let module = shader_module(device, "composite.wgsl", shader.composed.text);
            let mut entries =
                vec![uniform_entry(0, wgpu::ShaderStages::FRAGMENT), texture_entry(1, false), sampler_entry(2)];
            if key.bloom {
                entries.push(texture_entry(3, true));
            }
            if key.shafts {
                entries.push(texture_entry(4, true));
            }
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("composite"),
                entries: &entries,
            });
            let pipeline = fullscreen_pipeline(device, "composite", &module, "fs_main", &[&layout], FORMAT, None);
            self.variants.insert(key, CompositeVariant { pipeline, layout });
        }
        Ok(&self.variants[&key])
    }
}
