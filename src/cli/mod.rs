//! The command line: `kiln` opens the workbench, `kiln render` renders headless.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

use crate::render::{GpuContext, Renderer};
use crate::scene::Scene;
use crate::shaders::ShaderLibrary;
use crate::toml_doc::Override;

#[derive(Debug, Parser)]
#[command(name = "kiln", version, about = "A workbench for real-time PBR materials and WGSL shaders")]
pub struct Cli {
    /// Read shaders from this folder instead of ./shaders or the embedded copies.
    #[arg(long, global = true)]
    pub shaders: Option<PathBuf>,
    /// Hot reload: quiet time after the last file event before a change is applied, ms.
    #[arg(long, global = true, default_value_t = crate::shaders::watcher::DEFAULT_DEBOUNCE.as_millis() as u64)]
    pub debounce_ms: u64,
    /// The most CPU memory one input file may need (a glTF's accessors, a map's decode and mip
    /// chain); a file over it is refused with its estimate. `4GiB`, `512MiB`, or bytes.
    #[arg(long, global = true, value_name = "SIZE", default_value = "4GiB", value_parser = crate::limits::parse_size)]
    pub memory_limit: u64,
    /// The most GPU memory a frame's targets may take together; a larger frame is refused before
    /// anything is allocated.
    #[arg(long, global = true, value_name = "SIZE", default_value = "4GiB", value_parser = crate::limits::parse_size)]
    pub gpu_budget: u64,
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Scene to open in the workbench (default: the built-in default scene).
    pub scene: Option<PathBuf>,
    /// Scene to open in the workbench, as an option (same as the positional SCENE).
    #[arg(long = "scene", value_name = "SCENE", conflicts_with = "scene")]
    pub scene_flag: Option<PathBuf>,
    /// Close the workbench after this many frames showing the rendered viewport (scripts, CI).
    #[arg(long, alias = "smoke-frames", value_name = "N")]
    pub exit_after_frames: Option<u32>,
    /// Save a PNG screenshot of the whole window, then close: after --exit-after-frames frames,
    /// or after 3 when that is not given.
    #[arg(long, value_name = "PNG")]
    pub screenshot: Option<PathBuf>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene without a window and write the reference-render bundle.
    Render(RenderArgs),
    /// Measure the cost of each post-effect setting next to its error against a reference.
    Bench(BenchArgs),
    /// Validate shaders and print diagnostics as file:line:col: error: message (exit 1 on error).
    Check(CheckArgs),
    /// Render like `kiln render`, then render again on every change to a shader, material or map.
    Watch(WatchArgs),
    /// Write a commented starting file for a shader of your own, which renders as soon as it is
    /// saved: `kiln new pass NAME` writes NAME.wgsl, a post pass; `kiln new material NAME` a
    /// user material.
    New(NewArgs),
    /// Merge the indexes of a sharded sweep into index.json and draw its contact sheet.
    Sheet(SheetArgs),
    /// List every GPU adapter and backend this machine offers: the features and limits Kiln
    /// uses, and what Kiln refuses there and why.
    Info(InfoArgs),
    /// Compare two render bundles (or two EXR/PNG files), B against A: relative RMSE, max abs
    /// error, mean ratio, FLIP and non-finite texels per file. Exit 1 when a threshold is
    /// exceeded, 2 on bad input.
    Diff(DiffArgs),
    /// Write a glTF object of a scene as a .glb or .gltf with the scene's overrides of its
    /// materials applied (everything else of the model carried over unchanged).
    ExportModel(ExportModelArgs),
}

#[derive(Debug, Clone, clap::Args)]
pub struct ExportModelArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// The object: its index in `objects`, or its name.
    pub object: String,
    /// The model to write: a .glb, or a .gltf (its buffers and images are written beside it).
    #[arg(long, short)]
    pub out: PathBuf,
    /// Override any scene key first, e.g. --set 'objects[0].materials."red".roughness=0.3'.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<Override>,
    /// Write over the model the object is read from, when `--out` names it (refused otherwise).
    #[arg(long)]
    pub force: bool,
}

/// `kiln export-model`.
pub fn export_model(args: &ExportModelArgs) -> anyhow::Result<()> {
    use crate::export::model::SourceFile;
    let ExportModelArgs { scene, object, out, set, force } = args;
    let scene = Scene::load(Some(scene), set)?;
    let index = crate::export::model::find_object(&scene, object)?;
    let source = if *force { SourceFile::WriteOver } else { SourceFile::Refuse };
    let written = crate::export::model::export_model_with(&scene, index, out, source)?;
    let changed = written.materials.len();
    eprintln!(
        "wrote {} ({changed} material{} changed){}",
        out.display(),
        if changed == 1 { "" } else { "s" },
        if written.files.len() > 1 {
            format!(" and {} files beside it", written.files.len() - 1)
        } else {
            String::new()
        }
    );
    Ok(())
}

