//! A CPU ray tracer in f64 for analytic scenes, and the image comparisons of accuracy.md §7.
//!
//! [`render`] produces the same image as the GPU's `scene.exr` (linear radiance in scene units,
//! no exposure, row 0 at the top), computed without tessellation, rasterisation or f16 storage:
//!
//! * **Geometry**: the built-in `sphere` (radius 1), `plane` (2×2 in local XZ at y = 0, facing
//!   +Y) and `cube` (edge 2), each intersected exactly in its local space under the object's full
//!   `world_from_local`, with normals transformed by the inverse transpose; and, like
//!   `Renderer::draw_items`, a sphere of radius `emitter_radius` for every light with
//!   `emitter = true` (albedo 0, roughness 1, metallic 0, emitted radiance color·intensity/(πr²)).
//!   Every surface is double-sided: the normal is turned to face the viewer, as the lighting pass
//!   does for back faces. Torus and glTF meshes, and materials with maps, are refused
//!   ([`ReferenceError`]).
//! * **Camera**: exactly the GPU's. Rays come from inverting the same `clip_from_world` the
//!   renderer uploads (`clip_from_view(width/height) · view_from_world()`, f32 as on the GPU, then
//!   inverted in f64), so no convention is restated here: pixel (x, y) has its centre at
//!   (x + 0.5, y + 0.5), NDC y points up while row 0 is the top, and a ray runs from the near plane
//!   to the far plane, so clipping matches too.
//! * **Shading**: emissive + [`brdf::ambient_radiance`] + Σ [`brdf::light_radiance`] of each light's [`lights::incident`], the
//!   f64 mirror of the lighting pass, with v towards the camera position and no shadows (the GPU
//!   pass has none); with `render.multiscatter`, the specular lobes scaled by 1 + F0·(1/E − 1)
//!   with E in f64; with `environment.map`, the map's exact integral (or the f64 split sum,
//!   [`render_split_sum`]; see [`crate::reference::environment`]). The background (a colour, or
//!   the map) is returned where nothing is hit; a blurred background is refused. Unlike the GPU
//!   target, nothing is clamped at the f16 maximum.
//! * **Pixels**: `supersamples`² stratified samples per pixel at (x + (i+0.5)/s, y + (j+0.5)/s),
//!   box-filtered; with `supersamples = 1` the single sample sits at the pixel centre, where the
//!   rasteriser samples without MSAA. Alpha is the fraction of samples that hit geometry.

use glam::{DMat3, DMat4, DQuat, DVec3, DVec4};

use crate::image_f32::ImageF32;
use crate::material::MapSlot;
use crate::reference::brdf::{self, Surface};
use crate::reference::environment::{
    DEFAULT_SAMPLES, EnvironmentLight, SingleScatterAlbedo, SplitSumLookup, SplitSumTables, reflected_radiance,
    split_sum_radiance,
};
use crate::reference::lights::{self, Light};
use crate::scene::{BuiltinMesh, MeshRef, Scene};
use crate::settings::BrdfModel;

#[derive(Debug, thiserror::Error)]
pub enum ReferenceError {
    #[error(
        "object `{object}`: the reference ray tracer supports the built-in sphere, plane and cube meshes, not {mesh}"
    )]
    UnsupportedMesh { object: String, mesh: String },
    #[error(
        "object `{object}`: material `{material}` samples maps ({maps}); the reference supports constant materials only"
    )]
    MaterialMaps { object: String, material: String, maps: String },
    #[error("object `{object}`: world_from_local is singular or not finite")]
    SingularTransform { object: String },
    #[error("the camera's clip_from_world is singular or not finite")]
    SingularCamera,
    #[error("image size {width}×{height} with {supersamples} supersamples per axis: all must be non-zero")]
    EmptyImage { width: u32, height: u32, supersamples: u32 },
    #[error(transparent)]
    Environment(#[from] crate::environment::EnvironmentError),
    #[error("environment.background = \"blurred\": the f64 reference shows the map itself or a colour only")]
    BlurredBackground,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Shape {
    Sphere,
    Plane,
    Cube,
}

/// One analytic surface: an object of the scene or the emitter sphere of a light.
#[derive(Debug, Clone)]
struct Primitive {
    shape: Shape,
    local_from_world: DMat4,
    normal_from_local: DMat3,
    surface: Surface,
    emissive: DVec3,
    /// With multiple-scattering compensation: E(μ) of this surface's roughness.
    single_scatter: Option<SingleScatterAlbedo>,
    /// Blocks shadow rays: everything but a light's own emitter (and the sun's disc).
    casts_shadows: bool,
}

/// What a ray hit: the primitive (scene objects first, in order, then the emitter spheres of the
/// lights with `emitter = true`, in order) and the face (a cube's face 0–5; 0 otherwise).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SurfaceId {
    pub primitive: usize,
    pub face: u8,
}

#[derive(Debug, Clone, Copy)]
struct Hit {
    t: f64,
    id: SurfaceId,
    normal_local: DVec3,
}

/// How far a shadow ray toward the sun reaches, metres: past any caster of a Kiln scene (the sun
/// disc itself casts nothing).
const SUN_RAY_LENGTH: f64 = 1e4;

/// Shadow rays per shading point toward a soft-shadowing light.
pub const DEFAULT_SHADOW_SAMPLES: u32 = 256;

/// A hash of `seed` in [0, 1).
fn hash01(seed: u32) -> f64 {
    let mut x = seed.wrapping_mul(0x9e37_79b9) ^ 0x85eb_ca6b;
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    x as f64 / 4_294_967_296.0
}

