//! Environment maps as plain data: decoding an equirectangular image into linear radiance, the
//! direction convention, and the order-2 spherical-harmonic irradiance. No GPU: the renderer
//! uploads and prefilters what this module returns, and the f64 reference samples it directly.
//!
//! # Orientation (Kiln's convention; the formats do not agree)
//!
//! For a world direction d with +Y up, `u = 0.5 + atan2(d.x, −d.z)/(2π)` and `v = acos(d.y)/π`,
//! with (0, 0) the image's top-left corner. The centre of the image is −Z (what the default
//! camera looks at) and +X is at u = 0.75. `rotation_deg` turns the environment right-handed
//! about +Y (a positive angle carries +X toward −Z); it is applied at lookup, as
//! [`map_from_world`].

use std::f64::consts::PI;
use std::io::Cursor;

use glam::DVec3;

use crate::assets::{AssetError, AssetPath};
use crate::image_f32::ImageF32;

/// The largest map accepted, texels per side. A 16k map would take 2 GiB as f32 RGBA before
/// it is reduced to a cube of at most 2048 texels a face; downsample it first.
pub const MAX_MAP_SIDE: u32 = 8192;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnvironmentError {
    #[error(transparent)]
    Asset(#[from] AssetError),
    #[error("{}: environment map: unsupported file type (use .hdr or .exr; .png and .jpg are read as sRGB)", path.display())]
    UnknownFormat { path: std::path::PathBuf },
    #[error("{}: environment map: cannot decode: {message}", path.display())]
    Decode { path: std::path::PathBuf, message: String },
    #[error("{}: environment map is {width}×{height} texels; it must have at least one", path.display())]
    Empty { path: std::path::PathBuf, width: u32, height: u32 },
    #[error(
        "{}: environment map is {width}×{height} texels; at most {max}×{max} are accepted (downsample it first)",
        path.display(),
        max = MAX_MAP_SIDE
    )]
    TooLarge { path: std::path::PathBuf, width: u32, height: u32 },
    #[error(
        "{}: environment map is {width}×{height} texels; decoding it needs about {}, over the memory limit of {} \
         (raise it with --memory-limit, or downsample the map)",
        path.display(), crate::limits::show(*need), crate::limits::show(*limit)
    )]
    OverMemoryLimit { path: std::path::PathBuf, width: u32, height: u32, need: u64, limit: u64 },
}

/// Something about a map that was repaired or is worth knowing; the map still renders.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum EnvironmentWarning {
    /// NaN or ±Inf texels, replaced by black.
    NonFinite { count: usize },
    /// Texels with a negative channel (lossy EXR compression rings below zero), clamped to 0.
    Negative { count: usize },
    /// An 8-bit image, read as sRGB: its highlights are clipped at 1, so it cannot light a
    /// scene as an HDR map does.
    LowDynamicRange,
}

impl std::fmt::Display for EnvironmentWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            EnvironmentWarning::NonFinite { count } => write!(f, "{count} NaN/Inf texels replaced by black"),
            EnvironmentWarning::Negative { count } => write!(f, "{count} texels with a negative channel clamped to 0"),
            EnvironmentWarning::LowDynamicRange => {
                write!(f, "8-bit map read as sRGB: its highlights are clipped at 1 (use .hdr or .exr)")
            }
        }
    }
}

/// A decoded equirectangular map: linear radiance (alpha 1), every texel finite and ≥ 0.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvironmentMap {
    pub source: AssetPath,
    pub image: ImageF32,
    pub warnings: Vec<EnvironmentWarning>,
    /// Of the decoded texels: what the renderer's prefilter cache is keyed by.
    pub content_hash: u64,
}

impl EnvironmentMap {
    /// Reads and decodes the map at `source`.
    pub fn load(source: &AssetPath) -> Result<Self, EnvironmentError> {
        let bytes = source.read_bytes()?;
        Self::decode(source.clone(), &bytes)
    }

