//! The split sum's own error, in f64 and without the GPU: the f64 split sum (Karis 2013: the
//! prefiltered radiance times the specular albedo) against the f64 exact integral of each bundled
//! map (`crate::reference::environment`), per material, roughness and view angle, with the
//! prefiltered radiance read along the mirror direction and along the lobe's dominant direction
//! (Lagarde & de Rousiers 2014, §4.9.3; `render.split_sum_dominant_direction`).
//!
//! Each cell shades the same points: normals spread evenly over the sphere (a Fibonacci
//! lattice), each seen at the cell's n·v from a direction turned by the golden angle, so every
//! part of the map is looked at. The error is the relative RMSE of luminance over the points.
//! Both lookups and the exact integral share each point's seed: their noise is largely common,
//! so the change between the lookups is measured more finely than either error.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::assets::AssetPath;
use crate::environment::EnvironmentMap;
use crate::reference::brdf::Surface;
use crate::reference::environment::{
    EnvironmentLight, SplitSumLookup, SplitSumTables, luminance, reflected_radiance, split_sum_radiance,
};
use crate::settings::BrdfModel;

/// The bundled maps, as the scene format names them.
pub const MAPS: [&str; 3] = ["studio", "apartment", "park"];
pub const ROUGHNESS: [f64; 4] = [0.1, 0.3, 0.5, 0.8];
pub const N_DOT_V: [f64; 3] = [0.2, 0.5, 0.9];

/// One cell of the table.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SplitSumErrorRow {
    pub map: String,
    /// `metal` (white, metallic 1) or `dielectric` (grey, metallic 0).
    pub material: String,
    pub roughness: f64,
    pub n_dot_v: f64,
    /// Relative RMSE of the split sum against the exact integral, read along the mirror direction.
    pub mirror_rel_rmse: f64,
    /// The same along the dominant direction.
    pub dominant_rel_rmse: f64,
    /// The exact integral's own relative error (its two halves), the floor under both.
    pub reference_rel_error: f64,
    pub points: usize,
}

/// `count` unit vectors spread evenly over the sphere.
fn fibonacci_sphere(count: usize) -> Vec<DVec3> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..count)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f64 + 0.5) / count as f64;
            let r = (1.0 - y * y).max(0.0).sqrt();
            let phi = golden * i as f64;
            DVec3::new(r * phi.cos(), y, r * phi.sin())
        })
        .collect()
}

/// A view direction at `n_dot_v` from `n`, turned about it by `turn` radians.
fn view_at(n: DVec3, n_dot_v: f64, turn: f64) -> DVec3 {
    let (t, b) = n.any_orthonormal_pair();
    let sin = (1.0 - n_dot_v * n_dot_v).max(0.0).sqrt();
    (n * n_dot_v + (t * turn.cos() + b * turn.sin()) * sin).normalize()
}

/// One cell: (mirror, dominant, reference) relative errors.
fn cell(light: &EnvironmentLight, surface: Surface, n_dot_v: f64, points: usize, samples: u32) -> (f64, f64, f64) {
    let tables = SplitSumTables::new(BrdfModel::Standard, surface.perceptual_roughness);
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let (mut mirror, mut dominant, mut exact_sum, mut noise) = (0.0, 0.0, 0.0, 0.0);
    for (i, n) in fibonacci_sphere(points).into_iter().enumerate() {
        let v = view_at(n, n_dot_v, golden * 7.0 * i as f64);
        let seed = (i as u32).wrapping_mul(0x9e37_79b9);
        let exact = reflected_radiance(light, BrdfModel::Standard, n, v, surface, DVec3::ONE, samples, seed);
        let split = |lookup| {
            let e = split_sum_radiance(light, n, v, surface, &tables, DVec3::ONE, lookup, samples, seed);
            luminance(e.value)
        };
        let e = luminance(exact.value);
        mirror += (split(SplitSumLookup::Mirror) - e).powi(2);
        dominant += (split(SplitSumLookup::DominantDirection) - e).powi(2);
        noise += luminance(exact.error).powi(2);
        exact_sum += e;
    }
    let mean = (exact_sum / points as f64).max(1e-30);
    let rel = |sq: f64| (sq / points as f64).sqrt() / mean;
    (rel(mirror), rel(dominant), rel(noise))
}

/// Every cell, on `MAPS` (loaded from Kiln's embedded assets), spread over two threads.
pub fn run(quick: bool) -> anyhow::Result<Vec<SplitSumErrorRow>> {
    let (points, samples) = if quick { (24, 128) } else { (96, 512) };
    let mut jobs = Vec::new();
    for map in MAPS {
        let path = AssetPath::Builtin(format!("assets/environments/{map}.exr").into());
        let light = EnvironmentLight::new(&EnvironmentMap::load(&path)?, 1.0, 0.0);
        let light = std::sync::Arc::new(light);
        for material in ["metal", "dielectric"] {
            for roughness in ROUGHNESS {
                for n_dot_v in N_DOT_V {
                    jobs.push((map, light.clone(), material, roughness, n_dot_v));
                }
            }
        }
    }
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).clamp(1, 8);
    let chunk = jobs.len().div_ceil(threads);
    let rows = std::thread::scope(|scope| {
        let handles: Vec<_> = jobs
            .chunks(chunk.max(1))
            .map(|part| {
                scope.spawn(move || {
                    part.iter()
                        .map(|(map, light, material, roughness, n_dot_v)| {
                            let surface = match *material {
                                "metal" => Surface::new(DVec3::splat(0.95), *roughness, 1.0),
                                _ => Surface::new(DVec3::splat(0.5), *roughness, 0.0),
                            };
                            let (mirror, dominant, reference) = cell(light, surface, *n_dot_v, points, samples);
                            SplitSumErrorRow {
                                map: map.to_string(),
                                material: material.to_string(),
                                roughness: *roughness,
                                n_dot_v: *n_dot_v,
                                mirror_rel_rmse: mirror,
                                dominant_rel_rmse: dominant,
                                reference_rel_error: reference,
                                points,
                            }
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().expect("a split-sum cell panicked")).collect::<Vec<_>>()
    });
    Ok(rows)
}

/// The report's table (empty without rows).
pub fn table(rows: &[SplitSumErrorRow]) -> String {
    let Some(first) = rows.first() else { return String::new() };
    let mut s = format!(
        "\n### The split sum's own error, and the dominant direction\n\n\
         The f64 split sum against the f64 exact integral of each bundled map: no cube, levels, \
         sample count or table, so this is the approximation's error alone, which no setting of the \
         bake removes. {} points per cell spread over the sphere, each at the cell's n·v; relative \
         RMSE of luminance. Metal: white (0.95), metallic 1; dielectric: grey (0.5), metallic 0. \
         *mirror* reads the prefiltered radiance along the reflection, *dominant* along the lobe's \
         dominant direction (`render.split_sum_dominant_direction`); the last column is the exact \
         integral's own noise.\n\n\
         | map | material | roughness | n·v | mirror | dominant | dominant ÷ mirror | reference noise |\n\
         | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |\n",
        first.points
    );
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {:.2}% | {:.2}% | {:.2} | {:.2}% |\n",
            r.map,
            r.material,
            r.roughness,
            r.n_dot_v,
            100.0 * r.mirror_rel_rmse,
            100.0 * r.dominant_rel_rmse,
            r.dominant_rel_rmse / r.mirror_rel_rmse.max(1e-30),
            100.0 * r.reference_rel_error
        ));
    }
    s
}
