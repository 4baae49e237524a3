// pbr_forward.wgsl: forward lighting of meshes into the HDR target.
//
// Reads: the frame uniforms (camera, lights, ambient, exposure, environment SH and rotation) in
// group 0; the DFG table and, with ENVIRONMENT, the prefiltered environment in group 2; one object's
// transform and material in group 1, plus only the maps that material has (ALBEDO_MAP,
// ROUGHNESS_MAP, METALLIC_MAP, NORMAL_MAP, EMISSIVE_MAP, OCCLUSION_MAP are shader defines, so a
// material without maps binds and samples no texture at all). ALPHA_MASK discards fragments
// below the alpha cutoff; ALPHA_BLEND writes premultiplied radiance and alpha for blending.
// Writes: scene_hdr (Rgba16Float), pre-exposed linear radiance: L·2^EV, clamped to the largest
// finite f16 (65504) so no Inf is ever stored (Filament's pre-exposure, Unity's SafeHDR).
// Alpha is coverage (1 on geometry, 0 where the clear colour remains).
// DEBUG_VIEW (render.debug_view, debug_view.wgsl): stores one material input or one part of the
// lighting instead; the lit variant composes none of it.
#import "brdf.wgsl"
#import "scene_types.wgsl"
#ifdef USER_MATERIAL
#import "user_material.wgsl"
#import "user_material_slot.wgsl"
#endif
#ifdef DEBUG_VIEW
#import "debug_view.wgsl"
#import "color.wgsl"
#endif

// The BRDF model; the renderer specialises the pipeline with it (see BrdfModel).
override BRDF_MODEL: u32 = 0u;
// render.multiscatter: scale the specular lobe by 1 + F0·(1/E − 1), E = A + B of the DFG table
// (Fdez-Agüera 2019; Filament's energyCompensation), for point lights and the environment.
override MULTISCATTER: bool = true;
// render.split_sum_dominant_direction: read the prefiltered specular along the lobe's dominant
// direction (Lagarde & de Rousiers 2014, §4.9.3), not the mirror direction.
override DOMINANT_DIRECTION: bool = false;

@group(0) @binding(0) var<uniform> frame: FrameUniforms;
@group(1) @binding(0) var<uniform> object: ObjectUniforms;
#ifdef ANY_MAP
@group(1) @binding(1) var material_sampler: sampler;
#endif
#ifdef ALBEDO_MAP
@group(1) @binding(2) var albedo_map: texture_2d<f32>;
#endif
#ifdef ROUGHNESS_MAP
@group(1) @binding(3) var roughness_map: texture_2d<f32>;
#endif
#ifdef METALLIC_MAP
@group(1) @binding(4) var metallic_map: texture_2d<f32>;
#endif
#ifdef NORMAL_MAP
@group(1) @binding(5) var normal_map: texture_2d<f32>;
#endif
#ifdef EMISSIVE_MAP
@group(1) @binding(6) var emissive_map: texture_2d<f32>;
#endif
#ifdef OCCLUSION_MAP
@group(1) @binding(7) var occlusion_map: texture_2d<f32>;
#endif
// Group 2 (src/render/environment.rs): the split-sum DFG table always; with ENVIRONMENT the
// prefiltered specular cube (one roughness per level); with IRRADIANCE_CUBE the convolved
// irradiance (else irradiance comes from frame.environment_sh).
@group(2) @binding(0) var dfg_table: texture_2d<f32>;
@group(2) @binding(1) var environment_sampler: sampler;
#ifdef ENVIRONMENT
@group(2) @binding(2) var environment_specular: texture_cube<f32>;
#endif
#ifdef IRRADIANCE_CUBE
@group(2) @binding(3) var environment_irradiance: texture_cube<f32>;
#endif
// With SHADOWS (a light casts shadows; src/render/shadows.rs): shadow_lookup.wgsl declares the
// shadow maps in group 2 (bindings 4–7), one layer per spot light and sun and six per point light.
#ifdef SHADOWS
#import "shadow_lookup.wgsl"
#endif
// The fragment's pixel, for the shadow filters' per-pixel rotation (set first in fs_main).
var<private> fragment_pixel: vec2f;

