//! `render.debug_view`: each view shows what it names, the lighting views add up to the lit
//! image, the tone map shows data as stored, and with the view off nothing of it is composed.

mod support;

use glam::DVec3;
use kiln::image_f32::ImageF32;
use kiln::reference::render::{ReferenceScene, silhouette_mask};
use kiln::settings::DebugView;

/// A unit sphere at the origin, straight ahead, with a point light, ambient light and emission.
const SPHERE: &str = r#"
[camera]
position = [0.0, 0.0, 4.0]
fov_y_deg = 40.0
[environment]
ambient = [0.05, 0.06, 0.07]
[[lights]]
position = [2.0, 2.5, 3.0]
intensity = 30.0
[[objects]]
mesh = "sphere"
material = { albedo = [0.6, 0.3, 0.2], roughness = 0.35, metallic = 0.25, emissive = [0.02, 0.01, 0.0] }
"#;

fn view(name: &str) -> String {
    format!("render.debug_view={name}")
}

/// `scene_hdr` of `text` with `overrides`, at `w`×`h`.
fn lighting(text: &str, overrides: &[&str], w: u32, h: u32) -> ImageF32 {
    let mut r = support::renderer();
    let (hdr, _, _) = support::render(&mut r, &support::scene_with(text, overrides), w, h);
    hdr
}

#[test]
fn normal_shading_matches_the_analytic_sphere_normal() {
    let (w, h) = (96, 96);
    let scene = support::scene_with(SPHERE, &[&view("normal_shading")]);
    // Exposure must not touch material data.
    let hdr = lighting(SPHERE, &[&view("normal_shading"), "post.exposure_ev=3"], w, h);
    let mask = silhouette_mask(&scene, w, h).unwrap();
    let rs = ReferenceScene::new(&scene, w, h).unwrap();
    let mut checked = 0;
    let mut worst = 0.0f64;
    for y in 0..h {
        for x in 0..w {
            if !mask[(y * w + x) as usize] {
                continue;
            }
            // The exact hit of the pixel-centre ray with the unit sphere: its normal is the point.
            let (o, d) = rs.ray(x as f64 + 0.5, y as f64 + 0.5);
            let d = d.normalize();
            let b = o.dot(d);
            let disc = b * b - (o.length_squared() - 1.0);
            assert!(disc > 0.0, "an interior pixel's ray meets the sphere");
            let normal = o + d * (-b - disc.sqrt());
            let t = hdr.get(x, y);
            let shown = DVec3::new(t[0] as f64, t[1] as f64, t[2] as f64) * 2.0 - DVec3::ONE;
            worst = worst.max((shown - normal).abs().max_element());
            checked += 1;
        }
    }
    eprintln!("normal_shading: worst component error {worst:.2e} over {checked} interior pixels");
    assert!(checked > 3000, "only {checked} interior pixels");
    // f16 stores n·0.5 + 0.5 to 2^-11 near 1; decoding doubles it: 1e-3, plus the interpolation.
    assert!(worst <= 2e-3, "worst normal error {worst} over {checked} pixels");
}

#[test]
fn diffuse_and_specular_add_up_to_the_lit_image() {
    // Point light, ambient, emission and the environment map, in f32 so f16 rounding of the
    // three images does not swamp the check.
    let text = format!("{SPHERE}\n[render]\nhdr_format = \"rgba32_float\"\n");
    let env = "environment.map=assets/environments/studio.exr";
    let (w, h) = (64, 64);
    let lit = lighting(&text, &[env], w, h);
    let diffuse = lighting(&text, &[env, &view("diffuse_only")], w, h);
    let specular = lighting(&text, &[env, &view("specular_only")], w, h);
    let mut worst = 0.0f64;
    let mut on_sphere = 0;
    for i in 0..lit.texels.len() {
        // The lit image has the map's background; the views show black there.
        if diffuse.texels[i][3] < 1.0 {
            continue;
        }
        on_sphere += 1;
        for c in 0..3 {
            let sum = diffuse.texels[i][c] as f64 + specular.texels[i][c] as f64;
            let want = lit.texels[i][c] as f64;
            worst = worst.max((sum - want).abs() / want.abs().max(1e-3));
        }
    }
    eprintln!("diffuse_only + specular_only vs lit: worst relative {worst:.2e} over {on_sphere} pixels");
    assert!(on_sphere > 1000, "{on_sphere}");
    assert!(worst <= 1e-4, "diffuse + specular against the lit image: worst relative {worst}");
    // Both parts are lit: neither view is a copy of the other or black.
    let sum = |img: &ImageF32| img.texels.iter().map(|t| t[0] as f64).sum::<f64>();
    assert!(sum(&diffuse) > 0.1 * sum(&lit) && sum(&specular) > 0.02 * sum(&lit));
}

