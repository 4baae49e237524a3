// shafts.wgsl: screen-space sun shafts (volumetric light scattering as a post-process, Mitchell,
// GPU Gems 3, ch. 13).
//
// Reads: the scene's meshes (occlusion map), then shafts_occlusion.
// Writes: shafts_occlusion (emitters white, everything else black, depth-tested, at the shafts
// resolution) and shafts (the radial blur summed over every emitter in view).
// For each pixel and each emitter, Listing 13-1: start with the pixel's own sample, then march
// `samples` steps toward the emitter's screen position, covering `density` of the way, adding
// sample·weight·decay^i; scale by `exposure`. Deviations from the listing, for robustness:
// samples outside the screen count as 0 (no clamp-to-edge streaks); an emitter behind the camera
// is not submitted (no mirrored streaks); an emitter leaving the screen is faded by the CPU;
// optional per-pixel jitter of the march start turns banding into noise.
// The occlusion map and the radial blur bind different resources: OCCLUSION selects the former.

const MAX_SHAFT_LIGHTS: u32 = 8u;

#ifdef OCCLUSION
#import "scene_types.wgsl"

@group(0) @binding(0) var<uniform> frame: FrameUniforms;
@group(1) @binding(0) var<uniform> object: ObjectUniforms;

@vertex
fn vs_occlusion(@location(0) position: vec3f) -> @builtin(position) vec4f {
    return frame.clip_from_world * (object.world_from_local * vec4f(position, 1.0));
}

@fragment
fn fs_occlusion() -> @location(0) vec4f {
    return vec4f(vec3f(object.emitter), 1.0);
}
#else
#import "fullscreen.wgsl"

// Keep in sync with `ShaftLight` in src/render/passes/shafts.rs.
struct ShaftLight {
    // Screen position in UV (0..1, row 0 at the top); may lie outside the screen.
    uv: vec2f,
    // 0..1: 1 on screen, falling to 0 as the emitter leaves it.
    fade: f32,
    _pad: f32,
    color: vec4f,
}

// Keep in sync with `ShaftsUniforms` in src/render/passes/shafts.rs.
struct ShaftsUniforms {
    samples: u32,
    light_count: u32,
    jitter: u32,
    _pad0: u32,
    density: f32,
    weight: f32,
    decay: f32,
    exposure: f32,
    lights: array<ShaftLight, MAX_SHAFT_LIGHTS>,
}

@group(0) @binding(0) var<uniform> shafts: ShaftsUniforms;
@group(0) @binding(1) var occlusion: texture_2d<f32>;
@group(0) @binding(2) var linear_clamp: sampler;

// 0 outside the screen: a sample that leaves the image sees no emitter.
fn mask(uv: vec2f) -> f32 {
    if any(uv < vec2f(0.0)) || any(uv > vec2f(1.0)) {
        return 0.0;
    }
    return textureSampleLevel(occlusion, linear_clamp, uv, 0.0).r;
}

// Interleaved gradient noise (Jimenez 2014): a stable per-pixel offset in [0, 1).
fn pixel_noise(p: vec2f) -> f32 {
    return fract(52.9829189 * fract(dot(p, vec2f(0.06711056, 0.00583715))));
}

@fragment
fn fs_shafts(in: FullscreenOut) -> @location(0) vec4f {
    var total = vec3f(0.0);
    let count = min(shafts.light_count, MAX_SHAFT_LIGHTS);
    let start_offset = select(0.0, pixel_noise(in.position.xy), shafts.jitter != 0u);
    for (var l = 0u; l < count; l++) {
        let light = shafts.lights[l];
        let delta = (in.uv - light.uv) * (shafts.density / f32(max(shafts.samples, 1u)));
        var coord = in.uv - delta * start_offset;
        var sum = mask(in.uv);
        var illumination = 1.0;
        for (var i = 0u; i < shafts.samples; i++) {
            coord -= delta;
            sum += mask(coord) * illumination * shafts.weight;
            illumination *= shafts.decay;
        }
        total += sum * shafts.exposure * light.fade * light.color.rgb;
    }
    return vec4f(total, 1.0);
}
#endif
