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
use crate::render::gpu_util::shader_module;
use crate::render::pass::{FrameInputs, FramePass, PassGpu};
use crate::render::plan::{LightingTarget, PlanBuilder, PlannedPass, hdr_texture_format};
use crate::render::targets::TargetViews;
use crate::render::timestamps::PassTimestamps;
use crate::scene::Background;
use crate::settings::HdrFormat;
use crate::shaders::{ShaderError, ShaderLibrary};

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

pub fn create(gpu: &PassGpu) -> Result<Box<dyn FramePass>, ShaderError> {
    Ok(Box::new(BackgroundPass::new(gpu.device, gpu.shaders, gpu.frame_layout)?))
}

/// What a background pipeline is specialised on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct BackgroundKey {
    pub blurred: bool,
    pub msaa: u32,
    pub hdr_format: HdrFormat,
    /// Group 1's layout is the lighting pass's group 2 of this mode.
    pub lighting: EnvironmentLighting,
}

pub struct BackgroundPass {
    module: wgpu::ShaderModule,
    frame_layout: wgpu::BindGroupLayout,
    lighting_layouts: HashMap<EnvironmentLighting, wgpu::BindGroupLayout>,
    pipelines: HashMap<BackgroundKey, wgpu::RenderPipeline>,
}

impl BackgroundPass {
    pub fn new(
        device: &wgpu::Device,
        shaders: &ShaderLibrary,
        frame_layout: &wgpu::BindGroupLayout,
    ) -> Result<Self, ShaderError> {
        let shader = shaders.load("background.wgsl", &[])?;
        Ok(BackgroundPass {
            module: shader_module(device, "background.wgsl", shader.composed.text),
            frame_layout: frame_layout.clone(),
            lighting_layouts: HashMap::new(),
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
        }
    }

    fn build(
        &self,
        device: &wgpu::Device,
        key: BackgroundKey,
        lighting_layout: &wgpu::BindGroupLayout,
    ) -> wgpu::RenderPipeline {
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("background"),
            bind_group_layouts: &[Some(&self.frame_layout), Some(lighting_layout)],
            immediate_size: 0,
        });
        let constants = [("BLURRED", key.blurred as u32 as f64)];
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("background"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &self.module,
                entry_point: Some("vs_fullscreen"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            fragment: Some(wgpu::FragmentState {
                module: &self.module,
                entry_point: Some("fs_background"),
                compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
                targets: &[Some(wgpu::ColorTargetState {
                    format: hdr_texture_format(key.hdr_format),
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            primitive: Default::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState { count: key.msaa, ..Default::default() },
            multiview_mask: None,
            cache: None,
        })
    }
}

impl FramePass for BackgroundPass {
    fn prepare(&mut self, frame: &FrameInputs, _pass: &PlannedPass) -> Result<(), RenderError> {
        let key = Self::key(frame);
        let layout = self.lighting_layouts.entry(key.lighting).or_insert_with(|| frame.lighting.layout.clone()).clone();
        if !self.pipelines.contains_key(&key) {
            let pipeline = self.build(&frame.ctx.device, key, &layout);
            self.pipelines.insert(key, pipeline);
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
        let Some(pipeline) = self.pipelines.get(&Self::key(frame)) else { return Ok(()) };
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
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, &frame.geometry.frame_bind, &[]);
        pass.set_bind_group(1, &frame.lighting.bind, &[]);
        pass.draw(0..3, 0..1);
        Ok(())
    }

    fn rebuilt(&self, gpu: &PassGpu) -> Result<Box<dyn FramePass>, ShaderError> {
        let mut new = BackgroundPass::new(gpu.device, gpu.shaders, gpu.frame_layout)?;
        new.lighting_layouts = self.lighting_layouts.clone();
        for key in self.pipelines.keys() {
            let pipeline = new.build(gpu.device, *key, &new.lighting_layouts[&key.lighting]);
            new.pipelines.insert(*key, pipeline);
        }
        Ok(Box::new(new))
    }

    fn variant_count(&self) -> usize {
        self.pipelines.len()
    }
}
