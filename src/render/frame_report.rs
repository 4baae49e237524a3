//! A frame's named targets and its report, assembled from the plan and what the passes did.

use crate::render::report::{Frame, FrameReport, FrameTarget, PassReport, TargetReport};

impl crate::render::Renderer {
    /// The frame's named targets and its report.
    pub(super) fn frame(
        &self,
        plan: &crate::render::FramePlan,
        targets: &crate::render::targets::TargetViews,
        passes: Vec<PassReport>,
        scene: &crate::scene::Scene,
    ) -> Frame {
        let frame_targets = targets
            .iter()
            .zip(&plan.targets)
            .map(|((name, texture), t)| FrameTarget {
                name: name.to_string(),
                texture: texture.clone(),
                readable: t.desc.readable(),
                layer: 0,
                mip: 0,
            })
            .collect();
        let target_reports = plan
            .targets
            .iter()
            .map(|t| TargetReport {
                name: t.name.clone(),
                format: format!("{:?}", t.desc.format),
                width: t.desc.width,
                height: t.desc.height,
                samples: t.desc.samples,
                bytes: t.desc.bytes(),
                written_by: t.first_pass.to_string(),
                last_used_by: t.last_pass.to_string(),
                nonfinite_texels: None,
            })
            .collect();
        let report = FrameReport {
            adapter: self.ctx.adapter_description(),
            adapter_refusals: crate::render::adapters::refusals(&self.ctx.adapter),
            width: plan.view.width,
            height: plan.view.height,
            timing: if self.timestamps.is_some() { "gpu_timestamps".into() } else { "cpu_wall".into() },
            passes,
            targets: target_reports,
            total_target_bytes: plan.total_bytes(),
            material_warnings: Vec::new(),
            stale_maps: self.scene_gpu.stale_maps(),
            environment: None,
            shadow_map_bytes: 0,
            shadows: None,
        };
        Frame {
            targets: frame_targets,
            environment: self.environment_targets(),
            shadow_maps: Vec::new(),
            report,
            exposure: scene.desc.post.exposure_multiplier(),
            display_hdr: plan.display_hdr.clone(),
        }
    }

    /// The shadow maps' layers as inspectable entries (empty without a shadowing light).
    pub(super) fn shadow_targets(&self, plan: Option<&crate::render::shadow_plan::ShadowPlan>) -> Vec<FrameTarget> {
        let (Some(plan), Some((_, texture))) = (plan, self.shadows.textures().into_iter().next()) else {
            return Vec::new();
        };
        crate::render::shadows::ShadowGpu::layer_names(plan)
            .into_iter()
            .map(|(name, layer)| FrameTarget { name, texture: texture.clone(), readable: true, layer, mip: 0 })
            .collect()
    }
}
