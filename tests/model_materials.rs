//! Editing the materials of a real glTF model in the workbench: a click on a part selects its
//! glTF material, the Material panel edits that material as the scene's override of it, and
//! every control it shows reaches the render.

mod support;

use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use kiln::app::Workbench;
use kiln::app::model_material::model_material_ui;
use kiln::image_f32::ImageF32;
use kiln::material::Material;
use kiln::material::overrides::{MapOverride, MaterialOverride};
use kiln::scene::Scene;

/// `two_nodes.gltf` (materials "red" #0 on the triangle and on the quad's triangle, "green" #1
/// on the quad) seen from +X, no post effects.
fn parts_scene_path() -> std::path::PathBuf {
    support::repo().join("tests/scenes/two_nodes_parts.toml")
}

fn workbench() -> Harness<'static, Workbench> {
    support::workbench_on(parts_scene_path(), egui::vec2(900.0, 640.0))
}

fn target(h: &Harness<'_, Workbench>, name: &str) -> ImageF32 {
    let app = h.state();
    let frame = app.frame().expect("a rendered frame");
    app.renderer().read_target(frame.target(name).unwrap()).unwrap()
}

fn texels_differing(a: &ImageF32, b: &ImageF32) -> usize {
    assert_eq!((a.width, a.height), (b.width, b.height), "the frame changed size");
    a.texels.iter().zip(&b.texels).filter(|(x, y)| (0..3).any(|c| (x[c] - y[c]).abs() > 1e-6)).count()
}

fn click_at(h: &mut Harness<'_, Workbench>, pos: egui::Pos2) {
    h.hover_at(pos);
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: Default::default(),
        });
    }
    h.run_steps(2);
}

