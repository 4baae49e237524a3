//! The f64 reference of environment lighting: the exact integral ∫ L(ω)·f(v, ω)·NoL dω at a
//! shading point, by Monte Carlo with multiple importance sampling, and the single-scattering
//! albedo that multiple-scattering compensation divides by.
//!
//! * **The light.** The decoded map ([`crate::environment::EnvironmentMap`], the texels the GPU
//!   bakes) read as a piecewise-constant radiance: each texel is constant over its solid angle
//!   (Δφ·(cos θ0 − cos θ1)), in Kiln's orientation, turned by `rotation_deg` and scaled by
//!   2^intensity_ev. No occlusion, as on the GPU: the lighting pass does not shadow the map.
//! * **The estimator.** N samples of the BRDF (GGX half vectors distributed as D·NoH at the
//!   model's sampling α, mixed with cosine-weighted directions by the diffuse lobe's share) and N
//!   samples of the map (texels by luminance × solid angle, uniform within a texel), combined by
//!   the balance heuristic (Veach 1997): each sample contributes f·L·NoL / (p_brdf + p_map).
//!   Both use Hammersley points with a per-pixel Cranley-Patterson rotation, so an image is the
//!   same on every run and thread count.
//! * **Its own error.** The samples are two halves, each its own Hammersley set with its own
//!   rotation, so the two half estimates are independent; half their difference estimates the
//!   error of their mean, and is reported with the image.
//! * **Compensation.** With `render.multiscatter`, the specular lobe is scaled by
//!   1 + F0·(1/E − 1) as on the GPU, with E the f64 directional albedo of the same model with
//!   F = 1 ([`SingleScatterAlbedo`]), not the GPU's table.

use std::f64::consts::PI;

use glam::DVec3;

use crate::environment::{EnvironmentMap, direction_from_uv, map_from_world, uv_from_direction, world_from_map};
use crate::reference::brdf::{self, AlbedoGrid, Surface};
use crate::settings::BrdfModel;

/// Samples per technique per shading point of the reference images (`kiln bench` and the
/// tests); its own noise is measured and reported with each image.
pub const DEFAULT_SAMPLES: u32 = 1024;

/// Rec. 709 luminance.
pub(crate) fn luminance(c: DVec3) -> f64 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// The map as a light: radiance per texel (× intensity), and the tables that sample it.
#[derive(Debug, Clone)]
pub struct EnvironmentLight {
    width: usize,
    height: usize,
    radiance: Vec<DVec3>,
    rotation_deg: f64,
    /// Solid angle of a texel of row j.
    row_solid_angle: Vec<f64>,
    /// Cumulative luminance × solid angle over rows (len h + 1), and within each row (w + 1).
    row_cdf: Vec<f64>,
    col_cdf: Vec<f64>,
}

impl EnvironmentLight {
    pub fn new(map: &EnvironmentMap, intensity: f64, rotation_deg: f64) -> Self {
        let (w, h) = (map.image.width as usize, map.image.height as usize);
        let radiance: Vec<DVec3> =
            map.image.texels.iter().map(|t| DVec3::new(t[0] as f64, t[1] as f64, t[2] as f64) * intensity).collect();
        let row_solid_angle: Vec<f64> = (0..h)
            .map(|j| {
                let (t0, t1) = (PI * j as f64 / h as f64, PI * (j + 1) as f64 / h as f64);
                (2.0 * PI / w as f64) * (t0.cos() - t1.cos())
            })
            .collect();
        let mut col_cdf = vec![0.0; h * (w + 1)];
        let mut row_cdf = vec![0.0; h + 1];
        for j in 0..h {
            let row = &mut col_cdf[j * (w + 1)..(j + 1) * (w + 1)];
            for i in 0..w {
                row[i + 1] = row[i] + luminance(radiance[j * w + i]) * row_solid_angle[j];
            }
            row_cdf[j + 1] = row_cdf[j] + row[w];
        }
        EnvironmentLight { width: w, height: h, radiance, rotation_deg, row_solid_angle, row_cdf, col_cdf }
    }

