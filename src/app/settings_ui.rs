//! The settings panels as functions of the data they edit: each takes `&mut` of one plain
//! settings struct (or two), draws its controls and returns whether anything changed. No GPU and
//! no workbench state, so each is tested on its own with `Harness::new_ui`. Each destructures its
//! struct, so a new setting is a compile error here until it has a control (or is marked `_`).
//!
//! Every slider shows its unit and a tooltip, and a double-click resets it to the format's default
//! (the value a scene file gets when it leaves the key out).

use std::fmt::Display;
use std::ops::RangeInclusive;

use eframe::egui;

use crate::scene::{Background, EnvironmentDesc, UserPass};
use crate::settings::{
    BloomMethod, BloomSettings, DebugView, HdrFormat, IrradianceMethod, MipFilter, ParamValue, PassStage, PostSettings,
    RenderSettings, Resolution, ShaftsSettings, Tonemapper, UserPassDesc,
};
use crate::shaders::params::{ParamControl, ParamField, ParamType};

/// A slider with its unit and tooltip; double-click resets it to `default`. Returns whether it changed.
pub fn param<N: egui::emath::Numeric + Display>(
    ui: &mut egui::Ui,
    value: &mut N,
    range: RangeInclusive<N>,
    label: &str,
    unit: &str,
    tip: &str,
    default: N,
) -> bool {
    let mut slider = egui::Slider::new(value, range).text(label);
    if !unit.is_empty() {
        slider = slider.suffix(format!(" {unit}"));
    }
    let response = ui.add(slider);
    let unit_text = if unit.is_empty() { String::new() } else { format!(" {unit}") };
    let response = response.on_hover_text(format!("{tip}\nDefault: {default}{unit_text}. Double-click to reset."));
    let mut changed = response.changed();
    if response.double_clicked() {
        *value = default;
        changed = true;
    }
    changed
}

/// A linear-RGB colour button. egui writes its colour back converted even when nothing was
/// picked, which would count as an edit; this writes only a real change.
pub fn color_edit(ui: &mut egui::Ui, value: &mut [f32; 3]) -> egui::Response {
    let mut copy = *value;
    let response = ui.color_edit_button_rgb(&mut copy);
    if response.changed() {
        *value = copy;
    }
    response
}

pub fn resolution_combo(ui: &mut egui::Ui, id: &str, value: &mut Resolution) -> bool {
    let mut changed = false;
    egui::ComboBox::from_label(id).selected_text(format!("{value:?}")).show_ui(ui, |ui| {
        for r in [Resolution::Full, Resolution::Half, Resolution::Quarter] {
            changed |= ui.selectable_value(value, r, format!("{r:?}")).changed();
        }
    });
    changed
}

/// `[post]` without its effects: HDR, exposure and the tone mapper.
pub fn post_ui(ui: &mut egui::Ui, post: &mut PostSettings) -> bool {
    let d = PostSettings::DEFAULT;
    let PostSettings { hdr, exposure_ev, tonemap, bloom: _, shafts: _, passes: _ } = post;
    let mut changed = ui
        .checkbox(hdr, "HDR (1)")
        .on_hover_text("off: clamp and quantise to 8 bits before tone mapping, as without a float target")
        .changed();
    changed |=
        param(ui, exposure_ev, -10.0..=10.0, "exposure", "EV", "radiance × 2^EV before tone mapping", d.exposure_ev);
    egui::ComboBox::from_label("tone mapper").selected_text(format!("{tonemap:?}")).show_ui(ui, |ui| {
        for t in Tonemapper::ALL {
            changed |= ui.selectable_value(tonemap, t, format!("{t:?}")).changed();
        }
    });
    changed
}

