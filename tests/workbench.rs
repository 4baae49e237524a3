//! The workbench UI driven through egui_kittest on a wgpu device (lavapipe here): the same
//! `Workbench` eframe runs, drawing into a test harness, with real renders in its viewport.

mod support;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use kiln::app::Workbench;
use kiln::image_f32::ImageF32;
use kiln::scene::Scene;
use kiln::shaders::ShaderLibrary;

fn scene_path() -> std::path::PathBuf {
    support::repo().join("tests/scenes/workbench.toml")
}

fn harness_with(shaders: ShaderLibrary) -> Harness<'static, Workbench> {
    harness_on(scene_path(), shaders)
}

fn harness_on(path: std::path::PathBuf, shaders: ShaderLibrary) -> Harness<'static, Workbench> {
    let scene = Scene::load(Some(&path), &[]).unwrap_or_else(|e| panic!("{e}"));
    let mut h = Harness::builder().wgpu().with_size(egui::vec2(900.0, 640.0)).build_eframe(move |cc| {
        Workbench::from_creation_context(cc, scene, Some(path), shaders)
            .unwrap_or_else(|e| panic!("the workbench needs a wgpu adapter: {e}"))
    });
    h.run_steps(3);
    assert!(h.state().frames_rendered() > 0, "the viewport never rendered");
    h
}

fn harness() -> Harness<'static, Workbench> {
    harness_with(support::shaders())
}

fn roughness_slider<'a>(h: &'a Harness<'_, Workbench>) -> egui_kittest::Node<'a> {
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "roughness")
}

fn final_image(h: &Harness<'_, Workbench>) -> ImageF32 {
    let app = h.state();
    let frame = app.frame().expect("a rendered frame");
    app.renderer().read_target(frame.target("final").unwrap()).unwrap()
}

fn mean_abs_difference(a: &ImageF32, b: &ImageF32) -> f64 {
    assert_eq!((a.width, a.height), (b.width, b.height), "the viewport changed size");
    let sum: f64 =
        a.texels.iter().zip(&b.texels).map(|(x, y)| (0..3).map(|c| (x[c] - y[c]).abs() as f64).sum::<f64>()).sum();
    sum / (a.texels.len() * 3) as f64
}

#[test]
fn moving_the_roughness_slider_changes_the_material_and_the_rendered_viewport() {
    let mut h = harness();
    assert_eq!(h.state().scene.objects[h.state().selected].name, "red plastic");
    let before = final_image(&h);
    let rendered = h.state().frames_rendered();
    roughness_slider(&h).set_value_accesskit(0.95);
    h.run_steps(3);
    let app = h.state();
    let m = &app.scene.objects[app.selected].material;
    assert!((m.roughness - 0.95).abs() < 1e-6, "roughness is {}", m.roughness);
    assert_eq!(m.desc.roughness, Some(m.roughness), "the edit reaches what saving and exporting write");
    assert!(app.frames_rendered() > rendered, "no new frame was rendered");
    let after = final_image(&h);
    let diff = mean_abs_difference(&before, &after);
    // A highlight spreading from roughness 0.45 to 0.95 changes the sphere's pixels clearly; an
    // unchanged render would give 0.
    assert!(diff > 1e-3, "the viewport did not change (mean |Δ| = {diff})");
}

#[test]
fn key_2_toggles_bloom_in_the_settings_and_in_the_frame() {
    let mut h = harness();
    assert!(h.state().scene.desc.post.bloom.enabled);
    let bloom_ran = |h: &Harness<'_, Workbench>| {
        h.state().frame().unwrap().report.passes.iter().any(|p| p.name == "bloom" && p.enabled)
    };
    assert!(bloom_ran(&h));
    h.key_press(egui::Key::Num2);
    h.run_steps(3);
    assert!(!h.state().scene.desc.post.bloom.enabled);
    assert!(!bloom_ran(&h), "the frame still ran bloom");
    h.key_press(egui::Key::Num2);
    h.run_steps(3);
    assert!(h.state().scene.desc.post.bloom.enabled);
    assert!(bloom_ran(&h));
}

#[test]
fn keys_do_nothing_while_a_text_field_has_focus() {
    let mut h = harness();
    // The path field of the menu bar, the first text field of the window.
    h.query_all_by_role(egui::accesskit::Role::TextInput).next().expect("the menu bar's path field").focus();
    h.run_steps(1);
    h.key_press(egui::Key::Num2);
    h.run_steps(2);
    assert!(h.state().scene.desc.post.bloom.enabled, "key 2 reached the scene through a text field");
}

#[test]
fn selecting_an_object_switches_the_material_panel() {
    let mut h = harness();
    assert!(h.query_by_label("red plastic — material red plastic").is_some());
    h.get_by_label("copper").click();
    h.run_steps(2);
    assert_eq!(h.state().selected, 1);
    assert!(h.query_by_label("copper — material copper").is_some(), "the material panel still shows the old object");
    // The roughness slider now edits copper, and leaves red plastic alone.
    roughness_slider(&h).set_value_accesskit(0.1);
    h.run_steps(2);
    let objects = &h.state().scene.objects;
    assert!((objects[1].material.roughness - 0.1).abs() < 1e-6);
    assert!((objects[0].material.roughness - 0.45).abs() < 1e-6);
}

