//! The frame as data: which passes run, why the others do not, and every target with its
//! format, size, bytes and lifetime. Pure: built from the scene and the view alone, without a
//! GPU, so it is unit-tested directly, and the renderer only carries it out.
//!
//! The plan names no pass: it is handed the frame's passes ([`PlanEntry`], listed in
//! `passes/mod.rs`), and each plans itself on a [`PlanBuilder`] in frame order. Passes are
//! joined through the plan, not through each other: the HDR image flows along the chain
//! ([`PlanBuilder::hdr`], [`PlanBuilder::set_hdr`]), an effect publishes its result under a
//! role (`"bloom"`, `"shafts"`) that a later pass may read, and a pass asks the plan whether a
//! target it writes lives on ([`FramePlan::lives_past`]).
//!
//! A pass reads and writes targets through the [`Target`] handles the builder hands back, so
//! it cannot record a target it did not plan; a read of a target no earlier pass writes fails
//! the plan, naming the pass ([`PlanError`]).

use glam::{Mat4, Vec3};

use crate::scene::Scene;

/// One pass of the frame as the plan sees it: its name and how it plans itself.
#[derive(Clone, Copy)]
pub struct PlanEntry {
    pub name: &'static str,
    pub plan: fn(&mut PlanBuilder),
}

/// A target of the frame, as the plan builder handed it to the pass that writes or reads it:
/// an index into [`FramePlan::targets`], valid for the plan that made it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Target(usize);

impl Target {
    pub fn index(self) -> usize {
        self.0
    }
}

/// A frame whose passes do not fit together, found when it is planned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("pass `{pass}` reads target `{target}`, which no earlier pass of this frame writes")]
    UnwrittenTarget { pass: &'static str, target: String },
    /// A running pass records from what it kept ([`PlanBuilder::keep`]): at least its targets.
    #[error("pass `{pass}` runs but kept nothing to record from (its targets)")]
    NothingKept { pass: &'static str },
    #[error("step `{step}` of pass `{pass}` runs but planned no targets")]
    StepWithoutTargets { pass: &'static str, step: String },
    /// What a pass reads back from its plan is of another type than it kept: a bug in the pass.
    #[error("pass `{pass}` kept its plan as another type than it records from")]
    KeptAnotherType { pass: &'static str },
}

/// The display-encoded image the frame ends with, whichever pass wrote it last.
pub const FINAL: &str = "final";

/// The format of the display-encoded images (the tone mapper's output and what follows it):
/// sRGB-encoded values in Rgba8Unorm, as egui and 8-bit PNG expect.
pub const DISPLAY_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// The format of the frame's depth buffers.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Where the frame is seen from and at what size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameView {
    pub width: u32,
    pub height: u32,
    pub clip_from_world: Mat4,
    pub eye: Vec3,
}

impl FrameView {
    /// The scene's camera at `width`×`height` pixels.
    pub fn of_scene(scene: &Scene, width: u32, height: u32) -> Self {
        let camera = &scene.desc.camera;
        let aspect = width as f32 / height as f32;
        FrameView {
            width,
            height,
            clip_from_world: camera.clip_from_view(aspect) * camera.view_from_world(),
            eye: Vec3::from(camera.position),
        }
    }

    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }
}

/// A target as a pass asks for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TargetDesc {
    pub format: wgpu::TextureFormat,
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    pub usage: wgpu::TextureUsages,
}

impl TargetDesc {
    /// A single-sampled colour target that a pass renders into and later passes sample (and
    /// that can be read back).
    pub fn color(format: wgpu::TextureFormat, (width, height): (u32, u32)) -> Self {
        TargetDesc { format, width, height, samples: 1, usage: RENDER | SAMPLED }
    }

    /// A target that is only rendered into (a depth buffer, a multisampled colour target).
    pub fn attachment(format: wgpu::TextureFormat, (width, height): (u32, u32), samples: u32) -> Self {
        TargetDesc { format, width, height, samples, usage: RENDER }
    }

    pub fn with_usage(mut self, usage: wgpu::TextureUsages) -> Self {
        self.usage |= usage;
        self
    }

