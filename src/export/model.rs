//! `kiln export-model` and the workbench's "Export model…": a glTF object of a scene written as
//! a `.glb` or `.gltf` with the scene's overrides of its materials applied to the materials
//! themselves.
//!
//! The file is read and written through gltf-json's types, with gltf's `extensions` feature,
//! so that what Kiln does not render (KHR_materials_transmission, extras, unknown extensions)
//! passes through. Only the overridden materials change; every buffer, accessor, node and image
//! is carried over with the same bytes. A `.glb` holds all the data in its one binary chunk (the
//! source's buffers, in order, then its images given by URI, then new images), a `.gltf` keeps
//! the source's files beside it.
//!
//! How each override maps to glTF:
//! * factors, alpha mode and cutoff, double-sided, normal scale and occlusion strength: the
//!   material's own properties;
//! * emission: `emissiveFactor`, with `KHR_materials_emissive_strength` for radiance above 1;
//! * a texture switched off: the material's texture reference removed (the image stays);
//! * a replaced texture: a new image (PNG or JPEG, as glTF requires) and texture, with the
//!   sampler the slot had;
//! * the texture transform, one for every texture in Kiln: repacked as `KHR_texture_transform`
//!   on every texture of the material.
//!
//! Refused: an object drawn with one material file for every part (`material = …`). A material
//! file has separate roughness and metallic images, channel choices and its own sampler, which
//! have no exact glTF form; the message says how to export the model's own materials instead.
//! Also refused: a number of the model past f32's range, which would be written as `null`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use gltf::json;
use json::validation::{Checked, USize64};

use crate::assets::AssetPath;
use crate::material::AlphaMode;
use crate::material::overrides::{MapOverride, MaterialOverride, ModelTexture};
use crate::scene::{MeshRef, Scene};

#[derive(Debug, thiserror::Error)]
pub enum ModelExportError {
    #[error("the scene has no object `{wanted}` (it has {available})")]
    NoSuchObject { wanted: String, available: String },
    #[error("object `{object}` is the built-in mesh `{mesh}`, not a glTF model")]
    NotAModel { object: String, mesh: String },
    #[error(
        "object `{object}` draws every part with one material file; export-model writes the model's own materials \
         with the scene's overrides of them, and a material file's separate roughness and metallic images and \
         channel choices have no exact glTF form. Remove the object's `material` (the workbench's \"Use the \
         model's own materials\") and set per-material overrides instead"
    )]
    WholeModelMaterial { object: String },
    #[error("{path}: {message}")]
    Read { path: String, message: String },
    #[error(
        "{key}: {path} is not a PNG or JPEG image, the formats a glTF texture holds; convert it, or keep the model's texture"
    )]
    UnsupportedImage { key: String, path: String },
    #[error("{out}: a model is written as .glb or .gltf")]
    OutputKind { out: PathBuf },
    #[error(
        "{uri}: the model names a file outside its folder, which a .gltf written elsewhere cannot name; export a .glb"
    )]
    OutsideFolder { uri: String },
    #[error("{path}: {message}")]
    Write { path: PathBuf, message: String },
    #[error(
        "{}: this is the model the object is read from; writing the export over it would replace the original. \
         Export to another file, or say --force (the workbench asks) to write over it",
        path.display()
    )]
    OntoSource { path: PathBuf },
    #[error(
        "{model}: {at} is {value}, beyond what glTF's 32-bit floats hold; it would be written as null, which no glTF \
         reader takes. Give it a finite value in the model"
    )]
    NotFinite { model: String, at: String, value: String },
    #[error(
        "the model uses {extension}, whose buffer views name buffers a .glb's single chunk would renumber; export a .gltf"
    )]
    Unmergeable { extension: String },
}

/// What an export wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelExport {
    /// The model and, for a `.gltf`, the files written beside it.
    pub files: Vec<PathBuf>,
    /// The glTF indices of the materials that changed.
    pub materials: Vec<usize>,
}

/// The index of the object `wanted` names: its index, or its name.
pub fn find_object(scene: &Scene, wanted: &str) -> Result<usize, ModelExportError> {
    if let Ok(i) = wanted.parse::<usize>()
        && i < scene.objects.len()
    {
        return Ok(i);
    }
    scene
        .objects
        .iter()
        .position(|o| o.name == wanted)
        .ok_or_else(|| ModelExportError::NoSuchObject { wanted: wanted.to_string(), available: object_list(scene) })
}

fn object_list(scene: &Scene) -> String {
    scene.objects.iter().enumerate().map(|(i, o)| format!("{i} `{}`", o.name)).collect::<Vec<_>>().join(", ")
}