#[test]
fn clicking_in_the_viewport_selects_the_object_under_the_cursor() {
    let mut h = harness();
    let rect = h.state().viewport_rect().expect("the viewport was drawn");
    // Project the centre of object 1 (copper) through the scene camera.
    let app = h.state();
    let cam = &app.scene.desc.camera;
    let aspect = rect.width() / rect.height();
    let centre = app.scene.objects[1].world_from_local.transform_point3(glam::Vec3::ZERO);
    let clip = cam.clip_from_view(aspect) * cam.view_from_world() * centre.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    let pos =
        egui::pos2(rect.left() + (ndc.x * 0.5 + 0.5) * rect.width(), rect.top() + (0.5 - ndc.y * 0.5) * rect.height());
    assert_eq!(h.state().selected, 0);
    h.hover_at(pos);
    h.event(egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed: true,
        modifiers: Default::default(),
    });
    h.event(egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: Default::default(),
    });
    h.run_steps(2);
    assert_eq!(h.state().selected, 1, "the click at {pos:?} did not select copper");
}

#[test]
fn undo_and_redo_restore_a_slider_edit_and_the_title_marks_unsaved_changes() {
    let mut h = harness();
    assert_eq!(h.state().title(), "workbench.toml — Kiln");
    roughness_slider(&h).set_value_accesskit(0.8);
    h.run_steps(2);
    assert!(h.state().can_undo());
    assert_eq!(h.state().title(), "*workbench.toml — Kiln");
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run_steps(2);
    assert!((h.state().scene.objects[0].material.roughness - 0.45).abs() < 1e-6, "undo did not restore 0.45");
    assert_eq!(h.state().title(), "workbench.toml — Kiln", "back to the saved state");
    h.key_press_modifiers(egui::Modifiers::COMMAND | egui::Modifiers::SHIFT, egui::Key::Z);
    h.run_steps(2);
    assert!((h.state().scene.objects[0].material.roughness - 0.8).abs() < 1e-6, "redo did not bring 0.8 back");
}

#[test]
fn the_shader_panel_lists_an_injected_diagnostic_with_a_stale_badge() {
    let dir = support::shader_copy();
    let mut h = harness_with(ShaderLibrary::with_root(dir.path()));
    let path = dir.path().join("tonemap.wgsl");
    let text = std::fs::read_to_string(&path).unwrap();
    let broken = text.replacen("let mapped = ", "let mapped = undefined_function_x(c) + ", 1);
    assert_ne!(broken, text, "the injection point moved");
    std::fs::write(&path, broken).unwrap();
    h.get_by_label("Shaders").scroll_to_me();
    // Scrolling is animated: let it settle before clicking where the heading ends up.
    h.run_steps(4);
    h.get_by_label("Shaders").click();
    h.run_steps(2);
    h.get_by_label("Reload shaders").scroll_to_me();
    h.run_steps(1);
    h.get_by_label("Reload shaders").click();
    h.run_steps(3);
    assert_eq!(h.state().renderer().stale_shaders().len(), 1);
    // The section heading counts stale passes and the pass carries a badge.
    assert_eq!(h.query_all_by_label_contains("STALE").count(), 2, "no stale badge");
    let diag = h.query_by_label_contains("tonemap.wgsl:").expect("no diagnostic in the shader panel");
    let text = format!("{diag:?}");
    assert!(text.contains("undefined_function_x"), "the diagnostic does not name the problem: {text}");
    assert!(text.contains('^'), "no caret under the column: {text}");
    // The viewport keeps rendering with the last good pipeline.
    assert!(h.state().frame().is_some());
}

#[test]
fn the_inspector_shows_a_chosen_target_and_probes_its_float_values() {
    let mut h = harness();
    // Below the fold at this size: scrolled into view (the scroll animates over a few frames).
    h.get_by_label("Inspector").scroll_to_me();
    h.run_steps(20);
    h.get_by_label("Inspector").click();
    h.run_steps(2);
    h.state_mut().inspector.target = Some("scene_hdr".into());
    h.run_steps(3);
    let app = h.state();
    let r = app.inspector.readback.as_ref().expect("the inspector read the target back");
    assert_eq!(r.target, "scene_hdr");
    let frame = app.frame().unwrap();
    let direct = app.renderer().read_target(frame.target("scene_hdr").unwrap()).unwrap();
    assert_eq!(r.image, direct, "the probe's texels are the target's own f32 values");
    let (lo, hi) = r.stats.range.unwrap();
    assert_eq!((app.inspector.settings.min, app.inspector.settings.max), (lo, hi), "auto range follows the image");
    assert!(h.query_by_label_contains("finite range").is_some());

    // Hovering the middle of the viewport probes the middle texel of the target.
    let rect = h.state().viewport_rect().unwrap();
    let (w, hgt) = (direct.width, direct.height);
    h.hover_at(rect.center());
    h.run_steps(2);
    let [x, y] = h.state().inspector.hovered.expect("no texel under the cursor");
    assert!(x.abs_diff(w / 2) <= 1 && y.abs_diff(hgt / 2) <= 1, "probed ({x}, {y}) of {w}×{hgt}");
    assert!(h.query_by_label(&format!("texel ({x}, {y})")).is_some(), "the probe is not shown");
}

