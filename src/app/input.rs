//! Viewport input and what the user drops or picks there: keys, framing and resetting the
//! camera, selecting and highlighting a glTF material, dropped files, overlays.

use super::*;

impl Workbench {
    pub(super) fn show_overlay(&mut self, ui: &egui::Ui, text: String) {
        self.overlay = Some((text, ui.input(|i| i.time) + 1.5));
        self.dirty = true;
    }

    pub(super) fn toggle(&mut self, ui: &egui::Ui, what: &str, on: bool) {
        self.show_overlay(ui, format!("{what}: {}", if on { "on" } else { "off" }));
    }

    pub(super) fn keys(&mut self, ui: &egui::Ui) {
        // Undo and redo work from anywhere but a text field, which has its own undo.
        if ui.ctx().egui_wants_keyboard_input() {
            return;
        }
        let redo = ui.input_mut(|i| {
            i.consume_shortcut(&egui::KeyboardShortcut::new(
                egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
                egui::Key::Z,
            ))
        });
        let undo =
            ui.input_mut(|i| i.consume_shortcut(&egui::KeyboardShortcut::new(egui::Modifiers::COMMAND, egui::Key::Z)));
        let save =
            ui.input_mut(|i| i.consume_shortcut(&egui::KeyboardShortcut::new(egui::Modifiers::COMMAND, egui::Key::S)));
        if save {
            let path = PathBuf::from(self.path_field.trim());
            self.save(&path);
            let text = match (&self.file_error, &self.prompt) {
                (Some(_), _) => "not saved: see the menu bar".to_string(),
                (None, Some(_)) => "Save has a question first".to_string(),
                (None, None) => format!("saved {}", path.display()),
            };
            self.show_overlay(ui, text);
        }
        if redo {
            let done = self.redo();
            self.show_overlay(ui, if done { "redo".into() } else { "nothing to redo".into() });
        } else if undo {
            let done = self.undo();
            self.show_overlay(ui, if done { "undo".into() } else { "nothing to undo".into() });
        }
        let pressed = |k| ui.input(|i| i.key_pressed(k) && !i.modifiers.command);
        if pressed(egui::Key::Num1) {
            self.scene.desc.post.hdr = !self.scene.desc.post.hdr;
            let on = self.scene.desc.post.hdr;
            self.toggle(ui, "HDR", on);
        }
        if pressed(egui::Key::Num2) {
            let b = &mut self.scene.desc.post.bloom;
            b.enabled = !b.enabled;
            let on = b.enabled;
            self.toggle(ui, "bloom", on);
        }
        if pressed(egui::Key::Num5) {
            let s = &mut self.scene.desc.post.shafts;
            s.enabled = !s.enabled;
            let on = s.enabled;
            self.toggle(ui, "sun shafts", on);
        }
        // The seed's keys 3 and 4 toggled the roughness and metallic maps; they now show them.
        for (key, view) in [(egui::Key::Num3, DebugView::Roughness), (egui::Key::Num4, DebugView::Metallic)] {
            if pressed(key) {
                let current = &mut self.scene.desc.render.debug_view;
                let on = *current != view;
                *current = if on { view } else { DebugView::Off };
                // A view, not an edit: no undo step.
                self.dirty = true;
                let what = format!("{} view", view.name());
                self.show_overlay(ui, format!("{what} {}", if on { "on" } else { "off" }));
            }
        }
        if pressed(egui::Key::X) && self.compare.a.is_some() {
            let p = &mut self.compare.params;
            if p.view != compare::CompareView::Toggle {
                p.view = compare::CompareView::Toggle;
                p.show_a = true;
            } else {
                p.show_a = !p.show_a;
            }
            self.compare.active = true;
            let which = if self.compare.params.show_a { "A (the reference)" } else { "B (the live frame)" };
            self.show_overlay(ui, format!("showing {which}"));
        }
        if pressed(egui::Key::Z) && self.inspector.view != inspector::ImageView::default() {
            self.inspector.view = inspector::ImageView::default();
            self.show_overlay(ui, "image view: fit".into());
        }
        if pressed(egui::Key::F) {
            self.frame_scene();
            self.show_overlay(ui, "framed the scene".into());
        }
        if pressed(egui::Key::Home) {
            self.reset_camera();
            self.show_overlay(ui, "camera reset".into());
        }
        // WASD moves the orbit target in the view plane; Q/E down and up; Shift is faster.
        let dt = ui.input(|i| i.stable_dt).min(0.1);
        let speed = if ui.input(|i| i.modifiers.shift) { 4.0 } else { 1.0 } * self.orbit.distance * dt;
        let forward = (self.orbit.target - self.orbit.position()).normalize_or_zero();
        let right = forward.cross(glam::Vec3::Y).normalize_or_zero();
        let mut moved = glam::Vec3::ZERO;
        for (k, dir) in [
            (egui::Key::W, forward),
            (egui::Key::S, -forward),
            (egui::Key::D, right),
            (egui::Key::A, -right),
            (egui::Key::E, glam::Vec3::Y),
            (egui::Key::Q, -glam::Vec3::Y),
        ] {
            if ui.input(|i| i.key_down(k) && !i.modifiers.command) {
                moved += dir;
            }
        }
        if moved != glam::Vec3::ZERO {
            self.orbit.target += moved * speed;
            self.dirty = true;
            ui.ctx().request_repaint();
        }
    }

