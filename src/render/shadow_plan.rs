//! The shadow maps a scene needs, as plain data: which lights cast, how their layers sit in the
//! array, what it costs, and each layer's projection (src/render/shadows.rs renders them). Pure,
//! so it is tested without a GPU.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::scene::{LightDesc, LightKind, Scene};

/// Lights that may cast shadows in one scene.
pub const MAX_SHADOW_LIGHTS: usize = 8;
/// Layers of the shadow array: six for each of `MAX_SHADOW_LIGHTS` (`MAX_SHADOW_LAYERS` in
/// shadow_lookup.wgsl).
pub const MAX_SHADOW_LAYERS: usize = 6 * MAX_SHADOW_LIGHTS;
/// The format of the shadow layers.
pub const SHADOW_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// A spot light wider than this (outer half-angle, degrees) is mapped like a point light, on six
/// faces: one perspective map would stretch its texels without bound toward 90°.
pub const WIDE_SPOT_DEG: f32 = 60.0;
/// The margin, in texels on each side, by which a perspective layer is wider than what it must
/// cover, so that a filter kernel at the edge of a cone or of a cube face reads rendered texels.
pub const LAYER_MARGIN_TEXELS: f32 = 4.0;
/// A perspective layer's near distance, metres: 1 cm, the distance below which a light's
/// irradiance is clamped too.
pub const SHADOW_NEAR: f32 = 0.01;

/// How one light's shadow maps are laid out in the array.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShadowedLight {
    /// Its index in `scene.desc.lights`.
    pub light: usize,
    pub first_layer: u32,
    /// 1 (a spot light or the sun) or 6 (the faces of a point light or a wide spot).
    pub layers: u32,
}

/// The shadow maps a scene needs: pure, from the scene alone.
#[derive(Debug, Clone, PartialEq)]
pub struct ShadowPlan {
    pub map_size: u32,
    pub lights: Vec<ShadowedLight>,
    /// Made for wgpu's GL backend, which guesses a texture's kind from its layers (one: a 2-D
    /// texture; a multiple of six: a cube or cube array) and cannot view it as anything else:
    /// there the array gets one layer more than such a count.
    pub gl_layers: bool,
}

/// A scene whose shadows Kiln cannot hold.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShadowError {
    #[error("{count} lights cast shadows ({lights}); Kiln shadows at most {max}: set `shadows = false` on the others")]
    TooManyShadowLights { count: usize, lights: String, max: usize },
    #[error(
        "the shadow maps of {lights} need {need} at render.shadows.map_size = {map_size}, and with the frame's targets ({frame}) that is over the memory budget of {budget}: {advice}"
    )]
    OverBudget { lights: String, need: String, map_size: u32, frame: String, budget: String, advice: String },
    #[error(
        "a shadow map of {map_size}² texels is over this adapter's max_texture_dimension_2d of {max}: lower render.shadows.map_size"
    )]
    MapTooLarge { map_size: u32, max: u32 },
    #[error(
        "{layers} shadow layers are over this adapter's max_texture_array_layers of {max}: shadow fewer point lights"
    )]
    TooManyLayers { layers: u32, max: u32 },
}

fn mib(bytes: u64) -> String {
    format!("{:.1} MiB", bytes as f64 / 1048576.0)
}

/// Whether a light's maps are the six faces of a cube.
pub fn is_cube(light: &LightDesc) -> bool {
    match light.kind {
        LightKind::Point => true,
        LightKind::Spot => light.outer_cone_deg() > WIDE_SPOT_DEG,
        LightKind::Directional => false,
    }
}