fn object_names(h: &Harness<'_, Workbench>) -> Vec<String> {
    h.state().scene.objects.iter().map(|o| o.name.clone()).collect()
}

#[test]
fn a_broken_scene_file_shows_its_error_and_the_last_good_scene_stays() {
    let mut h = harness();
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("bad.toml");
    std::fs::write(&bad, "[camera]\nfov_y_deg = 500.0\n").unwrap();
    let before = object_names(&h);
    let ctx = h.ctx.clone();
    h.state_mut().open(&ctx, &bad);
    h.run_steps(2);
    let e = h.state().file_error().expect("no error shown").to_string();
    assert!(e.contains("bad.toml:2") && e.contains("fov_y_deg"), "{e}");
    assert_eq!(object_names(&h), before);
    assert!(h.query_by_label_contains("the current scene stays").is_some(), "the error is not on screen");
    assert_eq!(h.state().title(), "workbench.toml — Kiln");
}

#[test]
fn a_bad_gltf_dropped_on_the_window_is_reported_and_a_good_one_opens() {
    let mut h = harness();
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("broken.glb");
    std::fs::write(&bad, b"this is not a glTF file").unwrap();
    let before = object_names(&h);
    h.input_mut().dropped_files.push(std::sync::Arc::new(support::Dropped(bad)));
    h.run_steps(2);
    let e = h.state().file_error().expect("no error shown").to_string();
    assert!(e.contains("broken.glb"), "{e}");
    assert_eq!(object_names(&h), before, "a bad model replaced the scene");

    let good = support::repo().join("tests/data/gltf/cube/cube.gltf");
    assert!(good.is_file(), "{} is missing", good.display());
    h.input_mut().dropped_files.push(std::sync::Arc::new(support::Dropped(good)));
    h.run_steps(3);
    assert_eq!(h.state().file_error(), None);
    assert_eq!(object_names(&h), vec!["cube".to_string()]);
    assert!(h.state().frame().is_some());
}

#[test]
fn saving_writes_a_scene_kiln_render_reads_and_clears_the_unsaved_marker() {
    let mut h = harness();
    roughness_slider(&h).set_value_accesskit(0.7);
    h.run_steps(2);
    assert!(h.state().title().starts_with('*'));
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("saved.toml");
    h.state_mut().save(&path);
    h.run_steps(1);
    assert_eq!(h.state().file_error(), None);
    assert_eq!(h.state().title(), "saved.toml — Kiln");
    let loaded = Scene::load(Some(&path), &[]).unwrap_or_else(|e| panic!("{e}"));
    assert!((loaded.objects[0].material.roughness - 0.7).abs() < 1e-6);
    assert_eq!(loaded.desc.camera, h.state().scene.desc.camera, "the camera is saved with the scene");
}

#[test]
fn an_idle_workbench_stops_rendering_and_continuous_mode_renders_every_frame() {
    let mut h = harness();
    // Settles: no repaint is requested once the first frames are drawn.
    h.try_run().expect("an idle workbench keeps requesting repaints");
    let rendered = h.state().frames_rendered();
    h.run_steps(5);
    assert_eq!(h.state().frames_rendered(), rendered, "an idle workbench rendered again");

    h.state_mut().continuous = true;
    h.run_steps(5);
    assert!(h.state().frames_rendered() >= rendered + 5, "continuous mode did not render every frame");
    assert!(h.try_run().is_err(), "continuous mode stopped repainting");
}

#[test]
fn frame_and_reset_camera_move_the_view_and_come_back() {
    let mut h = harness();
    let home = h.state().orbit;
    h.key_press(egui::Key::F);
    h.run_steps(2);
    let framed = h.state().orbit;
    assert_ne!(framed, home, "F did not move the camera");
    // Framing puts the centre of every object's bounds at the target.
    assert!(framed.target.y.abs() < 1.0 && framed.distance > 1.0, "{framed:?}");
    h.key_press(egui::Key::Home);
    h.run_steps(2);
    assert_eq!(h.state().orbit, home);
}

