//! The frame's settings as plain data: the scene format's `[render]` and `[post]` tables.
//!
//! No wgpu and no scene here. `scene` reads these from TOML and checks them; `render` maps them
//! to pipeline keys, shader defines and uniforms. Each field is documented once, with its unit,
//! default and valid range, and `problems()` checks exactly those ranges.

pub mod bloom;
pub mod debug_view;
pub mod lighting;
pub mod shadows;
pub mod shafts;
pub mod tonemap;
pub mod user_pass;

use serde::{Deserialize, Serialize};

pub use bloom::{BloomMethod, BloomSettings};
pub use debug_view::{DebugEncoding, DebugView};
pub use lighting::{BrdfModel, F16_MAX, HdrFormat, IrradianceMethod, MipFilter};
pub use shadows::{ShadowFilter, ShadowSettings};
pub use shafts::ShaftsSettings;
pub use tonemap::Tonemapper;
pub use user_pass::{ParamValue, PassStage, UserPassDesc};

/// A problem with a setting: the key (relative to its table) and what is wrong.
pub type Problem = (String, String);

/// Resolution of a post effect relative to the frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Resolution {
    Full,
    #[default]
    Half,
    Quarter,
}

impl Resolution {
    pub const ALL: [Resolution; 3] = [Resolution::Full, Resolution::Half, Resolution::Quarter];

    pub fn divisor(self) -> u32 {
        match self {
            Resolution::Full => 1,
            Resolution::Half => 2,
            Resolution::Quarter => 4,
        }
    }

    /// The size of a target at this resolution for a frame of `w`×`h` (at least 1 texel).
    pub fn size(self, w: u32, h: u32) -> (u32, u32) {
        let d = self.divisor();
        (w.div_ceil(d).max(1), h.div_ceil(d).max(1))
    }
}

/// `[render]`: output size and the lighting pass's options.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderSettings {
    /// Output width, pixels (default: 1280). Valid range: [1, 16384]. `kiln render --size`
    /// overrides it.
    pub width: u32,
    /// Output height, pixels (default: 720). Valid range: [1, 16384].
    pub height: u32,
    /// The BRDF model (default: `standard`). Valid: standard, ue4, fast, seed.
    pub brdf: BrdfModel,
    /// Samples per pixel for multisample anti-aliasing (default: 1). Valid: 1 or 4.
    pub msaa: u32,
    /// Segments around a built-in sphere or torus (default: 128). Valid range: [8, 1024].
    pub sphere_segments: u32,
    /// Shade built-in spheres at the exact sphere: the lighting pass intersects the view ray
    /// with the analytic sphere per fragment, so the facets' normal error disappears and only
    /// the silhouette shows the tessellation (default: true).
    pub analytic_spheres: bool,
    /// Storage of the lighting target (default: `rgba16_float`). Valid: rgba16_float, or
    /// rgba32_float for reference work (no f16 quantisation; twice the bytes; with MSAA only
    /// where the adapter can multisample it).
    pub hdr_format: HdrFormat,
    /// Maximum anisotropy of material-map sampling (default: 16). Valid range: [1, 16]; clamped
    /// to 1 where the adapter has no anisotropic filtering, and used only by samplers whose
    /// filters are all linear (a glTF sampler asking for nearest gets none).
    pub anisotropy: u16,
    /// Mip filtering of material maps (default: `linear`). Valid: linear, nearest; `nearest`
    /// also overrides glTF samplers.
    pub mip_filter: MipFilter,
    /// Face size of the environment cube map, texels (default: 256). Valid range: [8, 2048].
    /// The prefiltered specular chain has one roughness per level down to 8 texels.
    pub environment_size: u32,
    /// GGX samples per texel of the prefiltered specular chain (default: 256). Valid range:
    /// [1, 4096]. Each sample reads the source mip its solid angle covers (filtered importance
    /// sampling), so few samples blur rather than sparkle.
    pub environment_samples: u32,
    /// How the diffuse light of the environment is computed (default: `sh`). Valid: sh,
    /// convolution.
    pub irradiance: IrradianceMethod,
    /// Size of the split-sum DFG table, texels per side (default: 64). Valid range: [8, 512].
    pub dfg_size: u32,
    /// Multiple-scattering energy compensation of the specular lobe, for the environment and
    /// point lights (default: true): the lobe is scaled by 1 + F0·(1/E − 1), E its
    /// single-scattering albedo (Fdez-Agüera 2019; Filament's `energyCompensation`). Not applied
    /// to `brdf = "seed"`, whose lobe is not normalised.
    pub multiscatter: bool,
    /// Look the environment's prefiltered specular up along the lobe's dominant direction, the
    /// reflection pulled toward the normal as roughness grows (Lagarde & de Rousiers 2014,
    /// "Moving Frostbite to PBR", §4.9.3: lerp(n, r, (1 − α)·(√(1 − α) + α)), α = roughness²),
    /// instead of the mirror direction the split sum assumes (default: false). `kiln bench`
    /// measures both against the exact integral per map, material, roughness and view angle:
    /// the dominant direction helps rough lobes at grazing views and costs accuracy near normal
    /// incidence, so it is not the default.
    pub split_sum_dominant_direction: bool,
    /// Time in seconds that user shaders see (`frame.time`, `in.time`) (default: 0). The
    /// workbench's continuous mode advances it; a render bundle records it, so an animated
    /// shader reproduces. Valid range: [0, 1e6].
    pub time: f32,
    /// Show one material input or one part of the lighting instead of the lit image (default:
    /// `off`). Valid: off, base_color, roughness, metallic, occlusion, emissive, alpha,
    /// normal_geometry, normal_map, normal_shading, tangent, bitangent, uv0, diffuse_only,
    /// specular_only, environment_diffuse, environment_specular, shadow_visibility. A view other than `off`
    /// writes its values into the lighting target; bloom, sun shafts, user passes and the
    /// background do not run, so what is shown is the lighting pass's own output.
    pub debug_view: DebugView,
    /// `[render.shadows]`: how the maps of the lights with `shadows = true` are made and read.
    pub shadows: ShadowSettings,
}