    /// Whether the target can be read back and inspected: single-sampled colour.
    pub fn readable(&self) -> bool {
        self.samples == 1 && !self.format.is_depth_stencil_format()
    }

    pub fn bytes(&self) -> u64 {
        let texel = self
            .format
            .block_copy_size(Some(wgpu::TextureAspect::All))
            .or_else(|| self.format.block_copy_size(Some(wgpu::TextureAspect::DepthOnly)))
            .unwrap_or(4) as u64;
        self.width as u64 * self.height as u64 * self.samples as u64 * texel
    }
}

const RENDER: wgpu::TextureUsages = wgpu::TextureUsages::RENDER_ATTACHMENT;
const SAMPLED: wgpu::TextureUsages = wgpu::TextureUsages::TEXTURE_BINDING.union(wgpu::TextureUsages::COPY_SRC);

/// A target of the frame and the passes between which it lives.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedTarget {
    pub name: String,
    pub desc: TargetDesc,
    /// The pass that first writes it.
    pub first_pass: &'static str,
    /// The last pass that reads or writes it; after it the target is dead for this frame.
    pub last_pass: &'static str,
}

/// One pass as planned.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedPass {
    pub name: &'static str,
    /// Why the pass does not run; `None` when it runs.
    pub skipped: Option<String>,
    /// The HDR image of the chain when the pass starts.
    pub hdr_in: String,
    pub reads: Vec<String>,
    pub writes: Vec<String>,
    /// Texture fetches the pass makes (taps × texels written, over all its draws), where it
    /// says: what `kiln bench` measures its time per fetch by. `None` for passes that rasterise
    /// geometry.
    pub fetches: Option<u64>,
    /// A pass that runs several user passes (`[[post.passes]]`) plans each as a step, reported
    /// and timed on its own; empty for the built-in passes.
    pub steps: Vec<PlannedStep>,
    /// What the pass derived while planning and needs again to prepare and record (the bloom
    /// steps), kept so that it is derived once a frame: see [`PlanBuilder::keep`].
    pub detail: Option<PassDetail>,
}

/// A pass's own planned data, of its own type (the framework names no pass's types).
#[derive(Clone)]
pub struct PassDetail(std::sync::Arc<dyn std::any::Any + Send + Sync>);

impl PassDetail {
    /// The detail as the type the pass kept it as.
    pub fn get<T: 'static>(&self) -> Option<&T> {
        self.0.downcast_ref()
    }
}

impl std::fmt::Debug for PassDetail {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("PassDetail(..)")
    }
}

/// Two plans are equal when they hold the same detail (it is derived from what the plan
/// compares anyway).
impl PartialEq for PassDetail {
    fn eq(&self, other: &Self) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0)
    }
}

/// One user pass inside a planned pass.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedStep {
    /// Its name in reports: the user pass's name.
    pub name: String,
    /// Index into `scene.user_passes`.
    pub index: usize,
    /// Why it does not run; `None` when it runs.
    pub skipped: Option<String>,
    /// Its chain input.
    pub input: String,
    pub reads: Vec<String>,
    /// What it writes (one target).
    pub output: String,
    /// The same three as handles, for recording: set when the step runs.
    pub targets: Option<StepTargets>,
}

/// The targets of a step that runs.
#[derive(Debug, Clone, PartialEq)]
pub struct StepTargets {
    pub input: Target,
    pub reads: Vec<Target>,
    pub output: Target,
}

impl PlannedStep {
    pub fn runs(&self) -> bool {
        self.skipped.is_none()
    }
}

impl PlannedPass {
    /// What the pass kept while planning ([`PlanBuilder::keep`]), as its type. The plan makes
    /// every running pass keep something, so `None` means the pass asks for another type than
    /// it kept.
    pub fn detail_of<T: 'static>(&self) -> Option<&T> {
        self.detail.as_ref().and_then(PassDetail::get)
    }

    /// [`PlannedPass::detail_of`], for recording.
    pub fn kept<T: 'static>(&self) -> Result<&T, PlanError> {
        self.detail_of().ok_or(PlanError::KeptAnotherType { pass: self.name })
    }

    pub fn runs(&self) -> bool {
        self.skipped.is_none()
    }
}

