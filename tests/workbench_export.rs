//! The workbench's Export reference writes what `kiln render --buffers` writes, and `kiln render`
//! of the exported settings.toml gives the same image; saving, loading and exporting agree.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;

use kiln::app::document::{save_scene, sync_material_desc};
use kiln::app::export::{self, ExportRequest};
use kiln::scene::Scene;

/// The golden-image tolerance of tests/frame.rs (mean FLIP): the same adapter renders
/// identically (0), so anything near this would be a real difference in the settings.
const GOLDEN_FLIP_TOLERANCE: f32 = 0.02;

fn test_scene() -> Scene {
    Scene::load(Some(&support::repo().join("tests/scenes/workbench.toml")), &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// The scene as the workbench would have it after some edits: a material, a light, exposure,
/// and the camera moved.
fn edited_scene() -> Scene {
    let mut scene = test_scene();
    let m = &mut scene.objects[1].material;
    m.roughness = 0.85;
    m.albedo = [0.2, 0.6, 0.9];
    sync_material_desc(m);
    scene.desc.lights[0].intensity = 120.0;
    scene.desc.post.exposure_ev = 0.5;
    scene.desc.camera.position = [1.5, 1.2, 5.0];
    scene
}

fn run_export(scene: Scene, dir: &Path, (width, height): (u32, u32)) -> kiln::export::ExportSummary {
    let request = ExportRequest { scene, width, height, dir: dir.to_path_buf(), all_buffers: true };
    let job = export::start(request, support::gpu(), support::shaders(), None, || {});
    let progress = job.progress.clone();
    let (result, renderer) = job.wait();
    let summary = result.unwrap_or_else(|e| panic!("export failed: {e}"));
    assert!(renderer.is_some(), "the export renderer comes back for reuse");
    let total = progress.total.load(std::sync::atomic::Ordering::Relaxed);
    assert_eq!(progress.written.load(std::sync::atomic::Ordering::Relaxed), total, "progress did not reach the end");
    assert_eq!(total, summary.files.len(), "progress counted other files than were written");
    summary
}

fn kiln_render(scene: &Path, out: &Path) {
    let o = Command::new(env!("CARGO_BIN_EXE_kiln"))
        .arg("render")
        .arg(scene)
        .arg("--out")
        .arg(out)
        .arg("--buffers")
        .current_dir(support::repo())
        .output()
        .expect("run kiln render");
    assert!(o.status.success(), "kiln render failed: {}", String::from_utf8_lossy(&o.stderr));
}

/// Every file of a bundle, relative to its folder, sorted.
fn listing(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

fn png(path: &Path) -> image::RgbaImage {
    image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgba8()
}

#[test]
fn exported_settings_render_the_same_image_with_kiln_render() {
    let tmp = tempfile::tempdir().unwrap();
    let (exported, rerendered) = (tmp.path().join("export"), tmp.path().join("render"));
    // A size that is neither the window's nor the scene's [render] size.
    let summary = run_export(edited_scene(), &exported, (144, 90));
    assert_eq!((summary.report.width, summary.report.height), (144, 90));
    kiln_render(&exported.join("settings.toml"), &rerendered);

    assert_eq!(listing(&exported), listing(&rerendered), "the export and kiln render --buffers wrote different files");
    assert!(listing(&exported).iter().any(|p| p.starts_with("buffers")), "no buffers were written");
    let (a, b) = (png(&exported.join("final.png")), png(&rerendered.join("final.png")));
    assert_eq!(a.dimensions(), (144, 90));
    let flip = support::flip_mean(&a, &b);
    assert!(flip <= GOLDEN_FLIP_TOLERANCE, "mean FLIP {flip} between the export and kiln render of its settings");
    let scene_a = kiln::export::read_exr(&exported.join("scene.exr")).unwrap();
    let scene_b = kiln::export::read_exr(&rerendered.join("scene.exr")).unwrap();
    assert_eq!(scene_a, scene_b, "scene.exr differs: the settings do not carry everything the render used");

    // The edits are in the settings, not only in the image.
    let settings = std::fs::read_to_string(exported.join("settings.toml")).unwrap();
    let desc: toml::Table = toml::from_str(&settings).unwrap();
    let camera = desc["camera"]["position"].as_array().unwrap();
    assert_eq!(camera[0].as_float(), Some(1.5));
    assert_eq!(desc["post"]["exposure_ev"].as_float(), Some(0.5));
    assert!(settings.contains("roughness = 0.85"), "{settings}");
}

#[test]
fn save_then_load_gives_the_same_scene_and_the_same_export() {
    let tmp = tempfile::tempdir().unwrap();
    let edited = edited_scene();
    let saved = tmp.path().join("saved.toml");
    save_scene(&edited, &saved).unwrap();
    let loaded = Scene::load(Some(&saved), &[]).unwrap_or_else(|e| panic!("the saved scene does not load: {e}"));

    assert_eq!(loaded.desc.camera, edited.desc.camera);
    assert_eq!(loaded.desc.lights, edited.desc.lights);
    assert_eq!(loaded.desc.post, edited.desc.post);
    assert_eq!(loaded.desc.render, edited.desc.render);
    assert_eq!(loaded.objects.len(), edited.objects.len());
    for (l, e) in loaded.objects.iter().zip(&edited.objects) {
        assert_eq!(l.name, e.name);
        let (lm, em) = (&l.material, &e.material);
        assert_eq!(
            (lm.albedo, lm.roughness, lm.metallic, lm.emissive),
            (em.albedo, em.roughness, em.metallic, em.emissive)
        );
        assert_eq!(l.world_from_local, e.world_from_local);
    }

    let size = (96, 64);
    run_export(edited, &tmp.path().join("a"), size);
    run_export(loaded, &tmp.path().join("b"), size);
    kiln_render(&saved, &tmp.path().join("c"));
    let a = png(&tmp.path().join("a/final.png"));
    let b = png(&tmp.path().join("b/final.png"));
    let flip = support::flip_mean(&a, &b);
    assert!(flip <= GOLDEN_FLIP_TOLERANCE, "mean FLIP {flip} between exports before and after a save and load");
    // kiln render of the saved file renders at the scene's [render] size; its image must agree
    // with an export at that size.
    let c = png(&tmp.path().join("c/final.png"));
    let (w, h) = c.dimensions();
    run_export(Scene::load(Some(&saved), &[]).unwrap(), &tmp.path().join("d"), (w, h));
    let flip = support::flip_mean(&png(&tmp.path().join("d/final.png")), &c);
    assert!(flip <= GOLDEN_FLIP_TOLERANCE, "mean FLIP {flip} between the export and kiln render of the saved scene");
}

#[test]
fn an_export_at_an_impossible_size_reports_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let request =
        ExportRequest { scene: test_scene(), width: 0, height: 10, dir: tmp.path().join("x"), all_buffers: false };
    let (result, _) = export::start(request, support::gpu(), support::shaders(), None, || {}).wait();
    let e = result.unwrap_err().to_string();
    assert!(e.contains("0×10"), "{e}");
    assert!(!tmp.path().join("x").exists(), "a failed export left files");
}
