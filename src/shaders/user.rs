//! User shaders: a WGSL file that is a whole post pass, checked and turned into a module that
//! Kiln can run. No wgpu: the result is validated text plus what the renderer must bind, so the
//! scene resolves it once when it loads and the frame plan knows what the pass reads.
//!
//! A post pass's file defines `fn post(in: PostInput) -> vec4f`. Kiln composes its prelude
//! (`shaders/user_post.wgsl`: the frame uniform, `input`, a sampler and `PostInput`) before the
//! file, and after it the uniform `params` (when the file has a `struct Params`) and the
//! fragment entry point that calls `post` once per texel. The file's own `#import`s resolve
//! against its folder first, then against Kiln's shader library, so a user file can import
//! `color.wgsl` or a helper of its own.

use std::path::PathBuf;

use crate::assets::{AssetError, AssetPath};
use crate::shaders::params::{self, ParamsLayout};
use crate::shaders::{ShaderDiagnostic, ShaderError, ShaderLibrary, content_hash, preprocess};

/// The prelude of every user post pass.
pub const POST_PRELUDE: &str = "user_post.wgsl";
/// The function a user post pass defines.
pub const POST_FUNCTION: &str = "post";
/// The fragment entry point Kiln adds.
pub const POST_ENTRY_POINT: &str = "kiln_post_main";
/// The bind group of the user file's named inputs.
pub const INPUT_GROUP: u32 = 2;
/// The bind group of `params`.
pub const PARAMS_GROUP: u32 = 1;

/// The name under which Kiln's generated lines appear in diagnostics.
const GENERATED: &str = "<kiln: generated entry of a user post pass>";

/// A user post pass, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct UserPostShader {
    /// The user's file.
    pub source: AssetPath,
    /// The whole module: prelude, the user's file and its imports, and Kiln's entry point.
    pub text: String,
    /// The file's `struct Params`, if it has one.
    pub params: Option<ParamsLayout>,
    /// The frame targets the file reads by name: (binding in group 2, target name).
    pub inputs: Vec<(u32, String)>,
    /// FNV-1a of `text`: what settings.toml records, and the key of the renderer's pipelines.
    pub hash: u64,
    /// The user's files on disk that went in (the file and its own imports): what to watch.
    pub files: Vec<PathBuf>,
}

fn located(file: &str, line: Option<usize>, source: &str, message: String) -> ShaderError {
    ShaderError::Diagnostic(ShaderDiagnostic {
        file: file.to_string(),
        line: line.map(|l| l as u32),
        column: None,
        message,
        source_line: line.and_then(|l| source.lines().nth(l - 1)).map(str::to_string),
    })
}

/// 1-based line of the first line of `source` that starts (after indentation) with `prefix`.
fn line_starting(source: &str, prefix: &str) -> Option<usize> {
    source.lines().position(|l| l.trim_start().starts_with(prefix)).map(|i| i + 1)
}

/// A user's file and its own imports, read once.
#[derive(Debug, Clone, PartialEq)]
struct UserFiles {
    /// How diagnostics name the file: its path.
    key: String,
    /// The file's text.
    text: String,
    /// Every file read, by the name the composition asks for it: the file itself first, then
    /// its imports found in its folder (a helper of its own wins over a library file's name;
    /// the rest are Kiln's).
    sources: Vec<(String, String)>,
    /// The files on disk among them: what to watch.
    files: Vec<PathBuf>,
}

impl UserFiles {
    /// Reads `source` as the file the composition names `name` (`None`: its own path), and
    /// every file it imports, transitively, that its folder holds.
    fn read(source: &AssetPath, name: Option<&str>) -> Result<UserFiles, ShaderError> {
        let key = source.display_path().to_string_lossy().replace('\\', "/");
        let dir = source.parent();
        let text = source.read_to_string().map_err(|e| read_error(source, e))?;
        let mut sources = vec![(name.unwrap_or(&key).to_string(), text.clone())];
        let mut files: Vec<PathBuf> = source.disk_path().into_iter().collect();
        let mut pending: Vec<String> = imports_of(&text);
        while let Some(import) = pending.pop() {
            if sources.iter().any(|(n, _)| *n == import) {
                continue;
            }
            let Ok(path) = dir.join(&import) else { continue };
            match path.read_to_string() {
                Ok(t) => {
                    pending.extend(imports_of(&t));
                    files.extend(path.disk_path().filter(|p| !files.contains(p)));
                    sources.push((import, t));
                }
                // Not in its folder: one of Kiln's (or missing, which the composition names).
                Err(AssetError::NotFound { .. } | AssetError::NotBuiltin { .. }) => {}
                Err(e) => return Err(read_error(&path, e)),
            }
        }
        Ok(UserFiles { key, text, sources, files })
    }

