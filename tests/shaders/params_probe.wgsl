// Writes each field of a Params struct with mixed types and padding into its own texel
// (x = field index), so a test can check that writing one field moves exactly that field.
struct Params {
    scale: f32,
    /// @color
    tint: vec3f,
    /// @toggle
    invert: u32,
    offset: vec2f,
    count: i32,
    mask: vec4f,
}

fn post(in: PostInput) -> vec4f {
    switch in.pixel.x {
        case 0: { return vec4f(params.scale, 0.0, 0.0, 1.0); }
        case 1: { return vec4f(params.tint, 1.0); }
        case 2: { return vec4f(f32(params.invert), 0.0, 0.0, 1.0); }
        case 3: { return vec4f(params.offset, 0.0, 1.0); }
        case 4: { return vec4f(f32(params.count), 0.0, 0.0, 1.0); }
        default: { return params.mask; }
    }
}