/// What exporting object `object` of `scene` to `out` would write, without writing it.
pub fn export_model_files(scene: &Scene, object: usize, out: &Path) -> Result<ExportedFiles, ModelExportError> {
    let Some(o) = scene.objects.get(object) else {
        return Err(ModelExportError::NoSuchObject { wanted: object.to_string(), available: object_list(scene) });
    };
    let source = match &o.mesh {
        MeshRef::Gltf(p) => p,
        MeshRef::Builtin(b) => {
            return Err(ModelExportError::NotAModel { object: o.name.clone(), mesh: format!("{b:?}").to_lowercase() });
        }
    };
    if !o.model_materials {
        return Err(ModelExportError::WholeModelMaterial { object: o.name.clone() });
    }
    let glb_out = match out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("glb") => true,
        Some("gltf") => false,
        _ => return Err(ModelExportError::OutputKind { out: out.to_path_buf() }),
    };
    let shown = source.display_path().display().to_string();
    let read_err = |message: String| ModelExportError::Read { path: shown.clone(), message };
    let bytes = source.read_bytes().map_err(|e| read_err(e.to_string()))?;
    let (json_bytes, glb_bin) = crate::gltf_import::split_glb(bytes).map_err(read_err)?;
    let mut root: json::Root =
        json::deserialize::from_slice(&json_bytes).map_err(|e| read_err(format!("invalid glTF JSON: {e}")))?;
    let source_dir = source.disk_path().and_then(|p| p.parent().map(Path::to_path_buf));
    let out_dir = out.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf();

    if glb_out && root.extensions_used.iter().any(|e| e == "EXT_meshopt_compression") {
        return Err(ModelExportError::Unmergeable { extension: "EXT_meshopt_compression".into() });
    }
    let mut writer = if glb_out {
        Writer::Glb(GlbData::gather(&mut root, glb_bin, source_dir.as_deref()).map_err(read_err)?)
    } else {
        Writer::Gltf(GltfFiles::gather(&mut root, glb_bin, source_dir.as_deref(), &out_dir, out)?)
    };

    let mut changed = Vec::new();
    for (&index, patch) in &o.material_patches {
        if index >= root.materials.len() {
            continue;
        }
        apply_override(&mut root, index, &patch.desc, &scene.source.parent(), &mut writer)?;
        changed.push(index);
    }

    // Every transform, overridden or not, as glTF spells it (see `plain_transform`).
    for m in &mut root.materials {
        let pbr = &mut m.pbr_metallic_roughness;
        for info in [&mut pbr.base_color_texture, &mut pbr.metallic_roughness_texture, &mut m.emissive_texture] {
            if let Some(ext) = info.as_mut().and_then(|i| i.extensions.as_mut())
                && let Some(t) = ext.texture_transform.take()
            {
                ext.others.insert(TRANSFORM.into(), plain_transform(&t));
            }
        }
    }
    let write_err = |path: &Path, e: &dyn std::fmt::Display| ModelExportError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let (model, beside) = match writer {
        Writer::Glb(data) => {
            let bin = data.bin;
            root.buffers = if bin.is_empty() {
                Vec::new()
            } else {
                vec![json::Buffer {
                    byte_length: USize64(bin.len() as u64),
                    name: None,
                    uri: None,
                    extensions: None,
                    extras: Default::default(),
                }]
            };
            let json_text = root.to_vec().map_err(|e| write_err(out, &e))?;
            check_finite(&json_bytes, &json_text, &shown)?;
            let glb = gltf::binary::Glb {
                header: gltf::binary::Header { magic: *b"glTF", version: 2, length: 0 },
                json: json_text.into(),
                bin: (!bin.is_empty()).then(|| bin.into()),
            };
            // The GLB header holds lengths as u32.
            if glb.json.len() as u64 + glb.bin.as_ref().map_or(0, |b| b.len() as u64) + 64 > u32::MAX as u64 {
                return Err(write_err(out, &"the model would exceed the 4 GiB a .glb can hold: export a .gltf"));
            }
            (glb.to_vec().map_err(|e| write_err(out, &e))?, BTreeMap::new())
        }
        Writer::Gltf(data) => {
            let json_text = root.to_string_pretty().map_err(|e| write_err(out, &e))?.into_bytes();
            check_finite(&json_bytes, &json_text, &shown)?;
            (json_text, data.files)
        }
    };
    Ok(ExportedFiles { model, beside, materials: changed })
}

/// Whether an export may write over the model it reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SourceFile {
    /// Refused ([`ModelExportError::OntoSource`]): the original is never lost silently.
    Refuse,
    /// The user said so (`--force`, or the workbench's question).
    WriteOver,
}

/// Writes object `object` of `scene` to `out` (`.glb` or `.gltf`), its materials overridden as
/// the scene overrides them; the files beside a `.gltf` first, the model last, each atomically.
/// `out` naming the model itself is refused.
pub fn export_model(scene: &Scene, object: usize, out: &Path) -> Result<ModelExport, ModelExportError> {
    export_model_with(scene, object, out, SourceFile::Refuse)
}

/// [`export_model`], writing over the model itself only when `source` says so.
pub fn export_model_with(
    scene: &Scene,
    object: usize,
    out: &Path,
    source: SourceFile,
) -> Result<ModelExport, ModelExportError> {
    if source == SourceFile::Refuse && is_source_of(scene, object, out) {
        return Err(ModelExportError::OntoSource { path: out.to_path_buf() });
    }
    let ExportedFiles { model, beside, materials } = export_model_files(scene, object, out)?;
    let write_err = |path: &Path, e: &dyn std::fmt::Display| ModelExportError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let mut files = vec![out.to_path_buf()];
    for (path, bytes) in &beside {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| write_err(dir, &e))?;
        }
        crate::atomic_file::write(path, bytes).map_err(|e| write_err(path, &e.source))?;
        files.push(path.clone());
    }
    crate::atomic_file::write(out, model).map_err(|e| write_err(out, &e.source))?;
    Ok(ModelExport { files, materials })
}

