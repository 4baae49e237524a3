//! Copy pass: the bandwidth floor of a full-screen pass. No pass of the frame.
//!
//! Reads: any single-sampled float target. Writes: its own target of the same size and format,
//! one `textureLoad` and one store per texel (`shaders/copy.wgsl`). `kiln bench` times it
//! interleaved with the frame's passes and reports every post pass as a multiple of it.

use crate::render::context::GpuContext;
use crate::render::gpu_util::{fullscreen, fullscreen_pipeline, shader_module, texture_entry};
use crate::render::timestamps::Timestamps;
use crate::shaders::{ShaderError, ShaderLibrary};

pub struct CopyPass {
    layout: wgpu::BindGroupLayout,
    module: wgpu::ShaderModule,
    /// The pipeline and destination of the last format and size copied.
    last: Option<(wgpu::RenderPipeline, wgpu::Texture)>,
    timestamps: Option<Timestamps>,
}

impl CopyPass {
    pub const SHADER: &str = "copy.wgsl";

    pub fn new(ctx: &GpuContext, shaders: &ShaderLibrary) -> Result<Self, ShaderError> {
        let shader = shaders.load(Self::SHADER, &[])?;
        let layout = ctx.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("copy"),
            entries: &[texture_entry(0, false)],
        });
        let module = shader_module(&ctx.device, Self::SHADER, &shader.composed.text);
        let timestamps = ctx.timestamps.then(|| Timestamps::new(&ctx.device, 1));
        Ok(CopyPass { layout, module, last: None, timestamps })
    }

    /// Copies `source` once and returns the milliseconds it took: GPU timestamps where the
    /// adapter has them, else CPU wall time of submit and wait (as the frame's passes report).
    pub fn time(&mut self, ctx: &GpuContext, source: &wgpu::Texture) -> f64 {
        let (format, w, h) = (source.format(), source.width(), source.height());
        let reuse = self.last.as_ref().is_some_and(|(_, t)| (t.format(), t.width(), t.height()) == (format, w, h));
        if !reuse {
            let pipeline =
                fullscreen_pipeline(&ctx.device, "copy", &self.module, "fs_main", &[&self.layout], format, None);
            let dest = ctx.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("copy"),
                size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            });
            self.last = Some((pipeline, dest));
        }
        let (pipeline, dest) = self.last.as_ref().expect("set above");
        let source_view = source.create_view(&Default::default());
        let bind = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("copy"),
            layout: &self.layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&source_view) }],
        });
        let dest_view = dest.create_view(&Default::default());
        let start = std::time::Instant::now();
        let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("copy") });
        let ts = Timestamps::for_pass(self.timestamps.as_ref(), 0).whole();
        fullscreen(&mut encoder, "copy", pipeline, &bind, &dest_view, true, ts);
        ctx.queue.submit([encoder.finish()]);
        ctx.wait_idle();
        let cpu_ms = start.elapsed().as_secs_f64() * 1e3;
        self.timestamps.as_ref().and_then(|t| t.read(ctx)).and_then(|ms| ms.first().copied()).unwrap_or(cpu_ms)
    }
}