#[test]
fn an_export_runs_while_the_window_keeps_drawing_and_reports_where_it_wrote() {
    let mut h = harness();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bundle");
    // Large enough that writing every buffer takes many UI frames on lavapipe.
    h.state_mut().set_export_options(1280, 720, true);
    let ctx = h.ctx.clone();
    h.state_mut().start_export(&ctx, dir.clone());
    assert!(h.state().exporting());
    let drawn = h.state().frames_drawn;
    h.run_steps(3);
    assert!(h.state().frames_drawn >= drawn + 3, "the window stopped drawing during the export");
    // Then wait for it, drawing as the window would.
    let mut steps = 0;
    while h.state().exporting() {
        std::thread::sleep(std::time::Duration::from_millis(50));
        h.step();
        steps += 1;
        assert!(steps < 2400, "the export did not finish in two minutes");
    }
    let status = h.state().export_status().expect("no export status").clone();
    let message = status.unwrap_or_else(|e| panic!("export failed: {e}"));
    assert!(message.contains("1280×720") && message.contains("bundle"), "{message}");
    for f in ["final.png", "final.exr", "scene.exr", "settings.toml", "report.json", "buffers/scene_hdr.exr"] {
        assert!(dir.join(f).is_file(), "{f} is missing");
    }
    let png = image::open(dir.join("final.png")).unwrap();
    assert_eq!((png.width(), png.height()), (1280, 720), "the export took the window's size");
}

#[test]
fn ctrl_s_saves_the_scene_over_its_file() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("copy.toml");
    std::fs::copy(scene_path(), &path).unwrap();
    let mut h = harness_on(path.clone(), support::shaders());
    roughness_slider(&h).set_value_accesskit(0.6);
    h.run_steps(2);
    assert_eq!(h.state().title(), "*copy.toml — Kiln");
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::S);
    h.run_steps(2);
    assert_eq!(h.state().title(), "copy.toml — Kiln");
    let loaded = Scene::load(Some(&path), &[]).unwrap_or_else(|e| panic!("{e}"));
    assert!((loaded.objects[0].material.roughness - 0.6).abs() < 1e-6);
}

#[test]
fn editing_a_light_in_the_scene_panel_changes_the_render() {
    let mut h = harness();
    let mean =
        |img: &ImageF32| img.texels.iter().map(|t| (t[0] + t[1] + t[2]) as f64).sum::<f64>() / img.texels.len() as f64;
    let before = mean(&final_image(&h));
    let original = h.state().scene.desc.lights[0].clone();
    assert!(original.emitter(), "the default scene's light is drawn");
    h.get_by_label_contains("Light 0").click();
    h.run_steps(2);
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "intensity").set_value_accesskit(0.0);
    h.run_steps(3);
    assert_eq!(h.state().scene.desc.lights[0].intensity, 0.0);
    let after = mean(&final_image(&h));
    // Only ambient light is left: the image is clearly darker.
    assert!(after < 0.8 * before, "mean brightness {before} → {after}");
    h.get_by_label("emitter").click();
    h.run_steps(2);
    assert!(!h.state().scene.desc.lights[0].emitter(), "the emitter checkbox did not reach the light");
    // Each edit is an undo step.
    assert!(h.state_mut().undo());
    h.run_steps(2);
    assert!(h.state().scene.desc.lights[0].emitter(), "undo brings the emitter back");
    assert!(h.state_mut().undo());
    h.run_steps(2);
    assert_eq!(h.state().scene.desc.lights[0].intensity, original.intensity, "undo brings the intensity back");
}

#[test]
fn the_material_panel_lists_the_selected_materials_lint_warnings() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lint.toml");
    std::fs::write(
        &path,
        "[camera]\nposition = [0.0, 0.0, 4.0]\n[[lights]]\nposition = [2.0, 2.0, 3.0]\nintensity = 10.0\n\
         [[objects]]\nname = \"half metal\"\nmesh = \"sphere\"\n\
         material = { name = \"half metal\", albedo = [0.8, 0.8, 0.8], metallic = 0.5 }\n\
         [[objects]]\nname = \"clean\"\nmesh = \"sphere\"\ntranslation = [2.5, 0.0, 0.0]\n\
         material = { name = \"clean\", albedo = [0.8, 0.8, 0.8], metallic = 0.0 }\n",
    )
    .unwrap();
    let mut h = harness_on(path, support::shaders());
    assert_eq!(h.state().lint.len(), 1, "{:?}", h.state().lint);
    assert!(h.query_by_label_contains("neither near 0 nor near 1").is_some(), "the warning is not shown");
    // Another object's material has no warning, and the panel shows none.
    h.get_by_label("clean").click();
    h.run_steps(2);
    assert_eq!(h.state().selected, 1);
    assert!(h.query_by_label_contains("neither near 0 nor near 1").is_none());
}

