//! An f64 mirror of `shaders/brdf.wgsl` (and of the GGX NDF it imports from `ggx.wgsl`), and the
//! quadratures that integrate it.
//!
//! # The mirror
//!
//! Every function below has a WGSL twin of the same name and is written the same way: the same
//! four models ([`BrdfModel`]), the same sanitising of material inputs, the same guards (perceptual
//! roughness ≥ 0.045, NoV ≥ 1e-4, NoL ≤ 0 skipped before any division, the half vector falling
//! back to n when v ≈ −l, 1 − VoH clamped before the fifth power, distance² ≥ 1e-4, the range
//! window) and the same algebra (the Lagrange form of D_GGX). The only difference is precision:
//! f64 instead of f32, so a disagreement between the two is the shader's rounding or a real
//! divergence, never a different formula. Keep the two in sync.
//!
//! The mirror is faithful to the shader's flaws too. One is known (reported with the tests of
//! tests/brdf.rs): when v lies below the surface (NoV < 0, which the NoV clamp admits) the half
//! vector can point below it; NoH is then clamped to 0 but |n×h|² is not, so D = α²/(π|n×h|⁴)
//! exceeds its peak 1/(πα²) without bound, and is +Inf at h = −n (e.g. n = +Z,
//! v = (−1, 0, −1e-4), l = (1, 0, 1e-5)).
//!
//! # The quadratures (accuracy.md §1, §9 and its Appendix)
//!
//! All of them place the normal at +Z.
//!
//! * [`ndf_nodes`]: ∫ g(θ) cos θ dω for an isotropic g (the NDF normalisation ∫ D cos dω_h). The
//!   polar angle is substituted by w = ln tan θ, which maps the whole hemisphere to the real line
//!   and turns the GGX integrand into 1/(2 cosh²(w − ln α)), a smooth bump of unit width whatever
//!   α is, so a plain midpoint rule converges exponentially (4096 nodes give 1e-12 at α = 0.002025).
//! * [`weak_furnace_nodes`]: ∫ g(θ_m) ⟨v·m⟩ dm (Heitz 2014's weak white furnace, times G1(v)).
//!   The azimuthal integral of ⟨v·m⟩ is done in closed form, the polar one with the same
//!   substitution, split at θ_m = π/2 − θ_v where ⟨v·m⟩ starts to clip. The integrand has a
//!   (θ − θ_k)^{3/2} term there, so each side gets its own panel graded towards the kink
//!   (w = w_k ± e^τ), which keeps the midpoint rule's exponential convergence.
//! * [`specular_nodes`] and [`cosine_nodes`]: the directional albedo E(μ) = ∫ f(v, l) NoL dω_l,
//!   on deterministic stratified (midpoint) grids. A specular lobe is integrated on two grids
//!   combined with the balance heuristic (multiple importance sampling, Veach 1997): half vectors
//!   distributed as D_GGX(h)·NoH at the lobe's α (which follow the lobe however sharp it is), and
//!   light directions uniform in cos θ_l (which cover the horizon at grazing view, where the
//!   reflected half vectors are sparse). Each node carries the weight NoL / (N₁p₁(l) + N₂p₂(l))
//!   times the Jacobian of its grid, so E ≈ Σ weight·f; since f ∝ D ∝ p₁ near the peak, both
//!   weighted integrands are smooth. A diffuse lobe is integrated on the cosine grid alone (its
//!   MIS weight would dip over a region as narrow as the specular lobe). The grids are uniform in
//!   s with u = 1 − (1−s)² for the half vectors and uniform in cos θ_l for the light directions:
//!   in the plain inverse-CDF variables the angles go like √(1−u) at the horizon and the midpoint
//!   rule drops to order h^1.5. The integrands are continuous (they vanish like NoL at the
//!   horizon) with a kink where a lobe meets the horizon, so the error falls roughly as the
//!   inverse square of the resolution. Measured, worst over the Appendix table against a grid of
//!   2.2M nodes: 3.3e-3, 5.1e-4, 1.8e-4, 1.2e-4 and 1.5e-5 at 1.5k, 6k, 11k, 25k and 164k nodes.
//!   The unit tests check that [`AlbedoGrid::FINE`] (164k) reproduces the Appendix to its printed
//!   4 decimals and that [`AlbedoGrid::COARSE`] (6k, the GPU grid) stays within 1e-3 of it.

// `!(x > 0.0)` is how the WGSL guards are written, so that a NaN fails them too; the mirror keeps
// the same form.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::f64::consts::PI;

use glam::DVec3;

use crate::settings::BrdfModel;

use super::lights::Incident;

const INV_PI: f64 = 1.0 / PI;
pub const MIN_PERCEPTUAL_ROUGHNESS: f64 = 0.045;
pub const MIN_N_DOT_V: f64 = 1e-4;

/// The material inputs of one shading point (brdf.wgsl `Surface`), perceptual roughness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    pub albedo: DVec3,
    pub perceptual_roughness: f64,
    pub metallic: f64,
}

impl Surface {
    pub fn new(albedo: impl Into<DVec3>, perceptual_roughness: f64, metallic: f64) -> Self {
        Surface { albedo: albedo.into(), perceptual_roughness, metallic }
    }
}

fn finite_or(x: f64, fallback: f64) -> f64 {
    if x.is_finite() { x } else { fallback }
}

/// brdf.wgsl `sanitize_surface`: non-finite inputs replaced, then clamped.
pub fn sanitize_surface(s: Surface) -> Surface {
    let albedo = DVec3::new(finite_or(s.albedo.x, 0.0), finite_or(s.albedo.y, 0.0), finite_or(s.albedo.z, 0.0))
        .clamp(DVec3::ZERO, DVec3::ONE);
    Surface {
        albedo,
        perceptual_roughness: finite_or(s.perceptual_roughness, 1.0).clamp(MIN_PERCEPTUAL_ROUGHNESS, 1.0),
        metallic: finite_or(s.metallic, 0.0).clamp(0.0, 1.0),
    }
}

