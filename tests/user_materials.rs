//! User materials: a material file's `shader` defines `material()` (and optionally `shade()`),
//! composed into the lighting pass with its `struct Params`.

mod support;

use kiln::image_f32::ImageF32;
use kiln::render::Renderer;
use kiln::scene::Scene;

fn hdr(r: &mut Renderer, scene: &Scene, w: u32, h: u32) -> ImageF32 {
    let f = r.render(scene, w, h).unwrap_or_else(|e| panic!("{e}"));
    r.read_target(f.target("scene_hdr").unwrap()).unwrap()
}

fn sphere(material: &str) -> String {
    format!(
        "[camera]\nposition = [0.0, 0.0, 4.0]\n\
         [[lights]]\nposition = [2.0, 2.0, 3.0]\nintensity = 30.0\n\
         [[objects]]\nmesh = \"sphere\"\nmaterial = {material}\n"
    )
}

const EXACT: [&str; 3] = ["render.hdr_format=rgba32_float", "post.bloom.enabled=false", "post.shafts.enabled=false"];

#[test]
fn a_material_that_returns_its_input_renders_exactly_as_the_built_in_one() {
    let mut r = support::renderer();
    let values = "albedo = [0.7, 0.4, 0.2], roughness = 0.35, metallic = 0.2, emissive = [0.05, 0.0, 0.0]";
    let built_in = support::scene_with(&sphere(&format!("{{ {values} }}")), &EXACT);
    let user = support::scene_with(
        &sphere(&format!("{{ {values}, shader = \"tests/shaders/passthrough_material.wgsl\" }}")),
        &EXACT,
    );
    assert!(user.objects[0].material.shader.is_some());
    let (a, b) = (hdr(&mut r, &built_in, 48, 48), hdr(&mut r, &user, 48, 48));
    assert!(a.texels.iter().any(|t| t[0] > 0.01), "the sphere is lit");
    let differ = a.texels.iter().zip(&b.texels).filter(|(x, y)| x != y).count();
    assert_eq!(differ, 0, "material_output(in) is the material as the file gives it: {differ} texels differ");
}

#[test]
fn a_param_reaches_the_material_and_set_checks_its_range() {
    let mut r = support::renderer();
    // Black, rough and emitting params.glow: the stored radiance is exactly the emission.
    // No light: the specular of its 4% reflectance would add to the emission.
    let text = sphere("{ shader = \"tests/shaders/glow_material.wgsl\", params = { glow = [0.25, 0.5, 1.0] } }")
        .replace("[[lights]]\nposition = [2.0, 2.0, 3.0]\nintensity = 30.0\n", "");
    let scene = support::scene_with(&text, &EXACT);
    let img = hdr(&mut r, &scene, 16, 16);
    let centre = img.get(8, 8);
    assert_eq!(&centre[..3], &[0.25, 0.5, 1.0], "the centre texel holds the emission");
    let brighter =
        support::scene_with(&text, &[&EXACT[..], &["objects[0].material.params.glow=[2.0, 2.0, 2.0]"]].concat());
    assert_eq!(&hdr(&mut r, &brighter, 16, 16).get(8, 8)[..3], &[2.0, 2.0, 2.0]);
    let ov = ["objects[0].material.params.glow=[20.0, 0.0, 0.0]".parse().unwrap()];
    let e = Scene::from_text(kiln::assets::AssetPath::File(support::repo().join("test_scene.toml")), &text, &ov)
        .unwrap_err()
        .to_string();
    assert!(e.contains("objects[0].material.params.glow") && e.contains("must be in [0, 10]"), "{e}");
}

