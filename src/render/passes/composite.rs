//! Composite pass: adds bloom and sun shafts to the lit image.
//!
//! Reads: `scene_hdr`, and the outputs of the bloom and shafts passes that ran. Writes:
//! `post_hdr` (Rgba16Float), which the tone mapper and `final.exr` see. It runs only when a post
//! effect ran; otherwise the tone mapper reads `scene_hdr` directly. Variants by shader define
//! (BLOOM, SHAFTS), so it never binds an input that is not there. Shader: `shaders/composite.wgsl`.

use std::collections::HashMap;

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
            sampler: device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("composite::linear_clamp"),
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                ..Default::default()
            }),
            uniforms: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("composite::uniforms"),
                size: std::mem::size_of::<gpu_data::CompositeUniforms>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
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
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("composite.wgsl"),
                source: wgpu::ShaderSource::Wgsl(shader.composed.text.into()),
            });
            let texture = |binding, filterable| wgpu::BindGroupLayoutEntry {
                binding,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            };
            let mut entries = vec![
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                texture(1, false),
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ];
            if key.bloom {
                entries.push(texture(3, true));
            }
            if key.shafts {
                entries.push(texture(4, true));
            }
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("composite"),
                entries: &entries,
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("composite"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("composite"),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_fullscreen"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: FORMAT,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                primitive: Default::default(),
                depth_stencil: None,
                multisample: Default::default(),
                multiview_mask: None,
                cache: None,
            });
            self.variants.insert(key, CompositeVariant { pipeline, layout });
        }
        Ok(&self.variants[&key])
    }
}
