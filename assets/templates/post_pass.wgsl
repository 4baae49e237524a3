// {name}.wgsl: a Kiln post pass. Kiln calls `post` once for every texel of the frame.
//
// Add it to a scene:
//   [[post.passes]]
//   shader = "{path}"
//   at = "before_tonemap"   # linear HDR radiance; "after_tonemap" sees display-encoded values
//
// What the pass sees (shaders/user_post.wgsl, composed before this file):
//   in.pixel, in.uv, in.color   the output texel, its centre in [0, 1]², and `input` there
//   input, linear_sampler       the chain's image, for reading other texels
//   frame.size, frame.inv_size, frame.time, frame.exposure
// Read another target of the frame by declaring it at group 2 under its name:
//   @group(2) @binding(0) var scene_hdr: texture_2d<f32>;
//
// Each field of `Params` becomes a control in the workbench and a key of
// `[post.passes.params]` (and of `--set post.passes[0].params.<field>=…`). The `///` comment
// above a field is its tooltip; @range(min, max), @step(s), @default(v…), @color and @toggle
// shape the control. Save the file and the frame updates.

struct Params {
    /// Multiplies the image.
    /// @range(0, 4) @default(1)
    gain: f32,
    /// Multiplies each channel.
    /// @color @default(1, 1, 1)
    tint: vec3f,
}

fn post(in: PostInput) -> vec4f {
    return vec4f(in.color.rgb * params.gain * params.tint, in.color.a);
}