    /// Decodes `bytes`, which came from `source` (its extension picks the format).
    pub fn decode(source: AssetPath, bytes: &[u8]) -> Result<Self, EnvironmentError> {
        let path = source.display_path();
        let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
        let format = match ext.as_str() {
            "exr" => image::ImageFormat::OpenExr,
            "hdr" => image::ImageFormat::Hdr,
            "png" => image::ImageFormat::Png,
            "jpg" | "jpeg" => image::ImageFormat::Jpeg,
            _ => return Err(EnvironmentError::UnknownFormat { path }),
        };
        let decode_err = |e: image::ImageError| EnvironmentError::Decode { path: path.clone(), message: e.to_string() };
        let mut reader = image::ImageReader::with_format(Cursor::new(bytes), format);
        let (width, height) = reader.into_dimensions().map_err(decode_err)?;
        if width == 0 || height == 0 {
            return Err(EnvironmentError::Empty { path, width, height });
        }
        if width > MAX_MAP_SIDE || height > MAX_MAP_SIDE {
            return Err(EnvironmentError::TooLarge { path, width, height });
        }
        // The decoded image, its RGBA f32 copy and the texel list: 16 bytes a texel each.
        let blocks = if format == image::ImageFormat::OpenExr { crate::map_image::exr_block_bytes(bytes) } else { 0 };
        let need = (width as u64 * height as u64).saturating_mul(48).saturating_add(blocks);
        let limit = crate::limits::memory_limit();
        if need > limit {
            return Err(EnvironmentError::OverMemoryLimit { path, width, height, need, limit });
        }
        reader = image::ImageReader::with_format(Cursor::new(bytes), format);
        let mut decoder_limits = image::Limits::default();
        decoder_limits.max_alloc = Some(limit);
        reader.limits(decoder_limits);
        let decoded = reader.decode().map_err(decode_err)?;
        let ldr = !matches!(decoded.color(), image::ColorType::Rgb32F | image::ColorType::Rgba32F);
        let rgba = decoded.to_rgba32f();
        let mut texels: Vec<[f32; 4]> = rgba.pixels().map(|p| [p[0], p[1], p[2], 1.0]).collect();
        let mut warnings = Vec::new();
        if ldr {
            for t in &mut texels {
                for c in &mut t[..3] {
                    *c = crate::map_image::linear_from_srgb(*c);
                }
            }
            warnings.push(EnvironmentWarning::LowDynamicRange);
        }
        let (nonfinite, negative) = sanitize(&mut texels);
        if nonfinite > 0 {
            warnings.push(EnvironmentWarning::NonFinite { count: nonfinite });
        }
        if negative > 0 {
            warnings.push(EnvironmentWarning::Negative { count: negative });
        }
        let image = ImageF32 { width, height, texels };
        let content_hash = content_hash(&image);
        Ok(EnvironmentMap { source, image, warnings, content_hash })
    }

    /// A map of constant radiance (the white furnace), `width`×`height` texels.
    pub fn constant(radiance: [f32; 3], width: u32, height: u32) -> Self {
        let image = ImageF32 {
            width,
            height,
            texels: vec![[radiance[0], radiance[1], radiance[2], 1.0]; (width * height) as usize],
        };
        let content_hash = content_hash(&image);
        EnvironmentMap { source: AssetPath::Builtin("constant".into()), image, warnings: Vec::new(), content_hash }
    }

    /// From texels already in linear radiance (sanitised like a decoded file).
    pub fn from_image(source: AssetPath, mut image: ImageF32) -> Self {
        let (nonfinite, negative) = sanitize(&mut image.texels);
        let mut warnings = Vec::new();
        if nonfinite > 0 {
            warnings.push(EnvironmentWarning::NonFinite { count: nonfinite });
        }
        if negative > 0 {
            warnings.push(EnvironmentWarning::Negative { count: negative });
        }
        let content_hash = content_hash(&image);
        EnvironmentMap { source, image, warnings, content_hash }
    }

