//! Bloom: a bright pass, then a separable Gaussian ping-pong or a downsample/upsample pyramid.
//!
//! Reads: `scene_hdr`. Writes: `bloom_bright`, then `bloom_blur_a`/`bloom_blur_b` (Gaussian; with
//! `keep_iterations` one target per H and V step instead) or `bloom_mip_0..N` (pyramid). The
//! composite pass adds the result to the lit image with `intensity`.
//!
//! The bright pass is its own pass rather than a second colour output of the lighting pass: it
//! runs at the bloom resolution (a half-resolution MRT output is impossible), it sees the
//! pre-exposed image so the threshold applies after exposure, it is where NaN/Inf are scrubbed,
//! and the lighting pass stays a single MSAA target. Shader and references: `shaders/bloom.wgsl`.

use serde::{Deserialize, Serialize};

use crate::render::gpu_util::{
    fullscreen_pipeline, linear_clamp_sampler, sampler_entry, shader_module, texture_entry, uniform_entry,
};
use crate::shaders::{ShaderError, ShaderLibrary};

/// How the bright pass output is blurred.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BloomMethod {
    /// Separable 9-tap Gaussian, `blur_passes` H+V iterations (learnopengl, the seed report).
    #[default]
    Gaussian,
    /// Downsample/upsample pyramid with a Karis average (Jimenez 2014).
    Pyramid,
}

/// Resolution of a post effect relative to the frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Resolution {
    Full,
    #[default]
    Half,
    Quarter,
}

impl Resolution {
    pub fn divisor(self) -> u32 {
        match self {
            Resolution::Full => 1,
            Resolution::Half => 2,
            Resolution::Quarter => 4,
        }
    }

    /// The size of a target at this resolution for a frame of `w`×`h` (at least 1 texel).
    pub fn size(self, w: u32, h: u32) -> (u32, u32) {
        let d = self.divisor();
        (w.div_ceil(d).max(1), h.div_ceil(d).max(1))
    }
}

/// `[post.bloom]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BloomSettings {
    /// Run bloom at all (default: false; the `seed` and `soft` presets turn it on). Off allocates
    /// nothing and records nothing.
    pub enabled: bool,
    /// `gaussian` or `pyramid` (default: gaussian).
    pub method: BloomMethod,
    /// Brightness (max channel, after exposure) where bloom starts (default: 1.0). Valid range: [0, 65504].
    pub threshold: f32,
    /// Width of the soft knee around the threshold (default: 0.5). 0 is the seed's hard step,
    /// which passes the whole colour of a texel above the threshold. Valid range: [0, 65504].
    pub knee: f32,
    /// Gaussian only: H+V blur iterations (default: 5). σ = 1.69·√passes texels of the bloom
    /// resolution. Valid range: [0, 32].
    pub blur_passes: u32,
    /// Pyramid only: number of downsampled levels (default: 6). Valid range: [1, 10].
    pub levels: u32,
    /// Resolution of the bright pass and the blur: full, half or quarter (default: half).
    pub resolution: Resolution,
    /// Multiplier of the blurred image when added to the frame (default: 0.5). Valid range: [0, 100].
    pub intensity: f32,
    /// Gaussian only: keep every H and V step as its own target for the inspector (default: false).
    pub keep_iterations: bool,
}

impl BloomSettings {
    pub const DEFAULT: BloomSettings = BloomSettings {
        enabled: false,
        method: BloomMethod::Gaussian,
        threshold: 1.0,
        knee: 0.5,
        blur_passes: 5,
        levels: 6,
        resolution: Resolution::Half,
        intensity: 0.5,
        keep_iterations: false,
    };

    /// The seed report's bloom: a hard step at 1.3, five H+V passes at full resolution, added at 1.
    pub const SEED: BloomSettings = BloomSettings {
        enabled: true,
        threshold: 1.3,
        knee: 0.0,
        resolution: Resolution::Full,
        intensity: 1.0,
        ..BloomSettings::DEFAULT
    };

    /// A wide, cheap bloom: the pyramid with no hard threshold, added faintly (COD:AW style).
    pub const SOFT: BloomSettings = BloomSettings {
        enabled: true,
        method: BloomMethod::Pyramid,
        threshold: 0.0,
        knee: 0.0,
        resolution: Resolution::Half,
        intensity: 0.08,
        ..BloomSettings::DEFAULT
    };

    pub fn preset(name: &str) -> Option<BloomSettings> {
        Some(match name {
            "default" => Self::DEFAULT,
            "seed" => Self::SEED,
            "soft" => Self::SOFT,
            _ => return None,
        })
    }

    pub fn problems(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        for (key, v, max) in
            [("threshold", self.threshold, 65504.0), ("knee", self.knee, 65504.0), ("intensity", self.intensity, 100.0)]
        {
            if !v.is_finite() || !(0.0..=max).contains(&v) {
                out.push((key.to_string(), format!("must be in [0, {max}], got {v}")));
            }
        }
        if self.blur_passes > 32 {
            out.push(("blur_passes".into(), format!("must be in [0, 32], got {}", self.blur_passes)));
        }
        if !(1..=10).contains(&self.levels) {
            out.push(("levels".into(), format!("must be in [1, 10], got {}", self.levels)));
        }
        out
    }
}

