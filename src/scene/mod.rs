//! Scene files: camera, environment, point lights, objects and the frame's settings.
//!
//! The TOML format is a public interface (see README.md, "Scene format"). Loading applies
//! `--set` overrides, checks every number, resolves paths and loads materials, and reports the
//! first problem with the file, line and key. The result is plain data: the renderer reads a
//! [`Scene`] and never the TOML.

pub mod framing;

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use glam::{EulerRot, Mat4, Quat, Vec3};
use serde::{Deserialize, Serialize};

use crate::assets::{AssetError, AssetPath, DEFAULT_SCENE};
use crate::material::overrides::{MapOverride as MaterialOverrideMap, MaterialOverride, MaterialPatch};
use crate::material::{Material, MaterialDesc, MaterialError, load_material};
use crate::settings::{BloomSettings, BrdfModel, PostSettings, RenderSettings, ShaftsSettings};
use crate::shaders::user::UserPostShader;
use crate::toml_doc::{DocError, Override, TomlDoc};

/// `[camera]`: a pinhole camera looking from `position` at `target`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraDesc {
    /// World-space position, metres (default: [0, 0, 4]).
    pub position: [f32; 3],
    /// World-space point the camera looks at (default: origin).
    pub target: [f32; 3],
    /// World-space up direction (default: +Y). Must not be parallel to the view direction.
    pub up: [f32; 3],
    /// Vertical field of view, degrees (default: 30). Valid range: (0, 180).
    pub fov_y_deg: f32,
    /// Near clip distance, metres (default: 0.05). Must be > 0.
    pub near: f32,
    /// Far clip distance, metres (default: 100). Must be > near.
    pub far: f32,
    /// Frame the scene (default: false): on load, position, target, up, near and far are
    /// replaced by a camera that looks at the bounds of every object from `view`, and near and
    /// far follow their size (src/scene/framing.rs). A render's settings.toml records the
    /// result with `frame = false`, so it reproduces.
    pub frame: bool,
    /// Where a framed camera looks from (default: `three_quarter`). Valid: front, back, left,
    /// right, top, three_quarter.
    pub view: framing::CameraView,
}

impl Default for CameraDesc {
    fn default() -> Self {
        CameraDesc {
            position: [0.0, 0.0, 4.0],
            target: [0.0; 3],
            up: [0.0, 1.0, 0.0],
            fov_y_deg: 30.0,
            near: 0.05,
            far: 100.0,
            frame: false,
            view: framing::CameraView::ThreeQuarter,
        }
    }
}

impl CameraDesc {
    /// A glTF model's camera, placed by `world_from_model`. glTF's infinite projection gets a
    /// far plane of 1000 m.
    pub fn from_model(cam: &crate::gltf_import::ModelCamera, world_from_model: Mat4) -> Self {
        let world = world_from_model * cam.model_from_camera;
        let (_, rotation, translation): (Vec3, Quat, Vec3) = world.to_scale_rotation_translation();
        let forward = rotation * Vec3::NEG_Z;
        CameraDesc {
            position: translation.into(),
            target: (translation + forward).into(),
            up: (rotation * Vec3::Y).into(),
            fov_y_deg: cam.yfov_deg,
            near: cam.znear,
            far: cam.zfar.unwrap_or(1000.0),
            frame: false,
            view: framing::CameraView::default(),
        }
    }

    /// Right-handed view matrix: the camera looks down −Z of view space, +X is image right.
    pub fn view_from_world(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(Vec3::from(self.position), Vec3::from(self.target), Vec3::from(self.up))
    }

    /// Perspective projection to wgpu clip space (depth in [0, 1]).
    pub fn clip_from_view(&self, aspect: f32) -> Mat4 {
        glam::camera::rh::proj::directx::perspective(self.fov_y_deg.to_radians(), aspect, self.near, self.far)
    }
}

/// `[environment]`: what surrounds the scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvironmentDesc {
    /// Equirectangular environment map lighting the scene: `.hdr` or `.exr` (linear), or
    /// `.png`/`.jpg` (read as sRGB, with a warning that it is LDR); `builtin:environments/studio.exr`
    /// names a bundled one (default: none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map: Option<String>,
    /// The map's radiance is multiplied by 2^intensity_ev (default: 0). Valid range: [−20, 20].
    pub intensity_ev: f32,
    /// Turns the map about +Y, degrees, right-handed (a positive angle carries +X toward −Z);
    /// applied at lookup, so it costs no prefiltering (default: 0).
    pub rotation_deg: f32,
    /// What is seen where no object is hit: `"map"`, `"blurred"` (the prefiltered map at
    /// `background_roughness`) or a constant linear RGB radiance (default: `"map"` with a map,
    /// else black).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub background: Option<Background>,
    /// For `background = "blurred"`: the perceptual roughness whose prefiltered level is shown
    /// (default: 0.4). Valid range: [0, 1].
    pub background_roughness: f32,
    /// Constant ambient radiance arriving from every direction, linear RGB, added to the map's
    /// light (default: 0).
    pub ambient: [f32; 3],
}

impl Default for EnvironmentDesc {
    fn default() -> Self {
        EnvironmentDesc {
            map: None,
            intensity_ev: 0.0,
            rotation_deg: 0.0,
            background: None,
            background_roughness: 0.4,
            ambient: [0.0; 3],
        }
    }
}

impl EnvironmentDesc {
    /// The background in effect: as given, else the map with a map and black without.
    pub fn background(&self) -> Background {
        self.background.unwrap_or(if self.map.is_some() { Background::Map } else { Background::Color([0.0; 3]) })
    }

    /// 2^intensity_ev.
    pub fn intensity(&self) -> f32 {
        self.intensity_ev.exp2()
    }
}

/// `environment.background`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Background {
    /// The environment map itself, sharp.
    Map,
    /// The prefiltered map at `background_roughness`.
    Blurred,
    /// A constant linear RGB radiance.
    Color([f32; 3]),
}

impl Serialize for Background {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Background::Map => s.serialize_str("map"),
            Background::Blurred => s.serialize_str("blurred"),
            Background::Color(c) => c.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for Background {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct BackgroundVisitor;
        impl<'de> serde::de::Visitor<'de> for BackgroundVisitor {
            type Value = Background;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("\"map\", \"blurred\" or a linear RGB radiance [r, g, b]")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Background, E> {
                match v {
                    "map" => Ok(Background::Map),
                    "blurred" => Ok(Background::Blurred),
                    other => Err(E::invalid_value(serde::de::Unexpected::Str(other), &self)),
                }
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, seq: A) -> Result<Background, A::Error> {
                <[f32; 3]>::deserialize(serde::de::value::SeqAccessDeserializer::new(seq)).map(Background::Color)
            }
        }
        d.deserialize_any(BackgroundVisitor)
    }
}

