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

/// `[[lights]]` `kind`: what sort of light it is (default: `point`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LightKind {
    /// Isotropic, at `position`: `intensity` is W/sr.
    #[default]
    Point,
    /// A cone from `position` along `direction`: `intensity` is W/sr on the axis, with
    /// KHR_lights_punctual's falloff between `inner_cone_deg` and `outer_cone_deg`.
    Spot,
    /// At infinity, travelling along `direction`: `intensity` is irradiance in W/m² on a surface
    /// facing it.
    Directional,
}

impl LightKind {
    pub const ALL: [LightKind; 3] = [LightKind::Point, LightKind::Spot, LightKind::Directional];

    pub fn name(self) -> &'static str {
        match self {
            LightKind::Point => "point",
            LightKind::Spot => "spot",
            LightKind::Directional => "directional",
        }
    }

    /// The value `kind` of the GPU light record and of the f64 reference's light (`LIGHT_*` in
    /// shaders/lights.wgsl).
    pub fn shader_id(self) -> u32 {
        match self {
            LightKind::Point => 0,
            LightKind::Spot => 1,
            LightKind::Directional => 2,
        }
    }
}

/// `[[lights]]` `range_window`: how a light with a `range` fades to 0 there (default: `smooth`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RangeWindow {
    /// saturate(1 − (d/range)⁴)² (Karis 2013, as Frostbite and Filament).
    #[default]
    Smooth,
    /// saturate(1 − (d/range)⁴), not squared: KHR_lights_punctual's recommendation, which a
    /// light imported from glTF keeps.
    Gltf,
}

impl RangeWindow {
    /// The value `range_window` of the GPU light record (`RANGE_WINDOW_*` in shaders/lights.wgsl).
    pub fn shader_id(self) -> u32 {
        match self {
            RangeWindow::Smooth => 0,
            RangeWindow::Gltf => 1,
        }
    }
}

/// The keys of `[[lights]]` that only some kinds take, and which: the one table validation
/// reads, so that the rule is the same for every kind and key.
pub const LIGHT_KEYS_BY_KIND: &[(&str, &[LightKind])] = &[
    ("position", &[LightKind::Point, LightKind::Spot]),
    ("range", &[LightKind::Point, LightKind::Spot]),
    ("range_window", &[LightKind::Point, LightKind::Spot]),
    ("emitter", &[LightKind::Point, LightKind::Spot, LightKind::Directional]),
    ("emitter_radius", &[LightKind::Point, LightKind::Spot]),
    ("direction", &[LightKind::Spot, LightKind::Directional]),
    ("inner_cone_deg", &[LightKind::Spot]),
    ("outer_cone_deg", &[LightKind::Spot]),
    ("angular_diameter_deg", &[LightKind::Directional]),
];

/// `[[lights]]`: a point, spot or directional light. `color` and `intensity` apply to every
/// kind; the other keys only to the kinds [`LIGHT_KEYS_BY_KIND`] names, so they are `Option`s
/// (given or not) and are read through the methods below, which supply the defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LightDesc {
    /// `point`, `spot` or `directional` (default: point).
    pub kind: LightKind,
    /// Linear RGB tint, multiplies `intensity` (default: white).
    pub color: [f32; 3],
    /// Point and spot: radiant intensity, W/sr (on the axis for a spot); irradiance falls off as
    /// intensity / d². Directional: irradiance, W/m², on a surface facing the light (default: 10).
    pub intensity: f32,
    /// Cast shadows (default: false): a point light (and a spot wider than 60°) through six
    /// faces of a cube, a spot through one perspective map, the sun through one orthographic map
    /// fitted to the casters. `[render.shadows]` sets how.
    pub shadows: bool,
    /// Point and spot: world-space position, metres (default: origin).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position: Option<[f32; 3]>,
    /// Point and spot: range, metres: 0 is unbounded, otherwise a window reaching 0 at `range`
    /// (default: 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range: Option<f32>,
    /// Point and spot: the window's shape, `smooth` or `gltf` (default: smooth).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range_window: Option<RangeWindow>,
    /// Draw the light (default: false): point and spot as a small glowing sphere whose radiance
    /// matches the intensity, directional as a sun disc at infinity of the matching radiance.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub emitter: Option<bool>,
    /// Point and spot: radius of the emitter sphere, metres (default: 0.05).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub emitter_radius: Option<f32>,
    /// Spot and directional: where the light points (travels), normalised on load. Required.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub direction: Option<[f32; 3]>,
    /// Spot: half-angle, degrees, inside which the cone is at full intensity (default: 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inner_cone_deg: Option<f32>,
    /// Spot: half-angle, degrees, outside which it is dark (default: 45). 0 ≤ inner ≤ outer ≤ 90,
    /// outer > 0; inner = outer is a hard edge.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub outer_cone_deg: Option<f32>,
    /// Directional: the light's angular diameter, degrees, in (0, 90] (default: 0.53, the sun's).
    /// It sizes the sun disc `emitter` draws.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angular_diameter_deg: Option<f32>,
}

