//! User post passes (`[[post.passes]]`): a WGSL file of the user's runs as a pass of the frame,
//! with its `struct Params` as a uniform buffer, its own target, and hot reload that keeps the
//! last good version.

mod support;

use kiln::render::live::{OnSceneFiles, SceneReaction, react_to_changes, reload_scene};

use kiln::image_f32::ImageF32;
use kiln::render::{Frame, Renderer};
use kiln::scene::Scene;

fn target(r: &Renderer, f: &Frame, name: &str) -> ImageF32 {
    let t = f.target(name).unwrap_or_else(|| {
        panic!("no target {name}; targets: {:?}", f.targets.iter().map(|t| &t.name).collect::<Vec<_>>())
    });
    r.read_target(t).unwrap()
}

fn render_target(r: &mut Renderer, scene: &Scene, w: u32, h: u32, name: &str) -> ImageF32 {
    let f = r.render(scene, w, h).unwrap_or_else(|e| panic!("{e}"));
    target(r, &f, name)
}

/// A lit sphere on black in front of the camera: varied, finite radiance.
const SPHERE: &str = "[camera]\nposition = [0.0, 0.0, 4.0]\n\
    [[lights]]\nposition = [2.0, 2.0, 3.0]\nintensity = 30.0\n\
    [[objects]]\nmesh = \"sphere\"\nmaterial = { albedo = [0.8, 0.5, 0.3], roughness = 0.4 }\n";

fn with_pass(pass: &str) -> String {
    format!("{SPHERE}\n[[post.passes]]\n{pass}\n")
}

fn sum_rgb(img: &ImageF32) -> f64 {
    img.texels.iter().filter(|t| t.iter().all(|c| c.is_finite())).map(|t| (t[0] + t[1] + t[2]) as f64).sum()
}

#[test]
fn a_gain_pass_writes_exactly_gain_times_its_input() {
    let mut r = support::renderer();
    let text = with_pass("shader = \"tests/shaders/gain.wgsl\"");
    let one = support::scene_with(&text, &["post.bloom.enabled=false", "post.shafts.enabled=false"]);
    let two = support::scene_with(
        &text,
        &["post.bloom.enabled=false", "post.shafts.enabled=false", "post.passes[0].params.gain=2"],
    );
    let f1 = r.render(&one, 48, 32).unwrap();
    let out1 = target(&r, &f1, "gain");
    let f2 = r.render(&two, 48, 32).unwrap();
    let (input, out2) = (target(&r, &f2, "scene_hdr"), target(&r, &f2, "gain"));
    // Doubling is exact in f16 (only the exponent changes), so texel by texel out = 2 × in.
    for (i, (a, b)) in input.texels.iter().zip(&out2.texels).enumerate() {
        for c in 0..3 {
            assert_eq!(b[c], 2.0 * a[c], "texel {i} channel {c}");
        }
    }
    let ratio = sum_rgb(&out2) / sum_rgb(&out1);
    assert!((ratio - 2.0).abs() < 1e-3, "mean ratio against gain 1: {ratio}");
    assert!(sum_rgb(&input) > 1.0, "the input is not black");
    // The tone mapper reads the pass's output.
    assert_eq!(f2.display_hdr, "gain");
    let report = f2.report.passes.iter().find(|p| p.name == "gain").expect("the pass is reported");
    assert!(report.enabled && report.cpu_ms > 0.0, "{report:?}");
}

