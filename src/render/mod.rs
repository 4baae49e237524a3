//! The renderer: plain scene data in, named GPU targets and a report out. `wgpu` only, no egui.
//!
//! A frame is a chain of passes, each in `passes/` with its WGSL file of the same stem:
//!
//! ```text
//!  scene ─► pbr_forward ─► scene_hdr ─┬─────────────────────────────► composite ─► post_hdr ─► tonemap ─► final
//!                                     ├─► bloom  (bright, blur/pyramid) ──┘  ▲
//!  emitters ─► shafts (occlusion, radial) ───────────────────────────────────┘
//! ```
//!
//! The frame is planned from the settings before anything is recorded: a disabled pass (or one
//! with nothing to do, such as shafts with no emitter in view) records nothing and allocates
//! nothing, and a target no pass of this frame uses is freed. The report lists every pass with
//! why it did not run, and every target with its bytes. The same [`Renderer`] serves the CLI
//! (headless device) and the workbench (eframe's device).

pub mod brdf_probe;
pub mod context;
pub mod gpu_util;
pub mod passes;
pub mod readback;
pub mod textures;

use std::collections::HashMap;
use std::time::Instant;

use glam::{Mat4, Vec3};
use serde::Serialize;
use wgpu::util::DeviceExt;

use crate::assets::AssetPath;
use crate::gltf_import::Model;
use crate::material::{AlphaMode, MapSlot, MapSource, Material};
use crate::mesh::Mesh;
use crate::scene::{BuiltinMesh, MeshRef, Scene};
use crate::shaders::{ShaderError, ShaderLibrary};
pub use context::{ContextError, GpuContext};
use passes::bloom::{self, BloomPass, StepKind};
use passes::composite::{self, CompositeKey, CompositePass};
use passes::inspect::{InspectPass, InspectSettings};
use passes::pbr_forward::{self, Culling, PbrForwardPass, SamplerKey, VariantKey, gpu_data as fwd};
use passes::shafts::{self, ShaftsPass};
use passes::tonemap::{self, TonemapPass};
pub use readback::{ImageF32, ReadbackError};
use textures::{TextureCache, TextureError};

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    Shader(#[from] ShaderError),
    #[error(transparent)]
    Texture(#[from] TextureError),
    #[error(transparent)]
    Mesh(#[from] crate::gltf_import::GltfError),
    #[error(transparent)]
    Readback(#[from] ReadbackError),
    #[error("the scene has {0} lights; the lighting pass takes at most {max}", max = pbr_forward::MAX_LIGHTS)]
    TooManyLights(usize),
    #[error("target `{0}` cannot be inspected: it is multisampled or a depth buffer")]
    NotInspectable(String),
    #[error("GPU error during {stage}: {message}")]
    Gpu { stage: &'static str, message: String },
    #[error("render.msaa = {msaa} with render.hdr_format = {format:?}: this adapter cannot multisample that format")]
    UnsupportedMultisample { msaa: u32, format: pbr_forward::HdrFormat },
    #[error(
        "render.hdr_format = {format:?}: this adapter cannot blend into that format, and the scene has BLEND materials"
    )]
    UnsupportedBlend { format: pbr_forward::HdrFormat },
}

/// One pass of the frame, as reported.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct PassReport {
    pub name: String,
    pub enabled: bool,
    /// Why a disabled pass did not run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// GPU time from timestamp queries, where the adapter has them.
    pub gpu_ms: Option<f64>,
    /// CPU wall time to record, submit and complete the pass.
    pub cpu_ms: f64,
}

/// One allocated target, as reported.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TargetReport {
    pub name: String,
    pub format: String,
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    pub bytes: u64,
    /// Texels with a NaN or Inf channel; filled in by whoever reads the target back.
    pub nonfinite_texels: Option<u64>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FrameReport {
    pub adapter: String,
    pub width: u32,
    pub height: u32,
    /// `gpu_timestamps` or `cpu_wall`: where `gpu_ms` comes from.
    pub timing: String,
    pub passes: Vec<PassReport>,
    pub targets: Vec<TargetReport>,
    pub total_target_bytes: u64,
    /// Lint of the scene's materials; filled in by whoever runs it (`kiln render` does).
    pub material_warnings: Vec<crate::material::lint::MaterialWarning>,
}

/// A pass whose shader failed to rebuild: it keeps rendering with its last good pipelines.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct StaleShader {
    pub pass: String,
    /// The diagnostic, `file:line:col: error: message` where the shader library located it.
    pub message: String,
}

/// What a shader reload did, pass by pass.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct ReloadReport {
    /// Passes whose pipelines were rebuilt and swapped in.
    pub rebuilt: Vec<String>,
    /// Passes that kept their last good pipelines, with why.
    pub failed: Vec<StaleShader>,
    /// Wall time of the whole reload.
    pub ms: f64,
    /// Reading, composing and validating the affected shaders with naga (every variant).
    pub validate_ms: f64,
    /// Rebuilding the affected passes: wgpu modules and pipelines (repeating the cheap naga step).
    pub pipelines_ms: f64,
}

/// A named target of the last frame.
#[derive(Clone)]
pub struct FrameTarget {
    pub name: String,
    pub texture: wgpu::Texture,
    /// Can be read back (single-sampled colour).
    pub readable: bool,
}

/// What a frame produced.
pub struct Frame {
    pub targets: Vec<FrameTarget>,
    pub report: FrameReport,
    /// Exposure multiplier (2^EV) that `scene_hdr` was scaled by.
    pub exposure: f32,
    /// The HDR target the tone mapper read: `post_hdr` when a post effect ran, else `scene_hdr`.
    pub display_hdr: String,
}

impl Frame {
    pub fn target(&self, name: &str) -> Option<&FrameTarget> {
        self.targets.iter().find(|t| t.name == name)
    }
}

