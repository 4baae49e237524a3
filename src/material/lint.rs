//! Material lint: likely authoring mistakes in a material's maps and constants, as warnings.
//!
//! Nothing here stops a render; each check is a heuristic with its threshold stated:
//!
//! - **albedo tagged linear, looking sRGB**: the file says its values are linear (EXR/HDR, or a
//!   PNG whose `gAMA` chunk is 1.0) but their mean is above 0.3. Linear-light albedos of real
//!   materials average well below that (charcoal 0.04, grass 0.2, fresh snow 0.8 is the rare
//!   exception), sRGB-encoded ones around 0.4–0.6. (Kiln reads float images as linear and
//!   8/16-bit albedo images as sRGB, whatever a PNG's `gAMA` says.)
//! - **metallic not near 0 or 1**: more than 10% of the metallic map's texels (in its channel),
//!   or the constant, lie in (0.1, 0.9). Real surfaces are metal or not; in-between values only
//!   belong at transitions and under dirt.
//! - **normal map not unit length**: more than 5% of texels decode (2c − 1) to a vector whose
//!   length is off 1 by more than 0.1 (8-bit quantisation alone gives < 0.01).
//! - **normal map looks DirectX-style (Y down)**: the slopes a height field gives are
//!   integrable (∂p/∂y = ∂q/∂x). The map's integrability error with green flipped is under half
//!   its error as stored, on a map with enough relief to tell (the mean slope above 0.02).
//! - **map sizes differ**: the material's maps do not all have the same dimensions.

use image::DynamicImage;
use serde::Serialize;

use super::{MapSlot, MapSource, Material};

/// One problem with one material.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MaterialWarning {
    /// The material's name.
    pub material: String,
    /// The map concerned (`albedo_map`, …), if the warning is about one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map: Option<String>,
    pub message: String,
}

impl std::fmt::Display for MaterialWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match &self.map {
            Some(m) => write!(f, "material `{}` {m}: {}", self.material, self.message),
            None => write!(f, "material `{}`: {}", self.material, self.message),
        }
    }
}

/// Whether an encoded image file declares linear values (EXR/HDR, or PNG `gAMA` = 1.0).
pub fn tagged_linear(bytes: &[u8]) -> bool {
    if bytes.starts_with(b"\x76\x2f\x31\x01") || bytes.starts_with(b"#?RADIANCE") || bytes.starts_with(b"#?RGBE") {
        return true;
    }
    if !bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        return false;
    }
    let mut at = 8;
    while at + 8 <= bytes.len() {
        let len = u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
        let kind = &bytes[at + 4..at + 8];
        let data = bytes.get(at + 8..at + 8 + len);
        match (kind, data) {
            // An sRGB or ICC chunk overrides gAMA.
            (b"sRGB" | b"iCCP", _) => return false,
            (b"gAMA", Some(d)) if d.len() == 4 => {
                // Stored as 100000 / gamma of the encoding: 100000 is linear.
                let g = u32::from_be_bytes(d.try_into().unwrap());
                if (95_000..=105_000).contains(&g) {
                    return true;
                }
            }
            (b"IDAT" | b"IEND", _) => return false,
            _ => {}
        }
        at += 12 + len;
    }
    false
}

fn fraction(values: impl Iterator<Item = bool>) -> f32 {
    let (mut hit, mut n) = (0usize, 0usize);
    for v in values {
        hit += v as usize;
        n += 1;
    }
    if n == 0 { 0.0 } else { hit as f32 / n as f32 }
}

/// Tangent-space slopes (p, q) = (−x/z, −y/z) of a normal map, y pointing up the image.
fn slopes(img: &DynamicImage) -> (u32, u32, Vec<[f32; 2]>) {
    let rgb = img.to_rgb32f();
    let (w, h) = rgb.dimensions();
    let s = rgb
        .pixels()
        .map(|p| {
            let [x, y, z] = p.0.map(|c| c * 2.0 - 1.0);
            let z = z.max(1e-3);
            [-x / z, -y / z]
        })
        .collect();
    (w, h, s)
}

