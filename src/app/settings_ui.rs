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

use crate::scene::{Background, EnvironmentDesc, LightDesc, LightKind, RangeWindow, UserPass};
use crate::settings::{
    BloomMethod, BloomSettings, DebugView, HdrFormat, IrradianceMethod, MipFilter, ParamValue, PassStage, PostSettings,
    RenderSettings, Resolution, ShadowFilter, ShadowSettings, ShaftsSettings, Tonemapper, UserPassDesc,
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

/// `[render.shadows]`: the filter, the map size, the taps and both biases.
pub fn shadows_ui(ui: &mut egui::Ui, shadows: &mut ShadowSettings) -> bool {
    let ShadowSettings { filter, map_size, pcf_taps, blocker_taps, pcf_radius, depth_bias, normal_bias } = shadows;
    let d = ShadowSettings::DEFAULT;
    let mut changed = false;
    egui::ComboBox::from_label("shadow filter")
        .selected_text(filter.name())
        .show_ui(ui, |ui| {
            for f in ShadowFilter::ALL {
                changed |= ui.selectable_value(filter, f, f.name()).changed();
            }
        })
        .response
        .on_hover_text("hard: one comparison; pcf: a fixed soft edge; pcss: a penumbra that follows the light's size");
    changed |= ui
        .add(egui::Slider::new(map_size, 16..=8192).logarithmic(true).text("map size").suffix(" texels"))
        .on_hover_text(format!("texels per side of each shadow map (default {})", d.map_size))
        .changed();
    changed |= param(ui, pcf_taps, 1..=64, "PCF taps", "", "comparisons per shadowed pixel", d.pcf_taps);
    changed |= param(ui, blocker_taps, 1..=64, "blocker taps", "", "PCSS's blocker search", d.blocker_taps);
    changed |= param(ui, pcf_radius, 0.0..=32.0, "PCF radius", "texels", "the pcf filter's radius", d.pcf_radius);
    let tip = "toward the light, times the slope min(tan θ, 10): removes acne, may lift contact shadows";
    changed |= param(ui, depth_bias, 0.0..=16.0, "depth bias", "texels", tip, d.depth_bias);
    let tip = "along the normal, times sin θ: removes acne at grazing light";
    changed |= param(ui, normal_bias, 0.0..=16.0, "normal bias", "texels", tip, d.normal_bias);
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
        split_sum_dominant_direction,
        // Shown with the user passes, the shaders that read it.
        time: _,
        // Its own section: debug_view_ui.
        debug_view: _,
        // Its own section: shadows_ui.
        shadows: _,
    } = render;
    let mut changed = false;
    changed |= ui
        .checkbox(multiscatter, "multiple-scattering compensation")
        .on_hover_text(
            "scale the specular lobe by 1 + F0·(1/E − 1) so rough metals keep their energy (Fdez-Agüera 2019)",
        )
        .changed();
    changed |= ui
        .checkbox(split_sum_dominant_direction, "split sum: dominant direction")
        .on_hover_text(
            "read the environment's specular along the lobe's dominant direction, pulled toward the normal as \
             roughness grows (Lagarde & de Rousiers 2014), not the mirror direction",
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

/// A slider over a key the file may leave out: shows `default` until edited, then writes it.
#[allow(clippy::too_many_arguments)]
fn optional_param(
    ui: &mut egui::Ui,
    value: &mut Option<f32>,
    range: RangeInclusive<f32>,
    label: &str,
    unit: &str,
    tip: &str,
    default: f32,
) -> bool {
    let mut v = value.unwrap_or(default);
    let changed = param(ui, &mut v, range, label, unit, tip, default);
    if changed {
        *value = Some(v);
    }
    changed
}

/// Where a light travelling along `direction` comes from, as (azimuth, elevation) in degrees:
/// azimuth about +Y from +Z toward +X, elevation above the horizon.
pub fn azimuth_elevation_from_direction(direction: glam::Vec3) -> (f32, f32) {
    let from = -direction.normalize_or(glam::Vec3::NEG_Y);
    // Straight up or down has no azimuth: 0, rather than atan2's ±180° of a signed zero.
    let azimuth = if from.x.hypot(from.z) > 1e-6 { from.x.atan2(from.z).to_degrees() } else { 0.0 };
    (azimuth, from.y.clamp(-1.0, 1.0).asin().to_degrees())
}

/// The direction a light coming from (azimuth, elevation), degrees, travels.
pub fn direction_from_azimuth_elevation(azimuth_deg: f32, elevation_deg: f32) -> glam::Vec3 {
    let (sin_az, cos_az) = azimuth_deg.to_radians().sin_cos();
    let (sin_el, cos_el) = elevation_deg.to_radians().sin_cos();
    -glam::Vec3::new(cos_el * sin_az, sin_el, cos_el * cos_az)
}

/// One `[[lights]]` entry: its kind, then the keys that kind takes. Changing the kind drops the
/// keys the new kind does not take and gives a direction to a kind that needs one, so the light
/// stays valid.
pub fn light_ui(ui: &mut egui::Ui, light: &mut LightDesc) -> bool {
    let mut changed = false;
    let before = light.kind;
    egui::ComboBox::from_label("kind").selected_text(light.kind.name()).show_ui(ui, |ui| {
        for kind in LightKind::ALL {
            ui.selectable_value(&mut light.kind, kind, kind.name());
        }
    });
    if light.kind != before {
        *light = light_as_kind(light, light.kind);
        changed = true;
    }
    let LightDesc {
        kind,
        color,
        intensity,
        shadows,
        position,
        range,
        range_window,
        emitter,
        emitter_radius,
        direction,
        inner_cone_deg,
        outer_cone_deg,
        angular_diameter_deg,
    } = light;
    let kind = *kind;
    changed |= light_placement_ui(ui, kind, position, direction);
    ui.horizontal(|ui| {
        ui.label("colour (linear)");
        changed |= color_edit(ui, color).changed();
    });
    let (unit, tip) = match kind {
        LightKind::Directional => ("W/m²", "irradiance on a surface facing the light"),
        LightKind::Point => ("W/sr", "radiant intensity; irradiance falls off as I/d²"),
        LightKind::Spot => ("W/sr", "radiant intensity on the axis; irradiance falls off as I/d²"),
    };
    changed |= param(ui, intensity, 0.0..=1000.0, "intensity", unit, tip, 10.0);
    if kind == LightKind::Spot {
        changed |= spot_cone_ui(ui, inner_cone_deg, outer_cone_deg);
    }
    if LightDesc::takes(kind, "range") {
        changed |= light_range_ui(ui, range, range_window);
    }
    if kind == LightKind::Directional {
        changed |= optional_param(
            ui,
            angular_diameter_deg,
            0.01..=90.0,
            "angular diameter",
            "°",
            "the sun disc's size (the sun: 0.53°)",
            LightDesc::DEFAULT_ANGULAR_DIAMETER_DEG,
        );
    }
    changed |= ui
        .checkbox(shadows, "casts shadows")
        .on_hover_text("render a shadow map for this light ([render.shadows] sets how)")
        .changed();
    let mut e = emitter.unwrap_or(false);
    let tip = match kind {
        LightKind::Directional => "draw a sun disc at infinity (a source for sun shafts)",
        _ => "draw the light as a glowing sphere (a source for sun shafts)",
    };
    if ui.checkbox(&mut e, "emitter").on_hover_text(tip).changed() {
        *emitter = Some(e);
        changed = true;
    }
    if LightDesc::takes(kind, "emitter_radius") {
        changed |= optional_param(
            ui,
            emitter_radius,
            0.001..=1.0,
            "emitter radius",
            "m",
            "radius of the emitter sphere",
            LightDesc::DEFAULT_EMITTER_RADIUS,
        );
    }
    changed
}

/// A light's position (point, spot) and direction as azimuth and elevation (spot, directional).
fn light_placement_ui(
    ui: &mut egui::Ui,
    kind: LightKind,
    position: &mut Option<[f32; 3]>,
    direction: &mut Option<[f32; 3]>,
) -> bool {
    let mut changed = false;
    if LightDesc::takes(kind, "position") {
        ui.horizontal(|ui| {
            ui.label("position (m)");
            let mut p = position.unwrap_or([0.0; 3]);
            let mut moved = false;
            for (c, name) in p.iter_mut().zip(["x ", "y ", "z "]) {
                moved |= ui.add(egui::DragValue::new(c).speed(0.02).prefix(name)).changed();
            }
            if moved {
                *position = Some(p);
                changed = true;
            }
        });
    }
    if LightDesc::takes(kind, "direction") {
        let d = direction.map_or(glam::Vec3::from(LightDesc::FALLBACK_DIRECTION), glam::Vec3::from);
        let (mut azimuth, mut elevation) = azimuth_elevation_from_direction(d);
        let tip = "where the light comes from, about +Y from +Z toward +X";
        let a = param(ui, &mut azimuth, -180.0..=180.0, "azimuth", "°", tip, 0.0);
        let e = param(ui, &mut elevation, -90.0..=90.0, "elevation", "°", "the light's height above the horizon", 90.0);
        if a || e {
            *direction = Some(direction_from_azimuth_elevation(azimuth, elevation).to_array());
            changed = true;
        }
    }
    changed
}

/// A spot's cone half-angles, kept inner ≤ outer whichever moved.
fn spot_cone_ui(ui: &mut egui::Ui, inner_cone_deg: &mut Option<f32>, outer_cone_deg: &mut Option<f32>) -> bool {
    let mut changed = optional_param(
        ui,
        inner_cone_deg,
        0.0..=90.0,
        "inner cone",
        "°",
        "half-angle of full intensity",
        LightDesc::DEFAULT_INNER_CONE_DEG,
    );
    changed |= optional_param(
        ui,
        outer_cone_deg,
        0.1..=90.0,
        "outer cone",
        "°",
        "half-angle beyond which the spot is dark",
        LightDesc::DEFAULT_OUTER_CONE_DEG,
    );
    if let (Some(i), o) = (*inner_cone_deg, outer_cone_deg.unwrap_or(LightDesc::DEFAULT_OUTER_CONE_DEG))
        && i > o
    {
        *inner_cone_deg = Some(o);
    }
    changed
}

/// A point or spot light's range, and the window's shape once it has one.
fn light_range_ui(ui: &mut egui::Ui, range: &mut Option<f32>, range_window: &mut Option<RangeWindow>) -> bool {
    let mut changed = optional_param(
        ui,
        range,
        0.0..=100.0,
        "range",
        "m",
        "0 is unbounded; otherwise a window reaching 0 at the range",
        0.0,
    );
    if range.is_some_and(|r| r > 0.0) {
        let mut w = range_window.unwrap_or_default();
        let before = w;
        egui::ComboBox::from_label("range window").selected_text(format!("{w:?}")).show_ui(ui, |ui| {
            ui.selectable_value(&mut w, RangeWindow::Smooth, "Smooth").on_hover_text("saturate(1 − (d/r)⁴)²");
            ui.selectable_value(&mut w, RangeWindow::Gltf, "Gltf").on_hover_text("saturate(1 − (d/r)⁴), glTF's");
        });
        if w != before {
            *range_window = Some(w);
            changed = true;
        }
    }
    changed
}

/// `light` turned into `kind`: the keys both take are kept, the others dropped, and a kind that
/// needs a direction gets one (toward the origin from a point light, else straight down).
pub fn light_as_kind(light: &LightDesc, kind: LightKind) -> LightDesc {
    let keep = |key: &str| LightDesc::takes(kind, key);
    let direction = light.direction.or_else(|| {
        let toward_origin = (-light.position()).try_normalize()?;
        Some(toward_origin.to_array())
    });
    LightDesc {
        kind,
        color: light.color,
        intensity: light.intensity,
        shadows: light.shadows,
        position: light.position.filter(|_| keep("position")),
        range: light.range.filter(|_| keep("range")),
        range_window: light.range_window.filter(|_| keep("range_window")),
        emitter: light.emitter.filter(|_| keep("emitter")),
        emitter_radius: light.emitter_radius.filter(|_| keep("emitter_radius")),
        direction: if keep("direction") { Some(direction.unwrap_or(LightDesc::FALLBACK_DIRECTION)) } else { None },
        inner_cone_deg: light.inner_cone_deg.filter(|_| keep("inner_cone_deg")),
        outer_cone_deg: light.outer_cone_deg.filter(|_| keep("outer_cone_deg")),
        angular_diameter_deg: light.angular_diameter_deg.filter(|_| keep("angular_diameter_deg")),
    }
}