/// One traced ray.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Radiance towards the camera, scene units.
    pub radiance: DVec3,
    /// The surface hit, if any.
    pub hit: Option<SurfaceId>,
}

/// A scene prepared for tracing at one image size.
#[derive(Debug, Clone)]
pub struct ReferenceScene {
    primitives: Vec<Primitive>,
    lights: Vec<Light>,
    world_from_clip: DMat4,
    camera_position: DVec3,
    ambient: DVec3,
    /// A constant background; `None` shows the environment map.
    background: Option<DVec3>,
    environment: Option<EnvironmentLight>,
    /// Samples per technique of the environment integral.
    environment_samples: u32,
    /// With `Some`, the environment is lit by the f64 split sum (tables per primitive), not
    /// integrated exactly.
    split_sum: Option<Vec<SplitSumTables>>,
    /// Where the split sum reads the prefiltered radiance (`render.split_sum_dominant_direction`).
    split_sum_lookup: SplitSumLookup,
    model: BrdfModel,
    width: f64,
    height: f64,
    /// Soft shadows (`render.shadows.filter = "pcss"`): each shadowing light's visibility is the
    /// fraction of its emitter sphere, or of the sun's disc, that the point sees, by Monte Carlo
    /// over `shadow_samples` directions. Otherwise one ray to the light's centre: a hard shadow,
    /// as the hard and PCF filters treat the light as a point.
    soft_shadows: bool,
    shadow_samples: u32,
}

fn dvec3(a: [f32; 3]) -> DVec3 {
    DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64)
}

fn normal_matrix(world_from_local: &DMat4) -> Option<DMat3> {
    let m = DMat3::from_mat4(*world_from_local);
    let det = m.determinant();
    (det.is_finite() && det.abs() > 1e-300).then(|| m.inverse().transpose())
}

impl ReferenceScene {
    /// Checks that every object is analytic and prepares the camera for a `width`×`height` image.
    pub fn new(scene: &Scene, width: u32, height: u32) -> Result<Self, ReferenceError> {
        if width == 0 || height == 0 {
            return Err(ReferenceError::EmptyImage { width, height, supersamples: 1 });
        }
        let d = &scene.desc;
        let environment = match &scene.environment_map {
            Some(path) => {
                let map = crate::environment::EnvironmentMap::load(path)?;
                Some(EnvironmentLight::new(&map, d.environment.intensity() as f64, d.environment.rotation_deg as f64))
            }
            None => None,
        };
        // As the lighting pass: compensation for every model but the seed's.
        let compensate = d.render.multiscatter && scene.brdf() != BrdfModel::Seed;
        let mut primitives = Vec::new();
        for o in &scene.objects {
            let shape = match &o.mesh {
                MeshRef::Builtin(BuiltinMesh::Sphere) => Shape::Sphere,
                MeshRef::Builtin(BuiltinMesh::Plane) => Shape::Plane,
                MeshRef::Builtin(BuiltinMesh::Cube) => Shape::Cube,
                MeshRef::Builtin(BuiltinMesh::Torus) => {
                    return Err(ReferenceError::UnsupportedMesh { object: o.name.clone(), mesh: "the torus".into() });
                }
                MeshRef::Gltf(p) => {
                    return Err(ReferenceError::UnsupportedMesh {
                        object: o.name.clone(),
                        mesh: format!("the glTF mesh {}", p.display_path().display()),
                    });
                }
            };
            let m = &o.material;
            if !m.maps.is_empty() {
                let maps: Vec<&str> = m.maps.iter().map(|(s, _)| MapSlot::key(*s)).collect();
                return Err(ReferenceError::MaterialMaps {
                    object: o.name.clone(),
                    material: m.name.clone(),
                    maps: maps.join(", "),
                });
            }
            let world_from_local = o.world_from_local.as_dmat4();
            let singular = || ReferenceError::SingularTransform { object: o.name.clone() };
            let normal_from_local = normal_matrix(&world_from_local).ok_or_else(singular)?;
            let local_from_world = world_from_local.inverse();
            if !local_from_world.is_finite() {
                return Err(singular());
            }
            let surface = Surface::new(dvec3(m.albedo), m.roughness as f64, m.metallic as f64);
            let single_scatter = compensate.then(|| {
                let r = brdf::sanitize_surface(surface).perceptual_roughness;
                SingleScatterAlbedo::new(scene.brdf(), r)
            });
            primitives.push(Primitive {
                shape,
                local_from_world,
                normal_from_local,
                surface,
                emissive: dvec3(m.emissive),
                single_scatter,
                casts_shadows: true,
            });
        }
        // A directional light's emitter is its sun disc, the sphere the GPU draws.
        for l in d.lights.iter().filter(|l| l.emitter()) {
            let eye = glam::Vec3::from(d.camera.position);
            let (centre, r, radiance) = match l.sun_disc(eye, d.camera.far) {
                Some((centre, r, radiance)) => (centre.as_dvec3(), r as f64, radiance.as_dvec3()),
                None => {
                    let r = l.emitter_radius() as f64;
                    (l.position().as_dvec3(), r, l.scaled_color().as_dvec3() / (std::f64::consts::PI * r * r))
                }
            };
            let world_from_local = DMat4::from_scale_rotation_translation(DVec3::splat(r), DQuat::IDENTITY, centre);
            let normal_from_local = normal_matrix(&world_from_local)
                .ok_or(ReferenceError::SingularTransform { object: "light emitter".into() })?;
            primitives.push(Primitive {
                shape: Shape::Sphere,
                local_from_world: world_from_local.inverse(),
                normal_from_local,
                surface: Surface::new(DVec3::ZERO, 1.0, 0.0),
                emissive: radiance,
                // Black: its specular lobe has F0 = 0.04 and nothing to compensate worth the table.
                single_scatter: None,
                casts_shadows: false,
            });
        }
        let lights = d.lights.iter().map(Light::from_desc).collect();
        // The very matrix the renderer uploads (f32), inverted in f64.
        let clip_from_world = d.camera.clip_from_view(width as f32 / height as f32) * d.camera.view_from_world();
        let world_from_clip = clip_from_world.as_dmat4().inverse();
        if !world_from_clip.is_finite() {
            return Err(ReferenceError::SingularCamera);
        }
        Ok(ReferenceScene {
            primitives,
            lights,
            world_from_clip,
            camera_position: dvec3(d.camera.position),
            ambient: dvec3(d.environment.ambient),
            background: match d.environment.background() {
                crate::scene::Background::Color(c) => Some(dvec3(c)),
                crate::scene::Background::Map => None,
                crate::scene::Background::Blurred => return Err(ReferenceError::BlurredBackground),
            },
            environment,
            environment_samples: DEFAULT_SAMPLES,
            split_sum: None,
            split_sum_lookup: SplitSumLookup::of(d.render.split_sum_dominant_direction),
            soft_shadows: d.render.shadows.filter == crate::settings::ShadowFilter::Pcss,
            shadow_samples: DEFAULT_SHADOW_SAMPLES,
            model: scene.brdf(),
            width: width as f64,
            height: height as f64,
        })
    }

