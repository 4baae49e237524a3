//! `kiln bench --hard-cases`: the numerically hard inputs of the stability suite (extreme
//! exposure, a 1e7 W/sr emitter, spot cones and suns at their limits, NaN and Inf injected, environment maps with a sun texel,
//! non-finite texels or a torn file, a glTF model's overrides at their extremes), each rendered
//! with every pass enabled. Every readable target is checked for NaN and Inf, and the lighting
//! target is measured against the f64 reference where the reference can trace the scene.

use serde::Serialize;

use super::{BenchConfig, read, stored_as_scene_hdr};
use crate::render::{Frame, GpuContext, Renderer};
use crate::scene::Scene;
use crate::shaders::ShaderLibrary;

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

/// Texels written into the lighting target before the post chain: (pixel, value).
type Injection = Vec<([u32; 2], [f32; 4])>;

/// A case to render: its name, its scene, and what is injected into its lighting target.
type Case = (&'static str, Scene, Injection);

/// `kiln bench --hard-cases`: the numerically hard inputs of the stability suite, each rendered
/// with every pass enabled; all non-finite counts must be 0.
pub fn run_hard_cases(args: &BenchConfig, shaders: ShaderLibrary) -> anyhow::Result<Vec<HardCase>> {
    let (w, h) = if args.quick { (96, 64) } else { (256, 192) };
    let mut r = Renderer::new(GpuContext::new_headless()?, shaders)?;
    let hard = super::builtin_scene("assets/scenes/hard_cases.toml")?;
    let mut cases = scene_cases(&hard, w, h)?;
    cases.extend(light_cases(&hard)?);
    // The maps are read when a case renders: the folder lives until every case has.
    let maps = HardMaps { dir: tempfile::tempdir()? };
    cases.extend(environment_cases(&hard, &maps)?);
    cases.push(torn_map_case(&mut r, &hard, &maps, w, h)?);
    cases.push(gltf_extremes_case(&hard)?);
    let mut out = Vec::new();
    for case in cases {
        out.push(measure(&mut r, case, w, h)?);
    }
    write_report(args, &r, &out, w, h)?;
    anyhow::ensure!(
        out.iter().all(|c| c.nonfinite_texels == 0),
        "non-finite texels in a hard case; see {}",
        args.out.join("hard_cases.md").display()
    );
    Ok(out)
}

/// `s` again, with the `--set` overrides `keys`.
fn with_overrides(s: &Scene, keys: &[&str]) -> anyhow::Result<Scene> {
    let ov: Vec<crate::toml_doc::Override> =
        keys.iter().map(|k| k.parse().map_err(anyhow::Error::msg)).collect::<Result<_, _>>()?;
    let text = toml::to_string(&s.desc)?;
    Ok(Scene::from_text(s.source.clone(), &text, &ov)?)
}

/// The hard scene and its variants: bloom methods, MSAA, extreme exposures and formats, every
/// BRDF model, injected NaN, Inf and a firefly, and the debug views of degenerate directions.
fn scene_cases(hard: &Scene, w: u32, h: u32) -> anyhow::Result<Vec<Case>> {
    let set = with_overrides;
    Ok(vec![
        (
            "roughness 0 mirror, light on the floor, grazing light, 1e7 W/sr emitter; pyramid bloom",
            hard.clone(),
            vec![],
        ),
        ("the same with Gaussian bloom", set(hard, &["post.bloom.method=gaussian"])?, vec![]),
        ("the same with 4× MSAA", set(hard, &["render.msaa=4"])?, vec![]),
        ("exposure +20 EV", set(hard, &["post.exposure_ev=20"])?, vec![]),
        ("exposure −20 EV", set(hard, &["post.exposure_ev=-20"])?, vec![]),
        (
            "exposure −20 EV, rgba32_float lighting target",
            set(hard, &["post.exposure_ev=-20", "render.hdr_format=rgba32_float"])?,
            vec![],
        ),
        ("every BRDF model: seed", set(hard, &["render.brdf=seed"])?, vec![]),
        ("every BRDF model: ue4", set(hard, &["render.brdf=ue4"])?, vec![]),
        ("every BRDF model: fast", set(hard, &["render.brdf=fast"])?, vec![]),
        (
            "NaN and Inf texels injected before the post chain",
            hard.clone(),
            vec![([w / 3, h / 3], [f32::NAN; 4]), ([w / 2, h / 2], [f32::INFINITY; 4])],
        ),
        ("a 1e4 firefly injected", hard.clone(), vec![([w / 4, h / 4], [1e4, 1e4, 1e4, 1.0])]),
        // Degenerate directions (a light at the surface, roughness 0, the tangent of a sphere's
        // pole) must stay finite in the views that store them, and the split lobes with a 1e7
        // light in view.
        ("debug view: normal_shading", set(hard, &["render.debug_view=normal_shading"])?, vec![]),
        ("debug view: tangent", set(hard, &["render.debug_view=tangent"])?, vec![]),
        ("debug view: specular_only", set(hard, &["render.debug_view=specular_only"])?, vec![]),
        (
            "debug view: diffuse_only, +20 EV",
            set(hard, &["render.debug_view=diffuse_only", "post.exposure_ev=20"])?,
            vec![],
        ),
    ])
}

/// The hard scene's objects under one light at the edge of what a kind takes: spot cones of
/// 0.1° (which KHR's 1e-4 floor on cos θi − cos θo keeps from ever reaching full intensity) and
/// 90°, a hard-edged cone (inner = outer), and a sun straight down and exactly at the horizon;
/// then shadow maps at theirs: a sun 5° above the horizon, one straight down, a point light
/// inside the sphere and one on the floor, a 0.1° spot, and a map of one texel.
fn light_cases(hard: &Scene) -> anyhow::Result<Vec<Case>> {
    use crate::scene::LightDesc;
    let lit = |light: LightDesc| -> anyhow::Result<Scene> {
        let mut desc = hard.desc.clone();
        desc.lights = vec![light];
        // A little ambient light, so that what a narrow cone leaves dark still has a reference
        // value to err from.
        desc.environment.ambient = [0.05; 3];
        Ok(Scene::from_text(hard.source.clone(), &toml::to_string(&desc)?, &[])?)
    };
    let spot = |inner: f32, outer: f32| LightDesc {
        intensity: 20.0,
        inner_cone_deg: Some(inner),
        outer_cone_deg: Some(outer),
        ..LightDesc::spot([0.3, 2.0, 0.5], [0.0, -1.0, 0.0])
    };
    let sun = |direction: [f32; 3]| LightDesc { intensity: 3.0, ..LightDesc::directional(direction) };
    let shadowing = |light: LightDesc| LightDesc { shadows: true, ..light };
    // 5° above the horizon: the slope term of the bias at its cap, where acne starts.
    let (s5, c5) = 5f32.to_radians().sin_cos();
    let grazing = [c5, -s5, 0.0];
    let mut one_texel = lit(shadowing(sun([0.3, -1.0, 0.2])))?;
    one_texel.desc.render.shadows.map_size = 1;
    Ok(vec![
        ("spot light, a 0.1° cone", lit(spot(0.0, 0.1))?, vec![]),
        ("spot light, a 90° cone", lit(spot(0.0, 90.0))?, vec![]),
        ("spot light, inner = outer (a hard edge)", lit(spot(20.0, 20.0))?, vec![]),
        ("sun straight down", lit(sun([0.0, -1.0, 0.0]))?, vec![]),
        ("sun exactly at the horizon", lit(sun([1.0, 0.0, 0.0]))?, vec![]),
        ("shadowing sun 5° above the horizon (acne)", lit(shadowing(sun(grazing)))?, vec![]),
        ("shadowing sun straight down", lit(shadowing(sun([0.0, -1.0, 0.0])))?, vec![]),
        ("shadowing point light inside the sphere", lit(shadowing(LightDesc::point([0.0, 0.0, 0.0])))?, vec![]),
        ("shadowing point light exactly on the floor", lit(shadowing(LightDesc::point([1.2, -1.0, 0.0])))?, vec![]),
        ("shadowing spot light, a 0.1° cone", lit(shadowing(spot(0.0, 0.1)))?, vec![]),
        ("shadowing sun, a 1×1 shadow map", one_texel, vec![]),
    ])
}

/// The folder of the environment maps written for this run, hard to bake and light with.
struct HardMaps {
    dir: tempfile::TempDir,
}

impl HardMaps {
    /// Where map `name` goes, as a scene names it.
    fn path(&self, name: &str) -> String {
        self.dir.path().join(name).display().to_string().replace('\\', "/")
    }

    /// Writes a `w`×`h` EXR map `name` of `texel(x, y)`; its path.
    fn write(&self, name: &str, w: u32, h: u32, texel: &dyn Fn(u32, u32) -> [f32; 3]) -> anyhow::Result<String> {
        let data: Vec<f32> = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).flat_map(|(x, y)| texel(x, y)).collect();
        let img = image::Rgb32FImage::from_raw(w, h, data).ok_or_else(|| anyhow::anyhow!("map size"))?;
        let bytes = {
            let mut c = std::io::Cursor::new(Vec::new());
            img.write_to(&mut c, image::ImageFormat::OpenExr)?;
            c.into_inner()
        };
        crate::atomic_file::write(std::path::Path::new(&self.path(name)), bytes)?;
        Ok(self.path(name))
    }
}

