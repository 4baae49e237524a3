//! Sun shafts: screen-space volumetric light scattering (Mitchell, GPU Gems 3, ch. 13).
//!
//! Reads: the scene's meshes and emitters. Writes: `shafts_occlusion` (Rgba8Unorm, emitters white,
//! everything else black, depth-tested against `shafts_depth`) and `shafts` (Rgba16Float, the
//! radial blur toward every emitter in view), both at the shafts resolution. The composite pass
//! adds `shafts` to the lit image. Emitters are the lights with `emitter = true` and the objects
//! with `emitter = true` (their origin is the point the rays converge on). The pass is skipped,
//! allocating nothing, when no emitter is in view. Shader and algorithm: `shaders/shafts.wgsl`.

use glam::{Mat4, Vec3, Vec4};
use serde::{Deserialize, Serialize};

use crate::render::gpu_util::{
    fullscreen_pipeline, linear_clamp_sampler, sampler_entry, shader_module, texture_entry, uniform_buffer,
    uniform_entry,
};
use crate::render::passes::bloom::Resolution;
use crate::scene::Scene;
use crate::shaders::{ShaderError, ShaderLibrary};

pub const MAX_SHAFT_LIGHTS: usize = 8;
pub const OCCLUSION_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// How far outside the screen (in NDC units, the screen spans 2) an emitter fades to nothing.
pub const FADE_MARGIN_NDC: f32 = 0.5;

/// `[post.shafts]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ShaftsSettings {
    /// Run the effect when an emitter is in view (default: false; the `sanglard` preset turns it on).
    pub enabled: bool,
    /// Samples along each ray (default: 64). Valid range: [1, 4096].
    pub samples: u32,
    /// Fraction of the pixel-to-emitter segment that is marched (default: 0.9). Valid range: [0, 2].
    pub density: f32,
    /// Weight of each sample (default: 0.04). Valid range: [0, 100].
    pub weight: f32,
    /// Per-sample exponential falloff along the ray (default: 0.97). Valid range: [0, 1].
    pub decay: f32,
    /// Overall scale of the result, added to radiance after exposure (default: 0.4). Valid range: [0, 100].
    pub exposure: f32,
    /// Jitter each pixel's march start, trading banding for noise (default: false).
    pub jitter: bool,
    /// Resolution of the occlusion map and the blur: full, half or quarter (default: half).
    pub resolution: Resolution,
}

impl ShaftsSettings {
    pub const DEFAULT: ShaftsSettings = ShaftsSettings {
        enabled: false,
        samples: 64,
        density: 0.9,
        weight: 0.04,
        decay: 0.97,
        exposure: 0.4,
        jitter: false,
        resolution: Resolution::Half,
    };

    /// The values of Sanglard's widely reused port (exposure 0.0034, decay 1, density 0.84,
    /// weight 5.65, 100 samples).
    pub const SANGLARD: ShaftsSettings = ShaftsSettings {
        enabled: true,
        samples: 100,
        density: 0.84,
        weight: 5.65,
        decay: 1.0,
        exposure: 0.0034,
        ..ShaftsSettings::DEFAULT
    };

    pub fn preset(name: &str) -> Option<ShaftsSettings> {
        Some(match name {
            "default" => Self::DEFAULT,
            "sanglard" => Self::SANGLARD,
            _ => return None,
        })
    }

    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        if !(1..=4096).contains(&self.samples) {
            out.push(("samples".into(), format!("must be in [1, 4096], got {}", self.samples)));
        }
        for (key, v, max) in [
            ("density", self.density, 2.0),
            ("weight", self.weight, 100.0),
            ("decay", self.decay, 1.0),
            ("exposure", self.exposure, 100.0),
        ] {
            if !v.is_finite() || !(0.0..=max).contains(&v) {
                out.push((key.to_string(), format!("must be in [0, {max}], got {v}")));
            }
        }
        out
    }
}

impl Default for ShaftsSettings {
    fn default() -> Self {
        Self::DEFAULT
    }
}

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

/// One emitter as the shafts pass sees it: world position and linear colour (max channel 1).
pub fn emitters(scene: &Scene) -> Vec<(Vec3, Vec3)> {
    let norm = |c: Vec3| if c.max_element() > 0.0 { c / c.max_element() } else { Vec3::ONE };
    let lights =
        scene.desc.lights.iter().filter(|l| l.emitter).map(|l| (Vec3::from(l.position), norm(Vec3::from(l.color))));
    let objects = scene.objects.iter().filter(|o| o.emitter).map(|o| {
        let e = Vec3::from(o.material.emissive);
        (o.world_from_local.w_axis.truncate(), if e.max_element() > 0.0 { norm(e) } else { Vec3::ONE })
    });
    lights.chain(objects).collect()
}

