//! Resolving: a scene file (or a model on its own) read, its `--set` overrides applied and
//! checked, and turned into a loaded [`Scene`]: materials loaded, mesh, map and shader paths
//! resolved against the scene file, the cameras and lights that objects import from their
//! models added, the camera framed, and the post passes' shaders read.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use super::set_paths::apply_overrides;
use super::{
    BuiltinMesh, CameraDesc, LightDesc, LightKind, MaterialRef, MeshRef, Object, ObjectDesc, RangeWindow, Scene,
    SceneDesc, SceneError, UserPass, framing, is_model_path, is_reserved_target, model_material_index, toml_key,
};
use crate::assets::{AssetPath, DEFAULT_SCENE};
use crate::material::overrides::{MaterialOverride, MaterialPatch};
use crate::material::{MaterialError, load_material};
use crate::settings::{BloomSettings, ShaftsSettings};
use crate::toml_doc::{Override, TomlDoc};

/// How a load treats an override of a material its model does not have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Strictness {
    /// An error (a scene being opened).
    Refuse,
    /// A warning, the rest applies (a model changed on disk under a running session).
    Warn,
}

impl Scene {
    /// Loads a scene file, or the embedded default scene when `path` is `None`.
    pub fn load(path: Option<&Path>, overrides: &[Override]) -> Result<Scene, SceneError> {
        Self::load_as(path, overrides, Strictness::Refuse)
    }

    /// [`Scene::load`] after files changed under a running session (`kiln watch`, the
    /// workbench): an override of a material its model no longer has becomes a warning in
    /// [`Scene::warnings`], and the overrides whose names still exist apply.
    pub fn reload(path: Option<&Path>, overrides: &[Override]) -> Result<Scene, SceneError> {
        Self::load_as(path, overrides, Strictness::Warn)
    }

    fn load_as(path: Option<&Path>, overrides: &[Override], strictness: Strictness) -> Result<Scene, SceneError> {
        if let Some(p) = path.filter(|p| is_model_path(p)) {
            return Self::for_model(p, overrides);
        }
        let source = match path {
            Some(p) => AssetPath::File(p.to_path_buf()),
            None => AssetPath::Builtin(DEFAULT_SCENE.to_string()),
        };
        let text = source.read_to_string()?;
        Self::from_text_as(source, &text, overrides, strictness)
    }

    /// A glTF model on its own: lit by the studio environment map alone (no point lights, so
    /// the lighting does not depend on the model's size) and framed by its bounds from
    /// `three_quarter` (`--set camera.view=front` picks another side). `overrides` apply as to
    /// a scene file.
    pub fn for_model(path: &Path, overrides: &[Override]) -> Result<Scene, SceneError> {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let text = format!(
            "# {name} on its own, lit by the studio environment, framed by its bounds.\n\
             [camera]\nframe = true\nview = \"three_quarter\"\nfov_y_deg = 35.0\n\
             [environment]\nmap = \"builtin:assets/environments/studio.exr\"\nintensity_ev = -1.0\n\
             [[objects]]\nname = {}\nmesh = {}\n",
            toml::Value::String(path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()),
            toml::Value::String(name.clone()),
        );
        // Paths resolve from the model's folder; messages name the model.
        Self::from_text(AssetPath::File(path.to_path_buf()), &text, overrides)
    }

    /// Parses scene text that came from `source` (used for paths and messages).
    pub fn from_text(source: AssetPath, text: &str, overrides: &[Override]) -> Result<Scene, SceneError> {
        Self::from_text_as(source, text, overrides, Strictness::Refuse)
    }

    fn from_text_as(
        source: AssetPath,
        text: &str,
        overrides: &[Override],
        strictness: Strictness,
    ) -> Result<Scene, SceneError> {
        let mut doc = TomlDoc::parse(&source.display_path(), text)?;
        apply_overrides(&mut doc, &source, overrides)?;
        doc.expand_preset(&["post", "bloom"], |name| {
            BloomSettings::preset(name).map(|p| toml::Table::try_from(p).expect("settings serialise"))
        })?;
        doc.expand_preset(&["post", "shafts"], |name| {
            ShaftsSettings::preset(name).map(|p| toml::Table::try_from(p).expect("settings serialise"))
        })?;
        let desc: SceneDesc = doc.deserialize()?;
        if let Some((key, msg)) = desc.problems().into_iter().next() {
            return Err(doc.error(Some(&key), msg).into());
        }
        let scene = Self::from_desc_as(source, desc, strictness).map_err(|e| at_line_in(text, e))?;
        if let Some((key, msg)) = scene.user_param_problems().into_iter().next() {
            return Err(doc.error(Some(&key), msg).into());
        }
        Ok(scene)
    }

