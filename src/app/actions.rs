//! What the panels ask of the workbench beyond editing a value: exports, reloading the shaders
//! and watching the scene's files, and the reference frame the A/B compare holds.

use super::*;

impl Workbench {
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

    pub(super) fn poll_export(&mut self, ui: &egui::Ui) {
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
}