fn bytes_per_texel(format: wgpu::TextureFormat) -> u64 {
    format
        .block_copy_size(Some(wgpu::TextureAspect::All))
        .or_else(|| format.block_copy_size(Some(wgpu::TextureAspect::DepthOnly)))
        .unwrap_or(4) as u64
}

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
struct TargetKey {
    name: String,
    format: wgpu::TextureFormat,
    width: u32,
    height: u32,
    samples: u32,
}

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
enum MeshKey {
    Builtin(BuiltinMesh, u32),
    /// Mesh `index` of the glTF model at the path.
    Gltf(AssetPath, usize),
}

/// A glTF model as the renderer keeps it: the CPU data (images until uploaded, meshes) and the
/// centre of each mesh's bounds, for sorting blended primitives.
struct LoadedModel {
    model: Model,
    centres: Vec<Vec3>,
}

/// GPU timestamps for a fixed number of passes.
struct Timestamps {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    capacity: u32,
}

pub struct Renderer {
    ctx: GpuContext,
    shaders: ShaderLibrary,
    forward: PbrForwardPass,
    tonemap: TonemapPass,
    frame_uniforms: wgpu::Buffer,
    object_uniforms: Vec<wgpu::Buffer>,
    meshes: HashMap<MeshKey, GpuMesh>,
    models: HashMap<AssetPath, LoadedModel>,
    /// Models that failed to load, so that a broken file is not re-read every frame; cleared
    /// by [`Renderer::invalidate_file`].
    failed_models: HashMap<AssetPath, crate::gltf_import::GltfError>,
    textures: TextureCache,
    targets: HashMap<String, (TargetKey, wgpu::Texture)>,
    /// Targets used by the frame being recorded, in allocation order.
    frame_targets: Vec<String>,
    timestamps: Option<Timestamps>,
    bloom: BloomPass,
    bloom_uniforms: Vec<wgpu::Buffer>,
    shafts: ShaftsPass,
    composite: CompositePass,
    /// Not part of the frame: the workbench's view of one target.
    inspect: InspectPass,
    /// Texels written into `scene_hdr` after the lighting pass of the next frame (tests, hard cases).
    injection: Vec<([u32; 2], [f32; 4])>,
    replacement: Option<ImageF32>,
    /// Passes running on their last good pipelines since a failed reload.
    stale: Vec<StaleShader>,
}

/// One thing to draw this frame.
struct DrawItem {
    mesh: MeshKey,
    uniforms: fwd::ObjectUniforms,
    maps: Vec<(MapSlot, MapSource)>,
    sampler: crate::material::SamplerDesc,
    alpha: AlphaMode,
    culling: Culling,
    /// World-space centre, for sorting blended items back to front.
    centre: Vec3,
}

impl DrawItem {
    fn new(mesh: MeshKey, world_from_local: Mat4, m: &Material, emitter: bool, centre: Vec3) -> Self {
        let culling = match (m.double_sided, world_from_local.determinant() < 0.0) {
            (true, _) => Culling::None,
            (false, false) => Culling::Back,
            (false, true) => Culling::BackMirrored,
        };
        DrawItem {
            mesh,
            uniforms: fwd::ObjectUniforms::new(world_from_local, m, emitter),
            maps: m.maps.clone(),
            sampler: m.sampler,
            alpha: m.alpha_mode,
            culling,
            centre: world_from_local.transform_point3(centre),
        }
    }
}

/// Every pass of a frame, in order.
pub const PASSES: [&str; 5] = ["pbr_forward", "shafts", "bloom", "composite", "tonemap"];

