// sharpen.wgsl: an unsharp mask. The image plus `amount` times its difference from a 3×3
// binomial blur (weights 1 2 1 / 2 4 2 / 1 2 1, over 16), clamped so it never goes negative.
//
// A Kiln user post pass (README, "Write your own"). Best after the tone mapper
// (`at = "after_tonemap"`), where it sharpens what the display shows; before it, bright
// highlights get dark halos.

struct Params {
    /// Strength of the sharpening: 0 leaves the image as it is.
    /// @range(0, 4) @default(0.8)
    amount: f32,
}

fn texel(p: vec2i) -> vec3f {
    let clamped = clamp(p, vec2i(0), vec2i(frame.size) - vec2i(1));
    return textureLoad(input, clamped, 0).rgb;
}

fn post(in: PostInput) -> vec4f {
    let p = in.pixel;
    var blur = 4.0 * in.color.rgb;
    blur += 2.0 * (texel(p + vec2i(1, 0)) + texel(p - vec2i(1, 0)) + texel(p + vec2i(0, 1)) + texel(p - vec2i(0, 1)));
    blur += texel(p + vec2i(1, 1)) + texel(p - vec2i(1, 1)) + texel(p + vec2i(1, -1)) + texel(p - vec2i(1, -1));
    blur /= 16.0;
    let sharpened = in.color.rgb + params.amount * (in.color.rgb - blur);
    return vec4f(max(sharpened, vec3f(0.0)), in.color.a);
}
