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
mod lighting;
mod plot;
pub mod soak;
mod textures;

use crate::image_f32::ImageF32;
use crate::reference::post::{bright_pass, gaussian_blur, upsample};
use crate::render::{Frame, GpuContext, Renderer};
use crate::scene::Scene;
use crate::settings::{BloomMethod, Resolution};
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

/// One hard case: every readable target of its frame, checked for NaN and Inf.
#[derive(Debug, Clone, Serialize)]
pub struct HardCase {
    pub case: String,
    pub targets: Vec<(String, u64)>,
    pub nonfinite_texels: u64,
    /// Largest value in the lighting target (pre-exposed; the f16 clamp is 65504).
    pub max_scene_hdr: f32,
    /// The lighting target against the f64 reference of the same scene and BRDF model, stored
    /// as the GPU stores it (pre-exposed and clamped to the format's largest value): relative
    /// RMSE over the pixels no silhouette crosses, injected texels left out. None where
    /// `no_reference` says why.
    pub rel_rmse: Option<f64>,
    pub max_abs_error: Option<f64>,
    /// Why the case has no error against the f64 reference: a debug view, or a glTF model
    /// (the reference traces the built-in meshes only).
    pub no_reference: Option<String>,
}

/// `kiln bench --hard-cases`: the numerically hard inputs of the stability suite, each rendered
/// with every pass enabled; all non-finite counts must be 0.
pub fn run_hard_cases(args: &BenchConfig, shaders: ShaderLibrary) -> anyhow::Result<Vec<HardCase>> {
    let (w, h) = if args.quick { (96, 64) } else { (256, 192) };
    let mut r = Renderer::new(GpuContext::new_headless()?, shaders)?;
    let hard = Scene::from_text(
        crate::assets::AssetPath::Builtin("assets/scenes/hard_cases.toml".into()),
        std::str::from_utf8(crate::assets::builtin_bytes("assets/scenes/hard_cases.toml").expect("embedded"))?,
        &[],
    )?;
    let set = |s: &Scene, keys: &[&str]| -> anyhow::Result<Scene> {
        let ov: Vec<crate::toml_doc::Override> =
            keys.iter().map(|k| k.parse().map_err(anyhow::Error::msg)).collect::<Result<_, _>>()?;
        let text = toml::to_string(&s.desc)?;
        Ok(Scene::from_text(s.source.clone(), &text, &ov)?)
    };
    type Injection = Vec<([u32; 2], [f32; 4])>;
    let cases: Vec<(&str, Scene, Injection)> = vec![
        (
            "roughness 0 mirror, light on the floor, grazing light, 1e7 W/sr emitter; pyramid bloom",
            hard.clone(),
            vec![],
        ),
        ("the same with Gaussian bloom", set(&hard, &["post.bloom.method=gaussian"])?, vec![]),
        ("the same with 4× MSAA", set(&hard, &["render.msaa=4"])?, vec![]),
        ("exposure +20 EV", set(&hard, &["post.exposure_ev=20"])?, vec![]),
        ("exposure −20 EV", set(&hard, &["post.exposure_ev=-20"])?, vec![]),
        (
            "exposure −20 EV, rgba32_float lighting target",
            set(&hard, &["post.exposure_ev=-20", "render.hdr_format=rgba32_float"])?,
            vec![],
        ),
        ("every BRDF model: seed", set(&hard, &["render.brdf=seed"])?, vec![]),
        ("every BRDF model: ue4", set(&hard, &["render.brdf=ue4"])?, vec![]),
        ("every BRDF model: fast", set(&hard, &["render.brdf=fast"])?, vec![]),
        (
            "NaN and Inf texels injected before the post chain",
            hard.clone(),
            vec![([w / 3, h / 3], [f32::NAN; 4]), ([w / 2, h / 2], [f32::INFINITY; 4])],
        ),
        ("a 1e4 firefly injected", hard.clone(), vec![([w / 4, h / 4], [1e4, 1e4, 1e4, 1.0])]),
        // Degenerate directions (a light at the surface, roughness 0, the tangent of a sphere's
        // pole) must stay finite in the views that store them, and the split lobes with a 1e7
        // light in view.
        ("debug view: normal_shading", set(&hard, &["render.debug_view=normal_shading"])?, vec![]),
        ("debug view: tangent", set(&hard, &["render.debug_view=tangent"])?, vec![]),
        ("debug view: specular_only", set(&hard, &["render.debug_view=specular_only"])?, vec![]),
        (
            "debug view: diffuse_only, +20 EV",
            set(&hard, &["render.debug_view=diffuse_only", "post.exposure_ev=20"])?,
            vec![],
        ),
    ];
    // Environment maps that are hard to bake and light with, written for this run.
    let maps = tempfile::tempdir()?;
    let map_path = |name: &str| maps.path().join(name).display().to_string().replace('\\', "/");
    let write_map = |name: &str, w: u32, h: u32, texel: &dyn Fn(u32, u32) -> [f32; 3]| -> anyhow::Result<String> {
        let data: Vec<f32> = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).flat_map(|(x, y)| texel(x, y)).collect();
        let img = image::Rgb32FImage::from_raw(w, h, data).ok_or_else(|| anyhow::anyhow!("map size"))?;
        let bytes = {
            let mut c = std::io::Cursor::new(Vec::new());
            img.write_to(&mut c, image::ImageFormat::OpenExr)?;
            c.into_inner()
        };
        crate::atomic_file::write(std::path::Path::new(&map_path(name)), bytes)?;
        Ok(map_path(name))
    };
    let sun = write_map("sun.exr", 64, 32, &|x, y| if (x, y) == (40, 12) { [1e5; 3] } else { [0.3, 0.35, 0.4] })?;
    let broken = write_map("nonfinite.exr", 64, 32, &|x, y| match (x, y) {
        (5, 5) => [f32::NAN, 1.0, 1.0],
        (6, 5) => [f32::INFINITY, 1.0, 1.0],
        (7, 5) => [f32::NEG_INFINITY, 1.0, 1.0],
        _ => [0.3, 0.35, 0.4],
    })?;
    let one = write_map("one.exr", 1, 1, &|_, _| [0.6, 0.5, 0.4])?;
    let ldr = map_path("ldr.png");
    let ldr_image = image::RgbImage::from_fn(64, 32, |x, y| image::Rgb([(x * 4) as u8, (y * 8) as u8, 200]));
    crate::atomic_file::write_with(std::path::Path::new(&ldr), |out| {
        ldr_image.write_with_encoder(image::codecs::png::PngEncoder::new(out)).map_err(std::io::Error::other)
    })?;
    let with_map = |map: &str, extra: &[&str]| -> anyhow::Result<Scene> {
        let mut keys = vec![format!("environment.map=\"{map}\"")];
        keys.extend(extra.iter().map(|k| k.to_string()));
        let keys: Vec<&str> = keys.iter().map(String::as_str).collect();
        set(&hard, &keys)
    };
    let mut cases = cases;
    cases.extend([
        ("environment: a 1e5 sun texel in the map", with_map(&sun, &[])?, vec![]),
        ("environment: NaN and ±Inf texels in the map", with_map(&broken, &[])?, vec![]),
        ("environment: a 1×1 map", with_map(&one, &[])?, vec![]),
        ("environment: an 8-bit sRGB map", with_map(&ldr, &[])?, vec![]),
        (
            "environment: the sun map seen at grazing view, convolved irradiance",
            with_map(
                &sun,
                &[
                    "camera.position=[0.0, -0.95, 4.0]",
                    "camera.target=[0.0, -1.0, -4.0]",
                    "render.irradiance=convolution",
                ],
            )?,
            vec![],
        ),
    ]);
    // A map caught mid-write (half its bytes): the frame fails with the file named, renders
    // nothing, and the whole map renders once it is back.
    let torn = write_map("torn.exr", 64, 32, &|_, y| [0.2 + y as f32 * 0.01; 3])?;
    let whole = std::fs::read(&torn)?;
    crate::atomic_file::write(std::path::Path::new(&torn), &whole[..whole.len() / 2])?;
    let torn_scene = with_map(&torn, &[])?;
    match r.render(&torn_scene, w, h) {
        Err(e) if e.to_string().contains("torn.exr") => eprintln!("bench: hard case: a torn map fails clearly: {e}"),
        Err(e) => anyhow::bail!("a torn map failed without naming its file: {e}"),
        Ok(_) => anyhow::bail!("a torn map rendered"),
    }
    crate::atomic_file::write(std::path::Path::new(&torn), &whole)?;
    r.invalidate_file(std::path::Path::new(&torn));
    cases.push(("environment: a map rewritten mid-write (failed clearly, then rendered whole)", torn_scene, vec![]));
    // A real model's materials overridden to their extremes: a mirror metal with 1e6 emission and
    // a normal map at 10× on a mesh that has neither UVs nor tangents, its UVs scaled 1e4 and
    // turned 1000 rad; beside it a fully transparent blended, double-sided copy.
    let extremes = format!(
        "{}\n[[objects]]\nmesh = \"builtin:assets/models/bunny.glb\"\ntranslation = [-1.1, -1.0, 0.8]\nscale = 0.7\n\
         [objects.materials.glazed_ceramic]\nroughness = 0.0\nmetallic = 1.0\nemissive = [1e6, 1e6, 1e6]\n\
         normal_map = \"builtin:assets/textures/tiles_normal.png\"\nnormal_scale = 10.0\n\
         uv_scale = [1e4, 1e4]\nuv_rotation = 1000.0\n\
         [[objects]]\nmesh = \"builtin:assets/models/bunny.glb\"\ntranslation = [1.1, -1.0, 0.8]\nscale = 0.7\n\
         [objects.materials.glazed_ceramic]\nalpha_mode = \"blend\"\nalpha = 0.0\ndouble_sided = true\n",
        toml::to_string(&hard.desc)?
    );
    cases.push((
        "glTF overrides at their extremes: mirror metal, 1e6 emission, normal map ×10 without UVs, UV scale 1e4; alpha 0 blended",
        Scene::from_text(hard.source.clone(), &extremes, &[])?,
        vec![],
    ));
    let mut out = Vec::new();
    for (name, scene, inject) in cases {
        eprintln!("bench: hard case: {name}");
        r.inject_after_lighting(inject.clone());
        let f = r.render(&scene, w, h)?;
        let mut targets = Vec::new();
        let mut max_scene_hdr = 0.0f32;
        for t in f.targets.iter().filter(|t| t.readable) {
            let img = r.read_target(t)?;
            // The lighting target holds what was injected on purpose; everything downstream must be clean.
            let bad = if t.name == "scene_hdr" && !inject.is_empty() { 0 } else { img.nonfinite_texels() };
            if t.name == "scene_hdr" {
                max_scene_hdr =
                    img.texels.iter().flat_map(|x| x[..3].to_vec()).filter(|v| v.is_finite()).fold(0.0, f32::max);
            }
            targets.push((t.name.clone(), bad));
        }
        let nonfinite_texels = targets.iter().map(|(_, n)| n).sum();
        let no_reference = if scene.desc.render.debug_view.is_on() {
            Some("debug view")
        } else if scene.objects.iter().any(|o| matches!(o.mesh, crate::scene::MeshRef::Gltf(_))) {
            Some("glTF model")
        } else {
            None
        };
        let (rel_rmse, max_abs_error) = if no_reference.is_some() {
            (None, None)
        } else {
            let (rmse, max_abs) = hard_case_error(&r, &f, &scene, &inject)?;
            (Some(rmse), Some(max_abs))
        };
        out.push(HardCase {
            case: name.to_string(),
            targets,
            nonfinite_texels,
            max_scene_hdr,
            rel_rmse,
            max_abs_error,
            no_reference: no_reference.map(str::to_string),
        });
    }
    let mut md = format!(
        "Hard cases rendered by `kiln bench --hard-cases` on {} at {w}×{h}, every pass enabled. The error is \
         the pre-exposed lighting target against the f64 reference of the same scene and BRDF model, clamped \
         as the target stores it, over the pixels no silhouette crosses.\n\n\
         | case | targets checked | non-finite texels | max scene_hdr | rel. RMSE | max abs error |\n\
         | --- | ---: | ---: | ---: | ---: | ---: |\n",
        r.context().adapter_description()
    );
    for c in &out {
        let (rmse, max_abs) = match (c.rel_rmse, c.max_abs_error) {
            (Some(a), Some(b)) => (format!("{a:.2e}"), format!("{b:.3e}")),
            _ => (format!("n/a ({})", c.no_reference.as_deref().unwrap_or("no reference")), "n/a".to_string()),
        };
        md.push_str(&format!(
            "| {} | {} | {} | {} | {rmse} | {max_abs} |\n",
            c.case,
            c.targets.len(),
            c.nonfinite_texels,
            c.max_scene_hdr,
        ));
    }
    std::fs::create_dir_all(&args.out)?;
    crate::atomic_file::write(&args.out.join("hard_cases.md"), &md)?;
    crate::atomic_file::write(&args.out.join("hard_cases.json"), serde_json::to_string_pretty(&out)?)?;
    eprintln!("bench: wrote {}", args.out.join("hard_cases.md").display());
    anyhow::ensure!(
        out.iter().all(|c| c.nonfinite_texels == 0),
        "non-finite texels in a hard case; see {}",
        args.out.join("hard_cases.md").display()
    );
    Ok(out)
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