/// A pass's result, for later passes to read by its role.
#[derive(Debug, Clone, PartialEq)]
pub struct Published {
    pub role: &'static str,
    pub target: String,
    /// What a reader multiplies the target by.
    pub scale: f32,
}

/// The whole frame, in pass order.
#[derive(Debug, Clone, PartialEq)]
pub struct FramePlan {
    pub view: FrameView,
    pub passes: Vec<PlannedPass>,
    /// In the order they are first written.
    pub targets: Vec<PlannedTarget>,
    /// The HDR image after the last HDR pass: what the tone mapper reads.
    pub display_hdr: String,
    /// The display-encoded image of the chain after the tone mapper: `final`.
    pub display_ldr: String,
    outputs: Vec<Published>,
}

/// Formats of the targets whose best choice depends on the device, chosen once per device
/// (`GpuContext::target_formats`); the default is what a WebGPU-conformant device takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TargetFormats {
    /// `view_depth`: R32Float where the device renders into it and filters it (user passes
    /// sample their inputs filtered); else R16Float, whose 11 significant bits hold a view
    /// depth to 1 part in 2048 (wgpu's GL backend on Mesa renders into no 32-bit float target).
    pub view_depth: wgpu::TextureFormat,
}

impl Default for TargetFormats {
    fn default() -> Self {
        TargetFormats { view_depth: wgpu::TextureFormat::R32Float }
    }
}

