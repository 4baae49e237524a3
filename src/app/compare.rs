//! The compare view: a reference A (the frame pinned earlier, or a render bundle loaded from
//! disk) against the live frame B, target by target, in the viewport.
//!
//! A holds every readable target, so any buffer of the frame compares, not only the final
//! image. Views: a split wipe, a toggle between A and B (key X), the absolute and relative
//! difference with a scale, FLIP's error map, and the texels that changed by more than a
//! threshold. The numbers are `crate::compare`'s, the same as `kiln diff`. While A is set the
//! live frame renders at A's size, so the two always line up.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use eframe::egui;

use crate::compare::{self, DisplayTransform, Encoding, Metrics};
use crate::image_f32::ImageF32;

/// How A and B are shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CompareView {
    /// A left of the split, B right of it; drag the line.
    Split,
    /// A or B whole; X toggles.
    Toggle,
    /// |B − A| × scale, per channel.
    AbsDiff,
    /// |B − A| / max(|A|, ε) × scale, per channel.
    RelDiff,
    /// FLIP's error map, in its magma colours.
    Flip,
    /// B dimmed, with the texels that changed by more than the threshold in [`CHANGED_COLOR`].
    Changed,
}

impl CompareView {
    pub const ALL: [CompareView; 6] = [
        CompareView::Split,
        CompareView::Toggle,
        CompareView::AbsDiff,
        CompareView::RelDiff,
        CompareView::Flip,
        CompareView::Changed,
    ];

    pub fn label(self) -> &'static str {
        match self {
            CompareView::Split => "split",
            CompareView::Toggle => "A/B (X)",
            CompareView::AbsDiff => "|B−A|",
            CompareView::RelDiff => "relative",
            CompareView::Flip => "FLIP",
            CompareView::Changed => "changed",
        }
    }
}

/// The colour of a changed texel in the `Changed` view: a saturated green no tone-mapped
/// render of B dimmed to a third reaches.
pub const CHANGED_COLOR: [u8; 3] = [0, 255, 96];

/// What is shown, besides the two images.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewParams {
    pub view: CompareView,
    /// The split's position, 0 (all B) … 1 (all A), across the image.
    pub split: f32,
    /// The toggle shows A.
    pub show_a: bool,
    /// Multiplies the differences before they are shown.
    pub scale: f32,
    /// The `Changed` view's threshold, in the target's units.
    pub threshold: f32,
}

impl Default for ViewParams {
    fn default() -> Self {
        Self { view: CompareView::Split, split: 0.5, show_a: false, scale: 1.0, threshold: 0.01 }
    }
}

/// The reference: every target of a pinned frame or of a bundle, with how to show them.
#[derive(Debug, Clone)]
pub struct Reference {
    /// Where A came from, for the panel.
    pub label: String,
    /// The size of A's `final`: the live frame renders at it.
    pub size: (u32, u32),
    pub targets: BTreeMap<String, ImageF32>,
    /// A's tone map for its pre-exposed targets (FLIP and the split show them through it).
    pub transform: DisplayTransform,
    /// A's display-encoded targets (`final`, passes after the tone map).
    pub display_targets: BTreeSet<String>,
    /// What was rescaled or is missing.
    pub notes: Vec<String>,
}

impl Reference {
    /// How `target` is shown and FLIPped: display targets as stored, the rest through A's tone map.
    pub fn encoding(&self, target: &str) -> Encoding {
        if self.display_targets.contains(target) { Encoding::Display } else { Encoding::Linear(self.transform) }
    }