/// `[[lights]]`: an isotropic point light.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LightDesc {
    /// World-space position, metres.
    pub position: [f32; 3],
    /// Linear RGB tint, multiplies `intensity` (default: white).
    pub color: [f32; 3],
    /// Radiant intensity, W/sr; irradiance falls off as intensity / d² (default: 10).
    pub intensity: f32,
    /// Range, metres: 0 is unbounded, otherwise a smooth window reaching 0 at `range` (default: 0).
    pub range: f32,
    /// Draw the light as a small glowing sphere whose radiance matches its intensity (default: false).
    pub emitter: bool,
    /// Radius of the emitter sphere, metres (default: 0.05).
    pub emitter_radius: f32,
}

impl Default for LightDesc {
    fn default() -> Self {
        LightDesc {
            position: [0.0; 3],
            color: [1.0; 3],
            intensity: 10.0,
            range: 0.0,
            emitter: false,
            emitter_radius: 0.05,
        }
    }
}

/// A material named by path, or written inline.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum MaterialRef {
    Path(String),
    Inline(MaterialDesc),
}

// By hand rather than `untagged`, so that a mistake inside an inline material is reported as
// itself ("unknown field `rougness`") instead of "did not match any variant".
impl<'de> Deserialize<'de> for MaterialRef {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct RefVisitor;
        impl<'de> serde::de::Visitor<'de> for RefVisitor {
            type Value = MaterialRef;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a material file path or an inline material table")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<MaterialRef, E> {
                Ok(MaterialRef::Path(v.to_string()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<MaterialRef, A::Error> {
                MaterialDesc::deserialize(serde::de::value::MapAccessDeserializer::new(map)).map(MaterialRef::Inline)
            }
        }
        d.deserialize_any(RefVisitor)
    }
}

impl Default for MaterialRef {
    fn default() -> Self {
        MaterialRef::Inline(MaterialDesc::default())
    }
}

/// Uniform or per-axis scale.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Scale {
    Uniform(f32),
    Axes([f32; 3]),
}

impl Default for Scale {
    fn default() -> Self {
        Scale::Uniform(1.0)
    }
}

impl Scale {
    pub fn as_vec3(self) -> Vec3 {
        match self {
            Scale::Uniform(s) => Vec3::splat(s),
            Scale::Axes(a) => Vec3::from(a),
        }
    }
}

/// `[[objects]]`: a mesh with a material and a placement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObjectDesc {
    /// Display name (default: the mesh name and index).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// `sphere` (radius 1), `cube` (edge 2), `plane` (2×2 in XZ, facing +Y), `torus` (radii 1 and 0.35), or a `.gltf`/`.glb` path.
    pub mesh: String,
    /// Material file path, or an inline table (default: 0.8 grey for built-in meshes). For a
    /// glTF model it replaces every material of the model; without it the model's own are used.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub material: Option<MaterialRef>,
    /// glTF only: overrides of the model's own materials, keyed by glTF material name or by
    /// index as `"#2"` (`[objects.materials."MetalPartsMat"]`). Not with `material`.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub materials: BTreeMap<String, MaterialOverride>,
    /// World-space translation, metres.
    pub translation: [f32; 3],
    /// Rotation, degrees about X, then Y, then Z.
    pub rotation_deg: [f32; 3],
    /// Scale, uniform or per axis (default: 1).
    pub scale: Scale,
    /// Counts as a light source for effects that need one, such as sun shafts (default: false).
    pub emitter: bool,
    /// glTF only: add the model's `KHR_lights_punctual` point lights to `[[lights]]`, placed by
    /// this object's transform; glTF intensity (candela) is taken as W/sr (default: false).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub import_lights: bool,
    /// glTF only: the model's first perspective camera, placed by this object's transform,
    /// replaces `[camera]` (default: false).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub import_camera: bool,
}

impl Default for ObjectDesc {
    fn default() -> Self {
        ObjectDesc {
            name: None,
            mesh: "sphere".into(),
            material: None,
            materials: BTreeMap::new(),
            translation: [0.0; 3],
            rotation_deg: [0.0; 3],
            scale: Scale::default(),
            emitter: false,
            import_lights: false,
            import_camera: false,
        }
    }
}

impl ObjectDesc {
    pub fn world_from_local(&self) -> Mat4 {
        let [rx, ry, rz] = self.rotation_deg.map(f32::to_radians);
        Mat4::from_scale_rotation_translation(
            self.scale.as_vec3(),
            Quat::from_euler(EulerRot::XYZ, rx, ry, rz),
            Vec3::from(self.translation),
        )
    }
}

/// A whole scene file.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SceneDesc {
    pub camera: CameraDesc,
    pub environment: EnvironmentDesc,
    pub lights: Vec<LightDesc>,
    pub objects: Vec<ObjectDesc>,
    pub post: PostSettings,
    pub render: RenderSettings,
    /// Written by `kiln render` into settings.toml (shader hashes, adapter); ignored when read.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub provenance: Option<toml::Table>,
}

/// The built-in meshes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BuiltinMesh {
    Sphere,
    Cube,
    Plane,
    Torus,
}

impl BuiltinMesh {
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "sphere" => BuiltinMesh::Sphere,
            "cube" => BuiltinMesh::Cube,
            "plane" => BuiltinMesh::Plane,
            "torus" => BuiltinMesh::Torus,
            _ => return None,
        })
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum MeshRef {
    Builtin(BuiltinMesh),
    Gltf(AssetPath),
}

/// An object ready to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    pub name: String,
    pub mesh: MeshRef,
    pub material: Material,
    /// A glTF object without a `material` key: its primitives use the model's own materials
    /// (and `material` is unused).
    pub model_materials: bool,
    /// The scene's overrides of the model's materials, by glTF material index.
    pub material_patches: BTreeMap<usize, MaterialPatch>,
    /// The model's material names as read when its overrides were first resolved (`None`:
    /// not read yet), so that an undo does not read the model again. A reload reads them anew.
    pub model_material_names: Option<Vec<Option<String>>>,
    pub world_from_local: Mat4,
    pub emitter: bool,
}

/// Whether `path` names a glTF model (`.gltf`, `.glb`) rather than a scene file.
pub fn is_model_path(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
}

/// A loaded, checked scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The file it came from.
    pub source: AssetPath,
    /// The description after `--set` overrides, as read.
    pub desc: SceneDesc,
    pub objects: Vec<Object>,
    /// `environment.map`, resolved against the scene file.
    pub environment_map: Option<AssetPath>,
    /// `[[post.passes]]`, resolved: one per entry of `desc.post.passes`, in its order.
    pub user_passes: Vec<UserPass>,
    /// What a reload let pass ([`Scene::reload`]): overrides of materials a changed model no
    /// longer has, kept in the description but applied to nothing.
    pub warnings: Vec<String>,
}

