//! The renderer: plain scene data in, named GPU targets and a report out. `wgpu` only, no egui.
//!
//! A frame is a chain of passes, each in `passes/` with its WGSL file of the same stem, in this
//! order (every one but the tone mapper skips itself, with its reason, when it has nothing to do):
//!
//! ```text
//!  background ─► background ─┐
//!  scene ───────────────► pbr_forward ─► scene_hdr, depth ─┬──────────────────────────► composite ─► post_hdr ─┐
//!                           depth ─► depth_resolve ─► view_depth (for user passes)  ▲  ▲                      │
//!                                       scene_hdr ─► bloom (bright, blur/pyramid) ──┘  │                      │
//!  emitters ─► shafts (occlusion, radial) ─────────────────────────────────────────────┘                      │
//!  ┌──────────────────────────────────────────────────────────────────────────────────────────────────────────┘
//!  └─► user_before_tonemap (each [[post.passes]] before) ─► tonemap ─► user_after_tonemap (after) ─► final
//! ```
//!
//! The plan names the chain's last display image `final` and makes a target sampleable when a
//! later pass reads it, so no pass looks ahead at another. `tools/` holds what records outside
//! the frame: the inspector's view and the bench's copy.
//!
//! What to run is apart from running it, and each concern has its own module:
//!
//! * [`plan`]: the [`FramePlan`], pure data from the scene and the view: which passes run, why
//!   the others do not, every target with its bytes and the passes it lives between.
//! * [`passes`]: one module per pass ([`pass::FramePass`]), listed once in frame order.
//! * [`pipelines`]: the one cache of every pass's and tool's pipelines, by composed module and
//!   variant, which a reload rebuilds where a module's text changed.
//! * [`targets`]: the pool that allocates the plan's targets and frees what a frame no longer uses.
//! * [`scene_gpu`]: meshes, models and maps, cached until their files change; the draw list.
//! * [`timestamps`]: GPU timestamps per pass. [`reload`]: hot reload of shaders and files;
//!   [`live`]: the one reaction to changed files that every front end calls.
//!
//! A disabled pass (or one with nothing to do, such as shafts with no emitter in view) records
//! nothing and allocates nothing. The same [`Renderer`] serves the CLI (headless device) and the
//! workbench (eframe's device).

pub mod adapters;
pub mod bindings;
pub mod brdf_probe;
pub mod context;
pub mod environment;
pub mod error;
mod frame_report;
pub mod gpu_util;
pub mod live;
pub mod pass;
pub mod passes;
pub mod pipelines;
pub mod plan;
pub mod readback;
pub mod refusals;
pub mod reload;
pub mod report;
pub mod scene_gpu;
pub mod shadow_plan;
pub mod shadows;
pub mod targets;
pub mod textures;
pub mod timestamps;
pub mod tools;

use std::time::Instant;

use crate::image_f32::ImageF32;
use crate::scene::Scene;
use crate::shaders::ShaderLibrary;
pub use context::{ContextError, GpuContext};
use environment::{BAKE_OWNER, DFG_OWNER, EnvironmentGpu};
pub use error::RenderError;
use pass::{FrameInputs, FramePass, LightingOverride, PassEntry, PassGpu};
pub use passes::bloom::bloom_plan;
pub use passes::{PassId, plan_frame, plan_frame_on};
use pipelines::PipelineCache;
pub use plan::hdr_texture_format;
pub use plan::{FramePlan, FrameView, PlanError};
pub use readback::ReadbackError;
pub use report::{FileChanges, Frame, FrameReport, FrameTarget, PassReport, ReloadReport, StaleShader, TargetReport};
use scene_gpu::SceneGpu;
use targets::TargetPool;
use timestamps::Timestamps;
use tools::copy::CopyPass;
use tools::inspect::InspectPass;

