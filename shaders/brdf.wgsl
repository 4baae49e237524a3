// brdf.wgsl: the Cook-Torrance microfacet BRDF, and a surface lit by one light. Import-only.
//
// Standard model (BRDF_STANDARD), as in Filament's documentation and glTF 2.0 Appendix B:
//   f = D·V·F + (1 − F)(1 − metallic)·albedo/π
//   D  GGX / Trowbridge-Reitz NDF (Walter et al. 2007), α = roughness² (Burley 2012 via Karis 2013)
//   V  height-correlated Smith visibility, V = G/(4·NoV·NoL) (Heitz 2014; Filament V_SmithGGXCorrelated)
//   F  Schlick, F0 = mix(0.04, albedo, metallic)
// Alternatives kept for comparison:
//   BRDF_UE4   Schlick-GGX with k = (r+1)²/8 (Karis 2013, analytic lights; learnopengl)
//   BRDF_FAST  Hammon 2017 approximate height-correlated V (Filament V_SmithGGXCorrelated_Fast)
//   BRDF_SEED  the seed report's forms: D without the square in its denominator, α = k = roughness.
//              It is not normalised (∫D·cos = 0.046 at α = 0.1) and is here only to show why.
//
// Stability guards (accuracy.md §2): perceptual roughness clamped to ≥ 0.045 so α² stays a normal
// f32; a view direction below the surface mirrored above it and NoV clamped to ≥ 1e-4; D = 0 for
// microfacets facing away from n; a light with NoL ≤ 0 is skipped before any division; the half
// vector falls back to n when v ≈ −l; 1 − VoH is clamped before the fifth power, so pow() never
// sees a negative base; the light distance² is clamped to ≥ 1e-4 (1 cm); non-finite material
// inputs are replaced before use.
#import "numeric.wgsl"
#import "ggx.wgsl"
#import "lights.wgsl"

const MIN_N_DOT_V: f32 = 1e-4;

const BRDF_STANDARD: u32 = 0u;
const BRDF_UE4: u32 = 1u;
const BRDF_FAST: u32 = 2u;
const BRDF_SEED: u32 = 3u;

// The material inputs of one shading point, as the material gives them (perceptual roughness).
struct Surface {
    albedo: vec3f,
    perceptual_roughness: f32,
    metallic: f32,
}

// Clamps out-of-range inputs and replaces non-finite ones, so the BRDF is finite for any input.
fn sanitize_surface(s: Surface) -> Surface {
    var out: Surface;
    out.albedo = clamp(finite_or3(s.albedo, 0.0), vec3f(0.0), vec3f(1.0));
    out.perceptual_roughness = clamp(finite_or(s.perceptual_roughness, 1.0), MIN_PERCEPTUAL_ROUGHNESS, 1.0);
    out.metallic = clamp(finite_or(s.metallic, 0.0), 0.0, 1.0);
    return out;
}

// The seed report's D: the same expression without the square in its denominator.
fn d_seed(n_dot_h: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    return a2 / (PI * (n_dot_h * n_dot_h * (a2 - 1.0) + 1.0));
}

// Exact Smith masking for GGX, G1 = 2·NoV / (NoV + √(α² + (1−α²)·NoV²)) (Walter 2007; Heitz 2014).
fn smith_g1_ggx(n_dot_v: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    return 2.0 * n_dot_v / (n_dot_v + sqrt(a2 + (1.0 - a2) * n_dot_v * n_dot_v));
}

// Height-correlated Smith visibility (Heitz 2014), Filament's V_SmithGGXCorrelated.
fn v_smith_ggx_correlated(n_dot_v: f32, n_dot_l: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let ggx_v = n_dot_l * sqrt(n_dot_v * n_dot_v * (1.0 - a2) + a2);
    let ggx_l = n_dot_v * sqrt(n_dot_l * n_dot_l * (1.0 - a2) + a2);
    return 0.5 / (ggx_v + ggx_l);
}

