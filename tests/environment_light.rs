//! Environment lighting on the shipped WGSL: the white furnace with and without multiple-
//! scattering compensation, the dielectric's total albedo against the f64 model, the map's
//! orientation seen in a mirror sphere and in the background, the cost model (what re-bakes),
//! and bad maps.
//!
//! Every scene here is one unit sphere at the origin seen from +Z, lit by a map alone (no
//! lights, no ambient, no post effects), rendered into an Rgba32Float lighting target so that
//! the only f16 rounding left is the baked maps' and the DFG table's.

mod support;

use glam::{DVec3, Vec4Swizzles};
use kiln::environment::{direction_from_uv, world_from_map};
use kiln::image_f32::ImageF32;
use kiln::reference::brdf::{AlbedoGrid, Surface, directional_albedo, directional_albedo_lobes};
use kiln::render::FrameView;
use kiln::scene::Scene;
use kiln::settings::BrdfModel;

const SIZE: u32 = 96;

/// Writes `texels` (w×h, linear RGB) as an EXR in `dir`.
fn write_map(dir: &std::path::Path, name: &str, w: u32, h: u32, texel: impl Fn(u32, u32) -> [f32; 3]) -> String {
    let data: Vec<f32> = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).flat_map(|(x, y)| texel(x, y)).collect();
    let img = image::Rgb32FImage::from_raw(w, h, data).unwrap();
    let path = dir.join(name);
    img.save(&path).unwrap();
    path.display().to_string().replace('\\', "/")
}

fn sphere_scene(map: &str, material: &str, extra: &str) -> Scene {
    let text = format!(
        r#"
        [camera]
        position = [0.0, 0.0, 4.0]
        fov_y_deg = 32.0
        [environment]
        map = "{map}"
        {extra}
        [[objects]]
        mesh = "sphere"
        material = {material}
        [post.bloom]
        enabled = false
        [post.shafts]
        enabled = false
        [render]
        hdr_format = "rgba32_float"
        "#
    );
    support::scene(&text)
}

/// Per pixel inside the sphere's disc: (x, y, n·v) of the exact unit sphere.
fn disc(scene: &Scene, w: u32, h: u32) -> Vec<(u32, u32, f64)> {
    let view = FrameView::of_scene(scene, w, h);
    let world_from_clip = view.clip_from_world.inverse();
    let eye = view.eye.as_dvec3();
    let mut out = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let ndc = glam::Vec2::new((x as f32 + 0.5) / w as f32 * 2.0 - 1.0, 1.0 - (y as f32 + 0.5) / h as f32 * 2.0);
            let far = world_from_clip * glam::Vec4::new(ndc.x, ndc.y, 1.0, 1.0);
            let d = ((far.xyz() / far.w).as_dvec3() - eye).normalize();
            // |eye + t·d| = 1
            let b = eye.dot(d);
            let c = eye.length_squared() - 1.0;
            let disc = b * b - c;
            if disc <= 0.0 {
                continue;
            }
            let t = -b - disc.sqrt();
            let n = (eye + t * d).normalize();
            let mu = n.dot(-d);
            // Keep clear of the silhouette, where a pixel straddles the edge.
            if mu > 0.04 {
                out.push((x, y, mu));
            }
        }
    }
    out
}

fn lum(t: [f32; 4]) -> f64 {
    (t[0] as f64 + t[1] as f64 + t[2] as f64) / 3.0
}

fn white_furnace(dir: &std::path::Path) -> String {
    write_map(dir, "furnace.exr", 16, 8, |_, _| [1.0, 1.0, 1.0])
}

