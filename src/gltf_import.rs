//! glTF 2.0 models: meshes, node hierarchy, materials, images, cameras and lights.
//!
//! A model is kept as glTF structures it: one [`ModelMesh`] per primitive (with its material)
//! and one [`ModelInstance`] per node that draws it, with the node's world transform (TRS or
//! matrix, composed down the hierarchy). Vertices stay in mesh space, so a mesh used by several
//! nodes is stored once.
//!
//! Attributes: POSITION, NORMAL, TANGENT, TEXCOORD_0 and COLOR_0. A primitive without normals
//! gets flat normals (the glTF specification requires flat shading then: each triangle gets its
//! own three vertices). A primitive without tangents whose material has a normal map gets
//! MikkTSpace tangents, as the specification asks; otherwise any vector perpendicular to the
//! normal (nothing reads it). Triangle lists, strips and fans are drawn; points and lines are
//! skipped with a warning.
//!
//! Every reference and byte range is checked before the `gltf` crate reads it (its validator
//! and readers index without bounds checks), so a malformed file is an error naming the file,
//! the mesh or node, and what is wrong, never a panic.

use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3};
use gltf::accessor::{DataType, Dimensions};

use crate::assets::AssetPath;
use crate::material::{AlphaMode, Channel, MapSlot, MapSource, Material, MaterialDesc, SamplerDesc, Wrap};
use crate::mesh::{Mesh, Vertex};

#[derive(Debug, Clone, thiserror::Error)]
#[error("{path}: {message}")]
pub struct GltfError {
    pub path: String,
    pub message: String,
}

/// Extensions whose meaning Kiln implements (or that need nothing from a renderer of this
/// kind); a file that *requires* any other is refused.
pub const SUPPORTED_EXTENSIONS: [&str; 3] =
    ["KHR_materials_emissive_strength", "KHR_texture_transform", "KHR_lights_punctual"];

/// One glTF primitive as a triangle mesh in its mesh's space.
#[derive(Debug, Clone)]
pub struct ModelMesh {
    /// `mesh `name` primitive i`, for messages.
    pub name: String,
    pub mesh: Mesh,
    /// Index into [`Model::materials`]; `None` is glTF's default material.
    pub material: Option<usize>,
}

/// A node drawing a mesh.
#[derive(Debug, Clone)]
pub struct ModelInstance {
    pub node: String,
    /// Index into [`Model::meshes`].
    pub mesh: usize,
    /// The node's transform composed with its ancestors': model space from mesh space.
    pub model_from_mesh: Mat4,
}

/// A perspective camera of the model, in model space.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelCamera {
    pub node: String,
    /// Model space from camera space; the camera looks down its −Z with +Y up.
    pub model_from_camera: Mat4,
    pub yfov_deg: f32,
    pub znear: f32,
    /// `None` is glTF's infinite projection.
    pub zfar: Option<f32>,
}

/// What a `KHR_lights_punctual` light is, with the spot's cone half-angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModelLightKind {
    Point,
    Spot { inner_cone_angle: f32, outer_cone_angle: f32 },
    Directional,
}

/// A `KHR_lights_punctual` light, in model space.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelLight {
    pub node: String,
    pub kind: ModelLightKind,
    pub position: Vec3,
    /// Where the light points: the node's −Z, unit length (spot and directional lights).
    pub direction: Vec3,
    pub color: [f32; 3],
    /// Candela (lm/sr) for point and spot lights, lux (lm/m²) for directional ones.
    pub intensity: f32,
    /// 0 when the light has no range.
    pub range: f32,
}

/// A loaded glTF file.
#[derive(Debug, Clone, Default)]
pub struct Model {
    pub meshes: Vec<ModelMesh>,
    pub instances: Vec<ModelInstance>,
    pub materials: Vec<Material>,
    /// The glTF name of each material, by index (`None` where it has none): the keys of a
    /// scene's per-material overrides.
    pub material_names: Vec<Option<String>>,
    /// Decoded images, by glTF image index; `None` for images no material samples.
    pub images: Vec<Option<image::DynamicImage>>,
    pub cameras: Vec<ModelCamera>,
    pub lights: Vec<ModelLight>,
    /// Point and line primitives that were skipped.
    pub skipped_primitives: Vec<String>,
    /// Files besides the model that it read (external buffers and images): a change to any of
    /// them invalidates the model.
    pub files: Vec<PathBuf>,
}

impl Model {
    /// Vertices over every mesh, each mesh counted once however many nodes draw it.
    pub fn vertex_count(&self) -> usize {
        self.meshes.iter().map(|m| m.mesh.vertices.len()).sum()
    }

    /// The material an instance draws with (glTF's default material when the primitive has none).
    pub fn material_of(&self, mesh: usize) -> Material {
        match self.meshes[mesh].material {
            Some(i) => self.materials[i].clone(),
            None => default_material(),
        }
    }
}

/// glTF's default material: white, fully metallic, fully rough (specification §3.9.6).
pub fn default_material() -> Material {
    let desc = MaterialDesc::default();
    let mut m = desc.resolve("glTF default material", &AssetPath::File(PathBuf::new())).expect("no paths to resolve");
    m.albedo = [1.0; 3];
    m.metallic = 1.0;
    m.roughness = 1.0;
    m.double_sided = false;
    m
}

fn any_perpendicular(n: Vec3) -> Vec3 {
    let helper = if n.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
    (helper - n * n.dot(helper)).normalize_or_zero()
}

fn mesh_name(root: &gltf::json::Root, index: usize) -> String {
    match root.meshes.get(index).and_then(|m| m.name.as_deref()) {
        Some(n) => format!("mesh `{n}`"),
        None => format!("mesh #{index}"),
    }
}

