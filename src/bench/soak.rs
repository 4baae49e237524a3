//! `kiln bench --soak`: a long hot-reload session, as `kiln watch` runs one, and what it costs in
//! memory. Edits of a material file and of `brdf.wgsl` (good ones and broken ones) are saved in
//! the three ways editors save (in place, truncate then write, write a temporary and rename it
//! over), a few per second; the real file watcher reports them, the one reaction every front end
//! takes ([`crate::render::live::react_to_changes`]) applies them, and each is followed by a
//! frame and an export of the bundle. It reports resident
//! memory and wgpu's live-object counts after the warm-up and at the end, and whether the last
//! good image is the image a fresh renderer makes of the same files.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::Serialize;

use super::BenchConfig;
use crate::render::live::{OnSceneFiles, SceneReaction, react_to_changes};
use crate::render::{GpuContext, Renderer};
use crate::scene::Scene;
use crate::shaders::ShaderLibrary;
use crate::shaders::watcher::{DEFAULT_DEBOUNCE, FileWatcher};

/// The session's scene: a sphere with `ball.toml` on a plane, an emitter in view, bloom and
/// shafts on, lit and surrounded by the bundled studio map (a 64-texel cube, so its bake and the
/// DFG table stay cheap to redo after every shader edit), 64×64.
pub const SCENE: &str = r#"
[camera]
position = [0.0, 0.5, 4.0]
target = [0.0, 0.0, 0.0]

[environment]
map = "builtin:environments/studio.exr"

[[lights]]
position = [0.8, 0.6, 0.5]
intensity = 30.0
emitter = true

[[objects]]
mesh = "sphere"
material = "ball.toml"
scale = 0.5

[[objects]]
mesh = "plane"
translation = [0.0, -1.0, 0.0]
scale = 4.0

[post.bloom]
enabled = true

[post.shafts]
enabled = true

[render]
width = 64
height = 64
environment_size = 64
"#;

/// `ball.toml` before the first edit.
pub const MATERIAL: &str = "albedo = [0.8, 0.3, 0.1]\nroughness = 0.4\n";

/// Edits after which memory is taken as the baseline.
pub const WARM_UP: usize = 50;

#[derive(Debug, Clone, Serialize)]
pub struct SoakReport {
    pub edits: usize,
    pub material_edits: usize,
    pub shader_edits: usize,
    pub broken_shader_edits: usize,
    /// Resident memory after [`WARM_UP`] edits and at the end, MiB.
    pub resident_after_warm_up_mib: f64,
    pub resident_at_end_mib: f64,
    /// (end − after warm-up) / after warm-up.
    pub growth: f64,
    /// wgpu's live objects by kind, after the warm-up and at the end.
    pub live_objects_after_warm_up: Vec<(String, isize)>,
    pub live_objects_at_end: Vec<(String, isize)>,
    /// The final image after the last (good) edit equals a fresh renderer's image of the files.
    pub last_image_matches: bool,
    pub wall_s: f64,
    /// Resident memory every 50 edits, MiB.
    pub resident_mib: Vec<(usize, f64)>,
}

/// Resident memory of this process, MiB (Linux; elsewhere `None`).
pub fn resident_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    Some(line.split_whitespace().nth(1)?.parse::<f64>().ok()? / 1024.0)
}

