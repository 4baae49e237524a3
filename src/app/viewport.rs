//! The viewport: the rendered frame (or the inspector's view of one target), camera input,
//! picking, the texel probe and the change overlay.

use eframe::egui;

use super::Workbench;
use super::inspector::texel_at;

impl Workbench {
    /// Renders the scene at `size` physical pixels into the viewport texture.
    fn render_viewport(&mut self, wgpu: &egui_wgpu::RenderState, size: [u32; 2]) {
        self.orbit.write_to(&mut self.scene.desc.camera);
        let started = std::time::Instant::now();
        match self.renderer.render(&self.scene, size[0], size[1]) {
            Ok(f) => {
                if std::mem::take(&mut self.reload.first_frame_pending)
                    && let Some(last) = &mut self.reload.last
                {
                    last.push_str(&format!(", first frame {:.0} ms", started.elapsed().as_secs_f64() * 1e3));
                }
                let view = f.target("final").expect("every frame has final").texture.create_view(&Default::default());
                self.viewport.texture = Some((register(wgpu, self.viewport.texture.map(|t| t.0), &view), size));
                self.viewport.frame = Some(f);
                self.viewport.frame_id += 1;
                self.viewport.error = None;
            }
            // Keep showing the last good frame; say what went wrong.
            Err(e) => self.viewport.error = Some(e.to_string()),
        }
    }

    /// In place of the viewport once the device is lost: what happened and what to do.
    fn device_lost_ui(&mut self, ui: &mut egui::Ui, reason: &str) {
        ui.vertical_centered(|ui| {
            ui.add_space(40.0);
            ui.heading("The GPU device was lost");
            ui.label(format!("{reason}. A driver reset, an unplugged GPU or a suspend can cause this."));
            ui.label("Your scene and its unsaved edits are kept. Save them, then restart Kiln to render again.");
            let path = std::path::PathBuf::from(self.path_field.trim());
            if ui.button(format!("Save to {}", path.display())).clicked() {
                self.save(&path);
            }
            if let Some(e) = &self.file_error {
                ui.colored_label(egui::Color32::LIGHT_RED, e);
            }
        });
    }

    /// Brings the inspector's view and readback up to date with the current frame. Returns the
    /// texture to show instead of `final`, if a target is being inspected.
    fn update_inspector(&mut self, ui: &egui::Ui, wgpu: &egui_wgpu::RenderState) -> Option<egui::TextureId> {
        let name = self.inspector.target.clone()?;
        let frame = self.viewport.frame.as_ref()?;
        let Some(target) = frame.target(&name).cloned() else {
            // The target is gone (its pass was switched off): back to the normal view.
            self.inspector.target = None;
            return None;
        };
        let id = self.viewport.frame_id;
        let now = std::time::Instant::now();
        if self.inspector.readback_stale(id, &name) {
            if self.inspector.readback_due(now) {
                match self.renderer.read_target(&target) {
                    Ok(img) => self.inspector.store(id, &name, img, now),
                    Err(e) => self.viewport.error = Some(e.to_string()),
                }
            } else {
                ui.ctx().request_repaint_after(super::inspector::READBACK_INTERVAL);
            }
        }
        let wanted = (id, name.clone(), self.inspector.settings);
        if self.inspector.shown.as_ref() != Some(&wanted) || self.inspector.texture.is_none() {
            match self.renderer.inspect(&target, &self.inspector.settings) {
                Ok(texture) => {
                    let view = texture.create_view(&Default::default());
                    self.inspector.texture = Some(register(wgpu, self.inspector.texture, &view));
                    self.inspector.shown = Some(wanted);
                }
                Err(e) => {
                    self.viewport.error = Some(e.to_string());
                    return None;
                }
            }
        }
        self.inspector.texture
    }

