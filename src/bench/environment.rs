//! The environment knobs of `kiln bench`: cube size, prefilter samples, irradiance method, DFG
//! table size and multiple-scattering compensation, each measured against the f64 integral of
//! the map (`crate::reference::environment`) on `assets/scenes/bench_environment.toml` (the
//! apartment map: an interior with no sun; a sun's few pixels would set every RMSE, so it is a
//! hard case instead).
//!
//! Each knob is varied alone from the scene's own settings (256-texel cube, 256 samples, SH,
//! a 64-texel table, compensation on). Per setting: the lighting pass's time, the bake's wall
//! time (once per map and setting), and the error of linear HDR `scene_hdr` against the
//! reference at the pixel centres over the pixels no silhouette crosses, with the energy ratio
//! and the FLIP of the tone-mapped frames. The reference traces at a quarter of the bench's
//! size per axis: the integral costs about 2000 BRDF evaluations a pixel.

use crate::bench::{BenchRow, Progress, stored_as_scene_hdr, time_interleaved};
use crate::reference::render as reference;
use crate::reference::render::flip_mean;
use crate::render::Renderer;
use crate::scene::Scene;
use crate::settings::{IrradianceMethod, RenderSettings};

pub const SCENE: &str = "assets/scenes/bench_environment.toml";

/// The environment knobs, in the order they are measured.
pub const KNOBS: [&str; 6] =
    ["environment_size", "environment_samples", "irradiance", "dfg_size", "multiscatter", "dominant_direction"];

/// Samples per technique of the reference integral.
pub fn reference_samples(quick: bool) -> u32 {
    if quick { 64 } else { 512 }
}

/// One setting of one knob.
pub struct Setting {
    pub knob: &'static str,
    pub label: String,
    pub apply: Box<dyn Fn(&mut RenderSettings)>,
}

pub fn settings(quick: bool) -> Vec<Setting> {
    let mut out = Vec::new();
    let sizes: &[u32] = if quick { &[32, 128] } else { &[32, 64, 128, 256, 512] };
    for &s in sizes {
        out.push(Setting {
            knob: "environment_size",
            label: format!("{s} texels"),
            apply: Box::new(move |r| r.environment_size = s),
        });
    }
    let samples: &[u32] = if quick { &[16, 64] } else { &[16, 64, 256, 1024] };
    for &n in samples {
        out.push(Setting {
            knob: "environment_samples",
            label: format!("{n} samples"),
            apply: Box::new(move |r| r.environment_samples = n),
        });
    }
    for m in IrradianceMethod::ALL {
        out.push(Setting { knob: "irradiance", label: m.name().into(), apply: Box::new(move |r| r.irradiance = m) });
    }
    let tables: &[u32] = if quick { &[16, 64] } else { &[16, 32, 64, 128] };
    for &n in tables {
        out.push(Setting { knob: "dfg_size", label: format!("{n}²"), apply: Box::new(move |r| r.dfg_size = n) });
    }
    for on in [false, true] {
        out.push(Setting {
            knob: "multiscatter",
            label: if on { "on" } else { "off" }.into(),
            apply: Box::new(move |r| r.multiscatter = on),
        });
    }
    for on in [false, true] {
        out.push(Setting {
            knob: "dominant_direction",
            label: if on { "dominant direction" } else { "mirror direction" }.into(),
            apply: Box::new(move |r| r.split_sum_dominant_direction = on),
        });
    }
    out
}

/// Measures every environment setting; `w`×`h` is the bench's size (the scene is traced and
/// rendered at a quarter of it per axis).
pub fn run(
    r: &mut Renderer,
    w: u32,
    h: u32,
    frames: u32,
    quick: bool,
    progress: &Progress,
) -> anyhow::Result<Vec<BenchRow>> {
    let (w, h) = ((w / 4).max(16), (h / 4).max(16));
    let base = crate::bench::builtin_scene(SCENE)?;
    let samples = reference_samples(quick);
    progress.step(&format!("environment: f64 integral at {w}×{h}, {samples} samples per technique"));
    // The reference is compensated: `multiscatter = false` is measured against what it loses.
    let mut compensated = base.clone();
    compensated.desc.render.multiscatter = true;
    let (centre, _) = reference::render_with_error(&compensated, w, h, 1, samples)?;
    progress.step("environment: the f64 split sum at the same pixels");
    let (split_sum, _) = reference::render_split_sum(&compensated, w, h, samples)?;
    let interior = reference::silhouette_mask(&compensated, w, h)?;
    // The approximation's own error, which no setting of the knobs removes.
    let approximation = reference::compare(&split_sum, &centre, &interior);
    let mut exposed = stored_as_scene_hdr(&centre, &compensated);
    for t in &mut exposed.texels {
        t[3] = 1.0;
    }
    r.replace_lighting(exposed);
    let frame = r.render(&compensated, w, h)?;
    let reference_final = crate::bench::lighting::final_rgba8(r, &frame)?;
    let mut rows = Vec::new();
    for setting in settings(quick) {
        progress.step(&format!("environment: {} {}", setting.knob, setting.label));
        let mut scene: Scene = base.clone();
        (setting.apply)(&mut scene.desc.render);
        // The first frame bakes (its time is the setting's prefilter cost); then the pass is
        // timed on the cached bake, so settings are not interleaved here.
        let first = r.render(&scene, w, h)?;
        let prefilter_ms = first.report.environment.as_ref().map(|e| e.bake_ms);
        let (median, p90) = time_interleaved(r, &[&scene], w, h, frames, "pbr_forward")?[0];
        let frame = r.render(&scene, w, h)?;
        let hdr = crate::bench::lighting::radiance(r, &frame, &scene)?;
        let c = reference::compare(&hdr, &centre, &interior);
        let split = reference::compare(&hdr, &split_sum, &interior);
        let flip = flip_mean(&reference_final, &crate::bench::lighting::final_rgba8(r, &frame)?);
        rows.push(BenchRow {
            knob: setting.knob.into(),
            scene: "environment".into(),
            pass: "pbr_forward".into(),
            setting: setting.label.clone(),
            median_ms: median,
            p90_ms: p90,
            timing: frame.report.timing.clone(),
            rel_rmse: c.rel_rmse,
            max_abs_error: c.max_abs,
            rel_rmse_all_pixels: None,
            flip_mean: Some(flip),
            energy_ratio: Some(c.energy_ratio),
            reference: format!(
                "f64 environment integral, {samples} samples per technique, pixel centres, {w}×{h}; \
                 the f64 split sum errs against it by {:.3e} (energy ratio {:.4})",
                approximation.rel_rmse, approximation.energy_ratio
            ),
            target_bytes: frame.report.targets.iter().map(|t| t.bytes).sum(),
            prefilter_ms,
            rel_rmse_discretisation: Some(split.rel_rmse),
            shadow_acne: None,
            shadow_leaks: None,
            shadow_contact_gap_texels: None,
            shadow_penumbra_ratio: None,
            pareto: false,
        });
    }
    Ok(rows)
}
