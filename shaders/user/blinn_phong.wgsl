// blinn_phong.wgsl: the Blinn-Phong model the seed report started from, as a Kiln user material
// with its own lighting, to compare side by side with the standard BRDF.
//
// Energy-normalised (Akenine-Möller et al., Real-Time Rendering, 4th ed., §9.8): for each light
// of any kind, `incident` (lights.wgsl) gives the direction l toward it and the irradiance E on a
// surface facing it (a point light's I/d², a spot's cone falloff, a directional light's W/m²,
// each with its range window), `light_visibility` what its shadow map lets through (V = 1 for a
// light without shadows), and
//   L = V·E·(n·l) · (albedo/π + specular · (s + 8)/(8π) · (n·h)^s) + emissive,
// h the half vector of l and v. The (s + 8)/(8π) factor keeps the highlight's energy as the
// exponent s changes, which the seed's unnormalised form did not. The environment does not
// light it: only the scene's lights do.
//
// A Kiln user material (README, "Write your own"): a material file names it with
//   shader = "builtin:shaders/user/blinn_phong.wgsl"

struct Params {
    /// Specular reflectance, the weight of the highlight.
    /// @range(0, 1) @default(0.04)
    specular: f32,
    /// Phong exponent s: larger is a smaller, sharper highlight.
    /// @range(1, 2048) @default(64)
    shininess: f32,
}

fn material(in: MaterialInput) -> MaterialOutput {
    return material_output(in);
}

fn shade(in: ShadeInput) -> vec3f {
    var radiance = in.emissive;
    for (var i = 0u; i < light_count(); i++) {
        let light = incident(light(i), in.world_position);
        // A light at the point itself has no direction: it lights along the normal.
        let l = select(light.l, in.normal, dot(light.l, light.l) == 0.0);
        let n_dot_l = max(dot(in.normal, l), 0.0);
        let h = normalize(l + in.view);
        let n_dot_h = max(dot(in.normal, h), 0.0);
        let s = params.shininess;
        let lobe = in.base_color / 3.14159265 + params.specular * (s + 8.0) / (8.0 * 3.14159265) * pow(n_dot_h, s);
        radiance += light.irradiance * (n_dot_l * light_visibility(i, in.world_position, in.normal)) * lobe;
    }
    return radiance;
}