/// The hard scene lit by `map`, with the overrides `extra`.
fn with_map(hard: &Scene, map: &str, extra: &[&str]) -> anyhow::Result<Scene> {
    let mut keys = vec![format!("environment.map=\"{map}\"")];
    keys.extend(extra.iter().map(|k| k.to_string()));
    let keys: Vec<&str> = keys.iter().map(String::as_str).collect();
    with_overrides(hard, &keys)
}

/// Maps with a 1e5 sun texel, with NaN and ±Inf texels, of one texel, and 8-bit sRGB.
fn environment_cases(hard: &Scene, maps: &HardMaps) -> anyhow::Result<Vec<Case>> {
    let sun = maps.write("sun.exr", 64, 32, &|x, y| if (x, y) == (40, 12) { [1e5; 3] } else { [0.3, 0.35, 0.4] })?;
    let broken = maps.write("nonfinite.exr", 64, 32, &|x, y| match (x, y) {
        (5, 5) => [f32::NAN, 1.0, 1.0],
        (6, 5) => [f32::INFINITY, 1.0, 1.0],
        (7, 5) => [f32::NEG_INFINITY, 1.0, 1.0],
        _ => [0.3, 0.35, 0.4],
    })?;
    let one = maps.write("one.exr", 1, 1, &|_, _| [0.6, 0.5, 0.4])?;
    let ldr = maps.path("ldr.png");
    let ldr_image = image::RgbImage::from_fn(64, 32, |x, y| image::Rgb([(x * 4) as u8, (y * 8) as u8, 200]));
    crate::atomic_file::write_with(std::path::Path::new(&ldr), |out| {
        ldr_image.write_with_encoder(image::codecs::png::PngEncoder::new(out)).map_err(std::io::Error::other)
    })?;
    Ok(vec![
        ("environment: a 1e5 sun texel in the map", with_map(hard, &sun, &[])?, vec![]),
        ("environment: NaN and ±Inf texels in the map", with_map(hard, &broken, &[])?, vec![]),
        ("environment: a 1×1 map", with_map(hard, &one, &[])?, vec![]),
        ("environment: an 8-bit sRGB map", with_map(hard, &ldr, &[])?, vec![]),
        (
            "environment: the sun map seen at grazing view, convolved irradiance",
            with_map(
                hard,
                &sun,
                &[
                    "camera.position=[0.0, -0.95, 4.0]",
                    "camera.target=[0.0, -1.0, -4.0]",
                    "render.irradiance=convolution",
                ],
            )?,
            vec![],
        ),
    ])
}

