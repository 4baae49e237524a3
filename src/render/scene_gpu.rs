//! The scene on the GPU: meshes, glTF models and material maps, each loaded once and cached
//! until its file changes; and per frame, the draw list with its uniforms.
//!
//! Shared by the passes that draw the scene's meshes (pbr_forward, the shafts occlusion map):
//! group 0 holds [`gpu_data::FrameUniforms`], and each object's [`gpu_data::ObjectUniforms`] is
//! one uniform buffer. WGSL side: `shaders/scene_types.wgsl`.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use glam::{Mat4, Vec3};
use wgpu::util::DeviceExt;

use crate::assets::AssetPath;
use crate::gltf_import::{GltfError, Model};
use crate::material::{AlphaMode, MapSlot, MapSource, Material, SamplerDesc};
use crate::mesh::Mesh;
use crate::render::context::GpuContext;
use crate::render::environment::LightingBindings;
use crate::render::error::RenderError;
use crate::render::plan::FrameView;
use crate::render::textures::{TextureCache, TextureError};
use crate::scene::{BuiltinMesh, MeshRef, Scene};
use crate::shaders::user::UserMaterialShader;

/// Lights the lighting pass takes (`MAX_LIGHTS` in scene_types.wgsl).
pub const MAX_LIGHTS: usize = 32;

pub mod gpu_data {
    use bytemuck::{Pod, Zeroable};

    /// One light, 64 bytes. Keep in sync with `Light` in shaders/lights.wgsl.
    #[repr(C)]
    #[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
    pub struct Light {
        pub position: [f32; 3],
        pub range: f32,
        /// colour × intensity: W/sr (point, spot) or W/m² (directional).
        pub intensity: [f32; 3],
        /// `LightKind::shader_id`.
        pub kind: u32,
        pub direction: [f32; 3],
        /// s of the spot falloff.
        pub cone_scale: f32,
        /// 1 − cos of the outer half-angle.
        pub cone_outer_versine: f32,
        /// −1: no shadow map.
        pub shadow_layer: i32,
        /// Emitter radius, or tan of half the angular diameter.
        pub light_size: f32,
        /// `RangeWindow::shader_id`.
        pub range_window: u32,
    }

    /// Keep in sync with `FrameUniforms` in shaders/scene_types.wgsl.
    #[repr(C)]
    #[derive(Debug, Clone, Copy, Pod, Zeroable)]
    pub struct FrameUniforms {
        pub clip_from_world: [[f32; 4]; 4],
        pub camera_position: [f32; 3],
        pub exposure: f32,
        pub ambient: [f32; 3],
        pub light_count: u32,
        pub output_max: f32,
        /// 2^environment.intensity_ev, 0 without a map.
        pub environment_intensity: f32,
        /// Levels of the prefiltered specular chain − 1.
        pub specular_max_lod: f32,
        /// The level shown by `background = "blurred"`.
        pub background_lod: f32,
        pub lights: [Light; super::MAX_LIGHTS],
        pub world_from_clip: [[f32; 4]; 4],
        /// E(n) as order-2 SH, rgb per basis function (map space).
        pub environment_sh: [[f32; 4]; 9],
        /// (cos, sin) of environment.rotation_deg.
        pub environment_rotation: [f32; 2],
        pub dfg_size: f32,
        /// `render.time`, seconds.
        pub time: f32,
    }

    /// Keep in sync with `ObjectUniforms` in shaders/scene_types.wgsl.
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

/// Which faces a draw culls.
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

#[derive(Clone)]
pub struct GpuMesh {
    pub vertices: wgpu::Buffer,
    pub indices: wgpu::Buffer,
    pub index_count: u32,
    /// The box around its vertices, in its own space.
    pub local_bounds: (Vec3, Vec3),
}

impl GpuMesh {
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_vertex_buffer(0, self.vertices.slice(..));
        pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..self.index_count, 0, 0..1);
    }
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