// Hammon 2017's approximation of the height-correlated V (UE4 Vis_SmithJointApprox).
fn v_smith_ggx_correlated_fast(n_dot_v: f32, n_dot_l: f32, alpha: f32) -> f32 {
    return 0.5 / mix(2.0 * n_dot_l * n_dot_v, n_dot_l + n_dot_v, alpha);
}

// Separable Schlick-GGX, V = G1(v)·G1(l) / (4·NoV·NoL) with G1 = x / (x(1−k) + k), simplified.
fn v_schlick_ggx(n_dot_v: f32, n_dot_l: f32, k: f32) -> f32 {
    return 0.25 / ((n_dot_v * (1.0 - k) + k) * (n_dot_l * (1.0 - k) + k));
}

fn f_schlick(f0: vec3f, v_dot_h: f32) -> vec3f {
    let fc = pow5(clamp(1.0 - v_dot_h, 0.0, 1.0));
    return f0 + (vec3f(1.0) - f0) * fc;
}

// The specular lobe D·V for `model`, given the clamped dot products.
fn specular_dv(model: u32, n_dot_v: f32, n_dot_l: f32, n_dot_h: f32, n_cross_h: vec3f, r: f32) -> f32 {
    switch model {
        case BRDF_UE4: {
            let k = (r + 1.0) * (r + 1.0) / 8.0;
            return d_ggx(n_dot_h, n_cross_h, r * r) * v_schlick_ggx(n_dot_v, n_dot_l, k);
        }
        case BRDF_FAST: {
            let alpha = r * r;
            return d_ggx(n_dot_h, n_cross_h, alpha) * v_smith_ggx_correlated_fast(n_dot_v, n_dot_l, alpha);
        }
        case BRDF_SEED: {
            return d_seed(n_dot_h, r) * v_schlick_ggx(n_dot_v, n_dot_l, r);
        }
        default: {
            let alpha = r * r;
            return d_ggx(n_dot_h, n_cross_h, alpha) * v_smith_ggx_correlated(n_dot_v, n_dot_l, alpha);
        }
    }
}

// The two lobes of f, apart: multiple-scattering compensation scales the specular one only.
struct Lobes {
    specular: vec3f,
    diffuse: vec3f,
}

// f(v, l) for unit vectors n, v, l (not multiplied by NoL). Zero when l is below the surface.
fn brdf_eval(model: u32, n: vec3f, v: vec3f, l: vec3f, surface: Surface) -> vec3f {
    let lobes = brdf_lobes(model, n, v, l, surface);
    return lobes.specular + lobes.diffuse;
}

fn brdf_lobes(model: u32, n: vec3f, v: vec3f, l: vec3f, surface: Surface) -> Lobes {
    let s = sanitize_surface(surface);
    let n_dot_l = min(dot(n, l), 1.0);
    var out: Lobes;
    out.specular = vec3f(0.0);
    out.diffuse = vec3f(0.0);
    if !(n_dot_l > 0.0) {
        return out;
    }
    // A view direction below the surface (a back-facing shading normal from a normal map or
    // interpolation) is mirrored above it, as abs(NoV) in Filament's listing: the pixel stays lit
    // and its half vector stays in the upper hemisphere.
    let v_dot_n = dot(n, v);
    let v_up = select(v, v - 2.0 * v_dot_n * n, v_dot_n < 0.0);
    let n_dot_v = clamp(abs(v_dot_n), MIN_N_DOT_V, 1.0);
    let h_sum = v_up + l;
    let h_len_sq = dot(h_sum, h_sum);
    let h = select(n, h_sum * inverseSqrt(h_len_sq), h_len_sq > 1e-12);
    let n_dot_h_raw = dot(n, h);
    let n_dot_h = clamp(n_dot_h_raw, 0.0, 1.0);
    let v_dot_h = clamp(dot(v_up, h), 0.0, 1.0);
    let f0 = mix(vec3f(0.04), s.albedo, s.metallic);
    let fresnel = f_schlick(f0, v_dot_h);
    // Microfacets facing away from the normal do not exist (the χ⁺ of the microfacet model): with
    // v below the surface (a back-facing shading normal) h can point below it, where |n×h|² → 0
    // would send D far past its peak.
    let dv = select(0.0, specular_dv(model, n_dot_v, n_dot_l, n_dot_h, cross(n, h), s.perceptual_roughness), n_dot_h_raw > 0.0);
    out.specular = fresnel * dv;
    out.diffuse = (vec3f(1.0) - fresnel) * ((1.0 - s.metallic) * INV_PI) * s.albedo;
    return out;
}

