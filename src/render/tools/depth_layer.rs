//! Depth-layer tool: one layer of a depth array (a shadow map) as a colour image, for
//! `read_target` and the inspector. No pass of the frame: it runs only when someone reads or
//! looks at a shadow map.
//!
//! Reads: the Depth32Float array, bound whole as unfilterable floats (a 2-D array view, which
//! wgpu's GL backend can bind), and the layer. Writes: an image of the layer's size, either the
//! f32's bytes packed into Rgba8Unorm (decoded exactly on the CPU: GL copies no depth texture to
//! a buffer) or (d, d, d, 1) in Rgba16Float for the inspector's picture. Shader:
//! `shaders/depth_layer.wgsl`.

use bytemuck::{Pod, Zeroable};

use crate::image_f32::ImageF32;
use crate::render::context::GpuContext;
use crate::render::gpu_util::{fullscreen, fullscreen_pipeline, shader_module, uniform_buffer, uniform_entry};
use crate::shaders::{ShaderError, ShaderLibrary};

/// The packed image's format: four bytes of an f32 per texel.
pub const PACKED_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// The inspector's picture of a layer.
pub const PLAIN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// Keep in sync with `DepthLayerUniforms` in shaders/depth_layer.wgsl (tests/uniform_layout.rs).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct DepthLayerUniforms {
    pub layer: u32,
    pub _pad: [u32; 3],
}

pub struct DepthLayerTool {
    layout: wgpu::BindGroupLayout,
    packed: wgpu::RenderPipeline,
    plain: wgpu::RenderPipeline,
}

impl DepthLayerTool {
    pub const SHADER: &str = "depth_layer.wgsl";

    pub fn new(ctx: &GpuContext, shaders: &ShaderLibrary) -> Result<Self, ShaderError> {
        let shader = shaders.load(Self::SHADER, &[])?;
        let device = &ctx.device;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("depth_layer"),
            entries: &[
                uniform_entry(0, wgpu::ShaderStages::FRAGMENT),
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2Array,
                        multisampled: false,
                    },
                    count: None,
                },
            ],
        });
        let module = shader_module(device, Self::SHADER, &shader.composed.text);
        let packed = fullscreen_pipeline(device, "depth_layer", &module, "fs_packed", &[&layout], PACKED_FORMAT, None);
        let plain = fullscreen_pipeline(device, "depth_layer", &module, "fs_plain", &[&layout], PLAIN_FORMAT, None);
        Ok(DepthLayerTool { layout, packed, plain })
    }

    /// Draws layer `layer` of `source` (a depth array) into a new texture: packed bytes, or
    /// the inspector's picture.
    pub fn draw(&self, ctx: &GpuContext, source: &wgpu::Texture, layer: u32, packed: bool) -> wgpu::Texture {
        let device = &ctx.device;
        let format = if packed { PACKED_FORMAT } else { PLAIN_FORMAT };
        let output = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("depth_layer"),
            size: wgpu::Extent3d { width: source.width(), height: source.height(), depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let uniforms = uniform_buffer(device, "depth_layer::uniforms", std::mem::size_of::<DepthLayerUniforms>());
        ctx.queue.write_buffer(&uniforms, 0, bytemuck::bytes_of(&DepthLayerUniforms { layer, _pad: [0; 3] }));
        let view = source.create_view(&wgpu::TextureViewDescriptor {
            label: Some("depth_layer::source"),
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("depth_layer"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&view) },
            ],
        });
        let out_view = output.create_view(&Default::default());
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("depth_layer") });
        let pipeline = if packed { &self.packed } else { &self.plain };
        fullscreen(&mut encoder, "depth_layer", pipeline, &bind, &out_view, true, None);
        ctx.queue.submit([encoder.finish()]);
        output
    }
}

/// The f32 depths of a packed image read back as stored (bytes in [0, 1] steps of 1/255), in red.
pub fn unpack(packed: &ImageF32) -> ImageF32 {
    let texels = packed
        .texels
        .iter()
        .map(|t| {
            let bytes = t.map(|c| (c * 255.0).round().clamp(0.0, 255.0) as u8);
            [f32::from_le_bytes(bytes), 0.0, 0.0, 1.0]
        })
        .collect();
    ImageF32 { width: packed.width, height: packed.height, texels }
}