/// Which material of a scene something is about: object `object`'s own material, or its
/// model's glTF material `gltf_material` when it draws with its model's materials.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MaterialPart {
    pub object: usize,
    pub gltf_material: Option<usize>,
}

/// Whether a written description inlines materials that come from files.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum MaterialFiles {
    /// Inlined: a bundle's settings.toml stands alone.
    Inline,
    /// Named by path: a saved scene keeps its material files.
    Named,
}

/// The folders holding `files` that exist, each once, absolute: what a watcher watches.
pub fn folders_of(files: &[std::path::PathBuf]) -> Vec<std::path::PathBuf> {
    let mut dirs: Vec<std::path::PathBuf> = Vec::new();
    for f in files {
        let Some(dir) = f.parent() else { continue };
        let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
        if dir.is_dir() {
            let dir = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
            if !dirs.contains(&dir) {
                dirs.push(dir);
            }
        }
    }
    dirs
}

/// How a load treats an override of a material its model does not have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Strictness {
    /// An error (a scene being opened).
    Refuse,
    /// A warning, the rest applies (a model changed on disk under a running session).
    Warn,
}

/// A `[[post.passes]]` entry with its shader resolved and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct UserPass {
    /// Its output target's name, unique in the frame.
    pub name: String,
    /// `shader`, resolved against the scene file.
    pub path: AssetPath,
    /// The last version of the file that validated; `None` until one has.
    pub shader: Option<Arc<UserPostShader>>,
    /// Why the file on disk does not validate now, with its file, line and column: the pass is
    /// stale and runs `shader`, its last good version, or is skipped when there is none.
    pub error: Option<String>,
    /// Values the file gives for fields the shader does not have (ignored, and kept, so that
    /// renaming a field back restores them).
    pub warnings: Vec<String>,
}

/// Whether `name` is a built-in pass's target (or the prefix of its family, `bloom_…`), or a
/// name of the user passes' prelude: a user pass's target never takes one.
pub fn is_reserved_target(name: &str) -> bool {
    RESERVED_TARGETS.contains(&name)
        || RESERVED_PREFIXES.iter().any(|p| name == *p || name.strip_prefix(p).is_some_and(|r| r.starts_with('_')))
}

/// Families of built-in targets, by prefix (`bloom_bright`, `shafts_occlusion`, …).
pub const RESERVED_PREFIXES: &[&str] = &["bloom", "shafts", "environment", "dfg", "background"];

/// Target names of the built-in passes, which a user pass cannot take.
pub const RESERVED_TARGETS: &[&str] =
    &["scene_hdr", "scene_hdr_msaa", "depth", "post_hdr", "final", "tonemapped", "input", "frame", "params"];

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error(transparent)]
    Doc(#[from] DocError),
    #[error(transparent)]
    Asset(#[from] AssetError),
    /// A material failed to load. `at` is where the scene names it (file, line, key).
    #[error("{}{}: key `{key}`: {inner}", at.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    Material { at: std::path::PathBuf, line: Option<usize>, key: String, inner: MaterialError },
    /// A glTF model whose cameras or lights the scene imports failed to load.
    #[error("{}: key `{key}`: {inner}", at.display())]
    Model { at: std::path::PathBuf, key: String, inner: crate::gltf_import::GltfError },
    /// A per-material override names a material the model does not have.
    #[error(
        "{}{}: key `{key}`: {model} has no material {wanted}; its materials are {}",
        at.display(), line.map(|l| format!(":{l}")).unwrap_or_default(), available.join(", ")
    )]
    UnknownModelMaterial {
        at: std::path::PathBuf,
        line: Option<usize>,
        key: String,
        model: String,
        wanted: String,
        /// Every key that works: each unique name, and `"#i"` for every index.
        available: Vec<String>,
    },
    /// Two override keys of one object name the same glTF material (`"red"` and `"#0"`).
    #[error(
        "{}{}: key `{key}`: names the same material of {model} as `{other}`; give one override per material",
        at.display(), line.map(|l| format!(":{l}")).unwrap_or_default()
    )]
    DuplicateModelMaterial { at: std::path::PathBuf, line: Option<usize>, key: String, model: String, other: String },
}

/// `name` as a TOML key: bare where it can be, quoted otherwise.
fn toml_key(name: &str) -> String {
    if !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
        name.to_string()
    } else {
        format!("\"{}\"", name.replace('\\', "\\\\").replace('"', "\\\""))
    }
}

/// The glTF material index an override key names: `"#2"`, or a name only one material has.
/// Errors give every key that works.
pub fn model_material_index(names: &[Option<String>], key: &str) -> Result<usize, Vec<String>> {
    let available = || -> Vec<String> {
        names
            .iter()
            .enumerate()
            .map(|(i, n)| match n {
                Some(n) if names.iter().filter(|m| m.as_deref() == Some(n)).count() == 1 => format!("\"{n}\" (#{i})"),
                Some(n) => format!("\"#{i}\" (\"{n}\" is not unique)"),
                None => format!("\"#{i}\" (unnamed)"),
            })
            .collect()
    };
    if let Some(i) = key.strip_prefix('#').and_then(|i| i.parse::<usize>().ok()) {
        return if i < names.len() { Ok(i) } else { Err(available()) };
    }
    let hits: Vec<usize> =
        names.iter().enumerate().filter(|(_, n)| n.as_deref() == Some(key)).map(|(i, _)| i).collect();
    match hits[..] {
        [i] => Ok(i),
        _ => Err(available()),
    }
}

/// An override of a key inside a material given by path (`objects[0].material.roughness`,
/// `objects[0].material.params.scale`) first inlines that material into the scene, with its map
/// and shader paths rewritten to resolve from the scene file, so the override reaches the field
/// with the same checks as the file.
fn inline_referenced_material(doc: &mut TomlDoc, source: &AssetPath, key: &str) -> Result<(), SceneError> {
    let Some(at) = key.find("].material.").map(|i| i + "].material".len()) else { return Ok(()) };
    let material_key = &key[..at];
    let Some(toml::Value::String(path)) = doc.value_at(material_key) else { return Ok(()) };
    let base = source.parent();
    let wrap = |inner: MaterialError| SceneError::Material {
        at: source.display_path(),
        line: None,
        key: material_key.to_string(),
        inner,
    };
    let material = load_material(&base.join(path)?).map_err(wrap)?;
    let scene_dir = base.display_path();
    let mut inline = material.desc.clone().with_maps_relative_to(&material.base, &scene_dir);
    inline.name = Some(material.name.clone());
    if let Some(shader) = &material.shader {
        inline.shader = Some(shader.source.relative_to(&scene_dir));
    }
    let table = toml::Table::try_from(&inline)
        .map_err(|e| SceneError::Doc(doc.error(Some(material_key), format!("cannot inline the material: {e}"))))?;
    doc.apply_override(&Override { key: material_key.to_string(), value: toml::Value::Table(table) })?;
    Ok(())
}

