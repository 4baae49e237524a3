//! The panels: menu bar (file, undo, camera, continuous), scene, material, post, bloom, shafts,
//! lighting, inspector, export, shaders, frame and files.
//!
//! Every slider shows its unit and a tooltip, and a double-click resets it to the format's default
//! (the value a scene file gets when it leaves the key out).

use eframe::egui;

use super::Workbench;
use super::document::sync_material_desc;
use super::model_material::model_material_ui;
use super::settings_ui::{
    bloom_ui, color_edit, debug_view_ui, environment_ui, lighting_ui, param, params_ui, post_ui, shafts_ui, stale_ui,
    user_passes_ui,
};
use crate::material::{DEFAULT_ALBEDO, DEFAULT_ROUGHNESS, Material};
use crate::scene::{LightDesc, MaterialRef, MeshRef, Scene};
use crate::settings::BrdfModel;

/// Cancelled, or no dialog could open: rfd cannot tell the two apart.
const NO_FILE_CHOSEN: &str = "no file chosen. Without xdg-desktop-portal no file dialog opens on Linux: \
                              type a path in the field and press Open or Save, or drop a file on the window";

impl Workbench {
    pub(super) fn menu_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            ui.add(egui::TextEdit::singleline(&mut self.path_field).desired_width(260.0).hint_text("scene.toml"))
                .on_hover_text("Scene (.toml) or model (.gltf/.glb) to open, or where to save. Files can also be dropped on the window.");
            if ui.button("Open…").on_hover_text("Choose a scene or model in the system's file dialog (xdg-desktop-portal on Linux)").clicked() {
                let picked = rfd::FileDialog::new()
                    .add_filter("Kiln scene or glTF model", &["toml", "gltf", "glb"])
                    .set_directory(std::env::current_dir().unwrap_or_default())
                    .pick_file();
                match picked {
                    Some(path) => self.open(ui.ctx(), &path),
                    None => self.file_error = Some(NO_FILE_CHOSEN.into()),
                }
            }
            if ui.button("Save as…").on_hover_text("Choose where to save the scene in the system's file dialog").clicked() {
                let picked = rfd::FileDialog::new().add_filter("Kiln scene", &["toml"]).set_file_name("scene.toml").save_file();
                match picked {
                    Some(path) => {
                        self.path_field = path.display().to_string();
                        self.save(&path);
                    }
                    None => self.file_error = Some(NO_FILE_CHOSEN.into()),
                }
            }
            if ui.button("Open").on_hover_text("Load the file named on the left").clicked() {
                let path = std::path::PathBuf::from(self.path_field.trim());
                self.open(ui.ctx(), &path);
            }
            if ui.button("Save").on_hover_text("Write the scene TOML (kiln render reads it) to the file named on the left").clicked() {
                let path = std::path::PathBuf::from(self.path_field.trim());
                self.save(&path);
            }
            ui.separator();
            if ui.add_enabled(self.undo.can_undo(), egui::Button::new("Undo")).on_hover_text("Ctrl+Z").clicked() {
                self.undo();
            }
            if ui.add_enabled(self.undo.can_redo(), egui::Button::new("Redo")).on_hover_text("Ctrl+Shift+Z").clicked() {
                self.redo();
            }
            ui.separator();
            if ui.button("Frame scene").on_hover_text("F").clicked() {
                self.frame_scene();
            }
            if ui.button("Reset camera").on_hover_text("Home: the camera as loaded or last saved").clicked() {
                self.reset_camera();
            }
            ui.checkbox(&mut self.hud, "HUD").on_hover_text("frame time, per-pass times, resolution and adapter over the viewport");
            ui.checkbox(&mut self.continuous, "continuous")
                .on_hover_text("Render every frame, for timing. Off: render only when something changed.");
                ui.separator();
            // What Save writes, before it writes; truncated on the menu's row, so that an edit
            // never moves the viewport.
            let unsaved = self.unsaved();
            let line = match (unsaved, &self.save_status) {
                (true, _) if !self.save_list.is_empty() => {
                    let names: Vec<String> = self.save_list.iter().map(|p| p.display().to_string()).collect();
                    format!("Save writes {}", names.join(", "))
                }
                (true, _) => "unsaved edits".to_string(),
                (false, Some(status)) => status.clone(),
                (false, None) => "no unsaved edits".to_string(),
            };
            ui.add(egui::Label::new(egui::RichText::new(line).small()).truncate());
        });
        if let Some(e) = &self.file_error {
            ui.colored_label(egui::Color32::LIGHT_RED, e);
        }
        self.material_notices_ui(ui);
    }

    pub(super) fn side_panel(&mut self, ui: &mut egui::Ui) {
        let mut changed = false;
        egui::CollapsingHeader::new("Scene").default_open(true).show(ui, |ui| changed |= self.scene_panel(ui));
        egui::CollapsingHeader::new("Material").default_open(true).show(ui, |ui| changed |= self.material_panel(ui));
        let has_environment = self.scene.environment_map.is_some();
        let desc = &mut self.scene.desc;
        // A view, not an edit: no undo step (document::Params leaves it out).
        egui::CollapsingHeader::new("Debug view (3, 4)").id_salt("debug view").show(ui, |ui| {
            if debug_view_ui(ui, &mut desc.render.debug_view, has_environment) {
                self.dirty = true;
            }
        });
        let desc = &mut self.scene.desc;
        egui::CollapsingHeader::new("Post").default_open(true).show(ui, |ui| changed |= post_ui(ui, &mut desc.post));
        egui::CollapsingHeader::new("Bloom (2)").show(ui, |ui| changed |= bloom_ui(ui, &mut desc.post.bloom));
        egui::CollapsingHeader::new("Sun shafts (5)").show(ui, |ui| changed |= shafts_ui(ui, &mut desc.post.shafts));
        egui::CollapsingHeader::new("Environment").show(ui, |ui| {
            if ui
                .button("Open map…")
                .on_hover_text("an equirectangular .hdr or .exr; or drop one on the window")
                .clicked()
                && let Some(path) = rfd::FileDialog::new().add_filter("environment map", &["hdr", "exr"]).pick_file()
            {
                self.use_environment_map(&path);
            }
            if environment_ui(ui, &mut self.scene.desc.environment) {
                changed = true;
                // The map is a path: resolve it as the scene file's own would be.
                self.scene.sync_environment_map();
            }
        });
        let stale = self.scene.user_shader_errors().len();
        let heading = if stale > 0 { format!("Your passes — {stale} STALE") } else { "Your passes".to_string() };
        egui::CollapsingHeader::new(heading)
            .id_salt("user passes")
            .default_open(!self.scene.user_passes.is_empty())
            .show(ui, |ui| {
                let Scene { desc, user_passes, .. } = &mut self.scene;
                changed |= user_passes_ui(ui, &mut desc.post.passes, user_passes, &mut desc.render.time);
            });
        let desc = &mut self.scene.desc;
        egui::CollapsingHeader::new("Lighting")
            .show(ui, |ui| changed |= lighting_ui(ui, &mut desc.render, &mut desc.environment));
        egui::CollapsingHeader::new("Shadows")
            .show(ui, |ui| changed |= super::settings_ui::shadows_ui(ui, &mut desc.render.shadows));
        egui::CollapsingHeader::new("Inspector").show(ui, |ui| self.inspector_panel(ui));
        egui::CollapsingHeader::new("Compare (A/B)").id_salt("compare").show(ui, |ui| self.compare_panel(ui));
        egui::CollapsingHeader::new("Export reference").show(ui, |ui| self.export_panel(ui));
        egui::CollapsingHeader::new(self.shaders_heading()).id_salt("shaders").show(ui, |ui| self.shaders_panel(ui));
        // Closed by default: its numbers change every frame.
        egui::CollapsingHeader::new("Frame").show(ui, |ui| self.frame_panel(ui));
        if changed {
            self.changed();
        }
    }

    fn scene_panel(&mut self, ui: &mut egui::Ui) -> bool {
        let mut changed = false;
        ui.label("Objects (click one here or in the viewport)");
        let before = self.selected;
        for (i, o) in self.scene.objects.iter().enumerate() {
            ui.selectable_value(&mut self.selected, i, &o.name);
        }
        if self.selected != before {
            self.selected_material = None;
        }
        self.model_materials_list(ui);
        ui.separator();
        let mut remove = None;
        for (i, l) in self.scene.desc.lights.iter_mut().enumerate() {
            let title = format!("Light {i} ({})", l.kind.name());
            egui::CollapsingHeader::new(title).id_salt(("light", i)).show(ui, |ui| {
                changed |= super::settings_ui::light_ui(ui, l);
                if ui.button("Remove light").clicked() {
                    remove = Some(i);
                }
            });
        }
        if let Some(i) = remove {
            self.scene.desc.lights.remove(i);
            changed = true;
        }
        if self.scene.desc.lights.len() < crate::render::scene_gpu::MAX_LIGHTS && ui.button("Add light").clicked() {
            self.scene.desc.lights.push(LightDesc::point([2.0, 2.0, 2.0]));
            changed = true;
        }
        changed
    }

    fn material_panel(&mut self, ui: &mut egui::Ui) -> bool {
        let mut changed = self.brdf_picker(ui);
        let Some(o) = self.scene.objects.get(self.selected) else {
            ui.label("the scene has no objects");
            return false;
        };
        if matches!(o.mesh, MeshRef::Gltf(_)) {
            if o.model_materials {
                return self.model_material_panel(ui) || changed;
            }
            // One material for every part: offer the model's own back.
            if ui
                .button("Use the model's own materials")
                .on_hover_text("drop this object's material; each part draws with its glTF material")
                .clicked()
            {
                if let Some(d) = self.scene.desc.objects.get_mut(self.selected) {
                    d.material = None;
                }
                self.scene.sync_model_materials();
                return true;
            }
        }
        self.material_file_ui(ui);
        let Some(o) = self.scene.objects.get_mut(self.selected) else { return changed };
        ui.label(format!("{} — material {}", o.name, o.material.name));
        let m = &mut o.material;
        changed |= material_factors_ui(ui, m);
        changed |= material_shader_ui(ui, m);
        changed = map_toggles_ui(ui, m, changed);
        maps_list_ui(ui, m);
        // The lint of the material as loaded (albedo looking sRGB, metallic not near 0 or 1, …).
        lint_ui(ui, &self.lint, crate::scene::MaterialPart { object: self.selected, gltf_material: None });
        // Warnings the material module reports.
        for (key, message) in m.desc.problems() {
            ui.colored_label(egui::Color32::YELLOW, format!("{key}: {message}"));
        }
        changed
    }

    /// The BRDF model: the scene's ([render] brdf), chosen here next to the parameters it shapes.
    fn brdf_picker(&mut self, ui: &mut egui::Ui) -> bool {
        let mut changed = false;
        let r = &mut self.scene.desc.render;
        egui::ComboBox::from_label("BRDF model").selected_text(format!("{:?}", r.brdf)).show_ui(ui, |ui| {
            for m in BrdfModel::ALL {
                changed |= ui.selectable_value(&mut r.brdf, m, format!("{m:?}")).changed();
            }
        });
        changed
    }

    /// Where the selected material is saved (its file, or inline in the scene), and "Save
    /// material as…" for a variant in a file of its own.
    fn material_file_ui(&mut self, ui: &mut egui::Ui) {
        let named = match self.scene.desc.objects.get(self.selected).and_then(|o| o.material.as_ref()) {
            Some(crate::scene::MaterialRef::Path(p)) => Some(p.clone()),
            _ => None,
        };
        let (text, hover) = match (&named, self.scene.material_file(self.selected)) {
            (Some(_), Some(crate::assets::AssetPath::Builtin(name))) => (
                format!("from builtin:{name}"),
                "a built-in material: Save asks for a file in the scene's folder to copy an edit to",
            ),
            (Some(p), Some(_)) => {
                (format!("from {p}"), "Save writes edits into this file; every object using it shares them")
            }
            _ => ("inline in the scene".to_string(), "Save writes it into the scene file"),
        };
        // Truncated, so that a long path never widens the panel.
        ui.add(egui::Label::new(egui::RichText::new(text).small()).truncate()).on_hover_text(hover);
        ui.horizontal(|ui| {
            ui.add(
                egui::TextEdit::singleline(&mut self.material_as_field)
                    .desired_width(140.0)
                    .hint_text("materials/variant.toml"),
            );
            let go = ui.button("Save material as…").on_hover_text(
                "Write this material to a new file (relative to the scene's folder) and point the selected object at it",
            );
            if go.clicked() && !self.material_as_field.trim().is_empty() {
                let dir = match self.scene.source.parent() {
                    crate::assets::AssetPath::File(d) => d,
                    crate::assets::AssetPath::Builtin(_) => std::path::PathBuf::new(),
                };
                let target = dir.join(self.material_as_field.trim());
                self.save_material_as(&target);
            }
        });
    }

    fn compare_panel(&mut self, ui: &mut egui::Ui) {
        let targets: Vec<String> = self
            .viewport
            .frame
            .as_ref()
            .map(|f| f.targets.iter().filter(|t| t.readable).map(|t| t.name.clone()).collect())
            .unwrap_or_default();
        let before = (self.compare.active, self.compare.a.is_some());
        match super::compare::compare_ui(ui, &mut self.compare, &targets) {
            super::compare::CompareAction::Pin => self.pin_reference(),
            super::compare::CompareAction::Load => {
                let dir = std::path::PathBuf::from(self.compare.bundle_field.trim());
                self.load_reference(&dir);
            }
            super::compare::CompareAction::Clear => {
                self.compare = super::compare::CompareState::default();
            }
            super::compare::CompareAction::None => {}
        }
        // Showing or hiding the comparison changes the render size.
        if (self.compare.active, self.compare.a.is_some()) != before {
            self.dirty = true;
        }
    }

    fn inspector_panel(&mut self, ui: &mut egui::Ui) {
        let targets: Vec<(String, String, bool)> = self
            .viewport
            .frame
            .as_ref()
            .map(|f| {
                // The frame's targets, the baked environment's faces and levels, the shadow maps.
                f.inspectable()
                    .filter(|t| t.readable)
                    .map(|t| {
                        let tex = &t.texture;
                        let linear = tex.format() != crate::render::plan::DISPLAY_FORMAT;
                        let (w, h) = ((tex.width() >> t.mip).max(1), (tex.height() >> t.mip).max(1));
                        (t.name.clone(), format!("{:?}, {w}×{h}", tex.format()), linear)
                    })
                    .collect()
            })
            .unwrap_or_default();
        let before = (self.inspector.target.clone(), self.inspector.settings);
        self.inspector.ui(ui, &targets);
        if (self.inspector.target.clone(), self.inspector.settings) != before {
            ui.ctx().request_repaint();
        }
    }

    fn export_panel(&mut self, ui: &mut egui::Ui) {
        ui.label("Writes what `kiln render --buffers` writes: PNG, EXR, every buffer, settings.toml, report.json.");
        ui.horizontal(|ui| {
            ui.label("size (px)");
            ui.add(egui::DragValue::new(&mut self.export.width).range(1..=16384).prefix("width "));
            ui.add(egui::DragValue::new(&mut self.export.height).range(1..=16384).prefix("height "));
        });
        ui.horizontal(|ui| {
            let label = ui.label("folder");
            ui.text_edit_singleline(&mut self.export.dir).labelled_by(label.id);
        });
        ui.checkbox(&mut self.export.all_buffers, "every buffer (buffers/*.exr)");
        match &self.export.job {
            Some(job) => {
                let f = job.fraction();
                let text =
                    if f == 0.0 { "rendering…".to_string() } else { format!("writing files… {:.0} %", f * 100.0) };
                ui.add(egui::ProgressBar::new(f).text(text));
            }
            None => {
                if ui.button("Export").clicked() {
                    let dir = std::path::PathBuf::from(self.export.dir.trim());
                    self.start_export(ui.ctx(), dir);
                }
            }
        }
        match &self.export.status {
            Some(Ok(s)) => {
                ui.small(s);
            }
            Some(Err(e)) => {
                ui.colored_label(egui::Color32::LIGHT_RED, e);
            }
            None => {}
        }
    }

    fn shaders_heading(&self) -> String {
        let stale = self.renderer.stale_shaders().len();
        if stale > 0 { format!("Shaders — {stale} STALE") } else { "Shaders".into() }
    }

    fn shaders_panel(&mut self, ui: &mut egui::Ui) {
        for d in self.watcher.as_ref().map_or(&[][..], |w| w.dirs()) {
            ui.small(format!("watching {}", d.display()));
        }
        if let Some(last) = &self.reload.last {
            ui.small(format!("last reload: {last}"));
        }
        if let Some(e) = &self.reload.error {
            ui.colored_label(egui::Color32::LIGHT_RED, e);
        }
        let stale = self.renderer.stale_shaders();
        if stale.is_empty() {
            ui.small("no diagnostics: every pass runs its current shader");
        }
        for s in stale {
            stale_ui(ui, Some(&s.pass), &s.message, "this pass keeps rendering with its last good pipeline");
        }
        if ui.button("Reload shaders").clicked() {
            self.reload_shaders();
        }
    }

    fn frame_panel(&mut self, ui: &mut egui::Ui) {
        let Some(f) = &self.viewport.frame else { return };
        let r = &f.report;
        ui.small(&r.adapter);
        ui.small(format!(
            "{}×{} px, {:.1} MiB of targets, timing: {}",
            r.width,
            r.height,
            r.total_target_bytes as f64 / 1048576.0,
            r.timing
        ));
        let total_cpu: f64 = r.passes.iter().map(|p| p.cpu_ms).sum();
        ui.small(format!("frame: {total_cpu:.2} ms CPU"));
        for p in &r.passes {
            match &p.reason {
                Some(why) => ui.small(format!("{}: skipped, {why}", p.name)),
                None => {
                    let gpu = p.gpu_ms.map(|g| format!("{g:.2} ms GPU · ")).unwrap_or_default();
                    ui.small(format!("{}: {gpu}{:.2} ms CPU", p.name, p.cpu_ms))
                }
            };
        }
    }

    /// The materials of the selected glTF object, each with the number of its primitives:
    /// clicking one selects it for the Material panel; hovering one tints its parts.
    fn model_materials_list(&mut self, ui: &mut egui::Ui) {
        let Some(o) = self.scene.objects.get(self.selected) else { return };
        let (MeshRef::Gltf(path), true) = (&o.mesh, o.model_materials) else { return };
        let Some(model) = self.renderer.loaded_model(path) else { return };
        let rows: Vec<(usize, String, usize)> = (0..model.materials.len())
            .map(|i| {
                // glTF primitives (each drawn by however many nodes use its mesh).
                let uses = model.meshes.iter().filter(|m| m.material == Some(i)).count();
                (i, material_label(&model.material_names, i), uses)
            })
            .collect();
        let now = ui.input(|i| i.time);
        ui.label(format!("Materials of {} (click a part in the viewport, or one here)", o.name));
        let object = self.selected;
        for (i, label, uses) in rows {
            let plural = if uses == 1 { "" } else { "s" };
            let text = format!("{label} — {uses} primitive{plural}");
            let row = ui.selectable_label(self.selected_material == Some(i), text);
            if row.clicked() {
                self.select_model_material(object, Some(i), now);
            }
            if row.hovered() {
                self.highlight = Some((object, i, now + 0.1));
                ui.ctx().request_repaint_after(std::time::Duration::from_millis(100));
            }
        }
    }

    /// The Material panel of a glTF object drawn with its model's materials: the selected glTF
    /// material, edited as the scene's override of it.
    fn model_material_panel(&mut self, ui: &mut egui::Ui) -> bool {
        let object = self.selected;
        let o = &self.scene.objects[object];
        let MeshRef::Gltf(path) = &o.mesh else { return false };
        let Some(model) = self.renderer.loaded_model(path) else {
            ui.label(format!("{}: the model has not loaded (see the viewport)", o.name));
            return false;
        };
        let names = model.material_names.clone();
        let Some(index) = self.selected_material.filter(|i| *i < model.materials.len()) else {
            if model.materials.is_empty() {
                ui.label(format!("{} has no materials: it draws with glTF's default material", o.name));
            } else {
                ui.label(format!(
                    "{} has {} materials: click a part in the viewport, or a material in the Scene panel, to edit it",
                    o.name,
                    model.materials.len()
                ));
            }
            let applied = self.apply_to_all_parts_ui(ui);
            self.export_model_ui(ui);
            return applied;
        };
        let own = model.materials[index].clone();
        ui.label(format!("{} — glTF material {}", o.name, material_label(&names, index)));
        let key = self.scene.model_material_key(object, index, &names);
        if key.starts_with('#') {
            let why = match names.get(index).cloned().flatten() {
                Some(n) => format!("its name \"{n}\" is not unique in the model"),
                None => "it has no name".into(),
            };
            ui.colored_label(
                egui::Color32::YELLOW,
                format!("warning: the scene keys this material as \"{key}\": {why}"),
            );
        }
        let mut ov = self.scene.desc.objects[object].materials.get(&key).cloned().unwrap_or_default();
        let env = &self.scene.desc.environment;
        let indirect = env.ambient.iter().any(|c| *c > 0.0) || self.scene.environment_map.is_some();
        let changed =
            ui.push_id(("model material", object, index), |ui| model_material_ui(ui, &own, &mut ov, indirect)).inner;
        if changed && let Err(e) = self.scene.set_model_override(object, index, &names, ov.clone()) {
            ui.colored_label(egui::Color32::LIGHT_RED, e.to_string());
        }
        for (k, message) in ov.problems() {
            ui.colored_label(egui::Color32::YELLOW, format!("{k}: {message}"));
        }
        lint_ui(ui, &self.lint, crate::scene::MaterialPart { object, gltf_material: Some(index) });
        ui.separator();
        let applied = self.apply_to_all_parts_ui(ui);
        self.export_model_ui(ui);
        applied || changed
    }

    /// "Export model": the model with the scene's overrides applied to its materials, as a
    /// `.glb` or `.gltf` (what `kiln export-model` writes).
    fn export_model_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let label = ui.label("model file");
            ui.add(egui::TextEdit::singleline(&mut self.model_export_field).hint_text("edited.glb"))
                .labelled_by(label.id);
            let mut out = None;
            if ui
                .button("Export model")
                .on_hover_text("write the model with these materials to the file named on the left: .glb (one file) or .gltf (files beside it)")
                .clicked()
            {
                // Like every path the panels take: from the scene's folder.
                let typed = std::path::PathBuf::from(self.model_export_field.trim());
                out = Some(match self.scene.source.parent().disk_path() {
                    Some(dir) if typed.is_relative() => dir.join(typed),
                    _ => typed,
                });
            }
            if ui.button("Export model…").on_hover_text("choose where in the system's file dialog").clicked() {
                let mut dialog = rfd::FileDialog::new().add_filter("glTF model", &["glb", "gltf"]);
                if let Some(dir) = self.scene.source.parent().disk_path() {
                    dialog = dialog.set_directory(dir);
                }
                let typed = std::path::PathBuf::from(self.model_export_field.trim());
                let name = typed.file_name().map_or("model.glb".into(), |n| n.to_string_lossy().into_owned());
                match dialog.set_file_name(name).save_file() {
                    Some(path) => {
                        self.model_export_field = path.display().to_string();
                        out = Some(path);
                    }
                    None => self.model_export_status = Some(Err(NO_FILE_CHOSEN.into())),
                }
            }
            if let Some(out) = out {
                if crate::export::model::is_source_of(&self.scene, self.selected, &out) {
                    // The original is never written over without the user saying so.
                    self.prompt = Some(super::files::Prompt::ExportOverSource { out });
                } else {
                    self.export_model_to(&out, crate::export::model::SourceFile::Refuse);
                }
            }
        });
        match &self.model_export_status {
            Some(Ok(s)) => {
                ui.small(s);
            }
            Some(Err(e)) => {
                ui.colored_label(egui::Color32::LIGHT_RED, e);
            }
            None => {}
        }
    }

    /// Exports the selected object's model to `out`, saying what it wrote in the panel.
    pub(super) fn export_model_to(&mut self, out: &std::path::Path, source: crate::export::model::SourceFile) {
        self.model_export_status = Some(
            crate::export::model::export_model_with(&self.scene, self.selected, out, source)
                .map(|w| {
                    let n = w.materials.len();
                    format!("wrote {} ({n} material{} changed)", out.display(), if n == 1 { "" } else { "s" })
                })
                .map_err(|e| e.to_string()),
        );
    }

    /// Replacing every material of the model with one material file: an explicit action.
    fn apply_to_all_parts_ui(&mut self, ui: &mut egui::Ui) -> bool {
        let mut apply = false;
        ui.horizontal(|ui| {
            let label = ui.label("material file");
            ui.add(egui::TextEdit::singleline(&mut self.all_parts_field).hint_text("materials/….toml"))
                .labelled_by(label.id);
            apply = ui
                .button("Apply to all parts")
                .on_hover_text("every part draws with this material file instead of its glTF material")
                .clicked();
        });
        if !apply {
            return false;
        }
        let object = self.selected;
        let file = self.all_parts_field.trim().to_string();
        let loaded = self
            .scene
            .source
            .parent()
            .join(&file)
            .map_err(|e| e.to_string())
            .and_then(|p| crate::material::load_material(&p).map_err(|e| e.to_string()));
        match loaded {
            Ok(m) => {
                let (Some(o), Some(d)) = (self.scene.objects.get_mut(object), self.scene.desc.objects.get_mut(object))
                else {
                    return false;
                };
                o.material = m;
                d.material = Some(MaterialRef::Path(file));
                // `material` and `materials` exclude each other: the overrides go (undo brings them back).
                d.materials.clear();
                self.scene.sync_model_materials();
                self.file_error = None;
                true
            }
            Err(e) => {
                self.file_error = Some(e);
                false
            }
        }
    }
}

