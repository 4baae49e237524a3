//! Small builders shared by the passes: bind-group layout entries, full-screen pipelines,
//! samplers, uniform buffers and mapped readbacks. Each pass keeps its own layouts and pipelines;
//! these only remove the boilerplate of spelling them out.

use crate::render::context::GpuContext;

/// A uniform buffer binding.
/// The faces of a cube map, in the order of its array layers (+X, −X, +Y, −Y, +Z, −Z), as the
/// inspector and `--buffers` name them.
pub const CUBE_FACE_NAMES: [&str; 6] = ["+x", "-x", "+y", "-y", "+z", "-z"];

pub fn uniform_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A 2-D float texture binding in the fragment stage.
pub fn texture_entry(binding: u32, filterable: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// A filtering sampler binding in the fragment stage.
pub fn sampler_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
        count: None,
    }
}

/// Bilinear, clamp-to-edge: what post passes sample their inputs with.
pub fn linear_clamp_sampler(device: &wgpu::Device, label: &str) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some(label),
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        ..Default::default()
    })
}

/// A uniform buffer of `size` bytes, written with `queue.write_buffer`.
pub fn uniform_buffer(device: &wgpu::Device, label: &str, size: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// A pipeline drawing the full-screen triangle of `fullscreen.wgsl` (`vs_fullscreen`) with the
/// fragment entry point `entry` of `module`, into one colour target of `format`.
pub fn fullscreen_pipeline(
    device: &wgpu::Device,
    label: &str,
    module: &wgpu::ShaderModule,
    entry: &str,
    bind_group_layouts: &[&wgpu::BindGroupLayout],
    format: wgpu::TextureFormat,
    blend: Option<wgpu::BlendState>,
) -> wgpu::RenderPipeline {
    specialized_fullscreen_pipeline(device, label, module, entry, bind_group_layouts, format, blend, &[])
}

/// [`fullscreen_pipeline`] with values for the fragment stage's `override` constants. A pass
/// specialises on its discrete settings this way instead of branching on a uniform: the branch
/// folds away at pipeline creation, and a software rasteriser that re-specialises shaders on
/// uniform values at every draw (lavapipe 22.3 does) has nothing left to do.
#[allow(clippy::too_many_arguments)]
pub fn specialized_fullscreen_pipeline(
    device: &wgpu::Device,
    label: &str,
    module: &wgpu::ShaderModule,
    entry: &str,
    bind_group_layouts: &[&wgpu::BindGroupLayout],
    format: wgpu::TextureFormat,
    blend: Option<wgpu::BlendState>,
    constants: &[(&str, f64)],
) -> wgpu::RenderPipeline {
    let layouts: Vec<Option<&wgpu::BindGroupLayout>> = bind_group_layouts.iter().map(|l| Some(*l)).collect();
    sparse_fullscreen_pipeline(device, label, module, entry, &layouts, format, blend, constants, 1)
}

/// [`specialized_fullscreen_pipeline`] whose layout may leave groups out (`None`: a user pass
/// without Params has no group 1 but may have a group 2), drawing with `samples` samples (the
/// background into a multisampled lighting target).
#[allow(clippy::too_many_arguments)]
pub fn sparse_fullscreen_pipeline(
    device: &wgpu::Device,
    label: &str,
    module: &wgpu::ShaderModule,
    entry: &str,
    layouts: &[Option<&wgpu::BindGroupLayout>],
    format: wgpu::TextureFormat,
    blend: Option<wgpu::BlendState>,
    constants: &[(&str, f64)],
    samples: u32,
) -> wgpu::RenderPipeline {
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: layouts,
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs_fullscreen"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
            targets: &[Some(wgpu::ColorTargetState { format, blend, write_mask: wgpu::ColorWrites::ALL })],
        }),
        primitive: Default::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState { count: samples, ..Default::default() },
        multiview_mask: None,
        cache: None,
    })
}

/// A module from composed WGSL.
pub fn shader_module(device: &wgpu::Device, label: &str, wgsl: &str) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(wgsl.into()),
    })
}

/// Runs `work` inside validation and internal error scopes and returns what it made with what
/// wgpu refused meanwhile, if anything. The internal scope catches what a backend's shader
/// compiler refuses (naga's GLSL writer on GL), which a validation scope alone lets through.
pub fn in_error_scopes<T>(device: &wgpu::Device, work: impl FnOnce() -> T) -> (T, Option<wgpu::Error>) {
    let internal = device.push_error_scope(wgpu::ErrorFilter::Internal);
    let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let made = work();
    let refused = pollster::block_on(validation.pop());
    let failed = pollster::block_on(internal.pop());
    (made, refused.or(failed))
}

/// Maps `slice` of a MAP_READ buffer, waits for the GPU, and copies the bytes out.
pub fn read_mapped(ctx: &GpuContext, buffer: &wgpu::Buffer, size: u64) -> Result<Vec<u8>, String> {
    let slice = buffer.slice(..size);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    ctx.wait_idle();
    rx.recv().map_err(|e| e.to_string())?.map_err(|e| e.to_string())?;
    let bytes = slice.get_mapped_range().map_err(|e| e.to_string())?.to_vec();
    buffer.unmap();
    Ok(bytes)
}

/// One full-screen triangle into `dest`, clearing it first or blending onto what it holds.
pub fn fullscreen(
    encoder: &mut wgpu::CommandEncoder,
    label: &str,
    pipeline: &wgpu::RenderPipeline,
    bind: &wgpu::BindGroup,
    dest: &wgpu::TextureView,
    clear: bool,
    timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
) {
    fullscreen_groups(encoder, label, pipeline, &[Some(bind)], dest, clear, timestamps);
}

/// [`fullscreen`] with several bind groups, group `i` being `binds[i]` (`None`: a group the
/// pipeline layout leaves out).
pub fn fullscreen_groups(
    encoder: &mut wgpu::CommandEncoder,
    label: &str,
    pipeline: &wgpu::RenderPipeline,
    binds: &[Option<&wgpu::BindGroup>],
    dest: &wgpu::TextureView,
    clear: bool,
    timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
) {
    let load = if clear { wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT) } else { wgpu::LoadOp::Load };
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: dest,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations { load, store: wgpu::StoreOp::Store },
        })],
        depth_stencil_attachment: None,
        timestamp_writes: timestamps,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    pass.set_pipeline(pipeline);
    for (i, bind) in binds.iter().enumerate() {
        if let Some(bind) = bind {
            pass.set_bind_group(i as u32, *bind, &[]);
        }
    }
    pass.draw(0..3, 0..1);
}