/// Checks the cross-references the `gltf` crate's own validator indexes without bounds checks
/// (it panics on an out-of-range index), and the required extensions. The first problem found
/// is the one reported, so the order of the steps is the order of the messages.
fn check_references(root: &gltf::json::Root) -> Result<(), String> {
    check_required_extensions(root)?;
    check_mesh_references(root)?;
    check_accessor_references(root)?;
    check_buffer_views(root)?;
    check_image_references(root)?;
    check_texture_references(root)?;
    check_material_references(root)?;
    check_node_references(root)?;
    check_skin_references(root)?;
    check_animation_references(root)?;
    check_scene_references(root)
}

/// `index` is one of the `len` items of `kind` that `what` may refer to.
fn in_range(what: String, index: usize, len: usize, kind: &str) -> Result<(), String> {
    if index < len { Ok(()) } else { Err(format!("{what} refers to {kind} {index}, but the file has {len}")) }
}

fn check_required_extensions(root: &gltf::json::Root) -> Result<(), String> {
    for ext in &root.extensions_required {
        if !SUPPORTED_EXTENSIONS.contains(&ext.as_str()) {
            let what = match ext.as_str() {
                "KHR_draco_mesh_compression" => " (Draco-compressed meshes)",
                "EXT_meshopt_compression" | "KHR_meshopt_compression" => " (meshoptimizer-compressed buffers)",
                "KHR_mesh_quantization" => " (quantised vertex attributes)",
                "KHR_texture_basisu" | "EXT_texture_webp" | "EXT_texture_avif" => {
                    " (an image format Kiln cannot decode)"
                }
                _ => "",
            };
            return Err(format!(
                "requires the extension `{ext}`{what}, which Kiln does not support (supported: {})",
                SUPPORTED_EXTENSIONS.join(", ")
            ));
        }
    }
    Ok(())
}

fn check_mesh_references(root: &gltf::json::Root) -> Result<(), String> {
    let (n_acc, n_mat) = (root.accessors.len(), root.materials.len());
    for (mi, mesh) in root.meshes.iter().enumerate() {
        let name = mesh_name(root, mi);
        for (pi, p) in mesh.primitives.iter().enumerate() {
            for (semantic, accessor) in &p.attributes {
                let s = match semantic {
                    gltf::json::validation::Checked::Valid(s) => s.to_string(),
                    gltf::json::validation::Checked::Invalid => "?".into(),
                };
                in_range(format!("{name} primitive {pi} attribute {s}"), accessor.value(), n_acc, "accessor")?;
            }
            if let Some(i) = &p.indices {
                in_range(format!("{name} primitive {pi} indices"), i.value(), n_acc, "accessor")?;
            }
            if let Some(m) = &p.material {
                in_range(format!("{name} primitive {pi} material"), m.value(), n_mat, "material")?;
            }
            for target in p.targets.iter().flatten() {
                for a in [&target.positions, &target.normals, &target.tangents].into_iter().flatten() {
                    in_range(format!("{name} primitive {pi} morph target"), a.value(), n_acc, "accessor")?;
                }
            }
        }
    }
    Ok(())
}

fn check_accessor_references(root: &gltf::json::Root) -> Result<(), String> {
    let n_views = root.buffer_views.len();
    for (ai, a) in root.accessors.iter().enumerate() {
        if let Some(v) = &a.buffer_view {
            in_range(format!("accessor {ai} bufferView"), v.value(), n_views, "bufferView")?;
        }
        if let Some(s) = &a.sparse {
            in_range(format!("accessor {ai} sparse indices"), s.indices.buffer_view.value(), n_views, "bufferView")?;
            in_range(format!("accessor {ai} sparse values"), s.values.buffer_view.value(), n_views, "bufferView")?;
        }
    }
    Ok(())
}

fn check_buffer_views(root: &gltf::json::Root) -> Result<(), String> {
    for (vi, v) in root.buffer_views.iter().enumerate() {
        in_range(format!("bufferView {vi} buffer"), v.buffer.value(), root.buffers.len(), "buffer")?;
        // glTF §5.11: a view lies within its buffer's byteLength (what an exporter carries over,
        // whatever bytes the URI happens to hold past it).
        let declared = root.buffers[v.buffer.value()].byte_length.0;
        let start = v.byte_offset.map_or(0, |o| o.0);
        let end = start.checked_add(v.byte_length.0);
        if end.is_none_or(|end| end > declared) {
            return Err(format!(
                "bufferView {vi} (bytes {start} to {}) runs past the byteLength {declared} of buffer {}",
                end.map_or("past 2^64".to_string(), |e| e.to_string()),
                v.buffer.value()
            ));
        }
    }
    Ok(())
}

fn check_image_references(root: &gltf::json::Root) -> Result<(), String> {
    for (ii, i) in root.images.iter().enumerate() {
        if let Some(v) = &i.buffer_view {
            in_range(format!("image {ii} bufferView"), v.value(), root.buffer_views.len(), "bufferView")?;
            if i.mime_type.is_none() {
                return Err(format!("image {ii} is stored in a bufferView but has no mimeType"));
            }
        } else if i.uri.is_none() {
            return Err(format!("image {ii} has neither a uri nor a bufferView"));
        }
    }
    Ok(())
}

fn check_texture_references(root: &gltf::json::Root) -> Result<(), String> {
    for (ti, t) in root.textures.iter().enumerate() {
        in_range(format!("texture {ti} source"), t.source.value(), root.images.len(), "image")?;
        if let Some(s) = &t.sampler {
            in_range(format!("texture {ti} sampler"), s.value(), root.samplers.len(), "sampler")?;
        }
    }
    Ok(())
}