impl Default for LightDesc {
    fn default() -> Self {
        LightDesc {
            kind: LightKind::Point,
            color: [1.0; 3],
            intensity: 10.0,
            shadows: false,
            position: None,
            range: None,
            range_window: None,
            emitter: None,
            emitter_radius: None,
            direction: None,
            inner_cone_deg: None,
            outer_cone_deg: None,
            angular_diameter_deg: None,
        }
    }
}

impl LightDesc {
    pub const DEFAULT_EMITTER_RADIUS: f32 = 0.05;
    pub const DEFAULT_INNER_CONE_DEG: f32 = 0.0;
    pub const DEFAULT_OUTER_CONE_DEG: f32 = 45.0;
    /// The sun's angular diameter seen from the Earth, degrees.
    pub const DEFAULT_ANGULAR_DIAMETER_DEG: f32 = 0.53;
    /// Where a spot or directional light points when it has no valid `direction`: straight down.
    pub const FALLBACK_DIRECTION: [f32; 3] = [0.0, -1.0, 0.0];

    /// A point light at `position`.
    pub fn point(position: [f32; 3]) -> Self {
        LightDesc { position: Some(position), ..Default::default() }
    }

    /// A spot light at `position` pointing along `direction`, with glTF's default cone.
    pub fn spot(position: [f32; 3], direction: [f32; 3]) -> Self {
        LightDesc { kind: LightKind::Spot, position: Some(position), direction: Some(direction), ..Default::default() }
    }

    /// A directional light travelling along `direction`.
    pub fn directional(direction: [f32; 3]) -> Self {
        LightDesc { kind: LightKind::Directional, direction: Some(direction), ..Default::default() }
    }

    /// Whether the kind takes `key` (one of [`LIGHT_KEYS_BY_KIND`]; a key for every kind is true).
    pub fn takes(kind: LightKind, key: &str) -> bool {
        LIGHT_KEYS_BY_KIND.iter().find(|(k, _)| *k == key).is_none_or(|(_, kinds)| kinds.contains(&kind))
    }