/// Whether `out` is the file object `object`'s model is read from (the same file, however the
/// path is spelled).
pub fn is_source_of(scene: &Scene, object: usize, out: &Path) -> bool {
    let Some(MeshRef::Gltf(model)) = scene.objects.get(object).map(|o| &o.mesh) else { return false };
    let Some(source) = model.disk_path() else { return false };
    // Lexically (`./sub/../x.glb` names `x.glb` even without a `sub`), and through links.
    let lexical = |p: &Path| std::path::absolute(p).map(|a| crate::assets::normalize(&a)).ok();
    let canonical = |p: &Path| std::fs::canonicalize(p).ok();
    (lexical(&source).is_some() && lexical(&source) == lexical(out))
        || (canonical(&source).is_some() && canonical(&source) == canonical(out))
}

/// An export's bytes, before anything is written.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportedFiles {
    /// The `.glb` or the `.gltf`'s JSON.
    pub model: Vec<u8>,
    /// For a `.gltf`: the files beside it, by path.
    pub beside: BTreeMap<PathBuf, Vec<u8>>,
    /// The glTF indices of the materials that changed.
    pub materials: Vec<usize>,
}

/// Where the data of the written model goes.
enum Writer {
    Glb(GlbData),
    Gltf(GltfFiles),
}

/// A `.glb`'s binary chunk, being built.
struct GlbData {
    bin: Vec<u8>,
}

impl GlbData {
    /// Moves every buffer into one binary chunk and every image given by URI into a buffer
    /// view of it: the same bytes, one file.
    fn gather(root: &mut json::Root, glb_bin: Option<Vec<u8>>, dir: Option<&Path>) -> Result<GlbData, String> {
        let mut data = GlbData { bin: Vec::new() };
        let mut glb_bin = glb_bin;
        let mut base = Vec::with_capacity(root.buffers.len());
        for (i, buffer) in root.buffers.iter().enumerate() {
            let bytes = match &buffer.uri {
                None => glb_bin.take().ok_or_else(|| format!("buffer {i} has no URI and the file no binary chunk"))?,
                Some(uri) => read_uri(uri, dir, &format!("buffer {i}"))?,
            };
            let len = buffer.byte_length.0 as usize;
            if bytes.len() < len {
                return Err(format!("buffer {i} holds {} bytes, fewer than its byteLength {len}", bytes.len()));
            }
            // 8-byte alignment keeps every view's offset as aligned as it was in its own buffer.
            data.bin.resize(data.bin.len().next_multiple_of(8), 0);
            base.push(data.bin.len() as u64);
            data.bin.extend_from_slice(&bytes[..len]);
        }
        for view in &mut root.buffer_views {
            let b = view.buffer.value();
            let offset = base.get(b).ok_or_else(|| format!("a buffer view names buffer {b}, which does not exist"))?;
            let moved = view.byte_offset.map_or(0, |o| o.0).checked_add(*offset);
            view.byte_offset = Some(USize64(moved.ok_or("a buffer view's byteOffset is past any buffer")?));
            view.buffer = json::Index::new(0);
        }
        let images: Vec<(usize, String)> =
            root.images.iter().enumerate().filter_map(|(i, im)| im.uri.clone().map(|u| (i, u))).collect();
        for (i, uri) in images {
            let bytes = read_uri(&uri, dir, &format!("image {i}"))?;
            // An image in a buffer view needs its type: the one the model gives, else read from
            // its bytes (images Kiln does not sample, WebP or KTX2 beside a fallback, included).
            let given = root.images[i].mime_type.as_ref().map(|m| m.0.clone());
            let mime = given
                .or_else(|| carried_mime(&bytes, &uri).map(str::to_string))
                .ok_or_else(|| format!("image {i} `{uri}`: its type is neither given (mimeType) nor recognisable"))?;
            let view = data.push_view(root, &bytes);
            let image = &mut root.images[i];
            image.uri = None;
            image.buffer_view = Some(view);
            image.mime_type = Some(json::image::MimeType(mime));
        }
        Ok(data)
    }

    fn push_view(&mut self, root: &mut json::Root, bytes: &[u8]) -> json::Index<json::buffer::View> {
        self.bin.resize(self.bin.len().next_multiple_of(4), 0);
        let view = json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64(bytes.len() as u64),
            byte_offset: Some(USize64(self.bin.len() as u64)),
            byte_stride: None,
            name: None,
            target: None,
            extensions: None,
            extras: Default::default(),
        };
        self.bin.extend_from_slice(bytes);
        root.push(view)
    }
}

/// A `.gltf`'s files besides its JSON, being gathered.
struct GltfFiles {
    files: BTreeMap<PathBuf, Vec<u8>>,
    out_dir: PathBuf,
    /// File names the model uses, so that a new one takes a free name.
    taken: Vec<String>,
}

