//! The lighting pass against the f64 reference ray tracer, pixel by pixel in linear HDR.
//!
//! Each test renders a small analytic scene with kiln's `Renderer` (exposure 0, so `scene_hdr`
//! holds scene units), renders it again with `kiln::reference::render` (one sample at each pixel
//! centre, where the rasteriser samples without MSAA), and compares the two over the silhouette
//! mask of accuracy.md §7 (pixels whose four corners hit the same surface).
//!
//! # Tolerance
//!
//! The relative RMSE is √(mean((a − b)²)) / mean(b) over the masked RGB values. If every value
//! has a relative error of at most ε, the RMSE is at most ε·√(mean(b²)), so the relative RMSE is
//! at most ε·k with k = √(mean(b²))/mean(b), which [`tolerance`] computes from the reference
//! image itself. ε is the sum of:
//!
//! * **f16 storage**, 2⁻¹⁰. `scene_hdr` is Rgba16Float, whose spacing is 2⁻¹⁰ to 2⁻¹¹ of the
//!   value. Vulkan lets an implementation round to nearest or toward zero when it writes a float
//!   attachment, and lavapipe rounds toward zero: 97.6% of the values of the sphere scene at 1024
//!   segments are exactly the reference truncated to f16, and 81% lie below it, which is also why
//!   the energy ratio sits ~3.6e-4 below 1. Truncation errs by up to a full spacing, hence 2⁻¹⁰.
//! * **f32 shading**, 1e-4: the bound that tests/brdf.rs establishes for the shipped BRDF away
//!   from its guards (measured there: ≤ 6e-5).
//! * **Tessellation**, for a built-in sphere shaded at its facets (`analytic_spheres = false`;
//!   by default the lighting pass intersects the exact sphere and the term does not apply).
//!   Its vertex normals are its positions, so the
//!   GPU shades a point of a flat triangle with the normal through that point, while the
//!   reference shades the sphere where the ray meets it; the two normals differ by about the
//!   triangle's sagitta, 1 − cos(h/2) ≈ h²/8 = 3.0e-4 rad for the 128-segment edge angle
//!   h = π/64. The shading turns a normal error δ into a relative error of δ·tan θ_l (diffuse,
//!   ≤ 3δ over most of the lit disc) or up to δ·2/α at the GGX peak (8δ at roughness 0.5):
//!   8 × 3.0e-4 = 2.4e-3. The measured error falls as h² (1.3e-2, 3.2e-3 and 1.1e-3 at 32, 64
//!   and 128 segments) and is at the f16 floor from 512 segments on.
//!
//! The plane and the cube are flat, so only the first two terms apply to them.

mod support;

use kiln::image_f32::ImageF32;
use kiln::reference::render::{self as rr, Comparison, PixelCoverage};

const F16_REL: f64 = 1.0 / 1024.0;
const F32_REL: f64 = 1e-4;
/// The GGX peak's sensitivity (2/α at roughness 0.5) times the sagitta of a 128-segment sphere.
const TESSELLATION_REL: f64 = 8.0 * 3.0e-4;

/// (ε_f16 + ε_f32 [+ ε_tessellation])·√(mean(b²))/mean(b) over the mask (see the module docs).
fn tolerance(reference: &ImageF32, mask: &[bool], tessellated: bool) -> f64 {
    let (mut sum, mut sq, mut n) = (0.0, 0.0, 0.0);
    for (t, _) in reference.texels.iter().zip(mask).filter(|(_, m)| **m) {
        for c in &t[..3] {
            let c = *c as f64;
            sum += c;
            sq += c * c;
            n += 1.0;
        }
    }
    let k = (sq / n).sqrt() / (sum / n);
    let eps = F16_REL + F32_REL + if tessellated { TESSELLATION_REL } else { 0.0 };
    eps * k
}

struct Run {
    gpu: ImageF32,
    reference: ImageF32,
    mask: Vec<bool>,
    comparison: Comparison,
}

