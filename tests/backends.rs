//! Every backend Kiln claims draws what Vulkan draws: a set of feature scenes rendered on
//! Vulkan and on GL (Mesa's llvmpipe through EGL on a machine without a GPU) must match within
//! FLIP 0.01 of the display image, or be refused by name. A backend that is not present fails
//! the test with what to install: it never passes in silence.

mod support;

use kiln::render::{GpuContext, Renderer};
use kiln::scene::Scene;
use kiln::settings::DebugView;

/// The bound on the mean FLIP of `final` between a backend and Vulkan. Both run the same WGSL
/// through different compilers (SPIR-V against GLSL) on the same rasteriser, so what differs is
/// rounding and the order of operations; a missing feature (a black environment, a lost seam
/// filter, an unrendered target) costs 0.02 to 0.1 on these scenes.
const MAX_FLIP: f32 = 0.01;

const SIZE: (u32, u32) = (48, 32);

/// A glTF with textures of its own: Kiln's test model with a base-colour and a normal map,
/// written by `kiln export-model` into `dir` (the .gltf, its buffer and its images).
fn textured_gltf(dir: &std::path::Path) -> std::path::PathBuf {
    let repo = support::repo();
    std::fs::copy(repo.join("assets/models/two_nodes.gltf"), dir.join("two_nodes.gltf")).unwrap();
    for map in ["tiles_albedo.png", "tiles_normal.png"] {
        std::fs::copy(repo.join("assets/textures").join(map), dir.join(map)).unwrap();
    }
    let scene = dir.join("scene.toml");
    let text = "[[objects]]\nmesh = \"two_nodes.gltf\"\n[objects.materials.red]\nalbedo_map = \"tiles_albedo.png\"\n\
                normal_map = \"tiles_normal.png\"\nuv_scale = [2.0, 2.0]\n";
    std::fs::write(&scene, text).unwrap();
    let scene = Scene::load(Some(&scene), &[]).unwrap_or_else(|e| panic!("{e}"));
    let out = dir.join("out").join("textured.gltf");
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    let written = kiln::export::model::export_model(&scene, 0, &out).unwrap_or_else(|e| panic!("{e}"));
    let images = written.files.iter().filter(|f| f.extension().is_some_and(|e| e == "png")).count();
    assert_eq!(images, 2, "the exported model carries its two maps as images: {:?}", written.files);
    out
}

