//! Composite pass: adds bloom and sun shafts to the lit image.
//!
//! Reads: `scene_hdr`, and the outputs of the bloom and shafts passes that ran. Writes:
//! `post_hdr` (Rgba16Float), which the tone mapper and `final.exr` see. It runs only when a post
//! effect ran; otherwise the tone mapper reads `scene_hdr` directly. Variants by shader define
//! (BLOOM, SHAFTS), so it never binds an input that is not there. Shader: `shaders/composite.wgsl`.

use std::collections::HashMap;

use crate::render::error::RenderError;
use crate::render::gpu_util::{
    fullscreen, fullscreen_pipeline, linear_clamp_sampler, sampler_entry, texture_entry, uniform_buffer, uniform_entry,
};
use crate::render::pass::{FrameInputs, FramePass, PassGpu};
use crate::render::pipelines::{Owner, PipelineCache, PipelineError, PipelineId};
use crate::render::plan::{PlanBuilder, PlannedPass, Target, TargetDesc};
use crate::render::targets::TargetViews;
use crate::render::timestamps::PassTimestamps;
use crate::shaders::ShaderLibrary;

/// Runs when bloom or shafts published a result. Reads the HDR image of the chain and those
/// results; writes `post_hdr`, which becomes the HDR image of the chain.
pub fn plan(frame: &mut PlanBuilder) {
    let inputs: Vec<String> = ["bloom", "shafts"].iter().filter_map(|r| frame.output(r)).map(String::from).collect();
    if inputs.is_empty() {
        return frame.skip("no post effect ran; tonemap reads scene_hdr");
    }
    let hdr = frame.hdr().to_string();
    let hdr_in = frame.read(hdr);
    let fetches_per_texel = 1 + inputs.len() as u64;
    let bloom = frame.output("bloom").map(str::to_string).map(|t| frame.read(t));
    let shafts = frame.output("shafts").map(str::to_string).map(|t| frame.read(t));
    let out = frame.write("post_hdr", TargetDesc::color(FORMAT, frame.view.size()));
    frame.fetches(fetches_per_texel * frame.texels("post_hdr"));
    frame.set_hdr("post_hdr");
    frame.keep(Targets { hdr_in, bloom, shafts, out });
}

/// What the pass records from: the chain's image, the effects that ran, and its output.
struct Targets {
    hdr_in: Target,
    bloom: Option<Target>,
    shafts: Option<Target>,
    out: Target,
}

pub fn create(gpu: &PassGpu) -> Result<Box<dyn FramePass>, PipelineError> {
    Ok(Box::new(CompositePass::new(gpu.device)))
}

fn key_of(frame: &FrameInputs) -> CompositeKey {
    CompositeKey { bloom: frame.plan.output("bloom").is_some(), shafts: frame.plan.output("shafts").is_some() }
}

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

/// A variant's pipeline and the layout of its bind group.
pub struct CompositeVariant {
    pub pipeline: PipelineId,
    pub layout: wgpu::BindGroupLayout,
}

pub struct CompositePass {
    variants: HashMap<CompositeKey, CompositeVariant>,
    sampler: wgpu::Sampler,
    uniforms: wgpu::Buffer,
}

impl CompositePass {
    pub fn new(device: &wgpu::Device) -> Self {
        CompositePass {
            variants: HashMap::new(),
            sampler: linear_clamp_sampler(device, "composite::linear_clamp"),
            uniforms: uniform_buffer(device, "composite::uniforms", std::mem::size_of::<gpu_data::CompositeUniforms>()),
        }
    }

    /// The variant for `key`, built in `pipelines` on first use.
    pub fn variant(
        &mut self,
        device: &wgpu::Device,
        shaders: &ShaderLibrary,
        pipelines: &PipelineCache,
        owner: Owner,
        key: CompositeKey,
    ) -> Result<&CompositeVariant, PipelineError> {
        if !self.variants.contains_key(&key) {
            let mut defines = Vec::new();
            if key.bloom {
                defines.push("BLOOM");
            }
            if key.shafts {
                defines.push("SHAFTS");
            }
            let module = pipelines.library(device, shaders, owner, "composite.wgsl", &defines)?;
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
            let group = layout.clone();
            let pipeline = pipelines.render(device, module, key, move |device, module| {
                fullscreen_pipeline(device, "composite", module, "fs_main", &[&group], FORMAT, None)
            })?;
            self.variants.insert(key, CompositeVariant { pipeline, layout });
        }
        Ok(&self.variants[&key])
    }
}

impl FramePass for CompositePass {
    fn prepare(&mut self, frame: &FrameInputs, pass: &PlannedPass) -> Result<(), RenderError> {
        self.variant(&frame.ctx.device, frame.shaders, frame.pipelines, pass.name, key_of(frame))?;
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
        let (plan, post) = (frame.plan, &frame.scene.desc.post);
        let Targets { hdr_in, bloom, shafts, out } = planned.kept()?;
        let variant = self.variants.get(&key_of(frame)).ok_or(PipelineError::Unbuilt { owner: planned.name })?;
        // The pyramid sums its levels: the bloom publishes the scale that averages them.
        let bloom_scale = plan.published("bloom").map_or(1.0, |p| p.scale);
        let uniforms = gpu_data::CompositeUniforms {
            bloom_intensity: post.bloom.intensity * bloom_scale,
            shafts_intensity: 1.0,
            _pad: [0.0; 2],
        };
        frame.ctx.queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&uniforms));
        let mut entries = vec![
            wgpu::BindGroupEntry { binding: 0, resource: self.uniforms.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(targets.view(*hdr_in)) },
            wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&self.sampler) },
        ];
        for (binding, target) in [(3, bloom), (4, shafts)] {
            if let Some(target) = target {
                let resource = wgpu::BindingResource::TextureView(targets.view(*target));
                entries.push(wgpu::BindGroupEntry { binding, resource });
            }
        }
        let bind = frame.ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("composite"),
            layout: &variant.layout,
            entries: &entries,
        });
        let out = targets.view(*out);
        let pipeline = frame.pipelines.get(variant.pipeline)?;
        fullscreen(encoder, "composite", &pipeline, &bind, out, true, timestamps.whole());
        Ok(())
    }
}
