//! The shadow knobs of `kiln bench`: map size, filter, PCF taps and both biases, each measured
//! against the f64 ray tracer's soft shadows (`crate::reference::render`: Monte Carlo over the
//! emitter sphere or the sun's disc) on two scenes: a sphere floating over a floor under a point
//! light of radius 0.1 m, and a sphere on a floor under a sun 5° above the horizon, where acne
//! starts.
//!
//! Every knob is varied alone from the defaults (pcss, 2048², 16 taps, a depth bias of 2 texels and
//! no normal bias). Per
//! setting: the lighting pass's time (the maps are reused after the first frame, whose map time is
//! reported beside it), the relative RMSE of linear HDR `scene_hdr` against the reference over the
//! pixels no silhouette crosses, and the error in parts: acne, the fraction of the pixels the
//! reference lights (visibility over ½) that the map shadows, and leaks, the fraction it shadows
//! that the map lights. Visibility is each image over the unshadowed reference. The reference
//! traces at a quarter of the bench's size per axis, 256 shadow rays a pixel.

use crate::bench::{BenchRow, Progress, time_interleaved};
use crate::image_f32::ImageF32;
use crate::reference::render as reference;
use crate::render::Renderer;
use crate::scene::Scene;
use crate::settings::{ShadowFilter, ShadowSettings};

/// The scenes, as text: (name, scene).
pub const SCENES: [(&str, &str); 2] = [
    (
        "shadow_sphere",
        "[camera]\nposition = [0.0, 3.2, 4.0]\ntarget = [0.0, 0.3, 0.0]\nfov_y_deg = 40.0\n\
         [environment]\nambient = [0.02, 0.02, 0.02]\n\
         [[lights]]\nposition = [1.0, 3.0, 0.8]\nintensity = 20.0\nemitter_radius = 0.1\nshadows = true\n\
         [[objects]]\nmesh = \"sphere\"\ntranslation = [0.0, 0.8, 0.0]\nscale = 0.5\n\
         material = { albedo = [0.8, 0.8, 0.8], roughness = 0.6 }\n\
         [[objects]]\nmesh = \"plane\"\nscale = 3.0\nmaterial = { albedo = [0.7, 0.7, 0.7], roughness = 0.8 }\n",
    ),
    (
        "grazing_sun",
        "[camera]\nposition = [0.0, 2.5, 4.5]\ntarget = [0.0, 0.2, 0.0]\nfov_y_deg = 40.0\n\
         [environment]\nambient = [0.02, 0.02, 0.02]\n\
         [[lights]]\nkind = \"directional\"\ndirection = [0.9962, -0.0872, 0.0]\nintensity = 3.0\nshadows = true\n\
         [[objects]]\nmesh = \"sphere\"\ntranslation = [0.0, 0.5, 0.0]\nscale = 0.5\n\
         material = { albedo = [0.8, 0.8, 0.8], roughness = 0.6 }\n\
         [[objects]]\nmesh = \"plane\"\nscale = 3.0\nmaterial = { albedo = [0.7, 0.7, 0.7], roughness = 0.8 }\n",
    ),
];

/// Shadow rays per pixel of the reference.
pub const REFERENCE_SHADOW_SAMPLES: u32 = 256;

/// Two probes measure the parts a whole image hides, each along one line of floor points seen
/// from straight above, with the `shadow_visibility` debug view against the f64 tracer's
/// visibility at the same points:
///
/// * `contact_probe`: a 0.5 m cube resting on the floor under a sun 45° up. Its shadow starts at
///   the cube's face; the contact gap is how far past the face the map's shadow starts
///   (peter-panning), in texels of the sun's map, less the tracer's own start.
/// * `penumbra_probe`: a 0.6 m square sheet 1 m over the floor beside a point light of radius
///   0.15 m (the PCSS test's scene): the 10–90% width of the penumbra across the sheet's edge,
///   over the tracer's.
pub struct Probe {
    pub name: &'static str,
    pub scene: &'static str,
    pub width: u32,
    pub height: u32,
    /// Where the shadow's edge is measured: from the cube's face outward (contact), or the rise
    /// out of the umbra (penumbra).
    pub measure: ProbeMeasure,
}

#[derive(Clone, Copy, PartialEq)]
pub enum ProbeMeasure {
    /// The first shadowed floor point from `face_x` on.
    ContactGap { face_x: f64 },
    /// The 10–90% width of the rise out of the umbra.
    PenumbraWidth,
}