impl Default for BloomSettings {
    fn default() -> Self {
        Self::DEFAULT
    }
}

pub mod gpu_data {
    use bytemuck::{Pod, Zeroable};

    /// Keep in sync with `BloomStepUniforms` in shaders/bloom.wgsl.
    #[repr(C)]
    #[derive(Debug, Clone, Copy, Default, Pod, Zeroable, PartialEq)]
    pub struct BloomStepUniforms {
        pub source_texel: [f32; 2],
        pub direction: [f32; 2],
        pub threshold: f32,
        pub knee: f32,
        pub factor: u32,
        pub karis: u32,
        pub radius: f32,
        pub _pad: [f32; 3],
    }
}

/// Which pipeline a step uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepKind {
    Bright,
    Blur,
    Downsample,
    /// Additive blend into the destination, which keeps its contents.
    Upsample,
}

/// A target the bloom needs, by name and size.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BloomTarget {
    pub name: String,
    pub width: u32,
    pub height: u32,
}

/// One full-screen draw: read `source`, write `dest`.
#[derive(Debug, Clone, PartialEq)]
pub struct BloomStep {
    pub kind: StepKind,
    pub source: String,
    pub dest: String,
    pub uniforms: gpu_data::BloomStepUniforms,
}

/// Everything one frame of bloom does, derived from the settings alone (no GPU).
#[derive(Debug, Clone, PartialEq)]
pub struct BloomPlan {
    pub targets: Vec<BloomTarget>,
    pub steps: Vec<BloomStep>,
    /// The target holding the result.
    pub output: String,
    /// Factor applied on top of `intensity` when compositing: the pyramid sums its levels.
    pub output_scale: f32,
}

/// The plan for a frame of `w`×`h` whose HDR input is named `source`.
pub fn plan(settings: &BloomSettings, source: &str, w: u32, h: u32) -> BloomPlan {
    let BloomSettings {
        enabled: _,
        method,
        threshold,
        knee,
        blur_passes,
        levels,
        resolution,
        intensity: _,
        keep_iterations,
    } = settings.clone();
    let (bw, bh) = resolution.size(w, h);
    let texel = |w: u32, h: u32| [1.0 / w as f32, 1.0 / h as f32];
    let mut targets = vec![BloomTarget { name: "bloom_bright".into(), width: bw, height: bh }];
    let mut steps = vec![BloomStep {
        kind: StepKind::Bright,
        source: source.into(),
        dest: "bloom_bright".into(),
        uniforms: gpu_data::BloomStepUniforms {
            source_texel: texel(w, h),
            threshold,
            knee,
            factor: resolution.divisor(),
            ..Default::default()
        },
    }];
    match method {
        BloomMethod::Gaussian => {
            let mut current = "bloom_bright".to_string();
            for i in 0..blur_passes {
                for (axis, direction) in [("h", [1.0, 0.0]), ("v", [0.0, 1.0])] {
                    let dest = if keep_iterations {
                        format!("bloom_blur_{axis}{i}")
                    } else if axis == "h" {
                        "bloom_blur_a".to_string()
                    } else {
                        "bloom_blur_b".to_string()
                    };
                    if !targets.iter().any(|t| t.name == dest) {
                        targets.push(BloomTarget { name: dest.clone(), width: bw, height: bh });
                    }
                    steps.push(BloomStep {
                        kind: StepKind::Blur,
                        source: current.clone(),
                        dest: dest.clone(),
                        uniforms: gpu_data::BloomStepUniforms {
                            source_texel: texel(bw, bh),
                            direction,
                            ..Default::default()
                        },
                    });
                    current = dest;
                }
            }
            BloomPlan { targets, steps, output: current, output_scale: 1.0 }
        }
        BloomMethod::Pyramid => {
            // mip_0 is the bright pass; each level halves, down to `levels` or 1 texel.
            let mut sizes = vec![(bw, bh)];
            while sizes.len() <= levels as usize {
                let (pw, ph) = *sizes.last().unwrap();
                if pw == 1 && ph == 1 {
                    break;
                }
                sizes.push((pw.div_ceil(2).max(1), ph.div_ceil(2).max(1)));
            }
            let name = |i: usize| if i == 0 { "bloom_bright".to_string() } else { format!("bloom_mip_{i}") };
            for (i, (mw, mh)) in sizes.iter().enumerate().skip(1) {
                targets.push(BloomTarget { name: name(i), width: *mw, height: *mh });
                let (sw, sh) = sizes[i - 1];
                steps.push(BloomStep {
                    kind: StepKind::Downsample,
                    source: name(i - 1),
                    dest: name(i),
                    uniforms: gpu_data::BloomStepUniforms {
                        source_texel: texel(sw, sh),
                        karis: (i == 1) as u32,
                        ..Default::default()
                    },
                });
            }
            for i in (1..sizes.len()).rev() {
                let (sw, sh) = sizes[i];
                steps.push(BloomStep {
                    kind: StepKind::Upsample,
                    source: name(i),
                    dest: name(i - 1),
                    uniforms: gpu_data::BloomStepUniforms {
                        source_texel: texel(sw, sh),
                        radius: 1.0,
                        ..Default::default()
                    },
                });
            }
            BloomPlan { targets, steps, output: name(0), output_scale: 1.0 / sizes.len() as f32 }
        }
    }
}