#[test]
fn two_materials_of_one_name_keep_their_own_lint_warnings() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lint.toml");
    std::fs::write(
        &path,
        "[camera]\nposition = [0.0, 0.0, 4.0]\n[[lights]]\nposition = [2.0, 2.0, 3.0]\nintensity = 10.0\n\
         [[objects]]\nname = \"left\"\nmesh = \"sphere\"\n\
         material = { name = \"paint\", albedo = [0.8, 0.8, 0.8], metallic = 0.5 }\n\
         [[objects]]\nname = \"right\"\nmesh = \"sphere\"\ntranslation = [2.5, 0.0, 0.0]\n\
         material = { name = \"paint\", albedo = [0.8, 0.8, 0.8], metallic = 0.0 }\n",
    )
    .unwrap();
    let mut h = harness_on(path, support::shaders());
    assert!(h.query_by_label_contains("neither near 0 nor near 1").is_some(), "the left paint's warning");
    h.get_by_label("right").click();
    h.run_steps(2);
    assert_eq!(h.state().selected, 1);
    assert!(
        h.query_by_label_contains("neither near 0 nor near 1").is_none(),
        "the right paint has the same name but not the warning"
    );
}

/// A scene with one user post pass, `gain.wgsl`, both written into a fresh folder.
fn user_pass_harness(shader: &str) -> (tempfile::TempDir, Harness<'static, Workbench>) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("gain.wgsl"), shader).unwrap();
    let scene = "[[objects]]\nmesh = \"sphere\"\n[[lights]]\nposition = [2.0, 2.0, 3.0]\nintensity = 30.0\n\
                 [[post.passes]]\nshader = \"gain.wgsl\"\n";
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, scene).unwrap();
    let h = harness_on(path, support::shaders());
    (dir, h)
}

fn gain_shader() -> String {
    std::fs::read_to_string(support::repo().join("tests/shaders/gain.wgsl")).unwrap()
}

/// Runs the workbench until `done` holds, for at most 10 s (the watcher and its debounce).
fn run_until(h: &mut Harness<'_, Workbench>, what: &str, done: impl Fn(&Harness<'_, Workbench>) -> bool) {
    let start = std::time::Instant::now();
    while !done(h) {
        assert!(start.elapsed() < std::time::Duration::from_secs(10), "timed out waiting for {what}");
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.run_steps(1);
    }
}

#[test]
fn a_generated_param_slider_changes_the_render_and_is_one_undo_step() {
    let (_dir, mut h) = user_pass_harness(&gain_shader());
    let before = final_image(&h);
    h.get_by_label("Your passes").scroll_to_me();
    h.run_steps(1);
    let slider = h.get_by_role_and_label(egui::accesskit::Role::Slider, "gain");
    slider.set_value_accesskit(3.0);
    h.run_steps(3);
    let gain = |h: &Harness<'_, Workbench>| h.state().scene.desc.post.passes[0].params.get("gain").map(|v| v.0[0]);
    assert_eq!(gain(&h), Some(3.0));
    let diff = mean_abs_difference(&before, &final_image(&h));
    assert!(diff > 1e-3, "the viewport did not change (mean |Δ| = {diff})");
    assert!(h.state_mut().undo(), "the edit is an undo step");
    h.run_steps(2);
    assert_eq!(gain(&h), None, "one undo returns to the file's value (its @default)");
    assert!(!h.state().can_undo(), "the whole edit was one step");
}

#[test]
fn editing_the_shader_while_the_workbench_runs_updates_its_controls_and_shows_diagnostics() {
    let (dir, mut h) = user_pass_harness(&gain_shader());
    let ctx = h.ctx.clone();
    h.state_mut().start_watching(&ctx, std::time::Duration::from_millis(30));
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "gain").set_value_accesskit(2.5);
    h.run_steps(2);

    // A new field: its control appears, and the value of the field that stays is kept.
    let added = gain_shader().replace(
        "    gain: f32,\n",
        "    gain: f32,\n    /// How much to lift the blacks.\n    /// @range(0, 1) @default(0.25)\n    lift: f32,\n",
    );
    std::fs::write(dir.path().join("gain.wgsl"), added).unwrap();
    run_until(&mut h, "the new field's control", |h| {
        h.query_by_role_and_label(egui::accesskit::Role::Slider, "lift").is_some()
    });
    assert_eq!(h.state().scene.desc.post.passes[0].params["gain"].0, [2.5], "the edit survives the reload");

    // A broken annotation: its diagnostic names the line, and the pass keeps its last version.
    let broken = gain_shader().replace("/// @range(0, 8) @default(1)", "/// @rnage(0, 8) @default(1)");
    std::fs::write(dir.path().join("gain.wgsl"), broken).unwrap();
    run_until(&mut h, "the diagnostic", |h| h.query_by_label_contains("unknown annotation @rnage").is_some());
    assert!(h.query_by_label_contains("gain.wgsl:3").is_some(), "the diagnostic names the file and the line (3)");
    assert!(h.query_all_by_label_contains("STALE").count() >= 2, "the heading and the pass are marked stale");
    assert!(h.state().scene.user_passes[0].shader.is_some(), "the last good version keeps running");
}

