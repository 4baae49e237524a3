//! Renders at scale: `kiln render SCENE --out DIR --sweep KEY=VALUES …` renders the cross product
//! of the sweeps, one normal bundle per cell, with an index and a labelled contact sheet;
//! `--shard I/N` renders every N-th cell, and a rerun skips the cells already complete.
//!
//! What to run is planned apart from running it: [`parse_sweep`] and [`cells`] are pure, and the
//! folder of a cell depends only on its index and values, so shards on other machines agree.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::render::Renderer;
use crate::scene::{Scene, SceneError};
use crate::toml_doc::Override;

#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    #[error("--sweep `{arg}`: {message}")]
    Sweep { arg: String, message: String },
    #[error("--sweep {key}: {inner}")]
    Value { key: String, inner: SceneError },
    #[error("--shard `{0}`: expected I/N with 0 <= I < N, e.g. 0/4")]
    Shard(String),
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
    #[error("{path}: not a sweep folder: it has no index.json or index.<I>-of-<N>.json")]
    NotASweep { path: PathBuf },
}

fn io(path: &Path, e: impl std::fmt::Display) -> BatchError {
    BatchError::Io { path: path.to_path_buf(), message: e.to_string() }
}

/// One `--sweep`: a key and its values, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    pub key: String,
    pub values: Vec<toml::Value>,
}

/// Splits `a,b,[1, 2],"x,y"` at the commas outside brackets and quotes.
fn split_items(text: &str) -> Vec<String> {
    let (mut items, mut current, mut depth, mut quote) = (Vec::new(), String::new(), 0i32, None::<char>);
    for c in text.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, ',') if depth == 0 => {
                items.push(std::mem::take(&mut current).trim().to_string());
                continue;
            }
            _ => {}
        }
        current.push(c);
    }
    items.push(current.trim().to_string());
    items
}

/// `A..B:N`: N values from A to B, both ends included; integers when A, B and every step are.
fn parse_range(text: &str) -> Option<Result<Vec<toml::Value>, String>> {
    let (range, count) = text.rsplit_once(':')?;
    let (a, b) = range.split_once("..")?;
    let (a, b): (f64, f64) = (a.trim().parse().ok()?, b.trim().parse().ok()?);
    let n: usize = match count.trim().parse() {
        Ok(n) if n >= 1 => n,
        _ => return Some(Err(format!("`{count}` is not a count of values (1 or more)"))),
    };
    if !(a.is_finite() && b.is_finite()) {
        return Some(Err("the ends of a range must be finite".into()));
    }
    let values: Vec<f64> = (0..n).map(|i| if n == 1 { a } else { a + (b - a) * i as f64 / (n - 1) as f64 }).collect();
    let integral = range.split("..").all(|e| !e.contains(['.', 'e', 'E'])) && values.iter().all(|v| v.fract() == 0.0);
    Some(Ok(values
        .into_iter()
        .map(|v| if integral { toml::Value::Integer(v as i64) } else { toml::Value::Float(v) })
        .collect()))
}

/// Parses `KEY=V1,V2,…`, `KEY=A..B:N` or `KEY=GLOB` (a path pattern, matched from `base`, the
/// scene file's folder, as paths in the scene resolve).
pub fn parse_sweep(arg: &str, base: &Path) -> Result<Sweep, BatchError> {
    let fail = |message: String| BatchError::Sweep { arg: arg.to_string(), message };
    let (key, raw) = arg.split_once('=').ok_or_else(|| fail("expected KEY=V1,V2,… or KEY=A..B:N".into()))?;
    let key = key.trim().to_string();
    if key.is_empty() {
        return Err(fail("the key is empty".into()));
    }
    let raw = raw.trim();
    let values = if let Some(range) = parse_range(raw) {
        range.map_err(fail)?
    } else if raw.contains(['*', '?']) && !raw.starts_with(['[', '"', '\'']) {
        let pattern = base.join(raw);
        let mut found: Vec<PathBuf> = glob::glob(&pattern.to_string_lossy())
            .map_err(|e| fail(format!("not a file pattern: {e}")))?
            .filter_map(Result::ok)
            .collect();
        found.sort();
        if found.is_empty() {
            return Err(fail(format!("`{}` matches no file", pattern.display())));
        }
        found
            .iter()
            .map(|p| toml::Value::String(p.strip_prefix(base).unwrap_or(p).to_string_lossy().replace('\\', "/")))
            .collect()
    } else {
        let mut values = Vec::new();
        for item in split_items(raw) {
            if item.is_empty() {
                return Err(fail("an empty value".into()));
            }
            let ov: Override = format!("{key}={item}").parse().map_err(fail)?;
            values.push(ov.value);
        }
        values
    };
    Ok(Sweep { key, values })
}