impl ShadowPlan {
    /// The maps of `scene`'s shadowing lights; `None` when no light casts shadows.
    pub fn of_scene(scene: &Scene) -> Result<Option<ShadowPlan>, ShadowError> {
        let shadowing: Vec<usize> =
            scene.desc.lights.iter().enumerate().filter(|(_, l)| l.shadows).map(|(i, _)| i).collect();
        if shadowing.is_empty() {
            return Ok(None);
        }
        if shadowing.len() > MAX_SHADOW_LIGHTS {
            return Err(ShadowError::TooManyShadowLights {
                count: shadowing.len(),
                lights: names(&shadowing),
                max: MAX_SHADOW_LIGHTS,
            });
        }
        let mut lights = Vec::with_capacity(shadowing.len());
        let mut next = 0;
        for light in shadowing {
            let layers = if is_cube(&scene.desc.lights[light]) { 6 } else { 1 };
            lights.push(ShadowedLight { light, first_layer: next, layers });
            next += layers;
        }
        Ok(Some(ShadowPlan { map_size: scene.desc.render.shadows.map_size, lights, gl_layers: false }))
    }

    /// The layers the lights use.
    pub fn layers(&self) -> u32 {
        self.lights.iter().map(|l| l.layers).sum()
    }

    /// The layers the array is made with.
    pub fn allocated_layers(&self) -> u32 {
        let layers = self.layers();
        if self.gl_layers && (layers == 1 || layers % 6 == 0) { layers + 1 } else { layers }
    }

    /// Bytes of the array at `map_size`.
    pub fn bytes_at(&self, map_size: u32) -> u64 {
        self.allocated_layers() as u64 * map_size as u64 * map_size as u64 * 4
    }

    pub fn bytes(&self) -> u64 {
        self.bytes_at(self.map_size)
    }

    /// Each light's first layer in scene order, −1 for those that cast none (the GPU light
    /// record's `shadow_layer`).
    pub fn layers_by_light(&self, scene: &Scene) -> Vec<i32> {
        (0..scene.desc.lights.len()).map(|i| self.layer_of(i)).collect()
    }

    /// The first layer of light `light` (its index in the scene), −1 when it casts none.
    pub fn layer_of(&self, light: usize) -> i32 {
        self.lights.iter().find(|l| l.light == light).map_or(-1, |l| l.first_layer as i32)
    }

    /// Refuses maps the device cannot hold, before anything is allocated: over its texture
    /// limits, or over `budget` together with the frame's `frame_bytes`, naming the lights and
    /// the largest `map_size` that would fit.
    pub fn check(&self, frame_bytes: u64, budget: u64, max_dimension: u32, max_layers: u32) -> Result<(), ShadowError> {
        if self.map_size > max_dimension {
            return Err(ShadowError::MapTooLarge { map_size: self.map_size, max: max_dimension });
        }
        if self.allocated_layers() > max_layers {
            return Err(ShadowError::TooManyLayers { layers: self.allocated_layers(), max: max_layers });
        }
        if frame_bytes.saturating_add(self.bytes()) <= budget {
            return Ok(());
        }
        let fits = (0..=13).rev().map(|p| 1u32 << p).find(|&s| frame_bytes + self.bytes_at(s) <= budget);
        let advice = match fits {
            Some(s) => format!("render.shadows.map_size = {s} fits, or raise --gpu-budget"),
            None => "no map size fits beside the frame's targets: lower --size, or raise --gpu-budget".into(),
        };
        Err(ShadowError::OverBudget {
            lights: names(&self.lights.iter().map(|l| l.light).collect::<Vec<_>>()),
            need: mib(self.bytes()),
            map_size: self.map_size,
            frame: mib(frame_bytes),
            budget: mib(budget),
            advice,
        })
    }
}

fn names(lights: &[usize]) -> String {
    lights.iter().map(|i| format!("lights[{i}]")).collect::<Vec<_>>().join(", ")
}

/// One layer of the shadow array as the lighting pass reads it (`ShadowLayer` in
/// shadow_lookup.wgsl).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct ShadowLayer {
    pub clip_from_world: [[f32; 4]; 4],
    /// xyz where depth is measured from; w 1 for a perspective layer, 0 for an orthographic one.
    pub origin: [f32; 4],
    /// xyz the orthographic layer's depth axis; w the depth range, metres.
    pub axis: [f32; 4],
    /// x a texel's world size at unit distance (perspective) or everywhere (orthographic); y the
    /// near distance; z 1 when the light's layers are the six faces of a cube.
    pub texel: [f32; 4],
}