fn check_material_references(root: &gltf::json::Root) -> Result<(), String> {
    for (mi, m) in root.materials.iter().enumerate() {
        let name = match &m.name {
            Some(n) => format!("material `{n}`"),
            None => format!("material #{mi}"),
        };
        let pbr = &m.pbr_metallic_roughness;
        let refs = [
            ("baseColorTexture", pbr.base_color_texture.as_ref().map(|t| t.index.value())),
            ("metallicRoughnessTexture", pbr.metallic_roughness_texture.as_ref().map(|t| t.index.value())),
            ("normalTexture", m.normal_texture.as_ref().map(|t| t.index.value())),
            ("occlusionTexture", m.occlusion_texture.as_ref().map(|t| t.index.value())),
            ("emissiveTexture", m.emissive_texture.as_ref().map(|t| t.index.value())),
        ];
        for (slot, index) in refs {
            if let Some(i) = index {
                in_range(format!("{name} {slot}"), i, root.textures.len(), "texture")?;
            }
        }
    }
    Ok(())
}

fn check_node_references(root: &gltf::json::Root) -> Result<(), String> {
    let lights = root.extensions.as_ref().and_then(|e| e.khr_lights_punctual.as_ref()).map_or(0, |l| l.lights.len());
    for (ni, n) in root.nodes.iter().enumerate() {
        if let Some(m) = &n.mesh {
            in_range(format!("node {ni} mesh"), m.value(), root.meshes.len(), "mesh")?;
        }
        if let Some(c) = &n.camera {
            in_range(format!("node {ni} camera"), c.value(), root.cameras.len(), "camera")?;
        }
        if let Some(s) = &n.skin {
            in_range(format!("node {ni} skin"), s.value(), root.skins.len(), "skin")?;
        }
        if let Some(l) = n.extensions.as_ref().and_then(|e| e.khr_lights_punctual.as_ref()) {
            in_range(format!("node {ni} KHR_lights_punctual light"), l.light.value(), lights, "light")?;
        }
        for c in n.children.iter().flatten() {
            in_range(format!("node {ni} child"), c.value(), root.nodes.len(), "node")?;
        }
    }
    Ok(())
}

fn check_skin_references(root: &gltf::json::Root) -> Result<(), String> {
    for (si, s) in root.skins.iter().enumerate() {
        for j in &s.joints {
            in_range(format!("skin {si} joint"), j.value(), root.nodes.len(), "node")?;
        }
        if let Some(a) = &s.inverse_bind_matrices {
            in_range(format!("skin {si} inverseBindMatrices"), a.value(), root.accessors.len(), "accessor")?;
        }
    }
    Ok(())
}

fn check_animation_references(root: &gltf::json::Root) -> Result<(), String> {
    let n_acc = root.accessors.len();
    for (ai, a) in root.animations.iter().enumerate() {
        for s in &a.samplers {
            in_range(format!("animation {ai} sampler input"), s.input.value(), n_acc, "accessor")?;
            in_range(format!("animation {ai} sampler output"), s.output.value(), n_acc, "accessor")?;
        }
        for c in &a.channels {
            in_range(format!("animation {ai} channel sampler"), c.sampler.value(), a.samplers.len(), "sampler")?;
            in_range(format!("animation {ai} channel target"), c.target.node.value(), root.nodes.len(), "node")?;
        }
    }
    Ok(())
}

fn check_scene_references(root: &gltf::json::Root) -> Result<(), String> {
    if let Some(s) = &root.scene {
        in_range("the default scene".into(), s.value(), root.scenes.len(), "scene")?;
    }
    for (si, s) in root.scenes.iter().enumerate() {
        for n in &s.nodes {
            in_range(format!("scene {si} node"), n.value(), root.nodes.len(), "node")?;
        }
    }
    Ok(())
}

fn component_size(t: DataType) -> usize {
    match t {
        DataType::I8 | DataType::U8 => 1,
        DataType::I16 | DataType::U16 => 2,
        DataType::U32 | DataType::F32 => 4,
    }
}

fn component_count(d: Dimensions) -> usize {
    match d {
        Dimensions::Scalar => 1,
        Dimensions::Vec2 => 2,
        Dimensions::Vec3 => 3,
        Dimensions::Vec4 | Dimensions::Mat2 => 4,
        Dimensions::Mat3 => 9,
        Dimensions::Mat4 => 16,
    }
}