#[test]
fn compensated_white_metal_in_a_white_furnace_keeps_its_energy_at_every_roughness() {
    let dir = tempfile::tempdir().unwrap();
    let map = white_furnace(dir.path());
    let mut r = support::renderer();
    for roughness in [0.0, 0.1, 0.3, 0.5, 0.75, 1.0] {
        let material = format!("{{ albedo = [1.0, 1.0, 1.0], metallic = 1.0, roughness = {roughness} }}");
        let scene = sphere_scene(&map, &material, "background = [0.0, 0.0, 0.0]");
        let (hdr, _, _) = support::render(&mut r, &scene, SIZE, SIZE);
        let pixels = disc(&scene, SIZE, SIZE);
        assert!(pixels.len() > 2000, "{} pixels on the sphere", pixels.len());
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for &(x, y, _) in &pixels {
            let e = lum(hdr.get(x, y));
            lo = lo.min(e);
            hi = hi.max(e);
        }
        eprintln!("roughness {roughness}: albedo in [{lo:.5}, {hi:.5}] over {} pixels", pixels.len());
        assert!(lo >= 0.99, "roughness {roughness}: albedo {lo} < 0.99");
        assert!(hi <= 1.005, "roughness {roughness}: albedo {hi} > 1.005");
    }
}

#[test]
fn without_compensation_a_rough_white_metal_loses_what_single_scattering_loses() {
    let dir = tempfile::tempdir().unwrap();
    let map = white_furnace(dir.path());
    let mut r = support::renderer();
    let material = "{ albedo = [1.0, 1.0, 1.0], metallic = 1.0, roughness = 1.0 }";
    let scene = sphere_scene(&map, material, "background = [0.0, 0.0, 0.0]");
    let mut scene = scene;
    scene.desc.render.multiscatter = false;
    let (hdr, _, _) = support::render(&mut r, &scene, SIZE, SIZE);
    let centre = lum(hdr.get(SIZE / 2, SIZE / 2));
    // 1 − ln 2 at α = 1 and normal view (accuracy.md §1); the centre pixel's NoV is > 0.999.
    let single = 1.0 - std::f64::consts::LN_2;
    eprintln!("uncompensated albedo at the centre: {centre:.5} (f64: {single:.5})");
    assert!((centre - single).abs() < 3e-3, "{centre} vs {single}");
    // And across the disc, against the f64 directional albedo at each pixel's NoV.
    let surface = Surface::new([1.0, 1.0, 1.0], 1.0, 1.0);
    let mut worst: f64 = 0.0;
    for &(x, y, mu) in disc(&scene, SIZE, SIZE).iter().step_by(97) {
        let reference = directional_albedo(BrdfModel::Standard, surface, mu, AlbedoGrid::COARSE).x;
        let gpu = lum(hdr.get(x, y));
        worst = worst.max((gpu / reference - 1.0).abs());
    }
    eprintln!("worst relative error against the f64 albedo over the disc: {worst:.2e}");
    assert!(worst < 0.01, "{worst}");
}

#[test]
fn dielectric_total_albedo_matches_the_f64_compensated_model_within_one_percent() {
    let dir = tempfile::tempdir().unwrap();
    let map = white_furnace(dir.path());
    let mut r = support::renderer();
    let model = BrdfModel::Standard;
    let mut worst: (f64, f64, f64) = (0.0, 0.0, 0.0);
    for roughness in [0.05, 0.25, 0.5, 0.75, 1.0] {
        let material = format!("{{ albedo = [1.0, 1.0, 1.0], metallic = 0.0, roughness = {roughness} }}");
        let scene = sphere_scene(&map, &material, "background = [0.0, 0.0, 0.0]");
        let (hdr, _, _) = support::render(&mut r, &scene, SIZE, SIZE);
        // The middle row spans NoV from the silhouette to 1.
        let row: Vec<(u32, u32, f64)> =
            disc(&scene, SIZE, SIZE).into_iter().filter(|&(_, y, mu)| y == SIZE / 2 && mu >= 0.05).collect();
        assert!(row.len() > 20);
        for (x, y, mu) in row {
            let lobes = directional_albedo_lobes(model, Surface::new([1.0; 3], roughness, 0.0), mu, AlbedoGrid::COARSE);
            let e_ss = directional_albedo(model, Surface::new([1.0; 3], roughness, 1.0), mu, AlbedoGrid::COARSE).x;
            let f0 = 0.04;
            let reference = lobes.specular.x * (1.0 + f0 * (1.0 / e_ss - 1.0)) + lobes.diffuse.x;
            let gpu = lum(hdr.get(x, y));
            let err = gpu / reference - 1.0;
            if err.abs() > worst.0.abs() {
                worst = (err, roughness, mu);
            }
        }
    }
    eprintln!("worst signed error {:+.3e} at roughness {}, NoV {:.3}", worst.0, worst.1, worst.2);
    assert!(worst.0.abs() < 0.01, "signed error {:+.4} at roughness {}, NoV {:.3}", worst.0, worst.1, worst.2);
}