    /// `entry` composed under `defines`: `extra` (a name and its text) and these files in place
    /// of any of the same name, the rest from `library`.
    fn compose(
        &self,
        library: &ShaderLibrary,
        entry: &str,
        defines: &[&str],
        extra: Option<(&str, &str)>,
    ) -> Result<super::ComposedSource, ShaderError> {
        preprocess::compose(entry, defines, &mut |name| {
            if let Some((_, text)) = extra.filter(|(n, _)| *n == name) {
                return Ok(text.to_string());
            }
            match self.sources.iter().find(|(n, _)| n == name) {
                Some((_, text)) => Ok(text.clone()),
                None => library.read(name),
            }
        })
    }
}

/// The 1-based line of `text` that declares global `name` (`var name:`, `var<uniform> name:`).
fn declaration_line(text: &str, name: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            l.split("var").skip(1).any(|rest| {
                let rest = rest.trim_start();
                let rest = if rest.starts_with('<') { rest.split_once('>').map_or("", |(_, r)| r) } else { rest };
                rest.trim_start().strip_prefix(name).is_some_and(|r| r.trim_start().starts_with(':'))
            })
        })
        .map(|i| i + 1)
}

/// Whether `f` takes one argument of the struct named `input` and returns what `returns` accepts.
fn has_signature(
    module: &naga::Module,
    f: &naga::Function,
    input: &str,
    returns: impl Fn(&naga::Type) -> bool,
) -> bool {
    f.arguments.len() == 1
        && module.types[f.arguments[0].ty].name.as_deref() == Some(input)
        && f.result.as_ref().is_some_and(|r| returns(&module.types[r.ty]))
}

fn is_vector(ty: &naga::Type, size: naga::VectorSize) -> bool {
    matches!(ty.inner, naga::TypeInner::Vector { size: s, scalar: naga::Scalar::F32 } if s == size)
}

