//! Scene files: camera, environment, point lights, objects and the frame's settings.
//!
//! The TOML format is a public interface (see README.md, "Scene format"). Loading applies
//! `--set` overrides, checks every number, resolves paths and loads materials, and reports the
//! first problem with the file, line and key. The result is plain data: the renderer reads a
//! [`Scene`] and never the TOML.
//!
//! Each step has a module of its own: `format` (the file as serde reads and writes it),
//! `set_paths` (`--set` overrides applied, reaching into a material file named by path),
//! `validate` (every number checked, with its key), `resolve` (the checked file turned into a
//! loaded [`Scene`]) and [`framing`] (a camera fitted to the objects' bounds). This file holds
//! the loaded scene, its errors, and what it answers and edits once loaded.

mod format;
pub mod framing;
mod resolve;
mod set_paths;
mod validate;

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use glam::Mat4;

use crate::assets::{AssetError, AssetPath};
use crate::material::overrides::{MapOverride as MaterialOverrideMap, MaterialOverride, MaterialPatch};
use crate::material::{Material, MaterialError};
use crate::settings::BrdfModel;
use crate::shaders::user::UserPostShader;
use crate::toml_doc::DocError;

pub use format::{
    Background, CameraDesc, EnvironmentDesc, LIGHT_KEYS_BY_KIND, LightDesc, LightKind, MaterialRef, ObjectDesc,
    RangeWindow, SPOT_MIN_COS_DIFFERENCE, Scale, SceneDesc,
};

/// The built-in meshes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BuiltinMesh {
    Sphere,
    Cube,
    Plane,
    Torus,
}

impl BuiltinMesh {
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "sphere" => BuiltinMesh::Sphere,
            "cube" => BuiltinMesh::Cube,
            "plane" => BuiltinMesh::Plane,
            "torus" => BuiltinMesh::Torus,
            _ => return None,
        })
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum MeshRef {
    Builtin(BuiltinMesh),
    Gltf(AssetPath),
}

/// An object ready to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    pub name: String,
    pub mesh: MeshRef,
    pub material: Material,
    /// A glTF object without a `material` key: its primitives use the model's own materials
    /// (and `material` is unused).
    pub model_materials: bool,
    /// The scene's overrides of the model's materials, by glTF material index.
    pub material_patches: BTreeMap<usize, MaterialPatch>,
    /// The model's material names as read when its overrides were first resolved (`None`:
    /// not read yet), so that an undo does not read the model again. A reload reads them anew.
    pub model_material_names: Option<Vec<Option<String>>>,
    pub world_from_local: Mat4,
    pub emitter: bool,
}

/// Whether `path` names a glTF model (`.gltf`, `.glb`) rather than a scene file.
pub fn is_model_path(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
}

/// A loaded, checked scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The file it came from.
    pub source: AssetPath,
    /// The description after `--set` overrides, as read.
    pub desc: SceneDesc,
    pub objects: Vec<Object>,
    /// `environment.map`, resolved against the scene file.
    pub environment_map: Option<AssetPath>,
    /// `[[post.passes]]`, resolved: one per entry of `desc.post.passes`, in its order.
    pub user_passes: Vec<UserPass>,
    /// What a reload let pass ([`Scene::reload`]): overrides of materials a changed model no
    /// longer has, kept in the description but applied to nothing.
    pub warnings: Vec<String>,
}

/// Which material of a scene something is about: object `object`'s own material, or its
/// model's glTF material `gltf_material` when it draws with its model's materials.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MaterialPart {
    pub object: usize,
    pub gltf_material: Option<usize>,
}

/// Whether a written description inlines materials that come from files.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum MaterialFiles {
    /// Inlined: a bundle's settings.toml stands alone.
    Inline,
    /// Named by path: a saved scene keeps its material files.
    Named,
}

/// The folders holding `files` that exist, each once, absolute: what a watcher watches.
pub fn folders_of(files: &[std::path::PathBuf]) -> Vec<std::path::PathBuf> {
    let mut dirs: Vec<std::path::PathBuf> = Vec::new();
    for f in files {
        let Some(dir) = f.parent() else { continue };
        let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
        if dir.is_dir() {
            let dir = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
            if !dirs.contains(&dir) {
                dirs.push(dir);
            }
        }
    }
    dirs
}