    /// The camera ray through pixel coordinates (`px`, `py`) (pixel x spans [x, x+1)): origin on
    /// the near plane, and the offset to the far plane, so the visible segment is t ∈ [0, 1].
    pub fn ray(&self, px: f64, py: f64) -> (DVec3, DVec3) {
        let ndc_x = 2.0 * px / self.width - 1.0;
        let ndc_y = 1.0 - 2.0 * py / self.height;
        let unproject = |z: f64| {
            let p = self.world_from_clip * DVec4::new(ndc_x, ndc_y, z, 1.0);
            p.truncate() / p.w
        };
        let near = unproject(0.0);
        let far = unproject(1.0);
        (near, far - near)
    }

    fn intersect(&self, origin: DVec3, dir: DVec3) -> Option<(Hit, DVec3)> {
        let mut best: Option<Hit> = None;
        for (i, p) in self.primitives.iter().enumerate() {
            let o = p.local_from_world.transform_point3(origin);
            let d = p.local_from_world.transform_vector3(dir);
            let t_max = best.map_or(1.0, |b| b.t);
            if let Some((t, face, n)) = intersect_local(p.shape, o, d, 0.0, t_max) {
                best = Some(Hit { t, id: SurfaceId { primitive: i, face }, normal_local: n });
            }
        }
        best.map(|h| {
            let p = &self.primitives[h.id.primitive];
            let mut n = (p.normal_from_local * h.normal_local).normalize();
            // Double-sided, as the lighting pass: shade the side that faces the viewer.
            if n.dot(dir) > 0.0 {
                n = -n;
            }
            (h, n)
        })
    }

    /// Whether a caster lies on the segment `origin + t·dir`, 0 < t < `t_max` (a shadow ray).
    fn occluded(&self, origin: DVec3, dir: DVec3, t_max: f64) -> bool {
        self.primitives.iter().filter(|p| p.casts_shadows).any(|p| {
            let o = p.local_from_world.transform_point3(origin);
            let d = p.local_from_world.transform_vector3(dir);
            intersect_local(p.shape, o, d, 0.0, t_max).is_some()
        })
    }

    /// Shadow rays per shading point and soft-shadowing light (split into two halves for the
    /// error estimate).
    pub fn with_shadow_samples(mut self, samples: u32) -> Self {
        self.shadow_samples = samples.max(2);
        self
    }

    /// How much of light `index` reaches `position` (unit normal `n`) past the casters, and the
    /// estimate's standard error (0 for a hard shadow): see [`Self::visibility`].
    pub fn light_visibility(&self, index: usize, position: DVec3, n: DVec3, seed: u32) -> (f64, f64) {
        let light = &self.lights[index];
        self.visibility(light, position, n, &lights::incident(light, position), seed)
    }

