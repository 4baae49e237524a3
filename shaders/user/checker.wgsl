// checker.wgsl: a procedural checker in UV space, each colour with its own roughness and
// metalness. The checker is box-filtered over the pixel's footprint (the analytic integral of
// the square wave, after Inigo Quilez), so it does not alias into moiré at a distance.
//
// A Kiln user material (README, "Write your own"): a material file names it with
//   shader = "builtin:shaders/user/checker.wgsl"

struct Params {
    /// Checks per unit of UV.
    /// @range(1, 64) @step(1) @default(8)
    scale: f32,
    /// @color @default(0.9, 0.88, 0.82)
    color_a: vec3f,
    /// @color @default(0.05, 0.05, 0.06)
    color_b: vec3f,
    /// Perceptual roughness of the light checks.
    /// @range(0, 1) @default(0.35)
    roughness_a: f32,
    /// Perceptual roughness of the dark checks.
    /// @range(0, 1) @default(0.7)
    roughness_b: f32,
    /// Make the dark checks metal.
    /// @toggle @default(0)
    metal_b: u32,
}

// The fraction of the footprint around p covered by "b" checks, in [0, 1].
fn filtered_checker(p: vec2f) -> f32 {
    let w = max(fwidth(p), vec2f(1e-4));
    // The integral of the unit square wave over [p − w/2, p + w/2], divided by w.
    let i = 2.0 * (abs(fract((p - 0.5 * w) * 0.5) - 0.5) - abs(fract((p + 0.5 * w) * 0.5) - 0.5)) / w;
    return 0.5 - 0.5 * i.x * i.y;
}

fn material(in: MaterialInput) -> MaterialOutput {
    var out = material_output(in);
    let b = filtered_checker(in.uv * params.scale);
    out.base_color = mix(params.color_a, params.color_b, b);
    out.roughness = mix(params.roughness_a, params.roughness_b, b);
    out.metallic = b * f32(params.metal_b);
    return out;
}