/// A black map with a bright patch of `half` texels around map direction `mark`.
fn marked_map(dir: &std::path::Path, mark: DVec3) -> String {
    let (w, h) = (128u32, 64u32);
    write_map(dir, "marked.exr", w, h, |x, y| {
        let d = direction_from_uv((x as f64 + 0.5) / w as f64, (y as f64 + 0.5) / h as f64);
        if d.dot(mark) > 0.995 { [50.0, 50.0, 50.0] } else { [0.0; 3] }
    })
}

/// The world direction a mirror sphere reflects at the brightest pixel of `hdr`.
fn brightest_reflection(scene: &Scene, hdr: &ImageF32) -> DVec3 {
    let eye = DVec3::from(scene.desc.camera.position.map(|c| c as f64));
    let view = FrameView::of_scene(scene, hdr.width, hdr.height);
    let world_from_clip = view.clip_from_world.inverse();
    let (mut best, mut at) = (-1.0, (0, 0));
    for &(x, y, _) in &disc(scene, hdr.width, hdr.height) {
        let l = lum(hdr.get(x, y));
        if l > best {
            best = l;
            at = (x, y);
        }
    }
    assert!(best > 1.0, "no mark in the mirror (brightest {best})");
    let (x, y) = at;
    let ndc = glam::Vec2::new(
        (x as f32 + 0.5) / hdr.width as f32 * 2.0 - 1.0,
        1.0 - (y as f32 + 0.5) / hdr.height as f32 * 2.0,
    );
    let far = world_from_clip * glam::Vec4::new(ndc.x, ndc.y, 1.0, 1.0);
    let d = ((far.xyz() / far.w).as_dvec3() - eye).normalize();
    let b = eye.dot(d);
    let t = -b - (b * b - eye.length_squared() + 1.0).sqrt();
    let n = (eye + t * d).normalize();
    d - 2.0 * d.dot(n) * n
}

#[test]
fn a_mirror_sphere_shows_the_mark_where_the_orientation_formula_puts_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut r = support::renderer();
    let material = "{ albedo = [1.0, 1.0, 1.0], metallic = 1.0, roughness = 0.0 }";
    // (map direction of the mark, rotation): +X is at u = 0.75; +Y is the top row; turned by
    // −90° the +X mark faces the camera (+Z), by +45° it moves toward −Z.
    for (mark, rotation) in
        [(DVec3::X, 0.0), (DVec3::Y, 0.0), (DVec3::X, -90.0), (DVec3::new(1.0, 0.3, 0.2).normalize(), 45.0)]
    {
        let map = marked_map(dir.path(), mark);
        let scene = sphere_scene(&map, material, &format!("rotation_deg = {rotation}\nbackground = [0.0, 0.0, 0.0]"));
        r.invalidate_file(std::path::Path::new(&map));
        let (hdr, _, _) = support::render(&mut r, &scene, 128, 128);
        let seen = brightest_reflection(&scene, &hdr);
        let expected = world_from_map(mark, rotation);
        let angle = seen.dot(expected).clamp(-1.0, 1.0).acos().to_degrees();
        eprintln!("mark {mark} turned {rotation}°: expected {expected:.3}, seen {seen:.3} ({angle:.1}° apart)");
        assert!(angle < 8.0, "mark {mark} turned {rotation}°: seen {seen}, expected {expected} ({angle}° apart)");
    }
}

