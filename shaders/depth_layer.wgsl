// depth_layer.wgsl: one layer of a depth array (a shadow map) as a colour image, for the
// readback and the inspector (src/render/tools/depth_layer.rs). No pass of the frame.
//
// Reads: the whole Depth32Float array as unfilterable floats (a 2-D array view: wgpu's GL
// backend binds the array as one, never one layer of it as a 2-D texture), texel by texel, and
// the layer in `params`.
// Writes: `fs_packed`, an Rgba8Unorm image whose four channels are the f32's four bytes, low byte
// in red: exact on every backend (GL copies no depth texture to a buffer). `fs_plain`, an
// Rgba16Float image (d, d, d, 1) for the inspector's picture (GL renders into no 32-bit float
// target; its readout reads the exact bytes).

#import "fullscreen.wgsl"

// Keep in sync with `DepthLayerUniforms` in src/render/tools/depth_layer.rs.
struct DepthLayerUniforms {
    layer: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: DepthLayerUniforms;
@group(0) @binding(1) var source: texture_2d_array<f32>;

fn depth_at(position: vec4f) -> f32 {
    return textureLoad(source, vec2i(position.xy), i32(params.layer), 0).r;
}

@fragment
fn fs_packed(in: FullscreenOut) -> @location(0) vec4f {
    let bits = bitcast<u32>(depth_at(in.position));
    let bytes = vec4u(bits & 0xffu, (bits >> 8u) & 0xffu, (bits >> 16u) & 0xffu, bits >> 24u);
    // k/255 stores as exactly k in an 8-bit unorm target.
    return vec4f(bytes) / 255.0;
}

@fragment
fn fs_plain(in: FullscreenOut) -> @location(0) vec4f {
    let d = depth_at(in.position);
    return vec4f(d, d, d, 1.0);
}