// How much of light `i` reaches `position` past the shadow casters (1 without shadows).
fn light_visibility(i: u32, position: vec3f, n_geometry: vec3f) -> f32 {
#ifdef SHADOWS
    return shadow_visibility(frame.lights[i], position, n_geometry, fragment_pixel);
#else
    return 1.0;
#endif
}

struct VertexIn {
    @location(0) position: vec3f,
    @location(1) normal: vec3f,
    @location(2) tangent: vec4f,
    @location(3) uv: vec2f,
    @location(4) color: vec4f,
}

struct VertexOut {
    @builtin(position) clip_position: vec4f,
    @location(0) world_position: vec3f,
    @location(1) world_normal: vec3f,
    @location(2) world_tangent: vec4f,
    @location(3) uv: vec2f,
    @location(4) color: vec4f,
}

@vertex
fn vs_main(in: VertexIn) -> VertexOut {
    var out: VertexOut;
    let world = object.world_from_local * vec4f(in.position, 1.0);
    out.world_position = world.xyz;
    out.clip_position = frame.clip_from_world * world;
    out.world_normal = (object.normal_from_local * vec4f(in.normal, 0.0)).xyz;
    out.world_tangent = vec4f((object.world_from_local * vec4f(in.tangent.xyz, 0.0)).xyz, in.tangent.w);
    let scaled = in.uv * object.uv_scale;
    let r = object.uv_rotation;
    out.uv = object.uv_offset + vec2f(r.x * scaled.x - r.y * scaled.y, r.y * scaled.x + r.x * scaled.y);
    out.color = in.color;
    return out;
}

fn safe_normalize(v: vec3f, fallback: vec3f) -> vec3f {
    let len_sq = dot(v, v);
    return select(fallback, v * inverseSqrt(len_sq), len_sq > 1e-20);
}

// The frame a tangent-space normal map is read in: the vertex tangent made orthogonal to the
// geometric normal `n` (Gram-Schmidt), and the bitangent with the tangent's sign. The normal map
// and the `tangent`/`bitangent` debug views share it.
struct TangentFrame {
    t: vec3f,
    b: vec3f,
}

fn tangent_frame(n: vec3f, world_tangent: vec4f) -> TangentFrame {
    var f: TangentFrame;
    f.t = safe_normalize(world_tangent.xyz - n * dot(n, world_tangent.xyz), vec3f(1.0, 0.0, 0.0));
    f.b = cross(n, f.t) * select(-1.0, 1.0, world_tangent.w >= 0.0);
    return f;
}

// A built-in sphere's facets lie inside the sphere they tessellate, and their interpolated
// normal is the sphere's normal at the facet point, not where the view ray meets the sphere: a
// normal error of about h²/8 (h the edge angle) that a sharp GGX peak magnifies by ~2/α. With
// `analytic_sphere` the view ray through the fragment is intersected with the exact unit sphere
// in its local space, and the hit point and normal there are shaded instead. Every facet point
// is inside the sphere, so the ray always meets it; the facet is kept where it would not.
struct ShadingPoint {
    position: vec3f,
    normal: vec3f,
}

fn sphere_point(world_position: vec3f, world_normal: vec3f) -> ShadingPoint {
    var p: ShadingPoint;
    p.position = world_position;
    p.normal = world_normal;
    if object.analytic_sphere == 0.0 {
        return p;
    }
    let o = (object.local_from_world * vec4f(frame.camera_position, 1.0)).xyz;
    let d = (object.local_from_world * vec4f(world_position - frame.camera_position, 0.0)).xyz;
    // |o + t·d|² = 1, with t = 1 at the facet point.
    let a = dot(d, d);
    let b = dot(o, d);
    let c = dot(o, o) - 1.0;
    let disc = b * b - a * c;
    if a <= 0.0 || disc < 0.0 {
        return p;
    }
    let root = sqrt(disc);
    // The nearer hit in front of the camera; from inside the sphere, the far one.
    var t = (-b - root) / a;
    if t <= 0.0 {
        t = (-b + root) / a;
    }
    if t <= 0.0 {
        return p;
    }
    let local = o + t * d;
    p.position = (object.world_from_local * vec4f(local, 1.0)).xyz;
    p.normal = (object.normal_from_local * vec4f(local, 0.0)).xyz;
    return p;
}