fn check_finite(out: &mut Vec<(String, String)>, key: &str, values: &[f32]) {
    for (i, v) in values.iter().enumerate() {
        if !v.is_finite() {
            let k = if values.len() > 1 { format!("{key}[{i}]") } else { key.to_string() };
            out.push((k, format!("must be a finite number, got {v}")));
        }
    }
}

fn check_non_negative(out: &mut Vec<(String, String)>, key: &str, values: &[f32]) {
    for (i, v) in values.iter().enumerate() {
        if *v < 0.0 {
            let k = if values.len() > 1 { format!("{key}[{i}]") } else { key.to_string() };
            out.push((k, format!("must be ≥ 0, got {v}")));
        }
    }
}

impl SceneDesc {
    /// Every problem as (key, message); empty when the scene is valid.
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        let c = &self.camera;
        check_finite(&mut out, "camera.position", &c.position);
        check_finite(&mut out, "camera.target", &c.target);
        check_finite(&mut out, "camera.up", &c.up);
        check_finite(&mut out, "camera.fov_y_deg", &[c.fov_y_deg]);
        if !(c.fov_y_deg > 0.0 && c.fov_y_deg < 180.0) {
            out.push(("camera.fov_y_deg".into(), format!("must be in (0, 180) degrees, got {}", c.fov_y_deg)));
        }
        if !(c.near > 0.0) {
            out.push(("camera.near".into(), format!("must be > 0, got {}", c.near)));
        }
        if !(c.far > c.near) || !c.far.is_finite() {
            out.push(("camera.far".into(), format!("must be finite and > near ({}), got {}", c.near, c.far)));
        }
        let dir = Vec3::from(c.target) - Vec3::from(c.position);
        if dir.length_squared() < 1e-12 {
            out.push(("camera.target".into(), "must differ from camera.position".into()));
        } else if dir.normalize().cross(Vec3::from(c.up)).length_squared() < 1e-12 {
            out.push(("camera.up".into(), "must not be parallel to the view direction".into()));
        }
        let e = &self.environment;
        check_finite(&mut out, "environment.ambient", &e.ambient);
        check_non_negative(&mut out, "environment.ambient", &e.ambient);
        check_finite(&mut out, "environment.intensity_ev", &[e.intensity_ev]);
        if e.intensity_ev.abs() > 20.0 {
            out.push((
                "environment.intensity_ev".into(),
                format!("must be in [-20, 20] stops, got {}", e.intensity_ev),
            ));
        }
        check_finite(&mut out, "environment.rotation_deg", &[e.rotation_deg]);
        if !(0.0..=1.0).contains(&e.background_roughness) {
            out.push((
                "environment.background_roughness".into(),
                format!("must be in [0, 1], got {}", e.background_roughness),
            ));
        }
        match e.background {
            Some(Background::Color(c)) => {
                check_finite(&mut out, "environment.background", &c);
                check_non_negative(&mut out, "environment.background", &c);
            }
            Some(b @ (Background::Map | Background::Blurred)) if e.map.is_none() => {
                let name = if b == Background::Map { "map" } else { "blurred" };
                out.push(("environment.background".into(), format!("`{name}` needs environment.map")));
            }
            _ => {}
        }
        for (i, l) in self.lights.iter().enumerate() {
            let k = |f: &str| format!("lights[{i}].{f}");
            check_finite(&mut out, &k("position"), &l.position);
            check_finite(&mut out, &k("color"), &l.color);
            check_non_negative(&mut out, &k("color"), &l.color);
            check_finite(&mut out, &k("intensity"), &[l.intensity]);
            check_non_negative(&mut out, &k("intensity"), &[l.intensity]);
            check_finite(&mut out, &k("range"), &[l.range]);
            check_non_negative(&mut out, &k("range"), &[l.range]);
            if !(l.emitter_radius > 0.0 && l.emitter_radius.is_finite()) {
                out.push((k("emitter_radius"), format!("must be a finite number > 0, got {}", l.emitter_radius)));
            }
        }
        for (i, o) in self.objects.iter().enumerate() {
            let k = |f: &str| format!("objects[{i}].{f}");
            check_finite(&mut out, &k("translation"), &o.translation);
            check_finite(&mut out, &k("rotation_deg"), &o.rotation_deg);
            let s = o.scale.as_vec3();
            if !s.is_finite() || s.abs().min_element() < 1e-12 {
                out.push((k("scale"), format!("must be finite and non-zero, got {:?}", s.to_array())));
            }
            if BuiltinMesh::from_name(&o.mesh).is_none() {
                let lower = o.mesh.to_ascii_lowercase();
                if !(lower.ends_with(".gltf") || lower.ends_with(".glb")) {
                    out.push((
                        k("mesh"),
                        format!(
                            "`{}` is neither a built-in mesh (sphere, cube, plane, torus) nor a .gltf/.glb path",
                            o.mesh
                        ),
                    ));
                }
            }
            if (o.import_lights || o.import_camera) && BuiltinMesh::from_name(&o.mesh).is_some() {
                let key = if o.import_lights { "import_lights" } else { "import_camera" };
                out.push((k(key), format!("needs a glTF mesh; `{}` is built in", o.mesh)));
            }
            if let Some(MaterialRef::Inline(m)) = &o.material {
                for (mk, msg) in m.problems() {
                    out.push((format!("objects[{i}].material.{mk}"), msg));
                }
            }
            if !o.materials.is_empty() {
                if o.material.is_some() {
                    out.push((
                        k("materials"),
                        "`material` replaces every material of the model and `materials` overrides them one by one: \
                         give one of the two"
                            .into(),
                    ));
                } else if BuiltinMesh::from_name(&o.mesh).is_some() {
                    out.push((k("materials"), format!("overrides a glTF model's materials; `{}` is built in", o.mesh)));
                }
                for (name, ov) in &o.materials {
                    for (mk, msg) in ov.problems() {
                        out.push((format!("objects[{i}].materials.{}.{mk}", toml_key(name)), msg));
                    }
                }
            }
        }
        out.extend(self.post.problems().into_iter().map(|(k, m)| (format!("post.{k}"), m)));
        out.extend(self.render.problems().into_iter().map(|(k, m)| (format!("render.{k}"), m)));
        out
    }
}

impl Scene {
    /// Loads a scene file, or the embedded default scene when `path` is `None`.
    pub fn load(path: Option<&Path>, overrides: &[Override]) -> Result<Scene, SceneError> {
        Self::load_as(path, overrides, Strictness::Refuse)
    }

