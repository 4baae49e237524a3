//! glTF meshes placed by a scene: real files made by other tools, and clear errors on bad ones.

mod support;

use std::path::PathBuf;

fn sample(rel: &str) -> PathBuf {
    let p = support::repo().join("../shared/gltf-samples").join(rel);
    assert!(p.is_file(), "{} is missing: the glTF samples live in ../shared/gltf-samples", p.display());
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
