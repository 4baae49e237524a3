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

use serde::{Deserialize, Serialize};

use crate::material::{AlphaMode, MapSlot, SamplerDesc, Wrap};
use crate::shaders::{ShaderError, ShaderLibrary};

/// The microfacet model of the lighting pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BrdfModel {
    /// GGX D, height-correlated Smith V, Schlick F, α = roughness² (Filament, glTF).
    #[default]
    Standard,
    /// Separable Schlick-GGX with k = (roughness + 1)²/8 (Karis 2013, learnopengl).
    Ue4,
    /// Hammon 2017's approximate height-correlated V.
    Fast,
    /// The seed report's forms (D without its squared denominator, α = k = roughness). For comparison only.
    Seed,
}

impl BrdfModel {
    pub const ALL: [BrdfModel; 4] = [BrdfModel::Standard, BrdfModel::Ue4, BrdfModel::Fast, BrdfModel::Seed];

    /// The value of the `BRDF_MODEL` override constant (brdf.wgsl `BRDF_*`).
    pub fn shader_id(self) -> u32 {
        match self {
            BrdfModel::Standard => 0,
            BrdfModel::Ue4 => 1,
            BrdfModel::Fast => 2,
            BrdfModel::Seed => 3,
        }
    }
}

/// The storage format of the lighting target `scene_hdr`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HdrFormat {
    /// Half floats: 8 bytes a texel, 11 significant bits, largest value 65504. What real-time
    /// renderers use, and enough for display.
    #[default]
    Rgba16Float,
    /// Single floats: 16 bytes a texel, 24 significant bits. Removes f16 quantisation from the
    /// lighting target, for reference work; the post chain's own targets stay f16.
    Rgba32Float,
}

impl HdrFormat {
    pub const ALL: [HdrFormat; 2] = [HdrFormat::Rgba16Float, HdrFormat::Rgba32Float];

    pub fn texture_format(self) -> wgpu::TextureFormat {
        match self {
            HdrFormat::Rgba16Float => wgpu::TextureFormat::Rgba16Float,
            HdrFormat::Rgba32Float => wgpu::TextureFormat::Rgba32Float,
        }
    }

    /// The largest value the lighting pass stores: the largest finite value of the format, so
    /// that no Inf is ever written.
    pub fn output_max(self) -> f32 {
        match self {
            HdrFormat::Rgba16Float => F16_MAX,
            HdrFormat::Rgba32Float => f32::MAX,
        }
    }
}

/// How material maps blend between mip levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MipFilter {
    /// Trilinear: blend the two nearest levels.
    #[default]
    Linear,
    /// Take the nearest level (cheaper, shows level seams).
    Nearest,
}

/// Settings of the lighting pass (set in a scene's `[render]` table).
#[derive(Debug, Clone, PartialEq)]
pub struct PbrForwardSettings {
    /// The BRDF model (default: `standard`).
    pub brdf: BrdfModel,
    /// Samples per pixel for multisample anti-aliasing (default: 1). Valid: 1 or 4.
    pub msaa: u32,
    /// The lighting target's format (default: `rgba16_float`).
    pub hdr_format: HdrFormat,
    /// Maximum anisotropy of material-map sampling, 1 (off) to 16 (default: 16). Clamped to 1
    /// on adapters without anisotropic filtering, and used only by samplers whose filters are
    /// all linear (a glTF sampler asking for nearest gets none).
    pub anisotropy: u16,
    /// Mip filtering of material maps (default: linear). `nearest` also overrides glTF samplers.
    pub mip_filter: MipFilter,
}

impl PbrForwardSettings {
    pub const DEFAULT: PbrForwardSettings = PbrForwardSettings {
        brdf: BrdfModel::Standard,
        msaa: 1,
        hdr_format: HdrFormat::Rgba16Float,
        anisotropy: 16,
        mip_filter: MipFilter::Linear,
    };

    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        if !matches!(self.msaa, 1 | 4) {
            out.push(("msaa".into(), format!("must be 1 or 4, got {}", self.msaa)));
        }
        if !(1..=16).contains(&self.anisotropy) {
            out.push(("anisotropy".into(), format!("must be in [1, 16], got {}", self.anisotropy)));
        }
        out
    }
}

impl Default for PbrForwardSettings {
    fn default() -> Self {
        Self::DEFAULT
    }
}