    /// Brings the comparison up to date with the current frame: reads the compared target of B
    /// back, compares it with A's, and composes the view. Returns the texture to show, or None
    /// (the live frame is shown, and the panel says why).
    fn update_compare(&mut self, ui: &egui::Ui) -> Option<egui::TextureId> {
        if !self.compare.active {
            return None;
        }
        let a = self.compare.a.as_ref()?;
        let frame = self.viewport.frame.as_ref()?;
        let name = self.compare.target_name().to_string();
        let id = self.viewport.frame_id;
        let stale = self.compare.analysis.as_ref().is_none_or(|an| an.frame_id != id || an.target != name);
        if stale {
            self.compare.analysis = None;
            self.compare.shown = None;
            let Some(ta) = a.targets.get(&name) else {
                self.compare.problem =
                    Some(format!("A has no `{name}`: the frame or bundle it came from did not write it"));
                return None;
            };
            let Some(tb) = frame.target(&name) else {
                self.compare.problem =
                    Some(format!("the live frame has no `{name}`: the pass that writes it does not run"));
                return None;
            };
            let b = match self.renderer.read_target(tb) {
                Ok(b) => b,
                Err(e) => {
                    self.compare.problem = Some(e.to_string());
                    return None;
                }
            };
            let (pa, pb) = (format!("A's {name}"), format!("the live {name}"));
            match crate::compare::compare_images(ta, &b, a.encoding(&name), pa.as_ref(), pb.as_ref()) {
                Ok((metrics, flip)) => {
                    self.compare.problem = None;
                    self.compare.analysis =
                        Some(super::compare::Analysis { frame_id: id, target: name.clone(), b, metrics, flip });
                }
                Err(e) => {
                    self.compare.problem = Some(e.to_string());
                    return None;
                }
            }
        }
        let an = self.compare.analysis.as_ref()?;
        let key = (id, name.clone(), self.compare.params.into());
        if self.compare.shown.as_ref() != Some(&key) || self.compare.texture.is_none() {
            let image =
                super::compare::compose(&a.targets[&name], &an.b, a.encoding(&name), &an.flip, &self.compare.params);
            match &mut self.compare.texture {
                Some(t) => t.set(image, egui::TextureOptions::NEAREST),
                None => {
                    self.compare.texture = Some(ui.ctx().load_texture("compare", image, egui::TextureOptions::NEAREST))
                }
            }
            self.compare.shown = Some(key);
        }
        self.compare.texture.as_ref().map(|t| t.id())
    }

    /// Whether the viewport shows a target under inspection or the comparison: then it zooms
    /// and pans.
    fn image_view_active(&self) -> bool {
        self.comparing() || self.inspector.target.is_some()
    }

    /// The image coordinate (0..1) under a screen position of the viewport.
    fn image_uv_at(&self, rect: egui::Rect, pos: egui::Pos2) -> egui::Vec2 {
        let screen = (pos - rect.min) / rect.size();
        if self.image_view_active() { self.inspector.view.image_uv(screen) } else { screen }
    }

