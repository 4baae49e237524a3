//! The workbench and the files on disk: what it reads, what a change on disk does to the
//! document, and what Save writes.
//!
//! The document is the user's: a file changing on disk never replaces an unsaved edit or the undo
//! history unless the user chooses it.
//! - Only files the scene reads count ([`Workbench::dependencies`]); any other file in a watched
//!   folder, whatever its extension, is ignored.
//! - A map, a model (or a buffer or image it reads), the environment map or a shader is replaced
//!   in place: edits, selection, camera and history stay.
//! - A material file is merged field by field against the file as Kiln last read or wrote it
//!   ([`crate::material::merge`]): a field not edited here takes the file's value, an edited one
//!   keeps the workbench's, and a notice names both and offers the file's values. One undo step.
//! - The scene file itself loads when there is nothing unsaved, and asks first otherwise. Either
//!   way the load is an undo step.
//! - A file whose content is what Kiln last read or wrote (its own save) changes nothing.
//!
//! Save writes each material where it came from: a material file's edits go into that file
//! (keeping its comments and key order), an inline material stays inline, and an edited
//! `builtin:` material is first copied to a file the user names. A file that changed on disk since
//! Kiln read it is named, and written over only when the user says so.

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};
use std::path::{Path, PathBuf};

use eframe::egui;

use super::Workbench;
use super::document::{self, Params};
use crate::assets::AssetPath;
use crate::material::MaterialDesc;
use crate::material::merge;
use crate::render::live::{OnSceneFiles, react_to_changes, reload_scene};
use crate::scene::{MaterialRef, MeshRef, Scene};
use crate::shaders::content_hash;

/// What Kiln knows of the files it read and wrote.
#[derive(Debug, Default, Clone)]
pub struct DiskState {
    /// Each scene or material file's content hash as Kiln last read or wrote it.
    hashes: BTreeMap<PathBuf, u64>,
    /// Each material file's description as Kiln last read or wrote it, normalised: what a
    /// merge measures the workbench's and the file's edits against.
    materials: HashMap<AssetPath, MaterialDesc>,
}

impl DiskState {
    /// The files of `scene` as it was just loaded from them.
    pub fn of(scene: &Scene) -> Self {
        let mut disk = DiskState::default();
        if let Some(p) = scene.source.disk_path() {
            disk.record_current(&p);
        }
        for (i, o) in scene.objects.iter().enumerate() {
            if let Some(file) = scene.material_file(i) {
                disk.materials.entry(file.clone()).or_insert_with(|| o.material.normalised_desc());
                if let (AssetPath::File(_), Some(p)) = (&file, file.disk_path()) {
                    disk.record_current(&p);
                }
            }
        }
        disk
    }

    /// Remembers `path`'s content as Kiln's own.
    fn record(&mut self, path: &Path, bytes: &[u8]) {
        self.hashes.insert(absolute(path), content_hash(bytes));
    }

    fn record_current(&mut self, path: &Path) {
        if let Ok(bytes) = std::fs::read(path) {
            self.record(path, &bytes);
        }
    }

    /// Whether `path` holds what Kiln last read or wrote there.
    pub fn is_own(&self, path: &Path) -> bool {
        let Some(h) = self.hashes.get(&absolute(path)) else { return false };
        std::fs::read(path).is_ok_and(|b| content_hash(&b) == *h)
    }

    /// Whether `path` changed on disk since Kiln read or wrote it (a file Kiln never read has
    /// not, and neither has one that is gone).
    pub fn changed_since_read(&self, path: &Path) -> bool {
        self.hashes.contains_key(&absolute(path)) && path.exists() && !self.is_own(path)
    }

    /// The base of material file `file`.
    pub fn material_base(&self, file: &AssetPath) -> Option<&MaterialDesc> {
        self.materials.get(file)
    }
}

fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

/// The files the scene reads, by what a change to each does.
#[derive(Debug, Default)]
pub struct Dependencies {
    /// The scene file.
    pub scene: Option<PathBuf>,
    /// Material files on disk, with the material each is.
    pub materials: Vec<(PathBuf, AssetPath)>,
    /// Files a model reads (itself, its buffers and images), with the model.
    pub models: Vec<(PathBuf, AssetPath)>,
    /// Everything else: maps, the environment map, user shaders and what they import.
    pub other: BTreeSet<PathBuf>,
}

