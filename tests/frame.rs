//! The frame on the GPU: golden images, tone mapping, pipeline variants, MSAA and exposure.

mod support;

use kiln::material::MapSlot;
use kiln::settings::Tonemapper;
use kiln::shaders::ShaderLibrary;

/// Golden images are compared by mean FLIP. Kiln renders deterministically on one adapter (rerun
/// differences are exactly 0), so the tolerance only has to absorb other rasterisers: 0.02 mean
/// FLIP is well below a visible change of shading (a 1% exposure change on these scenes scores
/// ~0.005, a 0.05 roughness change ~0.03) but above the anti-aliasing-edge noise between drivers.
const GOLDEN_FLIP_TOLERANCE: f32 = 0.02;

const SPHERES: &str = r#"
[camera]
position = [0.0, 0.0, 9.0]
fov_y_deg = 28.0
[environment]
ambient = [0.02, 0.02, 0.02]
[[lights]]
position = [3.0, 3.0, 6.0]
intensity = 60.0
[[lights]]
position = [-4.0, 1.0, 2.0]
color = [0.4, 0.5, 1.0]
intensity = 15.0
[[objects]]
material = "materials/gold.toml"
translation = [-3.3, 0.0, 0.0]
[[objects]]
material = "materials/copper.toml"
translation = [-1.1, 0.0, 0.0]
[[objects]]
material = "materials/rough_plastic.toml"
translation = [1.1, 0.0, 0.0]
[[objects]]
material = "materials/polished_steel.toml"
translation = [3.3, 0.0, 0.0]
"#;

/// An emissive plane filling the view: scene_hdr is exactly `emissive`·2^EV.
fn emissive_wall(emissive: f32, tonemap: &str, extra: &[&str]) -> kiln::scene::Scene {
    let text = format!(
        "[[objects]]\nmesh = \"plane\"\nrotation_deg = [90.0, 0.0, 0.0]\nscale = 10.0\n\
         material = {{ albedo = [0.0, 0.0, 0.0], roughness = 1.0, emissive = [{emissive}, {emissive}, {emissive}] }}\n\
         [post]\ntonemap = \"{tonemap}\"\n"
    );
    support::scene_with(&text, extra)
}

fn srgb_encode(c: f32) -> f32 {
    if c <= 0.0031308 { c * 12.92 } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }
}

#[test]
fn material_spheres_match_golden() {
    let mut r = support::renderer();
    let (_, ldr, _) = support::render(&mut r, &support::scene(SPHERES), 256, 72);
    support::check_golden("frame__material_spheres", &support::to_rgba8(&ldr), GOLDEN_FLIP_TOLERANCE);
}

#[test]
fn default_scene_matches_golden() {
    let mut r = support::renderer();
    let scene = kiln::scene::Scene::load(Some(&support::repo().join("assets/scenes/default.toml")), &[]).unwrap();
    let (_, ldr, _) = support::render(&mut r, &scene, 224, 126);
    support::check_golden("frame__default_scene", &support::to_rgba8(&ldr), GOLDEN_FLIP_TOLERANCE);
}

#[test]
fn golden_comparison_notices_a_small_change() {
    // The tolerance must not hide a real change: one stop of exposure fails it.
    let mut r = support::renderer();
    let (_, a, _) = support::render(&mut r, &support::scene(SPHERES), 256, 72);
    let (_, b, _) = support::render(&mut r, &support::scene_with(SPHERES, &["post.exposure_ev=1.0"]), 256, 72);
    let flip = support::flip_mean(&support::to_rgba8(&a), &support::to_rgba8(&b));
    assert!(flip > GOLDEN_FLIP_TOLERANCE, "one stop scores only {flip}");
}

#[test]
fn tonemappers_match_published_values() {
    // Linear outputs for a grey input, accuracy.md §6 (values recomputed from the formulas).
    let table: [(Tonemapper, &str, [f32; 3]); 5] = [
        (Tonemapper::Reinhard, "reinhard", [0.1525, 0.5000, 0.8000]),
        (Tonemapper::Aces, "aces", [0.2669, 0.8038, 0.9734]),
        (Tonemapper::AcesHill, "aces_hill", [0.1056, 0.6191, 0.9090]),
        (Tonemapper::Neutral, "neutral", [0.1400, 0.8691, 0.9833]),
        (Tonemapper::Agx, "agx", [0.2145, 0.5900, 0.8606]),
    ];
    let mut r = support::renderer();
    for (op, name, expected) in table {
        for (x, want) in [0.18f32, 1.0, 4.0].iter().zip(expected) {
            let (_, ldr, _) = support::render(&mut r, &emissive_wall(*x, name, &[]), 8, 8);
            let got = ldr.get(4, 4)[0];
            // One 8-bit code plus the f16 rounding of the input.
            let tolerance = 1.0 / 255.0 + 2e-3;
            assert!(
                (got - srgb_encode(want)).abs() <= tolerance,
                "{op:?}({x}) = sRGB {got}, expected sRGB {} (linear {want})",
                srgb_encode(want)
            );
        }
    }
}

