//! Material files: the PBR parameters of one surface, as constants or maps.
//!
//! A material is a small TOML file in `materials/` (or an inline `[objects.material]` table in a
//! scene). Every parameter is either a constant or a map; when both are given, the constant
//! multiplies the map, as glTF's factors do. Map paths resolve against the file that names them.
//! No `wgpu` here: the renderer turns a [`Material`] into GPU resources.

pub mod lint;
pub mod merge;
pub mod overrides;

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::settings::ParamValue;
use crate::shaders::ShaderError;
use crate::shaders::user::UserMaterialShader;

use crate::assets::{AssetError, AssetPath};
use crate::toml_doc::{DocError, TomlDoc};

/// Default base colour when neither `albedo` nor `albedo_map` is given (linear RGB).
pub const DEFAULT_ALBEDO: [f32; 3] = [0.8, 0.8, 0.8];
/// Default perceptual roughness when neither `roughness` nor `roughness_map` is used.
pub const DEFAULT_ROUGHNESS: f32 = 0.5;

/// A material as written in a file. Field names are the file's keys.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MaterialDesc {
    /// Display name (default: the file stem).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Base colour, linear RGB in [0, 1] (default: 0.8 grey, or 1 as a factor on `albedo_map`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub albedo: Option<[f32; 3]>,
    /// Base colour map, sRGB-encoded image.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub albedo_map: Option<MapDesc>,
    /// Perceptual roughness in [0, 1]; α = roughness² (default: 0.5, or 1 as a factor on the map).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub roughness: Option<f32>,
    /// Perceptual roughness map, linear, red channel unless `channel` names another.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub roughness_map: Option<MapDesc>,
    /// Metalness in [0, 1] (default: 0, or 1 as a factor on the map).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metallic: Option<f32>,
    /// Metalness map, linear, red channel unless `channel` names another.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metallic_map: Option<MapDesc>,
    /// Tangent-space normal map, linear, OpenGL convention (+Y up).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normal_map: Option<MapDesc>,
    /// Scale of the normal map's XY perturbation (default: 1). Valid range: [0, 10].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normal_scale: Option<f32>,
    /// Multiplies the mesh's texture coordinates: [2, 2] repeats the maps twice (default: [1, 1]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uv_scale: Option<[f32; 2]>,
    /// Emitted radiance, linear RGB, W/(sr·m²) in scene units (default: 0, or 1 as a factor on the map).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub emissive: Option<[f32; 3]>,
    /// Emission map, sRGB-encoded image.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub emissive_map: Option<MapDesc>,
    /// Ambient-occlusion map, linear, red channel unless `channel` names another; scales the
    /// ambient term only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub occlusion_map: Option<MapDesc>,
    /// How much of the occlusion map applies, in [0, 1] (default: 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub occlusion_strength: Option<f32>,
    /// Sample `roughness_map` (default: true). Off uses the constant: the seed's key 3.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub use_roughness_map: Option<bool>,
    /// Sample `metallic_map` (default: true). Off uses the constant: the seed's key 4.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub use_metallic_map: Option<bool>,
    /// A user material's WGSL file, resolved against this file like map paths (or
    /// `builtin:shaders/user/…`): it defines `fn material(in: MaterialInput) -> MaterialOutput`,
    /// which sees this file's values and returns what Kiln lights (README, "Write your own").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shader: Option<String>,
    /// Values of the shader's `struct Params` fields; a field left out takes its `@default`.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub params: BTreeMap<String, ParamValue>,
}

/// A map as written in a material file: a path (`"maps/r.png"`), or a table naming the channel
/// that holds the value (`{ path = "maps/orm.png", channel = "g" }`), so packed ORM textures work.
/// `channel` applies to the single-value maps: roughness, metallic and occlusion.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum MapDesc {
    Path(String),
    Layout(MapLayout),
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapLayout {
    /// Image path, relative to the material file.
    pub path: String,
    /// `r`, `g`, `b` or `a` (default: `r`; a grey single-channel image has the value in all three).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub channel: Option<Channel>,
}

// By hand rather than `untagged`, so that a mistake inside the table is reported as itself.
impl<'de> Deserialize<'de> for MapDesc {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct MapVisitor;
        impl<'de> serde::de::Visitor<'de> for MapVisitor {
            type Value = MapDesc;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an image path or a table { path = \"...\", channel = \"r\" | \"g\" | \"b\" | \"a\" }")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<MapDesc, E> {
                Ok(MapDesc::Path(v.to_string()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<MapDesc, A::Error> {
                MapLayout::deserialize(serde::de::value::MapAccessDeserializer::new(map)).map(MapDesc::Layout)
            }
        }
        d.deserialize_any(MapVisitor)
    }
}

impl MapDesc {
    pub fn path(&self) -> &str {
        match self {
            MapDesc::Path(p) => p,
            MapDesc::Layout(l) => &l.path,
        }
    }