/// A material's albedo, roughness, metallic, emission and normal scale.
fn material_factors_ui(ui: &mut egui::Ui, m: &mut Material) -> bool {
    let mut changed = false;
    ui.horizontal(|ui| {
        ui.label("albedo (linear RGB)");
        changed |=
            color_edit(ui, &mut m.albedo).on_hover_text(format!("base colour; default {DEFAULT_ALBEDO:?}")).changed();
    });
    changed |= param(
        ui,
        &mut m.roughness,
        0.0..=1.0,
        "roughness",
        "",
        "perceptual roughness; α = roughness²; multiplies the map when there is one",
        DEFAULT_ROUGHNESS,
    );
    changed |=
        param(ui, &mut m.metallic, 0.0..=1.0, "metallic", "", "metalness; multiplies the map when there is one", 0.0);
    ui.horizontal(|ui| {
        ui.label("emissive (W/(sr·m²))");
        for (c, name) in m.emissive.iter_mut().zip(["R ", "G ", "B "]) {
            changed |= ui.add(egui::DragValue::new(c).speed(0.05).range(0.0..=1e4).prefix(name)).changed();
        }
    });
    changed |= param(
        ui,
        &mut m.normal_scale,
        0.0..=10.0,
        "normal scale",
        "",
        "scale of the normal map's XY perturbation",
        1.0,
    );
    changed
}