impl Renderer {
    pub fn new(ctx: GpuContext, shaders: ShaderLibrary) -> Result<Self, RenderError> {
        // Validate with what this device accepts, as wgpu-core itself does.
        let capabilities = wgpu_naga_bridge::features_to_naga_capabilities(
            ctx.device.features(),
            ctx.adapter.get_downlevel_capabilities().flags,
        );
        let shaders = shaders.with_capabilities(capabilities);
        let device = &ctx.device;
        let forward = PbrForwardPass::new(device);
        let tonemap = TonemapPass::new(device, &shaders)?;
        let bloom = BloomPass::new(device, &shaders)?;
        let shafts = ShaftsPass::new(device, &shaders, &forward.frame_layout)?;
        let composite = CompositePass::new(device);
        let inspect = InspectPass::new(device, &shaders)?;
        let frame_uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("pbr_forward::frame"),
            size: std::mem::size_of::<fwd::FrameUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let timestamps = ctx.timestamps.then(|| {
            let capacity = 2 * PASSES.len() as u32;
            Timestamps {
                set: device.create_query_set(&wgpu::QuerySetDescriptor {
                    label: Some("timestamps"),
                    ty: wgpu::QueryType::Timestamp,
                    count: capacity,
                }),
                resolve: device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("timestamps::resolve"),
                    size: 8 * capacity as u64,
                    usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                }),
                readback: device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("timestamps::readback"),
                    size: 8 * capacity as u64,
                    usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                    mapped_at_creation: false,
                }),
                capacity,
            }
        });
        Ok(Renderer {
            ctx,
            shaders,
            forward,
            tonemap,
            frame_uniforms,
            object_uniforms: Vec::new(),
            meshes: HashMap::new(),
            models: HashMap::new(),
            failed_models: HashMap::new(),
            textures: TextureCache::default(),
            targets: HashMap::new(),
            frame_targets: Vec::new(),
            timestamps,
            bloom,
            bloom_uniforms: Vec::new(),
            shafts,
            composite,
            inspect,
            injection: Vec::new(),
            replacement: None,
            stale: Vec::new(),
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
        self.ctx.adapter.get_downlevel_capabilities().flags.contains(wgpu::DownlevelFlags::ANISOTROPIC_FILTERING)
    }

    /// Pipeline variants of the lighting pass built so far.
    pub fn forward_variant_count(&self) -> usize {
        self.forward.variant_count()
    }

    /// Reads back a target of the last frame as f32 RGBA.
    pub fn read_target(&self, target: &FrameTarget) -> Result<ImageF32, ReadbackError> {
        readback::read_texture(&self.ctx, &target.texture)
    }

    /// Draws the inspector's view of `target` (Rgba8Unorm, the target's size); see
    /// [`passes::inspect`]. The returned texture is reused by the next call of the same size.
    pub fn inspect(&mut self, target: &FrameTarget, settings: &InspectSettings) -> Result<wgpu::Texture, RenderError> {
        if !target.readable {
            return Err(RenderError::NotInspectable(target.name.clone()));
        }
        let scope = self.ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let texture = self.inspect.run(&self.ctx, &target.texture, settings);
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(RenderError::Gpu { stage: "inspecting", message: e.to_string() });
        }
        Ok(texture)
    }

    /// Forgets every texture and mesh read from `path` (it changed on disk).
    pub fn invalidate_file(&mut self, path: &std::path::Path) {
        self.textures.invalidate(path);
        // Any change may be the fix (a model's missing .bin appearing): retry failed models.
        self.failed_models.clear();
        let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        let other = |a: &AssetPath| a.disk_path().and_then(|p| std::path::absolute(p).ok()).is_none_or(|p| p != abs);
        self.meshes.retain(|key, _| match key {
            MeshKey::Gltf(a, _) => other(a),
            MeshKey::Builtin(..) => true,
        });
        let read = |m: &LoadedModel| m.model.files.iter().any(|f| std::path::absolute(f).is_ok_and(|f| f == abs));
        let stale: Vec<AssetPath> =
            self.models.iter().filter(|(a, m)| !other(a) || read(m)).map(|(a, _)| a.clone()).collect();
        for a in stale {
            self.models.remove(&a);
            self.meshes.retain(|key, _| !matches!(key, MeshKey::Gltf(p, _) if *p == a));
            self.textures.retain(|source| !matches!(source, MapSource::Gltf { model, .. } if *model == a));
        }
    }

    /// Passes running on their last good pipelines because their shader failed to rebuild.
    pub fn stale_shaders(&self) -> &[StaleShader] {
        &self.stale
    }

    /// Re-reads every shader and rebuilds every pipeline, pass by pass, each inside a wgpu error
    /// scope. A pass is swapped only when its shader validates and its pipelines are created
    /// cleanly; otherwise it keeps rendering with its last good pipelines and is marked stale
    /// until a later reload succeeds.
    pub fn reload_shaders(&mut self) -> ReloadReport {
        self.reload_shaders_for(None)
    }

    /// Like [`Self::reload_shaders`], but only for the passes whose shaders are composed from
    /// one of `changed` (file names, such as `brdf.wgsl`), through imports transitively; `None`
    /// rebuilds every pass. An untouched pass keeps its pipelines, so the driver compiles nothing
    /// new for it.
    pub fn reload_shaders_for(&mut self, changed: Option<&[String]>) -> ReloadReport {
        let start = Instant::now();
        let affected = |pass: &str, shaders: &ShaderLibrary| match changed {
            None => true,
            Some(files) => {
                let own = shaders.files_of(&format!("{pass}.wgsl"));
                files.iter().any(|f| own.contains(f))
            }
        };
        // A stale pass is always retried: the file that broke it may not compose far enough to
        // show its imports.
        let run: Vec<bool> =
            PASSES.iter().map(|p| affected(p, &self.shaders) || self.stale.iter().any(|s| s.pass == *p)).collect();
        let runs = |pass: &str| run[PASSES.iter().position(|p| *p == pass).expect("a pass of the frame")];
        let mut report = ReloadReport::default();
        let device = self.ctx.device.clone();
        let shaders = self.shaders.clone();
        fn attempt<T>(device: &wgpu::Device, build: impl FnOnce() -> Result<T, ShaderError>) -> Result<T, String> {
            let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
            let built = build();
            let gpu = pollster::block_on(scope.pop());
            match (built, gpu) {
                (Ok(v), None) => Ok(v),
                (Err(e), _) => Err(e.to_string()),
                (Ok(_), Some(e)) => Err(e.to_string()),
            }
        }
        let validate_start = Instant::now();
        for (pass, on) in PASSES.iter().zip(&run) {
            if *on {
                let _ = shaders.check(&format!("{pass}.wgsl"));
            }
        }
        report.validate_ms = ms_since(validate_start);
        let pipelines_start = Instant::now();
        // The inspector is no pass of the frame, but it reloads like one.
        let rebuild_inspect = changed
            .is_none_or(|files| files.iter().any(|f| shaders.files_of("inspect.wgsl").contains(f)))
            || self.stale.iter().any(|s| s.pass == "inspect");
        let mut settle = |pass: &str, outcome: Result<(), String>, report: &mut ReloadReport| {
            self.stale.retain(|s| s.pass != pass);
            match outcome {
                Ok(()) => report.rebuilt.push(pass.to_string()),
                Err(message) => {
                    let s = StaleShader { pass: pass.to_string(), message };
                    self.stale.push(s.clone());
                    report.failed.push(s);
                }
            }
        };
        if runs("pbr_forward") {
            let forward = attempt(&device, || self.forward.rebuilt(&device, &shaders));
            let outcome = forward.map(|p| self.forward = p);
            settle("pbr_forward", outcome, &mut report);
        }
        if runs("shafts") {
            let frame_layout = self.forward.frame_layout.clone();
            let shafts = attempt(&device, || ShaftsPass::new(&device, &shaders, &frame_layout));
            let outcome = shafts.map(|p| self.shafts = p);
            settle("shafts", outcome, &mut report);
        }
        if runs("bloom") {
            let bloom = attempt(&device, || BloomPass::new(&device, &shaders));
            let outcome = bloom.map(|p| self.bloom = p);
            settle("bloom", outcome, &mut report);
        }
        if runs("composite") {
            let composite = attempt(&device, || self.composite.rebuilt(&device, &shaders));
            let outcome = composite.map(|p| self.composite = p);
            settle("composite", outcome, &mut report);
        }
        if runs("tonemap") {
            let tonemap = attempt(&device, || TonemapPass::new(&device, &shaders));
            let outcome = tonemap.map(|p| self.tonemap = p);
            settle("tonemap", outcome, &mut report);
        }
        if rebuild_inspect {
            let inspect = attempt(&device, || InspectPass::new(&device, &shaders));
            let outcome = inspect.map(|p| self.inspect = p);
            settle("inspect", outcome, &mut report);
        }
        report.pipelines_ms = ms_since(pipelines_start);
        report.ms = ms_since(start);
        report
    }

    /// Writes `texels` into `scene_hdr` right after the next frame's lighting pass, as if the
    /// lighting had produced them: the way to test what a NaN, an Inf or a firefly does downstream.
    pub fn inject_after_lighting(&mut self, texels: Vec<([u32; 2], [f32; 4])>) {
        self.injection = texels;
    }

    /// Replaces the whole of `scene_hdr` after the next frame's lighting pass with `image`
    /// (pre-exposed radiance, as the target stores it; it must have the frame's size). The post
    /// chain and the tone mapper then run on it as on a lit frame: how `kiln bench` tone-maps the
    /// f64 reference exactly as the GPU frame is tone-mapped.
    pub fn replace_lighting(&mut self, image: ImageF32) {
        self.replacement = Some(image);
    }

    /// The target `key`, reused when it already exists with the same description.
    fn target(&mut self, key: TargetKey, usage: wgpu::TextureUsages) -> wgpu::Texture {
        if !self.frame_targets.contains(&key.name) {
            self.frame_targets.push(key.name.clone());
        }
        if let Some((k, t)) = self.targets.get(&key.name) {
            if *k == key {
                return t.clone();
            }
        }
        let texture = self.ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(&key.name),
            size: wgpu::Extent3d { width: key.width, height: key.height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: key.samples,
            dimension: wgpu::TextureDimension::D2,
            format: key.format,
            usage,
            view_formats: &[],
        });
        self.targets.insert(key.name.clone(), (key, texture.clone()));
        texture
    }

    /// The glTF model at `path`, loaded on first use.
    fn model(&mut self, path: &AssetPath) -> Result<&LoadedModel, RenderError> {
        if let Some(e) = self.failed_models.get(path) {
            return Err(e.clone().into());
        }
        if !self.models.contains_key(path) {
            let model = crate::gltf_import::load_model(path).inspect_err(|e| {
                self.failed_models.insert(path.clone(), e.clone());
            })?;
            let centres = model
                .meshes
                .iter()
                .map(|m| {
                    let (lo, hi) = m.mesh.vertices.iter().fold((Vec3::MAX, Vec3::MIN), |(lo, hi), v| {
                        (lo.min(Vec3::from(v.position)), hi.max(Vec3::from(v.position)))
                    });
                    (lo + hi) * 0.5
                })
                .collect();
            self.models.insert(path.clone(), LoadedModel { model, centres });
        }
        Ok(&self.models[path])
    }

    /// The texture of `source`: an image file, or an image of a loaded glTF model.
    fn texture(&mut self, source: &MapSource, srgb: bool) -> Result<wgpu::TextureView, RenderError> {
        let (device, queue) = (&self.ctx.device, &self.ctx.queue);
        let t = match source {
            MapSource::File(p) => self.textures.get_or_load(device, queue, p, srgb)?,
            MapSource::Gltf { model, image } => {
                let img = self.models.get(model).and_then(|m| m.model.images.get(*image)).and_then(|i| i.as_ref());
                self.textures.get_or_upload(device, queue, source, srgb, || {
                    img.cloned().ok_or_else(|| TextureError {
                        path: source.display_path().display().to_string(),
                        message: "the image was not decoded with its model".into(),
                    })
                })?
            }
        };
        Ok(t.view.clone())
    }

    fn mesh(&mut self, key: &MeshKey) -> Result<&GpuMesh, RenderError> {
        if !self.meshes.contains_key(key) {
            let built;
            let mesh = match key {
                MeshKey::Builtin(BuiltinMesh::Sphere, seg) => {
                    built = Mesh::sphere(*seg);
                    &built
                }
                MeshKey::Builtin(BuiltinMesh::Torus, seg) => {
                    built = Mesh::torus(*seg);
                    &built
                }
                MeshKey::Builtin(BuiltinMesh::Cube, _) => {
                    built = Mesh::cube();
                    &built
                }
                MeshKey::Builtin(BuiltinMesh::Plane, _) => {
                    built = Mesh::plane();
                    &built
                }
                MeshKey::Gltf(path, index) => {
                    self.model(path)?;
                    &self.models[path].model.meshes[*index].mesh
                }
            };
            let device = &self.ctx.device;
            let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("mesh::vertices"),
                contents: bytemuck::cast_slice(&mesh.vertices),
                usage: wgpu::BufferUsages::VERTEX,
            });
            let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("mesh::indices"),
                contents: bytemuck::cast_slice(&mesh.indices),
                usage: wgpu::BufferUsages::INDEX,
            });
            self.meshes.insert(key.clone(), GpuMesh { vertices, indices, index_count: mesh.indices.len() as u32 });
        }
        Ok(&self.meshes[key])
    }

    /// What the frame draws: every builtin object, every primitive instance of every glTF
    /// object (with its own material, or the object's material when it names one), and the
    /// emitter spheres. The glTF models must be loaded.
    fn draw_items(&self, scene: &Scene) -> Vec<DrawItem> {
        let segments = scene.desc.render.sphere_segments;
        let mut items = Vec::new();
        for o in &scene.objects {
            match &o.mesh {
                MeshRef::Builtin(b) => items.push(DrawItem::new(
                    MeshKey::Builtin(*b, segments),
                    o.world_from_local,
                    &o.material,
                    o.emitter,
                    Vec3::ZERO,
                )),
                MeshRef::Gltf(p) => {
                    let loaded = &self.models[p];
                    for inst in &loaded.model.instances {
                        let world = o.world_from_local * inst.model_from_mesh;
                        let own;
                        let material = if o.model_materials {
                            own = loaded.model.material_of(inst.mesh);
                            &own
                        } else {
                            &o.material
                        };
                        let key = MeshKey::Gltf(p.clone(), inst.mesh);
                        items.push(DrawItem::new(key, world, material, o.emitter, loaded.centres[inst.mesh]));
                    }
                }
            }
        }
        // Emitter lights are drawn as spheres whose radiance gives the light's intensity:
        // a uniformly bright sphere of radius r has intensity L·πr².
        for l in scene.desc.lights.iter().filter(|l| l.emitter) {
            let r = l.emitter_radius;
            let world =
                Mat4::from_scale_rotation_translation(Vec3::splat(r), glam::Quat::IDENTITY, Vec3::from(l.position));
            let radiance = (Vec3::from(l.color) * l.intensity / (std::f32::consts::PI * r * r)).to_array();
            let mut m = crate::material::MaterialDesc::default()
                .resolve("emitter", &AssetPath::File(Default::default()))
                .expect("no paths to resolve");
            m.albedo = [0.0; 3];
            m.roughness = 1.0;
            m.emissive = radiance;
            items.push(DrawItem::new(
                MeshKey::Builtin(BuiltinMesh::Sphere, segments.min(64)),
                world,
                &m,
                true,
                Vec3::ZERO,
            ));
        }
        if scene.desc.render.analytic_spheres {
            for item in items.iter_mut().filter(|i| matches!(i.mesh, MeshKey::Builtin(BuiltinMesh::Sphere, _))) {
                item.uniforms.analytic_sphere = 1.0;
            }
        }
        // Opaque and masked first, in scene order; then blended, farthest first.
        let eye = Vec3::from(scene.desc.camera.position);
        let (mut blended, mut out): (Vec<DrawItem>, Vec<DrawItem>) =
            items.into_iter().partition(|i| i.alpha == AlphaMode::Blend);
        blended.sort_by(|a, b| b.centre.distance_squared(eye).total_cmp(&a.centre.distance_squared(eye)));
        out.extend(blended);
        out
    }

    fn frame_uniforms(scene: &Scene, aspect: f32) -> Result<fwd::FrameUniforms, RenderError> {
        let d = &scene.desc;
        if d.lights.len() > pbr_forward::MAX_LIGHTS {
            return Err(RenderError::TooManyLights(d.lights.len()));
        }
        let mut lights = [fwd::PointLight { position: [0.0; 3], range: 0.0, intensity: [0.0; 3], _pad: 0.0 };
            pbr_forward::MAX_LIGHTS];
        for (dst, l) in lights.iter_mut().zip(&d.lights) {
            dst.position = l.position;
            dst.range = l.range;
            dst.intensity = (Vec3::from(l.color) * l.intensity).to_array();
        }
        let clip_from_world = d.camera.clip_from_view(aspect) * d.camera.view_from_world();
        Ok(fwd::FrameUniforms {
            clip_from_world: clip_from_world.to_cols_array_2d(),
            camera_position: d.camera.position,
            exposure: exposure_multiplier(d.post.exposure_ev),
            ambient: d.environment.ambient,
            light_count: d.lights.len() as u32,
            output_max: d.render.hdr_format.output_max(),
            _pad: [0.0; 3],
            lights,
        })
    }

    /// Renders `scene` at `width`×`height` pixels. Each pass is submitted and completed on its
    /// own so that its CPU wall time can be reported; GPU timestamps are reported where available.
    pub fn render(&mut self, scene: &Scene, width: u32, height: u32) -> Result<Frame, RenderError> {
        let scope = self.ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let result = self.render_inner(scene, width, height);
        let gpu_error = pollster::block_on(scope.pop());
        let frame = result?;
        if let Some(e) = gpu_error {
            return Err(RenderError::Gpu { stage: "rendering", message: e.to_string() });
        }
        Ok(frame)
    }

    fn render_inner(&mut self, scene: &Scene, width: u32, height: u32) -> Result<Frame, RenderError> {
        let settings = scene.desc.render.forward_settings();
        let post = &scene.desc.post;
        let msaa = settings.msaa;
        if msaa > 1 && !self.ctx.can_multisample(settings.hdr_format.texture_format(), msaa) {
            return Err(RenderError::UnsupportedMultisample { msaa, format: settings.hdr_format });
        }
        let exposure = exposure_multiplier(post.exposure_ev);
        let frame_data = Self::frame_uniforms(scene, width as f32 / height as f32)?;
        let clip_from_world = Mat4::from_cols_array_2d(&frame_data.clip_from_world);
        for o in &scene.objects {
            if let MeshRef::Gltf(p) = &o.mesh {
                self.model(p)?;
            }
        }
        let items = self.draw_items(scene);
        if items.iter().any(|i| i.alpha == crate::material::AlphaMode::Blend)
            && !self.ctx.can_blend(settings.hdr_format.texture_format())
        {
            return Err(RenderError::UnsupportedBlend { format: settings.hdr_format });
        }
        let anisotropy = if self.anisotropic_filtering() { settings.anisotropy } else { 1 };

        // Resources first: meshes, maps and pipeline variants, so that a failure allocates nothing.
        let mut keys = Vec::with_capacity(items.len());
        let mut views: Vec<Vec<(MapSlot, wgpu::TextureView)>> = Vec::with_capacity(items.len());
        for item in &items {
            self.mesh(&item.mesh)?;
            let mut item_views = Vec::new();
            for (slot, source) in &item.maps {
                item_views.push((*slot, self.texture(source, slot.is_srgb())?));
            }
            views.push(item_views);
            let map_mask = MapSlot::ALL
                .iter()
                .enumerate()
                .filter(|(_, s)| item.maps.iter().any(|(m, _)| m == *s))
                .map(|(i, _)| 1u32 << i)
                .sum();
            let key = VariantKey {
                map_mask,
                brdf: settings.brdf,
                msaa,
                hdr_format: settings.hdr_format,
                alpha: item.alpha,
                culling: item.culling,
            };
            self.forward.variant(&self.ctx.device, &self.shaders, key)?;
            keys.push(key);
        }

        // The plan: which passes run, and why the others do not.
        let mut reports: Vec<PassReport> = PASSES
            .iter()
            .map(|n| PassReport { name: n.to_string(), enabled: false, reason: None, gpu_ms: None, cpu_ms: 0.0 })
            .collect();
        let shaft_lights =
            if post.shafts.enabled { shafts::project(&shafts::emitters(scene), clip_from_world) } else { Vec::new() };
        let run_shafts = post.shafts.enabled && !shaft_lights.is_empty();
        reports[1].reason = (!run_shafts).then(|| {
            if !post.shafts.enabled { "disabled ([post.shafts] enabled = false)" } else { "no emitter in view" }
                .to_string()
        });
        let run_bloom = post.bloom.enabled;
        reports[2].reason = (!run_bloom).then(|| "disabled ([post.bloom] enabled = false)".to_string());
        let run_composite = run_bloom || run_shafts;
        reports[3].reason = (!run_composite).then(|| "no post effect ran; tonemap reads scene_hdr".to_string());
        for (r, on) in reports.iter_mut().zip([true, run_shafts, run_bloom, run_composite, true]) {
            r.enabled = on;
        }

        self.frame_targets.clear();
        let attach = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let sampled = wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC;
        let key = |name: &str, format, (w, h): (u32, u32), samples| TargetKey {
            name: name.to_string(),
            format,
            width: w,
            height: h,
            samples,
        };
        let hdr = self.target(
            key("scene_hdr", settings.hdr_format.texture_format(), (width, height), 1),
            attach | sampled | wgpu::TextureUsages::COPY_DST,
        );
        let hdr_msaa = (msaa > 1).then(|| {
            self.target(key("scene_hdr_msaa", settings.hdr_format.texture_format(), (width, height), msaa), attach)
        });
        let depth = self.target(key("depth", pbr_forward::DEPTH_FORMAT, (width, height), msaa), attach);

        // Uniforms.
        self.ctx.queue.write_buffer(&self.frame_uniforms, 0, bytemuck::bytes_of(&frame_data));
        while self.object_uniforms.len() < items.len() {
            self.object_uniforms.push(self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("pbr_forward::object"),
                size: std::mem::size_of::<fwd::ObjectUniforms>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }));
        }
        for (item, buf) in items.iter().zip(&self.object_uniforms) {
            self.ctx.queue.write_buffer(buf, 0, bytemuck::bytes_of(&item.uniforms));
        }
        let frame_bind = self.ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("pbr_forward::frame"),
            layout: &self.forward.frame_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: self.frame_uniforms.as_entire_binding() }],
        });
        let mut object_binds = Vec::with_capacity(items.len());
        for (((item, key), buf), views) in items.iter().zip(&keys).zip(&self.object_uniforms).zip(&views) {
            let refs: Vec<(MapSlot, &wgpu::TextureView)> = views.iter().map(|(s, v)| (*s, v)).collect();
            let layout = self.forward.variant(&self.ctx.device, &self.shaders, *key)?.object_layout.clone();
            let mut desc = item.sampler;
            desc.mip_nearest |= settings.mip_filter == pbr_forward::MipFilter::Nearest;
            let sampler = self.forward.sampler(&self.ctx.device, SamplerKey { desc, anisotropy });
            object_binds.push(self.forward.object_bind_group(&self.ctx.device, *key, &layout, buf, &sampler, &refs));
        }

        // pbr_forward
        let start = Instant::now();
        let hdr_view = hdr.create_view(&Default::default());
        let msaa_view = hdr_msaa.as_ref().map(|t| t.create_view(&Default::default()));
        let depth_view = depth.create_view(&Default::default());
        let bg = Vec3::from(scene.desc.environment.background) * exposure;
        let clear = wgpu::Color { r: bg.x as f64, g: bg.y as f64, b: bg.z as f64, a: 0.0 };
        let mut encoder =
            self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("pbr_forward") });
        {
            let (view, resolve_target) = match &msaa_view {
                Some(m) => (m, Some(&hdr_view)),
                None => (&hdr_view, None),
            };
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("pbr_forward"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Clear(clear), store: wgpu::StoreOp::Store },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                    stencil_ops: None,
                }),
                timestamp_writes: timestamp_writes(&self.timestamps, 0, true, true),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &frame_bind, &[]);
            for ((item, key), bind) in items.iter().zip(&keys).zip(&object_binds) {
                let pipeline = &self.forward.variant(&self.ctx.device, &self.shaders, *key)?.pipeline;
                let mesh = &self.meshes[&item.mesh];
                pass.set_pipeline(pipeline);
                pass.set_bind_group(1, bind, &[]);
                pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..mesh.index_count, 0, 0..1);
            }
        }
        self.ctx.queue.submit([encoder.finish()]);
        let format = settings.hdr_format;
        let encode = |texels: &[[f32; 4]]| -> Vec<u8> {
            match format {
                pbr_forward::HdrFormat::Rgba16Float => {
                    let halves: Vec<half::f16> = texels.iter().flatten().map(|&v| half::f16::from_f32(v)).collect();
                    bytemuck::cast_slice(&halves).to_vec()
                }
                pbr_forward::HdrFormat::Rgba32Float => bytemuck::cast_slice(texels).to_vec(),
            }
        };
        let texel_bytes = match format {
            pbr_forward::HdrFormat::Rgba16Float => 8,
            pbr_forward::HdrFormat::Rgba32Float => 16,
        };
        let write = |origin: [u32; 2], size: [u32; 2], bytes: &[u8]| {
            self.ctx.queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &hdr,
                    mip_level: 0,
                    origin: wgpu::Origin3d { x: origin[0], y: origin[1], z: 0 },
                    aspect: wgpu::TextureAspect::All,
                },
                bytes,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(size[0] * texel_bytes),
                    rows_per_image: Some(size[1]),
                },
                wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
            );
        };
        if let Some(image) = self.replacement.take() {
            if (image.width, image.height) == (width, height) {
                write([0, 0], [width, height], &encode(&image.texels));
            } else {
                log::warn!(
                    "lighting replacement of {}×{} ignored for a {width}×{height} frame",
                    image.width,
                    image.height
                );
            }
        }
        for (p, texel) in std::mem::take(&mut self.injection) {
            if p[0] < width && p[1] < height {
                write(p, [1, 1], &encode(&[texel]));
            }
        }
        self.ctx.wait_idle();
        reports[0].cpu_ms = ms_since(start);

        // shafts: occlusion map, then the radial blur toward every emitter in view.
        let mut shafts_view = None;
        if run_shafts {
            let start = Instant::now();
            let s = &post.shafts;
            let size = s.resolution.size(width, height);
            let occ = self.target(key("shafts_occlusion", shafts::OCCLUSION_FORMAT, size, 1), attach | sampled);
            let occ_depth = self.target(key("shafts_depth", pbr_forward::DEPTH_FORMAT, size, 1), attach);
            let out = self.target(key("shafts", shafts::FORMAT, size, 1), attach | sampled);
            let occ_view = occ.create_view(&Default::default());
            let occ_depth_view = occ_depth.create_view(&Default::default());
            let out_view = out.create_view(&Default::default());
            let object_binds: Vec<wgpu::BindGroup> = self
                .object_uniforms
                .iter()
                .take(items.len())
                .map(|buf| {
                    self.ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some("shafts::object"),
                        layout: &self.shafts.object_layout,
                        entries: &[wgpu::BindGroupEntry { binding: 0, resource: buf.as_entire_binding() }],
                    })
                })
                .collect();
            self.ctx.queue.write_buffer(
                &self.shafts.uniforms,
                0,
                bytemuck::bytes_of(&shafts::uniforms(s, &shaft_lights)),
            );
            let radial_bind = self.ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("shafts::radial"),
                layout: &self.shafts.radial_layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: self.shafts.uniforms.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&occ_view) },
                    wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&self.shafts.sampler) },
                ],
            });
            let mut encoder =
                self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("shafts") });
            {
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("shafts::occlusion"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &occ_view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                        view: &occ_depth_view,
                        depth_ops: Some(wgpu::Operations {
                            load: wgpu::LoadOp::Clear(1.0),
                            store: wgpu::StoreOp::Discard,
                        }),
                        stencil_ops: None,
                    }),
                    timestamp_writes: timestamp_writes(&self.timestamps, 1, true, false),
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_pipeline(&self.shafts.occlusion);
                pass.set_bind_group(0, &frame_bind, &[]);
                for (item, bind) in items.iter().zip(&object_binds) {
                    let mesh = &self.meshes[&item.mesh];
                    pass.set_bind_group(1, bind, &[]);
                    pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                    pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                    pass.draw_indexed(0..mesh.index_count, 0, 0..1);
                }
            }
            fullscreen(
                &mut encoder,
                "shafts::radial",
                &self.shafts.radial,
                &radial_bind,
                &out_view,
                true,
                timestamp_writes(&self.timestamps, 1, false, true),
            );
            self.ctx.queue.submit([encoder.finish()]);
            self.ctx.wait_idle();
            reports[1].cpu_ms = ms_since(start);
            shafts_view = Some(out_view);
        }

        // bloom: bright pass, then the Gaussian ping-pong or the pyramid.
        let mut bloom_view = None;
        let mut bloom_scale = 1.0;
        if run_bloom {
            let start = Instant::now();
            let plan = bloom::plan(&post.bloom, "scene_hdr", width, height);
            let mut views: HashMap<String, wgpu::TextureView> = HashMap::new();
            views.insert("scene_hdr".into(), hdr_view.clone());
            for t in &plan.targets {
                let tex = self.target(key(&t.name, bloom::FORMAT, (t.width, t.height), 1), attach | sampled);
                views.insert(t.name.clone(), tex.create_view(&Default::default()));
            }
            while self.bloom_uniforms.len() < plan.steps.len() {
                self.bloom_uniforms.push(self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("bloom::step"),
                    size: std::mem::size_of::<bloom::gpu_data::BloomStepUniforms>() as u64,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }));
            }
            let mut encoder =
                self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("bloom") });
            let last = plan.steps.len() - 1;
            for (i, (step, buf)) in plan.steps.iter().zip(&self.bloom_uniforms).enumerate() {
                self.ctx.queue.write_buffer(buf, 0, bytemuck::bytes_of(&step.uniforms));
                let bind = self.ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("bloom::step"),
                    layout: self.bloom.layout(step.kind),
                    entries: &[
                        wgpu::BindGroupEntry { binding: 0, resource: buf.as_entire_binding() },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::TextureView(&views[&step.source]),
                        },
                        wgpu::BindGroupEntry {
                            binding: 2,
                            resource: wgpu::BindingResource::Sampler(&self.bloom.sampler),
                        },
                    ],
                });
                let clear = step.kind != StepKind::Upsample;
                let ts = timestamp_writes(&self.timestamps, 2, i == 0, i == last);
                fullscreen(&mut encoder, "bloom", self.bloom.pipeline(step.kind), &bind, &views[&step.dest], clear, ts);
            }
            self.ctx.queue.submit([encoder.finish()]);
            self.ctx.wait_idle();
            reports[2].cpu_ms = ms_since(start);
            bloom_scale = plan.output_scale;
            bloom_view = Some(views[&plan.output].clone());
        }

        // composite
        let mut display_hdr = "scene_hdr".to_string();
        let mut display_view = hdr_view.clone();
        if run_composite {
            let start = Instant::now();
            let out = self.target(key("post_hdr", composite::FORMAT, (width, height), 1), attach | sampled);
            let out_view = out.create_view(&Default::default());
            let variant_key = CompositeKey { bloom: bloom_view.is_some(), shafts: shafts_view.is_some() };
            let uniforms = composite::gpu_data::CompositeUniforms {
                bloom_intensity: post.bloom.intensity * bloom_scale,
                shafts_intensity: 1.0,
                _pad: [0.0; 2],
            };
            self.ctx.queue.write_buffer(&self.composite.uniforms, 0, bytemuck::bytes_of(&uniforms));
            let (ubuf, sampler) = (self.composite.uniforms.clone(), self.composite.sampler.clone());
            let mut entries = vec![
                wgpu::BindGroupEntry { binding: 0, resource: ubuf.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&hdr_view) },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&sampler) },
            ];
            if let Some(v) = &bloom_view {
                entries.push(wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(v) });
            }
            if let Some(v) = &shafts_view {
                entries.push(wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::TextureView(v) });
            }
            let variant = self.composite.variant(&self.ctx.device, &self.shaders, variant_key)?;
            let bind = self.ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("composite"),
                layout: &variant.layout,
                entries: &entries,
            });
            let mut encoder =
                self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("composite") });
            fullscreen(
                &mut encoder,
                "composite",
                &variant.pipeline,
                &bind,
                &out_view,
                true,
                timestamp_writes(&self.timestamps, 3, true, true),
            );
            self.ctx.queue.submit([encoder.finish()]);
            self.ctx.wait_idle();
            reports[3].cpu_ms = ms_since(start);
            display_hdr = "post_hdr".into();
            display_view = out_view;
        }

        // tonemap
        let start = Instant::now();
        let final_tex = self.target(key("final", tonemap::OUTPUT_FORMAT, (width, height), 1), attach | sampled);
        self.ctx.queue.write_buffer(
            &self.tonemap.uniforms,
            0,
            bytemuck::bytes_of(&tonemap::uniforms(&post.tonemap_settings())),
        );
        let tm_bind = self.ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tonemap"),
            layout: &self.tonemap.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: self.tonemap.uniforms.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&display_view) },
            ],
        });
        let final_view = final_tex.create_view(&Default::default());
        let mut encoder =
            self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("tonemap") });
        fullscreen(
            &mut encoder,
            "tonemap",
            &self.tonemap.pipeline,
            &tm_bind,
            &final_view,
            true,
            timestamp_writes(&self.timestamps, 4, true, true),
        );
        self.ctx.queue.submit([encoder.finish()]);
        self.ctx.wait_idle();
        reports[4].cpu_ms = ms_since(start);

        if let Some(gpu) = self.read_timestamps(PASSES.len() as u32) {
            for (r, ms) in reports.iter_mut().zip(gpu) {
                if r.enabled {
                    r.gpu_ms = Some(ms);
                }
            }
        }

        // Free what this frame did not use: a pass switched off gives its memory back.
        let used = std::mem::take(&mut self.frame_targets);
        self.targets.retain(|name, _| used.contains(name));
        let readable = |t: &wgpu::Texture| t.sample_count() == 1 && !t.format().is_depth_stencil_format();
        let targets: Vec<FrameTarget> = used
            .iter()
            .map(|name| {
                let texture = self.targets[name].1.clone();
                FrameTarget { name: name.clone(), readable: readable(&texture), texture }
            })
            .collect();
        let target_reports: Vec<TargetReport> = targets
            .iter()
            .map(|t| {
                let tex = &t.texture;
                TargetReport {
                    name: t.name.clone(),
                    format: format!("{:?}", tex.format()),
                    width: tex.width(),
                    height: tex.height(),
                    samples: tex.sample_count(),
                    bytes: tex.width() as u64
                        * tex.height() as u64
                        * tex.sample_count() as u64
                        * bytes_per_texel(tex.format()),
                    nonfinite_texels: None,
                }
            })
            .collect();
        let total_target_bytes = target_reports.iter().map(|t| t.bytes).sum();
        let report = FrameReport {
            adapter: self.ctx.adapter_description(),
            width,
            height,
            timing: if self.timestamps.is_some() { "gpu_timestamps".into() } else { "cpu_wall".into() },
            passes: reports,
            targets: target_reports,
            total_target_bytes,
            material_warnings: Vec::new(),
        };
        Ok(Frame { targets, report, exposure, display_hdr })
    }

    /// Per-pass GPU milliseconds of the last frame.
    fn read_timestamps(&self, passes: u32) -> Option<Vec<f64>> {
        let t = self.timestamps.as_ref()?;
        let count = (2 * passes).min(t.capacity);
        let mut encoder = self.ctx.device.create_command_encoder(&Default::default());
        encoder.resolve_query_set(&t.set, 0..count, &t.resolve, 0);
        encoder.copy_buffer_to_buffer(&t.resolve, 0, &t.readback, 0, 8 * count as u64);
        self.ctx.queue.submit([encoder.finish()]);
        let bytes = gpu_util::read_mapped(&self.ctx, &t.readback, 8 * count as u64).ok()?;
        let ticks: Vec<u64> = bytemuck::pod_collect_to_vec(&bytes);
        let period = self.ctx.queue.get_timestamp_period() as f64;
        let ms = ticks.chunks_exact(2).map(|p| p[1].saturating_sub(p[0]) as f64 * period / 1e6).collect();
        Some(ms)
    }
}

