// triplanar.wgsl: triplanar mapping. The texture is projected along the three world axes and the
// projections are blended by the normal, so a surface without texture coordinates (or with
// stretched ones) gets an even texture. With an `albedo_map` the map is projected; without one, a
// procedural tile grid.
//
// A Kiln user material (README, "Write your own"): a material file names it with
//   shader = "builtin:shaders/user/triplanar.wgsl"
//   albedo_map = "…"   # optional: the texture to project

struct Params {
    /// World-space size of one repeat of the texture, metres.
    /// @range(0.05, 10) @default(0.5)
    tile_size: f32,
    /// How sharply the three projections hand over: 1 is soft, 16 nearly hard.
    /// @range(1, 16) @default(4)
    sharpness: f32,
    /// Multiplies the projected colour.
    /// @color @default(1, 1, 1)
    tint: vec3f,
}

fn projected(uv: vec2f) -> vec3f {
#ifdef ALBEDO_MAP
    return textureSample(albedo_map, material_sampler, uv).rgb;
#else
    // Tiles with dark grout, 6% of a tile wide.
    let d = abs(fract(uv) - 0.5);
    let grout = smoothstep(0.44, 0.47, max(d.x, d.y));
    return mix(vec3f(0.72, 0.7, 0.66), vec3f(0.16, 0.15, 0.14), grout);
#endif
}

fn material(in: MaterialInput) -> MaterialOutput {
    var out = material_output(in);
    let p = in.world_position / params.tile_size;
    var w = pow(abs(in.normal), vec3f(params.sharpness));
    w /= max(w.x + w.y + w.z, 1e-6);
    out.base_color = params.tint * (projected(p.zy) * w.x + projected(p.xz) * w.y + projected(p.xy) * w.z);
    return out;
}