/// GGX NDF in the Lagrange form of brdf.wgsl: `n_cross_h_sq` is |n×h|² = sin²θ_h.
pub fn d_ggx(n_dot_h: f64, n_cross_h_sq: f64, alpha: f64) -> f64 {
    let a = n_dot_h * alpha;
    let k = alpha / (n_cross_h_sq + a * a);
    k * k * INV_PI
}

/// The seed report's D, without the square in its denominator.
pub fn d_seed(n_dot_h: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    a2 / (PI * (n_dot_h * n_dot_h * (a2 - 1.0) + 1.0))
}

/// Exact Smith G1 for GGX.
pub fn smith_g1_ggx(n_dot_v: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    2.0 * n_dot_v / (n_dot_v + (a2 + (1.0 - a2) * n_dot_v * n_dot_v).sqrt())
}

/// Height-correlated Smith visibility V = G2/(4·NoV·NoL) (Heitz 2014).
pub fn v_smith_ggx_correlated(n_dot_v: f64, n_dot_l: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    let ggx_v = n_dot_l * (n_dot_v * n_dot_v * (1.0 - a2) + a2).sqrt();
    let ggx_l = n_dot_v * (n_dot_l * n_dot_l * (1.0 - a2) + a2).sqrt();
    0.5 / (ggx_v + ggx_l)
}

/// Hammon 2017's approximate height-correlated V.
pub fn v_smith_ggx_correlated_fast(n_dot_v: f64, n_dot_l: f64, alpha: f64) -> f64 {
    let a = 2.0 * n_dot_l * n_dot_v;
    let b = n_dot_l + n_dot_v;
    0.5 / (a + (b - a) * alpha)
}

/// Separable Schlick-GGX V = G1(v)·G1(l)/(4·NoV·NoL), G1 = x/(x(1−k)+k).
pub fn v_schlick_ggx(n_dot_v: f64, n_dot_l: f64, k: f64) -> f64 {
    0.25 / ((n_dot_v * (1.0 - k) + k) * (n_dot_l * (1.0 - k) + k))
}

fn pow5(x: f64) -> f64 {
    let x2 = x * x;
    x2 * x2 * x
}

/// Schlick Fresnel with F90 = 1; 1 − VoH is clamped to [0, 1].
pub fn f_schlick(f0: DVec3, v_dot_h: f64) -> DVec3 {
    let fc = pow5((1.0 - v_dot_h).clamp(0.0, 1.0));
    f0 + (DVec3::ONE - f0) * fc
}

/// The specular lobe D·V of `model` for clamped dot products; `r` is the sanitised perceptual
/// roughness.
pub fn specular_dv(model: BrdfModel, n_dot_v: f64, n_dot_l: f64, n_dot_h: f64, n_cross_h_sq: f64, r: f64) -> f64 {
    match model {
        BrdfModel::Ue4 => {
            let k = (r + 1.0) * (r + 1.0) / 8.0;
            d_ggx(n_dot_h, n_cross_h_sq, r * r) * v_schlick_ggx(n_dot_v, n_dot_l, k)
        }
        BrdfModel::Fast => {
            let alpha = r * r;
            d_ggx(n_dot_h, n_cross_h_sq, alpha) * v_smith_ggx_correlated_fast(n_dot_v, n_dot_l, alpha)
        }
        BrdfModel::Seed => d_seed(n_dot_h, r) * v_schlick_ggx(n_dot_v, n_dot_l, r),
        BrdfModel::Standard => {
            let alpha = r * r;
            d_ggx(n_dot_h, n_cross_h_sq, alpha) * v_smith_ggx_correlated(n_dot_v, n_dot_l, alpha)
        }
    }
}

/// The two lobes of f(v, l), each already weighted as in [`brdf_eval`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Lobes {
    /// F·D·V.
    pub specular: DVec3,
    /// (1 − F)(1 − metallic)·albedo/π.
    pub diffuse: DVec3,
}

impl Lobes {
    pub fn total(self) -> DVec3 {
        self.specular + self.diffuse
    }
}

/// [`brdf_eval`] split into its specular and diffuse lobes.
pub fn brdf_lobes(model: BrdfModel, n: DVec3, v: DVec3, l: DVec3, surface: Surface) -> Lobes {
    let s = sanitize_surface(surface);
    let n_dot_l = n.dot(l).min(1.0);
    if !(n_dot_l > 0.0) {
        return Lobes::default();
    }
    // As brdf.wgsl: a view direction below the surface is mirrored above it.
    let v_dot_n = n.dot(v);
    let v_up = if v_dot_n < 0.0 { v - 2.0 * v_dot_n * n } else { v };
    let n_dot_v = v_dot_n.abs().clamp(MIN_N_DOT_V, 1.0);
    let h_sum = v_up + l;
    let h_len_sq = h_sum.dot(h_sum);
    let h = if h_len_sq > 1e-12 { h_sum / h_len_sq.sqrt() } else { n };
    let n_dot_h_raw = n.dot(h);
    let n_dot_h = n_dot_h_raw.clamp(0.0, 1.0);
    let v_dot_h = v_up.dot(h).clamp(0.0, 1.0);
    let f0 = DVec3::splat(0.04).lerp(s.albedo, s.metallic);
    let fresnel = f_schlick(f0, v_dot_h);
    let n_cross_h = n.cross(h);
    // D = 0 for microfacets facing away from the normal (χ⁺), as brdf.wgsl.
    let dv = if n_dot_h_raw > 0.0 {
        specular_dv(model, n_dot_v, n_dot_l, n_dot_h, n_cross_h.dot(n_cross_h), s.perceptual_roughness)
    } else {
        0.0
    };
    let specular = fresnel * dv;
    let diffuse = (DVec3::ONE - fresnel) * ((1.0 - s.metallic) * INV_PI) * s.albedo;
    Lobes { specular, diffuse }
}

/// f(v, l) for unit n, v, l (not multiplied by NoL); zero when l is below the surface.
pub fn brdf_eval(model: BrdfModel, n: DVec3, v: DVec3, l: DVec3, surface: Surface) -> DVec3 {
    brdf_lobes(model, n, v, l, surface).total()
}