/// Renders `text` on the GPU and with the reference at `w`×`h`, and compares them.
fn run(name: &str, text: &str, w: u32, h: u32) -> Run {
    let scene = support::single_scattering_scene(text);
    assert_eq!(scene.desc.post.exposure_ev, 0.0, "scene_hdr is pre-exposed; keep EV at 0");
    let mut renderer = support::renderer();
    let (gpu, _, _) = support::render(&mut renderer, &scene, w, h);
    let reference = rr::render(&scene, w, h, 1).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mask = rr::silhouette_mask(&scene, w, h).unwrap();
    let comparison = rr::compare(&gpu, &reference, &mask);
    eprintln!(
        "{name}: {} px compared, relative RMSE {:.3e}, max |Δ| {:.3e}, energy ratio {:.6}",
        comparison.pixels, comparison.rel_rmse, comparison.max_abs, comparison.energy_ratio
    );
    assert_eq!(gpu.nonfinite_texels(), 0, "{name}: non-finite texels");
    for (i, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
        assert_eq!(gpu.texels[i][3], 1.0, "{name}: masked pixel {i} is not covered on the GPU");
    }
    Run { gpu, reference, mask, comparison }
}

fn assert_within(name: &str, run: &Run, tessellated: bool) -> f64 {
    let tol = tolerance(&run.reference, &run.mask, tessellated);
    let c = &run.comparison;
    eprintln!("{name}: tolerance {tol:.3e}");
    assert!(c.rel_rmse <= tol, "{name}: relative RMSE {:.3e} exceeds {tol:.3e}", c.rel_rmse);
    // Truncation to f16 only ever lowers a value; round-to-nearest would centre it. Either way
    // the energy stays within a storage step, plus the tessellation's share.
    let slack = F16_REL + F32_REL + if tessellated { TESSELLATION_REL } else { 0.0 };
    assert!((c.energy_ratio - 1.0).abs() <= slack, "{name}: energy ratio {}", c.energy_ratio);
    tol
}

/// A unit sphere 4 m away under a 30° field of view, lit from the upper right and in front:
/// asymmetric, so that a mirrored or flipped image cannot match.
const SPHERE: &str = r#"
[camera]
position = [0.0, 0.0, 4.0]
target = [0.0, 0.0, 0.0]
fov_y_deg = 30.0
[[lights]]
position = [2.0, 2.5, 3.0]
intensity = 20.0
[[objects]]
mesh = "sphere"
material = { albedo = [0.8, 0.5, 0.3], roughness = 0.5, metallic = 0.0 }
"#;

#[test]
fn sphere_under_one_light_matches_the_f64_reference() {
    // Analytic spheres (the default) are shaded where the view ray meets the exact sphere, so
    // no tessellation term applies.
    let run = run("sphere, one light", SPHERE, 160, 160);
    assert_within("sphere, one light", &run, false);
}

#[test]
fn faceted_sphere_errs_by_its_tessellation_and_stays_within_its_bound() {
    let text = format!("{SPHERE}\n[render]\nanalytic_spheres = false\n");
    let faceted = run("sphere, facets shaded", &text, 160, 160);
    assert_within("sphere, facets shaded", &faceted, true);
    let analytic = run("sphere, analytic", SPHERE, 160, 160);
    assert!(
        faceted.comparison.rel_rmse > 1.5 * analytic.comparison.rel_rmse,
        "shading the facets ({:.3e}) should err visibly more than the exact sphere ({:.3e})",
        faceted.comparison.rel_rmse,
        analytic.comparison.rel_rmse
    );
}

#[test]
fn analytic_sphere_of_16_segments_shades_to_f16_precision_inside_its_facets() {
    // 16 segments: the facets' normals are off by up to (π/16)²/8 = 4.8e-3 rad, which would
    // cost ~4% at the GGX peak. Intersecting the exact sphere removes that; only the polygonal
    // silhouette is left, which lies up to r·(1 − cos(π/16)) = 1.5 px inside the true one here.
    let text = format!("{SPHERE}\n[render]\nsphere_segments = 16\n");
    let scene = support::single_scattering_scene(&text);
    let (w, h) = (160, 160);
    let mut renderer = support::renderer();
    let (gpu, _, _) = support::render(&mut renderer, &scene, w, h);
    let reference = rr::render(&scene, w, h, 1).unwrap();
    let interior = rr::silhouette_mask(&scene, w, h).unwrap();
    // Compare where the polygon covers the pixel; the ring it leaves uncovered is the silhouette
    // error, bounded here by 2πR·2 px.
    let covered: Vec<bool> = interior.iter().zip(&gpu.texels).map(|(m, t)| *m && t[3] == 1.0).collect();
    let ring = interior.iter().zip(&covered).filter(|(m, c)| **m && !**c).count();
    assert!(ring < (2.0 * std::f64::consts::PI * 77.1 * 2.0) as usize, "{ring} interior pixels uncovered");
    let c = rr::compare(&gpu, &reference, &covered);
    let tol = tolerance(&reference, &covered, false);
    eprintln!("16-segment analytic sphere: {} px, relative RMSE {:.3e} (tolerance {tol:.3e})", c.pixels, c.rel_rmse);
    assert!(c.rel_rmse <= tol, "relative RMSE {:.3e} exceeds {tol:.3e}", c.rel_rmse);
}

