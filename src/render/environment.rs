//! Environment lighting on the GPU: the split-sum DFG table every scene has, and for a scene
//! with `environment.map`, the map baked into cube maps once and cached until the map's texels,
//! `render.environment_size`, `render.environment_samples` or `render.irradiance` change.
//! Rotation, intensity and background are applied at lookup and cost no baking.
//!
//! Reads: the decoded map ([`crate::environment::EnvironmentMap`]). Writes, long-lived (not
//! frame targets): `environment_source` (the map as a cube with a box-filtered mip chain),
//! `environment_specular` (one GGX roughness per level, level 0 the map itself) and, with
//! `irradiance = "convolution"`, `environment_irradiance` (32 texels a face); and `dfg`
//! (Rgba16Float, A and B of the split sum and the diffuse Fresnel loss). The shaders and their
//! sources are in `shaders/environment.wgsl` (the bake, which imports only `ggx.wgsl`) and
//! `shaders/dfg.wgsl` (the table, which imports the BRDF): an edit of `brdf.wgsl` recomputes the
//! table but re-bakes no map. The bake and the table are keyed by the hash of their module in
//! the renderer's pipeline cache, so a reload that changes a module makes them again.
//!
//! What the lighting pass binds is [`LightingBindings`], group 2: the DFG table and its sampler
//! always; the specular cube with a map; the irradiance cube with convolution.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Instant;

use crate::assets::AssetPath;
use crate::environment::{EnvironmentError, EnvironmentMap, ShIrradiance};
use crate::render::context::GpuContext;
use crate::render::error::RenderError;
use crate::render::pipelines::{ModuleId, Owner, PipelineCache, PipelineError, PipelineId};
use crate::scene::Scene;
use crate::settings::{BrdfModel, IrradianceMethod, RenderSettings};
use crate::shaders::ShaderLibrary;

/// GGX samples per texel of the DFG table. Hammersley points; at 1024 the table's A + B at
/// roughness 1 and normal view is within 1e-3 of the f64 integral (tests/environment_light.rs).
pub const DFG_SAMPLES: u32 = 1024;
/// Face size of the convolved irradiance cube: irradiance has no detail finer than this.
pub const IRRADIANCE_SIZE: u32 = 32;
/// The smallest face of the specular chain; its last level has roughness 1.
pub const MIN_SPECULAR_FACE: u32 = 8;
/// Storage of every baked cube map and of the DFG table: filterable on every adapter.
pub const BAKE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// Levels of the specular chain of a `size` cube: halving down to [`MIN_SPECULAR_FACE`].
pub fn specular_levels(size: u32) -> u32 {
    let mut levels = 1;
    let mut s = size;
    while s / 2 >= MIN_SPECULAR_FACE {
        s /= 2;
        levels += 1;
    }
    levels
}

/// The perceptual roughness that level `level` of `levels` is prefiltered for; the lighting
/// pass reads lod = roughness·(levels − 1).
pub fn level_roughness(level: u32, levels: u32) -> f32 {
    if levels <= 1 { 0.0 } else { level as f32 / (levels - 1) as f32 }
}

/// Mip levels of a full chain of a `size` cube (source radiance).
fn full_levels(size: u32) -> u32 {
    32 - size.max(1).leading_zeros()
}

/// Keep in sync with `BakeParams` in shaders/environment.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BakeParams {
    pub face: u32,
    pub samples: u32,
    pub size: f32,
    pub roughness: f32,
    pub source_texel_solid_angle: f32,
    pub source_max_lod: f32,
    pub source_lod: f32,
    pub _pad: f32,
}

/// Keep in sync with `DfgParams` in shaders/dfg.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct DfgParams {
    pub size: f32,
    pub samples: u32,
    pub _pad: [f32; 2],
}

/// What the prefiltered cube maps depend on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PrefilterKey {
    /// The hash of the bake's module: a reload that changes it bakes again.
    pub bake_shader: u64,
    pub content_hash: u64,
    pub size: u32,
    pub samples: u32,
    pub irradiance: IrradianceMethod,
}

/// How the lighting pass lights with the environment: its pipeline is specialised on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum EnvironmentLighting {
    /// No map: the constant ambient only (group 2 holds the DFG table alone).
    #[default]
    None,
    /// A map, with irradiance from spherical harmonics in the frame uniforms.
    Sh,
    /// A map, with irradiance from the convolved cube.
    Convolution,
}

