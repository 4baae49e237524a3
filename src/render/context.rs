//! The GPU device: headless creation, adapter choice and capabilities.

use std::sync::{Arc, Mutex};

use crate::render::adapters;
use crate::render::plan::TargetFormats;

/// A device and queue, with what the adapter can do.
#[derive(Clone)]
pub struct GpuContext {
    pub adapter: Arc<wgpu::Adapter>,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub adapter_info: wgpu::AdapterInfo,
    /// Timestamp queries are available, so passes can be timed on the GPU.
    pub timestamps: bool,
    /// Set by the device-lost callback: why the device is gone (a driver reset, an unplugged
    /// GPU, `Device::destroy`). Nothing made on the device works after it.
    lost: Arc<Mutex<Option<String>>>,
    /// The last error wgpu raised outside any error scope.
    uncaptured: Arc<Mutex<Option<String>>>,
    /// What the plan's device-dependent targets are stored as on this device.
    target_formats: TargetFormats,
}

#[derive(Debug, thiserror::Error)]
pub enum ContextError {
    #[error(
        "no GPU adapter found{filter}. Kiln needs a Vulkan, Metal, DX12 or GL driver. On a Linux machine without a GPU, \
         install Mesa's software Vulkan driver (lavapipe): `apt-get install mesa-vulkan-drivers`. \
         WGPU_BACKEND chooses the API and WGPU_ADAPTER_NAME an adapter by name ({source})"
    )]
    NoAdapter { filter: String, source: wgpu::RequestAdapterError },
    #[error("the adapter `{adapter}` refused to create a device: {source}")]
    Device { adapter: String, source: wgpu::RequestDeviceError },
}

/// Filters cube maps across their faces on desktop GL, as WebGPU, Vulkan, Metal, D3D and GLES 3
/// always do: desktop GL filters each face alone unless told, and wgpu does not tell it, which
/// leaves a seam along every face edge of a blurred environment (an edge texel's bilinear
/// footprint is clamped to its face instead of reaching into the next one).
// wgpu builds its GL backend on Windows and on Linux-like systems (on Apple systems only with
// ANGLE, which Kiln does not ask for).
#[cfg(any(windows, all(unix, not(any(target_os = "macos", target_os = "ios")))))]
fn enable_seamless_cube_maps(device: &wgpu::Device) {
    use glow::HasContext;
    // SAFETY: the GL context is locked for the call, and enabling a capability touches no
    // object wgpu tracks.
    unsafe {
        if let Some(hal) = device.as_hal::<wgpu::hal::api::Gles>() {
            let gl = hal.context().lock();
            if !gl.version().is_embedded {
                gl.enable(glow::TEXTURE_CUBE_MAP_SEAMLESS);
            }
        }
    }
}

#[cfg(not(any(windows, all(unix, not(any(target_os = "macos", target_os = "ios"))))))]
fn enable_seamless_cube_maps(_device: &wgpu::Device) {}

impl GpuContext {
    /// A device with no window. `WGPU_BACKEND` and `WGPU_ADAPTER_NAME` choose the adapter.
    pub fn new_headless() -> Result<Self, ContextError> {
        // Without WGPU_BACKEND, try the primary APIs first and GL only when none answers: probing
        // GL on a machine without a GL driver prints loud but harmless EGL errors.
        let explicit = wgpu::Backends::from_env();
        let tries = match explicit {
            Some(b) => vec![b],
            None => vec![wgpu::Backends::PRIMARY, wgpu::Backends::all()],
        };
        Self::first_of(&tries)
    }

    /// A device with no window on one of `backends` (the backend parity test asks for each in
    /// turn); `WGPU_ADAPTER_NAME` still chooses among its adapters.
    pub fn new_headless_on(backends: wgpu::Backends) -> Result<Self, ContextError> {
        Self::first_of(&[backends])
    }

    fn first_of(tries: &[wgpu::Backends]) -> Result<Self, ContextError> {
        let mut last_error = None;
        for &backends in tries {
            let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
            desc.backends = backends;
            let instance = wgpu::Instance::new(desc);
            match pollster::block_on(wgpu::util::initialize_adapter_from_env_or_default(&instance, None)) {
                Ok(adapter) => return Self::from_adapter(adapter),
                Err(e) => last_error = Some(e),
            }
        }
        let mut filter = Vec::new();
        for var in ["WGPU_BACKEND", "WGPU_ADAPTER_NAME"] {
            if let Ok(v) = std::env::var(var) {
                filter.push(format!("{var}={v}"));
            }
        }
        let filter = if filter.is_empty() { String::new() } else { format!(" matching {}", filter.join(", ")) };
        Err(ContextError::NoAdapter { filter, source: last_error.expect("at least one attempt") })
    }