    /// A render bundle as A: `final.png` is `final`, each `buffers/<name>.exr` is `<name>`, and
    /// without `buffers/scene_hdr.exr`, `scene.exr` × the bundle's 2^EV is `scene_hdr` (scene.exr
    /// holds scene units; the live scene_hdr is pre-exposed).
    pub fn from_bundle(dir: &Path) -> Result<Self, compare::CompareError> {
        let bundle = compare::Bundle::open(dir)?;
        let mut targets = BTreeMap::new();
        let mut notes = Vec::new();
        for file in bundle.files() {
            let path = dir.join(&file);
            if let Some(name) = file.strip_prefix("buffers/").and_then(|f| f.strip_suffix(".exr")) {
                targets.insert(name.to_string(), compare::read_image(&path)?.0);
            } else if file == "final.png" {
                targets.insert("final".to_string(), compare::read_image(&path)?.0);
            }
        }
        if !targets.contains_key("scene_hdr") && dir.join("scene.exr").is_file() {
            let (mut img, _) = compare::read_image(&dir.join("scene.exr"))?;
            let e = bundle.transform.exposure as f32;
            for t in &mut img.texels {
                for c in &mut t[..3] {
                    *c *= e;
                }
            }
            targets.insert("scene_hdr".to_string(), img);
            notes.push(format!(
                "scene_hdr is the bundle's scene.exr × {e:.4} (2^EV): scene.exr holds scene units, the live scene_hdr is pre-exposed"
            ));
        }
        if !dir.join("buffers").is_dir() {
            notes.push(
                "the bundle has no buffers/ (written without --buffers): only final and scene_hdr compare".into(),
            );
        }
        let Some(size) = targets.get("final").or_else(|| targets.get("scene_hdr")).map(|i| (i.width, i.height)) else {
            return Err(compare::CompareError::NotABundle { path: dir.to_path_buf() });
        };
        Ok(Reference {
            label: dir.display().to_string(),
            size,
            targets,
            transform: DisplayTransform { exposure: 1.0, ..bundle.transform },
            display_targets: bundle.display_targets,
            notes,
        })
    }
}

/// The comparison of one target of one live frame.
pub struct Analysis {
    pub frame_id: u64,
    pub target: String,
    pub b: ImageF32,
    pub metrics: Metrics,
    pub flip: compare::Flip,
}

/// Everything the compare panel and the viewport share.
#[derive(Default)]
pub struct CompareState {
    pub a: Option<Reference>,
    /// Show the comparison in the viewport (the panel can hold A without showing it).
    pub active: bool,
    /// The target compared (default `final`).
    pub target: Option<String>,
    pub params: ViewParams,
    pub bundle_field: String,
    /// Why the last load, pin or comparison failed.
    pub problem: Option<String>,
    pub analysis: Option<Analysis>,
    /// The composed image shown, and what it was composed from.
    pub texture: Option<egui::TextureHandle>,
    pub shown: Option<(u64, String, ViewParamsKey)>,
    /// The texel under the cursor.
    pub hovered: Option<[u32; 2]>,
    /// A drag of the split line is under way (instead of an orbit).
    pub dragging_split: bool,
}

/// [`ViewParams`] as a key: floats by their bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ViewParamsKey(CompareView, u32, bool, u32, u32);

impl From<ViewParams> for ViewParamsKey {
    fn from(p: ViewParams) -> Self {
        ViewParamsKey(p.view, p.split.to_bits(), p.show_a, p.scale.to_bits(), p.threshold.to_bits())
    }
}

impl CompareState {
    /// The size the live frame renders at while the comparison is shown.
    pub fn render_size(&self) -> Option<[u32; 2]> {
        self.a.as_ref().filter(|_| self.active).map(|a| [a.size.0, a.size.1])
    }

    pub fn target_name(&self) -> &str {
        self.target.as_deref().unwrap_or("final")
    }

    /// Sets A; the comparison shows at once.
    pub fn set_reference(&mut self, a: Reference) {
        self.a = Some(a);
        self.active = true;
        self.analysis = None;
        self.shown = None;
        self.problem = None;
    }
}

fn rgba(rgb: &[u8]) -> Vec<egui::Color32> {
    rgb.chunks_exact(3).map(|p| egui::Color32::from_rgb(p[0], p[1], p[2])).collect()
}

