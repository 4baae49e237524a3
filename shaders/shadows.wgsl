// shadows.wgsl: the shadow maps, one depth layer per spot light and sun, six per point light
// (src/render/shadows.rs). Depth only.
//
// Reads: one layer's projection and depth axis (group 0, a dynamic offset per layer) and one
// caster's ObjectUniforms (group 1); with ALPHA_TESTED its base-colour alpha (the map, under
// ALBEDO_MAP, and the factor), discarding below the cutoff as the lighting pass does.
// Writes: the layer's Depth32Float texels: the caster's distance from the light (perspective
// layers: radial, from the light's position) or along the light's direction (the sun's
// orthographic layer), divided by the layer's depth range. Linear depth, so that the lighting
// pass compares distances and PCSS averages blockers without undoing a projection.
#import "scene_types.wgsl"

// Keep in sync with `LayerUniforms` in src/render/shadows.rs.
struct LayerUniforms {
    clip_from_world: mat4x4f,
    // xyz where depth is measured from; w 1 for a perspective layer (radial depth), 0 for an
    // orthographic one (depth along `axis`).
    origin: vec4f,
    // xyz the orthographic layer's depth axis (the light's direction); w the depth range.
    axis: vec4f,
}

// A blended caster casts as if alpha-tested at this cutoff (0.5); −1 takes the material's own.
override FIXED_CUTOFF: f32 = -1.0;

@group(0) @binding(0) var<uniform> layer: LayerUniforms;
@group(1) @binding(0) var<uniform> object: ObjectUniforms;
#ifdef ALBEDO_MAP
@group(1) @binding(1) var material_sampler: sampler;
@group(1) @binding(2) var albedo_map: texture_2d<f32>;
#endif

struct ShadowOut {
    @builtin(position) clip: vec4f,
    @location(0) world_position: vec3f,
    @location(1) uv: vec2f,
    @location(2) alpha: f32,
}

@vertex
fn vs_shadow(@location(0) position: vec3f, @location(3) uv: vec2f, @location(4) color: vec4f) -> ShadowOut {
    var out: ShadowOut;
    let world = object.world_from_local * vec4f(position, 1.0);
    out.world_position = world.xyz;
    out.clip = layer.clip_from_world * world;
    let scaled = uv * object.uv_scale;
    let r = object.uv_rotation;
    out.uv = object.uv_offset + vec2f(r.x * scaled.x - r.y * scaled.y, r.y * scaled.x + r.x * scaled.y);
    out.alpha = object.alpha * color.a;
    return out;
}

// The layer's linear depth of `world`, in [0, 1] over its range.
fn layer_depth(world: vec3f) -> f32 {
    let to_point = world - layer.origin.xyz;
    let depth = select(dot(to_point, layer.axis.xyz), length(to_point), layer.origin.w > 0.5);
    return clamp(depth / layer.axis.w, 0.0, 1.0);
}

@fragment
fn fs_shadow(in: ShadowOut) -> @builtin(frag_depth) f32 {
#ifdef ALPHA_TESTED
    var alpha = in.alpha;
#ifdef ALBEDO_MAP
    alpha *= textureSample(albedo_map, material_sampler, in.uv).a;
#endif
    let cutoff = select(object.alpha_cutoff, FIXED_CUTOFF, FIXED_CUTOFF >= 0.0);
    if alpha < cutoff {
        discard;
    }
#endif
    return layer_depth(in.world_position);
}
