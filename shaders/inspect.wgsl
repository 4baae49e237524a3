// inspect.wgsl: a false-colour view of one frame target, for the workbench's buffer inspector.
//
// Reads: any single-sampled float target (scene_hdr, bloom levels, shafts, post_hdr, final, ...)
// with textureLoad, so every texel is shown as stored, never filtered.
// Writes: an Rgba8Unorm image at the source's size holding display values.
// Steps: non-finite texels (any of the four channels) get their own colour; otherwise one channel
// (or Rec. 709 luminance, or RGB) is mapped to [0, 1]: linearly so that `range_min` → 0 and
// `range_max` → 1, or × 2^EV (an HDR target as a camera sees it), or as log2 stops from
// `log_min` to `log_max`; clamped, and optionally sRGB-encoded so a linear target looks as it
// would on screen (never the log view, which is already perceptual).
#import "fullscreen.wgsl"
#import "numeric.wgsl"
#import "color.wgsl"

const CHANNEL_RGB: u32 = 0u;
const CHANNEL_R: u32 = 1u;
const CHANNEL_G: u32 = 2u;
const CHANNEL_B: u32 = 3u;
const CHANNEL_A: u32 = 4u;
const CHANNEL_LUMINANCE: u32 = 5u;

const MAPPING_RANGE: u32 = 0u;
const MAPPING_EXPOSURE: u32 = 1u;
const MAPPING_LOG2: u32 = 2u;

const FLAG_SRGB_ENCODE: u32 = 1u;
const FLAG_HIGHLIGHT_NONFINITE: u32 = 2u;

// Keep in sync with `InspectUniforms` in src/render/passes/inspect.rs.
struct InspectUniforms {
    channel: u32,
    flags: u32,
    range_min: f32,
    range_max: f32,
    mapping: u32,
    exposure: f32,
    log_min: f32,
    log_max: f32,
    nan_color: vec4f,
    pos_inf_color: vec4f,
    neg_inf_color: vec4f,
}

@group(0) @binding(0) var<uniform> params: InspectUniforms;
@group(0) @binding(1) var source: texture_2d<f32>;

fn is_nan_f32(x: f32) -> bool {
    let bits = bitcast<u32>(x);
    return (bits & 0x7f800000u) == 0x7f800000u && (bits & 0x007fffffu) != 0u;
}

fn remap(v: vec3f) -> vec3f {
    switch params.mapping {
        case MAPPING_EXPOSURE: {
            return clamp(v * params.exposure, vec3f(0.0), vec3f(1.0));
        }
        case MAPPING_LOG2: {
            // Zero and negative values have no logarithm: black.
            let stops = log2(max(v, vec3f(1e-30)));
            return clamp((stops - vec3f(params.log_min)) / (params.log_max - params.log_min), vec3f(0.0), vec3f(1.0));
        }
        default: {
            let span = params.range_max - params.range_min;
            return clamp((v - vec3f(params.range_min)) / span, vec3f(0.0), vec3f(1.0));
        }
    }
}

@fragment
fn fs_main(in: FullscreenOut) -> @location(0) vec4f {
    let t = textureLoad(source, vec2i(in.position.xy), 0);
    if (params.flags & FLAG_HIGHLIGHT_NONFINITE) != 0u {
        let finite = is_finite_f32(t.r) && is_finite_f32(t.g) && is_finite_f32(t.b) && is_finite_f32(t.a);
        if !finite {
            if is_nan_f32(t.r) || is_nan_f32(t.g) || is_nan_f32(t.b) || is_nan_f32(t.a) {
                return params.nan_color;
            }
            // Only infinities are left: +Inf wins over -Inf when a texel has both.
            let positive = (!is_finite_f32(t.r) && t.r > 0.0) || (!is_finite_f32(t.g) && t.g > 0.0)
                || (!is_finite_f32(t.b) && t.b > 0.0) || (!is_finite_f32(t.a) && t.a > 0.0);
            return select(params.neg_inf_color, params.pos_inf_color, positive);
        }
    }
    var v: vec3f;
    switch params.channel {
        case CHANNEL_R: { v = vec3f(t.r); }
        case CHANNEL_G: { v = vec3f(t.g); }
        case CHANNEL_B: { v = vec3f(t.b); }
        case CHANNEL_A: { v = vec3f(t.a); }
        case CHANNEL_LUMINANCE: { v = vec3f(dot(t.rgb, vec3f(0.2126, 0.7152, 0.0722))); }
        default: { v = t.rgb; }
    }
    var shown = remap(v);
    if (params.flags & FLAG_SRGB_ENCODE) != 0u && params.mapping != MAPPING_LOG2 {
        shown = srgb_from_linear(shown);
    }
    return vec4f(shown, 1.0);
}