/// A `[[post.passes]]` entry with its shader resolved and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct UserPass {
    /// Its output target's name, unique in the frame.
    pub name: String,
    /// `shader`, resolved against the scene file.
    pub path: AssetPath,
    /// The last version of the file that validated; `None` until one has.
    pub shader: Option<Arc<UserPostShader>>,
    /// Why the file on disk does not validate now, with its file, line and column: the pass is
    /// stale and runs `shader`, its last good version, or is skipped when there is none.
    pub error: Option<String>,
    /// Values the file gives for fields the shader does not have (ignored, and kept, so that
    /// renaming a field back restores them).
    pub warnings: Vec<String>,
}

/// Whether `name` is a built-in pass's target (or the prefix of its family, `bloom_…`), or a
/// name of the user passes' prelude: a user pass's target never takes one.
pub fn is_reserved_target(name: &str) -> bool {
    RESERVED_TARGETS.contains(&name)
        || RESERVED_PREFIXES.iter().any(|p| name == *p || name.strip_prefix(p).is_some_and(|r| r.starts_with('_')))
}

/// Families of built-in targets, by prefix (`bloom_bright`, `shafts_occlusion`, …).
pub const RESERVED_PREFIXES: &[&str] = &["bloom", "shafts", "environment", "dfg", "background", "shadow"];

/// Target names of the built-in passes, which a user pass cannot take.
pub const RESERVED_TARGETS: &[&str] =
    &["scene_hdr", "scene_hdr_msaa", "depth", "post_hdr", "final", "tonemapped", "input", "frame", "params"];

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error(transparent)]
    Doc(#[from] DocError),
    #[error(transparent)]
    Asset(#[from] AssetError),
    /// A material failed to load. `at` is where the scene names it (file, line, key).
    #[error("{}{}: key `{key}`: {inner}", at.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    Material { at: std::path::PathBuf, line: Option<usize>, key: String, inner: MaterialError },
    /// A glTF model whose cameras or lights the scene imports failed to load.
    #[error("{}: key `{key}`: {inner}", at.display())]
    Model { at: std::path::PathBuf, key: String, inner: crate::gltf_import::GltfError },
    /// A per-material override names a material the model does not have.
    #[error(
        "{}{}: key `{key}`: {model} has no material {wanted}; its materials are {}",
        at.display(), line.map(|l| format!(":{l}")).unwrap_or_default(), available.join(", ")
    )]
    UnknownModelMaterial {
        at: std::path::PathBuf,
        line: Option<usize>,
        key: String,
        model: String,
        wanted: String,
        /// Every key that works: each unique name, and `"#i"` for every index.
        available: Vec<String>,
    },
    /// Two override keys of one object name the same glTF material (`"red"` and `"#0"`).
    #[error(
        "{}{}: key `{key}`: names the same material of {model} as `{other}`; give one override per material",
        at.display(), line.map(|l| format!(":{l}")).unwrap_or_default()
    )]
    DuplicateModelMaterial { at: std::path::PathBuf, line: Option<usize>, key: String, model: String, other: String },
}

/// `name` as a TOML key: bare where it can be, quoted otherwise.
fn toml_key(name: &str) -> String {
    if !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
        name.to_string()
    } else {
        format!("\"{}\"", name.replace('\\', "\\\\").replace('"', "\\\""))
    }
}

/// The glTF material index an override key names: `"#2"`, or a name only one material has.
/// Errors give every key that works.
pub fn model_material_index(names: &[Option<String>], key: &str) -> Result<usize, Vec<String>> {
    let available = || -> Vec<String> {
        names
            .iter()
            .enumerate()
            .map(|(i, n)| match n {
                Some(n) if names.iter().filter(|m| m.as_deref() == Some(n)).count() == 1 => format!("\"{n}\" (#{i})"),
                Some(n) => format!("\"#{i}\" (\"{n}\" is not unique)"),
                None => format!("\"#{i}\" (unnamed)"),
            })
            .collect()
    };
    if let Some(i) = key.strip_prefix('#').and_then(|i| i.parse::<usize>().ok()) {
        return if i < names.len() { Ok(i) } else { Err(available()) };
    }
    let hits: Vec<usize> =
        names.iter().enumerate().filter(|(_, n)| n.as_deref() == Some(key)).map(|(i, _)| i).collect();
    match hits[..] {
        [i] => Ok(i),
        _ => Err(available()),
    }
}

impl Scene {
    /// Whether the scene runs any user shader, of a post pass or a material.
    pub fn has_user_shaders(&self) -> bool {
        !self.user_passes.is_empty() || self.objects.iter().any(|o| o.material.desc.shader.is_some())
    }