    fn texel_of(&self, world: DVec3) -> (usize, usize) {
        let (u, v) = uv_from_direction(map_from_world(world, self.rotation_deg));
        let i = ((u * self.width as f64) as usize).min(self.width - 1);
        let j = ((v * self.height as f64) as usize).min(self.height - 1);
        (i, j)
    }

    /// Radiance arriving from world direction `world` (unit).
    pub fn radiance(&self, world: DVec3) -> DVec3 {
        let (i, j) = self.texel_of(world);
        self.radiance[j * self.width + i]
    }

    fn total(&self) -> f64 {
        self.row_cdf[self.height]
    }

    /// The density (per steradian) with which [`Self::sample`] picks `world`.
    pub fn pdf(&self, world: DVec3) -> f64 {
        if !(self.total() > 0.0) {
            return 0.0;
        }
        let (i, j) = self.texel_of(world);
        let w1 = self.width + 1;
        let p = (self.col_cdf[j * w1 + i + 1] - self.col_cdf[j * w1 + i]) / self.total();
        p / self.row_solid_angle[j]
    }

    /// A world direction for the unit square point `(a, b)`, with its density; `None` for a
    /// black map.
    pub fn sample(&self, a: f64, b: f64) -> Option<(DVec3, f64)> {
        if !(self.total() > 0.0) {
            return None;
        }
        let find = |cdf: &[f64], x: f64| -> (usize, f64) {
            // The last bin whose start is ≤ x, skipping empty bins.
            let k = cdf.partition_point(|c| *c <= x).saturating_sub(1).min(cdf.len() - 2);
            let width = cdf[k + 1] - cdf[k];
            let t = if width > 0.0 { ((x - cdf[k]) / width).clamp(0.0, 1.0) } else { 0.5 };
            (k, t)
        };
        let (j, tv) = find(&self.row_cdf, a * self.total());
        let w1 = self.width + 1;
        let row = &self.col_cdf[j * w1..(j + 1) * w1];
        let (i, tu) = find(row, b * row[self.width]);
        // Uniform in solid angle within the texel: uniform in φ and in cos θ.
        let (c0, c1) = ((PI * j as f64 / self.height as f64).cos(), (PI * (j + 1) as f64 / self.height as f64).cos());
        let cos_t = c0 + (c1 - c0) * tv;
        let v = cos_t.clamp(-1.0, 1.0).acos() / PI;
        let u = (i as f64 + tu) / self.width as f64;
        let world = world_from_map(direction_from_uv(u, v), self.rotation_deg);
        let pdf = self.pdf(world);
        (pdf > 0.0).then_some((world, pdf))
    }
}

/// E(μ) of a white metal (F = 1) of one model and roughness: the single-scattering albedo that
/// compensation divides by, tabulated on 129 values of μ and interpolated linearly.
#[derive(Debug, Clone)]
pub struct SingleScatterAlbedo {
    table: Vec<f64>,
}

/// 24k nodes: within 1.5e-4 of [`AlbedoGrid::FINE`] (the quadrature's convergence, see
/// reference/brdf.rs), at a sixth of its cost.
const COMPENSATION_GRID: AlbedoGrid = AlbedoGrid { ggx_theta: 192, ggx_phi: 96, cos_theta: 96, cos_phi: 64 };
const COMPENSATION_NODES: usize = 129;

impl SingleScatterAlbedo {
    pub fn new(model: BrdfModel, perceptual_roughness: f64) -> Self {
        let white_metal = Surface::new(DVec3::ONE, perceptual_roughness, 1.0);
        let table = (0..COMPENSATION_NODES)
            .map(|k| {
                let mu = (k as f64 / (COMPENSATION_NODES - 1) as f64).max(brdf::MIN_N_DOT_V);
                brdf::directional_albedo(model, white_metal, mu, COMPENSATION_GRID).x
            })
            .collect();
        SingleScatterAlbedo { table }
    }

    pub fn at(&self, n_dot_v: f64) -> f64 {
        let x = n_dot_v.clamp(0.0, 1.0) * (COMPENSATION_NODES - 1) as f64;
        let k = (x as usize).min(COMPENSATION_NODES - 2);
        let t = x - k as f64;
        self.table[k] * (1.0 - t) + self.table[k + 1] * t
    }

