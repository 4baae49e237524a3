//! PBR forward pass: lights meshes with Cook-Torrance GGX into the HDR target.
//!
//! Reads: the scene's objects, materials, point lights and ambient term.
//! Writes: `scene_hdr` (Rgba16Float, or Rgba32Float with `hdr_format`; pre-exposed linear radiance, alpha = coverage), and with
//! MSAA the multisampled `scene_hdr_msaa` and `depth` targets that resolve into it.
//! The BRDF lives in `shaders/brdf.wgsl`; see its header for the model and its sources. The model
//! and the material's maps are pipeline variants (an override constant and shader defines), so a
//! material without maps binds and samples no textures. Opaque and alpha-masked objects are
//! drawn first; alpha-blended ones after them, back to front, without writing depth.

use std::collections::HashMap;
use std::sync::Arc;

use crate::material::{AlphaMode, MapSlot, SamplerDesc, Wrap};
use crate::render::environment::EnvironmentLighting;
use crate::render::error::RenderError;
use crate::render::pass::{FrameInputs, FramePass, LightingOverride, PassGpu};
use crate::render::pipelines::{Compose, Owner, PipelineError, PipelineId};
use crate::render::plan::{LightingTarget, PlanBuilder, PlannedPass, Target, TargetDesc};
use crate::render::scene_gpu::{Culling, gpu_data};
use crate::render::targets::TargetViews;
use crate::render::timestamps::PassTimestamps;
use crate::scene::Background;
use crate::settings::{BrdfModel, DebugView, HdrFormat};

/// The define under which pbr_forward.wgsl composes debug_view.wgsl.
pub const DEBUG_VIEW_DEFINE: &str = "DEBUG_VIEW";
use crate::shaders::user::UserMaterialShader;

/// Reads the background when the background pass drew one; writes `scene_hdr` (and with MSAA
/// `scene_hdr_msaa`) and `depth`.
pub fn plan(frame: &mut PlanBuilder) {
    let background = frame.output("background").map(str::to_string).map(|b| frame.read(b));
    let lit = frame.write_lighting_target();
    let render = &frame.scene.desc.render;
    let (msaa, size) = (render.msaa, frame.view.size());
    // A pass that reads it later (the depth resolve) makes the plan keep it sampleable.
    let depth = frame.write("depth", TargetDesc::attachment(DEPTH_FORMAT, size, msaa));
    let hdr = frame.name_of(lit.resolved).to_string();
    frame.set_hdr(hdr);
    frame.keep(Targets { lit, depth, drawn_over_background: background.is_some() });
}

/// What the pass records from.
struct Targets {
    lit: LightingTarget,
    depth: Target,
    /// The background pass drew the environment into the target first.
    drawn_over_background: bool,
}

pub fn create(gpu: &PassGpu) -> Result<Box<dyn FramePass>, PipelineError> {
    Ok(Box::new(PbrForwardPass::new(gpu.frame_layout)))
}

pub use crate::render::plan::hdr_texture_format;

use crate::render::plan::DEPTH_FORMAT;

/// Binding index of each map in group 1 (see pbr_forward.wgsl).
fn map_binding(slot: MapSlot) -> u32 {
    match slot {
        MapSlot::Albedo => 2,
        MapSlot::Roughness => 3,
        MapSlot::Metallic => 4,
        MapSlot::Normal => 5,
        MapSlot::Emissive => 6,
        MapSlot::Occlusion => 7,
    }
}

/// A pipeline variant: which maps, which model, how many samples, how coverage and faces work.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct VariantKey {
    pub map_mask: u32,
    pub brdf: BrdfModel,
    pub msaa: u32,
    pub hdr_format: HdrFormat,
    pub alpha: AlphaMode,
    pub culling: Culling,
    /// How the environment lights the scene (group 2's layout and the ENVIRONMENT defines).
    pub environment: EnvironmentLighting,
    /// Group 2 binds the shadow maps (the SHADOWS define).
    pub shadows: bool,
    /// `render.multiscatter` (the MULTISCATTER override constant).
    pub multiscatter: bool,
    /// `render.split_sum_dominant_direction` (the DOMINANT_DIRECTION override constant).
    pub dominant_direction: bool,
    /// The material's user shader: the USER_MATERIAL define, the user's file in place of
    /// user_material_slot.wgsl.
    pub user_material: Option<UserMaterialKey>,
    /// `render.debug_view`: off composes nothing of debug_view.wgsl; a view adds the DEBUG_VIEW
    /// define and sets its DEBUG_VIEW_ID override, a pipeline of its own built on first use.
    pub debug_view: DebugView,
}

