// lights.wgsl: the scene's lights as the GPU reads them, and the light each kind sends to a
// point. Import-only: scene_types.wgsl declares the frame's lights with it, brdf.wgsl lights a
// surface with an `Incident`, and user materials call `incident` themselves.
//
// Point:       irradiance I/max(d², 1e-4) on a surface facing the light, times the range window.
// Spot:        the same, times KHR_lights_punctual's cone falloff saturate(cos θ·s + o)², with
//              θ from the spot's axis, s = 1/max(cos θi − cos θo, 1e-4) and o = −cos θo·s. It is
//              evaluated as saturate(((1 − cos θo) − (1 − cos θ))·s)², the same number, with
//              1 − cos θ = |axis − w|²/2: no cancellation near the axis, so a narrow cone keeps
//              f32 precision. s and 1 − cos θo come from f64 on the CPU (src/scene/format.rs
//              `cone_scale_versine`).
// Directional: irradiance E (W/m²) on a surface facing it, from −direction, at no distance.
// Range windows (range > 0): smooth saturate(1 − (d/r)⁴)² (Karis 2013), or glTF's unsquared
// saturate(1 − (d/r)⁴), which lights imported from glTF keep.

const LIGHT_POINT: u32 = 0u;
const LIGHT_SPOT: u32 = 1u;
const LIGHT_DIRECTIONAL: u32 = 2u;
const RANGE_WINDOW_SMOOTH: u32 = 0u;
const RANGE_WINDOW_GLTF: u32 = 1u;
// The floor on d² (1 cm²): a light at the shading point stays finite.
const MIN_LIGHT_DISTANCE_SQ: f32 = 1e-4;
// `Incident.distance` of a directional light: f32's largest finite value.
const INFINITE_LIGHT_DISTANCE: f32 = 3.40282347e38;

// One light, 64 bytes. Keep in sync with `Light` in src/render/scene_gpu.rs (tests/uniform_layout.rs).
struct Light {
    // Point and spot: world-space position (unused by a directional light).
    position: vec3f,
    // Metres; 0 is unbounded. Directional lights have none.
    range: f32,
    // colour × intensity: W/sr for point and spot (on the spot's axis), W/m² for directional.
    intensity: vec3f,
    // LIGHT_POINT, LIGHT_SPOT or LIGHT_DIRECTIONAL.
    kind: u32,
    // Spot and directional: the unit direction the light travels.
    direction: vec3f,
    // Spot: s of the cone falloff (0 for the other kinds).
    cone_scale: f32,
    // Spot: 1 − cos θo, the versine of the outer half-angle.
    cone_outer_versine: f32,
    // The light's first shadow-map layer, −1 without shadows.
    shadow_layer: i32,
    // Emitter radius (point, spot), or tan of half the angular diameter (directional), metres or 1.
    light_size: f32,
    // RANGE_WINDOW_SMOOTH or RANGE_WINDOW_GLTF.
    range_window: u32,
}

// The unshadowed light one light sends to a point.
struct Incident {
    // Unit vector from the point toward the light; zero when a point or spot light sits at the
    // point itself (it has no direction there: a surface then takes its own normal).
    l: vec3f,
    // Metres to the light, INFINITE_LIGHT_DISTANCE for a directional light.
    distance: f32,
    // Irradiance on a surface facing the light (not yet times n·l), W/m² per channel.
    irradiance: vec3f,
}

// KHR_lights_punctual's spot falloff toward unit `w`, the direction from the light to the point.
fn spot_falloff(light: Light, w: vec3f) -> f32 {
    let off_axis = light.direction - w;
    let versine = 0.5 * dot(off_axis, off_axis);
    let t = clamp((light.cone_outer_versine - versine) * light.cone_scale, 0.0, 1.0);
    return t * t;
}

// The range window at squared distance d2 (1 when range is 0).
fn range_window(d2: f32, range: f32, window: u32) -> f32 {
    if !(range > 0.0) {
        return 1.0;
    }
    let x = d2 / (range * range);
    let w = clamp(1.0 - x * x, 0.0, 1.0);
    return select(w * w, w, window == RANGE_WINDOW_GLTF);
}

fn incident(light: Light, position: vec3f) -> Incident {
    var out: Incident;
    if light.kind == LIGHT_DIRECTIONAL {
        out.l = -light.direction;
        out.distance = INFINITE_LIGHT_DISTANCE;
        out.irradiance = light.intensity;
        return out;
    }
    let to_light = light.position - position;
    let d2 = dot(to_light, to_light);
    let at_point = !(d2 > 1e-20);
    out.l = select(to_light * inverseSqrt(d2), vec3f(0.0), at_point);
    out.distance = sqrt(d2);
    var scale = range_window(d2, light.range, light.range_window) / max(d2, MIN_LIGHT_DISTANCE_SQ);
    // A spot at the point itself has no angle to it: it counts as on the axis.
    if light.kind == LIGHT_SPOT && !at_point {
        scale *= spot_falloff(light, -out.l);
    }
    out.irradiance = light.intensity * scale;
    return out;
}