fn grey_or_colour(img: &ImageF32, scale: f32) -> Vec<egui::Color32> {
    img.texels
        .iter()
        .map(|t| {
            if !(t[0].is_finite() && t[1].is_finite() && t[2].is_finite()) {
                // Non-finite in A or B: magenta, as the inspector paints NaN.
                return egui::Color32::from_rgb(255, 0, 255);
            }
            let q = |v: f32| ((v * scale).clamp(0.0, 1.0) * 255.0).round() as u8;
            egui::Color32::from_rgb(q(t[0]), q(t[1]), q(t[2]))
        })
        .collect()
}

/// The image the viewport shows for `params`: pure, from A, B and the analysis of B against A.
/// Sizes must match (the caller checked them).
pub fn compose(
    a: &ImageF32,
    b: &ImageF32,
    encoding: Encoding,
    flip: &compare::Flip,
    p: &ViewParams,
) -> egui::ColorImage {
    let size = [a.width as usize, a.height as usize];
    let pixels = match p.view {
        CompareView::Split => {
            let (ra, rb) = (rgba(&encoding.display_rgb8(a)), rgba(&encoding.display_rgb8(b)));
            let edge = (p.split.clamp(0.0, 1.0) * a.width as f32).round() as usize;
            (0..ra.len()).map(|i| if i % size[0] < edge { ra[i] } else { rb[i] }).collect()
        }
        CompareView::Toggle => rgba(&encoding.display_rgb8(if p.show_a { a } else { b })),
        CompareView::AbsDiff => grey_or_colour(&compare::abs_difference(a, b), p.scale),
        CompareView::RelDiff => grey_or_colour(&compare::relative_difference(a, b), p.scale),
        CompareView::Flip => flip.magma().pixels().map(|px| egui::Color32::from_rgb(px[0], px[1], px[2])).collect(),
        CompareView::Changed => {
            let shown = rgba(&encoding.display_rgb8(b));
            let changed = compare::changed_texels(a, b, p.threshold as f64);
            shown
                .iter()
                .zip(changed)
                .map(|(c, hit)| {
                    if hit {
                        let [r, g, b] = CHANGED_COLOR;
                        egui::Color32::from_rgb(r, g, b)
                    } else {
                        let dim = |v: u8| v / 3;
                        egui::Color32::from_rgb(dim(c.r()), dim(c.g()), dim(c.b()))
                    }
                })
                .collect()
        }
    };
    egui::ColorImage::new(size, pixels)
}

