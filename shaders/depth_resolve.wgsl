// depth_resolve.wgsl: the lighting pass's depth buffer as view-space distance, for user passes.
//
// Reads: depth (Depth32Float; with MSAA its first sample). Writes: view_depth (R32Float, R16Float on GL), the
// distance from the camera along its view axis in metres, 0 where nothing was drawn. Runs only
// when a user pass reads `view_depth` (src/render/passes/depth_resolve.rs).
#import "fullscreen.wgsl"

// Keep in sync with `DepthParams` in src/render/passes/depth_resolve.rs.
struct DepthParams {
    near: f32,
    far: f32,
    _pad: vec2f,
}

@group(0) @binding(0) var<uniform> params: DepthParams;
// Bound as unfilterable float rather than as a depth texture: a depth texture's textureLoad has
// no GLSL form, so wgpu's GL backend refuses it, while a float load of depth works everywhere.
#ifdef MULTISAMPLED
@group(0) @binding(1) var depth: texture_multisampled_2d<f32>;
#else
@group(0) @binding(1) var depth: texture_2d<f32>;
#endif

@fragment
fn fs_main(in: FullscreenOut) -> @location(0) vec4f {
    let d = textureLoad(depth, vec2i(in.position.xy), 0).r;
    if d >= 1.0 {
        return vec4f(0.0, 0.0, 0.0, 1.0);
    }
    // The projection is glam's right-handed one with depth in [0, 1]: for distance t,
    // d = far·(t − near) / ((far − near)·t), so t = near·far / (far − d·(far − near)).
    let t = params.near * params.far / (params.far - d * (params.far - params.near));
    return vec4f(t, 0.0, 0.0, 1.0);
}
