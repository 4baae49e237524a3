//! The post chain: bloom and sun shafts, and a frame that allocates only what it runs.

mod support;

use kiln::image_f32::ImageF32;
use kiln::render::{Frame, Renderer};
use kiln::scene::Scene;

fn target(r: &Renderer, f: &Frame, name: &str) -> ImageF32 {
    let t = f.target(name).unwrap_or_else(|| {
        panic!("no target {name}; targets: {:?}", f.targets.iter().map(|t| &t.name).collect::<Vec<_>>())
    });
    r.read_target(t).unwrap()
}

fn render(r: &mut Renderer, scene: &Scene, w: u32, h: u32) -> Frame {
    r.render(scene, w, h).unwrap_or_else(|e| panic!("{e}"))
}

/// An emissive wall filling the view with radiance `b`; `emitter` makes it a shafts source.
fn wall(b: f32, emitter: bool, extra: &[&str]) -> Scene {
    let text = format!(
        "[[objects]]\nmesh = \"plane\"\nrotation_deg = [90.0, 0.0, 0.0]\nscale = 10.0\nemitter = {emitter}\n\
         material = {{ albedo = [0.0, 0.0, 0.0], roughness = 1.0, emissive = [{b}, {b}, {b}] }}\n"
    );
    support::scene_with(&text, extra)
}

const BLACK: &str = "[camera]\nposition = [0.0, 0.0, 4.0]\n";

#[test]
fn blur_impulse_sums_to_one_and_sigma_grows_with_root_n() {
    // The impulse is 1000, not 1: the blurred tails of a unit impulse fall below f16's smallest
    // normal (6.1e-5) and are flushed to zero by the storage format (about 6e-4 of the energy per
    // iteration on lavapipe), which would hide what this test is about, the kernel's normalisation.
    let amplitude = 1000.0f32;
    let mut r = support::renderer();
    let n_px = 96;
    let mut previous: Option<(u32, f64)> = None;
    for passes in [1u32, 2, 4, 8] {
        let scene = support::scene_with(
            BLACK,
            &[
                "post.bloom.enabled=true",
                "post.bloom.resolution=full",
                "post.bloom.threshold=0.0",
                "post.bloom.knee=0.0",
                &format!("post.bloom.blur_passes={passes}"),
            ],
        );
        r.inject_after_lighting(vec![([n_px / 2, n_px / 2], [amplitude, amplitude, amplitude, 1.0])]);
        let f = render(&mut r, &scene, n_px, n_px);
        let blur = target(&r, &f, "bloom_blur_b");
        let (mut sum, mut mx, mut mxx) = (0.0f64, 0.0f64, 0.0f64);
        for y in 0..n_px {
            for x in 0..n_px {
                let v = (blur.get(x, y)[0] / amplitude) as f64;
                let dx = x as f64 - (n_px / 2) as f64;
                sum += v;
                mx += v * dx;
                mxx += v * dx * dx;
            }
        }
        let sigma = (mxx / sum - (mx / sum).powi(2)).sqrt();
        // N separable iterations add the variances of the kernel's steps.
        let expected = kiln::settings::bloom::gaussian_sigma_texels(passes);
        eprintln!("blur_passes {passes}: sum {sum:.6}, σ {sigma:.4} (expected {expected:.4})");
        // Each H+V iteration must conserve the impulse to 1e-3 (accuracy.md A12, f16 storage): the
        // stored result of every step is rounded to f16, so the losses compound over iterations.
        match previous {
            None => assert!((sum - 1.0).abs() <= 1e-3, "one iteration: impulse sums to {sum}"),
            Some((n, s)) => {
                let per_iteration = (sum / s).powf(1.0 / (passes - n) as f64);
                eprintln!("  retained per iteration: {per_iteration:.6}");
                assert!((per_iteration - 1.0).abs() <= 1e-3, "{passes} passes: {per_iteration} retained per iteration");
            }
        }
        previous = Some((passes, sum));
        assert!((sigma / expected - 1.0).abs() <= 0.02, "{passes} passes: σ {sigma} vs {expected}");
    }
}