impl GltfFiles {
    /// Keeps the source's files (buffers, images) beside the written model under the names it
    /// gives them; a `.glb` source's binary chunk becomes `<name>.bin`.
    fn gather(
        root: &mut json::Root,
        glb_bin: Option<Vec<u8>>,
        dir: Option<&Path>,
        out_dir: &Path,
        out: &Path,
    ) -> Result<GltfFiles, ModelExportError> {
        let mut data = GltfFiles { files: BTreeMap::new(), out_dir: out_dir.to_path_buf(), taken: Vec::new() };
        let same_dir = dir.zip(std::path::absolute(out_dir).ok()).is_some_and(|(d, o)| {
            std::path::absolute(d).is_ok_and(|d| d == o)
                || std::fs::canonicalize(d).ok().zip(std::fs::canonicalize(&o).ok()).is_some_and(|(a, b)| a == b)
        });
        let mut uris: Vec<String> = root.buffers.iter().filter_map(|b| b.uri.clone()).collect();
        uris.extend(root.images.iter().filter_map(|i| i.uri.clone()));
        uris.retain(|u| !u.starts_with("data:"));
        uris.sort_unstable();
        uris.dedup();
        data.taken.extend(uris.iter().cloned());
        let mut renamed: Vec<(String, String)> = Vec::new();
        for uri in uris.iter().filter(|_| !same_dir) {
            let decoded = uri.replace("%20", " ");
            let rel = Path::new(&decoded);
            if rel.is_absolute() || rel.components().any(|c| matches!(c, std::path::Component::ParentDir)) {
                return Err(ModelExportError::OutsideFolder { uri: uri.clone() });
            }
            let bytes =
                read_uri(uri, dir, uri).map_err(|message| ModelExportError::Read { path: uri.clone(), message })?;
            // A file of the output folder with other bytes is somebody else's: the carried one
            // takes a free name beside it.
            let clashes = |data: &GltfFiles, name: &str| {
                let path = out_dir.join(name.replace("%20", " "));
                (name != uri && data.taken.iter().any(|t| t == name))
                    || data.files.get(&path).is_some_and(|b| *b != bytes)
                    || (path.exists() && std::fs::read(&path).map_or(true, |on_disk| on_disk != bytes))
            };
            let mut name = uri.clone();
            let mut n = 1;
            while clashes(&data, &name) {
                n += 1;
                name = numbered(uri, n);
            }
            if name != *uri {
                data.taken.push(name.clone());
                renamed.push((uri.clone(), name.clone()));
            }
            data.files.insert(out_dir.join(name.replace("%20", " ")), bytes);
        }
        let rename = |u: &mut Option<String>| {
            if let Some(u) = u
                && let Some((_, new)) = renamed.iter().find(|(old, _)| old == u)
            {
                *u = new.clone();
            }
        };
        root.buffers.iter_mut().for_each(|b| rename(&mut b.uri));
        root.images.iter_mut().for_each(|i| rename(&mut i.uri));
        if let Some(bin) = glb_bin
            && let Some(i) = root.buffers.iter().position(|b| b.uri.is_none())
        {
            let stem = out.file_stem().map_or("model".into(), |s| s.to_string_lossy().into_owned());
            let len = root.buffers[i].byte_length.0 as usize;
            let bin = bin[..len.min(bin.len())].to_vec();
            let name = data.free_name(&format!("{stem}.bin"), &bin);
            data.files.insert(out_dir.join(&name), bin);
            root.buffers[i].uri = Some(name);
        }
        Ok(data)
    }

    /// A file name beside the model for `bytes`: `wanted`, or `<stem>_2.<ext>`, … where that is
    /// taken by the model or by a file on disk with other bytes.
    fn free_name(&mut self, wanted: &str, bytes: &[u8]) -> String {
        let mut name = wanted.to_string();
        let mut n = 1;
        let clashes = |this: &Self, name: &str| {
            let path = this.out_dir.join(name);
            this.taken.iter().any(|t| t == name)
                || this.files.contains_key(&path)
                || (path.exists() && std::fs::read(&path).map_or(true, |on_disk| on_disk != bytes))
        };
        while clashes(self, &name) {
            n += 1;
            name = numbered(wanted, n);
        }
        self.taken.push(name.clone());
        name
    }
}

/// Refuses an export whose JSON holds a `null` where the source had a number: a value past
/// f32's range (`3.5e38`), which gltf-json reads as infinity and serde writes as `null`.
fn check_finite(source: &[u8], written: &[u8], model: &str) -> Result<(), ModelExportError> {
    fn first_null(v: &serde_json::Value, at: &mut Vec<String>) -> bool {
        match v {
            serde_json::Value::Null => true,
            serde_json::Value::Array(a) => a.iter().enumerate().any(|(i, x)| within(at, i.to_string(), x)),
            serde_json::Value::Object(o) => o.iter().any(|(k, x)| within(at, k.clone(), x)),
            _ => false,
        }
    }
    /// Whether `x`, under key `key`, holds a null; `at` ends with the path to it if so.
    fn within(at: &mut Vec<String>, key: String, x: &serde_json::Value) -> bool {
        at.push(key);
        let found = first_null(x, at);
        if !found {
            at.pop();
        }
        found
    }
    // Quick: most exports hold no null at all.
    if !written.windows(4).any(|w| w == b"null") {
        return Ok(());
    }
    let (Ok(source), Ok(mut written)) =
        (serde_json::from_slice::<serde_json::Value>(source), serde_json::from_slice::<serde_json::Value>(written))
    else {
        return Ok(());
    };
    loop {
        let mut at = Vec::new();
        if !first_null(&written, &mut at) {
            return Ok(());
        }
        let pointer: String = at.iter().map(|k| format!("/{}", k.replace('~', "~0").replace('/', "~1"))).collect();
        match source.pointer(&pointer) {
            // The model's own null (in extras, say) passes through as it was.
            Some(serde_json::Value::Null) => {
                if let Some(v) = written.pointer_mut(&pointer) {
                    *v = serde_json::Value::Bool(false);
                }
            }
            found => {
                let shown_at = at.iter().fold(String::new(), |s, k| match k.parse::<usize>() {
                    Ok(_) => format!("{s}[{k}]"),
                    Err(_) if s.is_empty() => k.clone(),
                    Err(_) => format!("{s}.{k}"),
                });
                let value = found.map_or("not a finite number".to_string(), |v| v.to_string());
                return Err(ModelExportError::NotFinite { model: model.to_string(), at: shown_at, value });
            }
        }
    }
}