/// One thing to draw this frame.
pub struct DrawItem {
    pub mesh: GpuMesh,
    pub uniforms: gpu_data::ObjectUniforms,
    /// The material's maps, uploaded.
    pub maps: Vec<(MapSlot, wgpu::TextureView)>,
    pub sampler: SamplerDesc,
    pub alpha: AlphaMode,
    pub culling: Culling,
    /// This item's `ObjectUniforms`, written for this frame.
    pub object_uniforms: wgpu::Buffer,
    /// The material's user shader and, when it has a Params, its uniform buffer for this frame.
    pub user_material: Option<(Arc<UserMaterialShader>, Option<wgpu::Buffer>)>,
    /// Whether it casts shadows: everything but a light's own emitter.
    pub casts_shadows: bool,
    /// The box around it in world space.
    pub world_bounds: (Vec3, Vec3),
    /// A hash of its mesh and base-colour map, what a shadow map shows of it besides its
    /// transform and alpha.
    pub shadow_key: u64,
}

/// What the geometry passes draw this frame: opaque and masked items first, in scene order;
/// then blended ones, farthest first.
pub struct Geometry {
    pub items: Vec<DrawItem>,
    /// Group 0 of the geometry passes.
    pub frame_bind: wgpu::BindGroup,
    pub frame_uniforms: gpu_data::FrameUniforms,
}

/// Long-lived: the caches, the frame layout and the uniform buffers.
pub struct SceneGpu {
    pub frame_layout: wgpu::BindGroupLayout,
    frame_buffer: wgpu::Buffer,
    /// Group 0 over `frame_buffer`: made once, the buffer is rewritten each frame.
    frame_bind: wgpu::BindGroup,
    /// One buffer per draw item, grown to the largest frame so far.
    object_buffers: Vec<wgpu::Buffer>,
    meshes: HashMap<MeshKey, GpuMesh>,
    models: HashMap<AssetPath, LoadedModel>,
    /// Models that failed to load, so that a broken file is not re-read every frame; cleared
    /// by [`SceneGpu::invalidate_file`].
    failed_models: HashMap<AssetPath, GltfError>,
    textures: TextureCache,
}

/// An item before its resources are loaded.
struct PendingItem {
    mesh: MeshKey,
    uniforms: gpu_data::ObjectUniforms,
    material_maps: Vec<(MapSlot, MapSource)>,
    sampler: SamplerDesc,
    alpha: AlphaMode,
    culling: Culling,
    centre: Vec3,
    /// The user shader and its Params encoded.
    user_material: Option<(Arc<UserMaterialShader>, Option<Vec<u8>>)>,
    casts_shadows: bool,
}

impl PendingItem {
    fn new(mesh: MeshKey, world_from_local: Mat4, m: &Material, emitter: bool, centre: Vec3) -> Self {
        let culling = match (m.double_sided, world_from_local.determinant() < 0.0) {
            (true, _) => Culling::None,
            (false, false) => Culling::Back,
            (false, true) => Culling::BackMirrored,
        };
        PendingItem {
            mesh,
            uniforms: gpu_data::ObjectUniforms::new(world_from_local, m, emitter),
            material_maps: m.maps.clone(),
            sampler: m.sampler,
            alpha: m.alpha_mode,
            culling,
            centre: world_from_local.transform_point3(centre),
            user_material: m.shader.as_ref().map(|shader| {
                let bytes =
                    shader.params.as_ref().map(|layout| layout.encode(&|n| m.desc.params.get(n).map(|v| v.0.clone())));
                (shader.clone(), bytes)
            }),
            casts_shadows: true,
        }
    }
}

