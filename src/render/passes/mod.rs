//! The passes of the frame, in frame order. Each is `passes/<stem>.rs` with `shaders/<stem>.wgsl`
//! and provides, by convention:
//!
//! * `pub fn plan(frame: &mut PlanBuilder)`: pure, no GPU. Says whether the pass runs (or why
//!   not), which targets it writes and which it reads, and keeps the [`Target`] handles the
//!   builder handed back ([`PlanBuilder::keep`]): `record` draws from those alone, so a pass
//!   records only what it planned.
//! * `pub fn create(gpu: &PassGpu) -> Result<Box<dyn FramePass>, PipelineError>`: its
//!   long-lived state; its pipelines are built in the renderer's pipeline cache
//!   (`gpu.pipelines`), under its name (`gpu.name`), which rebuilds them when their shaders change.
//!
//! This is the one place that names every pass: the plan and the renderer are handed
//! [`FRAME`], and no pass names another. Adding a pass is its two files plus its line in the
//! list below, at its place in the frame (the line declares its module too). A module may
//! hold several passes of the frame that share one shader (`user_post::user_before_tonemap`):
//! each is named after its last path segment and reads the module's shader, and the module is
//! declared by its own `pub mod` line. The inspector's view and the copy (the bandwidth floor
//! `kiln bench` measures against) are no passes of the frame: they live in `render/tools/`.
//!
//! [`Target`]: crate::render::plan::Target
//! [`PlanBuilder::keep`]: crate::render::plan::PlanBuilder::keep

// A module holding several passes of the frame is declared here; a pass of its own module is
// declared by its line in the list below.
pub mod user_post;

/// The last segment of a pass's path: its name.
macro_rules! last_segment {
    ($module:ident) => {
        stringify!($module)
    };
    ($module:ident, $sub:ident) => {
        stringify!($sub)
    };
}

/// `pub mod` for a pass that is its own module; nothing for one of several in a module.
macro_rules! pass_module {
    ($module:ident) => {
        pub mod $module;
    };
    ($module:ident, $sub:ident) => {};
}

/// Declares the module and the [`PassId`] of every pass, in frame order.
macro_rules! frame_passes {
    ($($module:ident $(:: $sub:ident)? => $id:ident),+ $(,)?) => {
        $(pass_module!($module $(, $sub)?);)+

        /// A pass of the frame; `ALL` is the frame order.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum PassId {
            $($id),+
        }

        impl PassId {
            pub const ALL: &'static [PassId] = &[$(PassId::$id),+];

            /// The pass's name, as in reports and labels: its stem, or the last segment of its path.
            pub fn name(self) -> &'static str {
                match self {
                    $(PassId::$id => last_segment!($module $(, $sub)?)),+
                }
            }

            /// Position in the frame.
            pub fn index(self) -> usize {
                self as usize
            }

            /// The pass as `plan` planned it.
            pub fn planned(self, plan: &FramePlan) -> &PlannedPass {
                &plan.passes[self.index()]
            }

            /// Whether `plan` runs the pass.
            pub fn runs(self, plan: &FramePlan) -> bool {
                self.planned(plan).runs()
            }
        }

        /// Every pass of the frame, in frame order: what the plan and the renderer are handed.
        pub const FRAME: &[PassEntry] = &[$(PassEntry {
            plan: PlanEntry { name: last_segment!($module $(, $sub)?), plan: $module $(:: $sub)? ::plan },
            shader: concat!(stringify!($module), ".wgsl"),
            create: $module $(:: $sub)? ::create,
        }),+];
    };
}

use crate::render::pass::PassEntry;
use crate::render::plan::{FramePlan, FrameView, PlanEntry, PlanError, PlannedPass, TargetFormats};
use crate::scene::Scene;

/// The frame's plan for `scene` seen through `view`: every pass of [`FRAME`], in order.
pub fn plan_frame(scene: &Scene, view: FrameView) -> Result<FramePlan, PlanError> {
    plan_frame_on(scene, view, TargetFormats::default())
}

