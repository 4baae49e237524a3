//! The buffer inspector: any named target of the frame, shown through the GPU inspect pass
//! (channel, range remap, NaN/Inf colours), with a float probe under the cursor and a histogram.
//!
//! The probe and the histogram need the texels on the CPU. They are read back only while the
//! inspector is open, only after the frame changed, and at most every [`READBACK_INTERVAL`], so an
//! idle workbench reads nothing.

use std::time::{Duration, Instant};

use eframe::egui;

use crate::image_f32::ImageF32;
use crate::render::tools::inspect::{self, Channel, InspectSettings, Mapping};

/// The shortest time between two readbacks while the frame keeps changing (a camera drag).
pub const READBACK_INTERVAL: Duration = Duration::from_millis(150);

/// Bins of a histogram.
pub const HISTOGRAM_BINS: usize = 64;
/// The log2-luminance histogram spans [−16, 16) stops.
pub const LOG_RANGE: (f32, f32) = (-16.0, 16.0);

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HistogramMode {
    /// log2 of Rec. 709 luminance over [`LOG_RANGE`]: how many stops the image spans.
    LogLuminance,
    /// R, G and B separately over the inspector's min..max range.
    PerChannel,
}

/// Counts of texel values, plus the texels that fell outside or were not finite.
#[derive(Debug, Clone, PartialEq)]
pub struct Histogram {
    pub mode: HistogramMode,
    /// The value range the bins span (log2 units for `LogLuminance`).
    pub lo: f32,
    pub hi: f32,
    /// Per bin, counts for R, G, B (`LogLuminance` fills the first only).
    pub bins: Vec<[u32; 3]>,
    /// Values below `lo` (for `LogLuminance` also luminance ≤ 0) and above `hi`.
    pub below: u64,
    pub above: u64,
    /// Texels with a NaN or Inf in R, G or B.
    pub nonfinite: u64,
}

impl Histogram {
    pub fn new(img: &ImageF32, mode: HistogramMode, range: (f32, f32)) -> Self {
        let (lo, hi) = match mode {
            HistogramMode::LogLuminance => LOG_RANGE,
            HistogramMode::PerChannel => (range.0.min(range.1), range.0.max(range.1)),
        };
        let span = (hi - lo).max(f32::MIN_POSITIVE);
        let mut h = Histogram { mode, lo, hi, bins: vec![[0; 3]; HISTOGRAM_BINS], below: 0, above: 0, nonfinite: 0 };
        let count = |h: &mut Histogram, v: f32, c: usize| {
            if v < lo {
                h.below += 1;
            } else if v >= hi {
                h.above += 1;
            } else {
                let bin = (((v - lo) / span) * HISTOGRAM_BINS as f32) as usize;
                h.bins[bin.min(HISTOGRAM_BINS - 1)][c] += 1;
            }
        };
        for t in &img.texels {
            if !(t[0].is_finite() && t[1].is_finite() && t[2].is_finite()) {
                h.nonfinite += 1;
                continue;
            }
            match mode {
                HistogramMode::LogLuminance => {
                    let y = inspect::luminance(*t);
                    if y <= 0.0 {
                        h.below += 1;
                    } else {
                        count(&mut h, y.log2(), 0);
                    }
                }
                HistogramMode::PerChannel => {
                    for c in 0..3 {
                        count(&mut h, t[c], c);
                    }
                }
            }
        }
        h
    }
}

/// The finite range of what `channel` shows, and the non-finite texel counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stats {
    /// Smallest and largest finite value shown (`None` when no texel is finite).
    pub range: Option<(f32, f32)>,
    pub nan: u64,
    pub pos_inf: u64,
    pub neg_inf: u64,
}

impl Stats {
    pub fn new(img: &ImageF32, channel: Channel) -> Self {
        let mut s = Stats { range: None, nan: 0, pos_inf: 0, neg_inf: 0 };
        let mut widen = |v: f32| {
            if v.is_finite() {
                s.range = Some(s.range.map_or((v, v), |(lo, hi)| (lo.min(v), hi.max(v))));
            }
        };
        for t in &img.texels {
            match channel {
                Channel::Rgb => t[..3].iter().for_each(|&v| widen(v)),
                c => widen(c.value(*t)),
            }
        }
        for t in &img.texels {
            if t.iter().any(|c| c.is_nan()) {
                s.nan += 1;
            } else if t.contains(&f32::INFINITY) {
                s.pos_inf += 1;
            } else if t.contains(&f32::NEG_INFINITY) {
                s.neg_inf += 1;
            }
        }
        s
    }
}