    /// Resolves a checked description: loads materials, resolves mesh paths, and adds the
    /// cameras and lights that objects import from their glTF models (into `desc`, so the
    /// settings file lists them explicitly).
    pub fn from_desc(source: AssetPath, desc: SceneDesc) -> Result<Scene, SceneError> {
        Self::from_desc_as(source, desc, Strictness::Refuse)
    }

    fn from_desc_as(source: AssetPath, mut desc: SceneDesc, strictness: Strictness) -> Result<Scene, SceneError> {
        let base = source.parent();
        // Every import lands in `desc` before any object resolves, so framing and the saved
        // description see the imported camera and lights.
        for i in 0..desc.objects.len() {
            import_from_model(&source, &base, &mut desc, i)?;
        }
        let mut resolver = ObjectResolver { source: &source, base: &base, strictness, warnings: Vec::new() };
        let mut objects = Vec::with_capacity(desc.objects.len());
        for (i, o) in desc.objects.iter().enumerate() {
            objects.push(resolver.object(i, o)?);
        }
        let warnings = resolver.warnings;
        frame_camera(&mut desc, &objects);
        let environment_map = desc.environment.map.as_deref().map(|m| base.join(m)).transpose()?;
        let user_passes = user_passes_of(&desc, &base)?;
        // The materials' shaders were loaded with them.
        let mut scene = Scene { source, desc, objects, environment_map, user_passes, warnings };
        scene.load_user_passes();
        Ok(scene)
    }

    /// Reads and checks every user shader again, of the materials and the post passes (a `.wgsl`
    /// file changed). A file that does not validate keeps its last good version running and
    /// records why.
    pub fn refresh_user_shaders(&mut self) {
        for o in &mut self.objects {
            o.material.refresh_shader();
        }
        self.load_user_passes();
    }

    /// Reads and checks the post passes' shaders, keeping the last good version of each.
    fn load_user_passes(&mut self) {
        let library = crate::shaders::ShaderLibrary::from_working_dir();
        for (pass, desc) in self.user_passes.iter_mut().zip(&self.desc.post.passes) {
            match crate::shaders::user::load_post(&library, &pass.path) {
                Ok(s) => {
                    if pass.shader.as_ref().is_none_or(|old| **old != s) {
                        pass.shader = Some(Arc::new(s));
                    }
                    pass.error = None;
                }
                Err(e) => pass.error = Some(e.to_string()),
            }
            pass.warnings = match pass.shader.as_ref().and_then(|s| s.params.as_ref()) {
                Some(layout) => desc
                    .params
                    .keys()
                    .filter(|k| !layout.fields.iter().any(|f| f.name == **k))
                    .map(|k| {
                        format!(
                            "params.{k}: {} has no field `{k}`; the value is ignored",
                            pass.path.display_path().display()
                        )
                    })
                    .collect(),
                None if pass.shader.is_some() => desc
                    .params
                    .keys()
                    .map(|k| {
                        format!(
                            "params.{k}: {} has no struct Params; the value is ignored",
                            pass.path.display_path().display()
                        )
                    })
                    .collect(),
                None => vec![],
            };
        }
    }

    /// This scene, a reload of `previous`: a user pass whose file does not validate now runs the
    /// last good version `previous` had of the same file.
    pub fn with_last_good_user_shaders(mut self, previous: &Scene) -> Scene {
        for pass in self.user_passes.iter_mut().filter(|p| p.shader.is_none()) {
            if let Some(old) = previous.user_passes.iter().find(|o| o.path == pass.path) {
                pass.shader = old.shader.clone();
            }
        }
        self
    }

    /// This scene rebuilt from `desc` (an undo step that adds or removes objects, passes or
    /// material files), as a reload builds it: an override of a material its model no longer
    /// has is a warning.
    pub fn rebuilt(&self, desc: SceneDesc) -> Result<Scene, SceneError> {
        Self::from_desc_as(self.source.clone(), desc, Strictness::Warn)
    }
}

/// `e` with the line of its key in `text`, the scene file: resolving works on the description,
/// which no longer knows its lines.
fn at_line_in(text: &str, e: SceneError) -> SceneError {
    match e {
        SceneError::Material { at, key, inner, .. } => {
            SceneError::Material { line: crate::toml_doc::line_of_key(text, &key), at, key, inner }
        }
        SceneError::UnknownModelMaterial { at, key, model, wanted, available, .. } => {
            let line = crate::toml_doc::line_of_key(text, &key);
            SceneError::UnknownModelMaterial { at, line, key, model, wanted, available }
        }
        SceneError::DuplicateModelMaterial { at, key, model, other, .. } => {
            let line = crate::toml_doc::line_of_key(text, &key);
            SceneError::DuplicateModelMaterial { at, line, key, model, other }
        }
        other => other,
    }
}

