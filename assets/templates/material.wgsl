// {name}.wgsl: a Kiln user material. Kiln calls `material` for every shaded point, then lights
// what it returns with its own BRDF, environment and lights.
//
// Use it from a material file (or an inline material):
//   shader = "{path}"
//   [params]
//   stripes = 12.0
//
// What the material sees (shaders/user_material.wgsl):
//   in.world_position, in.normal, in.tangent, in.uv, in.view, in.time
//   in.base_color, in.roughness, in.metallic, in.emissive, in.occlusion, in.alpha
//     (the material file's values, its maps applied)
// `material_output(in)` is the material as the file gives it: change what you need.
// To light the point yourself, also define `fn shade(in: ShadeInput) -> vec3f` and read the
// lights through `light_count()` and `light(i)` (see shaders/user/blinn_phong.wgsl).
//
// Each field of `Params` becomes a control in the workbench's Material panel and a key of the
// material's `[params]`. The `///` comment above a field is its tooltip; @range(min, max),
// @step(s), @default(v…), @color and @toggle shape the control. Save the file and the frame
// updates.

struct Params {
    /// Stripes per unit of UV.
    /// @range(1, 64) @default(12)
    stripes: f32,
    /// The colour of the second stripe.
    /// @color @default(0.1, 0.3, 0.8)
    stripe_color: vec3f,
}

fn material(in: MaterialInput) -> MaterialOutput {
    var out = material_output(in);
    let stripe = step(0.5, fract(in.uv.x * params.stripes));
    out.base_color = mix(in.base_color, params.stripe_color, stripe);
    return out;
}
