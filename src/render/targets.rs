//! The pool of frame targets: textures kept from frame to frame while the plan keeps asking for
//! them with the same description, dropped as soon as a frame no longer plans them.

use std::collections::HashMap;

use crate::render::plan::{FramePlan, Target, TargetDesc};

#[derive(Default)]
pub struct TargetPool {
    textures: HashMap<String, (TargetDesc, wgpu::Texture)>,
}

/// The targets of one frame, with a view of each.
pub struct TargetViews {
    /// In the plan's order.
    entries: Vec<(String, wgpu::Texture, wgpu::TextureView)>,
}

/// Every target of the plan is allocated, in the plan's order, so a handle the plan builder
/// gave a pass always names one: recording cannot miss a target.
impl TargetViews {
    pub fn view(&self, target: Target) -> &wgpu::TextureView {
        &self.entries[target.index()].2
    }

    pub fn texture(&self, target: Target) -> &wgpu::Texture {
        &self.entries[target.index()].1
    }

    pub fn iter(&self) -> impl Iterator<Item = (&str, &wgpu::Texture)> {
        self.entries.iter().map(|(n, t, _)| (n.as_str(), t))
    }
}

impl TargetPool {
    /// Every target of `plan`, reusing the textures of earlier frames that match; the rest are
    /// freed, so a pass switched off gives its memory back.
    pub fn allocate(&mut self, device: &wgpu::Device, plan: &FramePlan) -> TargetViews {
        self.textures.retain(|name, (desc, _)| plan.target(name).is_some_and(|t| t.desc == *desc));
        let entries = plan
            .targets
            .iter()
            .map(|t| {
                let (_, texture) = self.textures.entry(t.name.clone()).or_insert_with(|| {
                    let d = t.desc;
                    let texture = device.create_texture(&wgpu::TextureDescriptor {
                        label: Some(&t.name),
                        size: wgpu::Extent3d { width: d.width, height: d.height, depth_or_array_layers: 1 },
                        mip_level_count: 1,
                        sample_count: d.samples,
                        dimension: wgpu::TextureDimension::D2,
                        format: d.format,
                        usage: d.usage,
                        view_formats: &[],
                    });
                    (d, texture)
                });
                let view = texture.create_view(&Default::default());
                (t.name.clone(), texture.clone(), view)
            })
            .collect();
        TargetViews { entries }
    }
}