#[derive(Debug, Clone, clap::Args)]
pub struct DiffArgs {
    /// The reference: a bundle folder written by `kiln render`, or an image file.
    pub a: PathBuf,
    /// The image under test: a bundle folder, or an image file.
    pub b: PathBuf,
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write each file's difference map (|B − A|, EXR, and PNG scaled to its own maximum) and
    /// FLIP map (EXR, and PNG in FLIP's magma colours) into this folder.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Exit 1 when any file's FLIP mean exceeds this.
    #[arg(long, value_name = "X")]
    pub max_flip: Option<f64>,
    /// Exit 1 when any file's relative RMSE exceeds this.
    #[arg(long, value_name = "X")]
    pub max_rel_rmse: Option<f64>,
}

/// `kiln diff`'s exit codes.
pub const DIFF_EXCEEDED: u8 = 1;
pub const DIFF_BAD_INPUT: u8 = 2;

/// `kiln diff`: the table (or JSON), the maps, and the exit code of the thresholds.
pub fn diff(args: &DiffArgs) -> std::process::ExitCode {
    match diff_inner(args) {
        Ok(exceeded) if exceeded.is_empty() => std::process::ExitCode::SUCCESS,
        Ok(exceeded) => {
            for e in &exceeded {
                eprintln!("exceeded: {e}");
            }
            std::process::ExitCode::from(DIFF_EXCEEDED)
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::from(DIFF_BAD_INPUT)
        }
    }
}

