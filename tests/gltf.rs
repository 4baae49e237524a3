//! glTF meshes placed by a scene: real files made by other tools, and clear errors on bad ones.

mod support;

use std::path::PathBuf;

fn sample(rel: &str) -> PathBuf {
    let p = support::repo().join("tests/data/gltf").join(rel);
    assert!(p.is_file(), "{} is missing: the glTF samples live in tests/data/gltf", p.display());
    p
}

fn coverage(path: &std::path::Path, camera_z: f32) -> f32 {
    let text = format!(
        "[camera]\nposition = [0.0, 1.0, {camera_z}]\n[[lights]]\nposition = [2.0, 3.0, 4.0]\n\
         [[objects]]\nmesh = {:?}\nmaterial = \"materials/white_clay.toml\"\n",
        path.display().to_string()
    );
    let mut r = support::renderer();
    let (hdr, _, report) = support::render(&mut r, &support::scene(&text), 64, 64);
    assert_eq!(report.targets.iter().filter_map(|t| t.nonfinite_texels).sum::<u64>(), 0);
    assert_eq!(hdr.nonfinite_texels(), 0);
    hdr.texels.iter().filter(|t| t[3] > 0.0).count() as f32 / (64.0 * 64.0)
}

#[test]
fn gltf_with_external_buffer_renders() {
    let c = coverage(&sample("cube/cube.gltf"), 6.0);
    assert!(c > 0.05 && c < 0.9, "coverage {c}");
}

#[test]
fn glb_with_several_nodes_renders() {
    let c = coverage(&sample("cubes/Cubes.glb"), 12.0);
    assert!(c > 0.01, "coverage {c}");
}

#[test]
fn gltf_with_embedded_data_uri_renders() {
    let c = coverage(&sample("torus/torus.gltf"), 6.0);
    assert!(c > 0.02, "coverage {c}");
}

#[test]
fn malformed_gltf_is_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("broken.gltf");
    std::fs::write(&bad, "{ \"asset\": { \"version\": \"2.0\" }, \"meshes\": [ { \"primitives\": [ { \"attributes\": { \"POSITION\": 7 } } ] } ] }").unwrap();
    let text = format!("[[objects]]\nmesh = {:?}\n", bad.display().to_string());
    let mut r = support::renderer();
    let err = match r.render(&support::scene(&text), 16, 16) {
        Ok(_) => panic!("a broken glTF rendered"),
        Err(e) => e.to_string(),
    };
    assert!(err.contains("broken.gltf"), "{err}");
    // The renderer is still usable afterwards.
    support::render(&mut r, &support::scene("[[objects]]\n"), 16, 16);
}

#[test]
fn missing_gltf_is_an_error_naming_the_file() {
    let text = "[[objects]]\nmesh = \"models/nowhere.glb\"\n";
    let mut r = support::renderer();
    let err = r.render(&support::scene(text), 16, 16).err().expect("rendered a missing file").to_string();
    assert!(err.contains("nowhere.glb"), "{err}");
}

// ---------------------------------------------------------------------------------------------
// The models written by examples/make_gltf.rs into assets/models/: known contents, known answers.

use glam::{Mat4, Vec3, Vec4Swizzles};
use kiln::assets::AssetPath;
use kiln::gltf_import::{Model, load_model};
use kiln::material::{AlphaMode, Channel, MapSlot, Wrap};
use kiln::scene::{LightKind, RangeWindow};

/// Golden images of glTF models: the tolerance of tests/frame.rs (see there for why 0.02).
const GOLDEN_FLIP_TOLERANCE: f32 = 0.02;

fn model_path(name: &str) -> PathBuf {
    support::repo().join("assets/models").join(name)
}

fn model(name: &str) -> Model {
    load_model(&AssetPath::File(model_path(name))).unwrap_or_else(|e| panic!("{e}"))
}

