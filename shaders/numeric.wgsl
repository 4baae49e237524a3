// numeric.wgsl: finiteness tests and small exact helpers. Import-only.
//
// WGSL has no isnan/isinf (removed from the spec because fast-math may fold them to false), so
// finiteness is tested on the exponent bits, which no compiler may fold.

// True for every value but ±Inf and NaN (exponent bits all ones).
fn is_finite_f32(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u;
}

fn finite_or(x: f32, fallback: f32) -> f32 {
    return select(fallback, x, is_finite_f32(x));
}

fn finite_or3(x: vec3f, fallback: f32) -> vec3f {
    return vec3f(finite_or(x.x, fallback), finite_or(x.y, fallback), finite_or(x.z, fallback));
}

fn finite_or4(x: vec4f, fallback: f32) -> vec4f {
    return vec4f(finite_or3(x.xyz, fallback), finite_or(x.w, fallback));
}

fn pow5(x: f32) -> f32 {
    let x2 = x * x;
    return x2 * x2 * x;
}