impl FramePlan {
    /// Plans `entries`, in their order, for `scene` seen through `view` with the default
    /// [`TargetFormats`] (the frame's passes are listed in `passes/mod.rs`: `render::plan_frame`).
    pub fn new<'e>(
        scene: &Scene,
        view: FrameView,
        entries: impl IntoIterator<Item = &'e PlanEntry>,
    ) -> Result<FramePlan, PlanError> {
        Self::with_formats(scene, view, TargetFormats::default(), entries)
    }

    /// [`Self::new`] on a device whose target formats are `formats`.
    pub fn with_formats<'e>(
        scene: &Scene,
        view: FrameView,
        formats: TargetFormats,
        entries: impl IntoIterator<Item = &'e PlanEntry>,
    ) -> Result<FramePlan, PlanError> {
        let mut b = PlanBuilder {
            scene,
            view,
            formats,
            hdr: String::new(),
            ldr: String::new(),
            outputs: Vec::new(),
            current: None,
            targets: Vec::new(),
            error: None,
        };
        let mut passes = Vec::new();
        for entry in entries {
            b.current = Some(PlannedPass {
                name: entry.name,
                skipped: None,
                hdr_in: b.hdr.clone(),
                reads: vec![],
                writes: vec![],
                fetches: None,
                steps: vec![],
                detail: None,
            });
            let targets_before = b.targets.len();
            let outputs_before = b.outputs.len();
            let (hdr_before, ldr_before) = (b.hdr.clone(), b.ldr.clone());
            (entry.plan)(&mut b);
            let mut pass = b.current.take().expect("set above");
            // A pass that reads and then skips itself reads nothing: only a running pass's
            // misfit fails the plan.
            if let Some(e) = b.error.take().filter(|_| pass.skipped.is_none()) {
                return Err(e);
            }
            if pass.skipped.is_some() {
                // A skipped pass leaves no trace: nothing allocated, read, published or chained.
                b.targets.truncate(targets_before);
                b.outputs.truncate(outputs_before);
                b.hdr = hdr_before;
                b.ldr = ldr_before;
                pass.reads.clear();
                pass.writes.clear();
                pass.fetches = None;
                pass.steps.clear();
                pass.detail = None;
            } else {
                if pass.detail.is_none() && pass.steps.is_empty() {
                    return Err(PlanError::NothingKept { pass: pass.name });
                }
                if let Some(step) = pass.steps.iter().find(|s| s.runs() && s.targets.is_none()) {
                    return Err(PlanError::StepWithoutTargets { pass: pass.name, step: step.name.clone() });
                }
                for name in pass.reads.iter().chain(&pass.writes) {
                    if let Some(t) = b.targets.iter_mut().find(|t| t.name == *name) {
                        t.last_pass = entry.name;
                    }
                }
            }
            passes.push(pass);
        }
        let mut plan =
            FramePlan { view, passes, targets: b.targets, display_hdr: b.hdr, display_ldr: b.ldr, outputs: b.outputs };
        plan.sample_what_is_read();
        plan.name_the_display_image();
        Ok(plan)
    }

    /// A target a pass reads is sampled, so it is made sampleable, whatever its writer asked
    /// for (the lighting pass's depth buffer, when the depth resolve reads it): the writer need
    /// not know who reads after it.
    fn sample_what_is_read(&mut self) {
        for t in &mut self.targets {
            let read = self.passes.iter().any(|p| p.reads.contains(&t.name));
            if read {
                t.desc.usage |= wgpu::TextureUsages::TEXTURE_BINDING;
            }
        }
    }

    /// The display-encoded image the chain ends with is [`FINAL`]: whichever pass wrote it last
    /// (the tone mapper, or the last `after_tonemap` user pass) need not know it was last.
    fn name_the_display_image(&mut self) {
        let last = std::mem::take(&mut self.display_ldr);
        if !last.is_empty() && last != FINAL {
            let rename = |n: &mut String| {
                if *n == last {
                    *n = FINAL.to_string();
                }
            };
            for t in &mut self.targets {
                rename(&mut t.name);
            }
            for p in &mut self.passes {
                p.reads.iter_mut().chain(p.writes.iter_mut()).for_each(rename);
                rename(&mut p.hdr_in);
                for step in &mut p.steps {
                    step.reads.iter_mut().for_each(rename);
                    rename(&mut step.input);
                    rename(&mut step.output);
                }
            }
            for o in &mut self.outputs {
                rename(&mut o.target);
            }
        }
        self.display_ldr = if last.is_empty() { last } else { FINAL.to_string() };
    }

    /// The pass named `name`.
    pub fn pass(&self, name: &str) -> Option<&PlannedPass> {
        self.passes.iter().find(|p| p.name == name)
    }

    /// Whether `target`, written by `pass`, is read or written by a later pass of the frame
    /// (so the writer must store it).
    pub fn lives_past(&self, target: Target, pass: &PlannedPass) -> bool {
        self.targets[target.0].last_pass != pass.name
    }

    /// The name of `target` in reports and the inspector.
    pub fn name_of(&self, target: Target) -> &str {
        &self.targets[target.0].name
    }

    pub fn target(&self, name: &str) -> Option<&PlannedTarget> {
        self.targets.iter().find(|t| t.name == name)
    }

    /// The target an effect published under `role`, if it ran.
    pub fn output(&self, role: &str) -> Option<&str> {
        self.published(role).map(|p| p.target.as_str())
    }

    /// Everything an effect published under `role`, if it ran.
    pub fn published(&self, role: &str) -> Option<&Published> {
        self.outputs.iter().find(|p| p.role == role)
    }

    pub fn total_bytes(&self) -> u64 {
        self.targets.iter().map(|t| t.desc.bytes()).sum()
    }

    /// Whether the device can hold this frame, checked before anything is created: every target
    /// within the largest texture, and all of them together within the memory budget.
    pub fn check_limits(&self, limits: &FrameLimits) -> Result<(), LimitError> {
        for t in &self.targets {
            let (w, h) = (t.desc.width, t.desc.height);
            if w.max(h) > limits.max_texture_dimension_2d {
                return Err(LimitError::TextureTooLarge {
                    target: t.name.clone(),
                    width: w,
                    height: h,
                    max: limits.max_texture_dimension_2d,
                });
            }
        }
        let need = self.total_bytes();
        if need > limits.memory_budget {
            let largest = self.targets.iter().max_by_key(|t| t.desc.bytes()).expect("a frame has targets");
            return Err(LimitError::OverBudget {
                width: self.view.width,
                height: self.view.height,
                count: self.targets.len(),
                need: mib(need),
                largest: largest.name.clone(),
                largest_bytes: mib(largest.desc.bytes()),
                budget: mib(limits.memory_budget),
            });
        }
        Ok(())
    }
}

