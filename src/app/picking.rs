//! Clicking in the viewport selects the object under the cursor: a CPU ray against each object's
//! bounds (exact for the built-in sphere, the mesh's box for everything else).

use glam::{Mat4, Vec2, Vec3, Vec4Swizzles};

pub use crate::scene::framing::{local_bounds, world_bounds};
use crate::scene::{BuiltinMesh, CameraDesc, MeshRef, Scene};

/// The world-space ray through `uv` (0..1 across the image, y down) of a `aspect` image.
pub fn camera_ray(camera: &CameraDesc, aspect: f32, uv: Vec2) -> (Vec3, Vec3) {
    let world_from_clip = (camera.clip_from_view(aspect) * camera.view_from_world()).inverse();
    let ndc = Vec2::new(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0);
    let unproject = |z: f32| {
        let p = world_from_clip * glam::Vec4::new(ndc.x, ndc.y, z, 1.0);
        p.xyz() / p.w
    };
    let (near, far) = (unproject(0.0), unproject(1.0));
    (near, (far - near).normalize())
}

/// Distance along the ray to a box, if it is hit in front of the origin.
fn ray_box(origin: Vec3, dir: Vec3, lo: Vec3, hi: Vec3) -> Option<f32> {
    // A flat box (the plane) still has to be hittable: give it a sliver of thickness.
    let pad = Vec3::select((hi - lo).cmplt(Vec3::splat(1e-4)), Vec3::splat(1e-4), Vec3::ZERO);
    let (lo, hi) = (lo - pad, hi + pad);
    let inv = dir.recip();
    let t0 = (lo - origin) * inv;
    let t1 = (hi - origin) * inv;
    let near = t0.min(t1).max_element();
    let far = t0.max(t1).min_element();
    (far >= near.max(0.0)).then_some(near.max(0.0))
}

fn ray_unit_sphere(origin: Vec3, dir: Vec3) -> Option<f32> {
    let b = origin.dot(dir);
    let c = origin.length_squared() - 1.0;
    let a = dir.length_squared();
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let t = (-b - disc.sqrt()) / a;
    let t = if t >= 0.0 { t } else { (-b + disc.sqrt()) / a };
    (t >= 0.0).then_some(t)
}

/// The nearest object hit by the ray, with the world-space distance to it.
pub fn pick(scene: &Scene, origin: Vec3, dir: Vec3) -> Option<(usize, f32)> {
    let mut best: Option<(usize, f32)> = None;
    for (i, o) in scene.objects.iter().enumerate() {
        let local_from_world: Mat4 = o.world_from_local.inverse();
        let lo_origin = local_from_world.transform_point3(origin);
        let lo_dir = local_from_world.transform_vector3(dir);
        let t = match &o.mesh {
            MeshRef::Builtin(BuiltinMesh::Sphere) => ray_unit_sphere(lo_origin, lo_dir),
            mesh => {
                let (lo, hi) = local_bounds(mesh);
                ray_box(lo_origin, lo_dir, lo, hi)
            }
        };
        // t is in the local ray's parameter, which is the world ray's too (same affine map).
        if let Some(t) = t
            && best.is_none_or(|(_, bt)| t < bt)
        {
            best = Some((i, t));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_spheres() -> Scene {
        let text = "[camera]\nposition = [0.0, 0.0, 10.0]\n\
                    [[objects]]\nname = \"left\"\nmesh = \"sphere\"\ntranslation = [-2.0, 0.0, 0.0]\n\
                    [[objects]]\nname = \"right\"\nmesh = \"cube\"\ntranslation = [2.0, 0.0, 0.0]\nscale = 0.5\n";
        Scene::from_text(crate::assets::AssetPath::File("t.toml".into()), text, &[]).unwrap()
    }

    #[test]
    fn a_ray_through_an_object_picks_it_and_a_ray_past_both_picks_none() {
        let scene = two_spheres();
        let cam = &scene.desc.camera;
        let hit = |x: f32, y: f32| {
            let (o, d) = camera_ray(cam, 1.0, Vec2::new(x, y));
            pick(&scene, o, d).map(|(i, _)| scene.objects[i].name.clone())
        };
        // At 10 m with a 30° field of view the image spans ±2.68 m: x = ±2 is at uv 0.5 ± 0.373.
        assert_eq!(hit(0.5 - 0.373, 0.5).as_deref(), Some("left"));
        assert_eq!(hit(0.5 + 0.373, 0.5).as_deref(), Some("right"));
        assert_eq!(hit(0.5, 0.5), None, "between the two");
        assert_eq!(hit(0.5 + 0.373, 0.1), None, "above the small cube");
    }

    #[test]
    fn the_nearer_of_two_overlapping_objects_wins() {
        let text = "[[objects]]\nname = \"far\"\nmesh = \"sphere\"\n\
                    [[objects]]\nname = \"near\"\nmesh = \"sphere\"\ntranslation = [0.0, 0.0, 2.0]\nscale = 0.3\n";
        let scene = Scene::from_text(crate::assets::AssetPath::File("t.toml".into()), text, &[]).unwrap();
        let (o, d) = camera_ray(&scene.desc.camera, 1.0, Vec2::splat(0.5));
        let (i, t) = pick(&scene, o, d).unwrap();
        assert_eq!(scene.objects[i].name, "near");
        // The ray starts on the near plane (z = 4 − 0.05) and meets the small sphere at z = 2.3.
        assert!((t - 1.65).abs() < 1e-3, "distance {t}");
    }
}
