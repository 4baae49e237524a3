// user_post.wgsl: what a user post pass sees. Import-only: Kiln composes it before the user's
// file (a `[[post.passes]]` entry's `shader`), then adds the pass's entry point, which calls the
// user's `fn post(in: PostInput) -> vec4f` once per output texel.
//
// Reads: `input`, the image of the chain where the pass runs (before_tonemap: pre-exposed linear
// HDR radiance; after_tonemap: display-encoded sRGB values in [0, 1]); the frame's targets that
// the user's file declares by name at @group(2) (`scene_hdr`, an earlier user pass's output).
// Writes: the pass's own target (README, "Write your own").
//
// `in.color` and what `post` returns are made finite (NaN and ±Inf become 0), as every built-in
// pass treats its input, so a division by zero in a user pass never poisons the chain; what
// `post` returns is also clamped to what the output format holds (±frame.output_max).
//
// Bindings: group 0 is this file's; group 1 holds `params`, the file's `struct Params`, which
// Kiln declares when the file has one; group 2 is the user's named inputs.
#import "fullscreen.wgsl"
#import "numeric.wgsl"

// The frame as a user pass sees it. Its Rust mirror is `PostFrame`
// (src/render/passes/user_post.rs), checked by tests/uniform_layout.rs.
struct PostFrame {
    // Output size in texels, and its reciprocal.
    size: vec2f,
    inv_size: vec2f,
    // `render.time`, seconds.
    time: f32,
    // 2^post.exposure_ev: what the lighting pass multiplied radiance by.
    exposure: f32,
    // The largest value the pass's output format holds (65504 for f16; 1 after the tone mapper).
    output_max: f32,
    _pad: f32,
}

@group(0) @binding(0) var<uniform> frame: PostFrame;
@group(0) @binding(1) var input: texture_2d<f32>;
// Bilinear, clamped to the edge: for reading `input` between texel centres.
@group(0) @binding(2) var linear_sampler: sampler;

struct PostInput {
    // The output texel, integer coordinates from the top left.
    pixel: vec2i,
    // Its centre in [0, 1]², from the top left.
    uv: vec2f,
    // `input` at `pixel`, non-finite components replaced by 0.
    color: vec4f,
}