/// `uri` with `_n` before its file's extension: `tex/orm.png` → `tex/orm_2.png`.
fn numbered(uri: &str, n: u32) -> String {
    let (dir, file) = uri.rsplit_once('/').map_or(("", uri), |(d, f)| (d, f));
    let file = match file.rsplit_once('.') {
        Some((stem, ext)) if !stem.is_empty() => format!("{stem}_{n}.{ext}"),
        _ => format!("{file}_{n}"),
    };
    if dir.is_empty() { file } else { format!("{dir}/{file}") }
}

fn read_uri(uri: &str, dir: Option<&Path>, what: &str) -> Result<Vec<u8>, String> {
    if uri.starts_with("data:") {
        return gltf::buffer::Data::from_source(gltf::buffer::Source::Uri(uri), dir.or(Some(Path::new("."))))
            .map(|d| d.0)
            .map_err(|e| format!("{what}: invalid data URI: {e}"));
    }
    let dir = dir.ok_or_else(|| format!("{what} names the file `{uri}`, but the model is not on disk"))?;
    let file = dir.join(uri.replace("%20", " "));
    std::fs::read(&file).map_err(|e| format!("{what} `{uri}` ({}): {e}", file.display()))
}

fn mime_of(bytes: &[u8]) -> Option<&'static str> {
    match image::guess_format(bytes).ok()? {
        image::ImageFormat::Png => Some("image/png"),
        image::ImageFormat::Jpeg => Some("image/jpeg"),
        _ => None,
    }
}

/// The media type of an image carried into a `.glb`.
fn carried_mime(bytes: &[u8], uri: &str) -> Option<&'static str> {
    if let Some(m) = mime_of(bytes) {
        return Some(m);
    }
    if bytes.len() >= 12 && &bytes[..4] == b"RIFF" && &bytes[8..12] == b"WEBP" {
        return Some("image/webp");
    }
    if bytes.starts_with(&[0xAB, 0x4B, 0x54, 0x58, 0x20, 0x32, 0x30, 0xBB]) {
        return Some("image/ktx2");
    }
    let lower = uri.to_ascii_lowercase();
    [(".webp", "image/webp"), (".ktx2", "image/ktx2")].into_iter().find(|(e, _)| lower.ends_with(e)).map(|(_, m)| m)
}

fn use_extension(root: &mut json::Root, name: &str) {
    if !root.extensions_used.iter().any(|e| e == name) {
        root.extensions_used.push(name.to_string());
    }
}

/// Writes `ov` into material `index` of `root`.
fn apply_override(
    root: &mut json::Root,
    index: usize,
    ov: &MaterialOverride,
    scene_dir: &AssetPath,
    writer: &mut Writer,
) -> Result<(), ModelExportError> {
    let MaterialOverride {
        albedo,
        alpha,
        metallic,
        roughness,
        normal_scale,
        occlusion_strength,
        emissive,
        alpha_mode,
        alpha_cutoff,
        double_sided,
        uv_offset,
        uv_rotation,
        uv_scale,
        // Written by `add_override_textures` and `write_texture_slots`, slot by slot.
        albedo_map: _,
        metallic_roughness_map: _,
        normal_map: _,
        occlusion_map: _,
        emissive_map: _,
    } = ov;
    // New textures first: they need `root` whole.
    let replaced = add_override_textures(root, index, ov, scene_dir, writer)?;

    let m = &mut root.materials[index];
    // Read before any slot changes: the transform the model's own textures are drawn with.
    let own = own_transform(m);
    write_base_factors(&mut m.pbr_metallic_roughness, *albedo, *alpha, *metallic, *roughness);
    write_alpha(m, *alpha_mode, *alpha_cutoff, *double_sided);
    write_texture_slots(m, ov, &replaced);
    if let (Some(v), Some(n)) = (normal_scale, &mut m.normal_texture) {
        n.scale = *v;
    }
    if let (Some(v), Some(o)) = (occlusion_strength, &mut m.occlusion_texture) {
        o.strength.0 = *v;
    }
    let strength_used = emissive.is_some_and(|e| write_emissive(m, e));
    let touches_textures = ModelTexture::ALL.into_iter().any(|t| ov.texture(t).is_some());
    if write_uv_transform(m, own, (*uv_offset, *uv_rotation, *uv_scale), touches_textures) {
        use_extension(root, TRANSFORM);
    }
    if strength_used {
        use_extension(root, "KHR_materials_emissive_strength");
    }
    Ok(())
}