/// The pixel centre's view ray of a pinhole camera at `eye` looking down −Z, +Y up.
fn view_ray(px: u32, py: u32, w: u32, h: u32, fov_y_deg: f64) -> [f64; 3] {
    let t = (fov_y_deg.to_radians() / 2.0).tan();
    let x = ((px as f64 + 0.5) / w as f64 * 2.0 - 1.0) * t * (w as f64 / h as f64);
    let y = (1.0 - (py as f64 + 0.5) / h as f64 * 2.0) * t;
    let len = (x * x + y * y + 1.0).sqrt();
    [x / len, y / len, -1.0 / len]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn normalize(a: [f64; 3]) -> [f64; 3] {
    let l = dot(a, a).sqrt();
    [a[0] / l, a[1] / l, a[2] / l]
}

#[test]
fn blinn_phong_matches_an_f64_blinn_phong_of_the_same_sphere_and_lights_of_every_kind() {
    let (albedo, specular, shininess) = ([0.8, 0.25, 0.2], 0.5, 32.0);
    let material = format!(
        "{{ shader = \"builtin:shaders/user/blinn_phong.wgsl\", albedo = {albedo:?}, \
         params = {{ specular = {specular:?}, shininess = {shininess:?} }} }}"
    );
    // A point light, a ranged spot whose cone edge crosses the sphere, and a directional light.
    let lights = "[[lights]]\nkind = \"spot\"\nposition = [-2.0, 1.0, 2.0]\ndirection = [1.0, -0.5, -1.0]\n\
                  intensity = 40.0\ninner_cone_deg = 5.0\nouter_cone_deg = 15.0\nrange = 6.0\n\
                  [[lights]]\nkind = \"directional\"\ndirection = [-0.3, -1.0, -0.4]\nintensity = 2.0\n";
    let scene = support::scene_with(&format!("{}{lights}", sphere(&material)), &EXACT);
    assert!(scene.objects[0].material.shader.as_ref().unwrap().custom_shading);
    let twins: Vec<_> = scene.desc.lights.iter().map(kiln::reference::lights::Light::from_desc).collect();
    assert_eq!(twins.len(), 3);
    let (w, h) = (64, 64);
    let mut r = support::renderer();
    let img = hdr(&mut r, &scene, w, h);
    let eye = [0.0, 0.0, 4.0];
    let (mut worst, mut compared, mut sum_sq, mut sum_ref_sq) = (0.0f64, 0, 0.0f64, 0.0f64);
    let mut lit_by = [0usize; 3];
    for py in 0..h {
        for px in 0..w {
            // The unit sphere at the origin: |eye + t·d|² = 1.
            let d = view_ray(px, py, w, h, 30.0);
            let b = dot(eye, d);
            let disc = b * b - (dot(eye, eye) - 1.0);
            if disc <= 0.0 {
                continue;
            }
            let t = -b - disc.sqrt();
            let p = [eye[0] + t * d[0], eye[1] + t * d[1], eye[2] + t * d[2]];
            let n = p;
            let v = [-d[0], -d[1], -d[2]];
            // Away from the silhouette, where the tessellated mesh and the exact sphere agree on
            // coverage.
            if dot(n, v) < 0.3 {
                continue;
            }
            let pi = std::f64::consts::PI;
            let mut reference = [0.0f64; 3];
            for (k, twin) in twins.iter().enumerate() {
                let inc = kiln::reference::lights::incident(twin, glam::DVec3::from(p));
                let l = inc.l.to_array();
                let n_dot_l = dot(n, l).max(0.0);
                let hv = normalize([l[0] + v[0], l[1] + v[1], l[2] + v[2]]);
                let n_dot_h = dot(n, hv).max(0.0);
                let spec = specular * (shininess + 8.0) / (8.0 * pi) * n_dot_h.powf(shininess);
                let e = inc.irradiance.to_array();
                if e[0] * n_dot_l > 0.0 {
                    lit_by[k] += 1;
                }
                for c in 0..3 {
                    reference[c] += e[c] * n_dot_l * (albedo[c] / pi + spec);
                }
            }
            let gpu = img.get(px, py);
            for c in 0..3 {
                let err = (gpu[c] as f64 - reference[c]).abs();
                worst = worst.max(err / reference[c].max(1e-2));
                sum_sq += err * err;
                sum_ref_sq += reference[c] * reference[c];
            }
            compared += 1;
        }
    }
    assert!(compared > 1500, "{compared} pixels compared");
    assert!(lit_by.iter().all(|&n| n > 100), "each light lights part of the sphere: {lit_by:?}");
    let rel_rmse = (sum_sq / sum_ref_sq).sqrt();
    eprintln!("Blinn-Phong against f64 over {compared} pixels: relative RMSE {rel_rmse:.2e}, worst {worst:.2e}");
    // f32 shading of the exact sphere against f64: rounding only (the shader's π is 3.14159265).
    assert!(rel_rmse < 1e-4, "relative RMSE {rel_rmse:.2e}");
    assert!(worst < 1e-3, "worst relative error {worst:.2e}");
}

#[test]
fn a_broken_material_shader_edit_keeps_the_last_good_version() {
    let dir = tempfile::tempdir().unwrap();
    let shader = dir.path().join("m.wgsl");
    std::fs::copy(support::repo().join("tests/shaders/glow_material.wgsl"), &shader).unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, sphere("{ shader = \"m.wgsl\", params = { glow = [1.0, 1.0, 1.0] } }")).unwrap();
    assert!(!Scene::load(Some(&path), &[]).unwrap().objects[0].material.shader.as_ref().unwrap().custom_shading);
    let mut scene = Scene::load(Some(&path), &[]).unwrap();
    assert!(scene.watch_dirs().contains(&std::path::absolute(dir.path()).unwrap()));
    let mut r = support::renderer();
    let good = hdr(&mut r, &scene, 16, 16);
    std::fs::write(
        &shader,
        "fn material(in: MaterialInput) -> MaterialOutput {\n    return material_output(in) *;\n}\n",
    )
    .unwrap();
    scene.refresh_user_shaders();
    let error = scene.objects[0].material.shader_error.clone().expect("the edit does not validate");
    assert!(error.contains("m.wgsl:2:"), "{error}");
    assert!(scene.user_shader_errors().iter().any(|e| e.contains("m.wgsl:2:")), "{:?}", scene.user_shader_errors());
    assert!(hdr(&mut r, &scene, 16, 16).texels == good.texels, "the last good version keeps rendering");
}

