//! The workbench window (egui). The only module that knows egui.
//!
//! The renderer runs on eframe's own wgpu device; the viewport shows the `final` target at the
//! viewport's physical pixel size through `register_native_texture`. The app repaints only when
//! something changed (a parameter, the camera), so an idle workbench uses no CPU.

use std::path::PathBuf;
use std::sync::Arc;

use eframe::egui;
use glam::Vec3;

use crate::render::passes::bloom::{BloomMethod, Resolution};
use crate::render::passes::pbr_forward::BrdfModel;
use crate::render::passes::tonemap::Tonemapper;
use crate::render::{FrameReport, GpuContext, Renderer};
use crate::scene::Scene;

/// How to open the workbench.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Scene file; the built-in default scene when `None`.
    pub scene: Option<PathBuf>,
    /// Shader folder overriding ./shaders and the embedded shaders.
    pub shaders: Option<PathBuf>,
    /// Close after this many frames (smoke tests).
    pub smoke_frames: Option<u32>,
    /// With `smoke_frames`: save a screenshot of the window here before closing.
    pub screenshot: Option<PathBuf>,
    /// Hot reload: quiet time after the last file event before a change is applied.
    pub debounce: std::time::Duration,
}

/// Opens the workbench.
pub fn run(opts: Options) -> anyhow::Result<()> {
    let scene = Scene::load(opts.scene.as_deref(), &[])?;
    let mut setup = egui_wgpu::WgpuSetupCreateNew::without_display_handle();
    setup.device_descriptor = Arc::new(|adapter| wgpu::DeviceDescriptor {
        label: Some("kiln workbench"),
        required_features: adapter.features() & crate::render::context::optional_features(),
        required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
        ..Default::default()
    });
    // egui-wgpu does not honour WGPU_ADAPTER_NAME by itself.
    if let Ok(wanted) = std::env::var("WGPU_ADAPTER_NAME") {
        let wanted = wanted.to_lowercase();
        setup.native_adapter_selector = Some(Arc::new(move |adapters, _surface| {
            adapters
                .iter()
                .find(|a| a.get_info().name.to_lowercase().contains(&wanted))
                .cloned()
                .ok_or_else(|| format!("no adapter matches WGPU_ADAPTER_NAME={wanted}"))
        }));
    }
    let options = eframe::NativeOptions {
        renderer: eframe::Renderer::Wgpu,
        viewport: egui::ViewportBuilder::default().with_inner_size([1280.0, 800.0]).with_title("Kiln"),
        wgpu_options: egui_wgpu::WgpuConfiguration {
            wgpu_setup: egui_wgpu::WgpuSetup::CreateNew(setup),
            ..Default::default()
        },
        ..Default::default()
    };
    let shader_dir = opts.shaders.clone();
    let debounce = opts.debounce;
    let smoke = opts.smoke_frames.map(|frames| Smoke { frames, screenshot: opts.screenshot.clone(), requested: false });
    eframe::run_native(
        "Kiln",
        options,
        Box::new(move |cc| {
            let state = cc.wgpu_render_state.as_ref().ok_or("Kiln needs eframe's wgpu renderer")?;
            let ctx =
                GpuContext::from_parts(Arc::new(state.adapter.clone()), state.device.clone(), state.queue.clone());
            let renderer = Renderer::new(ctx, crate::cli::shader_library(shader_dir.as_ref()))?;
            let mut app = Workbench::new(scene, renderer);
            app.smoke = smoke;
            app.start_watching(&cc.egui_ctx, debounce);
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the workbench window: {e}"))
}

/// Orbit camera state derived from the scene camera.
struct Orbit {
    target: Vec3,
    distance: f32,
    yaw: f32,
    pitch: f32,
}

impl Orbit {
    fn from_scene(scene: &Scene) -> Self {
        let c = &scene.desc.camera;
        let offset = Vec3::from(c.position) - Vec3::from(c.target);
        let distance = offset.length().max(1e-3);
        Orbit {
            target: Vec3::from(c.target),
            distance,
            yaw: offset.x.atan2(offset.z),
            pitch: (offset.y / distance).clamp(-1.0, 1.0).asin(),
        }
    }

    fn position(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + self.distance * Vec3::new(sy * cp, sp, cy * cp)
    }
}

/// A smoke run: draw some frames, optionally save a screenshot, close.
struct Smoke {
    frames: u32,
    screenshot: Option<PathBuf>,
    requested: bool,
}

/// The last hot reload, for the Shaders panel.
#[derive(Default)]
struct ReloadStatus {
    watched: Vec<PathBuf>,
    last: Option<String>,
    error: Option<String>,
    /// The next frame is the first with rebuilt pipelines: its time is added to `last`.
    first_frame_pending: bool,
}

pub struct Workbench {
    smoke: Option<Smoke>,
    watcher: Option<crate::shaders::watcher::FileWatcher>,
    reload: ReloadStatus,
    scene: Scene,
    renderer: Renderer,
    orbit: Orbit,
    selected: usize,
    texture: Option<(egui::TextureId, [u32; 2])>,
    report: Option<FrameReport>,
    error: Option<String>,
    dirty: bool,
    overlay: Option<(String, f64)>,
}

impl Workbench {
    pub fn new(scene: Scene, renderer: Renderer) -> Self {
        let orbit = Orbit::from_scene(&scene);
        Workbench {
            smoke: None,
            watcher: None,
            reload: ReloadStatus::default(),
            scene,
            renderer,
            orbit,
            selected: 0,
            texture: None,
            report: None,
            error: None,
            dirty: true,
            overlay: None,
        }
    }

    /// Watches the shader folder (when shaders come from disk), the scene's folder and the
    /// folders of its materials and maps.
    fn start_watching(&mut self, ctx: &egui::Context, debounce: std::time::Duration) {
        let mut dirs: Vec<PathBuf> =
            self.renderer.shaders().root().and_then(|r| std::path::absolute(r).ok()).into_iter().collect();
        for d in self.scene.watch_dirs() {
            if !dirs.contains(&d) {
                dirs.push(d);
            }
        }
        let waker = ctx.clone();
        match crate::shaders::watcher::FileWatcher::new(&dirs, debounce, move || waker.request_repaint()) {
            Ok(w) => {
                self.watcher = Some(w);
                self.reload.watched = dirs;
            }
            Err(e) => self.reload.error = Some(e.to_string()),
        }
    }

    /// Applies file changes: shaders rebuild (keeping the last good pipelines on failure),
    /// materials and maps reload with the scene (keeping the last good scene on failure).
    fn poll_files(&mut self, ui: &egui::Ui) {
        let Some(w) = &mut self.watcher else { return };
        let changed = w.poll();
        if w.is_settling() {
            ui.ctx().request_repaint_after(std::time::Duration::from_millis(10));
        }
        if changed.is_empty() {
            return;
        }
        let started = std::time::Instant::now();
        let shaders_changed = changed.iter().any(|p| p.extension().is_some_and(|e| e == "wgsl"));
        let mut summary = Vec::new();
        if shaders_changed {
            let names: Vec<String> =
                changed.iter().filter_map(|p| p.file_name()).map(|n| n.to_string_lossy().into_owned()).collect();
            let r = self.renderer.reload_shaders_for(Some(&names));
            let detect = self
                .watcher
                .as_ref()
                .and_then(|w| w.last_batch_started())
                .map(|t| t.elapsed().as_secs_f64() * 1e3 - r.ms);
            summary.push(format!(
                "shaders: {} rebuilt, {} kept their last good version; detect {:.0} ms, validate {:.1} ms, pipelines {:.1} ms",
                r.rebuilt.len(),
                r.failed.len(),
                detect.unwrap_or(0.0),
                r.validate_ms,
                r.pipelines_ms
            ));
            self.reload.first_frame_pending = true;
        }
        let other: Vec<&PathBuf> = changed.iter().filter(|p| !p.extension().is_some_and(|e| e == "wgsl")).collect();
        if !other.is_empty() {
            for p in &other {
                self.renderer.invalidate_file(p);
            }
            let path = self.scene.source.disk_path();
            match Scene::load(path.as_deref(), &[]) {
                Ok(mut s) => {
                    // The camera stays; the files win for everything else.
                    s.desc.camera = self.scene.desc.camera.clone();
                    self.scene = s;
                    self.reload.error = None;
                    summary.push(format!("scene and materials reloaded ({} files)", other.len()));
                }
                Err(e) => {
                    self.reload.error = Some(e.to_string());
                    summary.push("the scene kept its last good state".into());
                }
            }
        }
        self.reload.last = Some(format!("{} — {:.0} ms", summary.join("; "), started.elapsed().as_secs_f64() * 1e3));
        self.dirty = true;
    }

    fn render_viewport(&mut self, frame: &mut eframe::Frame, size: [u32; 2]) {
        let Some(state) = frame.wgpu_render_state() else { return };
        self.scene.desc.camera.position = self.orbit.position().to_array();
        self.scene.desc.camera.target = self.orbit.target.to_array();
        let started = std::time::Instant::now();
        match self.renderer.render(&self.scene, size[0], size[1]) {
            Ok(f) => {
                if std::mem::take(&mut self.reload.first_frame_pending) {
                    if let Some(last) = &mut self.reload.last {
                        last.push_str(&format!(", first frame {:.0} ms", started.elapsed().as_secs_f64() * 1e3));
                    }
                }
                let view = f.target("final").expect("final").texture.create_view(&Default::default());
                let mut egui_renderer = state.renderer.write();
                match self.texture {
                    Some((id, _)) => egui_renderer.update_egui_texture_from_wgpu_texture(
                        &state.device,
                        &view,
                        wgpu::FilterMode::Nearest,
                        id,
                    ),
                    None => {
                        let id = egui_renderer.register_native_texture(&state.device, &view, wgpu::FilterMode::Nearest);
                        self.texture = Some((id, size));
                    }
                }
                if let Some(t) = &mut self.texture {
                    t.1 = size;
                }
                self.report = Some(f.report);
                self.error = None;
            }
            // Keep showing the last good frame; say what went wrong.
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    fn toggle(&mut self, ui: &egui::Ui, what: &str, on: bool) {
        self.overlay = Some((format!("{what}: {}", if on { "on" } else { "off" }), ui.input(|i| i.time) + 1.5));
        self.dirty = true;
    }

    fn keys(&mut self, ui: &egui::Ui) {
        if ui.ctx().egui_wants_keyboard_input() {
            return;
        }
        let pressed = |k| ui.input(|i| i.key_pressed(k));
        if pressed(egui::Key::Num1) {
            self.scene.desc.post.hdr = !self.scene.desc.post.hdr;
            let on = self.scene.desc.post.hdr;
            self.toggle(ui, "HDR", on);
        }
        if pressed(egui::Key::Num2) {
            let b = &mut self.scene.desc.post.bloom;
            b.enabled = !b.enabled;
            let on = b.enabled;
            self.toggle(ui, "bloom", on);
        }
        if pressed(egui::Key::Num5) {
            let s = &mut self.scene.desc.post.shafts;
            s.enabled = !s.enabled;
            let on = s.enabled;
            self.toggle(ui, "sun shafts", on);
        }
        for (key, roughness) in [(egui::Key::Num3, true), (egui::Key::Num4, false)] {
            if pressed(key) {
                if let Some(o) = self.scene.objects.get_mut(self.selected) {
                    let d = &mut o.material.desc;
                    let flag = if roughness { &mut d.use_roughness_map } else { &mut d.use_metallic_map };
                    let on = !flag.unwrap_or(true);
                    *flag = Some(on);
                    if let Ok(m) = d.resolve(&o.material.name, &o.material.base) {
                        o.material = m;
                    }
                    self.toggle(ui, if roughness { "roughness map" } else { "metallic map" }, on);
                }
            }
        }
        // WASD moves the orbit target in the view plane; Q/E down and up; Shift is faster.
        let dt = ui.input(|i| i.stable_dt).min(0.1);
        let speed = if ui.input(|i| i.modifiers.shift) { 4.0 } else { 1.0 } * self.orbit.distance * dt;
        let forward = (self.orbit.target - self.orbit.position()).normalize_or_zero();
        let right = forward.cross(Vec3::Y).normalize_or_zero();
        let mut moved = Vec3::ZERO;
        for (k, dir) in [
            (egui::Key::W, forward),
            (egui::Key::S, -forward),
            (egui::Key::D, right),
            (egui::Key::A, -right),
            (egui::Key::E, Vec3::Y),
            (egui::Key::Q, -Vec3::Y),
        ] {
            if ui.input(|i| i.key_down(k)) {
                moved += dir;
            }
        }
        if moved != Vec3::ZERO {
            self.orbit.target += moved * speed;
            self.dirty = true;
            ui.ctx().request_repaint();
        }
    }

    fn side_panel(&mut self, ui: &mut egui::Ui) {
        let mut changed = false;
        ui.heading("Post");
        let post = &mut self.scene.desc.post;
        changed |= ui.checkbox(&mut post.hdr, "HDR (1)").changed();
        changed |= ui.add(egui::Slider::new(&mut post.exposure_ev, -10.0..=10.0).text("exposure (EV)")).changed();
        egui::ComboBox::from_label("tone mapper").selected_text(format!("{:?}", post.tonemap)).show_ui(ui, |ui| {
            for t in Tonemapper::ALL {
                changed |= ui.selectable_value(&mut post.tonemap, t, format!("{t:?}")).changed();
            }
        });
        let resolution_combo = |ui: &mut egui::Ui, id: &str, value: &mut Resolution| {
            let mut changed = false;
            egui::ComboBox::from_id_salt(id).selected_text(format!("{value:?}")).show_ui(ui, |ui| {
                for r in [Resolution::Full, Resolution::Half, Resolution::Quarter] {
                    changed |= ui.selectable_value(value, r, format!("{r:?}")).changed();
                }
            });
            changed
        };
        ui.collapsing("Bloom (2)", |ui| {
            let b = &mut post.bloom;
            changed |= ui.checkbox(&mut b.enabled, "enabled").changed();
            egui::ComboBox::from_label("method").selected_text(format!("{:?}", b.method)).show_ui(ui, |ui| {
                for m in [BloomMethod::Gaussian, BloomMethod::Pyramid] {
                    changed |= ui.selectable_value(&mut b.method, m, format!("{m:?}")).changed();
                }
            });
            changed |= ui
                .add(egui::Slider::new(&mut b.threshold, 0.0..=10.0).text("threshold"))
                .on_hover_text("max channel after exposure")
                .changed();
            changed |= ui
                .add(egui::Slider::new(&mut b.knee, 0.0..=2.0).text("knee"))
                .on_hover_text("0 is the seed's hard step")
                .changed();
            changed |= ui.add(egui::Slider::new(&mut b.blur_passes, 0..=32).text("blur passes (H+V)")).changed();
            changed |= ui.add(egui::Slider::new(&mut b.levels, 1..=10).text("pyramid levels")).changed();
            changed |= ui.add(egui::Slider::new(&mut b.intensity, 0.0..=4.0).text("intensity")).changed();
            changed |= resolution_combo(ui, "bloom_resolution", &mut b.resolution);
        });
        ui.collapsing("Sun shafts (5)", |ui| {
            let s = &mut post.shafts;
            changed |= ui.checkbox(&mut s.enabled, "enabled").changed();
            changed |= ui.add(egui::Slider::new(&mut s.samples, 1..=256).text("samples")).changed();
            changed |= ui
                .add(egui::Slider::new(&mut s.density, 0.0..=2.0).text("density"))
                .on_hover_text("fraction of the way to the light")
                .changed();
            changed |= ui.add(egui::Slider::new(&mut s.weight, 0.0..=1.0).text("weight")).changed();
            changed |=
                ui.add(egui::Slider::new(&mut s.decay, 0.8..=1.0).text("decay")).on_hover_text("per sample").changed();
            changed |= ui.add(egui::Slider::new(&mut s.exposure, 0.0..=2.0).text("exposure")).changed();
            changed |= ui.checkbox(&mut s.jitter, "jitter").changed();
            changed |= resolution_combo(ui, "shafts_resolution", &mut s.resolution);
        });
        ui.separator();
        ui.heading("Lighting");
        let r = &mut self.scene.desc.render;
        egui::ComboBox::from_label("BRDF").selected_text(format!("{:?}", r.brdf)).show_ui(ui, |ui| {
            for m in BrdfModel::ALL {
                changed |= ui.selectable_value(&mut r.brdf, m, format!("{m:?}")).changed();
            }
        });
        let mut msaa4 = r.msaa == 4;
        if ui.checkbox(&mut msaa4, "4× MSAA").changed() {
            r.msaa = if msaa4 { 4 } else { 1 };
            changed = true;
        }
        ui.separator();
        ui.heading("Material");
        egui::ComboBox::from_label("object")
            .selected_text(self.scene.objects.get(self.selected).map(|o| o.name.clone()).unwrap_or_default())
            .show_ui(ui, |ui| {
                for (i, o) in self.scene.objects.iter().enumerate() {
                    ui.selectable_value(&mut self.selected, i, &o.name);
                }
            });
        if let Some(o) = self.scene.objects.get_mut(self.selected) {
            let m = &mut o.material;
            ui.label(format!("material: {}", m.name));
            changed |= ui.color_edit_button_rgb(&mut m.albedo).changed();
            changed |= ui.add(egui::Slider::new(&mut m.roughness, 0.0..=1.0).text("roughness (perceptual)")).changed();
            changed |= ui.add(egui::Slider::new(&mut m.metallic, 0.0..=1.0).text("metallic")).changed();
            for (slot, path) in &m.maps {
                ui.small(format!("{}: {}", slot.key(), path.display_path().display()));
            }
        }
        ui.separator();
        if let Some(r) = &self.report {
            ui.heading("Frame");
            ui.small(&r.adapter);
            ui.small(format!(
                "{}×{} px, {:.1} MiB of targets",
                r.width,
                r.height,
                r.total_target_bytes as f64 / 1048576.0
            ));
            for p in &r.passes {
                match &p.reason {
                    Some(why) => ui.small(format!("{}: skipped, {why}", p.name)),
                    None => {
                        let gpu = p.gpu_ms.map(|g| format!("{g:.2} ms GPU · ")).unwrap_or_default();
                        ui.small(format!("{}: {gpu}{:.2} ms CPU", p.name, p.cpu_ms))
                    }
                };
            }
        }
        if let Some(e) = &self.error {
            ui.colored_label(egui::Color32::LIGHT_RED, e);
        }
        ui.separator();
        ui.heading("Files");
        for d in &self.reload.watched {
            ui.small(format!("watching {}", d.display()));
        }
        if let Some(last) = &self.reload.last {
            ui.small(last);
        }
        if let Some(e) = &self.reload.error {
            ui.colored_label(egui::Color32::LIGHT_RED, e);
        }
        for s in self.renderer.stale_shaders() {
            ui.colored_label(egui::Color32::YELLOW, format!("{} is stale (last good pipeline in use):", s.pass));
            ui.label(egui::RichText::new(&s.message).monospace().small());
        }
        if ui.button("Reload shaders").clicked() {
            self.renderer.reload_shaders();
            changed = true;
        }
        if changed {
            self.dirty = true;
        }
    }
}

impl eframe::App for Workbench {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        self.poll_files(ui);
        self.keys(ui);
        egui::Panel::right("controls").default_size(300.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| self.side_panel(ui));
        });
        egui::CentralPanel::default().show(ui, |ui| {
            let avail = ui.available_size();
            let ppp = ui.ctx().pixels_per_point();
            let size = [(avail.x * ppp).round().max(1.0) as u32, (avail.y * ppp).round().max(1.0) as u32];
            if self.dirty || self.texture.map(|t| t.1) != Some(size) {
                self.render_viewport(frame, size);
                self.dirty = false;
            }
            if let Some((id, _)) = self.texture {
                let response =
                    ui.add(egui::Image::new(egui::load::SizedTexture::new(id, avail)).sense(egui::Sense::drag()));
                if response.dragged_by(egui::PointerButton::Primary) {
                    let d = response.drag_delta();
                    self.orbit.yaw -= d.x * 0.01;
                    self.orbit.pitch = (self.orbit.pitch + d.y * 0.01).clamp(-1.5, 1.5);
                    self.dirty = true;
                }
                let scroll = ui.input(|i| i.smooth_scroll_delta.y);
                if response.hovered() && scroll != 0.0 {
                    self.orbit.distance = (self.orbit.distance * (1.0 - scroll * 0.002)).clamp(0.05, 1e4);
                    self.dirty = true;
                }
                if let Some((text, until)) = &self.overlay {
                    if ui.input(|i| i.time) < *until {
                        ui.put(
                            egui::Rect::from_min_size(
                                response.rect.min + egui::vec2(12.0, 12.0),
                                egui::vec2(240.0, 24.0),
                            ),
                            egui::Label::new(egui::RichText::new(text).strong().color(egui::Color32::WHITE)),
                        );
                        ui.ctx().request_repaint_after(std::time::Duration::from_millis(200));
                    }
                }
            }
        });
        if self.dirty {
            ui.ctx().request_repaint();
        }
        self.smoke_step(ui);
    }
}

impl Workbench {
    fn smoke_step(&mut self, ui: &egui::Ui) {
        let Some(smoke) = &mut self.smoke else { return };
        ui.ctx().request_repaint();
        if smoke.frames > 0 {
            smoke.frames -= 1;
            return;
        }
        if smoke.requested {
            return;
        }
        smoke.requested = true;
        let ctx = ui.ctx().clone();
        match smoke.screenshot.clone() {
            Some(path) => ui.ctx().request_screenshot(move |image| {
                let [w, h] = image.size;
                let bytes: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
                match image::RgbaImage::from_raw(w as u32, h as u32, bytes).map(|img| img.save(&path)) {
                    Some(Ok(())) => {}
                    Some(Err(e)) => log::error!("{}: {e}", path.display()),
                    None => log::error!("screenshot has an unexpected size {w}x{h}"),
                }
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }),
            None => ctx.send_viewport_cmd(egui::ViewportCommand::Close),
        }
    }
}