/// What a device allows a frame: plain data, so the checks run without a GPU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameLimits {
    pub max_texture_dimension_2d: u32,
    pub max_buffer_size: u64,
    /// What the frame's targets may take together.
    pub memory_budget: u64,
}

/// The default memory budget of a frame's targets (`--gpu-budget` sets another).
pub const DEFAULT_MEMORY_BUDGET: u64 = crate::limits::DEFAULT_GPU_BUDGET;

fn mib(bytes: u64) -> String {
    format!("{:.1} MiB", bytes as f64 / 1048576.0)
}

/// The staging buffer a readback of a `width`×`height` level of `format` needs: rows padded to
/// wgpu's copy alignment.
pub fn readback_bytes(format: wgpu::TextureFormat, width: u32, height: u32) -> u64 {
    let texel = format.block_copy_size(Some(wgpu::TextureAspect::All)).unwrap_or(4) as u64;
    let row = (width as u64 * texel).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as u64);
    row * height as u64
}

/// A frame the device cannot hold, found before anything is created.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitError {
    #[error(
        "target `{target}` would be {width}×{height} texels, and this adapter's max_texture_dimension_2d is {max}: lower --size (or render.width and render.height)"
    )]
    TextureTooLarge { target: String, width: u32, height: u32, max: u32 },
    #[error(
        "at {width}×{height} the frame's {count} targets need {need} (`{largest}` alone {largest_bytes}), over the memory budget of {budget}: lower --size, render.msaa or render.hdr_format, or raise --gpu-budget"
    )]
    OverBudget {
        width: u32,
        height: u32,
        count: usize,
        need: String,
        largest: String,
        largest_bytes: String,
        budget: String,
    },
    #[error(
        "reading `{target}` back needs a buffer of {need}, and this adapter's max_buffer_size is {max}: lower --size or render.hdr_format"
    )]
    ReadbackTooLarge { target: String, need: String, max: String },
}

/// Whether `target` (a `format` level of `width`×`height`) can be read back on a device with
/// `limits`.
pub fn check_readback(
    target: &str,
    format: wgpu::TextureFormat,
    width: u32,
    height: u32,
    limits: &FrameLimits,
) -> Result<(), LimitError> {
    let need = readback_bytes(format, width, height);
    if need > limits.max_buffer_size {
        return Err(LimitError::ReadbackTooLarge {
            target: target.to_string(),
            need: mib(need),
            max: mib(limits.max_buffer_size),
        });
    }
    Ok(())
}

/// The wgpu format of the lighting target.
pub fn hdr_texture_format(format: crate::settings::HdrFormat) -> wgpu::TextureFormat {
    match format {
        crate::settings::HdrFormat::Rgba16Float => wgpu::TextureFormat::Rgba16Float,
        crate::settings::HdrFormat::Rgba32Float => wgpu::TextureFormat::Rgba32Float,
    }
}

/// The lighting target as [`PlanBuilder::write_lighting_target`] planned it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightingTarget {
    /// `scene_hdr`, what later passes read.
    pub resolved: Target,
    /// `scene_hdr_msaa` with MSAA: what the passes draw into, resolving into `resolved`.
    pub multisampled: Option<Target>,
}

impl LightingTarget {
    /// What a pass drawing the lit scene renders into.
    pub fn drawn(&self) -> Target {
        self.multisampled.unwrap_or(self.resolved)
    }
}

/// What a pass's `plan` function sees and says.
pub struct PlanBuilder<'a> {
    pub scene: &'a Scene,
    pub view: FrameView,
    /// The device's choice of the formats that depend on it.
    pub formats: TargetFormats,
    hdr: String,
    ldr: String,
    outputs: Vec<Published>,
    current: Option<PlannedPass>,
    targets: Vec<PlannedTarget>,
    /// The first misfit of the pass being planned; it fails the plan.
    error: Option<PlanError>,
}

