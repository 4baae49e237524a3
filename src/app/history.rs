//! The document and its history: opening a scene or a model, undo and redo, and whether there
//! are unsaved edits (the window's title says so).

use super::*;

impl Workbench {
    /// Marks the document changed after a value was set from outside the panels (what each
    /// panel does after its edit): the next UI pass renders it and records the undo step.
    pub fn edited(&mut self) {
        self.changed();
    }

    /// Whether the scene or camera differ from what was last loaded or saved.
    pub fn unsaved(&self) -> bool {
        Params::of(&self.scene) != self.saved.0 || self.orbit != self.saved.1
    }

    /// Whether there are steps to undo.
    pub fn can_undo(&self) -> bool {
        self.undo.can_undo()
    }

    /// The window title: the scene's file, `*` while it has unsaved changes.
    pub fn title(&self) -> String {
        self.title_with(self.unsaved())
    }

    pub(super) fn title_with(&self, unsaved: bool) -> String {
        let source = self.scene.source.display_path();
        let name = source.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into());
        document::title(self.path.as_deref(), &name, unsaved)
    }

    /// Re-renders on the next pass.
    pub(super) fn changed(&mut self) {
        self.dirty = true;
        self.save_list_stale = true;
    }

    /// Loads a scene file (TOML) or a glTF model (shown alone on the default stage); on failure
    /// the current scene stays and the error is shown.
    pub fn open(&mut self, ctx: &egui::Context, path: &Path) {
        let is_model = crate::scene::is_model_path(path);
        let loaded =
            if is_model { self.scene_for_model(path) } else { Scene::load(Some(path), &[]).map_err(|e| e.to_string()) };
        match loaded {
            Ok(scene) => {
                // A model must also be readable as a mesh before it replaces the scene.
                if let Some(e) = scene.objects.iter().find_map(|o| match &o.mesh {
                    crate::scene::MeshRef::Gltf(p) => crate::gltf_import::load_model(p).err(),
                    _ => None,
                }) {
                    self.file_error = Some(format!("{e} (the current scene stays)"));
                    return;
                }
                self.path = (!is_model).then(|| path.to_path_buf());
                self.replace_scene(scene);
                // A model's scene saves beside it as TOML, never over the model.
                let field = if is_model { path.with_extension("toml") } else { path.to_path_buf() };
                self.path_field = field.display().to_string();
                self.file_error = None;
                self.start_watching(ctx, self.debounce);
            }
            Err(e) => self.file_error = Some(format!("{e} (the current scene stays)")),
        }
    }

    /// A scene holding one glTF model, with the current scene's camera, lights and settings.
    pub(super) fn scene_for_model(&self, path: &Path) -> Result<Scene, String> {
        let mut desc = self.scene.desc.clone();
        let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        desc.objects = vec![crate::scene::ObjectDesc {
            name: path.file_stem().map(|s| s.to_string_lossy().into_owned()),
            mesh: abs.display().to_string(),
            ..Default::default()
        }];
        // Framed by its bounds, whatever its units: from the current view direction.
        let c = &desc.camera;
        let toward_eye = glam::Vec3::from(c.position) - glam::Vec3::from(c.target);
        desc.camera.view = crate::scene::framing::CameraView::ALL
            .into_iter()
            .max_by(|a, b| a.direction().dot(toward_eye).total_cmp(&b.direction().dot(toward_eye)))
            .unwrap_or_default();
        desc.camera.frame = true;
        let source = crate::assets::AssetPath::File(abs.with_extension("toml"));
        Scene::from_desc(source, desc).map_err(|e| e.to_string())
    }

    pub(super) fn replace_scene(&mut self, scene: Scene) {
        self.orbit = Orbit::from_camera(&scene.desc.camera);
        self.home = scene.desc.camera.clone();
        self.saved = (Params::of(&scene), self.orbit);
        self.undo.reset(self.saved.0.clone());
        self.selected = 0;
        self.selected_material = None;
        self.highlight = None;
        self.lint = scene.material_warnings_by_part();
        self.disk = files::DiskState::of(&scene);
        self.prompt = None;
        self.material_notices.clear();
        self.scene = scene;
        self.changed();
    }

    pub fn undo(&mut self) -> bool {
        match self.undo.undo(&Params::of(&self.scene)) {
            Some(p) => {
                self.restore(&p);
                true
            }
            None => false,
        }
    }

    pub fn redo(&mut self) -> bool {
        match self.undo.redo(&Params::of(&self.scene)) {
            Some(p) => {
                self.restore(&p);
                true
            }
            None => false,
        }
    }

    /// Puts an undo step's parameters back, and lints again each glTF material whose override
    /// the step changed (of any object, not only the selected one).
    pub(super) fn restore(&mut self, p: &Params) {
        let Some(rebuilt) = self.rebuild_for(p) else { return };
        let before: Vec<_> = self.scene.objects.iter().map(|o| o.material_patches.clone()).collect();
        p.apply(&mut self.scene);
        let mut changed = Vec::new();
        for (object, (o, was)) in self.scene.objects.iter().zip(&before).enumerate() {
            let indices: std::collections::BTreeSet<usize> =
                o.material_patches.keys().chain(was.keys()).copied().collect();
            changed
                .extend(indices.into_iter().filter(|i| o.material_patches.get(i) != was.get(i)).map(|i| (object, i)));
        }
        for (object, index) in changed {
            self.relint_model_material(object, index);
        }
        if rebuilt {
            self.scene.refresh_user_shaders();
        }
        self.changed();
    }
}
