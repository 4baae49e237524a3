//! Inspect pass: a false-colour view of any frame target, for the workbench's buffer inspector.
//!
//! Reads: one single-sampled float target of a frame (`scene_hdr`, a bloom level, `shafts`,
//! `post_hdr`, `final`, ...), texel by texel. Writes: an Rgba8Unorm image of the same size that a
//! UI shows as is. It isolates a channel (or luminance), remaps a value range to [0, 1] and paints
//! NaN, +Inf and −Inf texels in colours of their own. It is not part of the frame: it runs only
//! when someone looks at a target. Shader: `shaders/inspect.wgsl`.

use serde::{Deserialize, Serialize};

use crate::render::context::GpuContext;
use crate::render::gpu_util::{fullscreen_pipeline, texture_entry, uniform_buffer, uniform_entry};
use crate::render::pipelines::{Owner, PipelineCache, PipelineError, PipelineId};
use crate::shaders::ShaderLibrary;

pub const OUTPUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// Colour of a texel with a NaN in any channel (magenta).
pub const NAN_COLOR: [f32; 4] = [1.0, 0.0, 1.0, 1.0];
/// Colour of a texel with +Inf in a channel and no NaN (yellow).
pub const POS_INF_COLOR: [f32; 4] = [1.0, 1.0, 0.0, 1.0];
/// Colour of a texel with only −Inf among its non-finite channels (cyan).
pub const NEG_INF_COLOR: [f32; 4] = [0.0, 1.0, 1.0, 1.0];

/// What part of a texel is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    /// Red, green and blue, each remapped.
    #[default]
    Rgb,
    R,
    G,
    B,
    A,
    /// Rec. 709 luminance of RGB, shown grey.
    Luminance,
}

impl Channel {
    pub const ALL: [Channel; 6] = [Channel::Rgb, Channel::R, Channel::G, Channel::B, Channel::A, Channel::Luminance];

    /// `CHANNEL_*` in inspect.wgsl.
    pub fn shader_id(self) -> u32 {
        match self {
            Channel::Rgb => 0,
            Channel::R => 1,
            Channel::G => 2,
            Channel::B => 3,
            Channel::A => 4,
            Channel::Luminance => 5,
        }
    }

    /// The value this channel shows for `texel` (RGB shows the largest of the three).
    pub fn value(self, texel: [f32; 4]) -> f32 {
        let [r, g, b, a] = texel;
        match self {
            Channel::Rgb => r.max(g).max(b),
            Channel::R => r,
            Channel::G => g,
            Channel::B => b,
            Channel::A => a,
            Channel::Luminance => luminance(texel),
        }
    }
}

/// Rec. 709 luminance, as inspect.wgsl computes it.
pub fn luminance(t: [f32; 4]) -> f32 {
    0.2126 * t[0] + 0.7152 * t[1] + 0.0722 * t[2]
}

/// How values become brightness.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Mapping {
    /// `min` → black, `max` → white, linearly.
    #[default]
    Range,
    /// value × 2^`ev`, clamped to [0, 1]: a camera's view of a linear HDR target.
    Exposure,
    /// log2(value) from `log_min` → black to `log_max` → white, in stops (no sRGB encoding: the
    /// logarithm is already perceptual).
    Log2,
}

impl Mapping {
    pub const ALL: [Mapping; 3] = [Mapping::Range, Mapping::Exposure, Mapping::Log2];

    /// `MAPPING_*` in inspect.wgsl.
    pub fn shader_id(self) -> u32 {
        match self {
            Mapping::Range => 0,
            Mapping::Exposure => 1,
            Mapping::Log2 => 2,
        }
    }
}

/// How a target is shown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InspectSettings {
    /// Which channel (default: RGB).
    pub channel: Channel,
    /// Value shown black, in the target's own units (default: 0).
    pub min: f32,
    /// Value shown white (default: 1). Must differ from `min`; `max < min` inverts.
    pub max: f32,
    /// sRGB-encode the remapped value, so a linear target looks as on screen (default: true).
    /// Off writes the remapped value itself: right for targets that are already display-encoded.
    pub srgb_encode: bool,
    /// Paint NaN / +Inf / −Inf texels in [`NAN_COLOR`] / [`POS_INF_COLOR`] / [`NEG_INF_COLOR`] (default: true).
    pub highlight_nonfinite: bool,
    /// How values become brightness (default: the min..max range).
    pub mapping: Mapping,
    /// Stops of [`Mapping::Exposure`] (default: 0).
    pub ev: f32,
    /// The stops [`Mapping::Log2`] spans (default: −12 … 8).
    pub log_min: f32,
    pub log_max: f32,
}

impl Default for InspectSettings {
    fn default() -> Self {
        InspectSettings {
            channel: Channel::Rgb,
            min: 0.0,
            max: 1.0,
            srgb_encode: true,
            highlight_nonfinite: true,
            mapping: Mapping::Range,
            ev: 0.0,
            log_min: -12.0,
            log_max: 8.0,
        }
    }
}

