//! The display transform of `shaders/tonemap.wgsl` in f64: every operator, the LDR path's
//! clamp and 8-bit quantisation, and the sRGB encoding.
//!
//! `kiln diff` and the workbench's compare view use it to tone-map two linear images the same
//! way before FLIP, which takes 8-bit display images. `tests/frame.rs` checks it against the GPU
//! pass, operator by operator.

use crate::settings::{DebugEncoding, Tonemapper};

/// How a bundle turned linear radiance into its display image: the operator, the exposure
/// multiplier (2^EV) and whether the classic LDR path clamped first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplayTransform {
    pub tonemapper: Tonemapper,
    /// What scene-unit radiance is multiplied by before tone mapping. Pre-exposed targets
    /// (`scene_hdr`, `final.exr`, the bloom chain) take 1.
    pub exposure: f64,
    /// `post.hdr`: false clamps to [0, 1] and quantises to 8 bits before the operator.
    pub hdr: bool,
    /// How a `render.debug_view` is shown (the tone map's DISPLAY override): radiance through
    /// the operator; material data without it.
    pub encoding: DebugEncoding,
}

impl Default for DisplayTransform {
    fn default() -> Self {
        Self { tonemapper: Tonemapper::default(), exposure: 1.0, hdr: true, encoding: DebugEncoding::Radiance }
    }
}

impl DisplayTransform {
    /// The sRGB-encoded display value in [0, 1] of one linear RGB value, as the tone-map pass
    /// writes it before the 8-bit store.
    pub fn encode(&self, rgb: [f64; 3]) -> [f64; 3] {
        let mut c = rgb.map(|v| {
            let v = v * self.exposure;
            if v.is_finite() { v.max(0.0) } else { 0.0 }
        });
        match self.encoding {
            DebugEncoding::Radiance => {}
            DebugEncoding::LinearColor => return c.map(srgb_from_linear),
            DebugEncoding::Data => return c.map(|v| v.clamp(0.0, 1.0)),
        }
        if !self.hdr {
            c = c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() / 255.0);
        }
        tonemap(self.tonemapper, c).map(|v| srgb_from_linear(v.clamp(0.0, 1.0)))
    }
}

/// The sRGB transfer function (IEC 61966-2-1) of a value in [0, 1].
pub fn srgb_from_linear(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    if x <= 0.0031308 { x * 12.92 } else { 1.055 * x.powf(1.0 / 2.4) - 0.055 }
}