#[test]
fn writing_each_param_moves_exactly_that_field() {
    let mut r = support::renderer();
    let text = with_pass("shader = \"tests/shaders/params_probe.wgsl\"");
    let base = [
        "render.hdr_format=rgba32_float",
        "post.passes[0].params.scale=1.5",
        "post.passes[0].params.tint=[0.25, 0.5, 0.75]",
        "post.passes[0].params.invert=1",
        "post.passes[0].params.offset=[3.0, 4.0]",
        "post.passes[0].params.count=-7",
        "post.passes[0].params.mask=[0.1, 0.2, 0.3, 0.4]",
    ];
    let read = |r: &mut Renderer, overrides: &[&str]| {
        let scene = support::scene_with(&text, overrides);
        let f = r.render(&scene, 6, 1).unwrap();
        target(r, &f, "params_probe").texels
    };
    let before = read(&mut r, &base);
    let expect = [
        [1.5, 0.0, 0.0, 1.0],
        [0.25, 0.5, 0.75, 1.0],
        [1.0, 0.0, 0.0, 1.0],
        [3.0, 4.0, 0.0, 1.0],
        [-7.0, 0.0, 0.0, 1.0],
        [0.1, 0.2, 0.3, 0.4],
    ];
    for (x, (got, want)) in before.iter().zip(&expect).enumerate() {
        for c in 0..4 {
            assert!((got[c] - want[c]).abs() < 1e-6, "field {x}: {got:?} != {want:?}");
        }
    }
    let changes = [
        "post.passes[0].params.scale=9",
        "post.passes[0].params.tint=[1.0, 2.0, 3.0]",
        "post.passes[0].params.invert=0",
        "post.passes[0].params.offset=[-1.0, -2.0]",
        "post.passes[0].params.count=12",
        "post.passes[0].params.mask=[5.0, 6.0, 7.0, 8.0]",
    ];
    for (field, change) in changes.iter().enumerate() {
        let mut overrides = base.to_vec();
        overrides.push(change);
        let after = read(&mut r, &overrides);
        for x in 0..6 {
            let moved = after[x] != before[x];
            assert_eq!(moved, x == field, "setting `{change}` moved texel {x}: {:?} → {:?}", before[x], after[x]);
        }
    }
}

#[test]
fn a_pass_reads_an_earlier_target_by_name() {
    let mut r = support::renderer();
    let text = format!(
        "{SPHERE}\n[[post.passes]]\nshader = \"tests/shaders/gain.wgsl\"\nparams = {{ gain = 4.0 }}\n\
         [[post.passes]]\nshader = \"tests/shaders/read_scene_hdr.wgsl\"\n"
    );
    let scene = support::scene_with(&text, &["post.bloom.enabled=false", "post.shafts.enabled=false"]);
    let f = r.render(&scene, 32, 32).unwrap();
    let hdr = target(&r, &f, "scene_hdr");
    assert_eq!(target(&r, &f, "read_scene_hdr").texels, hdr.texels, "its chain input was 4× scene_hdr");
    assert_ne!(target(&r, &f, "gain").texels, hdr.texels);
}

#[test]
fn after_tonemap_passes_see_the_display_image_and_the_last_writes_final() {
    let mut r = support::renderer();
    let text = with_pass("shader = \"tests/shaders/gain.wgsl\"\nat = \"after_tonemap\"\nparams = { gain = 0.5 }");
    let scene = support::scene_with(&text, &["post.bloom.enabled=false", "post.shafts.enabled=false"]);
    let f = r.render(&scene, 32, 32).unwrap();
    let tonemapped = target(&r, &f, "tonemapped");
    let fin = target(&r, &f, "final");
    assert!(f.target("gain").is_none(), "the last after_tonemap pass writes final itself");
    // Rgba8Unorm: halving rounds to the nearest 1/255.
    for (a, b) in tonemapped.texels.iter().zip(&fin.texels) {
        for c in 0..3 {
            assert!((b[c] - 0.5 * a[c]).abs() <= 0.5 / 255.0 + 1e-6, "{a:?} → {b:?}");
        }
    }
    assert!(sum_rgb(&tonemapped) > 1.0);
}

#[test]
fn a_disabled_pass_records_nothing_and_allocates_nothing() {
    let mut r = support::renderer();
    let text = with_pass("shader = \"tests/shaders/gain.wgsl\"\nenabled = false");
    let scene = support::scene_with(&text, &[]);
    let f = r.render(&scene, 32, 32).unwrap();
    assert!(f.target("gain").is_none());
    let stage = f.report.passes.iter().find(|p| p.name == "user_before_tonemap").expect("the stage is reported");
    assert!(!stage.enabled, "{stage:?}");
    assert_eq!(stage.reason.as_deref(), Some("no [[post.passes]] at = \"before_tonemap\" runs"));
    assert!(f.report.passes.iter().all(|p| p.name != "gain"));
}