/// Long-lived pipelines of the bloom pass.
pub struct BloomPass {
    layout: wgpu::BindGroupLayout,
    /// The bright pass reads `scene_hdr` with textureLoad only, so its texture need not be
    /// filterable: an Rgba32Float lighting target works without FLOAT32_FILTERABLE.
    bright_layout: wgpu::BindGroupLayout,
    pub sampler: wgpu::Sampler,
    bright: wgpu::RenderPipeline,
    blur: wgpu::RenderPipeline,
    downsample: wgpu::RenderPipeline,
    upsample: wgpu::RenderPipeline,
}

pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

impl BloomPass {
    pub fn new(device: &wgpu::Device, shaders: &ShaderLibrary) -> Result<Self, ShaderError> {
        let shader = shaders.load("bloom.wgsl", &[])?;
        let module = shader_module(device, "bloom.wgsl", shader.composed.text);
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("bloom"),
            entries: &[uniform_entry(0, wgpu::ShaderStages::FRAGMENT), texture_entry(1, true), sampler_entry(2)],
        });
        let bright_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("bloom::bright"),
            entries: &[uniform_entry(0, wgpu::ShaderStages::FRAGMENT), texture_entry(1, false), sampler_entry(2)],
        });
        let make = |entry: &str, layout: &wgpu::BindGroupLayout, blend| {
            fullscreen_pipeline(device, &format!("bloom::{entry}"), &module, entry, &[layout], FORMAT, blend)
        };
        let additive = wgpu::BlendState {
            color: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::One,
                dst_factor: wgpu::BlendFactor::One,
                operation: wgpu::BlendOperation::Add,
            },
            alpha: wgpu::BlendComponent::REPLACE,
        };
        let sampler = linear_clamp_sampler(device, "bloom::linear_clamp");
        Ok(BloomPass {
            bright: make("fs_bright_pass", &bright_layout, None),
            blur: make("fs_blur", &layout, None),
            downsample: make("fs_downsample", &layout, None),
            upsample: make("fs_upsample", &layout, Some(additive)),
            layout,
            bright_layout,
            sampler,
        })
    }

    /// The bind group layout of a step of `kind`.
    pub fn layout(&self, kind: StepKind) -> &wgpu::BindGroupLayout {
        if kind == StepKind::Bright { &self.bright_layout } else { &self.layout }
    }

    pub fn pipeline(&self, kind: StepKind) -> &wgpu::RenderPipeline {
        match kind {
            StepKind::Bright => &self.bright,
            StepKind::Blur => &self.blur,
            StepKind::Downsample => &self.downsample,
            StepKind::Upsample => &self.upsample,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_plan_ping_pongs_two_targets() {
        let p = plan(&BloomSettings::DEFAULT, "scene_hdr", 128, 64);
        let names: Vec<&str> = p.targets.iter().map(|t| t.name.as_str()).collect();
        assert_eq!(names, ["bloom_bright", "bloom_blur_a", "bloom_blur_b"]);
        assert_eq!(p.steps.len(), 1 + 2 * 5);
        assert_eq!(p.output, "bloom_blur_b");
        assert!(p.targets.iter().all(|t| (t.width, t.height) == (64, 32)));
    }

    #[test]
    fn kept_iterations_get_their_own_targets() {
        let s = BloomSettings { keep_iterations: true, blur_passes: 3, ..BloomSettings::DEFAULT };
        let p = plan(&s, "scene_hdr", 64, 64);
        assert_eq!(p.targets.len(), 1 + 6);
        assert_eq!(p.output, "bloom_blur_v2");
    }

    #[test]
    fn zero_blur_passes_outputs_the_bright_pass() {
        let p = plan(&BloomSettings { blur_passes: 0, ..BloomSettings::DEFAULT }, "scene_hdr", 64, 64);
        assert_eq!(p.output, "bloom_bright");
        assert_eq!(p.targets.len(), 1);
    }

    #[test]
    fn pyramid_plan_halves_and_only_the_first_downsample_is_karis() {
        let p = plan(
            &BloomSettings { method: BloomMethod::Pyramid, levels: 3, ..BloomSettings::DEFAULT },
            "scene_hdr",
            256,
            128,
        );
        let sizes: Vec<(u32, u32)> = p.targets.iter().map(|t| (t.width, t.height)).collect();
        assert_eq!(sizes, [(128, 64), (64, 32), (32, 16), (16, 8)]);
        let karis: Vec<u32> =
            p.steps.iter().filter(|s| s.kind == StepKind::Downsample).map(|s| s.uniforms.karis).collect();
        assert_eq!(karis, [1, 0, 0]);
        assert_eq!(p.steps.iter().filter(|s| s.kind == StepKind::Upsample).count(), 3);
        assert_eq!(p.output, "bloom_bright");
    }
}