#[test]
fn saving_a_user_materials_shader_updates_the_render_without_an_undo_step() {
    let dir = tempfile::tempdir().unwrap();
    let shader = dir.path().join("m.wgsl");
    std::fs::copy(support::repo().join("tests/shaders/glow_material.wgsl"), &shader).unwrap();
    let scene =
        "[[objects]]\nmesh = \"sphere\"\nmaterial = { shader = \"m.wgsl\", params = { glow = [0.5, 0.5, 0.5] } }\n";
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, scene).unwrap();
    let mut h = harness_on(path, support::shaders());
    let ctx = h.ctx.clone();
    h.state_mut().start_watching(&ctx, std::time::Duration::from_millis(30));
    let before = final_image(&h);
    let hash = |h: &Harness<'_, Workbench>| h.state().scene.objects[0].material.shader.as_ref().map(|s| s.hash);
    let old = hash(&h);
    let text = std::fs::read_to_string(&shader)
        .unwrap()
        .replace("out.emissive = params.glow;", "out.emissive = params.glow * 2.0;");
    std::fs::write(&shader, text).unwrap();
    run_until(&mut h, "the material's shader to be read again", |h| hash(h) != old);
    h.run_steps(3);
    let diff = mean_abs_difference(&before, &final_image(&h));
    assert!(diff > 1e-3, "the viewport did not change (mean |Δ| = {diff})");
    assert!(!h.state().can_undo(), "a shader on disk is no edit of the document");
    assert_eq!(h.state().title(), "scene.toml — Kiln", "nothing unsaved");
}

#[test]
fn keys_3_and_4_show_the_roughness_and_metallic_views() {
    use kiln::settings::DebugView;
    let mut h = harness();
    let before = h.state().can_undo();
    h.key_press(egui::Key::Num3);
    h.run_steps(3);
    assert_eq!(h.state().scene.desc.render.debug_view, DebugView::Roughness);
    // The viewport shows red plastic's roughness, 0.45 as stored, not its lit colour.
    let app = h.state();
    let hdr = app.renderer().read_target(app.frame().unwrap().target("scene_hdr").unwrap()).unwrap();
    assert!(hdr.texels.iter().any(|t| (t[0] - 0.45).abs() < 1e-3 && t[0] == t[1] && t[1] == t[2]));
    assert_eq!(h.state().can_undo(), before, "a view is no undo step");
    h.key_press(egui::Key::Num4);
    h.run_steps(2);
    assert_eq!(h.state().scene.desc.render.debug_view, DebugView::Metallic);
    h.key_press(egui::Key::Num4);
    h.run_steps(2);
    assert_eq!(h.state().scene.desc.render.debug_view, DebugView::Off, "pressed again: the lit image");
}

fn compare_metrics(h: &Harness<'_, Workbench>) -> kiln::compare::Metrics {
    h.state().compare.analysis.as_ref().expect("the comparison ran").metrics
}

#[test]
fn a_pinned_frame_against_the_unchanged_frame_is_zero_everywhere() {
    let mut h = harness();
    h.get_by_label("Compare (A/B)").scroll_to_me();
    // Scrolling is animated: let it settle before clicking where the heading ends up.
    h.run_steps(4);
    h.get_by_label("Compare (A/B)").click();
    h.run_steps(2);
    h.get_by_label("Pin frame as A").scroll_to_me();
    h.run_steps(4);
    h.get_by_label("Pin frame as A").click();
    h.run_steps(4);
    assert!(h.state().compare.a.is_some(), "{:?}", h.state().compare.problem);
    for target in ["final", "scene_hdr"] {
        h.state_mut().compare.target = Some(target.into());
        h.state_mut().compare.params.view = kiln::app::compare::CompareView::AbsDiff;
        h.state_mut().compare.params.scale = 1000.0;
        h.run_steps(3);
        let m = compare_metrics(&h);
        assert_eq!((m.rel_rmse, m.max_abs, m.mean_ratio, m.flip_mean), (0.0, 0.0, 1.0, 0.0), "{target}");
        let an = h.state().compare.analysis.as_ref().unwrap();
        assert_eq!(an.target, target);
        let shown = kiln::app::compare::compose(
            &h.state().compare.a.as_ref().unwrap().targets[target],
            &an.b,
            kiln::compare::Encoding::Display,
            &an.flip,
            &h.state().compare.params,
        );
        assert!(shown.pixels.iter().all(|c| *c == egui::Color32::BLACK), "{target}: a difference shows");
    }
    // An edit shows: the roughness moves, and the final image differs from A.
    h.state_mut().compare.target = Some("final".into());
    roughness_slider(&h).set_value_accesskit(0.95);
    h.run_steps(4);
    let m = compare_metrics(&h);
    assert!(m.max_abs > 0.01 && m.flip_mean > 0.0, "{m:?}");
}