#[test]
fn a_broken_edit_keeps_the_last_good_version_running() {
    let dir = tempfile::tempdir().unwrap();
    let shader = dir.path().join("pass.wgsl");
    std::fs::copy(support::repo().join("tests/shaders/gain.wgsl"), &shader).unwrap();
    let scene_path = dir.path().join("scene.toml");
    std::fs::write(&scene_path, with_pass("shader = \"pass.wgsl\"\nparams = { gain = 3.0 }")).unwrap();
    let mut scene = Scene::load(Some(&scene_path), &[]).unwrap();
    let mut r = support::renderer();
    let good = render_target(&mut r, &scene, 16, 16, "pass");

    std::fs::write(&shader, "fn post(in: PostInput) -> vec4f {\n    return in.color * params.gain;\n}\n").unwrap();
    // As every front end reacts to the edit.
    let on_scene_files = OnSceneFiles::Reload { path: Some(&scene_path), overrides: &[] };
    let reaction = react_to_changes(&mut r, &mut scene, std::slice::from_ref(&shader), on_scene_files);
    assert!(reaction.user_shaders_read && matches!(reaction.scene, SceneReaction::Unchanged), "{reaction:?}");
    assert_eq!(reaction.user_shader_errors.len(), 1, "{:?}", reaction.user_shader_errors);
    let error = scene.user_passes[0].error.clone().expect("the edit does not validate");
    assert!(error.contains("pass.wgsl:2:"), "file:line:col of the user's file: {error}");
    let stale = render_target(&mut r, &scene, 16, 16, "pass");
    assert_eq!(stale.texels, good.texels, "the last good version keeps rendering");

    // A reload of the whole scene keeps it too.
    let reloaded = reload_scene(Some(&scene_path), &[], &scene).unwrap();
    assert!(reloaded.user_passes[0].shader.is_some() && reloaded.user_passes[0].error.is_some());

    std::fs::write(
        &shader,
        std::fs::read_to_string(support::repo().join("tests/shaders/gain.wgsl"))
            .unwrap()
            .replace("in.color.rgb * params.gain", "in.color.rgb * params.gain * 2.0"),
    )
    .unwrap();
    let reaction = react_to_changes(&mut r, &mut scene, std::slice::from_ref(&shader), on_scene_files);
    assert!(reaction.user_shader_errors.is_empty(), "{:?}", reaction.user_shader_errors);
    assert!(scene.user_passes[0].error.is_none());
    let fixed = render_target(&mut r, &scene, 16, 16, "pass");
    let ratio = sum_rgb(&fixed) / sum_rgb(&good);
    assert!((ratio - 2.0).abs() < 1e-3, "{ratio}");
}

#[test]
fn the_example_passes_run_and_change_the_frame() {
    let mut r = support::renderer();
    let base = support::scene_with(SPHERE, &[]);
    let plain = render_target(&mut r, &base, 48, 32, "final");
    for (shader, at) in
        [("vignette", "before_tonemap"), ("chromatic_aberration", "before_tonemap"), ("sharpen", "after_tonemap")]
    {
        let text = with_pass(&format!("shader = \"builtin:shaders/user/{shader}.wgsl\"\nat = \"{at}\""));
        let scene = support::scene_with(&text, &[]);
        let f = r.render(&scene, 48, 32).unwrap();
        let out = target(&r, &f, "final");
        assert_ne!(out.texels, plain.texels, "{shader} changes the frame");
        assert_eq!(out.nonfinite_texels(), 0, "{shader}");
    }
}

#[test]
fn set_checks_a_param_against_its_range_naming_the_file_line_and_key() {
    let text = with_pass("shader = \"tests/shaders/gain.wgsl\"\nparams = { gain = 1.0 }");
    let load = |ov: &str| {
        let ov = [ov.parse().unwrap()];
        Scene::from_text(kiln::assets::AssetPath::File(support::repo().join("test_scene.toml")), &text, &ov)
    };
    let e = load("post.passes[0].params.gain=9").unwrap_err().to_string();
    assert!(e.contains("post.passes[0].params.gain") && e.contains("must be in [0, 8]"), "{e}");
    assert!(e.contains("test_scene.toml:"), "{e}");
    let e = load("post.passes[0].params.gain=[1.0, 2.0]").unwrap_err().to_string();
    assert!(e.contains("the field is 1 numbers, got 2"), "{e}");
    let s = load("post.passes[0].params.gian=2").unwrap();
    assert!(s.user_passes[0].warnings[0].contains("has no field `gian`"), "{:?}", s.user_passes[0].warnings);
}