    /// The compensation factor 1 + F0·(1/E − 1) at `n_dot_v`.
    pub fn compensation(&self, f0: DVec3, n_dot_v: f64) -> DVec3 {
        let e = self.at(n_dot_v).max(1e-4);
        DVec3::ONE + f0 * (1.0 / e - 1.0)
    }
}

/// An estimate and its standard error (half the difference of its two halves).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Estimate {
    pub value: DVec3,
    pub error: DVec3,
}

fn radical_inverse(i: u32) -> f64 {
    i.reverse_bits() as f64 / 4_294_967_296.0
}

/// A 32-bit integer hash (Jarzynski and Olano 2020, PCG), for per-pixel rotations.
fn hash(mut x: u32) -> u32 {
    x = x.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let w = ((x >> ((x >> 28) + 4)) ^ x).wrapping_mul(277_803_737);
    (w >> 22) ^ w
}

/// An orthonormal frame (t, b, n) around unit n.
fn frame(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1.0f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), DVec3::new(b, sign + n.y * n.y * a, -n.y))
}

/// Reflected radiance at a shading point lit by `light`: ∫ L·f·NoL with `samples` samples of
/// each technique, in two halves. `compensation` scales the specular lobe (multiple scattering); `seed` picks
/// the point's rotation of the sample points.
#[allow(clippy::too_many_arguments)]
pub fn reflected_radiance(
    light: &EnvironmentLight,
    model: BrdfModel,
    n: DVec3,
    v: DVec3,
    surface: Surface,
    compensation: DVec3,
    samples: u32,
    seed: u32,
) -> Estimate {
    let s = brdf::sanitize_surface(surface);
    let alpha = brdf::sampling_alpha(model, s.perceptual_roughness);
    // The diffuse lobe's share of the BRDF samples.
    let p_diffuse = if s.metallic >= 1.0 { 0.0 } else { 0.5 * (1.0 - s.metallic) };
    let (t, b) = frame(n);
    // v as the lighting pass sees it (mirrored above the surface when below).
    let v_dot_n = n.dot(v);
    let v_up = if v_dot_n < 0.0 { v - 2.0 * v_dot_n * n } else { v };
    let pdf_brdf = |l: DVec3| -> f64 {
        let n_dot_l = n.dot(l);
        if !(n_dot_l > 0.0) {
            return 0.0;
        }
        let h = (v_up + l).normalize_or_zero();
        let n_dot_h = n.dot(h);
        let v_dot_h = v_up.dot(h);
        let specular = if n_dot_h > 0.0 && v_dot_h > 0.0 {
            let c = n.cross(h);
            brdf::d_ggx(n_dot_h, c.dot(c), alpha) * n_dot_h / (4.0 * v_dot_h)
        } else {
            0.0
        };
        (1.0 - p_diffuse) * specular + p_diffuse * n_dot_l / PI
    };
    let f = |l: DVec3| -> DVec3 {
        let lobes = brdf::brdf_lobes(model, n, v, l, s);
        lobes.specular * compensation + lobes.diffuse
    };
    // Two independent halves: each its own Hammersley set with its own random rotation
    // (randomised quasi-Monte Carlo), so their difference measures the error.
    let half = (samples / 2).max(1);
    let mut halves = [DVec3::ZERO; 2];
    for (k, total) in halves.iter_mut().enumerate() {
        let s0 = seed ^ (k as u32).wrapping_mul(0x68e3_1da4);
        let rotation = [hash(s0), hash(s0 ^ 0x9e37_79b9), hash(s0 ^ 0x85eb_ca6b), hash(s0 ^ 0xc2b2_ae35)]
            .map(|h| h as f64 / 4_294_967_296.0);
        for i in 0..half {
            let (a, c) = ((i as f64 + 0.5) / half as f64, radical_inverse(i));
            // BRDF sample.
            let (a1, c1) = ((a + rotation[0]).fract(), (c + rotation[1]).fract());
            let l = if a1 < p_diffuse {
                let a1 = a1 / p_diffuse;
                let (sin_t, cos_t) = (c1.sqrt(), (1.0 - c1).sqrt());
                let phi = 2.0 * PI * a1;
                t * (sin_t * phi.cos()) + b * (sin_t * phi.sin()) + n * cos_t
            } else {
                let a1 = if p_diffuse > 0.0 { (a1 - p_diffuse) / (1.0 - p_diffuse) } else { a1 };
                let a2 = alpha * alpha;
                let cos2 = (1.0 - c1) / (1.0 + (a2 - 1.0) * c1);
                let (cos_t, sin_t) = (cos2.sqrt(), (1.0 - cos2).max(0.0).sqrt());
                let phi = 2.0 * PI * a1;
                let h = t * (sin_t * phi.cos()) + b * (sin_t * phi.sin()) + n * cos_t;
                2.0 * v_up.dot(h) * h - v_up
            };
            let n_dot_l = n.dot(l);
            if n_dot_l > 0.0 {
                let denominator = pdf_brdf(l) + light.pdf(l);
                if denominator > 0.0 {
                    *total += f(l) * light.radiance(l) * (n_dot_l.min(1.0) / denominator);
                }
            }
            // Map sample.
            if let Some((l, p_map)) = light.sample((a + rotation[2]).fract(), (c + rotation[3]).fract()) {
                let n_dot_l = n.dot(l);
                if n_dot_l > 0.0 {
                    *total += f(l) * light.radiance(l) * (n_dot_l.min(1.0) / (pdf_brdf(l) + p_map));
                }
            }
        }
        *total /= half as f64;
    }
    Estimate { value: (halves[0] + halves[1]) * 0.5, error: (halves[0] - halves[1]).abs() * 0.5 }
}

