// user_material.wgsl: what a user material sees. Import-only: pbr_forward.wgsl composes it under
// USER_MATERIAL, then the user's file in place of user_material_slot.wgsl.
//
// A user material defines `fn material(in: MaterialInput) -> MaterialOutput`, and may define
// `fn shade(in: ShadeInput) -> vec3f` to light the point itself: it returns the radiance toward
// the eye in scene units (Kiln pre-exposes it), reading the scene's lights through
// `light_count()` and `light(i)` (a `Light` of shaders/lights.wgsl: kind, position, direction, cone,
// intensity, range), and `incident(light(i), position)` gives any kind's direction toward the
// point's light, its distance and its unshadowed irradiance (W/m²), and
// `light_visibility(i, position, normal)` the fraction of it the shadow maps let through (1 for
// a light without shadows). Kiln evaluates the
// material file's constants and maps first (the input's base_color … alpha), calls `material`,
// and lights what it returns with its own BRDF, environment and lights. `material_output(in)`
// is the material unchanged, a starting point to modify. When the file has a `struct Params`,
// Kiln declares `params` (group 1, binding 8) for it. The material's maps are bound under their
// own defines (`#ifdef ALBEDO_MAP` … `albedo_map`, `material_sampler`), as in pbr_forward.wgsl.

struct MaterialInput {
    // World-space position of the shaded point (on a built-in sphere: on the exact sphere).
    world_position: vec3f,
    // World-space unit shading normal, after the normal map, facing the viewer's side.
    normal: vec3f,
    // World-space tangent, w the bitangent's sign (zero where the mesh has none).
    tangent: vec4f,
    // The mesh's texture coordinates, after the material's uv transform.
    uv: vec2f,
    // Unit vector from the point toward the eye.
    view: vec3f,
    // `render.time`, seconds.
    time: f32,
    // The material file's values, maps applied: linear base colour, perceptual roughness,
    // metalness, emitted radiance (W/(sr·m²)), ambient occlusion and coverage.
    base_color: vec3f,
    roughness: f32,
    metallic: f32,
    emissive: vec3f,
    occlusion: f32,
    alpha: f32,
}

struct MaterialOutput {
    base_color: vec3f,
    roughness: f32,
    metallic: f32,
    // World-space shading normal; Kiln normalises it.
    normal: vec3f,
    emissive: vec3f,
    // Scales the ambient and environment light only; clamped to [0, 1].
    occlusion: f32,
    // Used by `alpha_mode = "mask"` and `"blend"`.
    alpha: f32,
}

// The material as the file gives it.
fn material_output(in: MaterialInput) -> MaterialOutput {
    return MaterialOutput(in.base_color, in.roughness, in.metallic, in.normal, in.emissive, in.occlusion, in.alpha);
}

struct ShadeInput {
    world_position: vec3f,
    // World-space unit shading normal, after `material`.
    normal: vec3f,
    // Unit vector toward the eye.
    view: vec3f,
    time: f32,
    // What `material` returned, made finite and clamped to the valid ranges.
    base_color: vec3f,
    roughness: f32,
    metallic: f32,
    emissive: vec3f,
    occlusion: f32,
}