impl Dependencies {
    pub fn contains(&self, p: &Path) -> bool {
        let p = absolute(p);
        self.scene.as_ref() == Some(&p)
            || self.materials.iter().any(|(f, _)| *f == p)
            || self.models.iter().any(|(f, _)| *f == p)
            || self.other.contains(&p)
    }

    /// Every file, once.
    pub fn files(&self) -> Vec<PathBuf> {
        let mut all: BTreeSet<PathBuf> = self.other.clone();
        all.extend(self.scene.iter().cloned());
        all.extend(self.materials.iter().map(|(f, _)| f.clone()));
        all.extend(self.models.iter().map(|(f, _)| f.clone()));
        all.into_iter().collect()
    }
}

/// A question the workbench is waiting on.
#[derive(Debug, Clone, PartialEq)]
pub enum Prompt {
    /// The scene file changed on disk while there are unsaved edits: keep them, or load it.
    SceneChanged { path: PathBuf },
    /// Saving to `scene` would write over files that changed on disk since Kiln read them.
    SaveConflict { scene: PathBuf, files: Vec<PathBuf> },
    /// An edited `builtin:` material cannot be written in place: which file to copy it to,
    /// before the scene is saved to `scene`.
    BuiltinMaterial { scene: PathBuf, material: AssetPath, field: String },
    /// "Export model" names the model the object is read from: write over the original?
    ExportOverSource { out: PathBuf },
}

/// What the user answered a [`Prompt`] with.
enum Answer {
    ExportOver(PathBuf),
    KeepMine,
    LoadFile,
    WriteOver,
    CopyBuiltinTo(String),
    Cancel,
}

/// A material file changed on disk while the workbench had edits of it.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialNotice {
    pub file: AssetPath,
    /// Fields that took the file's new value.
    pub taken: Vec<String>,
    /// Fields edited in the workbench, which kept its value.
    pub kept: Vec<String>,
}

/// What one Save writes.
struct SavePlan {
    scene: PathBuf,
    /// The scene's text, when it differs from the file (or there is none).
    scene_text: Option<String>,
    /// Material files with edits: the file, its new text and its new base.
    materials: Vec<(PathBuf, AssetPath, String, MaterialDesc)>,
    /// Edited built-in materials, which need a file first.
    builtins: Vec<AssetPath>,
}

impl SavePlan {
    fn files(&self) -> Vec<PathBuf> {
        let mut out: Vec<PathBuf> = self.materials.iter().map(|(p, ..)| p.clone()).collect();
        if self.scene_text.is_some() {
            out.insert(0, self.scene.clone());
        }
        out
    }
}

impl Workbench {
    /// The files the scene reads now, models' buffers and images included once loaded.
    pub fn dependencies(&self) -> Dependencies {
        // The scene file is the document's own (a model opened alone has none: its file is a
        // model, below).
        let scene = self.path.as_deref().filter(|p| !crate::scene::is_model_path(p)).map(absolute);
        let mut deps = Dependencies { scene, ..Default::default() };
        for i in 0..self.scene.objects.len() {
            if let Some(file) = self.scene.material_file(i)
                && let Some(p) = file.disk_path()
            {
                deps.materials.push((absolute(&p), file));
            }
        }
        for o in &self.scene.objects {
            let MeshRef::Gltf(model) = &o.mesh else { continue };
            let own = model.disk_path().into_iter();
            let read = self.renderer.loaded_model(model).map(|m| m.files.clone()).unwrap_or_default();
            for f in own.chain(read) {
                deps.models.push((absolute(&f), model.clone()));
            }
        }
        for f in self.scene.dependency_files() {
            if !deps.contains(&f) {
                deps.other.insert(f);
            }
        }
        deps
    }

    /// Watches the folders of every file the scene reads now (a texture dropped from another
    /// folder, a newly named material file).
    pub(super) fn watch_dependencies(&mut self) {
        if self.watcher.is_none() {
            return;
        }
        let dirs = crate::scene::folders_of(&self.dependencies().files());
        let Some(w) = &mut self.watcher else { return };
        for dir in dirs {
            if !w.dirs().contains(&dir) {
                if let Err(e) = w.watch_dir(&dir) {
                    self.reload.error = Some(e.to_string());
                }
            }
        }
    }

    /// Applies what changed on disk, as the module's header says.
    pub(super) fn poll_files(&mut self, ui: &egui::Ui) {
        let Some(w) = &mut self.watcher else { return };
        let changed = w.poll();
        if w.is_settling() {
            ui.ctx().request_repaint_after(std::time::Duration::from_millis(10));
        }
        if changed.is_empty() {
            return;
        }
        self.apply_changed_files(&changed);
    }

