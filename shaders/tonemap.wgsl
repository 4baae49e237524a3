// tonemap.wgsl: display transform of the pre-exposed HDR image.
//
// Reads: scene_hdr (linear radiance already multiplied by 2^EV in the lighting pass).
// Writes: final (Rgba8Unorm holding sRGB-encoded values; egui and PNG both expect that).
// Operators (accuracy.md §6): none (clamp), Reinhard 2002 (c/(1+c) per channel), ACES fitted by
// Narkowicz 2016, ACES fitted by Hill (MJP BakingLab ACES.hlsl), Khronos PBR Neutral, and AgX
// (Sobotka; the minimal fit by Wrensch). Non-finite input is replaced by 0 first: Reinhard, ACES
// and Neutral all turn Inf into NaN.
#import "fullscreen.wgsl"
#import "numeric.wgsl"
#import "color.wgsl"

const TONEMAP_NONE: u32 = 0u;
const TONEMAP_REINHARD: u32 = 1u;
const TONEMAP_ACES: u32 = 2u;
const TONEMAP_ACES_HILL: u32 = 3u;
const TONEMAP_NEUTRAL: u32 = 4u;
const TONEMAP_AGX: u32 = 5u;

// Specialisation constants, set per pipeline from `TonemapKey` (src/render/passes/tonemap.rs).
// One of the TONEMAP_* ids above.
override TONEMAPPER: u32 = TONEMAP_ACES;
// false: the classic LDR path, the input is clamped to [0, 1] and quantised to 8 bits first.
override HDR: bool = true;
// How the input is shown (DebugEncoding of render.debug_view): the lit image is tone-mapped;
// a material's linear colour is clamped and sRGB-encoded; data is clamped and shown as stored.
const DISPLAY_TONEMAPPED: u32 = 0u;
const DISPLAY_LINEAR_COLOR: u32 = 1u;
const DISPLAY_DATA: u32 = 2u;
override DISPLAY: u32 = DISPLAY_TONEMAPPED;

@group(0) @binding(0) var scene_hdr: texture_2d<f32>;

fn aces_narkowicz(x: vec3f) -> vec3f {
    return clamp(x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14), vec3f(0.0), vec3f(1.0));
}

fn rrt_and_odt_fit(v: vec3f) -> vec3f {
    let a = v * (v + 0.0245786) - 0.000090537;
    let b = v * (0.983729 * v + 0.4329510) + 0.238081;
    return a / b;
}

fn aces_hill(color: vec3f) -> vec3f {
    // Rows of the sRGB → ACES AP1 (RRT_SAT) and ODT_SAT → sRGB matrices; `v * m` multiplies by rows.
    let input_rows = mat3x3f(vec3f(0.59719, 0.35458, 0.04823), vec3f(0.07600, 0.90834, 0.01566), vec3f(0.02840, 0.13383, 0.83777));
    let output_rows = mat3x3f(vec3f(1.60475, -0.53108, -0.07367), vec3f(-0.10208, 1.10813, -0.00605), vec3f(-0.00327, -0.07276, 1.07602));
    let fitted = rrt_and_odt_fit(color * input_rows);
    return clamp(fitted * output_rows, vec3f(0.0), vec3f(1.0));
}

fn pbr_neutral(color_in: vec3f) -> vec3f {
    let start_compression = 0.8 - 0.04;
    let desaturation = 0.15;
    var color = color_in;
    let x = min(color.r, min(color.g, color.b));
    let offset = select(0.04, x - 6.25 * x * x, x < 0.08);
    color -= offset;
    let peak = max(color.r, max(color.g, color.b));
    if peak < start_compression {
        return color;
    }
    let d = 1.0 - start_compression;
    let new_peak = 1.0 - d * d / (peak + d - start_compression);
    color *= new_peak / peak;
    let g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
    return mix(color, vec3f(new_peak), g);
}

fn agx_contrast(x: vec3f) -> vec3f {
    let x2 = x * x;
    let x4 = x2 * x2;
    return 15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x - 0.00232;
}

fn agx(color: vec3f) -> vec3f {
    let inset = mat3x3f(vec3f(0.842479062253094, 0.0423282422610123, 0.0423756549057051),
                        vec3f(0.0784335999999992, 0.878468636469772, 0.0784336),
                        vec3f(0.0792237451477643, 0.0791661274605434, 0.879142973793104));
    let outset = mat3x3f(vec3f(1.19687900512017, -0.0528968517574562, -0.0529716355144438),
                         vec3f(-0.0980208811401368, 1.15190312990417, -0.0980434501171241),
                         vec3f(-0.0990297440797205, -0.0989611768448433, 1.15107367264116));
    let min_ev = -12.47393;
    let max_ev = 4.026069;
    var v = inset * color;
    v = clamp(log2(max(v, vec3f(1e-10))), vec3f(min_ev), vec3f(max_ev));
    v = (v - min_ev) / (max_ev - min_ev);
    v = agx_contrast(v);
    v = outset * v;
    // The curve's output is display-encoded (gamma 2.2); return linear light.
    return pow(clamp(v, vec3f(0.0), vec3f(1.0)), vec3f(2.2));
}

fn tonemap(op: u32, c: vec3f) -> vec3f {
    switch op {
        case TONEMAP_REINHARD: { return c / (vec3f(1.0) + c); }
        case TONEMAP_ACES: { return aces_narkowicz(c); }
        case TONEMAP_ACES_HILL: { return aces_hill(c); }
        case TONEMAP_NEUTRAL: { return pbr_neutral(c); }
        case TONEMAP_AGX: { return agx(c); }
        default: { return clamp(c, vec3f(0.0), vec3f(1.0)); }
    }
}

@fragment
fn fs_main(in: FullscreenOut) -> @location(0) vec4f {
    let texel = textureLoad(scene_hdr, vec2i(in.position.xy), 0);
    var c = max(finite_or3(texel.rgb, 0.0), vec3f(0.0));
    if DISPLAY == DISPLAY_LINEAR_COLOR {
        return vec4f(srgb_from_linear(c), 1.0);
    }
    if DISPLAY == DISPLAY_DATA {
        return vec4f(clamp(c, vec3f(0.0), vec3f(1.0)), 1.0);
    }
    if !HDR {
        c = round(clamp(c, vec3f(0.0), vec3f(1.0)) * 255.0) / 255.0;
    }
    let mapped = clamp(tonemap(TONEMAPPER, c), vec3f(0.0), vec3f(1.0));
    return vec4f(srgb_from_linear(mapped), 1.0);
}
