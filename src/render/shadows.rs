//! Shadow maps: one depth layer per shadowing spot light and sun, six per point light (and per
//! spot light too wide for one map), all in one `texture_depth_2d_array` that the lighting pass
//! reads in group 2 with a comparison sampler (docs/lights_and_shadows.md, docs/bindings.md).
//!
//! Reads: the scene's lights with `shadows = true`, `[render.shadows]`, and the frame's draw
//! items that cast (opaque and masked ones; blended ones as if masked at alpha 0.5; not a light's
//! own emitter). Writes: the layers, through `shaders/shadows.wgsl`, each holding the linear
//! depth from its light over the layer's range.
//!
//! The maps live like the environment's bake, not as frame targets: each light's layers are
//! rendered again only when what they depend on changes (the light, the shadow settings, a
//! caster's mesh, transform or alpha), so orbiting the camera renders none, and `report.json`
//! says `rendered` or `reused` per light. A scene without a shadowing light plans, allocates,
//! records and binds nothing of this. The plan ([`ShadowPlan`]) and each layer's projection
//! ([`layer_views`]) are pure, and tested without a GPU.

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::time::Instant;

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::material::{AlphaMode, MapSlot};
use crate::render::context::GpuContext;
use crate::render::environment::ShadowBinding;
use crate::render::pipelines::{ModuleId, PipelineCache, PipelineError, PipelineId};
use crate::render::scene_gpu::{DrawItem, Geometry};
pub use crate::render::shadow_plan::*;
use crate::scene::{LightDesc, Scene};
use crate::settings::ShadowSettings;
use crate::shaders::ShaderLibrary;

/// Whom the shadow pipelines answer to in reload reports.
pub const SHADOW_OWNER: &str = "shadows";
/// Group 2's shadow uniforms (`ShadowUniforms` in shadow_lookup.wgsl).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct ShadowUniforms {
    pub layers: [ShadowLayer; MAX_SHADOW_LAYERS],
    pub map_size: f32,
    pub depth_bias: f32,
    pub normal_bias: f32,
    pub pcf_radius: f32,
    pub filter_kind: u32,
    pub pcf_taps: u32,
    pub blocker_taps: u32,
    pub _pad: u32,
}

/// What one layer is rendered with (`LayerUniforms` in shadows.wgsl), at a 256-byte stride.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct LayerUniforms {
    pub clip_from_world: [[f32; 4]; 4],
    pub origin: [f32; 4],
    pub axis: [f32; 4],
}

/// The stride of the per-layer uniforms: wgpu's minimum uniform offset alignment.
const LAYER_STRIDE: u64 = 256;

/// What a shadow pipeline is specialised on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum CasterKind {
    /// Opaque: depth only.
    Opaque,
    /// Masked (or blended, cast as masked at 0.5), with or without a base-colour map.
    AlphaTested { map: bool, blended: bool },
}

impl CasterKind {
    fn of(item: &DrawItem) -> CasterKind {
        let map = item.maps.iter().any(|(s, _)| *s == MapSlot::Albedo);
        match item.alpha {
            AlphaMode::Opaque => CasterKind::Opaque,
            AlphaMode::Mask => CasterKind::AlphaTested { map, blended: false },
            AlphaMode::Blend => CasterKind::AlphaTested { map, blended: true },
        }
    }

    fn defines(self) -> Vec<&'static str> {
        match self {
            CasterKind::Opaque => vec![],
            CasterKind::AlphaTested { map: false, .. } => vec!["ALPHA_TESTED"],
            CasterKind::AlphaTested { map: true, .. } => vec!["ALPHA_TESTED", MapSlot::Albedo.define()],
        }
    }
}

/// The blended casters' cutoff (docs/lights_and_shadows.md, "What casts").
pub const BLEND_CASTER_CUTOFF: f32 = 0.5;