/// Reads, composes and checks the post pass at `source`, then validates the module Kiln runs.
pub fn load_post(library: &ShaderLibrary, source: &AssetPath) -> Result<UserPostShader, ShaderError> {
    let user = UserFiles::read(source, None)?;
    let (key, user_text) = (&user.key, &user.text);
    let mut generated = format!("#import \"{POST_PRELUDE}\"\n#import \"{key}\"\n");
    // The file uses `params` without declaring it: Kiln declares it for the file's struct.
    let declares_params = declares_params(user_text);
    if declares_params {
        generated.push_str(&format!("@group({PARAMS_GROUP}) @binding(0) var<uniform> params: Params;\n"));
    }
    let compose = |generated: &str| user.compose(library, GENERATED, &[], Some((GENERATED, generated)));

    // First the file as written, to check its entry point, params and inputs.
    let composed = compose(&generated)?;
    // Parsed only: the file's own problems (a Params field a uniform cannot hold) are named
    // below, before naga's validation would name Kiln's generated line.
    let module = ShaderLibrary::parse(&composed)?;
    let function = module.functions.iter().find(|(_, f)| f.name.as_deref() == Some(POST_FUNCTION));
    let signature = "fn post(in: PostInput) -> vec4f";
    let Some((_, function)) = function else {
        return Err(located(
            key,
            None,
            user_text,
            format!("defines no `{signature}`, the function a post pass runs for each texel"),
        ));
    };
    if !has_signature(&module, function, "PostInput", |t| is_vector(t, naga::VectorSize::Quad)) {
        return Err(located(
            key,
            line_starting(user_text, "fn post("),
            user_text,
            format!("`fn post` must be `{signature}`"),
        ));
    }
    let layout = params::reflect(&module, user_text, key).map_err(ShaderError::Diagnostics)?;
    let mut inputs = Vec::new();
    for (_, var) in module.global_variables.iter() {
        let name = var.name.clone().unwrap_or_default();
        let Some(binding) = &var.binding else { continue };
        let line = declaration_line(user_text, &name);
        match binding.group {
            INPUT_GROUP => {
                let is_texture = matches!(
                    module.types[var.ty].inner,
                    naga::TypeInner::Image {
                        dim: naga::ImageDimension::D2,
                        arrayed: false,
                        class: naga::ImageClass::Sampled { kind: naga::ScalarKind::Float, multi: false },
                    }
                );
                if !is_texture {
                    return Err(located(
                        key,
                        line,
                        user_text,
                        format!(
                            "`{name}`: group {INPUT_GROUP} holds the frame targets a pass reads by name, each a `texture_2d<f32>`"
                        ),
                    ));
                }
                inputs.push((binding.binding, name));
            }
            0 if ["frame", "input", "linear_sampler"].contains(&name.as_str()) => {}
            PARAMS_GROUP if declares_params && name == "params" && binding.binding == 0 => {}
            group => {
                return Err(located(
                    key,
                    line,
                    user_text,
                    format!(
                        "`{name}` at @group({group}): groups 0 and {PARAMS_GROUP} are Kiln's (the frame, `input` and `params`); declare the targets the pass reads at @group({INPUT_GROUP})"
                    ),
                ));
            }
        }
    }
    inputs.sort();

    // Then the module Kiln runs: the entry point added.
    generated.push_str(&format!(
        "@fragment\nfn {POST_ENTRY_POINT}(v: FullscreenOut) -> @location(0) vec4f {{\n    \
         let pixel = vec2i(v.position.xy);\n    \
         let color = finite_or4(textureLoad(input, pixel, 0), 0.0);\n    \
         let out = finite_or4({POST_FUNCTION}(PostInput(pixel, v.position.xy * frame.inv_size, color)), 0.0);\n    \
         return clamp(out, vec4f(-frame.output_max), vec4f(frame.output_max));\n}}\n"
    ));
    let composed = compose(&generated)?;
    let validated = library.validate(GENERATED, composed)?;
    let text = validated.composed.text;
    Ok(UserPostShader {
        source: source.clone(),
        hash: content_hash(text.as_bytes()),
        text,
        params: layout,
        inputs,
        files: user.files.clone(),
    })
}

/// Whether a file's text is a user post pass rather than a shader of Kiln's own: it defines
/// `fn post` and no entry point.
pub fn is_user_post(text: &str) -> bool {
    defines_only(text, "fn post(")
}

/// Whether `text` has a line starting with `function` and no entry point of its own.
fn defines_only(text: &str, function: &str) -> bool {
    line_starting(text, function).is_some() && !["@fragment", "@vertex", "@compute"].iter().any(|e| text.contains(e))
}

/// The lighting pass's shader, which composes a user material.
pub const MATERIAL_HOST: &str = "pbr_forward.wgsl";
/// The define under which it does.
pub const MATERIAL_DEFINE: &str = "USER_MATERIAL";
/// The file whose place the user's material file takes.
pub const MATERIAL_SLOT: &str = "user_material_slot.wgsl";
/// The binding of `params` in the lighting pass's group 1 (after the maps, 1–7).
pub const MATERIAL_PARAMS_BINDING: u32 = 8;
/// The function a user material defines.
pub const MATERIAL_FUNCTION: &str = "material";
/// The function a user material may define to light the point itself.
pub const SHADE_FUNCTION: &str = "shade";
/// The define under which the lighting pass calls it.
pub const SHADE_DEFINE: &str = "USER_SHADE";

/// A user material's shader: its file (and its own imports) as read, checked against the
/// lighting pass it is composed into.
#[derive(Debug, Clone, PartialEq)]
pub struct UserMaterialShader {
    /// The user's file.
    pub source: AssetPath,
    /// The user's files as read, the file itself as [`MATERIAL_SLOT`] with `params` declared
    /// after its text when it has a Params: the renderer composes from these, reading nothing.
    user: UserFiles,
    pub params: Option<ParamsLayout>,
    /// The file defines `fn shade(in: ShadeInput) -> vec3f`, which replaces Kiln's lighting.
    pub custom_shading: bool,
    /// FNV-1a of every source: the key of the lighting pass's variants.
    pub hash: u64,
}

