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

#[derive(Default)]
pub struct TextureCache {
    textures: HashMap<(MapSource, bool), GpuTexture>,
}

pub(crate) fn same_file(a: &std::path::Path, b: &std::path::Path) -> bool {
    match (std::path::absolute(a), std::path::absolute(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

impl TextureCache {
    /// Drops every cached texture read from the file at `path`, so that the next frame re-reads it.
    pub fn invalidate(&mut self, path: &std::path::Path) -> usize {
        let before = self.textures.len();
        self.textures.retain(|(asset, _), _| asset.disk_path().is_none_or(|p| !same_file(&p, path)));
        before - self.textures.len()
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
            let bytes = path.read_bytes().map_err(|e| err(e.to_string()))?;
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
        if !self.textures.contains_key(&key) {
            let img = decode()?;
            let max_side = device.limits().max_texture_dimension_2d;
            if img.width() > max_side || img.height() > max_side {
                return Err(TextureError {
                    path: source.display_path().display().to_string(),
                    message: format!(
                        "the image is {}×{} texels; this GPU's largest texture is {max_side} texels a side \
                         (downsample the image)",
                        img.width(),
                        img.height()
                    ),
                });
            }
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
            self.textures.insert(key.clone(), GpuTexture { texture, view });
        }
        Ok(&self.textures[&key])
    }
}