/// Every byte range an accessor or image reads lies inside its buffer.
fn check_ranges(doc: &gltf::Document, buffers: &[Vec<u8>]) -> Result<(), String> {
    let view_ok = |v: &gltf::buffer::View| -> Result<(), String> {
        let len = buffers[v.buffer().index()].len();
        if v.offset().checked_add(v.length()).is_none_or(|end| end > len) {
            return Err(format!(
                "bufferView {} spans bytes {}..{} of buffer {}, which holds {len} bytes",
                v.index(),
                v.offset(),
                v.offset().saturating_add(v.length()),
                v.buffer().index()
            ));
        }
        Ok(())
    };
    for v in doc.views() {
        view_ok(&v)?;
    }
    // Sparse accessors and accessors without a bufferView take their size from `count` alone,
    // so a few bytes of JSON can ask for any amount of memory: add up what reading every
    // accessor would allocate before reading any.
    let accessor_bytes = doc.accessors().fold(0u64, |sum, a| {
        let elem = (component_size(a.data_type()) * component_count(a.dimensions())) as u64;
        sum.saturating_add(elem.saturating_mul(a.count() as u64))
    });
    let limit = crate::limits::memory_limit();
    if accessor_bytes > limit {
        return Err(format!(
            "the accessors add up to {}, over the memory limit of {} (raise it with --memory-limit)",
            crate::limits::show(accessor_bytes),
            crate::limits::show(limit)
        ));
    }
    for a in doc.accessors() {
        // The specification's minimum; gltf's reader computes `count - 1` unchecked.
        if a.count() == 0 {
            return Err(format!("accessor {} has count 0; glTF requires at least 1", a.index()));
        }
        if a.sparse().is_some_and(|s| s.count() == 0) {
            return Err(format!("accessor {}: its sparse count is 0; glTF requires at least 1", a.index()));
        }
        let elem = component_size(a.data_type()) * component_count(a.dimensions());
        if let Some(v) = a.view() {
            let stride = v.stride().unwrap_or(elem);
            if stride < elem {
                return Err(format!(
                    "accessor {}: bufferView {} has byteStride {stride}, less than the {elem}-byte element",
                    a.index(),
                    v.index()
                ));
            }
            let need = if a.count() == 0 {
                0
            } else {
                a.offset().saturating_add(stride.saturating_mul(a.count() - 1)).saturating_add(elem)
            };
            if need > v.length() {
                return Err(format!(
                    "accessor {} needs {need} bytes of bufferView {}, which has {}",
                    a.index(),
                    v.index(),
                    v.length()
                ));
            }
        }
        if let Some(s) = a.sparse() {
            let idx_size: usize = match s.indices().index_type() {
                gltf::accessor::sparse::IndexType::U8 => 1,
                gltf::accessor::sparse::IndexType::U16 => 2,
                gltf::accessor::sparse::IndexType::U32 => 4,
            };
            let iv = s.indices().view();
            if s.indices().offset().saturating_add(idx_size.saturating_mul(s.count())) > iv.length() {
                return Err(format!("accessor {}: sparse indices overrun bufferView {}", a.index(), iv.index()));
            }
            let vv = s.values().view();
            if s.values().offset().saturating_add(elem.saturating_mul(s.count())) > vv.length() {
                return Err(format!("accessor {}: sparse values overrun bufferView {}", a.index(), vv.index()));
            }
        }
    }
    Ok(())
}

fn type_name(a: &gltf::Accessor) -> String {
    let t = match a.data_type() {
        DataType::I8 => "BYTE",
        DataType::U8 => "UNSIGNED_BYTE",
        DataType::I16 => "SHORT",
        DataType::U16 => "UNSIGNED_SHORT",
        DataType::U32 => "UNSIGNED_INT",
        DataType::F32 => "FLOAT",
    };
    let d = match a.dimensions() {
        Dimensions::Scalar => "SCALAR",
        Dimensions::Vec2 => "VEC2",
        Dimensions::Vec3 => "VEC3",
        Dimensions::Vec4 => "VEC4",
        Dimensions::Mat2 => "MAT2",
        Dimensions::Mat3 => "MAT3",
        Dimensions::Mat4 => "MAT4",
    };
    format!("{d} of {}{t}", if a.normalized() { "normalized " } else { "" })
}

/// The accessor types the specification allows for each attribute we read (§3.7.2.1).
fn check_attribute_types(prim: &gltf::Primitive, what: &str) -> Result<(), String> {
    use gltf::Semantic;
    let float_or_norm = |a: &gltf::Accessor| {
        a.data_type() == DataType::F32 || (a.normalized() && matches!(a.data_type(), DataType::U8 | DataType::U16))
    };
    for (semantic, a) in prim.attributes() {
        let (ok, want) = match &semantic {
            Semantic::Positions | Semantic::Normals => {
                (a.dimensions() == Dimensions::Vec3 && a.data_type() == DataType::F32, "VEC3 of FLOAT")
            }
            Semantic::Tangents => {
                (a.dimensions() == Dimensions::Vec4 && a.data_type() == DataType::F32, "VEC4 of FLOAT")
            }
            Semantic::TexCoords(0) => (
                a.dimensions() == Dimensions::Vec2 && float_or_norm(&a),
                "VEC2 of FLOAT, normalized UNSIGNED_BYTE or normalized UNSIGNED_SHORT",
            ),
            Semantic::Colors(0) => (
                matches!(a.dimensions(), Dimensions::Vec3 | Dimensions::Vec4) && float_or_norm(&a),
                "VEC3 or VEC4 of FLOAT, normalized UNSIGNED_BYTE or normalized UNSIGNED_SHORT",
            ),
            _ => (true, ""),
        };
        if !ok {
            return Err(format!(
                "{what}: attribute {semantic:?} (accessor {}) is {}; it must be {want}",
                a.index(),
                type_name(&a)
            ));
        }
    }
    if let Some(a) = prim.indices() {
        let ok = a.dimensions() == Dimensions::Scalar
            && matches!(a.data_type(), DataType::U8 | DataType::U16 | DataType::U32);
        if !ok {
            return Err(format!(
                "{what}: indices (accessor {}) are {}; they must be SCALAR of UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT",
                a.index(),
                type_name(&a)
            ));
        }
    }
    Ok(())
}

fn wrap(mode: gltf::texture::WrappingMode) -> Wrap {
    match mode {
        gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
        gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
    }
}

fn sampler_desc(s: &gltf::texture::Sampler) -> SamplerDesc {
    use gltf::texture::{MagFilter, MinFilter};
    let min = s.min_filter();
    SamplerDesc {
        wrap_u: wrap(s.wrap_s()),
        wrap_v: wrap(s.wrap_t()),
        mag_nearest: s.mag_filter() == Some(MagFilter::Nearest),
        min_nearest: matches!(
            min,
            Some(MinFilter::Nearest | MinFilter::NearestMipmapNearest | MinFilter::NearestMipmapLinear)
        ),
        mip_nearest: matches!(min, Some(MinFilter::NearestMipmapNearest | MinFilter::LinearMipmapNearest)),
    }
}