#[test]
fn bright_pass_is_continuous_across_the_threshold() {
    let mut r = support::renderer();
    let bright = |r: &mut Renderer, b: f32, knee: &str| {
        let f = render(
            r,
            &wall(b, false, &["post.bloom.enabled=true", "post.bloom.blur_passes=0", "post.bloom.threshold=1.0", knee]),
            8,
            8,
        );
        target(r, &f, "bloom_bright").get(2, 2)[0]
    };
    let step = 0.01f32;
    let mut previous = None;
    for i in 0..=100 {
        let b = 0.5 + i as f32 * step;
        let v = bright(&mut r, b, "post.bloom.knee=0.5");
        if b <= 0.5 {
            assert_eq!(v, 0.0, "nothing passes below threshold − knee");
        }
        if let Some(p) = previous {
            let jump: f32 = v - p;
            assert!(jump.abs() <= 2.0 * step + 1e-3, "jump {jump} at b = {b}");
        }
        previous = Some(v);
    }
    // knee = 0 is the seed's hard step: the whole colour appears at once.
    let below = bright(&mut r, 0.99, "post.bloom.knee=0.0");
    let above = bright(&mut r, 1.01, "post.bloom.knee=0.0");
    assert_eq!(below, 0.0);
    assert!((above - 1.01).abs() < 2e-3, "{above}");
}

#[test]
fn seed_preset_is_the_seed_bloom() {
    let s = support::scene("[post.bloom]\npreset = \"seed\"\nintensity = 2.0\n");
    let b = &s.desc.post.bloom;
    assert!(b.enabled && b.threshold == 1.3 && b.knee == 0.0 && b.blur_passes == 5 && b.intensity == 2.0);
}

fn shafts_value(r: &mut Renderer, extra: &[&str], at: (u32, u32)) -> f32 {
    let mut args = vec!["post.shafts.enabled=true", "post.shafts.resolution=full"];
    args.extend_from_slice(extra);
    let f = render(r, &wall(1.0, true, &args), 64, 64);
    target(r, &f, "shafts").get(at.0, at.1)[0]
}

#[test]
fn shafts_with_a_constant_mask_match_the_closed_form() {
    let mut r = support::renderer();
    // Listing 13-1: exposure·(1 + weight·Σ_{i<N} decay^i) for a mask that is 1 everywhere. The
    // result is stored in f16 (relative error ≤ 2^-11), so exposure is chosen to keep the value
    // ~0.1 and the absolute error below the 1e-4 the check asks for.
    for (samples, decay) in [(64u32, 0.97f64), (32, 1.0)] {
        let (weight, exposure) = (0.04f64, 0.05f64);
        let series: f64 = (0..samples).map(|i| decay.powi(i as i32)).sum();
        let expected = exposure * (1.0 + weight * series);
        let args = [
            format!("post.shafts.samples={samples}"),
            format!("post.shafts.decay={decay}"),
            format!("post.shafts.weight={weight}"),
            format!("post.shafts.exposure={exposure}"),
        ];
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        for at in [(32, 32), (5, 7), (60, 20)] {
            let v = shafts_value(&mut r, &args, at) as f64;
            assert!((v - expected).abs() <= 1e-4, "N {samples}, decay {decay} at {at:?}: {v} vs {expected}");
        }
    }
}

#[test]
fn shafts_converge_as_samples_grow() {
    // A step edge: a black cube in front of the emitting wall. Error against 4096 samples. The
    // listing does not divide by N (its 1/N is folded into the weight), so the weight is 4/N here:
    // every N then estimates the same integral along the ray.
    let mut r = support::renderer();
    let scene = |samples: u32| {
        let text = "[[objects]]\nmesh = \"plane\"\nrotation_deg = [90.0, 0.0, 0.0]\nscale = 10.0\nemitter = true\n\
                    translation = [0.6, 0.4, 0.0]\n\
                    material = { albedo = [0.0, 0.0, 0.0], emissive = [1.0, 1.0, 1.0] }\n\
                    [[objects]]\nmesh = \"cube\"\ntranslation = [-0.3, -0.2, 1.0]\nscale = 0.4\nrotation_deg = [0.0, 0.0, 30.0]\n";
        let weight = format!("post.shafts.weight={}", 4.0 / samples as f64);
        support::scene_with(
            text,
            &[
                "post.shafts.enabled=true",
                "post.shafts.resolution=full",
                "post.shafts.decay=1.0",
                &format!("post.shafts.samples={samples}"),
                &weight,
            ],
        )
    };
    let shafts = |r: &mut Renderer, n| {
        let f = render(r, &scene(n), 64, 64);
        target(r, &f, "shafts")
    };
    let reference = shafts(&mut r, 4096);
    let mut errors = Vec::new();
    for n in [16, 64, 256] {
        let img = shafts(&mut r, n);
        let mse: f64 =
            img.texels.iter().zip(&reference.texels).map(|(a, b)| ((a[0] - b[0]) as f64).powi(2)).sum::<f64>()
                / img.texels.len() as f64;
        errors.push(mse.sqrt());
    }
    eprintln!("shafts RMSE vs 4096 samples at N = 16, 64, 256: {errors:?}");
    assert!(errors[0] > errors[1] && errors[1] > errors[2], "{errors:?}");
    assert!(errors[0] > 0.0, "the test scene has no edge");
}