// (A, B, C) at (NoV, perceptual roughness): the specular albedo is F0·A + B, and C the
// diffuse lobe's Fresnel loss (environment.wgsl, fs_dfg). Texel centres sit on the end points.
// The direction a GGX lobe about the reflection `r` at normal `n` draws most of its light from
// (Lagarde & de Rousiers 2014, "Moving Frostbite to PBR", §4.9.3, listing 22): r pulled toward n
// as α = roughness² grows, lerp(n, r, (1 − α)·(√(1 − α) + α)). The f64 mirror is
// `specular_dominant_direction` in src/reference/environment.rs.
fn specular_dominant_direction(n: vec3f, r: vec3f, perceptual_roughness: f32) -> vec3f {
    let a = clamp(perceptual_roughness * perceptual_roughness, 0.0, 1.0);
    let toward_r = (1.0 - a) * (sqrt(1.0 - a) + a);
    return normalize(mix(n, r, toward_r));
}

fn dfg_lookup(n_dot_v: f32, perceptual_roughness: f32) -> vec3f {
    let size = frame.dfg_size;
    let uv = (vec2f(n_dot_v, perceptual_roughness) * (size - 1.0) + 0.5) / size;
    return textureSampleLevel(dfg_table, environment_sampler, uv, 0.0).xyz;
}

#ifdef ENVIRONMENT
// E(n) from the order-2 SH coefficients, clamped at 0 (order 2 rings below zero opposite a
// bright sun).
fn sh_irradiance(d: vec3f) -> vec3f {
    let c = frame.environment_sh;
    let e = c[0].rgb * 0.28209479
        + c[1].rgb * (0.48860251 * d.y)
        + c[2].rgb * (0.48860251 * d.z)
        + c[3].rgb * (0.48860251 * d.x)
        + c[4].rgb * (1.09254843 * d.x * d.y)
        + c[5].rgb * (1.09254843 * d.y * d.z)
        + c[6].rgb * (0.31539157 * (3.0 * d.z * d.z - 1.0))
        + c[7].rgb * (1.09254843 * d.x * d.z)
        + c[8].rgb * (0.54627422 * (d.x * d.x - d.y * d.y));
    return max(e, vec3f(0.0));
}

fn environment_irradiance_at(n_map: vec3f) -> vec3f {
#ifdef IRRADIANCE_CUBE
    return textureSampleLevel(environment_irradiance, environment_sampler, n_map, 0.0).rgb;
#else
    return sh_irradiance(n_map);
#endif
}
#endif

#ifdef USER_MATERIAL
// For a user material's `shade`: the scene's lights (`Light`, lights.wgsl), whose `incident`
// gives the light any of them sends to a point.
fn light_count() -> u32 {
    return min(frame.light_count, MAX_LIGHTS);
}