/// One light's maps in `report.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ShadowMapReport {
    /// Its index in `[[lights]]`.
    pub light: usize,
    pub kind: String,
    pub layers: u32,
    /// `rendered` this frame, or `reused` from an earlier one.
    pub state: String,
    /// A texel's world size in metres: at 1 m from the light for a perspective layer (it grows
    /// with the distance), everywhere for the sun's orthographic one.
    pub texel_m: f32,
    /// The depth range in metres that the layers' [0, 1] stands for (`--buffers` writes depth
    /// over it: times this is metres from the light, or along the sun's direction).
    pub depth_range_m: f32,
}

/// The shadow maps of a frame, in `report.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ShadowReport {
    pub map_size: u32,
    pub filter: String,
    pub layers: u32,
    pub bytes: u64,
    /// Wall time of the maps rendered this frame (0 when every map was reused), ms.
    pub render_ms: f64,
    pub maps: Vec<ShadowMapReport>,
}

struct ShadowArray {
    layers: u32,
    map_size: u32,
    texture: wgpu::Texture,
    binding: ShadowBinding,
    layer_views: Vec<wgpu::TextureView>,
    /// What the layers from each first layer on were last rendered from. Keyed by the layers,
    /// not the light: another light given the same layers overwrites the entry, so a light that
    /// gets them back renders again.
    rendered: HashMap<u32, u64>,
}

/// Long-lived: the shadow array while a scene needs one, its pipelines and uniforms.
pub struct ShadowGpu {
    module: HashMap<CasterKind, ModuleId>,
    layer_layout: wgpu::BindGroupLayout,
    opaque_layout: wgpu::BindGroupLayout,
    mapped_layout: wgpu::BindGroupLayout,
    layer_buffer: wgpu::Buffer,
    layer_bind: wgpu::BindGroup,
    sampler: wgpu::Sampler,
    /// How an alpha-tested caster's base-colour map is read: trilinear, repeating.
    map_sampler: wgpu::Sampler,
    array: Option<ShadowArray>,
    generation: u64,
    /// `ShadowPlan::gl_layers` on this device.
    gl_layers: bool,
}

fn shadow_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    layouts: [&wgpu::BindGroupLayout; 2],
    blended: bool,
) -> wgpu::RenderPipeline {
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("shadows"),
        bind_group_layouts: &[Some(layouts[0]), Some(layouts[1])],
        immediate_size: 0,
    });
    let constants: Vec<(&str, f64)> = if blended { vec![("FIXED_CUTOFF", BLEND_CASTER_CUTOFF as f64)] } else { vec![] };
    let attributes = wgpu::vertex_attr_array![0 => Float32x3, 3 => Float32x2, 4 => Float32x4];
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("shadows"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs_shadow"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<crate::mesh::Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &attributes,
            })],
        },
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some("fs_shadow"),
            compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
            targets: &[],
        }),
        // Both faces cast: a one-sided floor still blocks the light from below.
        primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: SHADOW_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        multiview_mask: None,
        cache: None,
    })
}

/// The kinds of caster, each a module of shadows.wgsl and a pipeline.
const CASTER_KINDS: [CasterKind; 5] = [
    CasterKind::Opaque,
    CasterKind::AlphaTested { map: false, blended: false },
    CasterKind::AlphaTested { map: true, blended: false },
    CasterKind::AlphaTested { map: false, blended: true },
    CasterKind::AlphaTested { map: true, blended: true },
];