    pub fn channel(&self) -> Option<Channel> {
        match self {
            MapDesc::Path(_) => None,
            MapDesc::Layout(l) => l.channel,
        }
    }

    /// The same map with its path replaced.
    pub fn with_path(&self, path: String) -> MapDesc {
        match self {
            MapDesc::Path(_) => MapDesc::Path(path),
            MapDesc::Layout(l) => MapDesc::Layout(MapLayout { path, channel: l.channel }),
        }
    }
}

/// The maps a material can have; also the bits of a pipeline variant key.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MapSlot {
    Albedo,
    Roughness,
    Metallic,
    Normal,
    Emissive,
    /// Ambient occlusion (glTF `occlusionTexture`), linear; scales the ambient term only.
    Occlusion,
}

impl MapSlot {
    pub const ALL: [MapSlot; 6] = [
        MapSlot::Albedo,
        MapSlot::Roughness,
        MapSlot::Metallic,
        MapSlot::Normal,
        MapSlot::Emissive,
        MapSlot::Occlusion,
    ];

    /// Colour maps are sRGB-encoded; data maps are linear.
    pub fn is_srgb(self) -> bool {
        matches!(self, MapSlot::Albedo | MapSlot::Emissive)
    }

    pub fn key(self) -> &'static str {
        match self {
            MapSlot::Albedo => "albedo_map",
            MapSlot::Roughness => "roughness_map",
            MapSlot::Metallic => "metallic_map",
            MapSlot::Normal => "normal_map",
            MapSlot::Emissive => "emissive_map",
            MapSlot::Occlusion => "occlusion_map",
        }
    }

    /// The shader define that enables sampling this map.
    pub fn define(self) -> &'static str {
        match self {
            MapSlot::Albedo => "ALBEDO_MAP",
            MapSlot::Roughness => "ROUGHNESS_MAP",
            MapSlot::Metallic => "METALLIC_MAP",
            MapSlot::Normal => "NORMAL_MAP",
            MapSlot::Emissive => "EMISSIVE_MAP",
            MapSlot::Occlusion => "OCCLUSION_MAP",
        }
    }
}

/// Where a map's pixels come from.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum MapSource {
    /// An image file named by a material file.
    File(AssetPath),
    /// Image `image` of the glTF file `model`: embedded in it, or a file it names. The renderer
    /// decodes it when it loads the model.
    Gltf { model: AssetPath, image: usize },
}

impl MapSource {
    /// The path as a user would recognise it (a glTF image is shown as `model.glb#image2`).
    pub fn display_path(&self) -> std::path::PathBuf {
        match self {
            MapSource::File(p) => p.display_path(),
            MapSource::Gltf { model, image } => {
                let mut s = model.display_path().into_os_string();
                s.push(format!("#image{image}"));
                s.into()
            }
        }
    }

    /// The file on disk whose change invalidates this map.
    pub fn disk_path(&self) -> Option<std::path::PathBuf> {
        match self {
            MapSource::File(p) => p.disk_path(),
            MapSource::Gltf { model, .. } => model.disk_path(),
        }
    }
}

/// Which channel of a map holds a scalar parameter (packed ORM textures).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Channel {
    #[default]
    R,
    G,
    B,
    A,
}

impl Channel {
    /// A mask whose dot product with an RGBA sample picks this channel.
    pub fn mask(self) -> [f32; 4] {
        let mut m = [0.0; 4];
        m[self as usize] = 1.0;
        m
    }
}

/// How a material's coverage is used (glTF `alphaMode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AlphaMode {
    /// Alpha is ignored; the surface is fully opaque.
    #[default]
    Opaque,
    /// Fragments with alpha below `alpha_cutoff` are discarded, the rest are opaque.
    Mask,
    /// Alpha-blended over what is behind it (drawn after the opaque objects, back to front).
    Blend,
}

/// Texture addressing outside [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Wrap {
    #[default]
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

/// How a material's maps are sampled (glTF samplers). Filters are linear unless `nearest`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct SamplerDesc {
    pub wrap_u: Wrap,
    pub wrap_v: Wrap,
    /// Magnification filter is nearest-neighbour.
    pub mag_nearest: bool,
    /// Minification filter is nearest-neighbour.
    pub min_nearest: bool,
    /// Mip levels are chosen nearest rather than blended.
    pub mip_nearest: bool,
}

