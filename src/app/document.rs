//! The document: the scene file the workbench edits, what an undo step snapshots, and saving.

use std::path::{Path, PathBuf};

use crate::material::Material;
use crate::scene::{CameraDesc, Scene, SceneDesc};

/// Every parameter the panels edit: the scene description (camera aside, which is not an undo
/// step) and each object's material. Undo snapshots this; saving writes it.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    pub desc: SceneDesc,
    pub materials: Vec<Material>,
}

impl Params {
    pub fn of(scene: &Scene) -> Self {
        let mut desc = scene.desc.clone();
        desc.camera = CameraDesc::default();
        // Time is like the camera: continuous mode advances it every frame, which is no edit.
        desc.render.time = 0.0;
        // So is the debug view: looking at the roughness is no edit of the scene.
        desc.render.debug_view = crate::settings::DebugView::Off;
        // A material's shader is the file's, not an edit: a refresh after a save is no undo step.
        let materials = scene.objects.iter().map(|o| Self::material_form(&o.material)).collect();
        Params { desc, materials }
    }

    /// `m` as an undo step holds it: without its loaded shader (the file's, not an edit), and
    /// normalised, so that a value typed back to what the file says is no edit.
    pub fn material_form(m: &Material) -> Material {
        let mut m = m.clone();
        (m.shader, m.shader_error) = (None, None);
        m.desc = m.normalised_desc();
        m
    }

    /// Whether `self` and `other` hold the same objects, passes and material files, so that one
    /// can be applied over a scene built from the other ([`Params::apply`] keeps the objects).
    pub fn same_structure(&self, other: &SceneDesc) -> bool {
        let objects = |d: &SceneDesc| -> Vec<(String, Option<String>)> {
            d.objects
                .iter()
                .map(|o| {
                    let file = match &o.material {
                        Some(crate::scene::MaterialRef::Path(p)) => Some(p.clone()),
                        Some(crate::scene::MaterialRef::Inline(_)) => Some(String::new()),
                        None => None,
                    };
                    (o.mesh.clone(), file)
                })
                .collect()
        };
        let passes = |d: &SceneDesc| -> Vec<String> { d.post.passes.iter().map(|p| p.shader.clone()).collect() };
        objects(&self.desc) == objects(other) && passes(&self.desc) == passes(other)
    }

    /// Puts these parameters back into `scene`, keeping its camera, time and debug view.
    pub fn apply(&self, scene: &mut Scene) {
        let (camera, time, view) = (scene.desc.camera.clone(), scene.desc.render.time, scene.desc.render.debug_view);
        scene.desc = self.desc.clone();
        scene.desc.camera = camera;
        scene.desc.render.time = time;
        scene.desc.render.debug_view = view;
        for (o, m) in scene.objects.iter_mut().zip(&self.materials) {
            let (shader, error) = (o.material.shader.take(), o.material.shader_error.take());
            o.material = m.clone();
            (o.material.shader, o.material.shader_error) = (shader, error);
        }
        scene.sync_environment_map();
        scene.sync_model_materials();
    }
}

/// Writes a material's edited constants back into its description, which is what saving and
/// exporting write (`Scene::resolved_desc` inlines descriptions).
pub fn sync_material_desc(m: &mut Material) {
    m.desc = m.normalised_desc();
}

#[derive(Debug, thiserror::Error)]
pub enum SaveError {
    #[error("{path}: {message}")]
    Write { path: PathBuf, message: String },
}

/// The scene TOML of `scene` as it would be saved to `path`: the format `kiln render` reads,
/// materials inlined and every path rewritten to resolve from the file's folder.
pub fn scene_toml(scene: &Scene, path: &Path) -> Result<String, SaveError> {
    scene_text(scene, path, Scene::resolved_desc)
}

/// The scene TOML the workbench saves to `path`: as [`scene_toml`], but an object whose material
/// comes from a file keeps naming it (its edits go into that file).
pub fn saved_scene_toml(scene: &Scene, path: &Path) -> Result<String, SaveError> {
    scene_text(scene, path, Scene::saved_desc)
}

fn scene_text(scene: &Scene, path: &Path, desc_in: fn(&Scene, &Path) -> SceneDesc) -> Result<String, SaveError> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut desc = desc_in(scene, dir);
    // The workbench's debug view is how the user looks, not what the scene is (an export's
    // settings.toml does record it, so that bundle reproduces).
    desc.render.debug_view = crate::settings::DebugView::Off;
    let body =
        toml::to_string(&desc).map_err(|e| SaveError::Write { path: path.to_path_buf(), message: e.to_string() })?;
    Ok(format!(
        "# Saved by the Kiln workbench from {}. `kiln render` and `kiln` read it.\n{body}",
        scene.source.display_path().display()
    ))
}

/// Saves `scene` to `path`, materials inlined.
pub fn save_scene(scene: &Scene, path: &Path) -> Result<(), SaveError> {
    let text = scene_toml(scene, path)?;
    // Atomic: a failed save (disk full, no permission) leaves the file on disk as it was.
    crate::atomic_file::write(path, text)
        .map_err(|e| SaveError::Write { path: path.to_path_buf(), message: e.source.to_string() })
}

/// The window title: the file name, with `*` while there are unsaved changes.
pub fn title(path: Option<&Path>, source: &str, unsaved: bool) -> String {
    let name = path
        .and_then(|p| p.file_name())
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| source.to_string());
    format!("{}{name} — Kiln", if unsaved { "*" } else { "" })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_title_marks_unsaved_changes() {
        assert_eq!(title(Some(Path::new("/a/b/scene.toml")), "x", false), "scene.toml — Kiln");
        assert_eq!(title(Some(Path::new("/a/b/scene.toml")), "x", true), "*scene.toml — Kiln");
        assert_eq!(title(None, "default scene", true), "*default scene — Kiln");
    }

    #[test]
    fn params_apply_keeps_the_camera_and_restores_materials() {
        let text =
            "[camera]\nposition = [1.0, 2.0, 3.0]\n[[objects]]\nmesh = \"sphere\"\nmaterial = { roughness = 0.2 }\n";
        let mut scene = Scene::from_text(crate::assets::AssetPath::File("t.toml".into()), text, &[]).unwrap();
        let before = Params::of(&scene);
        scene.objects[0].material.roughness = 0.9;
        scene.desc.post.exposure_ev = 2.0;
        scene.desc.camera.position = [5.0, 5.0, 5.0];
        before.apply(&mut scene);
        assert_eq!(scene.objects[0].material.roughness, 0.2);
        assert_eq!(scene.desc.post.exposure_ev, 0.0);
        assert_eq!(scene.desc.camera.position, [5.0, 5.0, 5.0], "the camera is not a parameter edit");
    }
}
