// Returns the resolved view-space depth as its red channel.
@group(2) @binding(0) var view_depth: texture_2d<f32>;

fn post(in: PostInput) -> vec4f {
    return vec4f(textureLoad(view_depth, in.pixel, 0).r, 0.0, 0.0, 1.0);
}
