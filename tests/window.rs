//! The real workbench binary under Xvfb on lavapipe: it opens a window on a test scene, draws,
//! takes a screenshot through eframe's screenshot command, and closes cleanly. The screenshot is
//! checked against a golden image. This is the CI check of `cargo run --release`.

mod support;

use std::process::Command;

/// Mean FLIP over the whole 1280×800 window. On one machine reruns are bit-identical (measured:
/// two runs, same bytes), so the tolerance only absorbs another rasteriser or font rasterisation.
/// Measured against this golden: the scene without its objects (an empty viewport) scores 0.357;
/// the red sphere at roughness 0.50 instead of 0.45 (slider text included) 0.0025. So 0.01 catches
/// a missing or wrong viewport and changed panels, not small shading differences: tests/frame.rs
/// guards those with renders of their own.
const WINDOW_FLIP_TOLERANCE: f32 = 0.01;

fn xvfb_run(args: &[&str]) -> (std::process::Output, String) {
    xvfb_run_with(args, &[])
}

/// [`xvfb_run`] with environment variables set for the workbench (`WGPU_BACKEND`).
fn xvfb_run_with(args: &[&str], env: &[(&str, &str)]) -> (std::process::Output, String) {
    let xvfb = Command::new("sh").args(["-c", "command -v xvfb-run"]).output().expect("sh");
    assert!(
        xvfb.status.success(),
        "xvfb-run is missing: install it with `apt-get install xvfb` (scripts/test.sh does)"
    );
    let o = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24", env!("CARGO_BIN_EXE_kiln")])
        .args(args)
        .envs(env.iter().copied())
        .current_dir(support::repo())
        .output()
        .expect("run xvfb-run");
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    (o, stderr)
}

#[test]
fn the_workbench_window_on_the_test_scene_matches_its_golden_screenshot() {
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("window.png");
    let (o, stderr) = xvfb_run(&[
        "--scene",
        "tests/scenes/workbench.toml",
        "--screenshot",
        shot.to_str().unwrap(),
        "--exit-after-frames",
        "3",
    ]);
    assert!(o.status.success(), "the workbench failed: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let img = image::open(&shot).unwrap_or_else(|e| panic!("no screenshot ({e}); stderr: {stderr}")).to_rgba8();
    assert_eq!(img.dimensions(), (1280, 800), "the window is not the size the golden was taken at");
    support::check_golden("window__workbench", &img, WINDOW_FLIP_TOLERANCE);
}

#[test]
fn the_workbench_window_on_gl_matches_the_same_golden_screenshot() {
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("window.png");
    let args =
        ["--scene", "tests/scenes/workbench.toml", "--screenshot", shot.to_str().unwrap(), "--exit-after-frames", "3"];
    let (o, stderr) = xvfb_run_with(&args, &[("WGPU_BACKEND", "gl")]);
    assert!(o.status.success(), "the workbench failed on GL: {stderr}");
    // The screenshot names its adapter; a silent fall back to Vulkan would prove nothing.
    assert!(stderr.contains("screenshot") && stderr.contains("(Gl, "), "the workbench did not draw on GL: {stderr}");
    let img = image::open(&shot).unwrap_or_else(|e| panic!("no screenshot ({e}); stderr: {stderr}")).to_rgba8();
    // The Vulkan golden, at the same bound: the backends must draw the same window. Compared
    // only, never written: UPDATE_GOLDEN takes the golden from Vulkan.
    let golden = image::open(support::repo().join("tests/golden/window__workbench.png")).unwrap().to_rgba8();
    let flip = support::flip_mean(&golden, &img);
    assert!(flip <= WINDOW_FLIP_TOLERANCE, "the window on GL is FLIP {flip} from the Vulkan golden");
}

#[test]
fn the_old_smoke_flag_still_opens_renders_and_closes() {
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("window.png");
    let (o, stderr) = xvfb_run(&["--smoke-frames", "2", "--screenshot", shot.to_str().unwrap()]);
    assert!(o.status.success(), "the workbench failed: {stderr}");
    let img = image::open(&shot).unwrap_or_else(|e| panic!("no screenshot ({e}); stderr: {stderr}")).to_rgba8();
    // The viewport shows the rendered default scene: many distinct colours, not a blank window.
    let mut colours: Vec<[u8; 4]> = img.pixels().step_by(7).map(|p| p.0).collect();
    colours.sort();
    colours.dedup();
    assert!(colours.len() > 500, "only {} distinct colours: the viewport is empty", colours.len());
}

#[test]
fn a_scene_that_does_not_load_fails_with_its_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[camera]\nfov_y_deg = \"wide\"\n").unwrap();
    let (o, stderr) = xvfb_run(&["--scene", bad.to_str().unwrap(), "--exit-after-frames", "1"]);
    assert!(!o.status.success(), "a broken scene opened");
    assert!(stderr.contains("bad.toml") && stderr.contains(":2"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}