fn diff_inner(args: &DiffArgs) -> anyhow::Result<Vec<String>> {
    use crate::compare;
    let DiffArgs { a, b, json, out, max_flip, max_rel_rmse } = args;
    for (flag, v) in [("--max-flip", max_flip), ("--max-rel-rmse", max_rel_rmse)] {
        if let Some(v) = v
            && !(v.is_finite() && *v >= 0.0)
        {
            anyhow::bail!("{flag} {v}: a threshold is a finite number, 0 or more");
        }
    }
    for p in [a, b] {
        if !p.exists() {
            anyhow::bail!("{}: no such file or folder", p.display());
        }
    }
    let (files, maps) = compare::diff_paths(a, b, out.is_some())?;
    if !files.iter().any(|f| f.metrics.is_some()) {
        anyhow::bail!("{} and {} have no image file in common", a.display(), b.display());
    }
    let mut exceeded = Vec::new();
    let thresholds = max_flip.is_some() || max_rel_rmse.is_some();
    for f in &files {
        // Under a threshold, a file the candidate lacks is no pass.
        if let (true, Some(side)) = (thresholds, f.missing_in) {
            exceeded.push(format!("{}: missing in {side}", f.file));
        }
        let Some(m) = &f.metrics else { continue };
        if let Some(x) = max_flip
            && !(m.flip_mean <= *x)
        {
            exceeded.push(format!("{}: FLIP {:.6} > --max-flip {x}", f.file, m.flip_mean));
        }
        if let Some(x) = max_rel_rmse
            && !(m.rel_rmse <= *x)
        {
            exceeded.push(format!("{}: relative RMSE {:.6} > --max-rel-rmse {x}", f.file, m.rel_rmse));
        }
    }
    if let Some(dir) = out {
        std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
        for m in &maps {
            let stem = m.file.trim_end_matches(".exr").trim_end_matches(".png").replace('/', "_");
            let stem = if m.file.ends_with(".png") { format!("{stem}_png") } else { stem };
            crate::export::write_exr(&dir.join(format!("{stem}.diff.exr")), &m.difference)?;
            let peak = m
                .difference
                .texels
                .iter()
                .flat_map(|t| t[..3].iter().copied())
                .filter(|v| v.is_finite())
                .fold(0.0f32, f32::max);
            let scale = if peak > 0.0 { 1.0 / peak } else { 1.0 };
            let scaled = crate::image_f32::ImageF32 {
                width: m.difference.width,
                height: m.difference.height,
                texels: m.difference.texels.iter().map(|t| [t[0] * scale, t[1] * scale, t[2] * scale, 1.0]).collect(),
            };
            crate::export::write_png(&dir.join(format!("{stem}.diff.png")), &scaled)?;
            crate::export::write_exr(&dir.join(format!("{stem}.flip.exr")), &m.flip.to_image())?;
            crate::export::write_png_rgba8(&dir.join(format!("{stem}.flip.png")), &m.flip.magma())?;
        }
    }
    use std::fmt::Write as _;
    let mut text = String::new();
    if *json {
        let value = serde_json::json!({
            "a": a, "b": b,
            "relative_epsilon": compare::RELATIVE_EPSILON,
            "files": files,
            "max_flip": max_flip, "max_rel_rmse": max_rel_rmse,
            "exceeded": exceeded,
        });
        writeln!(text, "{}", serde_json::to_string_pretty(&value)?)?;
    } else {
        writeln!(text, "B: {}\nA (the reference): {}", b.display(), a.display())?;
        writeln!(
            text,
            "{:<40} {:>11} {:>11} {:>11} {:>9} {:>13}",
            "file", "rel RMSE", "max abs", "mean ratio", "FLIP", "non-finite A/B"
        )?;
        for f in &files {
            match (&f.metrics, f.missing_in) {
                (Some(m), _) => writeln!(
                    text,
                    "{:<40} {:>11.3e} {:>11.3e} {:>11.6} {:>9.5} {:>13}",
                    f.file,
                    m.rel_rmse,
                    m.max_abs,
                    m.mean_ratio,
                    m.flip_mean,
                    format!("{}/{}", m.nonfinite_a, m.nonfinite_b)
                )?,
                (None, Some(side)) => writeln!(text, "{:<40} missing in {side}", f.file)?,
                (None, None) => {}
            }
        }
        if let Some(f) = files.iter().find(|f| f.metrics.is_some() && f.file.ends_with(".exr")) {
            writeln!(text, "FLIP of linear files: on {}", f.flip_on)?;
        }
    }
    // A closed pipe (`kiln diff … | head`) is not an error of the comparison.
    let _ = std::io::Write::write_all(&mut std::io::stdout().lock(), text.as_bytes());
    Ok(exceeded)
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum NewKind {
    /// A post pass for `[[post.passes]]`.
    Pass,
    /// A user material, for a material file's `shader`.
    Material,
}

#[derive(Debug, Clone, clap::Args)]
pub struct NewArgs {
    pub kind: NewKind,
    /// The name (letters, digits and `_`; the file is NAME.wgsl), or a path such as
    /// `shaders/user/glow.wgsl`, whose stem is the name, as `cargo new` takes one.
    pub name: String,
    /// The folder to write into (default: `shaders/user` when it exists, else the working
    /// directory).
    #[arg(long)]
    pub dir: Option<PathBuf>,
}

/// The template of `kiln new pass`.
pub const POST_PASS_TEMPLATE: &str = include_str!("../../assets/templates/post_pass.wgsl");
/// The template of `kiln new material`.
pub const MATERIAL_TEMPLATE: &str = include_str!("../../assets/templates/material.wgsl");

/// `kiln new`: writes the template, never over an existing file.
pub fn new_file(args: &NewArgs) -> anyhow::Result<()> {
    let (path, name) = new_file_path(&args.name, args.dir.as_deref())?;
    // As `cargo new`: the folders of a path are made.
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| anyhow::anyhow!("{}: {e}", parent.display()))?;
    }
    if path.exists() {
        anyhow::bail!("{}: already exists; Kiln does not overwrite it", path.display());
    }
    let (template, usage) = match args.kind {
        NewKind::Pass => (
            POST_PASS_TEMPLATE,
            format!(
                "add it to a scene (the path is relative to the scene file):\n\n[[post.passes]]\nshader = \"{}\"",
                path.display()
            ),
        ),
        NewKind::Material => (
            MATERIAL_TEMPLATE,
            format!(
                "name it in a material file (the path is relative to that file):\n\nshader = \"{}\"",
                path.display()
            ),
        ),
    };
    let text = template.replace("{name}", &name).replace("{path}", &path.display().to_string());
    crate::atomic_file::write(&path, text)?;
    println!("wrote {}; {usage}", path.display());
    Ok(())
}

/// Where `kiln new NAME_OR_PATH [--dir DIR]` writes, and the name: a bare name goes into `DIR`
/// (default: `shaders/user` when it exists, else the working folder) as `NAME.wgsl`; a path
/// (with a folder, or ending in `.wgsl`) is the file itself, under `DIR` when one is given, and
/// its stem is the name. Either way the name is letters, digits and `_`.
pub fn new_file_path(arg: &str, dir: Option<&std::path::Path>) -> anyhow::Result<(PathBuf, String)> {
    let given = std::path::Path::new(arg);
    let is_path = given.components().count() > 1 || given.extension().is_some_and(|e| e == "wgsl");
    let name = if is_path {
        given.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
    } else {
        arg.to_string()
    };
    if !crate::settings::user_pass::is_identifier(&name) {
        anyhow::bail!("`{name}` (from `{arg}`): a name is letters, digits and `_`, not starting with a digit");
    }
    let path = if is_path {
        let file = given.with_extension("wgsl");
        match dir {
            Some(d) => d.join(file),
            None => file,
        }
    } else {
        let dir = dir.map(PathBuf::from).unwrap_or_else(|| {
            let user = PathBuf::from("shaders/user");
            if user.is_dir() { user } else { PathBuf::from(".") }
        });
        dir.join(format!("{name}.wgsl"))
    };
    Ok((path, name))
}