pub const PROBES: [Probe; 2] = [
    Probe {
        name: "contact_probe",
        scene: "[camera]\nposition = [0.5, 1.5, 0.0]\ntarget = [0.5, 0.0, 0.0]\nup = [0.0, 0.0, -1.0]\n\
                fov_y_deg = 3.06\n\
                [[lights]]\nkind = \"directional\"\ndirection = [0.7071, -0.7071, 0.0]\nintensity = 3.0\nshadows = true\n\
                [[objects]]\nmesh = \"cube\"\ntranslation = [0.0, 0.25, 0.0]\nscale = 0.25\n\
                [[objects]]\nmesh = \"plane\"\nscale = 3.0\n",
        width: 640,
        height: 80,
        measure: ProbeMeasure::ContactGap { face_x: 0.25 },
    },
    Probe {
        name: "penumbra_probe",
        scene: "[camera]\nposition = [0.0, 4.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\nup = [0.0, 0.0, -1.0]\n\
                fov_y_deg = 50.0\nfar = 20.0\n\
                [[lights]]\nposition = [-0.8, 3.0, 0.0]\nintensity = 20.0\nemitter_radius = 0.15\nshadows = true\n\
                [[objects]]\nmesh = \"cube\"\ntranslation = [0.0, 1.0, 0.0]\nscale = [0.3, 0.002, 0.3]\n\
                [[objects]]\nmesh = \"plane\"\nscale = 3.0\n",
        width: 480,
        height: 240,
        measure: ProbeMeasure::PenumbraWidth,
    },
];

/// Shadow rays per floor point of a probe's reference (a line of points, not an image).
pub const PROBE_SHADOW_SAMPLES: u32 = 1024;
/// Rows either side of the middle one that a probe's GPU profile averages (the filters rotate
/// their discs per pixel: one row alone is noise).
const PROBE_HALF_ROWS: u32 = 4;

/// The 10–90% width, in samples, of the rising edge of `profile` (visibility from 0 up to 1,
/// left to right), by linear interpolation between samples; `None` when it never rises through
/// both levels.
pub fn rise_width(profile: &[f64]) -> Option<f64> {
    let crossing = |level: f64| {
        let i = profile.iter().position(|&v| v >= level)?;
        (i > 0).then(|| {
            let (a, b) = (profile[i - 1], profile[i]);
            (i - 1) as f64 + (level - a) / (b - a)
        })
    };
    Some(crossing(0.9)? - crossing(0.1)?)
}

pub struct Setting {
    pub knob: &'static str,
    pub label: String,
    pub apply: Box<dyn Fn(&mut ShadowSettings)>,
}

pub fn settings(quick: bool) -> Vec<Setting> {
    let mut out = Vec::new();
    let sizes: &[u32] = if quick { &[256, 2048] } else { &[256, 512, 1024, 2048, 4096] };
    for &s in sizes {
        out.push(Setting {
            knob: "shadow_map_size", label: format!("{s}²"), apply: Box::new(move |x| x.map_size = s)
        });
    }
    for f in ShadowFilter::ALL {
        out.push(Setting { knob: "shadow_filter", label: f.name().into(), apply: Box::new(move |x| x.filter = f) });
    }
    let taps: &[u32] = if quick { &[16] } else { &[4, 8, 16, 32, 64] };
    for &n in taps {
        out.push(Setting {
            knob: "shadow_pcf_taps",
            label: format!("{n} taps"),
            apply: Box::new(move |x| x.pcf_taps = n),
        });
    }
    let biases: &[f32] = if quick { &[0.0, 1.0] } else { &[0.0, 0.25, 0.5, 1.0, 2.0, 4.0] };
    for &b in biases {
        out.push(Setting {
            knob: "shadow_depth_bias",
            label: format!("{b} texels"),
            apply: Box::new(move |x| x.depth_bias = b),
        });
        out.push(Setting {
            knob: "shadow_normal_bias",
            label: format!("{b} texels"),
            apply: Box::new(move |x| x.normal_bias = b),
        });
    }
    out
}

/// Steps of a run: per scene, its references, then every setting.
pub fn steps(quick: bool) -> usize {
    let scenes = if quick { 1 } else { SCENES.len() };
    (scenes + PROBES.len()) * (1 + settings(quick).len())
}

