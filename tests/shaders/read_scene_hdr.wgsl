// Reads `scene_hdr` by name and returns it, whatever its chain input holds.
@group(2) @binding(0) var scene_hdr: texture_2d<f32>;

fn post(in: PostInput) -> vec4f {
    return textureLoad(scene_hdr, in.pixel, 0);
}
