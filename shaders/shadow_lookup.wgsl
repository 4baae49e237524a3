// shadow_lookup.wgsl: how much of a light reaches a point past the shadow casters, from the
// shadow maps (src/render/shadows.rs, shaders/shadows.wgsl). Import-only: pbr_forward.wgsl
// imports it under SHADOWS. It declares its own bindings in group 2 (the lighting pass's,
// src/render/environment.rs): the maps for comparisons (4), their comparison sampler (5), their
// projections and the filter settings (6), and the same maps as floats for PCSS's blocker search
// (7; GLSL cannot fetch texels of a depth texture).
//
// The receiver is moved before it is compared, both offsets in texels of the map at the receiver
// so that one setting holds at every map size: along the geometric normal by
// normal_bias·texel·sin θ, and toward the light by depth_bias·texel·min(tan θ, 10), θ the angle
// between the normal and the light (docs/lights_and_shadows.md). A kernel of radius r texels
// compares r·texel·min(tan θ, 10) nearer the light still: its outer taps see the receiver's own
// plane that much nearer.
//   hard: one comparison at the texel, bilinearly weighted by the comparison sampler.
//   pcf:  pcf_taps comparisons on a Vogel disc of pcf_radius texels, turned per pixel by
//         interleaved gradient noise.
//   pcss: a blocker search of blocker_taps texels over where a blocker could hide part of the
//         light, then PCF over the penumbra the average blocker gives by similar triangles:
//         w = light_size·(d_receiver − d_blocker)/d_blocker for a point or spot light of radius
//         light_size, w = (d_receiver − d_blocker)·tan(angular diameter/2) for the sun.

#import "lights.wgsl"

// Keep in sync with src/render/shadow_plan.rs and shadows.rs.
const MAX_SHADOW_LAYERS: u32 = 48u;
const SHADOW_FILTER_HARD: u32 = 0u;
const SHADOW_FILTER_PCF: u32 = 1u;
const SHADOW_FILTER_PCSS: u32 = 2u;
// The widest filter, in texels: what bounds a PCSS kernel, and its blocker search.
const MAX_SHADOW_FILTER_TEXELS: f32 = 64.0;
const GOLDEN_ANGLE: f32 = 2.39996323;

// One layer of the shadow maps. Keep in sync with `ShadowLayer` in src/render/shadows.rs.
struct ShadowLayer {
    clip_from_world: mat4x4f,
    // xyz where depth is measured from; w 1 for a perspective layer, 0 for an orthographic one.
    origin: vec4f,
    // xyz the orthographic layer's depth axis; w the depth range.
    axis: vec4f,
    // x: a texel's world size at unit distance (perspective: 2·tan(fov/2)/size) or everywhere
    // (orthographic: extent/size); y: the near distance, metres; zw unused.
    texel: vec4f,
}

// Keep in sync with `ShadowUniforms` in src/render/shadows.rs.
struct ShadowUniforms {
    layers: array<ShadowLayer, MAX_SHADOW_LAYERS>,
    map_size: f32,
    depth_bias: f32,
    normal_bias: f32,
    pcf_radius: f32,
    filter_kind: u32,
    pcf_taps: u32,
    blocker_taps: u32,
    _pad: u32,
}

@group(2) @binding(4) var shadow_maps: texture_depth_2d_array;
@group(2) @binding(5) var shadow_sampler: sampler_comparison;
@group(2) @binding(6) var<uniform> shadows: ShadowUniforms;
@group(2) @binding(7) var shadow_depths: texture_2d_array<f32>;

// The face of a point light's six layers that sees direction `d` from the light: +X, −X, +Y,
// −Y, +Z, −Z, as src/render/shadows.rs orders them.
fn cube_face(d: vec3f) -> u32 {
    let a = abs(d);
    if a.x >= a.y && a.x >= a.z {
        return select(1u, 0u, d.x > 0.0);
    }
    if a.y >= a.z {
        return select(3u, 2u, d.y > 0.0);
    }
    return select(5u, 4u, d.z > 0.0);
}

fn shadow_depth(layer: ShadowLayer, world: vec3f) -> f32 {
    let to_point = world - layer.origin.xyz;
    return select(dot(to_point, layer.axis.xyz), length(to_point), layer.origin.w > 0.5);
}

// A texel's world size at `world`, across the ray from the light. A perspective layer's texels
// are even in the tangent of the angle α off its axis, so one subtends texel.x·cos²α radians
// along the direction away from the axis (cos α across it; the larger, cos²α, is taken, so that
// a kernel in texels is never wider than asked), times the distance.
fn shadow_texel(layer: ShadowLayer, world: vec3f) -> f32 {
    if layer.origin.w < 0.5 {
        return layer.texel.x;
    }
    let to_point = world - layer.origin.xyz;
    let d = length(to_point);
    let cos_axis = dot(to_point, layer.axis.xyz) / max(d, 1e-20);
    return layer.texel.x * d * cos_axis * cos_axis;
}

// Interleaved gradient noise (Jimenez 2014): a stable per-pixel angle in [0, 2π).
fn shadow_rotation(pixel: vec2f) -> f32 {
    return 6.28318531 * fract(52.9829189 * fract(dot(pixel, vec2f(0.06711056, 0.00583715))));
}

