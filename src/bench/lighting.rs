//! The lighting knobs of `kiln bench`: BRDF model, HDR target format, MSAA, sphere tessellation
//! and sphere shading (facets or the analytic sphere), each measured against the f64 reference
//! ray tracer (`crate::reference`).
//!
//! Every knob is varied alone from the scene's own settings (standard BRDF, Rgba16Float, no
//! MSAA, 128 segments, analytic spheres). Three errors are measured per setting:
//!
//! * **rel. RMSE (interior)**: linear HDR `scene_hdr` (divided by the exposure) against the
//!   reference sampled once at each pixel centre, where the rasteriser samples, over the pixels
//!   that no silhouette crosses (accuracy.md §7). It isolates the shading: BRDF, storage format
//!   and the facetted normals of a tessellated sphere.
//! * **rel. RMSE (all pixels)**: against the reference supersampled 4×4 and box-filtered, the
//!   pixel's true average, over the whole image. Edges alias without MSAA, and a tessellated
//!   silhouette sits inside the true one: this is where MSAA and tessellation show.
//! * **FLIP**: mean FLIP (Andersson et al. 2020) between the GPU's tone-mapped `final` and the
//!   supersampled reference tone-mapped by the same GPU pass (`Renderer::replace_lighting`), so
//!   the two differ by the lighting alone, as a viewer sees it.

use crate::bench::{BenchRow, Progress, stored_as_scene_hdr, time_interleaved};
use crate::image_f32::ImageF32;
use crate::reference::render as reference;
use crate::reference::render::flip_mean;
use crate::render::hdr_texture_format;
use crate::render::{Frame, Renderer};
use crate::scene::Scene;
use crate::settings::{BrdfModel, HdrFormat, RenderSettings};

/// The built-in analytic scenes the lighting knobs are measured on.
pub const SCENES: [(&str, &str); 2] =
    [("spheres", "assets/scenes/bench_spheres.toml"), ("grazing", "assets/scenes/bench_grazing.toml")];

/// The lighting knobs, in the order they are measured.
pub const KNOBS: [&str; 5] = ["brdf", "hdr_format", "msaa", "tessellation", "sphere_shading"];

/// One setting of one knob: its label and how it changes the scene's render settings.
pub struct Setting {
    pub knob: &'static str,
    pub label: String,
    pub apply: Box<dyn Fn(&mut RenderSettings)>,
}

/// Every lighting setting the bench measures.
pub fn settings(quick: bool) -> Vec<Setting> {
    let mut out = Vec::new();
    let name = |m: BrdfModel| format!("{m:?}").to_lowercase();
    for m in BrdfModel::ALL {
        out.push(Setting { knob: "brdf", label: name(m), apply: Box::new(move |r| r.brdf = m) });
    }
    for f in HdrFormat::ALL {
        out.push(Setting {
            knob: "hdr_format",
            label: format!("{f:?}").to_lowercase(),
            apply: Box::new(move |r| r.hdr_format = f),
        });
    }
    for msaa in [1, 4] {
        out.push(Setting { knob: "msaa", label: format!("{msaa}×"), apply: Box::new(move |r| r.msaa = msaa) });
    }
    let segments: &[u32] = if quick { &[16, 128] } else { &[16, 32, 64, 128, 256, 512] };
    for &s in segments {
        out.push(Setting {
            knob: "tessellation",
            label: format!("{s} segments"),
            apply: Box::new(move |r| r.sphere_segments = s),
        });
    }
    let segments: &[u32] = if quick { &[128] } else { &[16, 128, 512] };
    for &s in segments {
        for analytic in [false, true] {
            out.push(Setting {
                knob: "sphere_shading",
                label: format!("{}, {s} segments", if analytic { "analytic" } else { "facets" }),
                apply: Box::new(move |r| {
                    r.sphere_segments = s;
                    r.analytic_spheres = analytic;
                }),
            });
        }
    }
    out
}

/// The references of one scene at one size.
struct Reference {
    centre: ImageF32,
    supersampled: ImageF32,
    interior: Vec<bool>,
    final_image: image::RgbaImage,
}

/// The tone-mapped `final` target as 8-bit RGBA (as stored: sRGB-encoded).
pub fn final_rgba8(r: &Renderer, f: &Frame) -> anyhow::Result<image::RgbaImage> {
    let t = f.target("final").ok_or_else(|| anyhow::anyhow!("the frame has no final target"))?;
    Ok(r.read_target(t)?.to_rgba8())
}