/// The textures `ov` gives by path, each added to `root` with its image, for material `index`.
fn add_override_textures(
    root: &mut json::Root,
    index: usize,
    ov: &MaterialOverride,
    scene_dir: &AssetPath,
    writer: &mut Writer,
) -> Result<Vec<(ModelTexture, json::Index<json::Texture>)>, ModelExportError> {
    let mut replaced = Vec::new();
    for t in ModelTexture::ALL {
        let Some(MapOverride::Path(p)) = ov.texture(t) else { continue };
        let image = push_override_image(root, t, p, scene_dir, writer)?;
        // The sampler the slot had, else the one the material's other textures use.
        let sampler = slot_texture(&root.materials[index], t)
            .or_else(|| ModelTexture::ALL.into_iter().find_map(|s| slot_texture(&root.materials[index], s)))
            .and_then(|tex| root.textures.get(tex.value()).and_then(|t| t.sampler));
        let texture = root.push(json::Texture {
            name: None,
            sampler,
            source: image,
            extensions: None,
            extras: Default::default(),
        });
        replaced.push((t, texture));
    }
    Ok(replaced)
}

/// The image file `p` (resolved from `scene_dir`) that replaces slot `t`, added to `root`:
/// carried in the `.glb`'s buffer, or written beside a `.gltf`. Only PNG and JPEG are taken.
fn push_override_image(
    root: &mut json::Root,
    t: ModelTexture,
    p: &str,
    scene_dir: &AssetPath,
    writer: &mut Writer,
) -> Result<json::Index<json::Image>, ModelExportError> {
    let path = scene_dir.join(p).map_err(|e| ModelExportError::Read { path: p.to_string(), message: e.to_string() })?;
    let shown = path.display_path().display().to_string();
    // The image is named by its file alone: an exported model carries no local paths.
    let image_name = path.display_path().file_name().map(|n| n.to_string_lossy().into_owned());
    let bytes =
        path.read_bytes().map_err(|e| ModelExportError::Read { path: shown.clone(), message: e.to_string() })?;
    let Some(mime) = mime_of(&bytes) else {
        return Err(ModelExportError::UnsupportedImage { key: t.key().into(), path: shown });
    };
    let image = match writer {
        Writer::Glb(data) => {
            let view = data.push_view(root, &bytes);
            json::Image {
                buffer_view: Some(view),
                mime_type: Some(json::image::MimeType(mime.into())),
                name: image_name.clone(),
                uri: None,
                extensions: None,
                extras: Default::default(),
            }
        }
        Writer::Gltf(files) => {
            let file_name = match &path {
                AssetPath::File(f) => f.file_name().map(|n| n.to_string_lossy().into_owned()),
                _ => None,
            }
            .unwrap_or_else(|| format!("{}.{}", t.key(), if mime == "image/png" { "png" } else { "jpg" }));
            let name = files.free_name(&file_name, &bytes);
            files.files.insert(files.out_dir.join(&name), bytes);
            json::Image {
                buffer_view: None,
                mime_type: None,
                name: image_name.clone(),
                uri: Some(name),
                extensions: None,
                extras: Default::default(),
            }
        }
    };
    Ok(root.push(image))
}

fn write_base_factors(
    pbr: &mut json::material::PbrMetallicRoughness,
    albedo: Option<[f32; 3]>,
    alpha: Option<f32>,
    metallic: Option<f32>,
    roughness: Option<f32>,
) {
    let [r, g, b, a] = &mut pbr.base_color_factor.0;
    if let Some(c) = albedo {
        [*r, *g, *b] = c;
    }
    if let Some(v) = alpha {
        *a = v;
    }
    if let Some(v) = metallic {
        pbr.metallic_factor.0 = v;
    }
    if let Some(v) = roughness {
        pbr.roughness_factor.0 = v;
    }
}

fn write_alpha(
    m: &mut json::Material,
    alpha_mode: Option<AlphaMode>,
    alpha_cutoff: Option<f32>,
    double_sided: Option<bool>,
) {
    if let Some(mode) = alpha_mode {
        m.alpha_mode = Checked::Valid(match mode {
            AlphaMode::Opaque => json::material::AlphaMode::Opaque,
            AlphaMode::Mask => json::material::AlphaMode::Mask,
            AlphaMode::Blend => json::material::AlphaMode::Blend,
        });
    }
    if let Some(v) = alpha_cutoff {
        m.alpha_cutoff = Some(json::material::AlphaCutoff(v));
    }
    // glTF gives a cutoff only to MASK.
    if m.alpha_mode != Checked::Valid(json::material::AlphaMode::Mask) {
        m.alpha_cutoff = None;
    }
    if let Some(d) = double_sided {
        m.double_sided = d;
    }
}

/// Each slot `ov` switches off is cleared; each it gives a file is pointed at its new texture.
fn write_texture_slots(
    m: &mut json::Material,
    ov: &MaterialOverride,
    replaced: &[(ModelTexture, json::Index<json::Texture>)],
) {
    for t in ModelTexture::ALL {
        let new = replaced.iter().find(|(s, _)| *s == t).map(|(_, tex)| *tex);
        match (ov.texture(t), new) {
            (Some(MapOverride::Enabled(false)), _) => clear_slot(m, t),
            (_, Some(tex)) => set_slot(m, t, tex),
            _ => {}
        }
    }
}