/// Reflected radiance from one light's incident light, lobe by lobe (brdf.wgsl `light_lobes`):
/// multiple-scattering compensation scales the specular one. A light at the point (l = 0) lights
/// it along the normal.
pub fn light_lobes(model: BrdfModel, n: DVec3, v: DVec3, surface: Surface, light: &Incident) -> Lobes {
    let l = if light.l == DVec3::ZERO { n } else { light.l };
    let n_dot_l = n.dot(l);
    if !(n_dot_l > 0.0) || !(light.irradiance.max_element() > 0.0) {
        return Lobes::default();
    }
    let lobes = brdf_lobes(model, n, v, l, surface);
    let scale = light.irradiance * n_dot_l.min(1.0);
    Lobes { specular: lobes.specular * scale, diffuse: lobes.diffuse * scale }
}

/// [`light_lobes`] summed (brdf.wgsl `light_radiance`).
pub fn light_radiance(model: BrdfModel, n: DVec3, v: DVec3, surface: Surface, light: &Incident) -> DVec3 {
    light_lobes(model, n, v, surface, light).total()
}

/// Karis 2014's EnvBRDFApprox: the split-sum specular albedo F0·A + B.
pub fn env_brdf_approx(f0: DVec3, perceptual_roughness: f64, n_dot_v: f64) -> DVec3 {
    let c0 = [-1.0, -0.0275, -0.572, 0.022];
    let c1 = [1.0, 0.0425, 1.04, -0.04];
    let r: [f64; 4] = std::array::from_fn(|i| perceptual_roughness * c0[i] + c1[i]);
    let a004 = (r[0] * r[0]).min((-9.28 * n_dot_v).exp2()) * r[0] + r[1];
    let ab = [-1.04 * a004 + r[2], 1.04 * a004 + r[3]];
    (f0 * ab[0] + ab[1]).max(DVec3::ZERO)
}

/// Reflected radiance under constant ambient radiance `ambient`.
pub fn ambient_radiance(n: DVec3, v: DVec3, surface: Surface, ambient: DVec3) -> DVec3 {
    let s = sanitize_surface(surface);
    let n_dot_v = n.dot(v).abs().clamp(MIN_N_DOT_V, 1.0);
    let f0 = DVec3::splat(0.04).lerp(s.albedo, s.metallic);
    let specular = env_brdf_approx(f0, s.perceptual_roughness, n_dot_v);
    let diffuse = (1.0 - s.metallic) * s.albedo;
    ambient * (specular + diffuse)
}

// ---------------------------------------------------------------------------------------------
// Quadrature

/// A node of a quadrature over the polar angle of the hemisphere around +Z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolarNode {
    pub cos_theta: f64,
    pub sin_theta: f64,
    pub weight: f64,
}

impl PolarNode {
    /// The direction at this polar angle in the XZ plane (φ = 0).
    pub fn direction(&self) -> DVec3 {
        DVec3::new(self.sin_theta, 0.0, self.cos_theta)
    }
}

/// The interval of w = ln tan θ that holds all but ~e⁻³² of a lobe of width `alpha`: the GGX
/// integrands decay like e^{±2(w − ln α)}, and the tails beyond θ ≈ 45° like e^{−w}.
fn w_range(alpha: f64) -> (f64, f64) {
    let la = alpha.max(1e-12).ln();
    (la.min(0.0) - 16.0, la.max(0.0) + 24.0)
}

/// Midpoint nodes in w = ln tan θ over [lo, hi]; `weight_of(cos, sin)` gives the integrand's
/// measure per unit w at that angle.
fn polar_midpoints(
    lo: f64,
    hi: f64,
    count: usize,
    mut weight_of: impl FnMut(f64, f64) -> f64,
    out: &mut Vec<PolarNode>,
) {
    let dw = (hi - lo) / count as f64;
    for i in 0..count {
        let w = lo + (i as f64 + 0.5) * dw;
        let (cos_theta, sin_theta) = cos_sin_of_tan(w.exp());
        out.push(PolarNode { cos_theta, sin_theta, weight: weight_of(cos_theta, sin_theta) * dw });
    }
}

/// Midpoint nodes on w = `w0` + `side`·e^τ, for τ from ln(1e-15) to ln(`extent`): a panel that
/// starts at `w0` and is graded towards it.
fn graded_panel(
    w0: f64,
    side: f64,
    extent: f64,
    count: usize,
    mut weight_of: impl FnMut(f64, f64) -> f64,
    out: &mut Vec<PolarNode>,
) {
    let (t_lo, t_hi) = (1e-15f64.ln(), extent.ln());
    let dt = (t_hi - t_lo) / count as f64;
    for i in 0..count {
        let e = (t_lo + (i as f64 + 0.5) * dt).exp();
        let w = w0 + side * e;
        let t = w.exp();
        let (cos_theta, sin_theta) = cos_sin_of_tan(t);
        out.push(PolarNode { cos_theta, sin_theta, weight: weight_of(cos_theta, sin_theta) * e * dt });
    }
}

/// (cos θ, sin θ) from t = tan θ ≥ 0, with neither over- nor underflow.
fn cos_sin_of_tan(t: f64) -> (f64, f64) {
    if t <= 1.0 {
        let c = 1.0 / (1.0 + t * t).sqrt();
        (c, t * c)
    } else {
        let u = 1.0 / t;
        let s = 1.0 / (1.0 + u * u).sqrt();
        (u * s, s)
    }
}

/// Nodes for ∫_{H²} g(θ) cos θ dω ≈ Σ weight·g(θ_i), for an isotropic g whose features sit near
/// tan θ = `alpha` or tan θ = 1 (midpoints in w = ln tan θ; dθ = sin θ cos θ dw).
pub fn ndf_nodes(alpha: f64, count: usize) -> Vec<PolarNode> {
    let (lo, hi) = w_range(alpha);
    let mut out = Vec::with_capacity(count);
    // cos θ · 2π sin θ · (dθ/dw = sin θ cos θ)
    polar_midpoints(lo, hi, count, |c, s| 2.0 * PI * c * c * s * s, &mut out);
    out
}