#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// Output folder for report.md and report.json.
    #[arg(long, default_value = "bench")]
    pub out: PathBuf,
    /// Frame size in pixels, WxH.
    #[arg(long, default_value = "1280x720", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Timed frames per setting (after one warm-up frame).
    #[arg(long, default_value_t = 20)]
    pub frames: u32,
    /// A reduced run for CI: small frames, two timed frames, fewer settings.
    #[arg(long)]
    pub quick: bool,
    /// Render every hard case of the stability suite and count non-finite texels per target.
    #[arg(long)]
    pub hard_cases: bool,
    /// Redraw report.md and speed_vs_error.png from the report.json already in `--out`, without
    /// measuring anything.
    #[arg(long)]
    pub replot: bool,
    /// Measure hot-reload latency instead: write → watcher → rebuild → first frame, over many
    /// edits of a shader at 640×360.
    #[arg(long)]
    pub reload: bool,
    /// Run a long hot-reload session instead (1000 material, shader and broken-shader edits; 60
    /// with --quick), then the workbench under 1000 parameter edits and 100 scene reloads (60 and
    /// 6), and report resident memory and wgpu's live objects of each.
    #[arg(long)]
    pub soak: bool,
}

impl BenchArgs {
    pub fn config(&self) -> crate::bench::BenchConfig {
        let BenchArgs { out, size, frames, quick, hard_cases: _, replot: _, reload: _, soak: _ } = self;
        crate::bench::BenchConfig { out: out.clone(), size: *size, frames: *frames, quick: *quick }
    }
}

/// `kiln bench`: which measurement the flags ask for.
pub fn bench(args: &BenchArgs, shaders: Option<&PathBuf>) -> anyhow::Result<()> {
    let config = args.config();
    let library = || ShaderLibrary::from_dir_or_cwd(shaders.map(PathBuf::as_path));
    if args.replot {
        crate::bench::replot(&config)?;
    } else if args.hard_cases {
        crate::bench::run_hard_cases(&config, library())?;
    } else if args.soak {
        crate::bench::soak::run_soak(&config, if args.quick { 60 } else { 1000 })?;
        let workbench = crate::app::soak::run(if args.quick { 60 } else { 1000 })?;
        let md = crate::app::soak::markdown(&workbench);
        crate::atomic_file::write(&config.out.join("workbench_soak.md"), &md)?;
        crate::atomic_file::write(&config.out.join("workbench_soak.json"), serde_json::to_string_pretty(&workbench)?)?;
        println!("{md}");
    } else if args.reload {
        crate::bench::run_reload(&config, if args.quick { 5 } else { 30 })?;
    } else {
        crate::bench::run(&config, library())?;
    }
    Ok(())
}

#[derive(Debug, clap::Args)]
pub struct WatchArgs {
    #[command(flatten)]
    pub render: RenderArgs,
    /// Stop after this many renders (for scripts and tests; default: run until interrupted).
    #[arg(long, hide = true)]
    pub max_renders: Option<u32>,
}

#[derive(Debug, clap::Args)]
pub struct InfoArgs {
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `kiln info`: every adapter, as [`crate::render::adapters::describe`] sees it.
pub fn info(args: &InfoArgs) -> anyhow::Result<()> {
    let adapters = crate::render::adapters::all();
    anyhow::ensure!(
        !adapters.is_empty(),
        "no GPU adapter found on any backend; on Linux without a GPU, `apt-get install mesa-vulkan-drivers` \
         (Vulkan) or `libegl1 libegl-mesa0 libgl1-mesa-dri` (GL)"
    );
    if args.json {
        println!("{}", serde_json::to_string_pretty(&adapters)?);
    } else {
        for a in &adapters {
            print!("{a}");
        }
    }
    Ok(())
}

#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// Files or folders to check (default: every .wgsl file of the shader folder and its
    /// `user/`). A folder is checked file by file as that: its `.wgsl` files and its `user/`,
    /// and its `.toml` files as materials or scenes by their content.
    pub paths: Vec<PathBuf>,
}

/// What `kiln check` makes of a `.toml` file: a scene when it has a scene's tables, else a
/// material.
fn is_scene_toml(text: &str) -> bool {
    const SCENE_KEYS: [&str; 6] = ["camera", "environment", "lights", "objects", "post", "render"];
    text.parse::<toml::Table>().is_ok_and(|t| t.keys().any(|k| SCENE_KEYS.contains(&k.as_str())))
}