#[test]
fn finely_tessellated_sphere_matches_the_reference_to_f16_precision() {
    // At 1024 segments the tessellation term is (128/1024)² smaller, ~1.7e-5: what is left is
    // f16 storage and f32 shading.
    let text = format!("{SPHERE}\n[render]\nsphere_segments = 1024\n");
    let run = run("sphere, 1024 segments", &text, 160, 160);
    assert_within("sphere, 1024 segments", &run, false);
}

#[test]
fn masked_pixel_count_is_the_interior_of_the_sphere_disc() {
    let (w, h) = (160, 160);
    let run = run("sphere mask", SPHERE, w, h);
    // The silhouette of a unit sphere at distance 4 is a circle of radius
    // R = (h/2)·tan(asin(1/4))/tan(15°) = 77.08 px. A pixel is masked when its four corners are
    // inside, i.e. (roughly) when its centre is within R − 0.5…R − 0.71 px of the centre.
    let r = (h as f64 / 2.0) * (1.0f64 / 15f64.sqrt()) / 15f64.to_radians().tan();
    let masked = run.mask.iter().filter(|m| **m).count() as f64;
    let (lo, hi) = (std::f64::consts::PI * (r - 1.0).powi(2), std::f64::consts::PI * (r - 0.5).powi(2));
    eprintln!("sphere mask: {masked} px masked, expected within [{lo:.0}, {hi:.0}] (R = {r:.2} px)");
    assert!(masked >= lo && masked <= hi, "{masked} masked pixels, expected [{lo:.0}, {hi:.0}]");
    // The GPU covers the whole disc (πR², give or take half a pixel along the outline), and the
    // reference's alpha agrees with it away from the outline.
    let covered = run.gpu.texels.iter().filter(|t| t[3] == 1.0).count() as f64;
    let disc = std::f64::consts::PI * r * r;
    assert!((covered - disc).abs() <= std::f64::consts::PI * r, "GPU covers {covered} px, disc {disc:.0}");
    let ref_covered = run.reference.texels.iter().filter(|t| t[3] == 1.0).count() as f64;
    assert!((covered - ref_covered).abs() <= 0.05 * std::f64::consts::TAU * r, "{covered} vs {ref_covered}");
}

/// A rotated, non-uniformly scaled metal sphere (an ellipsoid, so normals need the inverse
/// transpose), a rotated cube, ambient light, a background, a coloured light and a light drawn
/// as an emitter sphere.
const TWO_LIGHTS: &str = r#"
[camera]
position = [0.8, 1.0, 5.0]
target = [0.0, 0.1, 0.0]
fov_y_deg = 35.0
[environment]
ambient = [0.04, 0.05, 0.06]
background = [0.1, 0.15, 0.2]
[[lights]]
position = [3.0, 3.0, 3.5]
intensity = 40.0
[[lights]]
position = [-0.6, 1.4, 1.2]
color = [0.4, 0.6, 1.0]
intensity = 12.0
emitter = true
emitter_radius = 0.15
[[objects]]
mesh = "sphere"
translation = [0.5, 0.0, 0.0]
rotation_deg = [20.0, 35.0, -10.0]
scale = [1.0, 0.75, 0.9]
material = { albedo = [1.0, 0.77, 0.34], roughness = 0.5, metallic = 1.0 }
[[objects]]
mesh = "cube"
translation = [-1.4, -0.3, -0.6]
rotation_deg = [15.0, 40.0, 0.0]
scale = 0.45
material = { albedo = [0.3, 0.6, 0.35], roughness = 0.4 }
"#;

