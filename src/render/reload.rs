//! Hot reload: changed files in, rebuilt passes and dropped caches out. One loop over the passes
//! of the frame (and the inspector), each rebuilt inside a wgpu error scope and swapped in only
//! when its shader validates and its pipelines are created cleanly; otherwise it keeps rendering
//! with its last good pipelines and is marked stale until a later reload succeeds.

use std::path::PathBuf;
use std::time::Instant;

use crate::render::pass::PassGpu;
use crate::render::tools::inspect::InspectPass;
use crate::render::{FileChanges, ReloadReport, Renderer, StaleShader, ms_since};
use crate::shaders::ShaderError;

/// The inspector is no pass of the frame, but it reloads like one.
const INSPECT: &str = "inspect";
/// Nor are the environment's baking and its DFG table, each rebuilt and re-run on the next frame
/// when its own shader changes (the table follows the BRDF; the bake only ggx.wgsl).
const ENVIRONMENT: &str = "environment";
const ENVIRONMENT_SHADER: &str = "environment.wgsl";
const DFG: &str = "dfg";
const DFG_SHADER: &str = "dfg.wgsl";

/// Builds inside a validation error scope: a failure of naga or of wgpu is an `Err`.
fn attempt<T>(device: &wgpu::Device, build: impl FnOnce() -> Result<T, ShaderError>) -> Result<T, String> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let built = build();
    let gpu = pollster::block_on(scope.pop());
    match (built, gpu) {
        (Ok(v), None) => Ok(v),
        (Err(e), _) => Err(e.to_string()),
        (Ok(_), Some(e)) => Err(e.to_string()),
    }
}

impl Renderer {
    /// The one entry point for changed files: `.wgsl` files rebuild the passes that import them,
    /// and every other file's cached GPU copies (maps, meshes, models) are dropped. The caller
    /// reloads its scene when [`FileChanges::scene_needs_reload`] says so.
    pub fn apply_file_changes(&mut self, changed: &[PathBuf]) -> FileChanges {
        let is_shader = |p: &PathBuf| p.extension().is_some_and(|e| e == "wgsl");
        let in_library = |p: &PathBuf| self.is_library_shader(p);
        let shader_names: Vec<String> = changed
            .iter()
            .filter(|p| is_shader(p) && in_library(p))
            .filter_map(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned())
            .collect();
        let user_shaders: Vec<PathBuf> = changed.iter().filter(|p| is_shader(p) && !in_library(p)).cloned().collect();
        let shaders = (!shader_names.is_empty()).then(|| self.reload_shaders_for(Some(&shader_names)));
        let assets: Vec<PathBuf> = changed.iter().filter(|p| !is_shader(p)).cloned().collect();
        for p in &assets {
            self.scene_gpu.invalidate_file(p);
            self.environment.invalidate_file(p);
        }
        FileChanges { shaders, assets, user_shaders }
    }

    /// Whether `path` is a shader of the library the passes are built from: a `.wgsl` file of
    /// the library's folder (or, with the embedded library, one of its names). Any other `.wgsl`
    /// file is a user's.
    pub fn is_library_shader(&self, path: &std::path::Path) -> bool {
        if path.extension().is_none_or(|e| e != "wgsl") {
            return false;
        }
        let root = self.shaders.root().map(|r| std::path::absolute(r).unwrap_or_else(|_| r.to_path_buf()));
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        match (&root, path.parent()) {
            (Some(root), Some(dir)) => std::path::absolute(dir).is_ok_and(|d| d == *root),
            _ => crate::shaders::EMBEDDED.iter().any(|(n, _)| *n == name),
        }
    }

    /// Re-reads every shader and rebuilds every pass.
    pub fn reload_shaders(&mut self) -> ReloadReport {
        self.reload_shaders_for(None)
    }

    /// Rebuilds the passes whose shaders are composed from one of `changed` (file names, such as
    /// `brdf.wgsl`), through imports transitively; `None` rebuilds every pass. An untouched pass
    /// keeps its pipelines, so the driver compiles nothing new for it. A stale pass is always
    /// retried: the file that broke it may not compose far enough to show its imports.
    pub fn reload_shaders_for(&mut self, changed: Option<&[String]>) -> ReloadReport {
        let start = Instant::now();
        let shaders = self.shaders.clone();
        let affected = |pass: &str, shader: &str, stale: &[StaleShader]| {
            stale.iter().any(|s| s.pass == pass)
                || changed.is_none_or(|files| {
                    let own = shaders.files_of(shader);
                    files.iter().any(|f| own.contains(f))
                })
        };
        let frame = self.frame_passes;
        let passes: Vec<usize> =
            (0..frame.len()).filter(|&i| affected(frame[i].name(), frame[i].shader, &self.stale)).collect();
        let inspect = affected(INSPECT, InspectPass::SHADER, &self.stale);
        let environment = affected(ENVIRONMENT, ENVIRONMENT_SHADER, &self.stale);
        let dfg = affected(DFG, DFG_SHADER, &self.stale);
        let mut report = ReloadReport::default();
        let validate_start = Instant::now();
        for &i in &passes {
            let _ = shaders.check(frame[i].shader);
        }
        if inspect {
            let _ = shaders.check(InspectPass::SHADER);
        }
        if environment {
            let _ = shaders.check(ENVIRONMENT_SHADER);
        }
        if dfg {
            let _ = shaders.check(DFG_SHADER);
        }
        report.validate_ms = ms_since(validate_start);

        let pipelines_start = Instant::now();
        let device = self.ctx.device.clone();
        let gpu = PassGpu { device: &device, shaders: &shaders, frame_layout: &self.scene_gpu.frame_layout };
        let mut outcomes: Vec<(&'static str, Result<(), String>)> = Vec::new();
        for i in passes {
            let rebuilt = attempt(&device, || self.passes[i].rebuilt(&gpu));
            outcomes.push((frame[i].name(), rebuilt.map(|p| self.passes[i] = p)));
        }
        if inspect {
            let rebuilt = attempt(&device, || InspectPass::new(&device, &shaders));
            outcomes.push((INSPECT, rebuilt.map(|p| self.inspect = p)));
        }
        if environment {
            let rebuilt = attempt(&device, || self.environment.rebuilt_bake(&device, &shaders));
            outcomes.push((ENVIRONMENT, rebuilt.map(|e| self.environment = e)));
        }
        if dfg {
            let rebuilt = attempt(&device, || self.environment.rebuilt_dfg(&device, &shaders));
            outcomes.push((DFG, rebuilt.map(|e| self.environment = e)));
        }
        for (pass, outcome) in outcomes {
            self.stale.retain(|s| s.pass != pass);
            match outcome {
                Ok(()) => report.rebuilt.push(pass.to_string()),
                Err(message) => {
                    let s = StaleShader { pass: pass.to_string(), message };
                    self.stale.push(s.clone());
                    report.failed.push(s);
                }
            }
        }
        report.pipelines_ms = ms_since(pipelines_start);
        report.ms = ms_since(start);
        report
    }

    /// Passes running on their last good pipelines because their shader failed to rebuild.
    pub fn stale_shaders(&self) -> &[StaleShader] {
        &self.stale
    }
}