// Reflected radiance from one light's incident light (lights.wgsl `incident`), lobe by lobe.
// A light at the point itself (l = 0) lights it along the normal.
fn light_lobes(model: u32, n: vec3f, v: vec3f, surface: Surface, light: Incident) -> Lobes {
    var none: Lobes;
    none.specular = vec3f(0.0);
    none.diffuse = vec3f(0.0);
    let l = select(light.l, n, dot(light.l, light.l) == 0.0);
    let n_dot_l = dot(n, l);
    if !(n_dot_l > 0.0) || !(max(light.irradiance.r, max(light.irradiance.g, light.irradiance.b)) > 0.0) {
        return none;
    }
    let lobes = brdf_lobes(model, n, v, l, surface);
    let scale = light.irradiance * min(n_dot_l, 1.0);
    var out: Lobes;
    out.specular = lobes.specular * scale;
    out.diffuse = lobes.diffuse * scale;
    return out;
}

fn light_radiance(model: u32, n: vec3f, v: vec3f, surface: Surface, light: Incident) -> vec3f {
    let lobes = light_lobes(model, n, v, surface, light);
    return lobes.specular + lobes.diffuse;
}

// Directional albedo of the specular lobe under uniform lighting, split-sum style
// F0·A + B, from Karis 2014 ("Physically Based Shading on Mobile", EnvBRDFApprox). Used only for
// the constant ambient term, where an exact integral per pixel is not worth its cost.
fn env_brdf_approx(f0: vec3f, perceptual_roughness: f32, n_dot_v: f32) -> vec3f {
    let c0 = vec4f(-1.0, -0.0275, -0.572, 0.022);
    let c1 = vec4f(1.0, 0.0425, 1.04, -0.04);
    let r = perceptual_roughness * c0 + c1;
    let a004 = min(r.x * r.x, exp2(-9.28 * n_dot_v)) * r.x + r.y;
    let ab = vec2f(-1.04, 1.04) * a004 + r.zw;
    // The fit's B dips below 0 for rough surfaces; reflected light is never negative.
    return max(f0 * ab.x + ab.y, vec3f(0.0));
}

// ambient_radiance's two lobes, for the debug views (the lit image keeps the fused form).
fn ambient_lobes(n: vec3f, v: vec3f, surface: Surface, ambient: vec3f) -> Lobes {
    let s = sanitize_surface(surface);
    let n_dot_v = clamp(abs(dot(n, v)), MIN_N_DOT_V, 1.0);
    let f0 = mix(vec3f(0.04), s.albedo, s.metallic);
    var out: Lobes;
    out.specular = ambient * env_brdf_approx(f0, s.perceptual_roughness, n_dot_v);
    out.diffuse = ambient * ((1.0 - s.metallic) * s.albedo);
    return out;
}

// Reflected radiance under constant ambient radiance `ambient`.
fn ambient_radiance(n: vec3f, v: vec3f, surface: Surface, ambient: vec3f) -> vec3f {
    let s = sanitize_surface(surface);
    let n_dot_v = clamp(abs(dot(n, v)), MIN_N_DOT_V, 1.0);
    let f0 = mix(vec3f(0.04), s.albedo, s.metallic);
    let specular = env_brdf_approx(f0, s.perceptual_roughness, n_dot_v);
    let diffuse = (1.0 - s.metallic) * s.albedo;
    return ambient * (specular + diffuse);
}
