//! The pool of frame targets: textures kept from frame to frame while the plan keeps asking for
//! them with the same description, dropped as soon as a frame no longer plans them.

use std::collections::HashMap;

use crate::render::error::RenderError;
use crate::render::plan::{FramePlan, TargetDesc};

#[derive(Default)]
pub struct TargetPool {
    textures: HashMap<String, (TargetDesc, wgpu::Texture)>,
}

/// The targets of one frame, with a view of each.
pub struct TargetViews {
    /// In the plan's order.
    entries: Vec<(String, wgpu::Texture, wgpu::TextureView)>,
}

impl TargetViews {
    pub fn view(&self, name: &str) -> Result<&wgpu::TextureView, RenderError> {
        Ok(&self.entry(name)?.2)
    }

    pub fn texture(&self, name: &str) -> Result<&wgpu::Texture, RenderError> {
        Ok(&self.entry(name)?.1)
    }

    /// The plan lists every target a pass reads or writes, so a miss means a pass's `plan`
    /// forgot one.
    fn entry(&self, name: &str) -> Result<&(String, wgpu::Texture, wgpu::TextureView), RenderError> {
        self.entries.iter().find(|(n, ..)| n == name).ok_or_else(|| RenderError::UnplannedTarget(name.to_string()))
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
