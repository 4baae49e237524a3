//! `[render.shadows]`: how shadow maps are made and filtered (src/render/shadows.rs,
//! shaders/shadow_lookup.wgsl, docs/lights_and_shadows.md). Which lights cast is each light's
//! `shadows` key.

use serde::{Deserialize, Serialize};

use super::Problem;

/// How a shadow map is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShadowFilter {
    /// One comparison, bilinearly weighted: a hard edge.
    Hard,
    /// `pcf_taps` comparisons on a disc of `pcf_radius` texels: an edge of fixed softness.
    Pcf,
    /// Percentage-closer soft shadows: a blocker search of `blocker_taps`, then PCF over the
    /// penumbra the light's size gives (its `emitter_radius`, or the sun's angular diameter).
    Pcss,
}

impl ShadowFilter {
    pub const ALL: [ShadowFilter; 3] = [ShadowFilter::Hard, ShadowFilter::Pcf, ShadowFilter::Pcss];

    pub fn name(self) -> &'static str {
        match self {
            ShadowFilter::Hard => "hard",
            ShadowFilter::Pcf => "pcf",
            ShadowFilter::Pcss => "pcss",
        }
    }

    /// `SHADOW_FILTER_*` in shadow_lookup.wgsl.
    pub fn shader_id(self) -> u32 {
        match self {
            ShadowFilter::Hard => 0,
            ShadowFilter::Pcf => 1,
            ShadowFilter::Pcss => 2,
        }
    }
}

/// `[render.shadows]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ShadowSettings {
    /// `hard`, `pcf` or `pcss` (default: pcss).
    pub filter: ShadowFilter,
    /// Texels per side of every shadow map layer (default: 2048). Valid range: [1, 8192].
    pub map_size: u32,
    /// Comparisons of a PCF kernel, and of PCSS's filtering step (default: 16). Valid range: [1, 64].
    pub pcf_taps: u32,
    /// Texels read by PCSS's blocker search (default: 16). Valid range: [1, 64].
    pub blocker_taps: u32,
    /// Radius of the PCF kernel, texels (default: 1.5). Valid range: [0, 32].
    pub pcf_radius: f32,
    /// How far the receiver moves toward the light before it is compared, in texels times the
    /// slope min(tan θ, 10) (default: 2, on `kiln bench`'s front for both shadow scenes).
    /// Valid range: [0, 16].
    pub depth_bias: f32,
    /// How far the receiver moves along its normal, in texels times sin θ (default: 0: the
    /// slope terms already keep acne away, and `kiln bench` measured any normal offset to lift a
    /// grazing sun's shadow off its caster). Valid range: [0, 16].
    pub normal_bias: f32,
}

impl ShadowSettings {
    pub const DEFAULT: ShadowSettings = ShadowSettings {
        filter: ShadowFilter::Pcss,
        map_size: 2048,
        pcf_taps: 16,
        blocker_taps: 16,
        pcf_radius: 1.5,
        depth_bias: 2.0,
        normal_bias: 0.0,
    };

    /// Every problem as (key, message), keys relative to `[render.shadows]`.
    pub fn problems(&self) -> Vec<Problem> {
        let ShadowSettings { filter: _, map_size, pcf_taps, blocker_taps, pcf_radius, depth_bias, normal_bias } = *self;
        let mut out = Vec::new();
        if !(1..=8192).contains(&map_size) {
            out.push(("map_size".into(), format!("must be in [1, 8192] texels, got {map_size}")));
        }
        for (key, v) in [("pcf_taps", pcf_taps), ("blocker_taps", blocker_taps)] {
            if !(1..=64).contains(&v) {
                out.push((key.into(), format!("must be in [1, 64], got {v}")));
            }
        }
        for (key, v, max) in
            [("pcf_radius", pcf_radius, 32.0), ("depth_bias", depth_bias, 16.0), ("normal_bias", normal_bias, 16.0)]
        {
            if !v.is_finite() || !(0.0..=max).contains(&v) {
                out.push((key.into(), format!("must be in [0, {max}] texels, got {v}")));
            }
        }
        out
    }
}

impl Default for ShadowSettings {
    fn default() -> Self {
        Self::DEFAULT
    }
}
