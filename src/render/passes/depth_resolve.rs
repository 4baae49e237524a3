//! Depth resolve: the lighting pass's depth buffer as a target a user pass can read.
//!
//! Reads: `depth` (Depth32Float, multisampled with MSAA: its first sample). Writes: `view_depth`
//! (R32Float, or R16Float on a device that cannot render and filter R32Float: the plan's
//! `TargetFormats`), the distance from the camera along its view axis in metres, 0 where nothing was
//! drawn. Runs only when an enabled user pass declares `view_depth` at @group(2); otherwise
//! the depth buffer stays a discarded attachment and nothing is allocated. See
//! `shaders/depth_resolve.wgsl`.

use std::collections::HashMap;

use crate::render::error::RenderError;
use crate::render::gpu_util::{fullscreen, fullscreen_pipeline, uniform_entry};
use crate::render::pass::{FrameInputs, FramePass, PassGpu};
use crate::render::pipelines::{ModuleId, PipelineError, PipelineId};
use crate::render::plan::{PlanBuilder, PlannedPass, Target, TargetDesc};
use crate::render::targets::TargetViews;
use crate::render::timestamps::PassTimestamps;
use crate::scene::Scene;

/// What a user pass names to read the resolved depth.
pub const VIEW_DEPTH: &str = "view_depth";

/// Whether an enabled user pass of `scene` reads `view_depth`: then the lighting pass keeps its
/// depth buffer (stored, and sampleable) and this pass resolves it.
pub fn is_read(scene: &Scene) -> bool {
    // Under a debug view no user pass runs.
    !scene.desc.render.debug_view.is_on()
        && scene.desc.post.passes.iter().zip(&scene.user_passes).any(|(desc, pass)| {
            desc.enabled && pass.shader.as_ref().is_some_and(|s| s.inputs.iter().any(|(_, n)| n == VIEW_DEPTH))
        })
}

pub fn plan(frame: &mut PlanBuilder) {
    if !is_read(frame.scene) {
        return frame.skip(format!("no user pass reads {VIEW_DEPTH}"));
    }
    let depth = frame.read("depth");
    let format = frame.formats.view_depth;
    let view_depth = frame.write(VIEW_DEPTH, TargetDesc::color(format, frame.view.size()));
    frame.fetches(frame.texels(VIEW_DEPTH));
    frame.keep(Targets { depth, view_depth, format });
}

/// What the pass records from.
struct Targets {
    depth: Target,
    view_depth: Target,
    /// `view_depth`'s format, as the device chose it.
    format: wgpu::TextureFormat,
}

pub fn create(gpu: &PassGpu) -> Result<Box<dyn FramePass>, PipelineError> {
    Ok(Box::new(DepthResolvePass::new(gpu)?))
}

pub mod gpu_data {
    use bytemuck::{Pod, Zeroable};

    /// Keep in sync with `DepthParams` in shaders/depth_resolve.wgsl.
    #[repr(C)]
    #[derive(Debug, Clone, Copy, Default, Pod, Zeroable)]
    pub struct DepthParams {
        pub near: f32,
        pub far: f32,
        pub _pad: [f32; 2],
    }
}

/// A pipeline's key: the depth buffer's kind and the output's format.
type VariantKey = (bool, wgpu::TextureFormat);

pub struct DepthResolvePass {
    /// Single-sampled and multisampled depth, each from its own shader variant.
    modules: [ModuleId; 2],
    /// Group 0 for single-sampled and multisampled depth.
    layouts: [wgpu::BindGroupLayout; 2],
    pipelines: HashMap<VariantKey, PipelineId>,
}

impl DepthResolvePass {
    pub fn new(gpu: &PassGpu) -> Result<Self, PipelineError> {
        let device = gpu.device;
        let module = |multisampled: bool| {
            let defines: &[&str] = if multisampled { &["MULTISAMPLED"] } else { &[] };
            gpu.pipelines.library(device, gpu.shaders, gpu.name, gpu.shader, defines)
        };
        let layout = |multisampled: bool| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("depth_resolve"),
                entries: &[
                    uniform_entry(0, wgpu::ShaderStages::FRAGMENT),
                    wgpu::BindGroupLayoutEntry {
                        binding: 1,
                        visibility: wgpu::ShaderStages::FRAGMENT,
                        ty: wgpu::BindingType::Texture {
                            // See depth_resolve.wgsl: a float load, which GL can do.
                            sample_type: wgpu::TextureSampleType::Float { filterable: false },
                            view_dimension: wgpu::TextureViewDimension::D2,
                            multisampled,
                        },
                        count: None,
                    },
                ],
            })
        };
        Ok(DepthResolvePass {
            modules: [module(false)?, module(true)?],
            layouts: [layout(false), layout(true)],
            pipelines: HashMap::new(),
        })
    }

    fn key(frame: &FrameInputs, planned: &PlannedPass) -> Result<VariantKey, RenderError> {
        Ok((frame.scene.desc.render.msaa > 1, planned.kept::<Targets>()?.format))
    }
}

impl FramePass for DepthResolvePass {
    fn prepare(&mut self, frame: &FrameInputs, planned: &PlannedPass) -> Result<(), RenderError> {
        let key = Self::key(frame, planned)?;
        if !self.pipelines.contains_key(&key) {
            let (multisampled, format) = key;
            let (module, layout) = (self.modules[multisampled as usize], self.layouts[multisampled as usize].clone());
            let id = frame.pipelines.render(&frame.ctx.device, module, key, move |device, module| {
                fullscreen_pipeline(device, "depth_resolve", module, "fs_main", &[&layout], format, None)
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
        use wgpu::util::DeviceExt;
        let Targets { depth, view_depth, format: _ } = planned.kept()?;
        let camera = &frame.scene.desc.camera;
        let params = gpu_data::DepthParams { near: camera.near, far: camera.far, _pad: [0.0; 2] };
        let device = &frame.ctx.device;
        let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("depth_resolve"),
            contents: bytemuck::bytes_of(&params),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let key = Self::key(frame, planned)?;
        let id = self.pipelines.get(&key).ok_or(PipelineError::Unbuilt { owner: planned.name })?;
        let layout = &self.layouts[key.0 as usize];
        let depth = targets
            .texture(*depth)
            .create_view(&wgpu::TextureViewDescriptor { aspect: wgpu::TextureAspect::DepthOnly, ..Default::default() });
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("depth_resolve"),
            layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&depth) },
            ],
        });
        let pipeline = frame.pipelines.get(*id)?;
        fullscreen(
            encoder,
            "depth_resolve",
            &pipeline,
            &bind,
            targets.view(*view_depth),
            true,
            timestamps.whole(),
        );
        Ok(())
    }
}