/// A value as a label: strings without quotes, numbers as written.
pub fn label(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// One cell of the cross product.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    pub index: usize,
    /// One (key, value) per sweep, in the sweeps' order.
    pub params: Vec<(String, toml::Value)>,
}

/// The cross product of `sweeps`: the first varies slowest (the sheet's rows), the last fastest.
pub fn cells(sweeps: &[Sweep]) -> Vec<Cell> {
    let mut out = vec![Vec::new()];
    for s in sweeps {
        out = out
            .into_iter()
            .flat_map(|prefix: Vec<(String, toml::Value)>| {
                s.values.iter().map(move |v| {
                    let mut p = prefix.clone();
                    p.push((s.key.clone(), v.clone()));
                    p
                })
            })
            .collect();
    }
    out.into_iter().enumerate().map(|(index, params)| Cell { index, params }).collect()
}

/// A value of a folder name longer than this is shortened, with a hash of the whole value.
pub const MAX_NAME_VALUE: usize = 24;

fn fnv1a64(text: &str) -> u64 {
    text.bytes().fold(0xcbf29ce484222325u64, |h, b| (h ^ b as u64).wrapping_mul(0x100000001b3))
}

/// `DIR/<index>-<key=value,…>/`: characters outside `[A-Za-z0-9._=-]` become `_`, and a value
/// longer than [`MAX_NAME_VALUE`] keeps its first characters and a hash of the whole.
pub fn folder_name(cell: &Cell, digits: usize) -> String {
    let clean = |s: &str| -> String {
        s.chars().map(|c| if c.is_ascii_alphanumeric() || "._=-".contains(c) { c } else { '_' }).collect()
    };
    let parts: Vec<String> = cell
        .params
        .iter()
        .map(|(k, v)| {
            let text = label(v);
            let value = if text.chars().count() > MAX_NAME_VALUE {
                let head: String = text.chars().take(12).collect();
                format!("{head}-{:08x}", fnv1a64(&text) as u32)
            } else {
                text
            };
            clean(&format!("{k}={value}"))
        })
        .collect();
    format!("{:0digits$}-{}", cell.index, parts.join(&clean(",")))
}

/// `--shard I/N`.
pub fn parse_shard(s: &str) -> Result<(usize, usize), BatchError> {
    let bad = || BatchError::Shard(s.to_string());
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

/// One cell as `index.json` records it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IndexCell {
    pub index: usize,
    pub folder: String,
    /// The exact values, by key.
    pub params: BTreeMap<String, toml::Value>,
    /// `ok` (its bundle is complete) or `failed`.
    pub status: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// `index.json`: the sweep and its cells, in index order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Index {
    pub scene: String,
    pub sweeps: Vec<Sweep>,
    pub cells: Vec<IndexCell>,
}

/// What a sweep run does besides the sweeps.
#[derive(Debug, Clone)]
pub struct SweepRun {
    pub scene: Option<PathBuf>,
    pub out: PathBuf,
    /// `--set` and `--size`, applied to every cell before the cell's values.
    pub overrides: Vec<Override>,
    pub sweeps: Vec<Sweep>,
    pub shard: Option<(usize, usize)>,
    pub buffers: bool,
    /// The contact sheet's cell size.
    pub cell_size: (u32, u32),
}

/// What [`run_sweep`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SweepOutcome {
    pub rendered: usize,
    pub already_complete: usize,
    pub failed: usize,
}

/// A bundle's settings as text to compare: the scene and settings, plus which shaders made it
/// (the adapter, the version and the source file left out).
fn comparable(mut table: toml::Table) -> Option<String> {
    let shaders = table.remove("provenance").and_then(|p| match p {
        toml::Value::Table(mut t) => {
            let mut kept = toml::Table::new();
            for key in ["shader_fnv1a64", "user_shader_fnv1a64"] {
                if let Some(v) = t.remove(key) {
                    kept.insert(key.into(), v);
                }
            }
            Some(kept)
        }
        _ => None,
    });
    table.insert("provenance".into(), toml::Value::Table(shaders.unwrap_or_default()));
    toml::to_string(&table).ok()
}