/// Each pixel's visibility: `img` over the unshadowed image, 1 where that is black.
fn visibility(img: &ImageF32, unshadowed: &ImageF32) -> Vec<f64> {
    img.texels
        .iter()
        .zip(&unshadowed.texels)
        .map(|(a, b)| {
            let (a, b) = (a[0] + a[1] + a[2], b[0] + b[1] + b[2]);
            if b > 0.0 { (a / b) as f64 } else { 1.0 }
        })
        .collect()
}

/// (acne, leaks): the fractions of the reference's lit pixels the map shadows and of its
/// shadowed pixels the map lights, over `mask`.
fn parts(ours: &[f64], reference: &[f64], mask: &[bool]) -> (f64, f64) {
    let (mut lit, mut shadowed, mut acne, mut leaks) = (0usize, 0usize, 0usize, 0usize);
    for ((o, r), m) in ours.iter().zip(reference).zip(mask) {
        if !m {
            continue;
        }
        if *r > 0.5 {
            lit += 1;
            acne += usize::from(*o <= 0.5);
        } else {
            shadowed += 1;
            leaks += usize::from(*o > 0.5);
        }
    }
    (acne as f64 / lit.max(1) as f64, leaks as f64 / shadowed.max(1) as f64)
}

/// Measures every shadow setting on each scene; `w`×`h` is the bench's size (the scenes are
/// traced and rendered at a quarter of it per axis).
pub fn run(
    r: &mut Renderer,
    w: u32,
    h: u32,
    frames: u32,
    quick: bool,
    progress: &Progress,
) -> anyhow::Result<Vec<BenchRow>> {
    let (w, h) = ((w / 4).max(16), (h / 4).max(16));
    let mut rows = Vec::new();
    let scenes = if quick { &SCENES[..1] } else { &SCENES[..] };
    for (name, text) in scenes {
        progress.step(&format!("shadows: {name}: the f64 soft shadows at {w}×{h}"));
        let source = crate::assets::AssetPath::Builtin(format!("bench/{name}.toml").into());
        let base = Scene::from_text(source.clone(), text, &[])?;
        let unlit = Scene::from_text(source, &text.replace("shadows = true", "shadows = false"), &[])?;
        let rs = reference::ReferenceScene::new(&base, w, h)?.with_shadow_samples(REFERENCE_SHADOW_SAMPLES);
        let traced = reference::render_scene(&rs, w, h);
        let unshadowed = reference::render(&unlit, w, h, 1)?;
        let interior = reference::silhouette_mask(&base, w, h)?;
        let traced_visibility = visibility(&traced, &unshadowed);
        for setting in settings(quick) {
            progress.step(&format!("shadows: {name}: {} {}", setting.knob, setting.label));
            let mut scene = base.clone();
            (setting.apply)(&mut scene.desc.render.shadows);
            // The first frame renders the maps; then the lighting pass is timed on them.
            let first = r.render(&scene, w, h)?;
            let map_ms = first.report.shadows.as_ref().map(|s| s.render_ms);
            let (median, p90) = time_interleaved(r, &[&scene], w, h, frames, "pbr_forward")?[0];
            let frame = r.render(&scene, w, h)?;
            let hdr = crate::bench::lighting::radiance(r, &frame, &scene)?;
            let c = reference::compare(&hdr, &traced, &interior);
            let (acne, leaks) = parts(&visibility(&hdr, &unshadowed), &traced_visibility, &interior);
            rows.push(BenchRow {
                knob: setting.knob.into(),
                scene: name.to_string(),
                pass: "pbr_forward".into(),
                setting: setting.label.clone(),
                median_ms: median,
                p90_ms: p90,
                timing: frame.report.timing.clone(),
                rel_rmse: c.rel_rmse,
                max_abs_error: c.max_abs,
                rel_rmse_all_pixels: None,
                flip_mean: None,
                energy_ratio: Some(c.energy_ratio),
                reference: format!("f64 soft shadows, {REFERENCE_SHADOW_SAMPLES} rays a pixel, pixel centres, {w}×{h}"),
                target_bytes: frame.report.targets.iter().map(|t| t.bytes).sum::<u64>() + frame.report.shadow_map_bytes,
                prefilter_ms: map_ms,
                rel_rmse_discretisation: None,
                shadow_acne: Some(acne),
                shadow_leaks: Some(leaks),
                shadow_contact_gap_texels: None,
                shadow_penumbra_ratio: None,
                pareto: false,
            });
        }
    }
    for probe in &PROBES {
        rows.extend(probe_rows(r, probe, frames, quick, progress)?);
    }
    Ok(rows)
}

