//! The default scene's frame in `kiln bench`, pass by pass, beside the bandwidth floor (a
//! full-screen copy of `scene_hdr`, timed in the same rounds) and the bloom's bright pass alone.

use super::{BRIGHT_PASS, FLOOR_PASS, PassTiming, Progress, percentile};
use crate::render::Renderer;
use crate::scene::Scene;
use crate::settings::BloomMethod;

/// Every pass of `base`'s frame, after a warm-up: the floor first, then the passes in frame
/// order, then the bright pass alone.
pub(super) fn time_default_frame(
    r: &mut Renderer,
    base: &Scene,
    w: u32,
    h: u32,
    frames: u32,
    progress: &Progress,
) -> anyhow::Result<Vec<PassTiming>> {
    progress.step("default scene, every pass");
    r.render(base, w, h)?;
    let mut per_pass: Vec<Vec<f64>> = vec![Vec::new(); crate::render::PassId::ALL.len()];
    let mut floor = Vec::new();
    let mut bright = Vec::new();
    let mut bright_only = base.clone();
    bright_only.desc.post.bloom.blur_passes = 0;
    bright_only.desc.post.bloom.method = BloomMethod::Gaussian;
    r.render(&bright_only, w, h)?;
    for _ in 0..frames.max(1) {
        let f = r.render(base, w, h)?;
        for (times, p) in per_pass.iter_mut().zip(&f.report.passes) {
            if p.enabled {
                times.push(p.gpu_ms.unwrap_or(p.cpu_ms));
            }
        }
        // The floor in the same round, so a drift of the machine falls on both.
        floor.push(r.time_copy_floor(f.target("scene_hdr").expect("every frame has scene_hdr"))?);
        // The bright pass alone: the bloom pass of the same frame without blur steps.
        let f = r.render(&bright_only, w, h)?;
        let bloom = f.report.passes.iter().find(|p| p.name == "bloom").filter(|p| p.enabled);
        bright.push(bloom.map(|p| p.gpu_ms.unwrap_or(p.cpu_ms)).ok_or_else(|| anyhow::anyhow!("bloom did not run"))?);
    }
    pass_timings(base, w, h, per_pass, floor, bright)
}

/// The rows of the pass table from the times measured (each list unsorted, in ms).
fn pass_timings(
    base: &Scene,
    w: u32,
    h: u32,
    mut per_pass: Vec<Vec<f64>>,
    mut floor: Vec<f64>,
    mut bright: Vec<f64>,
) -> anyhow::Result<Vec<PassTiming>> {
    floor.sort_by(f64::total_cmp);
    let floor_ms = percentile(&floor, 0.5);
    let full = w as u64 * h as u64;
    let plan = crate::render::plan_frame(base, crate::render::FrameView::of_scene(base, w, h))?;
    let mut frame: Vec<PassTiming> = vec![PassTiming {
        pass: FLOOR_PASS.into(),
        median_ms: floor_ms,
        p90_ms: percentile(&floor, 0.9),
        fetches: Some(full),
        floor_ratio: Some(1.0),
        per_fetch_ratio: Some(1.0),
    }];
    for (id, t) in crate::render::PassId::ALL.iter().zip(per_pass.iter_mut()) {
        if t.is_empty() {
            continue;
        }
        t.sort_by(f64::total_cmp);
        let median_ms = percentile(t, 0.5);
        let fetches = id.planned(&plan).fetches;
        frame.push(PassTiming {
            pass: id.name().to_string(),
            median_ms,
            p90_ms: percentile(t, 0.9),
            fetches,
            floor_ratio: fetches.map(|_| median_ms / floor_ms),
            per_fetch_ratio: fetches.map(|n| (median_ms / n as f64) / (floor_ms / full as f64)),
        });
    }
    bright.sort_by(f64::total_cmp);
    let bright_ms = percentile(&bright, 0.5);
    frame.push(PassTiming {
        pass: BRIGHT_PASS.into(),
        median_ms: bright_ms,
        p90_ms: percentile(&bright, 0.9),
        fetches: Some(full),
        floor_ratio: Some(bright_ms / floor_ms),
        per_fetch_ratio: Some(bright_ms / floor_ms),
    });
    Ok(frame)
}
