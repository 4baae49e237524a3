//! Comparing two images, two files or two render bundles: the numbers and maps of `kiln diff`
//! and of the workbench's compare view. Plain data, no GPU.
//!
//! A is the reference and B the image under test, in every number:
//! * relative RMSE: √(mean((B − A)²)) / mean(A), over the RGB channels of the texels finite in
//!   both (0 when the images are equal, even where A is black);
//! * max abs: max |B − A| over the same channels;
//! * mean ratio: ΣB / ΣA over the same channels (1 when both sums are 0);
//! * relative difference (a map): |B − A| / max(|A|, [`RELATIVE_EPSILON`]);
//! * FLIP (Andersson et al. 2020, NVIDIA's `nv-flip`): the mean of its error map. FLIP compares
//!   8-bit display images, so linear images are first display-encoded, both with A's
//!   [`DisplayTransform`] (its tone mapper and exposure); display images (PNG, `final`) are
//!   taken as they are.
//!
//! Non-finite texels are counted, per image, and left out of every sum.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::image_f32::ImageF32;
pub use crate::reference::tonemap::DisplayTransform;

/// The ε of the relative difference |B − A| / max(|A|, ε): small against every value a lit
/// texel holds in scene units or display encoding, so it guards only black texels of A.
pub const RELATIVE_EPSILON: f64 = 1e-4;

#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    #[error("{a} is {}x{}, but {b} is {}x{}: only images of one size compare", a_size.0, a_size.1, b_size.0, b_size.1)]
    SizeMismatch { a: PathBuf, b: PathBuf, a_size: (u32, u32), b_size: (u32, u32) },
    #[error("{path}: cannot read it: {message}")]
    Read { path: PathBuf, message: String },
    #[error("{path}: {kind} is not an image Kiln compares (EXR, PNG or JPEG)")]
    UnknownKind { path: PathBuf, kind: String },
    #[error("{a} is a bundle folder and {b} is not: compare two bundles or two image files")]
    Mixed { a: PathBuf, b: PathBuf },
    #[error("{path}: not a render bundle: it has no final.exr, scene.exr or final.png")]
    NotABundle { path: PathBuf },
    #[error("{path}: line {line}: {message}")]
    Settings { path: PathBuf, line: usize, message: String },
    #[error(
        "{a} holds {a_kind} values and {b} holds {b_kind} values: compare files of one kind (an EXR with an EXR, a PNG with a PNG)"
    )]
    MixedKinds { a: PathBuf, b: PathBuf, a_kind: &'static str, b_kind: &'static str },
}

/// Whether a target of this format (as `report.json` writes it, `Rgba8Unorm`) holds
/// display-encoded values: the tone map's output and the passes after it.
pub fn is_display_format(format: &str) -> bool {
    format.starts_with("Rgba8")
}

/// How an image's values map to what FLIP sees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Encoding {
    /// Already display-encoded in [0, 1] (PNG, `final`, the passes after the tone map).
    Display,
    /// Linear; display-encoded by this transform.
    Linear(DisplayTransform),
}

impl Encoding {
    /// The 8-bit sRGB RGB bytes FLIP takes.
    pub fn display_rgb8(&self, img: &ImageF32) -> Vec<u8> {
        let quantise = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        img.texels
            .iter()
            .flat_map(|t| {
                let rgb = [t[0] as f64, t[1] as f64, t[2] as f64];
                let shown = match self {
                    Encoding::Display => rgb.map(|v| if v.is_finite() { v } else { 0.0 }),
                    Encoding::Linear(transform) => transform.encode(rgb),
                };
                shown.map(quantise)
            })
            .collect()
    }
}

/// The numbers of one comparison, B against A.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Metrics {
    pub width: u32,
    pub height: u32,
    pub rel_rmse: f64,
    pub max_abs: f64,
    pub mean_ratio: f64,
    pub flip_mean: f64,
    pub nonfinite_a: u64,
    pub nonfinite_b: u64,
}

fn check_size(a: &ImageF32, b: &ImageF32, a_path: &Path, b_path: &Path) -> Result<(), CompareError> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(CompareError::SizeMismatch {
            a: a_path.to_path_buf(),
            b: b_path.to_path_buf(),
            a_size: (a.width, a.height),
            b_size: (b.width, b.height),
        });
    }
    Ok(())
}

fn finite_rgb(t: &[f32; 4]) -> Option<[f64; 3]> {
    let rgb = [t[0] as f64, t[1] as f64, t[2] as f64];
    rgb.iter().all(|c| c.is_finite()).then_some(rgb)
}

