//! Tone-map pass: the display transform of the pre-exposed HDR image.
//!
//! Reads: the HDR image of the chain (`scene_hdr`, or `post_hdr` after a post effect, or the
//! last `before_tonemap` user pass's output). Writes: `final` (Rgba8Unorm holding sRGB-encoded
//! values, the format egui and 8-bit PNG both expect), or `tonemapped` when `after_tonemap`
//! user passes follow, the last of which writes `final` (the plan names the chain's last
//! display image `final`; no pass looks ahead for it).
//! Exposure was already applied in the lighting pass (pre-exposure); this pass sanitises
//! non-finite input, optionally emulates an LDR pipeline, maps, and encodes. Formulas and sources
//! are in the header of `shaders/tonemap.wgsl`.
//!
//! The operator and the LDR switch are `override` constants, one pipeline per combination in
//! use (Bevy's tonemapping node specialises on its key the same way), so the shader has no
//! per-pixel branch on them and binds nothing but its input.

use std::collections::HashMap;

use crate::render::error::RenderError;
use crate::render::gpu_util::{fullscreen, specialized_fullscreen_pipeline, texture_entry};
use crate::render::pass::{FrameInputs, FramePass, PassGpu};
use crate::render::pipelines::{ModuleId, PipelineError, PipelineId};
use crate::render::plan::{PlanBuilder, PlannedPass, Target, TargetDesc};
use crate::render::targets::TargetViews;
use crate::render::timestamps::PassTimestamps;
use crate::settings::{DebugEncoding, DebugView, PostSettings, Tonemapper};

use crate::render::plan::DISPLAY_FORMAT as OUTPUT_FORMAT;

/// Always runs: reads the HDR image of the chain, writes `tonemapped`, which the plan names
/// `final` when no pass follows it.
pub fn plan(frame: &mut PlanBuilder) {
    let hdr = frame.hdr().to_string();
    let hdr_in = frame.read(hdr);
    let out = frame.write(TONEMAPPED, TargetDesc::color(OUTPUT_FORMAT, frame.view.size()));
    frame.fetches(frame.texels(TONEMAPPED));
    frame.set_ldr(TONEMAPPED);
    frame.keep(Targets { hdr_in, out });
}

/// What the pass records from.
struct Targets {
    hdr_in: Target,
    out: Target,
}

/// The tone mapper's output when user passes follow it.
pub const TONEMAPPED: &str = "tonemapped";

pub fn create(gpu: &PassGpu) -> Result<Box<dyn FramePass>, PipelineError> {
    Ok(Box::new(TonemapPass::new(gpu)?))
}

/// What a tone-map pipeline is specialised on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TonemapKey {
    pub tonemapper: Tonemapper,
    /// false: emulate an LDR pipeline (clamp and quantise to 8 bits first).
    pub hdr: bool,
    /// How `render.debug_view` shows its values (the DISPLAY override): the lit image and the
    /// lighting views are tone-mapped, material data is not.
    pub display: DebugEncoding,
}

impl TonemapKey {
    /// The tone map reads `hdr` and `tonemap` of `[post]`; exposure was applied by the lighting
    /// pass, and bloom and shafts by their own passes.
    pub fn of(post: &PostSettings, debug_view: DebugView) -> Self {
        let PostSettings { hdr, tonemap, exposure_ev: _, bloom: _, shafts: _, passes: _ } = post;
        TonemapKey { tonemapper: *tonemap, hdr: *hdr, display: debug_view.encoding() }
    }

    /// The key of a scene's frame.
    pub fn of_scene(scene: &crate::scene::Scene) -> Self {
        Self::of(&scene.desc.post, scene.desc.render.debug_view)
    }

    /// Values of the `override` constants in tonemap.wgsl (DISPLAY_* there).
    pub fn constants(self) -> [(&'static str, f64); 3] {
        let display = match self.display {
            DebugEncoding::Radiance => 0,
            DebugEncoding::LinearColor => 1,
            DebugEncoding::Data => 2,
        };
        [
            ("TONEMAPPER", self.tonemapper.shader_id() as f64),
            ("HDR", self.hdr as u32 as f64),
            ("DISPLAY", display as f64),
        ]
    }
}

pub struct TonemapPass {
    module: ModuleId,
    layout: wgpu::BindGroupLayout,
    pipelines: HashMap<TonemapKey, PipelineId>,
}

impl TonemapPass {
    pub fn new(gpu: &PassGpu) -> Result<Self, PipelineError> {
        let module = gpu.pipelines.library(gpu.device, gpu.shaders, gpu.name, gpu.shader, &[])?;
        let layout = gpu.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("tonemap"),
            entries: &[texture_entry(0, false)],
        });
        Ok(TonemapPass { module, layout, pipelines: HashMap::new() })
    }
}

impl FramePass for TonemapPass {
    fn prepare(&mut self, frame: &FrameInputs, _pass: &PlannedPass) -> Result<(), RenderError> {
        let key = TonemapKey::of_scene(frame.scene);
        if !self.pipelines.contains_key(&key) {
            let layout = self.layout.clone();
            let id = frame.pipelines.render(&frame.ctx.device, self.module, key, move |device, module| {
                specialized_fullscreen_pipeline(
                    device,
                    "tonemap",
                    module,
                    "fs_main",
                    &[&layout],
                    OUTPUT_FORMAT,
                    None,
                    &key.constants(),
                )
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
        let id = self.pipelines.get(&TonemapKey::of_scene(frame.scene)).ok_or(PipelineError::Unbuilt { owner: planned.name })?;
        let pipeline = frame.pipelines.get(*id)?;
        let Targets { hdr_in, out } = planned.kept()?;
        let hdr_in = targets.view(*hdr_in);
        let bind = frame.ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tonemap"),
            layout: &self.layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(hdr_in) }],
        });
        let out = targets.view(*out);
        fullscreen(encoder, "tonemap", &pipeline, &bind, out, true, timestamps.whole());
        Ok(())
    }
}