/// `[post.bloom]`.
pub fn bloom_ui(ui: &mut egui::Ui, bloom: &mut BloomSettings) -> bool {
    let d = BloomSettings::DEFAULT;
    // Kept iterations are for exports and the inspector's list; the scene file sets them.
    let BloomSettings {
        enabled,
        method,
        threshold,
        knee,
        blur_passes,
        levels,
        resolution,
        intensity,
        keep_iterations: _,
    } = bloom;
    let mut changed = ui.checkbox(enabled, "enabled").changed();
    egui::ComboBox::from_label("method").selected_text(format!("{method:?}")).show_ui(ui, |ui| {
        for m in [BloomMethod::Gaussian, BloomMethod::Pyramid] {
            changed |= ui.selectable_value(method, m, format!("{m:?}")).changed();
        }
    });
    let tip = "brightness (max channel, after exposure) where bloom starts";
    changed |= param(ui, threshold, 0.0..=10.0, "threshold", "", tip, d.threshold);
    changed |= param(ui, knee, 0.0..=2.0, "knee", "", "width of the soft knee; 0 is the seed's hard step", d.knee);
    let sigma = format!("Gaussian: σ = {:.2}·√passes texels", crate::settings::bloom::GAUSSIAN_SIGMA_TEXELS);
    changed |= param(ui, blur_passes, 0..=32, "blur passes", "H+V", &sigma, d.blur_passes);
    changed |= param(ui, levels, 1..=10, "pyramid levels", "", "Pyramid: downsampled levels", d.levels);
    changed |= param(ui, intensity, 0.0..=4.0, "intensity", "×", "multiplier of the blurred image", d.intensity);
    changed |= resolution_combo(ui, "bloom resolution", resolution);
    changed
}

/// `[post.shafts]`.
pub fn shafts_ui(ui: &mut egui::Ui, shafts: &mut ShaftsSettings) -> bool {
    let d = ShaftsSettings::DEFAULT;
    let ShaftsSettings { enabled, samples, density, weight, decay, exposure, jitter, resolution } = shafts;
    let mut changed = ui.checkbox(enabled, "enabled").on_hover_text("runs when an emitter is in view").changed();
    changed |=
        param(ui, samples, 1..=256, "samples", "per ray", "samples along each ray toward the emitter", d.samples);
    let tip = "fraction of the pixel-to-emitter segment marched";
    changed |= param(ui, density, 0.0..=2.0, "density", "", tip, d.density);
    changed |= param(ui, weight, 0.0..=1.0, "weight", "", "weight of each sample", d.weight);
    changed |= param(ui, decay, 0.8..=1.0, "decay", "per sample", "exponential falloff along the ray", d.decay);
    let tip = "scale of the result, added after exposure";
    changed |= param(ui, exposure, 0.0..=2.0, "exposure", "×", tip, d.exposure);
    changed |=
        ui.checkbox(jitter, "jitter").on_hover_text("jitter each march start: noise instead of banding").changed();
    changed |= resolution_combo(ui, "shafts resolution", resolution);
    changed
}

/// `render.debug_view`: what the viewport shows instead of the lit image, with its encoding.
/// `has_environment`: whether an environment map lights the scene (its two views need one).
pub fn debug_view_ui(ui: &mut egui::Ui, view: &mut DebugView, has_environment: bool) -> bool {
    let mut changed = false;
    egui::ComboBox::from_label("debug view")
        .selected_text(view.name())
        .show_ui(ui, |ui| {
            for v in DebugView::ALL {
                let enabled = !v.needs_environment() || has_environment;
                let r = ui.add_enabled(enabled, egui::Button::selectable(*view == v, v.name()));
                let r = if enabled { r } else { r.on_disabled_hover_text("the scene has no environment map") };
                if r.clicked() && *view != v {
                    *view = v;
                    changed = true;
                }
            }
        })
        .response
        .on_hover_text("show one material input or one part of the lighting (keys 3 and 4: roughness, metallic)");
    if view.is_on() {
        ui.label(egui::RichText::new(view.encoding_note()).small());
        ui.label(egui::RichText::new("bloom, sun shafts, user passes and the background are off").small());
    }
    changed
}