impl EnvironmentLighting {
    /// The shader defines of the lighting pass for this mode.
    pub fn defines(self) -> &'static [&'static str] {
        match self {
            EnvironmentLighting::None => &[],
            EnvironmentLighting::Sh => &["ENVIRONMENT"],
            EnvironmentLighting::Convolution => &["ENVIRONMENT", "IRRADIANCE_CUBE"],
        }
    }
}

/// The baked maps of one environment.
#[derive(Clone)]
pub struct Prefiltered {
    pub key: PrefilterKey,
    pub source_path: AssetPath,
    pub map_size: (u32, u32),
    pub source: wgpu::Texture,
    pub specular: wgpu::Texture,
    pub specular_view: wgpu::TextureView,
    pub irradiance: Option<(wgpu::Texture, wgpu::TextureView)>,
    pub sh: ShIrradiance,
    pub levels: u32,
    /// Wall time of the bake (decode excluded), ms.
    pub bake_ms: f64,
}

/// What this frame's environment is, as reported.
#[derive(Debug, Clone, serde::Serialize, PartialEq)]
pub struct EnvironmentReport {
    pub map: String,
    pub map_width: u32,
    pub map_height: u32,
    pub cube_size: u32,
    pub specular_levels: u32,
    pub samples: u32,
    pub irradiance: String,
    /// Wall time of the last bake, ms; `cached` when this frame reused it.
    pub bake_ms: f64,
    pub cached: bool,
    pub warnings: Vec<String>,
}

/// Group 2 of the lighting pass, and what the frame uniforms take from the environment.
#[derive(Clone)]
pub struct LightingBindings {
    pub lighting: EnvironmentLighting,
    /// Group 2 binds the shadow maps too (the SHADOWS variant).
    pub shadows: bool,
    pub bind: wgpu::BindGroup,
    pub layout: wgpu::BindGroupLayout,
    /// Levels of the specular chain (0 without a map).
    pub specular_levels: u32,
    /// E(n) coefficients, rgb per basis function (zero without a map), not yet scaled by the
    /// intensity.
    pub sh: [[f32; 4]; 9],
    pub report: Option<EnvironmentReport>,
}

/// The DFG table's size, model, and the hash of the module it was computed with.
type DfgKey = (u32, BrdfModel, u64);

#[derive(Clone)]
struct Dfg {
    key: DfgKey,
    view: wgpu::TextureView,
    texture: wgpu::Texture,
}

/// The bake's pipelines in the cache, one per entry point of environment.wgsl.
#[derive(Clone, Copy)]
struct BakePipelines<T> {
    equirect_to_cube: T,
    downsample: T,
    prefilter: T,
    irradiance: T,
}

impl BakePipelines<PipelineId> {
    /// The pipelines as the cache holds them now (after a reload, the rebuilt ones).
    fn current(&self, pipelines: &PipelineCache) -> Result<BakePipelines<wgpu::RenderPipeline>, PipelineError> {
        let BakePipelines { equirect_to_cube, downsample, prefilter, irradiance } = *self;
        Ok(BakePipelines {
            equirect_to_cube: pipelines.get(equirect_to_cube)?,
            downsample: pipelines.get(downsample)?,
            prefilter: pipelines.get(prefilter)?,
            irradiance: pipelines.get(irradiance)?,
        })
    }
}

/// Who the bake's and the table's pipelines answer to in reload reports.
pub const BAKE_OWNER: Owner = "environment";
pub const DFG_OWNER: Owner = "dfg";
pub const BAKE_SHADER: &str = "environment.wgsl";
pub const DFG_SHADER: &str = "dfg.wgsl";

