//! Shared test helpers: one GPU context per test binary, scene loading, golden images.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use kiln::image_f32::ImageF32;
use kiln::render::{GpuContext, Renderer};
use kiln::scene::Scene;
use kiln::shaders::ShaderLibrary;
use kiln::toml_doc::Override;

/// The test adapter. There is no skipping: without an adapter every GPU test fails, loudly.
pub fn gpu() -> GpuContext {
    static CTX: OnceLock<GpuContext> = OnceLock::new();
    CTX.get_or_init(|| match GpuContext::new_headless() {
        Ok(ctx) => ctx,
        Err(e) => panic!("GPU test cannot run: {e}"),
    })
    .clone()
}

pub fn shaders() -> ShaderLibrary {
    ShaderLibrary::with_root(repo().join("shaders"))
}

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A private, editable copy of the repository's `shaders/`.
pub fn shader_copy() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for entry in std::fs::read_dir(repo().join("shaders")).unwrap() {
        let p = entry.unwrap().path();
        if !p.is_file() {
            continue;
        }
        std::fs::copy(&p, dir.path().join(p.file_name().unwrap())).unwrap();
    }
    dir
}

pub fn renderer() -> Renderer {
    Renderer::new(gpu(), shaders()).expect("renderer")
}

/// Parses scene text as if it were a file in the repository root.
pub fn scene(text: &str) -> Scene {
    scene_with(text, &[])
}

/// [`scene`] with `render.multiscatter = false`: what the f64 point-light reference traces
/// (single scattering, the A1–A9 checks), so GPU and reference compare like for like.
pub fn single_scattering_scene(text: &str) -> Scene {
    scene_with(text, &["render.multiscatter=false"])
}

pub fn scene_with(text: &str, overrides: &[&str]) -> Scene {
    let ov: Vec<Override> = overrides.iter().map(|s| s.parse().expect("override")).collect();
    Scene::from_text(kiln::assets::AssetPath::File(repo().join("test_scene.toml")), text, &ov)
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Renders and reads back `scene_hdr` (pre-exposed linear) and `final` (sRGB-encoded).
pub fn render(
    renderer: &mut Renderer,
    scene: &Scene,
    w: u32,
    h: u32,
) -> (ImageF32, ImageF32, kiln::render::FrameReport) {
    let frame = renderer.render(scene, w, h).unwrap_or_else(|e| panic!("render failed: {e}"));
    let hdr = renderer.read_target(frame.target("scene_hdr").unwrap()).unwrap();
    let ldr = renderer.read_target(frame.target("final").unwrap()).unwrap();
    (hdr, ldr, frame.report)
}

pub fn to_rgba8(img: &ImageF32) -> image::RgbaImage {
    img.to_rgba8()
}

/// Mean FLIP error between two sRGB images (0 = identical, 1 = maximally different).
pub fn flip_mean(reference: &image::RgbaImage, test: &image::RgbaImage) -> f32 {
    assert_eq!(reference.dimensions(), test.dimensions(), "image sizes differ");
    kiln::reference::render::flip_mean(reference, test) as f32
}

/// Compares `actual` with `tests/golden/<name>.png` by mean FLIP. `UPDATE_GOLDEN=1` rewrites the
/// golden. On failure, writes `<name>.actual.png` and `<name>.diff.png` (FLIP error map) next to it.
pub fn check_golden(name: &str, actual: &image::RgbaImage, max_flip_mean: f32) {
    let dir = repo().join("tests/golden");
    let golden = dir.join(format!("{name}.png"));
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        actual.save(&golden).unwrap();
        eprintln!("updated {}", golden.display());
        return;
    }
    let reference = image::open(&golden)
        .unwrap_or_else(|e| panic!("{}: {e}; run with UPDATE_GOLDEN=1 to create it", golden.display()))
        .to_rgba8();
    let mean = flip_mean(&reference, actual);
    if mean > max_flip_mean {
        let actual_path = dir.join(format!("{name}.actual.png"));
        let diff_path = dir.join(format!("{name}.diff.png"));
        actual.save(&actual_path).unwrap();
        write_flip_diff(&reference, actual, &diff_path);
        panic!(
            "{name}: mean FLIP {mean:.5} exceeds {max_flip_mean}; wrote {} and {}",
            actual_path.display(),
            diff_path.display()
        );
    }
}

fn write_flip_diff(reference: &image::RgbaImage, test: &image::RgbaImage, path: &Path) {
    let (w, h) = reference.dimensions();
    let rgb = |img: &image::RgbaImage| img.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect::<Vec<u8>>();
    let err = nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(w, h, &rgb(reference)),
        nv_flip::FlipImageRgb8::with_data(w, h, &rgb(test)),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    let magma = err.apply_color_lut(&nv_flip::magma_lut());
    image::RgbImage::from_raw(w, h, magma.to_vec()).unwrap().save(path).unwrap();
}

/// Runs the `kiln` binary with `args` in `cwd`.
pub fn kiln(args: &[&str], cwd: &Path) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_kiln")).args(args).current_dir(cwd).output().expect("run kiln")
}

/// A command's stdout and stderr together, for messages and `contains` checks.
pub fn output_text(o: &std::process::Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// `assets/models/textured_cube.gltf` (written by examples/make_gltf.rs) copied into `dir`,
/// scaled to 1000 units across and moved 3 km from the origin.
pub fn kilometre_cube(dir: &Path) -> PathBuf {
    let models = repo().join("assets/models");
    for f in ["textured_cube.bin", "textured_cube_albedo.png", "textured_cube_normal.png", "textured_cube_orm.png"] {
        std::fs::copy(models.join(f), dir.join(f)).unwrap();
    }
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(models.join("textured_cube.gltf")).unwrap()).unwrap();
    doc["nodes"][0]["scale"] = serde_json::json!([500.0, 500.0, 500.0]);
    doc["nodes"][0]["translation"] = serde_json::json!([3000.0, -200.0, 100.0]);
    let path = dir.join("big_cube.gltf");
    kiln::atomic_file::write(&path, serde_json::to_string(&doc).unwrap()).unwrap();
    path
}

/// A file dropped on a window, as egui hands it over.
#[derive(Debug)]
pub struct Dropped(pub PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

/// The workbench on scene file `path`, in an egui_kittest harness of `size` points on a wgpu
/// device, drawn until its viewport has rendered.
pub fn workbench_on(path: PathBuf, size: egui::Vec2) -> egui_kittest::Harness<'static, kiln::app::Workbench> {
    let scene = Scene::load(Some(&path), &[]).unwrap_or_else(|e| panic!("{e}"));
    let mut h = egui_kittest::Harness::builder().wgpu().with_size(size).build_eframe(move |cc| {
        kiln::app::Workbench::from_creation_context(cc, scene, Some(path), shaders())
            .unwrap_or_else(|e| panic!("the workbench needs a wgpu adapter: {e}"))
    });
    h.run_steps(3);
    assert!(h.state().frames_rendered() > 0, "the viewport never rendered");
    h
}

/// Every `.rs` file under `src/`, sorted by path: (its path relative to `src/`, one component
/// each, and its text). What the dependency and function-length checks read.
pub fn rust_sources() -> Vec<(Vec<String>, String)> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    let src = repo().join("src");
    let mut paths = Vec::new();
    walk(&src, &mut paths);
    paths.sort();
    paths
        .into_iter()
        .map(|p| {
            let rel = p.strip_prefix(&src).unwrap();
            let components = rel.components().map(|c| c.as_os_str().to_string_lossy().into_owned()).collect();
            let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            (components, text)
        })
        .collect()
}