    /// Writes the inspected target: `.exr` its f32 texels, `.png` the view as shown.
    pub fn export_inspected(&mut self, path: &std::path::Path) {
        let result = (|| -> Result<String, String> {
            let name = self.inspector.target.clone().ok_or("no target is inspected")?;
            let frame = self.viewport.frame.as_ref().ok_or("nothing rendered yet")?;
            let target = frame.target(&name).ok_or_else(|| format!("the frame has no `{name}`"))?.clone();
            let png = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("png"));
            if png {
                let img =
                    self.renderer.inspected_image(&target, &self.inspector.settings).map_err(|e| e.to_string())?;
                crate::export::write_png(path, &img).map_err(|e| e.to_string())?;
            } else {
                let img = self.renderer.read_target(&target).map_err(|e| e.to_string())?;
                crate::export::write_exr(path, &img).map_err(|e| e.to_string())?;
            }
            let what = if png { "as shown" } else { "f32" };
            Ok(format!("wrote {name} ({what}) to {}", path.display()))
        })();
        self.inspector.export_status = Some(result);
    }

    /// Whether the viewport shows the comparison.
    fn comparing(&self) -> bool {
        self.compare.active && self.compare.a.is_some() && self.compare.analysis.is_some()
    }

    pub(super) fn viewport(&mut self, ui: &mut egui::Ui, wgpu: Option<&egui_wgpu::RenderState>) {
        let full = ui.available_rect_before_wrap();
        let (size, avail) = self.viewport_size(ui, full);
        let Some(wgpu) = wgpu else {
            ui.label("no wgpu device: the viewport needs eframe's wgpu renderer");
            return;
        };
        if let Some(e) = self.renderer.context().take_uncaptured_error() {
            self.viewport.gpu_error = Some(e);
        }
        // The window's device is eframe's, which egui-wgpu does not recreate: nothing more
        // renders, and the document stays to be saved.
        if let Some(reason) = self.renderer.context().lost_reason() {
            self.device_lost_ui(ui, &reason);
            return;
        }
        if self.dirty || self.continuous || self.viewport.texture.map(|t| t.1) != Some(size) {
            self.render_viewport(wgpu, size);
            self.dirty = false;
        }
        if let Some(path) = self.inspector.export_request.take() {
            self.export_inspected(&path);
        }
        let compared = self.update_compare(ui);
        let inspected = if compared.is_some() { None } else { self.update_inspector(ui, wgpu) };
        let Some((final_id, _)) = self.viewport.texture else {
            if let Some(e) = &self.viewport.error {
                ui.colored_label(egui::Color32::LIGHT_RED, e);
            }
            return;
        };
        let id = compared.or(inspected).unwrap_or(final_id);
        let rect = egui::Rect::from_center_size(full.center(), avail);
        // A target under inspection or comparison can be zoomed to single texels and panned.
        let uv = if self.image_view_active() {
            self.inspector.view.uv_rect()
        } else {
            egui::Rect::from_min_max(egui::Pos2::ZERO, egui::pos2(1.0, 1.0))
        };
        let image =
            egui::Image::new(egui::load::SizedTexture::new(id, avail)).uv(uv).sense(egui::Sense::click_and_drag());
        let response = ui.put(rect, image);
        self.viewport.rect = Some(response.rect);
        self.viewport_input(ui, &response);
        self.probe(ui, &response);
        if compared.is_some() {
            self.draw_compare_overlay(ui, &response);
        } else if !self.image_view_active() {
            self.draw_highlight(ui, response.rect);
        }
        self.status_lines_ui(ui, response.rect, compared.is_some());
    }

    /// The frame's size in pixels, and the size it is shown at in points, in the viewport `full`.
    fn viewport_size(&self, ui: &egui::Ui, full: egui::Rect) -> ([u32; 2], egui::Vec2) {
        let ppp = ui.ctx().pixels_per_point();
        let mut avail = full.size();
        let mut size = [(avail.x * ppp).round().max(1.0) as u32, (avail.y * ppp).round().max(1.0) as u32];
        // With a reference, the live frame renders at its size, shown as large as fits.
        if let Some(s) = self.compare.render_size() {
            size = s;
            let fit = (full.width() / s[0] as f32).min(full.height() / s[1] as f32);
            avail = egui::vec2(s[0] as f32 * fit, s[1] as f32 * fit);
        }
        (size, avail)
    }

    /// The lines written over the viewport's top left (what it shows, and every problem, where
    /// the user is looking), then the HUD, then a passing notice.
    fn status_lines_ui(&mut self, ui: &egui::Ui, rect: egui::Rect, compared: bool) {
        let painter = ui.painter_at(rect);
        let mut y = rect.top() + 8.0;
        let mut line = |text: &str, colour: egui::Color32| {
            painter.text(
                egui::pos2(rect.left() + 10.0, y),
                egui::Align2::LEFT_TOP,
                text,
                egui::FontId::proportional(15.0),
                colour,
            );
            y += 20.0;
        };
        for (text, colour) in self.status_lines(compared) {
            line(&text, colour);
        }
        if self.hud {
            self.draw_hud(&painter, rect);
        }
        if let Some((text, until)) = &self.overlay {
            if ui.input(|i| i.time) < *until {
                line(text, egui::Color32::WHITE);
                ui.ctx().request_repaint_after(std::time::Duration::from_millis(200));
            } else {
                self.overlay = None;
            }
        }
    }

    /// What the viewport shows (a comparison, an inspected target) and every problem with it, in
    /// the order they are written, each with its colour.
    fn status_lines(&self, compared: bool) -> Vec<(String, egui::Color32)> {
        let mut lines = Vec::new();
        let mut line = |text: String, colour: egui::Color32| lines.push((text, colour));
        if compared {
            let p = &self.compare.params;
            let what = match p.view {
                super::compare::CompareView::Toggle => if p.show_a { "showing A" } else { "showing B" }.to_string(),
                v => v.label().to_string(),
            };
            line(format!("comparing {}: {what}", self.compare.target_name()), egui::Color32::from_rgb(120, 220, 255));
        } else if let Some(name) = &self.inspector.target {
            line(format!("inspecting {name}"), egui::Color32::from_rgb(255, 220, 120));
        }
        if self.compare.active
            && let Some(p) = &self.compare.problem
        {
            line(format!("compare: {p}"), egui::Color32::LIGHT_RED);
        }
        // Shader diagnostics, where the user is looking: the pass keeps its last good pipeline.
        let stale: Vec<String> = self
            .renderer
            .stale_shaders()
            .iter()
            .map(|s| format!("STALE {}: {}", s.pass, s.message.lines().next().unwrap_or("")))
            .chain(self.scene.user_shader_errors().iter().map(|e| format!("STALE {}", e.lines().next().unwrap_or(""))))
            .collect();
        for s in stale {
            line(s, egui::Color32::from_rgb(255, 140, 60));
        }
        // A map caught part way through a save (or broken) draws its last good texture.
        if let Some(f) = &self.viewport.frame {
            for m in &f.report.stale_maps {
                let text = format!("STALE map {}: {} (drawing the last good texture)", m.path, m.message);
                line(text, egui::Color32::from_rgb(255, 140, 60));
            }
        }
        if let Some(e) = &self.viewport.error {
            line(format!("{e} (showing the last good frame)"), egui::Color32::LIGHT_RED);
        }
        if let Some(e) = &self.viewport.gpu_error {
            line(format!("GPU error: {}", e.lines().next().unwrap_or("")), egui::Color32::LIGHT_RED);
        }
        lines
    }

    /// Tints the parts that use the highlighted glTF material: projected on the CPU and drawn
    /// over the frame, never into it (the frame stays what exports write).
    fn draw_highlight(&self, ui: &egui::Ui, rect: egui::Rect) {
        /// Enough for the parts of a large model; past it the tint shows the first ones.
        const MAX_TRIANGLES: usize = 300_000;
        let now = ui.input(|i| i.time);
        let Some((object, material)) = self.highlighted(now) else { return };
        let Some(o) = self.scene.objects.get(object) else { return };
        let crate::scene::MeshRef::Gltf(path) = &o.mesh else { return };
        let Some(model) = self.renderer.loaded_model(path) else { return };
        let cam = &self.scene.desc.camera;
        let clip_from_world = cam.clip_from_view(rect.width() / rect.height().max(1.0)) * cam.view_from_world();
        let uv = |p: glam::Vec3| {
            let c = clip_from_world * p.extend(1.0);
            (c.w > 1e-6).then(|| glam::Vec2::new(c.x / c.w * 0.5 + 0.5, 0.5 - c.y / c.w * 0.5))
        };
        let triangles = super::picking::material_triangles(&self.scene, model, object, material, MAX_TRIANGLES, uv);
        let mut mesh = egui::Mesh::default();
        let tint = egui::Color32::from_rgba_unmultiplied(255, 170, 40, 70);
        for t in triangles {
            let base = mesh.vertices.len() as u32;
            for p in t {
                mesh.colored_vertex(rect.min + egui::vec2(p.x * rect.width(), p.y * rect.height()), tint);
            }
            mesh.add_triangle(base, base + 1, base + 2);
        }
        ui.painter_at(rect).add(egui::Shape::mesh(mesh));
        ui.ctx().request_repaint_after(std::time::Duration::from_millis(100));
    }

    /// The HUD, bottom-left: frame time with its per-pass breakdown, resolution, adapter.
    fn draw_hud(&self, painter: &egui::Painter, rect: egui::Rect) {
        let Some(f) = &self.viewport.frame else { return };
        let r = &f.report;
        let total: f64 = r.passes.iter().map(|p| p.gpu_ms.unwrap_or(p.cpu_ms)).sum();
        let source = if r.timing == "gpu_timestamps" { "GPU" } else { "CPU wall" };
        let mut lines = vec![format!("{total:.2} ms ({source})  {}×{} px  {}", r.width, r.height, r.adapter)];
        for p in r.passes.iter().filter(|p| p.enabled) {
            lines.push(format!("  {:<12} {:>7.2} ms", p.name, p.gpu_ms.unwrap_or(p.cpu_ms)));
        }
        lines.extend(environment_hud_line(r.environment.as_ref()));
        let text = lines.join("\n");
        let font = egui::FontId::monospace(12.0);
        let galley = painter.layout_no_wrap(text, font, egui::Color32::WHITE);
        let pos = egui::pos2(rect.left() + 10.0, rect.bottom() - 10.0 - galley.size().y);
        painter.rect_filled(
            egui::Rect::from_min_size(pos, galley.size()).expand(4.0),
            3.0,
            egui::Color32::from_black_alpha(160),
        );
        painter.galley(pos, galley, egui::Color32::WHITE);
    }

    /// The split line of the wipe, and the A and B labels.
    fn draw_compare_overlay(&self, ui: &egui::Ui, response: &egui::Response) {
        let r = response.rect;
        let Some(x) = self.split_line_x(r) else { return };
        let painter = ui.painter_at(r);
        painter.line_segment(
            [egui::pos2(x, r.top()), egui::pos2(x, r.bottom())],
            egui::Stroke::new(2.0, egui::Color32::WHITE),
        );
        let font = egui::FontId::proportional(14.0);
        painter.text(
            egui::pos2(x - 8.0, r.bottom() - 8.0),
            egui::Align2::RIGHT_BOTTOM,
            "A",
            font.clone(),
            egui::Color32::WHITE,
        );
        painter.text(egui::pos2(x + 8.0, r.bottom() - 8.0), egui::Align2::LEFT_BOTTOM, "B", font, egui::Color32::WHITE);
    }

    /// The wipe's line, in screen x, while the split view shows.
    fn split_line_x(&self, rect: egui::Rect) -> Option<f32> {
        if !(self.comparing() && self.compare.params.view == super::compare::CompareView::Split) {
            return None;
        }
        // The split is a position in the image; the view may be zoomed and panned.
        let uv = self.inspector.view.uv_rect();
        let screen = (self.compare.params.split.clamp(0.0, 1.0) - uv.min.x) / uv.width();
        (0.0..=1.0).contains(&screen).then(|| rect.left() + screen * rect.width())
    }

    fn viewport_input(&mut self, ui: &egui::Ui, response: &egui::Response) {
        // A drag that starts on the split line moves it instead of the camera.
        if let Some(x) = self.split_line_x(response.rect) {
            let pointer = ui.input(|i| i.pointer.interact_pos());
            let origin = ui.input(|i| i.pointer.press_origin());
            if response.drag_started_by(egui::PointerButton::Primary) && origin.is_some_and(|p| (p.x - x).abs() <= 8.0)
            {
                self.compare.dragging_split = true;
            }
            if self.compare.dragging_split {
                if let Some(p) = pointer {
                    self.compare.params.split = self.image_uv_at(response.rect, p).x.clamp(0.0, 1.0);
                }
                if !response.dragged() || response.drag_stopped() {
                    self.compare.dragging_split = false;
                }
                return;
            }
        }
        if self.image_view_active() {
            // Ctrl+wheel (or a pinch) zooms the image about the cursor; middle-drag pans it.
            let zoom = ui.input(|i| i.zoom_delta());
            if response.hovered()
                && zoom != 1.0
                && let Some(p) = response.hover_pos()
            {
                self.inspector.view.zoom_about((p - response.rect.min) / response.rect.size(), zoom);
                ui.ctx().request_repaint();
            }
            if response.dragged_by(egui::PointerButton::Middle) {
                self.inspector.view.pan(response.drag_delta() / response.rect.size());
                ui.ctx().request_repaint();
            }
        }
        if response.dragged_by(egui::PointerButton::Primary) {
            let d = response.drag_delta();
            self.orbit.orbit(d.x, d.y);
            self.changed();
        }
        if response.dragged_by(egui::PointerButton::Secondary) {
            let d = response.drag_delta();
            self.orbit.look(d.x, d.y);
            self.changed();
        }
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if response.hovered() && scroll != 0.0 {
            self.orbit.zoom(scroll);
            self.changed();
        }
        if response.clicked()
            && let Some(pos) = response.interact_pointer_pos()
        {
            let uv = self.image_uv_at(response.rect, pos);
            let aspect = response.rect.width() / response.rect.height().max(1.0);
            let (origin, dir) =
                super::picking::camera_ray(&self.scene.desc.camera, aspect, glam::Vec2::new(uv.x, uv.y));
            let renderer = &self.renderer;
            let hit = super::picking::pick_part(&self.scene, |p| renderer.loaded_model(p), origin, dir);
            if let Some(hit) = hit {
                let o = &self.scene.objects[hit.object];
                // A part of a model drawn with its own materials selects its glTF material.
                let material = hit.material.filter(|_| o.model_materials);
                let mut text = format!("selected {}", o.name);
                if let (Some(m), crate::scene::MeshRef::Gltf(p)) = (material, &o.mesh)
                    && let Some(model) = self.renderer.loaded_model(p)
                {
                    text += &format!(": material {}", super::panels::material_label(&model.material_names, m));
                }
                if (hit.object, material) != (self.selected, self.selected_material) {
                    self.select_model_material(hit.object, material, ui.input(|i| i.time));
                    self.show_overlay(ui, text);
                }
            }
        }
    }

    /// The inspector's probe: which texel of the inspected target is under the cursor. While
    /// comparing: A's and B's values there, and their difference.
    fn probe(&mut self, ui: &egui::Ui, response: &egui::Response) {
        if self.comparing() {
            let (Some(an), Some(a)) = (&self.compare.analysis, &self.compare.a) else { return };
            let hovered = response.hover_pos().and_then(|p| {
                let uv = self.image_uv_at(response.rect, p);
                texel_at(uv, an.b.width, an.b.height)
            });
            if hovered != self.compare.hovered {
                self.compare.hovered = hovered;
                ui.ctx().request_repaint();
            }
            if let (Some([x, y]), Some(ta)) = (hovered, a.targets.get(&an.target)) {
                let (va, vb) = (ta.get(x, y), an.b.get(x, y));
                response.clone().on_hover_text_at_pointer(
                    egui::RichText::new(format!(
                        "{} ({x}, {y})\nA   {:e} {:e} {:e}\nB   {:e} {:e} {:e}\nB−A {:e} {:e} {:e}",
                        an.target,
                        va[0],
                        va[1],
                        va[2],
                        vb[0],
                        vb[1],
                        vb[2],
                        vb[0] - va[0],
                        vb[1] - va[1],
                        vb[2] - va[2]
                    ))
                    .monospace(),
                );
            }
            return;
        }
        let Some(r) = &self.inspector.readback else { return };
        if self.inspector.target.is_none() {
            return;
        }
        let hovered = response.hover_pos().and_then(|p| {
            let uv = self.image_uv_at(response.rect, p);
            texel_at(uv, r.image.width, r.image.height)
        });
        if hovered != self.inspector.hovered {
            self.inspector.hovered = hovered;
            ui.ctx().request_repaint();
        }
        if let Some([x, y]) = hovered {
            let t = r.image.get(x, y);
            response.clone().on_hover_text_at_pointer(
                egui::RichText::new(format!(
                    "{} ({x}, {y})\nR {:e}\nG {:e}\nB {:e}\nA {:e}",
                    r.target, t[0], t[1], t[2], t[3]
                ))
                .monospace(),
            );
        }
    }
}