/// Long-lived: the bake pipelines, the DFG table, decoded maps and the last bake.
pub struct EnvironmentGpu {
    bake_layout: wgpu::BindGroupLayout,
    bake_module: ModuleId,
    bake: BakePipelines<PipelineId>,
    dfg_layout: wgpu::BindGroupLayout,
    dfg_module: ModuleId,
    /// The DFG pipelines by BRDF model, built on first use.
    dfg_pipelines: HashMap<BrdfModel, PipelineId>,
    /// Bilinear and trilinear; u wraps (the equirect seam), v clamps (the poles).
    bake_sampler: wgpu::Sampler,
    /// Clamp to edge: the DFG table's end points; cube lookups are seamless whatever it says.
    cube_sampler: wgpu::Sampler,
    /// Group-2 layouts by lighting mode, and whether the shadow maps are bound too.
    layouts: HashMap<(EnvironmentLighting, bool), wgpu::BindGroupLayout>,
    dfg: Option<Dfg>,
    maps: HashMap<AssetPath, Result<Arc<EnvironmentMap>, EnvironmentError>>,
    prefiltered: Option<Prefiltered>,
    /// The bind group of the last frame and what it was made of.
    bind: Option<((Option<PrefilterKey>, DfgKey, EnvironmentLighting, Option<u64>), wgpu::BindGroup)>,
}

fn cube_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: wgpu::TextureViewDimension::Cube,
            multisampled: false,
        },
        count: None,
    }
}

/// What group 2 of the lighting pass binds of the shadows: the array, the comparison sampler and
/// the uniforms. `generation` changes when the array is made again.
#[derive(Clone)]
pub struct ShadowBinding {
    pub view: wgpu::TextureView,
    pub sampler: wgpu::Sampler,
    pub uniforms: wgpu::Buffer,
    pub generation: u64,
}

/// Group 2's bindings of the shadow maps (shadow_lookup.wgsl, under SHADOWS).
pub const SHADOW_MAPS_BINDING: u32 = 4;
pub const SHADOW_SAMPLER_BINDING: u32 = 5;
pub const SHADOW_UNIFORMS_BINDING: u32 = 6;
/// The same maps read as unfilterable floats, for PCSS's blocker search: GLSL has no texel fetch
/// from a depth texture, and every backend can load depth as a float.
pub const SHADOW_DEPTHS_BINDING: u32 = 7;

fn lighting_layout(device: &wgpu::Device, lighting: EnvironmentLighting, shadows: bool) -> wgpu::BindGroupLayout {
    use crate::render::gpu_util::{sampler_entry, texture_entry};
    let mut entries = vec![texture_entry(0, true), sampler_entry(1)];
    if lighting != EnvironmentLighting::None {
        entries.push(cube_entry(2));
    }
    if lighting == EnvironmentLighting::Convolution {
        entries.push(cube_entry(3));
    }
    if shadows {
        let fragment = wgpu::ShaderStages::FRAGMENT;
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: SHADOW_MAPS_BINDING,
            visibility: fragment,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Depth,
                view_dimension: wgpu::TextureViewDimension::D2Array,
                multisampled: false,
            },
            count: None,
        });
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: SHADOW_SAMPLER_BINDING,
            visibility: fragment,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
            count: None,
        });
        entries.push(crate::render::gpu_util::uniform_entry(SHADOW_UNIFORMS_BINDING, fragment));
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: SHADOW_DEPTHS_BINDING,
            visibility: fragment,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                view_dimension: wgpu::TextureViewDimension::D2Array,
                multisampled: false,
            },
            count: None,
        });
    }
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("environment::lighting"),
        entries: &entries,
    })
}

fn bake_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    layout: &wgpu::BindGroupLayout,
    entry: &str,
    constants: &[(&str, f64)],
) -> wgpu::RenderPipeline {
    crate::render::gpu_util::specialized_fullscreen_pipeline(
        device,
        &format!("environment::{entry}"),
        module,
        entry,
        &[layout],
        BAKE_FORMAT,
        None,
        constants,
    )
}

fn dfg_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    layout: &wgpu::BindGroupLayout,
    model: BrdfModel,
) -> wgpu::RenderPipeline {
    crate::render::gpu_util::specialized_fullscreen_pipeline(
        device,
        "dfg",
        module,
        "fs_dfg",
        &[layout],
        BAKE_FORMAT,
        None,
        &[("BRDF_MODEL", model.shader_id() as f64)],
    )
}

fn cube_texture(
    device: &wgpu::Device,
    label: &str,
    size: u32,
    levels: u32,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: size, height: size, depth_or_array_layers: 6 },
        mip_level_count: levels,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: BAKE_FORMAT,
        usage,
        view_formats: &[],
    })
}