#[test]
fn tonemappers_are_monotone_bounded_and_finite_over_40_stops() {
    let mut r = support::renderer();
    for op in Tonemapper::ALL {
        let name = serde_json::to_value(op).unwrap().as_str().unwrap().to_string();
        let mut previous = -1.0f32;
        for ev in -20..=20 {
            let (hdr, ldr, _) =
                support::render(&mut r, &emissive_wall(1.0, &name, &[&format!("post.exposure_ev={ev}")]), 4, 4);
            assert_eq!(hdr.nonfinite_texels(), 0);
            let v = ldr.get(2, 2)[0];
            assert!((0.0..=1.0).contains(&v), "{op:?} at EV {ev}: {v}");
            assert!(v >= previous, "{op:?} decreases at EV {ev}: {previous} → {v}");
            previous = v;
        }
        assert!(previous > 0.95, "{op:?} at +20 EV reaches only {previous}");
    }
}

#[test]
fn ldr_path_clamps_before_tone_mapping() {
    let mut r = support::renderer();
    let (_, hdr_on, _) = support::render(&mut r, &emissive_wall(4.0, "reinhard", &[]), 4, 4);
    let (_, hdr_off, _) = support::render(&mut r, &emissive_wall(4.0, "reinhard", &["post.hdr=false"]), 4, 4);
    assert!((hdr_on.get(1, 1)[0] - srgb_encode(0.8)).abs() < 2.0 / 255.0);
    // Clamped to 1 first: Reinhard(1) = 0.5.
    assert!((hdr_off.get(1, 1)[0] - srgb_encode(0.5)).abs() < 2.0 / 255.0, "{}", hdr_off.get(1, 1)[0]);
}

#[test]
fn exposure_is_applied_in_stops() {
    let mut r = support::renderer();
    for ev in [-3.0f32, 0.0, 2.5] {
        let (hdr, _, _) =
            support::render(&mut r, &emissive_wall(0.5, "none", &[&format!("post.exposure_ev={ev}")]), 4, 4);
        let want = 0.5 * ev.exp2();
        assert!((hdr.get(1, 1)[0] - want).abs() <= want * 1e-3, "EV {ev}: {} vs {want}", hdr.get(1, 1)[0]);
    }
}

/// Textures and samplers of the material's group (1); the environment's group 2 is checked by
/// `the_variant_key_alone_decides_what_the_shader_binds`.
fn bindings(lib: &ShaderLibrary, defines: &[&str]) -> (usize, usize) {
    let s = lib.load("pbr_forward.wgsl", defines).unwrap();
    let mut images = 0;
    let mut samplers = 0;
    for (_, g) in s.module.global_variables.iter() {
        if g.binding.as_ref().is_none_or(|b| b.group != 1) {
            continue;
        }
        match s.module.types[g.ty].inner {
            naga::TypeInner::Image { .. } => images += 1,
            naga::TypeInner::Sampler { .. } => samplers += 1,
            _ => {}
        }
    }
    (images, samplers)
}

#[test]
fn material_without_maps_binds_no_textures() {
    let lib = support::shaders();
    assert_eq!(bindings(&lib, &[]), (0, 0), "the constants-only variant declares textures");
    let all: Vec<&str> = MapSlot::ALL.iter().map(|s| s.define()).chain(["ANY_MAP"]).collect();
    assert_eq!(bindings(&lib, &all), (MapSlot::ALL.len(), 1));
    assert_eq!(bindings(&lib, &["ANY_MAP", "ROUGHNESS_MAP"]), (1, 1));
}

#[test]
fn pipeline_variants_are_built_per_map_set_on_demand() {
    let mut r = support::renderer();
    let text = "[[objects]]\nmaterial = \"materials/gold.toml\"\n[[objects]]\nmaterial = \"materials/copper.toml\"\n";
    support::render(&mut r, &support::scene(text), 16, 16);
    assert_eq!(r.forward_variant_count(), 1, "two constant materials share one variant");
    let text = format!("{text}[[objects]]\nmaterial = \"materials/worn_tiles.toml\"\n");
    support::render(&mut r, &support::scene(&text), 16, 16);
    assert_eq!(r.forward_variant_count(), 2);
}