    /// [`Scene::load`] after files changed under a running session (`kiln watch`, the
    /// workbench): an override of a material its model no longer has becomes a warning in
    /// [`Scene::warnings`], and the overrides whose names still exist apply.
    pub fn reload(path: Option<&Path>, overrides: &[Override]) -> Result<Scene, SceneError> {
        Self::load_as(path, overrides, Strictness::Warn)
    }

    fn load_as(path: Option<&Path>, overrides: &[Override], strictness: Strictness) -> Result<Scene, SceneError> {
        if let Some(p) = path.filter(|p| is_model_path(p)) {
            return Self::for_model(p, overrides);
        }
        let source = match path {
            Some(p) => AssetPath::File(p.to_path_buf()),
            None => AssetPath::Builtin(DEFAULT_SCENE.to_string()),
        };
        let text = source.read_to_string()?;
        Self::from_text_as(source, &text, overrides, strictness)
    }

    /// A glTF model on its own: lit by the studio environment map alone (no point lights, so
    /// the lighting does not depend on the model's size) and framed by its bounds from
    /// `three_quarter` (`--set camera.view=front` picks another side). `overrides` apply as to
    /// a scene file.
    pub fn for_model(path: &Path, overrides: &[Override]) -> Result<Scene, SceneError> {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let text = format!(
            "# {name} on its own, lit by the studio environment, framed by its bounds.\n\
             [camera]\nframe = true\nview = \"three_quarter\"\nfov_y_deg = 35.0\n\
             [environment]\nmap = \"builtin:assets/environments/studio.exr\"\nintensity_ev = -1.0\n\
             [[objects]]\nname = {}\nmesh = {}\n",
            toml::Value::String(path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()),
            toml::Value::String(name.clone()),
        );
        // Paths resolve from the model's folder; messages name the model.
        Self::from_text(AssetPath::File(path.to_path_buf()), &text, overrides)
    }

    /// Parses scene text that came from `source` (used for paths and messages).
    pub fn from_text(source: AssetPath, text: &str, overrides: &[Override]) -> Result<Scene, SceneError> {
        Self::from_text_as(source, text, overrides, Strictness::Refuse)
    }

    fn from_text_as(
        source: AssetPath,
        text: &str,
        overrides: &[Override],
        strictness: Strictness,
    ) -> Result<Scene, SceneError> {
        let mut doc = TomlDoc::parse(&source.display_path(), text)?;
        for ov in overrides {
            inline_referenced_material(&mut doc, &source, &ov.key)?;
            doc.apply_override(ov)?;
        }
        doc.expand_preset(&["post", "bloom"], |name| {
            BloomSettings::preset(name).map(|p| toml::Table::try_from(p).expect("settings serialise"))
        })?;
        doc.expand_preset(&["post", "shafts"], |name| {
            ShaftsSettings::preset(name).map(|p| toml::Table::try_from(p).expect("settings serialise"))
        })?;
        let desc: SceneDesc = doc.deserialize()?;
        if let Some((key, msg)) = desc.problems().into_iter().next() {
            return Err(doc.error(Some(&key), msg).into());
        }
        let scene = Self::from_desc_as(source, desc, strictness).map_err(|e| match e {
            SceneError::Material { at, key, inner, .. } => {
                SceneError::Material { line: crate::toml_doc::line_of_key(text, &key), at, key, inner }
            }
            SceneError::UnknownModelMaterial { at, key, model, wanted, available, .. } => {
                let line = crate::toml_doc::line_of_key(text, &key);
                SceneError::UnknownModelMaterial { at, line, key, model, wanted, available }
            }
            SceneError::DuplicateModelMaterial { at, key, model, other, .. } => {
                let line = crate::toml_doc::line_of_key(text, &key);
                SceneError::DuplicateModelMaterial { at, line, key, model, other }
            }
            other => other,
        })?;
        if let Some((key, msg)) = scene.user_param_problems().into_iter().next() {
            return Err(doc.error(Some(&key), msg).into());
        }
        Ok(scene)
    }

    /// Resolves a checked description: loads materials, resolves mesh paths, and adds the
    /// cameras and lights that objects import from their glTF models (into `desc`, so the
    /// settings file lists them explicitly).
    pub fn from_desc(source: AssetPath, desc: SceneDesc) -> Result<Scene, SceneError> {
        Self::from_desc_as(source, desc, Strictness::Refuse)
    }

