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
        [
            ("albedo_map", &self.albedo_map),
            ("metallic_roughness_map", &self.metallic_roughness_map),
            ("normal_map", &self.normal_map),
            ("occlusion_map", &self.occlusion_map),
            ("emissive_map", &self.emissive_map),
        ]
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
        let slots = |key: &str| match key {
            "albedo_map" => vec![MapSlot::Albedo],
            "metallic_roughness_map" => vec![MapSlot::Roughness, MapSlot::Metallic],
            "normal_map" => vec![MapSlot::Normal],
            "occlusion_map" => vec![MapSlot::Occlusion],
            _ => vec![MapSlot::Emissive],
        };
        let mut maps = Vec::new();
        for (key, map) in self.map_fields() {
            match map {
                None => {}
                Some(MapOverride::Enabled(_)) => maps.push((slots(key), None)),
                Some(MapOverride::Path(p)) => maps.push((slots(key), Some(MapSource::File(base.join(p)?)))),
            }
        }
        Ok(MaterialPatch { desc: self.clone(), maps })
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