/// A material with defaults applied and map paths resolved. This is what the renderer reads.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    pub name: String,
    pub albedo: [f32; 3],
    pub roughness: f32,
    pub metallic: f32,
    pub normal_scale: f32,
    pub uv_scale: [f32; 2],
    pub emissive: [f32; 3],
    /// Maps that will be sampled (absent, or switched off by `use_*_map`, means not sampled).
    pub maps: Vec<(MapSlot, MapSource)>,
    /// Base colour alpha factor in [0, 1] (default: 1); used by `Mask` and `Blend`.
    pub alpha: f32,
    pub alpha_mode: AlphaMode,
    /// `Mask` discards fragments whose alpha is below this (default: 0.5, glTF's default).
    pub alpha_cutoff: f32,
    /// Back faces are shaded with their own side's normal; when false they are culled
    /// (default: true for material files, glTF's `doubleSided` for glTF materials).
    pub double_sided: bool,
    /// Strength of the occlusion map in [0, 1] (default: 1).
    pub occlusion_strength: f32,
    /// Texture-coordinate transform applied to every map: uv' = offset + R(rotation)·(uv·scale)
    /// (KHR_texture_transform; `uv_scale` is the scale). Offset in UV units, rotation radians.
    pub uv_offset: [f32; 2],
    pub uv_rotation: f32,
    /// The channel of the roughness, metallic and occlusion maps that holds the value.
    pub roughness_channel: Channel,
    pub metallic_channel: Channel,
    pub occlusion_channel: Channel,
    pub sampler: SamplerDesc,
    /// The description it came from, with map paths as written.
    pub desc: MaterialDesc,
    /// The folder the map paths resolve against.
    pub base: AssetPath,
    /// `shader`, resolved and checked: the last version that validated.
    pub shader: Option<Arc<UserMaterialShader>>,
    /// Why the shader file does not validate now (it keeps running `shader`, its last good
    /// version); set by a refresh after the file changed.
    pub shader_error: Option<String>,
}

