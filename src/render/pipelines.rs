//! One cache for the render pipelines of every pass and tool of the renderer.
//!
//! A pass asks for a shader module ([`PipelineCache::library`], or [`PipelineCache::composed`]
//! for a user material, or [`PipelineCache::fixed`] for a user post shader the scene composed)
//! and then for pipelines made from it ([`PipelineCache::render`]), each under a variant key
//! of the pass's choosing that must capture everything its recipe depends on. Pipelines are
//! stored by the hash of the composed module's text and the variant key; a pass keeps only the
//! [`PipelineId`] it was handed and looks the pipeline up when it records.
//!
//! A reload ([`PipelineCache::reload`]) composes again every module that includes a changed
//! file (or is stale), and rebuilds exactly the pipelines of the modules whose composed text
//! changed, all of one module inside one wgpu error scope. A module that fails to compose or
//! to build keeps its last good pipelines and is marked stale until a later reload succeeds, so
//! nothing ever renders from half a reload. Whoever rebuilt or failed is reported by owner (a
//! pass's name, or a tool's: `inspect`, `environment`, `dfg`).

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Instant;

use crate::render::gpu_util::{in_error_scopes, shader_module};
use crate::shaders::{ShaderError, ShaderLibrary, ValidatedShader, content_hash};

/// Who builds a pipeline and answers for it in reload reports.
pub type Owner = &'static str;

/// How a module's text is made from the shader library, again at each reload that touches it.
pub type Compose = Arc<dyn Fn(&ShaderLibrary) -> Result<ValidatedShader, ShaderError> + Send + Sync>;

/// How one pipeline is made from its module: kept, so that a reload makes it again from the
/// new module.
type Recipe = Arc<dyn Fn(&wgpu::Device, &wgpu::ShaderModule) -> wgpu::RenderPipeline + Send + Sync>;

#[derive(Debug, Clone, thiserror::Error)]
pub enum PipelineError {
    #[error(transparent)]
    Shader(#[from] ShaderError),
    #[error("{owner}: the GPU refused {what}: {message}")]
    Gpu { owner: Owner, what: &'static str, message: String },
    #[error("{owner}: a pipeline was recorded before it was built")]
    Unbuilt { owner: Owner },
}

/// A module of the cache; stays valid across reloads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ModuleId(u32);

/// One pipeline: a module and the variant it was built under; stays valid across reloads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PipelineId {
    module: ModuleId,
    variant: u64,
}

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
struct ModuleKey {
    owner: Owner,
    shader: String,
    defines: Vec<String>,
}

struct Module {
    key: ModuleKey,
    /// `None` for text composed elsewhere ([`PipelineCache::fixed`]): never composed again here.
    compose: Option<Compose>,
    /// The user content it was made from (a user shader's hash), for [`PipelineCache::retain_tagged`].
    tag: Option<u64>,
    /// The files its text is composed from.
    files: Vec<String>,
    /// The hash of its composed text: the first half of its pipelines' keys.
    hash: u64,
    gpu: wgpu::ShaderModule,
    /// Every variant built from it, by variant hash, with its recipe.
    recipes: Vec<(u64, Recipe)>,
    /// Why the last reload of it failed; it keeps its last good pipelines meanwhile.
    stale: Option<String>,
}

#[derive(Default)]
struct Inner {
    ids: HashMap<ModuleKey, ModuleId>,
    modules: HashMap<ModuleId, Module>,
    next_id: u32,
    /// By (composed module hash, variant hash).
    pipelines: HashMap<(u64, u64), wgpu::RenderPipeline>,
    /// Report order: the order owners were registered or first built something.
    owners: Vec<Owner>,
}

/// What one reload did, by owner, in the order the owners were registered.
#[derive(Debug, Default)]
pub struct Reloaded {
    pub outcomes: Vec<(Owner, Result<(), String>)>,
    /// Composing and validating the modules with naga.
    pub validate_ms: f64,
    /// Making the new wgpu modules and their pipelines.
    pub pipelines_ms: f64,
}

/// Shared by the passes through `&`: the frame's inputs hand it to every pass, which may
/// build a variant while it prepares.
#[derive(Default)]
pub struct PipelineCache {
    inner: Mutex<Inner>,
}

fn variant_hash(owner: Owner, variant: &impl Hash) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    owner.hash(&mut h);
    variant.hash(&mut h);
    h.finish()
}