#[test]
fn emitter_behind_the_camera_gives_the_no_shaft_frame() {
    let mut r = support::renderer();
    let text = "[camera]\nposition = [0.0, 0.0, 4.0]\n[[lights]]\nposition = [0.0, 0.5, 8.0]\nintensity = 50.0\nemitter = true\n\
                [[objects]]\nmaterial = \"materials/rough_plastic.toml\"\n";
    let off = render(&mut r, &support::scene(text), 64, 48);
    let off_final = target(&r, &off, "final");
    let on = render(&mut r, &support::scene_with(text, &["post.shafts.enabled=true"]), 64, 48);
    let shafts = on.report.passes.iter().find(|p| p.name == "shafts").unwrap();
    assert!(!shafts.enabled && shafts.reason.as_deref() == Some("no emitter in view"), "{shafts:?}");
    assert_eq!(target(&r, &on, "final").texels, off_final.texels);
    assert!(on.target("shafts_occlusion").is_none(), "a skipped pass allocates nothing");
}

#[test]
fn nan_and_inf_never_leak_past_the_lighting_target() {
    let mut r = support::renderer();
    for method in ["gaussian", "pyramid"] {
        let scene = wall(
            0.8,
            true,
            &[
                "post.bloom.enabled=true",
                &format!("post.bloom.method={method}"),
                "post.shafts.enabled=true",
                "post.bloom.threshold=0.5",
            ],
        );
        r.inject_after_lighting(vec![([20, 20], [f32::INFINITY; 4]), ([40, 30], [f32::NAN; 4])]);
        let f = render(&mut r, &scene, 64, 48);
        let hdr = target(&r, &f, "scene_hdr");
        assert_eq!(hdr.nonfinite_texels(), 2, "the injection did not land");
        let mut checked = 0;
        for t in f.targets.iter().filter(|t| t.readable && t.name != "scene_hdr") {
            let img = r.read_target(t).unwrap();
            assert_eq!(img.nonfinite_texels(), 0, "{method}: {} has non-finite texels", t.name);
            checked += 1;
        }
        assert!(checked >= 5, "{method}: only {checked} targets checked");
    }
}

#[test]
fn firefly_moving_one_pixel_keeps_pyramid_bloom_energy() {
    let mut r = support::renderer();
    let energy = |r: &mut Renderer, x: u32| {
        let scene = wall(
            0.5,
            false,
            &[
                "post.bloom.enabled=true",
                "post.bloom.method=pyramid",
                "post.bloom.threshold=1.0",
                "post.bloom.knee=0.5",
                "post.bloom.resolution=full",
            ],
        );
        r.inject_after_lighting(vec![([x, 31], [1e4, 1e4, 1e4, 1.0])]);
        let f = render(r, &scene, 64, 64);
        target(r, &f, "bloom_bright").texels.iter().map(|t| t[0] as f64).sum::<f64>()
    };
    let (a, b, c) = (energy(&mut r, 31), energy(&mut r, 32), energy(&mut r, 33));
    eprintln!("pyramid bloom energy with a 1e4 firefly at x = 31, 32, 33: {a:.3}, {b:.3}, {c:.3}");
    for (p, q) in [(a, b), (b, c)] {
        assert!((p - q).abs() / p.max(q) < 0.10, "energy changes from {p} to {q}");
    }
    assert!(a > 0.0);
}