impl RenderSettings {
    pub const DEFAULT: RenderSettings = RenderSettings {
        width: 1280,
        height: 720,
        brdf: BrdfModel::Standard,
        msaa: 1,
        sphere_segments: crate::mesh::DEFAULT_SPHERE_SEGMENTS,
        analytic_spheres: true,
        hdr_format: HdrFormat::Rgba16Float,
        anisotropy: 16,
        mip_filter: MipFilter::Linear,
        environment_size: 256,
        environment_samples: 256,
        irradiance: IrradianceMethod::Sh,
        dfg_size: 64,
        multiscatter: true,
        split_sum_dominant_direction: false,
        time: 0.0,
        debug_view: DebugView::Off,
        shadows: ShadowSettings::DEFAULT,
    };

    /// Every problem as (key, message), keys relative to `[render]`.
    pub fn problems(&self) -> Vec<Problem> {
        let RenderSettings {
            width,
            height,
            brdf: _,
            msaa,
            sphere_segments,
            analytic_spheres: _,
            hdr_format: _,
            anisotropy,
            mip_filter: _,
            environment_size,
            environment_samples,
            irradiance: _,
            dfg_size,
            multiscatter: _,
            split_sum_dominant_direction: _,
            time,
            debug_view: _,
            shadows,
        } = self;
        let mut out: Vec<Problem> = shadows.problems().into_iter().map(|(k, m)| (format!("shadows.{k}"), m)).collect();
        for (name, v) in [("width", width), ("height", height)] {
            if !(1..=16384).contains(v) {
                out.push((name.into(), format!("must be in [1, 16384] pixels, got {v}")));
            }
        }
        if !matches!(msaa, 1 | 4) {
            out.push(("msaa".into(), format!("must be 1 or 4, got {msaa}")));
        }
        if !(8..=1024).contains(sphere_segments) {
            out.push(("sphere_segments".into(), format!("must be in [8, 1024], got {sphere_segments}")));
        }
        if !(1..=16).contains(anisotropy) {
            out.push(("anisotropy".into(), format!("must be in [1, 16], got {anisotropy}")));
        }
        if !(8..=2048).contains(environment_size) {
            out.push(("environment_size".into(), format!("must be in [8, 2048] texels, got {environment_size}")));
        }
        if !(1..=4096).contains(environment_samples) {
            out.push(("environment_samples".into(), format!("must be in [1, 4096], got {environment_samples}")));
        }
        if !(time.is_finite() && (0.0..=1e6).contains(time)) {
            out.push(("time".into(), format!("must be in [0, 1e6] seconds, got {time}")));
        }
        if !(8..=512).contains(dfg_size) {
            out.push(("dfg_size".into(), format!("must be in [8, 512] texels, got {dfg_size}")));
        }
        out
    }
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// `[post]`: what happens after lighting.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PostSettings {
    /// HDR rendering (default: true). Off is the classic LDR path: colour is clamped to [0, 1]
    /// and quantised to 8 bits before tone mapping, as without a float target (the seed's key 1).
    pub hdr: bool,
    /// Exposure, stops: radiance is multiplied by 2^exposure_ev before tone mapping (default: 0).
    /// Valid range: [−20, 20].
    pub exposure_ev: f32,
    /// Tone-mapping operator (default: `aces`). Valid: none, reinhard, aces, aces_hill, neutral, agx.
    pub tonemap: Tonemapper,
    /// `[post.bloom]`; `preset = "seed" | "soft" | "default"` fills in the keys not given.
    pub bloom: BloomSettings,
    /// `[post.shafts]`; `preset = "sanglard" | "default"` fills in the keys not given.
    pub shafts: ShaftsSettings,
    /// `[[post.passes]]`: the user's own post passes, in frame order within their stage.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub passes: Vec<UserPassDesc>,
}