#[derive(Debug, thiserror::Error)]
pub enum MaterialError {
    #[error(transparent)]
    Doc(#[from] DocError),
    #[error(transparent)]
    Asset(#[from] AssetError),
    /// The material's user shader does not validate.
    #[error("{0}")]
    Shader(#[from] ShaderError),
}

impl Material {
    /// Values of the user shader's params the shader's fields refuse, as (key, message) with keys
    /// relative to the material: the wrong number of components, or outside the field's @range.
    pub fn param_problems(&self) -> Vec<(String, String)> {
        let Some(layout) = self.shader.as_ref().and_then(|s| s.params.as_ref()) else { return vec![] };
        crate::shaders::params::value_problems(layout, &self.desc.params, "params.")
    }

    /// Reads the user shader again (a `.wgsl` file changed); a file that does not validate keeps
    /// the last good version and records why.
    pub fn refresh_shader(&mut self) {
        let Some(p) = &self.desc.shader else { return };
        let defines = map_defines(&self.maps);
        let loaded = self.base.join(p).map_err(MaterialError::from).and_then(|path| {
            crate::shaders::user::load_material(&crate::shaders::ShaderLibrary::from_working_dir(), &path, &defines)
                .map_err(MaterialError::from)
        });
        match loaded {
            Ok(s) => {
                if self.shader.as_deref() != Some(&s) {
                    self.shader = Some(Arc::new(s));
                }
                self.shader_error = None;
            }
            Err(e) => self.shader_error = Some(e.to_string()),
        }
    }

    /// The map in `slot`, if it is sampled.
    pub fn map(&self, slot: MapSlot) -> Option<&MapSource> {
        self.maps.iter().find(|(s, _)| *s == slot).map(|(_, p)| p)
    }

    /// Bit set of sampled maps, in [`MapSlot::ALL`] order.
    pub fn map_mask(&self) -> u32 {
        MapSlot::ALL.iter().enumerate().filter(|(_, s)| self.map(**s).is_some()).map(|(i, _)| 1 << i).sum()
    }
}

impl MaterialDesc {
    /// The map description in `slot`, if sampled.
    pub fn map_desc(&self, slot: MapSlot) -> Option<&MapDesc> {
        match slot {
            MapSlot::Albedo => self.albedo_map.as_ref(),
            MapSlot::Roughness => self.roughness_map.as_ref().filter(|_| self.use_roughness_map.unwrap_or(true)),
            MapSlot::Metallic => self.metallic_map.as_ref().filter(|_| self.use_metallic_map.unwrap_or(true)),
            MapSlot::Normal => self.normal_map.as_ref(),
            MapSlot::Emissive => self.emissive_map.as_ref(),
            MapSlot::Occlusion => self.occlusion_map.as_ref(),
        }
    }

    /// This description with its map paths, written against folder `base`, rewritten to resolve
    /// from `dir` (a file written elsewhere); a path that does not resolve stays as it is.
    pub fn with_maps_relative_to(mut self, base: &AssetPath, dir: &Path) -> MaterialDesc {
        for map in self.map_fields_mut().into_iter().flatten() {
            if let Ok(a) = base.join(map.path()) {
                *map = map.with_path(a.relative_to(dir));
            }
        }
        self
    }

    /// Every map field, for rewriting paths.
    pub fn map_fields_mut(&mut self) -> [&mut Option<MapDesc>; 6] {
        [
            &mut self.albedo_map,
            &mut self.roughness_map,
            &mut self.metallic_map,
            &mut self.normal_map,
            &mut self.emissive_map,
            &mut self.occlusion_map,
        ]
    }

    /// Range checks, as (key, message) pairs; keys are relative to the material.
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        for (k, v) in &self.params {
            if v.0.is_empty() || v.0.iter().any(|x| !x.is_finite()) {
                out.push((format!("params.{k}"), format!("must be finite numbers, got {:?}", v.0)));
            }
        }
        let mut unit = |key: &str, v: f32| {
            if !v.is_finite() {
                out.push((key.to_string(), format!("must be a finite number, got {v}")));
            } else if !(0.0..=1.0).contains(&v) {
                out.push((key.to_string(), format!("must be in [0, 1], got {v}")));
            }
        };
        if let Some(a) = self.albedo {
            for (i, c) in a.iter().enumerate() {
                unit(&format!("albedo[{i}]"), *c);
            }
        }
        if let Some(r) = self.roughness {
            unit("roughness", r);
        }
        if let Some(m) = self.metallic {
            unit("metallic", m);
        }
        if let Some(s) = self.occlusion_strength {
            unit("occlusion_strength", s);
        }
        for (key, map) in
            [("albedo_map", &self.albedo_map), ("normal_map", &self.normal_map), ("emissive_map", &self.emissive_map)]
        {
            if let Some(c) = map.as_ref().and_then(MapDesc::channel) {
                out.push((
                    format!("{key}.channel"),
                    format!("`{c:?}`: a channel applies only to roughness_map, metallic_map and occlusion_map"),
                ));
            }
        }
        if let Some(s) = self.normal_scale {
            if !s.is_finite() || !(0.0..=10.0).contains(&s) {
                out.push(("normal_scale".into(), format!("must be in [0, 10], got {s}")));
            }
        }
        if let Some(uv) = self.uv_scale {
            if uv.iter().any(|c| !c.is_finite() || *c == 0.0) {
                out.push(("uv_scale".into(), format!("must be finite and non-zero, got {uv:?}")));
            }
        }
        if let Some(e) = self.emissive {
            for (i, c) in e.iter().enumerate() {
                if !c.is_finite() || *c < 0.0 {
                    out.push((format!("emissive[{i}]"), format!("must be a finite number ≥ 0, got {c}")));
                }
            }
        }
        out
    }

    /// Applies defaults, resolves map paths against `base` and loads the user shader.
    pub fn resolve(&self, fallback_name: &str, base: &AssetPath) -> Result<Material, MaterialError> {
        let mut maps = Vec::new();
        for slot in MapSlot::ALL {
            if let Some(m) = self.map_desc(slot) {
                maps.push((slot, MapSource::File(base.join(m.path())?)));
            }
        }
        let shader = match &self.shader {
            Some(p) => Some(Arc::new(crate::shaders::user::load_material(
                &crate::shaders::ShaderLibrary::from_working_dir(),
                &base.join(p)?,
                &map_defines(&maps),
            )?)),
            None => None,
        };
        let has = |slot: MapSlot| maps.iter().any(|(s, _)| *s == slot);
        let factor_or = |v: Option<f32>, mapped: bool, default: f32| v.unwrap_or(if mapped { 1.0 } else { default });
        Ok(Material {
            name: self.name.clone().unwrap_or_else(|| fallback_name.to_string()),
            albedo: self.albedo.unwrap_or(if has(MapSlot::Albedo) { [1.0; 3] } else { DEFAULT_ALBEDO }),
            roughness: factor_or(self.roughness, has(MapSlot::Roughness), DEFAULT_ROUGHNESS),
            metallic: factor_or(self.metallic, has(MapSlot::Metallic), 0.0),
            normal_scale: self.normal_scale.unwrap_or(1.0),
            uv_scale: self.uv_scale.unwrap_or([1.0; 2]),
            emissive: self.emissive.unwrap_or(if has(MapSlot::Emissive) { [1.0; 3] } else { [0.0; 3] }),
            maps,
            alpha: 1.0,
            alpha_mode: AlphaMode::Opaque,
            alpha_cutoff: 0.5,
            double_sided: true,
            occlusion_strength: self.occlusion_strength.unwrap_or(1.0),
            uv_offset: [0.0; 2],
            uv_rotation: 0.0,
            roughness_channel: self.roughness_map.as_ref().and_then(MapDesc::channel).unwrap_or_default(),
            metallic_channel: self.metallic_map.as_ref().and_then(MapDesc::channel).unwrap_or_default(),
            occlusion_channel: self.occlusion_map.as_ref().and_then(MapDesc::channel).unwrap_or_default(),
            sampler: SamplerDesc::default(),
            desc: self.clone(),
            base: base.clone(),
            shader,
            shader_error: None,
        })
    }
}

/// The lighting pass's defines for a material with `maps` (what its user shader is checked with).
fn map_defines(maps: &[(MapSlot, MapSource)]) -> Vec<&'static str> {
    let mut d: Vec<&'static str> = maps.iter().map(|(s, _)| s.define()).collect();
    if !d.is_empty() {
        d.push("ANY_MAP");
    }
    d
}

/// Parses and checks a material file.
pub fn load_material(path: &AssetPath) -> Result<Material, MaterialError> {
    let text = path.read_to_string()?;
    let display = path.display_path();
    let doc = TomlDoc::parse(&display, &text)?;
    let desc: MaterialDesc = doc.deserialize()?;
    if let Some((key, msg)) = desc.problems().into_iter().next() {
        return Err(doc.error(Some(&key), msg).into());
    }
    let stem = Path::new(&display).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let material = desc.resolve(&stem, &path.parent())?;
    if let Some((key, msg)) = material.param_problems().into_iter().next() {
        return Err(doc.error(Some(&key), msg).into());
    }
    Ok(material)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn desc(text: &str) -> Result<MaterialDesc, String> {
        let doc = TomlDoc::parse(Path::new("m.toml"), text).map_err(|e| e.to_string())?;
        let d: MaterialDesc = doc.deserialize().map_err(|e| e.to_string())?;
        match d.problems().into_iter().next() {
            Some((key, msg)) => Err(doc.error(Some(&key), msg).to_string()),
            None => Ok(d),
        }
    }

    #[test]
    fn a_map_names_the_channel_that_holds_its_value() {
        let d = desc(
            "roughness_map = { path = \"orm.png\", channel = \"g\" }\n\
             metallic_map = { path = \"orm.png\", channel = \"b\" }\n\
             occlusion_map = \"orm.png\"\nocclusion_strength = 0.5\nalbedo_map = \"albedo.png\"\n",
        )
        .unwrap();
        let m = d.resolve("m", &AssetPath::File("/x".into())).unwrap();
        assert_eq!(
            (m.roughness_channel, m.metallic_channel, m.occlusion_channel),
            (Channel::G, Channel::B, Channel::R)
        );
        assert_eq!(m.occlusion_strength, 0.5);
        assert_eq!(m.map(MapSlot::Roughness), Some(&MapSource::File(AssetPath::File("/x/orm.png".into()))));
        assert_eq!(m.map(MapSlot::Roughness), m.map(MapSlot::Occlusion));
        assert_eq!(m.map_mask().count_ones(), 4);
        // The table form round-trips through TOML as written.
        let text = toml::to_string(&d).unwrap();
        assert!(text.contains("channel = \"g\""), "{text}");
        assert_eq!(toml::from_str::<MaterialDesc>(&text).unwrap(), d);
    }

    #[test]
    fn map_layout_mistakes_are_reported_by_key() {
        let e = desc("roughness_map = { path = \"orm.png\", channel = \"x\" }\n").unwrap_err();
        assert!(e.contains("m.toml:1") && e.contains("unknown variant `x`"), "{e}");
        let e = desc("roughness_map = { path = \"orm.png\", chanel = \"g\" }\n").unwrap_err();
        assert!(e.contains("unknown field `chanel`"), "{e}");
        let e = desc("albedo_map = { path = \"a.png\", channel = \"g\" }\n").unwrap_err();
        assert!(e.contains("albedo_map") && e.contains("applies only to"), "{e}");
    }
}
