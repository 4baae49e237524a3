//! The shader library: loading, `#import` composition, shader defines and naga validation.
//!
//! No `wgpu` here: this module turns WGSL files into validated, composed source text plus a
//! source map, and turns naga's errors into [`ShaderDiagnostic`]s that point at the original
//! file, line and column. The shaders are compiled into the binary so that `kiln render` works
//! from any directory; when a `shaders/` folder is given, the files on disk win.

pub mod params;
pub mod preprocess;
pub mod user;
pub mod watcher;

use std::path::{Path, PathBuf};

pub use preprocess::{ComposedSource, SourceLine};

/// Every shader file shipped with Kiln (every `.wgsl` file of `shaders/`), by file name, in
/// name order; `build.rs` writes the table.
pub static EMBEDDED: &[(&str, &str)] = include!(concat!(env!("OUT_DIR"), "/embedded_shaders.rs"));

/// A problem in a shader, located in the file the user edits (not the composed text).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ShaderDiagnostic {
    /// File name relative to the shader root (`brdf.wgsl`).
    pub file: String,
    /// 1-based line, where known.
    pub line: Option<u32>,
    /// 1-based column in characters, where known.
    pub column: Option<u32>,
    pub message: String,
    /// The offending source line, where known.
    pub source_line: Option<String>,
}

impl std::fmt::Display for ShaderDiagnostic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
            if let Some(c) = self.column {
                write!(f, ":{c}")?;
            }
        }
        write!(f, ": error: {}", self.message)?;
        if let (Some(src), Some(l), Some(c)) = (&self.source_line, self.line, self.column) {
            let gutter = l.to_string().len();
            write!(
                f,
                "\n{:gutter$} |\n{l} | {src}\n{:gutter$} | {}^",
                "",
                "",
                " ".repeat(c.saturating_sub(1) as usize)
            )?;
        }
        Ok(())
    }
}

#[derive(Debug, Clone, thiserror::Error)]
pub enum ShaderError {
    #[error("{0}")]
    Diagnostic(ShaderDiagnostic),
    #[error("shader `{name}` not found in {}", match root { Some(r) => r.display().to_string(), None => "Kiln's embedded shaders".into() })]
    NotFound { name: String, root: Option<PathBuf> },
    #[error("cannot read shader {path}: {message}")]
    Read { path: PathBuf, message: String },
    /// Several problems at once (the annotations of a `struct Params`), each located.
    #[error("{}", .0.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n"))]
    Diagnostics(Vec<ShaderDiagnostic>),
}

impl ShaderError {
    pub fn diagnostic(&self) -> Option<&ShaderDiagnostic> {
        match self {
            ShaderError::Diagnostic(d) => Some(d),
            ShaderError::Diagnostics(d) => d.first(),
            _ => None,
        }
    }
}

/// A composed, validated shader, ready for a GPU module.
#[derive(Debug, Clone)]
pub struct ValidatedShader {
    pub name: String,
    pub composed: ComposedSource,
    pub module: naga::Module,
    pub info: naga::valid::ModuleInfo,
}

/// Where shader files are read from, and what the validator accepts.
#[derive(Debug, Clone, Default)]
pub struct ShaderLibrary {
    /// A folder whose files override the embedded ones.
    root: Option<PathBuf>,
    /// What the device can do. The renderer sets it from the device's features, so a shader the
    /// device would reject is rejected here first, with a located diagnostic.
    capabilities: naga::valid::Capabilities,
}