    /// Radiance seen along map direction `d` (unit), bilinear between texel centres; u wraps
    /// and v clamps.
    pub fn radiance(&self, d: DVec3) -> DVec3 {
        let (u, v) = uv_from_direction(d);
        let (w, h) = (self.image.width as i64, self.image.height as i64);
        let x = u * w as f64 - 0.5;
        let y = (v * h as f64 - 0.5).clamp(0.0, (h - 1) as f64);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let texel = |xi: i64, yi: i64| {
            let t = self.image.texels[(yi.clamp(0, h - 1) * w + xi.rem_euclid(w)) as usize];
            DVec3::new(t[0] as f64, t[1] as f64, t[2] as f64)
        };
        let (x0, y0) = (x0 as i64, y0 as i64);
        let top = texel(x0, y0).lerp(texel(x0 + 1, y0), fx);
        let bottom = texel(x0, y0 + 1).lerp(texel(x0 + 1, y0 + 1), fx);
        top.lerp(bottom, fy)
    }
}

/// Replaces non-finite texels by black and clamps negative channels; returns both counts.
fn sanitize(texels: &mut [[f32; 4]]) -> (usize, usize) {
    let (mut nonfinite, mut negative) = (0, 0);
    for t in texels {
        if t[..3].iter().any(|c| !c.is_finite()) {
            nonfinite += 1;
            *t = [0.0, 0.0, 0.0, 1.0];
        } else if t[..3].iter().any(|c| *c < 0.0) {
            negative += 1;
            for c in &mut t[..3] {
                *c = c.max(0.0);
            }
        }
        t[3] = 1.0;
    }
    (nonfinite, negative)
}

fn content_hash(image: &ImageF32) -> u64 {
    let texels = crate::shaders::content_hash(bytemuck::cast_slice(&image.texels));
    texels ^ ((image.width as u64) << 32 | image.height as u64).rotate_left(17)
}

/// The map coordinates of direction `d` (any length but zero): u in [0, 1), v in [0, 1].
pub fn uv_from_direction(d: DVec3) -> (f64, f64) {
    let d = d.normalize();
    let u = 0.5 + d.x.atan2(-d.z) / (2.0 * PI);
    let v = d.y.clamp(-1.0, 1.0).acos() / PI;
    (u.rem_euclid(1.0), v)
}

/// The unit direction at map coordinates (u, v).
pub fn direction_from_uv(u: f64, v: f64) -> DVec3 {
    let phi = (u - 0.5) * 2.0 * PI;
    let theta = v * PI;
    let s = theta.sin();
    DVec3::new(s * phi.sin(), theta.cos(), -s * phi.cos())
}

/// The map direction a world direction looks up, for an environment turned by `rotation_deg`
/// about +Y (right-handed: a positive angle carries +X toward −Z).
pub fn map_from_world(world: DVec3, rotation_deg: f64) -> DVec3 {
    let (s, c) = (-rotation_deg.to_radians()).sin_cos();
    rotate_y(world, s, c)
}

/// The world direction of map direction `map` (the inverse of [`map_from_world`]).
pub fn world_from_map(map: DVec3, rotation_deg: f64) -> DVec3 {
    let (s, c) = rotation_deg.to_radians().sin_cos();
    rotate_y(map, s, c)
}

/// Right-handed rotation about +Y by the angle with sine `s` and cosine `c`.
fn rotate_y(d: DVec3, s: f64, c: f64) -> DVec3 {
    DVec3::new(c * d.x + s * d.z, d.y, -s * d.x + c * d.z)
}

/// The real SH basis of bands 0–2 at unit direction `d`, in the order
/// Y00, Y1−1 (y), Y10 (z), Y11 (x), Y2−2 (xy), Y2−1 (yz), Y20, Y21 (xz), Y22 — the same order
/// as `environment_sh` in scene_types.wgsl.
pub fn sh9_basis(d: DVec3) -> [f64; 9] {
    let (x, y, z) = (d.x, d.y, d.z);
    [
        0.282_094_791_773_878_1,
        0.488_602_511_902_919_9 * y,
        0.488_602_511_902_919_9 * z,
        0.488_602_511_902_919_9 * x,
        1.092_548_430_592_079_2 * x * y,
        1.092_548_430_592_079_2 * y * z,
        0.315_391_565_252_520_0 * (3.0 * z * z - 1.0),
        1.092_548_430_592_079_2 * x * z,
        0.546_274_215_296_039_6 * (x * x - y * y),
    ]
}