fn cube_view(texture: &wgpu::Texture, base_mip: u32, mips: Option<u32>) -> wgpu::TextureView {
    texture.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::Cube),
        base_mip_level: base_mip,
        mip_level_count: mips,
        ..Default::default()
    })
}

fn face_view(texture: &wgpu::Texture, face: u32, mip: u32) -> wgpu::TextureView {
    texture.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::D2),
        base_mip_level: mip,
        mip_level_count: Some(1),
        base_array_layer: face,
        array_layer_count: Some(1),
        ..Default::default()
    })
}

impl EnvironmentGpu {
    pub fn new(
        device: &wgpu::Device,
        shaders: &ShaderLibrary,
        pipelines: &PipelineCache,
    ) -> Result<Self, PipelineError> {
        let bake_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("environment::bake"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: true,
                        min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<BakeParams>() as u64),
                    },
                    count: None,
                },
                crate::render::gpu_util::sampler_entry(1),
                crate::render::gpu_util::texture_entry(2, true),
                cube_entry(3),
            ],
        });
        let bake_module = pipelines.library(device, shaders, BAKE_OWNER, BAKE_SHADER, &[])?;
        let bake = Self::bake_pipelines(device, pipelines, bake_module, &bake_layout)?;
        let dfg_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("dfg"),
            entries: &[crate::render::gpu_util::uniform_entry(0, wgpu::ShaderStages::FRAGMENT)],
        });
        let dfg_module = pipelines.library(device, shaders, DFG_OWNER, DFG_SHADER, &[])?;
        let sampler = |label, u| {
            device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some(label),
                address_mode_u: u,
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                mipmap_filter: wgpu::MipmapFilterMode::Linear,
                ..Default::default()
            })
        };
        let layouts = [EnvironmentLighting::None, EnvironmentLighting::Sh, EnvironmentLighting::Convolution]
            .into_iter()
            .flat_map(|l| [false, true].map(|shadows| ((l, shadows), lighting_layout(device, l, shadows))))
            .collect();
        Ok(EnvironmentGpu {
            bake_layout,
            bake_module,
            bake,
            dfg_layout,
            dfg_module,
            dfg_pipelines: HashMap::new(),
            bake_sampler: sampler("environment::bake", wgpu::AddressMode::Repeat),
            cube_sampler: sampler("environment::cube", wgpu::AddressMode::ClampToEdge),
            layouts,
            dfg: None,
            maps: HashMap::new(),
            prefiltered: None,
            bind: None,
        })
    }

    fn bake_pipelines(
        device: &wgpu::Device,
        pipelines: &PipelineCache,
        module: ModuleId,
        layout: &wgpu::BindGroupLayout,
    ) -> Result<BakePipelines<PipelineId>, PipelineError> {
        let make = |entry: &'static str| {
            let layout = layout.clone();
            pipelines
                .render(device, module, entry, move |device, module| bake_pipeline(device, module, &layout, entry, &[]))
        };
        Ok(BakePipelines {
            equirect_to_cube: make("fs_equirect_to_cube")?,
            downsample: make("fs_downsample")?,
            prefilter: make("fs_prefilter")?,
            irradiance: make("fs_irradiance")?,
        })
    }

    /// The group-2 layout of the lighting pass for `lighting`, with or without shadow maps.
    pub fn layout(&self, lighting: EnvironmentLighting, shadows: bool) -> &wgpu::BindGroupLayout {
        &self.layouts[&(lighting, shadows)]
    }

    /// Forgets a decoded map read from `path` (it changed on disk); the next frame re-bakes it.
    pub fn invalidate_file(&mut self, path: &std::path::Path) {
        self.maps.retain(|a, _| a.disk_path().is_none_or(|p| !crate::render::textures::same_file(&p, path)));
    }

    /// The decoded map at `path`, read on first use (and its error, until the file changes).
    pub fn map(&mut self, path: &AssetPath) -> Result<Arc<EnvironmentMap>, EnvironmentError> {
        self.maps.entry(path.clone()).or_insert_with(|| EnvironmentMap::load(path).map(Arc::new)).clone()
    }

    /// Everything the lighting pass binds this frame, baking what the scene needs first. A map
    /// that fails to load fails the frame (allocating no target), like a material map.
    pub fn prepare(
        &mut self,
        ctx: &GpuContext,
        pipelines: &PipelineCache,
        scene: &Scene,
        shadows: Option<&ShadowBinding>,
    ) -> Result<LightingBindings, RenderError> {
        let render = &scene.desc.render;
        self.ensure_dfg(ctx, pipelines, render)?;
        // Only the scene's own map stays decoded: a session that tries many maps keeps one.
        self.maps.retain(|path, _| scene.environment_map.as_ref() == Some(path));
        let map = match &scene.environment_map {
            Some(path) => Some(self.map(path).map_err(RenderError::Environment)?),
            None => None,
        };
        let mut cached = true;
        let lighting = match &map {
            None => {
                // A scene without a map holds no baked cubes.
                self.prefiltered = None;
                EnvironmentLighting::None
            }
            Some(map) => {
                let key = PrefilterKey {
                    bake_shader: pipelines.module_hash(self.bake_module),
                    content_hash: map.content_hash,
                    size: render.environment_size,
                    samples: render.environment_samples,
                    irradiance: render.irradiance,
                };
                if self.prefiltered.as_ref().is_none_or(|p| p.key != key) {
                    self.prefiltered = Some(self.bake(ctx, pipelines, map, key)?);
                    cached = false;
                }
                match render.irradiance {
                    IrradianceMethod::Sh => EnvironmentLighting::Sh,
                    IrradianceMethod::Convolution => EnvironmentLighting::Convolution,
                }
            }
        };
        let dfg = self.dfg.as_ref().expect("ensured above");
        let prefiltered = self.prefiltered.as_ref().filter(|_| lighting != EnvironmentLighting::None);
        let bind_key = (prefiltered.map(|p| p.key), dfg.key, lighting, shadows.map(|s| s.generation));
        if self.bind.as_ref().is_none_or(|(k, _)| *k != bind_key) {
            let mut entries = vec![
                wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&dfg.view) },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&self.cube_sampler) },
            ];
            if let Some(p) = prefiltered {
                entries.push(wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(&p.specular_view),
                });
                if lighting == EnvironmentLighting::Convolution
                    && let Some((_, view)) = &p.irradiance
                {
                    entries
                        .push(wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(view) });
                }
            }
            if let Some(s) = shadows {
                entries.push(wgpu::BindGroupEntry {
                    binding: SHADOW_MAPS_BINDING,
                    resource: wgpu::BindingResource::TextureView(&s.view),
                });
                entries.push(wgpu::BindGroupEntry {
                    binding: SHADOW_SAMPLER_BINDING,
                    resource: wgpu::BindingResource::Sampler(&s.sampler),
                });
                entries.push(wgpu::BindGroupEntry {
                    binding: SHADOW_UNIFORMS_BINDING,
                    resource: s.uniforms.as_entire_binding(),
                });
                entries.push(wgpu::BindGroupEntry {
                    binding: SHADOW_DEPTHS_BINDING,
                    resource: wgpu::BindingResource::TextureView(&s.view),
                });
            }
            let bind = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("environment::lighting"),
                layout: &self.layouts[&(lighting, shadows.is_some())],
                entries: &entries,
            });
            self.bind = Some((bind_key, bind));
        }
        let bind = self.bind.as_ref().expect("made above").1.clone();
        let (specular_levels, sh, report) = match (prefiltered, &map) {
            (Some(p), Some(map)) => {
                let sh = std::array::from_fn(|i| {
                    let c = p.sh.coefficients[i];
                    [c.x as f32, c.y as f32, c.z as f32, 0.0]
                });
                let report = EnvironmentReport {
                    map: map.source.display_path().display().to_string(),
                    map_width: p.map_size.0,
                    map_height: p.map_size.1,
                    cube_size: p.key.size,
                    specular_levels: p.levels,
                    samples: p.key.samples,
                    irradiance: p.key.irradiance.name().to_string(),
                    bake_ms: p.bake_ms,
                    cached,
                    warnings: map.warnings.iter().map(|w| w.to_string()).collect(),
                };
                (p.levels, sh, Some(report))
            }
            _ => (0, [[0.0; 4]; 9], None),
        };
        let layout = self.layouts[&(lighting, shadows.is_some())].clone();
        Ok(LightingBindings { lighting, shadows: shadows.is_some(), bind, layout, specular_levels, sh, report })
    }

    /// The baked textures of the current environment, for the inspector: (name, texture).
    pub fn baked_textures(&self) -> Vec<(&'static str, wgpu::Texture)> {
        let mut out = Vec::new();
        if let Some(d) = &self.dfg {
            out.push(("dfg", d.texture.clone()));
        }
        if let Some(p) = &self.prefiltered {
            out.push(("environment_source", p.source.clone()));
            out.push(("environment_specular", p.specular.clone()));
            if let Some((t, _)) = &p.irradiance {
                out.push(("environment_irradiance", t.clone()));
            }
        }
        out
    }

    fn ensure_dfg(
        &mut self,
        ctx: &GpuContext,
        pipelines: &PipelineCache,
        render: &RenderSettings,
    ) -> Result<(), RenderError> {
        // A reload that changes the table's module changes its hash: the table is computed again.
        let key = (render.dfg_size, render.brdf, pipelines.module_hash(self.dfg_module));
        if self.dfg.as_ref().is_some_and(|d| d.key == key) {
            return Ok(());
        }
        let device = &ctx.device;
        let model = render.brdf;
        let id = match self.dfg_pipelines.get(&model) {
            Some(id) => *id,
            None => {
                let layout = self.dfg_layout.clone();
                let id = pipelines.render(device, self.dfg_module, model, move |device, module| {
                    dfg_pipeline(device, module, &layout, model)
                })?;
                self.dfg_pipelines.insert(model, id);
                id
            }
        };
        let pipeline = pipelines.get(id)?;
        let size = render.dfg_size;
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("dfg"),
            size: wgpu::Extent3d { width: size, height: size, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: BAKE_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        let params = DfgParams { size: size as f32, samples: DFG_SAMPLES, _pad: [0.0; 2] };
        let buffer = wgpu::util::DeviceExt::create_buffer_init(
            device,
            &wgpu::util::BufferInitDescriptor {
                label: Some("dfg"),
                contents: bytemuck::bytes_of(&params),
                usage: wgpu::BufferUsages::UNIFORM,
            },
        );
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("dfg"),
            layout: &self.dfg_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }],
        });
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("dfg") });
        crate::render::gpu_util::fullscreen(&mut encoder, "dfg", &pipeline, &bind, &view, true, None);
        ctx.queue.submit([encoder.finish()]);
        ctx.wait_idle();
        self.dfg = Some(Dfg { key, view, texture });
        self.bind = None;
        Ok(())
    }

    fn bake(
        &self,
        ctx: &GpuContext,
        pipelines: &PipelineCache,
        map: &EnvironmentMap,
        key: PrefilterKey,
    ) -> Result<Prefiltered, PipelineError> {
        let start = Instant::now();
        let pipeline = self.bake.current(pipelines)?;
        let device = &ctx.device;
        let size = key.size;
        let image = &map.image;
        // The map, as Rgba32Float (sampled with filtering where the adapter can, else it is
        // converted to f16 first, which keeps values up to 65504).
        let equirect = upload_equirect(ctx, image);
        let source_levels = full_levels(size);
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC;
        let source = cube_texture(device, "environment_source", size, source_levels, usage);
        let levels = specular_levels(size);
        let specular = cube_texture(device, "environment_specular", size, levels, usage);
        let irradiance = (key.irradiance == IrradianceMethod::Convolution)
            .then(|| cube_texture(device, "environment_irradiance", IRRADIANCE_SIZE, 1, usage));
        let params = bake_params(key, image.width, source_levels, levels, irradiance.is_some());
        let dummy = Dummies::new(device);
        let mut bake = Bake::new(ctx, self, &params);
        let mut slot = 0;
        // 1. The map onto the first level of a scratch chain, once (the costly draw: up to 8×8
        //    sub-samples a texel), then copied by a draw, a bilinear tap at texel centres, into
        //    level 0 of `source` and of the specular chain (roughness 0 stays sharp). The chain
        //    is built in scratch cubes, one per level, each sampled to make the next, and each
        //    level is copied into `source`, which is sampled only once it is whole. Both for GL:
        //    wgpu's GL backend fails a copy between cube faces (GL_INVALID_OPERATION: the mirror
        //    rendered black), and it gives a texture the level range of the view it is sampled
        //    through, so a texture sampled at one level can no more be drawn into at another (the
        //    framebuffer is incomplete and the draw is lost).
        let onto_cube = bake.bind(&equirect, &dummy.cube);
        let mut scratch = cube_texture(device, "environment_chain", size, 1, usage);
        for face in 0..6 {
            bake.draw(&pipeline.equirect_to_cube, &onto_cube, slot, &face_view(&scratch, face, 0));
            slot += 1;
        }
        // Step 1's parameters (face, lod 0) are a copy's at level 0.
        let copy = bake.bind(&dummy.equirect, &cube_view(&scratch, 0, Some(1)));
        for face in 0..6 {
            bake.draw(&pipeline.downsample, &copy, face as usize, &face_view(&source, face, 0));
            bake.draw(&pipeline.downsample, &copy, face as usize, &face_view(&specular, face, 0));
        }
        // 2. Its mip chain, each level from the one above: a bilinear tap of the scratch level
        //    above into the next scratch level, then the same tap at texel centres (a copy)
        //    into `source`.
        for level in 1..source_levels {
            let above = cube_view(&scratch, 0, Some(1));
            let this = cube_texture(device, "environment_chain", (size >> level).max(1), 1, usage);
            let down = bake.bind(&dummy.equirect, &above);
            let level_slot = slot;
            for face in 0..6 {
                bake.draw(&pipeline.downsample, &down, slot, &face_view(&this, face, 0));
                slot += 1;
            }
            let copy = bake.bind(&dummy.equirect, &cube_view(&this, 0, Some(1)));
            for face in 0..6 {
                bake.draw(&pipeline.downsample, &copy, level_slot + face as usize, &face_view(&source, face, level));
            }
            scratch = this;
        }
        // 3. The specular chain's other levels, prefiltered from the whole source chain.
        let all = cube_view(&source, 0, None);
        let bind = bake.bind(&dummy.equirect, &all);
        for level in 1..levels {
            for face in 0..6 {
                bake.draw(&pipeline.prefilter, &bind, slot, &face_view(&specular, face, level));
                slot += 1;
            }
        }
        if let Some(irr) = &irradiance {
            for face in 0..6 {
                bake.draw(&pipeline.irradiance, &bind, slot, &face_view(irr, face, 0));
                slot += 1;
            }
        }
        bake.finish();
        let sh = ShIrradiance::project(image);
        let specular_view = cube_view(&specular, 0, None);
        let irradiance = irradiance.map(|t| {
            let v = cube_view(&t, 0, None);
            (t, v)
        });
        Ok(Prefiltered {
            key,
            source_path: map.source.clone(),
            map_size: (image.width, image.height),
            source,
            specular,
            specular_view,
            irradiance,
            sh,
            levels,
            bake_ms: start.elapsed().as_secs_f64() * 1e3,
        })
    }
}

