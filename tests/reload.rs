//! Rebuilding shaders never breaks the picture: a failed rebuild keeps the last good pipelines
//! and says where the problem is; the next good version takes over.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;

use kiln::render::Renderer;
use kiln::shaders::ShaderLibrary;

/// A private copy of `shaders/` to edit, and its path.
fn shader_copy() -> (tempfile::TempDir, PathBuf) {
    let dir = support::shader_copy();
    let root = dir.path().to_path_buf();
    (dir, root)
}

fn edit(path: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains(from), "{} has no `{from}`", path.display());
    std::fs::write(path, text.replacen(from, to, 1)).unwrap();
}

fn line_of(path: &Path, needle: &str) -> usize {
    std::fs::read_to_string(path).unwrap().lines().position(|l| l.contains(needle)).unwrap() + 1
}

const SCENE: &str = "[[lights]]\nposition = [2.0, 2.0, 3.0]\nintensity = 20.0\n[[objects]]\nmaterial = \"materials/rough_plastic.toml\"\n\
                     [post.bloom]\nenabled = true\n[post.shafts]\nenabled = false\n";

fn frame(r: &mut Renderer) -> Vec<[f32; 4]> {
    let (_, ldr, _) = support::render(r, &support::scene(SCENE), 48, 32);
    ldr.texels
}

fn renderer_on(root: &Path) -> Renderer {
    Renderer::new(support::gpu(), ShaderLibrary::with_root(root)).unwrap()
}

#[test]
fn an_edit_that_compiles_changes_the_output_as_it_says() {
    let (_dir, root) = shader_copy();
    let mut r = renderer_on(&root);
    let before = frame(&mut r);
    // Halve the lit radiance: every lit pixel gets darker.
    edit(
        &root.join("pbr_forward.wgsl"),
        "var exposed = finite_or3(radiance * frame.exposure, 0.0);",
        "var exposed = finite_or3(0.5 * radiance * frame.exposure, 0.0);",
    );
    let report = r.reload_shaders();
    assert!(report.failed.is_empty(), "{report:?}");
    assert!(report.rebuilt.contains(&"pbr_forward".to_string()));
    // The reload is timed stage by stage, and the stages add up to no more than the whole.
    assert!(report.validate_ms > 0.0 && report.pipelines_ms > 0.0, "{report:?}");
    assert!(report.validate_ms + report.pipelines_ms <= report.ms + 1e-9, "{report:?}");
    let after = frame(&mut r);
    let darker = before.iter().zip(&after).filter(|(a, b)| b[0] < a[0]).count();
    let brighter = before.iter().zip(&after).filter(|(a, b)| b[0] > a[0]).count();
    assert!(darker > 200 && brighter == 0, "darker {darker}, brighter {brighter}");
}

#[test]
fn syntax_error_in_an_import_keeps_the_last_good_frame_and_points_at_the_file() {
    let (_dir, root) = shader_copy();
    let mut r = renderer_on(&root);
    let good = frame(&mut r);
    let brdf = root.join("brdf.wgsl");
    let line = line_of(&brdf, "let fc = pow5(");
    edit(
        &brdf,
        "    let fc = pow5(clamp(1.0 - v_dot_h, 0.0, 1.0));",
        "    let fc = pow5(clamp(1.0 - v_dot_h, 0.0, 1.0);",
    );
    let report = r.reload_shaders();
    let failed: Vec<&str> = report.failed.iter().map(|s| s.pass.as_str()).collect();
    assert_eq!(failed, ["pbr_forward", "dfg"], "only what imports brdf.wgsl fails: {report:?}");
    let message = &report.failed[0].message;
    assert!(message.starts_with(&format!("brdf.wgsl:{line}:")), "{message}");
    assert_eq!(r.stale_shaders().len(), 2, "the lighting pass and the DFG table");
    assert_eq!(frame(&mut r), good, "the last good pipelines keep rendering the same picture");
    edit(
        &brdf,
        "    let fc = pow5(clamp(1.0 - v_dot_h, 0.0, 1.0);",
        "    let fc = pow5(clamp(1.0 - v_dot_h, 0.0, 1.0));",
    );
    let report = r.reload_shaders();
    assert!(report.failed.is_empty() && r.stale_shaders().is_empty(), "fixing the error recovers: {report:?}");
    assert_eq!(frame(&mut r), good);
}