/// The emitters in view, projected to screen UV with their fade. Emitters behind the camera are
/// left out: their projection is mirrored through the screen centre.
pub fn project(emitters: &[(Vec3, Vec3)], clip_from_world: Mat4) -> Vec<gpu_data::ShaftLight> {
    let mut out = Vec::new();
    for (position, color) in emitters {
        let clip: Vec4 = clip_from_world * position.extend(1.0);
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
    pub occlusion: wgpu::RenderPipeline,
    pub object_layout: wgpu::BindGroupLayout,
    pub radial: wgpu::RenderPipeline,
    pub radial_layout: wgpu::BindGroupLayout,
    pub sampler: wgpu::Sampler,
    pub uniforms: wgpu::Buffer,
}

impl ShaftsPass {
    pub fn new(
        device: &wgpu::Device,
        shaders: &ShaderLibrary,
        frame_layout: &wgpu::BindGroupLayout,
    ) -> Result<Self, ShaderError> {
        let occ_shader = shaders.load("shafts.wgsl", &["OCCLUSION"])?;
        let radial_shader = shaders.load("shafts.wgsl", &[])?;
        let occ_module = shader_module(device, "shafts.wgsl (occlusion)", occ_shader.composed.text);
        let radial_module = shader_module(device, "shafts.wgsl", radial_shader.composed.text);
        let object_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shafts::object"),
            entries: &[uniform_entry(0, wgpu::ShaderStages::VERTEX_FRAGMENT)],
        });
        let occ_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shafts::occlusion"),
            bind_group_layouts: &[Some(frame_layout), Some(&object_layout)],
            immediate_size: 0,
        });
        let position_only =
            [wgpu::VertexAttribute { format: wgpu::VertexFormat::Float32x3, offset: 0, shader_location: 0 }];
        let occlusion = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shafts::occlusion"),
            layout: Some(&occ_layout),
            vertex: wgpu::VertexState {
                module: &occ_module,
                entry_point: Some("vs_occlusion"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<crate::mesh::Vertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &position_only,
                })],
            },
            fragment: Some(wgpu::FragmentState {
                module: &occ_module,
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
                format: crate::render::passes::pbr_forward::DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            multiview_mask: None,
            cache: None,
        });
        let radial_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shafts::radial"),
            entries: &[uniform_entry(0, wgpu::ShaderStages::FRAGMENT), texture_entry(1, true), sampler_entry(2)],
        });
        let radial =
            fullscreen_pipeline(device, "shafts::radial", &radial_module, "fs_shafts", &[&radial_layout], FORMAT, None);
        let sampler = linear_clamp_sampler(device, "shafts::linear_clamp");
        let uniforms = uniform_buffer(device, "shafts::uniforms", std::mem::size_of::<gpu_data::ShaftsUniforms>());
        Ok(ShaftsPass { occlusion, object_layout, radial, radial_layout, sampler, uniforms })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn emitter_behind_the_camera_is_left_out() {
        let clip = glam::camera::rh::proj::directx::perspective(1.0, 1.0, 0.1, 100.0);
        let ahead = project(&[(Vec3::new(0.0, 0.0, -5.0), Vec3::ONE)], clip);
        assert_eq!(ahead.len(), 1);
        assert!((ahead[0].uv[0] - 0.5).abs() < 1e-6 && (ahead[0].fade - 1.0).abs() < 1e-6);
        assert!(project(&[(Vec3::new(0.0, 0.0, 5.0), Vec3::ONE)], clip).is_empty());
    }

    #[test]
    fn emitter_fades_smoothly_leaving_the_screen() {
        let clip = glam::camera::rh::proj::directx::perspective(1.0, 1.0, 0.1, 100.0);
        // smoothstep's slope is at most 1.5 / FADE_MARGIN_NDC = 3 per NDC unit; a step of 0.005 m
        // here moves the emitter by 0.0046 NDC, so no step may change the fade by more than 0.014.
        let mut previous = 1.0;
        for i in 0..800 {
            let x = i as f32 * 0.005;
            let f = project(&[(Vec3::new(x, 0.0, -2.0), Vec3::ONE)], clip).first().map_or(0.0, |l| l.fade);
            assert!(f <= previous + 1e-6 && previous - f < 0.015, "fade jumps from {previous} to {f} at x = {x}");
            previous = f;
        }
        assert_eq!(previous, 0.0);
    }
}