fn bytes(report: &kiln::render::FrameReport) -> Vec<(String, u64)> {
    let mut v: Vec<(String, u64)> = report.targets.iter().map(|t| (t.name.clone(), t.bytes)).collect();
    v.sort();
    v
}

#[test]
fn targets_are_exactly_those_of_the_enabled_passes() {
    let mut r = support::renderer();
    let (w, h) = (64u64, 32u64);
    let base = [("depth".to_string(), w * h * 4), ("final".into(), w * h * 4), ("scene_hdr".into(), w * h * 8)];
    let scene = |extra: &[&str]| wall(2.0, true, extra);
    let cases: Vec<(Vec<&str>, Vec<(String, u64)>)> = vec![
        (vec![], vec![]),
        (
            vec!["post.bloom.enabled=true"],
            vec![
                ("bloom_blur_a".into(), 32 * 16 * 8),
                ("bloom_blur_b".into(), 32 * 16 * 8),
                ("bloom_bright".into(), 32 * 16 * 8),
                ("post_hdr".into(), w * h * 8),
            ],
        ),
        (
            vec![
                "post.bloom.enabled=true",
                "post.bloom.method=pyramid",
                "post.bloom.resolution=quarter",
                "post.bloom.levels=2",
            ],
            vec![
                ("bloom_bright".into(), 16 * 8 * 8),
                ("bloom_mip_1".into(), 8 * 4 * 8),
                ("bloom_mip_2".into(), 4 * 2 * 8),
                ("post_hdr".into(), w * h * 8),
            ],
        ),
        (
            vec!["post.shafts.enabled=true"],
            vec![
                ("post_hdr".into(), w * h * 8),
                ("shafts".into(), 32 * 16 * 8),
                ("shafts_depth".into(), 32 * 16 * 4),
                ("shafts_occlusion".into(), 32 * 16 * 4),
            ],
        ),
        (vec!["render.msaa=4"], vec![("scene_hdr_msaa".into(), w * h * 4 * 8)]),
    ];
    for (args, extra) in cases {
        let f = render(&mut r, &scene(&args), w as u32, h as u32);
        let mut expected: Vec<(String, u64)> = base.iter().cloned().chain(extra).collect();
        if args.contains(&"render.msaa=4") {
            expected.iter_mut().filter(|(n, _)| n == "depth").for_each(|(_, b)| *b *= 4);
        }
        expected.sort();
        assert_eq!(bytes(&f.report), expected, "{args:?}");
        assert_eq!(f.report.total_target_bytes, expected.iter().map(|(_, b)| b).sum::<u64>(), "{args:?}");
        for p in &f.report.passes {
            assert_eq!(p.enabled, p.reason.is_none(), "{p:?}");
        }
    }
}

#[test]
fn bloom_and_shafts_match_golden() {
    let text = "[camera]\nposition = [0.0, 0.3, 6.0]\n[environment]\nambient = [0.05, 0.05, 0.06]\n\
                [[lights]]\nposition = [0.4, 0.9, -3.0]\nintensity = 60.0\nemitter = true\nemitter_radius = 0.2\n\
                [[lights]]\nposition = [2.0, 2.0, 4.0]\nintensity = 30.0\n\
                [[objects]]\nmaterial = \"materials/gold.toml\"\ntranslation = [-0.9, 0.0, 0.0]\nscale = 0.8\n\
                [[objects]]\nmaterial = \"materials/polished_steel.toml\"\ntranslation = [0.9, 0.0, 0.0]\nscale = 0.8\n\
                [post.bloom]\nenabled = true\n[post.shafts]\nenabled = true\nweight = 0.08\n";
    let mut r = support::renderer();
    let cases = [
        ("post__gaussian_bloom_and_shafts", ["post.bloom.method=gaussian", "post.bloom.intensity=0.5"]),
        ("post__pyramid_bloom_and_shafts", ["post.bloom.method=pyramid", "post.bloom.intensity=0.1"]),
    ];
    for (name, extra) in cases {
        let (_, ldr, _) = support::render(&mut r, &support::scene_with(text, &extra), 160, 96);
        // The same reasoning as tests/frame.rs: deterministic on one adapter, 0.02 absorbs other rasterisers.
        support::check_golden(name, &support::to_rgba8(&ldr), 0.02);
    }
}