impl SceneGpu {
    pub fn new(device: &wgpu::Device) -> Self {
        let frame_size = std::mem::size_of::<gpu_data::FrameUniforms>() as u64;
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene::frame"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(frame_size),
                },
                count: None,
            }],
        });
        let frame_buffer = crate::render::gpu_util::uniform_buffer(device, "scene::frame", frame_size as usize);
        let frame_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("scene::frame"),
            layout: &frame_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: frame_buffer.as_entire_binding() }],
        });
        SceneGpu {
            frame_layout,
            frame_buffer,
            frame_bind,
            object_buffers: Vec::new(),
            meshes: HashMap::new(),
            models: HashMap::new(),
            failed_models: HashMap::new(),
            textures: TextureCache::default(),
        }
    }

    /// Maps that changed on disk and did not load again (drawn with their last good texture).
    pub fn stale_maps(&self) -> Vec<crate::render::textures::StaleMap> {
        self.textures.stale_maps()
    }

    /// Forgets every texture, mesh and model read from `path` (it changed on disk).
    pub fn invalidate_file(&mut self, path: &Path) {
        self.textures.invalidate(path);
        // Any change may be the fix (a model's missing .bin appearing): retry failed models.
        self.failed_models.clear();
        let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        let other = |a: &AssetPath| a.disk_path().and_then(|p| std::path::absolute(p).ok()).is_none_or(|p| p != abs);
        let read = |m: &LoadedModel| m.model.files.iter().any(|f| std::path::absolute(f).is_ok_and(|f| f == abs));
        let stale: Vec<AssetPath> =
            self.models.iter().filter(|(a, m)| !other(a) || read(m)).map(|(a, _)| a.clone()).collect();
        self.meshes.retain(|key, _| match key {
            MeshKey::Gltf(a, _) => other(a) && !stale.contains(a),
            MeshKey::Builtin(..) => true,
        });
        for a in stale {
            self.models.remove(&a);
            self.textures.retain(|source| !matches!(source, MapSource::Gltf { model, .. } if *model == a));
        }
    }

    /// Loads what `scene` draws, writes this frame's uniforms and returns the draw list. Fails
    /// (allocating no target) when a model, mesh or map does not load, or there are too many lights.
    pub fn prepare(
        &mut self,
        ctx: &GpuContext,
        scene: &Scene,
        view: &FrameView,
        lighting: &LightingBindings,
        shadow_layers: &[i32],
    ) -> Result<Geometry, RenderError> {
        let frame_uniforms = frame_uniforms(scene, view, lighting, shadow_layers)?;
        for o in &scene.objects {
            if let MeshRef::Gltf(p) = &o.mesh {
                self.model(p)?;
            }
        }
        let pending = self.pending_items(scene, view.eye);
        while self.object_buffers.len() < pending.len() {
            let size = std::mem::size_of::<gpu_data::ObjectUniforms>();
            self.object_buffers.push(crate::render::gpu_util::uniform_buffer(&ctx.device, "scene::object", size));
        }
        let mut items = Vec::with_capacity(pending.len());
        for (i, p) in pending.into_iter().enumerate() {
            let buffer = self.object_buffers[i].clone();
            let mesh = self.mesh(&ctx.device, &p.mesh)?.clone();
            let mut maps = Vec::with_capacity(p.material_maps.len());
            for (slot, source) in &p.material_maps {
                maps.push((*slot, self.texture(ctx, source, slot.is_srgb())?));
            }
            ctx.queue.write_buffer(&buffer, 0, bytemuck::bytes_of(&p.uniforms));
            let user_material = p.user_material.map(|(shader, bytes)| {
                let buffer = bytes.map(|b| {
                    ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("scene::user_material_params"),
                        contents: &b,
                        usage: wgpu::BufferUsages::UNIFORM,
                    })
                });
                (shader, buffer)
            });
            let world = Mat4::from_cols_array_2d(&p.uniforms.world_from_local);
            let (lo, hi) = mesh.local_bounds;
            let mut world_bounds = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            for i in 0..8 {
                let corner = Vec3::new([lo.x, hi.x][i & 1], [lo.y, hi.y][(i >> 1) & 1], [lo.z, hi.z][(i >> 2) & 1]);
                let c = world.transform_point3(corner);
                world_bounds = (world_bounds.0.min(c), world_bounds.1.max(c));
            }
            let shadow_key = {
                use std::hash::{Hash, Hasher};
                let mut h = std::collections::hash_map::DefaultHasher::new();
                p.mesh.hash(&mut h);
                p.material_maps.iter().find(|(s, _)| *s == MapSlot::Albedo).map(|(_, m)| m.display_path()).hash(&mut h);
                h.finish()
            };
            items.push(DrawItem {
                casts_shadows: p.casts_shadows,
                world_bounds,
                shadow_key,
                user_material,
                mesh,
                uniforms: p.uniforms,
                maps,
                sampler: p.sampler,
                alpha: p.alpha,
                culling: p.culling,
                object_uniforms: buffer,
            });
        }
        ctx.queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&frame_uniforms));
        Ok(Geometry { items, frame_bind: self.frame_bind.clone(), frame_uniforms })
    }

    /// The glTF model at `path` if a frame has loaded it (picking and the material editor read it).
    pub fn loaded_model(&self, path: &AssetPath) -> Option<&crate::gltf_import::Model> {
        self.models.get(path).map(|m| &m.model)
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
    fn texture(&mut self, ctx: &GpuContext, source: &MapSource, srgb: bool) -> Result<wgpu::TextureView, RenderError> {
        let (device, queue) = (&ctx.device, &ctx.queue);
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

    fn mesh(&mut self, device: &wgpu::Device, key: &MeshKey) -> Result<&GpuMesh, RenderError> {
        if !self.meshes.contains_key(key) {
            let built;
            let mesh = match key {
                MeshKey::Builtin(b, segments) => {
                    built = match b {
                        BuiltinMesh::Sphere => Mesh::sphere(*segments),
                        BuiltinMesh::Torus => Mesh::torus(*segments),
                        BuiltinMesh::Cube => Mesh::cube(),
                        BuiltinMesh::Plane => Mesh::plane(),
                    };
                    &built
                }
                MeshKey::Gltf(path, index) => {
                    self.model(path)?;
                    &self.models[path].model.meshes[*index].mesh
                }
            };
            let buffer = |label, contents: &[u8], usage| {
                device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
            };
            let local_bounds = mesh.vertices.iter().fold((Vec3::MAX, Vec3::MIN), |(lo, hi), v| {
                (lo.min(Vec3::from(v.position)), hi.max(Vec3::from(v.position)))
            });
            let gpu = GpuMesh {
                vertices: buffer("mesh::vertices", bytemuck::cast_slice(&mesh.vertices), wgpu::BufferUsages::VERTEX),
                indices: buffer("mesh::indices", bytemuck::cast_slice(&mesh.indices), wgpu::BufferUsages::INDEX),
                index_count: mesh.indices.len() as u32,
                local_bounds,
            };
            self.meshes.insert(key.clone(), gpu);
        }
        Ok(&self.meshes[key])
    }

    /// What the frame draws: every builtin object, every primitive instance of every glTF
    /// object (with its own material, or the object's material when it names one), and the
    /// emitter spheres. The glTF models must be loaded.
    fn pending_items(&self, scene: &Scene, eye: Vec3) -> Vec<PendingItem> {
        let segments = scene.desc.render.sphere_segments;
        let mut items = Vec::new();
        for o in &scene.objects {
            match &o.mesh {
                MeshRef::Builtin(b) => items.push(PendingItem::new(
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
                        let mut own;
                        let material = if o.model_materials {
                            own = loaded.model.material_of(inst.mesh);
                            // The scene's override of this glTF material, if it has one.
                            let index = loaded.model.meshes[inst.mesh].material;
                            if let Some(patch) = index.and_then(|i| o.material_patches.get(&i)) {
                                patch.apply(&mut own);
                            }
                            &own
                        } else {
                            &o.material
                        };
                        let key = MeshKey::Gltf(p.clone(), inst.mesh);
                        items.push(PendingItem::new(key, world, material, o.emitter, loaded.centres[inst.mesh]));
                    }
                }
            }
        }
        // Emitter lights are drawn as spheres whose radiance gives the light's intensity:
        // a uniformly bright sphere of radius r has intensity L·πr².
        // A directional light's emitter is its sun disc (`LightDesc::sun_disc`).
        for l in scene.desc.lights.iter().filter(|l| l.emitter()) {
            let (centre, r, radiance) = match l.sun_disc(eye, scene.desc.camera.far) {
                Some(disc) => disc,
                None => {
                    let r = l.emitter_radius();
                    (l.position(), r, l.scaled_color() / (std::f32::consts::PI * r * r))
                }
            };
            let world = Mat4::from_scale_rotation_translation(Vec3::splat(r), glam::Quat::IDENTITY, centre);
            let radiance = radiance.to_array();
            let mut m = crate::material::MaterialDesc::default()
                .resolve("emitter", &AssetPath::File(Default::default()))
                .expect("no paths to resolve");
            m.albedo = [0.0; 3];
            m.roughness = 1.0;
            m.emissive = radiance;
            let key = MeshKey::Builtin(BuiltinMesh::Sphere, segments.min(64));
            // A light's own emitter casts nothing (in the reference too).
            items.push(PendingItem { casts_shadows: false, ..PendingItem::new(key, world, &m, true, Vec3::ZERO) });
        }
        if scene.desc.render.analytic_spheres {
            for item in items.iter_mut().filter(|i| matches!(i.mesh, MeshKey::Builtin(BuiltinMesh::Sphere, _))) {
                item.uniforms.analytic_sphere = 1.0;
            }
        }
        let (mut blended, mut out): (Vec<PendingItem>, Vec<PendingItem>) =
            items.into_iter().partition(|i| i.alpha == AlphaMode::Blend);
        blended.sort_by(|a, b| b.centre.distance_squared(eye).total_cmp(&a.centre.distance_squared(eye)));
        out.extend(blended);
        out
    }
}

/// A scene light as the lighting pass reads it.
pub fn gpu_light(l: &crate::scene::LightDesc) -> gpu_data::Light {
    use crate::scene::LightKind;
    let (cone_scale, cone_outer_versine) = l.cone_scale_versine();
    let light_size = match l.kind {
        LightKind::Point | LightKind::Spot => l.emitter_radius(),
        LightKind::Directional => (l.angular_diameter_deg() as f64 * 0.5).to_radians().tan() as f32,
    };
    gpu_data::Light {
        position: l.position().to_array(),
        range: l.range(),
        intensity: l.scaled_color().to_array(),
        kind: l.kind.shader_id(),
        direction: l.direction().to_array(),
        cone_scale,
        cone_outer_versine,
        shadow_layer: -1,
        light_size,
        range_window: l.range_window().shader_id(),
    }
}

fn frame_uniforms(
    scene: &Scene,
    view: &FrameView,
    lighting: &LightingBindings,
    shadow_layers: &[i32],
) -> Result<gpu_data::FrameUniforms, RenderError> {
    let d = &scene.desc;
    if d.lights.len() > MAX_LIGHTS {
        return Err(RenderError::TooManyLights(d.lights.len()));
    }
    let mut lights = [<gpu_data::Light as bytemuck::Zeroable>::zeroed(); MAX_LIGHTS];
    for (i, (dst, l)) in lights.iter_mut().zip(&d.lights).enumerate() {
        *dst = gpu_light(l);
        dst.shadow_layer = shadow_layers.get(i).copied().unwrap_or(-1);
    }
    Ok(gpu_data::FrameUniforms {
        clip_from_world: view.clip_from_world.to_cols_array_2d(),
        camera_position: d.camera.position,
        exposure: d.post.exposure_multiplier(),
        ambient: d.environment.ambient,
        light_count: d.lights.len() as u32,
        output_max: d.render.hdr_format.output_max(),
        environment_intensity: if lighting.specular_levels > 0 { d.environment.intensity() } else { 0.0 },
        specular_max_lod: lighting.specular_levels.saturating_sub(1) as f32,
        background_lod: d.environment.background_roughness * lighting.specular_levels.saturating_sub(1) as f32,
        lights,
        world_from_clip: view.clip_from_world.inverse().to_cols_array_2d(),
        environment_sh: lighting.sh,
        environment_rotation: {
            let (sin, cos) = d.environment.rotation_deg.to_radians().sin_cos();
            [cos, sin]
        },
        dfg_size: d.render.dfg_size as f32,
        time: d.render.time,
    })
}