#[test]
fn view_depth_is_the_distance_along_the_view_axis_and_costs_nothing_unread() {
    // A plane facing the camera 3 m away fills the view: every texel is 3 m deep.
    let wall = "[camera]\nposition = [0.0, 0.0, 3.0]\nnear = 0.1\nfar = 50.0\n\
                [[objects]]\nmesh = \"plane\"\nrotation_deg = [90.0, 0.0, 0.0]\nscale = 10.0\n";
    let text = format!("{wall}\n[[post.passes]]\nshader = \"tests/shaders/read_depth.wgsl\"\n");
    let mut r = support::renderer();
    for msaa in ["render.msaa=1", "render.msaa=4"] {
        let scene = support::scene_with(&text, &["render.hdr_format=rgba32_float", msaa]);
        let f = r.render(&scene, 16, 16).unwrap();
        let depth = target(&r, &f, "view_depth");
        for t in &depth.texels {
            // f32 depth of a far/near = 500 projection: about 1e-5 relative at 3 m.
            assert!((t[0] - 3.0).abs() < 1e-3, "{msaa}: {}", t[0]);
        }
        assert_eq!(target(&r, &f, "read_depth").texels[0][0], depth.texels[0][0]);
    }
    let unread = support::scene_with(wall, &[]);
    let f = r.render(&unread, 16, 16).unwrap();
    assert!(f.target("view_depth").is_none());
    let resolve = f.report.passes.iter().find(|p| p.name == "depth_resolve").unwrap();
    assert_eq!(resolve.reason.as_deref(), Some("no user pass reads view_depth"));
}

#[test]
fn a_pass_named_like_a_built_in_target_gets_its_own_and_one_reading_depth_is_skipped() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(support::repo().join("tests/shaders/gain.wgsl"), dir.path().join("shafts.wgsl")).unwrap();
    std::fs::write(
        dir.path().join("depth.wgsl"),
        "@group(2) @binding(0) var depth: texture_2d<f32>;\nfn post(in: PostInput) -> vec4f { return textureLoad(depth, in.pixel, 0); }\n",
    )
    .unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, with_pass("shader = \"shafts.wgsl\"\n[[post.passes]]\nshader = \"depth.wgsl\"")).unwrap();
    let scene = Scene::load(Some(&path), &["post.shafts.enabled=true".parse().unwrap()]).unwrap();
    assert_eq!(scene.user_passes[0].name, "user_shafts");
    let mut r = support::renderer();
    let f = r.render(&scene, 32, 32).unwrap();
    assert!(f.target("user_shafts").is_some());
    let depth = f.report.passes.iter().find(|p| p.name == "user_depth").expect("reported under its own name");
    assert_eq!(
        depth.reason.as_deref(),
        Some(
            "reads `depth`, which no earlier pass writes this frame as a texture it can read (the depth buffer is `view_depth`)"
        )
    );
}

#[test]
fn one_file_at_both_stages_edited_again_and_again_keeps_its_two_pipelines() {
    let dir = tempfile::tempdir().unwrap();
    let shader = dir.path().join("pass.wgsl");
    let original = std::fs::read_to_string(support::repo().join("tests/shaders/gain.wgsl")).unwrap();
    std::fs::write(&shader, &original).unwrap();
    let scene_path = dir.path().join("scene.toml");
    let passes = "shader = \"pass.wgsl\"\nparams = { gain = 1.5 }\n\
                  [[post.passes]]\nshader = \"pass.wgsl\"\nat = \"after_tonemap\"\nparams = { gain = 0.5 }";
    std::fs::write(&scene_path, with_pass(passes)).unwrap();
    let mut scene = Scene::load(Some(&scene_path), &[]).unwrap();
    let mut r = support::renderer();
    r.render(&scene, 16, 16).unwrap();
    let pipelines = r.pipeline_count();
    let on_scene_files = OnSceneFiles::Reload { path: Some(&scene_path), overrides: &[] };
    for i in 1..=5 {
        // The same text at both stages: their modules share a hash but not a pipeline.
        std::fs::write(&shader, format!("{original}\n// edit {i}\n")).unwrap();
        let reaction = react_to_changes(&mut r, &mut scene, std::slice::from_ref(&shader), on_scene_files);
        assert!(reaction.user_shader_errors.is_empty(), "{:?}", reaction.user_shader_errors);
        r.render(&scene, 16, 16).unwrap();
        assert_eq!(r.pipeline_count(), pipelines, "edit {i}: an edited user shader leaves no pipeline behind");
    }
}
