//! `render.debug_view`: the lighting pass shows one material input or one part of the lighting
//! instead of the lit image.

use serde::{Deserialize, Serialize};

/// What the lighting pass writes in place of the lit radiance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DebugView {
    /// The lit image.
    #[default]
    Off,
    /// The base colour after maps, vertex colour and a user material (linear).
    BaseColor,
    /// Perceptual roughness after its map and the guards the BRDF applies.
    Roughness,
    Metallic,
    /// The occlusion that scales ambient and environment light (after its strength).
    Occlusion,
    /// Emitted radiance, in scene units (linear).
    Emissive,
    /// Coverage alpha after the base-colour map and vertex colour.
    Alpha,
    /// The interpolated vertex normal (exact on analytic spheres), world space.
    NormalGeometry,
    /// The normal map's tangent-space sample, as its texels hold it; flat (0.5, 0.5, 1) without one.
    NormalMap,
    /// The normal that is shaded: after the normal map and a user material, world space.
    NormalShading,
    /// The tangent the normal map uses (Gram-Schmidt against the geometric normal), world space.
    Tangent,
    /// The bitangent the normal map uses, world space, with the tangent's sign.
    Bitangent,
    /// The texture coordinate the maps are sampled at (after the material's uv transform).
    Uv0,
    /// The diffuse light: point-light diffuse lobes, the diffuse part of ambient and
    /// environment light (after occlusion), and emission.
    DiffuseOnly,
    /// The specular light: point-light specular lobes and the specular part of ambient and
    /// environment light (after occlusion and compensation).
    SpecularOnly,
    /// The environment map's diffuse light alone (after occlusion and intensity).
    EnvironmentDiffuse,
    /// The environment map's specular light alone (after occlusion and intensity).
    EnvironmentSpecular,
    /// How much of the shadowing lights' direct light reaches the surface past the casters:
    /// Σ V·w / Σ w over the lights with `shadows = true`, each weighted by w = the luminance of
    /// its unshadowed irradiance times max(n·l, 0) at the geometric normal. 1 (white) is fully
    /// lit, 0 fully shadowed; 1 where no shadowing light faces the surface.
    ShadowVisibility,
}

/// How a view's values are stored and shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DebugEncoding {
    /// Radiance: exposed and tone-mapped like the lit image.
    Radiance,
    /// A linear colour: stored unexposed, shown clamped to [0, 1] and sRGB-encoded, so it
    /// looks as a colour picker shows it.
    LinearColor,
    /// A value or vector: stored unexposed, shown clamped to [0, 1] as stored, with no transfer
    /// function (0.5 shows as 8-bit code 128). Directions are stored as d·0.5 + 0.5.
    Data,
}

impl DebugView {
    pub const ALL: [DebugView; 18] = [
        DebugView::Off,
        DebugView::BaseColor,
        DebugView::Roughness,
        DebugView::Metallic,
        DebugView::Occlusion,
        DebugView::Emissive,
        DebugView::Alpha,
        DebugView::NormalGeometry,
        DebugView::NormalMap,
        DebugView::NormalShading,
        DebugView::Tangent,
        DebugView::Bitangent,
        DebugView::Uv0,
        DebugView::DiffuseOnly,
        DebugView::SpecularOnly,
        DebugView::EnvironmentDiffuse,
        DebugView::EnvironmentSpecular,
        DebugView::ShadowVisibility,
    ];

    /// `DEBUG_VIEW_<NAME>` in debug_view.wgsl, NAME the scene-format name in upper case
    /// (checked by `tests/uniform_layout.rs`).
    pub fn shader_id(self) -> u32 {
        Self::ALL.iter().position(|v| *v == self).expect("ALL lists every view") as u32
    }

    /// The scene-format name: `base_color`, `normal_shading`, ….
    pub fn name(self) -> &'static str {
        match self {
            DebugView::Off => "off",
            DebugView::BaseColor => "base_color",
            DebugView::Roughness => "roughness",
            DebugView::Metallic => "metallic",
            DebugView::Occlusion => "occlusion",
            DebugView::Emissive => "emissive",
            DebugView::Alpha => "alpha",
            DebugView::NormalGeometry => "normal_geometry",
            DebugView::NormalMap => "normal_map",
            DebugView::NormalShading => "normal_shading",
            DebugView::Tangent => "tangent",
            DebugView::Bitangent => "bitangent",
            DebugView::Uv0 => "uv0",
            DebugView::DiffuseOnly => "diffuse_only",
            DebugView::SpecularOnly => "specular_only",
            DebugView::EnvironmentDiffuse => "environment_diffuse",
            DebugView::EnvironmentSpecular => "environment_specular",
            DebugView::ShadowVisibility => "shadow_visibility",
        }
    }

    pub fn encoding(self) -> DebugEncoding {
        match self {
            DebugView::Off
            | DebugView::DiffuseOnly
            | DebugView::SpecularOnly
            | DebugView::EnvironmentDiffuse
            | DebugView::EnvironmentSpecular => DebugEncoding::Radiance,
            DebugView::BaseColor | DebugView::Emissive => DebugEncoding::LinearColor,
            _ => DebugEncoding::Data,
        }
    }

    /// The view's encoding in words, for the workbench.
    pub fn encoding_note(self) -> &'static str {
        match self {
            DebugView::Off => "the lit image",
            DebugView::NormalGeometry | DebugView::NormalShading | DebugView::Tangent | DebugView::Bitangent => {
                "world-space direction d, stored as d·0.5 + 0.5, shown as stored (no sRGB)"
            }
            DebugView::NormalMap => "tangent-space sample as the map holds it (n·0.5 + 0.5), shown as stored",
            DebugView::Uv0 => "(u, v, 0), unexposed, shown clamped to [0, 1] as stored",
            DebugView::ShadowVisibility => {
                "the shadowing lights' visibility, weighted by their light (1 lit, 0 shadowed), shown as stored"
            }
            v => match v.encoding() {
                DebugEncoding::Radiance => "radiance, exposed and tone-mapped like the lit image",
                DebugEncoding::LinearColor => "linear colour, unexposed, shown clamped and sRGB-encoded",
                DebugEncoding::Data => "linear value, unexposed, shown as stored (grey, no sRGB)",
            },
        }
    }

    pub fn is_on(self) -> bool {
        self != DebugView::Off
    }

    /// Why a post pass or the background does not run under this view (None when off).
    pub fn skip_reason(self) -> Option<String> {
        self.is_on().then(|| format!("render.debug_view = \"{}\" shows the lighting pass's own output", self.name()))
    }

    /// Views that read the environment map's light; with no map they are black.
    pub fn needs_environment(self) -> bool {
        matches!(self, DebugView::EnvironmentDiffuse | DebugView::EnvironmentSpecular)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_through_the_scene_format() {
        for v in DebugView::ALL {
            let text = serde_json::to_value(v).unwrap();
            assert_eq!(text.as_str(), Some(v.name()));
            assert_eq!(serde_json::from_value::<DebugView>(text).unwrap(), v);
        }
    }

    #[test]
    fn shader_ids_are_distinct_and_off_is_zero() {
        let ids: std::collections::BTreeSet<u32> = DebugView::ALL.iter().map(|v| v.shader_id()).collect();
        assert_eq!(ids.len(), DebugView::ALL.len());
        assert_eq!(DebugView::Off.shader_id(), 0);
    }
}
