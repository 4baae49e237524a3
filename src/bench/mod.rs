//! `kiln bench`: the cost of each post-effect setting next to its error against an exact reference.
//!
//! Every setting renders the built-in default scene (so the bench runs from any directory) at a
//! fixed size; each is timed over several frames after a warm-up, with GPU timestamps where the
//! adapter has them (else CPU wall time; the report says which). Errors are measured in linear
//! HDR against references computed on the CPU in f64 or with the renderer at its most exact:
//!
//! * Gaussian bloom: the f64 bright pass of the frame's own `scene_hdr`, blurred with the exact
//!   Gaussian of the σ the setting stands for (`settings::bloom::gaussian_sigma_texels`, 1.69·√passes texels of the bloom resolution,
//!   i.e. ×2 or ×4 in full-resolution pixels). The GPU result is upsampled bilinearly, as the
//!   composite pass samples it.
//! * Pyramid bloom: not a Gaussian by design, so its error is against the full-resolution pyramid
//!   that reaches the same coarsest level (one more level per halving of the resolution).
//! * Sun shafts: against 4096 samples at full resolution. The listing's weight and decay act per
//!   sample, so each sample count N uses weight·64/N and decay^(64/N) of the scene's 64-sample
//!   values: every N then integrates the same ray and only the sampling differs.

use std::path::PathBuf;

use serde::Serialize;

mod environment;
mod frame;
mod hard_cases;
mod lighting;
mod plot;
mod post;
mod shadows;
pub mod soak;
mod split_sum;
mod textures;

pub use hard_cases::{HardCase, run_hard_cases};
pub use shadows::rise_width;
pub use split_sum::SplitSumErrorRow;

use crate::image_f32::ImageF32;
use crate::reference::post::upsample;
use crate::render::{Frame, GpuContext, Renderer};
use crate::scene::Scene;
use crate::shaders::ShaderLibrary;

/// What a bench run measures and where it writes (from `kiln bench`'s flags).
#[derive(Debug, Clone)]
pub struct BenchConfig {
    /// Output folder for the reports and the plot.
    pub out: PathBuf,
    /// Frame size in pixels.
    pub size: (u32, u32),
    /// Timed frames per setting, after one warm-up frame.
    pub frames: u32,
    /// A reduced run for CI: small frames, two timed frames, fewer settings.
    pub quick: bool,
}

/// Scene-unit radiance as the lighting pass stores it in `scene_hdr`: pre-exposed, and clamped
/// to [0, the format's largest value].
pub(crate) fn stored_as_scene_hdr(radiance: &ImageF32, scene: &Scene) -> ImageF32 {
    let exposure = crate::settings::exposure_multiplier(scene.desc.post.exposure_ev);
    let max = scene.desc.render.hdr_format.output_max();
    let mut out = radiance.clone();
    for t in &mut out.texels {
        for c in &mut t[..3] {
            *c = (*c * exposure).clamp(0.0, max);
        }
    }
    out
}

/// One edit's hot-reload latency, split by stage (milliseconds).
#[derive(Debug, Clone, Serialize)]
pub struct ReloadSample {
    /// From the write to the watcher reporting it (includes the debounce).
    pub detect_ms: f64,
    /// Reading, composing and validating the edited shader with naga.
    pub naga_ms: f64,
    /// The renderer's reload: the affected passes re-read, validated and their pipelines created.
    pub reload_ms: f64,
    /// The first frame with the new pipelines.
    pub frame_ms: f64,
    pub total_ms: f64,
    /// The next frame, for comparison: what the first one costs beyond a warm frame is the
    /// driver compiling the new pipelines on first use.
    pub warm_frame_ms: f64,
}

