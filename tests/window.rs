//! The real workbench binary opens a window, draws, and closes (under Xvfb on machines without a
//! display). This is the smoke test of `cargo run --release`.

mod support;

use std::process::Command;

#[test]
fn workbench_opens_renders_and_closes() {
    let xvfb = Command::new("sh").args(["-c", "command -v xvfb-run"]).output().expect("sh");
    assert!(
        xvfb.status.success(),
        "xvfb-run is missing: install it with `apt-get install xvfb` (scripts/test.sh does)"
    );
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("window.png");
    let o = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24", env!("CARGO_BIN_EXE_kiln"), "--smoke-frames", "4", "--screenshot"])
        .arg(&shot)
        .current_dir(support::repo())
        .output()
        .expect("run xvfb-run");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "the workbench failed: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let img = image::open(&shot).unwrap_or_else(|e| panic!("no screenshot ({e}); stderr: {stderr}")).to_rgba8();
    assert!(img.width() >= 640 && img.height() >= 400, "window is {}x{}", img.width(), img.height());
    // The viewport shows the rendered scene: many distinct colours, not a blank window.
    let mut colours: Vec<[u8; 4]> = img.pixels().step_by(7).map(|p| p.0).collect();
    colours.sort();
    colours.dedup();
    assert!(colours.len() > 500, "only {} distinct colours: the viewport is empty", colours.len());
}
