//! Generates the maps of `materials/worn_tiles.toml` into `assets/textures/`.
//!
//! `cargo run --example make_textures`. The pattern is procedural (no downloaded data): a 4×4
//! grid of glazed tiles with rough grout, a brass inlay in the centre of every other tile, and a
//! normal map derived from the bevelled height field by central differences.

use image::{GrayImage, Luma, Rgb, RgbImage};

const SIZE: u32 = 256;
const TILES: u32 = 4;

/// Integer hash to [0, 1) (a small lowbias32 variant): deterministic value noise, no crate needed.
fn hash(x: u32, y: u32, seed: u32) -> f32 {
    let mut h = x.wrapping_mul(0x8da6_b343) ^ y.wrapping_mul(0xd816_3841) ^ seed.wrapping_mul(0xcb1a_b31f);
    h ^= h >> 16;
    h = h.wrapping_mul(0x7feb_352d);
    h ^= h >> 15;
    h = h.wrapping_mul(0x846c_a68b);
    h ^= h >> 16;
    (h >> 8) as f32 / (1u32 << 24) as f32
}

/// Smooth value noise with `cells` cells across the texture, tiling.
fn noise(u: f32, v: f32, cells: u32, seed: u32) -> f32 {
    let (x, y) = (u * cells as f32, v * cells as f32);
    let (x0, y0) = (x.floor() as i64, y.floor() as i64);
    let (fx, fy) = (x - x0 as f32, y - y0 as f32);
    let s = |t: f32| t * t * (3.0 - 2.0 * t);
    let at = |i: i64, j: i64| hash(i.rem_euclid(cells as i64) as u32, j.rem_euclid(cells as i64) as u32, seed);
    let a = at(x0, y0) + (at(x0 + 1, y0) - at(x0, y0)) * s(fx);
    let b = at(x0, y0 + 1) + (at(x0 + 1, y0 + 1) - at(x0, y0 + 1)) * s(fx);
    a + (b - a) * s(fy)
}

struct Texel {
    height: f32,
    albedo_linear: [f32; 3],
    roughness: f32,
    metallic: f32,
}

fn texel(x: u32, y: u32) -> Texel {
    let cell = SIZE / TILES;
    let (tx, ty) = (x / cell, y / cell);
    let (lx, ly) = ((x % cell) as f32 + 0.5, (y % cell) as f32 + 0.5);
    let c = cell as f32;
    let edge = lx.min(c - lx).min(ly).min(c - ly); // distance to the tile border, texels
    let grout = 3.0;
    let bevel = 4.0;
    let (u, v) = (x as f32 / SIZE as f32, y as f32 / SIZE as f32);
    let wear = noise(u, v, 16, 7) * 0.6 + noise(u, v, 64, 9) * 0.4;
    let inlay_r = ((lx - c / 2.0).powi(2) + (ly - c / 2.0).powi(2)).sqrt();
    let has_inlay = (tx + ty) % 2 == 0;
    if edge < grout {
        return Texel {
            height: 0.0,
            albedo_linear: [0.18, 0.17, 0.16].map(|g| g * (0.8 + 0.4 * wear)),
            roughness: 0.9,
            metallic: 0.0,
        };
    }
    let height = ((edge - grout) / bevel).min(1.0);
    if has_inlay && inlay_r < c * 0.18 {
        return Texel { height: 0.95, albedo_linear: [0.91, 0.78, 0.42], roughness: 0.25 + 0.2 * wear, metallic: 1.0 };
    }
    let tint = hash(tx, ty, 3);
    let base = [0.50 + 0.08 * tint, 0.36 + 0.06 * tint, 0.24 + 0.04 * tint];
    let glaze_wear = (wear - 0.55).max(0.0) * 2.0;
    Texel {
        height,
        albedo_linear: base.map(|b| b * (1.0 - 0.3 * glaze_wear) + 0.25 * glaze_wear),
        roughness: (0.12 + 0.5 * glaze_wear + 0.05 * noise(u, v, 128, 5)).min(1.0),
        metallic: 0.0,
    }
}

fn srgb_from_linear(c: f32) -> f32 {
    if c <= 0.0031308 { c * 12.92 } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }
}

fn main() {
    let out = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/textures");
    std::fs::create_dir_all(&out).expect("create assets/textures");
    let mut albedo = RgbImage::new(SIZE, SIZE);
    let mut roughness = GrayImage::new(SIZE, SIZE);
    let mut metallic = GrayImage::new(SIZE, SIZE);
    let mut normal = RgbImage::new(SIZE, SIZE);
    let q = |c: f32| (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
    let heights: Vec<f32> = (0..SIZE * SIZE).map(|i| texel(i % SIZE, i / SIZE).height).collect();
    let h = |x: i64, y: i64| heights[(y.rem_euclid(SIZE as i64) * SIZE as i64 + x.rem_euclid(SIZE as i64)) as usize];
    let strength = 2.0;
    for y in 0..SIZE {
        for x in 0..SIZE {
            let t = texel(x, y);
            albedo.put_pixel(x, y, Rgb(t.albedo_linear.map(|c| q(srgb_from_linear(c)))));
            roughness.put_pixel(x, y, Luma([q(t.roughness)]));
            metallic.put_pixel(x, y, Luma([q(t.metallic)]));
            let (xi, yi) = (x as i64, y as i64);
            // Image rows go down while +V (OpenGL convention) goes up, hence the sign of dy.
            let dx = (h(xi + 1, yi) - h(xi - 1, yi)) * 0.5 * strength;
            let dy = (h(xi, yi - 1) - h(xi, yi + 1)) * 0.5 * strength;
            let n = glam::Vec3::new(-dx, -dy, 1.0).normalize();
            normal.put_pixel(x, y, Rgb([q(n.x * 0.5 + 0.5), q(n.y * 0.5 + 0.5), q(n.z * 0.5 + 0.5)]));
        }
    }
    albedo.save(out.join("tiles_albedo.png")).expect("write albedo");
    roughness.save(out.join("tiles_roughness.png")).expect("write roughness");
    metallic.save(out.join("tiles_metallic.png")).expect("write metallic");
    normal.save(out.join("tiles_normal.png")).expect("write normal");
    println!("wrote 4 maps to {}", out.display());
}