/// [`plan_frame`] on a device whose target formats are `formats`.
pub fn plan_frame_on(scene: &Scene, view: FrameView, formats: TargetFormats) -> Result<FramePlan, PlanError> {
    FramePlan::with_formats(scene, view, formats, FRAME.iter().map(|p| &p.plan))
}

frame_passes! {
    background => Background,
    pbr_forward => PbrForward,
    depth_resolve => DepthResolve,
    shafts => Shafts,
    bloom => Bloom,
    composite => Composite,
    user_post::user_before_tonemap => UserBeforeTonemap,
    tonemap => Tonemap,
    user_post::user_after_tonemap => UserAfterTonemap,
}

/// The frame's plan as its passes make it together.
#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::plan::*;

    fn limits() -> FrameLimits {
        FrameLimits {
            max_texture_dimension_2d: 16384,
            max_buffer_size: 256 << 20,
            memory_budget: DEFAULT_MEMORY_BUDGET,
        }
    }

    fn plan_at(w: u32, h: u32, overrides: &[&str]) -> FramePlan {
        let ov: Vec<crate::toml_doc::Override> = overrides.iter().map(|s| s.parse().unwrap()).collect();
        let scene = crate::scene::Scene::load(None, &ov).unwrap();
        plan_frame(&scene, FrameView::of_scene(&scene, w, h)).expect("the frame's passes fit")
    }

    #[test]
    fn the_whole_frame_is_checked_against_the_budget_and_the_default_one_fits() {
        let p = plan_at(16384, 16384, &["render.msaa=4", "render.hdr_format=\"rgba32_float\""]);
        let e = p.check_limits(&limits()).unwrap_err();
        let text = e.to_string();
        assert!(matches!(e, LimitError::OverBudget { ref largest, .. } if largest == "scene_hdr_msaa"), "{text}");
        assert!(text.contains("16384×16384") && text.contains("4096.0 MiB"), "{text}");
        // The default scene at 1280×720 fits.
        assert_eq!(plan_at(1280, 720, &[]).check_limits(&limits()), Ok(()));
    }

    use crate::toml_doc::Override;

    fn scene(overrides: &[&str]) -> Scene {
        let ov: Vec<Override> = overrides.iter().map(|s| s.parse().expect("an override")).collect();
        Scene::load(None, &ov).expect("the default scene loads")
    }

    fn plan(overrides: &[&str]) -> FramePlan {
        let s = scene(overrides);
        plan_frame(&s, FrameView::of_scene(&s, 128, 64)).expect("the frame's passes fit")
    }

    fn names(p: &FramePlan) -> Vec<&str> {
        p.targets.iter().map(|t| t.name.as_str()).collect()
    }

    #[test]
    fn every_pass_is_planned_in_frame_order() {
        let p = plan(&[]);
        let names: Vec<&str> = p.passes.iter().map(|p| p.name).collect();
        let frame = [
            "background",
            "pbr_forward",
            "depth_resolve",
            "shafts",
            "bloom",
            "composite",
            "user_before_tonemap",
            "tonemap",
            "user_after_tonemap",
        ];
        assert_eq!(names, frame);
        assert!(PassId::ALL.iter().zip(frame).all(|(id, name)| id.name() == name && id.planned(&p).name == name));
    }

    #[test]
    fn disabled_bloom_allocates_nothing_and_says_why() {
        let p = plan(&["post.bloom.enabled=false", "post.shafts.enabled=false"]);
        let bloom = PassId::Bloom.planned(&p);
        assert_eq!(bloom.skipped.as_deref(), Some("disabled ([post.bloom] enabled = false)"));
        assert!(bloom.writes.is_empty() && bloom.reads.is_empty());
        assert!(names(&p).iter().all(|n| !n.starts_with("bloom")), "{:?}", names(&p));
        assert_eq!(names(&p), ["scene_hdr", "depth", "final"]);
        assert!(p.output("bloom").is_none());
    }

    #[test]
    fn no_post_effect_skips_composite_and_tonemaps_scene_hdr() {
        let p = plan(&["post.bloom.enabled=false", "post.shafts.enabled=false"]);
        assert!(!PassId::Composite.runs(&p));
        assert_eq!(p.display_hdr, "scene_hdr");
        assert_eq!(PassId::Tonemap.planned(&p).hdr_in, "scene_hdr");
        assert_eq!(PassId::Tonemap.planned(&p).reads, ["scene_hdr"]);
        assert_eq!(PassId::Tonemap.planned(&p).fetches, Some(128 * 64), "one fetch per pixel");
        assert_eq!(PassId::Composite.planned(&p).fetches, None, "a skipped pass fetches nothing");
    }

    #[test]
    fn shafts_with_no_emitter_in_view_are_skipped_with_their_reason() {
        // The default scene's emitter is in front of the camera; turn the camera around.
        let p = plan(&["post.shafts.enabled=true", "camera.target=[0.0, 0.0, 40.0]"]);
        assert_eq!(PassId::Shafts.planned(&p).skipped.as_deref(), Some("no emitter in view"));
        assert!(p.target("shafts").is_none() && p.target("shafts_occlusion").is_none());
        let p = plan(&["post.shafts.enabled=true"]);
        assert!(PassId::Shafts.runs(&p), "{:?}", PassId::Shafts.planned(&p).skipped);
        assert_eq!(p.output("shafts"), Some("shafts"));
    }

    #[test]
    fn target_lifetimes_end_at_their_last_reader() {
        let p = plan(&["post.bloom.enabled=true", "post.shafts.enabled=false"]);
        let t = |n: &str| p.target(n).unwrap_or_else(|| panic!("{n} in {:?}", names(&p)));
        // The default scene is lit by a map and shows it: the background pass writes scene_hdr first.
        assert_eq!((t("scene_hdr").first_pass, t("scene_hdr").last_pass), ("background", "composite"));
        assert_eq!((t("bloom_bright").first_pass, t("bloom_bright").last_pass), ("bloom", "bloom"));
        let out = p.output("bloom").expect("bloom ran");
        assert_eq!(t(out).last_pass, "composite");
        assert_eq!((t("post_hdr").first_pass, t("post_hdr").last_pass), ("composite", "tonemap"));
        assert_eq!(t("depth").last_pass, "pbr_forward");
        assert_eq!(p.display_hdr, "post_hdr");
    }

    #[test]
    fn bytes_are_width_height_samples_and_texel_size() {
        let p = plan(&["render.msaa=4", "post.bloom.enabled=false", "post.shafts.enabled=false"]);
        let t = |n: &str| p.target(n).unwrap().desc.bytes();
        assert_eq!(t("scene_hdr"), 128 * 64 * 8);
        assert_eq!(t("scene_hdr_msaa"), 128 * 64 * 4 * 8);
        assert_eq!(t("depth"), 128 * 64 * 4 * 4);
        assert_eq!(t("final"), 128 * 64 * 4);
        assert_eq!(p.total_bytes(), t("scene_hdr") + t("scene_hdr_msaa") + t("depth") + t("final"));
        assert!(!p.target("depth").unwrap().desc.readable());
        assert!(p.target("final").unwrap().desc.readable());
    }

    const VIGNETTE: &str = "{ shader = \"builtin:shaders/user/vignette.wgsl\" }";
    const ABERRATION: &str = "{ shader = \"builtin:shaders/user/chromatic_aberration.wgsl\" }";
    const SHARPEN: &str = "{ shader = \"builtin:shaders/user/sharpen.wgsl\", at = \"after_tonemap\" }";

    fn with_passes(passes: &[&str], extra: &[&str]) -> FramePlan {
        let list = format!("post.passes=[{}]", passes.join(", "));
        let mut ov = vec![list.as_str(), "post.bloom.enabled=false", "post.shafts.enabled=false"];
        ov.extend_from_slice(extra);
        plan(&ov)
    }

    #[test]
    fn user_passes_chain_into_the_tone_mapper_each_writing_its_own_target() {
        let p = with_passes(&[VIGNETTE, ABERRATION], &[]);
        let stage = PassId::UserBeforeTonemap.planned(&p);
        let steps: Vec<(&str, &str, &str)> =
            stage.steps.iter().map(|s| (s.name.as_str(), s.input.as_str(), s.output.as_str())).collect();
        assert_eq!(
            steps,
            [("vignette", "scene_hdr", "vignette"), ("chromatic_aberration", "vignette", "chromatic_aberration")]
        );
        assert_eq!(p.display_hdr, "chromatic_aberration");
        assert_eq!(PassId::Tonemap.planned(&p).hdr_in, "chromatic_aberration");
        assert_eq!(p.target("vignette").unwrap().last_pass, "user_before_tonemap");
        assert_eq!(p.target("vignette").unwrap().desc.format, wgpu::TextureFormat::Rgba16Float);
        assert!(!PassId::UserAfterTonemap.runs(&p));
        assert_eq!(p.display_ldr, "final");
    }

    #[test]
    fn a_disabled_user_pass_leaves_no_trace_and_says_why() {
        let off = "{ shader = \"builtin:shaders/user/vignette.wgsl\", enabled = false }";
        let p = with_passes(&[off, ABERRATION], &[]);
        let stage = PassId::UserBeforeTonemap.planned(&p);
        assert_eq!(stage.steps[0].skipped.as_deref(), Some("disabled (post.passes[0].enabled = false)"));
        assert!(p.target("vignette").is_none());
        assert_eq!(stage.steps[1].input, "scene_hdr", "the next pass reads what the disabled one would have");
        let p = with_passes(&[off], &[]);
        assert!(!PassId::UserBeforeTonemap.runs(&p));
        assert!(PassId::UserBeforeTonemap.planned(&p).steps.is_empty(), "a skipped stage plans no steps");
        assert_eq!(names(&p), ["scene_hdr", "depth", "final"], "nothing is allocated for it");
    }

    #[test]
    fn after_tonemap_passes_move_the_tone_mapper_to_tonemapped_and_the_last_writes_final() {
        let p = with_passes(&[SHARPEN], &[]);
        assert_eq!(PassId::Tonemap.planned(&p).writes, ["tonemapped"]);
        let step = &PassId::UserAfterTonemap.planned(&p).steps[0];
        assert_eq!((step.input.as_str(), step.output.as_str()), ("tonemapped", "final"));
        assert_eq!(p.target("final").unwrap().first_pass, "user_after_tonemap");
        assert_eq!(p.target("final").unwrap().desc.format, wgpu::TextureFormat::Rgba8Unorm);
        let off = "{ shader = \"builtin:shaders/user/sharpen.wgsl\", at = \"after_tonemap\", enabled = false }";
        let p = with_passes(&[off], &[]);
        assert_eq!(PassId::Tonemap.planned(&p).writes, ["final"], "with none running the tone mapper writes final");
        assert!(p.target("tonemapped").is_none());
    }

    #[test]
    fn a_target_read_later_is_made_sampleable_by_the_plan_not_by_its_writer() {
        let sampled =
            |p: &FramePlan| p.target("depth").unwrap().desc.usage.contains(wgpu::TextureUsages::TEXTURE_BINDING);
        assert!(!sampled(&plan(&[])), "unread, the depth buffer is only an attachment");
        let fog = "{ shader = \"builtin:shaders/user/depth_fog.wgsl\" }";
        let p = with_passes(&[fog], &[]);
        assert!(PassId::DepthResolve.runs(&p), "{:?}", PassId::DepthResolve.planned(&p).skipped);
        assert!(PassId::DepthResolve.planned(&p).reads.contains(&"depth".to_string()));
        assert!(sampled(&p), "read by the depth resolve, it is sampleable");
        assert!(!PassId::PbrForward.planned(&p).reads.contains(&"depth".to_string()), "its writer only writes it");
    }
}