/// One operator on non-negative linear RGB, before the final clamp.
pub fn tonemap(op: Tonemapper, c: [f64; 3]) -> [f64; 3] {
    match op {
        Tonemapper::None => c.map(|v| v.clamp(0.0, 1.0)),
        Tonemapper::Reinhard => c.map(|v| v / (1.0 + v)),
        Tonemapper::Aces => c.map(|x| (x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)),
        Tonemapper::AcesHill => aces_hill(c),
        Tonemapper::Neutral => pbr_neutral(c),
        Tonemapper::Agx => agx(c),
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Hill's fit of the ACES RRT+ODT (MJP BakingLab ACES.hlsl); the matrices are given by rows.
fn aces_hill(c: [f64; 3]) -> [f64; 3] {
    const INPUT_ROWS: [[f64; 3]; 3] =
        [[0.59719, 0.35458, 0.04823], [0.07600, 0.90834, 0.01566], [0.02840, 0.13383, 0.83777]];
    const OUTPUT_ROWS: [[f64; 3]; 3] =
        [[1.60475, -0.53108, -0.07367], [-0.10208, 1.10813, -0.00605], [-0.00327, -0.07276, 1.07602]];
    let v = INPUT_ROWS.map(|r| dot(c, r));
    let fitted = v.map(|v| (v * (v + 0.0245786) - 0.000090537) / (v * (0.983729 * v + 0.4329510) + 0.238081));
    OUTPUT_ROWS.map(|r| dot(fitted, r).clamp(0.0, 1.0))
}

/// Khronos PBR Neutral.
fn pbr_neutral(c: [f64; 3]) -> [f64; 3] {
    let start_compression = 0.8 - 0.04;
    let desaturation = 0.15;
    let x = c[0].min(c[1]).min(c[2]);
    let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
    let c = c.map(|v| v - offset);
    let peak = c[0].max(c[1]).max(c[2]);
    if peak < start_compression {
        return c;
    }
    let d = 1.0 - start_compression;
    let new_peak = 1.0 - d * d / (peak + d - start_compression);
    let g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
    c.map(|v| {
        let v = v * new_peak / peak;
        v + (new_peak - v) * g
    })
}

/// AgX, Wrensch's minimal fit. The matrices are given by columns, as tonemap.wgsl writes them.
fn agx(c: [f64; 3]) -> [f64; 3] {
    const INSET_COLUMNS: [[f64; 3]; 3] = [
        [0.842479062253094, 0.0423282422610123, 0.0423756549057051],
        [0.0784335999999992, 0.878468636469772, 0.0784336],
        [0.0792237451477643, 0.0791661274605434, 0.879142973793104],
    ];
    const OUTSET_COLUMNS: [[f64; 3]; 3] = [
        [1.19687900512017, -0.0528968517574562, -0.0529716355144438],
        [-0.0980208811401368, 1.15190312990417, -0.0980434501171241],
        [-0.0990297440797205, -0.0989611768448433, 1.15107367264116],
    ];
    let times = |m: &[[f64; 3]; 3], v: [f64; 3]| -> [f64; 3] {
        std::array::from_fn(|i| m[0][i] * v[0] + m[1][i] * v[1] + m[2][i] * v[2])
    };
    let (min_ev, max_ev) = (-12.47393, 4.026069);
    let v =
        times(&INSET_COLUMNS, c).map(|v| ((v.max(1e-10).log2()).clamp(min_ev, max_ev) - min_ev) / (max_ev - min_ev));
    let v = v.map(|x| {
        let x2 = x * x;
        let x4 = x2 * x2;
        15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x - 0.00232
    });
    // The curve's output is display-encoded (gamma 2.2); return linear light.
    times(&OUTSET_COLUMNS, v).map(|v| v.clamp(0.0, 1.0).powf(2.2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn operators_match_the_published_grey_values() {
        // The same table as tests/frame.rs's GPU check (accuracy.md §6).
        let table = [
            (Tonemapper::Reinhard, [0.1525, 0.5000, 0.8000]),
            (Tonemapper::Aces, [0.2669, 0.8038, 0.9734]),
            (Tonemapper::AcesHill, [0.1056, 0.6191, 0.9090]),
            (Tonemapper::Neutral, [0.1400, 0.8691, 0.9833]),
            (Tonemapper::Agx, [0.2145, 0.5900, 0.8606]),
        ];
        for (op, expected) in table {
            for (x, want) in [0.18, 1.0, 4.0].into_iter().zip(expected) {
                let got = tonemap(op, [x; 3])[0];
                assert!((got - want).abs() < 6e-4, "{op:?}({x}) = {got}, published {want}");
            }
        }
    }

    #[test]
    fn encode_applies_exposure_before_the_operator() {
        let at_two = DisplayTransform { tonemapper: Tonemapper::Reinhard, exposure: 2.0, ..Default::default() };
        let at_one = DisplayTransform { exposure: 1.0, ..at_two };
        assert_eq!(at_two.encode([0.5; 3]), at_one.encode([1.0; 3]));
    }

    #[test]
    fn encode_maps_non_finite_input_to_black() {
        for op in Tonemapper::ALL {
            let t = DisplayTransform { tonemapper: op, ..Default::default() };
            assert_eq!(t.encode([f64::NAN, f64::INFINITY, -1.0]), [0.0; 3], "{op:?}");
        }
    }

    #[test]
    fn ldr_path_clamps_before_the_operator() {
        let ldr = DisplayTransform { tonemapper: Tonemapper::Reinhard, hdr: false, ..Default::default() };
        assert!((ldr.encode([4.0; 3])[0] - srgb_from_linear(0.5)).abs() < 1e-12);
    }
}
