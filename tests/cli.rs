//! `kiln render` end to end: the files it writes, reproducibility, and its errors on bad input.

mod support;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use kiln::export::read_exr;

fn kiln(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kiln")).args(args).current_dir(cwd).output().expect("run kiln")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn report(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap()
}

/// Runs `kiln render` on scene text in a temp dir and expects a clean failure.
fn render_fails(scene: &str, extra: &[&str]) -> (String, PathBuf) {
    render_fails_in(&tempfile::tempdir().unwrap().keep(), scene, extra)
}

/// [`render_fails`] with the scene written into `dir`, next to the files it names.
fn render_fails_in(dir: &Path, scene: &str, extra: &[&str]) -> (String, PathBuf) {
    let path = dir.join("broken.toml");
    std::fs::write(&path, scene).unwrap();
    let mut args = vec!["render", path.to_str().unwrap(), "--out", "out"];
    args.extend_from_slice(extra);
    let o = kiln(&args, dir);
    let err = stderr(&o);
    assert!(!o.status.success(), "expected failure, got success; stderr: {err}");
    assert_eq!(o.status.code(), Some(1), "exit code; stderr: {err}");
    assert!(!err.contains("panicked"), "kiln panicked: {err}");
    assert!(!dir.join("out").exists(), "a failed render must not write output");
    (err, path)
}

