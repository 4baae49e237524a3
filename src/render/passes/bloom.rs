//! Bloom: a bright pass, then a separable Gaussian ping-pong or a downsample/upsample pyramid.
//!
//! Reads: `scene_hdr`. Writes: `bloom_bright`, then `bloom_blur_a`/`bloom_blur_b` (Gaussian; with
//! `keep_iterations` one target per H and V step instead) or `bloom_mip_0..N` (pyramid). The
//! composite pass adds the result to the lit image with `intensity`.
//!
//! The bright pass is its own pass rather than a second colour output of the lighting pass: it
//! runs at the bloom resolution (a half-resolution MRT output is impossible), it sees the
//! pre-exposed image so the threshold applies after exposure, it is where NaN/Inf are scrubbed,
//! and the lighting pass stays a single MSAA target. Shader and references: `shaders/bloom.wgsl`.

use std::collections::HashMap;

use crate::render::error::RenderError;
use crate::render::gpu_util::{
    fullscreen, fullscreen_pipeline, linear_clamp_sampler, sampler_entry, texture_entry, uniform_buffer, uniform_entry,
};
use crate::render::pass::{FrameInputs, FramePass, PassGpu};
use crate::render::pipelines::{PipelineError, PipelineId};
use crate::render::plan::{PlanBuilder, PlannedPass, Target, TargetDesc};
use crate::render::targets::TargetViews;
use crate::render::timestamps::PassTimestamps;
use crate::settings::{BloomMethod, BloomSettings};

/// Runs when enabled. Reads the HDR image of the chain, writes the targets of [`plan`]'s
/// [`BloomPlan`], and publishes its output as `bloom`.
pub fn plan(frame: &mut PlanBuilder) {
    let settings = &frame.scene.desc.post.bloom;
    if !settings.enabled {
        return frame.skip("disabled ([post.bloom] enabled = false)");
    }
    if let Some(why) = frame.scene.desc.render.debug_view.skip_reason() {
        return frame.skip(why);
    }
    let hdr = frame.hdr().to_string();
    let bloom = bloom_plan(settings, &hdr, frame.view.width, frame.view.height);
    frame.read(hdr);
    let written: HashMap<&str, Target> = bloom
        .targets
        .iter()
        .map(|t| (t.name.as_str(), frame.write(&t.name, TargetDesc::color(FORMAT, (t.width, t.height)))))
        .collect();
    let mut io = Vec::with_capacity(bloom.steps.len());
    for step in &bloom.steps {
        let source = frame.read(&step.source);
        // Every destination is one of bloom's own targets (`bloom_plan` makes them so); any other
        // would be read as an earlier pass's, and fail the plan when no pass wrote it.
        let dest = written.get(step.dest.as_str()).copied().unwrap_or_else(|| frame.read(&step.dest));
        io.push((source, dest));
        // Taps per texel written: the bright pass box-filters 1, 4 or 16 texels of the frame, a
        // blur step takes 5 bilinear taps, a pyramid downsample 13 and an upsample 9.
        let dest = frame.texels(&step.dest);
        frame.fetches(match step.kind {
            StepKind::Bright => dest * (step.uniforms.factor as u64).pow(2),
            StepKind::Blur => 5 * dest,
            StepKind::Downsample => 13 * dest,
            StepKind::Upsample => 9 * dest,
        });
    }
    frame.publish_scaled("bloom", bloom.output.clone(), bloom.output_scale);
    // Derived once a frame: prepare and record read it back.
    frame.keep(Kept { plan: bloom, io });
}

/// What the pass records from: its steps, and each step's source and destination.
pub struct Kept {
    pub plan: BloomPlan,
    io: Vec<(Target, Target)>,
}

pub fn create(gpu: &PassGpu) -> Result<Box<dyn FramePass>, PipelineError> {
    Ok(Box::new(BloomPass::new(gpu)?))
}

pub mod gpu_data {
    use bytemuck::{Pod, Zeroable};

    /// Keep in sync with `BloomStepUniforms` in shaders/bloom.wgsl.
    #[repr(C)]
    #[derive(Debug, Clone, Copy, Default, Pod, Zeroable, PartialEq)]
    pub struct BloomStepUniforms {
        pub source_texel: [f32; 2],
        pub direction: [f32; 2],
        pub threshold: f32,
        pub knee: f32,
        pub factor: u32,
        pub karis: u32,
        pub radius: f32,
        pub _pad: [f32; 3],
    }
}