    /// How much of `light` reaches `position` (geometric normal `n`) past the casters, with the
    /// standard error of the estimate. 1 for a light without shadows. A hard shadow is one ray to
    /// the light's centre (or along the sun's direction): 1 or 0. A soft one (see
    /// `soft_shadows`) is the fraction of `shadow_samples` directions, uniform in the cone the
    /// emitter sphere or the sun's disc subtends, that reach it, each half of the samples an
    /// independent estimate whose difference gives the error. Directions below the surface's
    /// horizon count as blocked: the surface hides that part of the light.
    fn visibility(
        &self,
        light: &Light,
        position: DVec3,
        n: DVec3,
        incident: &lights::Incident,
        seed: u32,
    ) -> (f64, f64) {
        if !light.shadows || incident.l == DVec3::ZERO || n.dot(incident.l) <= 0.0 {
            return (1.0, 0.0);
        }
        // Off the surface by a hair, toward the light's side.
        let origin = position + n * (1e-9 * (1.0 + position.length()));
        let sun = light.kind == crate::scene::LightKind::Directional;
        let (axis, distance) = if sun {
            (incident.l, SUN_RAY_LENGTH)
        } else {
            let to_light = light.position - origin;
            (to_light.normalize(), to_light.length())
        };
        // A segment stops short of the light's centre (its own emitter casts nothing anyway).
        let blocked = |dir: DVec3| self.occluded(origin, dir * distance, 1.0 - 1e-9);
        let sin_max = if sun { light.size.sin() } else { (light.size / distance).min(1.0) };
        if !self.soft_shadows || !(sin_max > 0.0) {
            return (if blocked(axis) { 0.0 } else { 1.0 }, 0.0);
        }
        let cos_max = (1.0 - sin_max * sin_max).max(0.0).sqrt();
        let (t, b) = axis.any_orthonormal_pair();
        let n_samples = self.shadow_samples.max(2) as usize;
        let mut lit = [0usize; 2];
        // R2 (Roberts 2018), turned per point by `seed`: stratified in both dimensions.
        let (g1, g2) = (0.754_877_666_246_692_7, 0.569_840_290_998_053_3);
        let (r1, r2) = (hash01(seed), hash01(seed ^ 0x68e3_1da4));
        for k in 0..n_samples {
            let u = (r1 + g1 * k as f64).fract();
            let v = (r2 + g2 * k as f64).fract();
            let cos_t = 1.0 - u * (1.0 - cos_max);
            let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
            let phi = 2.0 * std::f64::consts::PI * v;
            let dir = t * (sin_t * phi.cos()) + b * (sin_t * phi.sin()) + axis * cos_t;
            if dir.dot(n) > 0.0 && !blocked(dir) {
                lit[k % 2] += 1;
            }
        }
        let halves = [lit[0] as f64 / n_samples.div_ceil(2) as f64, lit[1] as f64 / (n_samples / 2) as f64];
        ((halves[0] + halves[1]) * 0.5, (halves[0] - halves[1]).abs() * 0.5)
    }

    /// Traces the ray through pixel coordinates (`px`, `py`).
    pub fn trace(&self, px: f64, py: f64) -> Sample {
        self.trace_estimate(px, py).0
    }

    /// [`Self::trace`] with the standard error of the environment integral (0 without a map).
    pub fn trace_estimate(&self, px: f64, py: f64) -> (Sample, DVec3) {
        let (origin, dir) = self.ray(px, py);
        let Some((hit, n)) = self.intersect(origin, dir) else {
            let radiance = match (self.background, &self.environment) {
                (Some(c), _) => c,
                (None, Some(env)) => env.radiance(dir.normalize()),
                (None, None) => DVec3::ZERO,
            };
            return (Sample { radiance, hit: None }, DVec3::ZERO);
        };
        let prim = &self.primitives[hit.id.primitive];
        let position = origin + hit.t * dir;
        let to_camera = self.camera_position - position;
        let v = if to_camera.length_squared() > 1e-20 { to_camera.normalize() } else { DVec3::Z };
        let mut radiance = prim.emissive + brdf::ambient_radiance(n, v, prim.surface, self.ambient);
        let s = brdf::sanitize_surface(prim.surface);
        let compensation = match &prim.single_scatter {
            Some(e) => {
                let f0 = DVec3::splat(0.04).lerp(s.albedo, s.metallic);
                e.compensation(f0, n.dot(v).abs().clamp(brdf::MIN_N_DOT_V, 1.0))
            }
            None => DVec3::ONE,
        };
        let seed = ((py * 4096.0) as u32).wrapping_mul(0x9e37_79b1) ^ ((px * 4096.0) as u32).wrapping_mul(0x85eb_ca77);
        let mut shadow_error = DVec3::ZERO;
        for (i, l) in self.lights.iter().enumerate() {
            let incident = lights::incident(l, position);
            let (visibility, error) =
                self.visibility(l, position, n, &incident, seed ^ (i as u32).wrapping_mul(0x27d4_eb2d));
            let lobes = brdf::light_lobes(self.model, n, v, prim.surface, &incident);
            let lit = lobes.specular * compensation + lobes.diffuse;
            radiance += lit * visibility;
            shadow_error += (lit * error) * (lit * error);
        }
        let mut error = DVec3::ZERO;
        if let Some(env) = &self.environment {
            let seed =
                ((py * 4096.0) as u32).wrapping_mul(0x9e37_79b1) ^ ((px * 4096.0) as u32).wrapping_mul(0x85eb_ca77);
            let samples = self.environment_samples;
            let e = match &self.split_sum {
                None => reflected_radiance(env, self.model, n, v, prim.surface, compensation, samples, seed),
                Some(tables) => {
                    let tables = &tables[hit.id.primitive];
                    let lookup = self.split_sum_lookup;
                    split_sum_radiance(env, n, v, prim.surface, tables, compensation, lookup, samples, seed)
                }
            };
            radiance += e.value;
            error = e.error;
        }
        // Independent estimates: their errors add in quadrature.
        let error = (error * error + shadow_error).map(f64::sqrt);
        (Sample { radiance, hit: Some(hit.id) }, error)
    }

    /// Sets the samples per technique of the environment integral (default [`DEFAULT_SAMPLES`]).
    pub fn with_environment_samples(mut self, samples: u32) -> Self {
        self.environment_samples = samples.max(2);
        self
    }

    /// Lights the environment by the f64 split sum instead of the exact integral.
    pub fn with_split_sum(mut self) -> Self {
        let tables = self
            .primitives
            .iter()
            .map(|p| SplitSumTables::new(self.model, brdf::sanitize_surface(p.surface).perceptual_roughness))
            .collect();
        self.split_sum = Some(tables);
        self
    }
}