/// The split sum's factors in f64, per roughness: the specular albedo's A and B (Karis 2013:
/// F0·A + B, from white metals with F0 = 1 and F0 = 0) and the diffuse lobe's Fresnel loss C, each
/// tabulated on 129 values of μ from the f64 quadratures and interpolated linearly.
#[derive(Debug, Clone)]
pub struct SplitSumTables {
    a_plus_b: SingleScatterAlbedo,
    b: Vec<f64>,
    c: Vec<f64>,
}

impl SplitSumTables {
    pub fn new(model: BrdfModel, perceptual_roughness: f64) -> Self {
        let black_metal = Surface::new(DVec3::ZERO, perceptual_roughness, 1.0);
        let cosine = brdf::cosine_nodes(COMPENSATION_GRID);
        let mut b = Vec::with_capacity(COMPENSATION_NODES);
        let mut c = Vec::with_capacity(COMPENSATION_NODES);
        for k in 0..COMPENSATION_NODES {
            let mu = (k as f64 / (COMPENSATION_NODES - 1) as f64).max(brdf::MIN_N_DOT_V);
            b.push(brdf::directional_albedo(model, black_metal, mu, COMPENSATION_GRID).x);
            let v = brdf::view_at(mu);
            let loss: f64 = cosine
                .iter()
                .map(|node| {
                    let h = (v + node.l).normalize();
                    (1.0 - v.dot(h)).clamp(0.0, 1.0).powi(5) / PI * node.weight
                })
                .sum();
            c.push(loss);
        }
        SplitSumTables { a_plus_b: SingleScatterAlbedo::new(model, perceptual_roughness), b, c }
    }

    fn lerp(table: &[f64], n_dot_v: f64) -> f64 {
        let x = n_dot_v.clamp(0.0, 1.0) * (table.len() - 1) as f64;
        let k = (x as usize).min(table.len() - 2);
        let t = x - k as f64;
        table[k] * (1.0 - t) + table[k + 1] * t
    }

    /// (A, B, C) at `n_dot_v`.
    pub fn at(&self, n_dot_v: f64) -> (f64, f64, f64) {
        let b = Self::lerp(&self.b, n_dot_v);
        (self.a_plus_b.at(n_dot_v) - b, b, Self::lerp(&self.c, n_dot_v))
    }

    pub fn single_scatter(&self) -> &SingleScatterAlbedo {
        &self.a_plus_b
    }
}

