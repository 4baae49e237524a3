//! What the renderer hands back: the frame's named targets and its report, and what a reload did.

use serde::Serialize;

/// One pass of the frame, as reported.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct PassReport {
    pub name: String,
    pub enabled: bool,
    /// Why a disabled pass did not run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// GPU time from timestamp queries, where the adapter has them.
    pub gpu_ms: Option<f64>,
    /// CPU wall time to record, submit and complete the pass.
    pub cpu_ms: f64,
}

/// One allocated target, as reported.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TargetReport {
    pub name: String,
    pub format: String,
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    pub bytes: u64,
    /// The pass that first writes it and the last pass that uses it.
    pub written_by: String,
    pub last_used_by: String,
    /// Texels with a NaN or Inf channel; filled in by whoever reads the target back.
    pub nonfinite_texels: Option<u64>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FrameReport {
    pub adapter: String,
    /// What Kiln refuses or substitutes on this adapter, each with why (`kiln info` lists them
    /// for every adapter).
    pub adapter_refusals: Vec<String>,
    pub width: u32,
    pub height: u32,
    /// `gpu_timestamps` or `cpu_wall`: where `gpu_ms` comes from.
    pub timing: String,
    pub passes: Vec<PassReport>,
    pub targets: Vec<TargetReport>,
    pub total_target_bytes: u64,
    /// Lint of the scene's materials; filled in by whoever runs it (`kiln render` does).
    pub material_warnings: Vec<crate::material::lint::MaterialWarning>,
    /// Maps that changed on disk and did not load again: the frame drew their last good texture.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub stale_maps: Vec<crate::render::textures::StaleMap>,
    /// The environment map lighting the frame, its bake and its time; absent without a map.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub environment: Option<crate::render::environment::EnvironmentReport>,
    /// Bytes of the shadow maps (0 without a shadowing light), beside `total_target_bytes`.
    pub shadow_map_bytes: u64,
    /// The shadow maps and whether each was rendered or reused; null without a shadowing light.
    pub shadows: Option<crate::render::shadows::ShadowReport>,
}

/// A pass whose shader failed to rebuild: it keeps rendering with its last good pipelines.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct StaleShader {
    pub pass: String,
    /// The diagnostic, `file:line:col: error: message` where the shader library located it.
    pub message: String,
}

/// What a shader reload did, pass by pass.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct ReloadReport {
    /// Passes whose pipelines were rebuilt and swapped in.
    pub rebuilt: Vec<String>,
    /// Passes that kept their last good pipelines, with why.
    pub failed: Vec<StaleShader>,
    /// Wall time of the whole reload.
    pub ms: f64,
    /// Reading, composing and validating the affected shaders with naga (every variant).
    pub validate_ms: f64,
    /// Rebuilding the affected passes: wgpu modules and pipelines (repeating the cheap naga step).
    pub pipelines_ms: f64,
}

/// What [`super::Renderer::apply_file_changes`] did with a batch of changed files.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FileChanges {
    /// The shader reload, when a `.wgsl` file changed.
    pub shaders: Option<ReloadReport>,
    /// Every other file (a scene, material, map, model or buffer): its cached GPU copies are
    /// gone, and the caller reloads the scene that names it, with its own policy.
    pub assets: Vec<std::path::PathBuf>,
    /// `.wgsl` files outside the shader library's folder: user shaders and their imports.
    pub user_shaders: Vec<std::path::PathBuf>,
}

impl FileChanges {
    pub fn scene_needs_reload(&self) -> bool {
        !self.assets.is_empty()
    }

    /// Whether a `.wgsl` file changed, so that the scene's user passes, which compose Kiln's
    /// prelude and may import its library, are read again ([`crate::scene::Scene::refresh_user_shaders`]).
    pub fn user_shaders_need_refresh(&self) -> bool {
        self.shaders.is_some() || !self.user_shaders.is_empty()
    }
}

/// A named target of the last frame.
#[derive(Clone)]
pub struct FrameTarget {
    pub name: String,
    pub texture: wgpu::Texture,
    /// Can be read back (single-sampled colour).
    pub readable: bool,
    /// The array layer (a cube face) and mip level this entry shows: 0 and 0 for the frame's
    /// own targets, which are 2-D with one level.
    pub layer: u32,
    pub mip: u32,
}

/// What a frame produced.
pub struct Frame {
    pub targets: Vec<FrameTarget>,
    /// The long-lived textures of environment lighting, one entry per cube face and level
    /// (`environment_specular_l2_+x`) and the DFG table (`dfg`): for the inspector. Empty but
    /// for `dfg` without a map.
    pub environment: Vec<FrameTarget>,
    /// The shadow maps, one entry per layer (`shadow_light0_+x` for a point light's faces,
    /// `shadow_light1` for a spot or sun layer): linear depth in [0, 1] over each layer's range.
    /// Empty without a shadowing light.
    pub shadow_maps: Vec<FrameTarget>,
    pub report: FrameReport,
    /// Exposure multiplier (2^EV) that `scene_hdr` was scaled by.
    pub exposure: f32,
    /// The HDR target the tone mapper read: `post_hdr` when a post effect ran, else `scene_hdr`.
    pub display_hdr: String,
}

impl Frame {
    /// A target of the frame, a face and level of the baked environment, or a shadow map's
    /// layer, by name.
    pub fn target(&self, name: &str) -> Option<&FrameTarget> {
        self.inspectable().find(|t| t.name == name)
    }

    /// Everything the inspector and `--buffers` can show: the frame's targets, then the baked
    /// environment, then the shadow maps.
    pub fn inspectable(&self) -> impl Iterator<Item = &FrameTarget> {
        self.targets.iter().chain(&self.environment).chain(&self.shadow_maps)
    }
}
