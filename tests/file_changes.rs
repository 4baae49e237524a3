//! Unsaved edits are never lost to a file change: the workbench, driven through egui_kittest
//! with its file watcher running, while the test writes files into the scene's folder as another
//! program would (atomically, by a rename over the file, and in place).

mod support;

use std::path::{Path, PathBuf};
use std::time::Duration;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use kiln::app::Workbench;
use kiln::app::files::Prompt;
use kiln::image_f32::ImageF32;
use kiln::scene::{MaterialRef, Scene, SceneDesc};

const MATERIAL: &str = "# A plastic both spheres share.\nname = \"shared\"\nalbedo_map = \"albedo.png\"\nroughness = 0.5 # satin\nmetallic = 0.0\n";

const SCENE: &str = "[camera]\nposition = [0.0, 0.5, 5.0]\ntarget = [0.0, 0.0, 0.0]\n\
    [environment]\nambient = [0.1, 0.1, 0.1]\n\
    [[lights]]\nposition = [2.0, 3.0, 3.0]\nintensity = 40.0\n\
    [[objects]]\nname = \"left\"\nmesh = \"sphere\"\ntranslation = [-1.1, 0.0, 0.0]\nmaterial = \"materials/shared.toml\"\n\
    [[objects]]\nname = \"right\"\nmesh = \"sphere\"\ntranslation = [1.1, 0.0, 0.0]\nmaterial = \"materials/shared.toml\"\n";

/// A scene folder: `scene.toml`, two spheres sharing `materials/shared.toml`, whose albedo map
/// `materials/albedo.png` is a flat colour.
struct Folder {
    dir: tempfile::TempDir,
}

impl Folder {
    fn new(scene: &str) -> Self {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("materials")).unwrap();
        std::fs::write(dir.path().join("materials/shared.toml"), MATERIAL).unwrap();
        write_png(&dir.path().join("materials/albedo.png"), [200, 40, 30]);
        std::fs::write(dir.path().join("scene.toml"), scene).unwrap();
        Folder { dir }
    }

    fn path(&self, rel: &str) -> PathBuf {
        self.dir.path().join(rel)
    }
}

fn write_png(path: &Path, rgb: [u8; 3]) {
    let img = image::RgbImage::from_pixel(4, 4, image::Rgb(rgb));
    let mut bytes = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png).unwrap();
    write_atomically(path, &bytes);
}

/// As an editor that saves safely does: a temporary file beside it, renamed over it.
fn write_atomically(path: &Path, bytes: impl AsRef<[u8]>) {
    let tmp = path.with_extension("partial");
    std::fs::write(&tmp, bytes).unwrap();
    std::fs::rename(&tmp, path).unwrap();
}

fn workbench(folder: &Folder) -> Harness<'static, Workbench> {
    let mut h = support::workbench_on(folder.path("scene.toml"), egui::vec2(900.0, 700.0));
    let ctx = h.ctx.clone();
    h.state_mut().start_watching(&ctx, Duration::from_millis(30));
    h
}

fn set_roughness(h: &mut Harness<'_, Workbench>, value: f64) {
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "roughness").set_value_accesskit(value);
    h.run_steps(3);
}

fn roughness(h: &Harness<'_, Workbench>, object: usize) -> f32 {
    h.state().scene.objects[object].material.roughness
}

fn final_image(h: &Harness<'_, Workbench>) -> ImageF32 {
    let app = h.state();
    app.renderer().read_target(app.frame().expect("a rendered frame").target("final").unwrap()).unwrap()
}

fn mean_abs_difference(a: &ImageF32, b: &ImageF32) -> f64 {
    let sum: f64 =
        a.texels.iter().zip(&b.texels).map(|(x, y)| (0..3).map(|c| (x[c] - y[c]).abs() as f64).sum::<f64>()).sum();
    sum / (a.texels.len() * 3) as f64
}

