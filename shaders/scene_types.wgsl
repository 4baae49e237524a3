// scene_types.wgsl: the frame and object uniforms shared by the passes that draw the scene's
// meshes (pbr_forward, and the shafts occlusion map). Import-only.

#import "lights.wgsl"

const MAX_LIGHTS: u32 = 32u;

// Keep in sync with `FrameUniforms` in src/render/scene_gpu.rs.
struct FrameUniforms {
    clip_from_world: mat4x4f,
    camera_position: vec3f,
    exposure: f32,
    ambient: vec3f,
    light_count: u32,
    output_max: f32,
    // The environment map's radiance multiplier, 2^intensity_ev (0 without a map).
    environment_intensity: f32,
    // The last level of the prefiltered specular chain: lod = roughness·specular_max_lod.
    specular_max_lod: f32,
    // The level `background = "blurred"` shows.
    background_lod: f32,
    lights: array<Light, MAX_LIGHTS>,
    // The inverse of clip_from_world: the background's view rays.
    world_from_clip: mat4x4f,
    // E(n) of the map as order-2 spherical harmonics, rgb per basis function in the order of
    // `sh9_basis` (src/environment.rs), in map space, not scaled by environment_intensity.
    environment_sh: array<vec4f, 9>,
    // (cos, sin) of environment.rotation_deg: map_from_world turns a world direction by minus it.
    environment_rotation: vec2f,
    // Texels per side of the DFG table.
    dfg_size: f32,
    // `render.time`, seconds: what user materials see as `in.time`.
    time: f32,
}

// The map-space direction that world direction `d` looks up, for an environment turned about +Y
// by the angle whose (cos, sin) is `rotation` (FrameUniforms.environment_rotation).
fn map_from_world(rotation: vec2f, d: vec3f) -> vec3f {
    let c = rotation.x;
    let s = rotation.y;
    return vec3f(c * d.x - s * d.z, d.y, s * d.x + c * d.z);
}

// Keep in sync with `ObjectUniforms` in src/render/scene_gpu.rs.
struct ObjectUniforms {
    world_from_local: mat4x4f,
    // Inverse transpose of the upper 3×3, in the columns of a 4×4 for alignment.
    normal_from_local: mat4x4f,
    albedo: vec3f,
    roughness: f32,
    emissive: vec3f,
    metallic: f32,
    normal_scale: f32,
    // 1 for objects that count as light sources (sun shafts' occlusion map), else 0.
    emitter: f32,
    // Multiplies the mesh UVs (tiling).
    uv_scale: vec2f,
    // −1 when world_from_local mirrors (negative determinant), which reverses the winding on
    // screen, so that `front_facing` is flipped back; else 1.
    winding: f32,
    // Base colour alpha factor; ALPHA_MASK discards below alpha_cutoff, ALPHA_BLEND blends.
    alpha: f32,
    alpha_cutoff: f32,
    // Strength of the occlusion map: ambient × mix(1, ao, strength).
    occlusion_strength: f32,
    // uv' = uv_offset + R·(uv·uv_scale), R the rotation with (cos, sin) = uv_rotation
    // (KHR_texture_transform).
    uv_offset: vec2f,
    uv_rotation: vec2f,
    // One-hot masks choosing the channel of the roughness, metallic and occlusion maps.
    roughness_channel: vec4f,
    metallic_channel: vec4f,
    occlusion_channel: vec4f,
    // The inverse of world_from_local.
    local_from_world: mat4x4f,
    // 1 when the mesh tessellates the unit sphere and the lighting pass intersects the exact
    // sphere per fragment (render.analytic_spheres), else 0.
    analytic_sphere: f32,
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
}