/// What a variant knows of its user material.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct UserMaterialKey {
    pub hash: u64,
    /// It has a Params (group 1, binding 8).
    pub params: bool,
    /// It defines `shade` (USER_SHADE).
    pub shade: bool,
}

impl VariantKey {
    pub fn slots(&self) -> impl Iterator<Item = MapSlot> + '_ {
        MapSlot::ALL.into_iter().enumerate().filter(|(i, _)| self.map_mask & (1 << i) != 0).map(|(_, s)| s)
    }

    /// The shader defines this variant is composed with: one per map, `ANY_MAP` when it has a
    /// map (the sampler), and the alpha mode. Nothing else decides what the shader binds.
    pub fn defines(&self) -> Vec<&'static str> {
        let mut defines: Vec<&str> = self.slots().map(MapSlot::define).collect();
        if self.map_mask != 0 {
            defines.push("ANY_MAP");
        }
        match self.alpha {
            AlphaMode::Opaque => {}
            AlphaMode::Mask => defines.push("ALPHA_MASK"),
            AlphaMode::Blend => defines.push("ALPHA_BLEND"),
        }
        defines.extend(self.environment.defines());
        if self.shadows {
            defines.push("SHADOWS");
        }
        if let Some(u) = self.user_material {
            defines.push(crate::shaders::user::MATERIAL_DEFINE);
            if u.shade {
                defines.push(crate::shaders::user::SHADE_DEFINE);
            }
        }
        if self.debug_view.is_on() {
            defines.push(DEBUG_VIEW_DEFINE);
        }
        defines
    }

    /// Values of the `override` constants the variant's module declares.
    pub fn constants(&self) -> Vec<(&'static str, f64)> {
        let mut constants = vec![
            ("BRDF_MODEL", self.brdf.shader_id() as f64),
            ("MULTISCATTER", self.multiscatter as u32 as f64),
            ("DOMINANT_DIRECTION", self.dominant_direction as u32 as f64),
        ];
        if self.debug_view.is_on() {
            constants.push(("DEBUG_VIEW_ID", self.debug_view.shader_id() as f64));
        }
        constants
    }
}

/// The sampler settings of a material plus the renderer's anisotropy and mip-filter choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SamplerKey {
    pub desc: SamplerDesc,
    /// 1..16; used only when every filter is linear (wgpu requires it).
    pub anisotropy: u16,
}

fn address_mode(w: Wrap) -> wgpu::AddressMode {
    match w {
        Wrap::Repeat => wgpu::AddressMode::Repeat,
        Wrap::MirroredRepeat => wgpu::AddressMode::MirrorRepeat,
        Wrap::ClampToEdge => wgpu::AddressMode::ClampToEdge,
    }
}

fn create_sampler(device: &wgpu::Device, key: SamplerKey) -> wgpu::Sampler {
    let d = key.desc;
    let filter = |nearest: bool| if nearest { wgpu::FilterMode::Nearest } else { wgpu::FilterMode::Linear };
    let all_linear = !(d.mag_nearest || d.min_nearest || d.mip_nearest);
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("pbr_forward::material_sampler"),
        address_mode_u: address_mode(d.wrap_u),
        address_mode_v: address_mode(d.wrap_v),
        mag_filter: filter(d.mag_nearest),
        min_filter: filter(d.min_nearest),
        mipmap_filter: if d.mip_nearest { wgpu::MipmapFilterMode::Nearest } else { wgpu::MipmapFilterMode::Linear },
        anisotropy_clamp: if all_linear { key.anisotropy.clamp(1, 16) } else { 1 },
        ..Default::default()
    })
}

pub struct Variant {
    pub pipeline: PipelineId,
    pub object_layout: wgpu::BindGroupLayout,
}

/// Long-lived: the frame layout, the samplers and every pipeline variant built so far; per
/// frame, the variant and bind group of each draw item.
pub struct PbrForwardPass {
    frame_layout: wgpu::BindGroupLayout,
    samplers: HashMap<SamplerKey, wgpu::Sampler>,
    variants: HashMap<VariantKey, Variant>,
    /// This frame's draws: the variant key and object bind group of each item, from `prepare`.
    draws: Vec<(VariantKey, wgpu::BindGroup)>,
}

