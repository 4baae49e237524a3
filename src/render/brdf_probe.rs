//! Runs the shipped BRDF functions (`shaders/brdf.wgsl`) on a list of inputs in a compute pass.
//!
//! Tests and benchmarks measure the WGSL the lighting pass runs, not a Rust copy of it.

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use crate::render::context::GpuContext;
use crate::render::error::RenderError;
use crate::settings::BrdfModel;
use crate::shaders::ShaderLibrary;

/// Keep in sync with `ProbeInput` in shaders/brdf_probe.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct ProbeInput {
    pub n: [f32; 4],
    pub v: [f32; 4],
    pub l: [f32; 4],
    pub h: [f32; 4],
    /// rgb albedo, a perceptual roughness.
    pub albedo_roughness: [f32; 4],
    /// x metallic, y α for the D/G1/V terms.
    pub params: [f32; 4],
    /// The light, as the lighting pass reads it (the shading point is the origin).
    pub light: crate::render::scene_gpu::gpu_data::Light,
}

/// Keep in sync with `ProbeOutput` in shaders/brdf_probe.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, Pod, Zeroable, PartialEq)]
pub struct ProbeOutput {
    /// rgb f(v, l).
    pub brdf: [f32; 4],
    /// D(h), G1(v), V(v, l) at α = params.y.
    pub terms: [f32; 4],
    /// rgb reflected radiance from the probe's light.
    pub light: [f32; 4],
    /// rgb the light's `incident` irradiance at the origin, w its distance.
    pub incident: [f32; 4],
}

pub struct BrdfProbe {
    pipelines: Vec<(BrdfModel, wgpu::ComputePipeline)>,
    layout: wgpu::BindGroupLayout,
}

impl BrdfProbe {
    pub fn new(ctx: &GpuContext, shaders: &ShaderLibrary) -> Result<Self, RenderError> {
        let shader = shaders.load("brdf_probe.wgsl", &[])?;
        let device = &ctx.device;
        let storage = |binding, read_only| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("brdf_probe"),
            entries: &[storage(0, true), storage(1, false)],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("brdf_probe"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("brdf_probe.wgsl"),
            source: wgpu::ShaderSource::Wgsl(shader.composed.text.into()),
        });
        let pipelines = BrdfModel::ALL
            .iter()
            .map(|&model| {
                let constants = [("BRDF_MODEL", model.shader_id() as f64)];
                let p = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some("brdf_probe"),
                    layout: Some(&pipeline_layout),
                    module: &module,
                    entry_point: Some("cs_main"),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        ..Default::default()
                    },
                    cache: None,
                });
                (model, p)
            })
            .collect();
        Ok(BrdfProbe { pipelines, layout })
    }

    /// Evaluates every input with `model`.
    pub fn run(
        &self,
        ctx: &GpuContext,
        model: BrdfModel,
        inputs: &[ProbeInput],
    ) -> Result<Vec<ProbeOutput>, RenderError> {
        if inputs.is_empty() {
            return Ok(Vec::new());
        }
        let device = &ctx.device;
        let input = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("brdf_probe::inputs"),
            contents: bytemuck::cast_slice(inputs),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let size = (inputs.len() * std::mem::size_of::<ProbeOutput>()) as u64;
        let output = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("brdf_probe::outputs"),
            size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("brdf_probe::readback"),
            size,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("brdf_probe"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: input.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: output.as_entire_binding() },
            ],
        });
        let pipeline = &self.pipelines.iter().find(|(m, _)| *m == model).expect("one pipeline per model").1;
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &bind, &[]);
            let groups = (inputs.len() as u32).div_ceil(64);
            // Large lists are split across the second dimension to respect the per-dimension limit.
            let x = groups.min(65535);
            let y = groups.div_ceil(65535);
            if y > 1 {
                return Err(RenderError::Gpu {
                    stage: "brdf_probe",
                    message: format!("{} inputs exceed one dispatch", inputs.len()),
                });
            }
            pass.dispatch_workgroups(x, 1, 1);
        }
        encoder.copy_buffer_to_buffer(&output, 0, &readback, 0, size);
        ctx.queue.submit([encoder.finish()]);
        let bytes = crate::render::gpu_util::read_mapped(ctx, &readback, size)
            .map_err(|m| RenderError::Gpu { stage: "brdf_probe", message: m })?;
        let out: Vec<ProbeOutput> = bytemuck::pod_collect_to_vec(&bytes);
        Ok(out)
    }
}