/// The band of each SH coefficient above.
const SH9_BAND: [usize; 9] = [0, 1, 1, 1, 2, 2, 2, 2, 2];

/// Irradiance as order-2 spherical harmonics (Ramamoorthi and Hanrahan 2001): the map projected
/// onto the 9 basis functions, solid-angle weighted, each band scaled by its clamped-cosine
/// convolution constant Â0 = π, Â1 = 2π/3, Â2 = π/4. Evaluating gives E(n) in map space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShIrradiance {
    /// E(n) = Σ coefficients[i]·Y_i(n), per channel.
    pub coefficients: [DVec3; 9],
}

impl ShIrradiance {
    pub fn project(map: &ImageF32) -> Self {
        let (w, h) = (map.width as usize, map.height as usize);
        let mut radiance = [DVec3::ZERO; 9];
        for j in 0..h {
            // The exact solid angle of a texel row: Δφ·(cos θ0 − cos θ1).
            let (t0, t1) = (PI * j as f64 / h as f64, PI * (j + 1) as f64 / h as f64);
            let d_omega = (2.0 * PI / w as f64) * (t0.cos() - t1.cos());
            for i in 0..w {
                let d = direction_from_uv((i as f64 + 0.5) / w as f64, (j as f64 + 0.5) / h as f64);
                let t = map.texels[j * w + i];
                let l = DVec3::new(t[0] as f64, t[1] as f64, t[2] as f64) * d_omega;
                for (k, y) in sh9_basis(d).into_iter().enumerate() {
                    radiance[k] += l * y;
                }
            }
        }
        let convolution = [PI, 2.0 * PI / 3.0, PI / 4.0];
        let coefficients = std::array::from_fn(|k| radiance[k] * convolution[SH9_BAND[k]]);
        ShIrradiance { coefficients }
    }

    /// Irradiance E at map-space normal `n` (unit), not clamped: order 2 can ring below zero on
    /// the far side of a bright source.
    pub fn irradiance(&self, n: DVec3) -> DVec3 {
        sh9_basis(n).into_iter().zip(self.coefficients).map(|(y, c)| c * y).sum()
    }
}