/// ∫ D(h) cos θ_h dω_h for an isotropic `d(cos θ, sin θ)` (1 for a normalised NDF).
pub fn ndf_normalisation(alpha: f64, count: usize, d: impl Fn(f64, f64) -> f64) -> f64 {
    ndf_nodes(alpha, count).iter().map(|n| n.weight * d(n.cos_theta, n.sin_theta)).sum()
}

/// ∫_0^{2π} max(0, sin θ_v sin θ_m cos φ + cos θ_v cos θ_m) dφ, in closed form.
fn azimuthal_clipped_cosine(sin_v: f64, cos_v: f64, sin_m: f64, cos_m: f64) -> f64 {
    let a = sin_v * sin_m;
    let b = cos_v * cos_m;
    if b >= a {
        2.0 * PI * b
    } else {
        let c = b / a;
        let phi0 = (-c).acos();
        2.0 * (b * phi0 + a * (1.0 - c * c).max(0.0).sqrt())
    }
}

/// Nodes for ∫_{H²} g(θ_m) ⟨v·m⟩ dm ≈ Σ weight·g(θ_i), for an isotropic g and v at polar cosine
/// `mu`. With g = D, G1(v)·Σ weight·D = μ is the weak white furnace (Heitz 2014).
pub fn weak_furnace_nodes(mu: f64, alpha: f64, count: usize) -> Vec<PolarNode> {
    let cos_v = mu.clamp(0.0, 1.0);
    let sin_v = (1.0 - cos_v * cos_v).max(0.0).sqrt();
    let (lo, hi) = w_range(alpha);
    // dm = sin θ dθ dφ, dθ = sin θ cos θ dw; the φ integral is closed-form.
    let weight = |c: f64, s: f64| s * s * c * azimuthal_clipped_cosine(sin_v, cos_v, s, c);
    let mut out = Vec::with_capacity(count);
    // ⟨v·m⟩ starts to clip at θ_m = π/2 − θ_v, i.e. tan θ_m = μ / √(1−μ²).
    let w_kink = if sin_v > 0.0 { (cos_v / sin_v).ln() } else { f64::INFINITY };
    if w_kink > lo && w_kink < hi {
        // Each side of the kink gets its own panel, graded towards it by w = w_k ± e^τ: the
        // (w − w_k)^{3/2} term then decays like e^{2.5τ}, and the midpoint rule in τ keeps its
        // exponential convergence instead of dropping to h² at the panel's end.
        let below = count / 2;
        graded_panel(w_kink, -1.0, w_kink - lo, below, weight, &mut out);
        graded_panel(w_kink, 1.0, hi - w_kink, count - below, weight, &mut out);
    } else {
        polar_midpoints(lo, hi, count, weight, &mut out);
    }
    out
}

/// G1(v)·∫ D(m)⟨v·m⟩ dm / μ: 1 for a consistent pair of D and G1.
pub fn weak_furnace_ratio(mu: f64, alpha: f64, count: usize, d: impl Fn(f64, f64) -> f64, g1: f64) -> f64 {
    let projected: f64 =
        weak_furnace_nodes(mu, alpha, count).iter().map(|n| n.weight * d(n.cos_theta, n.sin_theta)).sum();
    g1 * projected / mu
}

/// The resolution of the directional-albedo grids: `ggx_*` for half vectors distributed as
/// D_GGX·NoH, `cos_*` for light directions uniform in cos θ_l. φ covers [0, π] only: every
/// integrand here is symmetric about the plane of n and v.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AlbedoGrid {
    pub ggx_theta: usize,
    pub ggx_phi: usize,
    pub cos_theta: usize,
    pub cos_phi: usize,
}

impl AlbedoGrid {
    /// 2^17 + 2^15 nodes: reproduces the Appendix of accuracy.md to its printed 4 decimals.
    pub const FINE: AlbedoGrid = AlbedoGrid { ggx_theta: 512, ggx_phi: 256, cos_theta: 256, cos_phi: 128 };
    /// 6144 nodes, for GPU evaluation: within 1e-3 of [`Self::FINE`] on the Appendix table
    /// (5.1e-4 measured, at grazing view), half of acceptance test A4's 2e-3.
    pub const COARSE: AlbedoGrid = AlbedoGrid { ggx_theta: 96, ggx_phi: 48, cos_theta: 48, cos_phi: 32 };