impl PlanBuilder<'_> {
    fn pass(&mut self) -> &mut PlannedPass {
        self.current.as_mut().expect("planning a pass")
    }

    /// The pass does not run this frame, and why; whatever else it said is dropped.
    pub fn skip(&mut self, reason: impl Into<String>) {
        self.pass().skipped = Some(reason.into());
    }

    /// The pass writes `name`, which is allocated as `desc` (a target written again later keeps
    /// its first description); the handle is how the pass records it.
    pub fn write(&mut self, name: impl Into<String>, desc: TargetDesc) -> Target {
        let name = name.into();
        let pass_name = self.pass().name;
        let index = match self.targets.iter().position(|t| t.name == name) {
            Some(i) => i,
            None => {
                let (first_pass, last_pass) = (pass_name, pass_name);
                self.targets.push(PlannedTarget { name: name.clone(), desc, first_pass, last_pass });
                self.targets.len() - 1
            }
        };
        let pass = self.pass();
        if !pass.writes.contains(&name) {
            pass.writes.push(name);
        }
        Target(index)
    }

    /// The pass reads `name`, written by an earlier pass (or by this one); the handle is how it
    /// records it. A name nothing has written fails the plan with the pass's name, so the
    /// handle returned then is never recorded.
    pub fn read(&mut self, name: impl Into<String>) -> Target {
        let name = name.into();
        let index = self.targets.iter().position(|t| t.name == name);
        let pass = self.pass();
        if !pass.reads.contains(&name) {
            pass.reads.push(name.clone());
        }
        match index {
            Some(i) => Target(i),
            None => {
                let pass = pass.name;
                self.error.get_or_insert(PlanError::UnwrittenTarget { pass, target: name });
                Target(usize::MAX)
            }
        }
    }

    /// Keeps what the pass derived while planning, for its `prepare` and `record` to read back
    /// through [`PlannedPass::detail_of`] instead of deriving it again.
    pub fn keep<T: std::any::Any + Send + Sync>(&mut self, detail: T) {
        self.pass().detail = Some(PassDetail(std::sync::Arc::new(detail)));
    }

    /// The pass makes `n` more texture fetches (for the bench's time per fetch).
    pub fn fetches(&mut self, n: u64) {
        let pass = self.pass();
        pass.fetches = Some(pass.fetches.unwrap_or(0) + n);
    }

    /// The pass writes the lighting target `scene_hdr` (and with MSAA the multisampled
    /// `scene_hdr_msaa` that resolves into it): the passes that draw the lit scene share it.
    pub fn write_lighting_target(&mut self) -> LightingTarget {
        let render = &self.scene.desc.render;
        let (format, msaa, size) = (hdr_texture_format(render.hdr_format), render.msaa, self.view.size());
        // COPY_DST: the lighting override writes texels into it.
        let resolved =
            self.write("scene_hdr", TargetDesc::color(format, size).with_usage(wgpu::TextureUsages::COPY_DST));
        let multisampled = (msaa > 1).then(|| self.write("scene_hdr_msaa", TargetDesc::attachment(format, size, msaa)));
        LightingTarget { resolved, multisampled }
    }

    /// Starts a step of this pass (a user pass): what follows until the next step is its.
    pub fn step(&mut self, name: impl Into<String>, index: usize) {
        let input = String::new();
        self.pass().steps.push(PlannedStep {
            name: name.into(),
            index,
            skipped: None,
            input,
            reads: vec![],
            output: String::new(),
            targets: None,
        });
    }

    /// The current step does not run, and why.
    pub fn skip_step(&mut self, reason: impl Into<String>) {
        if let Some(s) = self.pass().steps.last_mut() {
            s.skipped = Some(reason.into());
        }
    }

    /// The current step reads `input` as its chain input, reads `reads` by name, and writes
    /// `output` (allocated as `desc`).
    pub fn step_io(&mut self, input: &str, reads: &[String], output: &str, desc: TargetDesc) {
        let input_target = self.read(input);
        let read_targets = reads.iter().map(|r| self.read(r.as_str())).collect();
        let output_target = self.write(output, desc);
        let step = self.pass().steps.last_mut().expect("a step was started");
        step.input = input.to_string();
        step.reads = reads.to_vec();
        step.output = output.to_string();
        step.targets = Some(StepTargets { input: input_target, reads: read_targets, output: output_target });
    }

    /// Whether an earlier pass (or this one) has planned target `name` as a texture a shader can
    /// sample: single-sampled colour with TEXTURE_BINDING (not a depth or multisampled attachment).
    pub fn can_sample(&self, name: &str) -> bool {
        self.targets
            .iter()
            .any(|t| t.name == name && t.desc.readable() && t.desc.usage.contains(wgpu::TextureUsages::TEXTURE_BINDING))
    }

    /// The display-encoded image of the chain so far (empty before the tone mapper).
    pub fn ldr(&self) -> &str {
        &self.ldr
    }

    /// From this pass on, `name` is the display-encoded image of the chain.
    pub fn set_ldr(&mut self, name: impl Into<String>) {
        self.ldr = name.into();
    }

    /// The name of a target planned so far.
    pub fn name_of(&self, target: Target) -> &str {
        &self.targets[target.0].name
    }

    /// Texels of a target planned so far (0 when there is none).
    pub fn texels(&self, name: &str) -> u64 {
        self.targets.iter().find(|t| t.name == name).map_or(0, |t| t.desc.width as u64 * t.desc.height as u64)
    }

    /// The HDR image of the chain so far (empty before the lighting pass).
    pub fn hdr(&self) -> &str {
        &self.hdr
    }

    /// From this pass on, `name` is the HDR image of the chain.
    pub fn set_hdr(&mut self, name: impl Into<String>) {
        self.hdr = name.into();
    }

    /// This pass's result, for later passes to read as `role`.
    pub fn publish(&mut self, role: &'static str, target: impl Into<String>) {
        self.publish_scaled(role, target, 1.0);
    }

    /// This pass's result, which a reader multiplies by `scale` (the bloom pyramid sums its
    /// levels, so it publishes 1 / levels).
    pub fn publish_scaled(&mut self, role: &'static str, target: impl Into<String>, scale: f32) {
        self.outputs.push(Published { role, target: target.into(), scale });
    }

    /// What an earlier pass that ran published as `role`.
    pub fn output(&self, role: &str) -> Option<&str> {
        self.outputs.iter().find(|p| p.role == role).map(|p| p.target.as_str())
    }
}

