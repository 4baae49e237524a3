// bloom.wgsl: bright pass, separable Gaussian blur, and the downsample/upsample pyramid.
//
// Reads: scene_hdr (pre-exposed linear radiance), then its own intermediate targets.
// Writes: bloom_bright, then either bloom_blur_a/b (Gaussian ping-pong) or bloom_mip_N (pyramid).
// Entry points:
//   fs_bright_pass  scrubs NaN/Inf (bit test: WGSL has no isnan), downsamples by box-averaging
//                   1, 2 or 4 texels per axis with textureLoad (so a bad texel is removed before any
//                   filtering can spread it), then applies the threshold with a soft knee on the
//                   max channel (Unity PostProcessing's QuadraticThreshold). knee = 0 is the seed
//                   report's hard step, which passes the whole colour of a texel above threshold.
//   fs_blur         9-tap Gaussian (binomial weights, σ = 1.69 texels) in 5 bilinear taps (Rákos
//                   2010, "Efficient Gaussian blur with linear sampling"), along `direction`.
//   fs_downsample   13-tap filter of Jimenez 2014 (Call of Duty: Advanced Warfare): five 2×2 boxes,
//                   centre 0.5 and corners 0.125. With `karis` set (the first downsample), each box
//                   is weighted by 1/(1 + luma), so one firefly cannot dominate.
//   fs_upsample     3×3 tent, blended additively into the next larger level.
#import "fullscreen.wgsl"
#import "numeric.wgsl"

// Keep in sync with `BloomStepUniforms` in src/render/passes/bloom.rs.
struct BloomStepUniforms {
    // 1 / source size in texels.
    source_texel: vec2f,
    // Blur direction in texels: (1, 0) or (0, 1).
    direction: vec2f,
    threshold: f32,
    knee: f32,
    // Source texels per output texel along each axis in the bright pass: 1, 2 or 4.
    factor: u32,
    // 1 on the first pyramid downsample: Karis average.
    karis: u32,
    // Tent radius in source texels for the upsample.
    radius: f32,
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
}

@group(0) @binding(0) var<uniform> step: BloomStepUniforms;
@group(0) @binding(1) var source: texture_2d<f32>;
@group(0) @binding(2) var linear_clamp: sampler;

fn max_channel(c: vec3f) -> f32 {
    return max(c.r, max(c.g, c.b));
}

fn luma(c: vec3f) -> f32 {
    return dot(c, vec3f(0.2126, 0.7152, 0.0722));
}

// Unity's quadratic soft threshold: 0 below threshold − knee, the part above the threshold
// beyond threshold + knee, and a quadratic blend between (continuous, slope ≤ 1).
fn soft_threshold(c: vec3f, threshold: f32, knee: f32) -> vec3f {
    let brightness = max_channel(c);
    if knee <= 0.0 {
        return select(vec3f(0.0), c, brightness > threshold);
    }
    var rq = clamp(brightness - threshold + knee, 0.0, 2.0 * knee);
    rq = rq * rq / (4.0 * knee);
    let contribution = max(rq, brightness - threshold);
    return c * (contribution / max(brightness, 1e-4));
}

@fragment
fn fs_bright_pass(in: FullscreenOut) -> @location(0) vec4f {
    let base = vec2i(in.position.xy) * i32(step.factor);
    let size = vec2i(textureDimensions(source));
    var sum = vec3f(0.0);
    for (var y = 0; y < i32(step.factor); y++) {
        for (var x = 0; x < i32(step.factor); x++) {
            let p = min(base + vec2i(x, y), size - 1);
            // A NaN or Inf texel is dropped here, before any filter can spread it.
            sum += max(finite_or3(textureLoad(source, p, 0).rgb, 0.0), vec3f(0.0));
        }
    }
    let average = sum / f32(step.factor * step.factor);
    return vec4f(soft_threshold(average, step.threshold, step.knee), 1.0);
}

@fragment
fn fs_blur(in: FullscreenOut) -> @location(0) vec4f {
    // Binomial row 12 / 4070 folded into bilinear taps: offsets 0, 1.3846, 3.2308.
    let offsets = array<f32, 3>(0.0, 1.3846153846, 3.2307692308);
    let weights = array<f32, 3>(0.2270270270, 0.3162162162, 0.0702702703);
    let uv = in.uv;
    var sum = textureSampleLevel(source, linear_clamp, uv, 0.0).rgb * weights[0];
    for (var i = 1; i < 3; i++) {
        let o = step.direction * offsets[i] * step.source_texel;
        sum += textureSampleLevel(source, linear_clamp, uv + o, 0.0).rgb * weights[i];
        sum += textureSampleLevel(source, linear_clamp, uv - o, 0.0).rgb * weights[i];
    }
    return vec4f(sum, 1.0);
}

fn tap(uv: vec2f, dx: f32, dy: f32) -> vec3f {
    return textureSampleLevel(source, linear_clamp, uv + vec2f(dx, dy) * step.source_texel, 0.0).rgb;
}

// The average of four taps, weighted by 1/(1 + luma) when `karis` is set.
fn box4(a: vec3f, b: vec3f, c: vec3f, d: vec3f) -> vec4f {
    let avg = (a + b + c + d) * 0.25;
    let w = select(1.0, 1.0 / (1.0 + luma(avg)), step.karis != 0u);
    return vec4f(avg * w, w);
}

@fragment
fn fs_downsample(in: FullscreenOut) -> @location(0) vec4f {
    let uv = in.uv;
    // 13 taps in source texels around the output texel's centre (Jimenez 2014, slide 153).
    let a = tap(uv, -2.0, -2.0); let b = tap(uv, 0.0, -2.0); let c = tap(uv, 2.0, -2.0);
    let d = tap(uv, -1.0, -1.0); let e = tap(uv, 1.0, -1.0);
    let f = tap(uv, -2.0, 0.0); let g = tap(uv, 0.0, 0.0); let h = tap(uv, 2.0, 0.0);
    let i = tap(uv, -1.0, 1.0); let j = tap(uv, 1.0, 1.0);
    let k = tap(uv, -2.0, 2.0); let l = tap(uv, 0.0, 2.0); let m = tap(uv, 2.0, 2.0);
    let centre = box4(d, e, i, j);
    let tl = box4(a, b, f, g);
    let tr = box4(b, c, g, h);
    let bl = box4(f, g, k, l);
    let br = box4(g, h, l, m);
    let sum = centre * 0.5 + (tl + tr + bl + br) * 0.125;
    // Normalised by the weights, so the Karis average keeps flat regions unchanged.
    return vec4f(sum.rgb / max(sum.a, 1e-8), 1.0);
}

@fragment
fn fs_upsample(in: FullscreenOut) -> @location(0) vec4f {
    let uv = in.uv;
    let r = step.radius;
    var sum = tap(uv, 0.0, 0.0) * 4.0;
    sum += (tap(uv, -r, 0.0) + tap(uv, r, 0.0) + tap(uv, 0.0, -r) + tap(uv, 0.0, r)) * 2.0;
    sum += tap(uv, -r, -r) + tap(uv, r, -r) + tap(uv, -r, r) + tap(uv, r, r);
    return vec4f(sum / 16.0, 1.0);
}
