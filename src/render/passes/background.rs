//! Background pass: the environment map seen behind the scene.
//!
//! Reads: the frame uniforms and the prefiltered environment ([`crate::render::environment`]).
//! Writes: `scene_hdr` (or with MSAA `scene_hdr_msaa`), which the lighting pass then draws over
//! instead of clearing; published as `background`. Runs only with an environment map and
//! `background = "map"` or `"blurred"`; a constant background is the lighting pass's clear
//! colour. The mode is an `override` constant, not a uniform branch. See
//! `shaders/background.wgsl`.

use std::collections::HashMap;

use crate::render::environment::EnvironmentLighting;
use crate::render::error::RenderError;
use crate::render::gpu_util::sparse_fullscreen_pipeline;
use crate::render::pass::{FrameInputs, FramePass, PassGpu};
use crate::render::pipelines::{ModuleId, PipelineError, PipelineId};
use crate::render::plan::{LightingTarget, PlanBuilder, PlannedPass, hdr_texture_format};
use crate::render::targets::TargetViews;
use crate::render::timestamps::PassTimestamps;
use crate::scene::Background;
use crate::settings::HdrFormat;

/// Runs with a map and a map background: writes the lighting target and publishes it.
pub fn plan(frame: &mut PlanBuilder) {
    if frame.scene.environment_map.is_none() {
        frame.skip("no environment map");
        return;
    }
    if let Some(why) = frame.scene.desc.render.debug_view.skip_reason() {
        frame.skip(why);
        return;
    }
    if let Background::Color(_) = frame.scene.desc.environment.background() {
        frame.skip("environment.background is a constant colour (the lighting pass clears to it)");
        return;
    }
    let lit = frame.write_lighting_target();
    let target = frame.name_of(lit.drawn()).to_string();
    frame.publish("background", target);
    frame.fetches(frame.texels("scene_hdr"));
    frame.keep(lit);
}

pub fn create(gpu: &PassGpu) -> Result<Box<dyn FramePass>, PipelineError> {
    Ok(Box::new(BackgroundPass::new(gpu)?))
}

/// What a background pipeline is specialised on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct BackgroundKey {
    pub blurred: bool,
    pub msaa: u32,
    pub hdr_format: HdrFormat,
    /// Group 1's layout is the lighting pass's group 2 of this mode, with or without the
    /// shadow maps' bindings: the layout differs, so the pipeline does too.
    pub lighting: EnvironmentLighting,
    pub shadows: bool,
}

pub struct BackgroundPass {
    module: ModuleId,
    frame_layout: wgpu::BindGroupLayout,
    pipelines: HashMap<BackgroundKey, PipelineId>,
}

impl BackgroundPass {
    pub fn new(gpu: &PassGpu) -> Result<Self, PipelineError> {
        Ok(BackgroundPass {
            module: gpu.pipelines.library(gpu.device, gpu.shaders, gpu.name, gpu.shader, &[])?,
            frame_layout: gpu.frame_layout.clone(),
            pipelines: HashMap::new(),
        })
    }

    fn key(frame: &FrameInputs) -> BackgroundKey {
        let desc = &frame.scene.desc;
        BackgroundKey {
            blurred: desc.environment.background() == Background::Blurred,
            msaa: desc.render.msaa,
            hdr_format: desc.render.hdr_format,
            lighting: frame.lighting.lighting,
            shadows: frame.lighting.shadows,
        }
    }
}

/// The pipeline of `key`, its group 1 laid out as `lighting_layout` (the key's lighting mode).
fn build(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    key: BackgroundKey,
    frame_layout: &wgpu::BindGroupLayout,
    lighting_layout: &wgpu::BindGroupLayout,
) -> wgpu::RenderPipeline {
    let layouts = [Some(frame_layout), Some(lighting_layout)];
    let format = hdr_texture_format(key.hdr_format);
    let constants = [("BLURRED", key.blurred as u32 as f64)];
    sparse_fullscreen_pipeline(device, "background", module, "fs_background", &layouts, format, None, &constants, key.msaa)
}

impl FramePass for BackgroundPass {
    fn prepare(&mut self, frame: &FrameInputs, _pass: &PlannedPass) -> Result<(), RenderError> {
        let key = Self::key(frame);
        if !self.pipelines.contains_key(&key) {
            // The environment makes one group-1 layout per lighting mode, for the renderer's life.
            let (frame_layout, lighting_layout) = (self.frame_layout.clone(), frame.lighting.layout.clone());
            let id = frame.pipelines.render(&frame.ctx.device, self.module, key, move |device, module| {
                build(device, module, key, &frame_layout, &lighting_layout)
            })?;
            self.pipelines.insert(key, id);
        }
        Ok(())
    }

    fn record(
        &self,
        frame: &FrameInputs,
        planned: &PlannedPass,
        targets: &TargetViews,
        encoder: &mut wgpu::CommandEncoder,
        timestamps: PassTimestamps,
    ) -> Result<(), RenderError> {
        let id = self.pipelines.get(&Self::key(frame)).ok_or(PipelineError::Unbuilt { owner: planned.name })?;
        let pipeline = frame.pipelines.get(*id)?;
        let view = targets.view(planned.kept::<LightingTarget>()?.drawn());
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("background"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: timestamps.whole(),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &frame.geometry.frame_bind, &[]);
        pass.set_bind_group(1, &frame.lighting.bind, &[]);
        pass.draw(0..3, 0..1);
        Ok(())
    }
}