/// FNV-1a, 64-bit: a stable content hash for provenance records (not for security).
pub fn content_hash(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ *b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

impl ShaderLibrary {
    /// The embedded shaders only.
    pub fn embedded() -> Self {
        ShaderLibrary::default()
    }

    /// Files in `dir` win over the embedded ones.
    pub fn with_root(dir: impl Into<PathBuf>) -> Self {
        ShaderLibrary { root: Some(dir.into()), ..Default::default() }
    }

    /// The same library, validating against `capabilities` (those of the device in use).
    pub fn with_capabilities(mut self, capabilities: naga::valid::Capabilities) -> Self {
        self.capabilities = capabilities;
        self
    }

    /// `dir` when given (`--shaders DIR`); else `shaders/` in the working directory when it
    /// holds Kiln's shaders; else the embedded shaders.
    pub fn from_dir_or_cwd(dir: Option<&Path>) -> Self {
        match dir {
            Some(d) => Self::with_root(d),
            None => Self::from_working_dir(),
        }
    }

    /// `shaders/` in the working directory when it exists, else the embedded shaders.
    pub fn from_working_dir() -> Self {
        let dir = Path::new("shaders");
        if dir.join("pbr_forward.wgsl").is_file() { Self::with_root(dir) } else { Self::embedded() }
    }

    pub fn root(&self) -> Option<&Path> {
        self.root.as_deref()
    }

    /// The text of one shader file.
    pub fn read(&self, name: &str) -> Result<String, ShaderError> {
        if let Some(root) = &self.root {
            let path = root.join(name);
            match std::fs::read_to_string(&path) {
                Ok(t) => return Ok(t),
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => {
                    return Err(ShaderError::Read { path, message: e.to_string() });
                }
            }
            if EMBEDDED.iter().all(|(n, _)| *n != name) {
                return Err(ShaderError::NotFound { name: name.into(), root: Some(root.clone()) });
            }
        }
        EMBEDDED
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| t.to_string())
            .ok_or_else(|| ShaderError::NotFound { name: name.into(), root: None })
    }

    /// Composes `name` with its imports under `defines`, then parses and validates it with naga.
    pub fn load(&self, name: &str, defines: &[&str]) -> Result<ValidatedShader, ShaderError> {
        let composed = preprocess::compose(name, defines, &mut |n| self.read(n))?;
        self.validate(name, composed)
    }

    /// Parses and validates composed text with naga, locating any error in its original file.
    pub fn validate(&self, name: &str, composed: ComposedSource) -> Result<ValidatedShader, ShaderError> {
        let module = Self::parse(&composed)?;
        let mut validator = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), self.capabilities);
        let info = validator.validate(&module).map_err(|e| {
            let loc = e.location(&composed.text);
            let mut message = e.as_inner().to_string();
            let mut source = std::error::Error::source(e.as_inner());
            while let Some(s) = source {
                message.push_str(": ");
                message.push_str(&s.to_string());
                source = s.source();
            }
            ShaderError::Diagnostic(composed.diagnostic(loc.map(|l| (l.line_number, l.line_position)), message))
        })?;
        Ok(ValidatedShader { name: name.into(), composed, module, info })
    }

    /// Parses composed text with naga, without validating it (struct layouts are known after
    /// parsing), locating any error in its original file.
    pub fn parse(composed: &ComposedSource) -> Result<naga::Module, ShaderError> {
        naga::front::wgsl::parse_str(&composed.text).map_err(|e| {
            let loc = e.location(&composed.text);
            ShaderError::Diagnostic(
                composed.diagnostic(loc.map(|l| (l.line_number, l.line_position)), e.message().to_string()),
            )
        })
    }

    /// Every shader file name: the `.wgsl` files of the root folder, or the embedded ones.
    pub fn file_names(&self) -> Vec<String> {
        let mut names: Vec<String> = match &self.root {
            Some(root) => std::fs::read_dir(root)
                .map(|d| {
                    d.filter_map(|e| e.ok())
                        .filter_map(|e| e.file_name().into_string().ok())
                        .filter(|n| n.ends_with(".wgsl"))
                        .collect()
                })
                .unwrap_or_default(),
            None => EMBEDDED.iter().map(|(n, _)| n.to_string()).collect(),
        };
        names.sort();
        names
    }

    /// Every file `name` is composed from, under any of its shader defines: a change to one of
    /// them means `name` must be rebuilt. A file that fails to compose counts only itself.
    pub fn files_of(&self, name: &str) -> Vec<String> {
        let mut files = vec![name.to_string()];
        for defines in [Vec::new(), self.defines_of(name)] {
            let d: Vec<&str> = defines.iter().map(String::as_str).collect();
            if let Ok(c) = preprocess::compose(name, &d, &mut |n| self.read(n)) {
                for f in c.files {
                    if !files.contains(&f) {
                        files.push(f);
                    }
                }
            }
        }
        files
    }

    /// The shader defines `name` and its imports test with `#ifdef` / `#ifndef`.
    fn defines_of(&self, name: &str) -> Vec<String> {
        let mut defines: Vec<String> = Vec::new();
        let mut seen = Vec::new();
        let mut pending = vec![name.to_string()];
        while let Some(file) = pending.pop() {
            if seen.contains(&file) {
                continue;
            }
            let Ok(text) = self.read(&file) else { continue };
            for line in text.lines() {
                let mut words = line.split_whitespace();
                match (words.next(), words.next()) {
                    (Some("#ifdef" | "#ifndef"), Some(d)) if !defines.iter().any(|x| x == d) => {
                        defines.push(d.to_string())
                    }
                    (Some("#import"), Some(f)) => pending.push(f.trim_matches('"').to_string()),
                    _ => {}
                }
            }
            seen.push(file);
        }
        defines
    }

    /// Validates `name` with none and with all of the shader defines it (and its imports) test,
    /// which covers both sides of every `#ifdef`. Returns every problem found.
    pub fn check(&self, name: &str) -> Vec<ShaderError> {
        let defines = self.defines_of(name);
        let all: Vec<&str> = defines.iter().map(String::as_str).collect();
        let mut errors: Vec<ShaderError> = Vec::new();
        for set in [&[][..], &all[..]] {
            if let Err(e) = self.load(name, set) {
                if !errors.iter().any(|x| x.to_string() == e.to_string()) {
                    errors.push(e);
                }
            }
            if all.is_empty() {
                break;
            }
        }
        errors
    }

    /// Content hashes of every shader file, for settings.toml provenance.
    pub fn hashes(&self) -> Vec<(String, u64)> {
        EMBEDDED
            .iter()
            .map(|(n, _)| (n.to_string(), self.read(n).map(|t| content_hash(t.as_bytes())).unwrap_or(0)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_embedded_entry_shader_validates_in_every_variant() {
        let lib = ShaderLibrary::embedded();
        for (name, _) in EMBEDDED {
            let text = lib.read(name).unwrap();
            if !text.contains("@vertex") && !text.contains("@fragment") && !text.contains("@compute") {
                continue;
            }
            let all: Vec<&str> = vec![
                "ANY_MAP",
                "ALBEDO_MAP",
                "ROUGHNESS_MAP",
                "METALLIC_MAP",
                "NORMAL_MAP",
                "EMISSIVE_MAP",
                "BLOOM",
                "SHAFTS",
                "USER_MATERIAL",
                "USER_SHADE",
            ];
            for defines in [vec![], all, vec!["OCCLUSION"]] {
                if let Err(e) = lib.load(name, &defines) {
                    panic!("{name} with {defines:?} fails:\n{e}");
                }
            }
        }
    }

    #[test]
    fn error_in_an_imported_file_points_at_that_file() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("main.wgsl"),
            "#import \"lib.wgsl\"\n@fragment fn fs() -> @location(0) vec4f { return f(); }\n",
        )
        .unwrap();
        std::fs::write(dir.path().join("lib.wgsl"), "// helper\nfn f() -> vec4f {\n    return vec4f(1.0, 2.0);\n}\n")
            .unwrap();
        let lib = ShaderLibrary::with_root(dir.path());
        let err = lib.load("main.wgsl", &[]).unwrap_err();
        let d = err.diagnostic().expect("a located diagnostic");
        assert_eq!(d.file, "lib.wgsl");
        assert_eq!(d.line, Some(3), "{d}");
        assert_eq!(d.column, Some(12), "{d}");
        assert!(d.to_string().contains("lib.wgsl:3:12"), "{d}");
    }

    #[test]
    fn validator_follows_the_device_capabilities() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("f64.wgsl"),
            "var<private> x: f64 = 1.0lf;\n@compute @workgroup_size(1) fn main() { x = x * 2.0lf; }\n",
        )
        .unwrap();
        let lib = ShaderLibrary::with_root(dir.path());
        let without = lib.clone().with_capabilities(naga::valid::Capabilities::empty()).load("f64.wgsl", &[]);
        assert!(without.is_err(), "a device without SHADER_F64 must reject f64");
        let with = lib.with_capabilities(naga::valid::Capabilities::FLOAT64).load("f64.wgsl", &[]);
        assert!(with.is_ok(), "{:?}", with.err());
    }

    #[test]
    fn content_hash_is_stable() {
        assert_eq!(content_hash(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(content_hash(b"a"), 0xaf63_dc4c_8601_ec8c);
    }
}