impl PostSettings {
    pub const DEFAULT: PostSettings = PostSettings {
        hdr: true,
        exposure_ev: 0.0,
        tonemap: Tonemapper::Aces,
        bloom: BloomSettings::DEFAULT,
        shafts: ShaftsSettings::DEFAULT,
        passes: Vec::new(),
    };

    /// 2^EV: what the lighting pass multiplies radiance by (pre-exposure).
    pub fn exposure_multiplier(&self) -> f32 {
        exposure_multiplier(self.exposure_ev)
    }

    /// Every problem as (key, message), keys relative to `[post]`.
    pub fn problems(&self) -> Vec<Problem> {
        let PostSettings { hdr: _, exposure_ev, tonemap: _, bloom, shafts, passes } = self;
        let mut out = Vec::new();
        if !exposure_ev.is_finite() {
            out.push(("exposure_ev".into(), format!("must be a finite number, got {exposure_ev}")));
        } else if exposure_ev.abs() > 20.0 {
            out.push(("exposure_ev".into(), format!("must be in [-20, 20] stops, got {exposure_ev}")));
        }
        out.extend(bloom.problems().into_iter().map(|(k, m)| (format!("bloom.{k}"), m)));
        out.extend(shafts.problems().into_iter().map(|(k, m)| (format!("shafts.{k}"), m)));
        if passes.len() > user_pass::MAX_USER_PASSES {
            out.push((
                "passes".into(),
                format!("at most {} user passes, got {}", user_pass::MAX_USER_PASSES, passes.len()),
            ));
        }
        for (i, p) in passes.iter().enumerate() {
            out.extend(p.problems().into_iter().map(|(k, m)| (format!("passes[{i}].{k}"), m)));
        }
        out
    }
}

impl Default for PostSettings {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// 2^EV.
pub fn exposure_multiplier(exposure_ev: f32) -> f32 {
    exposure_ev.exp2()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_have_no_problems() {
        assert!(RenderSettings::default().problems().is_empty());
        assert!(PostSettings::default().problems().is_empty());
    }

    #[test]
    fn out_of_range_render_settings_name_their_key() {
        let r = RenderSettings { msaa: 2, anisotropy: 0, sphere_segments: 4, width: 0, ..RenderSettings::DEFAULT };
        let keys: Vec<String> = r.problems().into_iter().map(|(k, _)| k).collect();
        assert_eq!(keys, ["width", "msaa", "sphere_segments", "anisotropy"]);
    }

    #[test]
    fn post_problems_are_prefixed_with_their_table() {
        let mut p = PostSettings { exposure_ev: 30.0, ..PostSettings::DEFAULT };
        p.bloom.levels = 0;
        p.shafts.samples = 0;
        let keys: Vec<String> = p.problems().into_iter().map(|(k, _)| k).collect();
        assert_eq!(keys, ["exposure_ev", "bloom.levels", "shafts.samples"]);
    }

    #[test]
    fn resolution_never_yields_an_empty_target() {
        for r in Resolution::ALL {
            assert_eq!(r.size(1, 1), (1, 1));
        }
        assert_eq!(Resolution::Quarter.size(1281, 720), (321, 180));
    }
}
