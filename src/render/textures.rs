//! Material maps on the GPU: decoded and mipmapped by `map_image`, uploaded once and cached.
//!
//! Integer images in a colour slot (albedo, emissive) are stored as `Rgba8UnormSrgb`, in a data
//! slot as `Rgba8Unorm`; float images (EXR, HDR) as `Rgba16Float`, so an emissive EXR keeps
//! values above 1. A map larger than the adapter's `max_texture_dimension_2d` is refused with
//! its size and the limit.

use std::collections::HashMap;

use image::DynamicImage;

use crate::assets::AssetPath;
use crate::map_image::{is_float, mip_chain};
use crate::material::MapSource;

#[derive(Debug, Clone, thiserror::Error)]
#[error("{path}: cannot load texture: {message}")]
pub struct TextureError {
    pub path: String,
    pub message: String,
}

pub struct GpuTexture {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
}

/// A map that changed on disk and did not load again: the last good texture is drawn meanwhile.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StaleMap {
    pub path: String,
    pub message: String,
    /// Reads tried since the file last changed.
    pub attempts: u32,
}

struct Entry {
    texture: GpuTexture,
    /// The file changed since this texture was made.
    stale: bool,
    /// The last re-read failed: why, how often, and when to try again.
    failed: Option<(String, u32, std::time::Instant)>,
}

/// Reads of a map that keeps changing under the reader before Kiln gives up for now.
const SETTLE_ATTEMPTS: u32 = 4;
const SETTLE_WAIT: std::time::Duration = std::time::Duration::from_millis(25);
/// After a failed re-read, the next waits this long, doubling, up to 8×.
const RETRY_AFTER: std::time::Duration = std::time::Duration::from_millis(100);

#[derive(Default)]
pub struct TextureCache {
    textures: HashMap<(MapSource, bool), Entry>,
}