#[test]
fn metal_ellipsoid_cube_and_emitter_under_two_lights_match_the_f64_reference() {
    let name = "ellipsoid, cube, emitter, two lights";
    let run = run(name, TWO_LIGHTS, 192, 144);
    // The emitter's radiance (12/(π·0.15²) = 170) dwarfs the lit surfaces (~1), so each is
    // compared on its own. The ellipsoid and the emitter are analytic spheres under their
    // transforms, so no tessellation term applies to them either.
    let cov = rr::coverage(&support::single_scattering_scene(TWO_LIGHTS), 192, 144).unwrap();
    let on = |f: &dyn Fn(usize) -> bool| -> Vec<bool> {
        cov.iter().map(|c| matches!(c, PixelCoverage::Interior(id) if f(id.primitive))).collect()
    };
    for (part, mask, tessellated) in
        [("ellipsoid", on(&|p| p == 0), false), ("cube", on(&|p| p == 1), false), ("emitter", on(&|p| p == 2), false)]
    {
        let c = rr::compare(&run.gpu, &run.reference, &mask);
        let tol = tolerance(&run.reference, &mask, tessellated);
        eprintln!(
            "{name}, {part}: {} px, relative RMSE {:.3e} (tolerance {tol:.3e}), energy ratio {:.6}",
            c.pixels, c.rel_rmse, c.energy_ratio
        );
        assert!(c.pixels >= 20, "{part}: {} px in the mask", c.pixels);
        assert!(c.rel_rmse <= tol, "{name}, {part}: relative RMSE {:.3e} exceeds {tol:.3e}", c.rel_rmse);
    }
    assert_within(name, &run, false);
    // Three faces of the cube are in view and in the mask.
    let mut faces: Vec<u8> = cov
        .iter()
        .filter_map(|c| match c {
            PixelCoverage::Interior(id) if id.primitive == 1 => Some(id.face),
            _ => None,
        })
        .collect();
    faces.sort();
    faces.dedup();
    assert_eq!(faces.len(), 3, "cube faces in the mask: {faces:?}");
    // The background is the clear colour in both.
    let bg = run.gpu.get(0, 0);
    assert!((bg[2] - 0.2).abs() < 1e-3 && bg[3] == 0.0, "{bg:?}");
    assert_eq!(run.reference.get(0, 0), [0.1, 0.15, 0.2, 0.0]);
}

/// A rotated, stretched plane with a highlight, seen from above, and the same seen from below
/// with the light below: the plane is double-sided on the GPU and in the reference.
fn plane(side: f32) -> String {
    format!(
        r#"
[camera]
position = [0.4, {cy}, 3.2]
target = [0.0, 0.0, 0.0]
fov_y_deg = 40.0
[[lights]]
position = [0.6, {ly}, 0.9]
intensity = 8.0
[[lights]]
position = [-1.5, {ly2}, -1.0]
color = [1.0, 0.8, 0.6]
intensity = 5.0
range = 4.0
[[objects]]
mesh = "plane"
rotation_deg = [-20.0, 25.0, 5.0]
scale = [1.8, 1.0, 1.5]
material = {{ albedo = [0.6, 0.6, 0.7], roughness = 0.3 }}
"#,
        cy = 2.0 * side,
        ly = 1.2 * side,
        ly2 = 1.5 * side,
    )
}

#[test]
fn plane_matches_the_f64_reference_from_both_sides() {
    for (name, side) in [("plane from above", 1.0), ("plane from below", -1.0)] {
        let run = run(name, &plane(side), 160, 120);
        assert!(run.comparison.pixels > 3000, "{name}: only {} px", run.comparison.pixels);
        assert_within(name, &run, false);
    }
}

#[test]
fn rgba32float_lighting_target_removes_the_f16_rounding() {
    let f16 = run("plane, rgba16_float", &plane(1.0), 160, 120);
    let text = format!("{}\n[render]\nhdr_format = \"rgba32_float\"\n", plane(1.0));
    let f32 = run("plane, rgba32_float", &text, 160, 120);
    // Without f16 storage only the f32 shading term is left (see the module docs).
    let tol = F32_REL * tolerance(&f32.reference, &f32.mask, false) / (F16_REL + F32_REL);
    let c = &f32.comparison;
    assert!(c.rel_rmse <= tol, "rgba32_float: relative RMSE {:.3e} exceeds {tol:.3e}", c.rel_rmse);
    assert!((c.energy_ratio - 1.0).abs() <= F32_REL, "rgba32_float: energy ratio {}", c.energy_ratio);
    assert!(
        c.rel_rmse < f16.comparison.rel_rmse / 2.0,
        "f32 storage ({:.3e}) should be well below f16 storage ({:.3e})",
        c.rel_rmse,
        f16.comparison.rel_rmse
    );
}

