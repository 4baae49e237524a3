//! The shipped BRDF (`shaders/brdf.wgsl`) on the GPU, against the f64 reference.
//!
//! Every value tested here is computed by the WGSL the lighting pass runs, on the test adapter,
//! through `kiln::render::brdf_probe::BrdfProbe`; integrals are sums over quadrature nodes taken
//! on the CPU in f64 (`kiln::reference::brdf`), and every pointwise check compares with the f64
//! mirror evaluated at the very f32 inputs the GPU received. The figures are those of
//! accuracy.md §9 (A1–A4, A6–A9; A5, energy compensation, is not a property of the BRDF alone and
//! is tested through the renderer in `tests/environment_light.rs` and `tests/reference_sphere.rs`)
//! and the hard cases of §8 that concern a BRDF evaluation (1–13, 24, 25).
//!
//! Inputs are batched: each test makes one or a few dispatches (as many inputs as fit the
//! 128 MiB storage-binding limit of the device Kiln asks for), and the two largest input sets are
//! evaluated once and shared between the tests that read them.

mod support;

use std::sync::OnceLock;

use glam::{DVec3, Vec3};
use kiln::reference::brdf::{self as rb, AlbedoGrid, Surface, appendix};
use kiln::reference::lights;
use kiln::render::brdf_probe::{BrdfProbe, ProbeInput, ProbeOutput};
use kiln::render::scene_gpu::{gpu_data, gpu_light};
use kiln::scene::{LightDesc, RangeWindow};
use kiln::settings::BrdfModel;

/// As many inputs as fit the 128 MiB storage binding of the downlevel limits.
const MAX_PER_DISPATCH: usize = (128 << 20) / std::mem::size_of::<ProbeInput>();
/// f32 unit roundoff, 2^-24.
const U: f64 = f32::EPSILON as f64 / 2.0;
/// The smallest α the shader uses: (0.045)².
const ALPHA_MIN: f64 = 0.045 * 0.045;

fn probe() -> &'static BrdfProbe {
    static PROBE: OnceLock<BrdfProbe> = OnceLock::new();
    PROBE.get_or_init(|| {
        BrdfProbe::new(&support::gpu(), &support::shaders()).unwrap_or_else(|e| panic!("BrdfProbe: {e}"))
    })
}

/// Runs the shipped WGSL on `inputs`.
fn eval(model: BrdfModel, inputs: &[ProbeInput]) -> Vec<ProbeOutput> {
    let ctx = support::gpu();
    let mut out = Vec::with_capacity(inputs.len());
    for chunk in inputs.chunks(MAX_PER_DISPATCH) {
        out.extend(probe().run(&ctx, model, chunk).unwrap_or_else(|e| panic!("probe: {e}")));
    }
    assert_eq!(out.len(), inputs.len());
    out
}

fn v4(v: Vec3, w: f32) -> [f32; 4] {
    [v.x, v.y, v.z, w]
}

fn d3(a: [f32; 4]) -> DVec3 {
    DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64)
}

/// One BRDF evaluation: n, v, l and a material. The D/G1/V terms are evaluated at h = n and
/// α = 0.25 unless set, and the point light sits at distance 2 along l, unbounded, white.
fn input(n: Vec3, v: Vec3, l: Vec3, albedo: Vec3, roughness: f32, metallic: f32) -> ProbeInput {
    ProbeInput {
        n: v4(n, 0.0),
        v: v4(v, 0.0),
        l: v4(l, 0.0),
        h: v4(n, 0.0),
        albedo_roughness: v4(albedo, roughness),
        params: [metallic, 0.25, 0.0, 0.0],
        light: point_light(l * 2.0, 0.0, 1.0),
    }
}

fn with_terms(mut p: ProbeInput, h: Vec3, alpha: f32) -> ProbeInput {
    p.h = v4(h, 0.0);
    p.params[1] = alpha;
    p
}

/// A white point light's GPU record, as the renderer makes it from a scene's light.
fn point_light(position: Vec3, range: f32, intensity: f32) -> gpu_data::Light {
    let desc = LightDesc { intensity, range: Some(range), ..LightDesc::point(position.to_array()) };
    gpu_light(&desc)
}

fn with_light(mut p: ProbeInput, position: Vec3, range: f32, intensity: f32) -> ProbeInput {
    p.light = point_light(position, range, intensity);
    p
}

fn surface(p: &ProbeInput) -> Surface {
    Surface::new(d3(p.albedo_roughness), p.albedo_roughness[3] as f64, p.params[0] as f64)
}

/// The f64 mirror at exactly the GPU's inputs.
fn ref_brdf(model: BrdfModel, p: &ProbeInput) -> DVec3 {
    rb::brdf_eval(model, d3(p.n), d3(p.v), d3(p.l), surface(p))
}

/// The f64 radiance from the probe's point light.
fn ref_light(model: BrdfModel, p: &ProbeInput) -> DVec3 {
    let l = &p.light;
    let light =
        lights::Light::point(Vec3::from(l.position).as_dvec3(), Vec3::from(l.intensity).as_dvec3(), l.range as f64);
    rb::light_radiance(model, d3(p.n), d3(p.v), surface(p), &lights::incident(&light, DVec3::ZERO))
}

/// D(h), G1(v), V(v, l) at α = params.y, with the probe's clamps.
fn ref_terms(p: &ProbeInput) -> [f64; 3] {
    let n = d3(p.n);
    let h = d3(p.h);
    let alpha = p.params[1] as f64;
    let nv = n.dot(d3(p.v)).clamp(1e-4, 1.0);
    let nl = n.dot(d3(p.l)).clamp(0.0, 1.0);
    let c = n.cross(h);
    [
        rb::d_ggx(n.dot(h).clamp(0.0, 1.0), c.dot(c), alpha),
        rb::smith_g1_ggx(nv, alpha),
        rb::v_smith_ggx_correlated(nv, nl, alpha),
    ]
}

fn finite_non_negative(a: [f32; 4]) -> bool {
    a[..3].iter().all(|c| c.is_finite() && *c >= 0.0)
}

fn rel_err(gpu: f64, reference: f64) -> f64 {
    if gpu == reference { 0.0 } else { (gpu - reference).abs() / reference.abs() }
}

/// Worst relative error over the RGB channels.
fn rel_err3(gpu: [f32; 4], reference: DVec3) -> f64 {
    (0..3).map(|c| rel_err(gpu[c] as f64, reference[c])).fold(0.0, f64::max)
}

/// Deterministic inputs: SplitMix64, seeded with its state.
struct Rng(rand_xoshiro::SplitMix64);

impl Rng {
    fn next(&mut self) -> u64 {
        rand_xoshiro::rand_core::Rng::next_u64(&mut self.0)
    }
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
    fn pick<T: Copy>(&mut self, xs: &[T]) -> T {
        xs[(self.next() % xs.len() as u64) as usize]
    }
    fn chance(&mut self, p: f64) -> bool {
        self.uniform() < p
    }
    fn sphere(&mut self) -> DVec3 {
        let z = self.range(-1.0, 1.0);
        let s = (1.0 - z * z).max(0.0).sqrt();
        let phi = std::f64::consts::TAU * self.uniform();
        DVec3::new(s * phi.cos(), s * phi.sin(), z)
    }
    /// A direction around `n` with cos θ uniform in [min_cos, 1].
    fn around(&mut self, n: DVec3, min_cos: f64) -> DVec3 {
        let (t, b) = n.any_orthonormal_pair();
        let c = self.range(min_cos, 1.0);
        let s = (1.0 - c * c).max(0.0).sqrt();
        let phi = std::f64::consts::TAU * self.uniform();
        t * (s * phi.cos()) + b * (s * phi.sin()) + n * c
    }
}

const Z: Vec3 = Vec3::Z;

// ---------------------------------------------------------------------------------------------
// Quadratures: A1, A2, A3, A4, A6, A7