    /// The reaction to `changed` files, as the watcher reported them.
    fn apply_changed_files(&mut self, changed: &[PathBuf]) {
        let started = std::time::Instant::now();
        // Read before the renderer drops its models: which files each one reads.
        let deps = self.dependencies();
        let relevant: Vec<PathBuf> = changed
            .iter()
            .filter(|p| self.renderer.is_library_shader(p) || deps.contains(p))
            // Kiln's own save, or a file back to what Kiln read: nothing to do.
            .filter(|p| !self.disk.is_own(p))
            .cloned()
            .collect();
        if relevant.is_empty() {
            return;
        }
        // The workbench merges changed scene and material files into the document itself, so
        // unsaved edits stay.
        let reaction = react_to_changes(&mut self.renderer, &mut self.scene, &relevant, OnSceneFiles::Merge);
        let mut summary = Vec::new();
        if let Some(r) = &reaction.files.shaders {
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
        self.export.renderer = None;
        let abs: Vec<PathBuf> = relevant.iter().map(|p| absolute(p)).collect();
        for m in touched(&deps.materials, &abs) {
            summary.push(self.material_file_changed(m));
        }
        for m in touched(&deps.models, &abs) {
            summary.push(self.model_changed(m));
        }
        let others = deps.other.iter().filter(|f| abs.contains(f)).count();
        if others > 0 {
            summary.push(format!("{others} map, environment or shader files read again"));
        }
        // Last: loading the scene file reads every material and model again anyway.
        if let Some(path) = deps.scene.clone().filter(|s| abs.contains(s)) {
            if self.unsaved() {
                summary.push(format!("{} changed on disk: keep your edits or load it?", path.display()));
                self.prompt = Some(Prompt::SceneChanged { path });
            } else {
                summary.push(self.load_scene_from_disk());
            }
        }
        if reaction.user_shaders_read {
            // The user's edits stay: only the shaders were read again. Counted on the document
            // as it is now, after the merges and any load above.
            let stale = self.scene.user_shader_errors().len();
            summary.push(format!("user shaders read again, {stale} kept their last good version"));
        }
        self.lint = self.scene.material_warnings_by_part();
        self.reload.last = Some(format!("{} — {:.0} ms", summary.join("; "), started.elapsed().as_secs_f64() * 1e3));
        self.watch_dependencies();
        self.changed();
    }

    /// Loads the scene file again over the document, as one undo step (the user chose it, or
    /// there was nothing unsaved). Returns what happened, for the Shaders panel.
    pub fn load_scene_from_disk(&mut self) -> String {
        self.prompt = None;
        // A model opened on its own has no scene file: its description is rebuilt instead.
        let path = self.path.clone().filter(|p| !crate::scene::is_model_path(p));
        let reloaded = match &path {
            Some(p) if !p.exists() => {
                // Gone: nothing to load, and the document stays as unsaved as it was.
                let message =
                    format!("{} is gone from disk; the document stays, and Save writes it again", p.display());
                self.reload.error = Some(message.clone());
                return message;
            }
            Some(p) => reload_scene(Some(p), &[], &self.scene),
            None => self.scene.rebuilt(self.scene.desc.clone()).map(|s| s.with_last_good_user_shaders(&self.scene)),
        };
        match reloaded {
            Ok(mut s) => {
                // Overrides of materials a changed model no longer has: said, not fatal.
                self.reload.error = (!s.warnings.is_empty()).then(|| s.warnings.join("\n"));
                // The camera stays; the file wins for everything else.
                s.desc.camera = self.scene.desc.camera.clone();
                self.scene = s;
                self.selected = self.selected.min(self.scene.objects.len().saturating_sub(1));
                self.selected_material = None;
                // What is on disk is the saved state; the undo history keeps what came before, and
                // the next settled frame records the load as one step.
                self.saved.0 = Params::of(&self.scene);
                self.disk = DiskState::of(&self.scene);
                self.material_notices.clear();
                self.lint = self.scene.material_warnings_by_part();
                self.changed();
                "scene loaded from its file".into()
            }
            Err(e) => {
                self.reload.error = Some(e.to_string());
                "the scene kept its last good state".into()
            }
        }
    }

    /// The answer "keep my edits" to a scene file changed on disk: the document stays, and the
    /// file as it is now counts as read (a later save writes over it without asking again).
    pub fn keep_my_edits(&mut self) {
        if let Some(Prompt::SceneChanged { path }) = self.prompt.take() {
            self.disk.record_current(&path);
        }
    }

    /// Objects drawn with material file `file`.
    fn objects_with_material(&self, file: &AssetPath) -> Vec<usize> {
        (0..self.scene.objects.len()).filter(|i| self.scene.material_file(*i).as_ref() == Some(file)).collect()
    }

    /// Merges material file `file`, changed on disk, into the document.
    fn material_file_changed(&mut self, file: &AssetPath) -> String {
        let objects = self.objects_with_material(file);
        let Some(&first) = objects.first() else { return String::new() };
        let shown = file.display_path().display().to_string();
        let theirs = match crate::material::load_material(file) {
            Ok(m) => m,
            Err(e) => {
                // Broken or caught mid-save: the last good material keeps rendering.
                self.reload.error = Some(e.to_string());
                return format!("{shown} does not load; the material stays as it was");
            }
        };
        if let Some(p) = file.disk_path() {
            self.disk.record_current(&p);
        }
        let theirs_desc = theirs.normalised_desc();
        let ours = self.scene.objects[first].material.normalised_desc();
        // Without a record of the file (it came with an undo step), what was last saved stands in.
        let base = self
            .disk
            .material_base(file)
            .cloned()
            .or_else(|| self.saved.0.materials.get(first).map(|m| m.desc.clone()))
            .unwrap_or_else(|| theirs_desc.clone());
        let merged = match merge::merge(&base, &ours, &theirs_desc) {
            Ok(m) => m,
            Err(e) => return format!("{shown}: {e}"),
        };
        let material = if merged.kept.is_empty() {
            theirs.clone()
        } else {
            match merged.desc.resolve(&theirs.name, &theirs.base) {
                Ok(m) => m,
                Err(e) => {
                    self.reload.error = Some(format!("{shown}: {e}"));
                    return format!("{shown}: the merged material does not resolve; it stays as it was");
                }
            }
        };
        for &i in &objects {
            self.scene.objects[i].material = material.clone();
            // The file is what is saved now: only the edits kept here are unsaved.
            if let Some(saved) = self.saved.0.materials.get_mut(i) {
                *saved = Params::material_form(&theirs);
            }
        }
        self.disk.materials.insert(file.clone(), theirs_desc);
        self.material_notices.retain(|n| n.file != *file);
        let taken = if merged.taken.is_empty() { "nothing new".to_string() } else { merged.taken.join(", ") };
        if merged.kept.is_empty() {
            format!("{shown}: took {taken}")
        } else {
            let kept = merged.kept.join(", ");
            self.material_notices.push(MaterialNotice { file: file.clone(), taken: merged.taken, kept: merged.kept });
            format!("{shown}: took {taken}; kept your edits of {kept}")
        }
    }

    /// "Use the file's values" of a material notice: every object with material file `file`
    /// takes the file as it is, one undo step.
    pub fn use_file_values(&mut self, file: &AssetPath) {
        self.material_notices.retain(|n| n.file != *file);
        match crate::material::load_material(file) {
            Ok(m) => {
                for i in self.objects_with_material(file) {
                    self.scene.objects[i].material = m.clone();
                }
                self.lint = self.scene.material_warnings_by_part();
                self.changed();
            }
            Err(e) => self.file_error = Some(e.to_string()),
        }
    }

    /// Notices of material files merged with edits kept.
    pub fn material_notices(&self) -> &[MaterialNotice] {
        &self.material_notices
    }

    /// The question the workbench is waiting on, if any.
    pub fn prompt(&self) -> Option<&Prompt> {
        self.prompt.as_ref()
    }

    /// A model (or a file it reads) changed: its meshes and images are read again by the
    /// renderer, and its material names again here; the scene's overrides stay.
    fn model_changed(&mut self, model: &AssetPath) -> String {
        for o in &mut self.scene.objects {
            if matches!(&o.mesh, MeshRef::Gltf(p) if p == model) {
                o.model_material_names = None;
            }
        }
        self.scene.warnings.clear();
        self.scene.sync_model_materials();
        self.reload.error = (!self.scene.warnings.is_empty()).then(|| self.scene.warnings.join("\n"));
        format!("{} read again", model.display_path().display())
    }

    /// An edit elsewhere of one material file shows on every object drawn with it: it is one
    /// material. The selected object is the one the panels edit.
    pub(super) fn share_material_file_edits(&mut self) {
        let Some(file) = self.scene.material_file(self.selected) else { return };
        let source = self.scene.objects[self.selected].material.clone();
        for i in self.objects_with_material(&file) {
            if self.scene.objects[i].material != source {
                self.scene.objects[i].material = source.clone();
                self.dirty = true;
            }
        }
    }

    /// What Save to `path` would write.
    fn save_plan(&self, path: &Path) -> Result<SavePlan, String> {
        let mut scene = self.scene.clone();
        self.orbit.write_to(&mut scene.desc.camera);
        let text = document::saved_scene_toml(&scene, path).map_err(|e| e.to_string())?;
        let same = std::fs::read(path).is_ok_and(|b| b == text.as_bytes());
        let mut plan = SavePlan {
            scene: path.to_path_buf(),
            scene_text: (!same).then_some(text),
            materials: Vec::new(),
            builtins: Vec::new(),
        };
        let mut seen = HashSet::new();
        for i in 0..scene.objects.len() {
            let Some(file) = scene.material_file(i) else { continue };
            if !seen.insert(file.clone()) {
                continue;
            }
            let m = &scene.objects[i].material;
            let ours = match &file {
                AssetPath::File(p) => desc_written_from(m, p.parent().unwrap_or(Path::new("."))),
                AssetPath::Builtin(_) => m.normalised_desc(),
            };
            let base = self.disk.material_base(&file);
            if base == Some(&ours) {
                continue;
            }
            match &file {
                AssetPath::Builtin(_) => plan.builtins.push(file.clone()),
                AssetPath::File(p) => {
                    let text = material_file_text(p, &ours)?;
                    plan.materials.push((p.clone(), file.clone(), text, ours));
                }
            }
        }
        Ok(plan)
    }

    /// The files Save to the path field would write now (the File panel lists them).
    pub fn files_to_save(&self) -> Vec<PathBuf> {
        let path = PathBuf::from(self.path_field.trim());
        self.save_plan(&path).map(|p| p.files()).unwrap_or_default()
    }

    /// Saves the scene to `path` and every edited material into its own file. An edited
    /// built-in material first asks where to copy it; a file changed on disk since Kiln read it
    /// asks before it is written over.
    pub fn save(&mut self, path: &Path) {
        self.save_checked(path, false);
    }

    fn save_checked(&mut self, path: &Path, overwrite: bool) {
        if crate::scene::is_model_path(path) {
            // A scene is TOML: written over a model, it would destroy the model.
            self.file_error = Some(format!(
                "{}: a scene saves as a .toml file (Export model writes a .glb or .gltf)",
                path.display()
            ));
            return;
        }
        let plan = match self.save_plan(path) {
            Ok(p) => p,
            Err(e) => {
                self.file_error = Some(e);
                return;
            }
        };
        if let Some(material) = plan.builtins.first() {
            let stem = Path::new(&material.display_path()).file_stem().map(|s| s.to_string_lossy().into_owned());
            let field = format!("materials/{}.toml", stem.unwrap_or_else(|| "material".into()));
            self.prompt =
                Some(Prompt::BuiltinMaterial { scene: path.to_path_buf(), material: material.clone(), field });
            return;
        }
        let conflicts: Vec<PathBuf> = plan.files().into_iter().filter(|f| self.disk.changed_since_read(f)).collect();
        if !conflicts.is_empty() && !overwrite {
            self.prompt = Some(Prompt::SaveConflict { scene: path.to_path_buf(), files: conflicts });
            return;
        }
        self.prompt = None;
        for (file, material, text, base) in &plan.materials {
            // Atomic: a failed write leaves the file as it was, and nothing after it is written.
            if let Err(e) = crate::atomic_file::write(file, text) {
                self.file_error = Some(e.to_string());
                return;
            }
            self.disk.record(file, text.as_bytes());
            self.disk.materials.insert(material.clone(), base.clone());
        }
        self.orbit.write_to(&mut self.scene.desc.camera);
        if let Some(text) = &plan.scene_text {
            if let Err(e) = crate::atomic_file::write(path, text) {
                self.file_error = Some(e.to_string());
                return;
            }
            self.disk.record(path, text.as_bytes());
        }
        self.path = Some(path.to_path_buf());
        self.saved = (Params::of(&self.scene), self.orbit);
        self.home = self.scene.desc.camera.clone();
        self.file_error = None;
        let written: Vec<String> = plan.files().iter().map(|f| f.display().to_string()).collect();
        self.save_status = Some(if written.is_empty() {
            "nothing to write: the files are up to date".into()
        } else {
            format!("wrote {}", written.join(", "))
        });
        // Saved: nothing left to recover.
        if let Some(r) = &mut self.recovery {
            r.clear();
        }
        self.sync_recovery();
        self.watch_dependencies();
        self.save_list_stale = true;
    }

    /// The answer "write over them" to a save conflict.
    pub fn save_over_conflicts(&mut self) {
        if let Some(Prompt::SaveConflict { scene, .. }) = self.prompt.take() {
            self.save_checked(&scene, true);
        }
    }

    /// The answer to an edited built-in material: copy it to `file` (relative to the scene's
    /// folder), point its objects at the copy, then go on saving.
    pub fn save_builtin_material_to(&mut self, file: &str) {
        let Some(Prompt::BuiltinMaterial { scene, material, .. }) = self.prompt.take() else { return };
        let dir = scene.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf();
        let target = dir.join(file);
        let objects = self.objects_with_material(&material);
        if self.move_material_to_file(&objects, &target) {
            self.save(&scene);
        } else {
            // Asked again, with why in the menu bar.
            self.prompt = Some(Prompt::BuiltinMaterial { scene, material, field: file.to_string() });
        }
    }

    /// Cancels the question the workbench is waiting on.
    pub fn dismiss_prompt(&mut self) {
        self.prompt = None;
    }

    /// "Save material as…": writes the selected object's material to `target` (a new file, for a
    /// variant) and points the selected object at it.
    pub fn save_material_as(&mut self, target: &Path) {
        if self.scene.objects.get(self.selected).is_none_or(|o| o.model_materials) {
            self.file_error =
                Some("the selected object draws with its model's materials: edit them as overrides".into());
            return;
        }
        let selected = self.selected;
        if self.move_material_to_file(&[selected], target) {
            self.save_status = Some(format!("wrote {}", target.display()));
        }
    }

    /// Writes the material of `objects[0]` to `target` (map and shader paths rewritten to
    /// resolve from its folder) and points each of `objects` at it, as one undo step. A file
    /// that is already there is never written over: another material may live in it.
    fn move_material_to_file(&mut self, objects: &[usize], target: &Path) -> bool {
        let Some(&first) = objects.first() else { return false };
        if target.exists() {
            self.file_error = Some(format!(
                "{} already exists; Kiln does not write a material over another file: choose a new name",
                target.display()
            ));
            return false;
        }
        let m = &self.scene.objects[first].material;
        let dir = target.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let desc = desc_written_from(m, dir);
        let result =
            std::fs::create_dir_all(dir).map_err(|e| format!("cannot make {}: {e}", dir.display())).and_then(|()| {
                let text = merge::new_file_text(&desc, &format!("{} — written by the Kiln workbench.", m.name))
                    .map_err(|e| e.to_string())?;
                crate::atomic_file::write(target, &text).map_err(|e| e.to_string())?;
                Ok(text)
            });
        let text = match result {
            Ok(t) => t,
            Err(e) => {
                self.file_error = Some(e);
                return false;
            }
        };
        let loaded = match crate::material::load_material(&AssetPath::File(absolute(target))) {
            Ok(m) => m,
            Err(e) => {
                self.file_error = Some(e.to_string());
                return false;
            }
        };
        self.disk.record(target, text.as_bytes());
        let name = match self.scene.source.parent() {
            AssetPath::File(d) => AssetPath::File(absolute(target)).relative_to(if d.as_os_str().is_empty() {
                Path::new(".")
            } else {
                &d
            }),
            AssetPath::Builtin(_) => absolute(target).display().to_string(),
        };
        for &i in objects {
            if let Some(d) = self.scene.desc.objects.get_mut(i) {
                d.material = Some(MaterialRef::Path(name.clone()));
            }
            self.scene.objects[i].material = loaded.clone();
        }
        // Keyed as the scene names it from now on.
        if let Some(file) = self.scene.material_file(first) {
            self.disk.materials.insert(file, loaded.normalised_desc());
        }
        self.file_error = None;
        self.watch_dependencies();
        self.changed();
        true
    }

    /// Puts an undo step back when it holds other objects, passes or material files than the
    /// scene has now (a load of the scene file, a material saved as a new file): the scene is
    /// rebuilt from the step's description first, its materials taken from the step itself, so a
    /// material file renamed or broken since does not stand in the way. Returns false, saying
    /// why, when it cannot be; `Some(true)` when it rebuilt (user shaders are then read again
    /// once the step's materials are in).
    pub(super) fn rebuild_for(&mut self, p: &Params) -> Option<bool> {
        if p.same_structure(&self.scene.desc) {
            return Some(false);
        }
        let mut desc = p.desc.clone();
        desc.camera = self.scene.desc.camera.clone();
        desc.camera.frame = false;
        // Built with the step's materials inline (their shaders are read again after), then
        // naming their files again.
        let mut build = desc.clone();
        for (o, m) in build.objects.iter_mut().zip(&p.materials) {
            if let Some(MaterialRef::Path(_)) = o.material {
                let mut inline = m.desc.clone();
                inline.shader = None;
                o.material = Some(MaterialRef::Inline(inline));
            }
        }
        match self.scene.rebuilt(build) {
            Ok(mut s) => {
                for (built, wanted) in s.desc.objects.iter_mut().zip(&desc.objects) {
                    built.material = wanted.material.clone();
                }
                let s = s.with_last_good_user_shaders(&self.scene);
                self.scene = s;
                self.selected = self.selected.min(self.scene.objects.len().saturating_sub(1));
                Some(true)
            }
            Err(e) => {
                self.file_error = Some(format!("cannot undo: {e}"));
                None
            }
        }
    }

    /// The prompt's window, when the workbench waits on an answer.
    pub(super) fn prompt_window(&mut self, ui: &egui::Ui) {
        let Some(prompt) = self.prompt.clone() else { return };
        let mut answer = None;
        match prompt {
            Prompt::SceneChanged { path } => {
                egui::Window::new("The scene file changed on disk").collapsible(false).resizable(false).show(
                    ui.ctx(),
                    |ui| {
                        ui.label(format!(
                            "{} was changed by another program, and the workbench has unsaved edits.",
                            path.display()
                        ));
                        ui.horizontal(|ui| {
                            if ui
                                .button("Keep my edits")
                                .on_hover_text("The file stays as it is until you save")
                                .clicked()
                            {
                                answer = Some(Answer::KeepMine);
                            }
                            if ui
                                .button("Load the file")
                                .on_hover_text("Your edits can be had back with Undo")
                                .clicked()
                            {
                                answer = Some(Answer::LoadFile);
                            }
                        });
                    },
                );
            }
            Prompt::SaveConflict { files, .. } => {
                egui::Window::new("Files changed on disk").collapsible(false).resizable(false).show(ui.ctx(), |ui| {
                    ui.label("These files changed on disk since Kiln read them. Saving writes over those changes:");
                    for f in &files {
                        ui.monospace(f.display().to_string());
                    }
                    ui.horizontal(|ui| {
                        if ui.button("Write over them").clicked() {
                            answer = Some(Answer::WriteOver);
                        }
                        if ui.button("Cancel").clicked() {
                            answer = Some(Answer::Cancel);
                        }
                    });
                });
            }
            Prompt::ExportOverSource { out } => {
                egui::Window::new("Write over the original model?").collapsible(false).resizable(false).show(
                    ui.ctx(),
                    |ui| {
                        ui.label(format!(
                            "{} is the model this object is read from. Exporting there replaces the original file with the edited one.",
                            out.display()
                        ));
                        ui.horizontal(|ui| {
                            if ui.button("Write over the model").clicked() {
                                answer = Some(Answer::ExportOver(out.clone()));
                            }
                            if ui.button("Cancel").clicked() {
                                answer = Some(Answer::Cancel);
                            }
                        });
                    },
                );
            }
            Prompt::BuiltinMaterial { material, mut field, .. } => {
                egui::Window::new("Save the built-in material to a file").collapsible(false).resizable(false).show(ui.ctx(), |ui| {
                    ui.label(format!(
                        "builtin:{} is part of Kiln and cannot be written in place. Save copies it to a file in the scene's folder and points its objects at the copy:",
                        material.display_path().display()
                    ));
                    let edit = ui.add(egui::TextEdit::singleline(&mut field).desired_width(280.0));
                    if edit.changed()
                        && let Some(Prompt::BuiltinMaterial { field: f, .. }) = &mut self.prompt
                    {
                        *f = field.clone();
                    }
                    ui.horizontal(|ui| {
                        if ui.button("Save the copy").clicked() {
                            let file = field.clone();
                            answer = Some(Answer::CopyBuiltinTo(file));
                        }
                        if ui.button("Cancel").clicked() {
                            answer = Some(Answer::Cancel);
                        }
                    });
                });
            }
        }
        match answer {
            Some(Answer::ExportOver(out)) => {
                self.prompt = None;
                self.export_model_to(&out, crate::export::model::SourceFile::WriteOver);
            }
            Some(Answer::KeepMine) => self.keep_my_edits(),
            Some(Answer::LoadFile) => {
                self.reload.last = Some(self.load_scene_from_disk());
            }
            Some(Answer::WriteOver) => self.save_over_conflicts(),
            Some(Answer::CopyBuiltinTo(file)) => self.save_builtin_material_to(&file),
            Some(Answer::Cancel) => self.dismiss_prompt(),
            None => {}
        }
    }

    /// The notices of material files merged with edits kept, each with "Use the file's values".
    pub(super) fn material_notices_ui(&mut self, ui: &mut egui::Ui) {
        let mut take = None;
        let mut dismiss = None;
        for (i, n) in self.material_notices.iter().enumerate() {
            ui.colored_label(
                egui::Color32::YELLOW,
                format!(
                    "{} changed on disk. From the file: {}. Kept your edits: {}.",
                    n.file.display_path().display(),
                    if n.taken.is_empty() { "nothing new".into() } else { n.taken.join(", ") },
                    n.kept.join(", ")
                ),
            );
            ui.horizontal(|ui| {
                if ui
                    .button("Use the file's values")
                    .on_hover_text("Every field as the file has it; Undo brings your edits back")
                    .clicked()
                {
                    take = Some(n.file.clone());
                }
                if ui.button("Keep mine").clicked() {
                    dismiss = Some(i);
                }
            });
        }
        if let Some(f) = take {
            self.use_file_values(&f);
        }
        if let Some(i) = dismiss {
            self.material_notices.remove(i);
        }
    }
}

/// The assets of `files` (file → asset) whose file is among `changed`, each once.
fn touched<'a>(files: &'a [(PathBuf, AssetPath)], changed: &[PathBuf]) -> Vec<&'a AssetPath> {
    let mut out: Vec<&AssetPath> = Vec::new();
    for (_, asset) in files.iter().filter(|(f, _)| changed.contains(f)) {
        if !out.contains(&asset) {
            out.push(asset);
        }
    }
    out
}