#[test]
fn msaa_resolves_to_fractional_coverage() {
    let mut r = support::renderer();
    let (hdr1, _, _) = support::render(&mut r, &support::scene(SPHERES), 96, 32);
    assert!(hdr1.texels.iter().all(|t| t[3] == 0.0 || t[3] == 1.0), "without MSAA coverage is binary");
    let (hdr4, _, report) = support::render(&mut r, &support::scene_with(SPHERES, &["render.msaa=4"]), 96, 32);
    let partial = hdr4.texels.iter().filter(|t| t[3] > 0.0 && t[3] < 1.0).count();
    assert!(partial > 50, "only {partial} edge texels have partial coverage");
    let msaa = report.targets.iter().find(|t| t.name == "scene_hdr_msaa").expect("the MSAA target is reported");
    assert_eq!((msaa.samples, msaa.bytes), (4, 96 * 32 * 4 * 8));
    // Turning MSAA off frees its target.
    let (_, _, report) = support::render(&mut r, &support::scene(SPHERES), 96, 32);
    assert!(report.targets.iter().all(|t| t.name != "scene_hdr_msaa"));
    assert_eq!(report.total_target_bytes, 96 * 32 * (8 + 4 + 4));
}

#[test]
fn every_brdf_model_renders_finite_images() {
    let mut r = support::renderer();
    for model in ["standard", "ue4", "fast", "seed"] {
        let (hdr, ldr, _) =
            support::render(&mut r, &support::scene_with(SPHERES, &[&format!("render.brdf={model}")]), 64, 24);
        assert_eq!(hdr.nonfinite_texels() + ldr.nonfinite_texels(), 0, "{model}");
        assert!(hdr.texels.iter().any(|t| t[0] > 0.05), "{model} renders black");
    }
}

#[test]
fn seed_model_highlights_do_not_sharpen() {
    // The seed's D peaks at 1/π for every roughness, so the polished-steel highlight is dim;
    // the standard model's GGX peak is 1/(πα²). Compare the brightest pixel of the steel sphere.
    let mut r = support::renderer();
    let mut peak = |model: &str| {
        let (hdr, _, _) =
            support::render(&mut r, &support::scene_with(SPHERES, &[&format!("render.brdf={model}")]), 256, 72);
        (150..215).flat_map(|x| (0..72).map(move |y| (x, y))).map(|(x, y)| hdr.get(x, y)[0]).fold(0.0f32, f32::max)
    };
    let (standard, seed) = (peak("standard"), peak("seed"));
    assert!(standard > 10.0 * seed, "standard peak {standard}, seed peak {seed}");
}

