//! Hot reload does not leak: a session of material, shader and broken-shader edits, each applied
//! through the one reaction every front end takes (`render::live::react_to_changes`) and
//! followed by a frame and an export, as `kiln watch` does, keeps resident memory and wgpu's
//! live-object counts flat.
//!
//! Its own test binary, so that no other test shares the process whose memory it reads. Until
//! the tone map specialised on its operator, every frame grew resident memory by 0.43 MB on
//! lavapipe (Mesa 22.3), which re-specialised the shader on the uniform it branched on at every
//! draw; 100 edits then grew it by about 45%.

mod support;

use std::path::{Path, PathBuf};

use kiln::bench::soak::{MATERIAL, SCENE, live_objects};
use kiln::render::Renderer;
use kiln::render::live::{OnSceneFiles, SceneReaction, react_to_changes};
use kiln::scene::Scene;
use kiln::shaders::ShaderLibrary;

/// Resident memory of this process, MiB.
fn resident_mib() -> f64 {
    kiln::bench::soak::resident_mib().expect("VmRSS in /proc/self/status (Linux)")
}

/// One edit of the session: which file changes, and how.
fn edit(i: usize, dir: &Path, shaders: &Path, brdf: &str) -> PathBuf {
    match i % 6 {
        // A shader that no longer parses: the lighting pass keeps its last good pipeline.
        4 => {
            let path = shaders.join("brdf.wgsl");
            std::fs::write(&path, format!("{brdf}\nfn broken_{i}( {{\n")).unwrap();
            path
        }
        // A good shader edit: a constant changes, so the lighting pass is rebuilt.
        2 | 5 => {
            let path = shaders.join("brdf.wgsl");
            let constant = format!("const MIN_N_DOT_V: f32 = {};", 1e-4 + i as f64 * 1e-7);
            std::fs::write(&path, brdf.replace("const MIN_N_DOT_V: f32 = 1e-4;", &constant)).unwrap();
            path
        }
        _ => {
            let path = dir.join("ball.toml");
            let blue = 0.1 + (i % 40) as f64 * 0.02;
            std::fs::write(&path, format!("albedo = [0.8, 0.3, {blue:.2}]\nroughness = 0.4\n")).unwrap();
            path
        }
    }
}

#[test]
fn a_session_of_edits_keeps_memory_and_gpu_objects_flat() {
    let dir = tempfile::tempdir().unwrap();
    let shaders = support::shader_copy();
    let brdf = std::fs::read_to_string(shaders.path().join("brdf.wgsl")).unwrap();
    std::fs::write(dir.path().join("scene.toml"), SCENE).unwrap();
    std::fs::write(dir.path().join("ball.toml"), MATERIAL).unwrap();
    let scene_path = dir.path().join("scene.toml");
    let out = dir.path().join("out");
    let mut r = Renderer::new(support::gpu(), ShaderLibrary::with_root(shaders.path())).unwrap();
    let mut scene = Scene::load(Some(&scene_path), &[]).unwrap();
    let (warm_up, measured) = (50, 100);
    let mut before = (0.0, Vec::new());
    let mut reloads = 0;
    for i in 0..warm_up + measured {
        if i == warm_up {
            before = (resident_mib(), live_objects(&r));
        }
        let changed = edit(i, dir.path(), shaders.path(), &brdf);
        let on_scene_files = OnSceneFiles::Reload { path: Some(&scene_path), overrides: &[] };
        let reaction = react_to_changes(&mut r, &mut scene, &[changed], on_scene_files);
        let applied = &reaction.files;
        reloads += applied.shaders.is_some() as usize;
        if i % 6 == 4 {
            let failed = applied.shaders.as_ref().map_or(0, |s| s.failed.len());
            assert!(failed > 0, "edit {i} broke brdf.wgsl, so the lighting pass keeps its last good pipeline");
        }
        assert!(!matches!(reaction.scene, SceneReaction::KeptLastGood(_)), "edit {i}: {:?}", reaction.scene);
        let frame = r.render(&scene, 64, 64).unwrap();
        // The scene has no [[post.passes]]: both user stages and the depth resolve skip, every
        // other pass runs.
        let built_in = frame.report.passes.iter().filter(|p| !p.name.starts_with("user_") && p.name != "depth_resolve");
        assert!(built_in.clone().all(|p| p.enabled), "every built-in pass runs: {:?}", frame.report.passes);
        kiln::export::export_frame(&r, &scene, &frame, &out, false).unwrap();
    }
    let after = (resident_mib(), live_objects(&r));
    assert!(reloads >= measured / 2, "the session rebuilt shaders {reloads} times");

    // The counters must be on (wgpu's `counters` feature), or the comparison proves nothing.
    assert!(before.1.iter().all(|(_, n)| *n > 0), "wgpu's counters are off: {:?}", before.1);
    assert_eq!(before.1, after.1, "live GPU objects after the warm-up and after {measured} more edits");
    let growth = (after.0 - before.0) / before.0;
    eprintln!("resident memory: {:.1} MiB after {warm_up} edits, {:.1} MiB after {measured} more", before.0, after.0);
    assert!(growth <= 0.10, "resident memory grew {:.0}% over {measured} edits", growth * 100.0);
}
