//! What every pass of the frame is to the renderer: built from the shader library, prepared
//! (the part that may fail, before anything is allocated) and recorded from the plan. Its
//! pipelines live in the renderer's [`PipelineCache`], which rebuilds them when their shaders
//! change. The renderer submits, waits and times each pass the same way, so a
//! pass only records.

use crate::image_f32::ImageF32;
use crate::render::context::GpuContext;
use crate::render::environment::LightingBindings;
use crate::render::error::RenderError;
use crate::render::pipelines::{PipelineCache, PipelineError};
use crate::render::plan::{FramePlan, PlanEntry, PlannedPass, PlannedStep};
use crate::render::scene_gpu::Geometry;
use crate::render::targets::TargetViews;
use crate::render::timestamps::PassTimestamps;
use crate::scene::Scene;
use crate::shaders::ShaderLibrary;

/// One pass of the frame, as `passes/mod.rs` lists it: how it plans itself, its own shader,
/// and how it is built.
#[derive(Clone, Copy)]
pub struct PassEntry {
    pub plan: PlanEntry,
    /// Its module's shader file, `<stem>.wgsl`.
    pub shader: &'static str,
    pub create: fn(&PassGpu) -> Result<Box<dyn FramePass>, PipelineError>,
}

impl PassEntry {
    pub fn name(&self) -> &'static str {
        self.plan.name
    }
}

/// What a pass is built from.
#[derive(Clone, Copy)]
pub struct PassGpu<'a> {
    /// The pass's name ([`PassEntry::name`]): whom its pipelines answer to in reload reports.
    pub name: &'static str,
    /// Its shader file ([`PassEntry::shader`]).
    pub shader: &'static str,
    pub device: &'a wgpu::Device,
    pub shaders: &'a ShaderLibrary,
    /// Group 0 of the passes that draw the scene's meshes (`FrameUniforms`).
    pub frame_layout: &'a wgpu::BindGroupLayout,
    /// Where every pipeline is built and kept (a pass keeps only their ids).
    pub pipelines: &'a PipelineCache,
}

/// Texels written into `scene_hdr` right after the lighting pass (tests, hard cases, and the
/// bench's tone-mapped reference).
#[derive(Debug, Default)]
pub struct LightingOverride {
    /// Replace the whole target (pre-exposed radiance of the frame's size).
    pub replacement: Option<ImageF32>,
    /// Then set single texels.
    pub texels: Vec<([u32; 2], [f32; 4])>,
}

/// Everything a frame's passes read.
pub struct FrameInputs<'a> {
    pub ctx: &'a GpuContext,
    pub shaders: &'a ShaderLibrary,
    pub scene: &'a Scene,
    pub plan: &'a FramePlan,
    pub geometry: &'a Geometry,
    /// Group 2 of the lighting pass: the DFG table and the baked environment.
    pub lighting: &'a LightingBindings,
    pub lighting_override: &'a LightingOverride,
    /// Every pipeline: a pass builds its variants here in `prepare` and looks them up to record.
    pub pipelines: &'a PipelineCache,
}

/// `Send`: the workbench exports on a thread with a renderer of its own.
pub trait FramePass: Send {
    /// Builds what this frame needs of the pass that may fail (pipeline variants), before any
    /// target is allocated; called only when the plan runs the pass.
    fn prepare(&mut self, _frame: &FrameInputs, _pass: &PlannedPass) -> Result<(), RenderError> {
        Ok(())
    }

    /// Records the pass into `encoder`, from what it planned (`pass`); the renderer submits it,
    /// waits and times it.
    fn record(
        &self,
        frame: &FrameInputs,
        pass: &PlannedPass,
        targets: &TargetViews,
        encoder: &mut wgpu::CommandEncoder,
        timestamps: PassTimestamps,
    ) -> Result<(), RenderError>;

    /// Records one step of a pass that plans steps (the user passes); the renderer submits,
    /// waits and times each step on its own.
    fn record_step(
        &self,
        _frame: &FrameInputs,
        _pass: &PlannedPass,
        _targets: &TargetViews,
        _step: &PlannedStep,
        _encoder: &mut wgpu::CommandEncoder,
        _timestamps: PassTimestamps,
    ) -> Result<(), RenderError> {
        Ok(())
    }
}