    fn from_desc_as(source: AssetPath, mut desc: SceneDesc, strictness: Strictness) -> Result<Scene, SceneError> {
        let mut warnings = Vec::new();
        let base = source.parent();
        for i in 0..desc.objects.len() {
            let o = &desc.objects[i];
            if !(o.import_lights || o.import_camera) {
                continue;
            }
            let key = format!("objects[{i}].mesh");
            let model = crate::gltf_import::load_model(&base.join(&o.mesh)?).map_err(|inner| SceneError::Model {
                at: source.display_path(),
                key: key.clone(),
                inner,
            })?;
            let world = o.world_from_local();
            let (import_lights, import_camera) = (o.import_lights, o.import_camera);
            if import_lights {
                for l in &model.lights {
                    desc.lights.push(LightDesc {
                        position: world.transform_point3(l.position).into(),
                        color: l.color,
                        intensity: l.intensity,
                        range: l.range,
                        ..LightDesc::default()
                    });
                }
            }
            if import_camera {
                let cam = model.cameras.first().ok_or_else(|| SceneError::Model {
                    at: source.display_path(),
                    key: format!("objects[{i}].import_camera"),
                    inner: crate::gltf_import::GltfError {
                        path: base
                            .join(&desc.objects[i].mesh)
                            .map(|p| p.display_path().display().to_string())
                            .unwrap_or_default(),
                        message: "the model has no perspective camera".into(),
                    },
                })?;
                desc.camera = CameraDesc::from_model(cam, world);
            }
            // What a model brings is checked like what a file says.
            if let Some((k, msg)) =
                desc.problems().into_iter().find(|(k, _)| k.starts_with("camera") || k.starts_with("lights"))
            {
                return Err(SceneError::Model {
                    at: source.display_path(),
                    key: key.clone(),
                    inner: crate::gltf_import::GltfError {
                        path: base.join(&desc.objects[i].mesh)?.display_path().display().to_string(),
                        message: format!("the imported {k} {msg}"),
                    },
                });
            }
        }
        let mut objects = Vec::with_capacity(desc.objects.len());
        for (i, o) in desc.objects.iter().enumerate() {
            let key = format!("objects[{i}].material");
            let wrap = |e: MaterialError| SceneError::Material {
                at: source.display_path(),
                line: None,
                key: key.clone(),
                inner: e,
            };
            let default = MaterialRef::default();
            let material = match o.material.as_ref().unwrap_or(&default) {
                MaterialRef::Path(p) => load_material(&base.join(p)?).map_err(wrap)?,
                MaterialRef::Inline(m) => m.resolve(&format!("objects[{i}]"), &base).map_err(wrap)?,
            };
            let mesh = match BuiltinMesh::from_name(&o.mesh) {
                Some(b) => MeshRef::Builtin(b),
                None => MeshRef::Gltf(base.join(&o.mesh)?),
            };
            let mut material_patches = BTreeMap::new();
            let mut model_material_names = None;
            if let (MeshRef::Gltf(model), false) = (&mesh, o.materials.is_empty()) {
                let names = crate::gltf_import::material_names(model).map_err(|inner| SceneError::Model {
                    at: source.display_path(),
                    key: format!("objects[{i}].materials"),
                    inner,
                })?;
                let names = &*model_material_names.insert(names);
                for (name, ov) in &o.materials {
                    let key = format!("objects[{i}].materials.{}", toml_key(name));
                    let unknown = |available| SceneError::UnknownModelMaterial {
                        at: source.display_path(),
                        line: None,
                        key: key.clone(),
                        model: model.display_path().display().to_string(),
                        wanted: format!("\"{name}\""),
                        available,
                    };
                    match (model_material_index(&names, name), strictness) {
                        (Ok(index), _) => {
                            if let Some(other) = o
                                .materials
                                .keys()
                                .take_while(|k| *k != name)
                                .find(|k| model_material_index(&names, k) == Ok(index))
                            {
                                let duplicate = SceneError::DuplicateModelMaterial {
                                    at: source.display_path(),
                                    line: None,
                                    key: key.clone(),
                                    model: model.display_path().display().to_string(),
                                    other: other.clone(),
                                };
                                match strictness {
                                    Strictness::Refuse => return Err(duplicate),
                                    Strictness::Warn => {
                                        warnings.push(format!("{duplicate} (the first applies)"));
                                        continue;
                                    }
                                }
                            }
                            material_patches.insert(index, ov.resolve(&base)?);
                        }
                        (Err(available), Strictness::Refuse) => return Err(unknown(available)),
                        (Err(available), Strictness::Warn) => warnings
                            .push(format!("{} (the override is kept, and applies to nothing)", unknown(available))),
                    }
                }
            }
            objects.push(Object {
                name: o.name.clone().unwrap_or_else(|| format!("{}#{i}", o.mesh)),
                material_patches,
                model_material_names,
                model_materials: matches!(mesh, MeshRef::Gltf(_)) && o.material.is_none(),
                mesh,
                material,
                world_from_local: o.world_from_local(),
                emitter: o.emitter,
            });
        }
        if desc.camera.frame
            && let Some((centre, radius)) = framing::bounds(&objects)
        {
            let aspect = desc.render.width as f32 / desc.render.height.max(1) as f32;
            desc.camera = framing::frame_along(&desc.camera, centre, radius, desc.camera.view.direction(), aspect);
        }
        let environment_map = desc.environment.map.as_deref().map(|m| base.join(m)).transpose()?;
        let names = crate::settings::user_pass::unique_names(&desc.post.passes, &is_reserved_target);
        let mut user_passes = Vec::with_capacity(names.len());
        for (p, name) in desc.post.passes.iter().zip(names) {
            user_passes.push(UserPass {
                name,
                path: base.join(&p.shader)?,
                shader: None,
                error: None,
                warnings: vec![],
            });
        }
        // The materials' shaders were loaded with them.
        let mut scene = Scene { source, desc, objects, environment_map, user_passes, warnings };
        scene.load_user_passes();
        Ok(scene)
    }

    /// Reads and checks every user shader again, of the materials and the post passes (a `.wgsl`
    /// file changed). A file that does not validate keeps its last good version running and
    /// records why.
    pub fn refresh_user_shaders(&mut self) {
        for o in &mut self.objects {
            o.material.refresh_shader();
        }
        self.load_user_passes();
    }

    /// Reads and checks the post passes' shaders, keeping the last good version of each.
    fn load_user_passes(&mut self) {
        let library = crate::shaders::ShaderLibrary::from_working_dir();
        for (pass, desc) in self.user_passes.iter_mut().zip(&self.desc.post.passes) {
            match crate::shaders::user::load_post(&library, &pass.path) {
                Ok(s) => {
                    if pass.shader.as_ref().is_none_or(|old| **old != s) {
                        pass.shader = Some(Arc::new(s));
                    }
                    pass.error = None;
                }
                Err(e) => pass.error = Some(e.to_string()),
            }
            pass.warnings = match pass.shader.as_ref().and_then(|s| s.params.as_ref()) {
                Some(layout) => desc
                    .params
                    .keys()
                    .filter(|k| !layout.fields.iter().any(|f| f.name == **k))
                    .map(|k| {
                        format!(
                            "params.{k}: {} has no field `{k}`; the value is ignored",
                            pass.path.display_path().display()
                        )
                    })
                    .collect(),
                None if pass.shader.is_some() => desc
                    .params
                    .keys()
                    .map(|k| {
                        format!(
                            "params.{k}: {} has no struct Params; the value is ignored",
                            pass.path.display_path().display()
                        )
                    })
                    .collect(),
                None => vec![],
            };
        }
    }

    /// This scene, a reload of `previous`: a user pass whose file does not validate now runs the
    /// last good version `previous` had of the same file.
    pub fn with_last_good_user_shaders(mut self, previous: &Scene) -> Scene {
        for pass in self.user_passes.iter_mut().filter(|p| p.shader.is_none()) {
            if let Some(old) = previous.user_passes.iter().find(|o| o.path == pass.path) {
                pass.shader = old.shader.clone();
            }
        }
        self
    }

