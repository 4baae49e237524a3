//! User post passes: `[[post.passes]]`, each a WGSL file of the user's (see
//! [`crate::shaders::user`] and `shaders/user_post.wgsl`). Two passes of the frame run them,
//! one per stage, each running its stage's user passes in file order as steps of its own.
//!
//! Reads: the chain's image where the stage runs (`before_tonemap`: the HDR image the tone
//! mapper would read; `after_tonemap`: the tone mapper's display-encoded output), and the
//! targets each file declares by name at @group(2). Writes: one target per user pass, named
//! after it, in the HDR format before the tone mapper and Rgba8Unorm after it; the last
//! `after_tonemap` pass writes `final` (the plan names the chain's last display image so), and
//! the tone mapper then writes `tonemapped`.
//!
//! Pipelines are keyed by the shader's hash and the output format, built in `prepare`, and
//! dropped as soon as a frame that runs the stage no longer uses them, so editing a shader a
//! thousand times keeps one pipeline. A disabled pass, or a stage without passes, records, allocates and binds
//! nothing.

use std::collections::HashMap;

use wgpu::util::DeviceExt;

use crate::render::error::RenderError;
use crate::render::gpu_util::{
    fullscreen_groups, linear_clamp_sampler, sampler_entry, sparse_fullscreen_pipeline, texture_entry, uniform_entry,
};
use crate::render::pass::{FrameInputs, FramePass, PassGpu};
use crate::render::pipelines::{Owner, PipelineCache, PipelineError, PipelineId};
use crate::render::plan::{
    DISPLAY_FORMAT, PlanBuilder, PlanError, PlannedPass, PlannedStep, TargetDesc, hdr_texture_format,
};
use crate::render::targets::TargetViews;
use crate::render::timestamps::PassTimestamps;
use crate::scene::Scene;
use crate::settings::PassStage;
use crate::shaders::user::{INPUT_GROUP, PARAMS_GROUP, POST_ENTRY_POINT, UserPostShader};

pub use crate::settings::user_pass::MAX_USER_PASSES;

/// The user passes of the `before_tonemap` stage.
pub mod user_before_tonemap {
    use super::*;

    pub fn plan(frame: &mut PlanBuilder) {
        super::plan(frame, PassStage::BeforeTonemap);
    }

    pub fn create(gpu: &PassGpu) -> Result<Box<dyn FramePass>, PipelineError> {
        Ok(Box::new(UserPostPass::new(gpu.device, PassStage::BeforeTonemap)))
    }
}

/// The user passes of the `after_tonemap` stage.
pub mod user_after_tonemap {
    use super::*;

    pub fn plan(frame: &mut PlanBuilder) {
        super::plan(frame, PassStage::AfterTonemap);
    }

    pub fn create(gpu: &PassGpu) -> Result<Box<dyn FramePass>, PipelineError> {
        Ok(Box::new(UserPostPass::new(gpu.device, PassStage::AfterTonemap)))
    }
}

/// One user pass of a stage as scheduled: whether it runs and where it writes.
#[derive(Debug, Clone, PartialEq)]
pub struct Scheduled {
    pub index: usize,
    pub name: String,
    pub skipped: Option<String>,
}

/// The user passes of `stage` in order, each with why it does not run. `available` says
/// whether a target named by a file exists before the stage; the outputs of the stage's earlier
/// running passes are available too. Pure, and shared with the tone mapper, which must know
/// whether an `after_tonemap` pass will write `final`.
pub fn schedule(scene: &Scene, stage: PassStage, available: &dyn Fn(&str) -> bool) -> Vec<Scheduled> {
    let mut out: Vec<Scheduled> = Vec::new();
    for (index, (desc, pass)) in scene.desc.post.passes.iter().zip(&scene.user_passes).enumerate() {
        if desc.at != stage {
            continue;
        }
        let skipped = if !desc.enabled {
            Some(format!("disabled (post.passes[{index}].enabled = false)"))
        } else if let Some(why) = scene.desc.render.debug_view.skip_reason() {
            Some(why)
        } else if let Some(shader) = &pass.shader {
            shader
                .inputs
                .iter()
                .find(|(_, name)| !(available(name) || out.iter().any(|s| s.skipped.is_none() && s.name == *name)))
                .map(|(_, name)| {
                    let hint = if name == "depth" { " (the depth buffer is `view_depth`)" } else { "" };
                    format!("reads `{name}`, which no earlier pass writes this frame as a texture it can read{hint}")
                })
        } else {
            Some(format!("its shader does not validate: {}", pass.error.as_deref().unwrap_or("not loaded")))
        };
        out.push(Scheduled { index, name: pass.name.clone(), skipped });
    }
    out
}

