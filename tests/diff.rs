//! `kiln diff` end to end: bundles and files, the numbers, the maps, the thresholds and the
//! exit codes (0 within thresholds, 1 exceeded, 2 bad input).

mod support;

use std::path::Path;
use std::process::Output;

use support::{kiln, output_text as text};

/// Lit spheres with bloom and shafts off, and nothing near the f16 clamp: exposure scales every
/// texel of `final.exr` exactly, so the mean ratio of one stop is 2.
const SCENE: &str = r#"
[render]
width = 64
height = 40
[camera]
position = [0.0, 0.0, 6.0]
fov_y_deg = 40.0
[environment]
ambient = [0.03, 0.03, 0.03]
[post.bloom]
enabled = false
[post.shafts]
enabled = false
[[lights]]
position = [2.0, 3.0, 5.0]
intensity = 40.0
[[objects]]
material = { albedo = [0.7, 0.3, 0.2], roughness = 0.4 }
translation = [-1.1, 0.0, 0.0]
[[objects]]
material = { albedo = [0.9, 0.9, 0.9], roughness = 0.2, metallic = 1.0 }
translation = [1.1, 0.0, 0.0]
"#;

fn render(dir: &Path, out: &str, extra: &[&str]) {
    let scene = dir.join("scene.toml");
    if !scene.exists() {
        std::fs::write(&scene, SCENE).unwrap();
    }
    let mut args = vec!["render", "scene.toml", "--out", out];
    args.extend_from_slice(extra);
    let o = kiln(&args, dir);
    assert!(o.status.success(), "{}", text(&o));
}

fn diff_json(dir: &Path, args: &[&str]) -> (Output, serde_json::Value) {
    let mut all = vec!["diff"];
    all.extend_from_slice(args);
    all.push("--json");
    let o = kiln(&all, dir);
    let value = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("not JSON ({e}): {}", text(&o)));
    (o, value)
}

fn file<'a>(report: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    report["files"].as_array().unwrap().iter().find(|f| f["file"] == name).unwrap_or_else(|| panic!("no {name}"))
}