impl ShadowGpu {
    pub fn new(ctx: &GpuContext, shaders: &ShaderLibrary, pipelines: &PipelineCache) -> Result<Self, PipelineError> {
        let device = &ctx.device;
        use crate::render::gpu_util::{sampler_entry, texture_entry};
        let layer_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadows::layer"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<LayerUniforms>() as u64),
                },
                count: None,
            }],
        });
        let object = crate::render::gpu_util::uniform_entry(0, wgpu::ShaderStages::VERTEX_FRAGMENT);
        let opaque_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadows::object"),
            entries: &[object],
        });
        let mapped_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadows::object_mapped"),
            entries: &[object, sampler_entry(1), texture_entry(2, true)],
        });
        let layer_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("shadows::layers"),
            size: LAYER_STRIDE * MAX_SHADOW_LAYERS as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let layer_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadows::layer"),
            layout: &layer_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &layer_buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<LayerUniforms>() as u64),
                }),
            }],
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadows::compare"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let map_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadows::map"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        let mut module = HashMap::new();
        for kind in CASTER_KINDS {
            module.insert(kind, pipelines.library(device, shaders, SHADOW_OWNER, "shadows.wgsl", &kind.defines())?);
        }
        Ok(ShadowGpu {
            module,
            layer_layout,
            opaque_layout,
            mapped_layout,
            layer_buffer,
            layer_bind,
            sampler,
            map_sampler,
            array: None,
            generation: 0,
            // See `ShadowPlan::gl_layers`.
            gl_layers: ctx.adapter.get_info().backend == wgpu::Backend::Gl,
        })
    }

    /// The scene's shadow plan, checked against the device and the memory budget beside the
    /// frame's targets before anything is made.
    pub fn plan(
        &self,
        scene: &Scene,
        frame: &crate::render::plan::FramePlan,
        limits: &crate::render::plan::FrameLimits,
        device: &wgpu::Limits,
    ) -> Result<Option<ShadowPlan>, ShadowError> {
        let mut plan = ShadowPlan::of_scene(scene)?;
        if let Some(p) = &mut plan {
            p.gl_layers = self.gl_layers;
            p.check(
                frame.total_bytes(),
                limits.memory_budget,
                device.max_texture_dimension_2d,
                device.max_texture_array_layers,
            )?;
        }
        Ok(plan)
    }

    fn pipeline(
        &self,
        device: &wgpu::Device,
        pipelines: &PipelineCache,
        kind: CasterKind,
    ) -> Result<PipelineId, PipelineError> {
        let object = match kind {
            CasterKind::AlphaTested { map: true, .. } => self.mapped_layout.clone(),
            _ => self.opaque_layout.clone(),
        };
        let layer = self.layer_layout.clone();
        let blended = matches!(kind, CasterKind::AlphaTested { blended: true, .. });
        pipelines.render(device, self.module[&kind], kind, move |device, module| {
            shadow_pipeline(device, module, [&layer, &object], blended)
        })
    }

    /// The array `plan` needs, made (or kept) before the frame's other resources, so that
    /// group 2 can bind it; `None` frees it, and a scene without shadows binds nothing.
    pub fn prepare(&mut self, ctx: &GpuContext, plan: Option<&ShadowPlan>) -> Option<ShadowBinding> {
        let Some(plan) = plan else {
            self.array = None;
            return None;
        };
        let (layers, map_size) = (plan.allocated_layers(), plan.map_size);
        if self.array.as_ref().is_none_or(|a| (a.layers, a.map_size) != (layers, map_size)) {
            self.array = None;
            self.generation += 1;
            let device = &ctx.device;
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("shadow_maps"),
                size: wgpu::Extent3d { width: map_size, height: map_size, depth_or_array_layers: layers },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: SHADOW_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            });
            let view = texture.create_view(&wgpu::TextureViewDescriptor {
                label: Some("shadow_maps"),
                dimension: Some(wgpu::TextureViewDimension::D2Array),
                ..Default::default()
            });
            let layer_views = (0..layers)
                .map(|layer| {
                    texture.create_view(&wgpu::TextureViewDescriptor {
                        label: Some("shadow_maps::layer"),
                        dimension: Some(wgpu::TextureViewDimension::D2),
                        base_array_layer: layer,
                        array_layer_count: Some(1),
                        ..Default::default()
                    })
                })
                .collect();
            let uniforms = crate::render::gpu_util::uniform_buffer(
                device,
                "shadows::uniforms",
                std::mem::size_of::<ShadowUniforms>(),
            );
            let binding = ShadowBinding { view, sampler: self.sampler.clone(), uniforms, generation: self.generation };
            self.array =
                Some(ShadowArray { layers, map_size, texture, binding, layer_views, rendered: HashMap::new() });
        }
        self.array.as_ref().map(|a| a.binding.clone())
    }

    /// Renders the layers of every light whose maps are out of date, and writes the uniforms the
    /// lighting pass reads. Returns the report, `None` without shadows.
    pub fn render(
        &mut self,
        ctx: &GpuContext,
        pipelines: &PipelineCache,
        scene: &Scene,
        plan: Option<&ShadowPlan>,
        geometry: &Geometry,
    ) -> Result<Option<ShadowReport>, PipelineError> {
        let Some(plan) = plan else { return Ok(None) };
        let settings = scene.desc.render.shadows;
        let casters: Vec<&DrawItem> = geometry.items.iter().filter(|i| i.casts_shadows).collect();
        let bounds = caster_bounds(&casters);
        let mut uniforms = ShadowUniforms::zeroed();
        let mut dirty = Vec::new();
        let mut maps = Vec::new();
        let caster_hash = caster_hash(&casters);
        for shadowed in &plan.lights {
            let light = &scene.desc.lights[shadowed.light];
            let views = layer_views(light, plan.map_size, bounds);
            for (k, v) in views.iter().enumerate() {
                uniforms.layers[shadowed.first_layer as usize + k] = *v;
            }
            let key = light_key(light, &views, caster_hash, &settings);
            let array = self.array.as_mut().expect("prepared with the plan");
            let fresh = array.rendered.get(&shadowed.first_layer) == Some(&key);
            let (texel_m, depth_range_m) = (views[0].texel[0], views[0].axis[3]);
            if !fresh {
                array.rendered.insert(shadowed.first_layer, key);
                dirty.push((*shadowed, views));
            }
            maps.push(ShadowMapReport {
                light: shadowed.light,
                kind: light.kind.name().to_string(),
                layers: shadowed.layers,
                state: if fresh { "reused" } else { "rendered" }.to_string(),
                texel_m,
                depth_range_m,
            });
        }
        let ShadowSettings { filter, map_size, pcf_taps, blocker_taps, pcf_radius, depth_bias, normal_bias } = settings;
        uniforms.map_size = map_size as f32;
        uniforms.depth_bias = depth_bias;
        uniforms.normal_bias = normal_bias;
        uniforms.pcf_radius = pcf_radius;
        uniforms.filter_kind = filter.shader_id();
        uniforms.pcf_taps = pcf_taps;
        uniforms.blocker_taps = blocker_taps;
        let array = self.array.as_ref().expect("prepared with the plan");
        ctx.queue.write_buffer(&array.binding.uniforms, 0, bytemuck::bytes_of(&uniforms));
        let start = Instant::now();
        if !dirty.is_empty() {
            self.render_layers(ctx, pipelines, &dirty, &casters)?;
        }
        let render_ms = if dirty.is_empty() { 0.0 } else { start.elapsed().as_secs_f64() * 1e3 };
        Ok(Some(ShadowReport {
            map_size: plan.map_size,
            filter: filter.name().to_string(),
            layers: plan.allocated_layers(),
            bytes: plan.bytes(),
            render_ms,
            maps,
        }))
    }

    fn render_layers(
        &self,
        ctx: &GpuContext,
        pipelines: &PipelineCache,
        dirty: &[(ShadowedLight, Vec<ShadowLayer>)],
        casters: &[&DrawItem],
    ) -> Result<(), PipelineError> {
        let device = &ctx.device;
        let array = self.array.as_ref().expect("prepared with the plan");
        // Each caster's group 1, and its pipeline.
        let mut draws = Vec::with_capacity(casters.len());
        for item in casters {
            let kind = CasterKind::of(item);
            let pipeline = pipelines.get(self.pipeline(device, pipelines, kind)?)?;
            let mut entries =
                vec![wgpu::BindGroupEntry { binding: 0, resource: item.object_uniforms.as_entire_binding() }];
            let layout = match kind {
                CasterKind::AlphaTested { map: true, .. } => {
                    let view = &item.maps.iter().find(|(s, _)| *s == MapSlot::Albedo).expect("a mapped caster").1;
                    entries.push(wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::Sampler(&self.map_sampler),
                    });
                    entries
                        .push(wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::TextureView(view) });
                    &self.mapped_layout
                }
                _ => &self.opaque_layout,
            };
            let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("shadows::object"),
                layout,
                entries: &entries,
            });
            draws.push((pipeline, bind));
        }
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("shadows") });
        for (shadowed, views) in dirty {
            for (k, v) in views.iter().enumerate() {
                let layer = shadowed.first_layer + k as u32;
                let u = LayerUniforms { clip_from_world: v.clip_from_world, origin: v.origin, axis: v.axis };
                ctx.queue.write_buffer(&self.layer_buffer, layer as u64 * LAYER_STRIDE, bytemuck::bytes_of(&u));
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("shadows"),
                    color_attachments: &[],
                    depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                        view: &array.layer_views[layer as usize],
                        depth_ops: Some(wgpu::Operations {
                            load: wgpu::LoadOp::Clear(1.0),
                            store: wgpu::StoreOp::Store,
                        }),
                        stencil_ops: None,
                    }),
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_bind_group(0, &self.layer_bind, &[(layer as u64 * LAYER_STRIDE) as u32]);
                for ((pipeline, bind), item) in draws.iter().zip(casters) {
                    pass.set_pipeline(pipeline);
                    pass.set_bind_group(1, bind, &[]);
                    item.mesh.draw(&mut pass);
                }
            }
        }
        ctx.queue.submit([encoder.finish()]);
        ctx.wait_idle();
        Ok(())
    }

    /// The shadow array, for the inspector and `--buffers`: (name, texture).
    pub fn textures(&self) -> Vec<(&'static str, wgpu::Texture)> {
        self.array.iter().map(|a| ("shadow_maps", a.texture.clone())).collect()
    }

    /// The name and array layer of every layer `plan` uses, named by its light: `shadow_light<i>`
    /// for a spot or sun layer, `shadow_light<i>_<face>` for the six faces of a point light or a
    /// wide spot (+x, -x, +y, -y, +z, -z, as `CUBE_FACES` orders them). The layers hold linear
    /// depth already (shadows.wgsl), so they are shown and written as stored.
    pub fn layer_names(plan: &ShadowPlan) -> Vec<(String, u32)> {
        let mut out = Vec::new();
        for light in &plan.lights {
            for face in 0..light.layers {
                let name = if light.layers == 1 {
                    format!("shadow_light{}", light.light)
                } else {
                    format!("shadow_light{}_{}", light.light, crate::render::gpu_util::CUBE_FACE_NAMES[face as usize])
                };
                out.push((name, light.first_layer + face));
            }
        }
        out
    }
}

