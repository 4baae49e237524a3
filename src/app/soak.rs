//! `kiln bench --soak`, the workbench half: the workbench under parameter edits and scene reloads,
//! as a user drives it, and what that costs in memory.
//!
//! The workbench draws itself into a headless egui context on its own wgpu device, as eframe
//! drives it in a window: each UI pass runs `Workbench::draw`, and its output is tessellated and
//! painted by egui-wgpu into an offscreen target, with the viewport's frame registered as a native
//! texture. Each parameter edit sets a value the way a panel does (the selected material's
//! roughness, metallic and albedo, the exposure, bloom) and marks the document changed; every
//! tenth step the scene file is rewritten and opened again. Resident memory and wgpu's live
//! objects are read after [`WARM_UP`] edits and at the end. `tests/workbench_soak.rs` runs a
//! shorter session through egui_kittest and holds it to the same bounds.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use eframe::egui;
use serde::Serialize;

use super::Workbench;
use crate::bench::soak::{live_objects, resident_mib};
use crate::render::{GpuContext, Renderer};
use crate::scene::Scene;

/// Edits after which memory is taken as the baseline.
pub const WARM_UP: usize = 50;

/// The session's scene: two spheres with their own materials on a plane, bloom on.
pub const SCENE: &str = r#"
[camera]
position = [0.0, 0.6, 3.5]
target = [0.0, 0.0, 0.0]

[[lights]]
position = [1.5, 2.0, 2.0]
intensity = 25.0

[[objects]]
name = "left"
mesh = "sphere"
translation = [-0.6, 0.0, 0.0]
scale = 0.5
material = { albedo = [0.8, 0.2, 0.1], roughness = 0.4 }

[[objects]]
name = "right"
mesh = "sphere"
translation = [0.6, 0.0, 0.0]
scale = 0.5
material = { albedo = [0.9, 0.9, 0.9], roughness = 0.2, metallic = 1.0 }

[[objects]]
mesh = "plane"
translation = [0.0, -0.5, 0.0]
scale = 4.0

[post.bloom]
enabled = true
"#;

#[derive(Debug, Clone, Serialize)]
pub struct WorkbenchSoakReport {
    pub param_edits: usize,
    pub scene_reloads: usize,
    pub frames_rendered: u64,
    pub resident_after_warm_up_mib: f64,
    pub resident_at_end_mib: f64,
    /// (end − after warm-up) / after warm-up.
    pub growth: f64,
    pub live_objects_after_warm_up: Vec<(String, isize)>,
    pub live_objects_at_end: Vec<(String, isize)>,
    pub wall_s: f64,
    /// Resident memory every 100 steps, MiB.
    pub resident_mib: Vec<(usize, f64)>,
    pub adapter: String,
}

/// Parameter edit number `i`, made the way the panels make one.
pub fn edit(app: &mut Workbench, i: usize) {
    let k = i % app.scene.objects.len().max(1);
    app.selected = k;
    let t = (i % 37) as f32 / 36.0;
    match i % 5 {
        0 => app.scene.objects[k].material.roughness = 0.05 + 0.9 * t,
        1 => app.scene.objects[k].material.metallic = if i.is_multiple_of(2) { 0.0 } else { 1.0 },
        2 => app.scene.objects[k].material.albedo = [0.2 + 0.7 * t, 0.4, 0.9 - 0.6 * t],
        3 => app.scene.desc.post.exposure_ev = -1.0 + 2.0 * t,
        _ => app.scene.desc.post.bloom.intensity = 0.02 + 0.2 * t,
    }
    super::document::sync_material_desc(&mut app.scene.objects[k].material);
    app.edited();
}

/// Rewrites the scene file at `path` (reload number `i`) and opens it again.
pub fn reload(app: &mut Workbench, ctx: &egui::Context, path: &Path, i: usize) -> std::io::Result<()> {
    let roughness = 0.1 + (i % 9) as f32 * 0.1;
    crate::atomic_file::write(path, SCENE.replace("roughness = 0.4", &format!("roughness = {roughness:.1}")))
        .map_err(|e| e.source)?;
    app.open(ctx, path);
    Ok(())
}

/// A headless stand-in for eframe: one egui context and egui-wgpu painting into a target.
struct HeadlessUi {
    ctx: egui::Context,
    state: egui_wgpu::RenderState,
    target: wgpu::Texture,
    size: [u32; 2],
}

impl HeadlessUi {
    fn new(gpu: &GpuContext, size: [u32; 2]) -> Self {
        let format = wgpu::TextureFormat::Rgba8Unorm;
        let renderer = egui_wgpu::Renderer::new(&gpu.device, format, egui_wgpu::RendererOptions::default());
        let state = egui_wgpu::RenderState {
            adapter: (*gpu.adapter).clone(),
            available_adapters: vec![(*gpu.adapter).clone()],
            // Only surfaces are made from it, and the soak has none; the adapter's API alone.
            instance: {
                let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
                desc.backends = gpu.adapter_info.backend.into();
                wgpu::Instance::new(desc)
            },
            device: gpu.device.clone(),
            queue: gpu.queue.clone(),
            target_format: format,
            renderer: Arc::new(egui::mutex::RwLock::new(renderer)),
        };
        let target = gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("soak::window"),
            size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        HeadlessUi { ctx: egui::Context::default(), state, target, size }
    }