/// Ray (`o` + t·`d`) against a shape in its local space, for t ∈ [`t_min`, `t_max`]:
/// (t, face, local outward normal).
fn intersect_local(shape: Shape, o: DVec3, d: DVec3, t_min: f64, t_max: f64) -> Option<(f64, u8, DVec3)> {
    let inside = |t: f64| t >= t_min && t <= t_max;
    match shape {
        Shape::Sphere => {
            let a = d.dot(d);
            let b = o.dot(d);
            let c = o.dot(o) - 1.0;
            let disc = b * b - a * c;
            if disc.is_nan() || disc < 0.0 || a == 0.0 {
                return None;
            }
            // The stable pair of roots (no cancellation in either).
            let q = -(b + disc.sqrt().copysign(b));
            let (mut t0, mut t1) = (q / a, if q != 0.0 { c / q } else { q / a });
            if t0 > t1 {
                std::mem::swap(&mut t0, &mut t1);
            }
            let t = [t0, t1].into_iter().find(|&t| inside(t))?;
            Some((t, 0, o + t * d))
        }
        Shape::Plane => {
            if d.y == 0.0 {
                return None;
            }
            let t = -o.y / d.y;
            if !inside(t) {
                return None;
            }
            let p = o + t * d;
            (p.x.abs() <= 1.0 && p.z.abs() <= 1.0).then_some((t, 0, DVec3::Y))
        }
        Shape::Cube => {
            let (mut t_enter, mut t_exit) = (f64::NEG_INFINITY, f64::INFINITY);
            let (mut enter_axis, mut exit_axis) = (0usize, 0usize);
            for axis in 0..3 {
                let (oa, da) = (o[axis], d[axis]);
                if da == 0.0 {
                    if oa.abs() > 1.0 {
                        return None;
                    }
                    continue;
                }
                let (mut ta, mut tb) = ((-1.0 - oa) / da, (1.0 - oa) / da);
                if ta > tb {
                    std::mem::swap(&mut ta, &mut tb);
                }
                if ta > t_enter {
                    t_enter = ta;
                    enter_axis = axis;
                }
                if tb < t_exit {
                    t_exit = tb;
                    exit_axis = axis;
                }
            }
            if t_enter > t_exit {
                return None;
            }
            // Outward normal of the face crossed: against d on entry, along d on exit.
            let face = |axis: usize, sign: f64| {
                let mut n = DVec3::ZERO;
                n[axis] = sign;
                let id = 2 * axis as u8 + u8::from(sign < 0.0);
                (id, n)
            };
            if inside(t_enter) {
                let (id, n) = face(enter_axis, -d[enter_axis].signum());
                Some((t_enter, id, n))
            } else if inside(t_exit) {
                let (id, n) = face(exit_axis, d[exit_axis].signum());
                Some((t_exit, id, n))
            } else {
                None
            }
        }
    }
}

/// Renders `scene` at `width`×`height` with `supersamples`² samples per pixel (see the module
/// documentation): linear radiance in scene units, alpha the fraction of samples on geometry.
pub fn render(scene: &Scene, width: u32, height: u32, supersamples: u32) -> Result<ImageF32, ReferenceError> {
    Ok(render_with_error(scene, width, height, supersamples, DEFAULT_SAMPLES)?.0)
}

/// [`render`] with `environment_samples` samples per technique of the environment integral, and
/// per pixel the integral's standard error (RGB; 0 without a map), from its two halves.
pub fn render_with_error(
    scene: &Scene,
    width: u32,
    height: u32,
    supersamples: u32,
    environment_samples: u32,
) -> Result<(ImageF32, ImageF32), ReferenceError> {
    if supersamples == 0 {
        return Err(ReferenceError::EmptyImage { width, height, supersamples });
    }
    let rs = ReferenceScene::new(scene, width, height)?.with_environment_samples(environment_samples);
    Ok(render_rows(&rs, width, height, supersamples))
}

/// [`render_with_error`] with the environment lit by the f64 split sum
/// ([`crate::reference::environment::split_sum_radiance`]): the lighting pass's approximation
/// without its discretisation, one sample per pixel centre.
pub fn render_split_sum(
    scene: &Scene,
    width: u32,
    height: u32,
    environment_samples: u32,
) -> Result<(ImageF32, ImageF32), ReferenceError> {
    let rs = ReferenceScene::new(scene, width, height)?.with_environment_samples(environment_samples).with_split_sum();
    Ok(render_rows(&rs, width, height, 1))
}

/// A prepared scene traced at one sample per pixel centre: the image (its error estimate is
/// [`render_with_error`]'s).
pub fn render_scene(rs: &ReferenceScene, width: u32, height: u32) -> ImageF32 {
    render_rows(rs, width, height, 1).0
}