/// The hash a complete bundle of `desc`, rendered by `shaders`, holds.
fn settings_hash(desc: &crate::scene::SceneDesc, shaders: toml::Table) -> Option<u64> {
    // Through the text, as settings.toml holds it: f32 values keep their short form.
    let mut table: toml::Table = toml::from_str(&toml::to_string(desc).ok()?).ok()?;
    table.insert("provenance".into(), toml::Value::Table(shaders));
    Some(fnv1a64(&comparable(table)?))
}

/// The hash of the bundle in `dir`, when it is complete: its report.json, written last, exists
/// (and its buffers, when they are asked for).
fn bundle_hash(dir: &Path, buffers: bool) -> Option<u64> {
    if !dir.join("report.json").is_file() || (buffers && !dir.join("buffers").is_dir()) {
        return None;
    }
    let text = std::fs::read_to_string(dir.join("settings.toml")).ok()?;
    Some(fnv1a64(&comparable(toml::from_str(&text).ok()?)?))
}

/// The scene of `cell`: the base overrides, then the cell's values.
fn cell_scene(run: &SweepRun, cell: &Cell) -> Result<Scene, SceneError> {
    let mut ov = run.overrides.clone();
    ov.extend(cell.params.iter().map(|(k, v)| Override { key: k.clone(), value: v.clone() }));
    Scene::load(run.scene.as_deref(), &ov)
}

/// Checks every value of every sweep on its own before anything renders: a bad key or value
/// fails the run, naming the key. A value whose file does not load (a material of a glob that
/// does not parse) is left to its cells, which fail alone.
pub fn check_sweeps(run: &SweepRun) -> Result<(), BatchError> {
    for s in &run.sweeps {
        for v in &s.values {
            let mut ov = run.overrides.clone();
            ov.push(Override { key: s.key.clone(), value: v.clone() });
            match Scene::load(run.scene.as_deref(), &ov) {
                Ok(_) | Err(SceneError::Material { .. } | SceneError::Model { .. }) => {}
                Err(inner) => return Err(BatchError::Value { key: format!("{}={}", s.key, label(v)), inner }),
            }
        }
    }
    Ok(())
}

fn index_name(shard: Option<(usize, usize)>) -> String {
    match shard {
        Some((i, n)) => format!("index.{i}-of-{n}.json"),
        None => "index.json".into(),
    }
}

/// Renders the cells of `run` (its shard's, when sharded) on one renderer, skipping complete
/// bundles, and writes the index (and, unsharded, the contact sheet).
pub fn run_sweep(
    run: &SweepRun,
    renderer: &mut Renderer,
    progress: &mut dyn FnMut(usize, usize, &str),
) -> Result<SweepOutcome, BatchError> {
    check_sweeps(run)?;
    std::fs::create_dir_all(&run.out).map_err(|e| io(&run.out, e))?;
    let all = cells(&run.sweeps);
    let digits = all.len().saturating_sub(1).to_string().len().max(3);
    let mine: Vec<&Cell> = all.iter().filter(|c| run.shard.is_none_or(|(i, n)| c.index % n == i)).collect();
    let mut outcome = SweepOutcome::default();
    let mut entries = Vec::new();
    for (done, cell) in mine.iter().enumerate() {
        let folder = folder_name(cell, digits);
        progress(done, mine.len(), &folder);
        let dir = run.out.join(&folder);
        let result = (|| -> Result<bool, String> {
            let scene = cell_scene(run, cell).map_err(|e| e.to_string())?;
            // A user shader that does not validate would render without it: the cell fails.
            if let Some(e) = scene.user_shader_errors().first() {
                return Err(e.clone());
            }
            let mut desc = scene.resolved_desc(&dir);
            desc.render.width = scene.desc.render.width;
            desc.render.height = scene.desc.render.height;
            let expected = settings_hash(&desc, crate::export::shader_provenance(renderer, &scene));
            if expected.is_some() && bundle_hash(&dir, run.buffers) == expected {
                return Ok(false);
            }
            // Until the new report.json lands, the bundle is not complete.
            match std::fs::remove_file(dir.join("report.json")) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(format!("{}: {e}", dir.join("report.json").display())),
            }
            let (w, h) = (scene.desc.render.width, scene.desc.render.height);
            let frame = renderer.render(&scene, w, h).map_err(|e| e.to_string())?;
            crate::export::export_frame(renderer, &scene, &frame, &dir, run.buffers).map_err(|e| e.to_string())?;
            Ok(true)
        })();
        let (status, error) = match result {
            Ok(rendered) => {
                if rendered {
                    outcome.rendered += 1;
                } else {
                    outcome.already_complete += 1;
                }
                ("ok", None)
            }
            Err(e) => {
                eprintln!("cell {folder}: {e}");
                outcome.failed += 1;
                ("failed", Some(e))
            }
        };
        entries.push(IndexCell {
            index: cell.index,
            folder,
            params: cell.params.iter().cloned().collect(),
            status: status.into(),
            error,
        });
    }
    progress(mine.len(), mine.len(), "");
    let index = Index { scene: scene_label(run.scene.as_deref()), sweeps: run.sweeps.clone(), cells: entries };
    write_index(&run.out.join(index_name(run.shard)), &index)?;
    if run.shard.is_none() {
        write_sheet(&run.out, &index, run.cell_size)?;
    }
    Ok(outcome)
}