/// The lighting pass's `[render]` options and the `[environment]` terms.
pub fn lighting_ui(ui: &mut egui::Ui, render: &mut RenderSettings, environment: &mut EnvironmentDesc) -> bool {
    // The output size follows the viewport; analytic spheres and the BRDF are edited elsewhere.
    let RenderSettings {
        width: _,
        height: _,
        brdf: _,
        msaa,
        sphere_segments,
        analytic_spheres: _,
        hdr_format,
        anisotropy,
        mip_filter,
        environment_size,
        environment_samples,
        irradiance,
        dfg_size,
        multiscatter,
        // Shown with the user passes, the shaders that read it.
        time: _,
        // Its own section: debug_view_ui.
        debug_view: _,
    } = render;
    let mut changed = false;
    changed |= ui
        .checkbox(multiscatter, "multiple-scattering compensation")
        .on_hover_text(
            "scale the specular lobe by 1 + F0·(1/E − 1) so rough metals keep their energy (Fdez-Agüera 2019)",
        )
        .changed();
    let mut msaa4 = *msaa == 4;
    if ui.checkbox(&mut msaa4, "4× MSAA").changed() {
        *msaa = if msaa4 { 4 } else { 1 };
        changed = true;
    }
    egui::ComboBox::from_label("HDR target")
        .selected_text(format!("{hdr_format:?}"))
        .show_ui(ui, |ui| {
            for f in HdrFormat::ALL {
                changed |= ui.selectable_value(hdr_format, f, format!("{f:?}")).changed();
            }
        })
        .response
        .on_hover_text("storage of the lighting target: Rgba32Float removes f16 rounding for twice the bytes");
    changed |= ui
        .add(egui::Slider::new(sphere_segments, 8..=1024).logarithmic(true).text("sphere segments"))
        .on_hover_text("tessellation of built-in spheres and tori (default 128); see kiln bench for its error")
        .changed();
    changed |= ui
        .add(egui::Slider::new(anisotropy, 1..=16).text("anisotropy"))
        .on_hover_text("maximum anisotropy of material-map sampling (default 16; 1 = off)")
        .changed();
    egui::ComboBox::from_label("mip filter")
        .selected_text(format!("{mip_filter:?}"))
        .show_ui(ui, |ui| {
            for f in [MipFilter::Linear, MipFilter::Nearest] {
                changed |= ui.selectable_value(mip_filter, f, format!("{f:?}")).changed();
            }
        })
        .response
        .on_hover_text("linear blends two mip levels (trilinear); nearest takes one");
    changed |= ui
        .add(egui::Slider::new(environment_size, 8..=2048).logarithmic(true).text("environment cube size"))
        .on_hover_text("face size of the environment cube map, texels (default 256); re-bakes the map")
        .changed();
    changed |= ui
        .add(egui::Slider::new(environment_samples, 1..=4096).logarithmic(true).text("prefilter samples"))
        .on_hover_text("GGX samples per texel of the prefiltered specular levels (default 256); re-bakes the map")
        .changed();
    egui::ComboBox::from_label("irradiance")
        .selected_text(irradiance.name())
        .show_ui(ui, |ui| {
            for m in IrradianceMethod::ALL {
                changed |= ui.selectable_value(irradiance, m, m.name()).changed();
            }
        })
        .response
        .on_hover_text("sh: order-2 spherical harmonics (no texture); convolution: a cosine-convolved cube map");
    changed |= ui
        .add(egui::Slider::new(dfg_size, 8..=512).logarithmic(true).text("DFG table size"))
        .on_hover_text("texels per side of the split-sum table (default 64)")
        .changed();
    let EnvironmentDesc { ambient, .. } = environment;
    ui.horizontal(|ui| {
        ui.label("ambient (linear)");
        changed |= color_edit(ui, ambient)
            .on_hover_text("radiance arriving from every direction, added to the map's")
            .changed();
    });
    changed
}

/// The bundled environment maps, as `environment.map` names them.
pub const BUNDLED_ENVIRONMENTS: [(&str, &str); 3] = [
    ("studio", "builtin:environments/studio.exr"),
    ("park (sun)", "builtin:environments/park.exr"),
    ("apartment", "builtin:environments/apartment.exr"),
];