fn load_error(path: &std::path::Path) -> String {
    match load_model(&AssetPath::File(path.to_path_buf())) {
        Ok(_) => panic!("{} loaded", path.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn textured_cube_has_its_vertices_packed_orm_maps_and_mikktspace_tangents() {
    let m = model("textured_cube.gltf");
    assert_eq!((m.meshes.len(), m.instances.len(), m.materials.len()), (1, 1, 1));
    assert_eq!(m.meshes[0].mesh.vertices.len(), 24);
    assert_eq!(m.meshes[0].mesh.indices.len(), 36);
    assert_eq!(m.meshes[0].material, Some(0));
    let mat = &m.materials[0];
    assert_eq!(mat.name, "tiles");
    let slots: Vec<MapSlot> = mat.maps.iter().map(|(s, _)| *s).collect();
    assert_eq!(slots, [MapSlot::Albedo, MapSlot::Roughness, MapSlot::Metallic, MapSlot::Normal, MapSlot::Occlusion]);
    // One ORM image feeds three slots, each from its own channel.
    assert_eq!(mat.map(MapSlot::Roughness), mat.map(MapSlot::Metallic));
    assert_eq!(mat.map(MapSlot::Roughness), mat.map(MapSlot::Occlusion));
    assert_eq!(
        (mat.roughness_channel, mat.metallic_channel, mat.occlusion_channel),
        (Channel::G, Channel::B, Channel::R)
    );
    assert_eq!(mat.occlusion_strength, 0.8);
    assert!(m.images.iter().all(|i| i.as_ref().is_some_and(|i| (i.width(), i.height()) == (32, 32))));
    // The file has no TANGENT: MikkTSpace gives each face's +u direction, right-handed (w = +1)
    // because every face's UVs are laid out like the image (v down, "up" = n × t).
    for v in &m.meshes[0].mesh.vertices {
        let (n, t) = (Vec3::from(v.normal), Vec3::from_slice(&v.tangent[..3]));
        assert!((t.length() - 1.0).abs() < 1e-4 && n.dot(t).abs() < 1e-4, "{v:?}");
        assert_eq!(v.tangent[3], 1.0, "{v:?}");
    }
    let front: Vec<_> = m.meshes[0].mesh.vertices.iter().filter(|v| v.normal == [0.0, 0.0, 1.0]).collect();
    assert_eq!(front.len(), 4);
    for v in front {
        assert!((Vec3::from_slice(&v.tangent[..3]) - Vec3::X).length() < 1e-4, "{v:?}");
    }
}

#[test]
fn two_node_hierarchy_composes_transforms_and_keeps_material_slots() {
    let m = model("two_nodes.gltf");
    assert_eq!(m.meshes.len(), 3, "two meshes, three primitives");
    let nodes: Vec<(&str, usize)> = m.instances.iter().map(|i| (i.node.as_str(), i.mesh)).collect();
    assert_eq!(
        nodes.iter().map(|n| n.0).collect::<Vec<_>>(),
        ["node `parent`", "node `child`", "node `child`"],
        "file order"
    );
    let by_name = |name: &str| m.meshes.iter().position(|x| x.name == name).unwrap_or_else(|| panic!("no {name}"));
    let triangle = by_name("mesh `triangle` primitive 0");
    let quad = by_name("mesh `quad_and_triangle` primitive 0");
    let tri32 = by_name("mesh `quad_and_triangle` primitive 1");
    assert_eq!(m.meshes[triangle].material, Some(0));
    assert_eq!(m.meshes[quad].material, Some(1));
    assert_eq!(m.meshes[tri32].material, Some(0));
    assert_eq!((m.materials[0].name.as_str(), m.materials[1].name.as_str()), ("red", "green"));
    assert_eq!(m.materials[0].albedo, [1.0, 0.0, 0.0]);
    assert!(m.materials[0].double_sided && !m.materials[1].double_sided);
    // Non-indexed without normals: three flat-shaded vertices facing +Z, colours kept.
    let t = &m.meshes[triangle].mesh;
    assert_eq!((t.vertices.len(), t.indices.as_slice()), (3, &[0u32, 1, 2][..]));
    assert!(t.vertices.iter().all(|v| v.normal == [0.0, 0.0, 1.0]));
    assert_eq!(t.vertices[1].color, [0.0, 1.0, 0.0, 1.0]);
    // u8 indices: the shared quad; u32 indices without normals: de-indexed into 3 flat vertices.
    assert_eq!((m.meshes[quad].mesh.vertices.len(), m.meshes[quad].mesh.indices.len()), (4, 6));
    assert_eq!(m.meshes[tri32].mesh.vertices.len(), 3);

    let parent = m.instances.iter().find(|i| i.node == "node `parent`").unwrap().model_from_mesh;
    let child: Vec<Mat4> = m.instances.iter().filter(|i| i.node == "node `child`").map(|i| i.model_from_mesh).collect();
    assert_eq!(child.len(), 2, "both primitives of the child's mesh");
    // Parent: 90° about +Y then 1 m along +X, so its +X axis points along −Z.
    assert!((parent.transform_point3(Vec3::ZERO) - Vec3::X).length() < 1e-6);
    assert!((parent.transform_vector3(Vec3::X) - Vec3::NEG_Z).length() < 1e-6);
    // Child: the parent's frame times (2 m up, scale 0.5).
    let expected = parent
        * Mat4::from_scale_rotation_translation(Vec3::splat(0.5), glam::Quat::IDENTITY, Vec3::new(0.0, 2.0, 0.0));
    for c in child {
        assert!(c.abs_diff_eq(expected, 1e-6), "{c} vs {expected}");
        assert!((c.transform_point3(Vec3::X) - Vec3::new(1.0, 2.0, -0.5)).length() < 1e-6);
    }
    // The camera and the point light; the directional light has no node and is not a point light.
    assert_eq!(m.cameras.len(), 1);
    assert!((m.cameras[0].yfov_deg - 0.6f32.to_degrees()).abs() < 1e-4);
    assert!((m.cameras[0].model_from_camera.col(3).xyz() - Vec3::new(0.0, 1.0, 5.0)).length() < 1e-6);
    assert_eq!(m.lights.len(), 1);
    assert_eq!(
        (m.lights[0].position, m.lights[0].intensity, m.lights[0].range),
        (Vec3::new(0.0, 3.0, 1.0), 20.0, 10.0)
    );
}

#[test]
fn glb_with_embedded_images_has_its_sampler_transform_and_emissive_strength() {
    let m = model("embedded_textures.glb");
    let mat = &m.materials[0];
    assert_eq!(mat.maps.iter().map(|(s, _)| *s).collect::<Vec<_>>(), [MapSlot::Albedo, MapSlot::Emissive]);
    assert_eq!(m.images.iter().flatten().map(|i| (i.width(), i.height())).collect::<Vec<_>>(), [(8, 8), (8, 8)]);
    assert_eq!(mat.emissive, [4.0, 2.0, 1.0], "emissiveFactor × emissiveStrength");
    assert_eq!((mat.uv_offset, mat.uv_scale, mat.uv_rotation), ([0.5, 0.0], [2.0, 2.0], 0.0));
    assert_eq!((mat.sampler.wrap_u, mat.sampler.wrap_v), (Wrap::ClampToEdge, Wrap::MirroredRepeat));
    assert!(mat.sampler.mag_nearest && mat.sampler.min_nearest);
    // No normal map: no MikkTSpace, any perpendicular vector will do.
    assert!(
        m.meshes[0]
            .mesh
            .vertices
            .iter()
            .all(|v| Vec3::from(v.normal).dot(Vec3::from_slice(&v.tangent[..3])).abs() < 1e-6)
    );
}

#[test]
fn mask_and_blend_materials_keep_their_alpha_modes() {
    let m = model("mask_quad.gltf");
    assert_eq!(
        (m.materials[0].alpha_mode, m.materials[0].alpha_cutoff, m.materials[0].double_sided),
        (AlphaMode::Mask, 0.5, true)
    );
    let b = model("blend_quads.gltf");
    assert!(b.materials.iter().all(|x| x.alpha_mode == AlphaMode::Blend && x.alpha == 0.5));
}

fn model_scene(mesh: &str, extra: &str) -> kiln::scene::Scene {
    support::scene(&format!(
        "[camera]\nposition = [0.0, 0.0, 4.0]\nfov_y_deg = 40.0\n[environment]\nambient = [0.05, 0.05, 0.05]\n\
         [[lights]]\nposition = [2.0, 2.5, 3.0]\nintensity = 30.0\n\
         [[objects]]\nmesh = \"assets/models/{mesh}\"\n{extra}"
    ))
}

#[test]
fn textured_cube_matches_golden() {
    let mut r = support::renderer();
    let scene = model_scene("textured_cube.gltf", "rotation_deg = [25.0, -35.0, 0.0]\nscale = 0.8\n");
    let (hdr, ldr, _) = support::render(&mut r, &scene, 96, 96);
    assert_eq!(hdr.nonfinite_texels(), 0);
    support::check_golden("gltf__textured_cube", &support::to_rgba8(&ldr), GOLDEN_FLIP_TOLERANCE);
}

#[test]
fn glb_with_embedded_textures_matches_golden() {
    let mut r = support::renderer();
    let (_, ldr, _) = support::render(&mut r, &model_scene("embedded_textures.glb", ""), 96, 96);
    support::check_golden("gltf__embedded_textures", &support::to_rgba8(&ldr), GOLDEN_FLIP_TOLERANCE);
}

#[test]
fn object_material_replaces_every_material_of_the_model() {
    let mut r = support::renderer();
    // Seen from +X, where the parent's rotation turns the model's faces.
    let view = "[camera]\nposition = [6.0, 1.2, -0.3]\ntarget = [1.0, 1.2, -0.3]\nfov_y_deg = 40.0\n\
                [[lights]]\nposition = [4.0, 2.0, 1.0]\nintensity = 30.0\n\
                [[objects]]\nmesh = \"assets/models/two_nodes.gltf\"\n";
    let own = support::scene(view);
    let replaced = support::scene(&format!("{view}material = {{ albedo = [0.0, 0.0, 1.0], roughness = 0.6 }}\n"));
    let (a, _, _) = support::render(&mut r, &own, 64, 64);
    let (b, _, _) = support::render(&mut r, &replaced, 64, 64);
    let sum = |img: &kiln::image_f32::ImageF32| {
        img.texels.iter().filter(|t| t[3] > 0.0).fold([0.0f32; 3], |s, t| [s[0] + t[0], s[1] + t[1], s[2] + t[2]])
    };
    let (sa, sb) = (sum(&a), sum(&b));
    // Specular reflection is white for every material, so compare dominant channels.
    assert!(sa[0] > 2.0 * sa[2] && sa[1] > 2.0 * sa[2], "the model's red and green materials: {sa:?}");
    assert!(sb[2] > 2.0 * sb[0] && sb[2] > 2.0 * sb[1], "the blue override everywhere: {sb:?}");
}

#[test]
fn mask_quad_cuts_out_its_transparent_cells() {
    let mut r = support::renderer();
    // Straight on, the 2×2 m quad fills the middle of the frame.
    let scene = support::scene(
        "[camera]\nposition = [0.0, 0.0, 3.0]\nfov_y_deg = 45.0\n[[lights]]\nposition = [0.0, 0.0, 3.0]\n\
         [[objects]]\nmesh = \"assets/models/mask_quad.gltf\"\n",
    );
    let (hdr, _, _) = support::render(&mut r, &scene, 128, 128);
    // The quad spans 2/(2·3·tan 22.5°) = 82% of the frame: sample the centres of its 4×4 cells.
    let half = 0.5 * 128.0 * 2.0 / (2.0 * 3.0 * 22.5f32.to_radians().tan());
    for cy in 0..4 {
        for cx in 0..4 {
            let x = (64.0 - half + (cx as f32 + 0.5) * half / 2.0) as u32;
            let y = (64.0 - half + (cy as f32 + 0.5) * half / 2.0) as u32;
            let covered = hdr.get(x, y)[3] > 0.0;
            assert_eq!(covered, (cx + cy) % 2 == 0, "cell ({cx}, {cy}) at pixel ({x}, {y})");
        }
    }
    // A masked fragment is either kept whole or discarded: coverage stays binary.
    assert!(hdr.texels.iter().all(|t| t[3] == 0.0 || t[3] == 1.0));
}

#[test]
fn blended_quads_are_composited_back_to_front() {
    // No lights and no ambient: each quad's radiance is its emission, (1, 0, 0) in front and
    // (0, 0, 1) behind, both at alpha 0.5. Back to front over black: red·0.5 + 0.5·(blue·0.5).
    let mut r = support::renderer();
    let scene = support::scene(
        "[camera]\nposition = [0.0, 0.0, 4.0]\n[[objects]]\nmesh = \"assets/models/blend_quads.gltf\"\n",
    );
    let (hdr, _, _) = support::render(&mut r, &scene, 32, 32);
    let c = hdr.get(16, 16);
    let want = [0.5, 0.0, 0.25, 0.75];
    for i in 0..4 {
        assert!(
            (c[i] - want[i]).abs() < 2e-3,
            "centre {c:?}, expected {want:?} (front-to-back would give [0.25, 0, 0.5])"
        );
    }
}

#[test]
fn blended_quads_composite_into_an_rgba32float_target_or_fail_clearly() {
    let text = "[camera]\nposition = [0.0, 0.0, 4.0]\n[render]\nhdr_format = \"rgba32_float\"\n\
                [[objects]]\nmesh = \"assets/models/blend_quads.gltf\"\n";
    let scene = support::scene(text);
    let mut r = support::renderer();
    if r.context().can_blend(wgpu::TextureFormat::Rgba32Float) {
        let (hdr, _, _) = support::render(&mut r, &scene, 32, 32);
        let c = hdr.get(16, 16);
        // f32 storage: the exact composite, up to f32 blending.
        let want = [0.5, 0.0, 0.25, 0.75];
        for i in 0..4 {
            assert!((c[i] - want[i]).abs() < 1e-5, "centre {c:?}, expected {want:?}");
        }
    } else {
        let e = r.render(&scene, 32, 32).err().expect("blending into Rgba32Float without support must fail");
        assert!(e.to_string().contains("cannot blend"), "{e}");
    }
}

#[test]
fn normal_mapped_plane_is_brighter_on_the_side_its_normals_lean_to() {
    // normal_tilt.gltf leans every normal toward +u (image right, world +X) and image-up (world
    // +Y); its tangents come from MikkTSpace. Lit from the side the normals lean to, the plane is
    // brighter than lit from the mirrored side; with the normal map replaced, both are equal.
    let mut r = support::renderer();
    let mut mean = |light: [f32; 3], extra: &str| {
        let text = format!(
            "[camera]\nposition = [0.0, 0.0, 4.0]\n[[lights]]\nposition = {light:?}\nintensity = 20.0\n\
             [[objects]]\nmesh = \"assets/models/normal_tilt.gltf\"\n{extra}"
        );
        let (hdr, _, _) = support::render(&mut r, &support::scene(&text), 48, 48);
        let lit: Vec<f32> = hdr.texels.iter().filter(|t| t[3] > 0.0).map(|t| t[0]).collect();
        lit.iter().sum::<f32>() / lit.len() as f32
    };
    let (right, left) = (mean([2.5, 0.0, 1.5], ""), mean([-2.5, 0.0, 1.5], ""));
    let (top, bottom) = (mean([0.0, 2.5, 1.5], ""), mean([0.0, -2.5, 1.5], ""));
    assert!(right > 1.3 * left, "lit from +X {right}, from -X {left}");
    assert!(top > 1.3 * bottom, "lit from +Y {top}, from -Y {bottom}: the bitangent's handedness");
    let flat = "material = { albedo = [0.8, 0.8, 0.8], roughness = 1.0 }\n";
    let (fr, fl) = (mean([2.5, 0.0, 1.5], flat), mean([-2.5, 0.0, 1.5], flat));
    assert!((fr - fl).abs() < 0.01 * fr, "without the map the sides match: {fr} vs {fl}");
}

// ---------------------------------------------------------------------------------------------
// Malformed files: each gives an error naming the file and what is wrong, and never panics.

/// A copy of a generated model in a temporary folder, with its JSON edited by `edit`.
fn edited_copy(name: &str, edit: impl FnOnce(&mut serde_json::Value)) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    for entry in std::fs::read_dir(support::repo().join("assets/models")).unwrap() {
        let p = entry.unwrap().path();
        std::fs::copy(&p, dir.path().join(p.file_name().unwrap())).unwrap();
    }
    let path = dir.path().join(name);
    let mut json: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    edit(&mut json);
    std::fs::write(&path, serde_json::to_vec(&json).unwrap()).unwrap();
    (dir, path)
}

#[test]
fn truncated_glb_is_an_error_saying_so() {
    let bytes = std::fs::read(model_path("embedded_textures.glb")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for cut in [bytes.len() - 100, 40, 10] {
        let path = dir.path().join("cut.glb");
        std::fs::write(&path, &bytes[..cut]).unwrap();
        let e = load_error(&path);
        assert!(e.contains("cut.glb") && (e.contains("truncated") || e.contains("not a valid .glb")), "{cut}: {e}");
    }
}

#[test]
fn missing_bin_is_an_error_naming_the_buffer_file() {
    let (dir, path) = edited_copy("textured_cube.gltf", |_| {});
    std::fs::remove_file(dir.path().join("textured_cube.bin")).unwrap();
    let e = load_error(&path);
    assert!(
        e.contains("textured_cube.gltf")
            && e.contains("buffer 0")
            && e.contains("textured_cube.bin")
            && e.contains("not found"),
        "{e}"
    );
}

#[test]
fn missing_image_is_an_error_naming_the_image_and_material() {
    let (dir, path) = edited_copy("textured_cube.gltf", |_| {});
    std::fs::remove_file(dir.path().join("textured_cube_normal.png")).unwrap();
    let e = load_error(&path);
    assert!(
        e.contains("image 1")
            && e.contains("textured_cube_normal.png")
            && e.contains("normalTexture")
            && e.contains("`tiles`"),
        "{e}"
    );
}

#[test]
fn wrong_accessor_type_is_an_error_naming_the_mesh_and_attribute() {
    // Declare the POSITION accessor as VEC2.
    let (_dir, path) = edited_copy("textured_cube.gltf", |j| {
        let pos = j["meshes"][0]["primitives"][0]["attributes"]["POSITION"].as_u64().unwrap() as usize;
        j["accessors"][pos]["type"] = serde_json::json!("VEC2");
    });
    let e = load_error(&path);
    assert!(
        e.contains("mesh `cube` primitive 0")
            && e.contains("Positions")
            && e.contains("VEC2 of FLOAT")
            && e.contains("must be VEC3"),
        "{e}"
    );
    // Float indices.
    let (_dir, path) = edited_copy("textured_cube.gltf", |j| {
        j["meshes"][0]["primitives"][0]["indices"] = j["meshes"][0]["primitives"][0]["attributes"]["NORMAL"].clone();
    });
    let e = load_error(&path);
    assert!(e.contains("indices") && e.contains("VEC3 of FLOAT"), "{e}");
}

#[test]
fn accessor_past_the_end_of_its_buffer_is_an_error() {
    let (_dir, path) = edited_copy("textured_cube.gltf", |j| {
        j["accessors"][0]["count"] = serde_json::json!(1000);
    });
    let e = load_error(&path);
    assert!(e.contains("accessor 0") && e.contains("bufferView"), "{e}");
}

#[test]
fn a_buffer_view_past_its_buffers_byte_length_is_an_error_though_the_file_holds_the_bytes() {
    // The .bin still holds every byte; only the declared length is short, which a writer
    // carrying the buffer over would cut to.
    let (_dir, path) = edited_copy("textured_cube.gltf", |j| {
        j["buffers"][0]["byteLength"] = serde_json::json!(100);
    });
    let e = load_error(&path);
    assert!(e.contains("bufferView") && e.contains("runs past the byteLength 100 of buffer 0"), "{e}");
}

#[test]
fn a_number_beyond_f32s_range_is_refused_with_its_json_path_and_extras_may_hold_any() {
    let (_dir, path) = edited_copy("textured_cube.gltf", |j| {
        j["materials"][0]["pbrMetallicRoughness"]["roughnessFactor"] = serde_json::json!(1e39);
    });
    let e = load_error(&path);
    assert!(e.contains("materials[0].pbrMetallicRoughness.roughnessFactor is 1e+39"), "{e}");
    assert!(e.contains("32-bit floats"), "{e}");
    let (_dir, path) = edited_copy("textured_cube.gltf", |j| {
        j["nodes"][0]["translation"] = serde_json::json!([0.0, -4e38, 0.0]);
    });
    assert!(load_error(&path).contains("nodes[0].translation[1] is -4e+38"), "{}", load_error(&path));
    // The largest f32 itself, and any number in extras, load.
    let (_dir, path) = edited_copy("textured_cube.gltf", |j| {
        j["materials"][0]["extras"] = serde_json::json!({ "budget": 1e300 });
        j["materials"][0]["emissiveFactor"] = serde_json::json!([f32::MAX as f64, 0.0, 0.0]);
    });
    kiln::gltf_import::load_model(&kiln::assets::AssetPath::File(path)).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn unsupported_required_extensions_are_refused_by_name() {
    for ext in ["KHR_draco_mesh_compression", "EXT_meshopt_compression"] {
        let (_dir, path) = edited_copy("two_nodes.gltf", |j| {
            j["extensionsUsed"] = serde_json::json!([ext]);
            j["extensionsRequired"] = serde_json::json!([ext]);
        });
        let e = load_error(&path);
        assert!(e.contains("two_nodes.gltf") && e.contains(ext) && e.contains("does not support"), "{e}");
    }
}

#[test]
fn a_broken_model_fails_the_frame_and_the_renderer_keeps_working() {
    let (_dir, path) = edited_copy("two_nodes.gltf", |j| {
        j["extensionsRequired"] = serde_json::json!(["KHR_draco_mesh_compression"]);
    });
    let mut r = support::renderer();
    let text = format!("[[objects]]\nmesh = {:?}\n", path.display().to_string());
    let err = r.render(&support::scene(&text), 16, 16).err().expect("rendered a Draco file").to_string();
    assert!(err.contains("KHR_draco_mesh_compression"), "{err}");
    support::render(&mut r, &model_scene("textured_cube.gltf", ""), 16, 16);
}

#[test]
fn every_shared_sample_loads_with_a_mesh_per_primitive() {
    for (file, min_meshes) in [
        ("cube/cube.gltf", 1),
        ("cubes/Cubes.glb", 1),
        ("torus/torus.gltf", 1),
        ("sphere/sphere.gltf", 1),
        ("GltfPrimitives/gltf_primitives.glb", 2),
        ("barycentric/barycentric.gltf", 1),
        ("extras/gltf_extras.glb", 1),
        ("ship/craft_speederD.gltf", 2),
        ("terrain/Mountains.gltf", 1),
    ] {
        let m = load_model(&AssetPath::File(sample(file))).unwrap_or_else(|e| panic!("{e}"));
        assert!(m.meshes.len() >= min_meshes, "{file}: {} meshes", m.meshes.len());
        for mesh in &m.meshes {
            let n = mesh.mesh.vertices.len() as u32;
            assert!(mesh.mesh.indices.iter().all(|&i| i < n), "{file}: {}", mesh.name);
            assert!(
                mesh.mesh.vertices.iter().all(|v| (Vec3::from(v.normal).length() - 1.0).abs() < 1e-3),
                "{file}: {}",
                mesh.name
            );
        }
    }
}

#[test]
fn ship_uses_its_several_materials() {
    let m = load_model(&AssetPath::File(sample("ship/craft_speederD.gltf"))).unwrap();
    let used: std::collections::BTreeSet<_> = m.meshes.iter().filter_map(|x| x.material).collect();
    assert!(used.len() >= 2 && m.materials.len() >= 2, "{} materials, {used:?} used", m.materials.len());
}

#[test]
fn objects_import_the_models_camera_and_point_lights_when_asked() {
    let text = "[[lights]]\nposition = [0.0, 5.0, 0.0]\n\
                [[objects]]\nmesh = \"assets/models/two_nodes.gltf\"\ntranslation = [10.0, 0.0, 0.0]\n\
                import_lights = true\nimport_camera = true\n";
    let scene = support::scene(text);
    let d = &scene.desc;
    assert_eq!(d.lights.len(), 2, "the scene's light and the model's one point light");
    let bulb = &d.lights[1];
    assert_eq!(
        (bulb.kind, bulb.position, bulb.color, bulb.intensity, bulb.range, bulb.range_window),
        (LightKind::Point, Some([10.0, 3.0, 1.0]), [1.0, 0.9, 0.8], 20.0, Some(10.0), Some(RangeWindow::Gltf))
    );
    assert_eq!(d.camera.position, [10.0, 1.0, 5.0]);
    assert!((Vec3::from(d.camera.target) - Vec3::new(10.0, 1.0, 4.0)).length() < 1e-6, "looks down −Z");
    assert!((d.camera.fov_y_deg - 0.6f32.to_degrees()).abs() < 1e-4);
    // The settings file lists them explicitly and imports nothing again.
    let resolved = scene.resolved_desc(&support::repo());
    assert!(!resolved.objects[0].import_lights && !resolved.objects[0].import_camera);
    assert_eq!(resolved.lights.len(), 2);
    let again = kiln::scene::Scene::from_desc(scene.source.clone(), resolved).unwrap();
    assert_eq!(again.desc.lights.len(), 2);
    // Without the options nothing is imported.
    let plain = support::scene("[[objects]]\nmesh = \"assets/models/two_nodes.gltf\"\n");
    assert!(plain.desc.lights.is_empty());
    assert_eq!(plain.desc.camera, kiln::scene::CameraDesc::default());
}

#[test]
fn a_model_with_every_light_kind_imports_each_with_the_documented_units() {
    let text = "[[objects]]\nmesh = \"assets/models/three_lights.gltf\"\ntranslation = [0.0, 1.0, 0.0]\n\
                rotation_deg = [0.0, 90.0, 0.0]\nimport_lights = true\n";
    let d = support::scene(text).desc;
    assert_eq!(
        d.lights.iter().map(|l| l.kind).collect::<Vec<_>>(),
        [LightKind::Point, LightKind::Spot, LightKind::Directional]
    );
    let close = |a: [f32; 3], b: [f32; 3]| (Vec3::from(a) - Vec3::from(b)).length() < 1e-5;
    // 1 cd is 1 W/sr; a ranged light keeps glTF's unsquared window. The object's 90° about +Y
    // takes the model's +X to −Z.
    let bulb = &d.lights[0];
    assert!(close(bulb.position.unwrap(), [0.0, 3.0, -1.0]), "{:?}", bulb.position);
    assert_eq!(
        (bulb.intensity, bulb.color, bulb.range, bulb.range_window),
        (20.0, [1.0, 0.5, 0.25], Some(10.0), Some(RangeWindow::Gltf))
    );
    let spot = &d.lights[1];
    assert!(close(spot.position.unwrap(), [1.0, 3.0, 0.0]), "{:?}", spot.position);
    // The node's −Z turned 45° down, then the object's 90° about +Y: toward −X and down.
    let h = std::f32::consts::FRAC_1_SQRT_2;
    assert!(close(spot.direction.unwrap(), [-h, -h, 0.0]), "{:?}", spot.direction);
    assert_eq!(spot.intensity, 40.0);
    assert!((spot.inner_cone_deg.unwrap() - 0.2f32.to_degrees()).abs() < 1e-4);
    assert!((spot.outer_cone_deg.unwrap() - 0.6f32.to_degrees()).abs() < 1e-4);
    assert_eq!((spot.range, spot.range_window), (None, None), "no range in the file, none imported");
    // 1 lx is 1 W/m²; the parent's turn points it straight down, and a directional light has
    // no position.
    let sun = &d.lights[2];
    assert!(close(sun.direction.unwrap(), [0.0, -1.0, 0.0]), "{:?}", sun.direction);
    assert_eq!((sun.intensity, sun.color, sun.position), (3.0, [1.0, 1.0, 0.9], None));
    assert!(d.problems().is_empty(), "{:?}", d.problems());
    // Written out and read back, each keeps its kind and keys.
    let text = toml::to_string(&d).unwrap();
    let again: kiln::scene::SceneDesc = toml::from_str(&text).unwrap();
    assert_eq!(again.lights, d.lights, "{text}");
}

#[test]
fn importing_from_a_builtin_mesh_or_a_model_without_a_camera_is_an_error() {
    let e = kiln::scene::Scene::from_text(
        AssetPath::File(support::repo().join("s.toml")),
        "[[objects]]\nmesh = \"sphere\"\nimport_lights = true\n",
        &[],
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("objects[0].import_lights") && e.contains("glTF"), "{e}");
    let e = kiln::scene::Scene::from_text(
        AssetPath::File(support::repo().join("s.toml")),
        "[[objects]]\nmesh = \"assets/models/textured_cube.gltf\"\nimport_camera = true\n",
        &[],
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("import_camera") && e.contains("no perspective camera"), "{e}");
}

#[test]
fn changing_an_image_a_model_names_reloads_the_model() {
    let (dir, path) = edited_copy("textured_cube.gltf", |_| {});
    let text = format!(
        "[camera]\nposition = [0.0, 0.0, 5.0]\n[environment]\nambient = [0.5, 0.5, 0.5]\n[[objects]]\nmesh = {:?}\n",
        path.display().to_string()
    );
    let scene = support::scene(&text);
    let mut r = support::renderer();
    let (before, _, _) = support::render(&mut r, &scene, 32, 32);
    let albedo = dir.path().join("textured_cube_albedo.png");
    image::RgbaImage::from_pixel(32, 32, image::Rgba([0, 0, 255, 255])).save(&albedo).unwrap();
    // Not invalidated yet: the cached model and textures keep rendering the old image.
    let (cached, _, _) = support::render(&mut r, &scene, 32, 32);
    assert_eq!(before.texels, cached.texels);
    r.invalidate_file(&albedo);
    let (after, _, _) = support::render(&mut r, &scene, 32, 32);
    let c = after.get(16, 16);
    assert!(c[2] > 2.0 * c[0] && c[2] > 2.0 * c[1], "the new blue albedo shows: {c:?}");
}

#[test]
fn real_models_render_with_their_own_materials_with_and_without_msaa() {
    let mut r = support::renderer();
    for (file, camera_z) in
        [("ship/craft_speederD.gltf", 4.0), ("GltfPrimitives/gltf_primitives.glb", 8.0), ("cube/cube.gltf", 6.0)]
    {
        for msaa in ["1", "4"] {
            let text = format!(
                "[camera]\nposition = [1.0, 1.5, {camera_z}]\n[environment]\nambient = [0.2, 0.2, 0.2]\n\
                 [[lights]]\nposition = [2.0, 3.0, 4.0]\n[render]\nmsaa = {msaa}\n[[objects]]\nmesh = {:?}\n",
                sample(file).display().to_string()
            );
            let (hdr, ldr, report) = support::render(&mut r, &support::scene(&text), 64, 64);
            assert_eq!(hdr.nonfinite_texels() + ldr.nonfinite_texels(), 0, "{file}");
            let covered = hdr.texels.iter().filter(|t| t[3] > 0.0).count();
            assert!(covered > 64, "{file} (msaa {msaa}) covers only {covered} pixels");
            assert!(report.passes.iter().any(|p| p.name == "pbr_forward" && p.enabled));
        }
    }
}

#[test]
fn corrupted_and_truncated_files_never_panic() {
    // Every prefix (in 13-byte steps) and every single-byte corruption (in 7-byte steps) of a
    // .glb and of a .gltf either loads or is an error naming the file.
    let dir = tempfile::tempdir().unwrap();
    for name in ["embedded_textures.glb", "two_nodes.gltf"] {
        let bytes = std::fs::read(model_path(name)).unwrap();
        let path = dir.path().join(name);
        let mut variants: Vec<Vec<u8>> = (0..bytes.len()).step_by(13).map(|n| bytes[..n].to_vec()).collect();
        for i in (0..bytes.len()).step_by(7) {
            for v in [b'9', 0xff] {
                let mut b = bytes.clone();
                b[i] = v;
                variants.push(b);
            }
        }
        for b in variants {
            std::fs::write(&path, &b).unwrap();
            if let Err(e) = load_model(&AssetPath::File(path.clone())) {
                assert!(e.to_string().contains(name), "{e}");
            }
        }
    }
}

#[test]
fn an_imported_camera_is_checked_like_a_written_one() {
    let (_dir, path) = edited_copy("two_nodes.gltf", |j| {
        j["cameras"][0]["perspective"]["yfov"] = serde_json::json!(3.2);
    });
    let text = format!("[[objects]]\nmesh = {:?}\nimport_camera = true\n", path.display().to_string());
    let e = kiln::scene::Scene::from_text(AssetPath::File(support::repo().join("s.toml")), &text, &[])
        .err()
        .expect("a 183° camera was accepted")
        .to_string();
    assert!(e.contains("two_nodes.gltf") && e.contains("camera.fov_y_deg") && e.contains("(0, 180)"), "{e}");
}

#[test]
fn a_broken_model_is_not_reread_every_frame_until_a_file_changes() {
    let (dir, path) = edited_copy("textured_cube.gltf", |_| {});
    let bin = dir.path().join("textured_cube.bin");
    let saved = std::fs::read(&bin).unwrap();
    std::fs::remove_file(&bin).unwrap();
    let scene = support::scene(&format!("[[objects]]\nmesh = {:?}\n", path.display().to_string()));
    let mut r = support::renderer();
    assert!(r.render(&scene, 16, 16).is_err());
    // The .bin is back, but nothing said so: the failure is remembered.
    std::fs::write(&bin, &saved).unwrap();
    let e = r.render(&scene, 16, 16).err().expect("re-read without a change notice").to_string();
    assert!(e.contains("textured_cube.bin"), "{e}");
    r.invalidate_file(&bin);
    support::render(&mut r, &scene, 16, 16);
}

/// The two-node model seen from +X (as above), msaa off and no post effects, so that a pixel
/// changes only where its own primitive's shading does.
const TWO_NODES_VIEW: &str = "[camera]\nposition = [6.0, 1.2, -0.3]\ntarget = [1.0, 1.2, -0.3]\nfov_y_deg = 40.0\n\
    [[lights]]\nposition = [4.0, 2.0, 1.0]\nintensity = 30.0\n[render]\nmsaa = 1\n\
    [post.bloom]\nenabled = false\n[post.shafts]\nenabled = false\n\
    [[objects]]\nmesh = \"assets/models/two_nodes.gltf\"\n";

#[test]
fn a_material_override_changes_only_the_pixels_of_the_primitives_that_use_it() {
    let mut r = support::renderer();
    let scene = |extra: &str| support::scene(&format!("{TWO_NODES_VIEW}{extra}"));
    // The mask of a material: the texels whose base colour follows its albedo factor (white
    // against black, the other material held black; vertex colours multiply the factor).
    let mut base_colour = |red: f32, green: f32| {
        let mut s = scene(&format!(
            "[objects.materials.red]\nalbedo = [{red:.1}, {red:.1}, {red:.1}]\n\
             [objects.materials.green]\nalbedo = [{green:.1}, {green:.1}, {green:.1}]\n"
        ));
        s.desc.render.debug_view = kiln::settings::DebugView::BaseColor;
        support::render(&mut r, &s, 64, 64).0
    };
    let (black, red_white, green_white) = (base_colour(0.0, 0.0), base_colour(1.0, 0.0), base_colour(0.0, 1.0));
    let differs = |a: &kiln::image_f32::ImageF32, b: &kiln::image_f32::ImageF32| -> Vec<bool> {
        a.texels.iter().zip(&b.texels).map(|(x, y)| (0..3).any(|c| (x[c] - y[c]).abs() > 1e-6)).collect()
    };
    let (red, green) = (differs(&black, &red_white), differs(&black, &green_white));
    assert!(red.iter().any(|&m| m) && green.iter().any(|&m| m), "both materials are in view");

    let (before, _, _) = support::render(&mut r, &scene(""), 64, 64);
    let (after, _, _) = support::render(&mut r, &scene("[objects.materials.red]\nroughness = 0.05\n"), 64, 64);
    let changed: Vec<bool> =
        before.texels.iter().zip(&after.texels).map(|(a, b)| (0..3).any(|c| (a[c] - b[c]).abs() > 1e-6)).collect();
    let n = changed.iter().filter(|&&c| c).count();
    assert!(n > 20, "the red material's new roughness shows: {n} pixels changed");
    let outside: usize = changed.iter().zip(&red).filter(|(c, m)| **c && !**m).count();
    assert_eq!(outside, 0, "{outside} of {n} changed pixels are not the red material's");
}

#[test]
fn overrides_are_keyed_by_name_or_index_and_reach_through_set() {
    let by_name = support::scene(&format!("{TWO_NODES_VIEW}[objects.materials.green]\nroughness = 0.2\n"));
    let by_index = support::scene(&format!("{TWO_NODES_VIEW}[objects.materials.\"#1\"]\nroughness = 0.2\n"));
    let by_set = support::scene_with(TWO_NODES_VIEW, &["objects[0].materials.\"green\".roughness=0.2"]);
    assert_eq!(by_name.objects[0].material_patches.keys().collect::<Vec<_>>(), [&1]);
    assert_eq!(by_name.objects[0].material_patches, by_index.objects[0].material_patches);
    assert_eq!(by_name.objects[0].material_patches, by_set.objects[0].material_patches);
}

#[test]
fn a_saved_scene_keeps_every_override_and_renders_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "{TWO_NODES_VIEW}[objects.materials.red]\nroughness = 0.1\nmetallic = 1.0\nalbedo_map = \"assets/textures/tiles_albedo.png\"\n\
         uv_scale = [2.0, 3.0]\nuv_rotation = 0.5\nuv_offset = [0.25, 0.0]\n\
         [objects.materials.green]\nemissive = [0.0, 0.5, 0.0]\ndouble_sided = true\n"
    );
    let scene = support::scene(&text);
    let saved = toml::to_string(&scene.resolved_desc(dir.path())).unwrap();
    let path = dir.path().join("settings.toml");
    std::fs::write(&path, &saved).unwrap();
    let again = kiln::scene::Scene::load(Some(&path), &[]).unwrap_or_else(|e| panic!("{e}\n{saved}"));
    assert_eq!(again.desc.objects[0].materials.len(), 2, "{saved}");
    // The same values, and the texture (written relative to the new folder) the same file.
    for (i, patch) in &scene.objects[0].material_patches {
        let other = &again.objects[0].material_patches[i];
        assert_eq!(patch.map_sources().collect::<Vec<_>>(), other.map_sources().collect::<Vec<_>>());
        let (mut x, mut y) = (patch.desc.clone(), other.desc.clone());
        (x.albedo_map, y.albedo_map) = (None, None);
        assert_eq!(x, y);
    }
    let mut r = support::renderer();
    let (a, _, _) = support::render(&mut r, &scene, 48, 48);
    let (b, _, _) = support::render(&mut r, &again, 48, 48);
    assert_eq!(a.texels, b.texels);
}

#[test]
fn an_override_of_a_material_the_model_lacks_lists_the_ones_it_has() {
    let text = format!("{TWO_NODES_VIEW}[objects.materials.MetalPartsMat]\nroughness = 0.3\n");
    let e = kiln::scene::Scene::from_text(kiln::assets::AssetPath::File(support::repo().join("s.toml")), &text, &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("s.toml:") && e.contains("objects[0].materials.MetalPartsMat"), "{e}");
    assert!(e.contains("\"MetalPartsMat\"") && e.contains("\"red\" (#0)") && e.contains("\"green\" (#1)"), "{e}");
    let line = text.lines().position(|l| l.contains("MetalPartsMat")).unwrap() + 1;
    assert!(e.contains(&format!("s.toml:{line}:")), "names the line {line}: {e}");
}

#[test]
fn bad_overrides_are_refused_with_the_key() {
    let err = |extra: &str| {
        kiln::scene::Scene::from_text(
            kiln::assets::AssetPath::File(support::repo().join("s.toml")),
            &format!("{TWO_NODES_VIEW}{extra}"),
            &[],
        )
        .unwrap_err()
        .to_string()
    };
    let e = err("[objects.materials.red]\nroughness = 1.5\n");
    assert!(e.contains("objects[0].materials.red.roughness") && e.contains("[0, 1]"), "{e}");
    let e = err("material = { roughness = 0.5 }\n[objects.materials.red]\nroughness = 0.5\n");
    assert!(e.contains("give one of the two"), "{e}");
    let e = err("[objects.materials.red]\nalbedo_map = true\n");
    assert!(e.contains("albedo_map") && e.contains("`false` to switch it off"), "{e}");
    let e = err("[objects.materials.red]\nrougness = 0.5\n");
    assert!(e.contains("unknown field `rougness`"), "{e}");
}

#[test]
fn an_override_switches_a_texture_off_or_replaces_it() {
    let mut r = support::renderer();
    let view = "[camera]\nposition = [0.0, 0.0, 4.0]\nfov_y_deg = 40.0\n[environment]\nambient = [0.3, 0.3, 0.3]\n\
                [[objects]]\nmesh = \"assets/models/textured_cube.gltf\"\nrotation_deg = [25.0, -35.0, 0.0]\n";
    let scene = |extra: &str| support::scene(&format!("{view}{extra}"));
    let own = scene("");
    assert!(own.objects[0].material_patches.is_empty());
    let off = scene("[objects.materials.tiles]\nalbedo_map = false\nalbedo = [0.2, 0.4, 0.9]\n");
    let replaced = scene("[objects.materials.tiles]\nalbedo_map = \"assets/models/textured_cube_orm.png\"\n");
    let (a, _, _) = support::render(&mut r, &own, 48, 48);
    let (b, _, _) = support::render(&mut r, &off, 48, 48);
    let (c, _, _) = support::render(&mut r, &replaced, 48, 48);
    let centre = |img: &kiln::image_f32::ImageF32| img.get(24, 24);
    let blue = centre(&b);
    assert!(blue[2] > 1.5 * blue[0], "the factor alone, bluish: {blue:?}");
    assert_ne!(a.texels, c.texels, "the replaced texture shows");
}

#[test]
fn a_model_changed_on_disk_keeps_the_overrides_whose_names_remain_and_warns_for_the_rest() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("two_nodes.gltf");
    let original = std::fs::read_to_string(support::repo().join("assets/models/two_nodes.gltf")).unwrap();
    std::fs::write(&model, &original).unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(
        &scene,
        "[[objects]]\nmesh = \"two_nodes.gltf\"\n[objects.materials.red]\nroughness = 0.1\n\
         [objects.materials.green]\nroughness = 0.9\n",
    )
    .unwrap();
    let loaded = kiln::scene::Scene::load(Some(&scene), &[]).unwrap();
    assert_eq!(loaded.objects[0].material_patches.len(), 2);
    assert!(loaded.warnings.is_empty());
    // The model is edited elsewhere: its green material is now called lime.
    std::fs::write(&model, original.replace("\"name\": \"green\"", "\"name\": \"lime\"")).unwrap();
    let reloaded = kiln::scene::Scene::reload(Some(&scene), &[]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(reloaded.objects[0].material_patches.keys().collect::<Vec<_>>(), [&0], "red's override stays");
    assert_eq!(reloaded.warnings.len(), 1, "{:?}", reloaded.warnings);
    let w = &reloaded.warnings[0];
    assert!(w.contains("\"green\"") && w.contains("\"lime\" (#1)") && w.contains("applies to nothing"), "{w}");
    assert_eq!(reloaded.desc.objects[0].materials.len(), 2, "the override stays in the scene, to be saved");
    // Opening the scene afresh is strict: the name is an error.
    assert!(kiln::scene::Scene::load(Some(&scene), &[]).is_err());
}

#[test]
fn two_overrides_of_one_material_are_refused() {
    let text = format!(
        "{TWO_NODES_VIEW}[objects.materials.red]\nroughness = 0.1\n[objects.materials.\"#0\"]\nroughness = 0.2\n"
    );
    let e = kiln::scene::Scene::from_text(AssetPath::File(support::repo().join("test_scene.toml")), &text, &[])
        .err()
        .expect("refused")
        .to_string();
    assert!(e.contains("same material") && e.contains("#0") && e.contains("red"), "{e}");
}