/// A user material's shader file, why it is stale if it is, and its params.
fn material_shader_ui(ui: &mut egui::Ui, m: &mut Material) -> bool {
    let Some(shader) = m.shader.clone() else { return false };
    ui.separator();
    let kind = if shader.custom_shading { "material() and shade()" } else { "material()" };
    ui.label(format!("shader: {}", shader.source.display_path().display()))
        .on_hover_text(format!("a user material: {kind}; saving the file updates these controls"));
    if let Some(e) = &m.shader_error {
        stale_ui(ui, None, e, "it keeps rendering with its last good version");
    }
    match &shader.params {
        Some(layout) => params_ui(ui, layout, &mut m.desc.params),
        None => false,
    }
}

/// Whether the roughness and metallic maps are used. An edit above (`changed`) or a toggle is
/// written back into the material's description, and a toggle resolves the material again, for
/// the maps it reads. Returns whether the material changed, edits above included.
fn map_toggles_ui(ui: &mut egui::Ui, m: &mut Material, changed: bool) -> bool {
    let mut use_rough = m.desc.use_roughness_map.unwrap_or(true);
    let mut use_metal = m.desc.use_metallic_map.unwrap_or(true);
    let mut maps_changed = false;
    if m.desc.roughness_map.is_some() {
        maps_changed |= ui.checkbox(&mut use_rough, "roughness map").changed();
    }
    if m.desc.metallic_map.is_some() {
        maps_changed |= ui.checkbox(&mut use_metal, "metallic map").changed();
    }
    if changed || maps_changed {
        sync_material_desc(m);
    }
    if maps_changed {
        m.desc.use_roughness_map = Some(use_rough);
        m.desc.use_metallic_map = Some(use_metal);
        if let Ok(resolved) = m.desc.resolve(&m.name, &m.base) {
            *m = resolved;
        }
    }
    changed || maps_changed
}