/// A glTF material as Kiln's: factors, maps by image, sampler and texture transform of the
/// first map (Kiln applies one sampler and one UV transform per material).
fn convert_material(m: &gltf::Material, model: &AssetPath, warnings: &mut Vec<String>) -> Material {
    let name = m.name().map(str::to_string).unwrap_or_else(|| format!("material #{}", m.index().unwrap_or(0)));
    let mut out = default_material();
    out.name = name.clone();
    out.base = model.parent();
    out.desc.name = Some(name.clone());
    let pbr = m.pbr_metallic_roughness();
    let [r, g, b, a] = pbr.base_color_factor();
    out.albedo = [r, g, b];
    out.alpha = a;
    out.metallic = pbr.metallic_factor();
    out.roughness = pbr.roughness_factor();
    out.emissive = m.emissive_factor().map(|c| c * m.emissive_strength().unwrap_or(1.0));
    out.alpha_mode = match m.alpha_mode() {
        gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
        gltf::material::AlphaMode::Mask => AlphaMode::Mask,
        gltf::material::AlphaMode::Blend => AlphaMode::Blend,
    };
    out.alpha_cutoff = m.alpha_cutoff().unwrap_or(0.5);
    out.double_sided = m.double_sided();
    let source = |t: &gltf::Texture| MapSource::Gltf { model: model.clone(), image: t.source().index() };
    let mut first: Option<(gltf::texture::Sampler, Option<gltf::texture::TextureTransform>)> = None;
    let mut note = |slot: &str, tex_coord: u32| {
        if tex_coord != 0 {
            warnings.push(format!(
                "material `{name}` {slot} uses TEXCOORD_{tex_coord}; Kiln samples every map with TEXCOORD_0"
            ));
        }
    };
    if let Some(info) = pbr.base_color_texture() {
        note("baseColorTexture", info.tex_coord());
        out.maps.push((MapSlot::Albedo, source(&info.texture())));
        first.get_or_insert((info.texture().sampler(), info.texture_transform()));
    }
    if let Some(info) = pbr.metallic_roughness_texture() {
        note("metallicRoughnessTexture", info.tex_coord());
        // One texture, two slots: roughness in G, metallic in B (glTF §3.9.2).
        out.maps.push((MapSlot::Roughness, source(&info.texture())));
        out.maps.push((MapSlot::Metallic, source(&info.texture())));
        out.roughness_channel = Channel::G;
        out.metallic_channel = Channel::B;
        first.get_or_insert((info.texture().sampler(), info.texture_transform()));
    }
    if let Some(n) = m.normal_texture() {
        note("normalTexture", n.tex_coord());
        out.maps.push((MapSlot::Normal, source(&n.texture())));
        out.normal_scale = n.scale();
        first.get_or_insert((n.texture().sampler(), None));
    }
    if let Some(o) = m.occlusion_texture() {
        note("occlusionTexture", o.tex_coord());
        out.maps.push((MapSlot::Occlusion, source(&o.texture())));
        out.occlusion_strength = o.strength();
        out.occlusion_channel = Channel::R;
        first.get_or_insert((o.texture().sampler(), None));
    }
    if let Some(info) = m.emissive_texture() {
        note("emissiveTexture", info.tex_coord());
        out.maps.push((MapSlot::Emissive, source(&info.texture())));
        first.get_or_insert((info.texture().sampler(), info.texture_transform()));
    }
    if let Some((sampler, transform)) = first {
        out.sampler = sampler_desc(&sampler);
        if let Some(t) = transform {
            out.uv_offset = t.offset();
            out.uv_rotation = t.rotation();
            out.uv_scale = t.scale();
        }
    }
    out.maps.sort_by_key(|(s, _)| *s);
    out
}

/// Reads `uri` (a data URI or a path relative to `base`), with a message naming it; a file read
/// is added to `files`.
fn read_uri(uri: &str, base: Option<&Path>, what: &str, files: &mut Vec<PathBuf>) -> Result<Vec<u8>, String> {
    if !uri.starts_with("data:") {
        let Some(base) = base else {
            return Err(format!("{what} names the file `{uri}`, but the model is not on disk to resolve it against"));
        };
        let decoded = uri.replace("%20", " ");
        let file = base.join(&decoded);
        if !file.is_file() {
            return Err(format!("{what} `{uri}` not found (looked for {})", file.display()));
        }
        files.push(file.clone());
        return std::fs::read(&file).map_err(|e| format!("{what} `{uri}`: {e}"));
    }
    gltf::buffer::Data::from_source(gltf::buffer::Source::Uri(uri), base.or(Some(Path::new("."))))
        .map(|d| d.0)
        .map_err(|e| format!("{what}: invalid data URI: {e}"))
}

fn triangles(mode: gltf::mesh::Mode, indices: &[u32]) -> Option<Vec<u32>> {
    use gltf::mesh::Mode;
    Some(match mode {
        Mode::Triangles => indices.chunks_exact(3).flatten().copied().collect(),
        Mode::TriangleStrip => (0..indices.len().saturating_sub(2))
            .flat_map(|i| {
                let (a, b, c) = (indices[i], indices[i + 1], indices[i + 2]);
                if i % 2 == 0 { [a, b, c] } else { [b, a, c] }
            })
            .collect(),
        Mode::TriangleFan => {
            (1..indices.len().saturating_sub(1)).flat_map(|i| [indices[0], indices[i], indices[i + 1]]).collect()
        }
        _ => return None,
    })
}