/// The files `kiln check` checks for `paths`: a folder becomes its `.wgsl` and `.toml` files
/// and the `.wgsl` files of its `user/`, sorted; a file stays itself.
fn check_files(paths: &[PathBuf]) -> Vec<PathBuf> {
    let listed = |dir: &std::path::Path, exts: &[&str]| -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .map(|e| e.path())
                    .filter(|p| p.is_file() && p.extension().is_some_and(|x| exts.iter().any(|e| x == *e)))
                    .collect()
            })
            .unwrap_or_default();
        v.sort();
        v
    };
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            out.extend(listed(p, &["wgsl", "toml"]));
            out.extend(listed(&p.join("user"), &["wgsl"]));
        } else {
            out.push(p.clone());
        }
    }
    out
}

/// Checks one `.toml` file as a scene or a material: `Ok` says which, `Err` is the problem with
/// its file, line and key.
fn check_toml(path: &std::path::Path) -> Result<String, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    if is_scene_toml(&text) {
        let scene = crate::scene::Scene::load(Some(path), &[]).map_err(|e| e.to_string())?;
        Ok(format!("a scene with {} object(s)", scene.objects.len()))
    } else {
        let m = crate::material::load_material(&crate::assets::AssetPath::File(path.to_path_buf()))
            .map_err(|e| e.to_string())?;
        Ok(format!("a material ({})", m.name))
    }
}

/// `kiln check`: every problem once, in the form editors and pre-commit hooks parse.
pub fn check(args: &CheckArgs, shaders: Option<&PathBuf>) -> anyhow::Result<()> {
    let mut groups: Vec<(ShaderLibrary, Vec<String>)> = Vec::new();
    let mut failures = 0;
    let mut checked = 0;
    let files = check_files(&args.paths);
    let (tomls, shader_files): (Vec<PathBuf>, Vec<PathBuf>) =
        files.into_iter().partition(|p| p.extension().is_some_and(|e| e == "toml"));
    for path in &tomls {
        checked += 1;
        match check_toml(path) {
            Ok(what) => eprintln!("{}: {what}", path.display()),
            Err(e) => {
                failures += 1;
                println!("{e}");
            }
        }
    }
    if args.paths.is_empty() {
        let lib = ShaderLibrary::from_dir_or_cwd(shaders.map(PathBuf::as_path));
        let names = lib.file_names();
        groups.push((lib, names));
    } else {
        for p in &shader_files {
            let name = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let dir = p
                .parent()
                .filter(|d| !d.as_os_str().is_empty())
                .map(PathBuf::from)
                .unwrap_or_else(|| PathBuf::from("."));
            let lib = match shaders {
                Some(d) if p.parent().is_none_or(|x| x.as_os_str().is_empty()) => ShaderLibrary::with_root(d),
                _ => ShaderLibrary::with_root(dir),
            };
            groups.push((lib, vec![name]));
        }
    }
    // User shaders: the files given that are user passes, and with no paths every `.wgsl` of
    // the library folder's `user/`.
    let mut user_files: Vec<PathBuf> = Vec::new();
    if args.paths.is_empty() {
        if let Some(root) = groups[0].0.root() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(root.join("user"))
                .map(|d| {
                    d.filter_map(|e| e.ok())
                        .map(|e| e.path())
                        .filter(|p| p.extension().is_some_and(|x| x == "wgsl"))
                        .collect()
                })
                .unwrap_or_default();
            found.sort();
            user_files.extend(found);
        }
    } else {
        groups.retain(|(lib, names)| {
            let path = lib.root().map(|r| r.join(&names[0])).unwrap_or_default();
            let text = std::fs::read_to_string(&path).unwrap_or_default();
            let is_user = crate::shaders::user::is_user_post(&text) || crate::shaders::user::is_user_material(&text);
            if is_user {
                user_files.push(path);
            }
            !is_user
        });
    }
    let library = ShaderLibrary::from_dir_or_cwd(shaders.map(PathBuf::as_path));
    for path in &user_files {
        checked += 1;
        let asset = crate::assets::AssetPath::File(path.clone());
        let text = std::fs::read_to_string(path).unwrap_or_default();
        let outcome = if crate::shaders::user::is_user_material(&text) {
            crate::shaders::user::load_material(&library, &asset, &[]).map(|s| {
                let fields = s.params.as_ref().map_or(0, |p| p.fields.len());
                format!("a material with {fields} param(s)")
            })
        } else {
            crate::shaders::user::load_post(&library, &asset).map(|s| {
                let fields = s.params.as_ref().map_or(0, |p| p.fields.len());
                format!("a post pass with {fields} param(s) and {} named input(s)", s.inputs.len())
            })
        };
        match outcome {
            Ok(what) => eprintln!("{}: {what}", path.display()),
            Err(e) => {
                failures += 1;
                println!("{e}");
            }
        }
    }
    for (lib, names) in &groups {
        for name in names {
            checked += 1;
            let problems = lib.check(name);
            if problems.is_empty() {
                let shown = lib.root().map_or_else(|| PathBuf::from(name), |r| r.join(name));
                eprintln!("{}: ok", shown.display());
            }
            for e in problems {
                failures += 1;
                match (e.diagnostic(), lib.root()) {
                    (Some(d), Some(root)) => {
                        let located = crate::shaders::ShaderDiagnostic {
                            file: root.join(&d.file).display().to_string(),
                            ..d.clone()
                        };
                        println!("{located}");
                    }
                    _ => println!("{e}"),
                }
            }
        }
    }
    if failures > 0 {
        anyhow::bail!("{failures} problem(s) in {checked} file(s)");
    }
    eprintln!("{checked} file(s) ok");
    Ok(())
}