/// Integrability errors of a normal map as stored (OpenGL, +Y up) and with green flipped.
pub fn integrability_errors(img: &DynamicImage) -> (f64, f64, f64) {
    let (w, h, s) = slopes(img);
    if w < 3 || h < 3 {
        return (0.0, 0.0, 0.0);
    }
    let at = |x: u32, y: u32| s[(y * w + x) as usize];
    let (mut gl, mut dx, mut relief) = (0.0f64, 0.0f64, 0.0f64);
    let mut n = 0.0;
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            // Up the image is −y in pixel rows.
            let dp_dup = (at(x, y - 1)[0] - at(x, y + 1)[0]) as f64 * 0.5;
            let dq_dx = (at(x + 1, y)[1] - at(x - 1, y)[1]) as f64 * 0.5;
            gl += (dp_dup - dq_dx).powi(2);
            dx += (dp_dup + dq_dx).powi(2);
            let [p, q] = at(x, y);
            relief += ((p * p + q * q) as f64).sqrt();
            n += 1.0;
        }
    }
    (gl / n, dx / n, relief / n)
}

/// The warnings for `m`. `load` gives the encoded bytes and decoded image of a map; a map that
/// cannot be loaded is skipped here (rendering reports it as an error).
/// Gives a map's encoded bytes and decoded image, or `None` when it cannot be read.
pub type MapLoader<'a> = dyn Fn(&MapSource) -> Option<(Vec<u8>, DynamicImage)> + 'a;