/// The float numbers of B against A, without FLIP. Sizes must match.
fn float_metrics(a: &ImageF32, b: &ImageF32) -> Metrics {
    let (mut sq, mut sum_a, mut sum_b, mut max_abs, mut channels) = (0.0, 0.0, 0.0, 0.0f64, 0usize);
    for (ta, tb) in a.texels.iter().zip(&b.texels) {
        let (Some(va), Some(vb)) = (finite_rgb(ta), finite_rgb(tb)) else { continue };
        for c in 0..3 {
            let d = vb[c] - va[c];
            sq += d * d;
            sum_a += va[c];
            sum_b += vb[c];
            max_abs = max_abs.max(d.abs());
            channels += 1;
        }
    }
    let n = channels.max(1) as f64;
    let rmse = (sq / n).sqrt();
    let rel_rmse = if rmse == 0.0 { 0.0 } else { rmse / (sum_a / n).abs() };
    let mean_ratio = if sum_a == 0.0 && sum_b == 0.0 { 1.0 } else { sum_b / sum_a };
    Metrics {
        width: a.width,
        height: a.height,
        rel_rmse,
        max_abs,
        mean_ratio,
        flip_mean: 0.0,
        nonfinite_a: a.nonfinite_texels(),
        nonfinite_b: b.nonfinite_texels(),
    }
}

/// FLIP's per-texel error (row 0 at the top, in [0, 1]) and its mean, on both images
/// display-encoded by `encoding`. Sizes must match.
pub struct Flip {
    pub error: Vec<f32>,
    pub mean: f64,
    pub width: u32,
    pub height: u32,
}

impl Flip {
    /// The error map through FLIP's own magma colour map, as 8-bit RGBA.
    pub fn magma(&self) -> image::RgbaImage {
        let map = nv_flip::FlipImageFloat::with_data(self.width, self.height, &self.error);
        let rgb = map.apply_color_lut(&nv_flip::magma_lut()).to_vec();
        let rgba = rgb.chunks_exact(3).flat_map(|p| [p[0], p[1], p[2], 255]).collect();
        image::RgbaImage::from_raw(self.width, self.height, rgba).expect("FLIP keeps the size")
    }

    /// The error map as a grey linear image (for EXR).
    pub fn to_image(&self) -> ImageF32 {
        ImageF32 {
            width: self.width,
            height: self.height,
            texels: self.error.iter().map(|&e| [e, e, e, 1.0]).collect(),
        }
    }
}