/// The plan's own rules, shown with stand-in passes (the frame's passes together are tested in
/// `passes/mod.rs`).
#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Scene {
        Scene::load(None, &[]).expect("the default scene loads")
    }

    fn plan_of(passes: &[PlanEntry]) -> Result<FramePlan, PlanError> {
        let scene = scene();
        FramePlan::new(&scene, FrameView::of_scene(&scene, 16, 8), passes)
    }

    fn lighting(frame: &mut PlanBuilder) {
        let lit = frame.write_lighting_target();
        frame.set_hdr("scene_hdr");
        frame.keep(lit);
    }

    fn reads_bloom(frame: &mut PlanBuilder) {
        let t = frame.read("bloom_blur_b");
        frame.keep(t);
    }

    fn keeps_nothing(frame: &mut PlanBuilder) {
        frame.read("scene_hdr");
    }

    fn skipped(frame: &mut PlanBuilder) {
        let t = frame.write("scratch", TargetDesc::color(wgpu::TextureFormat::R8Unorm, (4, 4)));
        frame.publish("scratch", "scratch");
        frame.keep(t);
        frame.skip("off");
    }

    fn reads_scene(frame: &mut PlanBuilder) {
        let t = frame.read("scene_hdr");
        frame.keep(t);
    }

    const LIGHTING: PlanEntry = PlanEntry { name: "lighting", plan: lighting };

    #[test]
    fn a_read_of_a_target_no_earlier_pass_writes_fails_the_plan_naming_the_pass() {
        let e = plan_of(&[LIGHTING, PlanEntry { name: "glow", plan: reads_bloom }]).unwrap_err();
        assert_eq!(e, PlanError::UnwrittenTarget { pass: "glow", target: "bloom_blur_b".into() });
        assert!(e.to_string().contains("`glow`") && e.to_string().contains("`bloom_blur_b`"), "{e}");
        // Read before it is written: also refused.
        let e = plan_of(&[PlanEntry { name: "early", plan: reads_scene }, LIGHTING]).unwrap_err();
        assert!(matches!(e, PlanError::UnwrittenTarget { pass: "early", .. }), "{e}");
    }

    #[test]
    fn a_running_pass_that_keeps_nothing_to_record_from_fails_the_plan() {
        let e = plan_of(&[LIGHTING, PlanEntry { name: "lazy", plan: keeps_nothing }]).unwrap_err();
        assert_eq!(e, PlanError::NothingKept { pass: "lazy" });
    }

    #[test]
    fn a_handle_names_the_target_the_builder_gave_it() {
        let p = plan_of(&[LIGHTING, PlanEntry { name: "reader", plan: reads_scene }]).unwrap();
        let read = *p.pass("reader").unwrap().detail_of::<Target>().unwrap();
        assert_eq!(p.name_of(read), "scene_hdr");
        let lit = p.pass("lighting").unwrap().detail_of::<LightingTarget>().unwrap();
        assert_eq!(lit.resolved, read, "one target, one handle, whoever asks");
        assert!(p.lives_past(lit.resolved, p.pass("lighting").unwrap()), "read by a later pass");
        assert!(!p.lives_past(read, p.pass("reader").unwrap()), "its last reader");
    }

    #[test]
    fn a_skipped_pass_leaves_no_target_no_output_and_no_detail() {
        let p = plan_of(&[LIGHTING, PlanEntry { name: "off", plan: skipped }]).unwrap();
        let off = p.pass("off").unwrap();
        assert_eq!(off.skipped.as_deref(), Some("off"));
        assert!(off.detail.is_none() && off.writes.is_empty());
        assert!(p.target("scratch").is_none() && p.output("scratch").is_none());
    }

    fn limits() -> FrameLimits {
        FrameLimits {
            max_texture_dimension_2d: 16384,
            max_buffer_size: 256 << 20,
            memory_budget: DEFAULT_MEMORY_BUDGET,
        }
    }

    #[test]
    fn a_huge_multisampled_float_frame_is_over_the_budget_before_anything_is_made() {
        let ov: Vec<crate::toml_doc::Override> =
            ["render.msaa=4", "render.hdr_format=\"rgba32_float\""].iter().map(|s| s.parse().unwrap()).collect();
        let scene = Scene::load(None, &ov).unwrap();
        let p = FramePlan::new(&scene, FrameView::of_scene(&scene, 16384, 16384), &[LIGHTING]).unwrap();
        let e = p.check_limits(&limits()).unwrap_err();
        assert!(matches!(e, LimitError::OverBudget { ref largest, .. } if largest == "scene_hdr_msaa"), "{e}");
        assert!(e.to_string().contains("16384×16384"), "{e}");
    }

    #[test]
    fn a_target_over_the_largest_texture_is_named() {
        let scene = scene();
        let p = FramePlan::new(&scene, FrameView::of_scene(&scene, 2048, 512), &[LIGHTING]).unwrap();
        let small = FrameLimits { max_texture_dimension_2d: 1024, ..limits() };
        let e = p.check_limits(&small).unwrap_err();
        assert!(matches!(e, LimitError::TextureTooLarge { width: 2048, max: 1024, .. }), "{e}");
    }

    #[test]
    fn a_readback_over_the_largest_buffer_is_refused() {
        // 16384 texels of Rgba32Float a row: 256 KiB a row, 4 GiB for 16384 rows.
        let e = check_readback("scene_hdr", wgpu::TextureFormat::Rgba32Float, 16384, 16384, &limits()).unwrap_err();
        assert!(e.to_string().contains("scene_hdr") && e.to_string().contains("max_buffer_size"), "{e}");
        assert_eq!(check_readback("final", wgpu::TextureFormat::Rgba8Unorm, 1280, 720, &limits()), Ok(()));
        // Rows are padded to 256 bytes: a 1-texel-wide Rgba8 image takes 256 bytes a row.
        assert_eq!(readback_bytes(wgpu::TextureFormat::Rgba8Unorm, 1, 3), 768);
    }
}