    /// One UI pass of `app`, painted.
    fn frame(&mut self, app: &mut Workbench) {
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(self.size[0] as f32, self.size[1] as f32),
            )),
            ..Default::default()
        };
        let state = self.state.clone();
        let mut output = self.ctx.run_ui(input, |ui| app.draw(ui, Some(&state)));
        let mut textures = std::mem::take(&mut output.textures_delta);
        let ppp = output.pixels_per_point;
        let jobs = self.ctx.tessellate(output.shapes, ppp);
        let screen = egui_wgpu::ScreenDescriptor { size_in_pixels: self.size, pixels_per_point: ppp };
        let (device, queue) = (&self.state.device, &self.state.queue);
        let mut renderer = self.state.renderer.write();
        for (id, deltas) in &textures.set {
            for delta in deltas {
                renderer.update_texture(device, queue, *id, delta);
            }
        }
        let mut encoder = device.create_command_encoder(&Default::default());
        let extra = renderer.update_buffers(device, queue, &mut encoder, &jobs, &screen);
        let view = self.target.create_view(&Default::default());
        {
            let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("soak::egui"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                ..Default::default()
            });
            renderer.render(&mut pass.forget_lifetime(), &jobs, &screen);
        }
        queue.submit(extra.into_iter().chain([encoder.finish()]));
        for id in &textures.free {
            renderer.free_texture(id);
        }
        textures.clear();
        let _ = device.poll(wgpu::PollType::wait_indefinitely());
    }
}

/// Runs `edits` parameter edits with a scene reload after every tenth, a UI pass after each.
pub fn run(edits: usize) -> anyhow::Result<WorkbenchSoakReport> {
    let started = Instant::now();
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("scene.toml");
    crate::atomic_file::write(&path, SCENE).map_err(|e| e.source)?;
    let gpu = GpuContext::new_headless()?;
    let renderer = Renderer::new(gpu.clone(), crate::shaders::ShaderLibrary::embedded())?;
    let scene = Scene::load(Some(&path), &[])?;
    let mut app = Workbench::new(scene, Some(path.clone()), renderer);
    let mut ui = HeadlessUi::new(&gpu, [900, 640]);
    for _ in 0..3 {
        ui.frame(&mut app);
    }
    let mut report = WorkbenchSoakReport {
        param_edits: 0,
        scene_reloads: 0,
        frames_rendered: 0,
        resident_after_warm_up_mib: 0.0,
        resident_at_end_mib: 0.0,
        growth: 0.0,
        live_objects_after_warm_up: Vec::new(),
        live_objects_at_end: Vec::new(),
        wall_s: 0.0,
        resident_mib: Vec::new(),
        adapter: gpu.adapter_description(),
    };
    let progress = crate::bench::Progress::new(edits as u64);
    for i in 0..edits {
        if i == WARM_UP.min(edits.saturating_sub(1)) {
            report.resident_after_warm_up_mib = resident_mib().unwrap_or(f64::NAN);
            report.live_objects_after_warm_up = live_objects(app.renderer());
        }
        edit(&mut app, i);
        report.param_edits += 1;
        ui.frame(&mut app);
        if i % 10 == 9 {
            reload(&mut app, &ui.ctx.clone(), &path, i / 10)?;
            report.scene_reloads += 1;
            ui.frame(&mut app);
        }
        if i % 100 == 0 {
            report.resident_mib.push((i, resident_mib().unwrap_or(f64::NAN)));
        }
        progress.step(&format!("workbench edit {} of {edits}", i + 1));
    }
    progress.finish();
    if let Some(e) = app.file_error() {
        anyhow::bail!("the soak's scene reload failed: {e}");
    }
    report.frames_rendered = app.frames_rendered();
    report.resident_at_end_mib = resident_mib().unwrap_or(f64::NAN);
    report.live_objects_at_end = live_objects(app.renderer());
    report.growth =
        (report.resident_at_end_mib - report.resident_after_warm_up_mib) / report.resident_after_warm_up_mib;
    report.wall_s = started.elapsed().as_secs_f64();
    Ok(report)
}

/// The report as the Markdown `kiln bench --soak` prints and writes.
pub fn markdown(r: &WorkbenchSoakReport) -> String {
    let mut s = format!(
        "Workbench soak measured by `kiln bench --soak` on {}: {} parameter edits and {} scene reloads, each \
         followed by a UI pass painted at 900×640 ({} viewport renders), in {:.0} s.\n\n\
         | | after {WARM_UP} edits | after {} edits |\n| --- | ---: | ---: |\n\
         | resident memory, MiB | {:.1} | {:.1} ({:+.1}%) |\n",
        r.adapter,
        r.param_edits,
        r.scene_reloads,
        r.frames_rendered,
        r.wall_s,
        r.param_edits,
        r.resident_after_warm_up_mib,
        r.resident_at_end_mib,
        100.0 * r.growth
    );
    s.push_str(&crate::bench::soak::live_object_rows(&r.live_objects_after_warm_up, &r.live_objects_at_end));
    s
}