/// `kiln bench --reload`: edits `brdf.wgsl` (imported by the lighting pass) in a private copy of
/// the shaders, `edits` times, and measures each stage until the first frame with the new code.
pub fn run_reload(args: &BenchConfig, edits: usize) -> anyhow::Result<Vec<ReloadSample>> {
    use crate::shaders::watcher::{DEFAULT_DEBOUNCE, FileWatcher};
    use std::time::Instant;
    let (w, h) = if args.quick { (160, 90) } else { (640, 360) };
    let dir = std::env::temp_dir().join(format!("kiln-reload-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    for (name, text) in crate::shaders::EMBEDDED {
        crate::atomic_file::write(&dir.join(name), text)?;
    }
    let lib = crate::shaders::ShaderLibrary::with_root(&dir);
    let mut r = Renderer::new(GpuContext::new_headless()?, lib.clone())?;
    let scene = Scene::load(None, &[])?;
    r.render(&scene, w, h)?;
    let mut watcher = FileWatcher::new(std::slice::from_ref(&dir), DEFAULT_DEBOUNCE, || {})?;
    let brdf = dir.join("brdf.wgsl");
    let original = std::fs::read_to_string(&brdf)?;
    let mut samples = Vec::new();
    for i in 0..edits {
        // A real edit: a constant changes, so the module is rebuilt and the hash differs.
        let text = original.replace(
            "const MIN_N_DOT_V: f32 = 1e-4;",
            &format!("const MIN_N_DOT_V: f32 = {};", 1e-4 + i as f64 * 1e-7),
        );
        let t0 = Instant::now();
        // Written in place, as an editor saves it: the watcher must see this edit.
        std::fs::write(&brdf, text)?;
        let changed = loop {
            let changed = watcher.poll();
            if !changed.is_empty() {
                break changed;
            }
            anyhow::ensure!(t0.elapsed().as_secs() < 10, "the watcher did not report the edit");
            std::thread::sleep(std::time::Duration::from_millis(1));
        };
        let detect_ms = t0.elapsed().as_secs_f64() * 1e3;
        let t1 = Instant::now();
        lib.load("pbr_forward.wgsl", &[])?;
        let naga_ms = t1.elapsed().as_secs_f64() * 1e3;
        let t2 = Instant::now();
        let applied = r.apply_file_changes(&changed);
        let report = applied.shaders.ok_or_else(|| anyhow::anyhow!("the watcher reported no shader: {changed:?}"))?;
        anyhow::ensure!(report.failed.is_empty(), "reload failed: {:?}", report.failed);
        anyhow::ensure!(report.rebuilt.iter().any(|p| p == "pbr_forward"), "the edit rebuilt nothing: {report:?}");
        let reload_ms = t2.elapsed().as_secs_f64() * 1e3;
        let t3 = Instant::now();
        r.render(&scene, w, h)?;
        let frame_ms = t3.elapsed().as_secs_f64() * 1e3;
        let total_ms = t0.elapsed().as_secs_f64() * 1e3;
        let t4 = Instant::now();
        r.render(&scene, w, h)?;
        let warm_frame_ms = t4.elapsed().as_secs_f64() * 1e3;
        samples.push(ReloadSample { detect_ms, naga_ms, reload_ms, frame_ms, total_ms, warm_frame_ms });
        eprintln!("bench: edit {} of {edits}: {:.0} ms", i + 1, samples.last().unwrap().total_ms);
    }
    let _ = std::fs::remove_dir_all(&dir);
    let stat = |f: fn(&ReloadSample) -> f64| {
        let mut v: Vec<f64> = samples.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        (percentile(&v, 0.5), percentile(&v, 0.95))
    };
    let rows = [
        ("detect (write → watcher, incl. 30 ms debounce)", stat(|s| s.detect_ms)),
        ("naga: compose + parse + validate pbr_forward.wgsl", stat(|s| s.naga_ms)),
        ("reload: the passes importing brdf.wgsl re-read, validated, pipelines created", stat(|s| s.reload_ms)),
        ("first frame with the new pipelines", stat(|s| s.frame_ms)),
        ("total: write → new frame done", stat(|s| s.total_ms)),
        ("(a warm frame, for comparison)", stat(|s| s.warm_frame_ms)),
    ];
    let mut md = format!(
        "Hot-reload latency measured by `kiln bench --reload` on {} at {w}×{h}, {edits} edits of brdf.wgsl.\n\n| stage | median ms | p95 ms |\n| --- | ---: | ---: |\n",
        r.context().adapter_description()
    );
    for (name, (m, p)) in rows {
        md.push_str(&format!("| {name} | {m:.1} | {p:.1} |\n"));
    }
    std::fs::create_dir_all(&args.out)?;
    crate::atomic_file::write(&args.out.join("reload.md"), &md)?;
    crate::atomic_file::write(&args.out.join("reload.json"), serde_json::to_string_pretty(&samples)?)?;
    eprintln!("bench: wrote {}", args.out.join("reload.md").display());
    Ok(samples)
}

/// One measured setting.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct BenchRow {
    /// The knob this row varies: brdf, hdr_format, msaa, tessellation, sphere_shading, texture_filter,
    /// bloom_gaussian, bloom_pyramid, shaft_samples or shaft_resolution. Rows of one knob and scene share one
    /// reference, so their errors compare.
    pub knob: String,
    /// The built-in scene it was measured on.
    pub scene: String,
    /// The pass whose time is measured.
    pub pass: String,
    pub setting: String,
    pub median_ms: f64,
    pub p90_ms: f64,
    /// `gpu_timestamps` or `cpu_wall`.
    pub timing: String,
    /// Relative RMSE against the reference (sqrt(mean((a-b)^2)) / mean(b)); for lighting rows
    /// over the pixels no silhouette crosses, against the pixel-centre reference.
    pub rel_rmse: f64,
    pub max_abs_error: f64,
    /// Lighting rows: relative RMSE over every pixel against the 4×4-supersampled reference.
    pub rel_rmse_all_pixels: Option<f64>,
    /// Lighting rows: mean FLIP of the tone-mapped image against the tone-mapped reference.
    pub flip_mean: Option<f64>,
    /// Lighting rows: Σ actual / Σ reference over the interior, how much light a setting gains
    /// or loses overall.
    pub energy_ratio: Option<f64>,
    pub reference: String,
    pub target_bytes: u64,
    /// Environment rows: the wall time of baking the map for this setting, ms (once per map and
    /// setting; the frame time is `median_ms`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prefilter_ms: Option<f64>,
    /// Environment rows: relative RMSE against the f64 split sum (the same approximation without
    /// cube, levels, samples, SH or table): the discretisation's share of `rel_rmse`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rel_rmse_discretisation: Option<f64>,
    /// Shadow rows: the fraction of the pixels the reference lights that the map shadows (acne).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shadow_acne: Option<f64>,
    /// Shadow rows: the fraction of the pixels the reference shadows that the map lights (leaks,
    /// peter-panning).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shadow_leaks: Option<f64>,
    /// `contact_probe` rows: how far past a resting cube's face the map's shadow starts, in
    /// texels of the sun's map, less where the tracer's starts (peter-panning; 0 is exact).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shadow_contact_gap_texels: Option<f64>,
    /// `penumbra_probe` rows: the penumbra's 10–90% width over the tracer's (1 is exact).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shadow_penumbra_ratio: Option<f64>,
    /// On the Pareto front of its knob and scene: no other setting there is both faster (median)
    /// and closer (rel. RMSE).
    pub pareto: bool,
}

