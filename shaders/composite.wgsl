// composite.wgsl: adds the post effects to the lit image.
//
// Reads: scene_hdr, and with BLOOM the bloom result, with SHAFTS the shafts result (both may be
// at a reduced resolution and are sampled bilinearly). Writes: post_hdr (Rgba16Float), the image
// that exposure-referred exports (final.exr) and the tone mapper see. Every input is scrubbed of
// NaN/Inf and the sum is clamped to the largest finite f16, so nothing non-finite leaves here.
#import "fullscreen.wgsl"
#import "numeric.wgsl"

// Keep in sync with `CompositeUniforms` in src/render/passes/composite.rs.
struct CompositeUniforms {
    bloom_intensity: f32,
    shafts_intensity: f32,
    _pad0: f32,
    _pad1: f32,
}

@group(0) @binding(0) var<uniform> params: CompositeUniforms;
@group(0) @binding(1) var scene_hdr: texture_2d<f32>;
@group(0) @binding(2) var linear_clamp: sampler;
#ifdef BLOOM
@group(0) @binding(3) var bloom: texture_2d<f32>;
#endif
#ifdef SHAFTS
@group(0) @binding(4) var shafts: texture_2d<f32>;
#endif

@fragment
fn fs_main(in: FullscreenOut) -> @location(0) vec4f {
    let base = textureLoad(scene_hdr, vec2i(in.position.xy), 0);
    var c = max(finite_or3(base.rgb, 0.0), vec3f(0.0));
#ifdef BLOOM
    c += params.bloom_intensity * max(finite_or3(textureSampleLevel(bloom, linear_clamp, in.uv, 0.0).rgb, 0.0), vec3f(0.0));
#endif
#ifdef SHAFTS
    c += params.shafts_intensity * max(finite_or3(textureSampleLevel(shafts, linear_clamp, in.uv, 0.0).rgb, 0.0), vec3f(0.0));
#endif
    return vec4f(min(c, vec3f(65504.0)), finite_or(base.a, 0.0));
}