#[test]
fn comparison_fails_for_a_wrong_camera_or_a_flipped_image() {
    // The metric must notice what a convention slip would produce: a slightly different field
    // of view (1%), a camera 5 cm off, an up vector upside down, the image mirrored or flipped.
    let (w, h) = (160, 160);
    let good = run("sphere (camera checks)", SPHERE, w, h);
    let tol = tolerance(&good.reference, &good.mask, true);
    assert!(good.comparison.rel_rmse <= tol);
    let wrong_cameras = [
        ("fov 30.3°", SPHERE.replace("fov_y_deg = 30.0", "fov_y_deg = 30.3")),
        ("camera 5 cm right", SPHERE.replace("position = [0.0, 0.0, 4.0]", "position = [0.05, 0.0, 4.0]")),
        ("up = −Y", SPHERE.replace("target = [0.0, 0.0, 0.0]", "target = [0.0, 0.0, 0.0]\nup = [0.0, -1.0, 0.0]")),
    ];
    for (name, text) in wrong_cameras {
        let scene = support::single_scattering_scene(&text);
        let reference = rr::render(&scene, w, h, 1).unwrap();
        let mask = rr::silhouette_mask(&scene, w, h).unwrap();
        let c = rr::compare(&good.gpu, &reference, &mask);
        eprintln!("wrong camera ({name}): relative RMSE {:.3e}, max |Δ| {:.3e}", c.rel_rmse, c.max_abs);
        assert!(c.rel_rmse > 3.0 * tol, "{name}: relative RMSE {:.3e} does not fail ({tol:.3e})", c.rel_rmse);
    }
    let mut mirrored = good.gpu.clone();
    let mut flipped = good.gpu.clone();
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            mirrored.texels[i] = good.gpu.get(w - 1 - x, y);
            flipped.texels[i] = good.gpu.get(x, h - 1 - y);
        }
    }
    for (name, img) in [("mirrored", &mirrored), ("flipped", &flipped)] {
        let c = rr::compare(img, &good.reference, &good.mask);
        eprintln!("{name} image: relative RMSE {:.3e}", c.rel_rmse);
        assert!(c.rel_rmse > 3.0 * tol, "{name}: relative RMSE {:.3e} does not fail ({tol:.3e})", c.rel_rmse);
    }
}

#[test]
fn mirrored_objects_are_shaded_on_their_outer_side() {
    // scale = −1 or [−1, 1, 1] passes the scene checks (only |s| < 1e-12 is refused) and gives
    // the same sphere; normal_from_local (the inverse transpose) keeps its normals outward. But
    // det(world_from_local) < 0 reverses the triangles' winding on screen, so `front_facing` is
    // false on the visible side and the lighting pass negates the normal: the sphere renders
    // black (energy ratio 0.058 measured) and a z-mirrored plane lit from the front renders 0.
    for scale in ["-1.0", "[-1.0, 1.0, 1.0]"] {
        let text = SPHERE.replace("mesh = \"sphere\"", &format!("mesh = \"sphere\"\nscale = {scale}"));
        let name = format!("sphere, scale {scale}");
        let run = run(&name, &text, 96, 96);
        assert_within(&name, &run, false);
    }
}

#[test]
fn compensated_rough_metal_matches_the_compensated_f64_reference() {
    // With render.multiscatter on both sides: the GPU scales the specular lobe by 1 + F0(1/E − 1)
    // with E from its DFG table (1024 samples a texel, f16, bilinear), the reference with E in
    // f64. The table's A + B is within 8.1e-3 of the f64 albedo (tests/environment_light.rs), and
    // the compensation of a metal with F0 ≤ 1 moves by at most that share of the lobe: the bound
    // is the f16 tolerance plus 8.1e-3.
    let text = SPHERE.replace("roughness = 0.5, metallic = 0.0", "roughness = 0.7, metallic = 1.0");
    let scene = support::scene(&text);
    assert!(scene.desc.render.multiscatter, "on by default");
    let mut renderer = support::renderer();
    let (gpu, _, _) = support::render(&mut renderer, &scene, 160, 160);
    let reference = rr::render(&scene, 160, 160, 1).unwrap_or_else(|e| panic!("{e}"));
    let mask = rr::silhouette_mask(&scene, 160, 160).unwrap();
    let c = rr::compare(&gpu, &reference, &mask);
    let single = rr::render(&support::single_scattering_scene(&text), 160, 160, 1).unwrap();
    let gain = rr::compare(&reference, &single, &mask).energy_ratio;
    let tol = tolerance(&reference, &mask, false) + 8.1e-3;
    eprintln!(
        "compensated: rel RMSE {:.3e} (bound {tol:.3e}), energy {:.5}; compensation adds {:.2}% light",
        c.rel_rmse,
        c.energy_ratio,
        (gain - 1.0) * 100.0
    );
    assert!(gain > 1.02, "compensation visibly adds light to a rough metal: {gain}");
    assert!(c.rel_rmse <= tol, "relative RMSE {:.3e} exceeds {tol:.3e}", c.rel_rmse);
    assert!((c.energy_ratio - 1.0).abs() <= 8.1e-3 + F16_REL, "energy ratio {}", c.energy_ratio);
}

