//! The workbench does not leak over a session: parameter edits made through its sliders (egui_kittest
//! driving the real UI, on the window's kind of device) and scene reloads from disk keep resident
//! memory and wgpu's live-object counts flat. `kiln bench --soak` runs the long session (1000
//! edits, 100 reloads); this is the same session, shorter, held to the same bounds: memory within
//! 10% of its value after the first 50 edits, every object count unchanged.
//!
//! Its own test binary, so that no other test shares the process whose memory it reads.

mod support;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use kiln::app::Workbench;
use kiln::app::soak::{SCENE, WARM_UP, edit, reload};
use kiln::bench::soak::{live_objects, resident_mib};
use kiln::scene::Scene;

#[test]
fn the_workbench_under_parameter_edits_and_scene_reloads_keeps_memory_and_gpu_objects_flat() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, SCENE).unwrap();
    let scene = Scene::load(Some(&path), &[]).unwrap();
    let opened = path.clone();
    let mut h = Harness::builder().wgpu().with_size(egui::vec2(900.0, 640.0)).build_eframe(move |cc| {
        Workbench::from_creation_context(cc, scene, Some(opened), support::shaders())
            .unwrap_or_else(|e| panic!("the workbench needs a wgpu adapter: {e}"))
    });
    h.run_steps(3);
    let measured = 200;
    let mut before = (0.0, Vec::new());
    let mut reloads = 0;
    for i in 0..WARM_UP + measured {
        if i == WARM_UP {
            before = (resident_mib().expect("VmRSS (Linux)"), live_objects(h.state().renderer()));
        }
        if i % 2 == 0 {
            // Through the slider, as a user drags it.
            let value = 0.05 + 0.9 * ((i % 37) as f64 / 36.0);
            h.get_by_role_and_label(egui::accesskit::Role::Slider, "roughness").set_value_accesskit(value);
        } else {
            edit(h.state_mut(), i);
        }
        h.run_steps(2);
        if i % 10 == 9 {
            let ctx = h.ctx.clone();
            reload(h.state_mut(), &ctx, &path, reloads).unwrap();
            reloads += 1;
            h.run_steps(2);
            assert_eq!(h.state().file_error(), None);
        }
    }
    let after = (resident_mib().unwrap(), live_objects(h.state().renderer()));
    assert!(h.state().frames_rendered() as usize > WARM_UP + measured, "every edit rendered");
    // The counters must be on (wgpu's `counters` feature), or the comparison proves nothing.
    assert!(before.1.iter().all(|(_, n)| *n > 0), "wgpu's counters are off: {:?}", before.1);
    assert_eq!(before.1, after.1, "live GPU objects after the warm-up and after {measured} more edits");
    let growth = (after.0 - before.0) / before.0;
    eprintln!("resident memory: {:.1} MiB after {WARM_UP} edits, {:.1} MiB after {measured} more", before.0, after.0);
    assert!(growth <= 0.10, "resident memory grew {:.0}% over {measured} edits and {reloads} reloads", growth * 100.0);
}