fn reference_for(r: &mut Renderer, scene: &Scene, w: u32, h: u32) -> anyhow::Result<Reference> {
    let centre = reference::render(scene, w, h, 1)?;
    let supersampled = reference::render(scene, w, h, 4)?;
    let interior = reference::silhouette_mask(scene, w, h)?;
    // Tone-map the reference with the GPU's own pass: stored as the lighting pass stores its
    // output, then the frame runs on it.
    let mut exposed = stored_as_scene_hdr(&supersampled, scene);
    for t in &mut exposed.texels {
        t[3] = 1.0;
    }
    r.replace_lighting(exposed);
    let frame = r.render(scene, w, h)?;
    let final_image = final_rgba8(r, &frame)?;
    Ok(Reference { centre, supersampled, interior, final_image })
}

/// `scene_hdr` of a frame in scene units (the exposure divided out).
pub(crate) fn radiance(r: &Renderer, f: &Frame, scene: &Scene) -> anyhow::Result<ImageF32> {
    let t = f.target("scene_hdr").ok_or_else(|| anyhow::anyhow!("the frame has no scene_hdr"))?;
    let mut img = r.read_target(t)?;
    let inv = 1.0 / crate::settings::exposure_multiplier(scene.desc.post.exposure_ev);
    for t in &mut img.texels {
        for c in &mut t[..3] {
            *c *= inv;
        }
    }
    Ok(img)
}

/// Measures every lighting setting on every bench scene.
pub fn run(
    r: &mut Renderer,
    w: u32,
    h: u32,
    frames: u32,
    quick: bool,
    progress: &Progress,
) -> anyhow::Result<Vec<BenchRow>> {
    let mut rows = Vec::new();
    let scenes: &[(&str, &str)] = if quick { &SCENES[..1] } else { &SCENES };
    for &(scene_name, path) in scenes {
        let base = crate::bench::builtin_scene(path)?;
        progress.step(&format!("{scene_name}: f64 reference at {w}×{h} (1 and 16 samples per pixel)"));
        let refs = reference_for(r, &base, w, h)?;
        let all = vec![true; (w * h) as usize];
        let all_settings = settings(quick);
        for knob in KNOBS {
            let mut group: Vec<(&Setting, Scene)> = Vec::new();
            for setting in all_settings.iter().filter(|s| s.knob == knob) {
                let mut scene = base.clone();
                (setting.apply)(&mut scene.desc.render);
                let rd = &scene.desc.render;
                if rd.msaa > 1 && !r.context().can_multisample(hdr_texture_format(rd.hdr_format), rd.msaa) {
                    continue;
                }
                group.push((setting, scene));
            }
            progress.step(&format!("{scene_name}: timing {} {knob} settings, interleaved", group.len()));
            let scenes: Vec<&Scene> = group.iter().map(|(_, s)| s).collect();
            let times = time_interleaved(r, &scenes, w, h, frames, "pbr_forward")?;
            for ((setting, scene), (median, p90)) in group.into_iter().zip(times) {
                progress.step(&format!("{scene_name}: {} {}", setting.knob, setting.label));
                let frame = r.render(&scene, w, h)?;
                let hdr = radiance(r, &frame, &scene)?;
                let interior = reference::compare(&hdr, &refs.centre, &refs.interior);
                let whole = reference::compare(&hdr, &refs.supersampled, &all);
                let flip = flip_mean(&refs.final_image, &final_rgba8(r, &frame)?);
                rows.push(BenchRow {
                    knob: setting.knob.into(),
                    scene: scene_name.into(),
                    pass: "pbr_forward".into(),
                    setting: setting.label.clone(),
                    median_ms: median,
                    p90_ms: p90,
                    timing: frame.report.timing.clone(),
                    rel_rmse: interior.rel_rmse,
                    max_abs_error: interior.max_abs,
                    rel_rmse_all_pixels: Some(whole.rel_rmse),
                    flip_mean: Some(flip),
                    energy_ratio: Some(interior.energy_ratio),
                    reference: "f64 ray tracer: pixel centres (interior); 4×4 box (all pixels, FLIP)".into(),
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
        }
    }
    Ok(rows)
}