/// Group 1 of variant `key`: the object's uniforms, and exactly its maps and user Params.
fn object_layout(device: &wgpu::Device, key: VariantKey) -> wgpu::BindGroupLayout {
    let mut entries = vec![wgpu::BindGroupLayoutEntry {
        binding: 0,
        visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<gpu_data::ObjectUniforms>() as u64),
        },
        count: None,
    }];
    if key.map_mask != 0 {
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: 1,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        });
    }
    for slot in key.slots() {
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: map_binding(slot),
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        });
    }
    if let Some(UserMaterialKey { params: true, .. }) = key.user_material {
        entries.push(crate::render::gpu_util::uniform_entry(
            crate::shaders::user::MATERIAL_PARAMS_BINDING,
            wgpu::ShaderStages::FRAGMENT,
        ));
    }
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("pbr_forward::object"), entries: &entries })
}

/// The lighting pipeline of variant `key`, with groups 0 (frame), 1 (object) and 2 (lighting).
fn forward_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    key: VariantKey,
    groups: [&wgpu::BindGroupLayout; 3],
) -> wgpu::RenderPipeline {
    let [frame, object, lighting] = groups;
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("pbr_forward"),
        bind_group_layouts: &[Some(frame), Some(object), Some(lighting)],
        immediate_size: 0,
    });
    let constants = key.constants();
    let vertex_attributes =
        wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Float32x2, 4 => Float32x4];
    let blend = (key.alpha == AlphaMode::Blend).then_some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING);
    let (cull_mode, front_face) = match key.culling {
        Culling::None => (None, wgpu::FrontFace::Ccw),
        Culling::Back => (Some(wgpu::Face::Back), wgpu::FrontFace::Ccw),
        Culling::BackMirrored => (Some(wgpu::Face::Back), wgpu::FrontFace::Cw),
    };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("pbr_forward"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs_main"),
            compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<crate::mesh::Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &vertex_attributes,
            })],
        },
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some("fs_main"),
            compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
            targets: &[Some(wgpu::ColorTargetState {
                format: hdr_texture_format(key.hdr_format),
                blend,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        primitive: wgpu::PrimitiveState { cull_mode, front_face, ..Default::default() },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            // Blended surfaces are depth-tested against the opaques but do not hide each other.
            depth_write_enabled: Some(key.alpha != AlphaMode::Blend),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState { count: key.msaa, ..Default::default() },
        multiview_mask: None,
        cache: None,
    })
}

impl PbrForwardPass {
    pub fn new(frame_layout: &wgpu::BindGroupLayout) -> Self {
        PbrForwardPass {
            frame_layout: frame_layout.clone(),
            samplers: HashMap::new(),
            variants: HashMap::new(),
            draws: Vec::new(),
        }
    }

    /// The sampler for `key`, created on first use.
    pub fn sampler(&mut self, device: &wgpu::Device, key: SamplerKey) -> wgpu::Sampler {
        self.samplers.entry(key).or_insert_with(|| create_sampler(device, key)).clone()
    }

    /// The variant for `key` (made with the user material `user` when it has one), built in
    /// the frame's pipeline cache on first use, its group 2 laid out as the frame's lighting.
    fn variant(
        &mut self,
        frame: &FrameInputs,
        owner: Owner,
        key: VariantKey,
        user: Option<&Arc<UserMaterialShader>>,
    ) -> Result<&Variant, PipelineError> {
        if !self.variants.contains_key(&key) {
            let v = self.build_variant(frame, owner, key, user)?;
            self.variants.insert(key, v);
        }
        Ok(&self.variants[&key])
    }

