// A post pass that multiplies its input by `gain`: the tests' known answer.
struct Params {
    /// @range(0, 8) @default(1)
    gain: f32,
}

fn post(in: PostInput) -> vec4f {
    return vec4f(in.color.rgb * params.gain, in.color.a);
}
