//! Clicking in the viewport selects the object under the cursor: a CPU ray against each object's
//! bounds (exact for the built-in sphere, the mesh's box for the other built-ins) and, for a
//! loaded glTF model, against the triangles of each primitive, so a click selects a part and
//! with it the part's glTF material.

use glam::{Mat4, Vec2, Vec3, Vec4Swizzles};

use crate::assets::AssetPath;
use crate::gltf_import::Model;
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

/// Ray parameter of the nearest hit of the ray with a triangle (either side), Möller–Trumbore.
fn ray_triangle(origin: Vec3, dir: Vec3, [a, b, c]: [Vec3; 3]) -> Option<f32> {
    let (e1, e2) = (b - a, c - a);
    let p = dir.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let inv = 1.0 / det;
    let s = origin - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = dir.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t >= 0.0).then_some(t)
}

/// What a click hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pick {
    /// Index into `scene.objects`.
    pub object: usize,
    /// For a part of a glTF model: the primitive's glTF material (`None`: glTF's default
    /// material, or not a model part).
    pub material: Option<usize>,
    /// Distance along the ray (in the ray's parameter).
    pub t: f32,
}

/// The nearest object hit by the ray, by bounds only (models unloaded).
pub fn pick(scene: &Scene, origin: Vec3, dir: Vec3) -> Option<(usize, f32)> {
    pick_part(scene, |_| None, origin, dir).map(|p| (p.object, p.t))
}

/// The nearest object hit by the ray; for a glTF object whose model `models` has loaded, the
/// nearest triangle of its primitives, which names the part's material.
pub fn pick_part<'m>(
    scene: &Scene,
    models: impl Fn(&AssetPath) -> Option<&'m Model>,
    origin: Vec3,
    dir: Vec3,
) -> Option<Pick> {
    let mut best: Option<Pick> = None;
    let mut offer = |hit: Pick| {
        if best.is_none_or(|b| hit.t < b.t) {
            best = Some(hit);
        }
    };
    for (i, o) in scene.objects.iter().enumerate() {
        let local_from_world: Mat4 = o.world_from_local.inverse();
        let lo_origin = local_from_world.transform_point3(origin);
        let lo_dir = local_from_world.transform_vector3(dir);
        // t is in the local ray's parameter, which is the world ray's too (same affine map).
        match &o.mesh {
            MeshRef::Builtin(BuiltinMesh::Sphere) => {
                if let Some(t) = ray_unit_sphere(lo_origin, lo_dir) {
                    offer(Pick { object: i, material: None, t });
                }
            }
            MeshRef::Gltf(path) if let Some(model) = models(path) => {
                for inst in &model.instances {
                    let mesh_from_local = inst.model_from_mesh.inverse();
                    let (m_origin, m_dir) =
                        (mesh_from_local.transform_point3(lo_origin), mesh_from_local.transform_vector3(lo_dir));
                    let part = &model.meshes[inst.mesh];
                    let position = |i: u32| Vec3::from(part.mesh.vertices[i as usize].position);
                    let (lo, hi) = part.mesh.vertices.iter().fold((Vec3::MAX, Vec3::MIN), |(lo, hi), v| {
                        (lo.min(v.position.into()), hi.max(v.position.into()))
                    });
                    if ray_box(m_origin, m_dir, lo, hi).is_none() {
                        continue;
                    }
                    let nearest = part
                        .mesh
                        .indices
                        .chunks_exact(3)
                        .filter_map(|t| ray_triangle(m_origin, m_dir, [position(t[0]), position(t[1]), position(t[2])]))
                        .min_by(f32::total_cmp);
                    if let Some(t) = nearest {
                        offer(Pick { object: i, material: part.material, t });
                    }
                }
            }
            mesh => {
                let (lo, hi) = local_bounds(mesh);
                if let Some(t) = ray_box(lo_origin, lo_dir, lo, hi) {
                    offer(Pick { object: i, material: None, t });
                }
            }
        }
    }
    best
}

/// The screen triangles of the primitives of object `object` that use glTF material
/// `material`: what the viewport tints to show a selected material. `uv` maps a world point to
/// 0..1 image coordinates (y down), or `None` behind the camera. At most `limit` triangles.
pub fn material_triangles(
    scene: &Scene,
    model: &Model,
    object: usize,
    material: usize,
    limit: usize,
    uv: impl Fn(Vec3) -> Option<Vec2>,
) -> Vec<[Vec2; 3]> {
    let mut out = Vec::new();
    let Some(o) = scene.objects.get(object) else { return out };
    for inst in model.instances.iter().filter(|i| model.meshes[i.mesh].material == Some(material)) {
        let world_from_mesh = o.world_from_local * inst.model_from_mesh;
        let part = &model.meshes[inst.mesh].mesh;
        for t in part.indices.chunks_exact(3) {
            if out.len() >= limit {
                return out;
            }
            let p = |i: u32| uv(world_from_mesh.transform_point3(part.vertices[i as usize].position.into()));
            if let (Some(a), Some(b), Some(c)) = (p(t[0]), p(t[1]), p(t[2])) {
                out.push([a, b, c]);
            }
        }
    }
    out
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
    fn a_ray_meets_a_triangle_from_either_side_and_misses_past_its_edges() {
        let tri = [Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];
        let t = ray_triangle(Vec3::new(0.0, 0.0, 5.0), Vec3::NEG_Z, tri).unwrap();
        assert!((t - 5.0).abs() < 1e-6, "{t}");
        assert!(ray_triangle(Vec3::new(0.0, 0.0, -2.0), Vec3::Z, tri).is_some(), "its back face is hit too");
        assert_eq!(ray_triangle(Vec3::new(0.9, 0.9, 5.0), Vec3::NEG_Z, tri), None, "outside the edge");
        assert_eq!(ray_triangle(Vec3::new(0.0, 0.0, 5.0), Vec3::Z, tri), None, "behind the origin");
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