/// A screen position whose pixel shows the material with base colour `want` (red or green)
/// and not the other: read from the workbench's own base-colour view of the frame, so that it
/// does not depend on the picking under test.
fn pixel_of(h: &mut Harness<'_, Workbench>, green: bool) -> egui::Pos2 {
    h.state_mut().scene.desc.render.debug_view = kiln::settings::DebugView::BaseColor;
    h.state_mut().edited();
    h.run_steps(2);
    let img = target(h, "final");
    h.state_mut().scene.desc.render.debug_view = kiln::settings::DebugView::Off;
    h.state_mut().edited();
    h.run_steps(2);
    let rect = h.state().viewport_rect().expect("the viewport was drawn");
    // The texel nearest the middle of the material's region (away from its edges).
    let hits: Vec<(u32, u32)> = (0..img.height)
        .flat_map(|y| (0..img.width).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let t = img.texels[(y * img.width + x) as usize];
            let (own, other) = if green { (t[1], t[0]) } else { (t[0], t[1]) };
            own > 0.5 && other < 0.1
        })
        .collect();
    assert!(hits.len() > 20, "the material is in view ({} texels)", hits.len());
    let (sx, sy) = hits.iter().fold((0u64, 0u64), |(a, b), &(x, y)| (a + x as u64, b + y as u64));
    let (cx, cy) = (sx as f32 / hits.len() as f32, sy as f32 / hits.len() as f32);
    let &(x, y) = hits
        .iter()
        .min_by(|a, b| {
            let d = |p: &(u32, u32)| (p.0 as f32 - cx).powi(2) + (p.1 as f32 - cy).powi(2);
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    egui::pos2(
        rect.left() + (x as f32 + 0.5) / img.width as f32 * rect.width(),
        rect.top() + (y as f32 + 0.5) / img.height as f32 * rect.height(),
    )
}

#[test]
fn the_material_panel_of_a_model_shows_no_controls_until_a_part_is_selected() {
    let h = workbench();
    // The object's own `material` draws nothing here: no slider may pretend to edit it.
    assert!(h.query_by_role_and_label(Role::Slider, "roughness").is_none());
    assert!(h.query_by_label_contains("to edit it").is_some());
}

#[test]
fn clicking_a_part_selects_its_gltf_material() {
    let mut h = workbench();
    let green = pixel_of(&mut h, true);
    let red = pixel_of(&mut h, false);
    click_at(&mut h, green);
    assert_eq!(h.state().selected_material, Some(1), "the click at {green:?} did not select \"green\"");
    assert!(h.query_by_label_contains("glTF material \"green\" (#1)").is_some(), "the Material panel");
    click_at(&mut h, red);
    assert_eq!(h.state().selected_material, Some(0), "the click at {red:?} did not select \"red\"");
    assert!(h.query_by_label_contains("glTF material \"red\" (#0)").is_some());
}

#[test]
fn the_scene_panel_lists_the_models_materials_with_their_primitives_and_highlights_one() {
    let mut h = workbench();
    // From the file: "red" is the triangle's material and the quad mesh's second primitive's.
    h.get_by_label("\"red\" (#0) — 2 primitives").click();
    h.run_steps(2);
    assert!(h.query_by_label("\"green\" (#1) — 1 primitive").is_some());
    assert_eq!(h.state().selected_material, Some(0));
    let now = h.ctx.input(|i| i.time);
    assert_eq!(h.state().highlighted(now), Some((0, 0)), "selecting it tints its parts");
}

#[test]
fn an_edit_changes_only_its_materials_override_and_undo_restores_the_gltf_value() {
    let mut h = workbench();
    h.get_by_label("\"green\" (#1) — 1 primitive").click();
    h.run_steps(2);
    let before = target(&h, "scene_hdr");
    let slider = h.get_by_role_and_label(Role::Slider, "roughness");
    // The panel shows the glTF's own factor.
    let roughness = |n: &egui_kittest::Node<'_>| n.accesskit_node().numeric_value().unwrap();
    assert!((roughness(&slider) - 0.8).abs() < 1e-6, "{}", roughness(&slider));
    slider.set_value_accesskit(0.1);
    h.run_steps(3);
    let app = h.state();
    let ov = &app.scene.desc.objects[0].materials;
    assert_eq!(ov.keys().collect::<Vec<_>>(), ["green"], "the override is keyed by the material's name");
    assert_eq!(ov["green"], MaterialOverride { roughness: Some(0.1), ..Default::default() });
    let after = target(&h, "scene_hdr");
    assert!(texels_differing(&before, &after) > 20, "the edit changed the frame");

    assert!(h.state_mut().undo());
    h.run_steps(3);
    assert!(h.state().scene.desc.objects[0].materials.is_empty(), "undo leaves no override");
    assert!(h.state().scene.objects[0].material_patches.is_empty());
    let slider = h.get_by_role_and_label(Role::Slider, "roughness");
    let back = slider.accesskit_node().numeric_value().unwrap();
    assert!((back - 0.8).abs() < 1e-6, "the glTF's own value is back: {back}");
    assert_eq!(texels_differing(&before, &target(&h, "scene_hdr")), 0, "and so is the frame");
}

#[test]
fn undo_lints_again_each_material_it_changes_selected_or_not() {
    let mut h = workbench();
    let metallic_warnings = |h: &Harness<'_, Workbench>| {
        h.state().lint.iter().filter(|(_, w)| w.message.contains("metallic = 0.5")).count()
    };
    h.get_by_label("\"red\" (#0) — 2 primitives").click();
    h.run_steps(2);
    h.get_by_role_and_label(Role::Slider, "metallic").set_value_accesskit(0.5);
    h.run_steps(3);
    assert_eq!(metallic_warnings(&h), 1, "{:?}", h.state().lint);
    // Another material is selected and edited; undoing both steps restores red too.
    h.get_by_label("\"green\" (#1) — 1 primitive").click();
    h.run_steps(2);
    h.get_by_role_and_label(Role::Slider, "roughness").set_value_accesskit(0.1);
    h.run_steps(3);
    assert!(h.state_mut().undo() && h.state_mut().undo());
    h.run_steps(2);
    assert!(h.state().scene.desc.objects[0].materials.is_empty());
    assert_eq!(metallic_warnings(&h), 0, "red's warning went with its edit: {:?}", h.state().lint);
}

#[test]
fn apply_to_all_parts_is_an_explicit_undoable_action() {
    let mut h = workbench();
    let field = h.get_by_role_and_label(Role::TextInput, "material file");
    field.focus();
    h.run_steps(1);
    h.get_by_role_and_label(Role::TextInput, "material file").type_text("../../materials/gold.toml");
    h.run_steps(1);
    h.get_by_label("Apply to all parts").click();
    h.run_steps(3);
    let app = h.state();
    assert!(!app.scene.objects[0].model_materials, "{:?}", app.file_error());
    assert_eq!(app.scene.objects[0].material.name, "gold");
    assert!(h.query_by_label("Use the model's own materials").is_some());
    assert!(h.state_mut().undo());
    h.run_steps(2);
    assert!(h.state().scene.objects[0].model_materials, "undo gives the model its materials back");
}

