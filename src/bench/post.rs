//! The post-effect knobs of `kiln bench` on the default scene: bloom (Gaussian, against the
//! exact f64 Gaussian of the σ it stands for; pyramid, against the full-resolution pyramid that
//! reaches the same coarsest level) and sun shafts (against 4096 samples), each setting timed
//! interleaved with the others of its knob.

use super::{BenchRow, Progress, bloom_result, post_bytes, read, time_interleaved};
use crate::reference::post::{bright_pass, gaussian_blur, upsample};
use crate::render::{Frame, Renderer};
use crate::scene::Scene;
use crate::settings::{BloomMethod, BloomSettings, Resolution};

/// The bloom resolutions measured.
pub(super) fn resolutions(quick: bool) -> &'static [Resolution] {
    if quick { &[Resolution::Half] } else { &[Resolution::Full, Resolution::Half, Resolution::Quarter] }
}

/// The Gaussian bloom's blur pass counts measured.
pub(super) fn pass_counts(quick: bool) -> &'static [u32] {
    if quick { &[5] } else { &[5, 10] }
}

/// (knob, samples, resolution, resolution of the 4096-sample reference): sample counts are
/// compared at their own resolution, resolutions against full resolution.
pub(super) type ShaftSetting = (&'static str, u32, Resolution, Resolution);

pub(super) fn shaft_settings(quick: bool) -> Vec<ShaftSetting> {
    let mut shaft_settings: Vec<ShaftSetting> = vec![
        ("shaft_samples", 16, Resolution::Half, Resolution::Half),
        ("shaft_samples", 64, Resolution::Half, Resolution::Half),
        ("shaft_samples", 128, Resolution::Half, Resolution::Half),
    ];
    if !quick {
        shaft_settings.extend([
            ("shaft_resolution", 64, Resolution::Full, Resolution::Full),
            ("shaft_resolution", 64, Resolution::Half, Resolution::Full),
            ("shaft_resolution", 64, Resolution::Quarter, Resolution::Full),
        ]);
    }
    shaft_settings
}

/// How many 4096-sample references the shaft settings need (one per reference resolution).
pub(super) fn shaft_references(quick: bool) -> usize {
    let mut resolutions: Vec<Resolution> = Vec::new();
    for (_, _, _, reference) in shaft_settings(quick) {
        if !resolutions.contains(&reference) {
            resolutions.push(reference);
        }
    }
    resolutions.len()
}

/// `base` with only bloom on, at the given method, resolution, blur passes and pyramid levels.
fn bloom_scene(base: &Scene, method: BloomMethod, resolution: Resolution, passes: u32, levels: u32) -> Scene {
    let mut scene = base.clone();
    scene.desc.post.shafts.enabled = false;
    let b = &mut scene.desc.post.bloom;
    b.enabled = true;
    b.method = method;
    b.resolution = resolution;
    b.blur_passes = passes;
    b.levels = levels;
    scene
}

/// Every bloom setting, timed interleaved, each against its reference.
pub(super) fn bloom_rows(
    r: &mut Renderer,
    base: &Scene,
    w: u32,
    h: u32,
    frames: u32,
    quick: bool,
    progress: &Progress,
) -> anyhow::Result<Vec<BenchRow>> {
    let levels = base.desc.post.bloom.levels;
    let mut bloom_settings = Vec::new();
    for method in [BloomMethod::Gaussian, BloomMethod::Pyramid] {
        for &resolution in resolutions(quick) {
            for &passes in if method == BloomMethod::Gaussian { pass_counts(quick) } else { &[0u32][..] } {
                bloom_settings.push((
                    method,
                    resolution,
                    passes,
                    bloom_scene(base, method, resolution, passes, levels),
                ));
            }
        }
    }
    progress.step(&format!("bloom: timing {} settings, interleaved", bloom_settings.len()));
    let scenes: Vec<&Scene> = bloom_settings.iter().map(|s| &s.3).collect();
    let times = time_interleaved(r, &scenes, w, h, frames, "bloom")?;
    let mut rows = Vec::new();
    for ((method, resolution, passes, scene), (median, p90)) in bloom_settings.into_iter().zip(times) {
        let b = scene.desc.post.bloom.clone();
        let setting = match method {
            BloomMethod::Gaussian => format!("gaussian, {resolution:?}, {passes} passes").to_lowercase(),
            BloomMethod::Pyramid => format!("pyramid, {resolution:?}, {levels} levels").to_lowercase(),
        };
        progress.step(&format!("bloom {setting}"));
        let frame = r.render(&scene, w, h)?;
        let gpu = bloom_result(r, &frame, &b, w, h)?;
        let (reference, name) = match method {
            BloomMethod::Gaussian => gaussian_reference(r, &frame, &b, resolution, passes, w, h)?,
            BloomMethod::Pyramid => pyramid_reference(r, base, resolution, levels, w, h)?,
        };
        let c = crate::reference::render::compare_rgb(&gpu, &reference);
        let (rel_rmse, max_abs_error) = (c.rel_rmse, c.max_abs);
        rows.push(BenchRow {
            // The two methods are measured against different references, so each is a knob.
            knob: if method == BloomMethod::Gaussian { "bloom_gaussian" } else { "bloom_pyramid" }.into(),
            scene: "default".into(),
            pass: "bloom".into(),
            setting,
            median_ms: median,
            p90_ms: p90,
            timing: frame.report.timing.clone(),
            rel_rmse,
            max_abs_error,
            rel_rmse_all_pixels: None,
            flip_mean: None,
            energy_ratio: None,
            reference: name,
            target_bytes: post_bytes(&frame, "bloom_"),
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

/// The f64 bright pass of `frame`'s own `scene_hdr`, blurred with the exact Gaussian of the σ
/// the setting stands for; and the reference's name.
fn gaussian_reference(
    r: &Renderer,
    frame: &Frame,
    b: &BloomSettings,
    resolution: Resolution,
    passes: u32,
    w: u32,
    h: u32,
) -> anyhow::Result<(Vec<[f64; 3]>, String)> {
    let hdr = read(r, frame, "scene_hdr")?;
    let bright = bright_pass(&hdr, b.threshold as f64, b.knee as f64);
    let sigma = crate::settings::bloom::gaussian_sigma_texels(passes) * resolution.divisor() as f64;
    Ok((gaussian_blur(&bright, w, h, sigma), format!("f64 Gaussian, σ = {sigma:.2} px")))
}

/// The full-resolution pyramid that reaches the coarsest level a pyramid of `levels` at
/// `resolution` reaches; and the reference's name.
fn pyramid_reference(
    r: &mut Renderer,
    base: &Scene,
    resolution: Resolution,
    levels: u32,
    w: u32,
    h: u32,
) -> anyhow::Result<(Vec<[f64; 3]>, String)> {
    let extra = resolution.divisor().trailing_zeros();
    let full = bloom_scene(base, BloomMethod::Pyramid, Resolution::Full, 0, levels + extra);
    let f = r.render(&full, w, h)?;
    let reference = bloom_result(r, &f, &full.desc.post.bloom, w, h)?;
    let name = format!("full-resolution pyramid, {} levels", levels + extra);
    Ok((reference, if extra == 0 { format!("{name} (this setting itself)") } else { name }))
}

/// `base` with only sun shafts on, at `samples` and `resolution`. The listing's weight and
/// decay act per sample, so they are scaled from the scene's 64-sample values: every sample
/// count then integrates the same ray and only the sampling differs.
fn shaft_scene(base: &Scene, samples: u32, resolution: Resolution) -> Scene {
    let mut scene = base.clone();
    scene.desc.post.bloom.enabled = false;
    let s = &mut scene.desc.post.shafts;
    let per_64 = 64.0 / samples as f32;
    s.enabled = true;
    s.weight *= per_64;
    s.decay = s.decay.powf(per_64);
    s.samples = samples;
    s.resolution = resolution;
    scene
}

/// Every sun-shaft setting, timed interleaved, each against 4096 samples at its reference
/// resolution (computed once per resolution).
pub(super) fn shaft_rows(
    r: &mut Renderer,
    base: &Scene,
    w: u32,
    h: u32,
    frames: u32,
    quick: bool,
    progress: &Progress,
) -> anyhow::Result<Vec<BenchRow>> {
    let shaft_settings = shaft_settings(quick);
    progress.step(&format!("shafts: timing {} settings, interleaved", shaft_settings.len()));
    let scenes: Vec<Scene> = shaft_settings.iter().map(|s| shaft_scene(base, s.1, s.2)).collect();
    let times = time_interleaved(r, &scenes.iter().collect::<Vec<_>>(), w, h, frames, "shafts")?;
    let mut references: Vec<(Resolution, Vec<[f64; 3]>)> = Vec::new();
    let mut rows = Vec::new();
    for (((knob, samples, resolution, against), scene), (median, p90)) in
        shaft_settings.into_iter().zip(&scenes).zip(times)
    {
        if !references.iter().any(|(r, _)| *r == against) {
            progress.step(&format!("shafts reference: 4096 samples, {against:?}").to_lowercase());
            let frame = r.render(&shaft_scene(base, 4096, against), w, h)?;
            references.push((against, upsample(&read(r, &frame, "shafts")?, w, h)));
        }
        let reference = &references.iter().find(|(r, _)| *r == against).expect("computed above").1;
        let setting = format!("{samples} samples, {resolution:?}").to_lowercase();
        progress.step(&format!("shafts {setting}"));
        let frame = r.render(scene, w, h)?;
        let gpu = upsample(&read(r, &frame, "shafts")?, w, h);
        let c = crate::reference::render::compare_rgb(&gpu, reference);
        let (rel_rmse, max_abs_error) = (c.rel_rmse, c.max_abs);
        rows.push(BenchRow {
            knob: knob.into(),
            scene: "default".into(),
            pass: "shafts".into(),
            setting,
            median_ms: median,
            p90_ms: p90,
            timing: frame.report.timing.clone(),
            rel_rmse,
            max_abs_error,
            rel_rmse_all_pixels: None,
            flip_mean: None,
            energy_ratio: None,
            reference: format!("4096 samples, {against:?} resolution").to_lowercase(),
            target_bytes: post_bytes(&frame, "shafts"),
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