    /// Values of user params that their shader's fields refuse, as (key, message): a value with
    /// the wrong number of components or outside the field's `@range`.
    pub fn user_param_problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        for (i, (pass, desc)) in self.user_passes.iter().zip(&self.desc.post.passes).enumerate() {
            let Some(layout) = pass.shader.as_ref().and_then(|s| s.params.as_ref()) else { continue };
            out.extend(crate::shaders::params::value_problems(
                layout,
                &desc.params,
                &format!("post.passes[{i}].params."),
            ));
        }
        for (i, o) in self.objects.iter().enumerate() {
            if let Some(MaterialRef::Inline(_)) = self.desc.objects.get(i).and_then(|d| d.material.as_ref()) {
                out.extend(
                    o.material.param_problems().into_iter().map(|(k, m)| (format!("objects[{i}].material.{k}"), m)),
                );
            }
        }
        out
    }

    /// Whether the scene runs any user shader, of a post pass or a material.
    pub fn has_user_shaders(&self) -> bool {
        !self.user_passes.is_empty() || self.objects.iter().any(|o| o.material.desc.shader.is_some())
    }

    /// Every user shader (of a post pass or a material) that does not validate now, as
    /// `what: error`; each keeps running its last good version.
    pub fn user_shader_errors(&self) -> Vec<String> {
        let passes =
            self.user_passes.iter().filter_map(|p| p.error.as_ref().map(|e| format!("post pass `{}`: {e}", p.name)));
        let materials = self
            .objects
            .iter()
            .filter_map(|o| o.material.shader_error.as_ref().map(|e| format!("material `{}`: {e}", o.material.name)));
        passes.chain(materials).collect()
    }

    /// The fully resolved description for a settings file written into `dir`: materials inlined,
    /// every path rewritten so it resolves from `dir`.
    pub fn resolved_desc(&self, dir: &Path) -> SceneDesc {
        self.desc_written_into(dir, MaterialFiles::Inline)
    }

    /// The description the workbench saves into `dir`: as [`Scene::resolved_desc`], but an
    /// object whose material comes from a file keeps naming that file (its edits are written
    /// into the material file itself).
    pub fn saved_desc(&self, dir: &Path) -> SceneDesc {
        self.desc_written_into(dir, MaterialFiles::Named)
    }

    /// The material file object `object` names (`material = "materials/gold.toml"`), resolved.
    /// A file on disk is named by its absolute path, so that one file is one key however the
    /// scene was opened.
    pub fn material_file(&self, object: usize) -> Option<AssetPath> {
        match self.desc.objects.get(object)?.material.as_ref()? {
            MaterialRef::Path(p) => match self.source.parent().join(p).ok()? {
                AssetPath::File(f) => {
                    Some(AssetPath::File(std::path::absolute(&f).map(|a| crate::assets::normalize(&a)).unwrap_or(f)))
                }
                builtin => Some(builtin),
            },
            MaterialRef::Inline(_) => None,
        }
    }

    /// This scene rebuilt from `desc` (an undo step that adds or removes objects, passes or
    /// material files), as a reload builds it: an override of a material its model no longer
    /// has is a warning.
    pub fn rebuilt(&self, desc: SceneDesc) -> Result<Scene, SceneError> {
        Self::from_desc_as(self.source.clone(), desc, Strictness::Warn)
    }

    fn desc_written_into(&self, dir: &Path, material_files: MaterialFiles) -> SceneDesc {
        let mut desc = self.desc.clone();
        desc.provenance = None;
        if let Some(map) = &self.environment_map {
            desc.environment.map = Some(map.relative_to(dir));
        }
        // Every field's value is written, defaults included, so the bundle does not depend on
        // the file's @default staying as it is.
        for (p, pass) in desc.post.passes.iter_mut().zip(&self.user_passes) {
            p.shader = pass.path.relative_to(dir);
            p.name = Some(pass.name.clone());
            if let Some(layout) = pass.shader.as_ref().and_then(|s| s.params.as_ref()) {
                for f in &layout.fields {
                    p.params.entry(f.name.clone()).or_insert_with(|| crate::settings::ParamValue(f.default.clone()));
                }
            }
        }
        for (i, (o, obj)) in desc.objects.iter_mut().zip(&self.objects).enumerate() {
            // Imported cameras and lights are already in the description.
            o.import_lights = false;
            o.import_camera = false;
            if let MeshRef::Gltf(p) = &obj.mesh {
                o.mesh = p.relative_to(dir);
            }
            // Override textures resolve from the scene's folder; rewritten to resolve from `dir`.
            for ov in o.materials.values_mut() {
                for map in ov.map_fields_mut().into_iter().flatten() {
                    if let MaterialOverrideMap::Path(p) = map
                        && let Ok(a) = self.source.parent().join(p)
                    {
                        *p = a.relative_to(dir);
                    }
                }
            }
            if obj.model_materials {
                continue;
            }
            if material_files == MaterialFiles::Named {
                match self.material_file(i) {
                    // A built-in material keeps its `builtin:` name, whatever disk copy answers it
                    // (the scene may have named it relative to a built-in scene's folder).
                    Some(AssetPath::Builtin(name)) => {
                        o.material = Some(MaterialRef::Path(format!("builtin:{name}")));
                        continue;
                    }
                    Some(file) => {
                        o.material = Some(MaterialRef::Path(file.relative_to(dir)));
                        continue;
                    }
                    None => {}
                }
            }
            let m = &obj.material;
            let mut inline = m.desc.clone();
            inline.name = Some(m.name.clone());
            if let Some(shader) = &m.shader {
                inline.shader = Some(shader.source.relative_to(dir));
                for f in shader.params.iter().flat_map(|l| &l.fields) {
                    inline
                        .params
                        .entry(f.name.clone())
                        .or_insert_with(|| crate::settings::ParamValue(f.default.clone()));
                }
            }
            let inline = inline.with_maps_relative_to(&m.base, dir);
            o.material = Some(MaterialRef::Inline(inline));
        }
        desc
    }

    /// Folders on disk holding the scene file, its material files, maps and models: what a hot
    /// reload has to watch. Built-in assets without a disk copy have none.
    pub fn watch_dirs(&self) -> Vec<std::path::PathBuf> {
        folders_of(&self.dependency_files())
    }

    /// Every file on disk the scene reads: the scene file, its material files and their maps and
    /// shaders (with what those import), the overrides' textures, its models, the environment
    /// map and the post passes' shaders; absolute. (A model's buffers and images are known once
    /// it has been read: the renderer's [`crate::gltf_import::Model::files`].)
    pub fn dependency_files(&self) -> Vec<std::path::PathBuf> {
        let mut files = vec![self.source.disk_path()];
        files.push(self.environment_map.as_ref().and_then(AssetPath::disk_path));
        for p in &self.user_passes {
            files.push(p.path.disk_path());
            files.extend(p.shader.iter().flat_map(|s| s.files.iter().cloned().map(Some)));
        }
        for (o, d) in self.objects.iter().zip(&self.desc.objects) {
            if let Some(MaterialRef::Path(p)) = &d.material {
                files.push(self.source.parent().join(p).ok().and_then(|a| a.disk_path()));
            }
            files.extend(o.material.maps.iter().map(|(_, m)| m.disk_path()));
            files.extend(o.material_patches.values().flat_map(|p| p.map_sources()).map(|m| m.disk_path()));
            if let Some(shader) = &o.material.shader {
                files.extend(shader.files().iter().cloned().map(Some));
            }
            // The shader file itself, also while it has never validated.
            if let Some(s) = &o.material.desc.shader {
                files.push(o.material.base.join(s).ok().and_then(|a| a.disk_path()));
            }
            if let MeshRef::Gltf(p) = &o.mesh {
                files.push(p.disk_path());
            }
        }
        let mut out: Vec<std::path::PathBuf> = Vec::new();
        for f in files.into_iter().flatten() {
            let f = std::path::absolute(&f).unwrap_or(f);
            if !out.contains(&f) {
                out.push(f);
            }
        }
        out
    }

    /// Lint of every material the scene draws, each distinct material once: its own materials,
    /// and the glTF materials of models drawn with them. A model or map that fails to load is
    /// skipped here; rendering reports it.
    pub fn material_warnings(&self) -> Vec<crate::material::lint::MaterialWarning> {
        let mut seen: Vec<Material> = Vec::new();
        let mut out = Vec::new();
        for (_, material, warnings) in self.lint_parts() {
            if !seen.contains(&material) {
                seen.push(material);
                out.extend(warnings);
            }
        }
        out
    }

    /// The same lint, for each part it concerns: an object's material, or one glTF material of
    /// an object drawn with its model's. Two materials of one name are two parts.
    pub fn material_warnings_by_part(&self) -> Vec<(MaterialPart, crate::material::lint::MaterialWarning)> {
        self.lint_parts()
            .into_iter()
            .flat_map(|(part, _, warnings)| warnings.into_iter().map(move |w| (part, w)))
            .collect()
    }

    /// Each part with the material it draws and that material's lint; a material drawn by
    /// several parts is linted once (its maps read once).
    fn lint_parts(&self) -> Vec<(MaterialPart, Material, Vec<crate::material::lint::MaterialWarning>)> {
        use crate::material::MapSource;
        let mut linted: Vec<(Material, Vec<crate::material::lint::MaterialWarning>)> = Vec::new();
        let mut out = Vec::new();
        let mut once =
            |part: MaterialPart, m: &Material, load: &dyn Fn(&MapSource) -> Option<(Vec<u8>, image::DynamicImage)>| {
                let warnings = match linted.iter().find(|(done, _)| done == m) {
                    Some((_, w)) => w.clone(),
                    None => {
                        let w = crate::material::lint::lint(m, load);
                        linted.push((m.clone(), w.clone()));
                        w
                    }
                };
                out.push((part, m.clone(), warnings));
            };
        let from_file = |s: &MapSource| match s {
            MapSource::File(p) => {
                let bytes = p.read_bytes().ok()?;
                let img = crate::map_image::decode(&bytes).ok()?;
                Some((bytes, img))
            }
            MapSource::Gltf { .. } => None,
        };
        for (object, o) in self.objects.iter().enumerate() {
            match (&o.mesh, o.model_materials) {
                (MeshRef::Gltf(p), true) => {
                    let Ok(model) = crate::gltf_import::load_model(p) else { continue };
                    let from_model = |s: &MapSource| match s {
                        MapSource::Gltf { image, .. } => model.images.get(*image)?.clone().map(|img| (Vec::new(), img)),
                        MapSource::File(_) => None,
                    };
                    for (i, m) in model.materials.iter().enumerate() {
                        let part = MaterialPart { object, gltf_material: Some(i) };
                        match o.material_patches.get(&i) {
                            Some(patch) => {
                                let mut patched = m.clone();
                                patch.apply(&mut patched);
                                // Replaced textures are files; the model's own stay its images.
                                let both = |s: &MapSource| from_model(s).or_else(|| from_file(s));
                                once(part, &patched, &both);
                            }
                            None => once(part, m, &from_model),
                        }
                    }
                }
                _ => once(MaterialPart { object, gltf_material: None }, &o.material, &from_file),
            }
        }
        out
    }

    /// The key glTF material `index` of object `object` has in `desc.objects[object].materials`:
    /// the key the scene already gives it, else its name where that is unique, else `"#index"`.
    pub fn model_material_key(&self, object: usize, index: usize, names: &[Option<String>]) -> String {
        if let Some(o) = self.desc.objects.get(object)
            && let Some(key) = o.materials.keys().find(|k| model_material_index(names, k) == Ok(index))
        {
            return key.clone();
        }
        match names.get(index).cloned().flatten() {
            Some(n) if !n.starts_with('#') && model_material_index(names, &n) == Ok(index) => n,
            _ => format!("#{index}"),
        }
    }

    /// Sets the scene's override of glTF material `index` of object `object`, in the
    /// description (what saving writes) and in the resolved patches (what renders). An empty
    /// override removes the entry: the material is the model's again.
    pub fn set_model_override(
        &mut self,
        object: usize,
        index: usize,
        names: &[Option<String>],
        value: MaterialOverride,
    ) -> Result<(), AssetError> {
        let key = self.model_material_key(object, index, names);
        let base = self.source.parent();
        let (Some(o), Some(desc)) = (self.objects.get_mut(object), self.desc.objects.get_mut(object)) else {
            return Ok(());
        };
        // One key per material: any other naming the same one goes.
        desc.materials.retain(|k, _| *k == key || model_material_index(names, k) != Ok(index));
        if value == MaterialOverride::default() {
            desc.materials.remove(&key);
            o.material_patches.remove(&index);
        } else {
            o.material_patches.insert(index, value.resolve(&base)?);
            desc.materials.insert(key, value);
        }
        Ok(())
    }

    /// Re-derives what each object draws with from its description, after the description was
    /// edited (undo, a whole-model material set or cleared): whether a glTF object uses its
    /// model's materials, and its resolved overrides. An override that no longer resolves is a
    /// warning, as on a reload.
    pub fn sync_model_materials(&mut self) {
        let base = self.source.parent();
        for (o, desc) in self.objects.iter_mut().zip(&self.desc.objects) {
            let MeshRef::Gltf(model) = &o.mesh else { continue };
            o.model_materials = desc.material.is_none();
            // What the description no longer says must not keep rendering.
            o.material_patches.clear();
            if desc.materials.is_empty() {
                continue;
            }
            let mut warn = |w: String| {
                if !self.warnings.contains(&w) {
                    self.warnings.push(w);
                }
            };
            if o.model_material_names.is_none() {
                match crate::gltf_import::material_names(model) {
                    Ok(n) => o.model_material_names = Some(n),
                    Err(e) => {
                        warn(e.to_string());
                        continue;
                    }
                }
            }
            let Some(names) = &o.model_material_names else { continue };
            for (key, ov) in &desc.materials {
                match model_material_index(&names, key).map(|i| (i, ov.resolve(&base))) {
                    Ok((i, Ok(patch))) => {
                        o.material_patches.entry(i).or_insert(patch);
                    }
                    Ok((_, Err(e))) => warn(e.to_string()),
                    Err(available) => warn(format!(
                        "{}: no material {key:?} (it has {})",
                        model.display_path().display(),
                        available.join(", ")
                    )),
                }
            }
        }
    }

    /// Re-resolves [`Scene::environment_map`] from `desc.environment.map` against the scene
    /// file, after the description was edited (the workbench's panel, undo). A path that does
    /// not resolve leaves no map.
    pub fn sync_environment_map(&mut self) {
        self.environment_map = self.desc.environment.map.as_deref().and_then(|m| self.source.parent().join(m).ok());
    }

    pub fn brdf(&self) -> BrdfModel {
        self.desc.render.brdf
    }
}