/// Texel coordinates of `uv` (0..1 across the image) in a `width`×`height` target.
pub fn texel_at(uv: egui::Vec2, width: u32, height: u32) -> Option<[u32; 2]> {
    if !(0.0..1.0).contains(&uv.x) || !(0.0..1.0).contains(&uv.y) {
        return None;
    }
    Some([((uv.x * width as f32) as u32).min(width - 1), ((uv.y * height as f32) as u32).min(height - 1)])
}

/// The texels of one target of one frame, read back.
pub struct Readback {
    pub frame_id: u64,
    pub target: String,
    pub image: ImageF32,
    pub stats: Stats,
    pub histogram: Histogram,
}

/// The part of the image the viewport shows: a zoom of 1 fits the whole image, more zooms in
/// around `centre` (in 0..1 image coordinates), texels drawn with nearest filtering.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageView {
    pub zoom: f32,
    pub centre: egui::Vec2,
}

/// The largest zoom: one texel of a 1280-wide image covers the viewport several times over.
pub const MAX_ZOOM: f32 = 512.0;

impl Default for ImageView {
    fn default() -> Self {
        ImageView { zoom: 1.0, centre: egui::vec2(0.5, 0.5) }
    }
}

impl ImageView {
    /// The shown part of the image, in 0..1 image coordinates, kept inside the image.
    pub fn uv_rect(&self) -> egui::Rect {
        let half = 0.5 / self.zoom.clamp(1.0, MAX_ZOOM);
        let c = egui::vec2(self.centre.x.clamp(half, 1.0 - half), self.centre.y.clamp(half, 1.0 - half));
        egui::Rect::from_min_max(egui::pos2(c.x - half, c.y - half), egui::pos2(c.x + half, c.y + half))
    }

    /// The image coordinate under `screen_uv` (0..1 across the viewport).
    pub fn image_uv(&self, screen_uv: egui::Vec2) -> egui::Vec2 {
        let r = self.uv_rect();
        r.min.to_vec2() + screen_uv * r.size()
    }

    /// Zooms by `factor`, keeping the image point under `screen_uv` where it is.
    pub fn zoom_about(&mut self, screen_uv: egui::Vec2, factor: f32) {
        let before = self.image_uv(screen_uv);
        self.centre = self.uv_rect().center().to_vec2();
        self.zoom = (self.zoom * factor).clamp(1.0, MAX_ZOOM);
        let half = 0.5 / self.zoom;
        // The point under the cursor stays under it.
        self.centre = before + (egui::vec2(0.5, 0.5) - screen_uv) * (2.0 * half);
        self.centre = self.uv_rect().center().to_vec2();
    }

    /// Moves the view by `screen_delta` (a fraction of the viewport).
    pub fn pan(&mut self, screen_delta: egui::Vec2) {
        let r = self.uv_rect();
        self.centre = r.center().to_vec2() - screen_delta * r.size();
        self.centre = self.uv_rect().center().to_vec2();
    }
}

/// What the inspector shows and remembers.
pub struct Inspector {
    /// The target shown in the viewport instead of `final` (`None`: the normal view).
    pub target: Option<String>,
    pub settings: InspectSettings,
    /// Follow the image's finite min..max instead of the typed range.
    pub auto_range: bool,
    pub histogram_mode: HistogramMode,
    pub readback: Option<Readback>,
    pub last_readback: Option<Instant>,
    /// The texel under the cursor, for the probe.
    pub hovered: Option<[u32; 2]>,
    /// The inspect pass's output, registered with egui, and the (frame, settings) it shows.
    pub texture: Option<egui::TextureId>,
    pub shown: Option<(u64, String, InspectSettings)>,
    /// Zoom and pan of the viewport while a target is inspected or compared.
    pub view: ImageView,
    /// Asked for by the panel: write the shown target to this path (`.exr`: its f32 texels;
    /// `.png`: the view as shown).
    pub export_request: Option<std::path::PathBuf>,
    /// What the last export wrote, or why it failed.
    pub export_status: Option<Result<String, String>>,
}