/// One pass of the default scene's frame, warmed up, beside the bandwidth floor.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct PassTiming {
    pub pass: String,
    pub median_ms: f64,
    pub p90_ms: f64,
    /// Texture fetches the pass makes (taps × texels written, summed over its draws); `None`
    /// for a pass that rasterises geometry.
    #[serde(default)]
    pub fetches: Option<u64>,
    /// median / the floor's median: the floor is a full-screen copy of `scene_hdr` (one fetch
    /// and one store per texel), timed interleaved with the frame.
    #[serde(default)]
    pub floor_ratio: Option<f64>,
    /// Time per fetch against the floor's time per fetch.
    #[serde(default)]
    pub per_fetch_ratio: Option<f64>,
}

/// The name of the floor's row in the pass table.
pub const FLOOR_PASS: &str = "copy (floor)";
/// The row of the bloom's bright pass alone (the default frame with `blur_passes = 0`): it box-
/// filters the full-resolution image once into the bloom resolution.
pub const BRIGHT_PASS: &str = "bloom bright pass alone";

#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct BenchReport {
    pub adapter: String,
    pub width: u32,
    pub height: u32,
    pub frames: u32,
    /// `gpu_timestamps` or `cpu_wall`.
    pub timing: String,
    /// Every pass of the default scene's frame, after a warm-up.
    pub frame: Vec<PassTiming>,
    pub rows: Vec<BenchRow>,
    /// The split sum's own error against the exact integral, per map, material, roughness and
    /// view angle, with both lookups (`split_sum.rs`): f64 only, no GPU.
    #[serde(default)]
    pub split_sum: Vec<SplitSumErrorRow>,
    /// Wall time of the whole bench, seconds.
    pub wall_s: f64,
}

