//! Sun shafts: screen-space volumetric light scattering (Mitchell, GPU Gems 3, ch. 13).
//!
//! Reads: the scene's meshes and emitters. Writes: `shafts_occlusion` (Rgba8Unorm, emitters white,
//! everything else black, depth-tested against `shafts_depth`) and `shafts` (Rgba16Float, the
//! radial blur toward every emitter in view), both at the shafts resolution. The composite pass
//! adds `shafts` to the lit image. Emitters are the lights with `emitter = true` and the objects
//! with `emitter = true` (their origin is the point the rays converge on). The pass is skipped,
//! allocating nothing, when no emitter is in view. Shader and algorithm: `shaders/shafts.wgsl`.

use glam::{Mat4, Vec3, Vec4};

use crate::render::error::RenderError;
use crate::render::gpu_util::{
    fullscreen, fullscreen_pipeline, linear_clamp_sampler, sampler_entry, texture_entry, uniform_buffer, uniform_entry,
};
use crate::render::pass::{FrameInputs, FramePass, PassGpu};
use crate::render::pipelines::{PipelineError, PipelineId};
use crate::render::plan::{PlanBuilder, PlannedPass, Target, TargetDesc};
use crate::render::targets::TargetViews;
use crate::render::timestamps::PassTimestamps;
use crate::scene::Scene;
use crate::settings::ShaftsSettings;

/// Runs when enabled and an emitter is in view. Writes `shafts_occlusion`, `shafts_depth` and
/// `shafts` at the shafts resolution, and publishes `shafts` for the composite pass.
pub fn plan(frame: &mut PlanBuilder) {
    let settings = &frame.scene.desc.post.shafts;
    if !settings.enabled {
        return frame.skip("disabled ([post.shafts] enabled = false)");
    }
    if let Some(why) = frame.scene.desc.render.debug_view.skip_reason() {
        return frame.skip(why);
    }
    let lights = project(&emitters(frame.scene), frame.view.clip_from_world).len() as u64;
    if lights == 0 {
        return frame.skip("no emitter in view");
    }
    let size = settings.resolution.size(frame.view.width, frame.view.height);
    let occlusion = frame.write("shafts_occlusion", TargetDesc::color(OCCLUSION_FORMAT, size));
    let depth = frame.write("shafts_depth", TargetDesc::attachment(crate::render::plan::DEPTH_FORMAT, size, 1));
    let out = frame.write("shafts", TargetDesc::color(FORMAT, size));
    frame.publish("shafts", "shafts");
    // The radial sum; the occlusion map is rasterised.
    frame.fetches(settings.samples as u64 * lights * frame.texels("shafts"));
    frame.keep(Targets { occlusion, depth, out });
}

/// What the pass records from.
struct Targets {
    occlusion: Target,
    depth: Target,
    out: Target,
}

pub fn create(gpu: &PassGpu) -> Result<Box<dyn FramePass>, PipelineError> {
    Ok(Box::new(ShaftsPass::new(gpu)?))
}

pub const MAX_SHAFT_LIGHTS: usize = 8;
pub const OCCLUSION_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// How far outside the screen (in NDC units, the screen spans 2) an emitter fades to nothing.
pub const FADE_MARGIN_NDC: f32 = 0.5;

pub mod gpu_data {
    use bytemuck::{Pod, Zeroable};

    /// Keep in sync with `ShaftLight` in shaders/shafts.wgsl.
    #[repr(C)]
    #[derive(Debug, Clone, Copy, Default, Pod, Zeroable, PartialEq)]
    pub struct ShaftLight {
        pub uv: [f32; 2],
        pub fade: f32,
        pub _pad: f32,
        pub color: [f32; 4],
    }

    /// Keep in sync with `ShaftsUniforms` in shaders/shafts.wgsl.
    #[repr(C)]
    #[derive(Debug, Clone, Copy, Pod, Zeroable)]
    pub struct ShaftsUniforms {
        pub samples: u32,
        pub light_count: u32,
        pub jitter: u32,
        pub _pad: u32,
        pub density: f32,
        pub weight: f32,
        pub decay: f32,
        pub exposure: f32,
        pub lights: [ShaftLight; super::MAX_SHAFT_LIGHTS],
    }
}

