//! Texture → CPU copies, with row padding removed and texels widened to f32.

use crate::image_f32::ImageF32;
use crate::render::context::GpuContext;

#[derive(Debug, thiserror::Error)]
pub enum ReadbackError {
    #[error("cannot read back a texture of format {0:?}")]
    Format(wgpu::TextureFormat),
    #[error("mapping the readback buffer failed: {0}")]
    Map(String),
    #[error("building the depth-layer tool that reads shadow maps: {0}")]
    DepthLayer(#[source] crate::shaders::ShaderError),
}

fn texel_size(format: wgpu::TextureFormat) -> Result<u32, ReadbackError> {
    Ok(match format {
        wgpu::TextureFormat::Rgba8Unorm | wgpu::TextureFormat::Rgba8UnormSrgb => 4,
        wgpu::TextureFormat::Rgba16Float => 8,
        wgpu::TextureFormat::Rgba32Float => 16,
        wgpu::TextureFormat::R32Float => 4,
        other => return Err(ReadbackError::Format(other)),
    })
}

/// Reads mip 0 of a single-sampled 2-D texture. Rgba8 values come back as stored, in [0, 1]
/// (an sRGB-encoded target is not decoded).
pub fn read_texture(ctx: &GpuContext, texture: &wgpu::Texture) -> Result<ImageF32, ReadbackError> {
    read_texture_level(ctx, texture, 0, 0)
}

/// Reads one array layer (a cube face) of one mip level of a single-sampled 2-D texture.
pub fn read_texture_level(
    ctx: &GpuContext,
    texture: &wgpu::Texture,
    layer: u32,
    mip: u32,
) -> Result<ImageF32, ReadbackError> {
    let format = texture.format();
    let bpp = texel_size(format)?;
    let (width, height) = ((texture.width() >> mip).max(1), (texture.height() >> mip).max(1));
    let unpadded = width * bpp;
    let padded = unpadded.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: padded as u64 * height as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("readback") });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: mip,
            origin: wgpu::Origin3d { x: 0, y: 0, z: layer },
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(height),
            },
        },
        wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
    );
    ctx.queue.submit([encoder.finish()]);
    let data = crate::render::gpu_util::read_mapped(ctx, &buffer, padded as u64 * height as u64)
        .map_err(ReadbackError::Map)?;
    let mut texels = Vec::with_capacity((width * height) as usize);
    for row in 0..height {
        let start = (row * padded) as usize;
        let bytes = &data[start..start + unpadded as usize];
        match format {
            wgpu::TextureFormat::Rgba16Float => {
                let halves: Vec<half::f16> = bytemuck::pod_collect_to_vec(bytes);
                texels.extend(
                    halves.chunks_exact(4).map(|c| [c[0].to_f32(), c[1].to_f32(), c[2].to_f32(), c[3].to_f32()]),
                );
            }
            wgpu::TextureFormat::Rgba32Float => {
                let f: Vec<f32> = bytemuck::pod_collect_to_vec(bytes);
                texels.extend(f.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]));
            }
            wgpu::TextureFormat::R32Float => {
                let f: Vec<f32> = bytemuck::pod_collect_to_vec(bytes);
                texels.extend(f.iter().map(|&v| [v, 0.0, 0.0, 1.0]));
            }
            _ => texels.extend(bytes.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]].map(|b| b as f32 / 255.0))),
        }
    }
    Ok(ImageF32 { width, height, texels })
}