/// Writes emission `e`; whether it needed `KHR_materials_emissive_strength`.
fn write_emissive(m: &mut json::Material, e: [f32; 3]) -> bool {
    // glTF's factor is at most 1; the rest is KHR_materials_emissive_strength.
    let peak = e.iter().copied().fold(0.0f32, f32::max);
    let ext = m.extensions.get_or_insert_with(Default::default);
    if peak > 1.0 {
        m.emissive_factor.0 = e.map(|c| c / peak);
        ext.emissive_strength = Some(json::extensions::material::EmissiveStrength {
            emissive_strength: json::extensions::material::EmissiveStrengthFactor(peak),
        });
        true
    } else {
        m.emissive_factor.0 = e;
        ext.emissive_strength = None;
        false
    }
}

/// Writes the texture transform Kiln draws `m` with, given the model's own transform `own` and
/// the override's (offset, rotation, scale); whether the transform extension is now used.
fn write_uv_transform(
    m: &mut json::Material,
    own: ([f32; 2], f32, [f32; 2]),
    (uv_offset, uv_rotation, uv_scale): (Option<[f32; 2]>, Option<f32>, Option<[f32; 2]>),
    touches_textures: bool,
) -> bool {
    // Kiln draws every texture of a material with one transform. Where the override changes it,
    // or changes which textures there are, every texture gets the transform Kiln draws with.
    if !(uv_offset.is_some() || uv_rotation.is_some() || uv_scale.is_some() || touches_textures) {
        return false;
    }
    let (o, r, sc) = own;
    let drawn = (uv_offset.unwrap_or(o), uv_rotation.unwrap_or(r), uv_scale.unwrap_or(sc));
    // An identity transform is written too where a texture has one of its own, which would
    // otherwise stay (an override back to identity, a base colour texture switched off).
    if drawn != ([0.0; 2], 0.0, [1.0; 2]) || ModelTexture::ALL.into_iter().any(|t| has_transform(m, t)) {
        for t in ModelTexture::ALL {
            set_transform(m, t, drawn.0, drawn.1, drawn.2);
        }
        return true;
    }
    false
}

fn slot_texture(m: &json::Material, t: ModelTexture) -> Option<json::Index<json::Texture>> {
    match t {
        ModelTexture::BaseColor => m.pbr_metallic_roughness.base_color_texture.as_ref().map(|i| i.index),
        ModelTexture::MetallicRoughness => {
            m.pbr_metallic_roughness.metallic_roughness_texture.as_ref().map(|i| i.index)
        }
        ModelTexture::Normal => m.normal_texture.as_ref().map(|i| i.index),
        ModelTexture::Occlusion => m.occlusion_texture.as_ref().map(|i| i.index),
        ModelTexture::Emissive => m.emissive_texture.as_ref().map(|i| i.index),
    }
}

fn clear_slot(m: &mut json::Material, t: ModelTexture) {
    match t {
        ModelTexture::BaseColor => m.pbr_metallic_roughness.base_color_texture = None,
        ModelTexture::MetallicRoughness => m.pbr_metallic_roughness.metallic_roughness_texture = None,
        ModelTexture::Normal => m.normal_texture = None,
        ModelTexture::Occlusion => m.occlusion_texture = None,
        ModelTexture::Emissive => m.emissive_texture = None,
    }
}

/// Points slot `t` at `texture`, keeping what else its reference held (scale, strength,
/// extensions).
fn set_slot(m: &mut json::Material, t: ModelTexture, texture: json::Index<json::Texture>) {
    let info = |old: &mut Option<json::texture::Info>| match old {
        Some(i) => i.index = texture,
        None => {
            *old =
                Some(json::texture::Info { index: texture, tex_coord: 0, extensions: None, extras: Default::default() })
        }
    };
    match t {
        ModelTexture::BaseColor => info(&mut m.pbr_metallic_roughness.base_color_texture),
        ModelTexture::MetallicRoughness => info(&mut m.pbr_metallic_roughness.metallic_roughness_texture),
        ModelTexture::Emissive => info(&mut m.emissive_texture),
        ModelTexture::Normal => match &mut m.normal_texture {
            Some(n) => n.index = texture,
            None => {
                m.normal_texture = Some(json::material::NormalTexture {
                    index: texture,
                    scale: 1.0,
                    tex_coord: 0,
                    extensions: None,
                    extras: Default::default(),
                })
            }
        },
        ModelTexture::Occlusion => match &mut m.occlusion_texture {
            Some(o) => o.index = texture,
            None => {
                m.occlusion_texture = Some(json::material::OcclusionTexture {
                    index: texture,
                    strength: json::material::StrengthFactor(1.0),
                    tex_coord: 0,
                    extensions: None,
                    extras: Default::default(),
                })
            }
        },
    }
}

const TRANSFORM: &str = "KHR_texture_transform";