#[test]
fn ndf_integrates_to_one() {
    // A1: ∫ D cos dω_h = 1 ± 1e-4. D is the shipped d_ggx, evaluated at nodes in w = ln tan θ
    // (see reference::brdf::ndf_nodes), whose own quadrature error is below 1e-10.
    let alphas = [0.002025, 0.01, 0.05, 0.25, 0.5, 1.0];
    let count = 2048;
    let mut inputs = Vec::new();
    let mut nodes = Vec::new();
    for &alpha in &alphas {
        for node in rb::ndf_nodes(alpha, count) {
            let h = node.direction().as_vec3();
            inputs.push(with_terms(input(Z, Z, Z, Vec3::ONE, 0.5, 0.0), h, alpha as f32));
            nodes.push(node);
        }
    }
    let out = eval(BrdfModel::Standard, &inputs);
    for (k, &alpha) in alphas.iter().enumerate() {
        let range = k * count..(k + 1) * count;
        let gpu: f64 = range.clone().map(|i| nodes[i].weight * out[i].terms[0] as f64).sum();
        let reference: f64 = range.map(|i| nodes[i].weight * ref_terms(&inputs[i])[0]).sum();
        let exact = rb::ndf_normalisation(alpha, count, |c, s| rb::d_ggx(c, s * s, alpha));
        eprintln!(
            "A1 α = {alpha}: GPU ∫D cos = {gpu:.9} (f64 at the f32 nodes {reference:.9}, at exact nodes {exact:.12})"
        );
        assert!((exact - 1.0).abs() < 1e-10, "quadrature at α = {alpha}: {exact}");
        assert!((gpu - 1.0).abs() <= 1e-4, "α = {alpha}: ∫D cos = {gpu}");
    }
}

#[test]
fn weak_white_furnace_holds() {
    // A2: G1(v)·∫ D(m)⟨v·m⟩ dm = cos θ_v within 1e-3, with the shipped d_ggx and smith_g1_ggx.
    let mus = [1.0, 0.5, 0.2, 0.05];
    let alphas = [0.002025, 0.01, 0.0625, 0.25, 0.5625, 1.0];
    let count = 2048;
    let mut inputs = Vec::new();
    let mut weights = Vec::new();
    let mut cases = Vec::new();
    for &mu in &mus {
        let v = rb::view_at(mu).as_vec3();
        for &alpha in &alphas {
            let nodes = rb::weak_furnace_nodes(mu, alpha, count);
            cases.push((mu, alpha, inputs.len(), nodes.len()));
            for node in nodes {
                let h = node.direction().as_vec3();
                inputs.push(with_terms(input(Z, v, Z, Vec3::ONE, 0.5, 0.0), h, alpha as f32));
                weights.push(node.weight);
            }
        }
    }
    let out = eval(BrdfModel::Standard, &inputs);
    let mut worst = 0.0f64;
    for (mu, alpha, start, len) in cases {
        let range = start..start + len;
        let projected: f64 = range.clone().map(|i| weights[i] * out[i].terms[0] as f64).sum();
        let g1 = out[start].terms[1] as f64;
        let ratio = g1 * projected / d3(inputs[start].v).z;
        let ref_projected: f64 = range.map(|i| weights[i] * ref_terms(&inputs[i])[0]).sum();
        let ref_ratio = ref_terms(&inputs[start])[1] * ref_projected / d3(inputs[start].v).z;
        assert!((ref_ratio - 1.0).abs() < 1e-5, "quadrature μ = {mu} α = {alpha}: {ref_ratio}");
        assert!((ratio - 1.0).abs() <= 1e-3, "μ = {mu}, α = {alpha}: ratio {ratio}");
        worst = worst.max((ratio - 1.0).abs());
    }
    eprintln!("A2: worst |G1·∫D⟨v·m⟩/μ − 1| on the GPU = {worst:.2e}");
}

/// White metal (albedo 1, metallic 1, so F ≡ 1 and no diffuse lobe) at every (model, r, μ) of a
/// grid that holds the Appendix table: (model, r, μ, E_gpu, E_f64 on the same nodes).
type AlbedoRow = (BrdfModel, f64, f64, f64, f64);

fn white_metal_albedo() -> &'static Vec<AlbedoRow> {
    static CACHE: OnceLock<Vec<AlbedoRow>> = OnceLock::new();
    CACHE.get_or_init(|| {
        let roughness = [0.0, 0.045, 0.1, 0.25, 0.5, 0.75, 1.0];
        let mus = [1.0, 0.7, 0.4, 0.2, 0.1, 0.05, 0.02, 0.01];
        let mut results = Vec::new();
        for model in BrdfModel::ALL {
            let mut inputs = Vec::new();
            let mut weights = Vec::new();
            let mut cases = Vec::new();
            for &r in &roughness {
                for &mu in &mus {
                    let v = rb::view_at(mu).as_vec3();
                    let nodes = rb::specular_nodes(mu, rb::sampling_alpha(model, r), AlbedoGrid::COARSE);
                    cases.push((r, mu, inputs.len(), nodes.len()));
                    for node in nodes {
                        let l = node.l.as_vec3();
                        inputs.push(input(Z, v, l, Vec3::ONE, r as f32, 1.0));
                        weights.push(node.weight);
                    }
                }
            }
            let out = eval(model, &inputs);
            for (r, mu, start, len) in cases {
                let range = start..start + len;
                let gpu: f64 = range.clone().map(|i| weights[i] * out[i].brdf[0] as f64).sum();
                let reference: f64 = range.map(|i| weights[i] * ref_brdf(model, &inputs[i]).x).sum();
                results.push((model, r, mu, gpu, reference));
            }
        }
        results
    })
}

#[test]
fn specular_white_furnace_never_exceeds_one() {
    // A3: E(μ) = ∫ f NoL dω_l ≤ 1 + 1e-3 for F0 = 1 without compensation, every model, μ and r.
    let mut max = (0.0f64, String::new());
    for &(model, r, mu, gpu, _) in white_metal_albedo() {
        assert!(gpu <= 1.0 + 1e-3, "{model:?} r = {r} μ = {mu}: E = {gpu}");
        if gpu > max.0 {
            max = (gpu, format!("{model:?} r = {r} μ = {mu}"));
        }
    }
    eprintln!("A3: largest specular white-furnace E on the GPU = {:.5} ({})", max.0, max.1);
}

#[test]
fn specular_albedo_matches_the_appendix_table() {
    // A4: |E − E_table| ≤ 2e-3 for the rows of the shipped models (the quadrature alone is within
    // 5.1e-4 of the table on this grid; see reference::brdf). The GPU sum must also agree with the
    // f64 sum on the same nodes to 1e-4·E, the f32 evaluation error bound of
    // `gpu_brdf_matches_the_f64_reference` for r ≥ 0.1.
    let mut worst_table = (0.0f64, String::new());
    let mut worst_same_nodes = 0.0f64;
    let mut checked = 0;
    for &(model, r, mu, gpu, reference) in white_metal_albedo() {
        let Some(ri) = appendix::ROUGHNESS.iter().position(|&x| x == r) else { continue };
        let Some(mi) = appendix::MU.iter().position(|&x| x == mu) else { continue };
        let expected = appendix::table(model)[ri][mi];
        let err = (gpu - expected).abs();
        assert!(err <= 2e-3, "{model:?} r = {r} μ = {mu}: GPU E = {gpu:.5}, Appendix {expected}");
        assert!(
            (gpu - reference).abs() <= 1e-4 * reference,
            "{model:?} r = {r} μ = {mu}: GPU {gpu} vs f64 {reference} on the same nodes"
        );
        worst_same_nodes = worst_same_nodes.max((gpu - reference).abs() / reference);
        if err > worst_table.0 {
            worst_table = (err, format!("{model:?} r = {r} μ = {mu}: {gpu:.5} vs {expected}"));
        }
        checked += 1;
    }
    assert_eq!(checked, 4 * 5 * 6, "every Appendix entry of the four models");
    eprintln!(
        "A4: worst |E_gpu − E_table| = {:.2e} ({}); worst GPU vs f64 on the same nodes = {worst_same_nodes:.2e} relative",
        worst_table.0, worst_table.1
    );
}

