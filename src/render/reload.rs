//! Hot reload: changed files in, rebuilt pipelines and dropped caches out. Shaders go to the
//! renderer's [`PipelineCache`](crate::render::pipelines::PipelineCache), which rebuilds exactly
//! the pipelines whose composed module changed and keeps the last good ones of whatever fails;
//! every other file's GPU copies are forgotten.

use std::path::PathBuf;
use std::time::Instant;

use crate::render::{FileChanges, ReloadReport, Renderer, StaleShader, ms_since};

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

    /// Rebuilds the pipelines whose modules are composed from one of `changed` (file names,
    /// such as `brdf.wgsl`), through imports transitively, and whose composed text changed;
    /// `None` composes every module again. An untouched pipeline stays, so the driver compiles
    /// nothing new for it. A stale module is always retried: the file that broke it may not
    /// compose far enough to show its imports.
    pub fn reload_shaders_for(&mut self, changed: Option<&[String]>) -> ReloadReport {
        let start = Instant::now();
        let reloaded = self.pipelines.reload(&self.ctx.device, &self.shaders, changed);
        let mut report = ReloadReport {
            validate_ms: reloaded.validate_ms,
            pipelines_ms: reloaded.pipelines_ms,
            ..Default::default()
        };
        for (owner, outcome) in reloaded.outcomes {
            match outcome {
                Ok(()) => report.rebuilt.push(owner.to_string()),
                Err(message) => report.failed.push(StaleShader { pass: owner.to_string(), message }),
            }
        }
        report.ms = ms_since(start);
        report
    }

    /// Every pipeline the renderer holds (a reload replaces pipelines; it adds none).
    pub fn pipeline_count(&self) -> usize {
        self.pipelines.len()
    }

    /// Passes and tools running on their last good pipelines because their shader failed to
    /// rebuild.
    pub fn stale_shaders(&self) -> Vec<StaleShader> {
        self.pipelines.stale().into_iter().map(|(owner, message)| StaleShader { pass: owner.into(), message }).collect()
    }
}