/// A map caught mid-write (half its bytes): the frame fails with the file named, renders
/// nothing, and the whole map renders once it is back (the case measures that frame).
fn torn_map_case(r: &mut Renderer, hard: &Scene, maps: &HardMaps, w: u32, h: u32) -> anyhow::Result<Case> {
    let torn = maps.write("torn.exr", 64, 32, &|_, y| [0.2 + y as f32 * 0.01; 3])?;
    let whole = std::fs::read(&torn)?;
    crate::atomic_file::write(std::path::Path::new(&torn), &whole[..whole.len() / 2])?;
    let torn_scene = with_map(hard, &torn, &[])?;
    match r.render(&torn_scene, w, h) {
        Err(e) if e.to_string().contains("torn.exr") => eprintln!("bench: hard case: a torn map fails clearly: {e}"),
        Err(e) => anyhow::bail!("a torn map failed without naming its file: {e}"),
        Ok(_) => anyhow::bail!("a torn map rendered"),
    }
    crate::atomic_file::write(std::path::Path::new(&torn), &whole)?;
    r.invalidate_file(std::path::Path::new(&torn));
    Ok(("environment: a map rewritten mid-write (failed clearly, then rendered whole)", torn_scene, vec![]))
}

/// A real model's materials overridden to their extremes: a mirror metal with 1e6 emission and
/// a normal map at 10× on a mesh that has neither UVs nor tangents, its UVs scaled 1e4 and
/// turned 1000 rad; beside it a fully transparent blended, double-sided copy.
fn gltf_extremes_case(hard: &Scene) -> anyhow::Result<Case> {
    let extremes = format!(
        "{}\n[[objects]]\nmesh = \"builtin:assets/models/bunny.glb\"\ntranslation = [-1.1, -1.0, 0.8]\nscale = 0.7\n\
         [objects.materials.glazed_ceramic]\nroughness = 0.0\nmetallic = 1.0\nemissive = [1e6, 1e6, 1e6]\n\
         normal_map = \"builtin:assets/textures/tiles_normal.png\"\nnormal_scale = 10.0\n\
         uv_scale = [1e4, 1e4]\nuv_rotation = 1000.0\n\
         [[objects]]\nmesh = \"builtin:assets/models/bunny.glb\"\ntranslation = [1.1, -1.0, 0.8]\nscale = 0.7\n\
         [objects.materials.glazed_ceramic]\nalpha_mode = \"blend\"\nalpha = 0.0\ndouble_sided = true\n",
        toml::to_string(&hard.desc)?
    );
    Ok((
        "glTF overrides at their extremes: mirror metal, 1e6 emission, normal map ×10 without UVs, UV scale 1e4; alpha 0 blended",
        Scene::from_text(hard.source.clone(), &extremes, &[])?,
        vec![],
    ))
}