pub mod gpu_data {
    use bytemuck::{Pod, Zeroable};

    /// Keep in sync with `InspectUniforms` in shaders/inspect.wgsl.
    #[repr(C)]
    #[derive(Debug, Clone, Copy, Pod, Zeroable)]
    pub struct InspectUniforms {
        pub channel: u32,
        pub flags: u32,
        pub range_min: f32,
        pub range_max: f32,
        pub mapping: u32,
        pub exposure: f32,
        pub log_min: f32,
        pub log_max: f32,
        pub nan_color: [f32; 4],
        pub pos_inf_color: [f32; 4],
        pub neg_inf_color: [f32; 4],
    }

    /// `FLAG_*` in inspect.wgsl.
    pub const FLAG_SRGB_ENCODE: u32 = 1;
    pub const FLAG_HIGHLIGHT_NONFINITE: u32 = 2;
}

pub fn uniforms(s: &InspectSettings) -> gpu_data::InspectUniforms {
    let mut flags = 0;
    if s.srgb_encode {
        flags |= gpu_data::FLAG_SRGB_ENCODE;
    }
    if s.highlight_nonfinite {
        flags |= gpu_data::FLAG_HIGHLIGHT_NONFINITE;
    }
    // An empty range would divide by zero: widen it by the smallest step that keeps it finite.
    let max = if s.max == s.min { s.min + f32::EPSILON.max(s.min.abs() * f32::EPSILON) } else { s.max };
    let log_max = if s.log_max == s.log_min { s.log_min + 1.0 } else { s.log_max };
    gpu_data::InspectUniforms {
        channel: s.channel.shader_id(),
        flags,
        range_min: s.min,
        range_max: max,
        mapping: s.mapping.shader_id(),
        exposure: s.ev.exp2(),
        log_min: s.log_min,
        log_max,
        nan_color: NAN_COLOR,
        pos_inf_color: POS_INF_COLOR,
        neg_inf_color: NEG_INF_COLOR,
    }
}

pub struct InspectPass {
    pipeline: PipelineId,
    layout: wgpu::BindGroupLayout,
    uniforms: wgpu::Buffer,
    /// The last output, reused while the source size stays the same.
    output: Option<wgpu::Texture>,
}

impl InspectPass {
    pub const SHADER: &str = "inspect.wgsl";
    /// Whom its pipeline answers to in reload reports.
    pub const OWNER: Owner = "inspect";

    pub fn new(
        device: &wgpu::Device,
        shaders: &ShaderLibrary,
        pipelines: &PipelineCache,
    ) -> Result<Self, PipelineError> {
        let module = pipelines.library(device, shaders, Self::OWNER, Self::SHADER, &[])?;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("inspect"),
            entries: &[uniform_entry(0, wgpu::ShaderStages::FRAGMENT), texture_entry(1, false)],
        });
        let group = layout.clone();
        let pipeline = pipelines.render(device, module, (), move |device, module| {
            fullscreen_pipeline(device, "inspect", module, "fs_main", &[&group], OUTPUT_FORMAT, None)
        })?;
        let uniforms = uniform_buffer(device, "inspect::uniforms", std::mem::size_of::<gpu_data::InspectUniforms>());
        Ok(InspectPass { pipeline, layout, uniforms, output: None })
    }

    /// Draws the view of array layer `layer`, mip `mip` of `source` and returns it (Rgba8Unorm,
    /// that level's size). The texture is reused by the next call of the same size, so a caller
    /// shows it rather than keeping it.
    pub fn run(
        &mut self,
        ctx: &GpuContext,
        pipelines: &PipelineCache,
        source: &wgpu::Texture,
        layer: u32,
        mip: u32,
        settings: &InspectSettings,
    ) -> Result<wgpu::Texture, PipelineError> {
        let pipeline = pipelines.get(self.pipeline)?;
        let (w, h) = ((source.width() >> mip).max(1), (source.height() >> mip).max(1));
        let output = match &self.output {
            Some(t) if t.width() == w && t.height() == h => t.clone(),
            _ => {
                let t = ctx.device.create_texture(&wgpu::TextureDescriptor {
                    label: Some("inspect"),
                    size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: OUTPUT_FORMAT,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                        | wgpu::TextureUsages::TEXTURE_BINDING
                        | wgpu::TextureUsages::COPY_SRC,
                    view_formats: &[],
                });
                self.output = Some(t.clone());
                t
            }
        };
        ctx.queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&uniforms(settings)));
        let source_view = source.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2),
            base_mip_level: mip,
            mip_level_count: Some(1),
            base_array_layer: layer,
            array_layer_count: Some(1),
            ..Default::default()
        });
        let bind = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("inspect"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: self.uniforms.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&source_view) },
            ],
        });
        let out_view = output.create_view(&Default::default());
        let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("inspect") });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("inspect"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &out_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.draw(0..3, 0..1);
        }
        ctx.queue.submit([encoder.finish()]);
        Ok(output)
    }
}
