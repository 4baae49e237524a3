//! Per-material overrides of a glTF model: `[objects.materials."MetalPartsMat"]` in a scene.
//!
//! An override sets glTF's own values with glTF's meaning: a factor multiplies its texture, as
//! in the model. A texture is replaced by a path (resolved against the scene's folder) or
//! switched off with `false`; `metallic_roughness_map` is glTF's packed image (roughness in G,
//! metalness in B). Values left out keep the model's.

use serde::{Deserialize, Serialize};

use super::{AlphaMode, Channel, MapSlot, MapSource, Material};
use crate::assets::{AssetError, AssetPath};

/// A texture slot's override: a new image, or `false` for none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum MapOverride {
    /// `false` switches the texture off (`true` is refused: it names no image).
    Enabled(bool),
    Path(String),
}

/// What a scene changes of one glTF material. Field names are the scene file's keys.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MaterialOverride {
    /// Base colour factor, linear RGB in [0, 1] (glTF `baseColorFactor` RGB).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub albedo: Option<[f32; 3]>,
    /// Base colour alpha factor in [0, 1].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f32>,
    /// `metallicFactor` in [0, 1].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metallic: Option<f32>,
    /// `roughnessFactor` in [0, 1].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub roughness: Option<f32>,
    /// The normal texture's scale, in [0, 10].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normal_scale: Option<f32>,
    /// The occlusion texture's strength, in [0, 1].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub occlusion_strength: Option<f32>,
    /// Emitted radiance, linear RGB, W/(sr·m²): `emissiveFactor` × `emissive_strength`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub emissive: Option<[f32; 3]>,
    /// `opaque`, `mask` or `blend`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha_mode: Option<AlphaMode>,
    /// `MASK` discards below this, in [0, 1].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha_cutoff: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub double_sided: Option<bool>,
    /// The texture transform (KHR_texture_transform), one for every texture of the material:
    /// uv' = offset + R(rotation)·(uv·scale). Offset in UV units, rotation in radians.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uv_offset: Option<[f32; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uv_rotation: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uv_scale: Option<[f32; 2]>,
    /// Base colour texture (sRGB).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub albedo_map: Option<MapOverride>,
    /// glTF's metallic-roughness texture: roughness in G, metalness in B (linear).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metallic_roughness_map: Option<MapOverride>,
    /// Tangent-space normal texture (linear).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normal_map: Option<MapOverride>,
    /// Occlusion texture, red channel (linear).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub occlusion_map: Option<MapOverride>,
    /// Emissive texture (sRGB).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub emissive_map: Option<MapOverride>,
}

/// An override with its texture paths resolved, ready to apply to the model's material.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialPatch {
    pub desc: MaterialOverride,
    /// Each overridden texture: its slots and the new image, or `None` for switched off.
    maps: Vec<(Vec<MapSlot>, Option<MapSource>)>,
}

