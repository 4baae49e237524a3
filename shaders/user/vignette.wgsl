// vignette.wgsl: darkens the image toward its corners, as a lens does (natural vignetting
// falls off as cos⁴ of the angle off axis; this is the usual artistic smoothstep of it).
//
// A Kiln user post pass (README, "Write your own"). Use it with
//   [[post.passes]]
//   shader = "builtin:shaders/user/vignette.wgsl"
// Before the tone mapper it scales radiance, so highlights keep their shape.

struct Params {
    /// How dark the corners get: 0 leaves the image as it is, 1 makes them black.
    /// @range(0, 1) @default(0.5)
    strength: f32,
    /// Distance from the centre, as a fraction of the half-diagonal, where darkening starts.
    /// @range(0, 1) @default(0.45)
    radius: f32,
    /// Width of the falloff, as a fraction of the half-diagonal.
    /// @range(0.01, 1) @default(0.5)
    softness: f32,
    /// Keep the falloff round on a wide frame instead of following the frame's aspect.
    /// @toggle @default(1)
    round: u32,
}

fn post(in: PostInput) -> vec4f {
    var offset = in.uv - vec2f(0.5);
    if params.round == 1u {
        offset.x *= frame.size.x / frame.size.y;
        offset /= length(vec2f(0.5 * frame.size.x / frame.size.y, 0.5));
    } else {
        offset /= length(vec2f(0.5));
    }
    let falloff = smoothstep(params.radius, params.radius + params.softness, length(offset));
    return vec4f(in.color.rgb * (1.0 - params.strength * falloff), in.color.a);
}
