// brdf_probe.wgsl: evaluates the shipped BRDF functions on a list of inputs (compute).
//
// Used by the BRDF tests and `kiln bench`: what is measured is exactly the code the lighting
// pass runs, on the adapter that runs it. One invocation per input; no texture is involved.
#import "brdf.wgsl"

override BRDF_MODEL: u32 = 0u;

// Keep in sync with `ProbeInput` in src/render/brdf_probe.rs.
struct ProbeInput {
    n: vec4f,
    v: vec4f,
    l: vec4f,
    // Half vector for the D term alone (w unused).
    h: vec4f,
    // rgb albedo, a perceptual roughness.
    albedo_roughness: vec4f,
    // x metallic, y α for the D/G1/V terms, zw unused.
    params: vec4f,
    // The light (lights.wgsl); the shading point is the origin.
    light: Light,
}

// Keep in sync with `ProbeOutput` in src/render/brdf_probe.rs.
struct ProbeOutput {
    // rgb f(v, l).
    brdf: vec4f,
    // x D(h), y G1(v), z V(v, l), w unused; all at α = params.y.
    terms: vec4f,
    // rgb light_radiance of the light.
    light: vec4f,
    // rgb the light's incident irradiance, w its distance.
    incident: vec4f,
}

@group(0) @binding(0) var<storage, read> inputs: array<ProbeInput>;
@group(0) @binding(1) var<storage, read_write> outputs: array<ProbeOutput>;

@compute @workgroup_size(64)
fn cs_main(@builtin(global_invocation_id) id: vec3u) {
    let i = id.x;
    if i >= arrayLength(&inputs) {
        return;
    }
    let p = inputs[i];
    var s: Surface;
    s.albedo = p.albedo_roughness.rgb;
    s.perceptual_roughness = p.albedo_roughness.a;
    s.metallic = p.params.x;
    let n = p.n.xyz;
    let alpha = p.params.y;
    let n_dot_v = clamp(dot(n, p.v.xyz), MIN_N_DOT_V, 1.0);
    let n_dot_l = clamp(dot(n, p.l.xyz), 0.0, 1.0);
    var out: ProbeOutput;
    out.brdf = vec4f(brdf_eval(BRDF_MODEL, n, p.v.xyz, p.l.xyz, s), 0.0);
    out.terms = vec4f(
        d_ggx(clamp(dot(n, p.h.xyz), 0.0, 1.0), cross(n, p.h.xyz), alpha),
        smith_g1_ggx(n_dot_v, alpha),
        v_smith_ggx_correlated(n_dot_v, n_dot_l, alpha),
        0.0);
    let light = incident(p.light, vec3f(0.0));
    out.light = vec4f(light_radiance(BRDF_MODEL, n, p.v.xyz, s, light), 0.0);
    out.incident = vec4f(light.irradiance, light.distance);
    outputs[i] = out;
}