/// The directions and up vectors of a cube's faces, +X, −X, +Y, −Y, +Z, −Z (`cube_face` in
/// shadow_lookup.wgsl picks among them in this order).
const CUBE_FACES: [(Vec3, Vec3); 6] = [
    (Vec3::X, Vec3::NEG_Y),
    (Vec3::NEG_X, Vec3::NEG_Y),
    (Vec3::Y, Vec3::Z),
    (Vec3::NEG_Y, Vec3::NEG_Z),
    (Vec3::Z, Vec3::NEG_Y),
    (Vec3::NEG_Z, Vec3::NEG_Y),
];

/// An up vector not parallel to `forward`.
fn up_for(forward: Vec3) -> Vec3 {
    if forward.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y }
}

/// The layers of one light over casters within the box (`lo`, `hi`): its projection, where its
/// depth is measured from and over what range, and its texel size.
pub fn layer_views(light: &LightDesc, map_size: u32, casters: (Vec3, Vec3)) -> Vec<ShadowLayer> {
    let (lo, hi) = casters;
    let corners: Vec<Vec3> = (0..8)
        .map(|i| Vec3::new([lo.x, hi.x][i & 1], [lo.y, hi.y][(i >> 1) & 1], [lo.z, hi.z][(i >> 2) & 1]))
        .collect();
    let size = map_size.max(1) as f32;
    let margin = 1.0 + 2.0 * LAYER_MARGIN_TEXELS / size;
    let perspective = |position: Vec3, forward: Vec3, up: Vec3, tan_half: f32, cube: bool| {
        // Radial depth to the farthest caster corner, with a little room behind it.
        let far = corners.iter().map(|c| c.distance(position)).fold(SHADOW_NEAR * 2.0, f32::max) * 1.01;
        let view = glam::camera::rh::view::look_at_mat4(position, position + forward, up);
        let proj = glam::camera::rh::proj::directx::perspective(2.0 * tan_half.atan(), 1.0, SHADOW_NEAR, far);
        ShadowLayer {
            clip_from_world: (proj * view).to_cols_array_2d(),
            origin: position.extend(1.0).to_array(),
            axis: forward.extend(far).to_array(),
            texel: [2.0 * tan_half / size, SHADOW_NEAR, cube as u32 as f32, 0.0],
        }
    };
    match light.kind {
        _ if is_cube(light) => {
            CUBE_FACES.iter().map(|&(forward, up)| perspective(light.position(), forward, up, margin, true)).collect()
        }
        LightKind::Spot => {
            let forward = light.direction();
            let tan_half = (light.outer_cone_deg().to_radians()).tan() * margin;
            vec![perspective(light.position(), forward, up_for(forward), tan_half, false)]
        }
        _ => {
            // The sun: an orthographic box around the casters, seen along its direction.
            let forward = light.direction();
            let up = up_for(forward);
            let centre = (lo + hi) * 0.5;
            let radius = ((hi - lo).length() * 0.5).max(1e-3);
            let eye = centre - forward * (radius * 2.0);
            let view = glam::camera::rh::view::look_at_mat4(eye, centre, up);
            let in_view: Vec<Vec3> = corners.iter().map(|c| view.transform_point3(*c)).collect();
            let (mut min, mut max) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            for p in &in_view {
                min = min.min(*p);
                max = max.max(*p);
            }
            // Square, centred on the casters, with the margin; depth from just before the
            // nearest caster to just after the farthest (view space looks down −Z).
            let half = (max.x - min.x).max(max.y - min.y).max(1e-3) * 0.5 * margin;
            let (cx, cy) = ((min.x + max.x) * 0.5, (min.y + max.y) * 0.5);
            let pad = (max.z - min.z).max(1e-3) * 0.01;
            let (near, far) = (-max.z - pad, -min.z + pad);
            let proj =
                glam::camera::rh::proj::directx::orthographic(cx - half, cx + half, cy - half, cy + half, near, far);
            let origin = eye + forward * near;
            vec![ShadowLayer {
                clip_from_world: (proj * view).to_cols_array_2d(),
                origin: origin.extend(0.0).to_array(),
                axis: forward.extend(far - near).to_array(),
                texel: [2.0 * half / size, 0.0, 0.0, 0.0],
            }]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(lights: &str) -> Scene {
        let text = format!("{lights}\n[[objects]]\nmesh = \"sphere\"\n[[objects]]\nmesh = \"plane\"\nscale = 3.0\n");
        Scene::from_text(crate::assets::AssetPath::File("test.toml".into()), &text, &[]).unwrap()
    }

    fn ndc(layer: &ShadowLayer, p: Vec3) -> glam::Vec4 {
        let clip = glam::Mat4::from_cols_array_2d(&layer.clip_from_world) * p.extend(1.0);
        clip / clip.w
    }

    #[test]
    fn a_scene_without_a_shadowing_light_plans_no_maps() {
        assert_eq!(ShadowPlan::of_scene(&scene("[[lights]]\nposition = [0.0, 3.0, 0.0]\n")).unwrap(), None);
    }

    #[test]
    fn layers_are_six_per_point_light_and_wide_spot_and_one_per_spot_and_sun() {
        let s = scene(
            "[[lights]]\nposition = [0.0, 3.0, 0.0]\nshadows = true\n\
             [[lights]]\nposition = [0.0, 3.0, 0.0]\n\
             [[lights]]\nkind = \"spot\"\nposition = [0.0, 3.0, 0.0]\ndirection = [0.0, -1.0, 0.0]\nshadows = true\n\
             [[lights]]\nkind = \"spot\"\nposition = [0.0, 3.0, 0.0]\ndirection = [0.0, -1.0, 0.0]\nouter_cone_deg = 80.0\nshadows = true\n\
             [[lights]]\nkind = \"directional\"\ndirection = [0.0, -1.0, 0.0]\nshadows = true\n",
        );
        let plan = ShadowPlan::of_scene(&s).unwrap().unwrap();
        let layout: Vec<(usize, u32, u32)> = plan.lights.iter().map(|l| (l.light, l.first_layer, l.layers)).collect();
        assert_eq!(layout, [(0, 0, 6), (2, 6, 1), (3, 7, 6), (4, 13, 1)]);
        assert_eq!((plan.layer_of(1), plan.layer_of(3)), (-1, 7));
        assert_eq!(plan.bytes(), 14 * 2048 * 2048 * 4, "a 2048² Depth32 layer is 16 MiB");
    }

    #[test]
    fn on_gl_the_array_never_has_one_layer_or_a_multiple_of_six() {
        let one = "[[lights]]\nkind = \"directional\"\ndirection = [0.0, -1.0, 0.0]\nshadows = true\n";
        let six = "[[lights]]\nposition = [0.0, 3.0, 0.0]\nshadows = true\n";
        for (lights, layers, on_gl) in [(one, 1, 2), (six, 6, 7), (&format!("{one}{six}")[..], 7, 7)] {
            let mut plan = ShadowPlan::of_scene(&scene(lights)).unwrap().unwrap();
            assert_eq!(plan.allocated_layers(), layers);
            plan.gl_layers = true;
            assert_eq!(plan.allocated_layers(), on_gl);
            assert_eq!(plan.bytes_at(16), on_gl as u64 * 16 * 16 * 4, "the spare layer is counted");
        }
    }

    #[test]
    fn more_shadowing_lights_than_the_cap_are_refused_naming_them() {
        let lights: String =
            (0..9).map(|i| format!("[[lights]]\nposition = [{i}.0, 3.0, 0.0]\nshadows = true\n")).collect();
        let e = ShadowPlan::of_scene(&scene(&lights)).unwrap_err().to_string();
        assert!(e.contains("9 lights cast shadows") && e.contains("lights[8]") && e.contains("at most 8"), "{e}");
    }

    #[test]
    fn maps_over_the_budget_are_refused_with_the_size_that_fits() {
        let plan =
            ShadowPlan::of_scene(&scene("[[lights]]\nposition = [0.0, 3.0, 0.0]\nshadows = true\n")).unwrap().unwrap();
        // Six 2048² layers are 96 MiB; with 10 MiB of targets, 64 MiB fits a 1024² map (24 MiB).
        let e = plan.check(10 << 20, 64 << 20, 8192, 256).unwrap_err().to_string();
        assert!(e.contains("lights[0]") && e.contains("96.0 MiB") && e.contains("map_size = 1024 fits"), "{e}");
        assert!(plan.check(10 << 20, 128 << 20, 8192, 256).is_ok());
        assert!(plan.check(0, 1 << 40, 1024, 256).unwrap_err().to_string().contains("max_texture_dimension_2d"));
    }

    #[test]
    fn a_point_lights_faces_see_every_direction_and_depth_is_radial() {
        let light = LightDesc::point([0.5, 2.0, -0.3]);
        let views = layer_views(&light, 512, (Vec3::splat(-3.0), Vec3::splat(3.0)));
        assert_eq!(views.len(), 6);
        for k in 0..200 {
            // Directions spread over the sphere (a Fibonacci lattice).
            let z = 1.0 - 2.0 * (k as f32 + 0.5) / 200.0;
            let a = k as f32 * 2.399_963;
            let d = Vec3::new((1.0 - z * z).sqrt() * a.cos(), z, (1.0 - z * z).sqrt() * a.sin());
            let p = light.position() + d * 1.5;
            // The face the shader picks (`cube_face`) sees it.
            let a3 = d.abs();
            let face = if a3.x >= a3.y && a3.x >= a3.z {
                if d.x > 0.0 { 0 } else { 1 }
            } else if a3.y >= a3.z {
                if d.y > 0.0 { 2 } else { 3 }
            } else if d.z > 0.0 {
                4
            } else {
                5
            };
            let q = ndc(&views[face], p);
            assert!(q.x.abs() <= 1.0 && q.y.abs() <= 1.0 && (0.0..=1.0).contains(&q.z), "face {face} misses {d}: {q}");
            assert_eq!(views[face].texel[2], 1.0, "marked as a cube");
        }
    }

    #[test]
    fn the_suns_box_holds_every_caster_and_measures_depth_along_its_direction() {
        let light = LightDesc::directional([0.3, -1.0, 0.5]);
        let (lo, hi) = (Vec3::new(-3.0, 0.0, -3.0), Vec3::new(3.0, 1.3, 3.0));
        let views = layer_views(&light, 1024, (lo, hi));
        let v = &views[0];
        for i in 0..8 {
            let c = Vec3::new([lo.x, hi.x][i & 1], [lo.y, hi.y][(i >> 1) & 1], [lo.z, hi.z][(i >> 2) & 1]);
            let q = ndc(v, c);
            assert!(q.x.abs() <= 1.0 && q.y.abs() <= 1.0 && (0.0..=1.0).contains(&q.z), "corner {c}: {q}");
            // The stored depth (along the direction from the origin, over the range) is the
            // projection's own z: the orthographic depth is linear.
            let depth = (c - Vec3::from_slice(&v.origin[..3])).dot(light.direction()) / v.axis[3];
            assert!((depth - q.z).abs() < 1e-4, "{depth} vs {}", q.z);
        }
        assert_eq!(v.origin[3], 0.0, "orthographic");
    }

    #[test]
    fn a_spots_map_covers_its_cone() {
        let light = LightDesc { outer_cone_deg: Some(40.0), ..LightDesc::spot([0.0, 3.0, 0.0], [0.2, -1.0, 0.1]) };
        let views = layer_views(&light, 1024, (Vec3::splat(-3.0), Vec3::splat(3.0)));
        assert_eq!(views.len(), 1);
        let axis = light.direction();
        let side = axis.any_orthonormal_vector();
        for k in 0..64 {
            let around = glam::Quat::from_axis_angle(axis, k as f32 * 0.1);
            let edge = glam::Quat::from_axis_angle(around * side, 39.9f32.to_radians()) * axis;
            let q = ndc(&views[0], light.position() + edge * 2.0);
            assert!(q.x.abs() <= 1.0 && q.y.abs() <= 1.0, "the cone's edge leaves the map: {q}");
        }
    }
}