/// Timestamp writes for logical pass `pass`: the first sub-pass writes the beginning, the last the end.
fn timestamp_writes(
    t: &Option<Timestamps>,
    pass: u32,
    first: bool,
    last: bool,
) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
    let t = t.as_ref()?;
    (first || last).then(|| wgpu::RenderPassTimestampWrites {
        query_set: &t.set,
        beginning_of_pass_write_index: first.then_some(2 * pass),
        end_of_pass_write_index: last.then_some(2 * pass + 1),
    })
}

/// One full-screen triangle into `dest`, clearing it first or blending onto what it holds.
fn fullscreen(
    encoder: &mut wgpu::CommandEncoder,
    label: &str,
    pipeline: &wgpu::RenderPipeline,
    bind: &wgpu::BindGroup,
    dest: &wgpu::TextureView,
    clear: bool,
    timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
) {
    let load = if clear { wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT) } else { wgpu::LoadOp::Load };
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: dest,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load, store: wgpu::StoreOp::Store },
        })],
        depth_stencil_attachment: None,
        timestamp_writes: timestamps,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, bind, &[]);
    pass.draw(0..3, 0..1);
}

/// 2^EV.
pub fn exposure_multiplier(exposure_ev: f32) -> f32 {
    exposure_ev.exp2()
}

fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}
