// A black, fully rough material that emits `glow`: its stored radiance is exactly the emission.
struct Params {
    /// @range(0, 10) @default(1, 1, 1)
    glow: vec3f,
}

fn material(in: MaterialInput) -> MaterialOutput {
    var out = material_output(in);
    out.base_color = vec3f(0.0);
    out.roughness = 1.0;
    out.metallic = 0.0;
    out.emissive = params.glow;
    return out;
}
