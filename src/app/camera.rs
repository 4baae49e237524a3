//! The workbench camera: an orbit around a target, driven by the mouse and WASDQE, written back
//! into the scene's `[camera]` so that saving and exporting keep the view.

use glam::Vec3;

use crate::scene::CameraDesc;

/// Orbit camera state: the scene camera as target, distance and angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    pub target: Vec3,
    /// Metres from the target, in [MIN_DISTANCE, MAX_DISTANCE].
    pub distance: f32,
    /// Radians about +Y, 0 looks down −Z from +Z.
    pub yaw: f32,
    /// Radians above the horizon, in [−1.5, 1.5].
    pub pitch: f32,
}

pub const MAX_PITCH: f32 = 1.5;
/// The orbit's distance range, metres: wide enough for models in millimetres and in kilometres.
pub const MIN_DISTANCE: f32 = 1e-4;
pub const MAX_DISTANCE: f32 = 1e7;

impl Orbit {
    pub fn from_camera(c: &CameraDesc) -> Self {
        let offset = Vec3::from(c.position) - Vec3::from(c.target);
        let distance = offset.length().max(MIN_DISTANCE);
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
        self.distance = (self.distance * (1.0 - scroll * 0.002)).clamp(MIN_DISTANCE, MAX_DISTANCE);
    }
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
}