/// Adds the point lights and the camera object `i` imports from its glTF model to `desc`,
/// placed by the object's transform. What a model brings is checked like what a file says.
fn import_from_model(source: &AssetPath, base: &AssetPath, desc: &mut SceneDesc, i: usize) -> Result<(), SceneError> {
    let o = &desc.objects[i];
    if !(o.import_lights || o.import_camera) {
        return Ok(());
    }
    let key = format!("objects[{i}].mesh");
    let model = crate::gltf_import::load_model(&base.join(&o.mesh)?).map_err(|inner| SceneError::Model {
        at: source.display_path(),
        key: key.clone(),
        inner,
    })?;
    let world = o.world_from_local();
    let (import_lights, import_camera) = (o.import_lights, o.import_camera);
    if import_lights {
        for l in &model.lights {
            desc.lights.push(light_from_model(l, world));
        }
    }
    if import_camera {
        let cam = model.cameras.first().ok_or_else(|| SceneError::Model {
            at: source.display_path(),
            key: format!("objects[{i}].import_camera"),
            inner: crate::gltf_import::GltfError {
                path: base
                    .join(&desc.objects[i].mesh)
                    .map(|p| p.display_path().display().to_string())
                    .unwrap_or_default(),
                message: "the model has no perspective camera".into(),
            },
        })?;
        desc.camera = CameraDesc::from_model(cam, world);
    }
    if let Some((k, msg)) =
        desc.problems().into_iter().find(|(k, _)| k.starts_with("camera") || k.starts_with("lights"))
    {
        return Err(SceneError::Model {
            at: source.display_path(),
            key: key.clone(),
            inner: crate::gltf_import::GltfError {
                path: base.join(&desc.objects[i].mesh)?.display_path().display().to_string(),
                message: format!("the imported {k} {msg}"),
            },
        });
    }
    Ok(())
}

/// What resolving the objects of one scene shares: where the scene came from, how it treats an
/// override of a material its model does not have, and the warnings that let pass.
struct ObjectResolver<'a> {
    source: &'a AssetPath,
    base: &'a AssetPath,
    strictness: Strictness,
    warnings: Vec<String>,
}

impl ObjectResolver<'_> {
    /// Object `i` of the description, ready to draw: its material loaded, its mesh resolved, and
    /// the overrides of its model's materials resolved against the model's material names.
    fn object(&mut self, i: usize, o: &ObjectDesc) -> Result<Object, SceneError> {
        let (source, base) = (self.source, self.base);
        // Every field named, so that a new one has to be handled here. The placement is read
        // whole by `world_from_local`; the imports were done before any object resolved.
        let ObjectDesc {
            name,
            mesh,
            material,
            materials,
            translation: _,
            rotation_deg: _,
            scale: _,
            emitter,
            import_lights: _,
            import_camera: _,
        } = o;
        let key = format!("objects[{i}].material");
        let wrap = |e: MaterialError| SceneError::Material {
            at: source.display_path(),
            line: None,
            key: key.clone(),
            inner: e,
        };
        let default = MaterialRef::default();
        let resolved_material = match material.as_ref().unwrap_or(&default) {
            MaterialRef::Path(p) => load_material(&base.join(p)?).map_err(wrap)?,
            MaterialRef::Inline(m) => m.resolve(&format!("objects[{i}]"), base).map_err(wrap)?,
        };
        let resolved_mesh = match BuiltinMesh::from_name(mesh) {
            Some(b) => MeshRef::Builtin(b),
            None => MeshRef::Gltf(base.join(mesh)?),
        };
        let mut material_patches = BTreeMap::new();
        let mut model_material_names = None;
        if let (MeshRef::Gltf(model), false) = (&resolved_mesh, materials.is_empty()) {
            let names = crate::gltf_import::material_names(model).map_err(|inner| SceneError::Model {
                at: source.display_path(),
                key: format!("objects[{i}].materials"),
                inner,
            })?;
            let names = &*model_material_names.insert(names);
            material_patches = self.model_overrides(i, materials, model, names)?;
        }
        Ok(Object {
            name: name.clone().unwrap_or_else(|| format!("{mesh}#{i}")),
            material_patches,
            model_material_names,
            model_materials: matches!(resolved_mesh, MeshRef::Gltf(_)) && material.is_none(),
            mesh: resolved_mesh,
            material: resolved_material,
            world_from_local: o.world_from_local(),
            emitter: *emitter,
        })
    }

    /// Object `i`'s overrides of the materials of `model` (whose material names are `names`), by
    /// glTF material index. A key naming no material of the model, or the same material as an
    /// earlier key, is refused or, on a reload, a warning (the first of two keys applies).
    fn model_overrides(
        &mut self,
        i: usize,
        materials: &BTreeMap<String, MaterialOverride>,
        model: &AssetPath,
        names: &[Option<String>],
    ) -> Result<BTreeMap<usize, MaterialPatch>, SceneError> {
        let Self { source, base, strictness, warnings } = self;
        let mut material_patches = BTreeMap::new();
        for (name, ov) in materials {
            let key = format!("objects[{i}].materials.{}", toml_key(name));
            let unknown = |available| SceneError::UnknownModelMaterial {
                at: source.display_path(),
                line: None,
                key: key.clone(),
                model: model.display_path().display().to_string(),
                wanted: format!("\"{name}\""),
                available,
            };
            match (model_material_index(names, name), *strictness) {
                (Ok(index), _) => {
                    if let Some(other) = materials
                        .keys()
                        .take_while(|k| *k != name)
                        .find(|k| model_material_index(names, k) == Ok(index))
                    {
                        let duplicate = SceneError::DuplicateModelMaterial {
                            at: source.display_path(),
                            line: None,
                            key: key.clone(),
                            model: model.display_path().display().to_string(),
                            other: other.clone(),
                        };
                        match strictness {
                            Strictness::Refuse => return Err(duplicate),
                            Strictness::Warn => {
                                warnings.push(format!("{duplicate} (the first applies)"));
                                continue;
                            }
                        }
                    }
                    material_patches.insert(index, ov.resolve(base)?);
                }
                (Err(available), Strictness::Refuse) => return Err(unknown(available)),
                (Err(available), Strictness::Warn) => {
                    warnings.push(format!("{} (the override is kept, and applies to nothing)", unknown(available)))
                }
            }
        }
        Ok(material_patches)
    }
}