fn render_rows(rs: &ReferenceScene, width: u32, height: u32, supersamples: u32) -> (ImageF32, ImageF32) {
    let s = supersamples as usize;
    let inv = 1.0 / (s * s) as f64;
    let row = |y: u32| -> Vec<[f32; 8]> {
        (0..width)
            .map(|x| {
                let mut sum = DVec3::ZERO;
                let mut variance = DVec3::ZERO;
                let mut hits = 0usize;
                for j in 0..s {
                    for i in 0..s {
                        let px = x as f64 + (i as f64 + 0.5) / s as f64;
                        let py = y as f64 + (j as f64 + 0.5) / s as f64;
                        let (sample, error) = rs.trace_estimate(px, py);
                        sum += sample.radiance;
                        variance += error * error;
                        hits += usize::from(sample.hit.is_some());
                    }
                }
                let c = sum * inv;
                // Independent sub-samples: the mean's error is √(Σσ²)/n.
                let e = variance.map(f64::sqrt) * inv;
                [
                    c.x as f32,
                    c.y as f32,
                    c.z as f32,
                    (hits as f64 * inv) as f32,
                    e.x as f32,
                    e.y as f32,
                    e.z as f32,
                    0.0,
                ]
            })
            .collect()
    };
    // Rows are independent: interleave them over the cores (every pixel's value is the same
    // whatever the thread count).
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(height as usize).max(1);
    let mut rows: Vec<Vec<[f32; 8]>> = vec![Vec::new(); height as usize];
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let row = &row;
                scope.spawn(move || (t as u32..height).step_by(threads).map(|y| (y, row(y))).collect::<Vec<_>>())
            })
            .collect();
        for h in handles {
            for (y, r) in h.join().expect("a reference row panicked") {
                rows[y as usize] = r;
            }
        }
    });
    let all = rows.concat();
    let texels = all.iter().map(|t| [t[0], t[1], t[2], t[3]]).collect();
    let errors = all.iter().map(|t| [t[4], t[5], t[6], 1.0]).collect();
    (ImageF32 { width, height, texels }, ImageF32 { width, height, texels: errors })
}

/// What the four corners of a pixel see.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PixelCoverage {
    /// No corner hits geometry.
    Background,
    /// All four corners hit the same face of the same primitive.
    Interior(SurfaceId),
    /// A silhouette, an occlusion boundary or a crease crosses the pixel.
    Edge,
}

/// The [`PixelCoverage`] of every pixel, row 0 at the top.
pub fn coverage(scene: &Scene, width: u32, height: u32) -> Result<Vec<PixelCoverage>, ReferenceError> {
    let rs = ReferenceScene::new(scene, width, height)?;
    let (w, h) = (width as usize, height as usize);
    let mut corners = Vec::with_capacity((w + 1) * (h + 1));
    for y in 0..=h {
        for x in 0..=w {
            corners.push(rs.trace(x as f64, y as f64).hit);
        }
    }
    let mut out = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let c = [
                corners[y * (w + 1) + x],
                corners[y * (w + 1) + x + 1],
                corners[(y + 1) * (w + 1) + x],
                corners[(y + 1) * (w + 1) + x + 1],
            ];
            out.push(if c.iter().all(|k| k.is_none()) {
                PixelCoverage::Background
            } else if c.iter().all(|k| *k == c[0]) {
                PixelCoverage::Interior(c[0].expect("not background"))
            } else {
                PixelCoverage::Edge
            });
        }
    }
    Ok(out)
}

/// Per pixel, whether all four of its corners hit the same surface (accuracy.md §7): the pixels
/// that a comparison may use, because no silhouette, occlusion boundary or crease crosses them.
pub fn silhouette_mask(scene: &Scene, width: u32, height: u32) -> Result<Vec<bool>, ReferenceError> {
    Ok(coverage(scene, width, height)?.into_iter().map(|c| matches!(c, PixelCoverage::Interior(_))).collect())
}

/// Differences between two images over a mask, in the RGB channels (accuracy.md §7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    /// Pixels compared.
    pub pixels: usize,
    /// √(mean((a − b)²)) / mean(b).
    pub rel_rmse: f64,
    /// max |a − b|.
    pub max_abs: f64,
    /// Σa / Σb.
    pub energy_ratio: f64,
}

/// Compares `actual` with `reference` over the pixels where `mask` is true (RGB only). Panics when
/// the sizes differ. With an empty mask every figure is NaN and `pixels` is 0.
pub fn compare(actual: &ImageF32, reference: &ImageF32, mask: &[bool]) -> Comparison {
    assert_eq!((actual.width, actual.height), (reference.width, reference.height), "image sizes differ");
    assert_eq!(mask.len(), reference.texels.len(), "mask size differs from the images");
    let widen = |t: &[f32; 4]| [t[0] as f64, t[1] as f64, t[2] as f64];
    let pairs = actual.texels.iter().zip(&reference.texels).zip(mask).filter(|(_, m)| **m);
    compare_pairs(pairs.map(|((a, b), _)| (widen(a), widen(b))))
}

/// [`compare`] of two f64 RGB images of the same length, over every pixel: the one metric of
/// the post passes' rows in `kiln bench`.
pub fn compare_rgb(actual: &[[f64; 3]], reference: &[[f64; 3]]) -> Comparison {
    assert_eq!(actual.len(), reference.len(), "image sizes differ");
    compare_pairs(actual.iter().copied().zip(reference.iter().copied()))
}

fn compare_pairs(pairs: impl Iterator<Item = ([f64; 3], [f64; 3])>) -> Comparison {
    let (mut sq, mut sum_a, mut sum_b, mut max_abs, mut pixels) = (0.0, 0.0, 0.0, 0.0f64, 0usize);
    for (a, b) in pairs {
        pixels += 1;
        for c in 0..3 {
            let d = a[c] - b[c];
            sq += d * d;
            sum_a += a[c];
            sum_b += b[c];
            max_abs = max_abs.max(d.abs());
        }
    }
    if pixels == 0 {
        return Comparison { pixels, rel_rmse: f64::NAN, max_abs: f64::NAN, energy_ratio: f64::NAN };
    }
    let n = 3.0 * pixels as f64;
    Comparison { pixels, rel_rmse: (sq / n).sqrt() / (sum_b / n), max_abs, energy_ratio: sum_a / sum_b }
}