/// Every bake draw's parameters, in draw order: the map onto the cube, the source's mip chain,
/// the prefiltered specular levels, then the irradiance cube when it is convolved.
fn bake_params(
    key: PrefilterKey,
    map_width: u32,
    source_levels: u32,
    levels: u32,
    irradiance: bool,
) -> Vec<BakeParams> {
    let size = key.size;
    let texel_solid_angle = 4.0 * std::f32::consts::PI / (6.0 * (size * size) as f32);
    let base = BakeParams {
        face: 0,
        samples: 1,
        size: size as f32,
        roughness: 0.0,
        source_texel_solid_angle: texel_solid_angle,
        source_max_lod: (source_levels - 1) as f32,
        source_lod: 0.0,
        _pad: 0.0,
    };
    // Every draw's parameters, in draw order.
    let mut params = Vec::new();
    let subsamples = map_width.div_ceil(4 * size).clamp(1, 8);
    for face in 0..6 {
        params.push(BakeParams { face, samples: subsamples, ..base });
    }
    for level in 1..source_levels {
        for face in 0..6 {
            // Each level samples a scratch cube of one level: its lod 0.
            params.push(BakeParams { face, size: (size >> level).max(1) as f32, source_lod: 0.0, ..base });
        }
    }
    for level in 1..levels {
        for face in 0..6 {
            params.push(BakeParams {
                face,
                samples: key.samples,
                size: (size >> level).max(1) as f32,
                roughness: level_roughness(level, levels),
                ..base
            });
        }
    }
    if irradiance {
        for face in 0..6 {
            params.push(BakeParams { face, samples: key.samples, size: IRRADIANCE_SIZE as f32, ..base });
        }
    }
    params
}