/// Which pipeline a step uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepKind {
    Bright,
    Blur,
    Downsample,
    /// Additive blend into the destination, which keeps its contents.
    Upsample,
}

/// A target the bloom needs, by name and size.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BloomTarget {
    pub name: String,
    pub width: u32,
    pub height: u32,
}

/// One full-screen draw: read `source`, write `dest`.
#[derive(Debug, Clone, PartialEq)]
pub struct BloomStep {
    pub kind: StepKind,
    pub source: String,
    pub dest: String,
    pub uniforms: gpu_data::BloomStepUniforms,
}

/// Everything one frame of bloom does, derived from the settings alone (no GPU).
#[derive(Debug, Clone, PartialEq)]
pub struct BloomPlan {
    pub targets: Vec<BloomTarget>,
    pub steps: Vec<BloomStep>,
    /// The target holding the result.
    pub output: String,
    /// Factor applied on top of `intensity` when compositing: the pyramid sums its levels.
    pub output_scale: f32,
}

/// The steps for a frame of `w`×`h` whose HDR input is named `source`.
pub fn bloom_plan(settings: &BloomSettings, source: &str, w: u32, h: u32) -> BloomPlan {
    let BloomSettings {
        enabled: _,
        method,
        threshold,
        knee,
        blur_passes,
        levels,
        resolution,
        intensity: _,
        keep_iterations,
    } = settings.clone();
    let (bw, bh) = resolution.size(w, h);
    let texel = |w: u32, h: u32| [1.0 / w as f32, 1.0 / h as f32];
    let mut targets = vec![BloomTarget { name: "bloom_bright".into(), width: bw, height: bh }];
    let mut steps = vec![BloomStep {
        kind: StepKind::Bright,
        source: source.into(),
        dest: "bloom_bright".into(),
        uniforms: gpu_data::BloomStepUniforms {
            source_texel: texel(w, h),
            threshold,
            knee,
            factor: resolution.divisor(),
            ..Default::default()
        },
    }];
    match method {
        BloomMethod::Gaussian => {
            let mut current = "bloom_bright".to_string();
            for i in 0..blur_passes {
                for (axis, direction) in [("h", [1.0, 0.0]), ("v", [0.0, 1.0])] {
                    let dest = if keep_iterations {
                        format!("bloom_blur_{axis}{i}")
                    } else if axis == "h" {
                        "bloom_blur_a".to_string()
                    } else {
                        "bloom_blur_b".to_string()
                    };
                    if !targets.iter().any(|t| t.name == dest) {
                        targets.push(BloomTarget { name: dest.clone(), width: bw, height: bh });
                    }
                    steps.push(BloomStep {
                        kind: StepKind::Blur,
                        source: current.clone(),
                        dest: dest.clone(),
                        uniforms: gpu_data::BloomStepUniforms {
                            source_texel: texel(bw, bh),
                            direction,
                            ..Default::default()
                        },
                    });
                    current = dest;
                }
            }
            BloomPlan { targets, steps, output: current, output_scale: 1.0 }
        }
        BloomMethod::Pyramid => {
            // mip_0 is the bright pass; each level halves, down to `levels` or 1 texel.
            let mut sizes = vec![(bw, bh)];
            while sizes.len() <= levels as usize {
                let (pw, ph) = *sizes.last().unwrap();
                if pw == 1 && ph == 1 {
                    break;
                }
                sizes.push((pw.div_ceil(2).max(1), ph.div_ceil(2).max(1)));
            }
            let name = |i: usize| if i == 0 { "bloom_bright".to_string() } else { format!("bloom_mip_{i}") };
            for (i, (mw, mh)) in sizes.iter().enumerate().skip(1) {
                targets.push(BloomTarget { name: name(i), width: *mw, height: *mh });
                let (sw, sh) = sizes[i - 1];
                steps.push(BloomStep {
                    kind: StepKind::Downsample,
                    source: name(i - 1),
                    dest: name(i),
                    uniforms: gpu_data::BloomStepUniforms {
                        source_texel: texel(sw, sh),
                        karis: (i == 1) as u32,
                        ..Default::default()
                    },
                });
            }
            for i in (1..sizes.len()).rev() {
                let (sw, sh) = sizes[i];
                steps.push(BloomStep {
                    kind: StepKind::Upsample,
                    source: name(i),
                    dest: name(i - 1),
                    uniforms: gpu_data::BloomStepUniforms {
                        source_texel: texel(sw, sh),
                        radius: 1.0,
                        ..Default::default()
                    },
                });
            }
            BloomPlan { targets, steps, output: name(0), output_scale: 1.0 / sizes.len() as f32 }
        }
    }
}