#[test]
fn lambert_lobe_integrates_to_its_albedo() {
    // A6: the diffuse lobe is (1 − F)(1 − metallic)·albedo/π. A dielectric's two lobes are
    // separated on the GPU as f(albedo 1) − f(albedo 0) (F0 = 0.04 either way, so the specular
    // lobes are bit-identical), divided by the f64 (1 − F(VoH)), and integrated on a cosine grid,
    // whose weights integrate 1/π exactly: what is left is the GPU's Lambert factor, which must
    // integrate to ρ = 1 within 1e-4.
    let nodes = rb::cosine_nodes(AlbedoGrid::COARSE);
    let mut inputs = Vec::new();
    let mut cases = Vec::new();
    for r in [0.5f32, 1.0] {
        for mu in [1.0, 0.5, 0.1] {
            let v = rb::view_at(mu).as_vec3();
            cases.push((r, mu, inputs.len(), nodes.clone()));
            for node in &nodes {
                let l = node.l.as_vec3();
                inputs.push(input(Z, v, l, Vec3::ONE, r, 0.0));
                inputs.push(input(Z, v, l, Vec3::ZERO, r, 0.0));
            }
        }
    }
    let out = eval(BrdfModel::Standard, &inputs);
    for (r, mu, start, nodes) in cases {
        let mut e = 0.0;
        for (k, node) in nodes.iter().enumerate() {
            let (white, black) = (&out[start + 2 * k], &out[start + 2 * k + 1]);
            let p = &inputs[start + 2 * k];
            let (v, l) = (d3(p.v), d3(p.l));
            let v_dot_h = v.dot((v + l).normalize());
            let one_minus_f = 1.0 - rb::f_schlick(DVec3::splat(0.04), v_dot_h).x;
            e += node.weight * (white.brdf[0] as f64 - black.brdf[0] as f64) / one_minus_f;
        }
        eprintln!("A6 r = {r} μ = {mu}: Lambert furnace E = {e:.7}");
        assert!((e - 1.0).abs() <= 1e-4, "r = {r} μ = {mu}: E = {e}");
    }
}

