// debug_view.wgsl: what the lighting pass writes under `render.debug_view`. Import-only,
// composed into pbr_forward.wgsl under DEBUG_VIEW; the view is the DEBUG_VIEW_ID override, so
// each view is its own pipeline and the lit variant has none of this.
//
// Reads: the DebugInputs pbr_forward gathers at one fragment.
// Writes: nothing itself; debug_value is what the fragment stores. Radiance views (the lobes)
// are pre-exposed like the lit image; material data is stored unexposed, directions as
// d·0.5 + 0.5 (src/settings/debug_view.rs says how each view is shown).

// The ids of DebugView::shader_id (checked by tests/uniform_layout.rs).
const DEBUG_VIEW_OFF: u32 = 0u;
const DEBUG_VIEW_BASE_COLOR: u32 = 1u;
const DEBUG_VIEW_ROUGHNESS: u32 = 2u;
const DEBUG_VIEW_METALLIC: u32 = 3u;
const DEBUG_VIEW_OCCLUSION: u32 = 4u;
const DEBUG_VIEW_EMISSIVE: u32 = 5u;
const DEBUG_VIEW_ALPHA: u32 = 6u;
const DEBUG_VIEW_NORMAL_GEOMETRY: u32 = 7u;
const DEBUG_VIEW_NORMAL_MAP: u32 = 8u;
const DEBUG_VIEW_NORMAL_SHADING: u32 = 9u;
const DEBUG_VIEW_TANGENT: u32 = 10u;
const DEBUG_VIEW_BITANGENT: u32 = 11u;
const DEBUG_VIEW_UV0: u32 = 12u;
const DEBUG_VIEW_DIFFUSE_ONLY: u32 = 13u;
const DEBUG_VIEW_SPECULAR_ONLY: u32 = 14u;
const DEBUG_VIEW_ENVIRONMENT_DIFFUSE: u32 = 15u;
const DEBUG_VIEW_ENVIRONMENT_SPECULAR: u32 = 16u;
const DEBUG_VIEW_SHADOW_VISIBILITY: u32 = 17u;

override DEBUG_VIEW_ID: u32 = DEBUG_VIEW_BASE_COLOR;

struct DebugInputs {
    base_color: vec3f,
    roughness: f32,
    metallic: f32,
    occlusion: f32,
    emissive: vec3f,
    alpha: f32,
    normal_geometry: vec3f,
    // The normal map's texel as stored (n·0.5 + 0.5); (0.5, 0.5, 1) without a map.
    normal_map: vec3f,
    normal_shading: vec3f,
    tangent: vec3f,
    bitangent: vec3f,
    uv: vec2f,
    // Radiance in scene units: diffuse and specular lighting, each with its share of ambient
    // and environment light; the environment's two parts alone.
    diffuse: vec3f,
    specular: vec3f,
    environment_diffuse: vec3f,
    environment_specular: vec3f,
    exposure: f32,
    // Σ V·w / Σ w over the shadowing lights, w their unshadowed luminance times max(n·l, 0).
    shadow_visibility: f32,
}

fn stored_direction(d: vec3f) -> vec3f {
    return d * 0.5 + 0.5;
}

fn debug_value(d: DebugInputs) -> vec3f {
    switch DEBUG_VIEW_ID {
        case DEBUG_VIEW_BASE_COLOR: { return d.base_color; }
        case DEBUG_VIEW_ROUGHNESS: { return vec3f(d.roughness); }
        case DEBUG_VIEW_METALLIC: { return vec3f(d.metallic); }
        case DEBUG_VIEW_OCCLUSION: { return vec3f(d.occlusion); }
        case DEBUG_VIEW_EMISSIVE: { return d.emissive; }
        case DEBUG_VIEW_ALPHA: { return vec3f(d.alpha); }
        case DEBUG_VIEW_NORMAL_GEOMETRY: { return stored_direction(d.normal_geometry); }
        case DEBUG_VIEW_NORMAL_MAP: { return d.normal_map; }
        case DEBUG_VIEW_NORMAL_SHADING: { return stored_direction(d.normal_shading); }
        case DEBUG_VIEW_TANGENT: { return stored_direction(d.tangent); }
        case DEBUG_VIEW_BITANGENT: { return stored_direction(d.bitangent); }
        case DEBUG_VIEW_UV0: { return vec3f(d.uv, 0.0); }
        case DEBUG_VIEW_DIFFUSE_ONLY: { return d.diffuse * d.exposure; }
        case DEBUG_VIEW_SPECULAR_ONLY: { return d.specular * d.exposure; }
        case DEBUG_VIEW_ENVIRONMENT_DIFFUSE: { return d.environment_diffuse * d.exposure; }
        case DEBUG_VIEW_ENVIRONMENT_SPECULAR: { return d.environment_specular * d.exposure; }
        case DEBUG_VIEW_SHADOW_VISIBILITY: { return vec3f(d.shadow_visibility); }
        default: { return vec3f(0.0); }
    }
}