fn flip_unchecked(a: &ImageF32, b: &ImageF32, encoding: Encoding) -> Flip {
    let (w, h) = (a.width, a.height);
    let reference = nv_flip::FlipImageRgb8::with_data(w, h, &encoding.display_rgb8(a));
    let test = nv_flip::FlipImageRgb8::with_data(w, h, &encoding.display_rgb8(b));
    let map = nv_flip::flip(reference, test, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let mean = nv_flip::FlipPool::from_image(&map).mean() as f64;
    Flip { error: map.to_vec(), mean, width: w, height: h }
}

/// [`Flip`] of B against A.
pub fn flip(a: &ImageF32, b: &ImageF32, encoding: Encoding) -> Result<Flip, CompareError> {
    check_size(a, b, Path::new("A"), Path::new("B"))?;
    Ok(flip_unchecked(a, b, encoding))
}

/// Every number of B against A, FLIP included.
pub fn metrics(a: &ImageF32, b: &ImageF32, encoding: Encoding) -> Result<Metrics, CompareError> {
    check_size(a, b, Path::new("A"), Path::new("B"))?;
    let mut m = float_metrics(a, b);
    m.flip_mean = flip_unchecked(a, b, encoding).mean;
    Ok(m)
}

/// [`metrics`] and the FLIP map, of two images read from `a_path` and `b_path` (for messages).
pub fn compare_images(
    a: &ImageF32,
    b: &ImageF32,
    encoding: Encoding,
    a_path: &Path,
    b_path: &Path,
) -> Result<(Metrics, Flip), CompareError> {
    check_size(a, b, a_path, b_path)?;
    let mut m = float_metrics(a, b);
    let f = flip_unchecked(a, b, encoding);
    m.flip_mean = f.mean;
    Ok((m, f))
}

/// |B − A| per channel (alpha 1); NaN where either texel is non-finite. Sizes must match.
pub fn abs_difference(a: &ImageF32, b: &ImageF32) -> ImageF32 {
    per_texel(a, b, |va, vb| (vb - va).abs())
}

/// |B − A| / max(|A|, [`RELATIVE_EPSILON`]) per channel (alpha 1); NaN where either texel is
/// non-finite. Sizes must match.
pub fn relative_difference(a: &ImageF32, b: &ImageF32) -> ImageF32 {
    per_texel(a, b, |va, vb| (vb - va).abs() / va.abs().max(RELATIVE_EPSILON))
}

/// Texels where any RGB channel of B differs from A by more than `threshold` (or where exactly
/// one of them is non-finite). Sizes must match.
pub fn changed_texels(a: &ImageF32, b: &ImageF32, threshold: f64) -> Vec<bool> {
    a.texels
        .iter()
        .zip(&b.texels)
        .map(|(ta, tb)| match (finite_rgb(ta), finite_rgb(tb)) {
            (Some(va), Some(vb)) => (0..3).any(|c| (vb[c] - va[c]).abs() > threshold),
            (None, None) => false,
            _ => true,
        })
        .collect()
}

fn per_texel(a: &ImageF32, b: &ImageF32, f: impl Fn(f64, f64) -> f64) -> ImageF32 {
    assert_eq!((a.width, a.height), (b.width, b.height), "callers check the sizes first");
    let texels = a
        .texels
        .iter()
        .zip(&b.texels)
        .map(|(ta, tb)| match (finite_rgb(ta), finite_rgb(tb)) {
            (Some(va), Some(vb)) => {
                let d: [f64; 3] = std::array::from_fn(|c| f(va[c], vb[c]));
                [d[0] as f32, d[1] as f32, d[2] as f32, 1.0]
            }
            _ => [f32::NAN, f32::NAN, f32::NAN, 1.0],
        })
        .collect();
    ImageF32 { width: a.width, height: a.height, texels }
}

/// Reads an EXR (linear) or a PNG/JPEG (display-encoded, 8 or 16 bits) as f32 RGBA.
pub fn read_image(path: &Path) -> Result<(ImageF32, bool), CompareError> {
    let kind = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    match kind.as_str() {
        "exr" => crate::export::read_exr(path)
            .map(|img| (img, false))
            .map_err(|message| CompareError::Read { path: path.to_path_buf(), message: strip_path(path, message) }),
        "png" | "jpg" | "jpeg" => {
            let img = image::open(path)
                .map_err(|e| CompareError::Read { path: path.to_path_buf(), message: e.to_string() })?;
            let rgba = img.to_rgba32f();
            let (width, height) = rgba.dimensions();
            let texels = rgba.pixels().map(|p| p.0).collect();
            Ok((ImageF32 { width, height, texels }, true))
        }
        _ => Err(CompareError::UnknownKind { path: path.to_path_buf(), kind: format!("`.{kind}`") }),
    }
}

/// What a render bundle says about its own images: the display transform of its settings and
/// which of its buffers are display-encoded.
#[derive(Debug, Clone, PartialEq)]
pub struct Bundle {
    pub dir: PathBuf,
    /// The bundle's tone mapper and `post.hdr`, with its exposure multiplier 2^EV.
    pub transform: DisplayTransform,
    /// Targets stored display-encoded (8-bit formats in `report.json`).
    pub display_targets: BTreeSet<String>,
}

/// Whether `dir` looks like a render bundle.
pub fn is_bundle(dir: &Path) -> bool {
    dir.is_dir() && ["final.exr", "scene.exr", "final.png"].iter().any(|f| dir.join(f).is_file())
}

impl Bundle {
    /// Reads `settings.toml` (tone mapper, exposure, `post.hdr`) and `report.json` (the target
    /// formats). A bundle without `settings.toml` takes the defaults.
    pub fn open(dir: &Path) -> Result<Self, CompareError> {
        if !is_bundle(dir) {
            return Err(CompareError::NotABundle { path: dir.to_path_buf() });
        }
        let mut transform = DisplayTransform::default();
        let settings = dir.join("settings.toml");
        // Only a missing file falls back to the defaults; one that cannot be read is an error.
        let read = |path: &Path| match std::fs::read_to_string(path) {
            Ok(text) => Ok(Some(text)),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(CompareError::Read { path: path.to_path_buf(), message: e.to_string() }),
        };
        if let Some(text) = read(&settings)? {
            let doc: toml::Table = toml::from_str(&text).map_err(|e| settings_error(&settings, &text, &e))?;
            if let Some(post) = doc.get("post") {
                // The path of a bad value names its key and so its line.
                let post: crate::settings::PostSettings =
                    serde_path_to_error::deserialize(post.clone()).map_err(|e| {
                        let key = format!("post.{}", e.path());
                        CompareError::Settings {
                            path: settings.clone(),
                            line: line_of_key(&text, &key),
                            message: format!("key `{key}`: {}", e.inner().message()),
                        }
                    })?;
                transform.tonemapper = post.tonemap;
                transform.hdr = post.hdr;
                transform.exposure = post.exposure_multiplier() as f64;
            }
            // A debug view's material data is shown without the tone map, and stored unexposed.
            if let Some(view) = doc.get("render").and_then(|r| r.get("debug_view")) {
                let view: crate::settings::DebugView =
                    view.clone().try_into().map_err(|e: toml::de::Error| CompareError::Settings {
                        path: settings.clone(),
                        line: line_of_key(&text, "render.debug_view"),
                        message: format!("render.debug_view: {}", e.message()),
                    })?;
                transform.encoding = view.encoding();
                if view.encoding() != crate::settings::DebugEncoding::Radiance {
                    transform.exposure = 1.0;
                }
            }
        }
        let mut display_targets = BTreeSet::new();
        let report_path = dir.join("report.json");
        match read(&report_path)? {
            Some(text) => {
                let report: serde_json::Value = serde_json::from_str(&text)
                    .map_err(|e| CompareError::Read { path: report_path.clone(), message: e.to_string() })?;
                for t in report["targets"].as_array().into_iter().flatten() {
                    if let (Some(name), Some(format)) = (t["name"].as_str(), t["format"].as_str())
                        && is_display_format(format)
                    {
                        display_targets.insert(name.to_string());
                    }
                }
            }
            // A bundle without its report: only `final` is known to be display-encoded.
            None => {
                display_targets.insert("final".into());
            }
        }
        Ok(Self { dir: dir.to_path_buf(), transform, display_targets })
    }

    /// How a file of this bundle (relative to it) is encoded.
    pub fn encoding_of(&self, file: &str) -> Encoding {
        let pre_exposed = DisplayTransform { exposure: 1.0, ..self.transform };
        if file.ends_with(".png") || file.ends_with(".jpg") {
            return Encoding::Display;
        }
        if file == "scene.exr" {
            return Encoding::Linear(self.transform);
        }
        if let Some(name) = file.strip_prefix("buffers/").and_then(|f| f.strip_suffix(".exr"))
            && self.display_targets.contains(name)
        {
            return Encoding::Display;
        }
        Encoding::Linear(pre_exposed)
    }

    /// The bundle's image files, relative to it: `final.png`, `final.exr`, `scene.exr` and
    /// `buffers/*.exr`, sorted.
    pub fn files(&self) -> Vec<String> {
        let mut out: Vec<String> = ["final.png", "final.exr", "scene.exr"]
            .into_iter()
            .filter(|f| self.dir.join(f).is_file())
            .map(String::from)
            .collect();
        let mut buffers: Vec<String> = std::fs::read_dir(self.dir.join("buffers"))
            .into_iter()
            .flatten()
            .filter_map(|e| e.ok())
            .filter_map(|e| e.file_name().into_string().ok())
            .filter(|n| n.ends_with(".exr"))
            .map(|n| format!("buffers/{n}"))
            .collect();
        buffers.sort();
        out.extend(buffers);
        out
    }
}

/// `export::read_exr` puts the path first; the error names it once.
fn strip_path(path: &Path, message: String) -> String {
    message.strip_prefix(&format!("{}: ", path.display())).map(String::from).unwrap_or(message)
}

fn line_of_key(text: &str, key: &str) -> usize {
    crate::toml_doc::line_of_key(text, key).unwrap_or(1)
}

fn settings_error(path: &Path, text: &str, e: &toml::de::Error) -> CompareError {
    let line = e.span().map_or(1, |s| crate::toml_doc::line_of_offset(text, s.start));
    CompareError::Settings { path: path.to_path_buf(), line, message: e.message().to_string() }
}

/// One file of a diff: its numbers, or which side lacks it.
#[derive(Debug, Clone, Serialize)]
pub struct FileDiff {
    pub file: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metrics: Option<Metrics>,
    /// `"A"` or `"B"`: the side that lacks the file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub missing_in: Option<&'static str>,
    /// How FLIP saw the images: `display` or `<tonemapper> at ×<exposure>` (A's transform).
    pub flip_on: String,
}

/// A difference map and the FLIP map of one file, for `--out`.
pub struct FileMaps {
    pub file: String,
    pub difference: ImageF32,
    pub flip: Flip,
}

/// How FLIP saw the images, in words. `whose`: "A's" for a bundle's transform, "the default"
/// for two loose files.
pub fn describe(encoding: Encoding, whose: &str) -> String {
    match encoding {
        Encoding::Display => "display values as stored".into(),
        Encoding::Linear(t) => match t.encoding {
            crate::settings::DebugEncoding::LinearColor => "linear colour data, clamped and sRGB-encoded".into(),
            crate::settings::DebugEncoding::Data => "material data, clamped, as stored".into(),
            crate::settings::DebugEncoding::Radiance => {
                let op = serde_json::to_value(t.tonemapper)
                    .ok()
                    .and_then(|v| v.as_str().map(String::from))
                    .unwrap_or_default();
                let ldr = if t.hdr { "" } else { ", LDR path" };
                format!("{whose} tone map: {op} at exposure x{:.4}{ldr}", t.exposure)
            }
        },
    }
}

/// Compares two bundle folders or two image files, B against A.
pub fn diff_paths(a: &Path, b: &Path, keep_maps: bool) -> Result<(Vec<FileDiff>, Vec<FileMaps>), CompareError> {
    let (a_dir, b_dir) = (a.is_dir(), b.is_dir());
    if a_dir != b_dir {
        return Err(CompareError::Mixed {
            a: if a_dir { a } else { b }.to_path_buf(),
            b: if a_dir { b } else { a }.to_path_buf(),
        });
    }
    let mut diffs = Vec::new();
    let mut maps = Vec::new();
    let one = |file: String,
               pa: &Path,
               pb: &Path,
               encoding: Option<Encoding>|
     -> Result<(FileDiff, Option<FileMaps>), CompareError> {
        let (ia, a_display) = read_image(pa)?;
        let (ib, b_display) = read_image(pb)?;
        if a_display != b_display {
            let kind = |display: bool| if display { "display-encoded (8-bit)" } else { "linear (EXR)" };
            return Err(CompareError::MixedKinds {
                a: pa.to_path_buf(),
                b: pb.to_path_buf(),
                a_kind: kind(a_display),
                b_kind: kind(b_display),
            });
        }
        let whose = if encoding.is_some() { "A's" } else { "the default" };
        let encoding = encoding.unwrap_or(if a_display {
            Encoding::Display
        } else {
            Encoding::Linear(DisplayTransform::default())
        });
        let (m, flip) = compare_images(&ia, &ib, encoding, pa, pb)?;
        let diff =
            FileDiff { file: file.clone(), metrics: Some(m), missing_in: None, flip_on: describe(encoding, whose) };
        let file_maps = keep_maps.then(|| FileMaps { file, difference: abs_difference(&ia, &ib), flip });
        Ok((diff, file_maps))
    };
    if !a_dir {
        let name = a.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let (d, m) = one(name, a, b, None)?;
        return Ok((vec![d], m.into_iter().collect()));
    }
    let bundle_a = Bundle::open(a)?;
    let bundle_b = Bundle::open(b)?;
    let files_a = bundle_a.files();
    let files_b = bundle_b.files();
    // A's files in its order (final.png, final.exr, scene.exr, then buffers), then B's others.
    let mut all: Vec<String> = files_a.clone();
    all.extend(files_b.iter().filter(|f| !files_a.contains(f)).cloned());
    all.sort_by_key(|f| f.starts_with("buffers/"));
    for file in &all {
        let (in_a, in_b) = (files_a.contains(file), files_b.contains(file));
        if !(in_a && in_b) {
            diffs.push(FileDiff {
                file: file.clone(),
                metrics: None,
                missing_in: Some(if in_a { "B" } else { "A" }),
                flip_on: String::new(),
            });
            continue;
        }
        let (d, m) = one(file.clone(), &a.join(file), &b.join(file), Some(bundle_a.encoding_of(file)))?;
        diffs.push(d);
        maps.extend(m);
    }
    Ok((diffs, maps))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(w: u32, h: u32, f: impl Fn(u32, u32) -> [f32; 4]) -> ImageF32 {
        ImageF32 { width: w, height: h, texels: (0..w * h).map(|i| f(i % w, i / w)).collect() }
    }

    fn ramp() -> ImageF32 {
        image(32, 16, |x, y| [x as f32 / 31.0, y as f32 / 15.0, 0.25, 1.0])
    }

    #[test]
    fn an_image_against_itself_is_zero_everywhere() {
        let a = ramp();
        let m = metrics(&a, &a, Encoding::Display).unwrap();
        assert_eq!((m.rel_rmse, m.max_abs, m.mean_ratio, m.flip_mean), (0.0, 0.0, 1.0, 0.0));
        assert!(abs_difference(&a, &a).texels.iter().all(|t| t[..3] == [0.0; 3]));
        assert!(!changed_texels(&a, &a, 0.0).contains(&true));
    }

    #[test]
    fn black_against_black_is_zero_not_nan() {
        let a = image(8, 8, |_, _| [0.0, 0.0, 0.0, 1.0]);
        let m = metrics(&a, &a, Encoding::Display).unwrap();
        assert_eq!((m.rel_rmse, m.mean_ratio), (0.0, 1.0));
    }

    #[test]
    fn doubling_gives_mean_ratio_two_and_relative_difference_one() {
        let a = ramp();
        let b = image(32, 16, |x, y| a.get(x, y).map(|c| c * 2.0));
        let m = metrics(&a, &b, Encoding::Linear(DisplayTransform::default())).unwrap();
        assert!((m.mean_ratio - 2.0).abs() < 1e-12, "{}", m.mean_ratio);
        // rmse = rms(A), so the relative RMSE is rms(A) / mean(A), above 1 for a ramp.
        assert!(m.rel_rmse > 1.0);
        assert!(m.flip_mean > 0.01, "twice as bright must show in FLIP: {}", m.flip_mean);
        let rel = relative_difference(&a, &b);
        // Texels where A is at least ε: exactly 1.
        assert!((rel.get(31, 15)[0] - 1.0).abs() < 1e-6);
        // A black channel of A (x = 0): the difference is 0 there, not NaN.
        assert_eq!(rel.get(0, 0)[0], 0.0);
    }

    #[test]
    fn a_size_mismatch_is_an_error_naming_both_sizes() {
        let e = metrics(&ramp(), &image(8, 8, |_, _| [0.0; 4]), Encoding::Display).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("32x16") && text.contains("8x8"), "{text}");
    }

    #[test]
    fn non_finite_texels_are_counted_and_left_out_of_the_sums() {
        let a = ramp();
        let mut b = a.clone();
        b.texels[5] = [f32::NAN, 0.0, 0.0, 1.0];
        b.texels[6] = [f32::INFINITY, 0.0, 0.0, 1.0];
        let m = metrics(&a, &b, Encoding::Display).unwrap();
        assert_eq!((m.nonfinite_a, m.nonfinite_b), (0, 2));
        assert_eq!(m.max_abs, 0.0);
        assert!(m.rel_rmse.is_finite());
        let changed = changed_texels(&a, &b, 0.5);
        assert_eq!(changed.iter().filter(|c| **c).count(), 2);
        assert!(abs_difference(&a, &b).texels[5][0].is_nan());
    }

    #[test]
    fn changed_texels_are_those_over_the_threshold() {
        let a = ramp();
        let mut b = a.clone();
        b.texels[3][1] += 0.2;
        b.texels[4][2] += 0.05;
        let changed = changed_texels(&a, &b, 0.1);
        assert_eq!(changed.iter().enumerate().filter(|(_, c)| **c).map(|(i, _)| i).collect::<Vec<_>>(), vec![3]);
    }

    #[test]
    fn flip_sees_linear_images_through_the_display_transform() {
        // Differences far above 1 vanish under Reinhard at low exposure but not at high.
        let a = image(32, 16, |_, _| [100.0, 100.0, 100.0, 1.0]);
        let b = image(32, 16, |_, _| [120.0, 120.0, 120.0, 1.0]);
        let t = DisplayTransform { tonemapper: crate::settings::Tonemapper::Reinhard, ..Default::default() };
        let bright = metrics(&a, &b, Encoding::Linear(t)).unwrap().flip_mean;
        let dim = metrics(&a, &b, Encoding::Linear(DisplayTransform { exposure: 0.002, ..t })).unwrap().flip_mean;
        assert!(bright < dim, "at ×1 both saturate ({bright}); at ×0.002 they differ ({dim})");
    }
}