pub(crate) fn same_file(a: &std::path::Path, b: &std::path::Path) -> bool {
    match (std::path::absolute(a), std::path::absolute(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

/// The bytes of `path`, read again while the file changes under the read (its length or
/// modification time differ before and after, or the bytes read are not its length): an editor
/// part way through a save.
fn read_settled(path: &AssetPath) -> Result<Vec<u8>, String> {
    let Some(disk) = path.disk_path() else { return path.read_bytes().map_err(|e| e.to_string()) };
    let stamp = |p: &std::path::Path| std::fs::metadata(p).ok().map(|m| (m.len(), m.modified().ok()));
    for attempt in 0..SETTLE_ATTEMPTS {
        let before = stamp(&disk);
        let bytes = path.read_bytes().map_err(|e| e.to_string())?;
        let after = stamp(&disk);
        if before.is_some() && before == after && after.is_some_and(|(len, _)| len == bytes.len() as u64) {
            return Ok(bytes);
        }
        if attempt + 1 < SETTLE_ATTEMPTS {
            std::thread::sleep(SETTLE_WAIT);
        }
    }
    Err("the file kept changing while it was read (is it still being written?)".into())
}

impl TextureCache {
    /// Marks every cached texture read from the file at `path` stale, so that the next frame
    /// re-reads it; until a re-read succeeds the old texture is drawn. Returns how many.
    pub fn invalidate(&mut self, path: &std::path::Path) -> usize {
        let mut count = 0;
        for ((asset, _), entry) in &mut self.textures {
            if asset.disk_path().is_some_and(|p| same_file(&p, path)) {
                entry.stale = true;
                // A new change is a new chance: retry at once.
                entry.failed = entry.failed.take().map(|(m, _, _)| (m, 0, std::time::Instant::now()));
                count += 1;
            }
        }
        count
    }

    /// Keeps only the textures whose source `keep` accepts.
    pub fn retain(&mut self, mut keep: impl FnMut(&MapSource) -> bool) {
        self.textures.retain(|(source, _), _| keep(source));
    }

    pub fn len(&self) -> usize {
        self.textures.len()
    }

    pub fn is_empty(&self) -> bool {
        self.textures.is_empty()
    }

    /// Maps whose last re-read failed, drawn with their last good texture.
    pub fn stale_maps(&self) -> Vec<StaleMap> {
        let mut out: Vec<StaleMap> = self
            .textures
            .iter()
            .filter_map(|((source, _), e)| {
                let (message, attempts, _) = e.failed.as_ref()?;
                Some(StaleMap {
                    path: source.display_path().display().to_string(),
                    message: message.clone(),
                    attempts: *attempts,
                })
            })
            .collect();
        out.sort_by(|a, b| a.path.cmp(&b.path));
        out.dedup_by(|a, b| a.path == b.path);
        out
    }

    /// The texture for the image file `path`, decoded as sRGB colour or linear data.
    pub fn get_or_load(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        path: &AssetPath,
        srgb: bool,
    ) -> Result<&GpuTexture, TextureError> {
        let source = MapSource::File(path.clone());
        let err = |message: String| TextureError { path: path.display_path().display().to_string(), message };
        self.get_or_upload(device, queue, &source, srgb, || {
            let bytes = read_settled(path).map_err(err)?;
            crate::map_image::decode(&bytes).map_err(|e| err(e.to_string()))
        })
    }

    /// The cached texture for `source`, or the image `decode` gives, uploaded with its mip chain.
    pub fn get_or_upload(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        source: &MapSource,
        srgb: bool,
        decode: impl FnOnce() -> Result<DynamicImage, TextureError>,
    ) -> Result<&GpuTexture, TextureError> {
        let key = (source.clone(), srgb);
        let now = std::time::Instant::now();
        let wanted = match self.textures.get(&key) {
            None => true,
            Some(e) => e.stale && e.failed.as_ref().is_none_or(|(_, _, retry_at)| now >= *retry_at),
        };
        if wanted {
            let img = match decode().and_then(|img| upload_checks(&img, source, device).map(|()| img)) {
                Ok(img) => img,
                Err(e) => match self.textures.get_mut(&key) {
                    // A changed map that does not load (half written, or broken): keep drawing
                    // the last good texture, say so, and try again later.
                    Some(entry) => {
                        let attempts = entry.failed.as_ref().map_or(0, |(_, n, _)| *n) + 1;
                        let wait = RETRY_AFTER * 2u32.pow(attempts.min(4) - 1);
                        entry.failed = Some((e.message, attempts, now + wait));
                        return Ok(&self.textures[&key].texture);
                    }
                    None => return Err(e),
                },
            };
            let mips = mip_chain(&img, srgb);
            let (w, h) = (mips[0].width, mips[0].height);
            let format = if is_float(&img) {
                wgpu::TextureFormat::Rgba16Float
            } else if srgb {
                wgpu::TextureFormat::Rgba8UnormSrgb
            } else {
                wgpu::TextureFormat::Rgba8Unorm
            };
            let texel_bytes = if is_float(&img) { 8 } else { 4 };
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some(&format!("map:{}", source.display_path().display())),
                size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
                mip_level_count: mips.len() as u32,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            });
            for (level, crate::map_image::MipLevel { width: lw, height: lh, bytes: data }) in mips.iter().enumerate() {
                queue.write_texture(
                    wgpu::TexelCopyTextureInfo {
                        texture: &texture,
                        mip_level: level as u32,
                        origin: wgpu::Origin3d::ZERO,
                        aspect: wgpu::TextureAspect::All,
                    },
                    data,
                    wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(texel_bytes * lw),
                        rows_per_image: Some(*lh),
                    },
                    wgpu::Extent3d { width: *lw, height: *lh, depth_or_array_layers: 1 },
                );
            }
            let view = texture.create_view(&Default::default());
            self.textures
                .insert(key.clone(), Entry { texture: GpuTexture { texture, view }, stale: false, failed: None });
        }
        Ok(&self.textures[&key].texture)
    }
}

/// What the GPU must allow before a decoded map is uploaded.
fn upload_checks(img: &DynamicImage, source: &MapSource, device: &wgpu::Device) -> Result<(), TextureError> {
    let max_side = device.limits().max_texture_dimension_2d;
    if img.width() > max_side || img.height() > max_side {
        return Err(TextureError {
            path: source.display_path().display().to_string(),
            message: format!(
                "the image is {}×{} texels; this GPU's largest texture is {max_side} texels a side (downsample the image)",
                img.width(),
                img.height()
            ),
        });
    }
    Ok(())
}
