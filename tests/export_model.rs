//! `kiln export-model`: a glTF object written with the scene's material overrides applied to
//! the model's own materials, and nothing else of the model changed.

mod support;

use std::path::Path;

use kiln::export::model::{ModelExportError, export_model};
use kiln::gltf_import::{Model, load_model};
use kiln::image_f32::ImageF32;
use kiln::material::{MapSlot, MapSource, Material};
use kiln::scene::{MeshRef, Scene};

fn asset(path: &Path) -> kiln::assets::AssetPath {
    kiln::assets::AssetPath::File(path.to_path_buf())
}

/// A scene file in `dir` drawing `model` (a path from `dir`) seen from +X, with `overrides`.
fn scene_in(dir: &Path, model: &str, overrides: &str) -> Scene {
    scene_seen_from(dir, "position = [6.0, 1.2, -0.3]\ntarget = [1.0, 1.2, -0.3]", model, overrides)
}

/// As [`scene_in`], the camera given by its `[camera]` position and target.
fn scene_seen_from(dir: &Path, camera: &str, model: &str, overrides: &str) -> Scene {
    let text = format!(
        "[camera]\n{camera}\nfov_y_deg = 40.0\n\
         [environment]\nambient = [0.2, 0.2, 0.2]\n\
         [[lights]]\nposition = [4.0, 2.0, 1.0]\nintensity = 30.0\n[render]\nmsaa = 1\n\
         [post.bloom]\nenabled = false\n[post.shafts]\nenabled = false\n\
         [[objects]]\nname = \"model\"\nmesh = \"{model}\"\n{overrides}"
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    Scene::load(Some(&path), &[]).unwrap_or_else(|e| panic!("{e}"))
}

fn model_of(scene: &Scene) -> Model {
    let MeshRef::Gltf(p) = &scene.objects[0].mesh else { panic!("a model") };
    load_model(p).unwrap_or_else(|e| panic!("{e}"))
}

/// The materials as `scene` draws them: the model's with the scene's overrides applied.
fn drawn_materials(scene: &Scene) -> Vec<Material> {
    let model = model_of(scene);
    model
        .materials
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let mut m = m.clone();
            if let Some(p) = scene.objects[0].material_patches.get(&i) {
                p.apply(&mut m);
            }
            m
        })
        .collect()
}

/// The decoded texels of each map of `m`, by slot: maps compared by content, wherever they
/// live (a file, or an image inside a model).
fn map_texels(m: &Material, model: &Model) -> Vec<(MapSlot, Vec<u8>)> {
    m.maps
        .iter()
        .map(|(slot, source)| {
            let img = match source {
                MapSource::Gltf { image, .. } => model.images[*image].clone().expect("a decoded image"),
                MapSource::File(p) => image::load_from_memory(&p.read_bytes().unwrap()).unwrap(),
            };
            (*slot, img.to_rgba8().into_raw())
        })
        .collect()
}

fn assert_same_material(want: &Material, want_model: &Model, got: &Material, got_model: &Model) {
    let scalars = |m: &Material| {
        (
            (m.albedo, m.alpha, m.metallic, m.roughness, m.normal_scale, m.occlusion_strength),
            (m.alpha_mode, m.alpha_cutoff, m.double_sided),
            (m.uv_offset, m.uv_rotation, m.uv_scale),
            // A channel counts where its map is sampled.
            [
                (MapSlot::Roughness, m.roughness_channel),
                (MapSlot::Metallic, m.metallic_channel),
                (MapSlot::Occlusion, m.occlusion_channel),
            ]
            .map(|(slot, c)| m.maps.iter().any(|(s, _)| *s == slot).then_some(c)),
        )
    };
    assert_eq!(scalars(want), scalars(got), "material {}", want.name);
    // Emission is written as a factor in [0, 1] times a strength: equal to f32 rounding.
    for c in 0..3 {
        assert!((want.emissive[c] - got.emissive[c]).abs() <= 1e-6 * want.emissive[c].max(1.0), "{want:?} {got:?}");
    }
    assert_eq!(map_texels(want, want_model), map_texels(got, got_model), "material {} maps", want.name);
}