/// One floor point per column of a probe's middle row: (column, world point), those that see
/// the floor.
fn probe_line(
    rs: &reference::ReferenceScene,
    cov: &[reference::PixelCoverage],
    probe: &Probe,
) -> Vec<(u32, glam::DVec3)> {
    let y = probe.height / 2;
    (0..probe.width)
        .filter(|&x| {
            (y - PROBE_HALF_ROWS..=y + PROBE_HALF_ROWS).all(|row| {
                matches!(cov[(row * probe.width + x) as usize], reference::PixelCoverage::Interior(id) if id.primitive == 1)
            })
        })
        .filter_map(|x| {
            let (o, d) = rs.ray(x as f64 + 0.5, y as f64 + 0.5);
            // The floor is the plane y = 0.
            (d.y < 0.0).then(|| (x, o + d * (-o.y / d.y)))
        })
        .collect()
}

/// A probe's rows: per setting, the lit probe's lighting time, and its visibility profile against
/// the tracer's: RMSE of visibility, acne and leaks along the line, and the contact gap or the
/// penumbra's width.
fn probe_rows(
    r: &mut Renderer,
    probe: &Probe,
    frames: u32,
    quick: bool,
    progress: &Progress,
) -> anyhow::Result<Vec<BenchRow>> {
    let (w, h) = (probe.width, probe.height);
    progress.step(&format!("shadows: {}: the f64 visibility along its line", probe.name));
    let source = crate::assets::AssetPath::Builtin(format!("bench/{}.toml", probe.name).into());
    let base = Scene::from_text(source, probe.scene, &[])?;
    let rs = reference::ReferenceScene::new(&base, w, h)?.with_shadow_samples(PROBE_SHADOW_SAMPLES);
    let cov = reference::coverage(&base, w, h)?;
    let line = probe_line(&rs, &cov, probe);
    anyhow::ensure!(line.len() > 16, "{}: the probe's line misses the floor", probe.name);
    let traced: Vec<f64> = line.iter().map(|(x, p)| rs.light_visibility(0, *p, glam::DVec3::Y, *x).0).collect();
    let mut rows = Vec::new();
    for setting in settings(quick) {
        progress.step(&format!("shadows: {}: {} {}", probe.name, setting.knob, setting.label));
        let mut scene = base.clone();
        (setting.apply)(&mut scene.desc.render.shadows);
        let first = r.render(&scene, w, h)?;
        let map_ms = first.report.shadows.as_ref().map(|s| s.render_ms);
        let (median, p90) = time_interleaved(r, &[&scene], w, h, frames, "pbr_forward")?[0];
        let lit = r.render(&scene, w, h)?;
        let texel_m = lit.report.shadows.as_ref().and_then(|s| s.maps.first()).map_or(f64::NAN, |m| m.texel_m as f64);
        let mut view = scene.clone();
        view.desc.render.debug_view = crate::settings::DebugView::ShadowVisibility;
        let frame = r.render(&view, w, h)?;
        let shown = r.read_target(frame.target("scene_hdr").ok_or_else(|| anyhow::anyhow!("no scene_hdr"))?)?;
        let ours: Vec<f64> = line
            .iter()
            .map(|(x, _)| {
                let rows = h / 2 - PROBE_HALF_ROWS..=h / 2 + PROBE_HALF_ROWS;
                let n = rows.clone().count() as f64;
                rows.map(|y| shown.get(*x, y)[0] as f64).sum::<f64>() / n
            })
            .collect();
        let n = ours.len() as f64;
        let rmse = (ours.iter().zip(&traced).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / n).sqrt();
        let max_abs = ours.iter().zip(&traced).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let everywhere = vec![true; ours.len()];
        let (acne, leaks) = parts(&ours, &traced, &everywhere);
        let (mut gap, mut ratio) = (None, None);
        match probe.measure {
            ProbeMeasure::ContactGap { face_x } => {
                // The first shadowed point past the face, on the GPU and in the tracer.
                let start = |v: &[f64]| line.iter().zip(v).find(|(_, v)| **v < 0.5).map(|((_, p), _)| p.x - face_x);
                let (ours_start, traced_start) = (start(&ours), start(&traced));
                // A map that shadows nothing in view is beyond the view: its gap at least the view.
                let past_view = line.last().map_or(0.0, |(_, p)| p.x - face_x);
                gap = traced_start.map(|t| (ours_start.unwrap_or(past_view) - t) / texel_m);
            }
            ProbeMeasure::PenumbraWidth => {
                // From the darkest traced point (the umbra) on.
                let darkest = (0..traced.len()).min_by(|&a, &b| traced[a].total_cmp(&traced[b])).unwrap_or(0);
                ratio = match (rise_width(&ours[darkest..]), rise_width(&traced[darkest..])) {
                    (Some(a), Some(b)) if b > 0.0 => Some(a / b),
                    _ => None,
                };
            }
        }
        let energy = ours.iter().sum::<f64>() / traced.iter().sum::<f64>().max(1e-12);
        rows.push(BenchRow {
            knob: setting.knob.into(),
            scene: probe.name.to_string(),
            pass: "pbr_forward".into(),
            setting: setting.label.clone(),
            median_ms: median,
            p90_ms: p90,
            timing: lit.report.timing.clone(),
            rel_rmse: rmse,
            max_abs_error: max_abs,
            rel_rmse_all_pixels: None,
            flip_mean: None,
            energy_ratio: Some(energy),
            reference: format!(
                "f64 visibility along the middle row's {} floor points, {PROBE_SHADOW_SAMPLES} rays each",
                line.len()
            ),
            target_bytes: lit.report.targets.iter().map(|t| t.bytes).sum::<u64>() + lit.report.shadow_map_bytes,
            prefilter_ms: map_ms,
            rel_rmse_discretisation: None,
            shadow_acne: Some(acne),
            shadow_leaks: Some(leaks),
            shadow_contact_gap_texels: gap,
            shadow_penumbra_ratio: ratio,
            pareto: false,
        });
    }
    Ok(rows)
}

