//! File watching for hot reload: `notify` in, changed file names out. Knows nothing else.
//!
//! Directories are watched, never single files: editors that save by writing a temporary file
//! and renaming it over the original (vim, JetBrains, VS Code's atomic save) replace the inode, and
//! a watch on the file itself would go quiet after the first save. Every path an event names
//! counts (both sides of a rename). Events are debounced; a file whose content hash did not
//! change is dropped (a no-op save, or a touch), and an empty file is held back and re-read on
//! the next poll, because an editor that truncates before writing shows one mid-save.

use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use notify::Watcher as _;

use super::content_hash;

/// Default quiet time after the last event before a batch is reported.
pub const DEFAULT_DEBOUNCE: Duration = Duration::from_millis(30);

/// File extensions a change to which matters to Kiln.
/// (A model's `.gltf` and `.bin` files too; the workbench keeps only the files its scene reads.)
const WATCHED: [&str; 10] = ["wgsl", "toml", "png", "jpg", "jpeg", "exr", "hdr", "glb", "gltf", "bin"];

fn is_editor_temp(name: &str) -> bool {
    name.ends_with('~')
        || name.ends_with(".swp")
        || name.ends_with(".swx")
        || name == "4913"
        || name.starts_with(".#")
        || name.ends_with(".tmp")
}

fn interesting(path: &Path) -> bool {
    let Some(name) = path.file_name().and_then(|n| n.to_str()) else { return false };
    if is_editor_temp(name) {
        return false;
    }
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| WATCHED.contains(&e.to_ascii_lowercase().as_str()))
}

pub struct FileWatcher {
    watcher: notify::RecommendedWatcher,
    events: mpsc::Receiver<PathBuf>,
    debounce: Duration,
    pending: BTreeSet<PathBuf>,
    first_event: Option<Instant>,
    last_event: Option<Instant>,
    reported_first_event: Option<Instant>,
    hashes: HashMap<PathBuf, u64>,
    dirs: Vec<PathBuf>,
}

#[derive(Debug, thiserror::Error)]
#[error("cannot watch {path}: {message}")]
pub struct WatchError {
    pub path: PathBuf,
    pub message: String,
}

impl FileWatcher {
    /// Watches `dirs` (non-recursively). `wake` is called from the watcher's thread on every
    /// event, so an idle UI can sleep until something changes.
    pub fn new(dirs: &[PathBuf], debounce: Duration, wake: impl Fn() + Send + 'static) -> Result<Self, WatchError> {
        let (tx, rx) = mpsc::channel();
        let watcher = notify::recommended_watcher(move |res: notify::Result<notify::Event>| {
            let Ok(event) = res else { return };
            if matches!(event.kind, notify::EventKind::Access(_)) {
                return;
            }
            for p in event.paths {
                if interesting(&p) {
                    let _ = tx.send(p);
                }
            }
            wake();
        })
        .map_err(|e| WatchError { path: PathBuf::new(), message: e.to_string() })?;
        let mut w = FileWatcher {
            watcher,
            events: rx,
            debounce,
            pending: BTreeSet::new(),
            first_event: None,
            last_event: None,
            reported_first_event: None,
            hashes: HashMap::new(),
            dirs: Vec::new(),
        };
        for dir in dirs {
            w.watch_dir(dir)?;
        }
        Ok(w)
    }

    /// Starts watching one more folder (a texture dropped from elsewhere); a folder already
    /// watched is left as it is.
    pub fn watch_dir(&mut self, dir: &Path) -> Result<(), WatchError> {
        if self.dirs.iter().any(|d| d == dir) {
            return Ok(());
        }
        self.watcher
            .watch(dir, notify::RecursiveMode::NonRecursive)
            .map_err(|e| WatchError { path: dir.to_path_buf(), message: e.to_string() })?;
        self.dirs.push(dir.to_path_buf());
        // Remember what is there now, so that a save without a change is recognised.
        if let Ok(entries) = std::fs::read_dir(dir) {
            for e in entries.flatten() {
                let p = e.path();
                if interesting(&p) {
                    if let Ok(bytes) = std::fs::read(&p) {
                        self.hashes.insert(p, content_hash(&bytes));
                    }
                }
            }
        }
        Ok(())
    }

    /// The folders being watched.
    pub fn dirs(&self) -> &[PathBuf] {
        &self.dirs
    }

    /// Files whose content changed, once no event has arrived for the debounce time; empty until
    /// then. A deleted file is reported (its users must learn it is gone); an empty file is not,
    /// until it has content.
    pub fn poll(&mut self) -> Vec<PathBuf> {
        while let Ok(p) = self.events.try_recv() {
            self.pending.insert(p);
            let now = Instant::now();
            self.first_event.get_or_insert(now);
            self.last_event = Some(now);
        }
        match self.last_event {
            Some(t) if t.elapsed() >= self.debounce && !self.pending.is_empty() => {}
            _ => return Vec::new(),
        }
        let mut changed = Vec::new();
        let mut held = BTreeSet::new();
        for p in std::mem::take(&mut self.pending) {
            match std::fs::read(&p) {
                Ok(bytes)
                    if bytes.iter().all(|b| b.is_ascii_whitespace())
                        && p.extension().is_some_and(|e| e == "wgsl" || e == "toml") =>
                {
                    held.insert(p);
                }
                Ok(bytes) => {
                    let h = content_hash(&bytes);
                    if self.hashes.insert(p.clone(), h) != Some(h) {
                        changed.push(p);
                    }
                }
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                    if self.hashes.remove(&p).is_some() {
                        changed.push(p);
                    }
                }
                Err(_) => {
                    held.insert(p);
                }
            }
        }
        if !held.is_empty() {
            self.pending = held;
            self.last_event = Some(Instant::now());
        }
        if !changed.is_empty() {
            self.reported_first_event = self.first_event.take();
        }
        changed
    }

    /// When the first event of the last reported batch arrived: the start of a reload's latency.
    pub fn last_batch_started(&self) -> Option<Instant> {
        self.reported_first_event
    }

    /// Whether events are waiting to settle (the caller should poll again soon).
    pub fn is_settling(&self) -> bool {
        !self.pending.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn editor_temp_files_are_ignored() {
        assert!(!interesting(Path::new("/s/.brdf.wgsl.swp")));
        assert!(!interesting(Path::new("/s/brdf.wgsl~")));
        assert!(!interesting(Path::new("/s/4913")));
        assert!(interesting(Path::new("/s/brdf.wgsl")));
        assert!(interesting(Path::new("/m/gold.toml")));
        assert!(!interesting(Path::new("/s/notes.txt")));
    }
}