fn assert_same_geometry(a: &Model, b: &Model) {
    assert_eq!(a.meshes.len(), b.meshes.len());
    for (x, y) in a.meshes.iter().zip(&b.meshes) {
        assert_eq!(x.mesh, y.mesh, "{}: vertices and indices", x.name);
        assert_eq!(x.material, y.material, "{}: material slot", x.name);
    }
    assert_eq!(a.instances.len(), b.instances.len());
    for (x, y) in a.instances.iter().zip(&b.instances) {
        assert_eq!((x.mesh, x.model_from_mesh), (y.mesh, y.model_from_mesh), "node {}", x.node);
    }
}

fn render(scene: &Scene) -> ImageF32 {
    let mut r = support::renderer();
    support::render(&mut r, scene, 48, 48).0
}

fn max_difference(a: &ImageF32, b: &ImageF32) -> f32 {
    a.texels.iter().zip(&b.texels).flat_map(|(x, y)| (0..4).map(move |c| (x[c] - y[c]).abs())).fold(0.0, f32::max)
}

const OVERRIDES: &str = "[objects.materials.red]\nroughness = 0.15\nmetallic = 1.0\nalbedo = [0.9, 0.6, 0.2]\n\
    albedo_map = \"tiles_albedo.png\"\nuv_scale = [2.0, 3.0]\nuv_rotation = 0.4\nuv_offset = [0.25, 0.5]\n\
    [objects.materials.green]\nemissive = [0.0, 2.5, 0.5]\ndouble_sided = false\nalpha_mode = \"mask\"\n\
    alpha_cutoff = 0.3\nalpha = 0.8\n";

fn two_nodes_dir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(support::repo().join("assets/models/two_nodes.gltf"), dir.path().join("two_nodes.gltf")).unwrap();
    std::fs::copy(support::repo().join("assets/textures/tiles_albedo.png"), dir.path().join("tiles_albedo.png"))
        .unwrap();
    dir
}

#[test]
fn an_exported_glb_reimports_with_the_edited_materials_and_the_same_geometry_and_renders_the_same() {
    let dir = two_nodes_dir();
    let scene = scene_in(dir.path(), "two_nodes.gltf", OVERRIDES);
    let out = dir.path().join("out").join("edited.glb");
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    let written = export_model(&scene, 0, &out).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(written.files, vec![out.clone()], "a .glb is one file");
    assert_eq!(written.materials, vec![0, 1]);

    let original = model_of(&scene);
    let exported = load_model(&asset(&out)).unwrap_or_else(|e| panic!("{e}"));
    assert_same_geometry(&original, &exported);
    let want = drawn_materials(&scene);
    assert_eq!(exported.materials.len(), want.len());
    for (w, g) in want.iter().zip(&exported.materials) {
        assert_same_material(w, &original, g, &exported);
    }
    assert_eq!(exported.material_names, original.material_names);
    // The new image is named by its file alone: no local path travels with the model.
    let images = glb_json(&out)["images"].clone();
    assert!(images.as_array().unwrap().iter().any(|i| i["name"] == "tiles_albedo.png"), "{images}");
    assert!(!images.to_string().contains(&dir.path().display().to_string()), "{images}");

    // The exported model alone renders as the scene with its overrides does.
    let plain = scene_in(dir.path(), "out/edited.glb", "");
    let (a, b) = (render(&scene), render(&plain));
    // Only emission is rounded on the way (factor × strength in f32): a relative 1e-6 of it.
    let d = max_difference(&a, &b);
    assert!(d <= 1e-5, "max |Δ| = {d}");
}