/// wgpu's live objects by kind. Textures are left out: wgpu-hal 30's Vulkan backend counts each
/// destroyed texture but not each created one (gfx-rs/wgpu#10038); their memory and views are
/// counted right.
pub fn live_objects(r: &Renderer) -> Vec<(String, isize)> {
    let h = r.context().device.get_internal_counters().hal;
    [
        ("buffers", h.buffers.read()),
        ("buffer bytes", h.buffer_memory.read()),
        ("texture bytes", h.texture_memory.read()),
        ("texture views", h.texture_views.read()),
        ("bind groups", h.bind_groups.read()),
        ("bind group layouts", h.bind_group_layouts.read()),
        ("render pipelines", h.render_pipelines.read()),
        ("pipeline layouts", h.pipeline_layouts.read()),
        ("shader modules", h.shader_modules.read()),
        ("samplers", h.samplers.read()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

/// One Markdown table row per kind of wgpu object: its count at both points.
pub fn live_object_rows(before: &[(String, isize)], after: &[(String, isize)]) -> String {
    before.iter().zip(after).map(|((name, b), (_, a))| format!("| wgpu {name} | {b} | {a} |\n")).collect()
}

/// Saves `text` into `path` the way editor number `style` does. These writes are plain on
/// purpose: they play the user's editor, whose half-written files the watcher must survive.
fn save(path: &Path, text: &str, style: usize) -> std::io::Result<()> {
    use std::io::Write;
    match style % 3 {
        // Write in place.
        0 => std::fs::write(path, text),
        // Truncate, then write (the watcher may see the empty file in between).
        1 => {
            let mut f = std::fs::OpenOptions::new().write(true).truncate(true).open(path)?;
            f.flush()?;
            std::thread::sleep(Duration::from_millis(2));
            f.write_all(text.as_bytes())
        }
        // Write a temporary beside it and rename it over (vim, JetBrains, VS Code).
        _ => {
            let temp = path.with_extension("tmp");
            std::fs::write(&temp, text)?;
            std::fs::rename(&temp, path)
        }
    }
}

pub fn run_soak(args: &BenchConfig, edits: usize) -> anyhow::Result<SoakReport> {
    let started = Instant::now();
    let dir = std::env::temp_dir().join(format!("kiln-soak-{}", std::process::id()));
    let shaders = dir.join("shaders");
    std::fs::create_dir_all(&shaders)?;
    for (name, text) in crate::shaders::EMBEDDED {
        crate::atomic_file::write(&shaders.join(name), text)?;
    }
    crate::atomic_file::write(&dir.join("scene.toml"), SCENE)?;
    crate::atomic_file::write(&dir.join("ball.toml"), MATERIAL)?;
    let scene_path = dir.join("scene.toml");
    let out = dir.join("out");
    let brdf = std::fs::read_to_string(shaders.join("brdf.wgsl"))?;
    let library = ShaderLibrary::with_root(&shaders);
    let mut r = Renderer::new(GpuContext::new_headless()?, library.clone())?;
    let mut scene = Scene::load(Some(&scene_path), &[])?;
    r.render(&scene, 64, 64)?;
    let mut watcher = FileWatcher::new(&[dir.clone(), shaders.clone()], DEFAULT_DEBOUNCE, || {})?;
    let mut report = SoakReport {
        edits,
        material_edits: 0,
        shader_edits: 0,
        broken_shader_edits: 0,
        resident_after_warm_up_mib: 0.0,
        resident_at_end_mib: 0.0,
        growth: 0.0,
        live_objects_after_warm_up: Vec::new(),
        live_objects_at_end: Vec::new(),
        last_image_matches: false,
        wall_s: 0.0,
        resident_mib: Vec::new(),
    };
    let progress = super::Progress::new(edits as u64);
    for i in 0..edits {
        if i == WARM_UP.min(edits - 1) {
            report.resident_after_warm_up_mib = resident_mib().unwrap_or(f64::NAN);
            report.live_objects_after_warm_up = live_objects(&r);
        }
        // The last edit is always a good one, so the session ends on a known state.
        let last = i + 1 == edits;
        let (path, text): (PathBuf, String) = match i % 6 {
            _ if last => (shaders.join("brdf.wgsl"), brdf.clone()),
            4 => {
                report.broken_shader_edits += 1;
                (shaders.join("brdf.wgsl"), format!("{brdf}\nfn broken_{i}( {{\n"))
            }
            2 | 5 => {
                report.shader_edits += 1;
                let constant = format!("const MIN_N_DOT_V: f32 = {};", 1e-4 + (i % 97) as f64 * 1e-7);
                (shaders.join("brdf.wgsl"), brdf.replace("const MIN_N_DOT_V: f32 = 1e-4;", &constant))
            }
            _ => {
                report.material_edits += 1;
                let blue = 0.1 + (i % 40) as f64 * 0.02;
                (dir.join("ball.toml"), format!("albedo = [0.8, 0.3, {blue:.2}]\nroughness = 0.4\n"))
            }
        };
        save(&path, &text, i / 6)?;
        // Wait for the watcher; an edit that leaves the file as it was reports nothing.
        let t0 = Instant::now();
        let changed = loop {
            let changed = watcher.poll();
            if !changed.is_empty() || t0.elapsed() > Duration::from_secs(2) {
                break changed;
            }
            std::thread::sleep(Duration::from_millis(2));
        };
        // As `kiln watch` reacts: the one path every front end takes.
        let on_scene_files = OnSceneFiles::Reload { path: Some(&scene_path), overrides: &[] };
        if let SceneReaction::KeptLastGood(e) = react_to_changes(&mut r, &mut scene, &changed, on_scene_files).scene {
            log::warn!("soak: the scene kept its last good state: {e}");
        }
        let frame = r.render(&scene, 64, 64)?;
        crate::export::export_frame(&r, &scene, &frame, &out, false)?;
        if i % 50 == 0 || last {
            report.resident_mib.push((i, resident_mib().unwrap_or(f64::NAN)));
        }
        progress.step(&format!("edit {} of {edits}", i + 1));
    }
    progress.finish();
    report.resident_at_end_mib = resident_mib().unwrap_or(f64::NAN);
    report.live_objects_at_end = live_objects(&r);
    report.growth =
        (report.resident_at_end_mib - report.resident_after_warm_up_mib) / report.resident_after_warm_up_mib;
    // The last good image: what a fresh renderer makes of the same files.
    let session = crate::export::read_exr(&out.join("scene.exr")).map_err(anyhow::Error::msg)?;
    let mut fresh = Renderer::new(r.context().clone(), library)?;
    let fresh_scene = Scene::load(Some(&scene_path), &[])?;
    let frame = fresh.render(&fresh_scene, 64, 64)?;
    let fresh_dir = dir.join("fresh");
    crate::export::export_frame(&fresh, &fresh_scene, &frame, &fresh_dir, false)?;
    let reference = crate::export::read_exr(&fresh_dir.join("scene.exr")).map_err(anyhow::Error::msg)?;
    report.last_image_matches = session == reference && r.stale_shaders().is_empty();
    report.wall_s = started.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&dir);

    let md = markdown(&report, &r.context().adapter_description());
    std::fs::create_dir_all(&args.out)?;
    crate::atomic_file::write(&args.out.join("soak.md"), &md)?;
    crate::atomic_file::write(&args.out.join("soak.json"), serde_json::to_string_pretty(&report)?)?;
    println!("{md}");
    Ok(report)
}

fn markdown(r: &SoakReport, adapter: &str) -> String {
    let mut s = format!(
        "Soak measured by `kiln bench --soak` on {adapter}: {} edits ({} material, {} shader, {} broken shader; \
         saved in place, truncated then written, and renamed over, in turn), each followed by a 64×64 frame \
         and an export, in {:.0} s.\n\n| | after {WARM_UP} edits | after {} edits |\n| --- | ---: | ---: |\n\
         | resident memory, MiB | {:.1} | {:.1} ({:+.1}%) |\n",
        r.edits,
        r.material_edits,
        r.shader_edits,
        r.broken_shader_edits,
        r.wall_s,
        r.edits,
        r.resident_after_warm_up_mib,
        r.resident_at_end_mib,
        100.0 * r.growth
    );
    s.push_str(&live_object_rows(&r.live_objects_after_warm_up, &r.live_objects_at_end));
    s.push_str(&format!(
        "\nThe last good image {} a fresh renderer's image of the same files.\n",
        if r.last_image_matches { "equals" } else { "DIFFERS from" }
    ));
    s
}
