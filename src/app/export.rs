//! Export reference: the bundle `kiln render --buffers` writes, at a pixel size chosen apart from
//! the window, through the same code ([`crate::export::export_frame_with_progress`]).
//!
//! The export renders with a second [`Renderer`] on the workbench's own device, on a thread of its
//! own, so the window keeps drawing; it reports progress file by file. The renderer comes back with
//! the result and is reused by the next export (it is dropped when shaders reload, so an export
//! always uses the shaders the viewport shows).

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::thread::JoinHandle;

use crate::export::{ExportError, ExportSummary};
use crate::render::{GpuContext, RenderError, Renderer};
use crate::scene::Scene;
use crate::shaders::ShaderLibrary;

/// What to export.
#[derive(Debug, Clone)]
pub struct ExportRequest {
    /// The scene as the workbench shows it (camera included).
    pub scene: Scene,
    /// Output size, pixels; 1..=16384 each.
    pub width: u32,
    pub height: u32,
    /// Output folder.
    pub dir: PathBuf,
    /// Every intermediate target as buffers/<name>.exr, like `kiln render --buffers`.
    pub all_buffers: bool,
}

/// How far an export has come: files written of files in all (0 of 0 while rendering).
#[derive(Debug, Default)]
pub struct Progress {
    pub written: AtomicUsize,
    pub total: AtomicUsize,
}

#[derive(Debug, thiserror::Error)]
pub enum ExportJobError {
    #[error("{0}×{1} is outside 1..=16384 pixels")]
    Size(u32, u32),
    #[error(transparent)]
    Render(#[from] RenderError),
    #[error(transparent)]
    Export(#[from] ExportError),
    #[error("the export thread panicked (see the crash report named on stderr)")]
    Panicked,
    #[error("the export's result was already taken")]
    Taken,
}

/// The export's result, and its renderer for the next export (none if it could not be built).
pub type Outcome = (Result<ExportSummary, ExportJobError>, Option<Renderer>);

pub struct ExportJob {
    pub request_dir: PathBuf,
    pub size: (u32, u32),
    pub progress: Arc<Progress>,
    pub started: std::time::Instant,
    handle: Option<JoinHandle<Outcome>>,
}

/// Starts an export on its own thread. `renderer` is a previous export's renderer, if any;
/// otherwise one is built on `ctx` with `shaders`.
pub fn start(
    request: ExportRequest,
    ctx: GpuContext,
    shaders: ShaderLibrary,
    renderer: Option<Renderer>,
    on_progress: impl Fn() + Send + 'static,
) -> ExportJob {
    let progress = Arc::new(Progress::default());
    let shared = progress.clone();
    let dir = request.dir.clone();
    let size = (request.width, request.height);
    let handle = std::thread::Builder::new()
        .name("kiln export".into())
        .spawn(move || {
            let mut renderer = match renderer {
                Some(r) => r,
                None => match Renderer::new(ctx, shaders) {
                    Ok(r) => r,
                    Err(e) => return (Err(e.into()), None),
                },
            };
            let result = run(&mut renderer, &request, &shared, &on_progress);
            (result, Some(renderer))
        })
        .expect("spawn the export thread");
    ExportJob { request_dir: dir, size, progress, started: std::time::Instant::now(), handle: Some(handle) }
}

fn run(
    renderer: &mut Renderer,
    request: &ExportRequest,
    progress: &Progress,
    on_progress: &dyn Fn(),
) -> Result<ExportSummary, ExportJobError> {
    let (w, h) = (request.width, request.height);
    if !(1..=16384).contains(&w) || !(1..=16384).contains(&h) {
        return Err(ExportJobError::Size(w, h));
    }
    let frame = renderer.render(&request.scene, w, h)?;
    Ok(crate::export::export_frame_with_progress(
        renderer,
        &request.scene,
        &frame,
        &request.dir,
        request.all_buffers,
        &mut |written, total| {
            progress.total.store(total, Ordering::Relaxed);
            progress.written.store(written, Ordering::Relaxed);
            on_progress();
        },
    )?)
}

impl ExportJob {
    /// Fraction done, 0..=1 (0 while the frame renders).
    pub fn fraction(&self) -> f32 {
        let total = self.progress.total.load(Ordering::Relaxed);
        if total == 0 { 0.0 } else { self.progress.written.load(Ordering::Relaxed) as f32 / total as f32 }
    }

    pub fn is_finished(&self) -> bool {
        self.handle.as_ref().is_none_or(|h| h.is_finished())
    }

    /// The result once finished, with the renderer to reuse; `None` while running.
    pub fn take_result(&mut self) -> Option<Outcome> {
        if !self.is_finished() {
            return None;
        }
        let handle = self.handle.take()?;
        Some(handle.join().unwrap_or_else(|_| (Err(ExportJobError::Panicked), None)))
    }

    /// Blocks until the export is done (tests, and closing the window mid-export).
    pub fn wait(mut self) -> Outcome {
        match self.handle.take() {
            Some(h) => h.join().unwrap_or_else(|_| (Err(ExportJobError::Panicked), None)),
            None => (Err(ExportJobError::Taken), None),
        }
    }
}