#[test]
fn two_renders_of_the_same_settings_diff_to_exactly_zero() {
    let dir = tempfile::tempdir().unwrap();
    render(dir.path(), "a", &["--buffers"]);
    // The second render is of the first bundle's settings.toml, with its buffers too.
    let o = kiln(&["render", "a/settings.toml", "--out", "b", "--buffers"], dir.path());
    assert!(o.status.success(), "{}", text(&o));
    let (o, report) = diff_json(dir.path(), &["a", "b", "--max-flip", "0", "--max-rel-rmse", "0"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let files = report["files"].as_array().unwrap();
    assert!(files.len() > 5, "the buffers are compared too: {files:?}");
    for f in files {
        let m = &f["metrics"];
        assert!(m.is_object(), "{} is in both bundles: {f}", f["file"]);
        assert_eq!(m["rel_rmse"], 0.0, "{}", f["file"]);
        assert_eq!(m["max_abs"], 0.0, "{}", f["file"]);
        assert_eq!(m["mean_ratio"], 1.0, "{}", f["file"]);
        assert_eq!(m["flip_mean"], 0.0, "{}", f["file"]);
    }
}

#[test]
fn one_stop_of_exposure_doubles_final_exr_and_leaves_scene_exr_alone() {
    let dir = tempfile::tempdir().unwrap();
    render(dir.path(), "a", &[]);
    render(dir.path(), "b", &["--set", "post.exposure_ev=1"]);
    let (o, report) = diff_json(dir.path(), &["a", "b"]);
    assert_eq!(o.status.code(), Some(0), "no thresholds, so no failure: {}", text(&o));
    let ratio = file(&report, "final.exr")["metrics"]["mean_ratio"].as_f64().unwrap();
    assert!((ratio - 2.0).abs() <= 0.002, "final.exr mean ratio {ratio}");
    let scene = &file(&report, "scene.exr")["metrics"];
    assert_eq!(scene["max_abs"], 0.0, "scene.exr is in scene units: {scene}");
    // FLIP of scene.exr sees both through A's tone map and exposure: identical.
    assert_eq!(scene["flip_mean"], 0.0);
    assert!(file(&report, "final.png")["metrics"]["flip_mean"].as_f64().unwrap() > 0.0001);

    let o = kiln(&["diff", "a", "b", "--max-flip", "0.0001"], dir.path());
    assert_eq!(o.status.code(), Some(1), "a stop of exposure exceeds FLIP 0.0001: {}", text(&o));
    assert!(text(&o).contains("final.png: FLIP"), "{}", text(&o));
    // The same pair within a loose threshold passes.
    let o = kiln(&["diff", "a", "b", "--max-flip", "0.9"], dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
}

#[test]
fn out_writes_difference_and_flip_maps() {
    let dir = tempfile::tempdir().unwrap();
    render(dir.path(), "a", &[]);
    render(dir.path(), "b", &["--set", "objects[0].material.roughness=0.9"]);
    let o = kiln(&["diff", "a", "b", "--out", "maps"], dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    for f in ["final_png.diff.png", "final_png.flip.png", "final.diff.exr", "final.flip.exr", "scene.diff.exr"] {
        assert!(dir.path().join("maps").join(f).is_file(), "missing {f}; {}", text(&o));
    }
    // The map holds |B − A|: zero where neither sphere is, above zero on the changed sphere.
    let map = kiln::export::read_exr(&dir.path().join("maps/scene.diff.exr")).unwrap();
    let a = kiln::export::read_exr(&dir.path().join("a/scene.exr")).unwrap();
    let b = kiln::export::read_exr(&dir.path().join("b/scene.exr")).unwrap();
    for i in (0..map.texels.len()).step_by(7) {
        let want = (b.texels[i][0] - a.texels[i][0]).abs();
        assert_eq!(map.texels[i][0], want, "texel {i}");
    }
    assert!(map.texels.iter().any(|t| t[0] > 0.0), "the roughness edit shows in the map");
    let flip = kiln::export::read_exr(&dir.path().join("maps/final.flip.exr")).unwrap();
    assert!(flip.texels.iter().all(|t| (0.0..=1.0).contains(&t[0])));
}

#[test]
fn a_target_one_bundle_lacks_is_named_as_missing() {
    let dir = tempfile::tempdir().unwrap();
    render(dir.path(), "a", &["--buffers"]);
    render(dir.path(), "b", &[]);
    let (o, report) = diff_json(dir.path(), &["a", "b"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(file(&report, "buffers/scene_hdr.exr")["missing_in"], "B");
    let o = kiln(&["diff", "a", "b"], dir.path());
    assert!(text(&o).contains("buffers/scene_hdr.exr") && text(&o).contains("missing in B"), "{}", text(&o));
    // Under a threshold a missing file is no pass: a candidate without its buffers fails.
    let o = kiln(&["diff", "a", "b", "--max-flip", "1"], dir.path());
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("exceeded: buffers/scene_hdr.exr: missing in B"), "{}", text(&o));
}

#[test]
fn image_files_compare_directly() {
    let dir = tempfile::tempdir().unwrap();
    render(dir.path(), "a", &[]);
    let (o, report) = diff_json(dir.path(), &["a/final.png", "a/final.png"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(report["files"][0]["metrics"]["max_abs"], 0.0);
    assert_eq!(report["files"][0]["flip_on"], "display values as stored");
}

/// Bad input: exit 2 and a message naming what is wrong, never a panic.
fn fails_with(dir: &Path, args: &[&str], expect: &[&str]) {
    let mut all = vec!["diff"];
    all.extend_from_slice(args);
    let o = kiln(&all, dir);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {t}");
    assert!(!t.contains("panicked"), "{t}");
    for e in expect {
        assert!(t.contains(e), "{args:?}: expected `{e}` in: {t}");
    }
}

#[test]
fn malformed_inputs_exit_2_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    render(d, "a", &[]);
    render(d, "small", &["--size", "32x20"]);
    std::fs::write(d.join("broken.exr"), b"not an exr at all").unwrap();
    std::fs::write(d.join("broken.png"), b"\x89PNG\r\n\x1a\ntruncated").unwrap();
    std::fs::write(d.join("notes.txt"), b"hello").unwrap();
    std::fs::create_dir(d.join("empty")).unwrap();
    fails_with(d, &["a", "small"], &["final.png", "64x40", "32x20"]);
    fails_with(d, &["a/final.exr", "broken.exr"], &["broken.exr", "cannot read"]);
    fails_with(d, &["a/final.png", "broken.png"], &["broken.png", "cannot read"]);
    fails_with(d, &["a/final.png", "notes.txt"], &["notes.txt", "`.txt`"]);
    fails_with(d, &["a", "a/final.png"], &["a bundle folder"]);
    fails_with(d, &["a", "empty"], &["empty", "not a render bundle"]);
    fails_with(d, &["a", "nowhere"], &["nowhere", "no such file"]);
    fails_with(d, &["a", "a", "--max-flip=-1"], &["--max-flip"]);
    fails_with(d, &["a/final.png", "a/final.exr"], &["display-encoded", "linear", "one kind"]);
    std::fs::write(d.join("a/settings.toml"), "[post]\nexposure_ev = 0.0\ntonemap = \"sepia\"\n").unwrap();
    fails_with(d, &["a", "a"], &["settings.toml: line 3", "post.tonemap", "sepia"]);
}