/// `[environment]`: the map, its intensity and rotation, and the background.
pub fn environment_ui(ui: &mut egui::Ui, environment: &mut EnvironmentDesc) -> bool {
    let EnvironmentDesc { map, intensity_ev, rotation_deg, background, background_roughness, ambient: _ } = environment;
    let mut changed = false;
    let current = match map {
        None => "none".to_string(),
        Some(m) => BUNDLED_ENVIRONMENTS.iter().find(|(_, p)| p == m).map_or_else(|| m.clone(), |(n, _)| n.to_string()),
    };
    egui::ComboBox::from_label("map").selected_text(current).show_ui(ui, |ui| {
        changed |= ui.selectable_value(map, None, "none").changed();
        for (name, path) in BUNDLED_ENVIRONMENTS {
            changed |= ui.selectable_value(map, Some(path.to_string()), name).changed();
        }
    });
    let mut path = map.clone().unwrap_or_default();
    let edit = ui.horizontal(|ui| {
        ui.label("file");
        ui.text_edit_singleline(&mut path).on_hover_text("an equirectangular .hdr or .exr (or a dropped file)")
    });
    if edit.inner.lost_focus() && Some(&path) != map.as_ref() {
        *map = (!path.trim().is_empty()).then(|| path.trim().to_string());
        changed = true;
    }
    let has_map = map.is_some();
    ui.add_enabled_ui(has_map, |ui| {
        let tip = "the map's radiance × 2^EV";
        changed |= param(ui, intensity_ev, -10.0..=10.0, "intensity", "EV", tip, 0.0);
        let tip = "turns the map about +Y (a positive angle carries +X toward −Z); no re-baking";
        changed |= param(ui, rotation_deg, -180.0..=180.0, "rotation", "°", tip, 0.0);
    });
    let mut mode = match background {
        None => {
            if has_map {
                0
            } else {
                2
            }
        }
        Some(Background::Map) => 0,
        Some(Background::Blurred) => 1,
        Some(Background::Color(_)) => 2,
    };
    let before = mode;
    ui.horizontal(|ui| {
        ui.label("background");
        ui.add_enabled(has_map, egui::RadioButton::new(mode == 0, "map")).clicked().then(|| mode = 0);
        ui.add_enabled(has_map, egui::RadioButton::new(mode == 1, "blurred")).clicked().then(|| mode = 1);
        ui.radio_value(&mut mode, 2, "colour");
    });
    if mode != before {
        *background = Some(match mode {
            0 => Background::Map,
            1 => Background::Blurred,
            _ => Background::Color([0.0; 3]),
        });
        changed = true;
    }
    match background {
        Some(Background::Color(c)) => {
            ui.horizontal(|ui| {
                ui.label("colour (linear)");
                changed |= color_edit(ui, c).changed();
            });
        }
        Some(Background::Blurred) => {
            let tip = "the prefiltered level of this roughness is shown behind the scene";
            changed |= param(ui, background_roughness, 0.0..=1.0, "background roughness", "", tip, 0.4);
        }
        _ => {}
    }
    changed
}

/// The controls of one field of a user shader's `struct Params`, generated from its reflection:
/// a slider with the field's @range and @step (a drag value without a range), a colour picker
/// for @color, a checkbox for @toggle. The tooltip is the field's doc comment; a double-click
/// resets the field to its @default. Returns whether the value changed.
pub fn param_field_ui(ui: &mut egui::Ui, field: &ParamField, value: &mut Vec<f64>) -> bool {
    let n = field.ty.components();
    value.resize(n, 0.0);
    let default_text = field.default.iter().map(|d| format!("{d}")).collect::<Vec<_>>().join(", ");
    let tip = if field.tooltip.is_empty() { field.name.clone() } else { field.tooltip.clone() };
    let tip = format!("{tip}\nDefault: {default_text}. Double-click to reset.");
    let mut changed = false;
    let mut reset = false;
    ui.horizontal(|ui| match field.control {
        ParamControl::Toggle => {
            let mut on = value[0] != 0.0;
            let r = ui.checkbox(&mut on, &field.name).on_hover_text(&tip);
            if r.changed() {
                value[0] = on as u32 as f64;
                changed = true;
            }
        }
        ParamControl::Color => {
            let mut rgba =
                [value[0] as f32, value[1] as f32, value[2] as f32, value.get(3).copied().unwrap_or(1.0) as f32];
            let r = if n == 3 {
                let mut rgb = [rgba[0], rgba[1], rgba[2]];
                let r = color_edit(ui, &mut rgb);
                rgba[..3].copy_from_slice(&rgb);
                r
            } else {
                // Only read back when changed: egui writes a converted colour even when idle.
                ui.color_edit_button_rgba_unmultiplied(&mut rgba)
            };
            if r.changed() {
                for (v, c) in value.iter_mut().zip(rgba) {
                    *v = c as f64;
                }
                changed = true;
            }
            reset |= r.double_clicked();
            ui.label(&field.name).on_hover_text(&tip);
        }
        ParamControl::Slider => {
            let integer = matches!(field.ty, ParamType::I32 | ParamType::U32);
            for v in value.iter_mut() {
                let r = match field.range {
                    Some((lo, hi)) => {
                        let mut s = egui::Slider::new(v, lo..=hi);
                        if let Some(step) = field.step {
                            s = s.step_by(step);
                        } else if integer {
                            s = s.integer();
                        }
                        if n == 1 {
                            s = s.text(&field.name);
                        }
                        ui.add(s)
                    }
                    None => {
                        let lo = if field.ty == ParamType::U32 { 0.0 } else { f64::NEG_INFINITY };
                        let speed = field.step.unwrap_or(if integer { 1.0 } else { 0.01 });
                        let mut d = egui::DragValue::new(v).speed(speed).range(lo..=f64::INFINITY);
                        if integer {
                            d = d.fixed_decimals(0);
                        }
                        ui.add(d)
                    }
                };
                let r = r.on_hover_text(&tip);
                if integer {
                    *v = v.round();
                }
                changed |= r.changed();
                reset |= r.double_clicked();
            }
            if n > 1 || field.range.is_none() {
                ui.label(&field.name).on_hover_text(&tip);
            }
        }
    });
    if reset {
        *value = field.default.clone();
        changed = true;
    }
    changed
}

