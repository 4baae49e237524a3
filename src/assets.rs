//! Where scene inputs come from: files on disk, or the copies compiled into the binary.
//!
//! `kiln render` with no scene must work from any directory, so the default scene, the shipped
//! materials and their maps are embedded. A path in the embedded default scene resolves against
//! the working directory first (so a user's edited `materials/gold.toml` wins), then against the
//! embedded copies. Paths in a scene file on disk resolve against that file's folder only.

use std::path::{Component, Path, PathBuf};

/// Files compiled into the binary, by their path relative to the repository root.
pub static BUILTIN: &[(&str, &[u8])] = &[
    ("assets/scenes/default.toml", include_bytes!("../assets/scenes/default.toml")),
    ("assets/scenes/hard_cases.toml", include_bytes!("../assets/scenes/hard_cases.toml")),
    ("assets/scenes/bench_spheres.toml", include_bytes!("../assets/scenes/bench_spheres.toml")),
    ("assets/scenes/bench_grazing.toml", include_bytes!("../assets/scenes/bench_grazing.toml")),
    ("assets/scenes/bench_textured.toml", include_bytes!("../assets/scenes/bench_textured.toml")),
    ("assets/scenes/bench_environment.toml", include_bytes!("../assets/scenes/bench_environment.toml")),
    ("materials/gold.toml", include_bytes!("../materials/gold.toml")),
    ("materials/copper.toml", include_bytes!("../materials/copper.toml")),
    ("materials/rough_plastic.toml", include_bytes!("../materials/rough_plastic.toml")),
    ("materials/polished_steel.toml", include_bytes!("../materials/polished_steel.toml")),
    ("materials/worn_tiles.toml", include_bytes!("../materials/worn_tiles.toml")),
    ("materials/white_clay.toml", include_bytes!("../materials/white_clay.toml")),
    ("materials/checker.toml", include_bytes!("../materials/checker.toml")),
    ("materials/triplanar_tiles.toml", include_bytes!("../materials/triplanar_tiles.toml")),
    ("materials/blinn_phong.toml", include_bytes!("../materials/blinn_phong.toml")),
    ("assets/textures/tiles_albedo.png", include_bytes!("../assets/textures/tiles_albedo.png")),
    ("assets/textures/tiles_roughness.png", include_bytes!("../assets/textures/tiles_roughness.png")),
    ("assets/textures/tiles_metallic.png", include_bytes!("../assets/textures/tiles_metallic.png")),
    ("assets/textures/tiles_normal.png", include_bytes!("../assets/textures/tiles_normal.png")),
    ("assets/models/bunny.glb", include_bytes!("../assets/models/bunny.glb")),
    ("assets/environments/studio.exr", include_bytes!("../assets/environments/studio.exr")),
    ("assets/environments/park.exr", include_bytes!("../assets/environments/park.exr")),
    ("assets/environments/apartment.exr", include_bytes!("../assets/environments/apartment.exr")),
    ("shaders/user/vignette.wgsl", include_bytes!("../shaders/user/vignette.wgsl")),
    ("shaders/user/chromatic_aberration.wgsl", include_bytes!("../shaders/user/chromatic_aberration.wgsl")),
    ("shaders/user/sharpen.wgsl", include_bytes!("../shaders/user/sharpen.wgsl")),
    ("shaders/user/depth_fog.wgsl", include_bytes!("../shaders/user/depth_fog.wgsl")),
    ("shaders/user/checker.wgsl", include_bytes!("../shaders/user/checker.wgsl")),
    ("shaders/user/triplanar.wgsl", include_bytes!("../shaders/user/triplanar.wgsl")),
    ("shaders/user/blinn_phong.wgsl", include_bytes!("../shaders/user/blinn_phong.wgsl")),
];

/// Prefix that names an embedded asset in a file: `builtin:materials/gold.toml`. Settings files
/// written for a render of the embedded default scene use it, so they resolve from any folder.
pub const BUILTIN_PREFIX: &str = "builtin:";

/// The embedded default scene's name, as shown in messages.
pub const DEFAULT_SCENE: &str = "assets/scenes/default.toml";

#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum AssetError {
    #[error("{path}: cannot read: {message}")]
    Read { path: PathBuf, message: String },
    #[error("{path}: not found")]
    NotFound { path: PathBuf },
    #[error("{path}: not found in the working directory nor in Kiln's built-in assets")]
    NotBuiltin { path: PathBuf },
    #[error("{path}: is not valid UTF-8 text")]
    NotText { path: PathBuf },
}

/// A file on disk, or a built-in file with a working-directory override.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum AssetPath {
    File(PathBuf),
    /// A built-in path, relative to the repository root (`materials/gold.toml`).
    Builtin(String),
}

/// Joins and removes `.` and `..` without touching the file system.
pub fn normalize(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if !out.pop() {
                    out.push("..");
                }
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
}

pub fn builtin_bytes(name: &str) -> Option<&'static [u8]> {
    BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, b)| *b)
}