// ---- The walk: every control of the editor changes the frame ----

/// A scene made so that every control of the editor can show: `textured_cube.gltf` with its
/// base colour, metallic-roughness, normal and occlusion textures plus an emissive one, as a
/// `MASK` material (alpha 0.6, cutoff 0.4), with the face towards the camera removed so that
/// back faces are in view, and ambient light for the occlusion to darken.
fn walk_scene(dir: &std::path::Path) -> Scene {
    let models = support::repo().join("assets/models");
    for f in ["textured_cube.bin", "textured_cube_albedo.png", "textured_cube_normal.png", "textured_cube_orm.png"] {
        std::fs::copy(models.join(f), dir.join(f)).unwrap();
    }
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(models.join("textured_cube.gltf")).unwrap()).unwrap();
    let m = &mut doc["materials"][0];
    m["alphaMode"] = "MASK".into();
    m["alphaCutoff"] = 0.4.into();
    m["doubleSided"] = true.into();
    m["pbrMetallicRoughness"]["baseColorFactor"] = serde_json::json!([1.0, 1.0, 1.0, 0.6]);
    m["emissiveTexture"] = serde_json::json!({ "index": 0 });
    m["emissiveFactor"] = serde_json::json!([0.3, 0.3, 0.3]);
    // The last face of the cube is its −Z face: 30 of its 36 indices leave it open there.
    let indices = doc["meshes"][0]["primitives"][0]["indices"].as_u64().unwrap() as usize;
    assert_eq!(doc["accessors"][indices]["count"], 36);
    doc["accessors"][indices]["count"] = 30.into();
    std::fs::write(dir.join("walk.gltf"), serde_json::to_string_pretty(&doc).unwrap()).unwrap();
    let text = "[camera]\nposition = [0.8, 0.6, -5.0]\ntarget = [0.0, 0.0, 0.0]\nfov_y_deg = 40.0\n\
                [environment]\nambient = [0.5, 0.5, 0.5]\n\
                [[lights]]\nposition = [1.5, 2.0, -4.0]\nintensity = 40.0\n\
                [render]\nmsaa = 1\n[post.bloom]\nenabled = false\n[post.shafts]\nenabled = false\n\
                [[objects]]\nmesh = \"walk.gltf\"\n";
    let path = dir.join("walk.toml");
    std::fs::write(&path, text).unwrap();
    Scene::load(Some(&path), &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// The walk's editor, in a scene with ambient light (as the walk's scene has).
struct Editor {
    own: Material,
    ov: MaterialOverride,
}

fn editor(own: &Material) -> Harness<'static, Editor> {
    let mut h = Harness::builder().with_size(egui::vec2(480.0, 1400.0)).build_ui_state(
        |ui, e: &mut Editor| {
            model_material_ui(ui, &e.own, &mut e.ov, true);
        },
        Editor { own: own.clone(), ov: MaterialOverride::default() },
    );
    h.run_steps(2);
    h
}

const WALKED: [Role; 5] = [Role::Slider, Role::SpinButton, Role::CheckBox, Role::ComboBox, Role::TextInput];

fn controls<'a>(h: &'a Harness<'_, Editor>) -> Vec<(Role, String, egui_kittest::Node<'a>)> {
    WALKED
        .iter()
        .flat_map(|&role| {
            h.query_all_by_role(role).map(move |n| (role, n.accesskit_node().label().unwrap_or_default(), n))
        })
        .collect()
}