    fn build_variant(
        &self,
        frame: &FrameInputs,
        owner: Owner,
        key: VariantKey,
        user: Option<&Arc<UserMaterialShader>>,
    ) -> Result<Variant, PipelineError> {
        let (device, shaders, pipelines) = (&frame.ctx.device, frame.shaders, frame.pipelines);
        let defines = key.defines();
        let module = match (key.user_material, user) {
            (Some(UserMaterialKey { hash, .. }), Some(user)) => {
                let (user, composed_defines) = (user.clone(), defines.clone());
                let compose: Compose = Arc::new(move |lib| user.compose(lib, &composed_defines));
                let name = format!("user material {hash:016x}");
                pipelines.composed(device, shaders, owner, &name, &defines, Some(hash), compose)?
            }
            _ => pipelines.library(device, shaders, owner, "pbr_forward.wgsl", &defines)?,
        };
        let object_layout = object_layout(device, key);
        // The environment makes one group-2 layout per lighting mode, for the renderer's life.
        let groups = [self.frame_layout.clone(), object_layout.clone(), frame.lighting.layout.clone()];
        let pipeline = pipelines.render(device, module, key, move |device, module| {
            let [frame, object, lighting] = &groups;
            forward_pipeline(device, module, key, [frame, object, lighting])
        })?;
        Ok(Variant { pipeline, object_layout })
    }

    /// The bind group for one object of variant `key`: its uniforms and exactly its maps.
    fn object_bind_group(
        &self,
        device: &wgpu::Device,
        key: VariantKey,
        layout: &wgpu::BindGroupLayout,
        uniforms: &wgpu::Buffer,
        sampler: &wgpu::Sampler,
        maps: &[(MapSlot, &wgpu::TextureView)],
        params: Option<&wgpu::Buffer>,
    ) -> wgpu::BindGroup {
        let mut entries = vec![wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() }];
        if key.map_mask != 0 {
            entries.push(wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(sampler) });
        }
        for (slot, view) in maps {
            entries.push(wgpu::BindGroupEntry {
                binding: map_binding(*slot),
                resource: wgpu::BindingResource::TextureView(view),
            });
        }
        if let Some(buffer) = params {
            entries.push(wgpu::BindGroupEntry {
                binding: crate::shaders::user::MATERIAL_PARAMS_BINDING,
                resource: buffer.as_entire_binding(),
            });
        }
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("pbr_forward::object"),
            layout,
            entries: &entries,
        })
    }
}

impl FramePass for PbrForwardPass {
    fn prepare(&mut self, frame: &FrameInputs, pass: &PlannedPass) -> Result<(), RenderError> {
        let render = &frame.scene.desc.render;
        let anisotropy = if frame.ctx.anisotropic_filtering() { render.anisotropy } else { 1 };
        let device = &frame.ctx.device;
        // A user material edited away leaves no variant behind: only this frame's are kept.
        let used: Vec<u64> =
            frame.geometry.items.iter().filter_map(|i| i.user_material.as_ref().map(|(s, _)| s.hash)).collect();
        self.variants.retain(|k, _| k.user_material.is_none_or(|u| used.contains(&u.hash)));
        frame.pipelines.retain_tagged(pass.name, |h| used.contains(&h));
        let mut draws = Vec::with_capacity(frame.geometry.items.len());
        for item in &frame.geometry.items {
            let map_mask = MapSlot::ALL
                .iter()
                .enumerate()
                .filter(|(_, s)| item.maps.iter().any(|(m, _)| m == *s))
                .map(|(i, _)| 1u32 << i)
                .sum();
            let key = VariantKey {
                map_mask,
                brdf: render.brdf,
                msaa: render.msaa,
                hdr_format: render.hdr_format,
                alpha: item.alpha,
                culling: item.culling,
                environment: frame.lighting.lighting,
                shadows: frame.lighting.shadows,
                // The seed's lobe is not normalised, so its "albedo" is no energy to restore.
                multiscatter: render.multiscatter && render.brdf != BrdfModel::Seed,
                dominant_direction: render.split_sum_dominant_direction,
                user_material: item.user_material.as_ref().map(|(s, p)| UserMaterialKey {
                    hash: s.hash,
                    params: p.is_some(),
                    shade: s.custom_shading,
                }),
                debug_view: render.debug_view,
            };
            let user = item.user_material.as_ref().map(|(shader, _)| shader);
            let layout = self.variant(frame, pass.name, key, user)?.object_layout.clone();
            let mut desc = item.sampler;
            desc.mip_nearest |= render.mip_filter == crate::settings::MipFilter::Nearest;
            let sampler = self.sampler(device, SamplerKey { desc, anisotropy });
            let maps: Vec<(MapSlot, &wgpu::TextureView)> = item.maps.iter().map(|(s, v)| (*s, v)).collect();
            let params = item.user_material.as_ref().and_then(|(_, p)| p.as_ref());
            let bind = self.object_bind_group(device, key, &layout, &item.object_uniforms, &sampler, &maps, params);
            draws.push((key, bind));
        }
        self.draws = draws;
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
        let scene = &frame.scene.desc;
        let Targets { lit, depth, drawn_over_background } = planned.kept()?;
        let hdr = targets.view(lit.resolved);
        let (view, resolve_target) = match lit.multisampled {
            Some(multisampled) => (targets.view(multisampled), Some(hdr)),
            None => (hdr, None),
        };
        // The background pass drew the environment first; else the background is a colour.
        // A debug view shows its values over black.
        let load = match (drawn_over_background, scene.environment.background()) {
            _ if scene.render.debug_view.is_on() => wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
            (true, _) => wgpu::LoadOp::Load,
            (false, Background::Color(c)) => {
                let bg = glam::Vec3::from(c) * scene.post.exposure_multiplier();
                wgpu::LoadOp::Clear(wgpu::Color { r: bg.x as f64, g: bg.y as f64, b: bg.z as f64, a: 0.0 })
            }
            (false, _) => wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
        };
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("pbr_forward"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations { load, store: wgpu::StoreOp::Store },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: targets.view(*depth),
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        // Kept only when a later pass reads it (the depth resolve, for a user pass).
                        store: if frame.plan.lives_past(*depth, planned) {
                            wgpu::StoreOp::Store
                        } else {
                            wgpu::StoreOp::Discard
                        },
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: timestamps.whole(),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &frame.geometry.frame_bind, &[]);
            pass.set_bind_group(2, &frame.lighting.bind, &[]);
            for (item, (key, bind)) in frame.geometry.items.iter().zip(&self.draws) {
                let variant = self.variants.get(key).ok_or(PipelineError::Unbuilt { owner: planned.name })?;
                pass.set_pipeline(&frame.pipelines.get(variant.pipeline)?);
                pass.set_bind_group(1, bind, &[]);
                item.mesh.draw(&mut pass);
            }
        }
        let texture = targets.texture(lit.resolved);
        write_override(&frame.ctx.device, encoder, texture, scene.render.hdr_format, frame.lighting_override);
        Ok(())
    }
}

