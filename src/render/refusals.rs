//! What the device cannot do, refused by name before a frame allocates anything: its limits,
//! and the render settings its formats do not support, each with what to use instead.

use crate::render::error::RenderError;
use crate::render::{Renderer, plan};
use crate::settings::RenderSettings;

impl Renderer {
    /// What this device allows a frame (its texture and buffer limits, and the memory budget).
    pub fn limits(&self) -> plan::FrameLimits {
        let l = self.ctx.device.limits();
        plan::FrameLimits {
            max_texture_dimension_2d: l.max_texture_dimension_2d,
            max_buffer_size: l.max_buffer_size,
            memory_budget: crate::limits::gpu_budget(),
        }
    }

    /// Refuses `render`'s lighting target format where the device cannot draw into it, or
    /// multisample it as `render.msaa` asks.
    pub(crate) fn refuse_unsupported(&self, render: &RenderSettings) -> Result<(), RenderError> {
        let hdr_format = plan::hdr_texture_format(render.hdr_format);
        if !self.ctx.can_render(hdr_format) {
            let adapter = self.ctx.adapter_description();
            return Err(RenderError::UnsupportedHdrFormat { format: render.hdr_format, adapter });
        }
        if render.msaa > 1 && !self.ctx.can_multisample(hdr_format, render.msaa) {
            return Err(RenderError::UnsupportedMultisample { msaa: render.msaa, format: render.hdr_format });
        }
        Ok(())
    }
}