impl Default for Inspector {
    fn default() -> Self {
        Inspector {
            target: None,
            settings: InspectSettings::default(),
            auto_range: true,
            histogram_mode: HistogramMode::LogLuminance,
            readback: None,
            last_readback: None,
            hovered: None,
            texture: None,
            shown: None,
            view: ImageView::default(),
            export_request: None,
            export_status: None,
        }
    }
}

impl Inspector {
    /// Whether the readback is missing or older than frame `frame_id` of `target`.
    pub fn readback_stale(&self, frame_id: u64, target: &str) -> bool {
        self.readback.as_ref().is_none_or(|r| r.frame_id != frame_id || r.target != target)
    }

    /// Whether a readback may run now (throttled while the frame keeps changing).
    pub fn readback_due(&self, now: Instant) -> bool {
        self.last_readback.is_none_or(|t| now.duration_since(t) >= READBACK_INTERVAL)
    }

    /// Stores texels read back from `target` of frame `frame_id`; with auto range, the range follows.
    pub fn store(&mut self, frame_id: u64, target: &str, image: ImageF32, now: Instant) {
        let stats = Stats::new(&image, self.settings.channel);
        if self.auto_range
            && let Some((lo, hi)) = stats.range
        {
            self.settings.min = lo;
            self.settings.max = hi;
        }
        let histogram = Histogram::new(&image, self.histogram_mode, (self.settings.min, self.settings.max));
        self.readback = Some(Readback { frame_id, target: target.to_string(), image, stats, histogram });
        self.last_readback = Some(now);
    }

    /// Recomputes statistics and histogram of the texels already read (channel or mode changed).
    pub fn refresh(&mut self) {
        if let Some(r) = self.readback.take() {
            let (id, target) = (r.frame_id, r.target.clone());
            let last = self.last_readback;
            self.store(id, &target, r.image, Instant::now());
            self.last_readback = last;
        }
    }

    /// The inspector's controls. `targets` are the inspectable targets of the last frame: name,
    /// description, and whether it holds linear values (then sRGB encoding is on by default).
    pub fn ui(&mut self, ui: &mut egui::Ui, targets: &[(String, String, bool)]) {
        let before = (self.settings, self.auto_range, self.histogram_mode);
        self.target_picker(ui, targets);
        if self.target.is_none() {
            return;
        }
        self.channel_buttons(ui);
        self.mapping_controls(ui);
        self.zoom_and_export(ui);
        self.display_options(ui);
        if let Some(r) = &self.readback {
            readback_readout(ui, r, self.hovered);
        }
        let after = (self.settings, self.auto_range, self.histogram_mode);
        // What is read back is kept; only what is derived from it is computed again (a new
        // target is read back by the picker itself).
        if after.0.channel != before.0.channel || after.2 != before.2 || (after.1 && !before.1) {
            self.refresh();
        }
    }

