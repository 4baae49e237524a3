//! The texture-filtering knob of `kiln bench`: mip filter and anisotropy on a tiled floor seen at
//! a low angle.
//!
//! Material maps are outside what the f64 ray tracer renders, so the reference is the GPU's own
//! frame at 4×4 the pixel count with the best filter (trilinear, 16× anisotropic where the
//! adapter has it), box-filtered down: each pixel becomes the average of 16 samples across its
//! footprint, shaded and then averaged, which is what the pixel should show. Texture filtering
//! averages the maps before shading instead, so even the best filter keeps an error there
//! (normal and roughness maps shade non-linearly); the differences between settings are what
//! the knob shows. The error is over every pixel of the frame.

use crate::bench::lighting::final_rgba8;
use crate::bench::{BenchRow, Progress, time_interleaved};
use crate::image_f32::ImageF32;
use crate::reference::render as reference;
use crate::reference::render::flip_mean;
use crate::render::Renderer;
use crate::scene::Scene;
use crate::settings::MipFilter;

pub const SCENE: &str = "assets/scenes/bench_textured.toml";
/// Samples per axis of the supersampled reference.
const SUPERSAMPLE: u32 = 4;

/// (label, mip filter, anisotropy).
pub fn settings() -> Vec<(&'static str, MipFilter, u16)> {
    vec![
        ("nearest mip, no anisotropy", MipFilter::Nearest, 1),
        ("trilinear, no anisotropy", MipFilter::Linear, 1),
        ("trilinear, 4× anisotropic", MipFilter::Linear, 4),
        ("trilinear, 16× anisotropic", MipFilter::Linear, 16),
    ]
}

/// `img` box-filtered by `n`×`n` texels.
fn box_down(img: &ImageF32, n: u32) -> ImageF32 {
    let (w, h) = (img.width / n, img.height / n);
    let mut texels = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let mut sum = [0.0f64; 4];
            for j in 0..n {
                for i in 0..n {
                    let t = img.get(x * n + i, y * n + j);
                    for c in 0..4 {
                        sum[c] += t[c] as f64;
                    }
                }
            }
            texels.push(sum.map(|v| (v / (n * n) as f64) as f32));
        }
    }
    ImageF32 { width: w, height: h, texels }
}

fn hdr(r: &Renderer, f: &crate::render::Frame) -> anyhow::Result<ImageF32> {
    let t = f.target("scene_hdr").ok_or_else(|| anyhow::anyhow!("the frame has no scene_hdr"))?;
    Ok(r.read_target(t)?)
}

pub fn run(r: &mut Renderer, w: u32, h: u32, frames: u32, progress: &Progress) -> anyhow::Result<Vec<BenchRow>> {
    let base: Scene = crate::bench::builtin_scene(SCENE)?;
    progress.step(&format!("textured: GPU reference at {}×{}, box-filtered", w * SUPERSAMPLE, h * SUPERSAMPLE));
    let mut best = base.clone();
    best.desc.render.mip_filter = MipFilter::Linear;
    best.desc.render.anisotropy = 16;
    let big = r.render(&best, w * SUPERSAMPLE, h * SUPERSAMPLE)?;
    let reference_hdr = box_down(&hdr(r, &big)?, SUPERSAMPLE);
    drop(big);
    r.replace_lighting(reference_hdr.clone());
    let f = r.render(&base, w, h)?;
    let reference_final = final_rgba8(r, &f)?;
    let all = vec![true; (w * h) as usize];
    let anisotropic = r.anisotropic_filtering();
    let mut rows = Vec::new();
    let scenes: Vec<Scene> = settings()
        .into_iter()
        .map(|(_, mip_filter, anisotropy)| {
            let mut scene = base.clone();
            scene.desc.render.mip_filter = mip_filter;
            scene.desc.render.anisotropy = anisotropy;
            scene
        })
        .collect();
    progress.step(&format!("textured: timing {} settings, interleaved", scenes.len()));
    let times = time_interleaved(r, &scenes.iter().collect::<Vec<_>>(), w, h, frames, "pbr_forward")?;
    for (((label, _, anisotropy), scene), (median, p90)) in settings().into_iter().zip(&scenes).zip(times) {
        progress.step(&format!("textured: {label}"));
        let frame = r.render(scene, w, h)?;
        let c = reference::compare(&hdr(r, &frame)?, &reference_hdr, &all);
        let flip = flip_mean(&reference_final, &final_rgba8(r, &frame)?);
        rows.push(BenchRow {
            knob: "texture_filter".into(),
            scene: "textured".into(),
            pass: "pbr_forward".into(),
            setting: if anisotropy > 1 && !anisotropic {
                format!("{label} (adapter has none: 1×)")
            } else {
                label.to_string()
            },
            median_ms: median,
            p90_ms: p90,
            timing: frame.report.timing.clone(),
            rel_rmse: c.rel_rmse,
            max_abs_error: c.max_abs,
            rel_rmse_all_pixels: Some(c.rel_rmse),
            flip_mean: Some(flip),
            energy_ratio: Some(c.energy_ratio),
            reference: format!(
                "the GPU at {SUPERSAMPLE}×{SUPERSAMPLE} the pixels, trilinear 16× anisotropic, box-filtered"
            ),
            target_bytes: frame.report.targets.iter().map(|t| t.bytes).sum(),
            prefilter_ms: None,
            rel_rmse_discretisation: None,
            shadow_acne: None,
            shadow_leaks: None,
            shadow_contact_gap_texels: None,
            shadow_penumbra_ratio: None,
            pareto: false,
        });
    }
    Ok(rows)
}