#[test]
fn white_dielectric_albedo_matches_the_appendix() {
    // A7: base 1, metallic 0. E ≤ 1.03 for μ ≥ 0.5; every tabulated lobe and total within 5e-3
    // (the table's 3 decimals plus the quadrature's 3.3e-4). The specular lobe is f(albedo 0)
    // (F0 = 0.04 either way) on the specular grid, the diffuse one f(albedo 1) − f(albedo 0) on
    // the cosine grid.
    let cosine = rb::cosine_nodes(AlbedoGrid::COARSE);
    let mut inputs = Vec::new();
    let mut cases = Vec::new();
    for (r, mu, spec, diff, total) in appendix::WHITE_DIELECTRIC {
        let v = rb::view_at(mu).as_vec3();
        let specular = rb::specular_nodes(mu, r * r, AlbedoGrid::COARSE);
        cases.push((r, mu, spec, diff, total, inputs.len(), specular.clone()));
        for node in &specular {
            inputs.push(input(Z, v, node.l.as_vec3(), Vec3::ZERO, r as f32, 0.0));
        }
        for node in &cosine {
            let l = node.l.as_vec3();
            inputs.push(input(Z, v, l, Vec3::ONE, r as f32, 0.0));
            inputs.push(input(Z, v, l, Vec3::ZERO, r as f32, 0.0));
        }
    }
    let out = eval(BrdfModel::Standard, &inputs);
    for (r, mu, spec, diff, total, start, specular) in cases {
        let e_spec: f64 = specular.iter().enumerate().map(|(k, n)| n.weight * out[start + k].brdf[0] as f64).sum();
        let start = start + specular.len();
        let e_diff: f64 = cosine
            .iter()
            .enumerate()
            .map(|(k, n)| n.weight * (out[start + 2 * k].brdf[0] as f64 - out[start + 2 * k + 1].brdf[0] as f64))
            .sum();
        let e_total = e_spec + e_diff;
        eprintln!(
            "A7 r = {r} μ = {mu}: E = {e_spec:.4} + {e_diff:.4} = {e_total:.4} (Appendix {spec} + {diff} = {total})"
        );
        assert!((e_spec - spec).abs() <= 5e-3, "r = {r} μ = {mu}: E_spec {e_spec} vs {spec}");
        assert!((e_diff - diff).abs() <= 5e-3, "r = {r} μ = {mu}: E_diff {e_diff} vs {diff}");
        assert!((e_total - total).abs() <= 5e-3, "r = {r} μ = {mu}: E {e_total} vs {total}");
        if mu >= 0.5 {
            assert!(e_total <= 1.03, "r = {r} μ = {mu}: E = {e_total}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Random pairs: reciprocity (A8, case 24) and agreement with the f64 mirror

/// Pairs (v, l) and (l, v) at inputs 2k and 2k+1, with NoV, NoL > 0.01, random n, random
/// materials (including the special roughness values), D/G1/V at h and the shipped α, and a point
/// light along l. 10^6 pairs for the standard model, 2^16 for the others.
fn random_pairs(model: BrdfModel) -> &'static (Vec<ProbeInput>, Vec<ProbeOutput>) {
    static CACHE: [OnceLock<(Vec<ProbeInput>, Vec<ProbeOutput>)>; 4] =
        [OnceLock::new(), OnceLock::new(), OnceLock::new(), OnceLock::new()];
    CACHE[model.shader_id() as usize].get_or_init(|| {
        let pairs = if model == BrdfModel::Standard { 1_000_000 } else { 1 << 16 };
        let mut rng = Rng(rand_xoshiro::rand_core::SeedableRng::seed_from_u64(0x5eed ^ model.shader_id() as u64));
        let mut inputs = Vec::with_capacity(2 * pairs);
        for _ in 0..pairs {
            let n = rng.sphere();
            let v = rng.around(n, 0.011);
            let l = rng.around(n, 0.011);
            let albedo = if rng.chance(0.1) {
                DVec3::new(rng.pick(&[0.0, 1.0]), rng.pick(&[0.0, 1.0]), rng.pick(&[0.0, 1.0]))
            } else {
                DVec3::new(rng.uniform(), rng.uniform(), rng.uniform())
            };
            let roughness =
                if rng.chance(0.3) { rng.pick(&[0.0, 1e-7, 0.045, 0.089, 0.5, 1.0]) } else { rng.uniform() };
            let m = rng.uniform();
            let metallic = rng.pick(&[0.0, 1.0, m]);
            let alpha = (roughness.max(0.045) * roughness.max(0.045)) as f32;
            let distance = rng.range(0.3, 3.0);
            let range = if rng.chance(0.5) { 0.0 } else { distance * rng.range(1.2, 3.0) };
            let (n, v, l) = (n.as_vec3(), v.as_vec3(), l.as_vec3());
            let h = (v + l).normalize();
            for (a, b) in [(v, l), (l, v)] {
                let p = input(n, a, b, albedo.as_vec3(), roughness as f32, metallic as f32);
                let p = with_terms(p, h, alpha);
                inputs.push(with_light(p, b * distance as f32, range as f32, 1.5));
            }
        }
        let outputs = eval(model, &inputs);
        (inputs, outputs)
    })
}

#[test]
fn brdf_is_reciprocal() {
    // A8 / case 24: |f(v,l) − f(l,v)| ≤ 1e-5·max(f(v,l), f(l,v)) per channel, NoV, NoL > 0.01.
    // In exact arithmetic every model is symmetric; in f32 only F differs between the two orders
    // (VoH and LoH round differently, by ~1e-7), which is harmless except where F0 → 0: there
    // F = (1 − VoH)⁵ alone amplifies it by 5/(1 − VoH). Such channels are measured against the
    // specular lobe at F0 = 0.04 instead, as in `gpu_brdf_matches_the_f64_reference`. What the
    // f64 mirror shows for the same inputs (see below) is not held against the shader.
    for model in BrdfModel::ALL {
        let (inputs, out) = random_pairs(model);
        let mut worst = 0.0f64;
        for (k, pair) in out.chunks_exact(2).enumerate() {
            let p = &inputs[2 * k];
            let s = rb::sanitize_surface(surface(p));
            let f0 = DVec3::splat(0.04).lerp(s.albedo, s.metallic);
            let floor = if f0.min_element() < 0.04 {
                let mut q = *p;
                q.albedo_roughness = [0.0, 0.0, 0.0, p.albedo_roughness[3]];
                q.params[0] = 0.0;
                ref_brdf(model, &q).x
            } else {
                0.0
            };
            // The inputs themselves are not exactly reciprocal: |v| ≠ |l| by an f32 rounding, and
            // (v − l)·h = (|v|² − |l|²)/|v + l| makes VoH ≠ LoH by ~1e-7/|v + l|, which grows as v
            // approaches −l. The f64 mirror at the same inputs measures that part.
            let (ref_ab, ref_ba) = (ref_brdf(model, p), ref_brdf(model, &inputs[2 * k + 1]));
            for c in 0..3 {
                let (a, b) = (pair[0].brdf[c] as f64, pair[1].brdf[c] as f64);
                let scale = a.max(b).max(floor);
                let inherent = (ref_ab[c] - ref_ba[c]).abs();
                let err = if scale > 0.0 { ((a - b).abs() - inherent).max(0.0) / scale } else { 0.0 };
                assert!(err <= 1e-5, "{model:?}: f(v,l) = {a} vs f(l,v) = {b} ({err:.2e}) for {p:?}");
                worst = worst.max(err);
            }
        }
        eprintln!("A8 {model:?}: {} pairs, worst relative asymmetry {worst:.2e}", out.len() / 2);
    }
}

/// The relative error bound of an f32 evaluation against the f64 mirror at the same inputs.
///
/// Away from the guards every step of the WGSL is a handful of roundings (+, −, × correctly
/// rounded; WGSL allows 2.5 ULP for ÷ and 2 ULP for inverseSqrt), about 40 of them on the longest
/// path, so the rounding alone stays below 40·2.5·2u ≈ 1.2e-5. The conditioning adds to that:
/// h is normalised in f32 (error ~4u), and D = (α/(|n×h|² + (NoH·α)²))²/π turns an absolute error
/// δ in n×h into a relative error of at most 2·2|n×h|δ/(|n×h|² + α²) ≤ 2δ/α, i.e. ~8u/α; the dot
/// products NoV, NoL (error ~3u) enter V as ~3u/NoV ≤ 2e-5 at NoV = 0.01; and F = F0 + (1−F0)·x⁵
/// with x = 1 − VoH has relative error ≤ 5·4u/F0 ≤ 3e-5 for F0 ≥ 0.04. Hence 1e-4 for α ≥ 0.01
/// (r ≥ 0.1), with 16u/α on top for sharper lobes (4.7e-4 more at α = 0.002025).
fn f32_bound(alpha: f64) -> f64 {
    1e-4 + if alpha < 0.01 { 16.0 * U / alpha } else { 0.0 }
}

/// [`f32_bound`] for `model` at sanitised perceptual roughness `r`. The seed's D is not written
/// in the Lagrange form: 1 − NoH²(1 − α²) cancels near the peak, so an error of ~6u in NoH² is
/// amplified to 6u/α² (α = r there), 1.8e-4 at r = 0.045.
fn model_bound(model: BrdfModel, r: f64) -> f64 {
    match model {
        BrdfModel::Seed => 1e-4 + 8.0 * U / (r * r),
        _ => f32_bound(r * r),
    }
}

#[test]
fn gpu_brdf_matches_the_f64_reference() {
    // Every evaluation of the random pairs (NoV, NoL > 0.01) against the f64 mirror: f, the point
    // light's radiance, and D/G1/V, within `f32_bound`. Channels whose F0 is below 0.04 (metals of
    // a dark channel) are held to the bound relative to the value f would have at F0 = 0.04, as
    // F = x⁵ alone is ill-conditioned near VoH = 1.
    for model in BrdfModel::ALL {
        let (inputs, out) = random_pairs(model);
        let (mut worst_f, mut worst_light, mut worst_terms) = (0.0f64, 0.0f64, 0.0f64);
        let mut worst_sharp = 0.0f64;
        for (p, o) in inputs.iter().zip(out) {
            let s = rb::sanitize_surface(surface(p));
            let r = s.perceptual_roughness;
            let bound = model_bound(model, r);
            let f = ref_brdf(model, p);
            let light = ref_light(model, p);
            // I·NoL·attenuation, the factor from f to the light's radiance.
            let pos = Vec3::from(p.light.position).as_dvec3();
            let factor = Vec3::from(p.light.intensity).as_dvec3()
                * (d3(p.n).dot(pos.normalize()).min(1.0)
                    * lights::range_window(pos.length_squared(), p.light.range as f64, RangeWindow::Smooth)
                    / pos.length_squared().max(lights::MIN_LIGHT_DISTANCE_SQ));
            // The specular lobe at F0 = 0.04 (albedo 0, metallic 0): the error scale of channels
            // whose F0 is lower.
            let f0 = DVec3::splat(0.04).lerp(s.albedo, s.metallic);
            let floor = if f0.min_element() < 0.04 {
                let mut q = *p;
                q.albedo_roughness = [0.0, 0.0, 0.0, p.albedo_roughness[3]];
                q.params[0] = 0.0;
                ref_brdf(model, &q).x
            } else {
                0.0
            };
            for c in 0..3 {
                let scale = f[c].max(floor);
                let err = (o.brdf[c] as f64 - f[c]).abs() / scale;
                assert!(
                    err <= bound,
                    "{model:?}: f = {} vs f64 {} ({err:.2e} > {bound:.2e}) at {p:?}",
                    o.brdf[c],
                    f[c]
                );
                let lscale = light[c].max(floor * factor[c]);
                let lerr = (o.light[c] as f64 - light[c]).abs() / lscale;
                assert!(lerr <= bound, "{model:?}: light = {} vs f64 {} ({lerr:.2e}) at {p:?}", o.light[c], light[c]);
                let alpha = if model == BrdfModel::Seed { r } else { r * r };
                if alpha >= 0.01 {
                    worst_f = worst_f.max(err);
                    worst_light = worst_light.max(lerr);
                } else {
                    worst_sharp = worst_sharp.max(err);
                }
            }
            let terms = ref_terms(p);
            let alpha_terms = p.params[1] as f64;
            for (t, (&gpu, &want)) in o.terms[..3].iter().zip(&terms).enumerate() {
                let err = rel_err(gpu as f64, want);
                assert!(err <= f32_bound(alpha_terms), "{model:?}: term {t} = {gpu} vs f64 {want} at {p:?}");
                worst_terms = worst_terms.max(err);
            }
        }
        eprintln!(
            "{model:?}: max relative error vs f64 over {} inputs: f {worst_f:.2e} (α ≥ 0.01), {worst_sharp:.2e} (α < 0.01); light {worst_light:.2e}; D/G1/V {worst_terms:.2e}",
            inputs.len()
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Sweeps: A9 / case 25, case 12

#[test]
fn brdf_is_finite_and_non_negative_over_a_million_inputs() {
    // A9 / case 25: random (n, v, l) with exact 0 and ±1 dot products mixed in, roughness in
    // {0, 1e-7, 0.045, 0.089, 0.5, 1}, metallic in {0, 0.5, 1}, base in {0, 0.04, 1}; one input in
    // eight has a non-finite or out-of-range material instead (case 12). Lights at distances down
    // to 0, with and without a range, up to 1e7 W/sr. f, the light's radiance and D/G1/V (for h
    // in the upper hemisphere) must all be finite and ≥ 0: 0 failures. (These random inputs do not
    // find the one non-finite case known, which needs v and l at grazing angles on opposite sides:
    // see `brdf_is_finite_when_the_half_vector_points_below_the_surface`.)
    let axes = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
    let wild = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -1.0, 2.0, 1e30, -0.0, f32::MIN_POSITIVE / 4.0];
    for model in BrdfModel::ALL {
        let count = if model == BrdfModel::Standard { 1_000_000 } else { 1 << 18 };
        let mut rng = Rng(rand_xoshiro::rand_core::SeedableRng::seed_from_u64(0xf1_17e ^ model.shader_id() as u64));
        let mut inputs = Vec::with_capacity(count);
        for _ in 0..count {
            // The normal: an axis (so that dot products with other axes are exactly 0 or ±1),
            // or a random direction.
            let n = if rng.chance(0.5) { rng.pick(&axes) } else { rng.sphere().as_vec3() };
            let dir = |rng: &mut Rng, other: Option<Vec3>| -> Vec3 {
                match rng.next() % 8 {
                    0 => n,
                    1 => -n,
                    2 => rng.pick(&axes),
                    3 => other.map_or(n, |o| -o),
                    4 => other.unwrap_or(n),
                    5 => {
                        // Grazing, just above or below the surface.
                        let t = n.any_orthonormal_vector();
                        (t + n * rng.pick(&[1e-7f32, -1e-7, 1e-4, -1e-4, 0.0])).normalize()
                    }
                    _ => rng.sphere().as_vec3(),
                }
            };
            let v = dir(&mut rng, None);
            let l = dir(&mut rng, Some(v));
            let base = [0.0f32, 0.04, 1.0];
            let mut albedo = Vec3::new(rng.pick(&base), rng.pick(&base), rng.pick(&base));
            let mut roughness = rng.pick(&[0.0f32, 1e-7, 0.045, 0.089, 0.5, 1.0]);
            let mut metallic = rng.pick(&[0.0f32, 0.5, 1.0]);
            if rng.chance(0.125) {
                albedo = Vec3::new(rng.pick(&wild), rng.pick(&wild), rng.pick(&wild));
                roughness = rng.pick(&wild);
                metallic = rng.pick(&wild);
            }
            let r = roughness.clamp(0.045, 1.0);
            let alpha = if r.is_finite() { r * r } else { 1.0 };
            let h = (v + l).normalize_or(n);
            let distance = rng.pick(&[0.0f32, 1e-7, 1e-3, 1.0, 100.0]);
            let range = rng.pick(&[0.0f32, 0.5, 1.0, 2.0]) * distance;
            let intensity = rng.pick(&[1.0f32, 1e7]);
            let p = with_terms(input(n, v, l, albedo, roughness, metallic), h, alpha);
            inputs.push(with_light(p, l * distance, range, intensity));
        }
        let out = eval(model, &inputs);
        let mut failures = 0usize;
        let mut first = None;
        for (p, o) in inputs.iter().zip(&out) {
            // D(h) is defined for h in the upper hemisphere; the probe's D/G1/V take any h.
            let terms_ok = finite_non_negative(o.terms) || d3(p.n).dot(d3(p.h)) <= 0.0;
            if !(finite_non_negative(o.brdf) && finite_non_negative(o.light) && terms_ok) {
                failures += 1;
                first.get_or_insert((*p, *o));
            }
        }
        assert_eq!(failures, 0, "{model:?}: {failures} non-finite or negative outputs, first {first:?}");
        eprintln!("A9 {model:?}: {count} inputs, 0 non-finite or negative outputs");
    }
}

#[test]
fn out_of_range_material_inputs_are_clamped() {
    // Case 12: non-finite, negative and > 1 inputs give exactly what the sanitised material gives
    // (albedo and metallic clamped to [0, 1], NaN → 0; roughness clamped to [0.045, 1], NaN → 1).
    let v = Vec3::new(0.3, 0.2, 0.9).normalize();
    let l = Vec3::new(-0.5, 0.1, 0.8).normalize();
    let wild: [(Vec3, f32, f32); 10] = [
        (Vec3::splat(f32::NAN), f32::NAN, f32::NAN),
        (Vec3::splat(f32::INFINITY), f32::INFINITY, f32::INFINITY),
        (Vec3::splat(f32::NEG_INFINITY), f32::NEG_INFINITY, f32::NEG_INFINITY),
        (Vec3::new(2.0, -1.0, 0.5), -1.0, 2.0),
        (Vec3::new(1e30, -1e30, 0.3), 2.0, -1.0),
        (Vec3::new(0.5, 0.5, 0.5), -0.0, -0.0),
        (Vec3::new(f32::NAN, 0.7, 2.0), 0.3, 0.5),
        (Vec3::splat(0.8), 1e-30, 1e-30),
        (Vec3::splat(0.8), f32::MAX, f32::MAX),
        (Vec3::splat(0.8), f32::MIN_POSITIVE / 8.0, 0.5),
    ];
    let sanitise = |x: f32, fallback: f32, lo: f32| if x.is_finite() { x.clamp(lo, 1.0) } else { fallback };
    let mut inputs = Vec::new();
    for &(albedo, r, m) in &wild {
        let clean = Vec3::new(sanitise(albedo.x, 0.0, 0.0), sanitise(albedo.y, 0.0, 0.0), sanitise(albedo.z, 0.0, 0.0));
        inputs.push(input(Z, v, l, albedo, r, m));
        inputs.push(input(Z, v, l, clean, sanitise(r, 1.0, 0.045), sanitise(m, 0.0, 0.0)));
    }
    for model in BrdfModel::ALL {
        let out = eval(model, &inputs);
        for (k, pair) in out.chunks_exact(2).enumerate() {
            assert!(
                finite_non_negative(pair[0].brdf) && finite_non_negative(pair[0].light),
                "{model:?} {:?}: {:?}",
                wild[k],
                pair[0]
            );
            assert_eq!(pair[0].brdf, pair[1].brdf, "{model:?}: {:?} is not its clamped self", wild[k]);
            assert_eq!(pair[0].light, pair[1].light, "{model:?}: {:?}", wild[k]);
            let reference = ref_brdf(model, &inputs[2 * k]);
            assert!(
                rel_err3(pair[0].brdf, reference) <= model_bound(model, 0.045),
                "{model:?} {:?}: {:?} vs {reference}",
                wild[k],
                pair[0].brdf
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Hard cases 1–11, 13

#[test]
fn ggx_is_finite_at_roughness_zero_with_noh_one() {
    // Cases 1 and 5: v = l = n, so NoH = NoV = NoL = 1. With α clamped to 0.045² the peak is
    // D = 1/(πα²) = 77 624.7 and V = 1/4, so f = F0·D·V + (1 − F0)(1 − m)·albedo/π, finite.
    let normals = [Z, -Vec3::X, Vec3::new(1.0, 2.0, 3.0).normalize(), Vec3::new(-0.3, 0.9, -0.1).normalize()];
    let mut inputs = Vec::new();
    let mut cases = Vec::new();
    for n in normals {
        for r in [0.0f32, 1e-7, 0.045] {
            for (albedo, m) in [(0.5f32, 0.0f32), (1.0, 1.0), (0.04, 1.0)] {
                let p = with_terms(input(n, n, n, Vec3::splat(albedo), r, m), n, ALPHA_MIN as f32);
                inputs.push(with_light(p, n * 0.5, 0.0, 1.0));
                cases.push((n, r, albedo as f64, m as f64));
            }
        }
    }
    for model in [BrdfModel::Standard, BrdfModel::Fast] {
        let out = eval(model, &inputs);
        for ((n, r, albedo, m), o) in cases.iter().zip(&out) {
            let alpha = 0.045f32 * 0.045;
            let d_peak = 1.0 / (std::f64::consts::PI * alpha as f64 * alpha as f64);
            assert!((d_peak - 77_624.7).abs() < 0.1);
            let f0 = 0.04 * (1.0 - m) + albedo * m;
            let expected = f0 * d_peak * 0.25 + (1.0 - f0) * (1.0 - m) * albedo / std::f64::consts::PI;
            assert!(finite_non_negative(o.brdf) && finite_non_negative(o.light), "{o:?}");
            let err = rel_err(o.brdf[0] as f64, expected);
            assert!(err <= 1e-4, "{model:?} n = {n} r = {r}: f = {} vs {expected}", o.brdf[0]);
            // The light at distance 0.5 on the normal: L = f·I·NoL/d², the case-1 bound, exactly.
            let light = expected * 1.0 / 0.25;
            assert!(rel_err(o.light[0] as f64, light) <= 1e-4, "{model:?}: L = {} vs {light}", o.light[0]);
            assert!(rel_err(o.terms[0] as f64, d_peak) <= 1e-4, "D = {}", o.terms[0]);
        }
    }
}

#[test]
fn ggx_lobe_is_not_lost_off_peak_at_roughness_zero() {
    // Case 2: NoH = 0.9999 at roughness 0. Unclamped, D would be 0; with α = 0.045², D ≈ 31.3.
    let theta_h = 0.9999f64.acos();
    let mut inputs = Vec::new();
    for beta in [0.1f64, 0.5, 1.0] {
        let v = DVec3::new((theta_h + beta).sin(), 0.0, (theta_h + beta).cos()).as_vec3();
        let l = DVec3::new((theta_h - beta).sin(), 0.0, (theta_h - beta).cos()).as_vec3();
        let h = DVec3::new(theta_h.sin(), 0.0, theta_h.cos()).as_vec3();
        inputs.push(with_terms(input(Z, v, l, Vec3::splat(0.9), 0.0, 1.0), h, ALPHA_MIN as f32));
    }
    let out = eval(BrdfModel::Standard, &inputs);
    for (p, o) in inputs.iter().zip(&out) {
        let d = ref_terms(p)[0];
        assert!((d - 31.3).abs() < 0.1, "f64 D = {d}");
        assert!(rel_err(o.terms[0] as f64, d) <= f32_bound(ALPHA_MIN), "D = {} vs {d}", o.terms[0]);
        let f = ref_brdf(BrdfModel::Standard, p);
        assert!(f.x > 1.0, "the lobe must survive: {f}");
        assert!(rel_err3(o.brdf, f) <= f32_bound(ALPHA_MIN), "f = {:?} vs {f}", o.brdf);
    }
}

#[test]
fn visibility_is_finite_and_clamped_at_grazing_view() {
    // Case 3: NoV ∈ {1e-6, 0, −1e-3} is clamped to 1e-4, so V is exactly V(1e-4, NoL, α), e.g.
    // V_hc(1e-4, 1, α) = 0.5/(√(1e-8(1−α²)+α²) + 1e-4), and f is finite and > 0 for every model.
    let l = Z;
    let grazing = |nv: f32| Vec3::new((1.0 - nv * nv).sqrt(), 0.0, nv);
    let mut inputs = Vec::new();
    for nv in [1e-6f32, 0.0, -1e-3, 1e-4] {
        for r in [0.0f32, 0.5, 1.0] {
            let alpha = r.max(0.045) * r.max(0.045);
            inputs.push(with_terms(input(Z, grazing(nv), l, Vec3::splat(0.5), r, 0.0), Z, alpha));
        }
    }
    for model in BrdfModel::ALL {
        let out = eval(model, &inputs);
        for (p, o) in inputs.iter().zip(&out) {
            assert!(finite_non_negative(o.brdf) && o.brdf[0] > 0.0, "{model:?}: {o:?} at {p:?}");
            assert!(finite_non_negative(o.light) && o.light[0] > 0.0, "{model:?}: {o:?}");
            assert!(rel_err3(o.brdf, ref_brdf(model, p)) <= model_bound(model, 0.045), "{model:?}: {o:?}");
        }
        // V at the three clamped NoV equals V at NoV = 1e-4 (the last row), for each roughness.
        for k in 0..3 {
            let clamped = out[9 + k].terms[2];
            let alpha = inputs[9 + k].params[1] as f64;
            let expected = 0.5 / ((1e-8 * (1.0 - alpha * alpha) + alpha * alpha).sqrt() + 1e-4);
            assert!(rel_err(clamped as f64, expected) <= 1e-4, "V(1e-4, 1) = {clamped} vs {expected}");
            for row in 0..3 {
                assert_eq!(out[3 * row + k].terms[2], clamped, "NoV row {row} is not clamped");
            }
        }
    }
}

#[test]
fn light_below_the_horizon_contributes_exactly_zero_and_fades_continuously() {
    // Case 4: NoL ≤ 0 gives exactly 0 (skipped before any division, never Inf·0); as NoL → 0⁺
    // the radiance goes to 0 like NoL.
    let v = Vec3::new(0.3, 0.0, 0.95).normalize();
    let grazing = |nl: f32| Vec3::new(-(1.0 - nl * nl).max(0.0).sqrt(), 0.0, nl);
    let below = [0.0f32, -1e-7, -1e-3, -0.5, -1.0];
    let above = [1e-1f32, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7];
    let mut inputs = Vec::new();
    for r in [0.0f32, 0.3, 1.0] {
        for &nl in below.iter().chain(&above) {
            inputs.push(input(Z, v, grazing(nl), Vec3::splat(0.7), r, 0.0));
        }
    }
    for model in BrdfModel::ALL {
        let out = eval(model, &inputs);
        for (row, chunk) in out.chunks(below.len() + above.len()).enumerate() {
            for (k, o) in chunk[..below.len()].iter().enumerate() {
                assert_eq!(o.brdf[..3], [0.0; 3], "{model:?} row {row}: NoL = {}", below[k]);
                assert_eq!(o.light[..3], [0.0; 3], "{model:?} row {row}: NoL = {}", below[k]);
            }
            // L/NoL settles to the grazing value of f·I/d²: no jump, no blow-up.
            let per_nol: Vec<f64> =
                chunk[below.len()..].iter().zip(&above).map(|(o, &nl)| o.light[0] as f64 / nl as f64).collect();
            let limit = *per_nol.last().unwrap();
            assert!(limit.is_finite() && limit > 0.0, "{model:?}: {per_nol:?}");
            for (x, nl) in per_nol[3..].iter().zip(&above[3..]) {
                assert!(rel_err(*x, limit) < 1e-2, "{model:?} row {row}: L/NoL at NoL = {nl} is {x}, limit {limit}");
            }
        }
    }
}

#[test]
fn light_at_zero_distance_is_finite_and_bounded() {
    // Case 6: d = 0 (no direction: l = n) and d = 1e-7 (d² = 1e-14, normalised): attenuation
    // 1/max(d², 1e-4) = 1e4, so L = f·I·NoL·1e4, finite, ≤ 1e4·I·f.
    let v = Vec3::new(0.2, -0.3, 0.9).normalize();
    let dir = Vec3::new(0.4, 0.1, 0.8).normalize();
    let mut inputs = Vec::new();
    for r in [0.0f32, 0.5] {
        for pos in [Vec3::ZERO, dir * 1e-7, Z * 1e-7, -dir * 1e-7] {
            for intensity in [1.0f32, 1e7] {
                inputs.push(with_light(input(Z, v, dir, Vec3::splat(0.8), r, 0.0), pos, 0.0, intensity));
            }
        }
    }
    for model in BrdfModel::ALL {
        let out = eval(model, &inputs);
        for (p, o) in inputs.iter().zip(&out) {
            assert!(finite_non_negative(o.light), "{model:?}: {o:?} at {p:?}");
            let reference = ref_light(model, p);
            let pos = Vec3::from(p.light.position).as_dvec3();
            let l = if pos.length_squared() > 1e-20 { pos.normalize() } else { DVec3::Z };
            let f = rb::brdf_eval(model, DVec3::Z, d3(p.v), l, surface(p));
            let bound = 1e4 * p.light.intensity[0] as f64 * f.max_element();
            assert!(reference.max_element() <= bound * (1.0 + 1e-12));
            if l.z > 0.0 {
                assert!(reference.x > 0.0);
            } else {
                assert_eq!(o.light[..3], [0.0; 3], "a light below the surface contributes nothing");
            }
            assert!(
                rel_err3(o.light, reference) <= model_bound(model, 0.045),
                "{model:?}: {:?} vs {reference}",
                o.light
            );
        }
    }
}

#[test]
fn light_beyond_its_range_is_exactly_zero_and_continuous_at_it() {
    // Case 7: window saturate(1 − (d/range)⁴)²: exactly 0 (never negative) for d ≥ range, and
    // continuous at d = range, where it vanishes like (4(1 − d/range))².
    let v = Vec3::new(0.0, 0.3, 0.95).normalize();
    let l = Vec3::new(0.5, 0.0, 0.85).normalize();
    let range = 2.0f32;
    let mut distances: Vec<f32> = vec![2.0, 2.0001, 2.5, 1e3];
    let sweep: Vec<f32> = (0..2001).map(|i| 1.8 + 0.4 * i as f32 / 2000.0).collect();
    distances.extend(&sweep);
    let inputs: Vec<ProbeInput> =
        distances.iter().map(|&d| with_light(input(Z, v, l, Vec3::splat(0.6), 0.4, 0.0), l * d, range, 5.0)).collect();
    for model in BrdfModel::ALL {
        let out = eval(model, &inputs);
        for o in &out[..4] {
            assert_eq!(o.light[..3], [0.0; 3], "{model:?}: beyond the range");
        }
        let values: Vec<f64> = out[4..].iter().map(|o| o.light[0] as f64).collect();
        for (d, pair) in sweep.windows(2).zip(values.windows(2)) {
            assert!(pair[1] <= pair[0], "{model:?}: not decreasing at d = {}", d[1]);
            assert!(pair[1] >= 0.0);
        }
        for (&d, (&x, p)) in sweep.iter().zip(values.iter().zip(&inputs[4..])) {
            let reference = ref_light(model, p).x;
            if d >= range {
                assert_eq!(x, 0.0, "{model:?}: d = {d}");
            } else {
                // Near the range the window ~(4ε)² cancels; compare there against the scale of the
                // unwindowed radiance, elsewhere relatively.
                let unwindowed =
                    reference.max(ref_light(model, &with_light(*p, Vec3::from(p.light.position), 0.0, 5.0)).x * 1e-4);
                assert!((x - reference).abs() <= 1e-4 * unwindowed, "{model:?}: d = {d}: {x} vs {reference}");
            }
        }
        let just_inside = values[sweep.iter().position(|&d| d >= range).unwrap() - 1];
        assert!(
            just_inside < 1e-5 * values[0],
            "{model:?}: not continuous at the range: {just_inside} vs {}",
            values[0]
        );
    }
}

#[test]
fn half_vector_is_guarded_when_v_is_opposite_l() {
    // Case 8: v + l ≈ 0. Below |v+l|² = 1e-12 the half vector falls back to n; the output is
    // finite and non-negative, and equals the f64 mirror.
    let pairs = [
        (Vec3::new(1.0, 0.0, 1e-7), Vec3::new(-1.0, 0.0, 1e-7)),
        (Vec3::new(1.0, 0.0, 1e-4).normalize(), Vec3::new(-1.0, 0.0, 1e-4).normalize()),
        (Vec3::new(0.6, 0.8, -1e-3).normalize(), Vec3::new(-0.6, -0.8, 1e-3).normalize()),
        (-Vec3::new(0.3, 0.2, 0.9).normalize(), Vec3::new(0.3, 0.2, 0.9).normalize()),
        (Vec3::new(0.0, 1.0, 1e-6).normalize(), Vec3::new(0.0, -1.0, 1e-6).normalize()),
    ];
    let mut inputs = Vec::new();
    for (v, l) in pairs {
        for r in [0.0f32, 0.5, 1.0] {
            for m in [0.0f32, 1.0] {
                inputs.push(input(Z, v, l, Vec3::splat(0.9), r, m));
            }
        }
    }
    for model in BrdfModel::ALL {
        let out = eval(model, &inputs);
        for (p, o) in inputs.iter().zip(&out) {
            assert!(finite_non_negative(o.brdf) && finite_non_negative(o.light), "{model:?}: {o:?} at {p:?}");
            let reference = ref_brdf(model, p);
            let scale = reference.max_element().max(1e-30);
            for c in 0..3 {
                // h is nearly undetermined here, so compare on the scale of f.
                assert!(
                    (o.brdf[c] as f64 - reference[c]).abs() <= 1e-3 * scale,
                    "{model:?}: {:?} vs {reference} at {p:?}",
                    o.brdf
                );
            }
        }
    }
}

#[test]
fn brdf_is_finite_when_the_half_vector_points_below_the_surface() {
    // Cases 3, 8 and 9 together: v below the surface (a back-facing shading normal, admitted by
    // the NoV clamp) and l just above it, on the other side, so that v + l points below the
    // surface but is longer than the 1e-6 of the half-vector guard. brdf_eval clamps NoH to 0 but
    // passes |n×h|² of the unclamped h to d_ggx, so D = α²/(π|n×h|⁴): above its peak 1/(πα²),
    // without bound as h → −n, and +Inf at h = −n, which the first pair reaches exactly (in f32
    // and in f64). Expected: finite, and the specular lobe no larger than F·D_peak·V (D ≤ its peak);
    // physically D(h) = 0 for NoH ≤ 0 (the χ⁺ of the microfacet model).
    let grazing = |a: f64| DVec3::new(a.cos(), 0.0, a.sin()).as_vec3();
    let pairs = [
        (Vec3::new(-1.0, 0.0, -1e-4), Vec3::new(1.0, 0.0, 1e-5)),
        (-grazing(2e-3), grazing(1e-3)),
        (-grazing(0.3), grazing(0.1)),
    ];
    let mut inputs = Vec::new();
    for (v, l) in pairs {
        for r in [0.0f32, 0.5, 1.0] {
            inputs.push(input(Z, v, l, Vec3::splat(0.8), r, 0.0));
        }
    }
    for model in [BrdfModel::Standard, BrdfModel::Fast, BrdfModel::Ue4] {
        let out = eval(model, &inputs);
        for (p, o) in inputs.iter().zip(&out) {
            assert!(
                finite_non_negative(o.brdf) && finite_non_negative(o.light),
                "{model:?}: f = {:?}, L = {:?} at v = {:?}, l = {:?}",
                o.brdf,
                o.light,
                p.v,
                p.l
            );
            let r = (p.albedo_roughness[3] as f64).max(0.045);
            let (n, v, l) = (d3(p.n), d3(p.v), d3(p.l));
            let (nv, nl) = (n.dot(v).clamp(1e-4, 1.0), n.dot(l).min(1.0));
            let peak = rb::specular_dv(model, nv, nl, 1.0, 0.0, r);
            let bound = peak + 0.8 / std::f64::consts::PI;
            assert!(
                o.brdf[0] as f64 <= bound * (1.0 + 1e-4),
                "{model:?}: f = {} exceeds F·D_peak·V + diffuse = {bound} at v = {:?}, l = {:?}, r = {r}",
                o.brdf[0],
                p.v,
                p.l
            );
        }
    }
}

#[test]
fn back_facing_shading_normal_is_finite_and_lit() {
    // Case 9: a shading normal facing away from the viewer (dot(n, v) < 0), as a normal map can
    // give: NoV is clamped, the output is finite and, with the light above, not black.
    let n = Z;
    let views = [Vec3::new(0.9, 0.0, -0.1).normalize(), Vec3::new(0.0, 0.6, -0.8), -Z];
    let l = Vec3::new(-0.2, 0.1, 0.95).normalize();
    let mut inputs = Vec::new();
    for v in views {
        for r in [0.0f32, 0.3, 1.0] {
            for m in [0.0f32, 1.0] {
                inputs.push(input(n, v, l, Vec3::new(0.9, 0.5, 0.2), r, m));
            }
        }
    }
    for model in BrdfModel::ALL {
        let out = eval(model, &inputs);
        for (p, o) in inputs.iter().zip(&out) {
            assert!(finite_non_negative(o.brdf) && finite_non_negative(o.light), "{model:?}: {o:?}");
            assert!(o.light[0] > 0.0, "{model:?}: black at {p:?}");
            let reference = ref_brdf(model, p);
            let scale = reference.max_element();
            for c in 0..3 {
                assert!(
                    (o.brdf[c] as f64 - reference[c]).abs() <= 1e-3 * scale,
                    "{model:?}: {:?} vs {reference}",
                    o.brdf
                );
            }
        }
    }
}

#[test]
fn fresnel_is_exactly_f0_when_voh_rounds_above_one() {
    // Case 10: VoH = 1 + 2⁻²³ (v = l = n of length 1 + 2⁻²³): 1 − VoH is clamped before the
    // fifth power, so F = F0 exactly and pow() never sees a negative base: a black metal (F0 = 0)
    // gives exactly 0. Also v = l for many f32 vectors just longer than or as long as unit, where
    // dot(v, normalize(v+l)) rounds either way: F stays within a few ULP⁵ of F0.
    let longer = 1.0 + f32::EPSILON;
    let mut inputs = Vec::new();
    for axis in [Z, Vec3::X, -Vec3::Y] {
        for r in [0.0f32, 0.5] {
            inputs.push(input(axis, axis * longer, axis * longer, Vec3::ZERO, r, 1.0));
        }
    }
    let exact = inputs.len();
    let mut rng = Rng(rand_xoshiro::rand_core::SeedableRng::seed_from_u64(10));
    for k in 0..4096 {
        let n = if k % 2 == 0 { Z } else { rng.sphere().as_vec3() };
        let v = rng.around(n.as_dvec3(), 0.05).as_vec3();
        let v = if k < 2048 { v * longer } else { v };
        for r in [0.0f32, 0.5] {
            inputs.push(input(n, v, v, Vec3::ZERO, r, 1.0));
            inputs.push(input(n, v, v, Vec3::ONE, r, 1.0));
        }
    }
    for model in BrdfModel::ALL {
        let out = eval(model, &inputs);
        for o in &out[..exact] {
            assert_eq!(o.brdf[..3], [0.0; 3], "{model:?}: VoH > 1 must give F = F0 = 0 exactly");
        }
        for (p, o) in inputs.iter().zip(&out).skip(exact) {
            assert!(finite_non_negative(o.brdf), "{model:?}: {o:?}");
            if p.albedo_roughness[0] == 0.0 {
                // F = (1 − VoH)⁵ with 1 − VoH at most a few ULP: ~1e-34 times D·V.
                assert!(o.brdf[0] <= 1e-25, "{model:?}: black metal at v = l gives {:?}", o.brdf);
            } else {
                // White metal: F = 1, f = D·V.
                let reference = ref_brdf(model, p);
                let r = p.albedo_roughness[3].max(0.045) as f64;
                assert!(rel_err3(o.brdf, reference) <= model_bound(model, r), "{model:?}: {:?} vs {reference}", o.brdf);
            }
        }
    }
}

#[test]
fn black_and_white_metal_behave() {
    // Case 11: black metal (base 0, metallic 1): F0 = 0, F = (1 − VoH)⁵ ≥ 0, no diffuse lobe, so
    // f = D·V·(1 − VoH)⁵ ≥ 0. White metal (base 1): F ≡ 1, f = D·V in every channel.
    let mut rng = Rng(rand_xoshiro::rand_core::SeedableRng::seed_from_u64(11));
    let mut inputs = Vec::new();
    for k in 0..20_000 {
        let n = rng.sphere();
        let v = rng.around(n, 0.02).as_vec3();
        let l = rng.around(n, 0.02).as_vec3();
        let r = [0.05f32, 0.2, 0.5, 0.8, 1.0][k % 5];
        let base = if k % 2 == 0 { 0.0 } else { 1.0 };
        inputs.push(input(n.as_vec3(), v, l, Vec3::splat(base), r, 1.0));
    }
    for model in BrdfModel::ALL {
        let out = eval(model, &inputs);
        for (p, o) in inputs.iter().zip(&out) {
            assert!(finite_non_negative(o.brdf), "{model:?}: {o:?}");
            assert!(o.brdf[0] == o.brdf[1] && o.brdf[1] == o.brdf[2], "{model:?}: grey metal, coloured f {:?}", o.brdf);
            let (n, v, l) = (d3(p.n), d3(p.v), d3(p.l));
            let h = (v + l).normalize();
            let nh = n.dot(h).clamp(0.0, 1.0);
            let c = n.cross(h);
            let r = p.albedo_roughness[3] as f64;
            let dv = rb::specular_dv(model, n.dot(v).clamp(1e-4, 1.0), n.dot(l).min(1.0), nh, c.dot(c), r);
            let fresnel = if p.albedo_roughness[0] == 0.0 { (1.0 - v.dot(h).clamp(0.0, 1.0)).powi(5) } else { 1.0 };
            let expected = dv * fresnel;
            // Scale: D·V, as F = x⁵ alone is ill-conditioned near VoH = 1 (see f32_bound).
            assert!(
                (o.brdf[0] as f64 - expected).abs() <= model_bound(model, r) * dv.max(expected),
                "{model:?}: f = {} vs D·V·F = {expected} at {p:?}",
                o.brdf[0]
            );
        }
    }
}

#[test]
fn huge_light_intensity_stays_finite_in_f32() {
    // Case 13, the BRDF side: 1e7 W/sr at 1 cm (or closer) on the sharpest lobe, exactly in the
    // reflection direction, is ~2e15 in f32: finite. (Storing it in the Rgba16Float target is the
    // lighting pass's job, which clamps to 65504.)
    let mut inputs = Vec::new();
    for d in [0.0f32, 1e-7, 1e-2, 1.0] {
        for r in [0.0f32, 0.045] {
            inputs.push(with_light(input(Z, Z, Z, Vec3::ONE, r, 1.0), Z * d, 0.0, 1e7));
        }
    }
    for model in BrdfModel::ALL {
        let out = eval(model, &inputs);
        for (p, o) in inputs.iter().zip(&out) {
            assert!(finite_non_negative(o.light), "{model:?}: {o:?}");
            assert!(rel_err3(o.light, ref_light(model, p)) <= model_bound(model, 0.045), "{model:?}: {o:?}");
        }
        if model != BrdfModel::Seed {
            // D_GGX's peak 1/(πα²) times V = 1/4, 1e7 W/sr and 1/max(d², 1e-4) = 1e4.
            assert!(out[0].light[0] > 1e15, "{model:?}: {:?}", out[0].light);
        }
    }
}

/// A spot light's GPU record and its f64 twin, at `position`, pointing along `direction`.
fn spot(position: Vec3, direction: Vec3, inner_deg: f32, outer_deg: f32) -> (gpu_data::Light, lights::Light) {
    let desc = LightDesc {
        intensity: 2.0,
        inner_cone_deg: Some(inner_deg),
        outer_cone_deg: Some(outer_deg),
        ..LightDesc::spot(position.to_array(), direction.to_array())
    };
    (gpu_light(&desc), lights::Light::from_desc(&desc))
}

/// accuracy.md §1 item 15.
#[test]
fn spot_falloff_equals_the_khr_formula_within_1e_5_relative_rmse() {
    // The spot sits 2 m above the shading point (the origin) and is tilted by θ away from it, so
    // the point is θ off the axis. The f64 side evaluates KHR_lights_punctual's formula from the
    // cone angles, at the very f32 position and direction the GPU received.
    let cones = [(0.0, 45.0), (10.0, 30.0), (20.0, 20.0), (0.0, 90.0), (60.0, 90.0), (89.0, 90.0)];
    for (inner, outer) in cones {
        let mut inputs = Vec::new();
        let mut twins = Vec::new();
        let steps = 2000;
        for k in 0..=steps {
            let theta = (outer as f64 * 1.1).min(95.0) * k as f64 / steps as f64;
            let (s, c) = theta.to_radians().sin_cos();
            let direction = Vec3::new(s as f32, -c as f32, 0.0);
            let (gpu, twin) = spot(Vec3::new(0.0, 2.0, 0.0), direction, inner, outer);
            let mut p = input(Vec3::Y, Vec3::Y, Vec3::Y, Vec3::splat(0.5), 0.5, 0.0);
            p.light = gpu;
            inputs.push(p);
            twins.push(twin);
        }
        let out = eval(BrdfModel::Standard, &inputs);
        let (mut err2, mut ref2, mut lit, mut dark) = (0.0f64, 0.0f64, 0, 0);
        for (o, twin) in out.iter().zip(&twins) {
            let reference = lights::incident(twin, DVec3::ZERO).irradiance.x;
            err2 += (o.incident[0] as f64 - reference).powi(2);
            ref2 += reference * reference;
            lit += usize::from(reference > 0.4);
            dark += usize::from(reference == 0.0);
            assert!(o.incident[0].is_finite() && o.incident[0] >= 0.0);
        }
        let rel_rmse = (err2 / ref2).sqrt();
        assert!(rel_rmse <= 1e-5, "cone {inner}°–{outer}°: relative RMSE {rel_rmse:.2e}");
        // The sweep covers the cone's inside and (for outer < 90°) its outside.
        assert!(lit > 0, "cone {inner}°–{outer}°: nothing lit");
        assert!(outer >= 90.0 || dark > 0, "cone {inner}°–{outer}°: nothing outside the cone");
    }
}

/// accuracy.md §8 case 26.
#[test]
fn a_narrow_spot_and_a_hard_edge_stay_finite() {
    // A 0.1° cone: with KHR's floor of 1e-4 on cos θi − cos θo it never reaches full intensity
    // (s·(1 − cos 0.1°) ≈ 0.015), which the f64 formula says too.
    for (inner, outer) in [(0.0, 0.1), (0.1, 0.1), (45.0, 45.0), (90.0, 90.0)] {
        let (gpu, twin) = spot(Vec3::new(0.0, 2.0, 0.0), -Vec3::Y, inner, outer);
        let mut p = input(Vec3::Y, Vec3::Y, Vec3::Y, Vec3::splat(0.5), 0.5, 0.0);
        p.light = gpu;
        let o = eval(BrdfModel::Standard, &[p])[0];
        let reference = lights::incident(&twin, DVec3::ZERO).irradiance.x;
        assert!(o.incident[0].is_finite() && o.light[0].is_finite());
        assert!(
            (o.incident[0] as f64 - reference).abs() <= 1e-5 * reference.max(1e-3),
            "cone {inner}°–{outer}°: {} vs {reference}",
            o.incident[0]
        );
    }
}

#[test]
fn a_directional_light_lights_from_minus_its_direction_at_its_irradiance() {
    let desc = LightDesc { intensity: 3.0, ..LightDesc::directional([0.3, -1.0, 0.2]) };
    let mut p = input(Vec3::Y, Vec3::Y, Vec3::Y, Vec3::splat(0.5), 0.5, 0.0);
    p.light = gpu_light(&desc);
    let o = eval(BrdfModel::Standard, &[p])[0];
    let twin = lights::incident(&lights::Light::from_desc(&desc), DVec3::ZERO);
    assert_eq!(o.incident[0], 3.0, "no falloff: the irradiance is the intensity");
    assert_eq!(o.incident[3], f32::MAX, "at no finite distance");
    let reference = rb::light_radiance(BrdfModel::Standard, DVec3::Y, DVec3::Y, surface(&p), &twin);
    assert!(rel_err3(o.light, reference) <= 1e-5, "{:?} vs {reference}", o.light);
}
