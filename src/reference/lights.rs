//! The scene's lights in f64: an f64 mirror of `shaders/lights.wgsl` (`incident` for each kind,
//! the range windows), and KHR_lights_punctual's spot falloff written from the specification's
//! angles, against which the GPU's precomputed (scale, offset) form is tested.

use glam::DVec3;

use crate::scene::{LightDesc, LightKind, RangeWindow, SPOT_MIN_COS_DIFFERENCE};

/// lights.wgsl `MIN_LIGHT_DISTANCE_SQ`.
pub const MIN_LIGHT_DISTANCE_SQ: f64 = 1e-4;

/// One light, as the lighting pass reads it, in f64.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    pub position: DVec3,
    /// Unit direction the light travels (spot, directional).
    pub direction: DVec3,
    /// colour × intensity: W/sr (point, spot) or W/m² (directional).
    pub intensity: DVec3,
    pub range: f64,
    pub range_window: RangeWindow,
    /// Spot half-angles, radians.
    pub inner_cone: f64,
    pub outer_cone: f64,
    /// It casts shadows (the ray tracer then casts a shadow ray toward it).
    pub shadows: bool,
    /// Its size for soft shadows: the emitter radius, metres (point, spot), or half the angular
    /// diameter, radians (directional).
    pub size: f64,
}

impl Light {
    pub fn from_desc(l: &LightDesc) -> Light {
        Light {
            kind: l.kind,
            position: l.position().as_dvec3(),
            direction: l.direction().as_dvec3().normalize(),
            intensity: l.scaled_color().as_dvec3(),
            range: l.range() as f64,
            range_window: l.range_window(),
            inner_cone: (l.inner_cone_deg() as f64).to_radians(),
            outer_cone: (l.outer_cone_deg() as f64).to_radians(),
            shadows: l.shadows,
            size: match l.kind {
                LightKind::Directional => (l.angular_diameter_deg() as f64).to_radians() * 0.5,
                _ => l.emitter_radius() as f64,
            },
        }
    }

    /// An isotropic point light.
    pub fn point(position: DVec3, intensity: DVec3, range: f64) -> Light {
        Light {
            kind: LightKind::Point,
            position,
            direction: DVec3::NEG_Y,
            intensity,
            range,
            range_window: RangeWindow::Smooth,
            inner_cone: 0.0,
            outer_cone: 0.0,
            shadows: false,
            size: 0.0,
        }
    }
}

/// The unshadowed light one light sends to a point (lights.wgsl `Incident`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Incident {
    /// Unit vector toward the light; zero when a point or spot light sits at the point.
    pub l: DVec3,
    /// Metres to the light; infinite for a directional light.
    pub distance: f64,
    /// Irradiance on a surface facing the light, W/m² per channel.
    pub irradiance: DVec3,
}

/// KHR_lights_punctual's spot attenuation, as its specification writes it: with
/// s = 1/max(cos θi − cos θo, 1e-4) and o = −cos θo·s, saturate(cos θ·s + o)².
pub fn spot_falloff_khr(cos_theta: f64, inner_cone: f64, outer_cone: f64) -> f64 {
    let (cos_inner, cos_outer) = (inner_cone.cos(), outer_cone.cos());
    let scale = 1.0 / (cos_inner - cos_outer).max(SPOT_MIN_COS_DIFFERENCE);
    let offset = -cos_outer * scale;
    let t = (cos_theta * scale + offset).clamp(0.0, 1.0);
    t * t
}

/// The range window at squared distance `d2` (1 when `range` is 0).
pub fn range_window(d2: f64, range: f64, window: RangeWindow) -> f64 {
    if !(range > 0.0) {
        return 1.0;
    }
    let x = d2 / (range * range);
    let w = (1.0 - x * x).clamp(0.0, 1.0);
    match window {
        RangeWindow::Smooth => w * w,
        RangeWindow::Gltf => w,
    }
}

/// lights.wgsl `incident`.
pub fn incident(light: &Light, position: DVec3) -> Incident {
    if light.kind == LightKind::Directional {
        return Incident { l: -light.direction, distance: f64::INFINITY, irradiance: light.intensity };
    }
    let to_light = light.position - position;
    let d2 = to_light.length_squared();
    let at_point = !(d2 > 1e-20);
    let l = if at_point { DVec3::ZERO } else { to_light / d2.sqrt() };
    let mut scale = range_window(d2, light.range, light.range_window) / d2.max(MIN_LIGHT_DISTANCE_SQ);
    if light.kind == LightKind::Spot && !at_point {
        scale *= spot_falloff_khr(light.direction.dot(-l), light.inner_cone, light.outer_cone);
    }
    Incident { l, distance: d2.sqrt(), irradiance: light.intensity * scale }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_window_is_zero_beyond_the_range_and_continuous_at_it() {
        for window in [RangeWindow::Smooth, RangeWindow::Gltf] {
            assert_eq!(range_window(4.0, 2.0, window), 0.0);
            assert_eq!(range_window(9.0, 2.0, window), 0.0);
            let d: f64 = 2.0 * (1.0 - 1e-6);
            let w = range_window(d * d, 2.0, window);
            assert!(w > 0.0 && w < 1e-4, "{window:?}: {w}");
            assert_eq!(range_window(1.0, 0.0, window), 1.0);
        }
        // glTF's window is the smooth one's square root.
        let (s, g) = (range_window(1.0, 1.5, RangeWindow::Smooth), range_window(1.0, 1.5, RangeWindow::Gltf));
        assert!((g * g - s).abs() < 1e-15, "{g} {s}");
    }

    #[test]
    fn a_light_at_the_point_stays_finite() {
        let light = Light::point(DVec3::ZERO, DVec3::ONE, 0.0);
        let i = incident(&light, DVec3::ZERO);
        assert_eq!(i.l, DVec3::ZERO);
        assert_eq!(i.irradiance, DVec3::splat(1e4));
    }

    #[test]
    fn spot_falloff_is_one_inside_the_inner_cone_and_zero_outside_the_outer() {
        let (inner, outer) = (10f64.to_radians(), 30f64.to_radians());
        assert_eq!(spot_falloff_khr(1.0, inner, outer), 1.0);
        assert_eq!(spot_falloff_khr(9f64.to_radians().cos(), inner, outer), 1.0);
        assert_eq!(spot_falloff_khr(31f64.to_radians().cos(), inner, outer), 0.0);
        let mid = spot_falloff_khr(20f64.to_radians().cos(), inner, outer);
        assert!(mid > 0.0 && mid < 1.0, "{mid}");
        // inner = outer: a hard edge, finite.
        let hard = 25f64.to_radians();
        assert_eq!(spot_falloff_khr(24f64.to_radians().cos(), hard, hard), 1.0);
        assert_eq!(spot_falloff_khr(26f64.to_radians().cos(), hard, hard), 0.0);
    }

    #[test]
    fn a_directional_light_gives_its_irradiance_from_minus_its_direction() {
        let desc = LightDesc { intensity: 3.0, ..LightDesc::directional([0.0, -2.0, 0.0]) };
        let i = incident(&Light::from_desc(&desc), DVec3::new(5.0, 1.0, -3.0));
        assert_eq!(i.l, DVec3::Y);
        assert_eq!(i.irradiance, DVec3::splat(3.0));
        assert!(i.distance.is_infinite());
    }
}