pub struct Renderer {
    ctx: GpuContext,
    shaders: ShaderLibrary,
    /// The frame's passes, each built, in the order `passes::FRAME` lists them.
    passes: Vec<Box<dyn FramePass>>,
    scene_gpu: SceneGpu,
    /// The DFG table and the baked environment, long-lived.
    environment: EnvironmentGpu,
    /// The shadow maps, long-lived while the scene has a shadowing light.
    shadows: shadows::ShadowGpu,
    targets: TargetPool,
    timestamps: Option<Timestamps>,
    /// Not part of the frame: the workbench's view of one target.
    inspect: InspectPass,
    /// Not part of the frame: the bench's bandwidth floor, built on first use.
    copy: Option<CopyPass>,
    /// Built the first time a shadow map is read back or inspected.
    depth_layer: std::sync::OnceLock<tools::depth_layer::DepthLayerTool>,
    /// Applied to `scene_hdr` after the lighting pass of the next frame.
    lighting_override: LightingOverride,
    /// Every pipeline of the passes and tools, rebuilt when their shaders change.
    pipelines: PipelineCache,
}

impl Renderer {
    pub fn new(ctx: GpuContext, shaders: ShaderLibrary) -> Result<Self, RenderError> {
        // Validate with what this device accepts, as wgpu-core itself does.
        let capabilities = wgpu_naga_bridge::features_to_naga_capabilities(
            ctx.device.features(),
            ctx.adapter.get_downlevel_capabilities().flags,
        );
        let shaders = shaders.with_capabilities(capabilities);
        let device = &ctx.device;
        let scene_gpu = SceneGpu::new(device);
        let frame_passes = passes::FRAME;
        let pipelines = PipelineCache::new();
        // Reports name the frame's passes in frame order, then the tools.
        for owner in frame_passes.iter().map(PassEntry::name).chain([
            InspectPass::OWNER,
            shadows::SHADOW_OWNER,
            BAKE_OWNER,
            DFG_OWNER,
        ]) {
            pipelines.register(owner);
        }
        let passes = frame_passes
            .iter()
            .map(|p| {
                let frame_layout = &scene_gpu.frame_layout;
                let (name, shader, pipelines) = (p.name(), p.shader, &pipelines);
                (p.create)(&PassGpu { name, shader, device, shaders: &shaders, frame_layout, pipelines })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let inspect = InspectPass::new(device, &shaders, &pipelines)?;
        let environment = EnvironmentGpu::new(device, &shaders, &pipelines)?;
        let shadows = shadows::ShadowGpu::new(&ctx, &shaders, &pipelines)?;
        let timestamps =
            ctx.timestamps.then(|| Timestamps::new(device, frame_passes.len() + passes::user_post::MAX_USER_PASSES));
        Ok(Renderer {
            ctx,
            shaders,
            passes,
            scene_gpu,
            environment,
            shadows,
            targets: TargetPool::default(),
            timestamps,
            inspect,
            copy: None,
            depth_layer: std::sync::OnceLock::new(),
            lighting_override: LightingOverride::default(),
            pipelines,
        })
    }

    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    pub fn shaders(&self) -> &ShaderLibrary {
        &self.shaders
    }

    /// Whether the adapter filters anisotropically (else `render.anisotropy` is clamped to 1).
    pub fn anisotropic_filtering(&self) -> bool {
        self.ctx.anisotropic_filtering()
    }

    /// Pipeline variants of the lighting pass built so far.
    pub fn forward_variant_count(&self) -> usize {
        self.pipelines.variant_count(PassId::PbrForward.name())
    }

    /// The glTF model at `path`, as the last frame that drew it loaded it.
    pub fn loaded_model(&self, path: &crate::assets::AssetPath) -> Option<&crate::gltf_import::Model> {
        self.scene_gpu.loaded_model(path)
    }

    /// Forgets every texture and mesh read from `path` (it changed on disk).
    pub fn invalidate_file(&mut self, path: &std::path::Path) {
        self.scene_gpu.invalidate_file(path);
        self.environment.invalidate_file(path);
    }

    /// Writes `texels` into `scene_hdr` right after the next frame's lighting pass, as if the
    /// lighting had produced them: the way to test what a NaN, an Inf or a firefly does downstream.
    pub fn inject_after_lighting(&mut self, texels: Vec<([u32; 2], [f32; 4])>) {
        self.lighting_override.texels = texels;
    }

    /// Replaces the whole of `scene_hdr` after the next frame's lighting pass with `image`
    /// (pre-exposed radiance, as the target stores it; it must have the frame's size). The post
    /// chain and the tone mapper then run on it as on a lit frame: how `kiln bench` tone-maps the
    /// f64 reference exactly as the GPU frame is tone-mapped.
    pub fn replace_lighting(&mut self, image: ImageF32) {
        self.lighting_override.replacement = Some(image);
    }

    /// Renders `scene` at `width`×`height` pixels. Each pass is submitted and completed on its
    /// own so that its CPU wall time can be reported; GPU timestamps are reported where available.
    pub fn render(&mut self, scene: &Scene, width: u32, height: u32) -> Result<Frame, RenderError> {
        if let Some(reason) = self.ctx.lost_reason() {
            return Err(RenderError::DeviceLost { reason });
        }
        let device = self.ctx.device.clone();
        let (result, gpu_error) = gpu_util::in_error_scopes(&device, || self.render_inner(scene, width, height));
        // A refusal outside any scope since the last frame fails this one (taken on every path,
        // so that it never fails a later, good frame).
        let stray = self.ctx.take_uncaptured_error();
        // A device lost part way fails every call after it: say that, not the symptom.
        if let Some(reason) = self.ctx.lost_reason() {
            return Err(RenderError::DeviceLost { reason });
        }
        let frame = result?;
        if let Some(e) = gpu_error {
            return Err(RenderError::Gpu { stage: "rendering", message: e.to_string() });
        }
        match stray {
            Some(message) => Err(RenderError::Gpu { stage: "rendering (outside an error scope)", message }),
            None => Ok(frame),
        }
    }

    /// A new headless device in place of a lost one, with every pass rebuilt on it. What the
    /// renderer cached (maps, meshes, the environment's bake) is made again on the next frame.
    pub fn recreate_headless(&mut self) -> Result<(), RenderError> {
        let ctx = GpuContext::new_headless()
            .map_err(|e| RenderError::DeviceLost { reason: format!("a new device could not be made: {e}") })?;
        *self = Renderer::new(ctx, self.shaders.clone())?;
        Ok(())
    }

    /// [`Renderer::render`], and once the device is found lost, the same frame again on a new
    /// headless device (what `kiln watch` does: a driver reset does not end the session).
    pub fn render_recovering(&mut self, scene: &Scene, width: u32, height: u32) -> Result<Frame, RenderError> {
        match self.render(scene, width, height) {
            Err(RenderError::DeviceLost { reason }) => {
                log::warn!("the GPU device was lost ({reason}); rendering on a new device");
                self.recreate_headless()?;
                self.render(scene, width, height)
            }
            other => other,
        }
    }

    fn render_inner(&mut self, scene: &Scene, width: u32, height: u32) -> Result<Frame, RenderError> {
        let render = &scene.desc.render;
        let hdr_format = plan::hdr_texture_format(render.hdr_format);
        let plan = plan_frame_on(scene, FrameView::of_scene(scene, width, height), self.ctx.target_formats())?;
        // What the device cannot hold is refused before anything is created.
        plan.check_limits(&self.limits())?;
        self.refuse_unsupported(render)?;
        let shadow_plan = self.shadows.plan(scene, &plan, &self.limits(), &self.ctx.device.limits())?;
        // Resources first (shadows, environment, meshes, maps, variants): a failure allocates no target.
        let shadow_binding = self.shadows.prepare(&self.ctx, shadow_plan.as_ref());
        let lighting = self.environment.prepare(&self.ctx, &self.pipelines, scene, shadow_binding.as_ref())?;
        let layers = shadow_plan.as_ref().map(|p| p.layers_by_light(scene)).unwrap_or_default();
        let geometry = self.scene_gpu.prepare(&self.ctx, scene, &plan.view, &lighting, &layers)?;
        let shadows = self.shadows.render(&self.ctx, &self.pipelines, scene, shadow_plan.as_ref(), &geometry)?;
        if geometry.items.iter().any(|i| i.alpha == crate::material::AlphaMode::Blend)
            && !self.ctx.can_blend(hdr_format)
        {
            return Err(RenderError::UnsupportedBlend { format: render.hdr_format });
        }
        let lighting_override = std::mem::take(&mut self.lighting_override);
        let frame = FrameInputs {
            ctx: &self.ctx,
            shaders: &self.shaders,
            scene,
            plan: &plan,
            geometry: &geometry,
            lighting: &lighting,
            lighting_override: &lighting_override,
            pipelines: &self.pipelines,
        };
        for (pass, planned) in self.passes.iter_mut().zip(&plan.passes) {
            if planned.runs() {
                pass.prepare(&frame, planned)?;
            }
        }
        let targets = self.targets.allocate(&self.ctx.device, &plan);
        let mut reports = Vec::with_capacity(plan.passes.len());
        // The timestamp slot of each report: a pass's index, then one per user pass after them.
        let mut slots = Vec::with_capacity(plan.passes.len());
        let mut next_step_slot = plan.passes.len();
        for (index, (pass, planned)) in self.passes.iter().zip(&plan.passes).enumerate() {
            let run = |record: &dyn Fn(
                &mut wgpu::CommandEncoder,
                timestamps::PassTimestamps<'_>,
            ) -> Result<(), RenderError>,
                       label: &str,
                       slot: usize|
             -> Result<f64, RenderError> {
                let start = Instant::now();
                let mut encoder =
                    self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) });
                record(&mut encoder, Timestamps::for_pass(self.timestamps.as_ref(), slot))?;
                self.ctx.queue.submit([encoder.finish()]);
                self.ctx.wait_idle();
                Ok(ms_since(start))
            };
            if planned.runs() && !planned.steps.is_empty() {
                for step in &planned.steps {
                    let mut report = PassReport {
                        name: step.name.clone(),
                        enabled: step.runs(),
                        reason: step.skipped.clone(),
                        gpu_ms: None,
                        cpu_ms: 0.0,
                    };
                    if step.runs() {
                        // The scene allows at most MAX_USER_PASSES, each with its slots.
                        let slot = next_step_slot;
                        next_step_slot += 1;
                        report.cpu_ms =
                            run(&|e, ts| pass.record_step(&frame, planned, &targets, step, e, ts), &step.name, slot)?;
                        slots.push(Some(slot));
                    } else {
                        slots.push(None);
                    }
                    reports.push(report);
                }
                continue;
            }
            let mut report = PassReport {
                name: planned.name.to_string(),
                enabled: planned.runs(),
                reason: planned.skipped.clone(),
                gpu_ms: None,
                cpu_ms: 0.0,
            };
            if planned.runs() {
                // A pass's timestamp slot is its place in the frame.
                report.cpu_ms = run(&|e, ts| pass.record(&frame, planned, &targets, e, ts), planned.name, index)?;
                slots.push(Some(index));
            } else {
                slots.push(None);
            }
            reports.push(report);
        }
        if let Some(gpu) = self.timestamps.as_ref().and_then(|t| t.read(&self.ctx)) {
            for (r, slot) in reports.iter_mut().zip(&slots) {
                r.gpu_ms = slot.and_then(|s| gpu.get(s).copied()).filter(|_| r.enabled);
            }
        }
        let mut frame = self.frame(&plan, &targets, reports, scene);
        (frame.report.environment, frame.report.shadow_map_bytes) =
            (lighting.report.clone(), shadow_plan.as_ref().map_or(0, |p| p.bytes()));
        frame.report.shadows = shadows;
        frame.shadow_maps = self.shadow_targets(shadow_plan.as_ref());
        Ok(frame)
    }
}

fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}