    /// Which target to show; picking one sets its encoding and mapping to suit it.
    fn target_picker(&mut self, ui: &mut egui::Ui, targets: &[(String, String, bool)]) {
        let before = self.target.clone();
        egui::ComboBox::from_label("view")
            .selected_text(self.target.as_deref().unwrap_or("final (normal view)"))
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut self.target, None, "final (normal view)");
                for (name, desc, _) in targets {
                    ui.selectable_value(&mut self.target, Some(name.clone()), name).on_hover_text(desc);
                }
            })
            .response
            .on_hover_text("Show one target of the frame through the inspector instead of the final image");
        if self.target != before {
            self.shown = None;
            if let Some((_, _, linear)) = targets.iter().find(|t| Some(&t.0) == self.target.as_ref()) {
                self.settings.srgb_encode = *linear;
                // An HDR target through a linear min..max range of 0..983 looks black: show
                // linear targets as a camera would (× 2^EV, clamped), display targets as stored.
                self.settings.mapping = if *linear { Mapping::Exposure } else { Mapping::Range };
            }
        }
    }

    fn channel_buttons(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            for c in Channel::ALL {
                let label = match c {
                    Channel::Rgb => "RGB",
                    Channel::R => "R",
                    Channel::G => "G",
                    Channel::B => "B",
                    Channel::A => "A",
                    Channel::Luminance => "Y",
                };
                ui.selectable_value(&mut self.settings.channel, c, label).on_hover_text(match c {
                    Channel::Luminance => "Rec. 709 luminance",
                    Channel::Rgb => "all three colour channels",
                    _ => "this channel alone, in grey",
                });
            }
        });
    }

    /// The mapping, and the bounds of the one chosen.
    fn mapping_controls(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.label("mapping");
            ui.selectable_value(&mut self.settings.mapping, Mapping::Range, "min…max")
                .on_hover_text("min → black, max → white, linearly");
            ui.selectable_value(&mut self.settings.mapping, Mapping::Exposure, "exposure")
                .on_hover_text("value × 2^EV, clamped: an HDR target as a camera sees it");
            ui.selectable_value(&mut self.settings.mapping, Mapping::Log2, "log2")
                .on_hover_text("log2(value) in stops, from the lower to the upper bound (no sRGB encoding)");
        });
        match self.settings.mapping {
            Mapping::Range => {
                ui.checkbox(&mut self.auto_range, "auto range")
                    .on_hover_text("min and max follow the image's finite values");
                ui.add_enabled_ui(!self.auto_range, |ui| {
                    ui.horizontal(|ui| {
                        ui.add(egui::DragValue::new(&mut self.settings.min).speed(0.01).prefix("min "))
                            .on_hover_text("shown black, in the target's units");
                        ui.add(egui::DragValue::new(&mut self.settings.max).speed(0.01).prefix("max "))
                            .on_hover_text("shown white, in the target's units");
                    });
                });
            }
            Mapping::Exposure => {
                ui.add(
                    egui::Slider::new(&mut self.settings.ev, -20.0..=20.0).step_by(0.25).suffix(" EV").text("exposure"),
                )
                .on_hover_text("the target's values × 2^EV (pre-exposed targets already carry the scene's exposure)");
            }
            Mapping::Log2 => {
                ui.horizontal(|ui| {
                    ui.add(
                        egui::DragValue::new(&mut self.settings.log_min)
                            .speed(0.1)
                            .range(-126.0..=127.0)
                            .prefix("from ")
                            .suffix(" stops"),
                    );
                    ui.add(
                        egui::DragValue::new(&mut self.settings.log_max)
                            .speed(0.1)
                            .range(-126.0..=127.0)
                            .prefix("to ")
                            .suffix(" stops"),
                    );
                });
            }
        }
    }

    /// The zoom and its reset, the export buttons and what the last export did.
    fn zoom_and_export(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.small(format!("zoom {:.0}×", self.view.zoom));
            if ui.button("fit").on_hover_text("show the whole image (Z); Ctrl+wheel zooms, middle-drag pans").clicked()
            {
                self.view = ImageView::default();
            }
        });
        ui.horizontal(|ui| {
            let name = self.target.clone().unwrap_or_default();
            for (ext, what) in [("exr", "the target's f32 texels"), ("png", "the view as shown, in its mapping")] {
                if ui.button(format!("Export {}", ext.to_uppercase())).on_hover_text(what).clicked()
                    && let Some(path) = rfd::FileDialog::new().set_file_name(format!("{name}.{ext}")).save_file()
                {
                    self.export_request = Some(path);
                }
            }
        });
        match &self.export_status {
            Some(Ok(s)) => {
                ui.small(s);
            }
            Some(Err(e)) => {
                ui.colored_label(egui::Color32::LIGHT_RED, e);
            }
            None => {}
        }
    }

    fn display_options(&mut self, ui: &mut egui::Ui) {
        ui.checkbox(&mut self.settings.srgb_encode, "sRGB-encode")
            .on_hover_text("on for linear targets; off for targets already display-encoded (final)");
        ui.checkbox(&mut self.settings.highlight_nonfinite, "highlight NaN / Inf")
            .on_hover_text("NaN magenta, +Inf yellow, −Inf cyan");
        ui.horizontal(|ui| {
            ui.label("histogram");
            ui.selectable_value(&mut self.histogram_mode, HistogramMode::LogLuminance, "log2 Y");
            ui.selectable_value(&mut self.histogram_mode, HistogramMode::PerChannel, "R G B");
        });
    }
}