/// ∫ L(l)·w(l) dl by the balance heuristic over `half` Hammersley points of each technique,
/// twice (independent halves): `brdf_sample` draws l with density `brdf_pdf`, the map its own.
fn mis_integral(
    light: &EnvironmentLight,
    weight: &dyn Fn(DVec3) -> f64,
    brdf_sample: &dyn Fn(f64, f64) -> DVec3,
    brdf_pdf: &dyn Fn(DVec3) -> f64,
    samples: u32,
    seed: u32,
) -> Estimate {
    let half = (samples / 2).max(1);
    let mut halves = [DVec3::ZERO; 2];
    for (k, total) in halves.iter_mut().enumerate() {
        let s0 = seed ^ (k as u32).wrapping_mul(0x68e3_1da4);
        let rotation = [hash(s0), hash(s0 ^ 0x9e37_79b9), hash(s0 ^ 0x85eb_ca6b), hash(s0 ^ 0xc2b2_ae35)]
            .map(|h| h as f64 / 4_294_967_296.0);
        for i in 0..half {
            let (a, c) = ((i as f64 + 0.5) / half as f64, radical_inverse(i));
            let l = brdf_sample((a + rotation[0]).fract(), (c + rotation[1]).fract());
            let w = weight(l);
            if w > 0.0 {
                let denominator = brdf_pdf(l) + light.pdf(l);
                if denominator > 0.0 {
                    *total += light.radiance(l) * (w / denominator);
                }
            }
            if let Some((l, p_map)) = light.sample((a + rotation[2]).fract(), (c + rotation[3]).fract()) {
                let w = weight(l);
                if w > 0.0 {
                    *total += light.radiance(l) * (w / (brdf_pdf(l) + p_map));
                }
            }
        }
        *total /= half as f64;
    }
    Estimate { value: (halves[0] + halves[1]) * 0.5, error: (halves[0] - halves[1]).abs() * 0.5 }
}

/// Where the split sum reads the prefiltered radiance (`render.split_sum_dominant_direction`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SplitSumLookup {
    /// Along the mirror direction r, as the split sum's n = v = r assumes (Karis 2013).
    Mirror,
    /// Along the lobe's dominant direction, r pulled toward n as roughness grows.
    DominantDirection,
}

impl SplitSumLookup {
    pub fn of(dominant_direction: bool) -> Self {
        if dominant_direction { SplitSumLookup::DominantDirection } else { SplitSumLookup::Mirror }
    }
}

/// The direction a GGX lobe about the reflection `r` at normal `n` draws most of its light from
/// (Lagarde & de Rousiers 2014, "Moving Frostbite to PBR", §4.9.3, listing 22): r pulled toward n
/// as α = roughness² grows, lerp(n, r, (1 − α)·(√(1 − α) + α)), normalised. The lighting pass's
/// is `specular_dominant_direction` in pbr_forward.wgsl.
pub fn specular_dominant_direction(n: DVec3, r: DVec3, perceptual_roughness: f64) -> DVec3 {
    let a = (perceptual_roughness * perceptual_roughness).clamp(0.0, 1.0);
    let toward_r = (1.0 - a) * ((1.0 - a).sqrt() + a);
    n.lerp(r, toward_r).normalize()
}

