//! Framing: a camera that shows every object of a scene, from a named direction, with near and
//! far planes that follow the scene's size, so models in millimetres or kilometres render.
//!
//! `kiln render model.glb`, `[camera] frame = true`, `--camera VIEW` and the workbench's F key
//! all use [`frame_along`].

use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::{BuiltinMesh, CameraDesc, MeshRef, Object};

/// Where a framed camera looks from. glTF models face +Z with +Y up, so `front` sees a model's
/// face.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CameraView {
    /// From +Z.
    Front,
    /// From −Z.
    Back,
    /// From −X.
    Left,
    /// From +X.
    Right,
    /// From +Y, with −Z up in the image.
    Top,
    /// From the front and right and above: 35° of azimuth from +Z towards +X, 25° of elevation.
    #[default]
    ThreeQuarter,
}

impl CameraView {
    pub const ALL: [CameraView; 6] = [
        CameraView::Front,
        CameraView::Back,
        CameraView::Left,
        CameraView::Right,
        CameraView::Top,
        CameraView::ThreeQuarter,
    ];

    /// The unit direction from the framed centre towards the eye.
    pub fn direction(self) -> Vec3 {
        match self {
            CameraView::Front => Vec3::Z,
            CameraView::Back => Vec3::NEG_Z,
            CameraView::Left => Vec3::NEG_X,
            CameraView::Right => Vec3::X,
            CameraView::Top => Vec3::Y,
            CameraView::ThreeQuarter => {
                let (azimuth, elevation) = (35f32.to_radians(), 25f32.to_radians());
                Vec3::new(azimuth.sin() * elevation.cos(), elevation.sin(), azimuth.cos() * elevation.cos())
            }
        }
    }
}

/// Local-space bounding box of an object's mesh. A glTF mesh is read to find it; one that cannot
/// be read gets the unit cube, so picking and framing never fail on a broken file.
pub fn local_bounds(mesh: &MeshRef) -> (Vec3, Vec3) {
    match mesh {
        MeshRef::Builtin(BuiltinMesh::Sphere | BuiltinMesh::Cube) => (Vec3::splat(-1.0), Vec3::splat(1.0)),
        MeshRef::Builtin(BuiltinMesh::Plane) => (Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 0.0, 1.0)),
        MeshRef::Builtin(BuiltinMesh::Torus) => (Vec3::new(-1.35, -0.35, -1.35), Vec3::new(1.35, 0.35, 1.35)),
        MeshRef::Gltf(path) => {
            let points: Vec<Vec3> = match crate::gltf_import::load_model(path) {
                Ok(model) => model
                    .instances
                    .iter()
                    .flat_map(|i| {
                        let m = &model.meshes[i.mesh].mesh;
                        m.vertices.iter().map(move |v| i.model_from_mesh.transform_point3(Vec3::from(v.position)))
                    })
                    .collect(),
                Err(_) => Vec::new(),
            };
            if points.is_empty() {
                (Vec3::splat(-1.0), Vec3::splat(1.0))
            } else {
                points.iter().fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), p| {
                    (lo.min(*p), hi.max(*p))
                })
            }
        }
    }
}

/// World-space axis-aligned box around an object.
pub fn world_bounds(o: &Object) -> (Vec3, Vec3) {
    let (lo, hi) = local_bounds(&o.mesh);
    let mut out = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for i in 0..8 {
        let corner = Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        );
        let w = o.world_from_local.transform_point3(corner);
        out = (out.0.min(w), out.1.max(w));
    }
    out
}

/// A bounding sphere (centre, radius) of every object's world box; `None` without objects.
pub fn bounds(objects: &[Object]) -> Option<(Vec3, f32)> {
    let boxes: Vec<(Vec3, Vec3)> = objects.iter().map(world_bounds).collect();
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for (a, b) in &boxes {
        lo = lo.min(*a);
        hi = hi.max(*b);
    }
    (!boxes.is_empty()).then(|| ((lo + hi) * 0.5, (hi - lo).length() * 0.5))
}

/// The margin around a framed sphere: it fills 1/1.05 of the narrower field of view.
pub const FRAME_MARGIN: f32 = 1.05;

/// `camera` moved to look at the sphere (`centre`, `radius`) from `toward_eye`, far enough that
/// the sphere fits the narrower of the vertical and horizontal fields of view of an `aspect`
/// image, with near and far planes just around it (so depth precision follows the size). The
/// field of view is kept.
pub fn frame_along(camera: &CameraDesc, centre: Vec3, radius: f32, toward_eye: Vec3, aspect: f32) -> CameraDesc {
    let radius = if radius.is_finite() && radius > 0.0 { radius } else { 1.0 };
    let half_y = (camera.fov_y_deg.to_radians() * 0.5).clamp(1e-3, 1.55);
    let half_x = (half_y.tan() * aspect.max(1e-3)).atan();
    let distance = radius / half_y.min(half_x).sin() * FRAME_MARGIN;
    let dir = toward_eye.try_normalize().unwrap_or(Vec3::Z);
    let position = centre + dir * distance;
    // Up is +Y unless the camera looks along it; then −Z (a top view has the model's front below).
    let up = if dir.cross(Vec3::Y).length_squared() < 1e-6 { Vec3::NEG_Z } else { Vec3::Y };
    CameraDesc {
        position: position.into(),
        target: centre.into(),
        up: up.into(),
        fov_y_deg: camera.fov_y_deg,
        // The sphere lies within [distance − radius, distance + radius] of the eye.
        near: ((distance - radius) * 0.5).max(distance * 1e-4),
        far: (distance + radius) * 2.0,
        frame: false,
        view: camera.view,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_framed_sphere_fits_the_narrower_field_of_view_at_any_scale() {
        for (radius, aspect) in [(1e-3f32, 16.0 / 9.0), (1.0, 1.0), (500.0, 0.5), (2e4, 2.0)] {
            let cam = CameraDesc { fov_y_deg: 40.0, ..Default::default() };
            let centre = Vec3::new(3.0, -2.0, 1.0) * radius;
            for view in CameraView::ALL {
                let f = frame_along(&cam, centre, radius, view.direction(), aspect);
                let eye = Vec3::from(f.position);
                let distance = (eye - centre).length();
                // The sphere's angular radius is within both half-angles of the view.
                let angular = (radius / distance).asin();
                let half_y = 20f32.to_radians();
                let half_x = (half_y.tan() * aspect).atan();
                assert!(angular <= half_y.min(half_x) * 1.0001, "{view:?} r={radius}: {angular} rad");
                assert!(angular >= half_y.min(half_x) / FRAME_MARGIN * 0.99, "{view:?}: framed loosely");
                assert!(f.near > 0.0 && f.near < distance - radius && f.far > distance + radius, "{f:?}");
                assert!(Vec3::from(f.up).cross(eye - centre).length() > 1e-3 * distance, "{view:?}: up is parallel");
            }
        }
    }

    #[test]
    fn each_view_looks_from_its_documented_side() {
        assert_eq!(CameraView::Front.direction(), Vec3::Z);
        assert_eq!(CameraView::Left.direction(), Vec3::NEG_X);
        assert_eq!(CameraView::Top.direction(), Vec3::Y);
        let d = CameraView::ThreeQuarter.direction();
        assert!(d.x > 0.0 && d.y > 0.0 && d.z > d.x && (d.length() - 1.0).abs() < 1e-6, "{d:?}");
    }
}
