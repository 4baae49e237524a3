//! The editor of one glTF material of a model: a function of the scene's override of it and the
//! model's own values.
//!
//! Every control shows the value the material renders with (the override's, else the model's)
//! and writes only the override; a double-click resets a slider to the model's own value, and a
//! value set back to the model's leaves the override (so an override holds only what differs).
//! A control whose value cannot reach the render is not shown: alpha with `OPAQUE`, the cutoff
//! outside `MASK`, the normal scale without a normal texture, the occlusion strength without an
//! occlusion texture, occlusion in a scene without ambient or environment light, the emissive
//! strength and the emissive texture of a black emission, the texture transform of a material
//! without textures.

use eframe::egui;

use super::settings_ui::param;
use crate::material::overrides::{MapOverride, MaterialOverride, ModelTexture};
use crate::material::{AlphaMode, MapSource, Material};

/// Edits `ov`, the scene's override of the glTF material `own`. `indirect_light`: whether the
/// scene has ambient or environment light, the only light occlusion darkens. Returns whether
/// `ov` changed.
pub fn model_material_ui(ui: &mut egui::Ui, own: &Material, ov: &mut MaterialOverride, indirect_light: bool) -> bool {
    let MaterialOverride {
        albedo,
        alpha,
        metallic,
        roughness,
        normal_scale,
        occlusion_strength,
        emissive,
        alpha_mode,
        alpha_cutoff,
        double_sided,
        uv_offset,
        uv_rotation,
        uv_scale,
        // Edited below through `texture_mut`, slot by slot.
        albedo_map: _,
        metallic_roughness_map: _,
        normal_map: _,
        occlusion_map: _,
        emissive_map: _,
    } = ov.clone();
    let mut out = ov.clone();
    let mut changed = false;
    let present = |t: ModelTexture| match ov.texture(t) {
        Some(MapOverride::Enabled(false)) => false,
        Some(MapOverride::Path(_)) => true,
        _ => t.source(own).is_some(),
    };

    ui.horizontal(|ui| {
        ui.label("base colour").on_hover_text("baseColorFactor, linear RGB; multiplies the base colour texture");
        changed |= components(ui, &mut out.albedo, albedo, own.albedo, ["R ", "G ", "B "], 0.0..=1.0);
    });
    let mode = alpha_mode.unwrap_or(own.alpha_mode);
    if mode != AlphaMode::Opaque {
        changed |= scalar(ui, &mut out.alpha, alpha, own.alpha, 0.0..=1.0, "alpha", "baseColorFactor alpha");
    }
    changed |= scalar(ui, &mut out.metallic, metallic, own.metallic, 0.0..=1.0, "metallic", "metallicFactor");
    changed |= scalar(
        ui,
        &mut out.roughness,
        roughness,
        own.roughness,
        0.0..=1.0,
        "roughness",
        "roughnessFactor: perceptual roughness, α = roughness²",
    );
    if present(ModelTexture::Normal) {
        let tip = "normalTexture scale: the XY perturbation's scale";
        changed |= scalar(ui, &mut out.normal_scale, normal_scale, own.normal_scale, 0.0..=10.0, "normal scale", tip);
    }
    if present(ModelTexture::Occlusion) && indirect_light {
        let tip = "occlusionTexture strength: how much the texture darkens ambient and environment light";
        let (v, o) = (occlusion_strength, own.occlusion_strength);
        changed |= scalar(ui, &mut out.occlusion_strength, v, o, 0.0..=1.0, "occlusion strength", tip);
    }
    changed |= emissive_ui(ui, &mut out.emissive, emissive, own.emissive);

    let mut new_mode = mode;
    egui::ComboBox::from_label("alpha mode").selected_text(format!("{mode:?}")).show_ui(ui, |ui| {
        for m in [AlphaMode::Opaque, AlphaMode::Mask, AlphaMode::Blend] {
            ui.selectable_value(&mut new_mode, m, format!("{m:?}"));
        }
    });
    if new_mode != mode {
        out.alpha_mode = (new_mode != own.alpha_mode).then_some(new_mode);
        changed = true;
    }
    if mode == AlphaMode::Mask {
        let tip = "MASK discards fragments whose alpha is below this";
        changed |= scalar(ui, &mut out.alpha_cutoff, alpha_cutoff, own.alpha_cutoff, 0.0..=1.0, "alpha cutoff", tip);
    }
    let mut two_sided = double_sided.unwrap_or(own.double_sided);
    if ui.checkbox(&mut two_sided, "double-sided").on_hover_text("off: back faces are culled").changed() {
        out.double_sided = (two_sided != own.double_sided).then_some(two_sided);
        changed = true;
    }

    ui.separator();
    for t in ModelTexture::ALL {
        if t == ModelTexture::Occlusion && !indirect_light {
            ui.label(format!("{}: no effect without ambient or environment light", t.label()));
            continue;
        }
        // The emissive factor multiplies the texture: under black emission it shows nothing.
        if t == ModelTexture::Emissive && out.emissive.unwrap_or(own.emissive) == [0.0; 3] {
            ui.label(format!("{}: no effect while the emission is black", t.label()));
            continue;
        }
        changed |= texture_ui(ui, t, own, &mut out);
    }
    let black = out.emissive.unwrap_or(own.emissive) == [0.0; 3];
    if ModelTexture::ALL.into_iter().any(|t| present(t) && !(t == ModelTexture::Emissive && black)) {
        ui.label("texture transform (every texture)")
            .on_hover_text("KHR_texture_transform: uv' = offset + R(rotation)·(uv·scale)");
        ui.horizontal(|ui| {
            ui.label("offset");
            changed |= components(ui, &mut out.uv_offset, uv_offset, own.uv_offset, ["U ", "V "], f32::MIN..=f32::MAX);
        });
        let tip = "counter-clockwise rotation of the texture coordinates";
        let range = -std::f32::consts::PI..=std::f32::consts::PI;
        changed |= scalar(ui, &mut out.uv_rotation, uv_rotation, own.uv_rotation, range, "rotation", tip);
        ui.horizontal(|ui| {
            ui.label("scale");
            changed |= components(ui, &mut out.uv_scale, uv_scale, own.uv_scale, ["U ", "V "], f32::MIN..=f32::MAX);
        });
    }
    if changed {
        *ov = out;
    }
    changed
}