    /// Every user shader (of a post pass or a material) that does not validate now, as
    /// `what: error`; each keeps running its last good version.
    pub fn user_shader_errors(&self) -> Vec<String> {
        let passes =
            self.user_passes.iter().filter_map(|p| p.error.as_ref().map(|e| format!("post pass `{}`: {e}", p.name)));
        let materials = self
            .objects
            .iter()
            .filter_map(|o| o.material.shader_error.as_ref().map(|e| format!("material `{}`: {e}", o.material.name)));
        passes.chain(materials).collect()
    }

    /// The fully resolved description for a settings file written into `dir`: materials inlined,
    /// every path rewritten so it resolves from `dir`.
    pub fn resolved_desc(&self, dir: &Path) -> SceneDesc {
        self.desc_written_into(dir, MaterialFiles::Inline)
    }

    /// The description the workbench saves into `dir`: as [`Scene::resolved_desc`], but an
    /// object whose material comes from a file keeps naming that file (its edits are written
    /// into the material file itself).
    pub fn saved_desc(&self, dir: &Path) -> SceneDesc {
        self.desc_written_into(dir, MaterialFiles::Named)
    }

    /// The material file object `object` names (`material = "materials/gold.toml"`), resolved.
    /// A file on disk is named by its absolute path, so that one file is one key however the
    /// scene was opened.
    pub fn material_file(&self, object: usize) -> Option<AssetPath> {
        match self.desc.objects.get(object)?.material.as_ref()? {
            MaterialRef::Path(p) => match self.source.parent().join(p).ok()? {
                AssetPath::File(f) => {
                    Some(AssetPath::File(std::path::absolute(&f).map(|a| crate::assets::normalize(&a)).unwrap_or(f)))
                }
                builtin => Some(builtin),
            },
            MaterialRef::Inline(_) => None,
        }
    }

    fn desc_written_into(&self, dir: &Path, material_files: MaterialFiles) -> SceneDesc {
        let mut desc = self.desc.clone();
        desc.provenance = None;
        if let Some(map) = &self.environment_map {
            desc.environment.map = Some(map.relative_to(dir));
        }
        // Every field's value is written, defaults included, so the bundle does not depend on
        // the file's @default staying as it is.
        for (p, pass) in desc.post.passes.iter_mut().zip(&self.user_passes) {
            p.shader = pass.path.relative_to(dir);
            p.name = Some(pass.name.clone());
            if let Some(layout) = pass.shader.as_ref().and_then(|s| s.params.as_ref()) {
                for f in &layout.fields {
                    p.params.entry(f.name.clone()).or_insert_with(|| crate::settings::ParamValue(f.default.clone()));
                }
            }
        }
        for (i, (o, obj)) in desc.objects.iter_mut().zip(&self.objects).enumerate() {
            // Imported cameras and lights are already in the description.
            o.import_lights = false;
            o.import_camera = false;
            if let MeshRef::Gltf(p) = &obj.mesh {
                o.mesh = p.relative_to(dir);
            }
            // Override textures resolve from the scene's folder; rewritten to resolve from `dir`.
            for ov in o.materials.values_mut() {
                for map in ov.map_fields_mut().into_iter().flatten() {
                    if let MaterialOverrideMap::Path(p) = map
                        && let Ok(a) = self.source.parent().join(p)
                    {
                        *p = a.relative_to(dir);
                    }
                }
            }
            if obj.model_materials {
                continue;
            }
            if material_files == MaterialFiles::Named {
                match self.material_file(i) {
                    // A built-in material keeps its `builtin:` name, whatever disk copy answers it
                    // (the scene may have named it relative to a built-in scene's folder).
                    Some(AssetPath::Builtin(name)) => {
                        o.material = Some(MaterialRef::Path(format!("builtin:{name}")));
                        continue;
                    }
                    Some(file) => {
                        o.material = Some(MaterialRef::Path(file.relative_to(dir)));
                        continue;
                    }
                    None => {}
                }
            }
            let m = &obj.material;
            let mut inline = m.desc.clone();
            inline.name = Some(m.name.clone());
            if let Some(shader) = &m.shader {
                inline.shader = Some(shader.source.relative_to(dir));
                for f in shader.params.iter().flat_map(|l| &l.fields) {
                    inline
                        .params
                        .entry(f.name.clone())
                        .or_insert_with(|| crate::settings::ParamValue(f.default.clone()));
                }
            }
            let inline = inline.with_maps_relative_to(&m.base, dir);
            o.material = Some(MaterialRef::Inline(inline));
        }
        desc
    }

