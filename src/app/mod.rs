//! The workbench window (egui). The only module that knows egui.
//!
//! The renderer runs on eframe's own wgpu device; the viewport shows the `final` target (or the
//! inspector's view of any other target) at the viewport's physical pixel size through
//! `register_native_texture`. The app repaints only when something changed (a parameter, the
//! camera, a file, an export in flight), so an idle workbench uses no CPU; "continuous" repaints
//! every frame for timing.
//!
//! [`Workbench`] holds all state and draws itself into any `egui::Ui`, so tests drive it with
//! egui_kittest exactly as eframe does.

pub mod camera;
pub mod compare;
pub mod crash;
pub mod document;
pub mod export;
pub mod files;
pub mod inspector;
pub mod model_material;
pub mod picking;
pub mod recovery;
pub mod undo;

mod actions;
mod history;
mod input;

mod panels;
pub mod settings_ui;
pub mod soak;
mod viewport;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use eframe::egui;

use crate::render::{Frame, GpuContext, Renderer};
use crate::scene::{CameraDesc, MeshRef, Scene};
use crate::settings::DebugView;
use camera::Orbit;
use document::Params;
use undo::UndoStack;

/// How to open the workbench.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Scene file; the built-in default scene when `None`.
    pub scene: Option<PathBuf>,
    /// Shader folder overriding ./shaders and the embedded shaders.
    pub shaders: Option<PathBuf>,
    /// Close after this many frames have been drawn (screenshots, smoke tests).
    pub exit_after_frames: Option<u32>,
    /// Save a screenshot of the whole window here when `exit_after_frames` is reached.
    pub screenshot: Option<PathBuf>,
    /// Hot reload: quiet time after the last file event before a change is applied.
    pub debounce: std::time::Duration,
}

/// Frames drawn before a screenshot when `--screenshot` is given without `--exit-after-frames`:
/// the first frame lays the panels out, the second shows the rendered viewport in them.
pub const DEFAULT_SCREENSHOT_FRAMES: u32 = 3;

