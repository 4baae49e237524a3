//! Material maps as texels, before the GPU: decoding a file within the memory limit, and the
//! mip chain the texture cache uploads.
//!
//! Integer images (PNG, JPEG; 8 or 16 bits) in a colour slot (albedo, emissive) are sRGB-encoded
//! and their mips are stored as sRGB RGBA8; in a data slot as linear RGBA8. Float images (EXR,
//! HDR) hold linear values whatever the slot, and their mips are RGBA16F, so an emissive EXR
//! keeps values above 1.

use std::io::Cursor;

use image::{DynamicImage, Rgba32FImage, imageops::FilterType};

use crate::limits;

/// Why an image file is not a map. The caller names the file (a map path, or a glTF's image).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapImageError {
    #[error("cannot decode the image: {message}")]
    Decode { message: String },
    #[error("the image is {width}×{height} texels; a map needs at least one")]
    Empty { width: u32, height: u32 },
    #[error(
        "the image is {width}×{height} texels; decoding it and building its mip chain needs about {}, \
         over the memory limit of {} (raise it with --memory-limit, or downsample the image)",
        limits::show(*need), limits::show(*limit)
    )]
    OverMemoryLimit { width: u32, height: u32, need: u64, limit: u64 },
    #[error(
        "the EXR header declares blocks (tiles or groups of scan lines) that take up to {} to read, over the \
         memory limit of {} (is the file damaged?)",
        limits::show(*need), limits::show(*limit)
    )]
    ExrBlocksOverLimit { need: u64, limit: u64 },
}

/// One level of a mip chain: its size and its texels (RGBA8, or RGBA16F for float images).
#[derive(Debug, Clone, PartialEq)]
pub struct MipLevel {
    pub width: u32,
    pub height: u32,
    pub bytes: Vec<u8>,
}

/// What decoding a `width`×`height` map and building its mip chain costs at the peak: the
/// decoded image (at most RGBA f32), its float working copy, one filtered level and the encoded
/// output of every level (a third more than the top level).
pub fn peak_bytes(width: u32, height: u32) -> u64 {
    let texels = width as u64 * height as u64;
    texels.saturating_mul(16 + 16 + 16 + 8 * 4 / 3)
}

/// What an OpenEXR file's reader may allocate for its blocks, from the header alone: the exr
/// crate sizes each chunk's buffer up to the header's largest block (a tile, or a scan-line
/// block), not from the bytes the file holds, so a few hundred bytes can declare a gigabyte.
/// Blocks may be decompressed several at a time; four are counted. 0 when the header does not
/// parse (the decoder then reports why).
pub fn exr_block_bytes(bytes: &[u8]) -> u64 {
    let Ok(meta) = exr::meta::MetaData::read_from_buffered(Cursor::new(bytes), false) else { return 0 };
    meta.headers
        .iter()
        .map(|h| {
            let texels = match h.blocks {
                exr::meta::BlockDescription::Tiles(t) => (t.tile_size.0 as u64).saturating_mul(t.tile_size.1 as u64),
                exr::meta::BlockDescription::ScanLines => {
                    (h.compression.scan_lines_per_block() as u64).saturating_mul(h.layer_size.0 as u64)
                }
            };
            texels.saturating_mul(h.channels.bytes_per_pixel as u64).saturating_mul(4)
        })
        .max()
        .unwrap_or(0)
}

/// File extensions of the images Kiln's image decoder reads (lower case, no dot): what a dropped
/// file must end with to be taken as a texture.
pub const IMAGE_EXTENSIONS: [&str; 5] = ["png", "jpg", "jpeg", "exr", "hdr"];

/// Decodes an image file's `bytes` (the format is read from its first bytes), refusing one whose
/// decode and mip chain would exceed the memory limit before allocating for it.
pub fn decode(bytes: &[u8]) -> Result<DynamicImage, MapImageError> {
    let decode_err = |e: image::ImageError| MapImageError::Decode { message: e.to_string() };
    let reader = image::ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| MapImageError::Decode { message: e.to_string() })?;
    let exr = reader.format() == Some(image::ImageFormat::OpenExr);
    let (width, height) = reader.into_dimensions().map_err(decode_err)?;
    if width == 0 || height == 0 {
        return Err(MapImageError::Empty { width, height });
    }
    let exr_blocks = if exr { exr_block_bytes(bytes) } else { 0 };
    let (need, limit) = (peak_bytes(width, height).saturating_add(exr_blocks), limits::memory_limit());
    if exr_blocks > limit / 2 {
        return Err(MapImageError::ExrBlocksOverLimit { need: exr_blocks, limit });
    }
    if need > limit {
        return Err(MapImageError::OverMemoryLimit { width, height, need, limit });
    }
    let mut reader = image::ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| MapImageError::Decode { message: e.to_string() })?;
    let mut decoder_limits = image::Limits::default();
    decoder_limits.max_alloc = Some(limit);
    reader.limits(decoder_limits);
    let img = reader.decode().map_err(decode_err)?;
    // A decoder may report one size in its header and deliver another.
    if img.width() != width || img.height() != height {
        return Err(MapImageError::Decode {
            message: format!(
                "the header says {width}×{height} but {}×{} texels were decoded",
                img.width(),
                img.height()
            ),
        });
    }
    Ok(img)
}

/// The sRGB transfer function's inverse (IEC 61966-2-1).
pub fn linear_from_srgb(c: f32) -> f32 {
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

pub fn srgb_from_linear(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.0031308 { c * 12.92 } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }
}