/// A hard case's lighting target against the f64 reference (see [`HardCase::rel_rmse`]).
fn hard_case_error(
    r: &Renderer,
    f: &Frame,
    scene: &Scene,
    injected: &[([u32; 2], [f32; 4])],
) -> anyhow::Result<(f64, f64)> {
    let gpu = read(r, f, "scene_hdr")?;
    let (w, h) = (gpu.width, gpu.height);
    // A map's integral is traced with fewer samples than the default: its noise is part of the
    // figure, small beside the split sum's own error.
    let samples = if scene.environment_map.is_some() { 128 } else { crate::reference::environment::DEFAULT_SAMPLES };
    let traced = crate::reference::render::render_with_error(scene, w, h, 1, samples)?.0;
    let reference = stored_as_scene_hdr(&traced, scene);
    let mut mask = crate::reference::render::silhouette_mask(scene, w, h)?;
    for (p, _) in injected {
        mask[(p[1] * w + p[0]) as usize] = false;
    }
    let c = crate::reference::render::compare(&gpu, &reference, &mask);
    Ok((c.rel_rmse, c.max_abs))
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
    let ctx = GpuContext::new_headless()?;
    let mut r = Renderer::new(ctx, shaders)?;
    let base = Scene::load(None, &[])?;
    let mut rows = Vec::new();

    // Every setting of every knob, so that progress can say how far the run is.
    let resolutions: &[Resolution] =
        if args.quick { &[Resolution::Half] } else { &[Resolution::Full, Resolution::Half, Resolution::Quarter] };
    let pass_counts: &[u32] = if args.quick { &[5] } else { &[5, 10] };
    // (knob, samples, resolution, resolution of the 4096-sample reference): sample counts are
    // compared at their own resolution, resolutions against full resolution.
    let mut shaft_settings: Vec<(&str, u32, Resolution, Resolution)> = vec![
        ("shaft_samples", 16, Resolution::Half, Resolution::Half),
        ("shaft_samples", 64, Resolution::Half, Resolution::Half),
        ("shaft_samples", 128, Resolution::Half, Resolution::Half),
    ];
    if !args.quick {
        shaft_settings.extend([
            ("shaft_resolution", 64, Resolution::Full, Resolution::Full),
            ("shaft_resolution", 64, Resolution::Half, Resolution::Full),
            ("shaft_resolution", 64, Resolution::Quarter, Resolution::Full),
        ]);
    }
    let shaft_references = if args.quick { 1 } else { 2 };
    let lighting_scenes = if args.quick { 1 } else { lighting::SCENES.len() };
    let steps = 1
        + 1
        + resolutions.len() * (pass_counts.len() + 1)
        + 1
        + shaft_settings.len()
        + shaft_references
        + lighting_scenes * (1 + lighting::KNOBS.len() + lighting::settings(args.quick).len())
        + 2
        + textures::settings().len()
        + 2
        + environment::settings(args.quick).len();
    let progress = Progress::new(steps as u64);
    let step = |msg: &str| progress.step(msg);

    // The whole default frame, pass by pass.
    step("default scene, every pass");
    r.render(&base, w, h)?;
    let mut per_pass: Vec<Vec<f64>> = vec![Vec::new(); crate::render::PassId::ALL.len()];
    let mut floor = Vec::new();
    let mut bright = Vec::new();
    let mut bright_only = base.clone();
    bright_only.desc.post.bloom.blur_passes = 0;
    bright_only.desc.post.bloom.method = BloomMethod::Gaussian;
    r.render(&bright_only, w, h)?;
    for _ in 0..frames.max(1) {
        let f = r.render(&base, w, h)?;
        for (times, p) in per_pass.iter_mut().zip(&f.report.passes) {
            if p.enabled {
                times.push(p.gpu_ms.unwrap_or(p.cpu_ms));
            }
        }
        // The floor in the same round, so a drift of the machine falls on both.
        floor.push(r.time_copy_floor(f.target("scene_hdr").expect("every frame has scene_hdr"))?);
        // The bright pass alone: the bloom pass of the same frame without blur steps.
        let f = r.render(&bright_only, w, h)?;
        let bloom = f.report.passes.iter().find(|p| p.name == "bloom").filter(|p| p.enabled);
        bright.push(bloom.map(|p| p.gpu_ms.unwrap_or(p.cpu_ms)).ok_or_else(|| anyhow::anyhow!("bloom did not run"))?);
    }
    floor.sort_by(f64::total_cmp);
    let floor_ms = percentile(&floor, 0.5);
    let full = w as u64 * h as u64;
    let plan = crate::render::plan_frame(&base, crate::render::FrameView::of_scene(&base, w, h))?;
    let mut frame: Vec<PassTiming> = vec![PassTiming {
        pass: FLOOR_PASS.into(),
        median_ms: floor_ms,
        p90_ms: percentile(&floor, 0.9),
        fetches: Some(full),
        floor_ratio: Some(1.0),
        per_fetch_ratio: Some(1.0),
    }];
    for (id, t) in crate::render::PassId::ALL.iter().zip(per_pass.iter_mut()) {
        if t.is_empty() {
            continue;
        }
        t.sort_by(f64::total_cmp);
        let median_ms = percentile(t, 0.5);
        let fetches = id.planned(&plan).fetches;
        frame.push(PassTiming {
            pass: id.name().to_string(),
            median_ms,
            p90_ms: percentile(t, 0.9),
            fetches,
            floor_ratio: fetches.map(|_| median_ms / floor_ms),
            per_fetch_ratio: fetches.map(|n| (median_ms / n as f64) / (floor_ms / full as f64)),
        });
    }
    bright.sort_by(f64::total_cmp);
    let bright_ms = percentile(&bright, 0.5);
    frame.push(PassTiming {
        pass: BRIGHT_PASS.into(),
        median_ms: bright_ms,
        p90_ms: percentile(&bright, 0.9),
        fetches: Some(full),
        floor_ratio: Some(bright_ms / floor_ms),
        per_fetch_ratio: Some(bright_ms / floor_ms),
    });

    // Bloom.
    let bloom_scene = |method, resolution, passes, levels| {
        let mut scene = base.clone();
        scene.desc.post.shafts.enabled = false;
        let b = &mut scene.desc.post.bloom;
        b.enabled = true;
        b.method = method;
        b.resolution = resolution;
        b.blur_passes = passes;
        b.levels = levels;
        scene
    };
    let levels = base.desc.post.bloom.levels;
    let mut bloom_settings = Vec::new();
    for method in [BloomMethod::Gaussian, BloomMethod::Pyramid] {
        for &resolution in resolutions {
            for &passes in if method == BloomMethod::Gaussian { pass_counts } else { &[0u32][..] } {
                bloom_settings.push((method, resolution, passes, bloom_scene(method, resolution, passes, levels)));
            }
        }
    }
    step(&format!("bloom: timing {} settings, interleaved", bloom_settings.len()));
    let scenes: Vec<&Scene> = bloom_settings.iter().map(|s| &s.3).collect();
    let times = time_interleaved(&mut r, &scenes, w, h, frames, "bloom")?;
    for ((method, resolution, passes, scene), (median, p90)) in bloom_settings.into_iter().zip(times) {
        let b = scene.desc.post.bloom.clone();
        let setting = match method {
            BloomMethod::Gaussian => format!("gaussian, {resolution:?}, {passes} passes").to_lowercase(),
            BloomMethod::Pyramid => format!("pyramid, {resolution:?}, {levels} levels").to_lowercase(),
        };
        step(&format!("bloom {setting}"));
        let frame = r.render(&scene, w, h)?;
        let gpu = bloom_result(&r, &frame, &b, w, h)?;
        let (reference, name) = match method {
            BloomMethod::Gaussian => {
                let hdr = read(&r, &frame, "scene_hdr")?;
                let bright = bright_pass(&hdr, b.threshold as f64, b.knee as f64);
                let sigma = crate::settings::bloom::gaussian_sigma_texels(passes) * resolution.divisor() as f64;
                (gaussian_blur(&bright, w, h, sigma), format!("f64 Gaussian, σ = {sigma:.2} px"))
            }
            BloomMethod::Pyramid => {
                let extra = resolution.divisor().trailing_zeros();
                let full = bloom_scene(method, Resolution::Full, 0, levels + extra);
                let f = r.render(&full, w, h)?;
                let reference = bloom_result(&r, &f, &full.desc.post.bloom, w, h)?;
                let name = format!("full-resolution pyramid, {} levels", levels + extra);
                (reference, if extra == 0 { format!("{name} (this setting itself)") } else { name })
            }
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
            pareto: false,
        });
    }

    // Sun shafts.
    let shaft_scene = |samples: u32, resolution: Resolution| {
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
    };
    step(&format!("shafts: timing {} settings, interleaved", shaft_settings.len()));
    let scenes: Vec<Scene> = shaft_settings.iter().map(|s| shaft_scene(s.1, s.2)).collect();
    let times = time_interleaved(&mut r, &scenes.iter().collect::<Vec<_>>(), w, h, frames, "shafts")?;
    let mut references: Vec<(Resolution, Vec<[f64; 3]>)> = Vec::new();
    for (((knob, samples, resolution, against), scene), (median, p90)) in
        shaft_settings.into_iter().zip(&scenes).zip(times)
    {
        if !references.iter().any(|(r, _)| *r == against) {
            step(&format!("shafts reference: 4096 samples, {against:?}").to_lowercase());
            let frame = r.render(&shaft_scene(4096, against), w, h)?;
            references.push((against, upsample(&read(&r, &frame, "shafts")?, w, h)));
        }
        let reference = &references.iter().find(|(r, _)| *r == against).expect("computed above").1;
        let setting = format!("{samples} samples, {resolution:?}").to_lowercase();
        step(&format!("shafts {setting}"));
        let frame = r.render(scene, w, h)?;
        let gpu = upsample(&read(&r, &frame, "shafts")?, w, h);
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
            pareto: false,
        });
    }

    // The lighting knobs, against the f64 ray tracer.
    rows.extend(lighting::run(&mut r, w, h, frames, args.quick, &progress)?);
    rows.extend(textures::run(&mut r, w, h, frames, &progress)?);
    rows.extend(environment::run(&mut r, w, h, frames, args.quick, &progress)?);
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
        wall_s: started.elapsed().as_secs_f64(),
    };
    std::fs::create_dir_all(&args.out)?;
    crate::atomic_file::write(&args.out.join("report.json"), serde_json::to_string_pretty(&report)?)?;
    crate::atomic_file::write(&args.out.join("report.md"), markdown(&report))?;
    plot::speed_vs_error(&report, &args.out.join("speed_vs_error.png"))?;
    eprintln!("bench: wrote report.md, report.json and speed_vs_error.png in {}", args.out.display());
    Ok(report)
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
    for row in r.rows.iter().filter(|row| row.flip_mean.is_none()) {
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