/// Smooth 1 → 0 as `outside` (NDC units beyond the screen edge) goes 0 → FADE_MARGIN_NDC.
fn fade(outside: f32) -> f32 {
    let t = (1.0 - outside / FADE_MARGIN_NDC).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// One emitter as the shafts pass sees it: its homogeneous world position (w = 1, or for a sun
/// w = 0 and xyz the direction toward it, a point at infinity) and linear colour (max channel 1).
pub fn emitters(scene: &Scene) -> Vec<(Vec4, Vec3)> {
    let norm = |c: Vec3| if c.max_element() > 0.0 { c / c.max_element() } else { Vec3::ONE };
    let lights = scene.desc.lights.iter().filter(|l| l.emitter()).map(|l| {
        let at = match l.kind {
            crate::scene::LightKind::Directional => (-l.direction()).extend(0.0),
            _ => l.position().extend(1.0),
        };
        (at, norm(Vec3::from(l.color)))
    });
    let objects = scene.objects.iter().filter(|o| o.emitter).map(|o| {
        let e = Vec3::from(o.material.emissive);
        (o.world_from_local.w_axis.truncate().extend(1.0), if e.max_element() > 0.0 { norm(e) } else { Vec3::ONE })
    });
    lights.chain(objects).collect()
}

/// The emitters in view, projected to screen UV with their fade. Emitters behind the camera are
/// left out: their projection is mirrored through the screen centre.
pub fn project(emitters: &[(Vec4, Vec3)], clip_from_world: Mat4) -> Vec<gpu_data::ShaftLight> {
    let mut out = Vec::new();
    for (position, color) in emitters {
        let clip: Vec4 = clip_from_world * *position;
        if clip.w <= 1e-6 {
            continue;
        }
        let ndc = clip.truncate().truncate() / clip.w;
        let outside = (ndc.x.abs().max(ndc.y.abs()) - 1.0).max(0.0);
        let f = fade(outside);
        if f <= 0.0 {
            continue;
        }
        out.push(gpu_data::ShaftLight {
            uv: [ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5],
            fade: f,
            _pad: 0.0,
            color: color.extend(1.0).to_array(),
        });
        if out.len() == MAX_SHAFT_LIGHTS {
            break;
        }
    }
    out
}

pub fn uniforms(settings: &ShaftsSettings, lights: &[gpu_data::ShaftLight]) -> gpu_data::ShaftsUniforms {
    let ShaftsSettings { enabled: _, samples, density, weight, decay, exposure, jitter, resolution: _ } =
        settings.clone();
    let mut u = gpu_data::ShaftsUniforms {
        samples,
        light_count: lights.len().min(MAX_SHAFT_LIGHTS) as u32,
        jitter: jitter as u32,
        _pad: 0,
        density,
        weight,
        decay,
        exposure,
        lights: [gpu_data::ShaftLight::default(); MAX_SHAFT_LIGHTS],
    };
    for (dst, src) in u.lights.iter_mut().zip(lights) {
        *dst = *src;
    }
    u
}

/// Long-lived pipelines of the shafts pass.
pub struct ShaftsPass {
    occlusion: PipelineId,
    object_layout: wgpu::BindGroupLayout,
    radial: PipelineId,
    radial_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    uniforms: wgpu::Buffer,
}

/// The occlusion pipeline: each mesh drawn into the occlusion target, depth-tested.
fn occlusion_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    frame_layout: &wgpu::BindGroupLayout,
    object_layout: &wgpu::BindGroupLayout,
) -> wgpu::RenderPipeline {
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("shafts::occlusion"),
        bind_group_layouts: &[Some(frame_layout), Some(object_layout)],
        immediate_size: 0,
    });
    let position_only = [wgpu::VertexAttribute { format: wgpu::VertexFormat::Float32x3, offset: 0, shader_location: 0 }];
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("shafts::occlusion"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs_occlusion"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<crate::mesh::Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &position_only,
            })],
        },
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some("fs_occlusion"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: OCCLUSION_FORMAT,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        primitive: Default::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: crate::render::plan::DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        multiview_mask: None,
        cache: None,
    })
}

impl ShaftsPass {
    pub fn new(gpu: &PassGpu) -> Result<Self, PipelineError> {
        let PassGpu { device, shaders, frame_layout, pipelines, name, shader } = *gpu;
        let occ_module = pipelines.library(device, shaders, name, shader, &["OCCLUSION"])?;
        let radial_module = pipelines.library(device, shaders, name, shader, &[])?;
        let object_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shafts::object"),
            entries: &[uniform_entry(0, wgpu::ShaderStages::VERTEX_FRAGMENT)],
        });
        let (frame_group, object_group) = (frame_layout.clone(), object_layout.clone());
        let occlusion = pipelines.render(device, occ_module, "occlusion", move |device, module| {
            occlusion_pipeline(device, module, &frame_group, &object_group)
        })?;
        let radial_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shafts::radial"),
            entries: &[uniform_entry(0, wgpu::ShaderStages::FRAGMENT), texture_entry(1, true), sampler_entry(2)],
        });
        let radial_group = radial_layout.clone();
        let radial = pipelines.render(device, radial_module, "radial", move |device, module| {
            fullscreen_pipeline(device, "shafts::radial", module, "fs_shafts", &[&radial_group], FORMAT, None)
        })?;
        let sampler = linear_clamp_sampler(device, "shafts::linear_clamp");
        let uniforms = uniform_buffer(device, "shafts::uniforms", std::mem::size_of::<gpu_data::ShaftsUniforms>());
        Ok(ShaftsPass { occlusion, object_layout, radial, radial_layout, sampler, uniforms })
    }
}