    /// Nodes of [`specular_nodes`] (before those below the horizon are dropped).
    pub fn len(&self) -> usize {
        self.ggx_theta * self.ggx_phi + self.cos_theta * self.cos_phi
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A light direction and its quadrature weight: E ≈ Σ weight·f(v, l).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlbedoNode {
    pub l: DVec3,
    pub weight: f64,
}

/// The view direction of the albedo quadratures: polar cosine `mu` in the XZ plane, n = +Z.
pub fn view_at(mu: f64) -> DVec3 {
    let mu = mu.clamp(0.0, 1.0);
    DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu)
}

/// The α of the half-vector grid that follows `model`'s specular lobe: α = r² for the GGX
/// models, α = r for the seed's (whose D, divided by D_GGX(α = r), is (α²+tan²θ)/(1+tan²θ) ∈ [α², 1]).
pub fn sampling_alpha(model: BrdfModel, perceptual_roughness: f64) -> f64 {
    let r = sanitize_surface(Surface::new(DVec3::ONE, perceptual_roughness, 0.0)).perceptual_roughness;
    match model {
        BrdfModel::Seed => r,
        _ => r * r,
    }
}

/// Nodes for a specular lobe's E(μ) = ∫ f(v, l) NoL dω_l, with v = [`view_at`]`(mu)` and n = +Z:
/// the half-vector grid at `sampling_alpha` and the cosine grid, combined by the balance
/// heuristic (see the module documentation). Directions below the horizon are left out.
pub fn specular_nodes(mu: f64, sampling_alpha: f64, grid: AlbedoGrid) -> Vec<AlbedoNode> {
    let v = view_at(mu);
    let a = sampling_alpha.max(1e-6);
    // Both grids are mirrored in φ, so each node stands for two samples of the full sphere.
    let n1 = 2.0 * (grid.ggx_theta * grid.ggx_phi) as f64;
    let n2 = 2.0 * (grid.cos_theta * grid.cos_phi) as f64;
    let ggx_pdf = |h: DVec3, v_dot_h: f64| {
        let sin2 = h.x * h.x + h.y * h.y;
        d_ggx(h.z, sin2, a) * h.z / (4.0 * v_dot_h)
    };
    // NoL / (N₁p₁ + N₂p₂), for samples of the plain (u, φ) grids; each grid below multiplies it
    // by the Jacobian of its change of variable.
    let weight = |l: DVec3, h: DVec3, v_dot_h: f64| {
        let p1 = ggx_pdf(h, v_dot_h);
        let p2 = l.z * INV_PI;
        2.0 * l.z / (n1 * p1 + n2 * p2)
    };
    let mut out = Vec::with_capacity(grid.len());
    for i in 0..grid.ggx_theta {
        // Uniform in s, with u = 1 − (1−s)² the CDF of D·NoH: in u itself θ_h ∝ √(1−u) near the
        // horizon, which would cost the midpoint rule its h² order.
        let s = (i as f64 + 0.5) / grid.ggx_theta as f64;
        let du_ds = 2.0 * (1.0 - s);
        let u = 1.0 - (1.0 - s) * (1.0 - s);
        // Inverse CDF: tan²θ_h = α²u/(1−u).
        let tan_h = a * u.sqrt() / (1.0 - s);
        let cos_h = 1.0 / (1.0 + tan_h * tan_h).sqrt();
        let sin_h = tan_h * cos_h;
        for j in 0..grid.ggx_phi {
            let phi = PI * (j as f64 + 0.5) / grid.ggx_phi as f64;
            let h = DVec3::new(sin_h * phi.cos(), sin_h * phi.sin(), cos_h);
            let v_dot_h = v.dot(h);
            if !(v_dot_h > 0.0) {
                continue;
            }
            let l = 2.0 * v_dot_h * h - v;
            if !(l.z > 0.0) {
                continue;
            }
            out.push(AlbedoNode { l, weight: weight(l, h, v_dot_h) * du_ds });
        }
    }
    for i in 0..grid.cos_theta {
        // Uniform in cos θ_l rather than u = sin²θ_l (du = 2 cos θ_l d cos θ_l), for the same
        // reason at the horizon.
        let cos_l = (i as f64 + 0.5) / grid.cos_theta as f64;
        let sin_l = (1.0 - cos_l * cos_l).sqrt();
        for j in 0..grid.cos_phi {
            let phi = PI * (j as f64 + 0.5) / grid.cos_phi as f64;
            let l = DVec3::new(sin_l * phi.cos(), sin_l * phi.sin(), cos_l);
            let h = (v + l).normalize();
            out.push(AlbedoNode { l, weight: weight(l, h, v.dot(h)) * 2.0 * cos_l });
        }
    }
    out
}

/// Nodes for a diffuse lobe's E(μ) = ∫ f NoL dω_l (n = +Z): the cosine grid of `grid` alone,
/// uniform in cos θ_l and φ, weight 2π·cos θ_l/N. They integrate a constant f = 1/π to exactly 1.
/// (A diffuse lobe must not share the balance heuristic with a sharp specular grid: its weight
/// would dip over a region as narrow as the lobe, which the cosine grid cannot resolve.)
pub fn cosine_nodes(grid: AlbedoGrid) -> Vec<AlbedoNode> {
    let mut out = Vec::with_capacity(grid.cos_theta * grid.cos_phi);
    for i in 0..grid.cos_theta {
        let cos_l = (i as f64 + 0.5) / grid.cos_theta as f64;
        let sin_l = (1.0 - cos_l * cos_l).sqrt();
        for j in 0..grid.cos_phi {
            let phi = PI * (j as f64 + 0.5) / grid.cos_phi as f64;
            out.push(AlbedoNode {
                l: DVec3::new(sin_l * phi.cos(), sin_l * phi.sin(), cos_l),
                weight: 2.0 * PI * cos_l / (grid.cos_theta * grid.cos_phi) as f64,
            });
        }
    }
    out
}

/// E(μ) = ∫ f(v, l) NoL dω_l for any specular-like `f(v, l)` (n = +Z), on [`specular_nodes`].
pub fn directional_albedo_with(
    mu: f64,
    sampling_alpha: f64,
    grid: AlbedoGrid,
    mut f: impl FnMut(DVec3, DVec3) -> DVec3,
) -> DVec3 {
    let v = view_at(mu);
    specular_nodes(mu, sampling_alpha, grid).iter().map(|node| f(v, node.l) * node.weight).sum()
}

/// The directional albedo of `model`, lobe by lobe: the specular lobe on [`specular_nodes`], the
/// diffuse lobe on [`cosine_nodes`].
pub fn directional_albedo_lobes(model: BrdfModel, surface: Surface, mu: f64, grid: AlbedoGrid) -> Lobes {
    let n = DVec3::Z;
    let v = view_at(mu);
    let mut sum = Lobes::default();
    let alpha = sampling_alpha(model, surface.perceptual_roughness);
    for node in specular_nodes(mu, alpha, grid) {
        sum.specular += brdf_lobes(model, n, v, node.l, surface).specular * node.weight;
    }
    for node in cosine_nodes(grid) {
        sum.diffuse += brdf_lobes(model, n, v, node.l, surface).diffuse * node.weight;
    }
    sum
}

/// The directional albedo E(μ) = ∫ f NoL dω_l of `model` (the white-furnace quantity).
pub fn directional_albedo(model: BrdfModel, surface: Surface, mu: f64, grid: AlbedoGrid) -> DVec3 {
    directional_albedo_lobes(model, surface, mu, grid).total()
}

/// The rows of the Appendix of accuracy.md that the shipped models reproduce: E(μ) for a pure
/// specular lobe with F = 1 (white metal), by model, perceptual roughness and μ.
pub mod appendix {
    use crate::settings::BrdfModel;