/// What the last readback holds: its histogram, size and range, its non-finite texels, and the
/// texel under the cursor (`hovered`).
fn readback_readout(ui: &mut egui::Ui, r: &Readback, hovered: Option<[u32; 2]>) {
    draw_histogram(ui, &r.histogram);
    let s = &r.stats;
    let range = s.range.map(|(lo, hi)| format!("{lo:.6} … {hi:.6}")).unwrap_or_else(|| "no finite texel".into());
    ui.small(format!("{}×{} px, finite range {range}", r.image.width, r.image.height));
    if s.nan + s.pos_inf + s.neg_inf > 0 {
        ui.colored_label(
            egui::Color32::from_rgb(255, 80, 255),
            format!("{} NaN, {} +Inf, {} −Inf texels", s.nan, s.pos_inf, s.neg_inf),
        );
    }
    match hovered {
        Some([x, y]) if x < r.image.width && y < r.image.height => {
            let t = r.image.get(x, y);
            ui.label(egui::RichText::new(format!("texel ({x}, {y})")).strong());
            ui.label(
                egui::RichText::new(format!(
                    "R {:>14e}\nG {:>14e}\nB {:>14e}\nA {:>14e}\nY {:>14e}",
                    t[0],
                    t[1],
                    t[2],
                    t[3],
                    inspect::luminance(t)
                ))
                .monospace(),
            );
        }
        _ => {
            ui.small("hover the viewport to probe a texel");
        }
    }
}