pub(crate) fn percentile(sorted: &[f64], p: f64) -> f64 {
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i]
}

/// A built-in scene by its embedded path.
pub(crate) fn builtin_scene(path: &str) -> anyhow::Result<Scene> {
    let bytes = crate::assets::builtin_bytes(path).ok_or_else(|| anyhow::anyhow!("{path} is not embedded"))?;
    Ok(Scene::from_text(crate::assets::AssetPath::Builtin(path.into()), std::str::from_utf8(bytes)?, &[])?)
}

/// Progress of a long bench: a bar on a terminal, one line a step otherwise (logs, CI).
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
}

impl Progress {
    pub fn new(steps: u64) -> Self {
        use std::io::IsTerminal;
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = indicatif::ProgressBar::new(steps);
            bar.set_style(
                indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} {msg}")
                    .expect("a valid template")
                    .progress_chars("=> "),
            );
            bar
        });
        Progress { bar }
    }

    /// Starts the next step.
    pub fn step(&self, msg: &str) {
        match &self.bar {
            Some(bar) => {
                bar.inc(1);
                bar.set_message(msg.to_string());
            }
            None => eprintln!("bench: {msg}"),
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// Times `pass` for every scene of one knob: one warm-up frame each, then `frames` rounds of
/// one frame of every scene, so that a slow drift of the machine (another process, the CPU's
/// clock) falls on every setting alike and their times compare. The median and p90 per scene.
pub(crate) fn time_interleaved(
    r: &mut Renderer,
    scenes: &[&Scene],
    w: u32,
    h: u32,
    frames: u32,
    pass: &str,
) -> anyhow::Result<Vec<(f64, f64)>> {
    for s in scenes {
        r.render(s, w, h)?;
    }
    let mut times = vec![Vec::with_capacity(frames as usize); scenes.len()];
    for _ in 0..frames.max(1) {
        for (s, t) in scenes.iter().zip(&mut times) {
            let f = r.render(s, w, h)?;
            let p = f.report.passes.iter().find(|p| p.name == pass).expect("pass in report");
            anyhow::ensure!(p.enabled, "{pass} did not run: {:?}", p.reason);
            t.push(p.gpu_ms.unwrap_or(p.cpu_ms));
        }
    }
    Ok(times
        .into_iter()
        .map(|mut t| {
            t.sort_by(f64::total_cmp);
            (percentile(&t, 0.5), percentile(&t, 0.9))
        })
        .collect())
}

fn read(r: &Renderer, f: &Frame, name: &str) -> anyhow::Result<ImageF32> {
    let t = f.target(name).ok_or_else(|| anyhow::anyhow!("the frame has no target {name}"))?;
    Ok(r.read_target(t)?)
}

/// The bloom a frame added, at full resolution, as the composite pass samples it.
fn bloom_result(
    r: &Renderer,
    f: &Frame,
    b: &crate::settings::BloomSettings,
    w: u32,
    h: u32,
) -> anyhow::Result<Vec<[f64; 3]>> {
    let plan = crate::render::bloom_plan(b, "scene_hdr", w, h);
    let img = upsample(&read(r, f, &plan.output)?, w, h);
    Ok(img.iter().map(|c| c.map(|v| v * plan.output_scale as f64)).collect())
}

fn post_bytes(f: &Frame, prefix: &str) -> u64 {
    f.report.targets.iter().filter(|t| t.name.starts_with(prefix)).map(|t| t.bytes).sum()
}

/// `kiln bench --replot`: report.md and the plot again from an existing report.json.
pub fn replot(args: &BenchConfig) -> anyhow::Result<BenchReport> {
    let path = args.out.join("report.json");
    let text = std::fs::read_to_string(&path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let report: BenchReport = serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    crate::atomic_file::write(&args.out.join("report.md"), markdown(&report))?;
    plot::speed_vs_error(&report, &args.out.join("speed_vs_error.png"))?;
    eprintln!("bench: redrew report.md and speed_vs_error.png in {}", args.out.display());
    Ok(report)
}

/// Runs the bench and writes `report.md` and `report.json` into `args.out`.
pub fn run(args: &BenchConfig, shaders: ShaderLibrary) -> anyhow::Result<BenchReport> {
    let started = std::time::Instant::now();
    let (w, h) = if args.quick { (256, 144) } else { args.size };
    let frames = if args.quick { 2 } else { args.frames };
    let quick = args.quick;
    let ctx = GpuContext::new_headless()?;
    let mut r = Renderer::new(ctx, shaders)?;
    let base = Scene::load(None, &[])?;
    let progress = Progress::new(progress_steps(quick) as u64);

    let frame = frame::time_default_frame(&mut r, &base, w, h, frames, &progress)?;
    let mut rows = post::bloom_rows(&mut r, &base, w, h, frames, quick, &progress)?;
    rows.extend(post::shaft_rows(&mut r, &base, w, h, frames, quick, &progress)?);
    // The lighting knobs, against the f64 ray tracer.
    rows.extend(lighting::run(&mut r, w, h, frames, quick, &progress)?);
    rows.extend(textures::run(&mut r, w, h, frames, &progress)?);
    rows.extend(environment::run(&mut r, w, h, frames, quick, &progress)?);
    rows.extend(shadows::run(&mut r, w, h, frames, quick, &progress)?);
    progress.step("the split sum's own error, in f64, on every bundled map");
    let split_sum = split_sum::run(quick)?;
    progress.finish();

    mark_pareto_fronts(&mut rows);
    let timing = rows.first().map(|row| row.timing.clone()).unwrap_or_default();
    let report = BenchReport {
        adapter: r.context().adapter_description(),
        width: w,
        height: h,
        frames,
        timing,
        frame,
        rows,
        split_sum,
        wall_s: started.elapsed().as_secs_f64(),
    };
    write_report(args, &report)?;
    Ok(report)
}

/// Every step of a run, so that progress can say how far it is: one per measured setting and
/// per reference, and one for each knob's interleaved timing.
fn progress_steps(quick: bool) -> usize {
    let resolutions = post::resolutions(quick).len();
    let pass_counts = post::pass_counts(quick).len();
    let lighting_scenes = if quick { 1 } else { lighting::SCENES.len() };
    let default_frame = 1;
    // The timing step, then Gaussian blurs of every pass count and a pyramid, per resolution.
    let bloom = 1 + resolutions * (pass_counts + 1);
    let shafts = 1 + post::shaft_settings(quick).len() + post::shaft_references(quick);
    let lighting = lighting_scenes * (1 + lighting::KNOBS.len() + lighting::settings(quick).len());
    let textures = 2 + textures::settings().len();
    let environment = 2 + environment::settings(quick).len();
    let split_sum = 1;
    default_frame + bloom + shafts + lighting + textures + environment + shadows::steps(quick) + split_sum
}

/// report.json, report.md and the speed-against-error plot, in `args.out`.
fn write_report(args: &BenchConfig, report: &BenchReport) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.out)?;
    crate::atomic_file::write(&args.out.join("report.json"), serde_json::to_string_pretty(report)?)?;
    crate::atomic_file::write(&args.out.join("report.md"), markdown(report))?;
    plot::speed_vs_error(report, &args.out.join("speed_vs_error.png"))?;
    eprintln!("bench: wrote report.md, report.json and speed_vs_error.png in {}", args.out.display());
    Ok(())
}

/// The error a row is ranked by on its knob's Pareto front and plotted with: the relative RMSE,
/// over every pixel for MSAA (which changes nothing but edges), over the interior otherwise.
pub fn front_error(row: &BenchRow) -> f64 {
    match (row.knob.as_str(), row.rel_rmse_all_pixels, row.rel_rmse_discretisation) {
        ("msaa", Some(all), _) => all,
        // The environment's resolution knobs change the discretisation only; the split sum's
        // own error, which no setting removes, would hide it.
        ("environment_size" | "environment_samples" | "irradiance" | "dfg_size", _, Some(d)) => d,
        _ => row.rel_rmse,
    }
}

/// Marks every row that no other row of the same knob and scene dominates: another setting as
/// fast or faster (median) and as close or closer ([`front_error`]), and strictly better in one.
pub fn mark_pareto_fronts(rows: &mut [BenchRow]) {
    let flags: Vec<bool> = rows
        .iter()
        .map(|a| {
            !rows.iter().any(|b| {
                b.knob == a.knob
                    && b.scene == a.scene
                    && b.median_ms <= a.median_ms
                    && front_error(b) <= front_error(a)
                    && (b.median_ms < a.median_ms || front_error(b) < front_error(a))
            })
        })
        .collect();
    for (row, front) in rows.iter_mut().zip(flags) {
        row.pareto = front;
    }
}

fn mib(bytes: u64) -> f64 {
    bytes as f64 / 1048576.0
}

/// The tables of report.md (also pasted into the README).
pub fn markdown(r: &BenchReport) -> String {
    let timing = if r.timing == "gpu_timestamps" { "GPU timestamps" } else { "CPU wall time" };
    let mut s = format!(
        "Measured by `kiln bench` on {} at {}×{}: median and p90 of {} frames after a warm-up, {}. \
         The whole run took {:.0} s. ◆ marks the Pareto front of each knob and scene: no other \
         setting is both faster and closer (MSAA is ranked by its all-pixel error, the rest by the \
         rel. RMSE of their table).\n\n\
         ![speed against error](speed_vs_error.png)\n\n\
         ### The default scene, pass by pass\n\n\
         The floor is a full-screen copy of `scene_hdr` (one fetch and one store per texel), timed in \
         the same rounds as the frame. × floor is a pass's time over the floor's; per fetch × floor \
         compares the time per texture fetch (taps × texels written) with the floor's.\n\n\
         | pass | median ms | p90 ms | × floor | fetches | per fetch × floor |\n| --- | ---: | ---: | ---: | ---: | ---: |\n",
        r.adapter, r.width, r.height, r.frames, timing, r.wall_s
    );
    let opt = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.2}"));
    for p in &r.frame {
        let fetches = p.fetches.map_or("–".to_string(), |n| format!("{:.2} M", n as f64 / 1e6));
        s.push_str(&format!(
            "| {} | {:.1} | {:.1} | {} | {} | {} |\n",
            p.pass,
            p.median_ms,
            p.p90_ms,
            opt(p.floor_ratio),
            fetches,
            opt(p.per_fetch_ratio)
        ));
    }
    s.push_str(
        "\n### Lighting knobs against the f64 ray tracer\n\n\
         Time is the lighting pass (pbr_forward). Interior: linear HDR over the pixels no silhouette \
         crosses, against the reference at the pixel centres. All pixels: against the 4×4-supersampled \
         reference. FLIP: tone-mapped image against the tone-mapped supersampled reference.\n\n\
         | knob | scene | setting | median ms | p90 ms | rel. RMSE interior | max abs interior | \
         energy ratio | rel. RMSE all pixels | FLIP | target MiB | front |\n\
         | --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | :---: |\n",
    );
    let is_environment = |row: &BenchRow| environment::KNOBS.contains(&row.knob.as_str());
    let is_shadow = |row: &BenchRow| row.shadow_acne.is_some();
    for row in r.rows.iter().filter(|row| row.flip_mean.is_some() && !is_environment(row)) {
        s.push_str(&format!(
            "| {} | {} | {} | {:.1} | {:.1} | {:.2e} | {:.3} | {:.4} | {:.2e} | {:.4} | {:.1} | {} |\n",
            row.knob,
            row.scene,
            row.setting,
            row.median_ms,
            row.p90_ms,
            row.rel_rmse,
            row.max_abs_error,
            row.energy_ratio.unwrap_or(f64::NAN),
            row.rel_rmse_all_pixels.unwrap_or(f64::NAN),
            row.flip_mean.unwrap_or(f64::NAN),
            mib(row.target_bytes),
            if row.pareto { "◆" } else { "" }
        ));
    }
    if let Some(first) = r.rows.iter().find(|row| is_environment(row)) {
        s.push_str(&format!(
            "\n### Environment knobs against the f64 integral of the map\n\n\
             `bench_environment` (a mirror, a rough metal and a rough dielectric lit by the apartment \
             map) at a quarter of the size per axis. Reference: {}. Time is the lighting \
             pass; prefilter is the wall time of baking the map for the setting (once per map and \
             setting). Error: linear HDR over the pixels no silhouette crosses, against the reference \
             at the pixel centres; \"vs split sum\" against the f64 split sum, the same approximation \
             without cube, levels, samples, SH or table: the discretisation's share, by which the \
             resolution knobs are ranked.\n\n\
             | knob | setting | median ms | p90 ms | prefilter ms | rel. RMSE | vs split sum | max abs | energy ratio | FLIP | front |\n\
             | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | :---: |\n",
            first.reference
        ));
        for row in r.rows.iter().filter(|row| is_environment(row)) {
            s.push_str(&format!(
                "| {} | {} | {:.1} | {:.1} | {} | {:.3e} | {:.3e} | {:.3} | {:.4} | {:.4} | {} |\n",
                row.knob,
                row.setting,
                row.median_ms,
                row.p90_ms,
                row.prefilter_ms.map_or("–".to_string(), |ms| format!("{ms:.0}")),
                row.rel_rmse,
                row.rel_rmse_discretisation.unwrap_or(f64::NAN),
                row.max_abs_error,
                row.energy_ratio.unwrap_or(f64::NAN),
                row.flip_mean.unwrap_or(f64::NAN),
                if row.pareto { "◆" } else { "" }
            ));
        }
    }
    s.push_str(
        "\n### Post effects against their references\n\n\
         | knob | setting | median ms | p90 ms | rel. RMSE | max abs error | reference | target MiB | front |\n\
         | --- | --- | ---: | ---: | ---: | ---: | --- | ---: | :---: |\n",
    );
    for row in r.rows.iter().filter(|row| row.flip_mean.is_none() && !is_shadow(row)) {
        s.push_str(&format!(
            "| {} | {} | {:.1} | {:.1} | {:.4} | {:.3} | {} | {:.1} | {} |\n",
            row.pass,
            row.setting,
            row.median_ms,
            row.p90_ms,
            row.rel_rmse,
            row.max_abs_error,
            row.reference,
            mib(row.target_bytes),
            if row.pareto { "◆" } else { "" }
        ));
    }
    s.push_str(&shadows::table(&r.rows));
    s.push_str(&split_sum::table(&r.split_sum));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(knob: &str, scene: &str, ms: f64, err: f64) -> BenchRow {
        BenchRow {
            knob: knob.into(),
            scene: scene.into(),
            pass: knob.into(),
            setting: format!("{ms} ms"),
            median_ms: ms,
            p90_ms: ms,
            timing: "cpu_wall".into(),
            rel_rmse: err,
            max_abs_error: err,
            rel_rmse_all_pixels: None,
            flip_mean: None,
            energy_ratio: None,
            reference: String::new(),
            target_bytes: 0,
            prefilter_ms: None,
            rel_rmse_discretisation: None,
            shadow_acne: None,
            shadow_leaks: None,
            shadow_contact_gap_texels: None,
            shadow_penumbra_ratio: None,
            pareto: false,
        }
    }

    #[test]
    fn pareto_front_keeps_exactly_the_undominated_settings_per_knob_and_scene() {
        let mut rows = vec![
            row("bloom", "a", 1.0, 0.5),
            row("bloom", "a", 2.0, 0.2),
            row("bloom", "a", 3.0, 0.3), // slower and worse than the 2 ms one
            row("bloom", "a", 2.0, 0.2), // a tie dominates nothing and is not dominated
            row("bloom", "b", 9.0, 0.9), // alone in its scene
            row("shafts", "a", 5.0, 0.1),
        ];
        mark_pareto_fronts(&mut rows);
        let front: Vec<bool> = rows.iter().map(|r| r.pareto).collect();
        assert_eq!(front, [true, true, false, true, true, true]);
    }
}