/// What the lighting pass's split sum computes, in f64 and without its discretisation (no
/// cube, no mip levels, no sample count, no SH, no table; the model enters through `tables`): the prefiltered radiance along the
/// reflection (∫ L·D·NoL / ∫ D·NoL with n = v = r, Karis 2013) times F0·A + B, plus the
/// irradiance E(n) times (1 − metallic)·albedo·(1 − F0 − (1 − F0)·C)/π. Against
/// [`reflected_radiance`] it measures the split sum's own error; against the GPU, the
/// discretisation's.
#[allow(clippy::too_many_arguments)]
pub fn split_sum_radiance(
    light: &EnvironmentLight,
    n: DVec3,
    v: DVec3,
    surface: Surface,
    tables: &SplitSumTables,
    compensation: DVec3,
    lookup: SplitSumLookup,
    samples: u32,
    seed: u32,
) -> Estimate {
    let s = brdf::sanitize_surface(surface);
    let n_dot_v = n.dot(v).abs().clamp(brdf::MIN_N_DOT_V, 1.0);
    let mirror = (2.0 * n.dot(v) * n - v).normalize();
    let r_dir = match lookup {
        SplitSumLookup::Mirror => mirror,
        SplitSumLookup::DominantDirection => specular_dominant_direction(n, mirror, s.perceptual_roughness),
    };
    let f0 = DVec3::splat(0.04).lerp(s.albedo, s.metallic);
    let (a, b, c) = tables.at(n_dot_v);
    // Prefiltered radiance: the lobe of GGX half vectors about r (α = r², as the bake), l their
    // reflection of r; its density is D/4, and the weight D·(r·l)/4.
    let alpha = s.perceptual_roughness * s.perceptual_roughness;
    let (t, bt) = frame(r_dir);
    let ggx_pdf = |l: DVec3| -> f64 {
        let h = (r_dir + l).normalize_or_zero();
        let n_dot_h = r_dir.dot(h);
        if !(n_dot_h > 0.0) {
            return 0.0;
        }
        let cr = r_dir.cross(h);
        brdf::d_ggx(n_dot_h, cr.dot(cr), alpha) * 0.25
    };
    let ggx_sample = |a1: f64, c1: f64| -> DVec3 {
        let a2 = alpha * alpha;
        let cos2 = (1.0 - c1) / (1.0 + (a2 - 1.0) * c1);
        let (cos_t, sin_t) = (cos2.sqrt(), (1.0 - cos2).max(0.0).sqrt());
        let phi = 2.0 * PI * a1;
        let h = t * (sin_t * phi.cos()) + bt * (sin_t * phi.sin()) + r_dir * cos_t;
        2.0 * r_dir.dot(h) * h - r_dir
    };
    let lobe = |l: DVec3| ggx_pdf(l) * r_dir.dot(l).max(0.0);
    let numerator = mis_integral(light, &lobe, &ggx_sample, &ggx_pdf, samples, seed);
    // ∫ D·(r·l)/4 dl: the mean of (r·l)⁺ under the lobe's own density, on the same points.
    let count = samples.max(1);
    let denominator: f64 = (0..count)
        .map(|i| ggx_sample((i as f64 + 0.5) / count as f64, radical_inverse(i)).dot(r_dir).max(0.0))
        .sum::<f64>()
        / count as f64;
    let specular_albedo = (f0 * a + DVec3::splat(b)) * compensation;
    // Irradiance: cosine-weighted directions about n, density (n·l)/π, weight (n·l)⁺.
    let (tn, bn) = frame(n);
    let cosine_sample = |a1: f64, c1: f64| -> DVec3 {
        let (sin_t, cos_t) = (c1.sqrt(), (1.0 - c1).sqrt());
        let phi = 2.0 * PI * a1;
        tn * (sin_t * phi.cos()) + bn * (sin_t * phi.sin()) + n * cos_t
    };
    let cosine_pdf = |l: DVec3| n.dot(l).max(0.0) / PI;
    let cosine = |l: DVec3| n.dot(l).max(0.0);
    let irradiance = mis_integral(light, &cosine, &cosine_sample, &cosine_pdf, samples, seed ^ 0x5bd1_e995);
    let diffuse_albedo = s.albedo * ((1.0 - s.metallic) * (DVec3::ONE - f0 - (DVec3::ONE - f0) * c)) / PI;
    let value = numerator.value / denominator.max(1e-30) * specular_albedo + irradiance.value * diffuse_albedo;
    let error = numerator.error / denominator.max(1e-30) * specular_albedo + irradiance.error * diffuse_albedo;
    Estimate { value, error }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assets::AssetPath;
    use crate::image_f32::ImageF32;

    fn constant(w: u32, h: u32) -> EnvironmentLight {
        EnvironmentLight::new(&EnvironmentMap::constant([1.0, 1.0, 1.0], w, h), 1.0, 0.0)
    }

    #[test]
    fn map_sampling_density_integrates_to_one() {
        // A map with a bright patch and a black half: ∫ pdf dω = 1 over the sphere.
        let (w, h) = (64u32, 32u32);
        let texels = (0..h)
            .flat_map(|j| (0..w).map(move |i| if j < 16 { [1.0 + (i % 7) as f32, 0.5, 0.2, 1.0] } else { [0.0; 4] }))
            .collect();
        let map =
            EnvironmentMap::from_image(AssetPath::Builtin("test".into()), ImageF32 { width: w, height: h, texels });
        let light = EnvironmentLight::new(&map, 1.0, 30.0);
        let mut integral = 0.0;
        let (nu, nv) = (512, 256);
        for j in 0..nv {
            let (t0, t1) = (PI * j as f64 / nv as f64, PI * (j + 1) as f64 / nv as f64);
            let d_omega = (2.0 * PI / nu as f64) * (t0.cos() - t1.cos());
            for i in 0..nu {
                let d = direction_from_uv((i as f64 + 0.5) / nu as f64, (j as f64 + 0.5) / nv as f64);
                integral += light.pdf(world_from_map(d, 30.0)) * d_omega;
            }
        }
        assert!((integral - 1.0).abs() < 1e-9, "{integral}");
    }

    #[test]
    fn sampled_directions_have_the_density_they_report() {
        let light = constant(16, 8);
        for k in 0..50 {
            let (d, p) = light.sample((k as f64 + 0.5) / 50.0, ((k * 7) % 50) as f64 / 50.0).unwrap();
            assert!((d.length() - 1.0).abs() < 1e-12);
            assert!((p - 1.0 / (4.0 * PI)).abs() < 1e-9, "a constant map is sampled uniformly: {p}");
        }
    }

    #[test]
    fn white_furnace_reflects_the_directional_albedo() {
        // A constant map of 1: the integral is the directional albedo, whatever the sampling.
        let light = constant(32, 16);
        let grid = AlbedoGrid::COARSE;
        for (roughness, metallic, mu) in [(0.2, 1.0, 0.9), (0.7, 0.0, 0.5), (1.0, 1.0, 1.0), (0.5, 0.3, 0.2)] {
            let surface = Surface::new(DVec3::new(0.9, 0.6, 0.3), roughness, metallic);
            let v = brdf::view_at(mu);
            let e = reflected_radiance(&light, BrdfModel::Standard, DVec3::Z, v, surface, DVec3::ONE, 4096, 7);
            let expected = brdf::directional_albedo(BrdfModel::Standard, surface, mu, grid);
            let err = ((e.value - expected) / expected).abs().max_element();
            assert!(err < 2e-3, "r {roughness} m {metallic} μ {mu}: {} vs {expected} ({err:e})", e.value);
            // The halves' spread is a one-sigma estimate per point: small, and of the order of
            // the error actually made (2e-3 here) rather than far below it.
            let reported = (e.error / expected).max_element();
            assert!(reported < 1e-2 && reported > 1e-6, "its own error: {} ({reported:e})", e.error);
        }
    }

    #[test]
    fn the_dominant_direction_is_the_reflection_when_smooth_and_the_normal_when_fully_rough() {
        let n = DVec3::Z;
        let r = DVec3::new(0.6, 0.0, 0.8);
        assert!((specular_dominant_direction(n, r, 0.0) - r).length() < 1e-12);
        assert!((specular_dominant_direction(n, r, 1.0) - n).length() < 1e-12);
        // In between it lies in the plane of n and r, between them, turning toward n as the lobe widens.
        let mut last = 0.0;
        for roughness in [0.1, 0.3, 0.5, 0.8] {
            let d = specular_dominant_direction(n, r, roughness);
            assert!((d.length() - 1.0).abs() < 1e-12 && d.y == 0.0);
            let toward_n = d.angle_between(r);
            assert!(toward_n > last && d.angle_between(n) < r.angle_between(n), "roughness {roughness}");
            last = toward_n;
        }
    }

    #[test]
    fn the_split_sum_is_exact_in_a_white_furnace_and_for_a_mirror() {
        // A constant map makes the prefilter exact: the split sum is then the directional
        // albedo, as the exact integral is.
        let light = constant(32, 16);
        for (roughness, metallic, mu) in [(0.3, 1.0, 0.8), (0.8, 0.0, 0.4)] {
            let surface = Surface::new(DVec3::new(0.9, 0.6, 0.3), roughness, metallic);
            let tables = SplitSumTables::new(BrdfModel::Standard, roughness);
            let v = brdf::view_at(mu);
            let expected = brdf::directional_albedo(BrdfModel::Standard, surface, mu, AlbedoGrid::COARSE);
            // Either lookup: a constant map is the same in every direction.
            for lookup in [SplitSumLookup::Mirror, SplitSumLookup::DominantDirection] {
                let split = split_sum_radiance(&light, DVec3::Z, v, surface, &tables, DVec3::ONE, lookup, 2048, 5);
                let err = ((split.value - expected) / expected).abs().max_element();
                assert!(err < 2e-3, "r {roughness} m {metallic} {lookup:?}: {} vs {expected} ({err:e})", split.value);
            }
        }
        // A mirror sees one direction, so the prefilter is the radiance there and the split sum
        // is exact up to the lobe's width at the roughness clamp (α = 0.045²) on a map whose
        // texels change slowly.
        let (w, h) = (64u32, 32u32);
        let texels = (0..h)
            .flat_map(|j| (0..w).map(move |i| [1.0 + 0.5 * (i as f32 / 10.0).sin(), 1.0 + j as f32 / 32.0, 0.5, 1.0]))
            .collect();
        let map =
            EnvironmentMap::from_image(AssetPath::Builtin("test".into()), ImageF32 { width: w, height: h, texels });
        let light = EnvironmentLight::new(&map, 1.0, 0.0);
        let mirror = Surface::new(DVec3::ONE, 0.0, 1.0);
        let tables = SplitSumTables::new(BrdfModel::Standard, 0.0);
        for (n, v) in
            [(DVec3::Z, DVec3::new(0.3, 0.1, 1.0).normalize()), (DVec3::X, DVec3::new(1.0, 0.5, -0.2).normalize())]
        {
            let split =
                split_sum_radiance(&light, n, v, mirror, &tables, DVec3::ONE, SplitSumLookup::Mirror, 1024, 9).value;
            let exact = reflected_radiance(&light, BrdfModel::Standard, n, v, mirror, DVec3::ONE, 1024, 9).value;
            let err = ((split - exact) / exact).abs().max_element();
            assert!(err < 1e-2, "{split} vs {exact} ({err:e})");
        }
        // C: the diffuse Fresnel loss is (1/π)∫(1 − v·h)⁵ cos, which is 0.0 at no angle and
        // grows toward grazing view.
        let tables = SplitSumTables::new(BrdfModel::Standard, 0.5);
        let (_, _, c_normal) = tables.at(1.0);
        let (_, _, c_grazing) = tables.at(0.05);
        assert!(c_normal > 0.0 && c_grazing > c_normal, "{c_normal} {c_grazing}");
    }

    #[test]
    fn compensated_white_metal_reflects_one() {
        let light = constant(32, 16);
        for roughness in [0.3, 0.6, 1.0] {
            let albedo = SingleScatterAlbedo::new(BrdfModel::Standard, roughness);
            for mu in [1.0, 0.5, 0.1] {
                let v = brdf::view_at(mu);
                let surface = Surface::new(DVec3::ONE, roughness, 1.0);
                let comp = albedo.compensation(DVec3::ONE, mu);
                let e = reflected_radiance(&light, BrdfModel::Standard, DVec3::Z, v, surface, comp, 4096, 3);
                assert!((e.value.x - 1.0).abs() < 3e-3, "r {roughness} μ {mu}: {}", e.value.x);
            }
        }
        // 1 − ln 2 at roughness 1 and normal view (accuracy.md §1).
        let e = SingleScatterAlbedo::new(BrdfModel::Standard, 1.0).at(1.0);
        assert!((e - (1.0 - std::f64::consts::LN_2)).abs() < 2e-4, "{e}");
    }
}