/// Points egui texture `id` at `view`, or registers a new one.
fn register(wgpu: &egui_wgpu::RenderState, id: Option<egui::TextureId>, view: &wgpu::TextureView) -> egui::TextureId {
    let mut renderer = wgpu.renderer.write();
    match id {
        Some(id) => {
            renderer.update_egui_texture_from_wgpu_texture(&wgpu.device, view, wgpu::FilterMode::Nearest, id);
            id
        }
        None => renderer.register_native_texture(&wgpu.device, view, wgpu::FilterMode::Nearest),
    }
}

/// The HUD's line for the environment bake: its time, and whether this frame reused it.
pub fn environment_hud_line(e: Option<&crate::render::environment::EnvironmentReport>) -> Option<String> {
    let e = e?;
    let state = if e.cached { "cached" } else { "baked this frame" };
    Some(format!(
        "  environment  {:>7.0} ms bake ({state}; {} cube, {} samples, {})",
        e.bake_ms, e.cube_size, e.samples, e.irradiance
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hud_shows_the_bake_time_only_with_a_map() {
        assert_eq!(environment_hud_line(None), None);
        let report = crate::render::environment::EnvironmentReport {
            map: "park.exr".into(),
            map_width: 512,
            map_height: 256,
            cube_size: 256,
            specular_levels: 6,
            samples: 256,
            irradiance: "sh".into(),
            bake_ms: 1215.6,
            cached: true,
            warnings: vec![],
        };
        let line = environment_hud_line(Some(&report)).unwrap();
        assert!(line.contains("1216 ms bake (cached; 256 cube, 256 samples, sh)"), "{line}");
    }
}
