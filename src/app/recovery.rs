//! Recovery copies of unsaved edits, so that a crash loses at most the last few seconds.
//!
//! While the document has unsaved changes the workbench writes it, as a scene file `kiln render`
//! reads, into the recovery folder: on each undo step and at least every [`INTERVAL`]. A save, or
//! closing the window, removes the copy. A copy whose process is gone is what a crash left: the
//! next start offers to restore it (as unsaved edits of the original file) or to discard it.
//!
//! The folder is `KILN_RECOVERY_DIR` when set, else `kiln/recovery` in the OS's local data folder
//! (`~/.local/share` on Linux, `%LOCALAPPDATA%` on Windows, `~/Library/Application Support` on
//! macOS). Each copy is one TOML file, written atomically; its first line holds what it recovers
//! as a JSON comment, so the file stays a plain scene file.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::scene::Scene;

/// A copy is written at least this often while there are unsaved edits.
pub const INTERVAL: Duration = Duration::from_secs(30);

/// The first line's marker.
const MARKER: &str = "# kiln-recovery ";

/// What a recovery copy recovers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecoveryInfo {
    /// The scene file the edits belong to; `None` for a scene never saved.
    pub original: Option<PathBuf>,
    /// The process that wrote it.
    pub pid: u32,
    /// Seconds since the Unix epoch.
    pub saved_at: u64,
}

/// A copy found in the recovery folder.
#[derive(Debug, Clone, PartialEq)]
pub struct FoundCopy {
    pub file: PathBuf,
    pub info: RecoveryInfo,
}

/// The recovery folder: `KILN_RECOVERY_DIR`, or the OS's local data folder.
pub fn default_dir() -> Option<PathBuf> {
    std::env::var_os("KILN_RECOVERY_DIR")
        .map(PathBuf::from)
        .or_else(|| dirs::data_local_dir().map(|d| d.join("kiln").join("recovery")))
}

/// Whether process `pid` is running (on Linux; elsewhere only this process counts as running,
/// so a copy left by another instance is offered too).
pub fn process_alive(pid: u32) -> bool {
    pid == std::process::id() || (cfg!(target_os = "linux") && Path::new(&format!("/proc/{pid}")).exists())
}

/// The copies in `dir` whose writer `alive` says is gone, newest first.
pub fn find(dir: &Path, alive: impl Fn(u32) -> bool) -> Vec<FoundCopy> {
    let mut out: Vec<FoundCopy> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .filter_map(|file| {
            let text = std::fs::read_to_string(&file).ok()?;
            let info: RecoveryInfo = serde_json::from_str(text.lines().next()?.strip_prefix(MARKER)?).ok()?;
            (!alive(info.pid)).then_some(FoundCopy { file, info })
        })
        .collect();
    out.sort_by_key(|c| std::cmp::Reverse(c.info.saved_at));
    out
}

/// The copy this workbench keeps of its document.
#[derive(Debug)]
pub struct Recovery {
    dir: PathBuf,
    /// The copy's file: one per document and process.
    file: PathBuf,
    original: Option<PathBuf>,
    /// The text last written, so an unchanged document is not written again.
    last_text: Option<String>,
    last_write: Instant,
    /// Why the last write failed, shown in the menu bar.
    pub error: Option<String>,
}

