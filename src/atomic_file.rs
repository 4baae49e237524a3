//! Every file Kiln writes goes through here, so that nothing is lost: the bytes go to a temporary
//! file in the target's own folder, are flushed to disk, and only then is the temporary renamed
//! over the target. A rename within one folder is atomic, so a reader (or an editor, or the hot
//! reload watcher) sees the old file or the new one, never half of either, and a write that
//! fails (disk full, permission denied, an encoder error, a crash) leaves the old file as it was.
//! Temporaries are named `.kiln-*.tmp`, which the watcher ignores.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// A file that could not be written; the old one, if any, is untouched.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {source}", path.display())]
pub struct WriteError {
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

/// Writes `bytes` to `path` atomically.
pub fn write(path: &Path, bytes: impl AsRef<[u8]>) -> Result<(), WriteError> {
    write_with(path, |w| w.write_all(bytes.as_ref()))
}

/// Writes to `path` atomically whatever `fill` writes; when `fill` fails, nothing is renamed.
pub fn write_with(
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), WriteError> {
    write_through(&RealFileSystem, path, fill)
}

/// The file-system steps of an atomic write, each of which can fail: a read-only folder refuses
/// the temporary, a full disk fails the flush, a rename can be refused. Tests make each fail.
pub trait FileSystem {
    fn create_temp(&self, dir: &Path) -> std::io::Result<tempfile::NamedTempFile>;
    fn sync(&self, file: &std::fs::File) -> std::io::Result<()>;
    fn rename(&self, temp: tempfile::TempPath, to: &Path) -> std::io::Result<()>;
}

/// The real file system.
pub struct RealFileSystem;

impl FileSystem for RealFileSystem {
    fn create_temp(&self, dir: &Path) -> std::io::Result<tempfile::NamedTempFile> {
        tempfile::Builder::new().prefix(".kiln-").suffix(".tmp").tempfile_in(dir)
    }

    fn sync(&self, file: &std::fs::File) -> std::io::Result<()> {
        file.sync_all()
    }

    fn rename(&self, temp: tempfile::TempPath, to: &Path) -> std::io::Result<()> {
        temp.persist(to).map_err(|e| e.error)
    }
}

/// [`write_with`] through the steps of `fs`. A failed step removes the temporary (it is
/// dropped) and leaves `path` as it was.
pub fn write_through(
    fs: &dyn FileSystem,
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), WriteError> {
    let err = |source| WriteError { path: path.to_path_buf(), source };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let temp = fs.create_temp(dir).map_err(err)?;
    let (file, temp_path) = temp.into_parts();
    let mut writer = BufWriter::new(file);
    fill(&mut writer).map_err(err)?;
    let file = writer.into_inner().map_err(|e| err(e.into_error()))?;
    fs.sync(&file).map_err(err)?;
    drop(file);
    fs.rename(temp_path, path).map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leftovers(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter(|n| n.ends_with(".tmp"))
            .collect()
    }

    #[test]
    fn write_replaces_the_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("scene.toml");
        std::fs::write(&path, "old").unwrap();
        write(&path, "new").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        assert!(leftovers(dir.path()).is_empty());
    }

    #[test]
    fn a_write_that_fails_midway_leaves_the_old_file_intact() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("final.exr");
        std::fs::write(&path, "the old render").unwrap();
        let result = write_with(&path, |w| {
            w.write_all(b"half of a new")?;
            Err(std::io::Error::other("disk full"))
        });
        let e = result.unwrap_err();
        assert!(e.to_string().contains("final.exr") && e.to_string().contains("disk full"), "{e}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "the old render");
        assert!(leftovers(dir.path()).is_empty(), "the temporary is removed: {:?}", leftovers(dir.path()));
    }

    /// A file system whose `fail` step fails with `kind`, as a read-only folder, a full disk or
    /// a refused rename do.
    struct Failing {
        fail: &'static str,
        kind: std::io::ErrorKind,
    }

    impl FileSystem for Failing {
        fn create_temp(&self, dir: &Path) -> std::io::Result<tempfile::NamedTempFile> {
            if self.fail == "create" {
                return Err(std::io::Error::new(self.kind, "read-only file system"));
            }
            RealFileSystem.create_temp(dir)
        }

        fn sync(&self, file: &std::fs::File) -> std::io::Result<()> {
            if self.fail == "sync" {
                return Err(std::io::Error::new(self.kind, "no space left on device"));
            }
            RealFileSystem.sync(file)
        }

        fn rename(&self, temp: tempfile::TempPath, to: &Path) -> std::io::Result<()> {
            if self.fail == "rename" {
                return Err(std::io::Error::new(self.kind, "permission denied"));
            }
            RealFileSystem.rename(temp, to)
        }
    }

    #[test]
    fn every_failing_step_leaves_the_old_file_intact_and_says_why() {
        use std::io::ErrorKind::*;
        for (step, kind, why) in [
            ("create", ReadOnlyFilesystem, "read-only"),
            ("sync", StorageFull, "no space"),
            ("rename", PermissionDenied, "permission denied"),
        ] {
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("scene.toml");
            write(&path, "the saved scene").unwrap();
            let e = write_through(&Failing { fail: step, kind }, &path, |w| w.write_all(b"the new scene")).unwrap_err();
            assert!(e.to_string().contains("scene.toml") && e.to_string().contains(why), "{step}: {e}");
            assert_eq!(e.source.kind(), kind);
            assert_eq!(std::fs::read_to_string(&path).unwrap(), "the saved scene", "{step}");
            assert!(leftovers(dir.path()).is_empty(), "{step}: {:?}", leftovers(dir.path()));
        }
    }

    #[test]
    fn a_missing_folder_is_an_error_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("no/such/folder/report.json");
        let e = write(&path, "{}").unwrap_err();
        assert!(e.to_string().contains("report.json"), "{e}");
    }
}