fn draw_histogram(ui: &mut egui::Ui, h: &Histogram) {
    let (rect, response) =
        ui.allocate_exact_size(egui::vec2(ui.available_width().min(280.0), 80.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, egui::Color32::from_gray(20));
    let peak = h.bins.iter().flat_map(|b| b.iter().copied()).max().unwrap_or(0).max(1) as f32;
    let w = rect.width() / h.bins.len() as f32;
    let colours = match h.mode {
        HistogramMode::LogLuminance => vec![egui::Color32::from_gray(200)],
        HistogramMode::PerChannel => vec![
            egui::Color32::from_rgba_unmultiplied(255, 60, 60, 140),
            egui::Color32::from_rgba_unmultiplied(60, 255, 60, 140),
            egui::Color32::from_rgba_unmultiplied(80, 120, 255, 140),
        ],
    };
    for (i, bin) in h.bins.iter().enumerate() {
        for (c, colour) in colours.iter().enumerate() {
            // Square root so that a few bright texels stay visible next to a large flat area.
            let height = (bin[c] as f32 / peak).sqrt() * rect.height();
            if height > 0.0 {
                let x = rect.left() + i as f32 * w;
                painter.rect_filled(
                    egui::Rect::from_min_max(egui::pos2(x, rect.bottom() - height), egui::pos2(x + w, rect.bottom())),
                    0.0,
                    *colour,
                );
            }
        }
    }
    let unit = if h.mode == HistogramMode::LogLuminance { " stops (log2 Y)" } else { "" };
    response.on_hover_text(format!(
        "{} … {}{unit}; √count; {} below, {} above, {} non-finite",
        h.lo, h.hi, h.below, h.above, h.nonfinite
    ));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(texels: Vec<[f32; 4]>) -> ImageF32 {
        ImageF32 { width: texels.len() as u32, height: 1, texels }
    }

    #[test]
    fn log_luminance_histogram_puts_one_stop_apart_values_in_bins_one_stop_apart() {
        let image = img(vec![[1.0; 4], [2.0, 2.0, 2.0, 1.0], [0.0; 4], [f32::NAN, 0.0, 0.0, 1.0]]);
        let h = Histogram::new(&image, HistogramMode::LogLuminance, (0.0, 1.0));
        let per_stop = HISTOGRAM_BINS as f32 / (LOG_RANGE.1 - LOG_RANGE.0);
        let bin_of = |stops: f32| ((stops - LOG_RANGE.0) * per_stop) as usize;
        assert_eq!(h.bins[bin_of(0.0)][0], 1, "luminance 1 is 0 stops");
        assert_eq!(h.bins[bin_of(1.0)][0], 1, "luminance 2 is 1 stop");
        assert_eq!(h.below, 1, "black has no logarithm");
        assert_eq!(h.nonfinite, 1);
        assert_eq!(h.bins.iter().map(|b| b[0]).sum::<u32>(), 2);
    }

    #[test]
    fn per_channel_histogram_counts_each_channel_over_the_range() {
        let image = img(vec![[0.0, 0.5, 0.99, 1.0], [2.0, -1.0, 0.5, 1.0]]);
        let h = Histogram::new(&image, HistogramMode::PerChannel, (0.0, 1.0));
        assert_eq!(h.bins[0][0], 1);
        assert_eq!(h.bins[HISTOGRAM_BINS / 2][1], 1);
        assert_eq!(h.bins[HISTOGRAM_BINS - 1][2], 1);
        assert_eq!(h.bins[HISTOGRAM_BINS / 2][2], 1);
        assert_eq!((h.below, h.above), (1, 1), "G −1 below, R 2 above");
    }

    #[test]
    fn stats_give_the_finite_range_and_count_nan_and_infinities_apart() {
        let image = img(vec![
            [0.5, 3.0, -2.0, 1.0],
            [f32::NAN, 0.0, 0.0, 1.0],
            [f32::INFINITY, 100.0, 0.0, 1.0],
            [f32::NEG_INFINITY, 0.0, 0.0, 1.0],
        ]);
        let s = Stats::new(&image, Channel::Rgb);
        assert_eq!(s.range, Some((-2.0, 100.0)));
        assert_eq!((s.nan, s.pos_inf, s.neg_inf), (1, 1, 1));
        assert_eq!(Stats::new(&image, Channel::A).range, Some((1.0, 1.0)));
        assert_eq!(Stats::new(&img(vec![[f32::NAN; 4]]), Channel::R).range, None);
    }

    #[test]
    fn readback_is_due_only_after_the_interval_and_stale_only_after_the_frame_changed() {
        let mut i = Inspector::default();
        let t0 = Instant::now();
        assert!(i.readback_stale(1, "scene_hdr"));
        i.store(1, "scene_hdr", img(vec![[0.25; 4], [4.0; 4]]), t0);
        assert!(!i.readback_stale(1, "scene_hdr"));
        assert!(i.readback_stale(2, "scene_hdr"), "a new frame");
        assert!(i.readback_stale(1, "bloom_bright"), "another target");
        assert!(!i.readback_due(t0 + READBACK_INTERVAL / 2));
        assert!(i.readback_due(t0 + READBACK_INTERVAL));
        assert_eq!((i.settings.min, i.settings.max), (0.25, 4.0), "auto range follows the image");
    }

    #[test]
    fn zooming_keeps_the_point_under_the_cursor_and_the_view_inside_the_image() {
        let mut v = ImageView::default();
        assert_eq!(v.image_uv(egui::vec2(0.25, 0.75)), egui::vec2(0.25, 0.75), "fit: screen is image");
        let cursor = egui::vec2(0.3, 0.6);
        let under = v.image_uv(cursor);
        v.zoom_about(cursor, 8.0);
        assert_eq!(v.zoom, 8.0);
        let after = v.image_uv(cursor);
        assert!((after - under).length() < 1e-6, "{under:?} moved to {after:?}");
        assert!((v.uv_rect().width() - 0.125).abs() < 1e-6);
        // At a corner the view stops at the image's edge rather than showing past it.
        v.zoom_about(egui::vec2(0.0, 0.0), 2.0);
        v.pan(egui::vec2(10.0, 10.0));
        let r = v.uv_rect();
        assert!(r.min.x >= 0.0 && r.min.y >= 0.0 && r.max.x <= 1.0 && r.max.y <= 1.0, "{r:?}");
        // Zooming out never goes past fitting the whole image.
        v.zoom_about(cursor, 1e-3);
        assert_eq!(v.uv_rect(), egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)));
    }

    #[test]
    fn texel_at_maps_the_image_rect_onto_texels_and_rejects_outside() {
        assert_eq!(texel_at(egui::vec2(0.0, 0.0), 10, 4), Some([0, 0]));
        assert_eq!(texel_at(egui::vec2(0.999, 0.999), 10, 4), Some([9, 3]));
        assert_eq!(texel_at(egui::vec2(0.55, 0.3), 10, 4), Some([5, 1]));
        assert_eq!(texel_at(egui::vec2(1.0, 0.5), 10, 4), None);
        assert_eq!(texel_at(egui::vec2(-0.1, 0.5), 10, 4), None);
    }
}