/// Brute-force irradiance E(n) = ∫ L(ω) max(0, n·ω) dω over the map's texels (map space).
pub fn irradiance_exact(map: &ImageF32, n: DVec3) -> DVec3 {
    let (w, h) = (map.width as usize, map.height as usize);
    let mut e = DVec3::ZERO;
    for j in 0..h {
        let (t0, t1) = (PI * j as f64 / h as f64, PI * (j + 1) as f64 / h as f64);
        let d_omega = (2.0 * PI / w as f64) * (t0.cos() - t1.cos());
        for i in 0..w {
            let d = direction_from_uv((i as f64 + 0.5) / w as f64, (j as f64 + 0.5) / h as f64);
            let cos = n.dot(d);
            if cos > 0.0 {
                let t = map.texels[j * w + i];
                e += DVec3::new(t[0] as f64, t[1] as f64, t[2] as f64) * (d_omega * cos);
            }
        }
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_image_centre_is_minus_z_and_plus_x_is_to_its_right() {
        let (u, v) = uv_from_direction(DVec3::NEG_Z);
        assert!((u - 0.5).abs() < 1e-12 && (v - 0.5).abs() < 1e-12);
        let (u, _) = uv_from_direction(DVec3::X);
        assert!((u - 0.75).abs() < 1e-12);
        let (_, v) = uv_from_direction(DVec3::Y);
        assert!(v.abs() < 1e-12, "+Y is the top row");
    }

    #[test]
    fn direction_and_uv_are_inverse() {
        for (u, v) in [(0.1, 0.2), (0.5, 0.5), (0.9, 0.7), (0.75, 0.01)] {
            let (u2, v2) = uv_from_direction(direction_from_uv(u, v));
            assert!((u - u2).abs() < 1e-12 && (v - v2).abs() < 1e-12, "({u}, {v}) → ({u2}, {v2})");
        }
    }

    #[test]
    fn a_positive_rotation_carries_plus_x_toward_minus_z() {
        let w = world_from_map(DVec3::X, 90.0);
        assert!((w - DVec3::NEG_Z).length() < 1e-12, "{w}");
        let m = map_from_world(w, 90.0);
        assert!((m - DVec3::X).length() < 1e-12);
    }

    #[test]
    fn sh_irradiance_of_a_constant_map_is_pi_times_its_radiance() {
        // Exact solid angles make band 0 exact; the texel-centre quadrature leaks O(h²) into
        // band 2 (2.5e-4 at 64×32, 1.6e-5 at 256×128).
        let map = EnvironmentMap::constant([1.0, 2.0, 0.5], 256, 128).image;
        let sh = ShIrradiance::project(&map);
        assert!((sh.coefficients[0].x * 0.282_094_791_773_878_1 - PI).abs() < 1e-12, "band 0 is exact");
        for n in [DVec3::X, DVec3::Y, DVec3::NEG_Z, DVec3::new(1.0, -1.0, 1.0).normalize()] {
            let e = sh.irradiance(n);
            let expected = DVec3::new(PI, 2.0 * PI, 0.5 * PI);
            assert!(((e - expected) / expected).abs().max_element() < 5e-5, "{e}");
        }
    }

    #[test]
    fn sh_irradiance_is_exact_for_a_linear_sky() {
        // L(ω) = 1 + ω_y lies in bands 0–1, where order-2 SH is exact: E(n) = π + (2π/3)·n_y.
        let (w, h) = (256, 128);
        let texels = (0..h)
            .flat_map(|j| {
                (0..w).map(move |i| {
                    let d = direction_from_uv((i as f64 + 0.5) / w as f64, (j as f64 + 0.5) / h as f64);
                    let l = (1.0 + d.y) as f32;
                    [l, l, l, 1.0]
                })
            })
            .collect();
        let map = ImageF32 { width: w as u32, height: h as u32, texels };
        let sh = ShIrradiance::project(&map);
        for n in [DVec3::Y, DVec3::NEG_Y, DVec3::X, DVec3::new(0.3, 0.5, -0.8).normalize()] {
            let e = sh.irradiance(n).x;
            let expected = PI + 2.0 * PI / 3.0 * n.y;
            assert!((e - expected).abs() < 2e-3, "n = {n}: {e} vs {expected}");
        }
    }

    #[test]
    fn non_finite_and_negative_texels_are_repaired_and_counted() {
        let image = ImageF32 {
            width: 2,
            height: 2,
            texels: vec![[f32::NAN, 0.0, 0.0, 1.0], [f32::INFINITY, 1.0, 1.0, 1.0], [-1.0, 2.0, 3.0, 1.0], [1.0; 4]],
        };
        let map = EnvironmentMap::from_image(AssetPath::Builtin("test".into()), image);
        assert_eq!(
            map.warnings,
            [EnvironmentWarning::NonFinite { count: 2 }, EnvironmentWarning::Negative { count: 1 }]
        );
        assert_eq!(map.image.texels[2], [0.0, 2.0, 3.0, 1.0]);
        assert!(map.image.texels.iter().flatten().all(|c| c.is_finite() && *c >= 0.0));
    }

    #[test]
    fn an_unknown_extension_is_refused_by_name() {
        let e = EnvironmentMap::decode(AssetPath::File("sky.tga".into()), b"").unwrap_err();
        assert!(e.to_string().contains("sky.tga") && e.to_string().contains(".hdr or .exr"), "{e}");
    }
}