#[test]
fn environment_views_are_the_lit_image_without_lights_or_ambient() {
    let text = r#"
[camera]
position = [0.0, 0.0, 4.0]
fov_y_deg = 40.0
[render]
hdr_format = "rgba32_float"
[environment]
map = "assets/environments/studio.exr"
[[objects]]
mesh = "sphere"
material = { albedo = [0.7, 0.7, 0.7], roughness = 0.4, metallic = 0.5 }
"#;
    let lit = lighting(text, &[], 48, 48);
    let env_diffuse = lighting(text, &[&view("environment_diffuse")], 48, 48);
    let env_specular = lighting(text, &[&view("environment_specular")], 48, 48);
    let mut worst = 0.0f64;
    for i in 0..lit.texels.len() {
        if env_diffuse.texels[i][3] < 1.0 {
            continue;
        }
        let sum = env_diffuse.texels[i][1] as f64 + env_specular.texels[i][1] as f64;
        let want = lit.texels[i][1] as f64;
        worst = worst.max((sum - want).abs() / want.max(1e-3));
    }
    assert!(worst <= 1e-4, "{worst}");
}

#[test]
fn material_views_show_the_material_unexposed() {
    let (w, h) = (32, 32);
    let centre = |img: &ImageF32| img.get(w / 2, h / 2);
    let base = centre(&lighting(SPHERE, &[&view("base_color"), "post.exposure_ev=2"], w, h));
    for (c, want) in [0.6f32, 0.3, 0.2].iter().enumerate() {
        assert!((base[c] - want).abs() < 1e-3, "base colour {base:?}");
    }
    let rough = centre(&lighting(SPHERE, &[&view("roughness")], w, h));
    assert!((rough[0] - 0.35).abs() < 1e-3, "{rough:?}");
    let metal = centre(&lighting(SPHERE, &[&view("metallic")], w, h));
    assert!((metal[0] - 0.25).abs() < 1e-3, "{metal:?}");
    let emissive = centre(&lighting(SPHERE, &[&view("emissive"), "post.exposure_ev=4"], w, h));
    assert!((emissive[0] - 0.02).abs() < 1e-4 && (emissive[1] - 0.01).abs() < 1e-4, "{emissive:?}");
    let alpha = centre(&lighting(SPHERE, &[&view("alpha")], w, h));
    assert!((alpha[0] - 1.0).abs() < 1e-3);
    let occlusion = centre(&lighting(SPHERE, &[&view("occlusion")], w, h));
    assert!((occlusion[0] - 1.0).abs() < 1e-3, "no occlusion map: 1");
    // Without a normal map the sample is the flat normal.
    let flat = centre(&lighting(SPHERE, &[&view("normal_map")], w, h));
    assert!((flat[0] - 0.5).abs() < 1e-3 && (flat[1] - 0.5).abs() < 1e-3 && (flat[2] - 1.0).abs() < 1e-3);
}

#[test]
fn tangent_frame_is_orthonormal_to_the_geometric_normal() {
    let (w, h) = (48, 48);
    let decode = |img: &ImageF32, x, y| {
        let t = img.get(x, y);
        DVec3::new(t[0] as f64, t[1] as f64, t[2] as f64) * 2.0 - DVec3::ONE
    };
    let n = lighting(SPHERE, &[&view("normal_geometry")], w, h);
    let t = lighting(SPHERE, &[&view("tangent")], w, h);
    let b = lighting(SPHERE, &[&view("bitangent")], w, h);
    let mut checked = 0;
    for (x, y) in [(24, 24), (18, 20), (30, 28), (22, 31)] {
        let (n, t, b) = (decode(&n, x, y), decode(&t, x, y), decode(&b, x, y));
        for (name, v) in [("normal", n), ("tangent", t), ("bitangent", b)] {
            assert!((v.length() - 1.0).abs() < 5e-3, "{name} at ({x}, {y}) has length {}", v.length());
        }
        assert!(n.dot(t).abs() < 5e-3 && n.dot(b).abs() < 5e-3 && t.dot(b).abs() < 5e-3, "({x}, {y})");
        checked += 1;
    }
    assert_eq!(checked, 4);
}

#[test]
fn uv0_view_shows_the_plane_texture_coordinates() {
    // A plane facing the camera, filling the view: u grows to the right, v downwards (glTF).
    let text = r#"
[camera]
position = [0.0, 0.0, 3.0]
fov_y_deg = 30.0
[[objects]]
mesh = "plane"
rotation_deg = [90.0, 0.0, 0.0]
scale = 10.0
material = { albedo = [1.0, 1.0, 1.0] }
"#;
    let img = lighting(text, &[&view("uv0")], 32, 32);
    let (left, right) = (img.get(2, 16), img.get(29, 16));
    let (top, bottom) = (img.get(16, 2), img.get(16, 29));
    assert!(right[0] > left[0], "u grows to the right: {left:?} → {right:?}");
    assert!((top[1] - bottom[1]).abs() > 1e-3, "v changes down the view: {top:?} → {bottom:?}");
    assert_eq!(img.get(16, 16)[2], 0.0);
}