/// The compare panel: A's source, the target, the view and its parameters, the numbers and the
/// probe. `targets` are the live frame's readable targets. Returns what the user asked for.
pub fn compare_ui(ui: &mut egui::Ui, state: &mut CompareState, targets: &[String]) -> CompareAction {
    let mut action = CompareAction::None;
    ui.horizontal(|ui| {
        if ui
            .button("Pin frame as A")
            .on_hover_text("keep every target of the current frame as the reference")
            .clicked()
        {
            action = CompareAction::Pin;
        }
        if ui.button("Load bundle…").on_hover_text("a folder written by kiln render or Export reference").clicked()
            && let Some(dir) = rfd::FileDialog::new().pick_folder()
        {
            state.bundle_field = dir.display().to_string();
            action = CompareAction::Load;
        }
    });
    ui.horizontal(|ui| {
        ui.add(egui::TextEdit::singleline(&mut state.bundle_field).hint_text("bundle folder").desired_width(170.0));
        if ui.button("Load").clicked() {
            action = CompareAction::Load;
        }
    });
    if let Some(p) = &state.problem {
        ui.colored_label(egui::Color32::LIGHT_RED, p);
    }
    let Some(a) = &state.a else {
        ui.small("no reference yet: pin the frame, edit, and see what changed");
        return action;
    };
    ui.small(format!("A: {} ({}×{}); the live frame renders at this size", a.label, a.size.0, a.size.1));
    for n in &a.notes {
        ui.small(n);
    }
    ui.horizontal(|ui| {
        ui.checkbox(&mut state.active, "show in viewport");
        if ui.button("Clear A").clicked() {
            action = CompareAction::Clear;
        }
    });
    let current = state.target_name().to_string();
    egui::ComboBox::from_label("target")
        .selected_text(&current)
        .show_ui(ui, |ui| {
            for name in targets {
                let missing = !a.targets.contains_key(name);
                let label = if missing { format!("{name} (missing in A)") } else { name.clone() };
                if ui.selectable_label(current == *name, label).clicked() {
                    state.target = Some(name.clone());
                }
            }
        })
        .response
        .on_hover_text("any target of the frame: A's and the live frame's");
    let p = &mut state.params;
    ui.horizontal_wrapped(|ui| {
        for v in CompareView::ALL {
            ui.selectable_value(&mut p.view, v, v.label());
        }
    });
    match p.view {
        CompareView::Split => {
            ui.add(egui::Slider::new(&mut p.split, 0.0..=1.0).text("split")).on_hover_text("or drag the line");
        }
        CompareView::Toggle => {
            ui.checkbox(&mut p.show_a, "showing A (X toggles)");
        }
        CompareView::AbsDiff | CompareView::RelDiff => {
            ui.add(egui::Slider::new(&mut p.scale, 0.1..=1000.0).logarithmic(true).text("scale"))
                .on_hover_text("the difference × scale, clamped to [0, 1]; magenta where A or B is not finite");
            if p.view == CompareView::RelDiff {
                ui.small(format!("|B − A| / max(|A|, ε), ε = {}", compare::RELATIVE_EPSILON));
            }
        }
        CompareView::Flip => {
            ui.small("FLIP of both, each display-encoded with A's tone map and exposure");
        }
        CompareView::Changed => {
            ui.add(egui::Slider::new(&mut p.threshold, 1e-6..=1.0).logarithmic(true).text("threshold"))
                .on_hover_text("a texel changed when any channel moved by more than this, in the target's units");
        }
    }
    if let Some(an) = &state.analysis {
        let m = &an.metrics;
        ui.label(
            egui::RichText::new(format!(
                "rel RMSE   {:.3e}\nmax abs    {:.3e}\nmean ratio {:.6} (ΣB/ΣA)\nFLIP       {:.5}",
                m.rel_rmse, m.max_abs, m.mean_ratio, m.flip_mean
            ))
            .monospace(),
        );
        ui.small(format!("FLIP on both, as {}", compare::describe(a.encoding(&an.target), "A's")));
        if m.nonfinite_a + m.nonfinite_b > 0 {
            ui.colored_label(
                egui::Color32::from_rgb(255, 80, 255),
                format!("non-finite texels: {} in A, {} in B (left out)", m.nonfinite_a, m.nonfinite_b),
            );
        }
        if let (Some([x, y]), Some(ta)) = (state.hovered, a.targets.get(&an.target))
            && x < an.b.width
            && y < an.b.height
        {
            let (va, vb) = (ta.get(x, y), an.b.get(x, y));
            ui.label(
                egui::RichText::new(format!(
                    "texel ({x}, {y})\n  A {:>11.4e} {:>11.4e} {:>11.4e}\n  B {:>11.4e} {:>11.4e} {:>11.4e}\nB−A {:>11.4e} {:>11.4e} {:>11.4e}",
                    va[0], va[1], va[2], vb[0], vb[1], vb[2], vb[0] - va[0], vb[1] - va[1], vb[2] - va[2]
                ))
                .monospace(),
            );
        }
    }
    action
}