#[test]
fn dragging_the_wipe_moves_the_split_and_x_toggles_a_and_b() {
    let mut h = harness();
    h.state_mut().pin_reference();
    h.run_steps(3);
    assert!(h.state().compare.active);
    let rect = h.state().viewport_rect().unwrap();
    assert_eq!(h.state().compare.params.split, 0.5);
    let start = egui::pos2(rect.center().x, rect.center().y);
    let end = egui::pos2(rect.left() + rect.width() * 0.2, rect.center().y);
    let camera = h.state().orbit;
    h.drag_at(start);
    h.run_steps(1);
    h.hover_at(egui::pos2(start.x - 20.0, start.y));
    h.run_steps(1);
    h.hover_at(end);
    h.run_steps(1);
    h.drop_at(end);
    h.run_steps(2);
    let split = h.state().compare.params.split;
    assert!((split - 0.2).abs() < 0.02, "the split is at {split}");
    assert_eq!(h.state().orbit, camera, "dragging the line does not orbit the camera");
    h.key_press(egui::Key::X);
    h.run_steps(2);
    let p = h.state().compare.params;
    assert_eq!((p.view, p.show_a), (kiln::app::compare::CompareView::Toggle, true));
    h.key_press(egui::Key::X);
    h.run_steps(2);
    assert!(!h.state().compare.params.show_a);
}

#[test]
fn a_bundle_loads_as_a_and_the_live_frame_renders_at_its_size() {
    let dir = tempfile::tempdir().unwrap();
    // The workbench's own scene rendered headless at 120×80, without buffers.
    let mut r = support::renderer();
    let scene = Scene::load(Some(&scene_path()), &[]).unwrap();
    let frame = r.render(&scene, 120, 80).unwrap();
    kiln::export::export_frame(&r, &scene, &frame, dir.path(), false).unwrap();
    let mut h = harness();
    h.state_mut().load_reference(dir.path());
    h.run_steps(4);
    let app = h.state();
    assert!(app.compare.problem.is_none(), "{:?}", app.compare.problem);
    let f = app.frame().unwrap();
    assert_eq!((f.report.width, f.report.height), (120, 80), "the live frame follows A's size");
    let m = compare_metrics(&h);
    // Same scene, same adapter, same size: the headless render and the window's agree.
    assert!(m.flip_mean < 0.01, "{m:?}");
    assert!(h.state().compare.a.as_ref().unwrap().notes.iter().any(|n| n.contains("without --buffers")));
    // A target the bundle lacks is named, and the live frame shows.
    h.state_mut().compare.target = Some("bloom_bright".into());
    h.run_steps(3);
    let problem = h.state().compare.problem.clone().unwrap_or_default();
    assert!(problem.contains("A has no `bloom_bright`"), "{problem}");
    // A folder that is not a bundle is refused with its name.
    h.state_mut().load_reference(std::path::Path::new("/nonexistent/bundle"));
    let problem = h.state().compare.problem.clone().unwrap_or_default();
    assert!(problem.contains("/nonexistent/bundle") && problem.contains("not a render bundle"), "{problem}");
}

#[test]
fn an_inspected_hdr_target_shows_through_exposure_zooms_to_texels_and_exports() {
    use kiln::render::tools::inspect::Mapping;
    let mut h = harness();
    h.get_by_label("Inspector").scroll_to_me();
    h.run_steps(4);
    h.get_by_label("Inspector").click();
    h.run_steps(2);
    // Chosen in the panel's combo box, as a user does.
    h.get_by_label("view").click();
    h.run_steps(2);
    h.get_by_label("scene_hdr").click();
    h.run_steps(3);
    assert_eq!(h.state().inspector.target.as_deref(), Some("scene_hdr"));
    assert_eq!(h.state().inspector.settings.mapping, Mapping::Exposure, "HDR targets open as a camera sees them");
    // Ctrl+wheel zooms about the cursor; the probe then reads the texel under it in the zoomed view.
    let rect = h.state().viewport_rect().unwrap();
    let at = egui::pos2(rect.left() + rect.width() * 0.25, rect.top() + rect.height() * 0.5);
    h.hover_at(at);
    h.run_steps(1);
    let before = h.state().inspector.hovered.unwrap();
    h.event(egui::Event::Zoom(8.0));
    h.run_steps(2);
    assert!(h.state().inspector.view.zoom > 4.0, "zoom {}", h.state().inspector.view.zoom);
    h.hover_at(egui::pos2(at.x + 40.0, at.y));
    h.run_steps(2);
    let after = h.state().inspector.hovered.unwrap();
    // 40 points at a zoom of 8 move about 40·ppp/8 texels, not 40·ppp.
    let moved = after[0] as i64 - before[0] as i64;
    assert!((1..=12).contains(&moved), "moved {moved} texels from {before:?} to {after:?}");
    h.key_press(egui::Key::Z);
    h.run_steps(2);
    assert_eq!(h.state().inspector.view.zoom, 1.0, "Z fits the image again");

    let dir = tempfile::tempdir().unwrap();
    let exr = dir.path().join("scene_hdr.exr");
    let png = dir.path().join("scene_hdr.png");
    h.state_mut().export_inspected(&exr);
    h.state_mut().export_inspected(&png);
    let app = h.state();
    assert!(
        matches!(&app.inspector.export_status, Some(Ok(s)) if s.contains("as shown")),
        "{:?}",
        app.inspector.export_status
    );
    let direct = app.renderer().read_target(app.frame().unwrap().target("scene_hdr").unwrap()).unwrap();
    assert_eq!(kiln::export::read_exr(&exr).unwrap().texels, direct.texels, "the EXR holds the target's own values");
    let shown = image::open(&png).unwrap().to_rgba8();
    assert_eq!(shown.dimensions(), (direct.width, direct.height));
}