/// Renders one case and checks every readable target of its frame.
fn measure(r: &mut Renderer, (name, scene, inject): Case, w: u32, h: u32) -> anyhow::Result<HardCase> {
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
        let (rmse, max_abs) = hard_case_error(r, &f, &scene, &inject)?;
        (Some(rmse), Some(max_abs))
    };
    Ok(HardCase {
        case: name.to_string(),
        targets,
        nonfinite_texels,
        max_scene_hdr,
        rel_rmse,
        max_abs_error,
        no_reference: no_reference.map(str::to_string),
    })
}

/// hard_cases.md (the table) and hard_cases.json (every case) in `args.out`.
fn write_report(args: &BenchConfig, r: &Renderer, out: &[HardCase], w: u32, h: u32) -> anyhow::Result<()> {
    let mut md = format!(
        "Hard cases rendered by `kiln bench --hard-cases` on {} at {w}×{h}, every pass enabled. The error is \
         the pre-exposed lighting target against the f64 reference of the same scene and BRDF model, clamped \
         as the target stores it, over the pixels no silhouette crosses.\n\n\
         | case | targets checked | non-finite texels | max scene_hdr | rel. RMSE | max abs error |\n\
         | --- | ---: | ---: | ---: | ---: | ---: |\n",
        r.context().adapter_description()
    );
    for c in out {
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
    Ok(())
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