    pub const MU: [f64; 6] = [1.0, 0.7, 0.4, 0.2, 0.1, 0.02];
    pub const ROUGHNESS: [f64; 5] = [0.1, 0.25, 0.5, 0.75, 1.0];

    /// `E[r][μ]` for `model` ("student D,a=k=r" is [`BrdfModel::Seed`]).
    pub fn table(model: BrdfModel) -> [[f64; 6]; 5] {
        match model {
            BrdfModel::Standard => [
                [0.9999, 0.9998, 0.9996, 0.9986, 0.9941, 0.9136],
                [0.9957, 0.9932, 0.9828, 0.9463, 0.8968, 0.9393],
                [0.9158, 0.8853, 0.8443, 0.8482, 0.8916, 0.9677],
                [0.6269, 0.6364, 0.6871, 0.7720, 0.8484, 0.9517],
                [0.3069, 0.3789, 0.4989, 0.6416, 0.7602, 0.9214],
            ],
            BrdfModel::Fast => [
                [0.9999, 0.9956, 0.9851, 0.9611, 0.9161, 0.7087],
                [0.9943, 0.9674, 0.9064, 0.8003, 0.7052, 0.7633],
                [0.8951, 0.8179, 0.7262, 0.6992, 0.7483, 0.9085],
                [0.6036, 0.5915, 0.6205, 0.7018, 0.7929, 0.9340],
                [0.3069, 0.3789, 0.4989, 0.6416, 0.7602, 0.9214],
            ],
            BrdfModel::Ue4 => [
                [0.9996, 0.8815, 0.6639, 0.3886, 0.1827, 0.0248],
                [0.9878, 0.8396, 0.5937, 0.3397, 0.1964, 0.1066],
                [0.8598, 0.7047, 0.5233, 0.4067, 0.3597, 0.3322],
                [0.5756, 0.5302, 0.5008, 0.4988, 0.5069, 0.5202],
                [0.3069, 0.3610, 0.4384, 0.5114, 0.5579, 0.6017],
            ],
            BrdfModel::Seed => [
                [0.0372, 0.0364, 0.0368, 0.0412, 0.0495, 0.0682],
                [0.1190, 0.1132, 0.1122, 0.1204, 0.1311, 0.1462],
                [0.2085, 0.2014, 0.2004, 0.2051, 0.2099, 0.2152],
                [0.2428, 0.2405, 0.2402, 0.2413, 0.2422, 0.2432],
                [0.2500, 0.2500, 0.2500, 0.2500, 0.2500, 0.2500],
            ],
        }
    }

    /// The white dielectric (base 1, metallic 0, standard model): (r, μ, E_spec, E_diff, E_total).
    pub const WHITE_DIELECTRIC: [(f64, f64, f64, f64, f64); 16] = [
        (0.05, 1.0, 0.040, 0.960, 1.000),
        (0.05, 0.5, 0.070, 0.955, 1.025),
        (0.05, 0.1, 0.606, 0.940, 1.546),
        (0.05, 0.02, 0.894, 0.934, 1.829),
        (0.25, 1.0, 0.040, 0.960, 1.000),
        (0.25, 0.5, 0.071, 0.955, 1.026),
        (0.25, 0.1, 0.412, 0.940, 1.352),
        (0.25, 0.02, 0.500, 0.934, 1.434),
        (0.5, 1.0, 0.037, 0.960, 0.997),
        (0.5, 0.5, 0.056, 0.955, 1.011),
        (0.5, 0.1, 0.170, 0.940, 1.110),
        (0.5, 0.02, 0.212, 0.934, 1.147),
        (1.0, 1.0, 0.012, 0.960, 0.972),
        (1.0, 0.5, 0.021, 0.955, 0.976),
        (1.0, 0.1, 0.053, 0.940, 0.993),
        (1.0, 0.02, 0.075, 0.934, 1.009),
    ];

    /// NDF normalisation of the seed's D (no square), α²·ln(α²)/(α²−1): (α, value).
    pub const SEED_NDF: [(f64, f64); 7] = [
        (0.002025, 0.000051),
        (0.01, 0.000921),
        (0.05, 0.015016),
        (0.1, 0.046517),
        (0.25, 0.184839),
        (0.5, 0.462098),
        (1.0, 1.000000),
    ];
}

#[cfg(test)]
mod tests {
    use super::*;

    const WHITE_METAL: Surface = Surface { albedo: DVec3::ONE, perceptual_roughness: 0.5, metallic: 1.0 };

    fn white_metal(r: f64) -> Surface {
        Surface { perceptual_roughness: r, ..WHITE_METAL }
    }

    /// Deterministic inputs: SplitMix64, seeded with its state.
    struct Rng(rand_xoshiro::SplitMix64);
    impl Rng {
        fn next_u64(&mut self) -> u64 {
            rand_xoshiro::rand_core::Rng::next_u64(&mut self.0)
        }
        fn uniform(&mut self) -> f64 {
            (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
        }
        fn hemisphere(&mut self, min_cos: f64) -> DVec3 {
            let c = min_cos + (1.0 - min_cos) * self.uniform();
            let s = (1.0 - c * c).sqrt();
            let phi = 2.0 * PI * self.uniform();
            DVec3::new(s * phi.cos(), s * phi.sin(), c)
        }
    }

    #[test]
    fn ggx_ndf_integrates_to_one() {
        for alpha in [0.002025, 0.01, 0.05, 0.1, 0.25, 0.5, 1.0] {
            let i = ndf_normalisation(alpha, 4096, |c, s| d_ggx(c, s * s, alpha));
            assert!((i - 1.0).abs() <= 1e-4, "α = {alpha}: ∫D cos = {i}");
            // The quadrature is far better than the 1e-4 the acceptance test asks for.
            assert!((i - 1.0).abs() <= 1e-10, "α = {alpha}: ∫D cos = {i}");
        }
    }