#[test]
fn render_writes_the_reference_bundle() {
    let out = tempfile::tempdir().unwrap();
    let o = kiln(
        &[
            "render",
            "--out",
            out.path().to_str().unwrap(),
            "--size",
            "96x64",
            "--buffers",
            "--set",
            "post.exposure_ev=1.5",
        ],
        &support::repo(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "final.png",
        "final.exr",
        "scene.exr",
        "settings.toml",
        "report.json",
        "buffers/scene_hdr.exr",
        "buffers/final.exr",
    ] {
        assert!(out.path().join(f).is_file(), "{f} missing");
    }
    let png = image::open(out.path().join("final.png")).unwrap();
    assert_eq!((png.width(), png.height()), (96, 64), "--size is exact pixels");
    // The default scene's baked environment: the DFG table, every face of every specular level
    // (6 levels of a 256-texel cube) and of the source cube's level 0.
    let dfg = read_exr(&out.path().join("buffers/dfg.exr")).unwrap();
    assert_eq!((dfg.width, dfg.height), (64, 64));
    assert!(dfg.texels.iter().all(|t| t[0] >= 0.0 && t[1] >= 0.0 && t[0] + t[1] <= 1.001), "A + B ≤ 1");
    for level in 0..6 {
        for face in ["+x", "-x", "+y", "-y", "+z", "-z"] {
            let f = out.path().join(format!("buffers/environment_specular_l{level}_{face}.exr"));
            let img = read_exr(&f).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(img.width, 256 >> level, "{}", f.display());
        }
    }
    assert!(out.path().join("buffers/environment_source_l0_-z.exr").is_file());

    // scene.exr is in scene units: the pre-exposed lighting target divided by 2^1.5. final.exr is
    // what the tone mapper saw: the lighting plus what bloom and shafts added, never less.
    let scene = read_exr(&out.path().join("scene.exr")).unwrap();
    let lit = read_exr(&out.path().join("buffers/scene_hdr.exr")).unwrap();
    let exposed = read_exr(&out.path().join("final.exr")).unwrap();
    let post = read_exr(&out.path().join("buffers/post_hdr.exr")).unwrap();
    let k = 2f32.powf(1.5);
    let mut compared = 0;
    let mut brighter = 0;
    for (((s, l), e), p) in scene.texels.iter().zip(&lit.texels).zip(&exposed.texels).zip(&post.texels) {
        for c in 0..3 {
            assert!((s[c] * k - l[c]).abs() <= 1e-3 * l[c].abs().max(1e-3), "scene {s:?} vs lit {l:?}");
            assert_eq!(e[c], p[c], "final.exr is post_hdr");
            assert!(e[c] >= l[c], "post effects only add light: {e:?} < {l:?}");
            compared += (l[c] > 0.0) as usize;
            brighter += (e[c] > l[c] * 1.01 + 1e-4) as usize;
        }
    }
    assert!(brighter > 0, "the default scene's bloom and shafts add nothing");
    assert!(compared > 96 * 64, "the image is mostly black");
    // Alpha of scene.exr is coverage: the default scene has both background and geometry.
    assert!(scene.texels.iter().any(|t| t[3] == 0.0) && scene.texels.iter().any(|t| t[3] == 1.0));

    let r = report(out.path());
    let targets = r["targets"].as_array().unwrap();
    let sum: u64 = targets.iter().map(|t| t["bytes"].as_u64().unwrap()).sum();
    assert_eq!(r["total_target_bytes"].as_u64().unwrap(), sum);
    for t in targets {
        let bytes = t["bytes"].as_u64().unwrap();
        let texels = t["width"].as_u64().unwrap() * t["height"].as_u64().unwrap() * t["samples"].as_u64().unwrap();
        assert!(bytes >= texels * 4, "{t}");
        if let Some(n) = t["nonfinite_texels"].as_u64() {
            assert_eq!(n, 0, "{t}");
        }
    }
    let names: Vec<&str> = r["passes"].as_array().unwrap().iter().map(|p| p["name"].as_str().unwrap()).collect();
    assert_eq!(names, pass_names());
    for p in r["passes"].as_array().unwrap() {
        let enabled = p["enabled"].as_bool().unwrap();
        assert_eq!(enabled, p["cpu_ms"].as_f64().unwrap() > 0.0, "{p}");
        assert_eq!(enabled, p.get("reason").is_none(), "a pass that did not run says why: {p}");
    }
}

#[test]
fn settings_toml_renders_the_same_image_again() {
    let first = tempfile::tempdir().unwrap();
    let o = kiln(
        &["render", "--out", first.path().to_str().unwrap(), "--size", "80x48", "--set", "post.tonemap=agx"],
        &support::repo(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let settings = first.path().join("settings.toml");
    let text = std::fs::read_to_string(&settings).unwrap();
    assert!(text.contains("tonemap = \"agx\"") && text.contains("[provenance"), "{text}");
    // Render the settings from another working directory: its paths must resolve from its folder.
    let second = tempfile::tempdir().unwrap();
    let o = kiln(&["render", settings.to_str().unwrap(), "--out", second.path().to_str().unwrap()], Path::new("/"));
    assert!(o.status.success(), "{}", stderr(&o));
    let a = read_exr(&first.path().join("scene.exr")).unwrap();
    let b = read_exr(&second.path().join("scene.exr")).unwrap();
    assert_eq!((a.width, a.height), (b.width, b.height), "the size is part of the settings");
    let max_diff = a
        .texels
        .iter()
        .zip(&b.texels)
        .flat_map(|(x, y)| (0..4).map(move |c| (x[c] - y[c]).abs()))
        .fold(0.0f32, f32::max);
    // Same adapter, same inputs: the render is bit-exact.
    assert_eq!(max_diff, 0.0);
}

#[test]
fn hard_case_scene_has_no_nonfinite_texels() {
    for method in ["pyramid", "gaussian"] {
        let out = tempfile::tempdir().unwrap();
        let set = format!("post.bloom.method={method}");
        let o = kiln(
            &[
                "render",
                "assets/scenes/hard_cases.toml",
                "--out",
                out.path().to_str().unwrap(),
                "--size",
                "128x96",
                "--buffers",
                "--set",
                &set,
            ],
            &support::repo(),
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let r = report(out.path());
        let ran: Vec<&str> = r["passes"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|p| p["enabled"] == true)
            .map(|p| p["name"].as_str().unwrap())
            .collect();
        // Every pass but the background: the hard-case scene has no map, since the f64 reference
        // it is compared with does not light by one. The two stages of user passes report each
        // user pass instead of themselves.
        let expected: Vec<&str> = pass_names()
            .into_iter()
            .filter(|n| *n != "background")
            .flat_map(|n| match n {
                "user_before_tonemap" => vec!["chromatic_aberration", "vignette", "depth_fog"],
                "user_after_tonemap" => vec!["sharpen"],
                other => vec![other],
            })
            .collect();
        assert_eq!(ran, expected, "{method}: every pass runs on the hard cases");
        let mut checked = 0;
        for t in r["targets"].as_array().unwrap() {
            if let Some(n) = t["nonfinite_texels"].as_u64() {
                assert_eq!(n, 0, "{method}: {t}");
                checked += 1;
            }
        }
        assert!(checked >= 7, "{method}: only {checked} targets were read back");
        // The 1e7 W/sr light saturates the lighting pass: the clamp is reached, never Inf.
        let hdr = read_exr(&out.path().join("buffers/scene_hdr.exr")).unwrap();
        let max = hdr.texels.iter().flat_map(|t| t[..3].to_vec()).fold(0.0f32, f32::max);
        assert_eq!(max, 65504.0, "the brightest texel is the f16 clamp");
    }
}

#[test]
fn malformed_toml_names_file_and_line() {
    let (err, path) = render_fails("[camera]\nposition = [0.0, 0.0, 4.0\n", &[]);
    assert!(err.contains(&format!("{}:2", path.display())) || err.contains(&format!("{}:3", path.display())), "{err}");
}

#[test]
fn unknown_key_names_the_key_and_line() {
    let (err, path) = render_fails("[camera]\nfov_y_deg = 30.0\n\n[post]\nexposur_ev = 1.0\n", &[]);
    assert!(err.contains(&format!("{}:5", path.display())), "{err}");
    assert!(err.contains("exposur_ev"), "{err}");
}

#[test]
fn nan_parameter_names_the_key() {
    let (err, path) = render_fails("[[lights]]\nposition = [0.0, 1.0, 0.0]\nintensity = nan\n", &[]);
    assert!(err.contains(&format!("{}:3: key `lights[0].intensity`", path.display())), "{err}");
    assert!(err.contains("finite"), "{err}");
}

#[test]
fn a_bad_light_is_an_error_at_its_file_line_and_key_from_the_file_and_from_set() {
    // (the light's keys after `[[lights]]` on line 4, the key and line the error must name, and
    // words of the message).
    let cases: &[(&str, &str, usize, &[&str])] = &[
        ("kind = \"spott\"", "kind", 5, &["spott", "point", "spot", "directional"]),
        ("kind = \"spot\"\nposition = [0.0, 1.0, 0.0]", "direction", 4, &["needs a `direction"]),
        ("kind = \"directional\"\ndirection = [0.0, 0.0, 0.0]", "direction", 6, &["non-zero"]),
        ("kind = \"spot\"\ndirection = [0.0, nan, 0.0]", "direction", 6, &["finite"]),
        (
            "kind = \"spot\"\ndirection = [0.0, -1.0, 0.0]\ninner_cone_deg = 30.0\nouter_cone_deg = 20.0",
            "inner_cone_deg",
            7,
            &["inner ≤ outer"],
        ),
        ("kind = \"spot\"\ndirection = [0.0, -1.0, 0.0]\nouter_cone_deg = 0.0", "outer_cone_deg", 7, &["(0, 90]"]),
        (
            "kind = \"directional\"\ndirection = [0.0, -1.0, 0.0]\nposition = [1.0, 2.0, 3.0]",
            "position",
            7,
            &["directional light takes no `position`", "`point` and `spot`"],
        ),
        ("inner_cone_deg = 3.0", "inner_cone_deg", 5, &["point light takes no `inner_cone_deg`", "only `spot`"]),
        (
            "kind = \"spot\"\ndirection = [0.0, -1.0, 0.0]\nangular_diameter_deg = 1.0",
            "angular_diameter_deg",
            7,
            &["only `directional`"],
        ),
    ];
    for (keys, key, line, words) in cases {
        let (err, path) = render_fails(&format!("[camera]\nfov_y_deg = 30.0\n\n[[lights]]\n{keys}\n"), &[]);
        assert!(err.contains(&format!("{}:{line}: key `lights[0].{key}`", path.display())), "{keys}: {err}");
        for w in *words {
            assert!(err.contains(w), "{keys}: {err}");
        }
    }
    // The shadow settings, likewise.
    for (table, key, words) in [
        ("[render.shadows]\nmap_size = 0\n", "render.shadows.map_size", "[1, 8192]"),
        ("[render.shadows]\nfilter = \"soft\"\n", "render.shadows.filter", "unknown variant `soft`"),
        ("[render.shadows]\ndepth_bias = -1.0\n", "render.shadows.depth_bias", "[0, 16]"),
    ] {
        let (err, path) = render_fails(table, &[]);
        assert!(err.contains(&format!("{}:", path.display())) && err.contains(&format!("key `{key}`")), "{err}");
        assert!(err.contains(words), "{err}");
    }
    // The same mistakes made with --set over a valid point light (line 2 is its `position`).
    let point = "[[lights]]\nposition = [0.0, 1.0, 0.0]\n";
    let sets: &[(&[&str], &str, &str)] = &[
        (&["lights[0].kind=\"sport\""], "kind", "unknown variant `sport`"),
        (&["lights[0].kind=\"directional\""], "position", "directional light takes no `position`"),
        (&["lights[0].direction=[0.0, -1.0, 0.0]"], "direction", "point light takes no `direction`"),
        (&["lights[0].kind=\"spot\""], "direction", "needs a `direction"),
        (&["lights[0].kind=\"spot\"", "lights[0].direction=[0.0, 0.0, 0.0]"], "direction", "non-zero"),
        (
            &["lights[0].kind=\"spot\"", "lights[0].direction=[0.0, -1.0, 0.0]", "lights[0].inner_cone_deg=50.0"],
            "inner_cone_deg",
            "inner ≤ outer",
        ),
        (
            &["lights[0].kind=\"spot\"", "lights[0].direction=[0.0, -1.0, 0.0]", "lights[0].outer_cone_deg=0.0"],
            "outer_cone_deg",
            "(0, 90]",
        ),
    ];
    for (overrides, key, words) in sets {
        let args: Vec<&str> = overrides.iter().flat_map(|o| ["--set", *o]).collect();
        let (err, path) = render_fails(point, &args);
        assert!(
            err.contains(&format!("{}:", path.display())) && err.contains(&format!("key `lights[0].{key}`")),
            "{overrides:?}: {err}"
        );
        assert!(err.contains(words), "{overrides:?}: {err}");
    }
}

#[test]
fn negative_parameter_names_the_key() {
    let (err, _) = render_fails("[[objects]]\nmesh = \"sphere\"\nmaterial = { roughness = -0.5 }\n", &[]);
    assert!(err.contains("objects[0].material.roughness"), "{err}");
    let (err, _) = render_fails("[[lights]]\nintensity = -3.0\n", &[]);
    assert!(err.contains("lights[0].intensity") && err.contains("≥ 0"), "{err}");
}

#[test]
fn wrong_type_names_the_key() {
    let (err, path) = render_fails("[camera]\n\nfov_y_deg = \"wide\"\n", &[]);
    assert!(err.contains(&format!("{}:3: key `camera.fov_y_deg`", path.display())), "{err}");
}

#[test]
fn missing_material_file_names_it_and_the_object() {
    let (err, _) = render_fails("[[objects]]\nmesh = \"sphere\"\nmaterial = \"materials/nope.toml\"\n", &[]);
    assert!(err.contains("objects[0].material") && err.contains("nope.toml") && err.contains("not found"), "{err}");
}

#[test]
fn broken_material_file_names_its_line() {
    let dir = tempfile::tempdir().unwrap().keep();
    std::fs::write(dir.join("m.toml"), "albedo = [1.0, 0.5, 0.2]\nmetallic = 1.5\n").unwrap();
    std::fs::write(dir.join("s.toml"), "[[objects]]\nmaterial = \"m.toml\"\n").unwrap();
    let o = kiln(&["render", "s.toml", "--out", "out"], &dir);
    let err = stderr(&o);
    assert!(!o.status.success());
    assert!(err.contains("m.toml:2: key `metallic`: must be in [0, 1], got 1.5"), "{err}");
}

#[test]
fn missing_texture_names_the_map() {
    let (err, _) = render_fails("[[objects]]\nmaterial = { albedo_map = \"textures/missing.png\" }\n", &[]);
    assert!(err.contains("missing.png"), "{err}");
}

#[test]
fn bad_override_names_the_key() {
    let (err, _) = render_fails("[[lights]]\n", &["--set", "lights[3].intensity=1.0"]);
    assert!(err.contains("lights[3].intensity") && err.contains("out of range"), "{err}");
    let (err, _) = render_fails("", &["--set", "post.exposure_ev=inf"]);
    assert!(err.contains("post.exposure_ev"), "{err}");
}

#[test]
fn no_adapter_fails_with_install_advice() {
    // No Metal adapter exists on Linux: the same path as a machine without any driver.
    let out = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_kiln"))
        .args(["render", "--out", out.path().to_str().unwrap(), "--size", "8x8"])
        .env("WGPU_BACKEND", "metal")
        .current_dir(support::repo())
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("no GPU adapter found") && err.contains("mesa-vulkan-drivers"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn broken_shader_names_file_line_and_column() {
    let dir = support::shader_copy();
    let brdf = dir.path().join("brdf.wgsl");
    let text = std::fs::read_to_string(&brdf).unwrap();
    let line = text.lines().position(|l| l.contains("fn d_seed")).unwrap() + 1;
    let broken: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| if i + 1 == line + 2 { format!("    let oops = vec3f(1.0, 2.0) + {l}") } else { l.to_string() })
        .collect();
    std::fs::write(&brdf, broken.join("\n")).unwrap();
    let out = tempfile::tempdir().unwrap();
    let o = kiln(
        &["--shaders", dir.path().to_str().unwrap(), "render", "--out", out.path().to_str().unwrap(), "--size", "8x8"],
        &support::repo(),
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains(&format!("brdf.wgsl:{}:", line + 2)), "expected brdf.wgsl:{}: in {err}", line + 2);
    assert!(err.contains('^'), "the diagnostic shows the source line with a caret: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn set_reaches_post_settings() {
    let out = tempfile::tempdir().unwrap();
    let o = kiln(
        &[
            "render",
            "--out",
            out.path().to_str().unwrap(),
            "--size",
            "64x36",
            "--set",
            "post.bloom.blur_passes=8",
            "--set",
            "post.bloom.keep_iterations=true",
        ],
        &support::repo(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(out.path().join("settings.toml")).unwrap();
    assert!(text.contains("blur_passes = 8"), "{text}");
    let r = report(out.path());
    let names: Vec<&str> = r["targets"].as_array().unwrap().iter().map(|t| t["name"].as_str().unwrap()).collect();
    assert!(names.contains(&"bloom_blur_v7") && !names.contains(&"bloom_blur_v8"), "{names:?}");
    let (err, _) = render_fails("", &["--set", "post.bloom.blur_passes=40"]);
    assert!(err.contains("post.bloom.blur_passes") && err.contains("[0, 32]"), "{err}");
}

#[test]
fn settings_of_the_embedded_scene_render_from_any_folder() {
    // Rendered from a folder without the repository's files: the maps come from the embedded
    // copies, and settings.toml must name them so that it resolves from its own folder.
    let first = tempfile::tempdir().unwrap();
    let o = kiln(&["render", "--out", first.path().to_str().unwrap(), "--size", "48x27"], Path::new("/"));
    assert!(o.status.success(), "{}", stderr(&o));
    let settings = first.path().join("settings.toml");
    assert!(std::fs::read_to_string(&settings).unwrap().contains("\"builtin:assets/textures/tiles_albedo.png\""));
    let second = tempfile::tempdir().unwrap();
    let o = kiln(&["render", settings.to_str().unwrap(), "--out", second.path().to_str().unwrap()], second.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(read_exr(&first.path().join("scene.exr")).unwrap(), read_exr(&second.path().join("scene.exr")).unwrap());
}

#[test]
fn render_draws_a_gltf_model_with_its_materials_and_reports_material_warnings() {
    let dir = tempfile::tempdir().unwrap();
    let cube = support::repo().join("assets/models/textured_cube.gltf");
    let scene = format!(
        "[camera]\nposition = [3.0, 2.0, 4.0]\n[[lights]]\nposition = [2.0, 3.0, 3.0]\nintensity = 30.0\n\
         [[objects]]\nmesh = {:?}\n[[objects]]\nmesh = \"sphere\"\ntranslation = [2.0, 0.0, 0.0]\n\
         material = {{ metallic = 0.5 }}\n",
        cube.display().to_string()
    );
    std::fs::write(dir.path().join("s.toml"), scene).unwrap();
    let o = kiln(&["render", "s.toml", "--out", "out", "--size", "48x32"], dir.path());
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("warning: material `objects[1]`: metallic = 0.5 is neither near 0 nor near 1"), "{err}");
    let r = report(&dir.path().join("out"));
    let warnings = r["material_warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 1, "the cube's own material is clean: {warnings:?}");
    // The settings file keeps the model's own materials (no `material` key written for it).
    let settings = std::fs::read_to_string(dir.path().join("out/settings.toml")).unwrap();
    let desc: toml::Table = toml::from_str(&settings).unwrap();
    assert!(desc["objects"][0].get("material").is_none(), "{settings}");
}

/// Every pass of the frame, in frame order.
fn pass_names() -> Vec<&'static str> {
    kiln::render::PassId::ALL.iter().map(|id| id.name()).collect()
}

#[test]
fn render_takes_the_environment_map_and_its_rotation_from_set() {
    let out = tempfile::tempdir().unwrap();
    let o = kiln(
        &[
            "render",
            "--out",
            out.path().to_str().unwrap(),
            "--size",
            "48x32",
            "--set",
            "environment.map=builtin:environments/park.exr",
            "--set",
            "environment.rotation_deg=90",
        ],
        &support::repo(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let r = report(out.path());
    assert_eq!(r["environment"]["map"], "assets/environments/park.exr", "{}", r["environment"]);
    let settings = std::fs::read_to_string(out.path().join("settings.toml")).unwrap();
    assert!(settings.contains("rotation_deg = 90"), "{settings}");
    assert!(settings.contains("environments/park.exr"), "{settings}");
}

#[test]
fn a_user_pass_bundle_renders_the_same_image_again() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(support::repo().join("tests/shaders/gain.wgsl"), dir.path().join("gain.wgsl")).unwrap();
    let scene = "[[objects]]\nmesh = \"sphere\"\n[[lights]]\nposition = [2.0, 2.0, 3.0]\n\
                 [[post.passes]]\nshader = \"builtin:shaders/user/vignette.wgsl\"\n\
                 [[post.passes]]\nshader = \"gain.wgsl\"\n";
    std::fs::write(dir.path().join("scene.toml"), scene).unwrap();
    let first = dir.path().join("first");
    let o = kiln(
        &[
            "render",
            "scene.toml",
            "--out",
            first.to_str().unwrap(),
            "--size",
            "48x32",
            "--buffers",
            "--set",
            "post.passes[0].params.strength=0.9",
            "--set",
            "post.passes[1].params.gain=1.5",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let settings = std::fs::read_to_string(first.join("settings.toml")).unwrap();
    assert!(settings.contains("strength = 0.9") && settings.contains("gain = 1.5"), "{settings}");
    // The defaults are written too, so the bundle does not depend on the file's @default.
    assert!(settings.contains("radius = 0.45"), "{settings}");
    assert!(settings.contains("[provenance.user_shader_fnv1a64]"), "{settings}");
    assert!(first.join("buffers/vignette.exr").is_file() && first.join("buffers/gain.exr").is_file());
    let names: Vec<String> =
        report(&first)["passes"].as_array().unwrap().iter().map(|p| p["name"].as_str().unwrap().to_string()).collect();
    assert!(names.contains(&"vignette".to_string()) && names.contains(&"gain".to_string()), "{names:?}");

    let second = dir.path().join("second");
    let o = kiln(
        &["render", first.join("settings.toml").to_str().unwrap(), "--out", second.to_str().unwrap()],
        Path::new("/"),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let (a, b) = (read_exr(&first.join("final.exr")).unwrap(), read_exr(&second.join("final.exr")).unwrap());
    assert_eq!(a.texels, b.texels, "same adapter, same inputs: bit-exact");
}

#[test]
fn a_broken_user_pass_fails_the_render_with_its_file_and_line() {
    let dir = tempfile::tempdir().unwrap().keep();
    std::fs::write(dir.join("pass.wgsl"), "fn post(in: PostInput) -> vec4f {\n    return in.color *;\n}\n").unwrap();
    let (err, _) = render_fails_in(&dir, "[[post.passes]]\nshader = \"pass.wgsl\"\n", &[]);
    assert!(err.contains("pass.wgsl:2:"), "{err}");
}

#[test]
fn check_validates_user_post_passes() {
    let o = kiln(&["check", "shaders/user/vignette.wgsl", "shaders/user/sharpen.wgsl"], &support::repo());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("a post pass with 4 param(s)"), "{}", stderr(&o));
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.wgsl");
    std::fs::write(&bad, "struct Params {\n    /// @range(0, 1) @default(3)\n    x: f32,\n}\nfn post(in: PostInput) -> vec4f { return in.color * params.x; }\n").unwrap();
    let o = kiln(&["check", bad.to_str().unwrap()], &support::repo());
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("bad.wgsl:2") && out.contains("outside @range(0, 1)"), "{out}");
}

#[test]
fn check_of_a_folder_checks_each_file_by_what_it_is_with_one_line_each_and_a_total() {
    let o = kiln(&["check", "shaders"], &support::repo());
    let err = stderr(&o);
    assert!(o.status.success(), "{err}{}", String::from_utf8_lossy(&o.stdout));
    let shaders = std::fs::read_dir(support::repo().join("shaders")).unwrap().count();
    let ok_lines = err.lines().filter(|l| l.starts_with("shaders/") || l.starts_with("shaders\\")).count();
    assert!(ok_lines >= shaders - 1, "one line per file of shaders/ and shaders/user/:\n{err}");
    assert!(err.contains("shaders/user/vignette.wgsl: a post pass"), "user/ is checked as user shaders:\n{err}");
    assert!(err.lines().last().is_some_and(|l| l.ends_with("file(s) ok")), "{err}");

    let o = kiln(&["check", "materials"], &support::repo());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("materials/gold.toml: a material (gold)"), "{}", stderr(&o));

    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), "[[objects]]\nmesh = \"sphere\"\n").unwrap();
    std::fs::write(dir.path().join("bad.toml"), "name = \"bad\"\nroughness = 3.0\n").unwrap();
    let o = kiln(&["check", "."], dir.path());
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("bad.toml:2") && out.contains("roughness"), "the material's error names its line:\n{out}");
    assert!(stderr(&o).contains("scene.toml: a scene with 1 object(s)"), "{}", stderr(&o));
    assert!(stderr(&o).contains("1 problem(s) in 2 file(s)"), "{}", stderr(&o));
}

#[test]
fn new_pass_writes_a_template_that_renders_and_never_overwrites() {
    let dir = tempfile::tempdir().unwrap();
    let o = kiln(&["new", "pass", "glow", "--dir", "."], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(dir.path().join("glow.wgsl")).unwrap();
    assert!(text.contains("fn post(in: PostInput) -> vec4f") && text.starts_with("// glow.wgsl"), "{text}");
    std::fs::write(
        dir.path().join("scene.toml"),
        "[[objects]]\nmesh = \"sphere\"\n[[post.passes]]\nshader = \"glow.wgsl\"\nparams = { gain = 2.0 }\n",
    )
    .unwrap();
    let o = kiln(&["render", "scene.toml", "--out", "out", "--size", "16x16"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("glow"));
    let o = kiln(&["new", "pass", "glow", "--dir", "."], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("already exists"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(dir.path().join("glow.wgsl")).unwrap(), text, "the file is untouched");
}

#[test]
fn new_takes_a_path_as_cargo_new_does_and_keeps_the_names_rule() {
    let dir = tempfile::tempdir().unwrap();
    let o = kiln(&["new", "pass", "effects/glow.wgsl"], dir.path());
    assert!(o.status.success(), "{}", support::output_text(&o));
    let written = std::fs::read_to_string(dir.path().join("effects/glow.wgsl")).unwrap();
    assert!(written.contains("glow"), "the template names the pass by the file's stem");
    let o = kiln(&["new", "material", "shaders/stripes"], dir.path());
    assert!(o.status.success(), "{}", support::output_text(&o));
    assert!(dir.path().join("shaders/stripes.wgsl").is_file(), "the .wgsl extension is added");
    let o = kiln(&["new", "pass", "effects/2-bad.wgsl"], dir.path());
    assert!(!o.status.success());
    let text = support::output_text(&o);
    assert!(text.contains("`2-bad`") && text.contains("letters, digits and `_`"), "{text}");
    assert!(!dir.path().join("effects/2-bad.wgsl").exists(), "nothing is written for a bad name");
}

#[test]
fn new_material_writes_a_template_that_renders() {
    let dir = tempfile::tempdir().unwrap();
    let o = kiln(&["new", "material", "stripes", "--dir", "."], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(
        dir.path().join("scene.toml"),
        "[[lights]]\nposition = [2.0, 2.0, 3.0]\n[[objects]]\nmesh = \"sphere\"\n\
         material = { shader = \"stripes.wgsl\", params = { stripes = 4.0 } }\n",
    )
    .unwrap();
    let o = kiln(&["render", "scene.toml", "--out", "out", "--size", "16x16"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let settings = std::fs::read_to_string(dir.path().join("out/settings.toml")).unwrap();
    assert!(settings.contains("shader = \"../stripes.wgsl\"") && settings.contains("stripes = 4.0"), "{settings}");
    assert!(settings.contains("\"material:objects[0]\" = "), "the material's shader hash is recorded: {settings}");
    let o = kiln(&["check", "stripes.wgsl"], dir.path());
    assert!(o.status.success() && stderr(&o).contains("a material with 2 param(s)"), "{}", stderr(&o));
}

/// The share of texels the model covers (scene.exr's alpha is coverage).
fn coverage(dir: &Path) -> f64 {
    let img = read_exr(&dir.join("scene.exr")).unwrap();
    img.texels.iter().filter(|t| t[3] > 0.5).count() as f64 / img.texels.len() as f64
}

#[test]
fn a_model_renders_on_its_own_framed_by_its_bounds_at_any_scale() {
    let dir = tempfile::tempdir().unwrap();
    let model = support::kilometre_cube(dir.path());
    let o = kiln(&["render", model.to_str().unwrap(), "--out", "out", "--size", "96x64"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let c = coverage(&dir.path().join("out"));
    assert!(c > 0.05, "the model covers {:.1}% of the image", c * 100.0);
    // The framing is recorded: settings.toml renders the same image without framing again.
    let settings = std::fs::read_to_string(dir.path().join("out/settings.toml")).unwrap();
    assert!(settings.contains("frame = false") && settings.contains("view = \"three_quarter\""), "{settings}");
    let o = kiln(&["render", "out/settings.toml", "--out", "again"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let a = read_exr(&dir.path().join("out/scene.exr")).unwrap();
    let b = read_exr(&dir.path().join("again/scene.exr")).unwrap();
    assert_eq!(a.texels, b.texels, "the recorded framing reproduces the render");
    // Every named side frames it too.
    for view in ["front", "top", "left"] {
        let out = format!("out_{view}");
        let o =
            kiln(&["render", model.to_str().unwrap(), "--out", &out, "--size", "64x64", "--camera", view], dir.path());
        assert!(o.status.success(), "{view}: {}", stderr(&o));
        let c = coverage(&dir.path().join(&out));
        assert!(c > 0.05, "{view}: the model covers {:.1}%", c * 100.0);
    }
    // From the front, a cube fills the middle of the image symmetrically.
    let front = read_exr(&dir.path().join("out_front/scene.exr")).unwrap();
    assert!(front.get(32, 32)[3] > 0.5 && front.get(1, 1)[3] < 0.5);
}

#[test]
fn a_scene_without_framing_misses_the_same_model() {
    // What the framing fixes: the default camera (4 m from the origin, far plane 100 m) sees
    // nothing of a model 1000 units across placed 3 km away.
    let dir = tempfile::tempdir().unwrap();
    support::kilometre_cube(dir.path());
    std::fs::write(dir.path().join("scene.toml"), "[[objects]]\nmesh = \"big_cube.gltf\"\n").unwrap();
    let o = kiln(&["render", "scene.toml", "--out", "plain", "--size", "64x64"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(coverage(&dir.path().join("plain")), 0.0);
    let o =
        kiln(&["render", "scene.toml", "--out", "framed", "--size", "64x64", "--set", "camera.frame=true"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(coverage(&dir.path().join("framed")) > 0.05, "[camera] frame = true frames a scene file too");
}

#[test]
fn an_unknown_camera_view_is_refused_with_the_choices() {
    let o = kiln(&["render", "--out", "x", "--camera", "diagonal"], &support::repo());
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("diagonal") && e.contains("three-quarter"), "{e}");
}

#[test]
fn the_gpu_budget_is_set_on_the_command_line() {
    // 256×256 needs several MiB of targets; a 1 MiB budget refuses it before anything is made.
    let dir = tempfile::tempdir().unwrap();
    let o = kiln(&["render", "--out", "out", "--size", "256x256", "--gpu-budget", "1MiB"], dir.path());
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("over the memory budget of 1.0 MiB") && err.contains("--gpu-budget"), "{err}");
    assert!(!dir.path().join("out").exists(), "nothing is written");
    let o = kiln(&["render", "--out", "out", "--gpu-budget", "lots"], dir.path());
    assert_eq!(o.status.code(), Some(2), "a bad size is a usage error");
    assert!(stderr(&o).contains("`lots`"), "{}", stderr(&o));
}

#[test]
fn a_gltf_whose_accessors_exceed_the_memory_limit_is_refused_before_they_are_read() {
    // A sparse accessor of 400 million VEC3 floats (zeros but one) takes its size from `count`:
    // 4.8 GB from a few bytes of JSON, over the default 4 GiB limit.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("huge.gltf"),
        r#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
           "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
           "buffers":[{"byteLength":16,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAAAAAA=="}],
           "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":4},{"buffer":0,"byteOffset":4,"byteLength":12}],
           "accessors":[{"componentType":5126,"count":400000000,"type":"VEC3","min":[0,0,0],"max":[1,1,1],
             "sparse":{"count":1,"indices":{"bufferView":0,"componentType":5125},"values":{"bufferView":1}}}]}"#,
    )
    .unwrap();
    let (err, _) = render_fails_in(dir.path(), "[[objects]]\nmesh = \"huge.gltf\"\n", &[]);
    assert!(err.contains("huge.gltf") && err.contains("accessors add up to"), "{err}");
    assert!(err.contains("over the memory limit of 4.0 GiB") && err.contains("--memory-limit"), "{err}");
}

#[test]
fn a_map_over_the_memory_limit_is_refused_with_its_name() {
    let dir = tempfile::tempdir().unwrap();
    let scene = "[[objects]]\nmesh = \"sphere\"\nmaterial = \"builtin:materials/worn_tiles.toml\"\n";
    let (err, _) = render_fails_in(dir.path(), scene, &["--memory-limit", "1MiB"]);
    assert!(err.contains("tiles_") && err.contains("over the memory limit of 1.0 MiB"), "{err}");
}

#[test]
fn a_frame_over_the_memory_budget_fails_clearly_before_anything_is_made() {
    // 16384² with 4× MSAA in rgba32_float: 16 GiB for the multisampled target alone. On a
    // software driver such an allocation can be killed by the OS before any error scope reports.
    let dir = tempfile::tempdir().unwrap();
    let o = kiln(
        &[
            "render",
            "--out",
            "out",
            "--size",
            "16384x16384",
            "--set",
            "render.msaa=4",
            "--set",
            "render.hdr_format=rgba32_float",
        ],
        dir.path(),
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("memory budget") && err.contains("scene_hdr_msaa") && err.contains("16384×16384"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!dir.path().join("out").exists(), "nothing is written");
}

/// The killed writer's side of the test below: it writes and then waits to be killed.
fn write_until_killed(path: &Path, marker: &Path) -> ! {
    let _ = kiln::atomic_file::write_with(path, |w| {
        use std::io::Write;
        w.write_all(b"the new scene, written but never renamed")?;
        w.flush()?;
        std::fs::write(marker, "")?;
        std::thread::sleep(std::time::Duration::from_secs(60));
        Ok(())
    });
    std::process::exit(3)
}

#[test]
fn a_process_killed_between_write_and_rename_leaves_the_old_file_intact() {
    // This test runs itself again in a child process, which is the writer that gets killed.
    if let (Ok(path), Ok(marker)) = (std::env::var("KILN_KILLED_WRITER"), std::env::var("KILN_KILLED_MARKER")) {
        write_until_killed(Path::new(&path), Path::new(&marker));
    }
    let dir = tempfile::tempdir().unwrap();
    let (path, marker) = (dir.path().join("scene.toml"), dir.path().join("written"));
    std::fs::write(&path, "the saved scene").unwrap();
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["a_process_killed_between_write_and_rename_leaves_the_old_file_intact", "--exact", "--nocapture"])
        .env("KILN_KILLED_WRITER", &path)
        .env("KILN_KILLED_MARKER", &marker)
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while !marker.exists() {
        assert!(started.elapsed().as_secs() < 60, "the writer never wrote");
        assert!(child.try_wait().unwrap().is_none(), "the writer ended before it was killed");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let temporaries = || -> Vec<PathBuf> {
        std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with(".kiln-"))
            .collect()
    };
    assert_eq!(temporaries().len(), 1, "the new bytes are in a temporary beside the file");
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "the saved scene", "the old file is intact");
    // The next save succeeds beside the leftover temporary (which the file watcher ignores).
    kiln::atomic_file::write(&path, "saved again").unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "saved again");
}

#[test]
fn an_export_into_a_folder_of_other_files_touches_only_the_bundles_own() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir_all(out.join("buffers")).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    std::fs::write(out.join("buffers/sketch.exr"), "also mine").unwrap();
    let o = kiln(&["render", "--out", out.to_str().unwrap(), "--size", "32x24", "--buffers"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("final.png").is_file() && out.join("buffers").read_dir().unwrap().count() > 1);
    assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    assert_eq!(std::fs::read_to_string(out.join("buffers/sketch.exr")).unwrap(), "also mine");
}

#[test]
fn printing_into_a_closed_pipe_ends_quietly_not_in_a_panic() {
    // `kiln render … | head -c 0`: the reader is gone before kiln prints its summary.
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_kiln"))
        .args(["render", "--out", "out", "--size", "16x16"])
        .current_dir(dir.path())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert!(!err.contains("panicked"), "{err}");
    assert!(dir.path().join("out/final.png").is_file(), "the bundle is written before the summary: {err}");
}

#[test]
fn a_pipeline_the_gpu_refuses_fails_the_render_naming_its_pass_and_writes_nothing() {
    // Valid WGSL whose tone-map pipeline names an entry point that is gone: naga accepts the
    // module and only wgpu refuses the pipeline. Before every pipeline was made inside an error
    // scope, such a refusal was logged and the render went on to exit 0.
    let shaders = support::shader_copy();
    let tonemap = shaders.path().join("tonemap.wgsl");
    let text = std::fs::read_to_string(&tonemap).unwrap();
    std::fs::write(&tonemap, text.replacen("fn fs_main(", "fn fs_main_renamed(", 1)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let o =
        kiln(&["--shaders", shaders.path().to_str().unwrap(), "render", "--size", "32x24", "--out", "out"], dir.path());
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "stderr: {err}");
    assert!(err.contains("tonemap") && err.contains("fs_main"), "the error names the pass and what is wrong: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!dir.path().join("out").exists(), "a failed render writes nothing");
}