/// A file's glTF JSON and, for a `.glb`, its binary chunk; a `.gltf` is JSON as it stands.
pub fn split_glb(bytes: Vec<u8>) -> Result<(Vec<u8>, Option<Vec<u8>>), String> {
    if !bytes.starts_with(b"glTF") {
        return Ok((bytes, None));
    }
    // gltf's reader subtracts the header's 12 bytes from the declared length unchecked.
    if let Some(declared) = bytes.get(8..12).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        && declared < 12
    {
        return Err(format!(
            "not a valid .glb: the header declares a length of {declared} bytes, less than the header's own 12"
        ));
    }
    let glb = gltf::Glb::from_slice(&bytes).map_err(|e| match e {
        gltf::Error::Binary(gltf::binary::Error::Length { length, length_read }) => {
            format!("truncated .glb: the header declares {length} bytes, the file has {length_read}")
        }
        gltf::Error::Binary(gltf::binary::Error::ChunkLength { ty, length, length_read }) => {
            format!("truncated .glb: the {ty:?} chunk declares {length} bytes, only {length_read} follow")
        }
        other => format!("not a valid .glb: {other}"),
    })?;
    Ok((glb.json.into_owned(), glb.bin.map(|b| b.into_owned())))
}

/// Refuses a number beyond what glTF's 32-bit floats hold (it rounds to ±∞ as an f32), which the parser
/// would read as infinity, naming its JSON path (`materials[0].pbrMetallicRoughness.roughnessFactor`).
/// `extras` are the author's own JSON and are not read as floats, so they may hold any number.
pub fn check_float_range(json: &[u8]) -> Result<(), String> {
    fn walk(v: &serde_json::Value, at: &mut Vec<String>) -> Option<String> {
        match v {
            serde_json::Value::Number(n) => {
                // What the parser does with it: a float read as f32 (integers never come near).
                let x = n.as_f64()?;
                (x as f32).is_infinite().then(|| n.to_string())
            }
            serde_json::Value::Array(items) => items.iter().enumerate().find_map(|(i, x)| {
                at.push(format!("[{i}]"));
                let found = walk(x, at);
                if found.is_none() {
                    at.pop();
                }
                found
            }),
            serde_json::Value::Object(fields) => fields.iter().filter(|(k, _)| *k != "extras").find_map(|(k, x)| {
                at.push(k.clone());
                let found = walk(x, at);
                if found.is_none() {
                    at.pop();
                }
                found
            }),
            _ => None,
        }
    }
    // JSON that does not parse is the parser's to report.
    let Ok(value) = serde_json::from_slice::<serde_json::Value>(json) else { return Ok(()) };
    let mut at = Vec::new();
    match walk(&value, &mut at) {
        None => Ok(()),
        Some(number) => {
            let path = at.iter().fold(String::new(), |s, k| {
                if k.starts_with('[') || s.is_empty() { format!("{s}{k}") } else { format!("{s}.{k}") }
            });
            Err(format!(
                "{path} is {number}, beyond what glTF's 32-bit floats hold (it would be read as infinity); give it a finite value"
            ))
        }
    }
}

/// The names of a glTF file's materials, by index (`None` where a material has none), read
/// from its JSON alone: what a scene's per-material overrides are checked against.
pub fn material_names(path: &AssetPath) -> Result<Vec<Option<String>>, GltfError> {
    let display = path.display_path().display().to_string();
    let err = |message: String| GltfError { path: display.clone(), message };
    let bytes = path.read_bytes().map_err(|e| err(e.to_string()))?;
    let (json, _) = split_glb(bytes).map_err(err)?;
    let root: gltf::json::Root =
        gltf::json::deserialize::from_slice(&json).map_err(|e| err(format!("invalid glTF JSON: {e}")))?;
    Ok(root.materials.iter().map(|m| m.name.clone()).collect())
}

/// Loads a glTF file: every mesh of its default scene (or its first scene), its materials and
/// the images they sample, its cameras and point lights.
pub fn load_model(path: &AssetPath) -> Result<Model, GltfError> {
    let display = path.display_path().display().to_string();
    let err = |message: String| GltfError { path: display.clone(), message };
    let bytes = path.read_bytes().map_err(|e| match e {
        crate::assets::AssetError::NotFound { .. } | crate::assets::AssetError::NotBuiltin { .. } => {
            err("not found".into())
        }
        other => err(other.to_string()),
    })?;
    let base_dir: Option<PathBuf> = path.disk_path().map(|p| p.parent().map(Path::to_path_buf).unwrap_or_default());
    let (json, blob) = split_glb(bytes).map_err(err)?;
    let root: gltf::json::Root =
        gltf::json::deserialize::from_slice(&json).map_err(|e| err(format!("invalid glTF JSON: {e}")))?;
    check_float_range(&json).map_err(err)?;
    check_references(&root).map_err(err)?;
    let doc = gltf::Document::from_json(root.clone()).map_err(|e| err(e.to_string()))?;

    let mut files = Vec::new();
    let buffers = read_buffers(&doc, blob, base_dir.as_deref(), &mut files).map_err(err)?;
    check_ranges(&doc, &buffers).map_err(err)?;

    let mut warnings = Vec::new();
    let materials: Vec<Material> = doc.materials().map(|m| convert_material(&m, path, &mut warnings)).collect();
    let images = decode_sampled_images(&doc, &buffers, base_dir.as_deref(), &mut files).map_err(err)?;

    let scene =
        doc.default_scene().or_else(|| doc.scenes().next()).ok_or_else(|| err("the file has no scene".into()))?;
    let material_names = doc.materials().map(|m| m.name().map(str::to_string)).collect();
    let mut model = Model { materials, material_names, images, files, ..Default::default() };
    add_scene_nodes(&doc, &root, &scene, &buffers, &mut model).map_err(err)?;
    for w in warnings.iter().chain(&model.skipped_primitives) {
        log::warn!("{display}: {w}");
    }
    if model.instances.is_empty() {
        return Err(err("the scene holds no triangles".into()));
    }
    Ok(model)
}