#[test]
fn the_background_shows_the_image_centre_straight_ahead() {
    let dir = tempfile::tempdir().unwrap();
    let mut r = support::renderer();
    // The mark at −Z, the centre of the image: the default camera looks at it.
    let map = marked_map(dir.path(), DVec3::NEG_Z);
    let text = format!(
        r#"
        [environment]
        map = "{map}"
        [post.bloom]
        enabled = false
        [post.shafts]
        enabled = false
        "#
    );
    let scene = support::scene(&text);
    let (hdr, _, report) = support::render(&mut r, &scene, 64, 64);
    let centre = lum(hdr.get(32, 32));
    let corner = lum(hdr.get(2, 2));
    assert!(centre > 10.0 && corner < 1e-3, "centre {centre}, corner {corner}");
    let background = report.passes.iter().find(|p| p.name == "background").unwrap();
    assert!(background.enabled);
}

#[test]
fn rotation_intensity_and_background_reuse_the_bake_and_its_settings_do_not() {
    let dir = tempfile::tempdir().unwrap();
    let map = white_furnace(dir.path());
    let mut r = support::renderer();
    let material = "{ albedo = [0.5, 0.5, 0.5], metallic = 0.0, roughness = 0.5 }";
    let mut scene = sphere_scene(&map, material, "");
    let cached = |r: &mut kiln::render::Renderer, s: &Scene| {
        let frame = r.render(s, 32, 32).unwrap_or_else(|e| panic!("{e}"));
        frame.report.environment.expect("a map is reported").cached
    };
    assert!(!cached(&mut r, &scene), "the first frame bakes");
    scene.desc.environment.rotation_deg = 30.0;
    scene.desc.environment.intensity_ev = 1.0;
    scene.desc.environment.background = Some(kiln::scene::Background::Blurred);
    assert!(cached(&mut r, &scene), "rotation, intensity and background re-bake nothing");
    scene.desc.render.environment_samples = 64;
    assert!(!cached(&mut r, &scene), "a new sample count re-bakes");
    scene.desc.render.environment_size = 32;
    assert!(!cached(&mut r, &scene), "a new cube size re-bakes");
}

#[test]
fn a_scene_without_a_map_plans_no_background_and_binds_no_cube() {
    let scene = support::scene("[[objects]]\nmesh = \"sphere\"\n");
    let plan = kiln::render::plan_frame(&scene, FrameView::of_scene(&scene, 32, 32)).expect("the frame plans");
    let background = kiln::render::PassId::Background.planned(&plan);
    assert_eq!(background.skipped.as_deref(), Some("no environment map"));
    let mut r = support::renderer();
    let frame = r.render(&scene, 32, 32).unwrap();
    assert!(frame.report.environment.is_none());
    let names: Vec<&str> = r.environment_textures().iter().map(|(n, _)| *n).collect();
    assert_eq!(names, ["dfg"], "only the DFG table, which point lights use too");
    // A map baked for an earlier frame is freed when the scene drops it.
    let lit = support::scene(
        "[environment]\nmap = \"builtin:environments/studio.exr\"\n[render]\nenvironment_size = 16\n[[objects]]\nmesh = \"sphere\"\n",
    );
    r.render(&lit, 16, 16).unwrap();
    assert!(r.environment_textures().len() > 1);
    r.render(&scene, 16, 16).unwrap();
    let names: Vec<&str> = r.environment_textures().iter().map(|(n, _)| *n).collect();
    assert_eq!(names, ["dfg"], "the bake is freed with its map");
}