    pub fn from_adapter(adapter: wgpu::Adapter) -> Result<Self, ContextError> {
        let adapter_info = adapter.get_info();
        let features = adapters::device_features(&adapter);
        let desc = wgpu::DeviceDescriptor {
            label: Some("kiln"),
            required_features: features,
            required_limits: crate::render::bindings::required_limits(&adapter.limits()),
            ..Default::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&desc))
            .map_err(|source| ContextError::Device { adapter: adapter_info.name.clone(), source })?;
        Ok(Self::from_parts(Arc::new(adapter), device, queue))
    }

    /// Wraps a device made elsewhere (eframe's), so the workbench renders on the window's device.
    pub fn from_parts(adapter: Arc<wgpu::Adapter>, device: wgpu::Device, queue: wgpu::Queue) -> Self {
        // A wgpu error without an error scope panics by default; Kiln reports errors instead.
        let uncaptured = Arc::new(Mutex::new(None));
        let slot = uncaptured.clone();
        device.on_uncaptured_error(Arc::new(move |e| {
            log::error!("wgpu: {e}");
            if let Ok(mut s) = slot.lock() {
                *s = Some(e.to_string());
            }
        }));
        let lost = Arc::new(Mutex::new(None));
        let slot = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            let why = match reason {
                wgpu::DeviceLostReason::Destroyed => "the device was destroyed".to_string(),
                wgpu::DeviceLostReason::Unknown if message.is_empty() => "the driver lost the device".to_string(),
                wgpu::DeviceLostReason::Unknown => message.clone(),
            };
            log::error!("wgpu: device lost: {why}");
            if let Ok(mut s) = slot.lock() {
                *s = Some(why);
            }
        });
        let adapter_info = adapter.get_info();
        if adapter_info.backend == wgpu::Backend::Gl {
            enable_seamless_cube_maps(&device);
        }
        let timestamps = device.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        let target_formats = adapters::target_formats(&adapter, device.features());
        GpuContext { adapter, device, queue, adapter_info, timestamps, lost, uncaptured, target_formats }
    }

    /// Why the device was lost, once it has been. Polls the device (without waiting), which is
    /// where wgpu runs the device-lost callback.
    pub fn lost_reason(&self) -> Option<String> {
        if let Some(reason) = self.lost.lock().ok().and_then(|s| s.clone()) {
            return Some(reason);
        }
        let _ = self.device.poll(wgpu::PollType::Poll);
        self.lost.lock().ok().and_then(|s| s.clone())
    }

    /// The last error wgpu raised outside an error scope, taken (so each is reported once).
    pub fn take_uncaptured_error(&self) -> Option<String> {
        self.uncaptured.lock().ok().and_then(|mut s| s.take())
    }

    /// "name (backend, device type)" for reports.
    pub fn adapter_description(&self) -> String {
        let i = &self.adapter_info;
        format!("{} ({:?}, {:?})", i.name, i.backend, i.device_type)
    }

    /// Whether a render target of `format` can be drawn with `samples` samples and resolved.
    pub fn can_multisample(&self, format: wgpu::TextureFormat, samples: u32) -> bool {
        adapters::multisamples(&self.adapter, self.device.features(), format, samples)
    }

    /// The target formats this device takes ([`TargetFormats`]), chosen when it was made.
    pub fn target_formats(&self) -> TargetFormats {
        self.target_formats
    }

    /// Whether the adapter renders into `format` (wgpu's GL backend on Mesa renders into no
    /// 32-bit float target).
    pub fn can_render(&self, format: wgpu::TextureFormat) -> bool {
        adapters::renders(&self.adapter, format)
    }

    /// Whether a render target of `format` can be blended into.
    pub fn can_blend(&self, format: wgpu::TextureFormat) -> bool {
        adapters::blends(&self.adapter, self.device.features(), format)
    }

    /// Whether the adapter filters anisotropically (else `render.anisotropy` is clamped to 1).
    pub fn anisotropic_filtering(&self) -> bool {
        self.adapter.get_downlevel_capabilities().flags.contains(wgpu::DownlevelFlags::ANISOTROPIC_FILTERING)
    }

    /// Blocks until all submitted work is done.
    pub fn wait_idle(&self) {
        let _ = self.device.poll(wgpu::PollType::wait_indefinitely());
    }
}