impl UserMaterialShader {
    /// The user's files on disk that went in: what to watch.
    pub fn files(&self) -> &[PathBuf] {
        &self.user.files
    }

    /// The defines it needs on top of a variant's own.
    pub fn defines(&self) -> Vec<&'static str> {
        let mut d = vec![MATERIAL_DEFINE];
        if self.custom_shading {
            d.push(SHADE_DEFINE);
        }
        d
    }

    /// The lighting pass composed with this material under `defines` (which must hold
    /// [`MATERIAL_DEFINE`]), validated; diagnostics name the user's file.
    pub fn compose(&self, library: &ShaderLibrary, defines: &[&str]) -> Result<super::ValidatedShader, ShaderError> {
        let composed = self.compose_text(library, defines)?;
        library.validate(MATERIAL_HOST, composed)
    }

    fn compose_text(&self, library: &ShaderLibrary, defines: &[&str]) -> Result<super::ComposedSource, ShaderError> {
        let mut composed = self.user.compose(library, MATERIAL_HOST, defines, None)?;
        for f in &mut composed.files {
            if f == MATERIAL_SLOT {
                *f = self.user.key.clone();
            }
        }
        Ok(composed)
    }
}

/// Reads and checks the user material at `source`: its `material` function's signature, its
/// Params and annotations, and the lighting pass composed with it.
/// `map_defines` are the lighting pass's defines for the material's maps (`ALBEDO_MAP`, …,
/// `ANY_MAP`): the file is checked under them with each way the environment can light it.
pub fn load_material(
    library: &ShaderLibrary,
    source: &AssetPath,
    map_defines: &[&str],
) -> Result<UserMaterialShader, ShaderError> {
    let mut user = UserFiles::read(source, Some(MATERIAL_SLOT))?;
    let (key, user_text) = (user.key.clone(), user.text.clone());
    let declares_params = declares_params(&user_text);
    if declares_params {
        user.sources[0]
            .1
            .push_str(&format!("\n@group(1) @binding({MATERIAL_PARAMS_BINDING}) var<uniform> params: Params;\n"));
    }
    // Every file's name and text in order, so that no two sets of files hash alike by swapping.
    let hash = content_hash(
        &user
            .sources
            .iter()
            .flat_map(|(n, t)| [n.as_bytes(), b"\0", t.as_bytes(), b"\0"].concat())
            .collect::<Vec<u8>>(),
    );
    let mut shader = UserMaterialShader { source: source.clone(), user, params: None, custom_shading: false, hash };
    let signature = "fn material(in: MaterialInput) -> MaterialOutput";
    let missing = || {
        located(
            &key,
            None,
            &user_text,
            format!("defines no `{signature}`, the function a material runs for each shaded point"),
        )
    };
    // Before parsing: the lighting pass calls `material`, so without one naga would name Kiln's line.
    if line_starting(&user_text, "fn material(").is_none() {
        return Err(missing());
    }
    let defines = [MATERIAL_DEFINE];
    let composed = shader.compose_text(library, &defines)?;
    let module = ShaderLibrary::parse(&composed).map_err(|e| {
        // naga checks types as it parses, so a wrong signature fails at Kiln's call: name the
        // user's line instead.
        if e.diagnostic().is_none_or(|d| d.file != MATERIAL_HOST) {
            return e;
        }
        let wrong = |prefix: &str, takes: &str, returns: &str| {
            user_text.lines().position(|l| {
                let t = l.trim_start();
                t.starts_with(prefix) && !(t.contains(takes) && t.contains(returns))
            })
        };
        if let Some(i) = wrong("fn material(", "MaterialInput", "-> MaterialOutput") {
            return located(&key, Some(i + 1), &user_text, format!("`fn material` must be `{signature}`"));
        }
        if let Some(i) = wrong("fn shade(", "ShadeInput", "-> vec3f") {
            return located(
                &key,
                Some(i + 1),
                &user_text,
                "`fn shade` must be `fn shade(in: ShadeInput) -> vec3f`".into(),
            );
        }
        e
    })?;
    let function = module.functions.iter().find(|(_, f)| f.name.as_deref() == Some(MATERIAL_FUNCTION));
    // (Inside an `#ifdef` not taken, say.)
    let Some((_, function)) = function else { return Err(missing()) };
    if !has_signature(&module, function, "MaterialInput", |t| t.name.as_deref() == Some("MaterialOutput")) {
        return Err(located(
            &key,
            line_starting(&user_text, "fn material("),
            &user_text,
            format!("`fn material` must be `{signature}`"),
        ));
    }
    if let Some((_, shade)) = module.functions.iter().find(|(_, f)| f.name.as_deref() == Some(SHADE_FUNCTION)) {
        if !has_signature(&module, shade, "ShadeInput", |t| is_vector(t, naga::VectorSize::Tri)) {
            return Err(located(
                &key,
                line_starting(&user_text, "fn shade("),
                &user_text,
                "`fn shade` must be `fn shade(in: ShadeInput) -> vec3f`".into(),
            ));
        }
        shader.custom_shading = true;
    }
    shader.params = params::reflect(&module, &user_text, &key).map_err(ShaderError::Diagnostics)?;
    // The lighting pass's bindings are Kiln's: a user global with one would not be bound.
    let host = library.load(MATERIAL_HOST, &[MATERIAL_DEFINE])?.module;
    let kilns = |name: &str| host.global_variables.iter().any(|(_, g)| g.name.as_deref() == Some(name));
    for (_, g) in module.global_variables.iter() {
        let name = g.name.clone().unwrap_or_default();
        let params_binding = g.binding.as_ref().is_some_and(|b| b.group == 1 && b.binding == MATERIAL_PARAMS_BINDING);
        if g.binding.is_some() && !kilns(&name) && !(name == "params" && params_binding && declares_params) {
            return Err(located(
                &key,
                declaration_line(&user_text, &name),
                &user_text,
                format!(
                    "`{name}`: the lighting pass's bindings are Kiln's; a material reads its maps through them and its own values through `struct Params`"
                ),
            ));
        }
    }
    // Every way the variants compose it: the material's maps, and each environment lighting.
    for environment in [&[][..], &["ENVIRONMENT"], &["ENVIRONMENT", "IRRADIANCE_CUBE"]] {
        let mut defines = shader.defines();
        defines.extend_from_slice(map_defines);
        defines.extend_from_slice(environment);
        shader.compose(library, &defines)?;
    }
    Ok(shader)
}