/// A sphere on a plane under one light of each kind: a spot whose cone edge crosses the plane, a
/// directional light from the upper left, and a ranged point light with glTF's window.
const EVERY_KIND: &str = r#"
[camera]
position = [0.5, 2.2, 4.5]
target = [0.0, 0.0, 0.0]
fov_y_deg = 40.0
[[lights]]
kind = "spot"
position = [1.2, 2.5, 0.8]
direction = [-0.5, -1.0, -0.3]
intensity = 30.0
inner_cone_deg = 12.0
outer_cone_deg = 28.0
[[lights]]
kind = "directional"
direction = [0.6, -0.7, -0.4]
color = [0.9, 0.95, 1.0]
intensity = 1.5
[[lights]]
position = [-1.5, 0.8, 1.0]
color = [1.0, 0.6, 0.3]
intensity = 6.0
range = 3.0
range_window = "gltf"
[[objects]]
mesh = "sphere"
translation = [0.0, 0.6, 0.0]
scale = 0.6
material = { albedo = [0.8, 0.5, 0.3], roughness = 0.4 }
[[objects]]
mesh = "plane"
scale = 3.0
material = { albedo = [0.5, 0.5, 0.55], roughness = 0.6 }
"#;

#[test]
fn spot_directional_and_gltf_windowed_lights_match_the_f64_reference() {
    let name = "spot, directional and point lights";
    let run = run(name, EVERY_KIND, 192, 144);
    assert!(run.comparison.pixels > 10000, "{name}: only {} px", run.comparison.pixels);
    assert_within(name, &run, false);
    // The spot's cone is on the plane: some plane pixels are lit by it and some are not, so a
    // broken falloff (none, or the wrong edge) changes the picture there.
    let without_spot = support::single_scattering_scene(&EVERY_KIND.replacen("intensity = 30.0", "intensity = 0.0", 1));
    let reference_without = rr::render(&without_spot, 192, 144, 1).unwrap();
    let spot_lit = run
        .reference
        .texels
        .iter()
        .zip(&reference_without.texels)
        .zip(&run.mask)
        .filter(|((a, b), m)| **m && a[0] > b[0] * 1.05)
        .count();
    assert!(spot_lit > 500 && spot_lit < run.comparison.pixels * 3 / 4, "the spot lights {spot_lit} px");
}

#[test]
fn a_sun_disc_matches_the_f64_reference_in_place_size_and_radiance() {
    // A 3° sun 6° above the view axis, beside a sphere it lights.
    let text = "[camera]\nposition = [0.0, 0.0, 4.0]\nfov_y_deg = 40.0\n\
                [[lights]]\nkind = \"directional\"\ndirection = [0.3, -0.1051, 1.0]\nintensity = 3.0\nemitter = true\n\
                angular_diameter_deg = 3.0\n\
                [[objects]]\nmesh = \"sphere\"\nscale = 0.5\ntranslation = [-0.6, -0.3, 0.0]\n";
    let name = "sun disc";
    let run = run(name, text, 128, 128);
    let cov = rr::coverage(&support::single_scattering_scene(text), 128, 128).unwrap();
    let sun: Vec<bool> = cov.iter().map(|c| matches!(c, PixelCoverage::Interior(id) if id.primitive == 1)).collect();
    let c = rr::compare(&run.gpu, &run.reference, &sun);
    // 3° across at 40° over 128 px: about 9.6 px, so some 60 interior pixels.
    assert!(c.pixels >= 40, "{} sun pixels", c.pixels);
    let tol = tolerance(&run.reference, &sun, false);
    assert!(c.rel_rmse <= tol, "{name}: relative RMSE {:.3e} exceeds {tol:.3e}", c.rel_rmse);
    assert_within(name, &run, false);
}