/// 1×1 stand-ins for the bake inputs a draw does not read.
struct Dummies {
    equirect: wgpu::TextureView,
    cube: wgpu::TextureView,
}

impl Dummies {
    fn new(device: &wgpu::Device) -> Self {
        let flat = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("environment::unused"),
            size: wgpu::Extent3d { width: 1, height: 1, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: BAKE_FORMAT,
            usage: wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let cube = cube_texture(device, "environment::unused_cube", 1, 1, wgpu::TextureUsages::TEXTURE_BINDING);
        Dummies { equirect: flat.create_view(&Default::default()), cube: cube_view(&cube, 0, None) }
    }
}

/// The map as an Rgba16Float texture (filterable everywhere; radiance above 65504 is clamped
/// to it, which no real HDRI reaches).
fn upload_equirect(ctx: &GpuContext, image: &crate::image_f32::ImageF32) -> wgpu::TextureView {
    let halves: Vec<half::f16> =
        image.texels.iter().flat_map(|t| t.map(|c| half::f16::from_f32(c.min(crate::settings::F16_MAX)))).collect();
    let texture = wgpu::util::DeviceExt::create_texture_with_data(
        &ctx.device,
        &ctx.queue,
        &wgpu::TextureDescriptor {
            label: Some("environment::equirect"),
            size: wgpu::Extent3d { width: image.width, height: image.height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba16Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        bytemuck::cast_slice(&halves),
    );
    texture.create_view(&Default::default())
}

/// One bake: every draw's parameters in one buffer (dynamic offsets), recorded into one
/// encoder and submitted once.
struct Bake<'a> {
    ctx: &'a GpuContext,
    env: &'a EnvironmentGpu,
    params: wgpu::Buffer,
    stride: u64,
    encoder: wgpu::CommandEncoder,
}

impl<'a> Bake<'a> {
    fn new(ctx: &'a GpuContext, env: &'a EnvironmentGpu, params: &[BakeParams]) -> Self {
        let align = ctx.device.limits().min_uniform_buffer_offset_alignment as u64;
        let stride = (std::mem::size_of::<BakeParams>() as u64).div_ceil(align) * align;
        let mut bytes = vec![0u8; (stride * params.len().max(1) as u64) as usize];
        for (i, p) in params.iter().enumerate() {
            let at = i * stride as usize;
            bytes[at..at + std::mem::size_of::<BakeParams>()].copy_from_slice(bytemuck::bytes_of(p));
        }
        let buffer = wgpu::util::DeviceExt::create_buffer_init(
            &ctx.device,
            &wgpu::util::BufferInitDescriptor {
                label: Some("environment::bake_params"),
                contents: &bytes,
                usage: wgpu::BufferUsages::UNIFORM,
            },
        );
        let encoder =
            ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("environment::bake") });
        Bake { ctx, env, params: buffer, stride, encoder }
    }

    fn bind(&self, equirect: &wgpu::TextureView, source: &wgpu::TextureView) -> wgpu::BindGroup {
        let sampler = &self.env.bake_sampler;
        self.ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("environment::bake"),
            layout: &self.env.bake_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &self.params,
                        offset: 0,
                        size: wgpu::BufferSize::new(std::mem::size_of::<BakeParams>() as u64),
                    }),
                },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(sampler) },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(equirect) },
                wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(source) },
            ],
        })
    }

    fn draw(&mut self, pipeline: &wgpu::RenderPipeline, bind: &wgpu::BindGroup, slot: usize, dest: &wgpu::TextureView) {
        let mut pass = self.encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("environment::bake"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: dest,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, bind, &[(slot as u64 * self.stride) as u32]);
        pass.draw(0..3, 0..1);
    }

    fn finish(self) {
        self.ctx.queue.submit([self.encoder.finish()]);
        self.ctx.wait_idle();
    }
}