fn plan(frame: &mut PlanBuilder, stage: PassStage) {
    let scene = frame.scene;
    if scene.desc.post.passes.iter().all(|p| p.at != stage) {
        frame.skip(format!("no [[post.passes]] at = \"{}\"", stage.key()));
        return;
    }
    let available = |n: &str| frame.can_sample(n);
    let steps = schedule(scene, stage, &available);
    if steps.iter().all(|s| s.skipped.is_some()) {
        frame.skip(format!("no [[post.passes]] at = \"{}\" runs", stage.key()));
        return;
    }
    let size = frame.view.size();
    for s in &steps {
        frame.step(s.name.clone(), s.index);
        if let Some(why) = &s.skipped {
            frame.skip_step(why.clone());
            continue;
        }
        let shader = scene.user_passes[s.index].shader.as_ref().expect("a running pass has a shader");
        let reads: Vec<String> = shader.inputs.iter().map(|(_, n)| n.clone()).collect();
        let (input, output, format) = match stage {
            PassStage::BeforeTonemap => {
                (frame.hdr().to_string(), s.name.clone(), hdr_texture_format(scene.desc.render.hdr_format))
            }
            // The last display image of the chain is named `final` by the plan.
            PassStage::AfterTonemap => (frame.ldr().to_string(), s.name.clone(), DISPLAY_FORMAT),
        };
        frame.step_io(&input, &reads, &output, TargetDesc::color(format, size));
        frame.fetches(frame.texels(&output));
        match stage {
            PassStage::BeforeTonemap => frame.set_hdr(output),
            PassStage::AfterTonemap => frame.set_ldr(output),
        }
    }
}

/// `PostFrame` of `shaders/user_post.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct PostFrame {
    pub size: [f32; 2],
    pub inv_size: [f32; 2],
    pub time: f32,
    pub exposure: f32,
    pub output_max: f32,
    pub _pad: f32,
}

/// A user shader's pipeline and the layouts its bind groups are made with.
struct UserPipeline {
    pipeline: PipelineId,
    params_layout: Option<wgpu::BindGroupLayout>,
    inputs_layout: Option<wgpu::BindGroupLayout>,
}

pub struct UserPostPass {
    stage: PassStage,
    frame_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    /// By (shader hash, output format); only those the last frame used.
    pipelines: HashMap<(u64, wgpu::TextureFormat), UserPipeline>,
}

impl UserPostPass {
    pub fn new(device: &wgpu::Device, stage: PassStage) -> Self {
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("user_post::frame"),
            entries: &[uniform_entry(0, wgpu::ShaderStages::FRAGMENT), texture_entry(1, true), sampler_entry(2)],
        });
        let sampler = linear_clamp_sampler(device, "user_post");
        UserPostPass { stage, frame_layout, sampler, pipelines: HashMap::new() }
    }

    /// The pipeline of `shader` writing `format`, in `pipelines`. The scene composed the
    /// shader with Kiln's prelude, and composes it again when a file it reads changes.
    fn build(
        &self,
        device: &wgpu::Device,
        pipelines: &PipelineCache,
        owner: Owner,
        shader: &UserPostShader,
        format: wgpu::TextureFormat,
    ) -> Result<UserPipeline, PipelineError> {
        let params_layout = shader.params.as_ref().map(|_| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("user_post::params"),
                entries: &[uniform_entry(0, wgpu::ShaderStages::FRAGMENT)],
            })
        });
        let inputs_layout = (!shader.inputs.is_empty()).then(|| {
            let entries: Vec<_> = shader.inputs.iter().map(|(b, _)| texture_entry(*b, true)).collect();
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("user_post::inputs"),
                entries: &entries,
            })
        });
        let label = shader.source.display_path().to_string_lossy().into_owned();
        let module = pipelines.fixed(device, owner, &label, &shader.text, shader.hash)?;
        let groups = (self.frame_layout.clone(), params_layout.clone(), inputs_layout.clone());
        let pipeline = pipelines.render(device, module, format, move |device, module| {
            // Group 1 is left out when the file has no Params but reads named inputs.
            let (frame, params, inputs) = &groups;
            let mut layouts: Vec<Option<&wgpu::BindGroupLayout>> = vec![Some(frame), params.as_ref(), inputs.as_ref()];
            while layouts.last().is_some_and(Option::is_none) {
                layouts.pop();
            }
            sparse_fullscreen_pipeline(device, "user_post", module, POST_ENTRY_POINT, &layouts, format, None, &[], 1)
        })?;
        Ok(UserPipeline { pipeline, params_layout, inputs_layout })
    }

    fn format(&self, frame: &FrameInputs) -> wgpu::TextureFormat {
        match self.stage {
            PassStage::BeforeTonemap => hdr_texture_format(frame.scene.desc.render.hdr_format),
            PassStage::AfterTonemap => DISPLAY_FORMAT,
        }
    }
}