/// (name, scene text, overrides): each a feature of the frame, drawn small.
fn feature_scenes(textured: &std::path::Path) -> Vec<(String, String, Vec<String>)> {
    let lit = "[[lights]]\nposition = [2.0, 2.0, 3.0]\nintensity = 20.0\n";
    let sphere = "[[objects]]\nmesh = \"sphere\"\nmaterial = { albedo = [0.8, 0.3, 0.2], roughness = 0.5 }\n";
    let map = "[environment]\nmap = \"builtin:environments/studio.exr\"\n[render]\nenvironment_size = 32\n";
    let metals = "[[objects]]\nmesh = \"sphere\"\ntranslation = [-0.6, 0.0, 0.0]\nscale = 0.55\n\
                  material = { albedo = [0.95, 0.95, 0.95], roughness = 0.0, metallic = 1.0 }\n\
                  [[objects]]\nmesh = \"sphere\"\ntranslation = [0.6, 0.0, 0.0]\nscale = 0.55\n\
                  material = { albedo = [0.9, 0.6, 0.3], roughness = 0.6, metallic = 1.0 }\n";
    // A small bright sphere (the shafts' emitter) half behind a cube, beside a lit sphere: bloom
    // spreads its glow and the shafts streak past the cube's edge.
    let emitter = "[[objects]]\nmesh = \"sphere\"\nscale = 0.3\ntranslation = [0.3, 0.2, -1.0]\nemitter = true\n\
                   material = { albedo = [0.0, 0.0, 0.0], emissive = [40.0, 30.0, 20.0] }\n\
                   [[objects]]\nmesh = \"cube\"\ntranslation = [0.0, 0.0, 0.0]\nscale = 0.35\n\
                   [[objects]]\nmesh = \"sphere\"\nscale = 0.4\ntranslation = [-0.8, -0.2, 0.0]\n";
    let none: Vec<String> = Vec::new();
    let mut scenes = vec![
        ("default scene".to_string(), String::new(), none.clone()),
        ("mirror and rough metal under a map".into(), format!("{map}{metals}"), none.clone()),
        ("blurred background".into(), format!("{map}{metals}"), vec!["environment.background=\"blurred\"".into()]),
        (
            "irradiance by convolution".into(),
            format!("{map}{sphere}"),
            vec!["render.irradiance=\"convolution\"".into()],
        ),
        (
            "gaussian bloom".into(),
            format!("{lit}{emitter}"),
            vec!["post.bloom.enabled=true".into(), "post.bloom.method=\"gaussian\"".into()],
        ),
        (
            "pyramid bloom".into(),
            format!("{lit}{emitter}"),
            vec!["post.bloom.enabled=true".into(), "post.bloom.method=\"pyramid\"".into()],
        ),
        ("sun shafts".into(), format!("{lit}{emitter}"), vec!["post.shafts.enabled=true".into()]),
        (
            "mapped material".into(),
            format!("{lit}[[objects]]\nmesh = \"sphere\"\nmaterial = \"materials/worn_tiles.toml\"\n"),
            none.clone(),
        ),
        (
            "user material".into(),
            format!("{lit}[[objects]]\nmesh = \"sphere\"\nmaterial = \"materials/checker.toml\"\n"),
            none.clone(),
        ),
        (
            "user passes, one reading view_depth".into(),
            format!(
                "{lit}{sphere}[[post.passes]]\nshader = \"builtin:shaders/user/vignette.wgsl\"\n\
                 [[post.passes]]\nshader = \"builtin:shaders/user/depth_fog.wgsl\"\n"
            ),
            none.clone(),
        ),
        ("msaa 4".into(), format!("{lit}{metals}"), vec!["render.msaa=4".into()]),
        ("rgba32_float".into(), format!("{lit}{sphere}"), vec!["render.hdr_format=\"rgba32_float\"".into()]),
        (
            "textured glTF".into(),
            format!(
                "[camera]\nposition = [6.0, 1.2, -0.3]\ntarget = [1.0, 1.2, -0.3]\nfov_y_deg = 40.0\n\
                 [[lights]]\nposition = [4.0, 2.0, 1.0]\nintensity = 30.0\n[[objects]]\nmesh = \"{}\"\n",
                textured.display().to_string().replace('\\', "/")
            ),
            none.clone(),
        ),
    ];
    // Maps give every material view something to show, a glowing sphere the emissive one, and
    // the environment map its own two.
    let views = format!(
        "{map}{lit}[[objects]]\nmesh = \"sphere\"\nmaterial = \"materials/worn_tiles.toml\"\n\
         [[objects]]\nmesh = \"sphere\"\nscale = 0.3\ntranslation = [0.8, 0.5, 0.5]\n\
         material = {{ albedo = [0.2, 0.2, 0.2], emissive = [2.0, 1.0, 0.5] }}\n"
    );
    for view in DebugView::ALL.into_iter().filter(|v| v.is_on()) {
        let set = format!("render.debug_view=\"{}\"", view.name());
        scenes.push((format!("debug view {}", view.name()), views.clone(), vec![set]));
    }
    scenes
}

fn load(text: &str, overrides: &[String]) -> Scene {
    let overrides: Vec<&str> = overrides.iter().map(String::as_str).collect();
    if text.is_empty() {
        let parsed: Vec<kiln::toml_doc::Override> = overrides.iter().map(|s| s.parse().expect("override")).collect();
        return Scene::load(None, &parsed).expect("the default scene loads");
    }
    support::scene_with(text, &overrides)
}

fn display(renderer: &mut Renderer, scene: &Scene) -> Result<image::RgbaImage, String> {
    let frame = renderer.render(scene, SIZE.0, SIZE.1).map_err(|e| e.to_string())?;
    let image =
        renderer.read_target(frame.target("final").expect("every frame has final")).map_err(|e| e.to_string())?;
    Ok(support::to_rgba8(&image))
}