/// The maps a material reads, a file gone from disk marked.
fn maps_list_ui(ui: &mut egui::Ui, m: &Material) {
    for (slot, path) in &m.maps {
        let missing = path.disk_path().is_some_and(|p| !p.exists());
        let text = format!("{}: {}", slot.key(), path.display_path().display());
        if missing {
            ui.colored_label(egui::Color32::YELLOW, format!("{text} (missing on disk)"));
        } else {
            ui.small(text);
        }
    }
}

/// The lint warnings of material `part`.
fn lint_ui(
    ui: &mut egui::Ui,
    lint: &[(crate::scene::MaterialPart, crate::material::lint::MaterialWarning)],
    part: crate::scene::MaterialPart,
) {
    for w in lint.iter().filter(|(p, _)| *p == part).map(|(_, w)| w) {
        let text = match &w.map {
            Some(map) => format!("warning: {map}: {}", w.message),
            None => format!("warning: {}", w.message),
        };
        ui.colored_label(egui::Color32::YELLOW, text);
    }
}

/// A glTF material as the workbench names it: `"name" (#i)`, or `#i (unnamed)`.
pub fn material_label(names: &[Option<String>], index: usize) -> String {
    match names.get(index).cloned().flatten() {
        Some(n) => format!("\"{n}\" (#{index})"),
        None => format!("#{index} (unnamed)"),
    }
}