/// Opens the workbench.
pub fn run(opts: Options) -> anyhow::Result<()> {
    crash::install_panic_hook();
    let scene = Scene::load(opts.scene.as_deref(), &[])?;
    let mut setup = egui_wgpu::WgpuSetupCreateNew::without_display_handle();
    setup.device_descriptor = Arc::new(|adapter| wgpu::DeviceDescriptor {
        label: Some("kiln workbench"),
        required_features: crate::render::adapters::device_features(adapter),
        required_limits: crate::render::bindings::required_limits(&adapter.limits()),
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
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1280.0, 800.0])
            .with_title("Kiln")
            .with_drag_and_drop(true),
        wgpu_options: egui_wgpu::WgpuConfiguration {
            wgpu_setup: egui_wgpu::WgpuSetup::CreateNew(setup),
            ..Default::default()
        },
        ..Default::default()
    };
    let shader_dir = opts.shaders.clone();
    let debounce = opts.debounce;
    let frames = opts.exit_after_frames.or(opts.screenshot.as_ref().map(|_| DEFAULT_SCREENSHOT_FRAMES));
    let exit = frames.map(|frames| ExitAfter { frames, screenshot: opts.screenshot.clone(), requested: false });
    let path = opts.scene.clone();
    eframe::run_native(
        "Kiln",
        options,
        Box::new(move |cc| {
            let mut app = Workbench::from_creation_context(
                cc,
                scene,
                path,
                crate::shaders::ShaderLibrary::from_dir_or_cwd(shader_dir.as_deref()),
            )?;
            app.exit_after = exit;
            if let Some(dir) = recovery::default_dir() {
                app.enable_recovery(dir);
            }
            app.start_watching(&cc.egui_ctx, debounce);
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the workbench window: {e}"))
}

/// Draw some frames, optionally save a screenshot, close.
struct ExitAfter {
    frames: u32,
    screenshot: Option<PathBuf>,
    requested: bool,
}

/// The last hot reload, for the Shaders panel.
#[derive(Default)]
struct ReloadStatus {
    last: Option<String>,
    error: Option<String>,
    /// The next frame is the first with rebuilt pipelines: its time is added to `last`.
    first_frame_pending: bool,
}

/// The export panel's fields and the export in flight.
struct ExportPanel {
    width: u32,
    height: u32,
    dir: String,
    all_buffers: bool,
    job: Option<export::ExportJob>,
    /// A previous export's renderer, reused until shaders reload.
    renderer: Option<Renderer>,
    status: Option<Result<String, String>>,
}

/// The viewport's texture and the frame it shows.
#[derive(Default)]
struct ViewportState {
    texture: Option<(egui::TextureId, [u32; 2])>,
    frame: Option<Frame>,
    /// Counts rendered frames, so the inspector knows when its readback is stale.
    frame_id: u64,
    error: Option<String>,
    /// Where the viewport image was drawn, in points.
    rect: Option<egui::Rect>,
    /// The last error wgpu raised outside an error scope.
    gpu_error: Option<String>,
}

/// The workbench: every piece of state the window shows, independent of eframe.
pub struct Workbench {
    pub scene: Scene,
    renderer: Renderer,
    pub orbit: Orbit,
    /// The camera as loaded or saved: what "reset camera" returns to.
    home: CameraDesc,
    /// The object whose material the Material panel edits.
    pub selected: usize,
    /// For a glTF object drawn with its model's materials: the glTF material (by index) the
    /// Material panel edits, chosen by clicking a part or in the Scene panel.
    pub selected_material: Option<usize>,
    /// The glTF material whose primitives the viewport tints, and until when (UI time, s): a
    /// moment after a selection, or while its row in the Scene panel is hovered.
    highlight: Option<(usize, usize, f64)>,
    /// The path field of "apply to all parts".
    all_parts_field: String,
    /// The path field of "Export model", and what the last export did.
    model_export_field: String,
    model_export_status: Option<Result<String, String>>,
    /// The file the scene was loaded from or saved to.
    path: Option<PathBuf>,
    /// What was last loaded or saved, to mark unsaved changes.
    saved: (Params, Orbit),
    undo: UndoStack<Params>,
    viewport: ViewportState,
    pub inspector: inspector::Inspector,
    /// A reference frame or bundle against the live frame.
    pub compare: compare::CompareState,
    export: ExportPanel,
    /// The path field of the File panel (open / save as).
    path_field: String,
    /// A load or save problem, shown until the next success.
    file_error: Option<String>,
    reload: ReloadStatus,
    watcher: Option<crate::shaders::watcher::FileWatcher>,
    /// Hot reload's debounce, kept for the watcher of a scene opened later.
    debounce: std::time::Duration,
    exit_after: Option<ExitAfter>,
    /// Re-render and repaint every frame (for timing).
    pub continuous: bool,
    /// Frame time, per-pass times, resolution and adapter over the viewport.
    pub hud: bool,
    dirty: bool,
    overlay: Option<(String, f64)>,
    title: String,
    /// UI passes drawn, for the HUD and tests.
    pub frames_drawn: u64,
    /// The material lint of the scene as loaded (maps are read to compute it, so it is refreshed
    /// when the scene or its files change, never per frame).
    /// Keyed by the part each warning concerns, so that two materials of one name keep their own.
    pub lint: Vec<(crate::scene::MaterialPart, crate::material::lint::MaterialWarning)>,
    /// The recovery copy of unsaved edits (off until [`Workbench::enable_recovery`]).
    recovery: Option<recovery::Recovery>,
    /// Copies a crashed session left, offered at start.
    pending_recovery: Vec<recovery::FoundCopy>,
    /// The scene and material files as Kiln last read or wrote them.
    disk: files::DiskState,
    /// A question waiting on the user (a file changed on disk, a save to confirm).
    prompt: Option<files::Prompt>,
    /// Material files merged from disk with edits of the workbench kept.
    material_notices: Vec<files::MaterialNotice>,
    /// What the last save wrote.
    save_status: Option<String>,
    /// The files Save would write, as the File panel lists them (refreshed after each edit).
    save_list: Vec<PathBuf>,
    save_list_stale: bool,
    /// The path field of "Save material as…".
    material_as_field: String,
}

impl Workbench {
    /// A workbench on `renderer`'s device.
    pub fn new(scene: Scene, path: Option<PathBuf>, renderer: Renderer) -> Self {
        let path_field = match &path {
            // A model's scene saves beside it as TOML, never over the model.
            Some(p) if crate::scene::is_model_path(p) => p.with_extension("toml").display().to_string(),
            Some(p) => p.display().to_string(),
            None => "scene.toml".into(),
        };
        // A model opened on its own is no scene file: the document has none until it is saved.
        let path = path.filter(|p| !crate::scene::is_model_path(p));
        let orbit = Orbit::from_camera(&scene.desc.camera);
        let saved = (Params::of(&scene), orbit);
        let (width, height) = (scene.desc.render.width, scene.desc.render.height);
        let lint = scene.material_warnings_by_part();
        let disk = files::DiskState::of(&scene);
        Workbench {
            lint,
            disk,
            prompt: None,
            material_notices: Vec::new(),
            save_status: None,
            save_list: Vec::new(),
            save_list_stale: true,
            material_as_field: String::new(),
            undo: UndoStack::new(saved.0.clone(), 200),
            home: scene.desc.camera.clone(),
            path_field,
            scene,
            renderer,
            orbit,
            selected: 0,
            selected_material: None,
            highlight: None,
            all_parts_field: String::new(),
            model_export_field: "model.glb".into(),
            model_export_status: None,
            path,
            saved,
            viewport: ViewportState::default(),
            inspector: inspector::Inspector::default(),
            compare: compare::CompareState::default(),
            export: ExportPanel {
                width,
                height,
                dir: "kiln-export".into(),
                all_buffers: true,
                job: None,
                renderer: None,
                status: None,
            },
            file_error: None,
            reload: ReloadStatus::default(),
            watcher: None,
            debounce: crate::shaders::watcher::DEFAULT_DEBOUNCE,
            exit_after: None,
            continuous: false,
            hud: false,
            dirty: true,
            overlay: None,
            title: String::new(),
            frames_drawn: 0,
            recovery: None,
            pending_recovery: Vec::new(),
        }
    }

    /// Why the window's GPU device was lost, once it has been.
    pub fn device_lost(&self) -> Option<String> {
        self.renderer.context().lost_reason()
    }

    /// A workbench on eframe's own wgpu device (a window, or egui_kittest's wgpu harness).
    pub fn from_creation_context(
        cc: &eframe::CreationContext<'_>,
        scene: Scene,
        path: Option<PathBuf>,
        shaders: crate::shaders::ShaderLibrary,
    ) -> Result<Self, Box<dyn std::error::Error + Send + Sync>> {
        let state = cc.wgpu_render_state.as_ref().ok_or("Kiln needs eframe's wgpu renderer")?;
        let ctx = GpuContext::from_parts(Arc::new(state.adapter.clone()), state.device.clone(), state.queue.clone());
        let renderer = Renderer::new(ctx, shaders)?;
        Ok(Workbench::new(scene, path, renderer))
    }

    pub fn renderer(&self) -> &Renderer {
        &self.renderer
    }

    /// The frame the viewport shows.
    pub fn frame(&self) -> Option<&Frame> {
        self.viewport.frame.as_ref()
    }

    /// Why the last render failed (the viewport keeps the last good frame), if it did.
    pub fn render_error(&self) -> Option<&str> {
        self.viewport.error.as_deref()
    }

    /// Where the viewport image was last drawn, in points.
    pub fn viewport_rect(&self) -> Option<egui::Rect> {
        self.viewport.rect
    }

    /// The last load or save problem, shown in the menu bar.
    pub fn file_error(&self) -> Option<&str> {
        self.file_error.as_deref()
    }

    /// How many frames have been rendered.
    pub fn frames_rendered(&self) -> u64 {
        self.viewport.frame_id
    }

    /// Draws the whole workbench into `ui`, rendering the viewport with `frame`'s wgpu state.
    pub fn draw(&mut self, ui: &mut egui::Ui, wgpu: Option<&egui_wgpu::RenderState>) {
        self.frames_drawn += 1;
        self.poll_files(ui);
        self.poll_export(ui);
        self.keys(ui);
        egui::Panel::top("menu").show(ui, |ui| self.menu_bar(ui));
        egui::Panel::right("controls").default_size(320.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| self.side_panel(ui));
        });
        // After the panels: a texture slot may have taken a dropped image.
        self.dropped_files(ui);
        self.share_material_file_edits();
        self.prompt_window(ui);
        egui::CentralPanel::default().show(ui, |ui| self.viewport(ui, wgpu));
        // One undo step per settled edit: a slider drag records when the button is released, a
        // typed value when its field loses focus.
        let editing = ui.input(|i| i.pointer.any_down()) || ui.ctx().egui_wants_keyboard_input();
        self.recovery_window(ui);
        // One snapshot a frame serves the undo stack, the recovery copy and the title.
        let params = Params::of(&self.scene);
        let stepped = self.undo.observe(&params, editing);
        if stepped {
            self.relint_selected_model_material();
            // A dropped texture or a newly named file is watched from now on.
            self.watch_dependencies();
        }
        let unsaved = params != self.saved.0 || self.orbit != self.saved.1;
        // Only shown while there are unsaved edits: it reads the files, so not every frame.
        if unsaved && (stepped || self.save_list_stale) && !editing {
            self.save_list = self.files_to_save();
            self.save_list_stale = false;
        }
        self.recovery_step(stepped, unsaved);
        if self.continuous {
            // User shaders see the time pass (render.time, wrapped within its valid range).
            let t = self.scene.desc.render.time + ui.input(|i| i.stable_dt);
            self.scene.desc.render.time = if t > 1e6 { 0.0 } else { t };
        }
        if self.dirty || self.continuous {
            ui.ctx().request_repaint();
        }
        let title = self.title_with(unsaved);
        if title != self.title {
            ui.ctx().send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.title = title;
        }
        self.exit_step(ui);
    }

    fn exit_step(&mut self, ui: &egui::Ui) {
        let Some(exit) = &mut self.exit_after else { return };
        ui.ctx().request_repaint();
        // Count only frames that show a rendered viewport.
        if self.viewport.texture.is_some() && exit.frames > 0 {
            exit.frames -= 1;
            return;
        }
        if exit.frames > 0 || exit.requested {
            return;
        }
        exit.requested = true;
        let ctx = ui.ctx().clone();
        match exit.screenshot.clone() {
            Some(path) => {
                // Which device drew it: a screenshot names its adapter, as a render's report does.
                let adapter = self.renderer.context().adapter_description();
                ui.ctx().request_screenshot(move |image| {
                    let [w, h] = image.size;
                    let bytes: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
                    let save = |img: image::RgbaImage| crate::export::write_png_rgba8(&path, &img);
                    match image::RgbaImage::from_raw(w as u32, h as u32, bytes).map(save) {
                        Some(Ok(())) => {
                            eprintln!("saved a {w}x{h} screenshot to {} (drawn on {adapter})", path.display())
                        }
                        Some(Err(e)) => eprintln!("error: {}: {e}", path.display()),
                        None => eprintln!("error: the screenshot has an unexpected size {w}x{h}"),
                    }
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                })
            }
            None => ctx.send_viewport_cmd(egui::ViewportCommand::Close),
        }
    }
}

impl eframe::App for Workbench {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let state = frame.wgpu_render_state().cloned();
        self.draw(ui, state.as_ref());
    }

    fn on_exit(&mut self) {
        // An export in flight finishes writing rather than leaving half a bundle.
        if let Some(job) = self.export.job.take() {
            let _ = job.wait();
        }
        // Closing the window is leaving: only a crash, or a lost device, leaves a recovery copy.
        let keep = self.renderer.context().lost_reason().is_some() && self.unsaved();
        if let Some(r) = &mut self.recovery
            && !keep
        {
            r.clear();
        }
    }
}

/// `seconds` as "42 s", "5 min", "3 h" or "2 days".
fn human_duration(seconds: u64) -> String {
    match seconds {
        s if s < 120 => format!("{s} s"),
        s if s < 7200 => format!("{} min", s / 60),
        s if s < 172_800 => format!("{} h", s / 3600),
        s => format!("{} days", s / 86_400),
    }
}