/// The report's table of the shadow rows (empty without them).
pub fn table(rows: &[BenchRow]) -> String {
    let is_shadow = |row: &BenchRow| row.shadow_acne.is_some();
    let mut s = String::new();
    if let Some(first) = rows.iter().find(|row| is_shadow(row)) {
        s.push_str(&format!(
            "\n### Shadow knobs against the f64 ray tracer's shadows\n\n\
             A sphere over a floor under a point light of radius 0.1 m (`shadow_sphere`), and a sphere \
             on a floor under a sun 5° above the horizon (`grazing_sun`), at a quarter of the size per \
             axis. Reference: {}. Each knob is varied alone from the defaults (pcss, 2048², 16 taps, \
             a depth bias of 2 texels and no normal bias). Time is the lighting pass with the maps reused; map ms is the \
             rendering of the maps, once per setting. Acne: the fraction of the pixels the reference \
             lights that the map shadows; leaks: of those it shadows, the fraction the map lights.\n\n\
             Two probes look straight down at one line of floor points, with the `shadow_visibility` \
             view against the tracer's visibility there ({PROBE_SHADOW_SAMPLES} rays a point); their \
             rel. RMSE is the RMSE of visibility (0 to 1) along the line. `contact_probe`: a 0.5 m cube \
             resting on the floor under a sun 45° up; the contact gap is how far past the cube's face \
             the map's shadow starts, in texels of the sun's map, less the tracer's start \
             (peter-panning; 0 is exact, below 0 the shadow creeps under the face). \
             `penumbra_probe`: a sheet 1 m over the floor beside a point light of radius 0.15 m; the \
             penumbra's 10–90% width over the tracer's (1 is exact).\n\n\
             | knob | scene | setting | median ms | p90 ms | map ms | rel. RMSE | acne | leaks | contact gap (texels) | penumbra ÷ traced | shadow MiB | front |\n\
             | --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | :---: |\n",
            first.reference
        ));
        for row in rows.iter().filter(|row| is_shadow(row)) {
            s.push_str(&format!(
                "| {} | {} | {} | {:.1} | {:.1} | {} | {:.3e} | {:.2}% | {:.2}% | {} | {} | {:.1} | {} |\n",
                row.knob,
                row.scene,
                row.setting,
                row.median_ms,
                row.p90_ms,
                row.prefilter_ms.map_or("–".to_string(), |ms| format!("{ms:.0}")),
                row.rel_rmse,
                100.0 * row.shadow_acne.unwrap_or(f64::NAN),
                100.0 * row.shadow_leaks.unwrap_or(f64::NAN),
                row.shadow_contact_gap_texels.map_or("–".to_string(), |g| format!("{g:.1}")),
                row.shadow_penumbra_ratio.map_or("–".to_string(), |p| format!("{p:.2}")),
                row.target_bytes as f64 / 1048576.0,
                if row.pareto { "◆" } else { "" }
            ));
        }
    }
    s
}