/// `m`'s description as a material file in `dir` writes it: normalised, with its map and shader
/// paths rewritten to resolve from `dir` (they were written against `m.base`).
fn desc_written_from(m: &crate::material::Material, dir: &Path) -> MaterialDesc {
    let mut desc = m.normalised_desc().with_maps_relative_to(&m.base, dir);
    if let Some(shader) = &desc.shader
        && let Ok(a) = m.base.join(shader)
    {
        desc.shader = Some(a.relative_to(dir));
    }
    desc
}

/// What material file text reads as, normalised, without loading its shader or maps (a shader
/// being edited may not compile; the file's keys are still what they are).
fn normalised_file_desc(path: &Path, text: &str) -> Result<MaterialDesc, String> {
    let desc: MaterialDesc = toml::from_str(text).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut plain = desc.clone();
    plain.shader = None;
    let base = AssetPath::File(path.parent().map(Path::to_path_buf).unwrap_or_default());
    let m = plain.resolve("material", &base).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut normalised = m.normalised_desc();
    (normalised.shader, normalised.name) = (desc.shader, desc.name);
    Ok(normalised)
}

/// The new text of material file `path` holding `desc`: the file's own text with only the
/// changed keys rewritten, or a new file when there is none. A file that is there but does not
/// read as a material is refused rather than written over from scratch.
fn material_file_text(path: &Path, desc: &MaterialDesc) -> Result<String, String> {
    match std::fs::read_to_string(path) {
        Ok(text) => {
            let disk = normalised_file_desc(path, &text).map_err(|e| {
                format!("{e} (Kiln writes an edit into the file's own keys; fix the file, or save the material as a new file)")
            })?;
            merge::updated_file_text(&text, &disk, desc).map_err(|e| format!("{}: {e}", path.display()))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            merge::new_file_text(desc, "Written by the Kiln workbench.").map_err(|e| e.to_string())
        }
        Err(e) => Err(format!("{}: {e}", path.display())),
    }
}
