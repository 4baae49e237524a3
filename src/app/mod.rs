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

    /// Keeps recovery copies of unsaved edits in `dir`, and offers the copies a crashed session
    /// left there.
    pub fn enable_recovery(&mut self, dir: PathBuf) {
        self.enable_recovery_where(dir, recovery::process_alive);
    }

    /// [`Workbench::enable_recovery`], with `alive` telling which writers still run (a test
    /// stands in for a crashed process with it).
    pub fn enable_recovery_where(&mut self, dir: PathBuf, alive: impl Fn(u32) -> bool) {
        self.pending_recovery = recovery::find(&dir, alive);
        self.recovery = Some(recovery::Recovery::new(dir, self.path.as_deref()));
    }

    /// The recovery copy's file, while recovery is on.
    pub fn recovery_file(&self) -> Option<&Path> {
        self.recovery.as_ref().map(|r| r.file())
    }

    /// Copies a crashed session left, not yet restored or discarded.
    pub fn pending_recovery(&self) -> &[recovery::FoundCopy] {
        &self.pending_recovery
    }

    /// Opens the `i`th pending copy as unsaved edits of its original file.
    pub fn restore_recovery(&mut self, i: usize) {
        if i >= self.pending_recovery.len() {
            return;
        }
        let copy = self.pending_recovery.remove(i);
        let scene = match Scene::load(Some(&copy.file), &[]) {
            Ok(s) => s,
            Err(e) => {
                self.file_error = Some(format!("cannot restore the recovery copy: {e}"));
                return;
            }
        };
        // What is on disk is the saved state; the restored edits are unsaved against it.
        let on_disk = copy.info.original.as_deref().and_then(|p| Scene::load(Some(p), &[]).ok());
        self.replace_scene(scene);
        if let Some(disk) = on_disk {
            self.saved = (Params::of(&disk), Orbit::from_camera(&disk.desc.camera));
            self.undo.reset(self.saved.0.clone());
            // The original's files as they are now: a later change to them is named before
            // Save writes over it.
            self.disk = files::DiskState::of(&disk);
        } else {
            // Never saved, or gone: unsaved against the scene a new session starts with.
            if let Ok(default) = Scene::load(None, &[]) {
                self.saved.0 = Params::of(&default);
            }
        }
        self.path = copy.info.original.clone();
        if let Some(p) = &self.path {
            self.path_field = p.display().to_string();
        }
        self.sync_recovery();
        if let Some(r) = &mut self.recovery {
            r.write(&self.scene);
        }
        let _ = std::fs::remove_file(&copy.file);
    }

    /// Deletes the `i`th pending copy.
    pub fn discard_recovery(&mut self, i: usize) {
        if i < self.pending_recovery.len() {
            let copy = self.pending_recovery.remove(i);
            let _ = std::fs::remove_file(&copy.file);
        }
    }

    /// A new document path gets a copy of its own (the old one is removed).
    fn sync_recovery(&mut self) {
        let Some(r) = &mut self.recovery else { return };
        let want = self.path.as_deref().map(|p| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf()));
        if r.original() != want.as_deref() {
            r.clear();
            let dir = r.dir().to_path_buf();
            *r = recovery::Recovery::new(dir, self.path.as_deref());
        }
    }

    /// Marks the document changed after a value was set from outside the panels (what each
    /// panel does after its edit): the next UI pass renders it and records the undo step.
    pub fn edited(&mut self) {
        self.changed();
    }

    /// Why the window's GPU device was lost, once it has been.
    pub fn device_lost(&self) -> Option<String> {
        self.renderer.context().lost_reason()
    }

    /// Whether the scene or camera differ from what was last loaded or saved.
    pub fn unsaved(&self) -> bool {
        Params::of(&self.scene) != self.saved.0 || self.orbit != self.saved.1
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

    /// Whether there are steps to undo.
    pub fn can_undo(&self) -> bool {
        self.undo.can_undo()
    }

    /// How many frames have been rendered.
    pub fn frames_rendered(&self) -> u64 {
        self.viewport.frame_id
    }

    /// The window title: the scene's file, `*` while it has unsaved changes.
    pub fn title(&self) -> String {
        self.title_with(self.unsaved())
    }

    fn title_with(&self, unsaved: bool) -> String {
        let source = self.scene.source.display_path();
        let name = source.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into());
        document::title(self.path.as_deref(), &name, unsaved)
    }

    /// Watches the shader folder (when shaders come from disk), the scene's folder and the
    /// folders of its materials and maps.
    pub fn start_watching(&mut self, ctx: &egui::Context, debounce: std::time::Duration) {
        self.debounce = debounce;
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
            }
            Err(e) => self.reload.error = Some(e.to_string()),
        }
    }

    /// Re-renders on the next pass.
    fn changed(&mut self) {
        self.dirty = true;
        self.save_list_stale = true;
    }

    fn show_overlay(&mut self, ui: &egui::Ui, text: String) {
        self.overlay = Some((text, ui.input(|i| i.time) + 1.5));
        self.dirty = true;
    }

    fn toggle(&mut self, ui: &egui::Ui, what: &str, on: bool) {
        self.show_overlay(ui, format!("{what}: {}", if on { "on" } else { "off" }));
    }

    /// Loads a scene file (TOML) or a glTF model (shown alone on the default stage); on failure
    /// the current scene stays and the error is shown.
    pub fn open(&mut self, ctx: &egui::Context, path: &Path) {
        let lower = path.to_string_lossy().to_ascii_lowercase();
        let loaded = if lower.ends_with(".gltf") || lower.ends_with(".glb") {
            self.scene_for_model(path)
        } else {
            Scene::load(Some(path), &[]).map_err(|e| e.to_string())
        };
        match loaded {
            Ok(scene) => {
                // A model must also be readable as a mesh before it replaces the scene.
                if let Some(e) = scene.objects.iter().find_map(|o| match &o.mesh {
                    crate::scene::MeshRef::Gltf(p) => crate::gltf_import::load_model(p).err(),
                    _ => None,
                }) {
                    self.file_error = Some(format!("{e} (the current scene stays)"));
                    return;
                }
                let is_scene = !(lower.ends_with(".gltf") || lower.ends_with(".glb"));
                self.path = is_scene.then(|| path.to_path_buf());
                self.replace_scene(scene);
                // A model's scene saves beside it as TOML, never over the model.
                let field = if is_scene { path.to_path_buf() } else { path.with_extension("toml") };
                self.path_field = field.display().to_string();
                self.file_error = None;
                self.start_watching(ctx, self.debounce);
            }
            Err(e) => self.file_error = Some(format!("{e} (the current scene stays)")),
        }
    }

    /// A scene holding one glTF model, with the current scene's camera, lights and settings.
    fn scene_for_model(&self, path: &Path) -> Result<Scene, String> {
        let mut desc = self.scene.desc.clone();
        let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        desc.objects = vec![crate::scene::ObjectDesc {
            name: path.file_stem().map(|s| s.to_string_lossy().into_owned()),
            mesh: abs.display().to_string(),
            ..Default::default()
        }];
        // Framed by its bounds, whatever its units: from the current view direction.
        let c = &desc.camera;
        let toward_eye = glam::Vec3::from(c.position) - glam::Vec3::from(c.target);
        desc.camera.view = crate::scene::framing::CameraView::ALL
            .into_iter()
            .max_by(|a, b| a.direction().dot(toward_eye).total_cmp(&b.direction().dot(toward_eye)))
            .unwrap_or_default();
        desc.camera.frame = true;
        let source = crate::assets::AssetPath::File(abs.with_extension("toml"));
        Scene::from_desc(source, desc).map_err(|e| e.to_string())
    }

    fn replace_scene(&mut self, scene: Scene) {
        self.orbit = Orbit::from_camera(&scene.desc.camera);
        self.home = scene.desc.camera.clone();
        self.saved = (Params::of(&scene), self.orbit);
        self.undo.reset(self.saved.0.clone());
        self.selected = 0;
        self.selected_material = None;
        self.highlight = None;
        self.lint = scene.material_warnings_by_part();
        self.disk = files::DiskState::of(&scene);
        self.prompt = None;
        self.material_notices.clear();
        self.scene = scene;
        self.changed();
    }

    pub fn undo(&mut self) -> bool {
        match self.undo.undo(&Params::of(&self.scene)) {
            Some(p) => {
                self.restore(&p);
                true
            }
            None => false,
        }
    }

    pub fn redo(&mut self) -> bool {
        match self.undo.redo(&Params::of(&self.scene)) {
            Some(p) => {
                self.restore(&p);
                true
            }
            None => false,
        }
    }

    /// Puts an undo step's parameters back, and lints again each glTF material whose override
    /// the step changed (of any object, not only the selected one).
    fn restore(&mut self, p: &Params) {
        let Some(rebuilt) = self.rebuild_for(p) else { return };
        let before: Vec<_> = self.scene.objects.iter().map(|o| o.material_patches.clone()).collect();
        p.apply(&mut self.scene);
        let mut changed = Vec::new();
        for (object, (o, was)) in self.scene.objects.iter().zip(&before).enumerate() {
            let indices: std::collections::BTreeSet<usize> =
                o.material_patches.keys().chain(was.keys()).copied().collect();
            changed
                .extend(indices.into_iter().filter(|i| o.material_patches.get(i) != was.get(i)).map(|i| (object, i)));
        }
        for (object, index) in changed {
            self.relint_model_material(object, index);
        }
        if rebuilt {
            self.scene.refresh_user_shaders();
        }
        self.changed();
    }

    /// Starts an export of the current view at the export panel's size.
    pub fn start_export(&mut self, ctx: &egui::Context, dir: PathBuf) {
        if self.export.job.is_some() {
            return;
        }
        self.orbit.write_to(&mut self.scene.desc.camera);
        let request = export::ExportRequest {
            scene: self.scene.clone(),
            width: self.export.width,
            height: self.export.height,
            dir,
            all_buffers: self.export.all_buffers,
        };
        let waker = ctx.clone();
        self.export.status = None;
        self.export.job = Some(export::start(
            request,
            self.renderer.context().clone(),
            self.renderer.shaders().clone(),
            self.export.renderer.take(),
            move || waker.request_repaint(),
        ));
    }

    /// The export panel's size and whether it writes every buffer.
    pub fn set_export_options(&mut self, width: u32, height: u32, all_buffers: bool) {
        self.export.width = width;
        self.export.height = height;
        self.export.all_buffers = all_buffers;
    }

    /// The last export's outcome, as the export panel shows it.
    pub fn export_status(&self) -> Option<&Result<String, String>> {
        self.export.status.as_ref()
    }

    /// Whether an export is running.
    pub fn exporting(&self) -> bool {
        self.export.job.is_some()
    }

    fn poll_export(&mut self, ui: &egui::Ui) {
        let Some(job) = &mut self.export.job else { return };
        match job.take_result() {
            None => ui.ctx().request_repaint_after(std::time::Duration::from_millis(100)),
            Some((result, renderer)) => {
                let secs = job.started.elapsed().as_secs_f64();
                let dir = job.request_dir.clone();
                let (w, h) = job.size;
                self.export.job = None;
                self.export.renderer = renderer;
                self.export.status = Some(match result {
                    Ok(summary) => Ok(format!(
                        "wrote {} files at {w}×{h} to {} in {secs:.1} s",
                        summary.files.len(),
                        dir.display()
                    )),
                    Err(e) => Err(e.to_string()),
                });
            }
        }
    }

    /// Rebuilds every shader now (the Shaders panel's button).
    pub fn reload_shaders(&mut self) {
        let r = self.renderer.reload_shaders();
        self.reload.last = Some(format!(
            "shaders: {} rebuilt, {} kept their last good version; validate {:.1} ms, pipelines {:.1} ms",
            r.rebuilt.len(),
            r.failed.len(),
            r.validate_ms,
            r.pipelines_ms
        ));
        self.export.renderer = None;
        self.reload.first_frame_pending = true;
        self.changed();
    }

    fn keys(&mut self, ui: &egui::Ui) {
        // Undo and redo work from anywhere but a text field, which has its own undo.
        if ui.ctx().egui_wants_keyboard_input() {
            return;
        }
        let redo = ui.input_mut(|i| {
            i.consume_shortcut(&egui::KeyboardShortcut::new(
                egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
                egui::Key::Z,
            ))
        });
        let undo =
            ui.input_mut(|i| i.consume_shortcut(&egui::KeyboardShortcut::new(egui::Modifiers::COMMAND, egui::Key::Z)));
        let save =
            ui.input_mut(|i| i.consume_shortcut(&egui::KeyboardShortcut::new(egui::Modifiers::COMMAND, egui::Key::S)));
        if save {
            let path = PathBuf::from(self.path_field.trim());
            self.save(&path);
            let text = match (&self.file_error, &self.prompt) {
                (Some(_), _) => "not saved: see the menu bar".to_string(),
                (None, Some(_)) => "Save has a question first".to_string(),
                (None, None) => format!("saved {}", path.display()),
            };
            self.show_overlay(ui, text);
        }
        if redo {
            let done = self.redo();
            self.show_overlay(ui, if done { "redo".into() } else { "nothing to redo".into() });
        } else if undo {
            let done = self.undo();
            self.show_overlay(ui, if done { "undo".into() } else { "nothing to undo".into() });
        }
        let pressed = |k| ui.input(|i| i.key_pressed(k) && !i.modifiers.command);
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
        // The seed's keys 3 and 4 toggled the roughness and metallic maps; they now show them.
        for (key, view) in [(egui::Key::Num3, DebugView::Roughness), (egui::Key::Num4, DebugView::Metallic)] {
            if pressed(key) {
                let current = &mut self.scene.desc.render.debug_view;
                let on = *current != view;
                *current = if on { view } else { DebugView::Off };
                // A view, not an edit: no undo step.
                self.dirty = true;
                let what = format!("{} view", view.name());
                self.show_overlay(ui, format!("{what} {}", if on { "on" } else { "off" }));
            }
        }
        if pressed(egui::Key::X) && self.compare.a.is_some() {
            let p = &mut self.compare.params;
            if p.view != compare::CompareView::Toggle {
                p.view = compare::CompareView::Toggle;
                p.show_a = true;
            } else {
                p.show_a = !p.show_a;
            }
            self.compare.active = true;
            let which = if self.compare.params.show_a { "A (the reference)" } else { "B (the live frame)" };
            self.show_overlay(ui, format!("showing {which}"));
        }
        if pressed(egui::Key::Z) && self.inspector.view != inspector::ImageView::default() {
            self.inspector.view = inspector::ImageView::default();
            self.show_overlay(ui, "image view: fit".into());
        }
        if pressed(egui::Key::F) {
            self.frame_scene();
            self.show_overlay(ui, "framed the scene".into());
        }
        if pressed(egui::Key::Home) {
            self.reset_camera();
            self.show_overlay(ui, "camera reset".into());
        }
        // WASD moves the orbit target in the view plane; Q/E down and up; Shift is faster.
        let dt = ui.input(|i| i.stable_dt).min(0.1);
        let speed = if ui.input(|i| i.modifiers.shift) { 4.0 } else { 1.0 } * self.orbit.distance * dt;
        let forward = (self.orbit.target - self.orbit.position()).normalize_or_zero();
        let right = forward.cross(glam::Vec3::Y).normalize_or_zero();
        let mut moved = glam::Vec3::ZERO;
        for (k, dir) in [
            (egui::Key::W, forward),
            (egui::Key::S, -forward),
            (egui::Key::D, right),
            (egui::Key::A, -right),
            (egui::Key::E, glam::Vec3::Y),
            (egui::Key::Q, -glam::Vec3::Y),
        ] {
            if ui.input(|i| i.key_down(k) && !i.modifiers.command) {
                moved += dir;
            }
        }
        if moved != glam::Vec3::ZERO {
            self.orbit.target += moved * speed;
            self.dirty = true;
            ui.ctx().request_repaint();
        }
    }

    /// Keeps every readable target of the current frame as the reference A.
    pub fn pin_reference(&mut self) {
        let Some(frame) = &self.viewport.frame else {
            self.compare.problem = Some("nothing rendered yet to pin".into());
            return;
        };
        let mut targets = std::collections::BTreeMap::new();
        let mut display_targets = std::collections::BTreeSet::new();
        for t in frame.targets.iter().filter(|t| t.readable) {
            match self.renderer.read_target(t) {
                Ok(img) => {
                    targets.insert(t.name.clone(), img);
                }
                Err(e) => {
                    self.compare.problem = Some(format!("could not read {} back: {e}", t.name));
                    return;
                }
            }
            if crate::compare::is_display_format(&format!("{:?}", t.texture.format())) {
                display_targets.insert(t.name.clone());
            }
        }
        let Some(size) = targets.get("final").map(|i| (i.width, i.height)) else { return };
        let post = &self.scene.desc.post;
        self.compare.set_reference(compare::Reference {
            label: format!("frame {} (pinned)", self.viewport.frame_id),
            size,
            targets,
            transform: crate::compare::DisplayTransform {
                tonemapper: post.tonemap,
                exposure: 1.0,
                hdr: post.hdr,
                encoding: self.scene.desc.render.debug_view.encoding(),
            },
            display_targets,
            notes: Vec::new(),
        });
    }

    /// Loads the bundle named in the compare panel as the reference A.
    pub fn load_reference(&mut self, dir: &Path) {
        match compare::Reference::from_bundle(dir) {
            Ok(r) => {
                self.compare.set_reference(r);
                self.dirty = true;
            }
            Err(e) => self.compare.problem = Some(e.to_string()),
        }
    }

    /// F: the whole scene fills the view.
    pub fn frame_scene(&mut self) {
        let Some((centre, radius)) = crate::scene::framing::bounds(&self.scene.objects) else { return };
        // The same framing as `[camera] frame = true`, along the current view direction.
        let camera = &mut self.scene.desc.camera;
        self.orbit.write_to(camera);
        let toward_eye = self.orbit.position() - self.orbit.target;
        let aspect = self.viewport.rect.map_or(16.0 / 9.0, |r| r.width() / r.height().max(1.0));
        let framed = crate::scene::framing::frame_along(camera, centre, radius, toward_eye, aspect);
        (camera.near, camera.far) = (framed.near, framed.far);
        self.orbit = Orbit::from_camera(&framed);
        self.changed();
    }

    /// Selects glTF material `material` of object `object` for the Material panel (`None`: no
    /// part), and tints its parts in the viewport for a moment.
    pub fn select_model_material(&mut self, object: usize, material: Option<usize>, now: f64) {
        self.selected = object;
        self.selected_material = material;
        self.highlight = material.map(|m| (object, m, now + 0.8));
    }

    /// Lints the selected glTF material as it now renders (its override applied), after an edit
    /// settled: the model's images are the ones the renderer decoded, a replacement is read.
    fn relint_selected_model_material(&mut self) {
        if let Some(index) = self.selected_material {
            self.relint_model_material(self.selected, index);
        }
    }

    /// Lints glTF material `index` of object `object` as it now renders.
    fn relint_model_material(&mut self, object: usize, index: usize) {
        let Some(o) = self.scene.objects.get(object) else { return };
        let (MeshRef::Gltf(path), true) = (&o.mesh, o.model_materials) else { return };
        let Some(model) = self.renderer.loaded_model(path) else { return };
        let Some(own) = model.materials.get(index) else { return };
        let mut m = own.clone();
        if let Some(patch) = o.material_patches.get(&index) {
            patch.apply(&mut m);
        }
        let load = |s: &crate::material::MapSource| match s {
            crate::material::MapSource::Gltf { image, .. } => {
                model.images.get(*image)?.clone().map(|img| (Vec::new(), img))
            }
            crate::material::MapSource::File(p) => {
                let bytes = p.read_bytes().ok()?;
                let img = crate::map_image::decode(&bytes).ok()?;
                Some((bytes, img))
            }
        };
        let fresh = crate::material::lint::lint(&m, &load);
        let part = crate::scene::MaterialPart { object, gltf_material: Some(index) };
        self.lint.retain(|(p, _)| *p != part);
        self.lint.extend(fresh.into_iter().map(|w| (part, w)));
    }

    /// The glTF material whose parts the viewport tints now, as (object, material index).
    pub fn highlighted(&self, now: f64) -> Option<(usize, usize)> {
        self.highlight.filter(|h| now < h.2).map(|(o, m, _)| (o, m))
    }

    /// Back to the camera as loaded or last saved.
    pub fn reset_camera(&mut self) {
        self.orbit = Orbit::from_camera(&self.home);
        self.changed();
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

    /// Lights the scene by the map at `path` (dropped on the window or chosen in the
    /// Environment panel): one undoable edit; a map that fails to load shows its error and the
    /// last good frame stays.
    pub(super) fn use_environment_map(&mut self, path: &std::path::Path) {
        self.scene.desc.environment.map = Some(path.display().to_string());
        self.scene.sync_environment_map();
        self.changed();
    }

    fn dropped_files(&mut self, ui: &egui::Ui) {
        let dropped: Vec<PathBuf> = ui.input(|i| i.raw.dropped_files.iter().map(|f| f.path().to_path_buf()).collect());
        // A file a texture slot of the Material panel took is its texture.
        if model_material::texture_took_drop(ui.ctx()) {
            return;
        }
        for path in dropped {
            let lower = path.to_string_lossy().to_ascii_lowercase();
            if [".toml", ".gltf", ".glb"].iter().any(|e| lower.ends_with(e)) {
                self.open(ui.ctx(), &path);
            } else if [".hdr", ".exr"].iter().any(|e| lower.ends_with(e)) {
                self.use_environment_map(&path);
            } else if self.selected_material.is_some() && model_material::is_image_path(&path) {
                // No slot was under the pointer where it was dropped.
                self.file_error = Some(format!(
                    "{}: drop an image onto a texture slot of the Material panel to use it there",
                    path.display()
                ));
            } else {
                self.file_error = Some(format!(
                    "{}: only .toml scenes, .gltf/.glb models and .hdr/.exr environment maps open here",
                    path.display()
                ));
            }
        }
    }

    /// Writes the recovery copy on an undo step, or when the periodic copy is due, while there
    /// are unsaved edits; removes it once there are none.
    fn recovery_step(&mut self, stepped: bool, unsaved: bool) {
        if self.recovery.is_none() {
            return;
        }
        self.sync_recovery();
        let Some(r) = &mut self.recovery else { return };
        if !unsaved {
            if r.holds_copy() {
                r.clear();
            }
            return;
        }
        if stepped || r.due() {
            self.orbit.write_to(&mut self.scene.desc.camera);
            r.write(&self.scene);
        }
    }

    /// The offer to restore what a crashed session left.
    fn recovery_window(&mut self, ui: &egui::Ui) {
        if self.pending_recovery.is_empty() {
            return;
        }
        let mut action = None;
        egui::Window::new("Restore unsaved edits?").collapsible(false).resizable(false).show(ui.ctx(), |ui| {
            ui.label("Kiln did not close cleanly. It kept copies of these unsaved edits:");
            let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
            for (i, copy) in self.pending_recovery.iter().enumerate() {
                let what = copy.info.original.as_ref().map_or("an unsaved scene".into(), |p| p.display().to_string());
                let ago = now.saturating_sub(copy.info.saved_at);
                ui.horizontal(|ui| {
                    ui.label(format!("{what}, {} ago", human_duration(ago)));
                    if ui.button("Restore").on_hover_text("Open the edits, unsaved, over the file as saved").clicked() {
                        action = Some((i, true));
                    }
                    if ui.button("Discard").on_hover_text("Delete the copy").clicked() {
                        action = Some((i, false));
                    }
                });
            }
        });
        match action {
            Some((i, true)) => self.restore_recovery(i),
            Some((i, false)) => self.discard_recovery(i),
            None => {}
        }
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
            Some(path) => ui.ctx().request_screenshot(move |image| {
                let [w, h] = image.size;
                let bytes: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
                let save = |img: image::RgbaImage| crate::export::write_png_rgba8(&path, &img);
                match image::RgbaImage::from_raw(w as u32, h as u32, bytes).map(save) {
                    Some(Ok(())) => eprintln!("saved a {w}x{h} screenshot to {}", path.display()),
                    Some(Err(e)) => eprintln!("error: {}: {e}", path.display()),
                    None => eprintln!("error: the screenshot has an unexpected size {w}x{h}"),
                }
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }),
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