#[test]
fn a_model_opened_on_its_own_is_framed_whatever_its_size() {
    // `kiln model.glb`: the textured cube scaled to 1000 units and placed 3 km away.
    let dir = tempfile::tempdir().unwrap();
    let path = support::kilometre_cube(dir.path());
    let mut h = harness_on(path, support::shaders());
    let covered = |h: &Harness<'_, Workbench>| {
        let app = h.state();
        let hdr = app.renderer().read_target(app.frame().unwrap().target("scene_hdr").unwrap()).unwrap();
        hdr.texels.iter().filter(|t| t[3] > 0.5).count() as f64 / hdr.texels.len() as f64
    };
    assert!(covered(&h) > 0.05, "the model covers {:.1}%", covered(&h) * 100.0);
    // Zoomed far out, F frames it again with the same code.
    for _ in 0..20 {
        h.state_mut().orbit.distance *= 3.0;
    }
    h.state_mut().orbit.distance = h.state().orbit.distance.min(kiln::app::camera::MAX_DISTANCE);
    h.state_mut().scene.desc.camera.far = 1e5;
    // Continuous mode renders every frame, so the edits above show.
    h.state_mut().continuous = true;
    h.run_steps(3);
    assert!(covered(&h) < 0.01, "zoomed out, the model still covers {:.1}%", covered(&h) * 100.0);
    h.key_press(egui::Key::F);
    h.run_steps(3);
    assert!(covered(&h) > 0.05, "after F the model covers {:.1}%", covered(&h) * 100.0);
}

#[test]
fn unsaved_edits_survive_a_crash_and_the_next_start_offers_them_back() {
    let recovery = tempfile::tempdir().unwrap();
    let mut h = harness();
    h.state_mut().enable_recovery(recovery.path().to_path_buf());
    assert!(h.state().pending_recovery().is_empty(), "a clean folder offers nothing");
    let copy = h.state().recovery_file().unwrap().to_path_buf();
    roughness_slider(&h).set_value_accesskit(0.8);
    h.run_steps(2);
    // The undo step wrote the copy: a scene file with the edit.
    let kept = Scene::load(Some(&copy), &[]).unwrap_or_else(|e| panic!("the recovery copy: {e}"));
    assert!((kept.objects[0].material.roughness - 0.8).abs() < 1e-6);
    // The process dies here: no save, no clean exit.
    std::mem::forget(h);

    let mut h = harness();
    h.state_mut().enable_recovery_where(recovery.path().to_path_buf(), |_| false);
    let offered = h.state().pending_recovery().to_vec();
    assert_eq!(offered.len(), 1, "{offered:?}");
    assert_eq!(offered[0].info.original.as_deref(), Some(scene_path().as_path()));
    h.run_steps(2);
    h.get_by_label("Restore").click();
    h.run_steps(3);
    assert!((h.state().scene.objects[0].material.roughness - 0.8).abs() < 1e-6, "the edit is back");
    assert_eq!(h.state().title(), "*workbench.toml — Kiln", "restored edits are unsaved edits of the original");
    assert!(!copy.exists(), "the restored copy is replaced by this session's own");

    // Saving leaves nothing to recover.
    let tmp = tempfile::tempdir().unwrap();
    h.state_mut().save(&tmp.path().join("saved.toml"));
    h.run_steps(2);
    let left: Vec<_> = std::fs::read_dir(recovery.path()).unwrap().collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn a_lost_device_keeps_the_document_says_so_and_the_scene_still_saves() {
    let mut h = harness();
    roughness_slider(&h).set_value_accesskit(0.8);
    h.run_steps(2);
    // What a driver reset does to the window's device; egui-wgpu does not make a new one.
    h.state().renderer().context().device.destroy();
    h.run_steps(3);
    let reason = h.state().device_lost().expect("the loss is detected");
    assert!(reason.contains("destroyed"), "{reason}");
    let _ = h.get_by_label("The GPU device was lost");
    assert!((h.state().scene.objects[0].material.roughness - 0.8).abs() < 1e-6, "the edit is kept");
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("after_loss.toml");
    h.state_mut().save(&path);
    h.run_steps(1);
    assert_eq!(h.state().file_error(), None);
    let saved = Scene::load(Some(&path), &[]).unwrap_or_else(|e| panic!("{e}"));
    assert!((saved.objects[0].material.roughness - 0.8).abs() < 1e-6);
}