#[test]
fn the_variant_key_alone_decides_what_the_shader_binds() {
    // For every map set and alpha mode: the composed shader declares exactly the textures of the
    // key's slots at their bindings, a sampler only when there is a map, and nothing else.
    use kiln::material::AlphaMode;
    use kiln::render::environment::EnvironmentLighting;
    use kiln::render::passes::pbr_forward::VariantKey;
    use kiln::render::scene_gpu::Culling;
    use kiln::settings::{BrdfModel, HdrFormat};
    let lib = support::shaders();
    for map_mask in 0..(1u32 << MapSlot::ALL.len()) {
        for alpha in [AlphaMode::Opaque, AlphaMode::Mask, AlphaMode::Blend] {
            let key = VariantKey {
                map_mask,
                brdf: BrdfModel::Standard,
                msaa: 1,
                hdr_format: HdrFormat::Rgba16Float,
                alpha,
                culling: Culling::None,
                environment: EnvironmentLighting::None,
                shadows: false,
                multiscatter: true,
                dominant_direction: false,
                user_material: None,
                debug_view: kiln::settings::DebugView::Off,
            };
            let s = lib.load("pbr_forward.wgsl", &key.defines()).unwrap();
            let mut textures = Vec::new();
            let mut samplers = 0;
            for (_, g) in s.module.global_variables.iter() {
                // Group 1 is the material's; group 2 the environment's (checked below).
                if g.binding.as_ref().is_none_or(|b| b.group != 1) {
                    continue;
                }
                match s.module.types[g.ty].inner {
                    naga::TypeInner::Image { .. } => textures.push(g.binding.as_ref().unwrap().binding),
                    naga::TypeInner::Sampler { .. } => samplers += 1,
                    _ => {}
                }
            }
            textures.sort();
            let slots: Vec<MapSlot> = key.slots().collect();
            let expected: Vec<u32> =
                slots.iter().map(|s| 2 + MapSlot::ALL.iter().position(|x| x == s).unwrap() as u32).collect();
            assert_eq!(textures, expected, "mask {map_mask:#b} {alpha:?}");
            assert_eq!(samplers, (map_mask != 0) as usize, "mask {map_mask:#b} {alpha:?}");
        }
    }
    // Group 2: the DFG table and its sampler always (point lights use the table for their
    // energy compensation), the specular cube with a map, the irradiance cube with convolution,
    // and only with a shadowing light the shadow maps, their comparison sampler, their
    // uniforms and their float view.
    for (lighting, shadows, expected) in [
        (EnvironmentLighting::None, false, vec![0, 1]),
        (EnvironmentLighting::Sh, false, vec![0, 1, 2]),
        (EnvironmentLighting::Convolution, false, vec![0, 1, 2, 3]),
        (EnvironmentLighting::None, true, vec![0, 1, 4, 5, 6, 7]),
        (EnvironmentLighting::Convolution, true, vec![0, 1, 2, 3, 4, 5, 6, 7]),
    ] {
        let key = VariantKey {
            map_mask: 0,
            brdf: BrdfModel::Standard,
            msaa: 1,
            hdr_format: HdrFormat::Rgba16Float,
            alpha: AlphaMode::Opaque,
            culling: Culling::None,
            environment: lighting,
            shadows,
            multiscatter: true,
            dominant_direction: false,
            user_material: None,
            debug_view: kiln::settings::DebugView::Off,
        };
        let s = lib.load("pbr_forward.wgsl", &key.defines()).unwrap();
        let mut bindings: Vec<u32> = s
            .module
            .global_variables
            .iter()
            .filter_map(|(_, g)| g.binding.as_ref().filter(|b| b.group == 2).map(|b| b.binding))
            .collect();
        bindings.sort();
        assert_eq!(bindings, expected, "{lighting:?}, shadows {shadows}");
    }
}

/// A tiled floor seen at a grazing angle: where mip selection and anisotropy show.
const GRAZING_FLOOR: &str = r#"
[camera]
position = [0.0, 0.25, 4.0]
target = [0.0, 0.0, -6.0]
[environment]
ambient = [0.3, 0.3, 0.3]
[[objects]]
mesh = "plane"
scale = 8.0
material = { albedo_map = "assets/textures/tiles_albedo.png", uv_scale = [8.0, 8.0] }
"#;

#[test]
fn anisotropy_and_mip_filter_settings_reach_the_sampler() {
    let mut r = support::renderer();
    let mut render = |over: &[&str]| {
        let (_, ldr, _) = support::render(&mut r, &support::scene_with(GRAZING_FLOOR, over), 96, 48);
        support::to_rgba8(&ldr)
    };
    let aniso16 = render(&[]);
    let aniso1 = render(&["render.anisotropy=1"]);
    let nearest = render(&["render.mip_filter=\"nearest\""]);
    assert!(support::flip_mean(&aniso16, &nearest) > 0.0, "nearest mip selection changed nothing");
    let r2 = support::renderer();
    if r2.anisotropic_filtering() {
        assert!(support::flip_mean(&aniso16, &aniso1) > 0.0, "anisotropy 16 and 1 render the same");
    } else {
        assert_eq!(aniso16, aniso1, "without anisotropic filtering the setting must clamp to 1");
    }
}

#[test]
fn anisotropy_is_range_checked_and_both_settings_round_trip() {
    let source = kiln::assets::AssetPath::File(support::repo().join("s.toml"));
    for bad in ["0", "17"] {
        let e = kiln::scene::Scene::from_text(source.clone(), &format!("[render]\nanisotropy = {bad}\n"), &[])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("render.anisotropy") && e.contains("[1, 16]"), "{e}");
    }
    let scene = support::scene("[render]\nanisotropy = 4\nmip_filter = \"nearest\"\n");
    let text = toml::to_string(&scene.resolved_desc(&support::repo())).unwrap();
    let again = support::scene(&text);
    assert_eq!((again.desc.render.anisotropy, again.desc.render.mip_filter), (4, scene.desc.render.mip_filter));
    assert_eq!(support::scene("").desc.render.anisotropy, 16);
}