/// Long-lived pipelines of the bloom pass.
pub struct BloomPass {
    layout: wgpu::BindGroupLayout,
    /// The bright pass reads `scene_hdr` with textureLoad only, so its texture need not be
    /// filterable: an Rgba32Float lighting target works without FLOAT32_FILTERABLE.
    bright_layout: wgpu::BindGroupLayout,
    pub sampler: wgpu::Sampler,
    bright: PipelineId,
    blur: PipelineId,
    downsample: PipelineId,
    upsample: PipelineId,
    /// One uniform buffer per step, grown to the longest plan so far.
    step_uniforms: Vec<wgpu::Buffer>,
}

pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

impl BloomPass {
    pub fn new(gpu: &PassGpu) -> Result<Self, PipelineError> {
        let device = gpu.device;
        let module = gpu.pipelines.library(device, gpu.shaders, gpu.name, gpu.shader, &[])?;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("bloom"),
            entries: &[uniform_entry(0, wgpu::ShaderStages::FRAGMENT), texture_entry(1, true), sampler_entry(2)],
        });
        let bright_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("bloom::bright"),
            entries: &[uniform_entry(0, wgpu::ShaderStages::FRAGMENT), texture_entry(1, false), sampler_entry(2)],
        });
        let additive = wgpu::BlendState {
            color: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::One,
                dst_factor: wgpu::BlendFactor::One,
                operation: wgpu::BlendOperation::Add,
            },
            alpha: wgpu::BlendComponent::REPLACE,
        };
        // The entry point is the variant: each step kind has one pipeline.
        let make = |entry: &'static str, layout: &wgpu::BindGroupLayout, blend: Option<wgpu::BlendState>| {
            let layout = layout.clone();
            gpu.pipelines.render(device, module, entry, move |device, module| {
                fullscreen_pipeline(device, &format!("bloom::{entry}"), module, entry, &[&layout], FORMAT, blend)
            })
        };
        let sampler = linear_clamp_sampler(device, "bloom::linear_clamp");
        Ok(BloomPass {
            bright: make("fs_bright_pass", &bright_layout, None)?,
            blur: make("fs_blur", &layout, None)?,
            downsample: make("fs_downsample", &layout, None)?,
            upsample: make("fs_upsample", &layout, Some(additive))?,
            layout,
            bright_layout,
            sampler,
            step_uniforms: Vec::new(),
        })
    }

    /// The bind group layout of a step of `kind`.
    pub fn layout(&self, kind: StepKind) -> &wgpu::BindGroupLayout {
        if kind == StepKind::Bright { &self.bright_layout } else { &self.layout }
    }

    pub fn pipeline(&self, kind: StepKind) -> PipelineId {
        match kind {
            StepKind::Bright => self.bright,
            StepKind::Blur => self.blur,
            StepKind::Downsample => self.downsample,
            StepKind::Upsample => self.upsample,
        }
    }
}