#[test]
fn validation_error_and_missing_entry_point_keep_the_last_good_state() {
    let (_dir, root) = shader_copy();
    let mut r = renderer_on(&root);
    let good = frame(&mut r);
    // Parses, but the validator rejects it: a u32 stored where an f32 is expected.
    let bloom = root.join("bloom.wgsl");
    edit(
        &bloom,
        "    return vec4f(sum / 16.0, 1.0);",
        "    var bad: f32 = 0.0;\n    bad = 1u;\n    return vec4f(sum / 16.0, bad);",
    );
    // Valid WGSL, but the pipeline names an entry point that no longer exists: only wgpu sees it.
    edit(&root.join("tonemap.wgsl"), "fn fs_main(", "fn fs_main_renamed(");
    let report = r.reload_shaders();
    let mut failed: Vec<&str> = report.failed.iter().map(|s| s.pass.as_str()).collect();
    failed.sort();
    assert_eq!(failed, ["bloom", "tonemap"], "{report:?}");
    let bloom_msg = &report.failed.iter().find(|s| s.pass == "bloom").unwrap().message;
    assert!(bloom_msg.starts_with("bloom.wgsl:"), "{bloom_msg}");
    assert_eq!(frame(&mut r), good);
}

#[test]
fn import_cycle_missing_import_and_empty_file_are_clear_errors() {
    let (_dir, root) = shader_copy();
    let mut r = renderer_on(&root);
    let good = frame(&mut r);
    std::fs::write(root.join("numeric.wgsl"), "#import \"color.wgsl\"\nfn pow5(x: f32) -> f32 { return x; }\n")
        .unwrap();
    edit(&root.join("color.wgsl"), "// color.wgsl", "#import \"numeric.wgsl\"\n// color.wgsl");
    let report = r.reload_shaders();
    let tonemap = report.failed.iter().find(|s| s.pass == "tonemap").expect("tonemap imports both");
    assert!(tonemap.message.contains("import cycle"), "{}", tonemap.message);
    assert_eq!(frame(&mut r), good);

    let (_dir2, root2) = shader_copy();
    let mut r2 = renderer_on(&root2);
    frame(&mut r2); // builds the composite variant that the reload has to rebuild
    edit(&root2.join("composite.wgsl"), "#import \"numeric.wgsl\"", "#import \"numerics.wgsl\"");
    std::fs::write(root2.join("shafts.wgsl"), "").unwrap();
    let report = r2.reload_shaders();
    let msg = |pass: &str| report.failed.iter().find(|s| s.pass == pass).map(|s| s.message.clone()).unwrap_or_default();
    assert!(msg("composite").contains("numerics.wgsl") && msg("composite").contains("not found"), "{report:?}");
    assert!(msg("shafts").starts_with("shafts.wgsl: error: the file is empty"), "{report:?}");
}