/// Runs the workbench until `done` holds, for at most 10 s (the watcher and its debounce).
fn run_until(h: &mut Harness<'_, Workbench>, what: &str, done: impl Fn(&Harness<'_, Workbench>) -> bool) {
    let start = std::time::Instant::now();
    while !done(h) {
        assert!(start.elapsed() < Duration::from_secs(10), "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
        h.run_steps(1);
    }
}

/// Runs the workbench for `ms` milliseconds: long enough for the watcher to report anything
/// written before (its debounce is 30 ms).
fn run_for(h: &mut Harness<'_, Workbench>, ms: u64) {
    let start = std::time::Instant::now();
    while start.elapsed() < Duration::from_millis(ms) {
        std::thread::sleep(Duration::from_millis(20));
        h.run_steps(1);
    }
}

fn saved_desc(path: &Path) -> SceneDesc {
    toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn a_png_or_toml_the_scene_does_not_name_changes_nothing() {
    let folder = Folder::new(SCENE);
    let mut h = workbench(&folder);
    let recovery = tempfile::tempdir().unwrap();
    h.state_mut().enable_recovery(recovery.path().to_path_buf());
    set_roughness(&mut h, 0.75);
    assert!(h.state().can_undo());
    let copy = h.state().recovery_file().unwrap().to_path_buf();

    // A screenshot, an exported render and another asset's texture, atomically and in place;
    // a TOML file of something else.
    write_png(&folder.path("screenshot.png"), [1, 2, 3]);
    std::fs::write(folder.path("render.png"), std::fs::read(folder.path("screenshot.png")).unwrap()).unwrap();
    write_png(&folder.path("materials/other.png"), [9, 9, 9]);
    write_atomically(&folder.path("materials/other.toml"), "roughness = 0.1\n");
    run_for(&mut h, 400);
    // Then a file the scene does read: once it shows, every event before it has been handled.
    let rendered = h.state().frames_rendered();
    write_png(&folder.path("materials/albedo.png"), [30, 200, 40]);
    run_until(&mut h, "the referenced map to render", |h| h.state().frames_rendered() > rendered);

    assert_eq!(roughness(&h, 0), 0.75, "the unsaved edit stays");
    assert!(h.state().can_undo(), "the undo history stays");
    assert!(h.state().title().starts_with('*'), "still unsaved");
    assert_eq!(h.state().prompt(), None);
    let kept = Scene::load(Some(&copy), &[]).unwrap_or_else(|e| panic!("the recovery copy: {e}"));
    assert_eq!(kept.objects[0].material.roughness, 0.75, "the recovery copy holds the edit");
    assert!(h.state_mut().undo());
    assert_eq!(roughness(&h, 0), 0.5, "undo still undoes the edit");
}

#[test]
fn a_referenced_map_saved_mid_edit_changes_the_texture_and_keeps_the_edit_and_its_undo() {
    let folder = Folder::new(SCENE);
    let mut h = workbench(&folder);
    set_roughness(&mut h, 0.75);
    let before = final_image(&h);
    let rendered = h.state().frames_rendered();
    write_png(&folder.path("materials/albedo.png"), [30, 200, 40]);
    run_until(&mut h, "the new texture to render", |h| h.state().frames_rendered() > rendered);
    h.run_steps(2);
    let diff = mean_abs_difference(&before, &final_image(&h));
    assert!(diff > 1e-3, "the viewport did not show the new texture (mean |Δ| = {diff})");
    assert_eq!(roughness(&h, 0), 0.75, "the roughness edit stays");
    assert!(h.state_mut().undo(), "undo still has the edit");
    assert_eq!(roughness(&h, 0), 0.5);
}

#[test]
fn a_material_file_changed_elsewhere_merges_field_by_field_and_offers_the_files_values() {
    let folder = Folder::new(SCENE);
    let mut h = workbench(&folder);
    set_roughness(&mut h, 0.75);
    // Another program changes a field the workbench did not edit.
    write_atomically(&folder.path("materials/shared.toml"), MATERIAL.replace("metallic = 0.0", "metallic = 1.0"));
    run_until(&mut h, "the notice", |h| !h.state().material_notices().is_empty());
    h.run_steps(2);
    for object in [0, 1] {
        assert_eq!(h.state().scene.objects[object].material.metallic, 1.0, "the file's new metallic");
        assert_eq!(roughness(&h, object), 0.75, "the edited roughness is kept");
    }
    let notice = "shared.toml changed on disk. From the file: metallic. Kept your edits: roughness.";
    assert!(h.query_by_label_contains(notice).is_some(), "the notice names the file and both fields");
    assert!(h.state().title().starts_with('*'), "the kept edit is unsaved");

    h.get_by_label("Use the file's values").click();
    h.run_steps(3);
    assert_eq!(roughness(&h, 0), 0.5, "the file's roughness");
    assert_eq!(roughness(&h, 1), 0.5);
    assert!(h.state().material_notices().is_empty());
    assert!(!h.state().title().starts_with('*'), "the document is the file now: {}", h.state().title());
    // The merge was one step, "use the file's values" another.
    assert!(h.state_mut().undo());
    assert_eq!((roughness(&h, 0), h.state().scene.objects[0].material.metallic), (0.75, 1.0));
    assert!(h.state_mut().undo());
    assert_eq!((roughness(&h, 0), h.state().scene.objects[0].material.metallic), (0.75, 0.0));
}

#[test]
fn the_scene_file_changed_with_unsaved_edits_asks_and_each_answer_keeps_what_it_says() {
    let folder = Folder::new(SCENE);
    let mut h = workbench(&folder);
    set_roughness(&mut h, 0.75);
    let scene = folder.path("scene.toml");
    write_atomically(&scene, format!("{SCENE}[post]\nexposure_ev = 1.0\n"));
    run_until(&mut h, "the prompt", |h| matches!(h.state().prompt(), Some(Prompt::SceneChanged { .. })));
    h.run_steps(1);
    h.get_by_label("Keep my edits").click();
    h.run_steps(2);
    assert_eq!(h.state().prompt(), None);
    assert_eq!(roughness(&h, 0), 0.75, "kept");
    assert_eq!(h.state().scene.desc.post.exposure_ev, 0.0, "the file's change was not loaded");

    std::fs::write(&scene, format!("{SCENE}[post]\nexposure_ev = 2.0\n")).unwrap();
    run_until(&mut h, "the prompt again", |h| h.state().prompt().is_some());
    h.run_steps(1);
    h.get_by_label("Load the file").click();
    h.run_steps(3);
    assert_eq!(h.state().scene.desc.post.exposure_ev, 2.0, "the file is loaded");
    assert_eq!(roughness(&h, 0), 0.5, "with its material as the file has it");
    assert!(!h.state().title().starts_with('*'), "nothing unsaved against the file");
    assert!(h.state_mut().undo(), "the load is an undo step");
    assert_eq!((roughness(&h, 0), h.state().scene.desc.post.exposure_ev), (0.75, 0.0), "the edits are back");
}

#[test]
fn the_scene_file_changed_without_unsaved_edits_loads_and_can_be_undone() {
    let folder = Folder::new(SCENE);
    let mut h = workbench(&folder);
    let scene = folder.path("scene.toml");
    let three = format!("{SCENE}[[objects]]\nmesh = \"cube\"\ntranslation = [0.0, -2.0, 0.0]\n");
    write_atomically(&scene, three);
    run_until(&mut h, "the load", |h| h.state().scene.objects.len() == 3);
    assert_eq!(h.state().prompt(), None, "nothing unsaved: no question");
    h.run_steps(2);
    assert!(h.state_mut().undo(), "the load is an undo step");
    h.run_steps(2);
    assert_eq!(h.state().scene.objects.len(), 2, "undo takes the scene back to two objects");
}

#[test]
fn a_save_and_its_own_file_events_keep_the_undo_history_and_ask_nothing() {
    let folder = Folder::new(SCENE);
    let mut h = workbench(&folder);
    set_roughness(&mut h, 0.75);
    assert!(h.query_by_label_contains("Save writes").is_some(), "Save lists what it will write first");
    let scene = folder.path("scene.toml");
    h.state_mut().save(&scene);
    h.run_steps(1);
    assert_eq!(h.state().file_error(), None);
    run_for(&mut h, 400);
    // A file the scene reads, after the save's own events: once it shows, those were handled.
    let rendered = h.state().frames_rendered();
    write_png(&folder.path("materials/albedo.png"), [30, 200, 40]);
    run_until(&mut h, "the referenced map to render", |h| h.state().frames_rendered() > rendered);
    assert_eq!(h.state().prompt(), None, "Kiln's own save asks nothing");
    assert!(h.state().material_notices().is_empty(), "nor merges anything");
    assert_eq!(h.state().title(), "scene.toml — Kiln");
    assert_eq!(roughness(&h, 0), 0.75);
    assert!(h.state_mut().undo(), "undo survives the save");
    assert_eq!(roughness(&h, 0), 0.5);
    assert_eq!(h.state().title(), "*scene.toml — Kiln", "undone past the save is unsaved");
}

#[test]
fn save_writes_a_file_materials_edit_into_its_file_and_the_scene_keeps_naming_it() {
    let folder = Folder::new(SCENE);
    let mut h = workbench(&folder);
    set_roughness(&mut h, 0.75);
    assert_eq!(roughness(&h, 1), 0.75, "the other object with the same file shows the edit");
    let scene = folder.path("scene.toml");
    h.state_mut().save(&scene);
    h.run_steps(2);
    assert_eq!(h.state().file_error(), None);

    let material = std::fs::read_to_string(folder.path("materials/shared.toml")).unwrap();
    assert!(material.starts_with("# A plastic both spheres share.\n"), "the file's comment stays:\n{material}");
    assert!(material.contains("roughness = 0.75 # satin"), "the value is written where it was:\n{material}");
    let desc = saved_desc(&scene);
    for o in &desc.objects {
        assert_eq!(o.material, Some(MaterialRef::Path("materials/shared.toml".into())), "the scene names the file");
    }
    let loaded = Scene::load(Some(&scene), &[]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(loaded.objects[0].material.roughness, 0.75);
    assert_eq!(loaded.objects[1].material.roughness, 0.75, "the second object renders the new value");
}

#[test]
fn save_material_as_writes_a_variant_and_points_only_the_selected_object_at_it() {
    let folder = Folder::new(SCENE);
    let mut h = workbench(&folder);
    set_roughness(&mut h, 0.2);
    h.state_mut().save_material_as(&folder.path("materials/glossy.toml"));
    h.run_steps(2);
    assert_eq!(h.state().file_error(), None);
    let variant = kiln::material::load_material(&kiln::assets::AssetPath::File(folder.path("materials/glossy.toml")))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(variant.roughness, 0.2);
    assert!(variant.map(kiln::material::MapSlot::Albedo).is_some(), "the map path still resolves from the copy");
    assert_eq!(h.state().scene.desc.objects[0].material, Some(MaterialRef::Path("materials/glossy.toml".into())));
    assert_eq!(h.state().scene.desc.objects[1].material, Some(MaterialRef::Path("materials/shared.toml".into())));
}

#[test]
fn save_with_an_edited_builtin_material_asks_for_a_file_and_points_the_object_at_the_copy() {
    let scene = "[[lights]]\nposition = [2.0, 3.0, 3.0]\nintensity = 40.0\n\
                 [[objects]]\nmesh = \"sphere\"\nmaterial = \"builtin:materials/gold.toml\"\n";
    let folder = Folder::new(scene);
    let mut h = workbench(&folder);
    set_roughness(&mut h, 0.6);
    let path = folder.path("scene.toml");
    h.state_mut().save(&path);
    h.run_steps(2);
    assert!(matches!(h.state().prompt(), Some(Prompt::BuiltinMaterial { .. })), "{:?}", h.state().prompt());
    assert!(h.state().title().starts_with('*'), "nothing was written yet");
    h.get_by_label("Save the copy").click();
    h.run_steps(3);
    assert_eq!(h.state().prompt(), None);
    assert_eq!(h.state().file_error(), None);
    let copy = folder.path("materials/gold.toml");
    let m = kiln::material::load_material(&kiln::assets::AssetPath::File(copy)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((m.roughness, m.metallic), (0.6, 1.0), "the copy holds the edit and the rest of gold");
    assert_eq!(saved_desc(&path).objects[0].material, Some(MaterialRef::Path("materials/gold.toml".into())));
    assert_eq!(h.state().title(), "scene.toml — Kiln");
}

#[test]
fn a_file_changed_on_disk_since_kiln_read_it_is_named_before_a_save_writes_over_it() {
    let folder = Folder::new(SCENE);
    let mut h = workbench(&folder);
    set_roughness(&mut h, 0.75);
    let material = folder.path("materials/shared.toml");
    // Changed in place, and saved over before the watcher has reported it.
    let theirs = MATERIAL.replace("metallic = 0.0", "metallic = 0.3");
    std::fs::write(&material, &theirs).unwrap();
    h.state_mut().save(&folder.path("scene.toml"));
    h.run_steps(1);
    match h.state().prompt() {
        Some(Prompt::SaveConflict { files, .. }) => assert_eq!(files, &[material.clone()]),
        other => panic!("expected the conflict to be named, got {other:?}"),
    }
    assert_eq!(std::fs::read_to_string(&material).unwrap(), theirs, "nothing written before the answer");
    h.run_steps(2);
    h.get_by_label("Write over them").click();
    h.run_steps(2);
    let written = std::fs::read_to_string(&material).unwrap();
    assert!(written.contains("roughness = 0.75"), "{written}");
}

#[test]
fn a_file_newly_named_from_another_folder_is_watched_from_then_on() {
    let folder = Folder::new(SCENE);
    let mut h = workbench(&folder);
    let elsewhere = tempfile::tempdir().unwrap();
    let sky = elsewhere.path().join("sky.exr");
    std::fs::copy(support::repo().join("assets/environments/studio.exr"), &sky).unwrap();
    // As the Environment panel or a drop does: the scene now names a file of a folder no one watched.
    h.state_mut().scene.desc.environment.map = Some(sky.display().to_string());
    h.state_mut().scene.sync_environment_map();
    h.state_mut().edited();
    h.run_steps(4);
    set_roughness(&mut h, 0.75);
    let before = final_image(&h);
    let rendered = h.state().frames_rendered();
    let park = std::fs::read(support::repo().join("assets/environments/park.exr")).unwrap();
    write_atomically(&sky, park);
    run_until(&mut h, "the new map to render", |h| h.state().frames_rendered() > rendered);
    h.run_steps(2);
    let diff = mean_abs_difference(&before, &final_image(&h));
    assert!(diff > 1e-3, "the viewport did not show the map saved in the other folder (mean |Δ| = {diff})");
    assert_eq!(roughness(&h, 0), 0.75, "and the edit stays");
}