    /// F: the whole scene fills the view.
    pub fn frame_scene(&mut self) {
        let Some((centre, radius)) = crate::scene::framing::bounds(&self.scene.objects) else { return };
        // The same framing as `[camera] frame = true`, along the current view direction.
        let camera = &mut self.scene.desc.camera;
        self.orbit.write_to(camera);
        let toward_eye = self.orbit.position() - self.orbit.target;
        let aspect = self.viewport.rect.map_or(16.0 / 9.0, |r| r.width() / r.height().max(1.0));
        let framed = crate::scene::framing::frame_along(camera, centre, radius, toward_eye, aspect);
        (camera.near, camera.far) = (framed.near, framed.far);
        self.orbit = Orbit::from_camera(&framed);
        self.changed();
    }

    /// Selects glTF material `material` of object `object` for the Material panel (`None`: no
    /// part), and tints its parts in the viewport for a moment.
    pub fn select_model_material(&mut self, object: usize, material: Option<usize>, now: f64) {
        self.selected = object;
        self.selected_material = material;
        self.highlight = material.map(|m| (object, m, now + 0.8));
    }

    /// Lints the selected glTF material as it now renders (its override applied), after an edit
    /// settled: the model's images are the ones the renderer decoded, a replacement is read.
    pub(super) fn relint_selected_model_material(&mut self) {
        if let Some(index) = self.selected_material {
            self.relint_model_material(self.selected, index);
        }
    }

    /// Lints glTF material `index` of object `object` as it now renders.
    pub(super) fn relint_model_material(&mut self, object: usize, index: usize) {
        let Some(o) = self.scene.objects.get(object) else { return };
        let (MeshRef::Gltf(path), true) = (&o.mesh, o.model_materials) else { return };
        let Some(model) = self.renderer.loaded_model(path) else { return };
        let Some(own) = model.materials.get(index) else { return };
        let mut m = own.clone();
        if let Some(patch) = o.material_patches.get(&index) {
            patch.apply(&mut m);
        }
        let load = |s: &crate::material::MapSource| match s {
            crate::material::MapSource::Gltf { image, .. } => {
                model.images.get(*image)?.clone().map(|img| (Vec::new(), img))
            }
            crate::material::MapSource::File(p) => {
                let bytes = p.read_bytes().ok()?;
                let img = crate::map_image::decode(&bytes).ok()?;
                Some((bytes, img))
            }
        };
        let fresh = crate::material::lint::lint(&m, &load);
        let part = crate::scene::MaterialPart { object, gltf_material: Some(index) };
        self.lint.retain(|(p, _)| *p != part);
        self.lint.extend(fresh.into_iter().map(|w| (part, w)));
    }

    /// The glTF material whose parts the viewport tints now, as (object, material index).
    pub fn highlighted(&self, now: f64) -> Option<(usize, usize)> {
        self.highlight.filter(|h| now < h.2).map(|(o, m, _)| (o, m))
    }

    /// Back to the camera as loaded or last saved.
    pub fn reset_camera(&mut self) {
        self.orbit = Orbit::from_camera(&self.home);
        self.changed();
    }

    /// Lights the scene by the map at `path` (dropped on the window or chosen in the
    /// Environment panel): one undoable edit; a map that fails to load shows its error and the
    /// last good frame stays.
    pub(super) fn use_environment_map(&mut self, path: &std::path::Path) {
        self.scene.desc.environment.map = Some(path.display().to_string());
        self.scene.sync_environment_map();
        self.changed();
    }

    pub(super) fn dropped_files(&mut self, ui: &egui::Ui) {
        let dropped: Vec<PathBuf> = ui.input(|i| i.raw.dropped_files.iter().map(|f| f.path().to_path_buf()).collect());
        // A file a texture slot of the Material panel took is its texture.
        if model_material::texture_took_drop(ui.ctx()) {
            return;
        }
        for path in dropped {
            let lower = path.to_string_lossy().to_ascii_lowercase();
            if [".toml", ".gltf", ".glb"].iter().any(|e| lower.ends_with(e)) {
                self.open(ui.ctx(), &path);
            } else if [".hdr", ".exr"].iter().any(|e| lower.ends_with(e)) {
                self.use_environment_map(&path);
            } else if self.selected_material.is_some() && model_material::is_image_path(&path) {
                // No slot was under the pointer where it was dropped.
                self.file_error = Some(format!(
                    "{}: drop an image onto a texture slot of the Material panel to use it there",
                    path.display()
                ));
            } else {
                self.file_error = Some(format!(
                    "{}: only .toml scenes, .gltf/.glb models and .hdr/.exr environment maps open here",
                    path.display()
                ));
            }
        }
    }
}
