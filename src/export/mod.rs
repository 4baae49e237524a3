//! Writing a frame to disk: the reference-render bundle of `kiln render`.
//!
//! `final.png` (8-bit sRGB, display-referred), `final.exr` (linear, after exposure, before tone
//! mapping), `scene.exr` (linear radiance in scene units, alpha = coverage), optionally every
//! target, the baked environment and the shadow maps as `buffers/<name>.exr`, plus `settings.toml` (the resolved scene, which renders the same
//! image again) and `report.json`. The workbench's export uses this same code.

pub mod model;

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::image_f32::ImageF32;
use crate::render::{Frame, FrameReport, RenderError, Renderer};
use crate::scene::Scene;

#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("{path}: {message}")]
    Write { path: PathBuf, message: String },
    #[error(transparent)]
    Render(#[from] RenderError),
}

fn write_err(path: &Path, e: impl std::fmt::Display) -> ExportError {
    ExportError::Write { path: path.to_path_buf(), message: e.to_string() }
}

/// Writes an f32 RGBA EXR (atomically, like every file Kiln writes).
pub fn write_exr(path: &Path, img: &ImageF32) -> Result<(), ExportError> {
    use exr::prelude::WritableImage;
    let w = img.width as usize;
    let channels = exr::prelude::SpecificChannels::rgba(|p: exr::math::Vec2<usize>| {
        let t = img.texels[p.y() * w + p.x()];
        (t[0], t[1], t[2], t[3])
    });
    let image = exr::prelude::Image::from_channels((w, img.height as usize), channels);
    crate::atomic_file::write_with(path, |out| image.write().to_buffered(out).map_err(std::io::Error::other))
        .map_err(|e| write_err(path, e.source))
}

/// Reads the first RGBA layer of an EXR as f32.
pub fn read_exr(path: &Path) -> Result<ImageF32, String> {
    let image = exr::prelude::read_first_rgba_layer_from_file(
        path,
        |res, _| ImageF32 {
            width: res.width() as u32,
            height: res.height() as u32,
            texels: vec![[0.0; 4]; res.width() * res.height()],
        },
        |img, pos, (r, g, b, a): (f32, f32, f32, f32)| {
            let w = img.width as usize;
            img.texels[pos.y() * w + pos.x()] = [r, g, b, a];
        },
    )
    .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(image.layer_data.channel_data.pixels)
}

/// Writes an image already holding display-encoded values in [0, 1] as 8-bit RGBA PNG.
pub fn write_png(path: &Path, img: &ImageF32) -> Result<(), ExportError> {
    write_png_rgba8(path, &img.to_rgba8())
}

/// Writes 8-bit RGBA as PNG (atomically).
pub fn write_png_rgba8(path: &Path, img: &image::RgbaImage) -> Result<(), ExportError> {
    let encode = |out: &mut std::io::BufWriter<std::fs::File>| {
        img.write_with_encoder(image::codecs::png::PngEncoder::new(out)).map_err(std::io::Error::other)
    };
    crate::atomic_file::write_with(path, encode).map_err(|e| write_err(path, e.source))
}

/// The `[provenance]` entries that say which shaders made a frame: `shader_fnv1a64` (every
/// shader of the library) and `user_shader_fnv1a64` (each user pass by name, each user
/// material as `material:<name>`). A sweep's resume compares them.
pub fn shader_provenance(renderer: &Renderer, scene: &Scene) -> toml::Table {
    let mut out = toml::Table::new();
    let mut hashes = toml::Table::new();
    for (name, h) in renderer.shaders().hashes() {
        hashes.insert(name, format!("{h:016x}").into());
    }
    out.insert("shader_fnv1a64".into(), hashes.into());
    // Each user pass's whole module (its file, imports and Kiln's prelude), by pass name, and
    // each user material's files, by `material:<name>`.
    let mut user = toml::Table::new();
    for p in &scene.user_passes {
        if let Some(s) = &p.shader {
            user.insert(p.name.clone(), format!("{:016x}", s.hash).into());
        }
    }
    for o in &scene.objects {
        if let Some(s) = &o.material.shader {
            user.insert(format!("material:{}", o.material.name), format!("{:016x}", s.hash).into());
        }
    }
    if !user.is_empty() {
        out.insert("user_shader_fnv1a64".into(), user.into());
    }
    out
}

/// What `kiln render` wrote, and the report it wrote.
#[derive(Debug, Clone, Serialize)]
pub struct ExportSummary {
    pub files: Vec<PathBuf>,
    pub report: FrameReport,
}

/// Renders nothing; writes the bundle for an already rendered `frame`.
pub fn export_frame(
    renderer: &Renderer,
    scene: &Scene,
    frame: &Frame,
    dir: &Path,
    all_buffers: bool,
) -> Result<ExportSummary, ExportError> {
    export_frame_with_progress(renderer, scene, frame, dir, all_buffers, &mut |_, _| {})
}

/// The files [`export_frame`] writes for `frame`: for a progress bar's total.
pub fn bundle_file_count(frame: &Frame, all_buffers: bool) -> usize {
    // final.png, final.exr, scene.exr, settings.toml, report.json.
    5 + if all_buffers { frame.targets.iter().filter(|t| t.readable).count() } else { 0 }
}