impl FramePass for ShaftsPass {
    fn record(
        &self,
        frame: &FrameInputs,
        planned: &PlannedPass,
        targets: &TargetViews,
        encoder: &mut wgpu::CommandEncoder,
        timestamps: PassTimestamps,
    ) -> Result<(), RenderError> {
        let Targets { occlusion, depth, out } = planned.kept()?;
        let device = &frame.ctx.device;
        let lights = project(&emitters(frame.scene), frame.plan.view.clip_from_world);
        let settings = &frame.scene.desc.post.shafts;
        frame.ctx.queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&uniforms(settings, &lights)));
        let (occ_view, out_view) = (targets.view(*occlusion), targets.view(*out));
        let object_binds: Vec<wgpu::BindGroup> = frame
            .geometry
            .items
            .iter()
            .map(|item| {
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("shafts::object"),
                    layout: &self.object_layout,
                    entries: &[wgpu::BindGroupEntry { binding: 0, resource: item.object_uniforms.as_entire_binding() }],
                })
            })
            .collect();
        let radial_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shafts::radial"),
            layout: &self.radial_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: self.uniforms.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(occ_view) },
                wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&self.sampler) },
            ],
        });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shafts::occlusion"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: occ_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: targets.view(*depth),
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                    stencil_ops: None,
                }),
                timestamp_writes: timestamps.writes(true, false),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&frame.pipelines.get(self.occlusion)?);
            pass.set_bind_group(0, &frame.geometry.frame_bind, &[]);
            for (item, bind) in frame.geometry.items.iter().zip(&object_binds) {
                pass.set_bind_group(1, bind, &[]);
                item.mesh.draw(&mut pass);
            }
        }
        let ts = timestamps.writes(false, true);
        let radial = frame.pipelines.get(self.radial)?;
        fullscreen(encoder, "shafts::radial", &radial, &radial_bind, out_view, true, ts);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn emitter_behind_the_camera_is_left_out() {
        let clip = glam::camera::rh::proj::directx::perspective(1.0, 1.0, 0.1, 100.0);
        let ahead = project(&[(Vec4::new(0.0, 0.0, -5.0, 1.0), Vec3::ONE)], clip);
        assert_eq!(ahead.len(), 1);
        assert!((ahead[0].uv[0] - 0.5).abs() < 1e-6 && (ahead[0].fade - 1.0).abs() < 1e-6);
        assert!(project(&[(Vec4::new(0.0, 0.0, 5.0, 1.0), Vec3::ONE)], clip).is_empty());
    }

    #[test]
    fn a_sun_projects_from_its_direction_wherever_the_camera_stands() {
        let proj = glam::camera::rh::proj::directx::perspective(1.0, 1.0, 0.1, 100.0);
        // Toward −Z and a little up, a point at infinity: the same screen position from any eye.
        let toward_sun = Vec4::new(0.0, 0.2, -1.0, 0.0);
        let at = |eye: Vec3| {
            let view = glam::camera::rh::view::look_at_mat4(eye, eye - Vec3::Z, Vec3::Y);
            project(&[(toward_sun, Vec3::ONE)], proj * view)[0].uv
        };
        let (a, b) = (at(Vec3::ZERO), at(Vec3::new(3.0, -2.0, 7.0)));
        assert!((a[0] - b[0]).abs() < 1e-6 && (a[1] - b[1]).abs() < 1e-6, "{a:?} vs {b:?}");
        assert!(a[1] < 0.5, "above the centre: {a:?}");
        // Behind the camera, it is left out.
        assert!(project(&[(-toward_sun, Vec3::ONE)], proj).is_empty());
    }

    #[test]
    fn emitter_fades_smoothly_leaving_the_screen() {
        let clip = glam::camera::rh::proj::directx::perspective(1.0, 1.0, 0.1, 100.0);
        // smoothstep's slope is at most 1.5 / FADE_MARGIN_NDC = 3 per NDC unit; a step of 0.005 m
        // here moves the emitter by 0.0046 NDC, so no step may change the fade by more than 0.014.
        let mut previous = 1.0;
        for i in 0..800 {
            let x = i as f32 * 0.005;
            let f = project(&[(Vec4::new(x, 0.0, -2.0, 1.0), Vec3::ONE)], clip).first().map_or(0.0, |l| l.fade);
            assert!(f <= previous + 1e-6 && previous - f < 0.015, "fade jumps from {previous} to {f} at x = {x}");
            previous = f;
        }
        assert_eq!(previous, 0.0);
    }
}