#[test]
fn bad_maps_fail_with_the_file_named_and_degenerate_ones_render() {
    let dir = tempfile::tempdir().unwrap();
    let mut r = support::renderer();
    let material = "{ albedo = [0.8, 0.8, 0.8], metallic = 0.0, roughness = 0.4 }";
    // Missing.
    let missing = dir.path().join("nowhere.exr").display().to_string().replace('\\', "/");
    let e = r.render(&sphere_scene(&missing, material, ""), 16, 16).err().expect("a missing map fails");
    assert!(e.to_string().contains("nowhere.exr"), "{e}");
    // Not an image.
    let garbage = dir.path().join("garbage.hdr");
    std::fs::write(&garbage, b"not an image").unwrap();
    let garbage = garbage.display().to_string().replace('\\', "/");
    let e = r.render(&sphere_scene(&garbage, material, ""), 16, 16).err().expect("garbage fails");
    assert!(e.to_string().contains("garbage.hdr") && e.to_string().contains("cannot decode"), "{e}");
    // 1×1, and NaN/Inf texels with a 1e5 sun: finite everywhere, the repairs reported.
    let one = write_map(dir.path(), "one.exr", 1, 1, |_, _| [0.5, 0.6, 0.7]);
    let (hdr, _, _) = support::render(&mut r, &sphere_scene(&one, material, ""), 32, 32);
    assert_eq!(hdr.nonfinite_texels(), 0);
    assert!(lum(hdr.get(16, 16)) > 0.1);
    let bad = write_map(dir.path(), "bad.exr", 64, 32, |x, y| match (x, y) {
        (3, 3) => [f32::NAN, 1.0, 1.0],
        (4, 3) => [f32::INFINITY, 0.0, 0.0],
        (40, 10) => [1e5, 1e5, 1e5],
        _ => [0.2, 0.2, 0.2],
    });
    let frame = r.render(&sphere_scene(&bad, material, ""), 32, 32).unwrap();
    let warnings = frame.report.environment.as_ref().unwrap().warnings.clone();
    assert!(warnings.iter().any(|w| w.contains("2 NaN/Inf texels")), "{warnings:?}");
    for t in &frame.targets {
        if t.readable {
            let img = r.read_target(t).unwrap();
            assert_eq!(img.nonfinite_texels(), 0, "{}", t.name);
        }
    }
}

