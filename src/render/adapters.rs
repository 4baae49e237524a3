//! What each adapter offers Kiln and what Kiln refuses or substitutes there, from the adapter
//! alone (no device is made): `kiln info` lists every adapter this way, and `report.json` names
//! the refusals of the one a render ran on.

use serde::Serialize;

use crate::render::plan::TargetFormats;

/// Features Kiln uses when the adapter has them.
pub fn optional_features() -> wgpu::Features {
    wgpu::Features::TIMESTAMP_QUERY
        | wgpu::Features::FLOAT32_FILTERABLE
        // Blending (glTF BLEND materials) into an Rgba32Float lighting target.
        | wgpu::Features::FLOAT32_BLENDABLE
        // Multisampling an Rgba32Float lighting target is an adapter-specific capability.
        | wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES
}

/// One adapter as `kiln info` shows it.
#[derive(Debug, Clone, Serialize)]
pub struct AdapterReport {
    pub name: String,
    pub backend: String,
    pub device_type: String,
    pub driver: String,
    /// The optional features Kiln asks for that this adapter has.
    pub features: Vec<String>,
    /// The optional features Kiln asks for that it lacks.
    pub missing_features: Vec<String>,
    /// The limits a frame depends on, by wgpu's names.
    pub limits: Vec<(String, u64)>,
    /// What Kiln refuses or does otherwise on this adapter, each with why.
    pub refusals: Vec<String>,
}

/// The features a device made on `adapter` gets: those of [`optional_features`] it has.
pub fn device_features(adapter: &wgpu::Adapter) -> wgpu::Features {
    adapter.features() & optional_features()
}

/// What `format` can do on `adapter` for a device with `features`: the adapter's own answer
/// where the device may use it, else what WebGPU guarantees.
fn format_flags(
    adapter: &wgpu::Adapter,
    features: wgpu::Features,
    format: wgpu::TextureFormat,
) -> wgpu::TextureFormatFeatureFlags {
    if features.contains(wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES) {
        adapter.get_texture_format_features(format).flags
    } else {
        format.guaranteed_format_features(features).flags
    }
}

/// Whether `adapter` renders into `format`.
pub fn renders(adapter: &wgpu::Adapter, format: wgpu::TextureFormat) -> bool {
    adapter.get_texture_format_features(format).allowed_usages.contains(wgpu::TextureUsages::RENDER_ATTACHMENT)
}

/// Whether a target of `format` can be drawn with `samples` samples and resolved.
pub fn multisamples(
    adapter: &wgpu::Adapter,
    features: wgpu::Features,
    format: wgpu::TextureFormat,
    samples: u32,
) -> bool {
    let flags = format_flags(adapter, features, format);
    flags.sample_count_supported(samples) && flags.contains(wgpu::TextureFormatFeatureFlags::MULTISAMPLE_RESOLVE)
}

/// Whether a target of `format` can be blended into.
pub fn blends(adapter: &wgpu::Adapter, features: wgpu::Features, format: wgpu::TextureFormat) -> bool {
    use wgpu::TextureFormat::{R32Float, Rg32Float, Rgba32Float};
    let float32 = matches!(format, R32Float | Rg32Float | Rgba32Float);
    format_flags(adapter, features, format).contains(wgpu::TextureFormatFeatureFlags::BLENDABLE)
        && (!float32 || features.contains(wgpu::Features::FLOAT32_BLENDABLE))
}

/// The plan's device-dependent formats ([`TargetFormats`]): `view_depth` is R32Float where it
/// can be rendered into and filtered (user passes sample their inputs filtered), else R16Float.
pub fn target_formats(adapter: &wgpu::Adapter, features: wgpu::Features) -> TargetFormats {
    use wgpu::TextureFormat::{R16Float, R32Float};
    let filters = features.contains(wgpu::Features::FLOAT32_FILTERABLE)
        && format_flags(adapter, features, R32Float).contains(wgpu::TextureFormatFeatureFlags::FILTERABLE);
    TargetFormats { view_depth: if renders(adapter, R32Float) && filters { R32Float } else { R16Float } }
}