/// What the compare panel asks of the workbench.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CompareAction {
    None,
    Pin,
    Load,
    Clear,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(w: u32, h: u32, v: f32) -> ImageF32 {
        ImageF32 { width: w, height: h, texels: vec![[v, v, v, 1.0]; (w * h) as usize] }
    }

    fn flip_of(a: &ImageF32, b: &ImageF32) -> compare::Flip {
        compare::flip(a, b, Encoding::Display).unwrap()
    }

    #[test]
    fn split_shows_a_left_of_the_line_and_b_right_of_it() {
        let (a, b) = (image(10, 2, 1.0), image(10, 2, 0.0));
        let p = ViewParams { split: 0.3, ..Default::default() };
        let img = compose(&a, &b, Encoding::Display, &flip_of(&a, &b), &p);
        assert_eq!(img.pixels[2], egui::Color32::WHITE);
        assert_eq!(img.pixels[3], egui::Color32::BLACK);
        assert_eq!(img.pixels[12], egui::Color32::WHITE, "the second row splits the same way");
    }

    #[test]
    fn toggle_shows_one_image_whole() {
        let (a, b) = (image(4, 4, 1.0), image(4, 4, 0.0));
        let show = |show_a| {
            let p = ViewParams { view: CompareView::Toggle, show_a, ..Default::default() };
            compose(&a, &b, Encoding::Display, &flip_of(&a, &b), &p)
        };
        assert!(show(true).pixels.iter().all(|c| *c == egui::Color32::WHITE));
        assert!(show(false).pixels.iter().all(|c| *c == egui::Color32::BLACK));
    }

    #[test]
    fn difference_is_scaled_and_an_unchanged_image_is_black() {
        let a = image(4, 4, 0.5);
        let mut b = a.clone();
        b.texels[5] = [0.51, 0.5, 0.5, 1.0];
        let p = ViewParams { view: CompareView::AbsDiff, scale: 50.0, ..Default::default() };
        let img = compose(&a, &b, Encoding::Display, &flip_of(&a, &b), &p);
        // 0.01 × 50 = 0.5: code 128 (0.01 is not exact in f32, so allow one code).
        assert!(img.pixels[5].r().abs_diff(128) <= 1, "{:?}", img.pixels[5]);
        assert!(img.pixels.iter().enumerate().all(|(i, c)| i == 5 || *c == egui::Color32::BLACK));
        let same = compose(&a, &a, Encoding::Display, &flip_of(&a, &a), &p);
        assert!(same.pixels.iter().all(|c| *c == egui::Color32::BLACK));
    }

    #[test]
    fn changed_view_paints_only_the_texels_over_the_threshold() {
        let a = image(4, 4, 0.5);
        let mut b = a.clone();
        b.texels[2][0] = 0.7;
        b.texels[9][0] = 0.505;
        let p = ViewParams { view: CompareView::Changed, threshold: 0.01, ..Default::default() };
        let img = compose(&a, &b, Encoding::Display, &flip_of(&a, &b), &p);
        let [r, g, bl] = CHANGED_COLOR;
        let hits: Vec<usize> = img
            .pixels
            .iter()
            .enumerate()
            .filter(|(_, c)| **c == egui::Color32::from_rgb(r, g, bl))
            .map(|(i, _)| i)
            .collect();
        assert_eq!(hits, vec![2]);
    }

    #[test]
    fn a_bundle_without_buffers_gives_final_and_a_rescaled_scene_hdr() {
        let dir = tempfile::tempdir().unwrap();
        let img = ImageF32 { width: 4, height: 2, texels: vec![[0.25, 0.5, 1.0, 1.0]; 8] };
        crate::export::write_exr(&dir.path().join("scene.exr"), &img).unwrap();
        crate::export::write_png(&dir.path().join("final.png"), &img).unwrap();
        crate::atomic_file::write(&dir.path().join("settings.toml"), "[post]\nexposure_ev = 1.0\n").unwrap();
        let r = Reference::from_bundle(dir.path()).unwrap();
        assert_eq!(r.size, (4, 2));
        assert_eq!(r.targets["scene_hdr"].texels[0], [0.5, 1.0, 2.0, 1.0], "× 2^1");
        assert!(r.notes.iter().any(|n| n.contains("scene.exr × 2.0000")), "{:?}", r.notes);
        assert!(r.notes.iter().any(|n| n.contains("without --buffers")), "{:?}", r.notes);
        assert_eq!(r.encoding("final"), Encoding::Display);
        assert!(matches!(r.encoding("scene_hdr"), Encoding::Linear(t) if t.exposure == 1.0));
    }
}