fn scene_label(scene: Option<&Path>) -> String {
    scene.map(|p| p.display().to_string()).unwrap_or_else(|| crate::assets::DEFAULT_SCENE.to_string())
}

fn write_index(path: &Path, index: &Index) -> Result<(), BatchError> {
    let text = serde_json::to_string_pretty(index).map_err(|e| io(path, e))?;
    crate::atomic_file::write(path, text).map_err(|e| io(path, e.source))
}

/// `kiln sheet DIR`: merges the shards' indexes into `index.json` and draws the contact sheet
/// from the cells on disk.
pub fn merge_shards(dir: &Path, cell_size: (u32, u32)) -> Result<Index, BatchError> {
    let mut parts: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let n = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            n == "index.json" || (n.starts_with("index.") && n.ends_with(".json") && n.contains("-of-"))
        })
        .collect();
    parts.sort();
    if parts.is_empty() {
        return Err(BatchError::NotASweep { path: dir.to_path_buf() });
    }
    let mut merged: Option<Index> = None;
    let mut cells: BTreeMap<usize, IndexCell> = BTreeMap::new();
    for p in &parts {
        let text = std::fs::read_to_string(p).map_err(|e| io(p, e))?;
        let index: Index = serde_json::from_str(&text).map_err(|e| io(p, e))?;
        if let Some(first) = &merged
            && (first.sweeps != index.sweeps || first.scene != index.scene)
        {
            return Err(io(p, format!("a different sweep than {}: remove the stale index", parts[0].display())));
        }
        for c in &index.cells {
            // A cell rendered by any shard wins over a failure recorded by another.
            let keep = cells.get(&c.index).is_none_or(|old| old.status != "ok");
            if keep {
                cells.insert(c.index, c.clone());
            }
        }
        merged.get_or_insert(index);
    }
    let mut index = merged.expect("at least one index");
    index.cells = cells.into_values().collect();
    write_index(&dir.join("index.json"), &index)?;
    write_sheet(dir, &index, cell_size)?;
    Ok(index)
}

/// The labels' font: egui's embedded Ubuntu Light, as the bench plot uses.
fn font() -> ab_glyph::FontRef<'static> {
    ab_glyph::FontRef::try_from_slice(epaint_default_fonts::UBUNTU_LIGHT).expect("egui's embedded font parses")
}

/// Draws `text` with its top-left at (`x`, `y`), `size` pixels tall, clipped to the image and
/// cut at `max_width` (glyphs that would end past it are left out).
pub fn draw_text(
    img: &mut image::RgbaImage,
    x: f32,
    y: f32,
    size: f32,
    text: &str,
    colour: [u8; 3],
    max_width: f32,
) -> f32 {
    use ab_glyph::{Font, ScaleFont};
    let font = font();
    let scaled = font.as_scaled(ab_glyph::PxScale::from(size));
    let mut pen = x;
    for c in text.chars() {
        let id = font.glyph_id(c);
        let glyph = id.with_scale_and_position(size, ab_glyph::point(pen, y + scaled.ascent()));
        if pen + scaled.h_advance(id) - x > max_width {
            break;
        }
        pen += scaled.h_advance(id);
        let Some(outline) = font.outline_glyph(glyph) else { continue };
        let b = outline.px_bounds();
        outline.draw(|gx, gy, coverage| {
            let (px, py) = (b.min.x as i64 + gx as i64, b.min.y as i64 + gy as i64);
            if px < 0 || py < 0 || px >= img.width() as i64 || py >= img.height() as i64 {
                return;
            }
            let p = img.get_pixel_mut(px as u32, py as u32);
            for ch in 0..3 {
                p[ch] = (p[ch] as f32 * (1.0 - coverage) + colour[ch] as f32 * coverage).round() as u8;
            }
        });
    }
    pen - x
}