impl Recovery {
    /// Copies of the document at `original` (`None`: not yet saved) go into `dir`.
    pub fn new(dir: PathBuf, original: Option<&Path>) -> Self {
        let original = original.map(|p| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf()));
        let stem = original
            .as_ref()
            .and_then(|p| p.file_stem())
            .map(|s| s.to_string_lossy().chars().filter(|c| c.is_alphanumeric() || *c == '_' || *c == '-').collect())
            .filter(|s: &String| !s.is_empty())
            .unwrap_or_else(|| "untitled".into());
        let key =
            crate::shaders::content_hash(original.as_deref().unwrap_or(Path::new("")).to_string_lossy().as_bytes());
        let file = dir.join(format!("{stem}-{:08x}-{}.toml", key as u32, std::process::id()));
        Recovery { dir, file, original, last_text: None, last_write: Instant::now(), error: None }
    }

    pub fn file(&self) -> &Path {
        &self.file
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The document the copies belong to (absolute).
    pub fn original(&self) -> Option<&Path> {
        self.original.as_deref()
    }

    /// Whether a copy was written and not cleared since.
    pub fn holds_copy(&self) -> bool {
        self.last_text.is_some()
    }

    /// Whether the periodic copy is due.
    pub fn due(&self) -> bool {
        self.last_write.elapsed() >= INTERVAL
    }

    /// Writes `scene` as the copy, unless it is what the copy already holds.
    pub fn write(&mut self, scene: &Scene) {
        self.last_write = Instant::now();
        let body = match super::document::scene_toml(scene, &self.file) {
            Ok(b) => b,
            Err(e) => {
                self.error = Some(format!("recovery copy: {e}"));
                return;
            }
        };
        if self.last_text.as_deref() == Some(body.as_str()) {
            return;
        }
        let saved_at = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
        let info = RecoveryInfo { original: self.original.clone(), pid: std::process::id(), saved_at };
        let text = format!("{MARKER}{}\n{body}", serde_json::to_string(&info).expect("info serialises"));
        let written = std::fs::create_dir_all(&self.dir)
            .map_err(|e| format!("{}: {e}", self.dir.display()))
            .and_then(|()| crate::atomic_file::write(&self.file, &text).map_err(|e| e.to_string()));
        match written {
            Ok(()) => {
                self.last_text = Some(body);
                self.error = None;
            }
            Err(e) => self.error = Some(format!("recovery copy not written: {e}")),
        }
    }

    /// Removes the copy: the edits are saved, or were let go.
    pub fn clear(&mut self) {
        let _ = std::fs::remove_file(&self.file);
        self.last_text = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_copy_of_a_running_process_is_not_offered_and_one_of_a_gone_process_is() {
        let dir = tempfile::tempdir().unwrap();
        let scene = Scene::load(None, &[]).unwrap();
        let mut r = Recovery::new(dir.path().to_path_buf(), Some(Path::new("/work/scene.toml")));
        r.write(&scene);
        assert!(r.error.is_none(), "{:?}", r.error);
        assert!(find(dir.path(), process_alive).is_empty(), "this process is running");
        let found = find(dir.path(), |_| false);
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].info.original.as_deref(), Some(Path::new("/work/scene.toml")));
        assert_eq!(found[0].info.pid, std::process::id());
        // The copy is a scene file as it stands.
        Scene::load(Some(&found[0].file), &[]).unwrap();
        r.clear();
        assert!(find(dir.path(), |_| false).is_empty());
    }

    #[test]
    fn a_copy_that_cannot_be_written_says_why() {
        let dir = tempfile::tempdir().unwrap();
        let blocker = dir.path().join("file");
        crate::atomic_file::write(&blocker, "").unwrap();
        // The recovery folder would have to be inside a file.
        let mut r = Recovery::new(blocker.join("recovery"), None);
        r.write(&Scene::load(None, &[]).unwrap());
        assert!(r.error.as_deref().is_some_and(|e| e.contains("recovery copy not written")), "{:?}", r.error);
    }
}

/// The workbench's side of recovery: where the copy is kept, the copies offered at start, and
/// keeping the copy in step with the document.
mod workbench {
    use super::super::*;

    impl Workbench {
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
        pub(in crate::app) fn sync_recovery(&mut self) {
            let Some(r) = &mut self.recovery else { return };
            let want = self.path.as_deref().map(|p| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf()));
            if r.original() != want.as_deref() {
                r.clear();
                let dir = r.dir().to_path_buf();
                *r = recovery::Recovery::new(dir, self.path.as_deref());
            }
        }

        /// Writes the recovery copy on an undo step, or when the periodic copy is due, while there
        /// are unsaved edits; removes it once there are none.
        pub(in crate::app) fn recovery_step(&mut self, stepped: bool, unsaved: bool) {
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
        pub(in crate::app) fn recovery_window(&mut self, ui: &egui::Ui) {
            if self.pending_recovery.is_empty() {
                return;
            }
            let mut action = None;
            egui::Window::new("Restore unsaved edits?").collapsible(false).resizable(false).show(ui.ctx(), |ui| {
                ui.label("Kiln did not close cleanly. It kept copies of these unsaved edits:");
                let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
                for (i, copy) in self.pending_recovery.iter().enumerate() {
                    let what =
                        copy.info.original.as_ref().map_or("an unsaved scene".into(), |p| p.display().to_string());
                    let ago = now.saturating_sub(copy.info.saved_at);
                    ui.horizontal(|ui| {
                        ui.label(format!("{what}, {} ago", human_duration(ago)));
                        if ui
                            .button("Restore")
                            .on_hover_text("Open the edits, unsaved, over the file as saved")
                            .clicked()
                        {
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
    }
}
