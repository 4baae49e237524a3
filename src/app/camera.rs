//! The workbench camera: an orbit around a target, driven by the mouse and WASDQE, written back
//! into the scene's `[camera]` so that saving and exporting keep the view.

use glam::Vec3;

use crate::scene::{CameraDesc, Scene};

/// Orbit camera state: the scene camera as target, distance and angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    pub target: Vec3,
    /// Metres from the target, in (0, 1e4].
    pub distance: f32,
    /// Radians about +Y, 0 looks down −Z from +Z.
    pub yaw: f32,
    /// Radians above the horizon, in [−1.5, 1.5].
    pub pitch: f32,
}

pub const MAX_PITCH: f32 = 1.5;

impl Orbit {
    pub fn from_camera(c: &CameraDesc) -> Self {
        let offset = Vec3::from(c.position) - Vec3::from(c.target);
        let distance = offset.length().max(1e-3);
        Orbit {
            target: Vec3::from(c.target),
            distance,
            yaw: offset.x.atan2(offset.z),
            pitch: (offset.y / distance).clamp(-1.0, 1.0).asin(),
        }
    }

    pub fn position(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + self.distance * Vec3::new(sy * cp, sp, cy * cp)
    }

    /// Writes position and target into `c`; field of view, clip planes and up stay.
    pub fn write_to(&self, c: &mut CameraDesc) {
        c.position = self.position().to_array();
        c.target = self.target.to_array();
    }

    /// Left-drag: turn around the target by `dx`, `dy` points.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * 0.01;
        self.pitch = (self.pitch + dy * 0.01).clamp(-MAX_PITCH, MAX_PITCH);
    }

    /// Right-drag: turn the view direction from where the camera stands (the target moves).
    pub fn look(&mut self, dx: f32, dy: f32) {
        let eye = self.position();
        self.yaw -= dx * 0.005;
        self.pitch = (self.pitch + dy * 0.005).clamp(-MAX_PITCH, MAX_PITCH);
        // Keep the eye where it was: move the target opposite the new offset.
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target = eye - self.distance * Vec3::new(sy * cp, sp, cy * cp);
    }

    /// Wheel: `scroll` points, positive zooms in.
    pub fn zoom(&mut self, scroll: f32) {
        self.distance = (self.distance * (1.0 - scroll * 0.002)).clamp(0.05, 1e4);
    }

    /// Frames a bounding sphere so it fills the vertical field of view `fov_y_deg`.
    pub fn frame_sphere(&mut self, center: Vec3, radius: f32, fov_y_deg: f32) {
        let half = (fov_y_deg.to_radians() * 0.5).max(1e-3);
        self.target = center;
        self.distance = (radius.max(1e-3) / half.sin() * 1.05).clamp(0.05, 1e4);
    }
}

/// A bounding sphere of every object (world space), from each object's transformed unit bounds;
/// `None` for an empty scene.
pub fn scene_bounds(scene: &Scene) -> Option<(Vec3, f32)> {
    let boxes: Vec<(Vec3, Vec3)> = scene.objects.iter().map(super::picking::world_bounds).collect();
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for (a, b) in &boxes {
        lo = lo.min(*a);
        hi = hi.max(*b);
    }
    (!boxes.is_empty()).then(|| ((lo + hi) * 0.5, (hi - lo).length() * 0.5))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_orbit_round_trips_the_scene_camera() {
        let c = CameraDesc { position: [1.0, 2.0, 3.0], target: [0.5, 0.0, -1.0], ..Default::default() };
        let mut back = CameraDesc::default();
        Orbit::from_camera(&c).write_to(&mut back);
        for i in 0..3 {
            assert!((back.position[i] - c.position[i]).abs() < 1e-5, "{back:?}");
        }
        assert_eq!(back.target, c.target);
    }

    #[test]
    fn looking_around_keeps_the_eye_in_place() {
        let mut o = Orbit::from_camera(&CameraDesc::default());
        let eye = o.position();
        o.look(40.0, -25.0);
        assert!((o.position() - eye).length() < 1e-4, "the eye moved to {:?}", o.position());
        assert!((o.target - Vec3::ZERO).length() > 0.1, "the view direction did not change");
    }

    #[test]
    fn framing_a_sphere_fits_it_in_the_field_of_view() {
        let mut o = Orbit::from_camera(&CameraDesc::default());
        o.frame_sphere(Vec3::new(1.0, 0.0, 0.0), 2.0, 30.0);
        assert_eq!(o.target, Vec3::new(1.0, 0.0, 0.0));
        // The sphere's angular radius seen from the eye is at most half the field of view.
        let angular = (2.0 / o.distance).asin().to_degrees();
        assert!(angular <= 15.0 && angular > 13.0, "angular radius {angular}°");
    }
}