#[test]
fn the_tone_map_shows_data_as_stored_and_colour_srgb_encoded() {
    let mut r = support::renderer();
    let (_, rough, _) = support::render(&mut r, &support::scene_with(SPHERE, &[&view("roughness")]), 32, 32);
    // 0.35 as stored: 8-bit code 89, not its sRGB encoding (160) nor a tone-mapped value.
    assert!((rough.get(16, 16)[0] - 0.35).abs() <= 1.0 / 255.0, "{:?}", rough.get(16, 16));
    let (_, base, _) = support::render(&mut r, &support::scene_with(SPHERE, &[&view("base_color")]), 32, 32);
    let srgb = kiln::reference::tonemap::srgb_from_linear(0.6) as f32;
    assert!((base.get(16, 16)[0] - srgb).abs() <= 1.0 / 255.0, "{:?} vs {srgb}", base.get(16, 16));
}

#[test]
fn a_debug_view_skips_the_post_effects_and_the_background_with_a_reason() {
    let mut r = support::renderer();
    let text = format!("{SPHERE}\n[post.bloom]\nenabled = true\n");
    let scene = support::scene_with(&text, &[&view("roughness"), "environment.map=assets/environments/studio.exr"]);
    let (_, _, report) = support::render(&mut r, &scene, 32, 32);
    for pass in ["bloom", "background"] {
        let p = report.passes.iter().find(|p| p.name == pass).unwrap();
        let why = p.reason.as_deref().unwrap_or("");
        assert!(why.contains("render.debug_view = \"roughness\""), "{pass}: {why:?}");
    }
    assert!(!report.targets.iter().any(|t| t.name.starts_with("bloom")), "a skipped pass allocates nothing");
}

#[test]
fn with_the_view_off_nothing_of_it_is_composed() {
    use kiln::material::AlphaMode;
    use kiln::render::environment::EnvironmentLighting;
    use kiln::render::passes::pbr_forward::VariantKey;
    use kiln::render::scene_gpu::Culling;
    use kiln::settings::{BrdfModel, HdrFormat};
    let lib = support::shaders();
    let key = |debug_view| VariantKey {
        map_mask: 0b11_1111,
        brdf: BrdfModel::Standard,
        msaa: 1,
        hdr_format: HdrFormat::Rgba16Float,
        alpha: AlphaMode::Opaque,
        culling: Culling::None,
        environment: EnvironmentLighting::Convolution,
        shadows: true,
        multiscatter: true,
        dominant_direction: false,
        user_material: None,
        debug_view,
    };
    let off = key(DebugView::Off);
    assert!(!off.defines().contains(&"DEBUG_VIEW"));
    assert!(off.constants().iter().all(|(n, _)| *n != "DEBUG_VIEW_ID"));
    let off_module = lib.load("pbr_forward.wgsl", &off.defines()).unwrap();
    assert!(!off_module.composed.text.contains("debug_value"), "the lit variant composes debug_view.wgsl");
    let bindings = |m: &naga::Module| {
        let mut b: Vec<(u32, u32)> =
            m.global_variables.iter().filter_map(|(_, g)| g.binding.as_ref().map(|b| (b.group, b.binding))).collect();
        b.sort();
        b
    };
    // Every view validates and binds exactly what the lit variant binds.
    for v in DebugView::ALL.into_iter().filter(|v| v.is_on()) {
        let k = key(v);
        let s = lib.load("pbr_forward.wgsl", &k.defines()).unwrap_or_else(|e| panic!("{v:?}: {e}"));
        assert_eq!(bindings(&s.module), bindings(&off_module.module), "{v:?}");
        assert!(k.constants().contains(&("DEBUG_VIEW_ID", v.shader_id() as f64)));
    }
}

#[test]
fn set_accepts_a_debug_view_and_rejects_an_unknown_one() {
    let scene = support::scene_with(SPHERE, &[&view("normal_map")]);
    assert_eq!(scene.desc.render.debug_view, DebugView::NormalMap);
    let o: kiln::toml_doc::Override = view("normals").parse().unwrap();
    let e = kiln::scene::Scene::from_text(
        kiln::assets::AssetPath::File(support::repo().join("test_scene.toml")),
        SPHERE,
        &[o],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("debug_view") && e.contains("normals"), "{e}");
}
