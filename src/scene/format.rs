//! The scene file's format: the serde structs a TOML scene file is read into and written from,
//! each field's default and meaning documented where it is declared (README.md's "Scene format"
//! is this module in prose). Plain data: checking is [`super::validate`]'s, resolving
//! [`super::resolve`]'s.

use std::collections::BTreeMap;

use glam::{EulerRot, Mat4, Quat, Vec3};
use serde::{Deserialize, Serialize};

use super::framing;
use crate::material::MaterialDesc;
use crate::material::overrides::MaterialOverride;
use crate::settings::{PostSettings, RenderSettings};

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