/// A typed texture transform as plain JSON: gltf-json's own writes `"texCoord": null` when it
/// has none, which glTF forbids.
fn plain_transform(t: &json::extensions::texture::TextureTransform) -> serde_json::Value {
    let mut v = serde_json::json!({
        "offset": t.offset.0.map(json_number),
        "rotation": json_number(t.rotation.0),
        "scale": t.scale.0.map(json_number),
    });
    if let Some(c) = t.tex_coord {
        v["texCoord"] = c.into();
    }
    if let Some(extras) = &t.extras
        && let Ok(extras) = serde_json::from_str::<serde_json::Value>(extras.get())
    {
        v["extras"] = extras;
    }
    v
}

/// Whether slot `t` of `m` has a texture with a `KHR_texture_transform`.
fn has_transform(m: &json::Material, t: ModelTexture) -> bool {
    let info = |i: &Option<json::texture::Info>| {
        i.as_ref()
            .and_then(|i| i.extensions.as_ref())
            .is_some_and(|e| e.texture_transform.is_some() || e.others.contains_key(TRANSFORM))
    };
    match t {
        ModelTexture::BaseColor => info(&m.pbr_metallic_roughness.base_color_texture),
        ModelTexture::MetallicRoughness => info(&m.pbr_metallic_roughness.metallic_roughness_texture),
        ModelTexture::Emissive => info(&m.emissive_texture),
        ModelTexture::Normal => m
            .normal_texture
            .as_ref()
            .and_then(|n| n.extensions.as_ref())
            .is_some_and(|e| e.others.contains_key(TRANSFORM)),
        ModelTexture::Occlusion => m
            .occlusion_texture
            .as_ref()
            .and_then(|o| o.extensions.as_ref())
            .is_some_and(|e| e.others.contains_key(TRANSFORM)),
    }
}

/// Sets `KHR_texture_transform` on slot `t`'s texture reference, if the material has one,
/// keeping the `texCoord` an existing transform gave.
fn set_transform(m: &mut json::Material, t: ModelTexture, offset: [f32; 2], rotation: f32, scale: [f32; 2]) {
    // Written as plain JSON for every slot (see `plain_transform`); normal and occlusion
    // references have no typed field for it anyway.
    let value = |tex_coord: Option<u32>| {
        use json::extensions::texture::{
            TextureTransform, TextureTransformOffset, TextureTransformRotation, TextureTransformScale,
        };
        plain_transform(&TextureTransform {
            offset: TextureTransformOffset(offset),
            rotation: TextureTransformRotation(rotation),
            scale: TextureTransformScale(scale),
            tex_coord,
            extras: Default::default(),
        })
    };
    let untyped_tex_coord = |others: &serde_json::Map<String, serde_json::Value>| {
        others.get(TRANSFORM).and_then(|v| v["texCoord"].as_u64()).map(|c| c as u32)
    };
    let info = |i: &mut Option<json::texture::Info>| {
        if let Some(i) = i {
            let ext = i.extensions.get_or_insert_with(Default::default);
            let tex_coord = ext.texture_transform.take().and_then(|t| t.tex_coord).or(untyped_tex_coord(&ext.others));
            ext.others.insert(TRANSFORM.into(), value(tex_coord));
        }
    };
    match t {
        ModelTexture::BaseColor => info(&mut m.pbr_metallic_roughness.base_color_texture),
        ModelTexture::MetallicRoughness => info(&mut m.pbr_metallic_roughness.metallic_roughness_texture),
        ModelTexture::Emissive => info(&mut m.emissive_texture),
        ModelTexture::Normal => {
            if let Some(n) = &mut m.normal_texture {
                let ext = n.extensions.get_or_insert_with(Default::default);
                let tex_coord = untyped_tex_coord(&ext.others);
                ext.others.insert(TRANSFORM.into(), value(tex_coord));
            }
        }
        ModelTexture::Occlusion => {
            if let Some(o) = &mut m.occlusion_texture {
                let ext = o.extensions.get_or_insert_with(Default::default);
                let tex_coord = untyped_tex_coord(&ext.others);
                ext.others.insert(TRANSFORM.into(), value(tex_coord));
            }
        }
    }
}

/// An f32 as the JSON number with its shortest decimal form (`0.3`, not the f64 widening
/// `0.30000001192092896`), as gltf-json writes its own f32 fields.
fn json_number(v: f32) -> serde_json::Value {
    v.to_string().parse::<f64>().ok().and_then(serde_json::Number::from_f64).map_or(serde_json::Value::Null, Into::into)
}

/// The texture transform Kiln draws material `m` with before any override: the importer's,
/// that of the first texture in the order base colour, metallic-roughness, normal, occlusion,
/// emissive (a normal or occlusion texture first means none).
fn own_transform(m: &json::Material) -> ([f32; 2], f32, [f32; 2]) {
    let identity = ([0.0; 2], 0.0, [1.0; 2]);
    let of = |i: &json::texture::Info| {
        i.extensions
            .as_ref()
            .and_then(|e| e.texture_transform.as_ref())
            .map_or(identity, |t| (t.offset.0, t.rotation.0, t.scale.0))
    };
    let pbr = &m.pbr_metallic_roughness;
    if let Some(i) = pbr.base_color_texture.as_ref().or(pbr.metallic_roughness_texture.as_ref()) {
        return of(i);
    }
    if m.normal_texture.is_some() || m.occlusion_texture.is_some() {
        return identity;
    }
    m.emissive_texture.as_ref().map_or(identity, of)
}