#[test]
fn rgba32float_lighting_target_runs_the_whole_post_chain() {
    let mut r = support::renderer();
    let f16 = kiln::scene::Scene::load(None, &[]).unwrap();
    let f32 = kiln::scene::Scene::load(None, &["render.hdr_format=\"rgba32_float\"".parse().unwrap()]).unwrap();
    assert!(f16.desc.post.bloom.enabled && f16.desc.post.shafts.enabled, "the default scene runs every pass");
    let (w, h) = (192, 108);
    let a = render(&mut r, &f16, w, h);
    let b = render(&mut r, &f32, w, h);
    let hdr = b.report.targets.iter().find(|t| t.name == "scene_hdr").unwrap();
    assert_eq!(hdr.format, "Rgba32Float");
    assert_eq!(hdr.bytes, 16 * (w * h) as u64);
    // The default scene has no [[post.passes]], so both user stages and the depth resolve skip.
    assert!(
        b.report.passes.iter().filter(|p| !p.name.starts_with("user_") && p.name != "depth_resolve").all(|p| p.enabled),
        "{:?}",
        b.report.passes
    );
    for name in ["scene_hdr", "post_hdr", "final"] {
        assert_eq!(target(&r, &b, name).nonfinite_texels(), 0, "{name}");
    }
    // The same picture: only the lighting target's rounding differs.
    let flip =
        support::flip_mean(&support::to_rgba8(&target(&r, &a, "final")), &support::to_rgba8(&target(&r, &b, "final")));
    assert!(flip < 0.01, "FLIP between the f16 and f32 frames: {flip}");
}

#[test]
fn a_directional_emitter_is_a_sun_disc_that_feeds_the_shafts_until_geometry_covers_it() {
    let mut r = support::renderer();
    // The sun 6° above the view axis, 3° across; a sphere beside the line of sight to it.
    let text = |sphere_x: f32| {
        format!(
            "[camera]\nposition = [0.0, 0.0, 4.0]\nfov_y_deg = 40.0\n\
             [[lights]]\nkind = \"directional\"\ndirection = [0.0, -0.1051, 1.0]\nintensity = 3.0\nemitter = true\n\
             angular_diameter_deg = 3.0\n\
             [[objects]]\nmesh = \"sphere\"\nscale = 0.5\ntranslation = [{sphere_x}, 0.42, 0.0]\n"
        )
    };
    let on = ["post.shafts.enabled=true", "post.shafts.resolution=full"];
    let (w, h) = (96, 96);
    // Where the sun is on screen: 6° up at 40° field of view.
    let sun_row = (h as f32 * (0.5 - (6f32.to_radians().tan() / 20f32.to_radians().tan()) * 0.5)) as u32;
    let clear = render(&mut r, &support::scene_with(&text(3.0), &on), w, h);
    let pass = clear.report.passes.iter().find(|p| p.name == "shafts").unwrap();
    assert!(pass.enabled, "a sun in view runs the shafts: {pass:?}");
    let occlusion = target(&r, &clear, "shafts_occlusion");
    assert!(occlusion.get(w / 2, sun_row)[0] > 0.99, "the sun is white in the occlusion map");
    let hdr = target(&r, &clear, "scene_hdr");
    // Its radiance is E/Ω: 3 W/m² over 2π(1 − cos 1.5°) sr.
    let radiance = 3.0 / (2.0 * std::f64::consts::PI * (1.0 - 1.5f64.to_radians().cos()));
    let seen = hdr.get(w / 2, sun_row)[0] as f64;
    assert!((seen - radiance).abs() <= radiance * 2e-3, "sun radiance {seen} vs {radiance}");
    let shafts_clear = target(&r, &clear, "shafts").get(w / 2, sun_row + 10)[0];
    // The sphere moved onto the line of sight hides the sun: the occlusion map is black there,
    // through the depth buffer, and the shafts below it are gone.
    let covered = render(&mut r, &support::scene_with(&text(0.0), &on), w, h);
    assert_eq!(target(&r, &covered, "shafts_occlusion").get(w / 2, sun_row)[0], 0.0, "geometry occludes the sun");
    let shafts_covered = target(&r, &covered, "shafts").get(w / 2, sun_row + 10)[0];
    assert!(shafts_clear > 0.0 && shafts_covered < 0.25 * shafts_clear, "shafts {shafts_clear} → {shafts_covered}");
}