impl MaterialOverride {
    /// Out-of-range or non-finite values, by key (relative to the override's table).
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        let unit = |out: &mut Vec<(String, String)>, key: &str, v: Option<f32>, max: f32| {
            if let Some(v) = v
                && !(v.is_finite() && (0.0..=max).contains(&v))
            {
                out.push((key.to_string(), format!("must be in [0, {max}], got {v}")));
            }
        };
        unit(&mut out, "alpha", self.alpha, 1.0);
        unit(&mut out, "metallic", self.metallic, 1.0);
        unit(&mut out, "roughness", self.roughness, 1.0);
        unit(&mut out, "normal_scale", self.normal_scale, 10.0);
        unit(&mut out, "occlusion_strength", self.occlusion_strength, 1.0);
        unit(&mut out, "alpha_cutoff", self.alpha_cutoff, 1.0);
        if let Some(r) = self.uv_rotation
            && !r.is_finite()
        {
            out.push(("uv_rotation".into(), format!("must be finite, got {r}")));
        }
        for (key, v) in [("uv_offset", self.uv_offset), ("uv_scale", self.uv_scale)] {
            if let Some(v) = v
                && v.iter().any(|c| !c.is_finite())
            {
                out.push((key.into(), format!("each component must be finite, got {v:?}")));
            }
        }
        if let Some(c) = self.albedo
            && c.iter().any(|v| !(v.is_finite() && (0.0..=1.0).contains(v)))
        {
            out.push(("albedo".into(), format!("each channel must be in [0, 1], got {c:?}")));
        }
        if let Some(c) = self.emissive
            && c.iter().any(|v| !(v.is_finite() && *v >= 0.0))
        {
            out.push(("emissive".into(), format!("each channel must be finite and 0 or more, got {c:?}")));
        }
        for (key, map) in self.map_fields() {
            match map {
                Some(MapOverride::Enabled(true)) => out.push((
                    key.to_string(),
                    "`true` names no image: give a path to replace the texture, or `false` to switch it off".into(),
                )),
                Some(MapOverride::Path(p)) if p.trim().is_empty() => {
                    out.push((key.to_string(), "the path is empty".into()))
                }
                _ => {}
            }
        }
        out
    }

    fn map_fields(&self) -> [(&'static str, &Option<MapOverride>); 5] {
        ModelTexture::ALL.map(|t| (t.key(), self.texture(t)))
    }

    /// A texture slot's override.
    pub fn texture(&self, t: ModelTexture) -> &Option<MapOverride> {
        match t {
            ModelTexture::BaseColor => &self.albedo_map,
            ModelTexture::MetallicRoughness => &self.metallic_roughness_map,
            ModelTexture::Normal => &self.normal_map,
            ModelTexture::Occlusion => &self.occlusion_map,
            ModelTexture::Emissive => &self.emissive_map,
        }
    }

    pub fn texture_mut(&mut self, t: ModelTexture) -> &mut Option<MapOverride> {
        match t {
            ModelTexture::BaseColor => &mut self.albedo_map,
            ModelTexture::MetallicRoughness => &mut self.metallic_roughness_map,
            ModelTexture::Normal => &mut self.normal_map,
            ModelTexture::Occlusion => &mut self.occlusion_map,
            ModelTexture::Emissive => &mut self.emissive_map,
        }
    }

    /// The texture slots, to rewrite their paths (a settings file written elsewhere).
    pub fn map_fields_mut(&mut self) -> [&mut Option<MapOverride>; 5] {
        [
            &mut self.albedo_map,
            &mut self.metallic_roughness_map,
            &mut self.normal_map,
            &mut self.occlusion_map,
            &mut self.emissive_map,
        ]
    }

    /// Resolves texture paths against `base` (the scene's folder).
    pub fn resolve(&self, base: &AssetPath) -> Result<MaterialPatch, AssetError> {
        let mut maps = Vec::new();
        for t in ModelTexture::ALL {
            match self.texture(t) {
                None => {}
                Some(MapOverride::Enabled(_)) => maps.push((t.slots().to_vec(), None)),
                Some(MapOverride::Path(p)) => maps.push((t.slots().to_vec(), Some(MapSource::File(base.join(p)?)))),
            }
        }
        Ok(MaterialPatch { desc: self.clone(), maps })
    }
}

/// glTF's five material textures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ModelTexture {
    BaseColor,
    /// One image: roughness in G, metalness in B.
    MetallicRoughness,
    Normal,
    Occlusion,
    Emissive,
}

impl ModelTexture {
    pub const ALL: [ModelTexture; 5] = [
        ModelTexture::BaseColor,
        ModelTexture::MetallicRoughness,
        ModelTexture::Normal,
        ModelTexture::Occlusion,
        ModelTexture::Emissive,
    ];