/// What Kiln refuses or substitutes on `adapter`, each with why and what to use instead; the
/// same checks the renderer makes before a frame ([`crate::render::Renderer`]'s refusals and
/// `GpuContext::target_formats`).
pub fn refusals(adapter: &wgpu::Adapter) -> Vec<String> {
    use wgpu::TextureFormat::{R32Float, Rgba16Float, Rgba32Float};
    let features = device_features(adapter);
    let mut out = Vec::new();
    if !renders(adapter, Rgba32Float) {
        out.push(
            "render.hdr_format = \"rgba32_float\" is refused: the adapter renders into no Rgba32Float target; \
             use rgba16_float"
                .to_string(),
        );
    } else {
        if !multisamples(adapter, features, Rgba32Float, 4) {
            out.push("render.msaa > 1 with rgba32_float is refused: Rgba32Float does not multisample here".into());
        }
        if !blends(adapter, features, Rgba32Float) {
            out.push("BLEND materials with rgba32_float are refused: Rgba32Float does not blend here".into());
        }
    }
    if !multisamples(adapter, features, Rgba16Float, 4) {
        out.push("render.msaa = 4 is refused: Rgba16Float does not multisample 4× here".into());
    }
    if target_formats(adapter, features).view_depth != R32Float {
        out.push(
            "view_depth is R16Float instead of R32Float (1 part in 2048): R32Float cannot be rendered into and filtered here"
                .into(),
        );
    }
    if !features.contains(wgpu::Features::TIMESTAMP_QUERY) {
        out.push("passes are timed on the CPU only: no timestamp queries".into());
    }
    if !adapter.get_downlevel_capabilities().flags.contains(wgpu::DownlevelFlags::ANISOTROPIC_FILTERING) {
        out.push("render.anisotropy is clamped to 1: no anisotropic filtering".into());
    }
    out
}

/// `adapter` as `kiln info` shows it.
pub fn describe(adapter: &wgpu::Adapter) -> AdapterReport {
    let info = adapter.get_info();
    let l = adapter.limits();
    let wanted = optional_features();
    let names = |f: wgpu::Features| f.iter_names().map(|(n, _)| n.to_string()).collect::<Vec<_>>();
    AdapterReport {
        name: info.name.clone(),
        backend: format!("{:?}", info.backend),
        device_type: format!("{:?}", info.device_type),
        driver: format!("{} {}", info.driver, info.driver_info).trim().to_string(),
        features: names(adapter.features() & wanted),
        missing_features: names(wanted - adapter.features()),
        limits: vec![
            ("max_texture_dimension_2d".into(), l.max_texture_dimension_2d as u64),
            ("max_sampled_textures_per_shader_stage".into(), l.max_sampled_textures_per_shader_stage as u64),
            ("max_samplers_per_shader_stage".into(), l.max_samplers_per_shader_stage as u64),
            ("max_bind_groups".into(), l.max_bind_groups as u64),
            ("max_buffer_size".into(), l.max_buffer_size),
        ],
        refusals: refusals(adapter),
    }
}

/// Every adapter wgpu finds on every backend (`WGPU_BACKEND` narrows them).
pub fn all() -> Vec<AdapterReport> {
    let backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all());
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    desc.backends = backends;
    let instance = wgpu::Instance::new(desc);
    pollster::block_on(instance.enumerate_adapters(backends)).iter().map(describe).collect()
}

impl std::fmt::Display for AdapterReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let AdapterReport { name, backend, device_type, driver, features, missing_features, limits, refusals } = self;
        writeln!(f, "{name} ({backend}, {device_type}) {driver}")?;
        writeln!(f, "  features Kiln uses: {}", if features.is_empty() { "none".into() } else { features.join(", ") })?;
        if !missing_features.is_empty() {
            writeln!(f, "  missing: {}", missing_features.join(", "))?;
        }
        for (limit, value) in limits {
            writeln!(f, "  {limit}: {value}")?;
        }
        if refusals.is_empty() {
            writeln!(f, "  refuses nothing")?;
        }
        for r in refusals {
            writeln!(f, "  - {r}")?;
        }
        Ok(())
    }
}