pub const MAX_LIGHTS: usize = 32;
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// The largest finite f16; lighting is clamped to it before it is stored.
pub const F16_MAX: f32 = 65504.0;

pub mod gpu_data {
    use bytemuck::{Pod, Zeroable};

    /// Keep in sync with `PointLight` in shaders/pbr_forward.wgsl.
    #[repr(C)]
    #[derive(Debug, Clone, Copy, Pod, Zeroable)]
    pub struct PointLight {
        pub position: [f32; 3],
        pub range: f32,
        pub intensity: [f32; 3],
        pub _pad: f32,
    }

    /// Keep in sync with `FrameUniforms` in shaders/pbr_forward.wgsl.
    #[repr(C)]
    #[derive(Debug, Clone, Copy, Pod, Zeroable)]
    pub struct FrameUniforms {
        pub clip_from_world: [[f32; 4]; 4],
        pub camera_position: [f32; 3],
        pub exposure: f32,
        pub ambient: [f32; 3],
        pub light_count: u32,
        pub output_max: f32,
        pub _pad: [f32; 3],
        pub lights: [PointLight; super::MAX_LIGHTS],
    }

    /// Keep in sync with `ObjectUniforms` in shaders/pbr_forward.wgsl.
    #[repr(C)]
    #[derive(Debug, Clone, Copy, Pod, Zeroable)]
    pub struct ObjectUniforms {
        pub world_from_local: [[f32; 4]; 4],
        pub normal_from_local: [[f32; 4]; 4],
        pub albedo: [f32; 3],
        pub roughness: f32,
        pub emissive: [f32; 3],
        pub metallic: f32,
        pub normal_scale: f32,
        pub emitter: f32,
        pub uv_scale: [f32; 2],
        /// −1 when the transform mirrors (the on-screen winding is reversed), else 1.
        pub winding: f32,
        /// Base colour alpha factor.
        pub alpha: f32,
        pub alpha_cutoff: f32,
        pub occlusion_strength: f32,
        pub uv_offset: [f32; 2],
        /// (cos, sin) of the UV rotation.
        pub uv_rotation: [f32; 2],
        /// One-hot channel masks of the roughness, metallic and occlusion maps.
        pub roughness_channel: [f32; 4],
        pub metallic_channel: [f32; 4],
        pub occlusion_channel: [f32; 4],
        /// The inverse of `world_from_local`, for the analytic sphere.
        pub local_from_world: [[f32; 4]; 4],
        /// 1: the mesh tessellates the unit sphere, and the fragment shader intersects the
        /// exact sphere instead of shading the facet (`render.analytic_spheres`); else 0.
        pub analytic_sphere: f32,
        pub _pad: [f32; 3],
    }

    impl ObjectUniforms {
        /// The uniforms of `m` drawn with `world_from_local`.
        pub fn new(world_from_local: glam::Mat4, m: &crate::material::Material, emitter: bool) -> Self {
            let normal_from_local =
                glam::Mat4::from_mat3(glam::Mat3::from_mat4(world_from_local).inverse().transpose());
            let (sin, cos) = if m.uv_rotation == 0.0 { (0.0, 1.0) } else { m.uv_rotation.sin_cos() };
            ObjectUniforms {
                world_from_local: world_from_local.to_cols_array_2d(),
                normal_from_local: normal_from_local.to_cols_array_2d(),
                albedo: m.albedo,
                roughness: m.roughness,
                emissive: m.emissive,
                metallic: m.metallic,
                normal_scale: m.normal_scale,
                emitter: emitter as u32 as f32,
                uv_scale: m.uv_scale,
                winding: if world_from_local.determinant() < 0.0 { -1.0 } else { 1.0 },
                alpha: m.alpha,
                alpha_cutoff: m.alpha_cutoff,
                occlusion_strength: m.occlusion_strength,
                uv_offset: m.uv_offset,
                uv_rotation: [cos, sin],
                roughness_channel: m.roughness_channel.mask(),
                metallic_channel: m.metallic_channel.mask(),
                occlusion_channel: m.occlusion_channel.mask(),
                local_from_world: world_from_local.inverse().to_cols_array_2d(),
                analytic_sphere: 0.0,
                _pad: [0.0; 3],
            }
        }
    }
}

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

