//! The one reaction to changed files under a running session, shared by the workbench,
//! `kiln watch` and `kiln bench --soak`: the renderer rebuilds the passes whose shaders changed
//! and forgets its copies of changed maps, models and the environment map (read again by the
//! next frame); the scene is loaded again, or left to the front end to merge, by the front
//! end's policy; the user's shaders are read again; and whatever fails keeps its last good state
//! (a scene that no longer loads, a user shader that no longer validates, a half-written map).

use std::path::{Path, PathBuf};

use crate::render::{FileChanges, Renderer};
use crate::scene::{Scene, SceneError};
use crate::toml_doc::Override;

/// What a front end does when a file the scene is loaded from changed (the scene file, or a
/// material file, model or map it names).
#[derive(Debug, Clone, Copy)]
pub enum OnSceneFiles<'a> {
    /// Load the scene again (`kiln watch`, the soak): the file wins. An override of a material
    /// a changed model no longer has becomes a warning ([`Scene::reload`]).
    Reload { path: Option<&'a Path>, overrides: &'a [Override] },
    /// Leave the scene as it is: the front end merges the files into its document itself (the
    /// workbench, which keeps unsaved edits and asks).
    Merge,
}

/// What happened to the scene.
#[derive(Debug)]
pub enum SceneReaction {
    /// No file it is loaded from changed.
    Unchanged,
    /// Loaded again; the reload's warnings.
    Reloaded { warnings: Vec<String> },
    /// It no longer loads: the last good scene keeps rendering.
    KeptLastGood(SceneError),
    /// Files it is loaded from changed, for the front end to merge ([`OnSceneFiles::Merge`]).
    ToMerge,
}

/// What one batch of changed files did.
#[derive(Debug)]
pub struct Reaction {
    /// What the renderer rebuilt and dropped.
    pub files: FileChanges,
    pub scene: SceneReaction,
    /// The scene's user shaders were read again (a `.wgsl` file changed, and the scene was not
    /// loaded again, which reads them anyway).
    pub user_shaders_read: bool,
    /// User shaders that do not validate now, each keeping its last good version.
    pub user_shader_errors: Vec<String>,
}

/// Reacts to `changed` files: see the module's header.
pub fn react_to_changes(
    renderer: &mut Renderer,
    scene: &mut Scene,
    changed: &[PathBuf],
    on_scene_files: OnSceneFiles,
) -> Reaction {
    let files = renderer.apply_file_changes(changed);
    let reaction = match (files.scene_needs_reload(), on_scene_files) {
        (false, _) => SceneReaction::Unchanged,
        (true, OnSceneFiles::Merge) => SceneReaction::ToMerge,
        (true, OnSceneFiles::Reload { path, overrides }) => match reload_scene(path, overrides, scene) {
            Ok(reloaded) => {
                let warnings = reloaded.warnings.clone();
                *scene = reloaded;
                SceneReaction::Reloaded { warnings }
            }
            Err(e) => SceneReaction::KeptLastGood(e),
        },
    };
    let reloaded = matches!(reaction, SceneReaction::Reloaded { .. });
    let user_shaders_read = !reloaded && files.user_shaders_need_refresh() && scene.has_user_shaders();
    if user_shaders_read {
        scene.refresh_user_shaders();
    }
    let user_shader_errors = scene.user_shader_errors();
    Reaction { files, scene: reaction, user_shaders_read, user_shader_errors }
}

/// The scene loaded again from `path` under a running session ([`Scene::reload`]), each user
/// shader that no longer validates keeping its version from `last_good`: how every front end
/// loads a changed scene file, the workbench too when it is told to load it.
pub fn reload_scene(path: Option<&Path>, overrides: &[Override], last_good: &Scene) -> Result<Scene, SceneError> {
    Ok(Scene::reload(path, overrides)?.with_last_good_user_shaders(last_good))
}