/// A slider over the override of a scalar, `own` being the model's value.
fn scalar(
    ui: &mut egui::Ui,
    slot: &mut Option<f32>,
    current: Option<f32>,
    own: f32,
    range: std::ops::RangeInclusive<f32>,
    label: &str,
    tip: &str,
) -> bool {
    let mut v = current.unwrap_or(own);
    let changed = param(ui, &mut v, range, label, "", &format!("{tip}; the model's value is {own}"), own);
    if changed {
        *slot = (v != own).then_some(v);
    }
    changed
}

/// One drag value per component of a vector override.
fn components<const N: usize>(
    ui: &mut egui::Ui,
    slot: &mut Option<[f32; N]>,
    current: Option<[f32; N]>,
    own: [f32; N],
    names: [&str; N],
    range: std::ops::RangeInclusive<f32>,
) -> bool {
    let mut v = current.unwrap_or(own);
    let mut changed = false;
    for (c, name) in v.iter_mut().zip(names) {
        changed |= ui.add(egui::DragValue::new(c).speed(0.005).range(range.clone()).prefix(name)).changed();
    }
    if changed {
        *slot = (v != own).then_some(v);
    }
    changed
}

/// Emission as glTF writes it: a colour factor in [0, 1] and a strength
/// (KHR_materials_emissive_strength); the override stores their product, the radiance.
fn emissive_ui(ui: &mut egui::Ui, slot: &mut Option<[f32; 3]>, current: Option<[f32; 3]>, own: [f32; 3]) -> bool {
    let radiance = current.unwrap_or(own);
    // The strength the user set is remembered with the radiance it gave, so that dimming the
    // colour keeps it; any other radiance (an undo, another material) starts from the split an
    // export writes: the largest channel of the factor at 1.
    let id = ui.make_persistent_id("emissive strength");
    let peak = radiance.iter().copied().fold(0.0f32, f32::max);
    let strength = ui
        .data(|d| d.get_temp::<(f32, [f32; 3])>(id))
        .filter(|(s, r)| *r == radiance && *s >= 1.0 && peak <= *s * (1.0 + 1e-4))
        .map_or(peak.max(1.0), |(s, _)| s);
    let mut colour = radiance.map(|c| c / strength);
    let mut new_strength = strength;
    let mut changed = false;
    ui.horizontal(|ui| {
        ui.label("emissive").on_hover_text("emissiveFactor, linear RGB; multiplies the emissive texture");
        for (c, name) in colour.iter_mut().zip(["R ", "G ", "B "]) {
            changed |= ui.add(egui::DragValue::new(c).speed(0.005).range(0.0..=1.0).prefix(name)).changed();
        }
    });
    if colour.iter().any(|c| *c > 0.0) {
        // The range grows to hold any strength, so that the slider never clamps what it shows.
        let top = strength.max(1000.0);
        let slider = egui::Slider::new(&mut new_strength, 1.0..=top).logarithmic(true).text("emissive strength");
        changed |= ui
            .add(slider)
            .on_hover_text("KHR_materials_emissive_strength: multiplies the factor; W/(sr·m²) per unit of colour")
            .changed();
    }
    if changed {
        let v = colour.map(|c| c * new_strength);
        ui.data_mut(|d| d.insert_temp(id, (new_strength, v)));
        *slot = (v != own).then_some(v);
    }
    changed
}