/// Copies the lighting override into `scene_hdr`, after the lighting pass in the same encoder.
fn write_override(
    device: &wgpu::Device,
    encoder: &mut wgpu::CommandEncoder,
    hdr: &wgpu::Texture,
    format: HdrFormat,
    over: &LightingOverride,
) {
    let (width, height) = (hdr.width(), hdr.height());
    let mut copy = |origin: [u32; 2], size: [u32; 2], texels: &[[f32; 4]]| {
        let row = size[0] * format.texel_bytes();
        let padded = row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let mut bytes = vec![0u8; (padded * size[1]) as usize];
        for (y, src) in texels.chunks_exact(size[0] as usize).enumerate() {
            let dst = &mut bytes[y * padded as usize..][..row as usize];
            match format {
                HdrFormat::Rgba16Float => {
                    let halves: Vec<half::f16> = src.iter().flatten().map(|&v| half::f16::from_f32(v)).collect();
                    dst.copy_from_slice(bytemuck::cast_slice(&halves));
                }
                HdrFormat::Rgba32Float => dst.copy_from_slice(bytemuck::cast_slice(src)),
            }
        }
        let staging = wgpu::util::DeviceExt::create_buffer_init(
            device,
            &wgpu::util::BufferInitDescriptor {
                label: Some("pbr_forward::override"),
                contents: &bytes,
                usage: wgpu::BufferUsages::COPY_SRC,
            },
        );
        encoder.copy_buffer_to_texture(
            wgpu::TexelCopyBufferInfo {
                buffer: &staging,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(size[1]),
                },
            },
            wgpu::TexelCopyTextureInfo {
                texture: hdr,
                mip_level: 0,
                origin: wgpu::Origin3d { x: origin[0], y: origin[1], z: 0 },
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
        );
    };
    if let Some(image) = &over.replacement {
        if (image.width, image.height) == (width, height) {
            copy([0, 0], [width, height], &image.texels);
        } else {
            log::warn!("lighting replacement of {}×{} ignored for a {width}×{height} frame", image.width, image.height);
        }
    }
    for (p, texel) in &over.texels {
        if p[0] < width && p[1] < height {
            copy(*p, [1, 1], &[*texel]);
        }
    }
}