    /// The kind-specific keys given, as (key, given).
    pub fn kind_keys_given(&self) -> [(&'static str, bool); 9] {
        let LightDesc {
            kind: _,
            color: _,
            intensity: _,
            shadows: _,
            position,
            range,
            range_window,
            emitter,
            emitter_radius,
            direction,
            inner_cone_deg,
            outer_cone_deg,
            angular_diameter_deg,
        } = self;
        [
            ("position", position.is_some()),
            ("range", range.is_some()),
            ("range_window", range_window.is_some()),
            ("emitter", emitter.is_some()),
            ("emitter_radius", emitter_radius.is_some()),
            ("direction", direction.is_some()),
            ("inner_cone_deg", inner_cone_deg.is_some()),
            ("outer_cone_deg", outer_cone_deg.is_some()),
            ("angular_diameter_deg", angular_diameter_deg.is_some()),
        ]
    }

    /// World-space position (the origin when not given; unused by a directional light).
    pub fn position(&self) -> Vec3 {
        Vec3::from(self.position.unwrap_or([0.0; 3]))
    }

    /// Range, metres, 0 when unbounded.
    pub fn range(&self) -> f32 {
        self.range.unwrap_or(0.0)
    }

    pub fn range_window(&self) -> RangeWindow {
        self.range_window.unwrap_or_default()
    }

    pub fn emitter(&self) -> bool {
        self.emitter.unwrap_or(false)
    }

    pub fn emitter_radius(&self) -> f32 {
        self.emitter_radius.unwrap_or(Self::DEFAULT_EMITTER_RADIUS)
    }

    /// The unit direction the light travels along; straight down when none is given or it cannot
    /// be normalised (validation refuses both for the kinds that need one).
    pub fn direction(&self) -> Vec3 {
        self.direction.map(Vec3::from).and_then(|d| d.try_normalize()).unwrap_or(Vec3::from(Self::FALLBACK_DIRECTION))
    }

    pub fn inner_cone_deg(&self) -> f32 {
        self.inner_cone_deg.unwrap_or(Self::DEFAULT_INNER_CONE_DEG)
    }

    pub fn outer_cone_deg(&self) -> f32 {
        self.outer_cone_deg.unwrap_or(Self::DEFAULT_OUTER_CONE_DEG)
    }

    pub fn angular_diameter_deg(&self) -> f32 {
        self.angular_diameter_deg.unwrap_or(Self::DEFAULT_ANGULAR_DIAMETER_DEG)
    }

    /// Linear RGB colour × intensity: W/sr per channel for point and spot, W/m² for directional.
    pub fn scaled_color(&self) -> Vec3 {
        Vec3::from(self.color) * self.intensity
    }

    /// KHR_lights_punctual's cone as the GPU evaluates it: (s, 1 − cos θo), with the falloff
    /// saturate(cos θ·s − cos θo·s)² written as saturate(((1 − cos θo) − (1 − cos θ))·s)², which
    /// is the same number but, with 1 − cos θ taken from |axis − w|²/2, keeps f32 precision for
    /// narrow cones. s = 1/max(cos θi − cos θo, 1e-4). (0, 0) for point and directional lights.
    pub fn cone_scale_versine(&self) -> (f32, f32) {
        if self.kind != LightKind::Spot {
            return (0.0, 0.0);
        }
        let versine = |deg: f32| 2.0 * ((deg as f64).to_radians() * 0.5).sin().powi(2);
        let (inner, outer) = (versine(self.inner_cone_deg()), versine(self.outer_cone_deg()));
        let scale = 1.0 / (outer - inner).max(SPOT_MIN_COS_DIFFERENCE);
        (scale as f32, outer as f32)
    }

    /// The solid angle of a directional light's disc, sr: 2π(1 − cos(diameter/2)).
    pub fn sun_solid_angle(&self) -> f64 {
        let half = (self.angular_diameter_deg() as f64).to_radians() * 0.5;
        // 1 − cos x = 2 sin²(x/2), exact for the small angles a sun has.
        2.0 * std::f64::consts::PI * 2.0 * (half * 0.5).sin().powi(2)
    }
}

/// How far along the view a sun disc is drawn, as a fraction of the camera's far distance: behind
/// everything the camera can see, and inside the depth range.
pub const SUN_DISC_FAR_FRACTION: f32 = 0.98;

impl LightDesc {
    /// A directional light's emitter, the sun disc: a sphere centred `SUN_DISC_FAR_FRACTION` of
    /// `far` from `eye` toward the light, whose radius makes it subtend the angular diameter from
    /// the eye, and whose radiance L = E/Ω gives the light's irradiance E over its solid angle
    /// Ω = 2π(1 − cos(diameter/2)). Kept at a fixed distance from the eye it shows no parallax,
    /// as a disc at infinity would, and it occludes and is occluded like any geometry (so sun
    /// shafts see it through the depth buffer). `None` for other kinds or without `emitter`.
    /// Returns (centre, radius, radiance).
    pub fn sun_disc(&self, eye: Vec3, far: f32) -> Option<(Vec3, f32, Vec3)> {
        if self.kind != LightKind::Directional || !self.emitter() {
            return None;
        }
        let distance = SUN_DISC_FAR_FRACTION * far;
        let half = (self.angular_diameter_deg() as f64).to_radians() * 0.5;
        let radius = (distance as f64 * half.sin()) as f32;
        let radiance = self.scaled_color().as_dvec3() / self.sun_solid_angle();
        Some((eye - self.direction() * distance, radius, radiance.as_vec3()))
    }
}

/// KHR_lights_punctual's floor on cos(inner) − cos(outer), which keeps inner = outer finite.
pub const SPOT_MIN_COS_DIFFERENCE: f64 = 1e-4;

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