/// One texture slot: on or off, and the image: the model's own, or a file typed or dropped on
/// the row.
fn texture_ui(ui: &mut egui::Ui, t: ModelTexture, own: &Material, out: &mut MaterialOverride) -> bool {
    let own_source = t.source(own);
    let mut changed = false;
    let row = ui.horizontal(|ui| {
        let available = own_source.is_some() || matches!(out.texture(t), Some(MapOverride::Path(_)));
        if available {
            let mut on = !matches!(out.texture(t), Some(MapOverride::Enabled(false)));
            if ui.checkbox(&mut on, t.label()).on_hover_text("off: the factor alone").changed() {
                *out.texture_mut(t) = if on { None } else { Some(MapOverride::Enabled(false)) };
                changed = true;
            }
        } else {
            ui.label(format!("{}: none", t.label()));
        }
    });
    // The image: a path field (Enter applies it), or a file dropped on the row.
    let id = ui.make_persistent_id(("texture path", t.key()));
    let written = match out.texture(t) {
        Some(MapOverride::Path(p)) => p.clone(),
        _ => String::new(),
    };
    let mut text = ui.data(|d| d.get_temp::<String>(id)).unwrap_or_else(|| written.clone());
    let hint = match own_source {
        Some(MapSource::Gltf { image, .. }) => format!("the model's image {image}: type or drop a file to replace it"),
        Some(MapSource::File(p)) => format!("{}: type or drop a file to replace it", p.display_path().display()),
        None => "type or drop an image to add one".into(),
    };
    let field = ui.add(egui::TextEdit::singleline(&mut text).hint_text(hint).desired_width(f32::INFINITY));
    let field = field.on_hover_text(format!("{}: an image file, resolved from the scene's folder", t.key()));
    let entered = field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
    let dropped = (row.response.contains_pointer() || field.contains_pointer())
        .then(|| ui.input(|i| i.raw.dropped_files.first().map(|f| f.path().to_path_buf())))
        .flatten()
        .filter(|p| is_image_path(p));
    if dropped.is_some() {
        // The workbench's own drop handling (scenes, environment maps) leaves this file alone.
        let pass = ui.ctx().cumulative_pass_nr();
        ui.data_mut(|d| d.insert_temp(drop_taken_id(), pass));
    }
    let was_dropped = dropped.is_some();
    if let Some(path) = dropped {
        text = path.display().to_string();
    }
    if entered || was_dropped {
        let trimmed = text.trim();
        let new = match (trimmed.is_empty(), out.texture(t)) {
            // An empty field clears a replacement; a texture switched off stays off.
            (true, Some(MapOverride::Path(_))) => None,
            (true, other) => other.clone(),
            (false, _) => Some(MapOverride::Path(trimmed.to_string())),
        };
        if new.as_ref() != out.texture(t).as_ref() {
            *out.texture_mut(t) = new;
            changed = true;
        }
        ui.data_mut(|d| d.remove::<String>(id));
    } else if field.changed() || field.has_focus() {
        ui.data_mut(|d| d.insert_temp(id, text));
    } else {
        ui.data_mut(|d| d.remove::<String>(id));
    }
    changed
}

fn drop_taken_id() -> egui::Id {
    egui::Id::unique("kiln: a texture slot took the dropped file")
}

/// Whether a texture slot took this pass's dropped file (so nothing else opens it).
pub fn texture_took_drop(ctx: &egui::Context) -> bool {
    ctx.data(|d| d.get_temp::<u64>(drop_taken_id())) == Some(ctx.cumulative_pass_nr())
}

pub(super) fn is_image_path(p: &std::path::Path) -> bool {
    let lower = p.to_string_lossy().to_ascii_lowercase();
    crate::map_image::IMAGE_EXTENSIONS.iter().any(|e| lower.ends_with(&format!(".{e}")))
}