/// A shader that does not validate: a STALE badge (with `hover`, what renders meanwhile), the
/// name of what is stale when given, and the diagnostic (`file:line:col: error: …` with the
/// source line and a caret under the column).
pub fn stale_ui(ui: &mut egui::Ui, what: Option<&str>, error: &str, hover: &str) {
    ui.horizontal(|ui| {
        ui.label(
            egui::RichText::new(" STALE ")
                .strong()
                .background_color(egui::Color32::from_rgb(150, 110, 0))
                .color(egui::Color32::BLACK),
        )
        .on_hover_text(hover);
        if let Some(what) = what {
            ui.label(egui::RichText::new(what).strong());
        }
    });
    ui.label(egui::RichText::new(error.trim_end()).monospace().small());
}

/// What a stale user shader renders meanwhile.
fn last_good_hover(has_last_good: bool) -> &'static str {
    if has_last_good {
        "it keeps rendering with its last good version"
    } else {
        "it has no good version yet and does not run"
    }
}

/// The controls of a user shader's Params, editing `values` (field name → value); a field
/// without a value shows its @default. Returns whether a value changed.
pub fn params_ui(
    ui: &mut egui::Ui,
    layout: &crate::shaders::params::ParamsLayout,
    values: &mut std::collections::BTreeMap<String, ParamValue>,
) -> bool {
    let mut changed = false;
    for field in &layout.fields {
        let mut value = values.get(&field.name).map_or_else(|| field.default.clone(), |v| v.0.clone());
        if param_field_ui(ui, field, &mut value) {
            values.insert(field.name.clone(), ParamValue(value));
            changed = true;
        }
    }
    changed
}

/// One `[[post.passes]]` entry: on/off, where it runs, its diagnostic when its file does not
/// validate (it keeps running its last good version), and a control per field of its Params.
pub fn user_pass_ui(ui: &mut egui::Ui, desc: &mut UserPassDesc, pass: &UserPass) -> bool {
    let UserPassDesc { shader, at, enabled, name: _, params } = desc;
    let mut changed = false;
    ui.horizontal(|ui| {
        changed |=
            ui.checkbox(enabled, egui::RichText::new(&pass.name).strong()).on_hover_text(shader.as_str()).changed();
        egui::ComboBox::new(("user pass stage", &pass.name), "runs").selected_text(at.key()).show_ui(ui, |ui| {
            for s in PassStage::ALL {
                changed |= ui.selectable_value(at, s, s.key()).changed();
            }
        });
    });
    if let Some(e) = &pass.error {
        stale_ui(ui, None, e, last_good_hover(pass.shader.is_some()));
    }
    for w in &pass.warnings {
        ui.colored_label(egui::Color32::YELLOW, w);
    }
    let Some(layout) = pass.shader.as_ref().and_then(|s| s.params.as_ref()) else {
        if pass.shader.is_some() {
            ui.small("no struct Params: nothing to tune");
        }
        return changed;
    };
    changed | params_ui(ui, layout, params)
}

/// `[[post.passes]]` and the time the user shaders see.
pub fn user_passes_ui(ui: &mut egui::Ui, passes: &mut [UserPassDesc], resolved: &[UserPass], time: &mut f32) -> bool {
    let tip = "render.time: what user shaders see (frame.time, in.time); continuous mode advances it. \
               Double-click to reset to 0.";
    let mut changed = false;
    ui.horizontal(|ui| {
        let r = ui.add(egui::DragValue::new(time).speed(0.05).range(0.0..=1e6).suffix(" s")).on_hover_text(tip);
        changed |= r.changed();
        if r.double_clicked() {
            *time = 0.0;
            changed = true;
        }
        ui.label("time");
    });
    if passes.is_empty() {
        ui.small("No user passes. `kiln new pass NAME` writes one; add it under [[post.passes]] in the scene file.");
    }
    for (i, (desc, pass)) in passes.iter_mut().zip(resolved).enumerate() {
        ui.push_id(("user pass", i), |ui| {
            ui.separator();
            changed |= user_pass_ui(ui, desc, pass);
        });
    }
    changed
}