    /// Folders on disk holding the scene file, its material files, maps and models: what a hot
    /// reload has to watch. Built-in assets without a disk copy have none.
    pub fn watch_dirs(&self) -> Vec<std::path::PathBuf> {
        folders_of(&self.dependency_files())
    }

    /// Every file on disk the scene reads: the scene file, its material files and their maps and
    /// shaders (with what those import), the overrides' textures, its models, the environment
    /// map and the post passes' shaders; absolute. (A model's buffers and images are known once
    /// it has been read: the renderer's [`crate::gltf_import::Model::files`].)
    pub fn dependency_files(&self) -> Vec<std::path::PathBuf> {
        let mut files = vec![self.source.disk_path()];
        files.push(self.environment_map.as_ref().and_then(AssetPath::disk_path));
        for p in &self.user_passes {
            files.push(p.path.disk_path());
            files.extend(p.shader.iter().flat_map(|s| s.files.iter().cloned().map(Some)));
        }
        for (o, d) in self.objects.iter().zip(&self.desc.objects) {
            if let Some(MaterialRef::Path(p)) = &d.material {
                files.push(self.source.parent().join(p).ok().and_then(|a| a.disk_path()));
            }
            files.extend(o.material.maps.iter().map(|(_, m)| m.disk_path()));
            files.extend(o.material_patches.values().flat_map(|p| p.map_sources()).map(|m| m.disk_path()));
            if let Some(shader) = &o.material.shader {
                files.extend(shader.files().iter().cloned().map(Some));
            }
            // The shader file itself, also while it has never validated.
            if let Some(s) = &o.material.desc.shader {
                files.push(o.material.base.join(s).ok().and_then(|a| a.disk_path()));
            }
            if let MeshRef::Gltf(p) = &o.mesh {
                files.push(p.disk_path());
            }
        }
        let mut out: Vec<std::path::PathBuf> = Vec::new();
        for f in files.into_iter().flatten() {
            let f = std::path::absolute(&f).unwrap_or(f);
            if !out.contains(&f) {
                out.push(f);
            }
        }
        out
    }

    /// Lint of every material the scene draws, each distinct material once: its own materials,
    /// and the glTF materials of models drawn with them. A model or map that fails to load is
    /// skipped here; rendering reports it.
    pub fn material_warnings(&self) -> Vec<crate::material::lint::MaterialWarning> {
        let mut seen: Vec<Material> = Vec::new();
        let mut out = Vec::new();
        for (_, material, warnings) in self.lint_parts() {
            if !seen.contains(&material) {
                seen.push(material);
                out.extend(warnings);
            }
        }
        out
    }

    /// The same lint, for each part it concerns: an object's material, or one glTF material of
    /// an object drawn with its model's. Two materials of one name are two parts.
    pub fn material_warnings_by_part(&self) -> Vec<(MaterialPart, crate::material::lint::MaterialWarning)> {
        self.lint_parts()
            .into_iter()
            .flat_map(|(part, _, warnings)| warnings.into_iter().map(move |w| (part, w)))
            .collect()
    }

    /// Each part with the material it draws and that material's lint; a material drawn by
    /// several parts is linted once (its maps read once).
    fn lint_parts(&self) -> Vec<(MaterialPart, Material, Vec<crate::material::lint::MaterialWarning>)> {
        use crate::material::MapSource;
        let mut linted: Vec<(Material, Vec<crate::material::lint::MaterialWarning>)> = Vec::new();
        let mut out = Vec::new();
        let mut once =
            |part: MaterialPart, m: &Material, load: &dyn Fn(&MapSource) -> Option<(Vec<u8>, image::DynamicImage)>| {
                let warnings = match linted.iter().find(|(done, _)| done == m) {
                    Some((_, w)) => w.clone(),
                    None => {
                        let w = crate::material::lint::lint(m, load);
                        linted.push((m.clone(), w.clone()));
                        w
                    }
                };
                out.push((part, m.clone(), warnings));
            };
        let from_file = |s: &MapSource| match s {
            MapSource::File(p) => {
                let bytes = p.read_bytes().ok()?;
                let img = crate::map_image::decode(&bytes).ok()?;
                Some((bytes, img))
            }
            MapSource::Gltf { .. } => None,
        };
        for (object, o) in self.objects.iter().enumerate() {
            match (&o.mesh, o.model_materials) {
                (MeshRef::Gltf(p), true) => {
                    let Ok(model) = crate::gltf_import::load_model(p) else { continue };
                    let from_model = |s: &MapSource| match s {
                        MapSource::Gltf { image, .. } => model.images.get(*image)?.clone().map(|img| (Vec::new(), img)),
                        MapSource::File(_) => None,
                    };
                    for (i, m) in model.materials.iter().enumerate() {
                        let part = MaterialPart { object, gltf_material: Some(i) };
                        match o.material_patches.get(&i) {
                            Some(patch) => {
                                let mut patched = m.clone();
                                patch.apply(&mut patched);
                                // Replaced textures are files; the model's own stay its images.
                                let both = |s: &MapSource| from_model(s).or_else(|| from_file(s));
                                once(part, &patched, &both);
                            }
                            None => once(part, m, &from_model),
                        }
                    }
                }
                _ => once(MaterialPart { object, gltf_material: None }, &o.material, &from_file),
            }
        }
        out
    }