/// Mean FLIP (Andersson et al. 2020, NVIDIA's perceptual difference) between two sRGB images of
/// the same size, RGB only: 0 is identical, 1 maximally different.
pub fn flip_mean(reference: &image::RgbaImage, test: &image::RgbaImage) -> f64 {
    let (w, h) = reference.dimensions();
    let rgb = |img: &image::RgbaImage| img.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect::<Vec<u8>>();
    let r = nv_flip::FlipImageRgb8::with_data(w, h, &rgb(reference));
    let t = nv_flip::FlipImageRgb8::with_data(w, h, &rgb(test));
    let err = nv_flip::flip(r, t, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    nv_flip::FlipPool::from_image(&err).mean() as f64
}

/// √(mean((a − b)²)) / mean(b) over `mask`.
pub fn relative_rmse(actual: &ImageF32, reference: &ImageF32, mask: &[bool]) -> f64 {
    compare(actual, reference, mask).rel_rmse
}

/// max |a − b| over `mask`.
pub fn max_abs_error(actual: &ImageF32, reference: &ImageF32, mask: &[bool]) -> f64 {
    compare(actual, reference, mask).max_abs
}

/// Σa / Σb over `mask`.
pub fn energy_ratio(actual: &ImageF32, reference: &ImageF32, mask: &[bool]) -> f64 {
    compare(actual, reference, mask).energy_ratio
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assets::AssetPath;
    use std::f64::consts::PI;

    fn scene(text: &str) -> Scene {
        // The reference traces single scattering.
        let ov: [crate::toml_doc::Override; 1] = ["render.multiscatter=false".parse().expect("override")];
        Scene::from_text(AssetPath::File("reference_test.toml".into()), text, &ov).unwrap_or_else(|e| panic!("{e}"))
    }

    const LIT_BY_CAMERA: &str = r#"
        [camera]
        position = [0.0, 0.0, 4.0]
        target = [0.0, 0.0, 0.0]
        fov_y_deg = 30.0
        [[lights]]
        position = [0.0, 0.0, 4.0]
        intensity = 20.0
        [[objects]]
        mesh = "sphere"
        material = { albedo = [0.8, 0.5, 0.2], roughness = 0.5, metallic = 0.0 }
    "#;

    #[test]
    fn centre_pixel_of_a_sphere_lit_from_the_camera_matches_the_closed_form() {
        // 33×33: the centre of pixel (16, 16) is the centre of the image, so its ray hits the
        // sphere head on at distance 3 from the camera and the light: n = v = l.
        let img = render(&scene(LIT_BY_CAMERA), 33, 33, 1).unwrap();
        let got = img.get(16, 16);
        // Written out independently of brdf.rs: at n = v = l, NoH = VoH = 1, so
        // D = 1/(πα²), V = 1/(4·1·1) (height-correlated at NoV = NoL = 1), F = F0.
        let (albedo, r, intensity, d) = ([0.8, 0.5, 0.2], 0.5f64, 20.0, 3.0);
        let alpha = r * r;
        for c in 0..3 {
            let f0 = 0.04;
            let f = f0 / (PI * alpha * alpha) * 0.25 + (1.0 - f0) * albedo[c] / PI;
            let expected = f * intensity / (d * d);
            let rel = (got[c] as f64 / expected - 1.0).abs();
            assert!(rel < 1e-6, "channel {c}: {} vs {expected} ({rel:e})", got[c]);
        }
        assert_eq!(got[3], 1.0);
        // A corner pixel misses: background 0, alpha 0.
        assert_eq!(img.get(0, 0), [0.0; 4]);
    }

    const TWO_OBJECTS: &str = r#"
        [camera]
        position = [0.6, 1.2, 4.0]
        target = [0.0, 0.0, 0.0]
        fov_y_deg = 35.0
        [environment]
        ambient = [0.05, 0.05, 0.06]
        background = [0.1, 0.2, 0.3]
        [[lights]]
        position = [2.5, 3.0, 2.0]
        intensity = 30.0
        [[lights]]
        position = [-2.0, 1.0, 3.0]
        color = [0.4, 0.6, 1.0]
        intensity = 10.0
        emitter = true
        emitter_radius = 0.1
        [[objects]]
        mesh = "sphere"
        translation = [0.3, 0.0, 0.0]
        material = { albedo = [0.9, 0.6, 0.3], roughness = 0.35, metallic = 0.0 }
        [[objects]]
        mesh = "plane"
        translation = [0.0, -1.0, 0.0]
        scale = 2.5
        material = { albedo = [0.5, 0.5, 0.5], roughness = 0.8 }
        [[objects]]
        mesh = "cube"
        translation = [-1.4, -0.6, -0.5]
        rotation_deg = [0.0, 30.0, 0.0]
        scale = [0.4, 0.4, 0.6]
        material = { albedo = [0.9, 0.9, 0.9], roughness = 0.2, metallic = 1.0 }
    "#;

    fn rmse(a: &ImageF32, b: &ImageF32) -> f64 {
        let mut sq = 0.0;
        for (x, y) in a.texels.iter().zip(&b.texels) {
            for c in 0..4 {
                sq += (x[c] as f64 - y[c] as f64).powi(2);
            }
        }
        (sq / (4 * a.texels.len()) as f64).sqrt()
    }

    #[test]
    fn supersampling_converges_to_the_high_sample_image() {
        let s = scene(TWO_OBJECTS);
        let (w, h) = (48, 36);
        let reference = render(&s, w, h, 16).unwrap();
        let errors: Vec<f64> = [1, 2, 4].iter().map(|&n| rmse(&render(&s, w, h, n).unwrap(), &reference)).collect();
        assert!(errors[0] > errors[1] && errors[1] > errors[2], "RMSE vs 16² samples did not fall: {errors:?}");
        assert!(errors[2] < 0.5 * errors[0], "{errors:?}");
    }

    #[test]
    fn mirrored_or_flipped_images_score_badly() {
        let s = scene(TWO_OBJECTS);
        let (w, h) = (64, 48);
        let img = render(&s, w, h, 1).unwrap();
        let mask = silhouette_mask(&s, w, h).unwrap();
        let same = compare(&img, &img, &mask);
        assert_eq!(same.rel_rmse, 0.0);
        assert_eq!(same.energy_ratio, 1.0);
        let mut mirrored = img.clone();
        let mut flipped = img.clone();
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) as usize;
                mirrored.texels[i] = img.get(w - 1 - x, y);
                flipped.texels[i] = img.get(x, h - 1 - y);
            }
        }
        for (name, other) in [("mirrored", &mirrored), ("flipped", &flipped)] {
            let c = compare(other, &img, &mask);
            assert!(c.rel_rmse > 0.2, "{name}: relative RMSE {}", c.rel_rmse);
        }
    }

    #[test]
    fn silhouette_mask_keeps_interiors_and_drops_edges() {
        let s = scene(TWO_OBJECTS);
        let (w, h) = (64, 48);
        let cov = coverage(&s, w, h).unwrap();
        let img = render(&s, w, h, 1).unwrap();
        let count = |f: &dyn Fn(&PixelCoverage) -> bool| cov.iter().filter(|c| f(c)).count();
        let interior = count(&|c| matches!(c, PixelCoverage::Interior(_)));
        let edges = count(&|c| matches!(c, PixelCoverage::Edge));
        let background = count(&|c| matches!(c, PixelCoverage::Background));
        assert_eq!(interior + edges + background, (w * h) as usize);
        assert!(interior > 0 && edges > 0 && background > 0);
        // Interior pixels are fully covered, background pixels not at all.
        for (c, t) in cov.iter().zip(&img.texels) {
            match c {
                PixelCoverage::Interior(_) => assert_eq!(t[3], 1.0),
                PixelCoverage::Background => assert_eq!(t[3], 0.0),
                PixelCoverage::Edge => {}
            }
        }
        // The edge pixels are a thin set: a few pixels per object around its outline.
        assert!(edges < interior / 2, "{edges} edge pixels vs {interior} interior");
    }

    #[test]
    fn emitter_sphere_shows_its_radiance() {
        let s = scene(
            r#"
            [camera]
            position = [0.0, 0.0, 2.0]
            fov_y_deg = 10.0
            [[lights]]
            position = [0.0, 0.0, 0.0]
            intensity = 10.0
            emitter = true
            emitter_radius = 0.1
            "#,
        );
        let img = render(&s, 17, 17, 1).unwrap();
        let expected = 10.0 / (PI * 0.01);
        let got = img.get(8, 8);
        assert!((got[0] as f64 / expected - 1.0).abs() < 1e-6, "{got:?} vs {expected}");
    }

    #[test]
    fn back_of_a_plane_is_shaded_with_its_own_normal() {
        // Seen from below, lit from below: the same radiance as seen from above, lit from above.
        let text = |sign: f32| {
            format!(
                r#"
                [camera]
                position = [0.0, {y}, 0.5]
                target = [0.0, 0.0, 0.0]
                up = [0.0, 0.0, -1.0]
                [[lights]]
                position = [0.3, {ly}, 0.2]
                [[objects]]
                mesh = "plane"
                material = {{ albedo = [0.7, 0.7, 0.7], roughness = 0.4 }}
                "#,
                y = 3.0 * sign,
                ly = 2.0 * sign
            )
        };
        let top = render(&scene(&text(1.0)), 9, 9, 1).unwrap();
        let bottom = render(&scene(&text(-1.0)), 9, 9, 1).unwrap();
        let (a, b) = (top.get(4, 4), bottom.get(4, 4));
        assert!(a[0] > 0.0 && ((a[0] - b[0]) / a[0]).abs() < 1e-5, "{a:?} vs {b:?}");
    }

    #[test]
    fn unsupported_meshes_and_maps_are_refused() {
        let torus = scene("[[objects]]\nmesh = \"torus\"\n");
        let e = render(&torus, 8, 8, 1).unwrap_err();
        assert!(matches!(e, ReferenceError::UnsupportedMesh { .. }), "{e}");
        assert!(e.to_string().contains("torus"), "{e}");
        let gltf = scene("[[objects]]\nmesh = \"model.gltf\"\n");
        let e = render(&gltf, 8, 8, 1).unwrap_err();
        assert!(matches!(e, ReferenceError::UnsupportedMesh { .. }), "{e}");
        let mapped = scene("[[objects]]\nmesh = \"sphere\"\nmaterial = { albedo_map = \"a.png\" }\n");
        let e = render(&mapped, 8, 8, 1).unwrap_err();
        assert!(matches!(e, ReferenceError::MaterialMaps { .. }), "{e}");
        assert!(e.to_string().contains("albedo_map"), "{e}");
        let e = render(&scene(LIT_BY_CAMERA), 8, 8, 0).unwrap_err();
        assert!(matches!(e, ReferenceError::EmptyImage { .. }), "{e}");
    }
}