#[test]
fn an_edited_map_resolves_against_the_scene_file_and_bundled_maps_are_embedded() {
    let mut scene = support::scene("[[objects]]\nmesh = \"sphere\"\n");
    assert!(scene.environment_map.is_none());
    for name in ["studio", "park", "apartment"] {
        scene.desc.environment.map = Some(format!("builtin:environments/{name}.exr"));
        scene.sync_environment_map();
        let path = scene.environment_map.clone().expect("resolved");
        assert_eq!(path, kiln::assets::AssetPath::Builtin(format!("assets/environments/{name}.exr")));
        let map = kiln::environment::EnvironmentMap::load(&path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((map.image.width, map.image.height), (512, 256), "{name}");
    }
    scene.desc.environment.map = None;
    scene.sync_environment_map();
    assert!(scene.environment_map.is_none());
}

/// Three spheres lit by the bundled park map alone (the sun in view): a mirror, a rough metal
/// and a rough dielectric.
const PARK_SPHERES: &str = r#"
[camera]
position = [0.0, 0.0, 6.0]
fov_y_deg = 28.0
[environment]
map = "builtin:environments/park.exr"
[[objects]]
mesh = "sphere"
translation = [-2.1, 0.0, 0.0]
material = { albedo = [0.95, 0.95, 0.95], metallic = 1.0, roughness = 0.0 }
[[objects]]
mesh = "sphere"
material = { albedo = [0.95, 0.64, 0.54], metallic = 1.0, roughness = 0.45 }
[[objects]]
mesh = "sphere"
translation = [2.1, 0.0, 0.0]
material = { albedo = [0.2, 0.4, 0.8], metallic = 0.0, roughness = 0.8 }
[post.bloom]
enabled = false
[post.shafts]
enabled = false
[render]
hdr_format = "rgba32_float"
"#;

/// Rel. RMSE of `gpu` against `reference` over each sphere's interior pixels, and the
/// reference's own error there (√mean σ² / mean), sphere by sphere.
fn per_sphere(scene: &Scene, gpu: &ImageF32, reference: &ImageF32, noise: &ImageF32) -> Vec<(f64, f64, f64)> {
    use kiln::reference::render as rr;
    let cov = rr::coverage(scene, gpu.width, gpu.height).unwrap();
    (0..3)
        .map(|prim| {
            let mask: Vec<bool> =
                cov.iter().map(|c| matches!(c, rr::PixelCoverage::Interior(id) if id.primitive == prim)).collect();
            let c = rr::compare(gpu, reference, &mask);
            let (mut sq, mut sum, mut n) = (0.0, 0.0, 0usize);
            for (i, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
                for ch in 0..3 {
                    sq += (noise.texels[i][ch] as f64).powi(2);
                    sum += reference.texels[i][ch] as f64;
                }
                n += 3;
            }
            (c.rel_rmse, c.energy_ratio, (sq / n as f64).sqrt() / (sum / n as f64))
        })
        .collect()
}

#[test]
fn a_mirror_approaches_the_f64_environment_integral_as_the_cube_grows() {
    // The split sum is exact for a mirror, so its error is the cube's resolution alone; the
    // rough spheres keep the split sum's own error (n = v = r), which no setting removes.
    let (w, h) = (144, 48);
    let mut r = support::renderer();
    let base = support::scene(PARK_SPHERES);
    let (reference, noise) =
        kiln::reference::render::render_with_error(&base, w, h, 1, 512).unwrap_or_else(|e| panic!("{e}"));
    let mut mirror = Vec::new();
    for size in [32, 64, 256] {
        let mut scene = base.clone();
        scene.desc.render.environment_size = size;
        let (gpu, _, _) = support::render(&mut r, &scene, w, h);
        let spheres = per_sphere(&base, &gpu, &reference, &noise);
        for (name, (rmse, energy, own)) in ["mirror", "rough metal", "rough dielectric"].iter().zip(&spheres) {
            eprintln!(
                "size {size}, {name}: rel RMSE {rmse:.3e}, energy ratio {energy:.4}, reference's own error {own:.2e}"
            );
        }
        // The reference resolves the GPU's error: its own is well below it.
        for (rmse, _, own) in &spheres {
            assert!(*own < 0.5 * rmse, "the reference's own error {own} does not resolve {rmse}");
        }
        mirror.push(spheres[0].0);
    }
    assert!(mirror[0] > mirror[1] && mirror[1] > mirror[2], "the mirror's error falls with the cube size: {mirror:?}");
}

#[test]
fn the_split_sum_carries_the_rough_spheres_error_and_the_gpu_follows_it() {
    // In parts: the f64 split sum against the exact integral is the approximation's own error;
    // the GPU against the f64 split sum is the discretisation's (cube, levels, samples, SH,
    // table). With a sun in view the first dominates for the rough spheres.
    use kiln::reference::render as rr;
    let (w, h) = (144, 48);
    let mut r = support::renderer();
    let scene = support::scene(PARK_SPHERES);
    let (exact, noise) = rr::render_with_error(&scene, w, h, 1, 512).unwrap();
    let (split, split_noise) = rr::render_split_sum(&scene, w, h, 512).unwrap();
    let (gpu, _, _) = support::render(&mut r, &scene, w, h);
    let against_exact = per_sphere(&scene, &gpu, &exact, &noise);
    let against_split = per_sphere(&scene, &gpu, &split, &split_noise);
    let approximation = per_sphere(&scene, &split, &exact, &noise);
    for (i, name) in ["mirror", "rough metal", "rough dielectric"].iter().enumerate() {
        eprintln!(
            "{name}: GPU vs exact {:.3e} (energy {:.4}); split sum vs exact {:.3e} (energy {:.4}); GPU vs split sum {:.3e} (energy {:.4})",
            against_exact[i].0,
            against_exact[i].1,
            approximation[i].0,
            approximation[i].1,
            against_split[i].0,
            against_split[i].1
        );
    }
    // The mirror: the split sum keeps its energy (a lobe 0.045² wide moves light, it does not
    // make any); per pixel it still differs where the lobe straddles the sun's texel edges.
    assert!((approximation[0].1 - 1.0).abs() < 5e-3, "{approximation:?}");
    // The rough metal: the GPU is much nearer the split sum than the integral.
    assert!(against_split[1].0 < 0.5 * against_exact[1].0, "{against_split:?} {against_exact:?}");
}

#[test]
fn with_either_lookup_the_gpu_follows_its_own_f64_split_sum() {
    // `render.split_sum_dominant_direction` moves where the prefiltered radiance is read, the
    // reflection pulled toward the normal as the lobe widens. The GPU reads its cube there, so
    // against the f64 split sum of the same lookup it keeps the discretisation's error alone,
    // and it moves as the f64 split sum moves.
    use kiln::reference::render as rr;
    let (w, h) = (144, 48);
    let mut r = support::renderer();
    let off = support::scene(PARK_SPHERES);
    assert!(!off.desc.render.split_sum_dominant_direction, "off by default");
    let on = support::scene_with(PARK_SPHERES, &["render.split_sum_dominant_direction=true"]);
    let (exact, noise) = rr::render_with_error(&off, w, h, 1, 512).unwrap();
    let (mut approximation, mut discretisation, mut splits, mut gpus) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for scene in [&off, &on] {
        let (split, split_noise) = rr::render_split_sum(scene, w, h, 512).unwrap();
        let (gpu, _, _) = support::render(&mut r, scene, w, h);
        approximation.push(per_sphere(scene, &split, &exact, &noise));
        discretisation.push(per_sphere(scene, &gpu, &split, &split_noise));
        splits.push(split);
        gpus.push(gpu);
    }
    for (i, name) in ["mirror", "rough metal", "rough dielectric"].iter().enumerate() {
        eprintln!(
            "{name}: split sum vs exact {:.3e} → {:.3e} (mirror → dominant lookup); GPU vs its split sum {:.3e} → {:.3e}",
            approximation[0][i].0, approximation[1][i].0, discretisation[0][i].0, discretisation[1][i].0
        );
    }
    // A mirror's lobe has next to no width (α = 0.045² at the roughness clamp moves the lookup by
    // 0.1% of the angle from n to r): both lookups give the same error to 2%.
    assert!((approximation[1][0].0 - approximation[0][0].0).abs() <= 2e-2 * approximation[0][0].0);
    for i in [1, 2] {
        // The lookup moves the rough spheres' f64 split sum by as much as the GPU's own
        // discretisation error or more, and the GPU moves with it: against the split sum of its
        // own lookup it stays within a quarter of the mirror lookup's discretisation error.
        let moved = per_sphere(&off, &splits[1], &splits[0], &noise)[i].0;
        let gpu_moved = per_sphere(&off, &gpus[1], &gpus[0], &noise)[i].0;
        eprintln!("sphere {i}: the lookup moves the f64 split sum by {moved:.3e}, the GPU by {gpu_moved:.3e}");
        assert!(gpu_moved > 0.5 * moved && gpu_moved < 2.0 * moved, "sphere {i}: {gpu_moved} vs {moved}");
        assert!(discretisation[1][i].0 < 1.25 * discretisation[0][i].0, "sphere {i}: {discretisation:?}");
    }
    // The rough dielectric (0.8) under the park's sun: the dominant direction takes most of the
    // split sum's own error away (13% to 2.4% when measured).
    assert!(approximation[1][2].0 < 0.5 * approximation[0][2].0, "{approximation:?}");
}