    #[test]
    fn seed_ndf_integral_matches_the_closed_form_and_the_appendix() {
        for (alpha, expected) in appendix::SEED_NDF {
            let i = ndf_normalisation(alpha, 4096, |c, _| d_seed(c, alpha));
            let a2: f64 = alpha * alpha;
            let closed = if alpha == 1.0 { 1.0 } else { a2 * a2.ln() / (a2 - 1.0) };
            assert!((i - closed).abs() <= 1e-9 * closed.max(1e-3), "α = {alpha}: {i} vs {closed}");
            assert!((i - expected).abs() <= 5e-7, "α = {alpha}: {i} vs Appendix {expected}");
        }
    }

    #[test]
    fn ggx_peak_is_one_over_pi_alpha_squared() {
        for (alpha, peak) in [(0.002025, 77624.7), (0.007921, 5073.29), (0.1, 31.831)] {
            let d = d_ggx(1.0, 0.0, alpha);
            assert!((d / peak - 1.0).abs() < 1e-5, "α = {alpha}: {d}");
        }
        assert!((d_seed(1.0, 0.1) - INV_PI).abs() < 1e-15);
    }

    #[test]
    fn weak_white_furnace_holds_for_ggx_and_smith_g1() {
        for alpha in [0.002025, 0.1, 0.25, 0.5, 1.0] {
            for mu in [1.0, 0.5, 0.2, 0.05] {
                let g1 = smith_g1_ggx(mu, alpha);
                let ratio = weak_furnace_ratio(mu, alpha, 4096, |c, s| d_ggx(c, s * s, alpha), g1);
                assert!((ratio - 1.0).abs() <= 1e-5, "α = {alpha}, μ = {mu}: {ratio}");
            }
        }
    }

    #[test]
    fn weak_furnace_quadrature_converges() {
        let alpha = 0.5;
        let mu = 0.3;
        let g1 = smith_g1_ggx(mu, alpha);
        let err = |n| (weak_furnace_ratio(mu, alpha, n, |c, s| d_ggx(c, s * s, alpha), g1) - 1.0).abs();
        let (e1, e2, e3) = (err(64), err(256), err(1024));
        assert!(e2 < e1 && e3 < e2, "errors {e1:e} {e2:e} {e3:e}");
        assert!(e3 < 1e-6, "{e3:e}");
    }

    #[test]
    fn height_correlated_albedo_at_normal_incidence_and_alpha_one_is_one_minus_ln2() {
        let e = directional_albedo(BrdfModel::Standard, white_metal(1.0), 1.0, AlbedoGrid::FINE);
        let exact = 1.0 - 2f64.ln();
        assert!((e.x - exact).abs() <= 1e-4, "E = {} vs {exact}", e.x);
        // The grid used on the GPU is good to the same tolerance here.
        let e = directional_albedo(BrdfModel::Standard, white_metal(1.0), 1.0, AlbedoGrid::COARSE);
        assert!((e.x - exact).abs() <= 1e-4, "E = {} vs {exact}", e.x);
    }

    #[test]
    fn separable_smith_albedo_matches_the_closed_forms_and_mitsuba() {
        // A check of the integrator alone, on a model the shader does not ship: separable exact
        // Smith at α = 1 (D = 1/π), where E(μ=1) = 1 − ln 2 and E(μ=0.1) = 0.5579 (Appendix).
        let f = |v: DVec3, l: DVec3| {
            let g = smith_g1_ggx(v.z, 1.0) * smith_g1_ggx(l.z, 1.0);
            DVec3::splat(INV_PI * g / (4.0 * v.z * l.z))
        };
        let e1 = directional_albedo_with(1.0, 1.0, AlbedoGrid::FINE, f).x;
        assert!((e1 - (1.0 - 2f64.ln())).abs() < 1e-4, "{e1}");
        let e01 = directional_albedo_with(0.1, 1.0, AlbedoGrid::FINE, f).x;
        assert!((e01 - 0.5579).abs() < 1e-4, "{e01}");
    }

    #[test]
    fn albedo_matches_the_appendix_table_for_every_shipped_model() {
        let mut worst = (0.0f64, String::new());
        for model in BrdfModel::ALL {
            let table = appendix::table(model);
            for (ri, &r) in appendix::ROUGHNESS.iter().enumerate() {
                for (mi, &mu) in appendix::MU.iter().enumerate() {
                    let expected = table[ri][mi];
                    let e = directional_albedo(model, white_metal(r), mu, AlbedoGrid::FINE).x;
                    let err = (e - expected).abs();
                    assert!(err <= 2e-3, "{model:?} r = {r} μ = {mu}: E = {e:.5}, Appendix {expected}");
                    if err > worst.0 {
                        worst = (err, format!("{model:?} r = {r} μ = {mu}: {e:.6} vs {expected}"));
                    }
                }
            }
        }
        // The table is printed to 4 decimals; the fine grid reproduces it to its rounding.
        assert!(worst.0 <= 1.0e-4, "worst: {}", worst.1);
    }

    #[test]
    fn coarse_albedo_grid_stays_close_to_the_fine_grid() {
        let mut worst = 0.0f64;
        for model in BrdfModel::ALL {
            for &r in &appendix::ROUGHNESS {
                for &mu in &appendix::MU {
                    let s = white_metal(r);
                    let fine = directional_albedo(model, s, mu, AlbedoGrid::FINE).x;
                    let coarse = directional_albedo(model, s, mu, AlbedoGrid::COARSE).x;
                    worst = worst.max((fine - coarse).abs());
                }
            }
        }
        // 5.1e-4 measured; the bound leaves A4's 2e-3 room for the f32 evaluation.
        assert!(worst <= 1e-3, "coarse vs fine: {worst:e}");
    }

    #[test]
    fn albedo_quadrature_converges_as_the_grid_grows() {
        // At a hard point (sharp lobe at grazing view, cut by the horizon) the error against a
        // much finer grid must shrink as the grid is refined.
        let s = white_metal(0.1);
        let model = BrdfModel::Standard;
        let reference = directional_albedo(
            model,
            s,
            0.02,
            AlbedoGrid { ggx_theta: 2048, ggx_phi: 1024, cos_theta: 256, cos_phi: 128 },
        )
        .x;
        let mut last = f64::INFINITY;
        for k in [1, 2, 4, 8] {
            let grid = AlbedoGrid { ggx_theta: 32 * k, ggx_phi: 16 * k, cos_theta: 16 * k, cos_phi: 8 * k };
            let err = (directional_albedo(model, s, 0.02, grid).x - reference).abs();
            assert!(err < last, "grid ×{k}: error {err:e} did not shrink from {last:e}");
            last = err;
        }
        assert!(last < 1e-4, "{last:e}");
    }