/// Whether the decoded image holds float (linear, possibly > 1) values.
pub fn is_float(img: &DynamicImage) -> bool {
    matches!(img, DynamicImage::ImageRgb32F(_) | DynamicImage::ImageRgba32F(_))
}

/// The mip chain as RGBA8 (or RGBA16F for float images), each level filtered from the full
/// image in linear light.
pub fn mip_chain(img: &DynamicImage, srgb: bool) -> Vec<MipLevel> {
    let float = is_float(img);
    let srgb = srgb && !float;
    let mut linear: Rgba32FImage = img.to_rgba32f();
    if float {
        // Non-finite or negative texels would poison every mip level above them.
        for p in linear.pixels_mut() {
            for c in &mut p.0 {
                *c = if c.is_finite() { c.clamp(0.0, crate::settings::F16_MAX) } else { 0.0 };
            }
        }
    }
    if srgb {
        for p in linear.pixels_mut() {
            for c in &mut p.0[..3] {
                *c = linear_from_srgb(*c);
            }
        }
    }
    let (w0, h0) = linear.dimensions();
    let levels = 32 - w0.max(h0).max(1).leading_zeros();
    let encode = |level: &Rgba32FImage| -> Vec<u8> {
        if float {
            let halves: Vec<half::f16> = level.pixels().flat_map(|p| p.0.map(half::f16::from_f32)).collect();
            return bytemuck::cast_slice(&halves).to_vec();
        }
        level
            .pixels()
            .flat_map(|p| {
                let [r, g, b, a] = p.0;
                let enc = |c: f32| {
                    if srgb { srgb_from_linear(c) } else { c.clamp(0.0, 1.0) }
                };
                [enc(r), enc(g), enc(b), a.clamp(0.0, 1.0)].map(|c| (c * 255.0 + 0.5) as u8)
            })
            .collect()
    };
    let mut out = vec![MipLevel { width: w0, height: h0, bytes: encode(&linear) }];
    for level in 1..levels {
        let (w, h) = ((w0 >> level).max(1), (h0 >> level).max(1));
        let scaled = image::imageops::resize(&linear, w, h, FilterType::Triangle);
        out.push(MipLevel { width: w, height: h, bytes: encode(&scaled) });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png(width: u32, height: u32) -> Vec<u8> {
        let img = image::RgbaImage::from_pixel(width, height, image::Rgba([200, 100, 50, 255]));
        let mut out = Vec::new();
        img.write_to(&mut Cursor::new(&mut out), image::ImageFormat::Png).unwrap();
        out
    }

    #[test]
    fn a_map_over_the_memory_limit_is_refused_before_it_is_decoded() {
        // 1024² needs about 58 MiB at the peak; the limit here is the default 4 GiB.
        assert!(decode(&png(1024, 1024)).is_ok());
        assert!(peak_bytes(1024, 1024) < limits::DEFAULT_MEMORY_LIMIT);
        // A 16384×16384 image only states its size in the header; the check needs no texels.
        assert!(peak_bytes(16384, 16384) > limits::DEFAULT_MEMORY_LIMIT);
    }

    #[test]
    fn a_truncated_image_is_a_decode_error() {
        let bytes = png(64, 64);
        let e = decode(&bytes[..bytes.len() / 2]).unwrap_err();
        assert!(matches!(e, MapImageError::Decode { .. }), "{e}");
    }

    #[test]
    fn an_exr_declaring_huge_tiles_is_refused_before_its_blocks_are_read() {
        // A 4×2 image whose header declares 65536² tiles: exr would size a chunk buffer from it.
        let img = image::Rgba32FImage::from_pixel(4, 2, image::Rgba([1.0, 0.5, 0.25, 1.0]));
        let layer = exr::image::Layer::new(
            (4, 2),
            exr::meta::header::LayerAttributes::default(),
            exr::image::Encoding {
                compression: exr::compression::Compression::Uncompressed,
                blocks: exr::image::Blocks::Tiles(exr::math::Vec2(65536, 65536)),
                line_order: exr::meta::attribute::LineOrder::Increasing,
            },
            exr::image::SpecificChannels::rgba(|exr::math::Vec2(x, y)| {
                let p = img.get_pixel(x as u32, y as u32).0;
                (p[0], p[1], p[2], p[3])
            }),
        );
        let mut bytes = Vec::new();
        exr::image::write::WritableImage::write(&exr::image::Image::from_layer(layer))
            .to_buffered(Cursor::new(&mut bytes))
            .unwrap();
        assert!(exr_block_bytes(&bytes) > limits::DEFAULT_MEMORY_LIMIT);
        let e = decode(&bytes).unwrap_err();
        assert!(matches!(e, MapImageError::ExrBlocksOverLimit { .. }), "{e}");
        // The same image in ordinary 64² tiles decodes.
        let mut small = Vec::new();
        image::DynamicImage::ImageRgba32F(img)
            .write_to(&mut Cursor::new(&mut small), image::ImageFormat::OpenExr)
            .unwrap();
        assert!(decode(&small).is_ok());
    }

    #[test]
    fn the_mip_chain_halves_down_to_one_texel() {
        let img = image::load_from_memory(&png(8, 2)).unwrap();
        let chain = mip_chain(&img, true);
        let sizes: Vec<(u32, u32)> = chain.iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, [(8, 2), (4, 1), (2, 1), (1, 1)]);
        assert!(chain.iter().all(|l| l.bytes.len() == (l.width * l.height * 4) as usize));
        // A constant colour stays that colour at every level (filtered in linear light).
        assert!(chain.iter().all(|l| l.bytes[..4] == [200, 100, 50, 255]), "{:?}", chain[3].bytes);
    }
}