/// Changes control `k` of a fresh editor, and returns the override it left with what it did.
fn change(own: &Material, k: usize, replacement: &str) -> (String, MaterialOverride) {
    let mut h = editor(own);
    let (role, label, what) = {
        let all = controls(&h);
        let (role, label, node) = &all[k];
        let what = match role {
            Role::Slider | Role::SpinButton => {
                let a = node.accesskit_node();
                let v = a.numeric_value().unwrap();
                let (lo, hi) = (a.min_numeric_value().unwrap_or(f64::MIN), a.max_numeric_value().unwrap_or(f64::MAX));
                // A step of about a third of a bounded range, away from the nearer end.
                let new = if hi - lo < 1e4 {
                    if v < (lo + hi) / 2.0 { v + 0.37 * (hi - lo) } else { v - 0.37 * (hi - lo) }
                } else {
                    v + 0.37
                };
                node.set_value_accesskit(new);
                format!("{v} → {new}")
            }
            Role::CheckBox | Role::ComboBox => {
                node.click();
                "clicked".to_string()
            }
            _ => {
                node.focus();
                "typed".to_string()
            }
        };
        (*role, label.clone(), what)
    };
    h.run_steps(2);
    match role {
        Role::ComboBox => {
            // MASK is the model's mode: choose another.
            h.get_by_label("Blend").click();
            h.run_steps(2);
        }
        Role::TextInput => {
            h.query_all_by_role(Role::TextInput)
                .nth(k - controls(&h).iter().position(|c| c.0 == Role::TextInput).unwrap())
                .unwrap()
                .type_text(replacement);
            h.run_steps(1);
            h.key_press(egui::Key::Enter);
            h.run_steps(2);
        }
        _ => {}
    }
    (format!("{role:?} \"{label}\" ({what})"), h.state().ov.clone())
}

#[test]
fn every_control_of_a_gltf_material_changes_the_lighting_target() {
    let dir = tempfile::tempdir().unwrap();
    let mut scene = walk_scene(dir.path());
    let mut r = support::renderer();
    let baseline = support::render(&mut r, &scene, 48, 48).0;
    let kiln::scene::MeshRef::Gltf(path) = &scene.objects[0].mesh else { panic!("a model") };
    let model = kiln::gltf_import::load_model(path).unwrap();
    let own = model.materials[0].clone();

    let h = editor(&own);
    let all: Vec<(Role, String)> = controls(&h).into_iter().map(|(r, l, _)| (r, l)).collect();
    drop(h);
    // Everything the scene was made to show is shown.
    for (role, label) in [
        (Role::Slider, "alpha"),
        (Role::Slider, "metallic"),
        (Role::Slider, "roughness"),
        (Role::Slider, "normal scale"),
        (Role::Slider, "occlusion strength"),
        (Role::Slider, "emissive strength"),
        (Role::Slider, "alpha cutoff"),
        (Role::Slider, "rotation"),
        (Role::CheckBox, "double-sided"),
        (Role::CheckBox, "base colour texture"),
        (Role::CheckBox, "metallic-roughness texture"),
        (Role::CheckBox, "normal texture"),
        (Role::CheckBox, "occlusion texture"),
        (Role::CheckBox, "emissive texture"),
    ] {
        assert!(all.iter().any(|(r, l)| *r == role && l.contains(label)), "no {role:?} \"{label}\" in {all:?}");
    }
    let count = |role| all.iter().filter(|(r, _)| *r == role).count();
    // Base colour R G B, emissive R G B, offset U V, scale U V (and each slider's value box);
    // one path field per texture.
    let components =
        all.iter().filter(|(r, l)| *r == Role::SpinButton && ["R", "G", "B", "U", "V"].contains(&l.as_str()));
    assert_eq!(components.count(), 10, "{all:?}");
    assert_eq!(count(Role::TextInput), 5, "{all:?}");
    assert_eq!(count(Role::ComboBox), 1, "{all:?}");

    // Replacement images that differ from what each slot holds.
    let text_inputs: Vec<usize> = (0..all.len()).filter(|&k| all[k].0 == Role::TextInput).collect();
    let replacement = |k: usize| {
        let nth = text_inputs.iter().position(|&t| t == k).unwrap_or(0);
        [
            "textured_cube_normal.png",
            "textured_cube_albedo.png",
            "textured_cube_albedo.png",
            "textured_cube_albedo.png",
            "textured_cube_normal.png",
        ][nth]
    };
    let mut without_effect = Vec::new();
    for k in 0..all.len() {
        let (what, ov) = change(&own, k, replacement(k));
        assert_ne!(ov, MaterialOverride::default(), "{what} set nothing");
        let names = model.material_names.clone();
        scene.set_model_override(0, 0, &names, ov.clone()).unwrap();
        let after = support::render(&mut r, &scene, 48, 48).0;
        scene.set_model_override(0, 0, &names, MaterialOverride::default()).unwrap();
        if texels_differing(&baseline, &after) == 0 {
            without_effect.push(format!("{what}: {ov:?}"));
        }
    }
    assert!(without_effect.is_empty(), "controls without effect on scene_hdr:\n{}", without_effect.join("\n"));
}