fn light(i: u32) -> Light {
    return frame.lights[i];
}
#endif

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front_facing: bool) -> @location(0) vec4f {
    fragment_pixel = in.clip_position.xy;
    let shading = sphere_point(in.world_position, in.world_normal);
    let world_position = shading.position;
    let v = safe_normalize(frame.camera_position - world_position, vec3f(0.0, 0.0, 1.0));
    var n = safe_normalize(shading.normal, v);
    // Double-sided: a back face is shaded with its own side's normal. A mirroring transform
    // reverses the winding on screen, so the object tells which side is its front.
    if front_facing != (object.winding >= 0.0) {
        n = -n;
    }
    // The normal before the normal map: what the shadow lookup offsets along.
    let n_geometry = n;
#ifdef DEBUG_VIEW
    var normal_sample = vec3f(0.5, 0.5, 1.0);
#endif

    var surface: Surface;
    surface.albedo = object.albedo * in.color.rgb;
    surface.perceptual_roughness = object.roughness;
    surface.metallic = object.metallic;
    var emissive = object.emissive;
    var alpha = object.alpha * in.color.a;
#ifdef ALBEDO_MAP
    let base = textureSample(albedo_map, material_sampler, in.uv);
    surface.albedo *= base.rgb;
    alpha *= base.a;
#endif
#ifdef ROUGHNESS_MAP
    surface.perceptual_roughness *= dot(textureSample(roughness_map, material_sampler, in.uv), object.roughness_channel);
#endif
#ifdef METALLIC_MAP
    surface.metallic *= dot(textureSample(metallic_map, material_sampler, in.uv), object.metallic_channel);
#endif
#ifdef EMISSIVE_MAP
    emissive *= textureSample(emissive_map, material_sampler, in.uv).rgb;
#endif
#ifdef NORMAL_MAP
    let tangent_space = textureSample(normal_map, material_sampler, in.uv).xyz * 2.0 - 1.0;
    let frame_tb = tangent_frame(n, in.world_tangent);
    let t = frame_tb.t;
    let b = frame_tb.b;
    let perturbed = vec3f(tangent_space.xy * object.normal_scale, max(tangent_space.z, 1e-3));
    n = safe_normalize(t * perturbed.x + b * perturbed.y + n * perturbed.z, n);
#ifdef DEBUG_VIEW
    normal_sample = tangent_space * 0.5 + 0.5;
#endif
#endif
    var occlusion = 1.0;
#ifdef OCCLUSION_MAP
    let ao = dot(textureSample(occlusion_map, material_sampler, in.uv), object.occlusion_channel);
    occlusion = mix(1.0, ao, object.occlusion_strength);
#endif
#ifdef USER_MATERIAL
    // The user's `material` (user_material.wgsl) sees the material as evaluated so far and
    // returns what Kiln lights.
    let user = material(MaterialInput(world_position, n, in.world_tangent, in.uv, v, frame.time, surface.albedo,
                                      surface.perceptual_roughness, surface.metallic, emissive, occlusion, alpha));
    surface.albedo = user.base_color;
    surface.perceptual_roughness = user.roughness;
    surface.metallic = user.metallic;
    // Renormalised only when changed, so a material that passes the normal through is exact.
    n = select(safe_normalize(user.normal, n), n, all(user.normal == n));
    emissive = max(finite_or3(user.emissive, 0.0), vec3f(0.0));
    occlusion = clamp(finite_or(user.occlusion, 1.0), 0.0, 1.0);
    alpha = user.alpha;
#endif
#ifdef ALPHA_MASK
    if alpha < object.alpha_cutoff {
        discard;
    }
#endif

    let s = sanitize_surface(surface);
    let n_dot_v = clamp(abs(dot(n, v)), MIN_N_DOT_V, 1.0);
    let f0 = mix(vec3f(0.04), s.albedo, s.metallic);
    let dfg = dfg_lookup(n_dot_v, s.perceptual_roughness);
    var compensation = vec3f(1.0);
    if MULTISCATTER {
        compensation = vec3f(1.0) + f0 * (1.0 / max(dfg.x + dfg.y, 1e-4) - 1.0);
    }

#ifdef DEBUG_VIEW
    // The lit image split in two (a user `shade` is not split: both stay black).
    var debug_diffuse = vec3f(0.0);
    var debug_specular = vec3f(0.0);
    var debug_environment_diffuse = vec3f(0.0);
    var debug_environment_specular = vec3f(0.0);
#endif
#ifdef USER_SHADE
    // The user's `shade` (user_material.wgsl) lights the point itself.
    var radiance = shade(ShadeInput(world_position, n, v, frame.time, s.albedo, s.perceptual_roughness, s.metallic,
                                    emissive, occlusion));
#else
    var ambient = ambient_radiance(n, v, surface, frame.ambient);
#ifdef DEBUG_VIEW
    let ambient_parts = ambient_lobes(n, v, surface, frame.ambient);
    debug_diffuse = emissive + ambient_parts.diffuse * occlusion;
    debug_specular = ambient_parts.specular * occlusion;
#endif
#ifdef ENVIRONMENT
    // The split sum (Karis 2013): prefiltered radiance along the reflection × the specular
    // albedo; irradiance × the diffuse lobe's albedo, (1 − metallic)·albedo·(1 − F0 − (1 − F0)·C).
    // Roughness 0 reads level 0, the map itself.
    var r = 2.0 * dot(n, v) * n - v;
    if DOMINANT_DIRECTION {
        r = specular_dominant_direction(n, r, s.perceptual_roughness);
    }
    let lod = clamp(finite_or(surface.perceptual_roughness, 1.0), 0.0, 1.0) * frame.specular_max_lod;
    let prefiltered = textureSampleLevel(environment_specular, environment_sampler, map_from_world(frame.environment_rotation, r), lod).rgb;
    let env_specular = prefiltered * (f0 * dfg.x + vec3f(dfg.y)) * compensation;
    let diffuse_albedo = s.albedo * ((1.0 - s.metallic) * (vec3f(1.0) - f0 - (vec3f(1.0) - f0) * dfg.z));
    let env_diffuse = environment_irradiance_at(map_from_world(frame.environment_rotation, n)) * INV_PI * diffuse_albedo;
    ambient += (env_specular + env_diffuse) * frame.environment_intensity;
#ifdef DEBUG_VIEW
    debug_environment_diffuse = env_diffuse * frame.environment_intensity * occlusion;
    debug_environment_specular = env_specular * frame.environment_intensity * occlusion;
    debug_diffuse += debug_environment_diffuse;
    debug_specular += debug_environment_specular;
#endif
#endif
    ambient *= occlusion;
    var radiance = emissive + ambient;
    let count = min(frame.light_count, MAX_LIGHTS);
    for (var i = 0u; i < count; i++) {
        let visibility = light_visibility(i, world_position, n_geometry);
        var lobes = light_lobes(BRDF_MODEL, n, v, surface, incident(frame.lights[i], world_position));
        lobes.specular *= visibility;
        lobes.diffuse *= visibility;
        radiance += lobes.specular * compensation + lobes.diffuse;
#ifdef DEBUG_VIEW
        debug_diffuse += lobes.diffuse;
        debug_specular += lobes.specular * compensation;
#endif
    }
#endif
    // Pre-expose, then keep the stored value finite and within f16 whatever the inputs did.
    var exposed = finite_or3(radiance * frame.exposure, 0.0);
#ifdef DEBUG_VIEW
    // The shadowing lights' visibility, each weighted by the light it would send (its own loop,
    // so that a user `shade` shows it too).
    var shadow_weight = 0.0;
    var shadow_passed = 0.0;
    for (var i = 0u; i < min(frame.light_count, MAX_LIGHTS); i++) {
        if frame.lights[i].shadow_layer < 0 {
            continue;
        }
        let shadowed = incident(frame.lights[i], world_position);
        let weight = luminance_rec709(shadowed.irradiance) * max(dot(n_geometry, shadowed.l), 0.0);
        shadow_weight += weight;
        shadow_passed += weight * light_visibility(i, world_position, n_geometry);
    }
    let debug_shadow_visibility = select(1.0, shadow_passed / shadow_weight, shadow_weight > 0.0);
    // The tangent frame the normal map uses, from the geometric normal.
    let debug_frame = tangent_frame(n_geometry, in.world_tangent);
    let debug_tangent = debug_frame.t;
    let debug_bitangent = debug_frame.b;
    exposed = finite_or3(debug_value(DebugInputs(s.albedo, s.perceptual_roughness, s.metallic, occlusion, emissive,
                                                 alpha, n_geometry, normal_sample, n, debug_tangent, debug_bitangent,
                                                 in.uv, debug_diffuse, debug_specular, debug_environment_diffuse,
                                                 debug_environment_specular, frame.exposure,
                                                 debug_shadow_visibility)), 0.0);
#endif
    let stored = clamp(exposed, vec3f(0.0), vec3f(frame.output_max));
#ifdef ALPHA_BLEND
    // Premultiplied: the pipeline blends with (1, 1 − alpha).
    let a = clamp(alpha, 0.0, 1.0);
    return vec4f(stored * a, a);
#else
    return vec4f(stored, 1.0);
#endif
}