#[test]
fn gl_draws_every_feature_scene_as_vulkan_does() {
    let vulkan = GpuContext::new_headless_on(wgpu::Backends::VULKAN)
        .unwrap_or_else(|e| panic!("the Vulkan backend is not present: {e}"));
    let gl = GpuContext::new_headless_on(wgpu::Backends::GL).unwrap_or_else(|e| {
        panic!(
            "the GL backend is not present, so GL parity cannot be checked: {e}. On Debian, Mesa's EGL and \
             llvmpipe come with `apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri` (scripts/test.sh installs them)"
        )
    });
    assert_eq!(gl.adapter_info.backend, wgpu::Backend::Gl, "{}", gl.adapter_description());
    let mut on_vulkan = Renderer::new(vulkan, support::shaders()).expect("a renderer on Vulkan");
    let mut on_gl = Renderer::new(gl, support::shaders()).expect("a renderer on GL");
    let mut table = Vec::new();
    let mut failures = Vec::new();
    let dir = tempfile::tempdir().unwrap();
    let textured = textured_gltf(dir.path());
    for (name, text, overrides) in feature_scenes(&textured) {
        let scene = load(&text, &overrides);
        let reference = display(&mut on_vulkan, &scene).unwrap_or_else(|e| panic!("{name} fails on Vulkan: {e}"));
        // A scene that draws nothing would match on any backend: each must show its feature.
        let mut colours: Vec<[u8; 4]> = reference.pixels().map(|p| p.0).collect();
        colours.sort();
        colours.dedup();
        assert!(colours.len() >= 2, "{name} shows {} colour on Vulkan: it draws nothing to compare", colours.len());
        // A feature set by overrides must change the picture, or the comparison proves nothing
        // of it (rgba32_float's point is its refusal, and its display image may equal f16's).
        if !overrides.is_empty() && name != "rgba32_float" {
            let without = display(&mut on_vulkan, &load(&text, &[])).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_ne!(reference, without, "{name}: its overrides change nothing on Vulkan");
        }
        match display(&mut on_gl, &scene) {
            Ok(image) => {
                let flip = support::flip_mean(&reference, &image);
                table.push(format!("{name:<40} FLIP {flip:.5}"));
                if !(flip <= MAX_FLIP) {
                    failures.push(format!("{name}: FLIP {flip:.4} against Vulkan (bound {MAX_FLIP})"));
                }
            }
            // The one refusal GL is allowed, by name and with what to use instead (README,
            // "Backends").
            Err(e)
                if name == "rgba32_float"
                    && e.contains("render.hdr_format = Rgba32Float")
                    && e.contains("rgba16_float") =>
            {
                table.push(format!("{name:<40} refused: {e}"));
            }
            Err(e) => failures.push(format!("{name}: GL refused it: {e}")),
        }
    }
    eprintln!("GL against Vulkan, {}×{}:\n{}", SIZE.0, SIZE.1, table.join("\n"));
    assert!(failures.is_empty(), "GL differs from Vulkan:\n{}", failures.join("\n"));
}

#[test]
fn kiln_info_lists_each_backend_with_what_kiln_refuses_there() {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_kiln")).args(["info", "--json"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let adapters: serde_json::Value = serde_json::from_slice(&o.stdout).expect("kiln info --json prints JSON");
    let gl = GpuContext::new_headless_on(wgpu::Backends::GL).expect("the GL backend (see the parity test)");
    // Each backend's adapter in the listing; for GL, the one a GL render runs on, by name.
    let of = |backend: &str, name: Option<&str>| {
        let listed = adapters.as_array().unwrap().iter();
        let mut matching = listed.filter(|a| a["backend"] == backend && name.is_none_or(|n| a["name"] == n));
        matching
            .next()
            .cloned()
            .unwrap_or_else(|| panic!("kiln info lists no {backend} adapter {name:?}: {adapters:#}"))
    };
    let (vulkan, listed_gl) = (of("Vulkan", None), of("Gl", Some(gl.adapter_info.name.as_str())));
    let refusals = |a: &serde_json::Value| {
        a["refusals"].as_array().unwrap().iter().map(|r| r.as_str().unwrap().to_string()).collect::<Vec<_>>()
    };
    let gl_refusals = refusals(&listed_gl);
    // What Mesa 22.3's drivers can do, measured on them: lavapipe everything Kiln asks, llvmpipe's
    // GL no 32-bit float target. Another driver answers for itself, through the report below.
    let mesa = |a: &serde_json::Value| a["name"].as_str().is_some_and(|n| n.starts_with("llvmpipe"));
    if mesa(&vulkan) {
        assert!(refusals(&vulkan).is_empty(), "lavapipe can do everything Kiln asks: {:?}", refusals(&vulkan));
    }
    if mesa(&listed_gl) {
        assert!(
            gl_refusals.iter().any(|r| r.contains("rgba32_float") && r.contains("use rgba16_float")),
            "{gl_refusals:?}"
        );
        assert!(gl_refusals.iter().any(|r| r.starts_with("view_depth is R16Float")), "{gl_refusals:?}");
    }
    // The render's report names the refusals of the adapter it ran on.
    let mut renderer = Renderer::new(gl, support::shaders()).expect("a renderer on GL");
    let frame = renderer.render(&load("", &[]), 16, 16).expect("the default scene renders on GL");
    assert_eq!(frame.report.adapter_refusals, gl_refusals);
}