// The k-th of n points of a Vogel disc of unit radius, turned by `rotation`.
fn vogel(k: u32, n: u32, rotation: f32) -> vec2f {
    let r = sqrt((f32(k) + 0.5) / f32(n));
    let a = f32(k) * GOLDEN_ANGLE + rotation;
    return r * vec2f(cos(a), sin(a));
}

// The fraction of `taps` comparisons on a disc of `radius` texels about `uv` that are lit.
fn pcf(uv: vec2f, layer: u32, reference: f32, radius: f32, taps: u32, rotation: f32) -> f32 {
    let n = max(taps, 1u);
    var lit = 0.0;
    for (var k = 0u; k < n; k++) {
        let offset = vogel(k, n, rotation) * (radius / shadows.map_size);
        lit += textureSampleCompareLevel(shadow_maps, shadow_sampler, uv + offset, layer, reference);
    }
    return lit / f32(n);
}

// The visibility of `light` at `position` (geometric normal `n_geometry`, screen pixel `pixel`):
// 1 lit, 0 in shadow; 1 for a light without a map, and where the surface faces away from it.
fn shadow_visibility(light: Light, position: vec3f, n_geometry: vec3f, pixel: vec2f) -> f32 {
    if light.shadow_layer < 0 {
        return 1.0;
    }
    let inc = incident(light, position);
    let cos_theta = dot(n_geometry, inc.l);
    if !(cos_theta > 0.0) {
        return 1.0;
    }
    var index = u32(light.shadow_layer);
    // A point light, and a spot too wide for one map, have six layers.
    if light.kind != LIGHT_DIRECTIONAL && shadows.layers[index].texel.z > 0.5 {
        index += cube_face(position - light.position);
    }
    let layer = shadows.layers[index];
    let sin_theta = sqrt(max(1.0 - cos_theta * cos_theta, 0.0));
    let texel = shadow_texel(layer, position);
    let moved = position + n_geometry * (shadows.normal_bias * texel * sin_theta)
        + inc.l * (shadows.depth_bias * texel * min(sin_theta / cos_theta, 10.0));
    let clip = layer.clip_from_world * vec4f(moved, 1.0);
    if !(clip.w > 0.0) {
        return 1.0;
    }
    let ndc = clip.xy / clip.w;
    // Outside a spot's or the sun's map: outside its cone, or beyond every caster.
    if any(abs(ndc) > vec2f(1.0)) {
        return 1.0;
    }
    let uv = vec2f(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
    let range = layer.axis.w;
    let depth = shadow_depth(layer, moved);
    // A tap r texels from the receiver's own texel sees the receiver's plane up to
    // r·texel·tan θ nearer the light: each kernel compares against the receiver moved that much
    // further toward the light, so that a wide kernel does not shadow the surface it lies on.
    let slope = min(sin_theta / cos_theta, 10.0);
    let reference = clamp(depth / range, 0.0, 1.0);
    let rotation = shadow_rotation(pixel);
    if shadows.filter_kind == SHADOW_FILTER_HARD {
        return textureSampleCompareLevel(shadow_maps, shadow_sampler, uv, index, reference);
    }
    if shadows.filter_kind == SHADOW_FILTER_PCF {
        let r = shadows.pcf_radius;
        return pcf(uv, index, clamp((depth - r * texel * slope) / range, 0.0, 1.0), r, shadows.pcf_taps, rotation);
    }
    // PCSS. The blocker search covers where a blocker could hide part of the light: within
    // light_size·(d − near)/near of the receiver's texel for a point or spot light (a blocker
    // at the near plane), within d·tan(diameter/2) for the sun.
    let perspective = layer.origin.w > 0.5;
    let near = max(layer.texel.y, 1e-3);
    let search_world = select(depth * light.light_size, light.light_size * (depth - near) / near, perspective);
    let search = clamp(search_world / texel, 1.0, MAX_SHADOW_FILTER_TEXELS);
    let size = i32(shadows.map_size);
    let taps = max(shadows.blocker_taps, 1u);
    let search_reference = clamp((depth - search * texel * slope) / range, 0.0, 1.0);
    var blockers = 0.0;
    var count = 0.0;
    for (var k = 0u; k < taps; k++) {
        let at = uv * shadows.map_size + vogel(k, taps, rotation) * search;
        let texel_at = clamp(vec2i(floor(at)), vec2i(0), vec2i(size - 1));
        let d = textureLoad(shadow_depths, texel_at, index, 0).r;
        if d < search_reference {
            blockers += d;
            count += 1.0;
        }
    }
    if count == 0.0 {
        return 1.0;
    }
    let blocker = max(blockers / count * range, 1e-4);
    let penumbra_world =
        select((depth - blocker) * light.light_size, light.light_size * (depth - blocker) / blocker, perspective);
    let radius = clamp(penumbra_world / texel, 1.0, MAX_SHADOW_FILTER_TEXELS);
    return pcf(uv, index, clamp((depth - radius * texel * slope) / range, 0.0, 1.0), radius, shadows.pcf_taps, rotation);
}