#[test]
fn float_maps_are_linear_in_every_slot_and_keep_values_above_one() {
    // An EXR is linear: as albedo it must not be sRGB-decoded, as emission it must not clamp at 1.
    let dir = tempfile::tempdir().unwrap();
    let exr = |name: &str, v: f32| {
        let img = image::Rgb32FImage::from_pixel(4, 4, image::Rgb([v, v, v]));
        image::DynamicImage::ImageRgb32F(img).save(dir.path().join(name)).unwrap();
    };
    exr("albedo.exr", 0.5);
    exr("emissive.exr", 4.0);
    let wall = |material: String| {
        support::scene(&format!(
            "[[objects]]\nmesh = \"plane\"\nrotation_deg = [90.0, 0.0, 0.0]\nscale = 10.0\nmaterial = {material}\n\
             [environment]\nambient = [1.0, 1.0, 1.0]\n"
        ))
    };
    let d = dir.path().display().to_string();
    let mut r = support::renderer();
    let (mapped, _, _) =
        support::render(&mut r, &wall(format!("{{ albedo_map = \"{d}/albedo.exr\", roughness = 1.0 }}")), 8, 8);
    let (constant, _, _) = support::render(&mut r, &wall("{ albedo = [0.5, 0.5, 0.5], roughness = 1.0 }".into()), 8, 8);
    let (a, b) = (mapped.get(4, 4)[0], constant.get(4, 4)[0]);
    assert!((a - b).abs() < 2e-3 * b, "EXR albedo 0.5 renders {a}, constant 0.5 renders {b}");
    let (glow, _, _) = support::render(
        &mut r,
        &wall(format!("{{ albedo = [0.0, 0.0, 0.0], emissive_map = \"{d}/emissive.exr\" }}")),
        8,
        8,
    );
    let e = glow.get(4, 4)[0];
    assert!((4.0..4.1).contains(&e), "EXR emission 4 renders {e} (ambient adds a little specular)");
}

#[test]
fn cpu_display_transform_matches_the_tone_map_pass() {
    // `kiln diff` and the compare view tone-map linear images on the CPU before FLIP; they must
    // see what the tone-map pass shows. The spheres give a spread of HDR values, colours and
    // black background; the LDR path is checked too.
    use kiln::reference::tonemap::DisplayTransform;
    let mut r = support::renderer();
    for op in Tonemapper::ALL {
        for hdr in [true, false] {
            let name = serde_json::to_value(op).unwrap().as_str().unwrap().to_string();
            let scene = support::scene_with(
                SPHERES,
                &[&format!("post.tonemap={name}"), &format!("post.hdr={hdr}"), "post.exposure_ev=1.5"],
            );
            let frame = r.render(&scene, 96, 32).unwrap();
            let input = r.read_target(frame.target(&frame.display_hdr).unwrap()).unwrap();
            let shown = r.read_target(frame.target("final").unwrap()).unwrap();
            // The input is already pre-exposed.
            let transform = DisplayTransform { tonemapper: op, hdr, ..Default::default() };
            let mut worst = 0.0f64;
            for (i, s) in input.texels.iter().zip(&shown.texels) {
                let want = transform.encode([i[0] as f64, i[1] as f64, i[2] as f64]);
                for c in 0..3 {
                    worst = worst.max((want[c] - s[c] as f64).abs());
                }
            }
            // One 8-bit code of the store, plus f32-against-f64 rounding at a code boundary.
            assert!(worst <= 1.0 / 255.0 + 1e-4, "{op:?} hdr={hdr}: worst difference {worst}");
        }
    }
}

#[test]
fn cpu_display_transform_matches_the_tone_map_of_debug_views() {
    use kiln::reference::tonemap::DisplayTransform;
    use kiln::settings::DebugView;
    let mut r = support::renderer();
    for view in [DebugView::BaseColor, DebugView::NormalShading, DebugView::SpecularOnly] {
        let scene =
            support::scene_with(SPHERES, &[&format!("render.debug_view={}", view.name()), "post.exposure_ev=1"]);
        let frame = r.render(&scene, 64, 24).unwrap();
        let input = r.read_target(frame.target(&frame.display_hdr).unwrap()).unwrap();
        let shown = r.read_target(frame.target("final").unwrap()).unwrap();
        let transform = DisplayTransform { encoding: view.encoding(), ..Default::default() };
        let worst = input
            .texels
            .iter()
            .zip(&shown.texels)
            .flat_map(|(i, s)| {
                let want = transform.encode([i[0] as f64, i[1] as f64, i[2] as f64]);
                (0..3).map(move |c| (want[c] - s[c] as f64).abs())
            })
            .fold(0.0, f64::max);
        assert!(worst <= 1.0 / 255.0 + 1e-4, "{view:?}: worst difference {worst}");
    }
}
