//! What each fuzz target loads, the seeds it starts from and the tokens its mutations insert.
//!
//! Each target writes the input's files into a folder of its own and calls the loader Kiln uses
//! for such a file, then what Kiln does next with a loaded result that needs no GPU: a scene is
//! planned and saved and the saved text loaded again; a model is framed; a map gets its mip
//! chain. `Err` is a rejected input (the loader's message); a panic is a finding.

use std::path::{Path, PathBuf};

use super::FuzzInput;
use crate::assets::AssetPath;
use crate::shaders::ShaderLibrary;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum Target {
    /// A scene file with `--set` overrides (a file `--set` holds one per line).
    Scene,
    /// A material file and its maps.
    Material,
    /// A `.gltf` or `.glb` with its `.bin` and images.
    Gltf,
    /// A PNG, JPEG, EXR or HDR map, as a material map and as an environment map.
    Image,
    /// The WGSL preprocessor: `#import`, `#ifdef` and the source map, then naga.
    Wgsl,
    /// A user post or material shader: its `Params` annotations and generated sliders.
    UserShader,
}

/// What targets share across inputs.
pub struct TargetContext {
    pub library: ShaderLibrary,
}

impl Default for TargetContext {
    fn default() -> Self {
        TargetContext { library: ShaderLibrary::embedded() }
    }
}

/// The name of the file that holds a scene input's `--set` lines.
pub const OVERRIDES_FILE: &str = "--set";
/// The name of the file that holds a WGSL input's defines, one per line.
pub const DEFINES_FILE: &str = "defines";

impl Target {
    pub const ALL: [Target; 6] =
        [Target::Scene, Target::Material, Target::Gltf, Target::Image, Target::Wgsl, Target::UserShader];