impl FramePass for UserPostPass {
    fn prepare(&mut self, frame: &FrameInputs, planned: &PlannedPass) -> Result<(), RenderError> {
        let format = self.format(frame);
        let used: Vec<(u64, &UserPostShader)> = planned
            .steps
            .iter()
            .filter(|s| s.runs())
            .filter_map(|s| frame.scene.user_passes[s.index].shader.as_deref())
            .map(|s| (s.hash, s))
            .collect();
        // A user shader edited away leaves no pipeline behind.
        self.pipelines.retain(|(hash, f), _| *f == format && used.iter().any(|(h, _)| h == hash));
        frame.pipelines.retain_tagged(planned.name, |hash| used.iter().any(|(h, _)| *h == hash));
        for (hash, shader) in used {
            if self.pipelines.contains_key(&(hash, format)) {
                continue;
            }
            let built = self.build(&frame.ctx.device, frame.pipelines, planned.name, shader, format).map_err(|e| {
                RenderError::Gpu {
                    stage: "building a user post pass",
                    message: format!("{}: {e}", shader.source.display_path().display()),
                }
            })?;
            self.pipelines.insert((hash, format), built);
        }
        Ok(())
    }

    fn record(
        &self,
        _: &FrameInputs,
        _: &PlannedPass,
        _: &TargetViews,
        _: &mut wgpu::CommandEncoder,
        _: PassTimestamps,
    ) -> Result<(), RenderError> {
        // Every user pass is a step of its own.
        Ok(())
    }

    fn record_step(
        &self,
        frame: &FrameInputs,
        planned: &PlannedPass,
        targets: &TargetViews,
        step: &PlannedStep,
        encoder: &mut wgpu::CommandEncoder,
        timestamps: PassTimestamps,
    ) -> Result<(), RenderError> {
        // The plan already fails when a running step planned no targets.
        let Some(io) = &step.targets else {
            return Err(PlanError::StepWithoutTargets { pass: planned.name, step: step.name.clone() }.into());
        };
        let pass = &frame.scene.user_passes[step.index];
        let Some(shader) = pass.shader.as_deref() else { return Ok(()) };
        let p = self
            .pipelines
            .get(&(shader.hash, self.format(frame)))
            .ok_or(PipelineError::Unbuilt { owner: planned.name })?;
        let device = &frame.ctx.device;
        let (w, h) = frame.plan.view.size();
        let uniform = PostFrame {
            size: [w as f32, h as f32],
            inv_size: [1.0 / w as f32, 1.0 / h as f32],
            time: frame.scene.desc.render.time,
            exposure: frame.scene.desc.post.exposure_multiplier(),
            output_max: match self.stage {
                PassStage::BeforeTonemap => frame.scene.desc.render.hdr_format.output_max(),
                PassStage::AfterTonemap => 1.0,
            },
            _pad: 0.0,
        };
        let frame_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("user_post::frame"),
            contents: bytemuck::bytes_of(&uniform),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let input = targets.view(io.input);
        let frame_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("user_post::frame"),
            layout: &self.frame_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: frame_buffer.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(input) },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&self.sampler) },
            ],
        });
        let values = &frame.scene.desc.post.passes[step.index].params;
        let params_group = match (&shader.params, &p.params_layout) {
            (Some(layout), Some(bgl)) => {
                let bytes = layout.encode(&|name| values.get(name).map(|v| v.0.clone()));
                let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("user_post::params"),
                    contents: &bytes,
                    usage: wgpu::BufferUsages::UNIFORM,
                });
                Some(device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("user_post::params"),
                    layout: bgl,
                    entries: &[wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }],
                }))
            }
            _ => None,
        };
        let inputs_group = match &p.inputs_layout {
            Some(bgl) => {
                let mut entries = Vec::new();
                // The step planned its reads in the order the file declares its inputs.
                for ((binding, _), read) in shader.inputs.iter().zip(&io.reads) {
                    entries.push(wgpu::BindGroupEntry {
                        binding: *binding,
                        resource: wgpu::BindingResource::TextureView(targets.view(*read)),
                    });
                }
                Some(device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("user_post::inputs"),
                    layout: bgl,
                    entries: &entries,
                }))
            }
            None => None,
        };
        let mut groups: [Option<&wgpu::BindGroup>; 3] = [Some(&frame_group), None, None];
        groups[PARAMS_GROUP as usize] = params_group.as_ref();
        groups[INPUT_GROUP as usize] = inputs_group.as_ref();
        let pipeline = frame.pipelines.get(p.pipeline)?;
        fullscreen_groups(encoder, &step.name, &pipeline, &groups, targets.view(io.output), true, timestamps.whole());
        Ok(())
    }
}