/// A cell's value of `key` as a label; `?` when an index lacks it.
fn value_of(cell: &IndexCell, key: &str) -> String {
    cell.params.get(key).map(label).unwrap_or_else(|| "?".into())
}

/// Cells per row of a sheet of one sweep.
pub const SHEET_WRAP: usize = 8;

/// The sheet's layout: a title, then one row per value of the first sweep (labelled on the left)
/// and one column per combination of the others (labelled on top); a single sweep is one row.
/// Each cell is the bundle's `final.png` fitted into `cell_size`, or grey with "failed".
pub fn write_sheet(dir: &Path, index: &Index, cell_size: (u32, u32)) -> Result<(), BatchError> {
    let (cw, ch) = cell_size;
    // One sweep (or a turntable) wraps after SHEET_WRAP cells, each captioned with its value.
    let wrap = |n: usize| (n.div_ceil(SHEET_WRAP).max(1), n.clamp(1, SHEET_WRAP));
    let (rows, cols) = match index.sweeps.len() {
        0 => wrap(index.cells.len()),
        1 => wrap(index.sweeps[0].values.len()),
        _ => {
            // Every combination of the other sweeps is a column, whichever cells are on disk.
            let rows = index.sweeps[0].values.len().max(1);
            (rows, index.sweeps[1..].iter().map(|s| s.values.len()).product::<usize>().max(1))
        }
    };
    let (title_h, head_h, pad) = (34u32, 22u32, 6u32);
    let grid = index.sweeps.len() >= 2;
    let row_label_w = if grid { 170u32 } else { 0 };
    // A grid labels its columns once; a wrapped row captions each cell.
    let row_h = if grid { ch + pad } else { head_h + ch + pad };
    let width = row_label_w + cols as u32 * (cw + pad) + pad;
    let height = title_h + if grid { head_h } else { 0 } + rows as u32 * row_h + pad;
    let mut img = image::RgbaImage::from_pixel(width, height, image::Rgba([24, 24, 28, 255]));
    let keys: Vec<&str> = index.sweeps.iter().map(|s| s.key.as_str()).collect();
    let title = format!("{} — {}", index.scene, keys.join(" × "));
    draw_text(&mut img, 8.0, 6.0, 20.0, &title, [235, 235, 235], width as f32 - 16.0);
    // A grid's columns name their keys; a single sweep's key is in the title, so its cells
    // show the value alone.
    let column_label = |cell: &IndexCell| -> String {
        if !grid {
            return index.sweeps.first().map(|s| value_of(cell, &s.key)).unwrap_or_default();
        }
        index.sweeps[1..].iter().map(|s| format!("{}={}", s.key, value_of(cell, &s.key))).collect::<Vec<_>>().join(", ")
    };
    // Each cell sits where its index puts it, so a shard that never ran leaves gaps, not shifts.
    for cell in &index.cells {
        let i = cell.index;
        if i >= rows * cols {
            continue;
        }
        let (r, c) = (i / cols, i % cols);
        let x = row_label_w + pad + c as u32 * (cw + pad);
        let y = if grid { title_h + head_h + pad + r as u32 * row_h } else { title_h + head_h + r as u32 * row_h };
        if grid && r == 0 {
            draw_text(&mut img, x as f32, (title_h + 2) as f32, 14.0, &column_label(cell), [200, 200, 200], cw as f32);
        } else if !grid {
            draw_text(
                &mut img,
                x as f32,
                (y - head_h + 2) as f32,
                14.0,
                &column_label(cell),
                [200, 200, 200],
                cw as f32,
            );
        }
        if c == 0 && index.sweeps.len() >= 2 {
            let s = &index.sweeps[0];
            let text = format!("{}={}", s.key, value_of(cell, &s.key));
            draw_text(&mut img, 6.0, (y + ch / 2 - 8) as f32, 14.0, &text, [200, 200, 200], (row_label_w - 10) as f32);
        }
        let shown = (cell.status == "ok")
            .then(|| image::open(dir.join(&cell.folder).join("final.png")).ok())
            .flatten()
            .map(|i| i.to_rgba8());
        match shown {
            Some(render) => {
                let fitted = image::imageops::resize(&render, cw, ch, image::imageops::FilterType::Triangle);
                image::imageops::overlay(&mut img, &fitted, x as i64, y as i64);
            }
            None => {
                let grey = image::RgbaImage::from_pixel(cw, ch, image::Rgba([70, 70, 74, 255]));
                image::imageops::overlay(&mut img, &grey, x as i64, y as i64);
                draw_text(&mut img, (x + 8) as f32, (y + 8) as f32, 16.0, "failed", [255, 120, 120], cw as f32 - 8.0);
            }
        }
    }
    crate::export::write_png_rgba8(&dir.join("contact_sheet.png"), &img).map_err(|e| io(dir, e))
}