    #[test]
    fn specular_albedo_never_exceeds_one() {
        for model in BrdfModel::ALL {
            for r in [0.045, 0.1, 0.2, 0.35, 0.5, 0.7, 0.85, 1.0] {
                for mu in [1.0, 0.8, 0.5, 0.3, 0.1, 0.05, 0.02, 0.01] {
                    let e = directional_albedo(model, white_metal(r), mu, AlbedoGrid::FINE).x;
                    assert!(e <= 1.0 + 1e-3, "{model:?} r = {r} μ = {mu}: E = {e}");
                }
            }
        }
    }

    #[test]
    fn lambert_directional_albedo_is_exactly_the_albedo() {
        let e: f64 = cosine_nodes(AlbedoGrid::COARSE).iter().map(|n| n.weight * INV_PI).sum();
        assert!((e - 1.0).abs() <= 1e-12, "{e}");
        // On the specular grid too (a check of its weights), to the A6 tolerance.
        for mu in [1.0, 0.5, 0.1, 0.02] {
            let e = directional_albedo_with(mu, 1.0, AlbedoGrid::FINE, |_, _| DVec3::splat(INV_PI)).x;
            assert!((e - 1.0).abs() <= 1e-4, "μ = {mu}: {e}");
        }
    }

    #[test]
    fn white_dielectric_totals_match_the_appendix() {
        for (r, mu, spec, diff, total) in appendix::WHITE_DIELECTRIC {
            let s = Surface::new(DVec3::ONE, r, 0.0);
            let e = directional_albedo_lobes(BrdfModel::Standard, s, mu, AlbedoGrid::FINE);
            let (es, ed) = (e.specular.x, e.diffuse.x);
            let msg = format!("r = {r} μ = {mu}: {es:.4} + {ed:.4} = {:.4}", es + ed);
            assert!((es - spec).abs() <= 5e-3, "specular {msg}");
            assert!((ed - diff).abs() <= 5e-3, "diffuse {msg}");
            assert!((es + ed - total).abs() <= 5e-3, "total {msg}");
        }
    }

    #[test]
    fn brdf_is_reciprocal() {
        let mut rng = Rng(rand_xoshiro::rand_core::SeedableRng::seed_from_u64(7));
        for model in BrdfModel::ALL {
            for _ in 0..20_000 {
                let v = rng.hemisphere(0.01);
                let l = rng.hemisphere(0.01);
                let s =
                    Surface::new(DVec3::new(rng.uniform(), rng.uniform(), rng.uniform()), rng.uniform(), rng.uniform());
                let a = brdf_eval(model, DVec3::Z, v, l, s);
                let b = brdf_eval(model, DVec3::Z, l, v, s);
                let scale = a.max_element().max(b.max_element());
                assert!((a - b).abs().max_element() <= 1e-12 * scale, "{model:?}: f(v,l) = {a} vs f(l,v) = {b}");
            }
        }
    }

    #[test]
    fn guards_keep_every_output_finite_and_non_negative() {
        let dirs = [
            DVec3::Z,
            -DVec3::Z,
            DVec3::X,
            -DVec3::X,
            DVec3::new(1.0, 0.0, 1e-9).normalize(),
            DVec3::new(-1.0, 0.0, 1e-9).normalize(),
            DVec3::ZERO,
        ];
        let values = [0.0, 1e-7, 0.045, 0.5, 1.0, -1.0, 2.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
        for model in BrdfModel::ALL {
            for &v in &dirs {
                for &l in &dirs {
                    for &x in &values {
                        let s = Surface::new(DVec3::splat(x), x, x);
                        let f = brdf_eval(model, DVec3::Z, v, l, s);
                        assert!(f.is_finite() && f.min_element() >= 0.0, "{model:?} v={v} l={l} x={x}: {f}");
                        let light = super::super::lights::Light::point(l * 1e-7, DVec3::ONE, 0.0);
                        let p =
                            light_radiance(model, DVec3::Z, v, s, &super::super::lights::incident(&light, DVec3::ZERO));
                        assert!(p.is_finite() && p.min_element() >= 0.0, "{model:?}: {p}");
                        let a = ambient_radiance(DVec3::Z, v, s, DVec3::ONE);
                        assert!(a.is_finite() && a.min_element() >= 0.0, "{model:?}: {a}");
                    }
                }
            }
        }
    }

    #[test]
    fn env_brdf_approx_matches_karis_at_known_points() {
        // r = 1, NoV = 1: r = (0, 0.015, 0.468, −0.018), so a004 = 0.015 and
        // (A, B) = (0.468 − 1.04·0.015, −0.018 + 1.04·0.015) = (0.4524, −0.0024).
        // B < 0 here is Karis's fit as published: for F0 below ~0.005 (black metal) and rough
        // surfaces it would make the ambient specular term negative, so brdf.wgsl clamps at 0.
        let e = env_brdf_approx(DVec3::ZERO, 1.0, 1.0);
        assert_eq!(e.x, 0.0, "{e}");
        let e = env_brdf_approx(DVec3::ONE, 1.0, 1.0);
        assert!((e.x - 0.45).abs() < 1e-12, "{e}");
        // r = 0, NoV = 1: a004 = min(1, 2^−9.28) + 0.0425, A = 1.04 − 1.04·a004, B = 1.04·a004 − 0.04.
        let a004 = (-9.28f64).exp2() + 0.0425;
        let e = env_brdf_approx(DVec3::splat(0.04), 0.0, 1.0);
        let expected = 0.04 * (1.04 - 1.04 * a004) + 1.04 * a004 - 0.04;
        assert!((e.x - expected).abs() < 1e-12, "{e} vs {expected}");
    }
}