/// The world box around every caster; a unit box at the origin when nothing casts.
fn caster_bounds(casters: &[&DrawItem]) -> (Vec3, Vec3) {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for item in casters {
        let (a, b) = item.world_bounds;
        lo = lo.min(a);
        hi = hi.max(b);
    }
    if lo.cmple(hi).all() { (lo, hi) } else { (Vec3::splat(-1.0), Vec3::ONE) }
}

/// A hash of everything about the casters that a map shows: mesh, transform, alpha and map.
fn caster_hash(casters: &[&DrawItem]) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for item in casters {
        item.shadow_key.hash(&mut h);
        bytemuck::bytes_of(&item.uniforms.world_from_local).hash(&mut h);
        CasterKind::of(item).hash(&mut h);
        if item.alpha != AlphaMode::Opaque {
            item.uniforms.alpha.to_bits().hash(&mut h);
            item.uniforms.alpha_cutoff.to_bits().hash(&mut h);
            bytemuck::bytes_of(&item.uniforms.uv_scale).hash(&mut h);
        }
    }
    h.finish()
}

/// What one light's layers depend on: the light, its projections, the casters and the settings
/// that change what a map holds.
fn light_key(light: &LightDesc, views: &[ShadowLayer], casters: u64, settings: &ShadowSettings) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for v in views {
        bytemuck::bytes_of(v).hash(&mut h);
    }
    light.kind.hash(&mut h);
    casters.hash(&mut h);
    settings.map_size.hash(&mut h);
    h.finish()
}