    pub fn name(self) -> &'static str {
        match self {
            Target::Scene => "scene",
            Target::Material => "material",
            Target::Gltf => "gltf",
            Target::Image => "image",
            Target::Wgsl => "wgsl",
            Target::UserShader => "user_shader",
        }
    }

    /// The main file's name for an input stored as one plain file.
    pub fn default_main(self) -> &'static str {
        match self {
            Target::Scene => "scene.toml",
            Target::Material => "material.toml",
            Target::Gltf => "model.glb",
            Target::Image => "map.png",
            Target::Wgsl => "main.wgsl",
            Target::UserShader => "shader.wgsl",
        }
    }

    /// The main file's name for the plain stored file `path`: maps and models keep their
    /// extension, which picks the decoder.
    pub fn plain_name_for(self, path: &Path) -> String {
        let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
        match (self, ext.as_deref()) {
            (Target::Image, Some(e @ ("png" | "jpg" | "jpeg" | "exr" | "hdr"))) => format!("map.{e}"),
            (Target::Gltf, Some(e @ ("gltf" | "glb"))) => format!("model.{e}"),
            _ => self.default_main().to_string(),
        }
    }

    /// Tokens the mutator inserts: the words the format's loader looks for.
    pub fn dictionary(self) -> &'static [&'static str] {
        match self {
            Target::Scene => &[
                "[[objects]]\n",
                "[camera]\n",
                "[environment]\n",
                "[[lights]]\n",
                "[post]\n",
                "[post.bloom]\n",
                "[render]\n",
                "[[post.passes]]\n",
                "mesh = \"sphere\"\n",
                "mesh = \"model.glb\"\n",
                "material = \"material.toml\"\n",
                "material = { roughness = 0.5 }\n",
                "map = \"map.exr\"\n",
                "msaa = 4\n",
                "width = 16384\n",
                "hdr_format = \"rgba32_float\"\n",
                "exposure_ev = 1e30\n",
                "debug_view = \"normal_map\"\n",
                "fov_y_deg = 0.0\n",
                "frame = true\n",
                "preset = \"soft\"\n",
                "intensity = -1.0\n",
                "segments = 4294967295\n",
                "objects[0].material.roughness=0.5\n",
                "objects[7].mesh=cube\n",
                "[objects.materials.red]\n",
                "[objects.materials.\"#1\"]\n",
                "albedo_map = false\n",
                "objects[0].materials.\"green\".roughness=0.2\n",
                "post.tonemap=agx\n",
                "camera.position=[0,0,0]\n",
                "\"",
                "'",
                "=",
                "[",
                "]",
                "{",
                "}",
                ",",
                "nan",
                "inf",
                "-0.0",
                "1e309",
                "#",
                "\n",
            ],
            Target::Material => &[
                "albedo = [1.0, 0.5, 0.0]\n",
                "roughness = 0.0\n",
                "metallic = 1.0\n",
                "albedo_map = \"map.png\"\n",
                "normal_map = \"map.png\"\n",
                "roughness_map = { path = \"map.png\", channel = \"g\" }\n",
                "alpha_mode = \"mask\"\n",
                "alpha_cutoff = 2.0\n",
                "uv_scale = [0.0, 1e38]\n",
                "shader = \"shader.wgsl\"\n",
                "[sampler]\n",
                "wrap = \"clamp\"\n",
                "[params]\n",
                "emissive_strength = 1e30\n",
                "\"",
                "=",
                "[",
                "]",
                "{",
                "}",
                "nan",
                "inf",
                "-1",
                "\n",
            ],
            Target::Gltf => &[
                "\"accessors\"",
                "\"bufferViews\"",
                "\"buffers\"",
                "\"byteOffset\"",
                "\"byteLength\"",
                "\"byteStride\"",
                "\"count\"",
                "\"componentType\"",
                "5126",
                "5125",
                "5123",
                "5121",
                "\"type\"",
                "\"VEC3\"",
                "\"MAT4\"",
                "\"sparse\"",
                "\"indices\"",
                "\"values\"",
                "\"nodes\"",
                "\"children\"",
                "\"mesh\"",
                "\"matrix\"",
                "\"scale\"",
                "\"primitives\"",
                "\"mode\"",
                "\"attributes\"",
                "\"POSITION\"",
                "\"NORMAL\"",
                "\"TEXCOORD_0\"",
                "\"TANGENT\"",
                "\"materials\"",
                "\"images\"",
                "\"uri\"",
                "\"data:application/octet-stream;base64,AAAA\"",
                "\"model.bin\"",
                "\"textures\"",
                "\"source\"",
                "\"scene\"",
                "\"scenes\"",
                "\"cameras\"",
                "\"KHR_lights_punctual\"",
                "\"KHR_texture_transform\"",
                "\"extensionsRequired\"",
                "4294967295",
                "2147483648",
                "-1",
                "0",
                "1e308",
                "[",
                "]",
                "{",
                "}",
                ",",
                ":",
                "null",
            ],
            Target::Image => &[
                "\u{89}PNG\r\n\u{1a}\n",
                "IHDR",
                "IDAT",
                "IEND",
                "PLTE",
                "tRNS",
                "gAMA",
                "sRGB",
                "iCCP",
                "\u{ff}\u{d8}",
                "\u{ff}\u{c0}",
                "\u{ff}\u{da}",
                "\u{ff}\u{d9}",
                "v/1\u{1}",
                "channels",
                "dataWindow",
                "displayWindow",
                "compression",
                "lineOrder",
                "half",
                "float",
                "#?RADIANCE\n",
                "FORMAT=32-bit_rle_rgbe\n",
                "-Y 4 +X 4\n",
            ],
            Target::Wgsl => &[
                "#import \"a.wgsl\"\n",
                "#import \"main.wgsl\"\n",
                "#import \"brdf.wgsl\"\n",
                "#ifdef A\n",
                "#ifndef A\n",
                "#else\n",
                "#endif\n",
                "#define A\n",
                "#if\n",
                "#import\n",
                "fn f() -> f32 { return 1.0; }\n",
                "@fragment fn fs() -> @location(0) vec4<f32> { return vec4<f32>(0.0); }\n",
                "struct S { a: f32 }\n",
                "}",
                "{",
                "(",
                ")",
                ";",
                "\"",
                "\n",
                "//",
                "/*",
                "*/",
            ],
            Target::UserShader => &[
                "struct Params {\n",
                "}\n",
                "// @range(0.0, 1.0)\n",
                "// @range(1.0, 0.0)\n",
                "// @default(0.5)\n",
                "// @color\n",
                "// @step(0.0)\n",
                "// @range(nan, inf)\n",
                "@range(",
                "@default(",
                "    gain: f32,\n",
                "    tint: vec3<f32>,\n",
                "    count: i32,\n",
                "    flag: u32,\n",
                "    m: mat4x4<f32>,\n",
                "    arr: array<f32, 4>,\n",
                "fn post(",
                "fn shade(",
                "params.",
                "textureSample(",
                "input.uv",
                "#import \"kiln::post\"\n",
                "-1e38",
                "1e39",
                ",",
                ")",
                "\n",
            ],
        }
    }

    /// The seeds: Kiln's own files of this kind (from the repository at `repo`), the
    /// hand-written seeds in `tests/fuzz/corpus/<target>/`, and for glTF the real files in
    /// `tests/data/gltf/` (or another folder) when one is given.
    pub fn seeds(self, repo: &Path, gltf_samples: Option<&Path>) -> Vec<FuzzInput> {
        let mut out = Vec::new();
        let files_in = |dir: &Path, exts: &[&str]| -> Vec<PathBuf> {
            let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
                .into_iter()
                .flatten()
                .flatten()
                .map(|e| e.path())
                .filter(|p| {
                    p.is_file() && p.extension().is_some_and(|e| exts.iter().any(|x| e.eq_ignore_ascii_case(x)))
                })
                .collect();
            v.sort();
            v
        };
        let add_file = |out: &mut Vec<FuzzInput>, path: &Path, name: &str| {
            if let Ok(bytes) = std::fs::read(path)
                && bytes.len() <= MAX_SEED_BYTES
            {
                out.push(FuzzInput::single(name, bytes));
            }
        };
        match self {
            Target::Scene => {
                for p in files_in(&repo.join("assets/scenes"), &["toml"])
                    .into_iter()
                    .chain(files_in(&repo.join("tests/scenes"), &["toml"]))
                {
                    add_file(&mut out, &p, "scene.toml");
                }
            }
            Target::Material => {
                for p in files_in(&repo.join("materials"), &["toml"]) {
                    add_file(&mut out, &p, "material.toml");
                }
            }
            Target::Gltf => {
                // Kiln's own models, then the real files made by other tools, one folder each.
                let mut dirs = vec![repo.join("assets/models")];
                if let Some(samples) = gltf_samples {
                    let mut more: Vec<PathBuf> = std::fs::read_dir(samples)
                        .into_iter()
                        .flatten()
                        .flatten()
                        .map(|e| e.path())
                        .filter(|p| p.is_dir())
                        .collect();
                    more.sort();
                    dirs.extend(more);
                }
                for dir in dirs {
                    let siblings: Vec<(String, Vec<u8>)> = files_in(&dir, &["bin", "png", "jpg", "jpeg"])
                        .into_iter()
                        .filter_map(|p| Some((p.file_name()?.to_string_lossy().into_owned(), std::fs::read(&p).ok()?)))
                        .collect();
                    for main in files_in(&dir, &["gltf", "glb"]) {
                        let Some(name) = main.file_name().map(|n| n.to_string_lossy().into_owned()) else { continue };
                        let Ok(bytes) = std::fs::read(&main) else { continue };
                        let mut input = FuzzInput { files: vec![(name, bytes)] };
                        // A .glb carries its own buffers and images.
                        if main.extension().is_some_and(|e| e == "gltf") {
                            input.files.extend(siblings.iter().cloned());
                        }
                        if input.len() <= MAX_SEED_BYTES {
                            out.push(input);
                        }
                    }
                }
            }
            Target::Image => {
                let dirs = ["assets/textures", "assets/models", "assets/environments"];
                for p in dirs.iter().flat_map(|d| files_in(&repo.join(d), &["png", "jpg", "exr", "hdr"])) {
                    let name = format!("map.{}", p.extension().unwrap_or_default().to_string_lossy());
                    add_file(&mut out, &p, &name);
                }
            }
            Target::Wgsl => {
                // The shipped shaders with their imports, each file the entry in turn.
                let shaders = files_in(&repo.join("shaders"), &["wgsl"]);
                let all: Vec<(String, Vec<u8>)> = shaders
                    .iter()
                    .filter_map(|p| Some((p.file_name()?.to_string_lossy().into_owned(), std::fs::read(p).ok()?)))
                    .collect();
                for (i, (_, bytes)) in all.iter().enumerate() {
                    let mut files = vec![("main.wgsl".to_string(), bytes.clone())];
                    files.extend(all.iter().enumerate().filter(|(j, _)| *j != i).map(|(_, f)| f.clone()));
                    files.push((DEFINES_FILE.into(), b"MAP_ALBEDO\nMAP_NORMAL\n".to_vec()));
                    out.push(FuzzInput { files });
                }
            }
            Target::UserShader => {
                for p in files_in(&repo.join("shaders/user"), &["wgsl"])
                    .into_iter()
                    .chain(files_in(&repo.join("tests/shaders"), &["wgsl"]))
                {
                    add_file(&mut out, &p, "shader.wgsl");
                }
            }
        }
        let corpus = repo.join("tests/fuzz/corpus").join(self.name());
        let mut stored: Vec<PathBuf> =
            std::fs::read_dir(&corpus).into_iter().flatten().flatten().map(|e| e.path()).collect();
        stored.sort();
        for p in stored {
            if let Ok(bytes) = std::fs::read(&p) {
                out.push(FuzzInput::decode(&bytes, &self.plain_name_for(&p)));
            }
        }
        out
    }

    /// Loads `input` from `dir` as Kiln would. `Err` holds the loader's message.
    pub fn run(self, input: &FuzzInput, dir: &Path, ctx: &TargetContext) -> Result<(), String> {
        let (main, bytes) = input.main();
        let main_path = dir.join(main);
        match self {
            Target::Scene => {
                let text = String::from_utf8_lossy(bytes);
                let overrides = input
                    .file(OVERRIDES_FILE)
                    .map(|b| String::from_utf8_lossy(b).lines().map(str::parse).collect::<Result<Vec<_>, String>>())
                    .transpose()?
                    .unwrap_or_default();
                let scene = crate::scene::Scene::from_text(AssetPath::File(main_path.clone()), &text, &overrides)
                    .map_err(|e| e.to_string())?;
                let _ = scene.material_warnings();
                let view = crate::render::plan::FrameView::of_scene(&scene, 64, 48);
                // A loaded scene's passes always fit together; a plan error is Kiln's bug.
                let plan = crate::render::plan_frame(&scene, view)
                    .unwrap_or_else(|e| panic!("a loaded scene's frame does not plan: {e}"));
                let _ = plan.total_bytes();
                // What a save writes must load again.
                let saved = toml::to_string(&scene.resolved_desc(dir)).map_err(|e| format!("save: {e}"))?;
                let again = dir.join("saved.toml");
                if let Err(e) = crate::scene::Scene::from_text(AssetPath::File(again), &saved, &[]) {
                    panic!("a loaded scene saved to text that does not load: {e}\n--- saved ---\n{saved}");
                }
                Ok(())
            }
            Target::Material => {
                let m = crate::material::load_material(&AssetPath::File(main_path)).map_err(|e| e.to_string())?;
                let load = |s: &crate::material::MapSource| {
                    let bytes = s.disk_path().and_then(|p| std::fs::read(p).ok())?;
                    let img = crate::map_image::decode(&bytes).ok()?;
                    Some((bytes, img))
                };
                let _ = crate::material::lint::lint(&m, &load);
                Ok(())
            }
            Target::Gltf => {
                let path = AssetPath::File(main_path.clone());
                let model = crate::gltf_import::load_model(&path).map_err(|e| e.to_string())?;
                let _ = model.vertex_count();
                for i in 0..model.meshes.len() {
                    let _ = model.material_of(i);
                }
                let scene = crate::scene::Scene::for_model(&main_path, &[]).map_err(|e| e.to_string())?;
                let _ = crate::scene::framing::bounds(&scene.objects);
                // What `kiln export-model` writes of a model that loads must load again, with the
                // same geometry. (Its refusals are not this target's messages.)
                let out = dir.join("exported.glb");
                if let Ok(files) = crate::export::model::export_model_files(&scene, 0, &out) {
                    crate::atomic_file::write(&out, &files.model).map_err(|e| e.to_string())?;
                    let again = crate::gltf_import::load_model(&AssetPath::File(out))
                        .unwrap_or_else(|e| panic!("an exported model does not load: {e}"));
                    let shape = |m: &crate::gltf_import::Model| {
                        m.meshes.iter().map(|p| (p.mesh.vertices.len(), p.mesh.indices.len())).collect::<Vec<_>>()
                    };
                    assert_eq!(shape(&model), shape(&again), "an exported model has other geometry");
                }
                Ok(())
            }
            Target::Image => {
                let img = crate::map_image::decode(bytes).map_err(|e| e.to_string());
                if let Ok(img) = &img {
                    let _ = crate::map_image::mip_chain(img, true);
                }
                let env = crate::environment::EnvironmentMap::decode(AssetPath::File(main_path), bytes);
                if let Ok(env) = &env {
                    let _ = crate::environment::ShIrradiance::project(&env.image);
                }
                img.map(|_| ()).and(env.map(|_| ()).map_err(|e| e.to_string()))
            }
            Target::Wgsl => {
                let defines_text =
                    input.file(DEFINES_FILE).map(|b| String::from_utf8_lossy(b).into_owned()).unwrap_or_default();
                let defines: Vec<&str> = defines_text.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
                let mut read = |name: &str| match input.file(name) {
                    Some(b) if name != DEFINES_FILE => Ok(String::from_utf8_lossy(b).into_owned()),
                    _ => ctx.library.read(name),
                };
                let composed =
                    crate::shaders::preprocess::compose(main, &defines, &mut read).map_err(|e| e.to_string())?;
                // Every line of the output maps back to a line of a file.
                let lines = composed.text.lines().count() as u32;
                for line in [1, lines / 2 + 1, lines.max(1)] {
                    let _ = composed.diagnostic(Some((line, 1)), String::new());
                }
                ctx.library.validate(main, composed).map(|_| ()).map_err(|e| e.to_string())
            }
            Target::UserShader => {
                let text = String::from_utf8_lossy(bytes);
                let source = AssetPath::File(main_path);
                if crate::shaders::user::is_user_post(&text) {
                    let shader = crate::shaders::user::load_post(&ctx.library, &source).map_err(|e| e.to_string())?;
                    let _ = shader;
                } else {
                    crate::shaders::user::load_material(&ctx.library, &source, &[]).map_err(|e| e.to_string())?;
                }
                Ok(())
            }
        }
    }
}

/// Seeds larger than this are left out: each input is loaded thousands of times.
const MAX_SEED_BYTES: usize = 512 * 1024;