#[test]
fn kiln_check_reports_file_line_and_column_and_exits_1() {
    let (_dir, root) = shader_copy();
    let kiln = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_kiln")).args(args).output().unwrap();
    let o = kiln(&["--shaders", root.to_str().unwrap(), "check"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let numeric = root.join("numeric.wgsl");
    edit(&numeric, "    return x2 * x2 * x;", "    return x2 * x2 * y;");
    let line = line_of(&numeric, "return x2 * x2 * y;");
    let o = kiln(&["--shaders", root.to_str().unwrap(), "check"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    let expected = format!("{}:{line}:", numeric.display());
    assert!(out.lines().any(|l| l.starts_with(&expected) && l.contains(": error: ")), "{out}");
    // One file checked alone.
    let o = kiln(&["check", root.join("color.wgsl").to_str().unwrap()]);
    assert!(o.status.success());
}

/// Waits until `path` holds bytes other than `old`.
fn wait_for_new(path: &Path, old: &Option<Vec<u8>>) -> Vec<u8> {
    let start = std::time::Instant::now();
    loop {
        if let Ok(b) = std::fs::read(path) {
            // A PNG being written is not yet decodable; wait for a complete one.
            if Some(&b) != old.as_ref() && image::load_from_memory(&b).is_ok() {
                return b;
            }
        }
        assert!(start.elapsed() < std::time::Duration::from_secs(60), "{} did not change", path.display());
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

#[test]
fn kiln_watch_rerenders_on_a_shader_edit_and_keeps_the_picture_on_a_broken_one() {
    let (_dir, root) = shader_copy();
    let out = tempfile::tempdir().unwrap();
    let scene_dir = tempfile::tempdir().unwrap();
    let scene = scene_dir.path().join("scene.toml");
    std::fs::write(&scene, "[[lights]]\nposition = [2.0, 2.0, 3.0]\nintensity = 20.0\n[[objects]]\nmaterial = { albedo = [0.8, 0.3, 0.2], roughness = 0.5 }\n").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_kiln"))
        .args([
            "--shaders",
            root.to_str().unwrap(),
            "watch",
            scene.to_str().unwrap(),
            "--out",
            out.path().to_str().unwrap(),
            "--size",
            "32x24",
            "--max-renders",
            "3",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let png = out.path().join("final.png");
    let first = wait_for_new(&png, &None);
    std::thread::sleep(std::time::Duration::from_millis(100));
    edit(
        &root.join("pbr_forward.wgsl"),
        "var exposed = finite_or3(radiance * frame.exposure, 0.0);",
        "var exposed = finite_or3(0.25 * radiance * frame.exposure, 0.0);",
    );
    let second = wait_for_new(&png, &Some(first.clone()));
    let mean = |b: &[u8]| {
        let img = image::load_from_memory(b).unwrap().to_rgb8();
        img.pixels().map(|p| p[0] as f64).sum::<f64>() / img.pixels().len() as f64
    };
    assert!(mean(&second) < mean(&first), "the edit darkens the picture");
    std::thread::sleep(std::time::Duration::from_millis(100));
    edit(
        &root.join("brdf.wgsl"),
        "    let fc = pow5(clamp(1.0 - v_dot_h, 0.0, 1.0));",
        "    let fc = pow5(clamp(1.0 - v_dot_h, 0.0, 1.0);",
    );
    let status = child.wait().unwrap();
    let mut stdout = String::new();
    std::io::Read::read_to_string(child.stdout.as_mut().unwrap(), &mut stdout).unwrap();
    assert!(status.success(), "{stdout}");
    assert!(stdout.contains("brdf.wgsl:") && stdout.contains("keeps its last good pipeline"), "{stdout}");
    assert_eq!(std::fs::read(&png).unwrap(), second, "a broken shader leaves the picture as it was");
}

/// Appends a comment to `name` in `root`: its text changes, and so does every module composed
/// from it.
fn touch(root: &Path, name: &str) -> Vec<String> {
    let path = root.join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, format!("{text}\n// touched\n")).unwrap();
    vec![name.to_string()]
}

fn sorted(mut v: Vec<String>) -> Vec<String> {
    v.sort();
    v
}

#[test]
fn an_edit_rebuilds_only_the_passes_that_import_the_file() {
    let (_dir, root) = shader_copy();
    let mut r = renderer_on(&root);
    frame(&mut r);
    let pipelines = r.pipeline_count();
    let report = r.reload_shaders_for(Some(&touch(&root, "brdf.wgsl")));
    assert_eq!(
        report.rebuilt,
        ["pbr_forward", "dfg"],
        "only the lighting pass and the DFG table import brdf.wgsl: no map is re-baked"
    );
    // numeric.wgsl is imported by brdf.wgsl (so pbr_forward and the DFG table), the background,
    // bloom, composite, tonemap and the workbench's inspect pass. A user pass's module is
    // composed by the scene (which reads it again), never rebuilt here.
    let rebuilt = r.reload_shaders_for(Some(&touch(&root, "numeric.wgsl"))).rebuilt;
    assert_eq!(sorted(rebuilt), ["background", "bloom", "composite", "dfg", "inspect", "pbr_forward", "tonemap"]);
    // ggx.wgsl reaches the bake too.
    let rebuilt = r.reload_shaders_for(Some(&touch(&root, "ggx.wgsl"))).rebuilt;
    assert_eq!(sorted(rebuilt), ["dfg", "environment", "pbr_forward"]);
    // A file is composed again only when it is named: brdf.wgsl changed, but the reload is told
    // of another file, so nothing rebuilds (the text check alone would rebuild pbr_forward).
    touch(&root, "brdf.wgsl");
    assert!(r.reload_shaders_for(Some(&["unrelated.wgsl".to_string()])).rebuilt.is_empty());
    assert_eq!(r.reload_shaders_for(Some(&["brdf.wgsl".to_string()])).rebuilt, ["pbr_forward", "dfg"]);
    assert_eq!(r.pipeline_count(), pipelines, "a rebuilt pipeline replaces its old one");
}

#[test]
fn a_file_named_but_unchanged_rebuilds_nothing() {
    let (_dir, root) = shader_copy();
    let mut r = renderer_on(&root);
    frame(&mut r);
    // Saved without a change (an editor's "save all"): every module composes to the same text.
    let report = r.reload_shaders_for(Some(&["brdf.wgsl".to_string(), "numeric.wgsl".to_string()]));
    assert!(report.rebuilt.is_empty() && report.failed.is_empty(), "{report:?}");
    assert!(r.reload_shaders().rebuilt.is_empty(), "nothing changed anywhere");
}

#[test]
fn an_edit_in_a_branch_no_variant_takes_rebuilds_nothing() {
    let (_dir, root) = shader_copy();
    let mut r = renderer_on(&root);
    frame(&mut r);
    // A comment inside what ALBEDO_MAP guards: only a variant with an albedo map composes it.
    let forward = root.join("pbr_forward.wgsl");
    let edit_in_branch = |comment: &str| {
        let text = std::fs::read_to_string(&forward).unwrap();
        let guard = text.find("#ifdef ALBEDO_MAP").expect("pbr_forward.wgsl guards its albedo map");
        let line_end = guard + text[guard..].find('\n').unwrap() + 1;
        std::fs::write(&forward, format!("{}// {comment}\n{}", &text[..line_end], &text[line_end..])).unwrap();
        vec!["pbr_forward.wgsl".to_string()]
    };
    // The scene's material has no maps: no variant in use takes the branch.
    let report = r.reload_shaders_for(Some(&edit_in_branch("first edit")));
    assert!(report.rebuilt.is_empty() && report.failed.is_empty(), "{report:?}");
    // Once a material with an albedo map has drawn, the same kind of edit rebuilds its variant.
    let scene = support::scene(&SCENE.replace(
        "material = \"materials/rough_plastic.toml\"",
        "material = { albedo_map = \"assets/textures/tiles_albedo.png\" }",
    ));
    support::render(&mut r, &scene, 16, 16);
    let report = r.reload_shaders_for(Some(&edit_in_branch("second edit")));
    assert_eq!(report.rebuilt, ["pbr_forward"], "{report:?}");
}

#[test]
fn kiln_watch_follows_a_material_file_and_keeps_the_last_good_scene_on_a_broken_one() {
    let dir = tempfile::tempdir().unwrap();
    let out = tempfile::tempdir().unwrap();
    let material = dir.path().join("paint.toml");
    std::fs::write(&material, "albedo = [0.8, 0.1, 0.1]\nroughness = 0.6\n").unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(
        &scene,
        "[[lights]]\nposition = [2.0, 2.0, 3.0]\nintensity = 20.0\n[[objects]]\nmaterial = \"paint.toml\"\n",
    )
    .unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_kiln"))
        .args([
            "watch",
            scene.to_str().unwrap(),
            "--out",
            out.path().to_str().unwrap(),
            "--size",
            "32x24",
            "--max-renders",
            "3",
        ])
        .current_dir(support::repo())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let png = out.path().join("final.png");
    let channel_means = |b: &[u8]| {
        let img = image::load_from_memory(b).unwrap().to_rgb8();
        let n = img.pixels().len() as f64;
        let sum = |c: usize| img.pixels().map(|p| p[c] as f64).sum::<f64>() / n;
        (sum(0), sum(2))
    };
    let red = wait_for_new(&png, &None);
    std::thread::sleep(std::time::Duration::from_millis(100));
    std::fs::write(&material, "albedo = [0.1, 0.1, 0.8]\nroughness = 0.6\n").unwrap();
    let blue = wait_for_new(&png, &Some(red.clone()));
    let (r0, b0) = channel_means(&red);
    let (r1, b1) = channel_means(&blue);
    assert!(r1 < r0 && b1 > b0, "the material edit turns the sphere from red ({r0}, {b0}) to blue ({r1}, {b1})");
    std::thread::sleep(std::time::Duration::from_millis(100));
    std::fs::write(&material, "albedo = [0.1, 0.1, 0.8\nroughness = 0.6\n").unwrap();
    let status = child.wait().unwrap();
    let mut stdout = String::new();
    std::io::Read::read_to_string(child.stdout.as_mut().unwrap(), &mut stdout).unwrap();
    assert!(status.success(), "{stdout}");
    assert!(stdout.contains("paint.toml:") && stdout.contains("last good scene"), "{stdout}");
    assert_eq!(std::fs::read(&png).unwrap(), blue, "a broken material file leaves the picture as it was");
}

/// A solid `width`×`height` PNG of one colour.
fn solid_png(rgb: [u8; 3], width: u32, height: u32) -> Vec<u8> {
    let img = image::RgbImage::from_pixel(width, height, image::Rgb(rgb));
    let mut out = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png).unwrap();
    out
}

#[test]
fn a_map_caught_half_written_keeps_its_last_good_texture_until_it_loads() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("albedo.png");
    std::fs::write(&map, solid_png([200, 40, 40], 32, 32)).unwrap();
    let text = "[camera]\nposition = [0.0, 0.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\n[environment]\nambient = [1.0, 1.0, 1.0]\n\
                [[objects]]\nmesh = \"plane\"\nrotation_deg = [90.0, 0.0, 0.0]\nscale = 4.0\n\
                material = { albedo_map = \"albedo.png\", roughness = 1.0 }\n";
    let scene =
        kiln::scene::Scene::from_text(kiln::assets::AssetPath::File(dir.path().join("s.toml")), text, &[]).unwrap();
    let mut r = support::renderer();
    let centre = |r: &mut Renderer| {
        let (hdr, _, report) = support::render(r, &scene, 16, 16);
        (hdr.get(8, 8), report)
    };
    let (red, report) = centre(&mut r);
    assert!(red[0] > 2.0 * red[1], "the plane shows the red map: {red:?}");
    assert!(report.stale_maps.is_empty());

    // An editor part way through a save: the new file holds half its bytes.
    let blue = solid_png([40, 40, 200], 32, 32);
    std::fs::write(&map, &blue[..blue.len() / 2]).unwrap();
    r.apply_file_changes(std::slice::from_ref(&map));
    let (still, report) = centre(&mut r);
    assert_eq!(still, red, "the frame draws the last good texture, never a half image");
    assert_eq!(report.stale_maps.len(), 1, "{:?}", report.stale_maps);
    assert!(report.stale_maps[0].path.ends_with("albedo.png") && report.stale_maps[0].message.contains("decode"));

    // The save completes: the next change loads it.
    std::fs::write(&map, &blue).unwrap();
    r.apply_file_changes(std::slice::from_ref(&map));
    let (now, report) = centre(&mut r);
    assert!(now[2] > 2.0 * now[0], "the finished map is drawn: {now:?}");
    assert!(report.stale_maps.is_empty(), "{:?}", report.stale_maps);
}

/// The centre texel of `scene` lit: a plane filling the view, lit by the ambient term alone.
fn centre_of(r: &mut Renderer, scene: &kiln::scene::Scene) -> [f32; 4] {
    let (hdr, _, _) = support::render(r, scene, 16, 16);
    hdr.get(8, 8)
}

fn plane_scene(albedo: &str) -> String {
    format!(
        "[camera]\nposition = [0.0, 0.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\n[environment]\nambient = [1.0, 1.0, 1.0]\n\
         [[objects]]\nmesh = \"plane\"\nrotation_deg = [90.0, 0.0, 0.0]\nscale = 4.0\n\
         material = {{ albedo = {albedo}, roughness = 1.0 }}\n"
    )
}

#[test]
fn the_one_reaction_loads_a_changed_scene_keeps_the_last_good_one_and_leaves_a_merge_to_its_front_end() {
    use kiln::render::live::{OnSceneFiles, SceneReaction, react_to_changes};
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, plane_scene("[0.8, 0.1, 0.1]")).unwrap();
    let mut scene = kiln::scene::Scene::load(Some(&path), &[]).unwrap();
    let mut r = support::renderer();
    let red = centre_of(&mut r, &scene);
    assert!(red[0] > 4.0 * red[2], "{red:?}");
    let reload = OnSceneFiles::Reload { path: Some(&path), overrides: &[] };

    std::fs::write(&path, plane_scene("[0.1, 0.1, 0.8]")).unwrap();
    let reaction = react_to_changes(&mut r, &mut scene, std::slice::from_ref(&path), reload);
    assert!(matches!(reaction.scene, SceneReaction::Reloaded { ref warnings } if warnings.is_empty()), "{reaction:?}");
    let blue = centre_of(&mut r, &scene);
    assert!(blue[2] > 4.0 * blue[0], "the file wins: {blue:?}");

    // Half an edit: the scene no longer parses, and the last good one keeps rendering.
    std::fs::write(&path, plane_scene("[0.1, 0.1, 0.8").replace("roughness", "")).unwrap();
    let reaction = react_to_changes(&mut r, &mut scene, std::slice::from_ref(&path), reload);
    let SceneReaction::KeptLastGood(e) = &reaction.scene else { panic!("{reaction:?}") };
    assert!(e.to_string().contains("scene.toml:"), "the error names the file and line: {e}");
    assert_eq!(centre_of(&mut r, &scene), blue, "the last good scene");

    // A front end that merges is told so, and its scene is left as it was.
    std::fs::write(&path, plane_scene("[0.1, 0.8, 0.1]")).unwrap();
    let reaction = react_to_changes(&mut r, &mut scene, std::slice::from_ref(&path), OnSceneFiles::Merge);
    assert!(matches!(reaction.scene, SceneReaction::ToMerge), "{reaction:?}");
    assert_eq!(centre_of(&mut r, &scene), blue, "nothing is loaded over the front end's document");
}

#[test]
fn an_edit_of_the_bake_bakes_the_environment_again_and_lights_with_it() {
    let (_dir, root) = shader_copy();
    let mut r = renderer_on(&root);
    let scene = support::scene(
        "[environment]\nmap = \"builtin:environments/studio.exr\"\nbackground = [0.0, 0.0, 0.0]\n\
         [render]\nenvironment_size = 16\n[[objects]]\nmesh = \"sphere\"\n\
         material = { albedo = [0.9, 0.9, 0.9], roughness = 0.3, metallic = 1.0 }\n",
    );
    let (before, _, first) = support::render(&mut r, &scene, 32, 32);
    let (_, _, cached) = support::render(&mut r, &scene, 32, 32);
    let was_cached = |f: &kiln::render::FrameReport| f.environment.as_ref().map(|e| e.cached);
    assert_eq!((was_cached(&first), was_cached(&cached)), (Some(false), Some(true)), "baked once, then reused");
    // A quarter of the light reaches the cube: the metal sphere reflects less.
    edit(
        &root.join("environment.wgsl"),
        "return vec4f(sum / f32(k * k), 1.0);",
        "return vec4f(0.25 * sum / f32(k * k), 1.0);",
    );
    let report = r.reload_shaders_for(Some(&["environment.wgsl".to_string()]));
    assert_eq!(report.rebuilt, ["environment"], "{report:?}");
    let (after, _, rebaked) = support::render(&mut r, &scene, 32, 32);
    assert_eq!(was_cached(&rebaked), Some(false), "the changed bake runs again");
    let mean = |t: &[[f32; 4]]| t.iter().map(|p| p[0] as f64).sum::<f64>() / t.len() as f64;
    assert!(mean(&after.texels) < 0.8 * mean(&before.texels), "{} vs {}", mean(&after.texels), mean(&before.texels));
}