    /// The override's key in a scene file.
    pub fn key(self) -> &'static str {
        match self {
            ModelTexture::BaseColor => "albedo_map",
            ModelTexture::MetallicRoughness => "metallic_roughness_map",
            ModelTexture::Normal => "normal_map",
            ModelTexture::Occlusion => "occlusion_map",
            ModelTexture::Emissive => "emissive_map",
        }
    }

    /// Its name in the workbench.
    pub fn label(self) -> &'static str {
        match self {
            ModelTexture::BaseColor => "base colour texture",
            ModelTexture::MetallicRoughness => "metallic-roughness texture",
            ModelTexture::Normal => "normal texture",
            ModelTexture::Occlusion => "occlusion texture",
            ModelTexture::Emissive => "emissive texture",
        }
    }

    /// The renderer's map slots it fills.
    pub fn slots(self) -> &'static [MapSlot] {
        match self {
            ModelTexture::BaseColor => &[MapSlot::Albedo],
            ModelTexture::MetallicRoughness => &[MapSlot::Roughness, MapSlot::Metallic],
            ModelTexture::Normal => &[MapSlot::Normal],
            ModelTexture::Occlusion => &[MapSlot::Occlusion],
            ModelTexture::Emissive => &[MapSlot::Emissive],
        }
    }

    /// The image a material samples for it, if any.
    pub fn source(self, m: &Material) -> Option<&MapSource> {
        m.maps.iter().find(|(s, _)| *s == self.slots()[0]).map(|(_, src)| src)
    }
}

impl MaterialPatch {
    /// The map files the patch names (for the watcher and the lint).
    pub fn map_sources(&self) -> impl Iterator<Item = &MapSource> {
        self.maps.iter().filter_map(|(_, s)| s.as_ref())
    }

    /// Sets the overridden values on `m`, the model's material.
    pub fn apply(&self, m: &mut Material) {
        let MaterialOverride {
            albedo,
            alpha,
            metallic,
            roughness,
            normal_scale,
            occlusion_strength,
            emissive,
            alpha_mode,
            alpha_cutoff,
            double_sided,
            uv_offset,
            uv_rotation,
            uv_scale,
            // The texture slots are applied from `maps` below.
            albedo_map: _,
            metallic_roughness_map: _,
            normal_map: _,
            occlusion_map: _,
            emissive_map: _,
        } = &self.desc;
        let set = |to: &mut f32, v: &Option<f32>| {
            if let Some(v) = v {
                *to = *v;
            }
        };
        if let Some(c) = albedo {
            m.albedo = *c;
        }
        set(&mut m.alpha, alpha);
        set(&mut m.metallic, metallic);
        set(&mut m.roughness, roughness);
        set(&mut m.normal_scale, normal_scale);
        set(&mut m.occlusion_strength, occlusion_strength);
        set(&mut m.alpha_cutoff, alpha_cutoff);
        if let Some(c) = emissive {
            m.emissive = *c;
        }
        if let Some(a) = alpha_mode {
            m.alpha_mode = *a;
        }
        if let Some(d) = double_sided {
            m.double_sided = *d;
        }
        if let Some(v) = uv_offset {
            m.uv_offset = *v;
        }
        set(&mut m.uv_rotation, uv_rotation);
        if let Some(v) = uv_scale {
            m.uv_scale = *v;
        }
        for (slots, source) in &self.maps {
            m.maps.retain(|(s, _)| !slots.contains(s));
            if let Some(source) = source {
                m.maps.extend(slots.iter().map(|s| (*s, source.clone())));
                // glTF's packing: roughness in G, metalness in B, occlusion in R.
                if slots.contains(&MapSlot::Roughness) {
                    m.roughness_channel = Channel::G;
                    m.metallic_channel = Channel::B;
                }
                if slots.contains(&MapSlot::Occlusion) {
                    m.occlusion_channel = Channel::R;
                }
            }
        }
        m.maps.sort_by_key(|(s, _)| MapSlot::ALL.iter().position(|x| x == s));
    }
}