impl AssetPath {
    /// `rel` resolved against this folder (absolute paths stay as they are).
    pub fn join(&self, rel: &str) -> Result<AssetPath, AssetError> {
        if let Some(name) = rel.strip_prefix(BUILTIN_PREFIX) {
            let name = normalize(Path::new(name)).to_string_lossy().replace('\\', "/");
            // `builtin:environments/studio.exr` names `assets/environments/studio.exr`.
            let name = match name.strip_prefix("environments/") {
                Some(_) => format!("assets/{name}"),
                None => name,
            };
            return Ok(AssetPath::Builtin(name));
        }
        let p = Path::new(rel);
        if p.is_absolute() {
            return Ok(AssetPath::File(p.to_path_buf()));
        }
        Ok(match self {
            AssetPath::File(dir) => AssetPath::File(normalize(&dir.join(p))),
            AssetPath::Builtin(dir) => {
                AssetPath::Builtin(normalize(&Path::new(dir).join(p)).to_string_lossy().replace('\\', "/"))
            }
        })
    }

    /// The folder holding this file.
    pub fn parent(&self) -> AssetPath {
        match self {
            AssetPath::File(p) => AssetPath::File(p.parent().map(Path::to_path_buf).unwrap_or_default()),
            AssetPath::Builtin(p) => {
                AssetPath::Builtin(Path::new(p).parent().map(|d| d.to_string_lossy().into_owned()).unwrap_or_default())
            }
        }
    }

    /// The path as a user would type it.
    pub fn display_path(&self) -> PathBuf {
        match self {
            AssetPath::File(p) => p.clone(),
            AssetPath::Builtin(p) => PathBuf::from(p),
        }
    }

    /// The file on disk that provides this asset now, if any.
    pub fn disk_path(&self) -> Option<PathBuf> {
        match self {
            AssetPath::File(p) => Some(p.clone()),
            AssetPath::Builtin(p) => Path::new(p).is_file().then(|| PathBuf::from(p)),
        }
    }

    pub fn read_bytes(&self) -> Result<Vec<u8>, AssetError> {
        if let Some(p) = self.disk_path() {
            return std::fs::read(&p).map_err(|e| {
                if e.kind() == std::io::ErrorKind::NotFound {
                    AssetError::NotFound { path: p.clone() }
                } else {
                    AssetError::Read { path: p.clone(), message: e.to_string() }
                }
            });
        }
        match self {
            AssetPath::Builtin(name) => builtin_bytes(name)
                .map(<[u8]>::to_vec)
                .ok_or_else(|| AssetError::NotBuiltin { path: PathBuf::from(name) }),
            AssetPath::File(p) => Err(AssetError::NotFound { path: p.clone() }),
        }
    }

    pub fn read_to_string(&self) -> Result<String, AssetError> {
        String::from_utf8(self.read_bytes()?).map_err(|_| AssetError::NotText { path: self.display_path() })
    }

    /// The path to write into a settings file in `dir`, so that it resolves to this asset again.
    /// A built-in asset without a disk copy is written as `builtin:<name>`.
    pub fn relative_to(&self, dir: &Path) -> String {
        match self.disk_path() {
            Some(p) => {
                let abs = std::path::absolute(&p).unwrap_or(p);
                let base = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
                relative_path(&abs, &base).unwrap_or(abs).to_string_lossy().replace('\\', "/")
            }
            None => format!("{BUILTIN_PREFIX}{}", self.display_path().to_string_lossy()),
        }
    }
}

/// `path` relative to `base` (both absolute).
fn relative_path(path: &Path, base: &Path) -> Option<PathBuf> {
    let path = normalize(path);
    let base = normalize(base);
    let pc: Vec<_> = path.components().collect();
    let bc: Vec<_> = base.components().collect();
    if pc.first() != bc.first() {
        return None;
    }
    let common = pc.iter().zip(&bc).take_while(|(a, b)| a == b).count();
    let mut out = PathBuf::new();
    for _ in common..bc.len() {
        out.push("..");
    }
    for c in &pc[common..] {
        out.push(c.as_os_str());
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_walk_up_and_down() {
        assert_eq!(
            relative_path(Path::new("/a/b/c.png"), Path::new("/a/x/y")).unwrap(),
            PathBuf::from("../../b/c.png")
        );
        assert_eq!(relative_path(Path::new("/a/b/c.png"), Path::new("/a/b")).unwrap(), PathBuf::from("c.png"));
    }

    #[test]
    fn builtin_join_normalizes() {
        let base = AssetPath::Builtin("assets/scenes".into());
        assert_eq!(base.join("../../materials/gold.toml").unwrap(), AssetPath::Builtin("materials/gold.toml".into()));
    }

    #[test]
    fn builtin_prefix_resolves_from_any_folder_and_round_trips() {
        let anywhere = AssetPath::File(PathBuf::from("/tmp/somewhere"));
        let a = anywhere.join("builtin:assets/textures/tiles_albedo.png").unwrap();
        assert_eq!(a, AssetPath::Builtin("assets/textures/tiles_albedo.png".into()));
        assert!(a.read_bytes().is_ok());
        // Run from a folder without a disk copy, the asset is written with the prefix again.
        let cwd = std::env::current_dir().unwrap();
        if a.disk_path().is_none() {
            assert_eq!(a.relative_to(&cwd), "builtin:assets/textures/tiles_albedo.png");
        }
    }

    #[test]
    fn every_builtin_asset_is_present() {
        for (name, bytes) in BUILTIN {
            assert!(!bytes.is_empty(), "{name} is empty");
        }
    }
}