#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// Scene file, or a glTF model (.gltf/.glb) to render on its own, lit by the studio
    /// environment and framed by its bounds (default: the built-in default scene).
    pub scene: Option<PathBuf>,
    /// Output folder.
    #[arg(long, short)]
    pub out: PathBuf,
    /// Output size in pixels, WxH (default: the scene's [render] width and height).
    #[arg(long, value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Also write every intermediate target as buffers/<name>.exr.
    #[arg(long)]
    pub buffers: bool,
    /// Override any scene key, e.g. --set post.exposure_ev=1.5 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<Override>,
    /// Frame every object from this side: front, back, left, right, top, three-quarter (the
    /// default for a model). Same as --set camera.frame=true --set camera.view=VIEW.
    #[arg(long, value_name = "VIEW", value_parser = parse_camera_view)]
    pub camera: Option<crate::scene::framing::CameraView>,
    /// Render every value of a key: KEY=V1,V2,… or KEY=A..B:N (N values, both ends) or
    /// KEY=GLOB (paths, from the scene's folder). Repeatable: the cross product, one bundle per
    /// cell in OUT/<index>-<key=value,…>/, with OUT/index.json and OUT/contact_sheet.png.
    #[arg(long = "sweep", value_name = "KEY=VALUES")]
    pub sweep: Vec<String>,
    /// With --sweep: render every N-th cell starting at I (0-based), for N machines or
    /// processes; `kiln sheet OUT` merges their indexes.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// With --sweep or --turntable: the contact sheet's cell size, WxH.
    #[arg(long, default_value = "256x144", value_parser = parse_size)]
    pub cell_size: (u32, u32),
    /// Render N frames of a full turn into OUT/frame_<k>/, with OUT/turntable.png (an animated
    /// PNG) and a contact sheet.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=3600))]
    pub turntable: Option<u32>,
    /// What the turntable turns: camera (around its target), object (about its bounds'
    /// vertical axis) or environment (the map).
    #[arg(long, value_name = "WHAT", default_value = "camera", value_parser = parse_orbit)]
    pub orbit: crate::batch::TurntableOrbit,
    /// With --turntable: how long the animated PNG shows each frame, ms.
    #[arg(long, default_value_t = 100)]
    pub frame_ms: u16,
}

fn parse_orbit(s: &str) -> Result<crate::batch::TurntableOrbit, String> {
    serde_json::from_value(serde_json::Value::String(s.to_string()))
        .map_err(|_| format!("`{s}` is not camera, object or environment"))
}

/// `kiln render --turntable N`.
fn render_turntable(args: &RenderArgs, frames: u32, shaders: Option<&PathBuf>) -> anyhow::Result<()> {
    let run = crate::batch::TurntableRun {
        scene: args.scene.clone(),
        out: args.out.clone(),
        overrides: overrides(args),
        frames: frames as usize,
        orbit: args.orbit,
        buffers: args.buffers,
        cell_size: args.cell_size,
        frame_ms: args.frame_ms,
    };
    // The scene is checked before a device is made.
    Scene::load(run.scene.as_deref(), &run.overrides)?;
    let ctx = GpuContext::new_headless()?;
    let mut renderer = Renderer::new(ctx, ShaderLibrary::from_dir_or_cwd(shaders.map(PathBuf::as_path)))?;
    let bar = indicatif::ProgressBar::new(frames as u64);
    let index = crate::batch::run_turntable(&run, &mut renderer, &mut |done, _| bar.set_position(done as u64))?;
    bar.finish_and_clear();
    println!(
        "rendered {} turntable frames into {}; wrote turntable.png, index.json and contact_sheet.png",
        index.cells.len(),
        args.out.display()
    );
    Ok(())
}

#[derive(Debug, clap::Args)]
pub struct SheetArgs {
    /// A sweep's output folder.
    pub dir: PathBuf,
    /// The contact sheet's cell size, WxH.
    #[arg(long, default_value = "256x144", value_parser = parse_size)]
    pub cell_size: (u32, u32),
}

