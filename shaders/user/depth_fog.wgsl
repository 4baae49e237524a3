// depth_fog.wgsl: exponential height-less fog from the depth buffer. The fraction of light that
// survives a distance t of fog is exp(−density·t) (Beer–Lambert); the rest is replaced by the
// fog's own radiance, in scene units like the lights (Kiln pre-exposes it with frame.exposure).
//
// A Kiln user post pass (README, "Write your own") reading the frame's `view_depth`, the
// distance along the view axis in metres (0 where nothing was drawn, which stays clear). Use it
// before the tone mapper:
//   [[post.passes]]
//   shader = "builtin:shaders/user/depth_fog.wgsl"

@group(2) @binding(0) var view_depth: texture_2d<f32>;

struct Params {
    /// Extinction per metre: 0.1 leaves 37% of the light after 10 m.
    /// @range(0, 2) @default(0.08)
    density: f32,
    /// Radiance of the fog, linear RGB in scene units.
    /// @color @default(0.5, 0.55, 0.6)
    color: vec3f,
}

fn post(in: PostInput) -> vec4f {
    let t = textureLoad(view_depth, in.pixel, 0).r;
    let transmittance = select(1.0, exp(-params.density * t), t > 0.0);
    let fog = params.color * frame.exposure;
    return vec4f(mix(fog, in.color.rgb, transmittance), in.color.a);
}