/// [`export_frame`], calling `progress(files written, files in all)` after each file.
pub fn export_frame_with_progress(
    renderer: &Renderer,
    scene: &Scene,
    frame: &Frame,
    dir: &Path,
    all_buffers: bool,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<ExportSummary, ExportError> {
    // Every readback fits the device's largest buffer, checked before a file is written.
    let limits = renderer.limits();
    // (Every readable target is read back: for its non-finite count, and with --buffers its EXR.)
    for t in frame.targets.iter().filter(|t| t.readable) {
        let (w, h) = ((t.texture.width() >> t.mip).max(1), (t.texture.height() >> t.mip).max(1));
        crate::render::plan::check_readback(&t.name, t.texture.format(), w, h, &limits).map_err(RenderError::from)?;
    }
    std::fs::create_dir_all(dir).map_err(|e| write_err(dir, e))?;
    // The environment's baked maps and the DFG table: long-lived, so no frame targets.
    // With them, the shadow maps' layers: linear depth in [0, 1] over each layer's range, in red.
    let mut baked = if all_buffers { renderer.read_environment().map_err(RenderError::from)? } else { Vec::new() };
    for t in frame.shadow_maps.iter().filter(|_| all_buffers) {
        baked.push((t.name.clone(), renderer.read_target(t).map_err(RenderError::from)?));
    }
    let total = bundle_file_count(frame, all_buffers) + baked.len();
    let mut files = Vec::new();
    let mut wrote = |files: &mut Vec<PathBuf>, path: PathBuf| {
        files.push(path);
        progress(files.len(), total);
    };
    let mut report = frame.report.clone();
    let hdr_target = frame.target("scene_hdr").expect("every frame has scene_hdr");
    let display_target = frame.target(&frame.display_hdr).expect("the tone mapper's input is a frame target");
    let final_target = frame.target("final").expect("every frame has final");
    let hdr = renderer.read_target(hdr_target).map_err(RenderError::from)?;
    let ldr = renderer.read_target(final_target).map_err(RenderError::from)?;

    let path = dir.join("final.png");
    write_png(&path, &ldr)?;
    wrote(&mut files, path);
    let path = dir.join("final.exr");
    let display = if frame.display_hdr == "scene_hdr" {
        hdr.clone()
    } else {
        renderer.read_target(display_target).map_err(RenderError::from)?
    };
    let mut exposed = display.clone();
    for t in &mut exposed.texels {
        t[3] = 1.0;
    }
    write_exr(&path, &exposed)?;
    wrote(&mut files, path);
    // scene_hdr is pre-exposed; dividing the exposure back out gives scene units. A debug
    // view's material data is stored unexposed, so it is written as it is.
    let radiance = scene.desc.render.debug_view.encoding() == crate::settings::DebugEncoding::Radiance;
    let inv = if radiance { 1.0 / frame.exposure } else { 1.0 };
    let scene_img = ImageF32 {
        width: hdr.width,
        height: hdr.height,
        texels: hdr.texels.iter().map(|t| [t[0] * inv, t[1] * inv, t[2] * inv, t[3]]).collect(),
    };
    let path = dir.join("scene.exr");
    write_exr(&path, &scene_img)?;
    wrote(&mut files, path);

    let buffers_dir = dir.join("buffers");
    if all_buffers {
        std::fs::create_dir_all(&buffers_dir).map_err(|e| write_err(&buffers_dir, e))?;
    }
    for (t, r) in frame.targets.iter().zip(report.targets.iter_mut()) {
        if !t.readable {
            continue;
        }
        let img = match t.name.as_str() {
            "scene_hdr" => hdr.clone(),
            "final" => ldr.clone(),
            n if n == frame.display_hdr => display.clone(),
            _ => renderer.read_target(t).map_err(RenderError::from)?,
        };
        r.nonfinite_texels = Some(img.nonfinite_texels());
        if all_buffers {
            let path = buffers_dir.join(format!("{}.exr", t.name));
            write_exr(&path, &img)?;
            wrote(&mut files, path);
        }
    }

    for (name, img) in baked {
        let path = buffers_dir.join(format!("{name}.exr"));
        write_exr(&path, &img)?;
        wrote(&mut files, path);
    }

    let path = dir.join("settings.toml");
    let mut desc = scene.resolved_desc(dir);
    desc.render.width = frame.report.width;
    desc.render.height = frame.report.height;
    let mut provenance = toml::Table::new();
    provenance.insert("kiln_version".into(), env!("CARGO_PKG_VERSION").into());
    provenance.insert("adapter".into(), renderer.context().adapter_description().into());
    provenance.insert("source".into(), scene.source.display_path().display().to_string().into());
    provenance.extend(shader_provenance(renderer, scene));
    desc.provenance = Some(provenance);
    let text = format!(
        "# Written by `kiln render`: the fully resolved scene and settings of this render.\n\
         # `kiln render settings.toml --out DIR` renders the same image again.\n{}",
        toml::to_string(&desc).map_err(|e| write_err(&path, e))?
    );
    crate::atomic_file::write(&path, text).map_err(|e| write_err(&path, e.source))?;
    wrote(&mut files, path);

    report.material_warnings = scene.material_warnings();
    let path = dir.join("report.json");
    crate::atomic_file::write(&path, serde_json::to_string_pretty(&report).expect("report serialises"))
        .map_err(|e| write_err(&path, e.source))?;
    wrote(&mut files, path);
    Ok(ExportSummary { files, report })
}