#[test]
fn under_black_emission_the_emissive_texture_has_no_control_as_it_has_no_effect() {
    let dir = tempfile::tempdir().unwrap();
    let mut scene = walk_scene(dir.path());
    let kiln::scene::MeshRef::Gltf(path) = &scene.objects[0].mesh else { panic!("a model") };
    let model = kiln::gltf_import::load_model(path).unwrap();
    let names = model.material_names.clone();
    // Why the control goes: with the emission black, the texture on or off draws the same.
    let mut r = support::renderer();
    let black = MaterialOverride { emissive: Some([0.0; 3]), ..Default::default() };
    scene.set_model_override(0, 0, &names, black.clone()).unwrap();
    let on = support::render(&mut r, &scene, 48, 48).0;
    let off = MaterialOverride { emissive_map: Some(MapOverride::Enabled(false)), ..black };
    scene.set_model_override(0, 0, &names, off).unwrap();
    assert_eq!(texels_differing(&on, &support::render(&mut r, &scene, 48, 48).0), 0);

    let mut own = model.materials[0].clone();
    own.emissive = [0.0; 3];
    let mut h = editor(&own);
    assert!(h.query_by_label("emissive texture").is_none(), "no emissive texture checkbox");
    assert!(h.query_by_label_contains("emissive texture: no effect while the emission is black").is_some());
    assert_eq!(h.query_all_by_role(Role::TextInput).count(), 4, "no path field for the emissive texture");
    // An emissive colour brings the control back.
    // The second G is the emissive colour's (the first, the base colour's).
    let g =
        h.query_all_by_role(Role::SpinButton).filter(|n| n.accesskit_node().label().unwrap_or_default().trim() == "G");
    g.skip(1).next().expect("an emissive G").set_value_accesskit(0.5);
    h.run_steps(2);
    assert!(h.query_by_label("emissive texture").is_some(), "{:?}", h.state().ov);
}

#[test]
fn export_model_writes_the_edited_material_into_a_glb() {
    let mut h = workbench();
    h.get_by_label("\"green\" (#1) — 1 primitive").click();
    h.run_steps(2);
    h.get_by_role_and_label(Role::Slider, "roughness").set_value_accesskit(0.25);
    h.run_steps(2);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("edited.glb");
    // The panel is taller than the window: bring the export row into view.
    h.get_by_role_and_label(Role::TextInput, "model file").scroll_to_me();
    h.run_steps(2);
    h.get_by_role_and_label(Role::TextInput, "model file").focus();
    h.run_steps(1);
    // Replace the field's default with the path.
    h.get_by_role_and_label(Role::TextInput, "model file").set_text_value_accesskit(&out.display().to_string());
    h.run_steps(1);
    h.get_by_label("Export model").click();
    h.run_steps(2);
    let report =
        h.query_all_by_label_contains("edited.glb").filter_map(|n| n.accesskit_node().label()).collect::<Vec<_>>();
    assert!(h.query_by_label_contains("1 material changed").is_some(), "no report of the export: {report:?}");
    let m = kiln::gltf_import::load_model(&kiln::assets::AssetPath::File(out)).unwrap_or_else(|e| panic!("{e}"));
    assert!((m.materials[1].roughness - 0.25).abs() < 1e-6, "{}", m.materials[1].roughness);
    assert!((m.materials[0].roughness - 0.5).abs() < 1e-6, "\"red\" is the model's own");
}