/// Builds inside error scopes ([`in_error_scopes`]): what wgpu refused is an `Err`.
fn scoped<T>(device: &wgpu::Device, build: impl FnOnce() -> T) -> Result<T, String> {
    match in_error_scopes(device, build) {
        (built, None) => Ok(built),
        (_, Some(e)) => Err(e.to_string()),
    }
}

impl PipelineCache {
    pub fn new() -> Self {
        Self::default()
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        // A panic while holding the lock leaves the maps consistent: every insert is one step.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Puts `owner` next in the report order (the renderer registers the frame's passes, then
    /// its tools).
    pub fn register(&self, owner: Owner) {
        let mut inner = self.lock();
        if !inner.owners.contains(&owner) {
            inner.owners.push(owner);
        }
    }

    /// The module of library shader `shader` composed under `defines`, made on first use.
    pub fn library(
        &self,
        device: &wgpu::Device,
        shaders: &ShaderLibrary,
        owner: Owner,
        shader: &str,
        defines: &[&str],
    ) -> Result<ModuleId, PipelineError> {
        let (name, defs): (String, Vec<String>) = (shader.into(), defines.iter().map(|d| d.to_string()).collect());
        let compose: Compose = Arc::new(move |lib: &ShaderLibrary| {
            let d: Vec<&str> = defs.iter().map(String::as_str).collect();
            lib.load(&name, &d)
        });
        self.composed(device, shaders, owner, shader, defines, None, compose)
    }

    /// A module whose text `compose` makes from the library (a user material around Kiln's
    /// host shader), keyed by `shader` (which names its content) and `defines`; `tag` names
    /// the user content for [`Self::retain_tagged`].
    #[allow(clippy::too_many_arguments)]
    pub fn composed(
        &self,
        device: &wgpu::Device,
        shaders: &ShaderLibrary,
        owner: Owner,
        shader: &str,
        defines: &[&str],
        tag: Option<u64>,
        compose: Compose,
    ) -> Result<ModuleId, PipelineError> {
        let key = ModuleKey { owner, shader: shader.into(), defines: defines.iter().map(|d| d.to_string()).collect() };
        if let Some(id) = self.lock().ids.get(&key) {
            return Ok(*id);
        }
        let validated = compose(shaders)?;
        let ValidatedShader { composed, .. } = validated;
        self.insert(device, key, Some(compose), tag, composed.files, &composed.text)
    }

    /// A module of text composed elsewhere (a user post shader, which the scene composes with
    /// Kiln's prelude), keyed by `label` and the text's hash, and tagged `tag` for
    /// [`Self::retain_tagged`]; never composed again here: the scene reads the file again and
    /// hands over new text.
    pub fn fixed(
        &self,
        device: &wgpu::Device,
        owner: Owner,
        label: &str,
        text: &str,
        tag: u64,
    ) -> Result<ModuleId, PipelineError> {
        let hash = content_hash(text.as_bytes());
        let key = ModuleKey { owner, shader: format!("{label} #{hash:016x}"), defines: Vec::new() };
        if let Some(id) = self.lock().ids.get(&key) {
            return Ok(*id);
        }
        self.insert(device, key, None, Some(tag), Vec::new(), text)
    }

    fn insert(
        &self,
        device: &wgpu::Device,
        key: ModuleKey,
        compose: Option<Compose>,
        tag: Option<u64>,
        files: Vec<String>,
        text: &str,
    ) -> Result<ModuleId, PipelineError> {
        let owner = key.owner;
        let gpu = scoped(device, || shader_module(device, &key.shader, text))
            .map_err(|message| PipelineError::Gpu { owner, what: "its shader module", message })?;
        let mut inner = self.lock();
        if !inner.owners.contains(&owner) {
            inner.owners.push(owner);
        }
        let id = ModuleId(inner.next_id);
        inner.next_id += 1;
        let hash = content_hash(text.as_bytes());
        inner.ids.insert(key.clone(), id);
        inner.modules.insert(id, Module { key, compose, tag, files, hash, gpu, recipes: Vec::new(), stale: None });
        Ok(id)
    }

    /// The pipeline `recipe` makes from module `module` under `variant`, made on first use
    /// inside an error scope. `variant` must capture everything the recipe depends on (entry
    /// point, formats, constants, layouts' shapes): two calls with the same key get the same
    /// pipeline. The recipe runs with the cache locked, so it must not call the cache.
    pub fn render(
        &self,
        device: &wgpu::Device,
        module: ModuleId,
        variant: impl Hash,
        recipe: impl Fn(&wgpu::Device, &wgpu::ShaderModule) -> wgpu::RenderPipeline + Send + Sync + 'static,
    ) -> Result<PipelineId, PipelineError> {
        let mut inner = self.lock();
        let Some(m) = inner.modules.get(&module) else {
            return Err(PipelineError::Unbuilt { owner: "an unknown pass" });
        };
        let (owner, hash) = (m.key.owner, m.hash);
        let variant = variant_hash(owner, &variant);
        let id = PipelineId { module, variant };
        if inner.pipelines.contains_key(&(hash, variant)) {
            // Built by another module of the same text: this one needs the recipe too, to
            // rebuild it when its own text changes.
            let m = inner.modules.get_mut(&module).expect("looked up above");
            if !m.recipes.iter().any(|(v, _)| *v == variant) {
                m.recipes.push((variant, Arc::new(recipe)));
            }
            return Ok(id);
        }
        let gpu = m.gpu.clone();
        let pipeline = scoped(device, || recipe(device, &gpu)).map_err(|message| PipelineError::Gpu {
            owner,
            what: "a pipeline",
            message,
        })?;
        inner.pipelines.insert((hash, variant), pipeline);
        let m = inner.modules.get_mut(&module).expect("looked up above");
        m.recipes.push((variant, Arc::new(recipe)));
        Ok(id)
    }

    /// The current pipeline of `id` (after a reload, the rebuilt one).
    pub fn get(&self, id: PipelineId) -> Result<wgpu::RenderPipeline, PipelineError> {
        let inner = self.lock();
        let m = inner.modules.get(&id.module).ok_or(PipelineError::Unbuilt { owner: "an unknown pass" })?;
        inner.pipelines.get(&(m.hash, id.variant)).cloned().ok_or(PipelineError::Unbuilt { owner: m.key.owner })
    }

    /// The hash of module `id`'s current text: what a pass that bakes with it keys its bake by,
    /// so that a reload that changes the module bakes again.
    pub fn module_hash(&self, id: ModuleId) -> u64 {
        self.lock().modules.get(&id).map_or(0, |m| m.hash)
    }

    /// Drops `owner`'s modules made from user content (`tag`) that `keep` refuses, and their
    /// pipelines: a user shader edited away leaves nothing behind.
    pub fn retain_tagged(&self, owner: Owner, keep: impl Fn(u64) -> bool) {
        let mut inner = self.lock();
        let gone: Vec<ModuleId> = inner
            .modules
            .iter()
            .filter(|(_, m)| m.key.owner == owner && m.tag.is_some_and(|t| !keep(t)))
            .map(|(id, _)| *id)
            .collect();
        for id in gone {
            let m = inner.modules.remove(&id).expect("listed above");
            inner.ids.remove(&m.key);
            for (variant, _) in &m.recipes {
                if !Self::in_use(&inner.modules, m.hash, *variant) {
                    inner.pipelines.remove(&(m.hash, *variant));
                }
            }
        }
    }

    /// Pipelines `owner` has built (the frame panel's variant count).
    pub fn variant_count(&self, owner: Owner) -> usize {
        self.lock().modules.values().filter(|m| m.key.owner == owner).map(|m| m.recipes.len()).sum()
    }

    /// Every pipeline in the cache.
    pub fn len(&self) -> usize {
        self.lock().pipelines.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Composes again every module that includes one of `changed` (file names such as
    /// `brdf.wgsl`; `None`: every module), and every stale one, and rebuilds the pipelines of
    /// each whose text changed. See the module's header.
    pub fn reload(&self, device: &wgpu::Device, shaders: &ShaderLibrary, changed: Option<&[String]>) -> Reloaded {
        let mut inner = self.lock();
        let touches = |m: &Module| {
            m.compose.is_some()
                && (m.stale.is_some() || changed.is_none_or(|files| files.iter().any(|f| m.files.contains(f))))
        };
        let mut ids: Vec<ModuleId> = inner.modules.iter().filter(|(_, m)| touches(m)).map(|(id, _)| *id).collect();
        ids.sort_by_key(|id| id.0);
        let validate_start = Instant::now();
        let composed: Vec<(ModuleId, Result<ValidatedShader, ShaderError>)> = ids
            .iter()
            .map(|id| {
                let compose = inner.modules[id].compose.clone().expect("only composed modules are touched");
                (*id, compose(shaders))
            })
            .collect();
        let validate_ms = validate_start.elapsed().as_secs_f64() * 1e3;
        let pipelines_start = Instant::now();
        let mut outcomes: Vec<(Owner, Result<(), String>)> = Vec::new();
        for (id, result) in composed {
            let outcome = Self::rebuild(&mut inner, device, id, result);
            let owner = inner.modules[&id].key.owner;
            if let Some(outcome) = outcome {
                outcomes.push((owner, outcome));
            }
        }
        let pipelines_ms = pipelines_start.elapsed().as_secs_f64() * 1e3;
        Reloaded { outcomes: Self::by_owner(&inner.owners, outcomes), validate_ms, pipelines_ms }
    }

    /// One module's reload: `None` when its text did not change and it was not stale.
    fn rebuild(
        inner: &mut Inner,
        device: &wgpu::Device,
        id: ModuleId,
        composed: Result<ValidatedShader, ShaderError>,
    ) -> Option<Result<(), String>> {
        let m = inner.modules.get_mut(&id).expect("listed by the reload");
        let shader = match composed {
            Ok(s) => s,
            Err(e) => {
                m.stale = Some(e.to_string());
                return Some(Err(e.to_string()));
            }
        };
        let hash = content_hash(shader.composed.text.as_bytes());
        if hash == m.hash {
            // The change lies outside what this module composes (another #ifdef branch), or
            // the file was put back: the pipelines it has are the right ones.
            m.files = shader.composed.files;
            return m.stale.take().map(|_| Ok(()));
        }
        let built = scoped(device, || {
            let gpu = shader_module(device, &m.key.shader, &shader.composed.text);
            let pipelines: Vec<(u64, wgpu::RenderPipeline)> =
                m.recipes.iter().map(|(variant, recipe)| (*variant, recipe(device, &gpu))).collect();
            (gpu, pipelines)
        });
        let (gpu, pipelines) = match built {
            Ok(b) => b,
            Err(message) => {
                m.stale = Some(message.clone());
                return Some(Err(message));
            }
        };
        let old = std::mem::replace(&mut m.hash, hash);
        m.gpu = gpu;
        m.files = shader.composed.files;
        m.stale = None;
        for (variant, pipeline) in pipelines {
            if !Self::in_use(&inner.modules, old, variant) {
                inner.pipelines.remove(&(old, variant));
            }
            inner.pipelines.insert((hash, variant), pipeline);
        }
        Some(Ok(()))
    }

    /// Whether a module of text `hash` still builds `variant` (two modules of one owner and
    /// the same text share their pipelines).
    fn in_use(modules: &HashMap<ModuleId, Module>, hash: u64, variant: u64) -> bool {
        modules.values().any(|m| m.hash == hash && m.recipes.iter().any(|(v, _)| *v == variant))
    }

    /// One outcome per owner (a failure of any of its modules wins), in report order.
    fn by_owner(order: &[Owner], outcomes: Vec<(Owner, Result<(), String>)>) -> Vec<(Owner, Result<(), String>)> {
        let mut merged: Vec<(Owner, Result<(), String>)> = Vec::new();
        for (owner, outcome) in outcomes {
            match merged.iter_mut().find(|(o, _)| *o == owner) {
                Some((_, r @ Ok(()))) => *r = outcome,
                Some(_) => {}
                None => merged.push((owner, outcome)),
            }
        }
        merged.sort_by_key(|(o, _)| order.iter().position(|x| x == o).unwrap_or(usize::MAX));
        merged
    }

    /// Why each stale owner keeps its last good pipelines.
    pub fn stale(&self) -> Vec<(Owner, String)> {
        let inner = self.lock();
        let mut stale: Vec<(Owner, String)> = Vec::new();
        let mut ids: Vec<&ModuleId> = inner.modules.keys().collect();
        ids.sort_by_key(|id| id.0);
        for id in ids {
            let m = &inner.modules[id];
            if let Some(message) = &m.stale {
                if !stale.iter().any(|(o, _)| *o == m.key.owner) {
                    stale.push((m.key.owner, message.clone()));
                }
            }
        }
        stale.sort_by_key(|(o, _)| inner.owners.iter().position(|x| x == o).unwrap_or(usize::MAX));
        stale
    }
}