    /// The key glTF material `index` of object `object` has in `desc.objects[object].materials`:
    /// the key the scene already gives it, else its name where that is unique, else `"#index"`.
    pub fn model_material_key(&self, object: usize, index: usize, names: &[Option<String>]) -> String {
        if let Some(o) = self.desc.objects.get(object)
            && let Some(key) = o.materials.keys().find(|k| model_material_index(names, k) == Ok(index))
        {
            return key.clone();
        }
        match names.get(index).cloned().flatten() {
            Some(n) if !n.starts_with('#') && model_material_index(names, &n) == Ok(index) => n,
            _ => format!("#{index}"),
        }
    }

    /// Sets the scene's override of glTF material `index` of object `object`, in the
    /// description (what saving writes) and in the resolved patches (what renders). An empty
    /// override removes the entry: the material is the model's again.
    pub fn set_model_override(
        &mut self,
        object: usize,
        index: usize,
        names: &[Option<String>],
        value: MaterialOverride,
    ) -> Result<(), AssetError> {
        let key = self.model_material_key(object, index, names);
        let base = self.source.parent();
        let (Some(o), Some(desc)) = (self.objects.get_mut(object), self.desc.objects.get_mut(object)) else {
            return Ok(());
        };
        // One key per material: any other naming the same one goes.
        desc.materials.retain(|k, _| *k == key || model_material_index(names, k) != Ok(index));
        if value == MaterialOverride::default() {
            desc.materials.remove(&key);
            o.material_patches.remove(&index);
        } else {
            o.material_patches.insert(index, value.resolve(&base)?);
            desc.materials.insert(key, value);
        }
        Ok(())
    }

    /// Re-derives what each object draws with from its description, after the description was
    /// edited (undo, a whole-model material set or cleared): whether a glTF object uses its
    /// model's materials, and its resolved overrides. An override that no longer resolves is a
    /// warning, as on a reload.
    pub fn sync_model_materials(&mut self) {
        let base = self.source.parent();
        for (o, desc) in self.objects.iter_mut().zip(&self.desc.objects) {
            let MeshRef::Gltf(model) = &o.mesh else { continue };
            o.model_materials = desc.material.is_none();
            // What the description no longer says must not keep rendering.
            o.material_patches.clear();
            if desc.materials.is_empty() {
                continue;
            }
            let mut warn = |w: String| {
                if !self.warnings.contains(&w) {
                    self.warnings.push(w);
                }
            };
            if o.model_material_names.is_none() {
                match crate::gltf_import::material_names(model) {
                    Ok(n) => o.model_material_names = Some(n),
                    Err(e) => {
                        warn(e.to_string());
                        continue;
                    }
                }
            }
            let Some(names) = &o.model_material_names else { continue };
            for (key, ov) in &desc.materials {
                match model_material_index(&names, key).map(|i| (i, ov.resolve(&base))) {
                    Ok((i, Ok(patch))) => {
                        o.material_patches.entry(i).or_insert(patch);
                    }
                    Ok((_, Err(e))) => warn(e.to_string()),
                    Err(available) => warn(format!(
                        "{}: no material {key:?} (it has {})",
                        model.display_path().display(),
                        available.join(", ")
                    )),
                }
            }
        }
    }

    /// Re-resolves [`Scene::environment_map`] from `desc.environment.map` against the scene
    /// file, after the description was edited (the workbench's panel, undo). A path that does
    /// not resolve leaves no map.
    pub fn sync_environment_map(&mut self) {
        self.environment_map = self.desc.environment.map.as_deref().and_then(|m| self.source.parent().join(m).ok());
    }

    pub fn brdf(&self) -> BrdfModel {
        self.desc.render.brdf
    }
}