#[test]
fn export_model_onto_the_models_own_file_asks_first_and_writes_only_when_told() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("two_nodes.gltf");
    std::fs::copy(support::repo().join("assets/models/two_nodes.gltf"), &model).unwrap();
    let scene = std::fs::read_to_string(parts_scene_path())
        .unwrap()
        .replace("\"../../assets/models/two_nodes.gltf\"", "\"two_nodes.gltf\"");
    std::fs::write(dir.path().join("scene.toml"), scene).unwrap();
    let mut h = support::workbench_on(dir.path().join("scene.toml"), egui::vec2(900.0, 640.0));
    h.get_by_label("\"green\" (#1) — 1 primitive").click();
    h.run_steps(2);
    h.get_by_role_and_label(Role::Slider, "roughness").set_value_accesskit(0.25);
    h.run_steps(2);
    let original = std::fs::read(&model).unwrap();
    h.get_by_role_and_label(Role::TextInput, "model file").scroll_to_me();
    h.run_steps(2);
    h.get_by_role_and_label(Role::TextInput, "model file").focus();
    h.run_steps(1);
    h.get_by_role_and_label(Role::TextInput, "model file").set_text_value_accesskit("two_nodes.gltf");
    h.run_steps(1);
    h.get_by_label("Export model").click();
    h.run_steps(3);
    assert!(
        matches!(h.state().prompt(), Some(kiln::app::files::Prompt::ExportOverSource { .. })),
        "the workbench asks before writing over the model: {:?}",
        h.state().prompt()
    );
    assert_eq!(std::fs::read(&model).unwrap(), original, "nothing is written before the answer");
    h.get_by_label("Cancel").click();
    h.run_steps(2);
    assert_eq!(std::fs::read(&model).unwrap(), original, "Cancel leaves the original");

    h.get_by_label("Export model").click();
    h.run_steps(3);
    h.get_by_label("Write over the model").click();
    h.run_steps(2);
    let m = kiln::gltf_import::load_model(&kiln::assets::AssetPath::File(model)).unwrap_or_else(|e| panic!("{e}"));
    assert!((m.materials[1].roughness - 0.25).abs() < 1e-6, "the answer wrote the edit over the model");
}

#[test]
fn an_image_dropped_on_a_texture_slot_replaces_that_texture_and_nothing_else() {
    let mut h = workbench();
    h.get_by_label("\"green\" (#1) — 1 primitive").click();
    h.run_steps(2);
    let before = target(&h, "scene_hdr");
    let field = h.get_by_role_and_label(Role::TextInput, "albedo_map: an image file, resolved from the scene's folder");
    field.scroll_to_me();
    h.run_steps(2);
    let at = h
        .get_by_role_and_label(Role::TextInput, "albedo_map: an image file, resolved from the scene's folder")
        .rect()
        .center();
    h.hover_at(at);
    let image = support::repo().join("assets/textures/tiles_albedo.png");
    h.input_mut().dropped_files.push(std::sync::Arc::new(support::Dropped(image.clone())));
    h.run_steps(3);
    let app = h.state();
    let ov = &app.scene.desc.objects[0].materials["green"];
    assert_eq!(ov.albedo_map, Some(kiln::material::overrides::MapOverride::Path(image.display().to_string())));
    assert_eq!(app.scene.desc.environment.map, None, "a texture is no environment map");
    assert_eq!(app.file_error(), None);
    assert!(texels_differing(&before, &target(&h, "scene_hdr")) > 20, "the texture shows");

    // Dropped away from every slot, an image is no texture and the message says where to go.
    h.hover_at(egui::pos2(20.0, 200.0));
    let other = support::repo().join("assets/models/textured_cube_normal.png");
    h.input_mut().dropped_files.push(std::sync::Arc::new(support::Dropped(other)));
    h.run_steps(3);
    let app = h.state();
    let kept = &app.scene.desc.objects[0].materials["green"].albedo_map;
    assert_eq!(kept, &Some(MapOverride::Path(image.display().to_string())), "the first drop stays");
    let error = app.file_error().unwrap_or_default();
    assert!(error.contains("textured_cube_normal.png") && error.contains("onto a texture slot"), "{error}");
}

#[test]
fn a_saved_edit_is_an_override_in_the_scene_file_that_renders_the_same() {
    let mut h = workbench();
    h.get_by_label("\"red\" (#0) — 2 primitives").click();
    h.run_steps(2);
    h.get_by_role_and_label(Role::Slider, "metallic").set_value_accesskit(1.0);
    h.run_steps(3);
    let edited = target(&h, "scene_hdr");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("saved.toml");
    h.state_mut().save(&path);
    assert_eq!(h.state().file_error(), None);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("[objects.materials.red]"), "{text}");
    let saved = Scene::load(Some(&path), &[]).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(saved.desc.objects[0].materials["red"].metallic, Some(1.0));
    let mut r = support::renderer();
    let (w, hh) = (edited.width, edited.height);
    let again = support::render(&mut r, &saved, w, hh).0;
    assert_eq!(texels_differing(&edited, &again), 0, "the saved scene renders as the edit did");
}