/// Every buffer's bytes, in order: the .glb's binary chunk (`blob`), or what its URI names (a
/// file read is added to `files`). A buffer shorter than its byteLength is refused.
fn read_buffers(
    doc: &gltf::Document,
    mut blob: Option<Vec<u8>>,
    base_dir: Option<&Path>,
    files: &mut Vec<PathBuf>,
) -> Result<Vec<Vec<u8>>, String> {
    let mut buffers = Vec::new();
    for b in doc.buffers() {
        let what = format!("buffer {}", b.index());
        let data = match b.source() {
            gltf::buffer::Source::Bin => {
                blob.take().ok_or_else(|| format!("{what} refers to the .glb's binary chunk, but the file has none"))?
            }
            gltf::buffer::Source::Uri(uri) => read_uri(uri, base_dir, &what, files)?,
        };
        if data.len() < b.length() {
            return Err(format!(
                "{what} holds {} bytes but declares byteLength {} (truncated?)",
                data.len(),
                b.length()
            ));
        }
        buffers.push(data);
    }
    Ok(buffers)
}

/// The images, by index, decoded: only those a material samples (decoding is the cost of a
/// large model), each once; the others are `None`.
fn decode_sampled_images(
    doc: &gltf::Document,
    buffers: &[Vec<u8>],
    base_dir: Option<&Path>,
    files: &mut Vec<PathBuf>,
) -> Result<Vec<Option<image::DynamicImage>>, String> {
    let mut images: Vec<Option<image::DynamicImage>> = vec![None; doc.images().len()];
    for m in doc.materials() {
        let pbr = m.pbr_metallic_roughness();
        let used = [
            ("baseColorTexture", pbr.base_color_texture().map(|t| t.texture())),
            ("metallicRoughnessTexture", pbr.metallic_roughness_texture().map(|t| t.texture())),
            ("normalTexture", m.normal_texture().map(|t| t.texture())),
            ("occlusionTexture", m.occlusion_texture().map(|t| t.texture())),
            ("emissiveTexture", m.emissive_texture().map(|t| t.texture())),
        ];
        for (slot, tex) in used {
            let Some(tex) = tex else { continue };
            let image = tex.source();
            if images[image.index()].is_some() {
                continue;
            }
            let mname = m.name().map(|n| format!("`{n}`")).unwrap_or_else(|| format!("#{}", m.index().unwrap_or(0)));
            let what = format!("image {} (the {slot} of material {mname})", image.index());
            let encoded: Vec<u8> = match image.source() {
                gltf::image::Source::View { view, .. } => {
                    buffers[view.buffer().index()][view.offset()..view.offset() + view.length()].to_vec()
                }
                gltf::image::Source::Uri { uri, .. } => read_uri(uri, base_dir, &what, files)?,
            };
            let decoded = crate::map_image::decode(&encoded).map_err(|e| format!("{what}: {e}"))?;
            images[image.index()] = Some(decoded);
        }
    }
    Ok(images)
}

/// Walks `scene`'s node hierarchy and adds what its nodes hold to `model`: perspective cameras,
/// point lights, and an instance of each triangle primitive (each primitive built once,
/// however many nodes use it).
fn add_scene_nodes(
    doc: &gltf::Document,
    root: &gltf::json::Root,
    scene: &gltf::Scene,
    buffers: &[Vec<u8>],
    model: &mut Model,
) -> Result<(), String> {
    // (mesh index, primitive index) -> index into model.meshes
    let mut built: std::collections::HashMap<(usize, usize), usize> = Default::default();
    // Depth first in file order (the stack is filled in reverse), so "the first camera" and the
    // draw order follow the file.
    let mut stack: Vec<(gltf::Node, Mat4)> = scene.nodes().map(|n| (n, Mat4::IDENTITY)).collect();
    stack.reverse();
    let mut visited = 0usize;
    while let Some((node, parent)) = stack.pop() {
        visited += 1;
        if visited > doc.nodes().len() * 4 + 16 {
            return Err("the node hierarchy has a cycle".into());
        }
        let node_name = match node.name() {
            Some(n) => format!("node `{n}`"),
            None => format!("node #{}", node.index()),
        };
        let local = Mat4::from_cols_array_2d(&node.transform().matrix());
        if !local.is_finite() {
            return Err(format!("{node_name} has a non-finite transform"));
        }
        let world = parent * local;
        let children: Vec<gltf::Node> = node.children().collect();
        for child in children.into_iter().rev() {
            stack.push((child, world));
        }
        add_camera_and_light(&node, &node_name, world, model);
        if let Some(m) = node.mesh() {
            add_mesh_instances(&m, &node_name, world, root, buffers, &mut built, model)?;
        }
    }
    Ok(())
}

/// `node`'s perspective camera and light, if it has them, placed at `world`.
fn add_camera_and_light(node: &gltf::Node, node_name: &str, world: Mat4, model: &mut Model) {
    if let Some(cam) = node.camera()
        && let gltf::camera::Projection::Perspective(p) = cam.projection()
    {
        model.cameras.push(ModelCamera {
            node: node_name.to_string(),
            model_from_camera: world,
            yfov_deg: p.yfov().to_degrees(),
            znear: p.znear(),
            zfar: p.zfar(),
        });
    }
    if let Some(light) = node.light() {
        let kind = match light.kind() {
            gltf::khr_lights_punctual::Kind::Point => ModelLightKind::Point,
            gltf::khr_lights_punctual::Kind::Spot { inner_cone_angle, outer_cone_angle } => {
                ModelLightKind::Spot { inner_cone_angle, outer_cone_angle }
            }
            gltf::khr_lights_punctual::Kind::Directional => ModelLightKind::Directional,
        };
        model.lights.push(ModelLight {
            node: node_name.to_string(),
            kind,
            position: world.transform_point3(Vec3::ZERO),
            direction: world.transform_vector3(Vec3::NEG_Z).try_normalize().unwrap_or(Vec3::NEG_Z),
            color: light.color(),
            intensity: light.intensity(),
            range: light.range().unwrap_or(0.0),
        });
    }
}