/// Whether `text` declares `struct Params` (Kiln then declares `params` for it).
fn declares_params(text: &str) -> bool {
    text.lines().any(|l| {
        l.trim_start()
            .strip_prefix("struct Params")
            .is_some_and(|rest| matches!(rest.chars().next(), None | Some(' ' | '{')))
    })
}

/// The files `text` imports.
fn imports_of(text: &str) -> Vec<String> {
    text.lines()
        .filter_map(|l| l.trim().strip_prefix("#import"))
        .filter_map(|rest| rest.trim().strip_prefix('"').and_then(|r| r.strip_suffix('"')).map(str::to_string))
        .collect()
}

/// Whether a file's text is a user material: it defines `fn material(` and no entry point.
pub fn is_user_material(text: &str) -> bool {
    defines_only(text, "fn material(")
}

fn read_error(path: &AssetPath, e: AssetError) -> ShaderError {
    ShaderError::Read { path: path.display_path(), message: e.to_string() }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(files: &[(&str, &str)]) -> Result<UserPostShader, ShaderError> {
        let dir = tempfile::tempdir().unwrap();
        for (name, text) in files {
            crate::atomic_file::write(&dir.path().join(name), text).unwrap();
        }
        load_post(&ShaderLibrary::embedded(), &AssetPath::File(dir.path().join(files[0].0)))
    }

    const GAIN: &str = "struct Params {\n    /// @range(0, 8) @default(1)\n    gain: f32,\n}\n\
                        fn post(in: PostInput) -> vec4f {\n    return vec4f(in.color.rgb * params.gain, in.color.a);\n}\n";

    #[test]
    fn a_post_pass_gets_its_params_and_kilns_entry_point() {
        let s = load(&[("gain.wgsl", GAIN)]).unwrap();
        let layout = s.params.as_ref().expect("a Params struct");
        assert_eq!(layout.fields[0].name, "gain");
        assert!(s.text.contains(&format!("fn {POST_ENTRY_POINT}")));
        assert!(s.inputs.is_empty());
        assert_eq!(s.files.len(), 1);
    }

    #[test]
    fn named_inputs_are_the_textures_of_group_2() {
        let src = "#import \"helper.wgsl\"\n@group(2) @binding(0) var scene_hdr: texture_2d<f32>;\n\
                   fn post(in: PostInput) -> vec4f { return half(textureLoad(scene_hdr, in.pixel, 0)); }\n";
        let s =
            load(&[("mix.wgsl", src), ("helper.wgsl", "fn half(c: vec4f) -> vec4f { return c * 0.5; }\n")]).unwrap();
        assert_eq!(s.inputs, [(0, "scene_hdr".to_string())]);
        assert_eq!(s.files.len(), 2, "its own import is watched too: {:?}", s.files);
    }

    #[test]
    fn a_missing_entry_point_names_the_file_and_the_signature() {
        let e = load(&[("nothing.wgsl", "fn other() -> f32 { return 1.0; }\n")]).unwrap_err().to_string();
        assert!(e.contains("nothing.wgsl") && e.contains("defines no `fn post(in: PostInput) -> vec4f`"), "{e}");
    }

    #[test]
    fn a_wrong_signature_points_at_its_line() {
        let e = load(&[("wrong.wgsl", "// a pass\nfn post(c: vec4f) -> vec4f { return c; }\n")]).unwrap_err();
        let d = e.diagnostic().expect("located");
        assert_eq!(d.line, Some(2), "{e}");
        assert!(d.message.contains("must be `fn post(in: PostInput) -> vec4f`"), "{e}");
    }

    #[test]
    fn params_with_a_runtime_sized_array_are_refused_on_their_line() {
        let src = "struct Params {\n    gain: f32,\n    rest: array<f32>,\n}\n\
                   fn post(in: PostInput) -> vec4f { return in.color; }\n";
        let e = load(&[("array.wgsl", src)]).unwrap_err();
        let d = e.diagnostic().expect("located");
        assert_eq!(d.line, Some(3), "{e}");
        assert!(d.message.contains("Params.rest"), "{e}");
    }

    #[test]
    fn an_import_cycle_through_a_user_file_is_named() {
        let e = load(&[
            ("a.wgsl", "#import \"b.wgsl\"\nfn post(in: PostInput) -> vec4f { return in.color; }\n"),
            ("b.wgsl", "#import \"a.wgsl\"\n"),
        ])
        .unwrap_err()
        .to_string();
        assert!(e.contains("import cycle") && e.contains("b.wgsl → a.wgsl"), "{e}");
    }

    #[test]
    fn a_syntax_error_points_at_the_users_file_line_and_column() {
        let e =
            load(&[("broken.wgsl", "fn post(in: PostInput) -> vec4f {\n    return in.color * ;\n}\n")]).unwrap_err();
        let d = e.diagnostic().expect("located");
        assert!(d.file.ends_with("broken.wgsl"), "{e}");
        assert_eq!(d.line, Some(2), "{e}");
        assert!(d.column.is_some(), "{e}");
    }

    #[test]
    fn kilns_groups_are_not_the_users() {
        let src = "@group(1) @binding(3) var extra: texture_2d<f32>;\nfn post(in: PostInput) -> vec4f { return textureLoad(extra, in.pixel, 0); }\n";
        let e = load(&[("groups.wgsl", src)]).unwrap_err().to_string();
        assert!(e.contains("groups 0 and 1 are Kiln's"), "{e}");
    }

    fn load_m(files: &[(&str, &str)]) -> Result<UserMaterialShader, ShaderError> {
        let dir = tempfile::tempdir().unwrap();
        for (name, text) in files {
            crate::atomic_file::write(&dir.path().join(name), text).unwrap();
        }
        load_material(&ShaderLibrary::embedded(), &AssetPath::File(dir.path().join(files[0].0)), &[])
    }

    #[test]
    fn a_material_gets_its_params_its_own_imports_and_knows_whether_it_shades() {
        let src = "#import \"tint.wgsl\"\nstruct Params {\n    /// @range(0, 2) @default(1)\n    k: f32,\n}\n\
                   fn material(in: MaterialInput) -> MaterialOutput {\n    var o = material_output(in);\n    \
                   o.base_color = tint(o.base_color) * params.k;\n    return o;\n}\n";
        let m = load_m(&[("m.wgsl", src), ("tint.wgsl", "fn tint(c: vec3f) -> vec3f { return c * 0.5; }\n")]).unwrap();
        assert_eq!(m.params.as_ref().unwrap().fields[0].name, "k");
        assert!(!m.custom_shading);
        assert_eq!(m.files().len(), 2, "{:?}", m.files());
        let shade = "fn material(in: MaterialInput) -> MaterialOutput { return material_output(in); }\n\
                     fn shade(in: ShadeInput) -> vec3f { return in.base_color; }\n";
        assert!(load_m(&[("s.wgsl", shade)]).unwrap().custom_shading);
    }

    #[test]
    fn a_material_without_its_function_or_with_a_wrong_signature_is_located() {
        let e = load_m(&[("none.wgsl", "fn other() -> f32 { return 1.0; }\n")]).unwrap_err().to_string();
        assert!(
            e.contains("none.wgsl") && e.contains("defines no `fn material(in: MaterialInput) -> MaterialOutput`"),
            "{e}"
        );
        let e = load_m(&[("wrong.wgsl", "\nfn material(c: vec3f) -> vec3f { return c; }\n")]).unwrap_err();
        assert_eq!(e.diagnostic().unwrap().line, Some(2), "{e}");
        let src = "fn material(in: MaterialInput) -> MaterialOutput { return material_output(in); }\n\
                   fn shade(in: ShadeInput) -> vec4f { return vec4f(1.0); }\n";
        let e = load_m(&[("shade.wgsl", src)]).unwrap_err();
        assert_eq!(e.diagnostic().unwrap().line, Some(2), "{e}");
        assert!(e.to_string().contains("`fn shade` must be `fn shade(in: ShadeInput) -> vec3f`"), "{e}");
    }

    #[test]
    fn a_syntax_error_in_a_material_points_at_the_users_file() {
        let e = load_m(&[(
            "bad.wgsl",
            "fn material(in: MaterialInput) -> MaterialOutput {\n    return material_output(in) *;\n}\n",
        )])
        .unwrap_err();
        let d = e.diagnostic().unwrap();
        assert!(d.file.ends_with("bad.wgsl") && d.line == Some(2), "{e}");
    }

    #[test]
    fn a_material_is_checked_under_its_maps_and_may_not_bind_resources_of_its_own() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.wgsl");
        crate::atomic_file::write(
            &path,
            "fn material(in: MaterialInput) -> MaterialOutput {\n    var o = material_output(in);\n#ifdef ALBEDO_MAP\n    \
             o.base_color = textureSample(albedo_map, material_sampler, in.uv).rgbx;\n#endif\n    return o;\n}\n",
        )
        .unwrap();
        let lib = ShaderLibrary::embedded();
        assert!(
            load_material(&lib, &AssetPath::File(path.clone()), &[]).is_ok(),
            "without a map the branch is not compiled"
        );
        let e = load_material(&lib, &AssetPath::File(path), &["ALBEDO_MAP", "ANY_MAP"]).unwrap_err();
        assert_eq!(e.diagnostic().unwrap().line, Some(4), "{e}");
        let own = "@group(3) @binding(0) var extra: texture_2d<f32>;\n\
                   fn material(in: MaterialInput) -> MaterialOutput { return material_output(in); }\n";
        let e = load_m(&[("own.wgsl", own)]).unwrap_err();
        assert!(e.to_string().contains("`extra`: the lighting pass's bindings are Kiln's"), "{e}");
        assert_eq!(e.diagnostic().unwrap().line, Some(1), "{e}");
    }
}