impl FramePass for BloomPass {
    fn prepare(&mut self, frame: &FrameInputs, planned: &PlannedPass) -> Result<(), RenderError> {
        let steps = planned.kept::<Kept>()?.plan.steps.len();
        let size = std::mem::size_of::<gpu_data::BloomStepUniforms>();
        while self.step_uniforms.len() < steps {
            self.step_uniforms.push(uniform_buffer(&frame.ctx.device, "bloom::step", size));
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
        let Kept { plan, io } = planned.kept()?;
        let last = plan.steps.len().saturating_sub(1);
        for (i, ((step, (source, dest)), buffer)) in plan.steps.iter().zip(io).zip(&self.step_uniforms).enumerate() {
            frame.ctx.queue.write_buffer(buffer, 0, bytemuck::bytes_of(&step.uniforms));
            let bind = frame.ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("bloom::step"),
                layout: self.layout(step.kind),
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(targets.view(*source)),
                    },
                    wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&self.sampler) },
                ],
            });
            let clear = step.kind != StepKind::Upsample;
            let ts = timestamps.writes(i == 0, i == last);
            let pipeline = frame.pipelines.get(self.pipeline(step.kind))?;
            fullscreen(encoder, "bloom", &pipeline, &bind, targets.view(*dest), clear, ts);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::render::plan::{FramePlan, FrameView, PlanEntry};

    /// The bloom alone, after a stand-in for the lighting pass.
    fn bloom_after_lighting(scene: &crate::scene::Scene) -> FramePlan {
        fn lighting(frame: &mut PlanBuilder) {
            let lit = frame.write_lighting_target();
            frame.set_hdr("scene_hdr");
            frame.keep(lit);
        }
        let passes = [PlanEntry { name: "lighting", plan: lighting }, PlanEntry { name: "bloom", plan }];
        FramePlan::new(scene, FrameView::of_scene(scene, 128, 64), &passes).expect("the passes fit")
    }

    #[test]
    fn the_plan_keeps_the_bloom_steps_it_derived_for_prepare_and_record() {
        let scene = crate::scene::Scene::load(None, &[]).unwrap();
        let plan = bloom_after_lighting(&scene);
        let pass = plan.pass("bloom").expect("planned");
        assert!(pass.runs());
        let kept = pass.detail_of::<Kept>().expect("the plan keeps the steps");
        assert_eq!(kept.plan, bloom_plan(&scene.desc.post.bloom, &pass.hdr_in, 128, 64));
        assert_eq!(kept.io.len(), kept.plan.steps.len(), "each step with its source and destination");
        for ((source, dest), step) in kept.io.iter().zip(&kept.plan.steps) {
            assert_eq!((plan.name_of(*source), plan.name_of(*dest)), (step.source.as_str(), step.dest.as_str()));
        }
        let off = crate::scene::Scene::load(None, &["post.bloom.enabled=false".parse().unwrap()]).unwrap();
        assert!(bloom_after_lighting(&off).pass("bloom").unwrap().detail.is_none(), "a skipped pass keeps nothing");
    }

    #[test]
    fn gaussian_plan_ping_pongs_two_targets() {
        let p = bloom_plan(&BloomSettings::DEFAULT, "scene_hdr", 128, 64);
        let names: Vec<&str> = p.targets.iter().map(|t| t.name.as_str()).collect();
        assert_eq!(names, ["bloom_bright", "bloom_blur_a", "bloom_blur_b"]);
        assert_eq!(p.steps.len(), 1 + 2 * 5);
        assert_eq!(p.output, "bloom_blur_b");
        assert!(p.targets.iter().all(|t| (t.width, t.height) == (64, 32)));
    }

    #[test]
    fn kept_iterations_get_their_own_targets() {
        let s = BloomSettings { keep_iterations: true, blur_passes: 3, ..BloomSettings::DEFAULT };
        let p = bloom_plan(&s, "scene_hdr", 64, 64);
        assert_eq!(p.targets.len(), 1 + 6);
        assert_eq!(p.output, "bloom_blur_v2");
    }

    #[test]
    fn zero_blur_passes_outputs_the_bright_pass() {
        let p = bloom_plan(&BloomSettings { blur_passes: 0, ..BloomSettings::DEFAULT }, "scene_hdr", 64, 64);
        assert_eq!(p.output, "bloom_bright");
        assert_eq!(p.targets.len(), 1);
    }

    #[test]
    fn pyramid_plan_halves_and_only_the_first_downsample_is_karis() {
        let p = bloom_plan(
            &BloomSettings { method: BloomMethod::Pyramid, levels: 3, ..BloomSettings::DEFAULT },
            "scene_hdr",
            256,
            128,
        );
        let sizes: Vec<(u32, u32)> = p.targets.iter().map(|t| (t.width, t.height)).collect();
        assert_eq!(sizes, [(128, 64), (64, 32), (32, 16), (16, 8)]);
        let karis: Vec<u32> =
            p.steps.iter().filter(|s| s.kind == StepKind::Downsample).map(|s| s.uniforms.karis).collect();
        assert_eq!(karis, [1, 0, 0]);
        assert_eq!(p.steps.iter().filter(|s| s.kind == StepKind::Upsample).count(), 3);
        assert_eq!(p.output, "bloom_bright");
    }
}