/// `kiln sheet DIR`: the shards' indexes merged into index.json, and the contact sheet.
pub fn sheet(args: &SheetArgs) -> anyhow::Result<()> {
    let index = crate::batch::merge_shards(&args.dir, args.cell_size)?;
    let failed = index.cells.iter().filter(|c| c.status != "ok").count();
    println!(
        "{} cells ({failed} failed) in {}; wrote index.json and contact_sheet.png",
        index.cells.len(),
        args.dir.display()
    );
    Ok(())
}

/// `kiln render --sweep`: every cell on one renderer.
fn render_sweep(args: &RenderArgs, shaders: Option<&PathBuf>) -> anyhow::Result<()> {
    let base = args
        .scene
        .as_ref()
        .and_then(|p| p.parent())
        .filter(|p| !p.as_os_str().is_empty())
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("."));
    let sweeps = args.sweep.iter().map(|s| crate::batch::parse_sweep(s, &base)).collect::<Result<Vec<_>, _>>()?;
    let shard = args.shard.as_deref().map(crate::batch::parse_shard).transpose()?;
    let run = crate::batch::SweepRun {
        scene: args.scene.clone(),
        out: args.out.clone(),
        overrides: overrides(args),
        sweeps,
        shard,
        buffers: args.buffers,
        cell_size: args.cell_size,
    };
    // Every value is checked before a device is made.
    crate::batch::check_sweeps(&run)?;
    let ctx = GpuContext::new_headless()?;
    let mut renderer = Renderer::new(ctx, ShaderLibrary::from_dir_or_cwd(shaders.map(PathBuf::as_path)))?;
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} cells, {per_sec}, {eta} left  {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let outcome = crate::batch::run_sweep(&run, &mut renderer, &mut |done, total, cell| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        bar.set_message(cell.to_string());
    })?;
    bar.finish_and_clear();
    let index = if shard.is_some() {
        "its shard's index (run `kiln sheet` when every shard is done)"
    } else {
        "index.json and contact_sheet.png"
    };
    println!(
        "rendered {} cells, {} already complete, {} failed, into {}; wrote {index}",
        outcome.rendered,
        outcome.already_complete,
        outcome.failed,
        args.out.display()
    );
    if outcome.failed > 0 {
        anyhow::bail!("{} cell(s) failed; see index.json", outcome.failed);
    }
    Ok(())
}

fn parse_camera_view(s: &str) -> Result<crate::scene::framing::CameraView, String> {
    let name = s.replace('-', "_");
    serde_json::from_value(serde_json::Value::String(name))
        .map_err(|_| format!("`{s}` is not a view: front, back, left, right, top or three-quarter"))
}

pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("`{s}` is not WxH"))?;
    let w: u32 = w.trim().parse().map_err(|_| format!("`{w}` is not a width in pixels"))?;
    let h: u32 = h.trim().parse().map_err(|_| format!("`{h}` is not a height in pixels"))?;
    if w == 0 || h == 0 || w > 16384 || h > 16384 {
        return Err(format!("{w}x{h} is outside 1..=16384 pixels"));
    }
    Ok((w, h))
}

fn overrides(args: &RenderArgs) -> Vec<Override> {
    let mut overrides = args.set.clone();
    if let Some(view) = args.camera {
        let name = serde_json::to_value(view).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default();
        overrides.push(Override { key: "camera.frame".into(), value: true.into() });
        overrides.push(Override { key: "camera.view".into(), value: name.into() });
    }
    if let Some((w, h)) = args.size {
        overrides.push(Override { key: "render.width".into(), value: (w as i64).into() });
        overrides.push(Override { key: "render.height".into(), value: (h as i64).into() });
    }
    overrides
}