#[test]
fn a_gltf_with_external_files_exports_as_gltf_beside_its_files_or_as_one_glb() {
    let dir = tempfile::tempdir().unwrap();
    let models = support::repo().join("assets/models");
    let scene = scene_in(
        dir.path(),
        &models.join("textured_cube.gltf").display().to_string().replace('\\', "/"),
        "[objects.materials.tiles]\nroughness = 0.3\nnormal_scale = 2.0\nocclusion_strength = 0.5\nmetallic_roughness_map = false\n",
    );
    let original = model_of(&scene);
    let want = drawn_materials(&scene);
    for name in ["copy/cube.gltf", "cube.glb"] {
        let out = dir.path().join(name);
        std::fs::create_dir_all(out.parent().unwrap()).unwrap();
        let written = export_model(&scene, 0, &out).unwrap_or_else(|e| panic!("{name}: {e}"));
        let exported = load_model(&asset(&out)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_same_geometry(&original, &exported);
        assert_same_material(&want[0], &original, &exported.materials[0], &exported);
        if name.ends_with(".gltf") {
            // Its buffer and images, byte for byte, beside it.
            for f in
                ["textured_cube.bin", "textured_cube_albedo.png", "textured_cube_normal.png", "textured_cube_orm.png"]
            {
                let copied = out.parent().unwrap().join(f);
                assert!(written.files.contains(&copied), "{f} in {:?}", written.files);
                assert_eq!(std::fs::read(&copied).unwrap(), std::fs::read(models.join(f)).unwrap(), "{f}");
            }
        } else {
            assert_eq!(written.files.len(), 1);
        }
    }
}

#[test]
fn extensions_and_extras_kiln_does_not_render_survive_the_round_trip() {
    let dir = two_nodes_dir();
    let path = dir.path().join("two_nodes.gltf");
    let mut doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let transmission = serde_json::json!({ "transmissionFactor": 0.75 });
    doc["materials"][0]["extensions"] = serde_json::json!({ "KHR_materials_transmission": transmission });
    doc["materials"][0]["extras"] = serde_json::json!({ "author": "kiln tests" });
    doc["nodes"][0]["extras"] = serde_json::json!({ "tag": 7 });
    doc["extensionsUsed"].as_array_mut().unwrap().push("KHR_materials_transmission".into());
    std::fs::write(&path, serde_json::to_string(&doc).unwrap()).unwrap();

    let scene = scene_in(dir.path(), "two_nodes.gltf", "[objects.materials.red]\nroughness = 0.2\n");
    for name in ["edited.gltf", "edited.glb"] {
        let out = dir.path().join(name);
        export_model(&scene, 0, &out).unwrap_or_else(|e| panic!("{e}"));
        let written = if name.ends_with(".glb") {
            glb_json(&out)
        } else {
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap()
        };
        extensions_and_extras_survive(&doc, &written, &transmission);
        load_model(&asset(&out)).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

/// `written`, exported from `doc` with red's roughness at 0.2, keeps what Kiln does not render.
fn extensions_and_extras_survive(
    doc: &serde_json::Value,
    written: &serde_json::Value,
    transmission: &serde_json::Value,
) {
    let m = &written["materials"][0];
    assert_eq!(&m["extensions"]["KHR_materials_transmission"], transmission, "{m}");
    assert_eq!(m["extras"]["author"], "kiln tests");
    assert_eq!(written["nodes"][0]["extras"]["tag"], 7);
    assert!(written["extensionsUsed"].as_array().unwrap().contains(&"KHR_materials_transmission".into()));
    assert!((m["pbrMetallicRoughness"]["roughnessFactor"].as_f64().unwrap() - 0.2).abs() < 1e-6);
    // The untouched material and every accessor are as they were (the material as gltf-json
    // writes it: with glTF's defaults spelled out).
    let normalised: gltf::json::Material = serde_json::from_value(doc["materials"][1].clone()).unwrap();
    let normalised: serde_json::Value = serde_json::from_str(&serde_json::to_string(&normalised).unwrap()).unwrap();
    assert_eq!(written["materials"][1], normalised);
    // A .glb moves the data into its one chunk: the buffer views' offsets change, the accessors
    // do not.
    assert_eq!(written["accessors"], doc["accessors"]);
    assert_eq!(written["nodes"][1], doc["nodes"][1]);
}

fn export_error(scene: &Scene, object: usize, out: &Path) -> String {
    match export_model(scene, object, out) {
        Ok(w) => panic!("exported {w:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn what_has_no_gltf_form_is_refused_and_the_old_file_stays() {
    let dir = two_nodes_dir();
    let out = dir.path().join("edited.glb");
    std::fs::write(&out, b"the previous export").unwrap();

    // One material file for every part.
    let gold = support::repo().join("materials/gold.toml").display().to_string().replace('\\', "/");
    let whole = scene_in(dir.path(), "two_nodes.gltf", &format!("material = \"{gold}\"\n"));
    let e = export_error(&whole, 0, &out);
    assert!(e.contains("one material file") && e.contains("per-material overrides"), "{e}");

    // A texture glTF cannot hold.
    std::fs::copy(support::repo().join("tests/fuzz/corpus/image/rgba32f.exr"), dir.path().join("map.exr")).unwrap();
    let exr = scene_in(dir.path(), "two_nodes.gltf", "[objects.materials.red]\nalbedo_map = \"map.exr\"\n");
    let e = export_error(&exr, 0, &out);
    assert!(e.contains("albedo_map") && e.contains("map.exr") && e.contains("PNG or JPEG"), "{e}");

    let e = export_error(&exr, 0, &dir.path().join("edited.obj"));
    assert!(e.contains("edited.obj") && e.contains(".glb or .gltf"), "{e}");
    assert_eq!(std::fs::read(&out).unwrap(), b"the previous export", "a refused export leaves the old file");

    // A value past f32's range, which gltf-json reads as infinity and would write as null.
    let path = dir.path().join("two_nodes.gltf");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    doc["materials"][1]["pbrMetallicRoughness"]["metallicFactor"] = serde_json::json!(3.5e38);
    std::fs::write(&path, serde_json::to_string(&doc).unwrap()).unwrap();
    let huge = scene_in(dir.path(), "two_nodes.gltf", "");
    for out in [&out, &dir.path().join("edited.gltf")] {
        let e = export_error(&huge, 0, out);
        assert!(
            e.contains("materials[1].pbrMetallicRoughness.metallicFactor is 3.5e+38") && e.contains("32-bit"),
            "{e}"
        );
    }
    assert!(!dir.path().join("edited.gltf").exists());
    std::fs::write(&path, text).unwrap();
    assert_eq!(std::fs::read(&out).unwrap(), b"the previous export", "a refused export leaves the old file");

    let sphere = support::scene("[[objects]]\nmesh = \"sphere\"\n");
    assert!(matches!(export_model(&sphere, 0, &out), Err(ModelExportError::NotAModel { .. })));
}

#[test]
fn kiln_export_model_names_the_object_by_index_or_name() {
    let dir = two_nodes_dir();
    scene_in(dir.path(), "two_nodes.gltf", OVERRIDES);
    let ok = support::kiln(&["export-model", "scene.toml", "model", "--out", "by_name.glb"], dir.path());
    assert!(ok.status.success(), "{}", support::output_text(&ok));
    assert!(support::output_text(&ok).contains("2 materials changed"), "{}", support::output_text(&ok));
    let set = [
        "export-model",
        "scene.toml",
        "0",
        "--out",
        "by_index.glb",
        "--set",
        "objects[0].materials.\"red\".roughness=0.9",
    ];
    let ok = support::kiln(&set, dir.path());
    assert!(ok.status.success(), "{}", support::output_text(&ok));
    let m = load_model(&asset(&dir.path().join("by_index.glb"))).unwrap();
    assert!((m.materials[0].roughness - 0.9).abs() < 1e-6, "--set reaches the export");
    let bad = support::kiln(&["export-model", "scene.toml", "helmet", "--out", "x.glb"], dir.path());
    assert!(!bad.status.success());
    let text = support::output_text(&bad);
    assert!(text.contains("no object `helmet`") && text.contains("0 `model`"), "{text}");
}

#[test]
fn every_sample_model_exports_as_glb_and_gltf_with_the_same_geometry_and_materials() {
    let samples = support::repo().join("tests/data/gltf");
    let dir = tempfile::tempdir().unwrap();
    for file in [
        "cube/cube.gltf",
        "cubes/Cubes.glb",
        "torus/torus.gltf",
        "GltfPrimitives/gltf_primitives.glb",
        "extras/gltf_extras.glb",
        "ship/craft_speederD.gltf",
        "terrain/Mountains.gltf",
    ] {
        let source = samples.join(file);
        assert!(source.is_file(), "{}: the glTF samples are in tests/data/gltf", source.display());
        let scene = scene_in(dir.path(), &source.display().to_string().replace('\\', "/"), "");
        let original = model_of(&scene);
        for ext in ["glb", "gltf"] {
            let out = dir.path().join(format!("{}.{ext}", file.replace('/', "_")));
            export_model(&scene, 0, &out).unwrap_or_else(|e| panic!("{file} as .{ext}: {e}"));
            let exported = load_model(&asset(&out)).unwrap_or_else(|e| panic!("{file} as .{ext}: {e}"));
            assert_same_geometry(&original, &exported);
            assert_eq!(original.materials.len(), exported.materials.len(), "{file} as .{ext}");
            for (w, g) in original.materials.iter().zip(&exported.materials) {
                assert_same_material(w, &original, g, &exported);
            }
        }
    }
}

fn glb_json(path: &Path) -> serde_json::Value {
    let bytes = std::fs::read(path).unwrap();
    let glb = gltf::binary::Glb::from_slice(&bytes).unwrap();
    serde_json::from_slice(&glb.json).unwrap()
}

#[test]
fn a_partial_transform_keeps_the_models_other_parts_and_is_written_as_valid_gltf() {
    let dir = tempfile::tempdir().unwrap();
    let model = support::repo().join("assets/models/embedded_textures.glb").display().to_string().replace('\\', "/");
    // The model's textures have offset [0.5, 0] and scale [2, 2]; only the rotation changes, and
    // emission rises past what a factor holds.
    let scene = scene_in(
        dir.path(),
        &model,
        "[objects.materials.embedded]\nuv_rotation = 0.3\nemissive = [6.0, 3.0, 1.5]\nalpha_cutoff = 0.2\n",
    );
    let out = dir.path().join("rotated.glb");
    export_model(&scene, 0, &out).unwrap_or_else(|e| panic!("{e}"));
    let exported = load_model(&asset(&out)).unwrap();
    let m = &exported.materials[0];
    assert_eq!((m.uv_offset, m.uv_rotation, m.uv_scale), ([0.5, 0.0], 0.3, [2.0, 2.0]));
    let doc = glb_json(&out);
    let mat = &doc["materials"][0];
    for slot in [&mat["pbrMetallicRoughness"]["baseColorTexture"], &mat["emissiveTexture"]] {
        let t = &slot["extensions"]["KHR_texture_transform"];
        assert_eq!(t, &serde_json::json!({ "offset": [0.5, 0.0], "rotation": 0.3, "scale": [2.0, 2.0] }), "{slot}");
    }
    // glTF's factor stays within [0, 1]; the rest is the strength extension.
    assert_eq!(mat["emissiveFactor"], serde_json::json!([1.0, 0.5, 0.25]));
    assert_eq!(mat["extensions"]["KHR_materials_emissive_strength"]["emissiveStrength"], 6.0);
    assert!(doc["extensionsUsed"].as_array().unwrap().contains(&"KHR_materials_emissive_strength".into()));
    // A cutoff is MASK's only: the material is OPAQUE.
    assert!(mat.get("alphaCutoff").is_none(), "{mat}");
}

#[test]
fn a_gltf_export_makes_the_models_subfolders_and_never_writes_over_another_file() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("src");
    std::fs::create_dir_all(src.join("tex")).unwrap();
    let models = support::repo().join("assets/models");
    std::fs::copy(models.join("textured_cube.bin"), src.join("textured_cube.bin")).unwrap();
    for f in ["albedo", "normal", "orm"] {
        std::fs::copy(models.join(format!("textured_cube_{f}.png")), src.join(format!("tex/{f}.png"))).unwrap();
    }
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(models.join("textured_cube.gltf")).unwrap()).unwrap();
    for (i, f) in ["albedo", "normal", "orm"].iter().enumerate() {
        doc["images"][i]["uri"] = format!("tex/{f}.png").into();
    }
    std::fs::write(src.join("cube.gltf"), serde_json::to_string(&doc).unwrap()).unwrap();
    let scene = scene_in(dir.path(), "src/cube.gltf", "[objects.materials.tiles]\nroughness = 0.4\n");
    // The output folder already holds somebody's own tex/normal.png.
    std::fs::create_dir_all(dir.path().join("out/tex")).unwrap();
    std::fs::write(dir.path().join("out/tex/normal.png"), b"another model's normal map").unwrap();
    let out = dir.path().join("out/cube.gltf");
    export_model(&scene, 0, &out).unwrap_or_else(|e| panic!("{e}"));
    assert!(dir.path().join("out/tex/orm.png").is_file());
    assert_eq!(std::fs::read(dir.path().join("out/tex/normal.png")).unwrap(), b"another model's normal map");
    assert_eq!(
        std::fs::read(dir.path().join("out/tex/normal_2.png")).unwrap(),
        std::fs::read(src.join("tex/normal.png")).unwrap()
    );
    let written: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let uris: Vec<&str> = written["images"].as_array().unwrap().iter().map(|i| i["uri"].as_str().unwrap()).collect();
    assert_eq!(uris, ["tex/albedo.png", "tex/normal_2.png", "tex/orm.png"]);
    let exported = load_model(&asset(&out)).unwrap_or_else(|e| panic!("{e}"));
    assert_same_geometry(&model_of(&scene), &exported);
    let want = drawn_materials(&scene);
    assert_same_material(&want[0], &model_of(&scene), &exported.materials[0], &exported);
    // Exported again, the files it wrote are its own: nothing new is numbered.
    export_model(&scene, 0, &out).unwrap_or_else(|e| panic!("{e}"));
    assert!(!dir.path().join("out/tex/normal_3.png").exists() && !dir.path().join("out/tex/orm_2.png").exists());

    // A .glb written as .gltf beside a file that has the name its buffer would take.
    let glb_scene = scene_in(dir.path(), "out/cube.gltf", "");
    let beside = dir.path().join("out");
    export_model(&glb_scene, 0, &beside.join("one.glb")).unwrap();
    std::fs::write(beside.join("two.bin"), b"somebody else's file").unwrap();
    let from_glb = scene_in(dir.path(), "out/one.glb", "[objects.materials.tiles]\nroughness = 0.6\n");
    export_model(&from_glb, 0, &beside.join("two.gltf")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(std::fs::read(beside.join("two.bin")).unwrap(), b"somebody else's file");
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(beside.join("two.gltf")).unwrap()).unwrap();
    assert_eq!(written["buffers"][0]["uri"], "two_2.bin");
    let again = load_model(&asset(&beside.join("two.gltf"))).unwrap_or_else(|e| panic!("{e}"));
    assert_same_geometry(&exported, &again);
}

/// Every JSON null under `v`, by path: glTF has no nulls.
fn nulls(v: &serde_json::Value, at: &str, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Null => out.push(at.to_string()),
        serde_json::Value::Array(a) => a.iter().enumerate().for_each(|(i, x)| nulls(x, &format!("{at}[{i}]"), out)),
        serde_json::Value::Object(o) => o.iter().for_each(|(k, x)| nulls(x, &format!("{at}.{k}"), out)),
        _ => {}
    }
}

#[test]
fn texture_transforms_an_override_leaves_alone_are_written_as_glb_spells_them() {
    let dir = tempfile::tempdir().unwrap();
    let model = support::repo().join("assets/models/embedded_textures.glb").display().to_string().replace('\\', "/");
    // The model's textures have offset [0.5, 0] and scale [2, 2]: with no override, and with one
    // that changes no texture, they stay as they are, and without a null texCoord.
    for overrides in ["", "[objects.materials.embedded]\nroughness = 0.35\n"] {
        let scene = scene_in(dir.path(), &model, overrides);
        let out = dir.path().join("same.glb");
        export_model(&scene, 0, &out).unwrap_or_else(|e| panic!("{e}"));
        let doc = glb_json(&out);
        let mut found = Vec::new();
        nulls(&doc, "", &mut found);
        assert!(found.is_empty(), "{overrides:?}: nulls at {found:?}");
        // The base colour texture has the transform, the emissive one none, as in the model.
        let mat = &doc["materials"][0];
        let base = &mat["pbrMetallicRoughness"]["baseColorTexture"];
        let t = &base["extensions"]["KHR_texture_transform"];
        assert_eq!(t, &serde_json::json!({ "offset": [0.5, 0.0], "rotation": 0.0, "scale": [2.0, 2.0] }), "{base}");
        assert_eq!(mat["emissiveTexture"], serde_json::json!({ "index": 1, "texCoord": 0 }));
        let m = &load_model(&asset(&out)).unwrap().materials[0];
        assert_eq!((m.uv_offset, m.uv_scale), ([0.5, 0.0], [2.0, 2.0]));
    }
}

#[test]
fn a_texture_transform_set_back_to_identity_replaces_the_models_own() {
    let dir = tempfile::tempdir().unwrap();
    let model = support::repo().join("assets/models/embedded_textures.glb").display().to_string().replace('\\', "/");
    let front = "position = [0.0, 0.0, 4.0]\ntarget = [0.0, 0.0, 0.0]";
    let identity = "[objects.materials.embedded]\nuv_offset = [0.0, 0.0]\nuv_scale = [1.0, 1.0]\n";
    let scene = scene_seen_from(dir.path(), front, &model, identity);
    assert_eq!(drawn_materials(&scene)[0].uv_offset, [0.0, 0.0], "the override draws with no transform");
    let out = dir.path().join("identity.glb");
    export_model(&scene, 0, &out).unwrap_or_else(|e| panic!("{e}"));
    let exported = load_model(&asset(&out)).unwrap();
    let m = &exported.materials[0];
    assert_eq!((m.uv_offset, m.uv_rotation, m.uv_scale), ([0.0, 0.0], 0.0, [1.0, 1.0]));
    let (a, b) = (render(&scene), render(&scene_seen_from(dir.path(), front, "identity.glb", "")));
    let d = max_difference(&a, &b);
    assert!(d <= 1e-5, "max |Δ| = {d}");
    // The model is in view, and its own transform shows: the comparison can fail.
    let own = render(&scene_seen_from(dir.path(), front, &model, ""));
    assert!(max_difference(&a, &own) > 0.01, "the transform changes the frame");
}

#[test]
fn export_onto_the_models_own_file_is_refused_without_force() {
    let dir = tempfile::tempdir().unwrap();
    for f in ["cube.gltf", "cube.bin"] {
        std::fs::copy(support::repo().join("tests/data/gltf/cube").join(f), dir.path().join(f)).unwrap();
    }
    let scene = "[[objects]]\nname = \"box\"\nmesh = \"cube.gltf\"\n[objects.materials.\"#0\"]\nroughness = 0.2\n";
    std::fs::write(dir.path().join("scene.toml"), scene).unwrap();
    let original = std::fs::read(dir.path().join("cube.gltf")).unwrap();
    // Spelled another way, it is still the same file.
    let o = support::kiln(&["export-model", "scene.toml", "box", "--out", "./sub/../cube.gltf"], dir.path());
    let text = support::output_text(&o);
    assert!(!o.status.success(), "{text}");
    assert!(text.contains("the model the object is read from") && text.contains("--force"), "{text}");
    assert_eq!(std::fs::read(dir.path().join("cube.gltf")).unwrap(), original, "the original is untouched");

    let o = support::kiln(&["export-model", "scene.toml", "box", "--out", "cube.gltf", "--force"], dir.path());
    assert!(o.status.success(), "{}", support::output_text(&o));
    let m = kiln::gltf_import::load_model(&kiln::assets::AssetPath::File(dir.path().join("cube.gltf")))
        .unwrap_or_else(|e| panic!("{e}"));
    assert!((m.materials[0].roughness - 0.2).abs() < 1e-6, "--force wrote the export over it");
}
