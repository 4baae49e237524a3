//! GPU tools of the renderer that are no passes of the frame: the inspector's view of a target
//! (`inspect.rs` with `shaders/inspect.wgsl`), the plain copy `kiln bench` measures the
//! bandwidth floor with (`copy.rs`), and a shadow map's layer as a colour image
//! (`depth_layer.rs`). They record on demand, outside the frame plan.

pub mod copy;
pub mod depth_layer;
pub mod inspect;

use crate::image_f32::ImageF32;
use crate::render::readback::{self, ReadbackError};
use crate::render::report::FrameTarget;
use crate::render::{RenderError, Renderer};
use copy::CopyPass;
use depth_layer::DepthLayerTool;
use inspect::InspectSettings;

/// What the tools and the readback do with the renderer's targets: the inspector's view, the
/// bandwidth floor, and the baked environment read back.
impl Renderer {
    /// Reads back a target of the last frame as f32 RGBA. A shadow map's layer (depth) comes
    /// back exactly, in red, through the depth-layer tool.
    pub fn read_target(&self, target: &FrameTarget) -> Result<ImageF32, ReadbackError> {
        if target.texture.format().is_depth_stencil_format() {
            let packed = self.depth_layer()?.draw(&self.ctx, &target.texture, target.layer, true);
            return Ok(depth_layer::unpack(&readback::read_texture(&self.ctx, &packed)?));
        }
        readback::read_texture_level(&self.ctx, &target.texture, target.layer, target.mip)
    }

    /// The depth-layer tool, built the first time a shadow map is read or shown.
    fn depth_layer(&self) -> Result<&DepthLayerTool, ReadbackError> {
        if let Some(tool) = self.depth_layer.get() {
            return Ok(tool);
        }
        let tool = DepthLayerTool::new(&self.ctx, &self.shaders).map_err(ReadbackError::DepthLayer)?;
        Ok(self.depth_layer.get_or_init(|| tool))
    }

    /// Draws the inspector's view of `target` (Rgba8Unorm, the target's size); see
    /// [`tools::inspect`]. The returned texture is reused by the next call of the same size.
    pub fn inspect(&mut self, target: &FrameTarget, settings: &InspectSettings) -> Result<wgpu::Texture, RenderError> {
        if !target.readable {
            return Err(RenderError::NotInspectable(target.name.clone()));
        }
        let scope = self.ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        // A shadow map's layer is shown from its picture in a float texture.
        let (source, layer) = if target.texture.format().is_depth_stencil_format() {
            let tool = self.depth_layer()?;
            (tool.draw(&self.ctx, &target.texture, target.layer, false), 0)
        } else {
            (target.texture.clone(), target.layer)
        };
        let texture = self.inspect.run(&self.ctx, &self.pipelines, &source, layer, target.mip, settings)?;
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(RenderError::Gpu { stage: "inspecting", message: e.to_string() });
        }
        Ok(texture)
    }

    /// What [`Self::inspect`] shows, read back: display values in [0, 1] (for a PNG of the view).
    pub fn inspected_image(
        &mut self,
        target: &FrameTarget,
        settings: &InspectSettings,
    ) -> Result<ImageF32, RenderError> {
        let texture = self.inspect(target, settings)?;
        Ok(readback::read_texture(&self.ctx, &texture)?)
    }

    /// Copies `target` once with the copy pass (one fetch and one store per texel) and returns
    /// its time in ms: the bandwidth floor that `kiln bench` measures the post passes against.
    pub fn time_copy_floor(&mut self, target: &FrameTarget) -> Result<f64, RenderError> {
        if !target.readable {
            return Err(RenderError::NotInspectable(target.name.clone()));
        }
        if self.copy.is_none() {
            self.copy = Some(CopyPass::new(&self.ctx, &self.shaders)?);
        }
        let copy = self.copy.as_mut().expect("built above");
        let scope = self.ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let ms = copy.time(&self.ctx, &target.texture);
        match pollster::block_on(scope.pop()) {
            Some(e) => Err(RenderError::Gpu { stage: "copying", message: e.to_string() }),
            None => Ok(ms),
        }
    }

    /// The long-lived textures of the environment lighting (the DFG table and, with a map, its
    /// baked cube maps), by name, for the inspector and `--buffers`.
    pub fn environment_textures(&self) -> Vec<(&'static str, wgpu::Texture)> {
        self.environment.baked_textures()
    }

    /// The baked environment read back, one image per cube face and level, named
    /// `<texture>_l<level>_<face>` (faces +x, -x, +y, -y, +z, -z); `dfg` is the DFG table (A, B,
    /// C in r, g, b). The source cube gives its level 0 only; its mips are box filters of it.
    pub fn read_environment(&self) -> Result<Vec<(String, ImageF32)>, ReadbackError> {
        self.environment_targets().iter().map(|t| Ok((t.name.clone(), self.read_target(t)?))).collect()
    }

    /// The baked environment as inspectable entries: each face and level of each cube, and the
    /// DFG table (see [`Frame::environment`]).
    pub(crate) fn environment_targets(&self) -> Vec<FrameTarget> {
        let mut out = Vec::new();
        for (name, texture) in self.environment.baked_textures() {
            if texture.depth_or_array_layers() == 1 {
                out.push(FrameTarget { name: name.to_string(), texture, readable: true, layer: 0, mip: 0 });
                continue;
            }
            // The source's levels above 0 are box filters of it.
            let levels = if name == "environment_source" { 1 } else { texture.mip_level_count() };
            for mip in 0..levels {
                for (layer, face) in crate::render::gpu_util::CUBE_FACE_NAMES.iter().enumerate() {
                    out.push(FrameTarget {
                        name: format!("{name}_l{mip}_{face}"),
                        texture: texture.clone(),
                        readable: true,
                        layer: layer as u32,
                        mip,
                    });
                }
            }
        }
        out
    }
}