pub fn lint(m: &Material, load: &MapLoader) -> Vec<MaterialWarning> {
    let mut out = Vec::new();
    let warn = |out: &mut Vec<MaterialWarning>, slot: Option<MapSlot>, message: String| {
        out.push(MaterialWarning { material: m.name.clone(), map: slot.map(|s| s.key().to_string()), message });
    };
    let mut sizes: Vec<(MapSlot, (u32, u32))> = Vec::new();
    let mut seen: Vec<(&MapSource, (u32, u32))> = Vec::new();
    let metallic_map = m.map(MapSlot::Metallic).is_some();
    if !metallic_map && m.metallic > 0.1 && m.metallic < 0.9 {
        warn(&mut out, None, format!("metallic = {} is neither near 0 nor near 1", m.metallic));
    }
    for (slot, source) in &m.maps {
        let Some((bytes, img)) = load(source) else { continue };
        let size = (img.width(), img.height());
        if !seen.iter().any(|(s, _)| *s == source) {
            seen.push((source, size));
        }
        sizes.push((*slot, size));
        match slot {
            MapSlot::Albedo => {
                if tagged_linear(&bytes) {
                    let rgb = img.to_rgb32f();
                    let sum: f64 = rgb.pixels().map(|p| (p.0[0] + p.0[1] + p.0[2]) as f64 / 3.0).sum();
                    let mean = sum / (rgb.width() as f64 * rgb.height() as f64).max(1.0);
                    if mean > 0.3 {
                        warn(
                            &mut out,
                            Some(*slot),
                            format!(
                                "the file is tagged linear but its values look sRGB-encoded (mean {mean:.2} > 0.3); \
                                 check how it was exported"
                            ),
                        );
                    }
                }
            }
            MapSlot::Metallic => {
                let mask = m.metallic_channel.mask();
                let rgba = img.to_rgba32f();
                let between = fraction(rgba.pixels().map(|p| {
                    let v: f32 = p.0.iter().zip(mask).map(|(a, b)| a * b).sum::<f32>() * m.metallic;
                    v > 0.1 && v < 0.9
                }));
                if between > 0.1 {
                    warn(
                        &mut out,
                        Some(*slot),
                        format!(
                            "{:.0}% of texels are between 0.1 and 0.9; metalness is 0 or 1 except at transitions",
                            between * 100.0
                        ),
                    );
                }
            }
            MapSlot::Normal => {
                let rgb = img.to_rgb32f();
                let off = fraction(rgb.pixels().map(|p| {
                    let [x, y, z] = p.0.map(|c| c * 2.0 - 1.0);
                    ((x * x + y * y + z * z).sqrt() - 1.0).abs() > 0.1
                }));
                if off > 0.05 {
                    warn(
                        &mut out,
                        Some(*slot),
                        format!("{:.0}% of texels are not unit vectors (length off by more than 0.1)", off * 100.0),
                    );
                }
                let (gl, dx, relief) = integrability_errors(&img);
                if relief > 0.02 && dx < 0.5 * gl {
                    warn(
                        &mut out,
                        Some(*slot),
                        format!(
                            "looks DirectX-style (green = Y down): its slopes are integrable with green flipped \
                             (error {dx:.2e} vs {gl:.2e} as stored); Kiln expects OpenGL (+Y up)"
                        ),
                    );
                }
            }
            _ => {}
        }
    }
    if seen.windows(2).any(|w| w[0].1 != w[1].1) {
        let list: Vec<String> = sizes.iter().map(|(s, (w, h))| format!("{} {w}×{h}", s.key())).collect();
        warn(&mut out, None, format!("map sizes differ: {}", list.join(", ")));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assets::AssetPath;
    use crate::material::MaterialDesc;
    use image::{Rgb, RgbImage};

    fn repo() -> std::path::PathBuf {
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
    }

    /// Lints the material `toml` whose map paths resolve against `dir`.
    fn lint_toml(dir: &std::path::Path, toml: &str) -> Vec<MaterialWarning> {
        let desc: MaterialDesc = toml::from_str(toml).unwrap();
        let m = desc.resolve("m", &AssetPath::File(dir.to_path_buf())).unwrap();
        lint(&m, &|s| match s {
            MapSource::File(p) => {
                let bytes = p.read_bytes().ok()?;
                let img = crate::map_image::decode(&bytes).ok()?;
                Some((bytes, img))
            }
            MapSource::Gltf { .. } => None,
        })
    }

    fn crc32(data: &[u8]) -> u32 {
        let mut c = 0xffff_ffffu32;
        for &b in data {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 { 0xedb8_8320 ^ (c >> 1) } else { c >> 1 };
            }
        }
        !c
    }

    /// A PNG of `img` with a gAMA chunk declaring `gamma_x100000` inserted after IHDR.
    fn png_with_gamma(img: &RgbImage, gamma_x100000: u32) -> Vec<u8> {
        let mut png = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
        let ihdr_end = 8 + 12 + 13;
        let mut chunk = Vec::new();
        chunk.extend_from_slice(&4u32.to_be_bytes());
        let body: Vec<u8> = b"gAMA".iter().copied().chain(gamma_x100000.to_be_bytes()).collect();
        chunk.extend_from_slice(&body);
        chunk.extend_from_slice(&crc32(&body).to_be_bytes());
        png.splice(ihdr_end..ihdr_end, chunk);
        png
    }

    #[test]
    fn albedo_tagged_linear_but_bright_is_flagged() {
        let dir = tempfile::tempdir().unwrap();
        let bright = RgbImage::from_pixel(8, 8, Rgb([150, 140, 130]));
        let dark = RgbImage::from_pixel(8, 8, Rgb([20, 18, 16]));
        std::fs::write(dir.path().join("lin.png"), png_with_gamma(&bright, 100_000)).unwrap();
        std::fs::write(dir.path().join("dark_lin.png"), png_with_gamma(&dark, 100_000)).unwrap();
        std::fs::write(dir.path().join("gamma22.png"), png_with_gamma(&bright, 45_455)).unwrap();
        bright.save(dir.path().join("plain.png")).unwrap();
        let w = lint_toml(dir.path(), "albedo_map = \"lin.png\"");
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].message.contains("tagged linear") && w[0].map.as_deref() == Some("albedo_map"));
        for quiet in ["dark_lin.png", "gamma22.png", "plain.png"] {
            assert_eq!(lint_toml(dir.path(), &format!("albedo_map = \"{quiet}\"")), vec![], "{quiet}");
        }
    }

    #[test]
    fn metallic_between_0_and_1_is_flagged() {
        let dir = tempfile::tempdir().unwrap();
        RgbImage::from_fn(8, 8, |x, _| if x < 4 { Rgb([0; 3]) } else { Rgb([128; 3]) })
            .save(dir.path().join("half.png"))
            .unwrap();
        RgbImage::from_fn(8, 8, |x, _| if x < 4 { Rgb([0; 3]) } else { Rgb([255; 3]) })
            .save(dir.path().join("binary.png"))
            .unwrap();
        assert_eq!(lint_toml(dir.path(), "metallic_map = \"half.png\"").len(), 1);
        assert_eq!(lint_toml(dir.path(), "metallic_map = \"binary.png\""), vec![]);
        assert_eq!(lint_toml(dir.path(), "metallic = 0.5").len(), 1);
        assert_eq!(lint_toml(dir.path(), "metallic = 1.0"), vec![]);
        // The channel a packed map names is the one checked: red is binary, green is not.
        RgbImage::from_fn(8, 8, |x, _| Rgb([if x < 4 { 0 } else { 255 }, 128, 0]))
            .save(dir.path().join("packed.png"))
            .unwrap();
        assert_eq!(lint_toml(dir.path(), "metallic_map = { path = \"packed.png\", channel = \"r\" }"), vec![]);
        assert_eq!(lint_toml(dir.path(), "metallic_map = { path = \"packed.png\", channel = \"g\" }").len(), 1);
    }

    #[test]
    fn normal_maps_flag_non_unit_and_directx_style_texels() {
        let dir = tempfile::tempdir().unwrap();
        let gl = image::open(repo().join("assets/models/textured_cube_normal.png")).unwrap().to_rgb8();
        gl.save(dir.path().join("gl.png")).unwrap();
        let mut dx = gl.clone();
        for p in dx.pixels_mut() {
            p.0[1] = 255 - p.0[1];
        }
        dx.save(dir.path().join("dx.png")).unwrap();
        RgbImage::from_pixel(8, 8, Rgb([128, 128, 128])).save(dir.path().join("grey.png")).unwrap();
        assert_eq!(lint_toml(dir.path(), "normal_map = \"gl.png\""), vec![]);
        let w = lint_toml(dir.path(), "normal_map = \"dx.png\"");
        assert!(w.len() == 1 && w[0].message.contains("DirectX"), "{w:?}");
        let w = lint_toml(dir.path(), "normal_map = \"grey.png\"");
        assert!(w.len() == 1 && w[0].message.contains("not unit"), "{w:?}");
        // The shipped tiles normal map is OpenGL-style.
        let tiles = repo().join("assets/textures");
        assert_eq!(lint_toml(&tiles, "normal_map = \"tiles_normal.png\""), vec![]);
    }

    #[test]
    fn maps_of_different_sizes_are_flagged() {
        let dir = tempfile::tempdir().unwrap();
        RgbImage::from_pixel(16, 16, Rgb([100; 3])).save(dir.path().join("a.png")).unwrap();
        RgbImage::from_pixel(8, 8, Rgb([100; 3])).save(dir.path().join("r.png")).unwrap();
        let w = lint_toml(dir.path(), "albedo_map = \"a.png\"\nroughness_map = \"r.png\"");
        assert!(w.len() == 1 && w[0].message.contains("16×16") && w[0].message.contains("8×8"), "{w:?}");
        assert_eq!(lint_toml(dir.path(), "albedo_map = \"a.png\"\nroughness_map = \"a.png\""), vec![]);
    }
}