#[test]
fn the_example_materials_render_and_differ_from_plain_grey() {
    let mut r = support::renderer();
    let plain = hdr(&mut r, &support::scene_with(&sphere("{ roughness = 0.5 }"), &EXACT), 48, 48);
    for name in ["checker", "triplanar_tiles", "blinn_phong"] {
        let scene = support::scene_with(&sphere(&format!("\"materials/{name}.toml\"")), &EXACT);
        let img = hdr(&mut r, &scene, 48, 48);
        assert!(img.texels != plain.texels, "{name} renders as plain grey");
        assert_eq!(img.nonfinite_texels(), 0, "{name}");
    }
}

#[test]
fn set_reaches_into_a_material_given_by_path() {
    let load = |ov: &[&str]| {
        let ov: Vec<kiln::toml_doc::Override> = ov.iter().map(|s| s.parse().unwrap()).collect();
        Scene::load(None, &ov)
    };
    let plain = load(&[]).unwrap();
    let floor = plain.objects.iter().position(|o| !o.material.maps.is_empty()).expect("the default floor has maps");
    let set = format!("objects[{floor}].material.roughness=0.9");
    let s = load(&[&set]).unwrap_or_else(|e| panic!("{e}"));
    let (a, b) = (&plain.objects[floor].material, &s.objects[floor].material);
    assert_eq!(b.roughness, 0.9);
    assert_eq!(a.maps, b.maps, "the material's maps still resolve after it is inlined");
    assert_eq!((a.name.as_str(), a.albedo), (b.name.as_str(), b.albedo));

    let text = sphere("\"materials/checker.toml\"");
    let path = |ov: &str| {
        Scene::from_text(
            kiln::assets::AssetPath::File(support::repo().join("test_scene.toml")),
            &text,
            &[ov.parse().unwrap()],
        )
    };
    let s = path("objects[0].material.params.scale=4").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.objects[0].material.desc.params["scale"].0, [4.0]);
    assert!(s.objects[0].material.shader.is_some(), "the shader path resolves from the scene");
    let e = path("objects[0].material.params.scale=100").unwrap_err().to_string();
    assert!(e.contains("objects[0].material.params.scale") && e.contains("must be in [1, 64]"), "{e}");
}
