// chromatic_aberration.wgsl: lateral chromatic aberration, the colour fringes of a simple lens
// toward the edge of the frame. Red and blue are read at magnifications slightly above and
// below green's, about the frame's centre.
//
// A Kiln user post pass (README, "Write your own"): it samples `input` between texel centres
// with Kiln's `linear_sampler`.

struct Params {
    /// Displacement of red and blue at the frame's corner, in texels.
    /// @range(0, 16) @default(2)
    amount: f32,
    /// Also fringe the centre, not only the edges: 0 is a pure radial scale, 1 shifts evenly.
    /// @range(0, 1) @default(0)
    uniform_shift: f32,
}

fn post(in: PostInput) -> vec4f {
    let from_centre = in.uv - vec2f(0.5);
    let corner = length(vec2f(0.5) * frame.size);
    // Texels of shift at this pixel, scaled to uv.
    let radial = from_centre * (params.amount / corner);
    let even = normalize(vec2f(1.0, 0.5)) * params.amount * frame.inv_size;
    let shift = mix(radial, even, params.uniform_shift);
    let r = textureSampleLevel(input, linear_sampler, in.uv + shift, 0.0).r;
    let b = textureSampleLevel(input, linear_sampler, in.uv - shift, 0.0).b;
    return vec4f(r, in.color.g, b, in.color.a);
}
