// pbr_forward.wgsl: forward lighting of meshes into the HDR target.
//
// Reads: the frame uniforms (camera, lights, ambient, exposure) in group 0; one object's
// transform and material in group 1, plus only the maps that material has (ALBEDO_MAP,
// ROUGHNESS_MAP, METALLIC_MAP, NORMAL_MAP, EMISSIVE_MAP, OCCLUSION_MAP are shader defines, so a
// material without maps binds and samples no texture at all). ALPHA_MASK discards fragments
// below the alpha cutoff; ALPHA_BLEND writes premultiplied radiance and alpha for blending.
// Writes: scene_hdr (Rgba16Float), pre-exposed linear radiance: L·2^EV, clamped to the largest
// finite f16 (65504) so no Inf is ever stored (Filament's pre-exposure, Unity's SafeHDR).
// Alpha is coverage (1 on geometry, 0 where the clear colour remains).
#import "brdf.wgsl"
#import "scene_types.wgsl"

// The BRDF model; the renderer specialises the pipeline with it (see BrdfModel).
override BRDF_MODEL: u32 = 0u;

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

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front_facing: bool) -> @location(0) vec4f {
    let shading = sphere_point(in.world_position, in.world_normal);
    let world_position = shading.position;
    let v = safe_normalize(frame.camera_position - world_position, vec3f(0.0, 0.0, 1.0));
    var n = safe_normalize(shading.normal, v);
    // Double-sided: a back face is shaded with its own side's normal. A mirroring transform
    // reverses the winding on screen, so the object tells which side is its front.
    if front_facing != (object.winding >= 0.0) {
        n = -n;
    }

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
#ifdef ALPHA_MASK
    if alpha < object.alpha_cutoff {
        discard;
    }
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
    let t = safe_normalize(in.world_tangent.xyz - n * dot(n, in.world_tangent.xyz), vec3f(1.0, 0.0, 0.0));
    let b = cross(n, t) * select(-1.0, 1.0, in.world_tangent.w >= 0.0);
    let perturbed = vec3f(tangent_space.xy * object.normal_scale, max(tangent_space.z, 1e-3));
    n = safe_normalize(t * perturbed.x + b * perturbed.y + n * perturbed.z, n);
#endif

    var ambient = ambient_radiance(n, v, surface, frame.ambient);
#ifdef OCCLUSION_MAP
    let ao = dot(textureSample(occlusion_map, material_sampler, in.uv), object.occlusion_channel);
    ambient *= mix(1.0, ao, object.occlusion_strength);
#endif
    var radiance = emissive + ambient;
    let count = min(frame.light_count, MAX_LIGHTS);
    for (var i = 0u; i < count; i++) {
        let light = frame.lights[i];
        radiance += point_light_radiance(BRDF_MODEL, n, v, world_position, surface,
                                         light.position, light.intensity, light.range);
    }
    // Pre-expose, then keep the stored value finite and within f16 whatever the inputs did.
    let exposed = finite_or3(radiance * frame.exposure, 0.0);
    let stored = clamp(exposed, vec3f(0.0), vec3f(frame.output_max));
#ifdef ALPHA_BLEND
    // Premultiplied: the pipeline blends with (1, 1 − alpha).
    let a = clamp(alpha, 0.0, 1.0);
    return vec4f(stored * a, a);
#else
    return vec4f(stored, 1.0);
#endif
}