/// What a turntable turns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TurntableOrbit {
    /// The camera circles its target about the vertical axis; the lights and the map stay.
    #[default]
    Camera,
    /// The objects turn about the vertical axis through their bounds' centre: rendered as the
    /// camera, the lights and the map turning the other way about that axis, which shows the
    /// same image.
    Object,
    /// The environment map turns; the model, the lights and the camera stay (for judging
    /// reflections).
    Environment,
}

/// `v` turned by `deg` right-handed about the vertical axis through `pivot`. At 0° it is `v`
/// itself, bit for bit, so frame 0 of a turntable is the plain render.
fn turned(v: [f32; 3], pivot: glam::Vec3, deg: f64) -> [f32; 3] {
    let (s, c) = deg.to_radians().sin_cos();
    let (s, c) = (s as f32, c as f32);
    if deg == 0.0 {
        return v;
    }
    let d = glam::Vec3::from(v) - pivot;
    (pivot + glam::Vec3::new(c * d.x + s * d.z, d.y, -s * d.x + c * d.z)).into()
}

fn array(v: [f32; 3]) -> toml::Value {
    toml::Value::Array(v.iter().map(|&x| toml::Value::Float(x as f64)).collect())
}

/// The overrides that turn `scene` (as loaded, a framed camera already placed) by `deg`.
pub fn turntable_overrides(scene: &Scene, orbit: TurntableOrbit, deg: f64) -> Vec<Override> {
    let c = &scene.desc.camera;
    let ov = |key: &str, value: toml::Value| Override { key: key.to_string(), value };
    // The camera as loaded, explicitly: a framed camera keeps the pose it was framed to.
    let mut out = vec![
        ov("camera.frame", toml::Value::Boolean(false)),
        ov("camera.near", toml::Value::Float(c.near as f64)),
        ov("camera.far", toml::Value::Float(c.far as f64)),
    ];
    let rotation = scene.desc.environment.rotation_deg as f64;
    match orbit {
        TurntableOrbit::Camera => {
            let pivot = glam::Vec3::from(c.target);
            out.push(ov("camera.position", array(turned(c.position, pivot, deg))));
            out.push(ov("camera.target", array(c.target)));
            // A framed top view has −Z up: it turns with the camera.
            out.push(ov("camera.up", array(turned(c.up, glam::Vec3::ZERO, deg))));
        }
        TurntableOrbit::Environment => {
            out.push(ov("camera.position", array(c.position)));
            out.push(ov("camera.target", array(c.target)));
            out.push(ov("camera.up", array(c.up)));
            out.push(ov("environment.rotation_deg", toml::Value::Float(rotation + deg)));
        }
        TurntableOrbit::Object => {
            let pivot = crate::scene::framing::bounds(&scene.objects).map_or(glam::Vec3::ZERO, |(c, _)| c);
            out.push(ov("camera.position", array(turned(c.position, pivot, -deg))));
            out.push(ov("camera.target", array(turned(c.target, pivot, -deg))));
            out.push(ov("camera.up", array(turned(c.up, glam::Vec3::ZERO, -deg))));
            for (i, l) in scene.desc.lights.iter().enumerate() {
                if let Some(p) = l.position {
                    out.push(ov(&format!("lights[{i}].position"), array(turned(p, pivot, -deg))));
                }
                if let Some(d) = l.direction {
                    out.push(ov(&format!("lights[{i}].direction"), array(turned(d, glam::Vec3::ZERO, -deg))));
                }
            }
            out.push(ov("environment.rotation_deg", toml::Value::Float(rotation - deg)));
        }
    }
    out
}