/// An instance at `world` of each triangle primitive of mesh `m`, building the primitive the
/// first time a node uses it (`built` remembers which); points and lines are listed as skipped.
fn add_mesh_instances(
    m: &gltf::Mesh,
    node_name: &str,
    world: Mat4,
    root: &gltf::json::Root,
    buffers: &[Vec<u8>],
    built: &mut std::collections::HashMap<(usize, usize), usize>,
    model: &mut Model,
) -> Result<(), String> {
    for prim in m.primitives() {
        let key = (m.index(), prim.index());
        let index = match built.get(&key) {
            Some(i) => *i,
            None => {
                let what = format!("{} primitive {} (used by {node_name})", mesh_name(root, m.index()), prim.index());
                let Some(mesh) = build_primitive(&prim, buffers, &model.materials, &what)? else {
                    model.skipped_primitives.push(format!("{what}: mode {:?}", prim.mode()));
                    continue;
                };
                model.meshes.push(ModelMesh {
                    name: format!("{} primitive {}", mesh_name(root, m.index()), prim.index()),
                    mesh,
                    material: prim.material().index(),
                });
                built.insert(key, model.meshes.len() - 1);
                model.meshes.len() - 1
            }
        };
        model.instances.push(ModelInstance { node: node_name.to_string(), mesh: index, model_from_mesh: world });
    }
    Ok(())
}

/// One primitive as a triangle mesh, or `None` for points and lines.
fn build_primitive(
    prim: &gltf::Primitive,
    buffers: &[Vec<u8>],
    materials: &[Material],
    what: &str,
) -> Result<Option<Mesh>, String> {
    check_attribute_types(prim, what)?;
    let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d[..]));
    let positions: Vec<[f32; 3]> =
        reader.read_positions().ok_or_else(|| format!("{what} has no POSITION attribute"))?.collect();
    let count = positions.len();
    let listed: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..count as u32).collect(),
    };
    if let Some(bad) = listed.iter().find(|&&i| i as usize >= count) {
        return Err(format!("{what}: index {bad} is out of range ({count} vertices)"));
    }
    let Some(indices) = triangles(prim.mode(), &listed) else { return Ok(None) };
    let normals: Option<Vec<[f32; 3]>> = reader.read_normals().map(|n| n.collect());
    let tangents: Option<Vec<[f32; 4]>> = reader.read_tangents().map(|t| t.collect());
    let uvs: Option<Vec<[f32; 2]>> = reader.read_tex_coords(0).map(|t| t.into_f32().collect());
    let colors: Option<Vec<[f32; 4]>> = reader.read_colors(0).map(|c| c.into_rgba_f32().collect());
    for (name, len) in [
        ("NORMAL", normals.as_ref().map(Vec::len)),
        ("TANGENT", tangents.as_ref().map(Vec::len)),
        ("TEXCOORD_0", uvs.as_ref().map(Vec::len)),
        ("COLOR_0", colors.as_ref().map(Vec::len)),
    ] {
        if let Some(len) = len
            && len != count
        {
            return Err(format!("{what}: {name} has {len} elements but POSITION has {count}"));
        }
    }
    let vertex = |i: usize| Vertex {
        position: positions[i],
        normal: normals.as_ref().map_or([0.0, 1.0, 0.0], |n| n[i]),
        tangent: tangents.as_ref().map_or([0.0; 4], |t| t[i]),
        uv: uvs.as_ref().map_or([0.0; 2], |u| u[i]),
        color: colors.as_ref().map_or([1.0; 4], |c| c[i]),
    };
    let mut mesh = Mesh::default();
    if normals.is_some() {
        mesh.vertices = (0..count).map(vertex).collect();
        mesh.indices = indices;
    } else {
        // Flat shading: every triangle gets its own vertices and its face normal.
        for tri in indices.chunks_exact(3) {
            let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| Vec3::from(positions[i as usize]));
            let n = (b - a).cross(c - a).normalize_or_zero();
            let n = if n == Vec3::ZERO { Vec3::Y } else { n };
            let base = mesh.vertices.len() as u32;
            for &i in tri {
                let mut v = vertex(i as usize);
                v.normal = n.into();
                mesh.vertices.push(v);
            }
            mesh.indices.extend_from_slice(&[base, base + 1, base + 2]);
        }
    }
    for v in &mut mesh.vertices {
        let n = Vec3::from(v.normal).normalize_or_zero();
        v.normal = if n == Vec3::ZERO { [0.0, 1.0, 0.0] } else { n.into() };
    }
    let normal_mapped = prim
        .material()
        .index()
        .and_then(|i| materials.get(i))
        .is_some_and(|m| m.maps.iter().any(|(s, _)| *s == MapSlot::Normal));
    if tangents.is_none() {
        if normal_mapped && uvs.is_some() {
            mesh.generate_tangents();
        } else {
            for v in &mut mesh.vertices {
                let t = any_perpendicular(Vec3::from(v.normal));
                v.tangent = [t.x, t.y, t.z, 1.0];
            }
        }
    }
    Ok(Some(mesh))
}