/// `kiln watch`: the reference files follow the sources. Each diagnostic is printed once.
pub fn watch(args: &WatchArgs, shaders: Option<&PathBuf>, debounce: std::time::Duration) -> anyhow::Result<()> {
    use crate::render::live::{OnSceneFiles, SceneReaction, react_to_changes};
    use crate::shaders::watcher::FileWatcher;
    let ov = overrides(&args.render);
    let mut scene = Scene::load(args.render.scene.as_deref(), &ov)?;
    let ctx = GpuContext::new_headless()?;
    let mut renderer = Renderer::new(ctx, ShaderLibrary::from_dir_or_cwd(shaders.map(PathBuf::as_path)))?;
    let mut dirs: Vec<PathBuf> =
        renderer.shaders().root().and_then(|r| std::path::absolute(r).ok()).into_iter().collect();
    dirs.extend(scene.watch_dirs().into_iter().filter(|d| !dirs.contains(d)).collect::<Vec<_>>());
    let mut watcher = FileWatcher::new(&dirs, debounce, || {})?;
    for d in &dirs {
        println!("watching {}", d.display());
    }
    let mut renders = 0u32;
    let mut printed: Vec<String> = Vec::new();
    let render_once = |renderer: &mut Renderer, scene: &Scene| -> anyhow::Result<()> {
        let (w, h) = (scene.desc.render.width, scene.desc.render.height);
        let started = std::time::Instant::now();
        // A lost device is said once, by the renderer's log, and the frame renders on a new one.
        let frame = renderer.render_recovering(scene, w, h)?;
        crate::export::export_frame(renderer, scene, &frame, &args.render.out, args.render.buffers)?;
        for m in &frame.report.stale_maps {
            println!("warning: {}: {} (this render drew its last good texture)", m.path, m.message);
        }
        println!(
            "rendered {w}x{h} into {} in {:.0} ms",
            args.render.out.display(),
            started.elapsed().as_secs_f64() * 1e3
        );
        Ok(())
    };
    render_once(&mut renderer, &scene)?;
    renders += 1;
    while args.max_renders.is_none_or(|m| renders < m) {
        std::thread::sleep(std::time::Duration::from_millis(5));
        let changed = watcher.poll();
        if changed.is_empty() {
            continue;
        }
        for p in &changed {
            println!("changed: {}", p.display());
        }
        let path = args.render.scene.as_deref();
        let on_scene_files = OnSceneFiles::Reload { path, overrides: &ov };
        let reaction = react_to_changes(&mut renderer, &mut scene, &changed, on_scene_files);
        if let Some(report) = &reaction.files.shaders {
            for s in &report.failed {
                let line = format!("{} (pass {} keeps its last good pipeline)", s.message.trim_end(), s.pass);
                if !printed.contains(&line) {
                    println!("{line}");
                    printed.push(line);
                }
            }
            if report.failed.is_empty() {
                printed.clear();
            }
        }
        match &reaction.scene {
            SceneReaction::Reloaded { warnings } => warnings.iter().for_each(|w| println!("warning: {w}")),
            SceneReaction::KeptLastGood(e) => println!("error: {e} (the last good scene keeps rendering)"),
            SceneReaction::Unchanged | SceneReaction::ToMerge => {}
        }
        for e in &reaction.user_shader_errors {
            println!("{e} (the pass keeps its last good version)");
        }
        match render_once(&mut renderer, &scene) {
            Ok(()) => {}
            Err(e) => println!("error: {e}"),
        }
        renders += 1;
    }
    Ok(())
}

/// `kiln render`.
pub fn render(args: &RenderArgs, shaders: Option<&PathBuf>) -> anyhow::Result<()> {
    if let Some(frames) = args.turntable {
        if !args.sweep.is_empty() || args.shard.is_some() {
            anyhow::bail!("--turntable renders one turn: it takes no --sweep or --shard");
        }
        return render_turntable(args, frames, shaders);
    }
    if !args.sweep.is_empty() {
        return render_sweep(args, shaders);
    }
    if args.shard.is_some() {
        anyhow::bail!("--shard splits a sweep: give --sweep KEY=VALUES too");
    }
    let scene = Scene::load(args.scene.as_deref(), &overrides(args))?;
    if let Some(e) = scene.user_shader_errors().first() {
        anyhow::bail!("{e}");
    }
    for p in &scene.user_passes {
        for w in &p.warnings {
            eprintln!("warning: {w}");
        }
    }
    let ctx = GpuContext::new_headless()?;
    let mut renderer = Renderer::new(ctx, ShaderLibrary::from_dir_or_cwd(shaders.map(PathBuf::as_path)))?;
    let (w, h) = (scene.desc.render.width, scene.desc.render.height);
    let frame = renderer.render(&scene, w, h)?;
    let summary = crate::export::export_frame(&renderer, &scene, &frame, &args.out, args.buffers)?;
    let bad: Vec<_> = summary.report.targets.iter().filter(|t| t.nonfinite_texels.unwrap_or(0) > 0).collect();
    println!("rendered {} at {w}x{h} on {}", scene.source.display_path().display(), summary.report.adapter);
    for p in &summary.report.passes {
        match &p.reason {
            Some(why) => println!("  {:<20} skipped: {why}", p.name),
            None => {
                let gpu = p.gpu_ms.map(|g| format!("{g:.2} ms GPU, ")).unwrap_or_default();
                println!("  {:<20} {gpu}{:.2} ms CPU", p.name, p.cpu_ms);
            }
        }
    }
    println!(
        "  targets: {:.1} MiB; wrote {} files to {}",
        summary.report.total_target_bytes as f64 / 1048576.0,
        summary.files.len(),
        args.out.display()
    );
    for t in bad {
        eprintln!("warning: {} has {} non-finite texels", t.name, t.nonfinite_texels.unwrap_or(0));
    }
    for w in &summary.report.material_warnings {
        eprintln!("warning: {w}");
    }
    Ok(())
}