/// A turntable run: `frames` frames of a full turn.
#[derive(Debug, Clone)]
pub struct TurntableRun {
    pub scene: Option<PathBuf>,
    pub out: PathBuf,
    pub overrides: Vec<Override>,
    pub frames: usize,
    pub orbit: TurntableOrbit,
    pub buffers: bool,
    pub cell_size: (u32, u32),
    /// Display time of one frame of the animated PNG.
    pub frame_ms: u16,
}

/// Renders the frames into `OUT/frame_<k>/` (each a bundle whose settings.toml reproduces it),
/// then `OUT/turntable.png` (an animated PNG that loops), `OUT/index.json` and the contact sheet.
pub fn run_turntable(
    run: &TurntableRun,
    renderer: &mut Renderer,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Index, BatchError> {
    let base = Scene::load(run.scene.as_deref(), &run.overrides)
        .map_err(|inner| BatchError::Value { key: "the scene".into(), inner })?;
    std::fs::create_dir_all(&run.out).map_err(|e| io(&run.out, e))?;
    let digits = run.frames.saturating_sub(1).to_string().len().max(3);
    let key = match run.orbit {
        TurntableOrbit::Camera => "camera orbit, deg",
        TurntableOrbit::Object => "object turn, deg",
        TurntableOrbit::Environment => "environment turn, deg",
    };
    let angles: Vec<f64> = (0..run.frames).map(|k| 360.0 * k as f64 / run.frames as f64).collect();
    let mut cells = Vec::new();
    let mut frames = Vec::new();
    let mut size = (0, 0);
    for (k, &deg) in angles.iter().enumerate() {
        progress(k, run.frames);
        let folder = format!("frame_{k:0digits$}");
        let dir = run.out.join(&folder);
        let mut ov = run.overrides.clone();
        ov.extend(turntable_overrides(&base, run.orbit, deg));
        let scene =
            Scene::load(run.scene.as_deref(), &ov).map_err(|inner| BatchError::Value { key: folder.clone(), inner })?;
        // A user shader that does not validate would render without it.
        if let Some(e) = scene.user_shader_errors().first() {
            return Err(io(&dir, e));
        }
        let (w, h) = (scene.desc.render.width, scene.desc.render.height);
        size = (w, h);
        let frame = renderer.render(&scene, w, h).map_err(|e| io(&dir, e))?;
        crate::export::export_frame(renderer, &scene, &frame, &dir, run.buffers).map_err(|e| io(&dir, e))?;
        // The animation reads each frame back from its bundle, one at a time.
        frames.push(dir.join("final.png"));
        cells.push(IndexCell {
            index: k,
            folder,
            params: [(key.to_string(), toml::Value::Float(deg))].into_iter().collect(),
            status: "ok".into(),
            error: None,
        });
    }
    progress(run.frames, run.frames);
    write_apng(&run.out.join("turntable.png"), &frames, size, run.frame_ms)?;
    let index = Index {
        scene: scene_label(run.scene.as_deref()),
        sweeps: vec![Sweep { key: key.into(), values: angles.into_iter().map(toml::Value::Float).collect() }],
        cells,
    };
    write_index(&run.out.join("index.json"), &index)?;
    write_sheet(&run.out, &index, run.cell_size)?;
    Ok(index)
}

/// Writes the `frames` (PNG files of `size`, read one at a time) as an animated PNG that loops,
/// each shown for `frame_ms` (atomically).
pub fn write_apng(path: &Path, frames: &[PathBuf], (w, h): (u32, u32), frame_ms: u16) -> Result<(), BatchError> {
    if frames.is_empty() {
        return Ok(());
    }
    crate::atomic_file::write_with(path, |out| {
        let mut encoder = png::Encoder::new(out, w, h);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_animated(frames.len() as u32, 0).map_err(std::io::Error::other)?;
        encoder.set_frame_delay(frame_ms, 1000).map_err(std::io::Error::other)?;
        let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
        for f in frames {
            let img = image::open(f).map_err(std::io::Error::other)?.to_rgba8();
            if img.dimensions() != (w, h) {
                return Err(std::io::Error::other(format!("{}: not {w}x{h}", f.display())));
            }
            writer.write_image_data(img.as_raw()).map_err(std::io::Error::other)?;
        }
        writer.finish().map_err(std::io::Error::other)
    })
    .map_err(|e| io(path, e.source))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sweep(arg: &str) -> Sweep {
        parse_sweep(arg, Path::new(".")).unwrap()
    }

    #[test]
    fn a_range_has_both_ends_and_integers_stay_integers() {
        let s = sweep("post.exposure_ev=-2.0..2.0:5");
        assert_eq!(s.values, [-2.0, -1.0, 0.0, 1.0, 2.0].map(toml::Value::Float).to_vec());
        let s = sweep("post.exposure_ev=-2..2:5");
        assert_eq!(s.values, [-2, -1, 0, 1, 2].map(toml::Value::Integer).to_vec());
        assert_eq!(sweep("x=0..1:3").values, [0.0, 0.5, 1.0].map(toml::Value::Float).to_vec(), "0.5 is no integer");
        let s = sweep("render.msaa=1..4:2");
        assert_eq!(s.values, vec![toml::Value::Integer(1), toml::Value::Integer(4)]);
        assert_eq!(sweep("x=0.5..0.5:1").values, vec![toml::Value::Float(0.5)]);
        assert!(parse_sweep("x=0..1:0", Path::new(".")).is_err());
    }

    #[test]
    fn a_list_splits_at_commas_outside_brackets_and_quotes() {
        let s = sweep("lights[0].color=[1.0, 0.5, 0.0],[0.0, 1.0, 0.0]");
        assert_eq!(s.values.len(), 2);
        assert!(s.values[0].is_array());
        let s = sweep(r#"post.tonemap=aces,"agx",neutral"#);
        assert_eq!(s.values.iter().map(label).collect::<Vec<_>>(), ["aces", "agx", "neutral"]);
        assert!(parse_sweep("post.tonemap", Path::new(".")).is_err());
        assert!(parse_sweep("post.tonemap=aces,,agx", Path::new(".")).is_err());
    }

    #[test]
    fn a_glob_matches_files_from_the_scene_folder() {
        let dir = tempfile::tempdir().unwrap();
        for f in ["b.toml", "a.toml", "notes.txt"] {
            crate::atomic_file::write(&dir.path().join(f), "").unwrap();
        }
        let s = parse_sweep("objects[0].material=*.toml", dir.path()).unwrap();
        assert_eq!(s.values.iter().map(label).collect::<Vec<_>>(), ["a.toml", "b.toml"]);
        let e = parse_sweep("objects[0].material=*.nothing", dir.path()).unwrap_err().to_string();
        assert!(e.contains("matches no file"), "{e}");
    }

    #[test]
    fn the_cross_product_varies_the_last_sweep_fastest() {
        let c = cells(&[sweep("a=1,2,3"), sweep("b=x,y")]);
        assert_eq!(c.len(), 6);
        let labels: Vec<String> = c.iter().map(|c| c.params.iter().map(|(_, v)| label(v)).collect()).collect();
        assert_eq!(labels, ["1x", "1y", "2x", "2y", "3x", "3y"]);
        assert_eq!(cells(&[]).len(), 1, "no sweep: one cell, the scene itself");
    }

    #[test]
    fn folder_names_are_sanitised_and_long_values_hashed() {
        let c = Cell {
            index: 7,
            params: vec![
                ("objects[0].material".into(), toml::Value::String("materials/gold.toml".into())),
                ("post.exposure_ev".into(), toml::Value::Float(-1.5)),
            ],
        };
        let name = folder_name(&c, 3);
        assert_eq!(name, "007-objects_0_.material=materials_gold.toml_post.exposure_ev=-1.5");
        assert!(name.chars().all(|c| c.is_ascii_alphanumeric() || "._=-".contains(c)));
        let long = Cell { index: 0, params: vec![("k".into(), toml::Value::String("x".repeat(100)))] };
        let a = folder_name(&long, 3);
        let other = Cell { index: 0, params: vec![("k".into(), toml::Value::String(format!("{}y", "x".repeat(99))))] };
        assert!(a.len() < 40 && a != folder_name(&other, 3), "{a}");
    }

    #[test]
    fn a_shard_is_i_of_n() {
        assert_eq!(parse_shard("1/4").unwrap(), (1, 4));
        for bad in ["4/4", "1", "a/b", "0/0"] {
            assert!(parse_shard(bad).is_err(), "{bad}");
        }
    }
}