/// With `camera.frame`, replaces the camera by one looking at the bounds of every object.
fn frame_camera(desc: &mut SceneDesc, objects: &[Object]) {
    if desc.camera.frame
        && let Some((centre, radius)) = framing::bounds(objects)
    {
        let aspect = desc.render.width as f32 / desc.render.height.max(1) as f32;
        desc.camera = framing::frame_along(&desc.camera, centre, radius, desc.camera.view.direction(), aspect);
    }
}

/// `[[post.passes]]`, each with its name made unique in the frame and its shader resolved; the
/// shaders themselves are read by [`Scene::load_user_passes`].
fn user_passes_of(desc: &SceneDesc, base: &AssetPath) -> Result<Vec<UserPass>, SceneError> {
    let names = crate::settings::user_pass::unique_names(&desc.post.passes, &is_reserved_target);
    let mut user_passes = Vec::with_capacity(names.len());
    for (p, name) in desc.post.passes.iter().zip(names) {
        user_passes.push(UserPass { name, path: base.join(&p.shader)?, shader: None, error: None, warnings: vec![] });
    }
    Ok(user_passes)
}

/// A glTF light placed by the object's `world`. KHR_lights_punctual's candela is taken as W/sr
/// and its lux as W/m², 1:1 (README "glTF"); a ranged light keeps the spec's window.
fn light_from_model(l: &crate::gltf_import::ModelLight, world: glam::Mat4) -> LightDesc {
    use crate::gltf_import::ModelLightKind;
    let direction = world.transform_vector3(l.direction).try_normalize().unwrap_or(l.direction);
    let ranged = l.range > 0.0;
    let position = Some(world.transform_point3(l.position).to_array());
    let base = LightDesc { color: l.color, intensity: l.intensity, ..LightDesc::default() };
    match l.kind {
        ModelLightKind::Point => LightDesc {
            position,
            range: ranged.then_some(l.range),
            range_window: ranged.then_some(RangeWindow::Gltf),
            ..base
        },
        ModelLightKind::Spot { inner_cone_angle, outer_cone_angle } => LightDesc {
            kind: LightKind::Spot,
            position,
            range: ranged.then_some(l.range),
            range_window: ranged.then_some(RangeWindow::Gltf),
            direction: Some(direction.to_array()),
            inner_cone_deg: Some(inner_cone_angle.to_degrees()),
            outer_cone_deg: Some(outer_cone_angle.to_degrees()),
            ..base
        },
        ModelLightKind::Directional => {
            LightDesc { kind: LightKind::Directional, direction: Some(direction.to_array()), ..base }
        }
    }
}