/// Which faces a variant culls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Culling {
    /// Double-sided: nothing is culled, back faces are shaded with their own side's normal.
    #[default]
    None,
    /// Single-sided: back faces are culled.
    Back,
    /// Single-sided under a mirroring transform: the winding on screen is reversed, so the
    /// faces to cull are the clockwise ones.
    BackMirrored,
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
        defines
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
    pub pipeline: wgpu::RenderPipeline,
    pub object_layout: wgpu::BindGroupLayout,
}

/// Long-lived: the frame layout, the samplers and every pipeline variant built so far.
pub struct PbrForwardPass {
    pub frame_layout: wgpu::BindGroupLayout,
    samplers: HashMap<SamplerKey, wgpu::Sampler>,
    variants: HashMap<VariantKey, Variant>,
}

impl PbrForwardPass {
    pub fn new(device: &wgpu::Device) -> Self {
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("pbr_forward::frame"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<gpu_data::FrameUniforms>() as u64),
                },
                count: None,
            }],
        });
        PbrForwardPass { frame_layout, samplers: HashMap::new(), variants: HashMap::new() }
    }

    /// The sampler for `key`, created on first use.
    pub fn sampler(&mut self, device: &wgpu::Device, key: SamplerKey) -> wgpu::Sampler {
        self.samplers.entry(key).or_insert_with(|| create_sampler(device, key)).clone()
    }

    /// A copy with every variant built so far rebuilt from the current shader files; the layouts
    /// and sampler are shared, so bind groups made for either stay valid.
    pub fn rebuilt(&self, device: &wgpu::Device, shaders: &ShaderLibrary) -> Result<Self, ShaderError> {
        let mut new = PbrForwardPass {
            frame_layout: self.frame_layout.clone(),
            samplers: self.samplers.clone(),
            variants: HashMap::new(),
        };
        for key in self.variants.keys() {
            let v = new.build_variant(device, shaders, *key)?;
            new.variants.insert(*key, v);
        }
        Ok(new)
    }

    /// Number of pipeline variants built so far.
    pub fn variant_count(&self) -> usize {
        self.variants.len()
    }

    /// The variant for `key`, built on first use.
    pub fn variant(
        &mut self,
        device: &wgpu::Device,
        shaders: &ShaderLibrary,
        key: VariantKey,
    ) -> Result<&Variant, ShaderError> {
        if !self.variants.contains_key(&key) {
            let v = self.build_variant(device, shaders, key)?;
            self.variants.insert(key, v);
        }
        Ok(&self.variants[&key])
    }

    fn build_variant(
        &self,
        device: &wgpu::Device,
        shaders: &ShaderLibrary,
        key: VariantKey,
    ) -> Result<Variant, ShaderError> {
        let shader = shaders.load("pbr_forward.wgsl", &key.defines())?;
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
        let object_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("pbr_forward::object"),
            entries: &entries,
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("pbr_forward"),
            bind_group_layouts: &[Some(&self.frame_layout), Some(&object_layout)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("pbr_forward.wgsl"),
            source: wgpu::ShaderSource::Wgsl(shader.composed.text.clone().into()),
        });
        let constants = [("BRDF_MODEL", key.brdf.shader_id() as f64)];
        let vertex_attributes =
            wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Float32x2, 4 => Float32x4];
        let blend = (key.alpha == AlphaMode::Blend).then_some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING);
        let (cull_mode, front_face) = match key.culling {
            Culling::None => (None, wgpu::FrontFace::Ccw),
            Culling::Back => (Some(wgpu::Face::Back), wgpu::FrontFace::Ccw),
            Culling::BackMirrored => (Some(wgpu::Face::Back), wgpu::FrontFace::Cw),
        };
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("pbr_forward"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<crate::mesh::Vertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &vertex_attributes,
                })],
            },
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
                targets: &[Some(wgpu::ColorTargetState {
                    format: key.hdr_format.texture_format(),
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
        });
        Ok(Variant { pipeline, object_layout })
    }

    /// The bind group for one object of variant `key`: its uniforms and exactly its maps.
    pub fn object_bind_group(
        &self,
        device: &wgpu::Device,
        key: VariantKey,
        layout: &wgpu::BindGroupLayout,
        uniforms: &wgpu::Buffer,
        sampler: &wgpu::Sampler,
        maps: &[(MapSlot, &wgpu::TextureView)],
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
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("pbr_forward::object"),
            layout,
            entries: &entries,
        })
    }
}