#[test]
fn a_texture_that_does_not_load_is_named_and_the_last_good_frame_stays_until_undo() {
    let mut h = workbench();
    h.get_by_label("\"green\" (#1) — 1 primitive").click();
    h.run_steps(2);
    let before = target(&h, "scene_hdr");
    let label = "albedo_map: an image file, resolved from the scene's folder";
    h.get_by_role_and_label(Role::TextInput, label).scroll_to_me();
    h.run_steps(2);
    h.get_by_role_and_label(Role::TextInput, label).focus();
    h.run_steps(1);
    h.get_by_role_and_label(Role::TextInput, label).type_text("no_such_texture.png");
    h.run_steps(1);
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
    let e = h.state().render_error().map(str::to_string).expect("the render names the problem");
    assert!(e.contains("no_such_texture.png"), "{e}");
    assert_eq!(texels_differing(&before, &target(&h, "scene_hdr")), 0, "the last good frame stays");
    assert!(h.state_mut().undo());
    h.run_steps(3);
    assert_eq!(h.state().render_error(), None, "undo renders again");
}

#[test]
fn a_model_opened_alone_is_tuned_by_a_click_and_saved_as_a_scene_and_as_a_glb_leaving_it_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("models")).unwrap();
    let model = dir.path().join("models/two_nodes.gltf");
    std::fs::copy(support::repo().join("assets/models/two_nodes.gltf"), &model).unwrap();
    let original = std::fs::read(&model).unwrap();
    // `kiln models/two_nodes.gltf`: no scene file.
    let scene = Scene::load(Some(&model), &[]).unwrap_or_else(|e| panic!("{e}"));
    let opened = model.clone();
    let mut h = Harness::builder().wgpu().with_size(egui::vec2(900.0, 640.0)).build_eframe(move |cc| {
        Workbench::from_creation_context(cc, scene, Some(opened), support::shaders())
            .unwrap_or_else(|e| panic!("the workbench needs a wgpu adapter: {e}"))
    });
    h.run_steps(3);
    let at = pixel_of(&mut h, true);
    click_at(&mut h, at);
    assert!(h.query_by_label_contains("glTF material \"green\" (#1)").is_some(), "the click selected green");
    let before = target(&h, "scene_hdr");
    h.get_by_role_and_label(Role::Slider, "roughness").set_value_accesskit(0.1);
    h.run_steps(3);
    assert!(texels_differing(&before, &target(&h, "scene_hdr")) > 20, "the edit shows live");

    // Saved as overrides in a scene file of another folder.
    let saved = dir.path().join("scenes/tuned.toml");
    std::fs::create_dir_all(saved.parent().unwrap()).unwrap();
    h.state_mut().save(&saved);
    assert_eq!(h.state().file_error(), None);
    let loaded = Scene::load(Some(&saved), &[]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        loaded.desc.objects[0].materials["green"],
        MaterialOverride { roughness: Some(0.1), ..Default::default() }
    );
    // Saved as a new .glb: green is tuned, red is the model's.
    let glb = dir.path().join("tuned.glb");
    kiln::export::model::export_model(&h.state().scene, 0, &glb).unwrap_or_else(|e| panic!("{e}"));
    let own = kiln::gltf_import::load_model(&kiln::assets::AssetPath::File(model.clone())).unwrap();
    let tuned = kiln::gltf_import::load_model(&kiln::assets::AssetPath::File(glb)).unwrap();
    assert_eq!(tuned.materials[1].roughness, 0.1);
    let factors = |m: &Material| (m.albedo, m.alpha, m.metallic, m.roughness, m.emissive, m.alpha_mode);
    assert_eq!(factors(&tuned.materials[0]), factors(&own.materials[0]));
    assert_eq!(std::fs::read(&model).unwrap(), original, "the model file is untouched");
}
