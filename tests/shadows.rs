//! Shadow maps on the GPU against the f64 ray tracer's shadow rays, their reuse across frames,
//! and a scene without shadows paying nothing for them.

mod support;

use kiln::image_f32::ImageF32;
use kiln::reference::render::{self as rr, PixelCoverage};

/// A unit-radius sphere's half (0.5) floating 0.3 m over a 6 m floor, under one shadowing light.
fn sphere_over_plane(light: &str, filter: &str, map_size: u32) -> String {
    format!(
        "[camera]\nposition = [0.0, 4.0, 4.5]\ntarget = [0.0, 0.0, 0.0]\nfov_y_deg = 40.0\n\
         [[lights]]\n{light}\nshadows = true\n\
         [[objects]]\nmesh = \"sphere\"\ntranslation = [0.0, 0.8, 0.0]\nscale = 0.5\n\
         material = {{ albedo = [0.8, 0.8, 0.8], roughness = 0.6 }}\n\
         [[objects]]\nmesh = \"plane\"\nscale = 3.0\nmaterial = {{ albedo = [0.7, 0.7, 0.7], roughness = 0.8 }}\n\
         [render.shadows]\nfilter = \"{filter}\"\nmap_size = {map_size}\n"
    )
}

/// Whether each pixel of `img` is in shadow: darker than half of the unshadowed reference.
fn shadowed(img: &ImageF32, unshadowed: &ImageF32) -> Vec<bool> {
    img.texels.iter().zip(&unshadowed.texels).map(|(a, b)| a[0] < 0.5 * b[0]).collect()
}

/// Parts of a GPU shadow against the traced one on the floor's interior pixels.
struct Agreement {
    floor_pixels: usize,
    agree: usize,
    /// Mismatched pixels with no pixel of the other class within `radius` in the reference: a
    /// mismatch away from the shadow's edge.
    far_from_edge: usize,
    /// Reference-umbra pixels away from the edge: the largest GPU radiance there, relative to
    /// the unshadowed radiance.
    worst_umbra: f64,
    umbra_pixels: usize,
}

fn agreement(scene_text: &str, w: u32, h: u32, radius: i32) -> Agreement {
    let scene = support::single_scattering_scene(scene_text);
    let unlit_scene = support::single_scattering_scene(&scene_text.replace("shadows = true", "shadows = false"));
    let mut r = support::renderer();
    let (gpu, _, report) = support::render(&mut r, &scene, w, h);
    assert!(report.shadows.is_some(), "the light casts");
    let traced = rr::render(&scene, w, h, 1).unwrap();
    let unshadowed = rr::render(&unlit_scene, w, h, 1).unwrap();
    let cov = rr::coverage(&scene, w, h).unwrap();
    // The floor's interior where the light is more than 2% of its brightest there: outside a
    // spot's cone "shadowed" means nothing, and f16 rounding of nearly nothing decides it.
    let floor_max = unshadowed
        .texels
        .iter()
        .zip(&cov)
        .filter(|(_, c)| matches!(c, PixelCoverage::Interior(id) if id.primitive == 1))
        .map(|(t, _)| t[0])
        .fold(0.0f32, f32::max);
    let floor: Vec<bool> = cov
        .iter()
        .zip(&unshadowed.texels)
        .map(|(c, u)| matches!(c, PixelCoverage::Interior(id) if id.primitive == 1) && u[0] > 0.02 * floor_max)
        .collect();
    let (reference, ours) = (shadowed(&traced, &unshadowed), shadowed(&gpu, &unshadowed));
    let at = |x: i32, y: i32| (y * w as i32 + x) as usize;
    let near_edge = |x: i32, y: i32| {
        let me = reference[at(x, y)];
        (-radius..=radius).any(|dy| {
            (-radius..=radius).any(|dx| {
                let (u, v) = (x + dx, y + dy);
                u >= 0 && v >= 0 && u < w as i32 && v < h as i32 && reference[at(u, v)] != me
            })
        })
    };
    let mut a = Agreement { floor_pixels: 0, agree: 0, far_from_edge: 0, worst_umbra: 0.0, umbra_pixels: 0 };
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            let i = at(x, y);
            if !floor[i] {
                continue;
            }
            a.floor_pixels += 1;
            if reference[i] == ours[i] {
                a.agree += 1;
            } else if !near_edge(x, y) {
                a.far_from_edge += 1;
            }
            if reference[i] && !near_edge(x, y) {
                a.umbra_pixels += 1;
                a.worst_umbra = a.worst_umbra.max(gpu.texels[i][0] as f64 / unshadowed.texels[i][0] as f64);
            }
        }
    }
    eprintln!(
        "{} floor px: {:.3}% agree, {} mismatches away from the edge, umbra {} px at most {:.2e} of unshadowed",
        a.floor_pixels,
        100.0 * a.agree as f64 / a.floor_pixels as f64,
        a.far_from_edge,
        a.umbra_pixels,
        a.worst_umbra
    );
    a
}

#[test]
fn a_point_lights_hard_shadow_of_a_sphere_matches_the_traced_one() {
    // At 1024² a cube face's texel is 2·1.008·d/1024 ≈ 7 mm at the floor, under a third of a
    // pixel here (≈ 3 cm): 2 texels of the edge lie within the pixel next to it.
    // The light is drawn as an emitter sphere too: it casts nothing, in the maps and in the
    // reference alike (else it would shadow everything around it).
    let text = sphere_over_plane("position = [0.8, 3.0, 0.6]\nintensity = 20.0\nemitter = true", "hard", 1024);
    let a = agreement(&text, 160, 120, 1);
    assert!(a.floor_pixels > 8000 && a.umbra_pixels > 150, "{} floor px, {} umbra px", a.floor_pixels, a.umbra_pixels);
    assert!(a.agree as f64 >= 0.99 * a.floor_pixels as f64, "{} of {} agree", a.agree, a.floor_pixels);
    assert_eq!(a.far_from_edge, 0, "every mismatch lies at the shadow's edge");
    assert!(a.worst_umbra <= 0.01, "umbra at {:.3e} of the unshadowed radiance", a.worst_umbra);
}

#[test]
fn spot_and_sun_hard_shadows_match_the_traced_ones() {
    for light in [
        "kind = \"spot\"\nposition = [-0.8, 3.0, 0.5]\ndirection = [0.3, -1.0, -0.2]\nouter_cone_deg = 40.0\nintensity = 20.0",
        "kind = \"directional\"\ndirection = [0.5, -1.0, -0.3]\nintensity = 2.0",
    ] {
        let a = agreement(&sphere_over_plane(light, "hard", 2048), 160, 120, 1);
        assert!(a.umbra_pixels > 100, "{light}: {} umbra px", a.umbra_pixels);
        assert!(a.agree as f64 >= 0.99 * a.floor_pixels as f64, "{light}: {} of {} agree", a.agree, a.floor_pixels);
        assert_eq!(a.far_from_edge, 0, "{light}: a mismatch away from the edge");
        assert!(a.worst_umbra <= 0.01, "{light}: umbra at {:.3e}", a.worst_umbra);
    }
}

#[test]
fn without_a_shadowing_light_nothing_of_shadows_is_made() {
    let mut r = support::renderer();
    let scene =
        support::scene(&sphere_over_plane("position = [0.8, 3.0, 0.6]", "pcss", 2048).replace("shadows = true", ""));
    let (_, _, report) = support::render(&mut r, &scene, 64, 48);
    assert_eq!(report.shadow_map_bytes, 0);
    assert!(report.shadows.is_none());
    let json = serde_json::to_value(&report).unwrap();
    assert!(json["shadows"].is_null() && json["shadow_map_bytes"] == 0, "{}", json["shadows"]);
    // With one, the maps are counted and listed.
    let (_, _, report) =
        support::render(&mut r, &support::scene(&sphere_over_plane("position = [0.8, 3.0, 0.6]", "pcss", 256)), 64, 48);
    let shadows = report.shadows.as_ref().unwrap();
    assert_eq!(shadows.maps.len(), 1);
    // Six faces of 256² Depth32 texels (seven layers on GL, which cannot view six as an array).
    assert!(shadows.layers == 6 || shadows.layers == 7, "{} layers", shadows.layers);
    assert_eq!(report.shadow_map_bytes, shadows.layers as u64 * 256 * 256 * 4);
}

fn states(report: &kiln::render::FrameReport) -> Vec<String> {
    report.shadows.as_ref().unwrap().maps.iter().map(|m| m.state.clone()).collect()
}

#[test]
fn orbiting_reuses_every_map_and_moving_a_caster_or_a_light_renders_what_it_changed() {
    let mut r = support::renderer();
    let base = "[[lights]]\nposition = [0.8, 3.0, 0.6]\nshadows = true\n\
                [[lights]]\nkind = \"directional\"\ndirection = [0.5, -1.0, -0.3]\nshadows = true\n\
                [[objects]]\nmesh = \"sphere\"\ntranslation = [0.0, 0.8, 0.0]\nscale = 0.5\n\
                [[objects]]\nmesh = \"plane\"\nscale = 3.0\n[render.shadows]\nmap_size = 256\n";
    let frame = |r: &mut kiln::render::Renderer, extra: &[&str]| {
        support::render(r, &support::scene_with(base, extra), 48, 32).2
    };
    assert_eq!(states(&frame(&mut r, &[])), ["rendered", "rendered"]);
    for k in 0..10 {
        let eye =
            format!("camera.position=[{:.3}, 2.0, {:.3}]", 4.0 * (k as f32 * 0.6).cos(), 4.0 * (k as f32 * 0.6).sin());
        let report = frame(&mut r, &[&eye]);
        assert_eq!(states(&report), ["reused", "reused"], "orbit frame {k}");
        assert_eq!(report.shadows.unwrap().render_ms, 0.0);
    }
    // The filter changes how a map is read, not what it holds.
    assert_eq!(states(&frame(&mut r, &["render.shadows.filter=\"hard\""])), ["reused", "reused"]);
    // A caster moved: every light that sees it renders again.
    assert_eq!(states(&frame(&mut r, &["objects[0].translation=[0.2, 0.8, 0.0]"])), ["rendered", "rendered"]);
    // The point light moved: only its maps.
    assert_eq!(
        states(&frame(&mut r, &["objects[0].translation=[0.2, 0.8, 0.0]", "lights[0].position=[1.0, 3.0, 0.6]"])),
        ["rendered", "reused"]
    );
}

/// The fraction of a disc of unit radius beyond a line at `u` radii from its centre:
/// (acos u − u√(1 − u²))/π, 1 for u ≤ −1 and 0 for u ≥ 1.
fn disc_beyond(u: f64) -> f64 {
    let u = u.clamp(-1.0, 1.0);
    (u.acos() - u * (1.0 - u * u).sqrt()) / std::f64::consts::PI
}

#[test]
fn the_traced_soft_shadow_of_a_straight_edge_is_the_closed_form_penumbra() {
    // A light of radius R at height H, over a thin sheet at height h covering x < 0: by similar
    // triangles a floor point at x sees the edge cut the light's disc at x·(H/h − 1) from its
    // centre, so the light's blocked fraction is disc_beyond(x·(H/h − 1)/R) and the penumbra's
    // full width is 2R·h/(H − h); its 10–90% width is 0.687 of that.
    let (r, big_h, h) = (0.2f64, 2.0f64, 1.0f64);
    let text = format!(
        "[[lights]]\nposition = [0.0, {big_h}, 0.0]\nemitter_radius = {r}\nshadows = true\n\
         [[objects]]\nmesh = \"cube\"\ntranslation = [-1.0, {h}, 0.0]\nscale = [1.0, 0.001, 1.0]\n\
         [[objects]]\nmesh = \"plane\"\nscale = 3.0\n[render.shadows]\nfilter = \"pcss\"\n"
    );
    let scene = support::scene(&text);
    let rs = rr::ReferenceScene::new(&scene, 8, 8).unwrap().with_shadow_samples(4096);
    let mut worst = 0.0f64;
    for k in -20..=20 {
        let x = k as f64 * 0.01;
        let (v, err) = rs.light_visibility(0, glam::DVec3::new(x, 0.0, 0.0), glam::DVec3::Y, k as u32);
        let expected = 1.0 - disc_beyond(x * (big_h / h - 1.0) / r);
        // The cone of directions a sphere subtends is a disc to O((R/H)²) = 1%.
        assert!((v - expected).abs() <= 0.015 + 3.0 * err, "x = {x}: {v} ± {err} vs {expected}");
        worst = worst.max((v - expected).abs());
    }
    eprintln!("straight-edge penumbra: worst |Δ| {worst:.2e} over 41 points");
    // Well inside the umbra and well outside the penumbra, exactly 0 and 1.
    assert_eq!(rs.light_visibility(0, glam::DVec3::new(-0.5, 0.0, 0.0), glam::DVec3::Y, 1).0, 0.0);
    assert_eq!(rs.light_visibility(0, glam::DVec3::new(0.5, 0.0, 0.0), glam::DVec3::Y, 1).0, 1.0);
}

/// The 10–90% width, in pixels, of the rising edge of `profile` (`kiln bench`'s measure).
fn rise_width(profile: &[f64]) -> f64 {
    kiln::bench::rise_width(profile).expect("the profile rises from below 0.1 to above 0.9")
}

#[test]
fn pcss_follows_the_lights_size_to_the_traced_penumbra_within_a_fifth() {
    // A square sheet (0.6 m) beside a point light of radius 0.15 m, seen from straight above, at
    // two heights: across the shadow of the sheet's right edge the penumbra's full width
    // 2R·h/(H − h) is 0.15 m and 0.45 m. The GPU's visibility is its shadowed over its unshadowed
    // radiance, averaged over 31 rows (the filters' per-pixel rotation is noise); the traced one
    // is the f64 soft shadow at the same floor points, 4096 rays each.
    let (w, h) = (480u32, 240u32);
    let (fov_deg, eye_height) = (50.0f64, 4.0f64);
    for height in [1.0f32, 1.8] {
        let text = format!(
            "[camera]\nposition = [0.0, {eye_height}, 0.0]\ntarget = [0.0, 0.0, 0.0]\nup = [0.0, 0.0, -1.0]\n\
             fov_y_deg = {fov_deg}\nfar = 20.0\n\
             [[lights]]\nposition = [-0.8, 3.0, 0.0]\nintensity = 20.0\nemitter_radius = 0.15\nshadows = true\n\
             [[objects]]\nmesh = \"cube\"\ntranslation = [0.0, {height}, 0.0]\nscale = [0.3, 0.002, 0.3]\n\
             [[objects]]\nmesh = \"plane\"\nscale = 3.0\n\
             [render.shadows]\nfilter = \"pcss\"\nmap_size = 1024\npcf_taps = 64\nblocker_taps = 32\n"
        );
        let scene = support::single_scattering_scene(&text);
        let unlit = support::single_scattering_scene(&text.replace("shadows = true", "shadows = false"));
        let mut r = support::renderer();
        let (gpu, _, _) = support::render(&mut r, &scene, w, h);
        let (lit, _, _) = support::render(&mut r, &unlit, w, h);
        // The floor point under each pixel column of the middle row: the camera looks straight
        // down with −Z up, so screen x is world x.
        let half_width = eye_height * (fov_deg.to_radians() / 2.0).tan() * w as f64 / h as f64;
        let world_x = |px: u32| ((px as f64 + 0.5) / w as f64 * 2.0 - 1.0) * half_width;
        // From beyond the sheet's own image (its edge at x = 0.3 seen from 4 m) to the floor's.
        let columns: Vec<u32> = (0..w)
            .filter(|&px| world_x(px) > 0.3 * eye_height / (eye_height - height as f64) + 0.05 && world_x(px) < 2.9)
            .collect();
        let ours: Vec<f64> = columns
            .iter()
            .map(|&x| {
                let rows = h / 2 - 15..=h / 2 + 15;
                let n = rows.clone().count() as f64;
                rows.map(|y| {
                    let i = (y * w + x) as usize;
                    (gpu.texels[i][0] / lit.texels[i][0]) as f64
                })
                .sum::<f64>()
                    / n
            })
            .collect();
        let rs = rr::ReferenceScene::new(&scene, w, h).unwrap().with_shadow_samples(4096);
        let traced: Vec<f64> = columns
            .iter()
            .map(|&x| rs.light_visibility(0, glam::DVec3::new(world_x(x), 0.0, 0.0), glam::DVec3::Y, x).0)
            .collect();
        // From the middle of the umbra on: where the traced shadow is darkest.
        let start = (0..traced.len()).min_by(|&a, &b| traced[a].total_cmp(&traced[b])).unwrap();
        assert_eq!(traced[start], 0.0, "sheet at {height} m: the profile crosses the umbra");
        let (ours, reference) = (rise_width(&ours[start..]), rise_width(&traced[start..]));
        let ratio = ours / reference;
        eprintln!(
            "sheet at {height} m: 10–90% width {ours:.2} px on the GPU, {reference:.2} px traced: ratio {ratio:.3}"
        );
        assert!((0.8..=1.2).contains(&ratio), "sheet at {height} m: penumbra {ours:.2} px vs {reference:.2} px");
    }
}

#[test]
fn a_light_given_back_the_layers_another_light_used_renders_them_again() {
    let mut r = support::renderer();
    let text = |first: bool| {
        format!(
            "[[lights]]\nposition = [0.8, 3.0, 0.6]\nshadows = {first}\n\
             [[lights]]\nposition = [-0.8, 3.0, 0.6]\nshadows = {}\n\
             [[objects]]\nmesh = \"sphere\"\ntranslation = [0.0, 0.8, 0.0]\nscale = 0.5\n\
             [[objects]]\nmesh = \"plane\"\nscale = 3.0\n[render.shadows]\nmap_size = 64\n",
            !first
        )
    };
    let frame =
        |r: &mut kiln::render::Renderer, first: bool| support::render(r, &support::scene(&text(first)), 32, 24).2;
    assert_eq!(states(&frame(&mut r, true)), ["rendered"]);
    // The second light takes the same six layers, then the first takes them back: its old
    // depths were overwritten, so it renders, though nothing about it changed.
    assert_eq!(states(&frame(&mut r, false)), ["rendered"]);
    assert_eq!(states(&frame(&mut r, true)), ["rendered"]);
    assert_eq!(states(&frame(&mut r, true)), ["reused"]);
}

#[test]
fn the_shadow_visibility_view_shows_the_traced_shadow_and_ignores_unshadowed_lights() {
    let one = sphere_over_plane("position = [0.8, 3.0, 0.6]\nintensity = 20.0", "hard", 1024);
    // A second light without shadows lights the floor too, but must not dilute the view.
    let two = format!("{one}\n[[lights]]\nposition = [-2.0, 2.0, 1.0]\nintensity = 10.0\n");
    let (w, h) = (160, 120);
    let view = support::scene_with(&two, &["render.debug_view=shadow_visibility"]);
    let mut r = support::renderer();
    let (shown, _, _) = support::render(&mut r, &view, w, h);
    let traced = rr::render(&support::single_scattering_scene(&one), w, h, 1).unwrap();
    let unshadowed =
        rr::render(&support::single_scattering_scene(&one.replace("shadows = true", "shadows = false")), w, h, 1)
            .unwrap();
    let reference = shadowed(&traced, &unshadowed);
    let cov = rr::coverage(&view, w, h).unwrap();
    let (mut floor, mut agree, mut dark, mut off_range) = (0, 0, 0, 0);
    for (i, c) in cov.iter().enumerate() {
        if !matches!(c, PixelCoverage::Interior(id) if id.primitive == 1) {
            continue;
        }
        let v = shown.texels[i][0];
        floor += 1;
        off_range += usize::from(!(0.0..=1.0).contains(&v));
        dark += usize::from(v < 0.5);
        agree += usize::from((v < 0.5) == reference[i]);
    }
    eprintln!("{floor} floor px, {dark} shadowed, {agree} agree with the traced shadow");
    assert_eq!(off_range, 0, "visibility lies in [0, 1]");
    assert!(dark > 150, "the sphere's shadow shows: {dark} px");
    assert!(agree as f64 >= 0.99 * floor as f64, "{agree} of {floor} agree");
    // Without a shadowing light every covered pixel is fully visible.
    let none = support::scene_with(&two.replace("shadows = true", ""), &["render.debug_view=shadow_visibility"]);
    let (shown, _, _) = support::render(&mut r, &none, w, h);
    let cov = rr::coverage(&none, w, h).unwrap();
    for (i, c) in cov.iter().enumerate() {
        if matches!(c, PixelCoverage::Interior(_)) {
            assert_eq!(shown.texels[i][0], 1.0, "pixel {i} without a shadowing light");
        }
    }
}

#[test]
fn every_shadow_layer_is_inspectable_and_holds_linear_depth() {
    let text = "[[lights]]\nposition = [0.0, 3.0, 0.0]\nshadows = true\n\
                [[lights]]\nkind = \"directional\"\ndirection = [0.0, -1.0, 0.0]\nshadows = true\n\
                [[objects]]\nmesh = \"plane\"\nscale = 3.0\n\
                [render.shadows]\nmap_size = 64\n";
    let mut r = support::renderer();
    let frame = r.render(&support::scene(text), 32, 32).unwrap();
    let names: Vec<&str> = frame.shadow_maps.iter().map(|t| t.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "shadow_light0_+x",
            "shadow_light0_-x",
            "shadow_light0_+y",
            "shadow_light0_-y",
            "shadow_light0_+z",
            "shadow_light0_-z",
            "shadow_light1"
        ]
    );
    // The point light 3 m over the floor looks straight down through its −y face: the floor's
    // radial distance over the face's depth range, at the face's centre, is 3 m / range.
    let down = r.read_target(frame.target("shadow_light0_-y").unwrap()).unwrap();
    let centre = down.get(32, 32)[0];
    let up = r.read_target(frame.target("shadow_light0_+y").unwrap()).unwrap();
    assert!(up.texels.iter().all(|t| t[0] == 1.0), "nothing casts above the light: the far plane");
    assert!(centre > 0.0 && centre < 1.0, "the floor lies within the range: {centre}");
    // Depth is linear (radial distance), not a projection's z: its square grows linearly in
    // the squared offset s from the face's centre, D² = C·(1 + k²·s), whatever the face's field.
    let squared = |y: u32| {
        let (ox, oy) = (32.5 - 32.0, y as f64 + 0.5 - 32.0);
        (ox * ox + oy * oy, (down.get(32, y)[0] as f64).powi(2))
    };
    let ((s1, d1), (s2, d2), (s3, d3)) = (squared(32), squared(16), squared(4));
    let (slope_near, slope_far) = ((d2 - d1) / (s2 - s1), (d3 - d1) / (s3 - s1));
    assert!(slope_near > 0.0, "depth grows off the axis");
    assert!(
        (slope_near - slope_far).abs() < 2e-3 * slope_far,
        "D² against s bends: slopes {slope_near:.6e} and {slope_far:.6e}"
    );
    // The sun's orthographic layer sees the flat floor at one depth everywhere.
    let sun = r.read_target(frame.target("shadow_light1").unwrap()).unwrap();
    let covered: Vec<f32> = sun.texels.iter().map(|t| t[0]).filter(|d| *d < 1.0).collect();
    assert!(!covered.is_empty());
    let (lo, hi) = covered.iter().fold((f32::MAX, f32::MIN), |(a, b), d| (a.min(*d), b.max(*d)));
    assert!(hi - lo < 1e-5, "a flat floor under a vertical sun: depth {lo}..{hi}");
    // `--buffers` writes every layer, as read back.
    let dir = tempfile::tempdir().unwrap();
    kiln::export::export_frame(&r, &support::scene(text), &frame, dir.path(), true).unwrap();
    for name in names {
        let written = kiln::export::read_exr(&dir.path().join("buffers").join(format!("{name}.exr"))).unwrap();
        let read = r.read_target(frame.target(name).unwrap()).unwrap();
        assert_eq!(written.texels, read.texels, "buffers/{name}.exr");
    }
}

#[test]
fn a_tessellated_sphere_casts_its_polygons_shadow_and_none_on_itself() {
    // The built-in sphere casts from its mesh, whose equator is a regular n-gon inscribed in the
    // exact circle: under a sun straight down it covers (n/2)·sin(2π/n)·R² of the sun's map, an
    // equivalent radius of R·√(n·sin(2π/n)/2π), 1.3% short of R at 16 segments and 0.02% at 128.
    // Counted in the map itself (the hard lookup reads it texel for texel), seen from above.
    for segments in [16u32, 128] {
        let text = format!(
            "[camera]\nposition = [0.0, 4.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\nup = [0.0, 0.0, -1.0]\nfov_y_deg = 24.0\n\
             [[lights]]\nkind = \"directional\"\ndirection = [0.0, -1.0, 0.0]\nshadows = true\n\
             [[objects]]\nmesh = \"sphere\"\ntranslation = [0.0, 0.8, 0.0]\nscale = 0.5\n\
             [[objects]]\nmesh = \"plane\"\nscale = 1.0\n\
             [render]\nsphere_segments = {segments}\ndebug_view = \"shadow_visibility\"\n\
             [render.shadows]\nfilter = \"hard\"\nmap_size = 2048\n"
        );
        let scene = support::scene(&text);
        let mut r = support::renderer();
        let (w, h) = (160u32, 160u32);
        let frame = r.render(&scene, w, h).unwrap();
        let texel_m = frame.report.shadows.as_ref().unwrap().maps[0].texel_m as f64;
        let map = r.read_target(frame.target("shadow_light0").unwrap()).unwrap();
        // The sphere (y 0.3 to 1.3 m) lies nearer the sun than 0.9 of the depth range; the floor
        // (y = 0) at its far end, and beyond the floor the map is clear (1).
        let covered = map.texels.iter().filter(|t| t[0] < 0.9).count();
        let radius = (covered as f64 * texel_m * texel_m / std::f64::consts::PI).sqrt();
        let n = segments as f64;
        let polygon = 0.5 * (n * (std::f64::consts::TAU / n).sin() / std::f64::consts::TAU).sqrt();
        eprintln!(
            "{segments} segments: the map's shadow radius {radius:.5} m, the n-gon's {polygon:.5} m, exact 0.5 m"
        );
        // A texel is 1.0 mm here: the digitised disc's radius is good to a fraction of that.
        assert!((radius - polygon).abs() < 0.5e-3, "{segments} segments: {radius} m vs the n-gon's {polygon} m");
        // The analytic sphere the lighting pass shades lies outside its inscribed mesh, so no
        // point of it that faces the sun is behind the mesh: nothing shadows it.
        let shown = r.read_target(frame.target("scene_hdr").unwrap()).unwrap();
        let cov = rr::coverage(&scene, w, h).unwrap();
        let sphere: Vec<f32> = cov
            .iter()
            .zip(&shown.texels)
            .filter(|(c, _)| matches!(c, PixelCoverage::Interior(id) if id.primitive == 0))
            .map(|(_, t)| t[0])
            .collect();
        assert!(sphere.len() > 2000, "{} sphere px", sphere.len());
        assert!(sphere.iter().all(|v| *v == 1.0), "{segments} segments: the sphere shadows itself");
    }
}

#[test]
fn the_inspector_shows_a_shadow_layer_as_its_depth() {
    use kiln::render::tools::inspect::{Channel, InspectSettings};
    let text = "[[lights]]\nposition = [0.0, 3.0, 0.0]\nshadows = true\n\
                [[objects]]\nmesh = \"plane\"\nscale = 3.0\n[render.shadows]\nmap_size = 64\n";
    let mut r = support::renderer();
    let frame = r.render(&support::scene(text), 32, 32).unwrap();
    let target = frame.target("shadow_light0_-y").unwrap();
    let depth = r.read_target(target).unwrap();
    // Shown as the value over [0, 1], red alone: the picture is the depth to 8 bits.
    let settings =
        InspectSettings { channel: Channel::R, min: 0.0, max: 1.0, srgb_encode: false, ..Default::default() };
    let shown = r.inspected_image(target, &settings).unwrap();
    assert_eq!((shown.width, shown.height), (64, 64));
    let worst = depth.texels.iter().zip(&shown.texels).map(|(d, s)| (d[0] - s[0]).abs()).fold(0.0f32, f32::max);
    assert!(worst <= 1.0 / 255.0, "the inspector's picture is off its depth by {worst}");
    assert!(depth.texels.iter().any(|t| t[0] < 0.9), "the floor shows in the face looking down");
}

#[test]
fn a_renderer_switches_between_shadowed_and_unshadowed_scenes_under_a_map() {
    // Group 2's layout has the shadow bindings or not, and the background pass binds it too:
    // each layout gets its own pipeline, in either order.
    let mut r = support::renderer();
    let text = |shadows: bool| {
        format!(
            "[environment]\nmap = \"builtin:environments/studio.exr\"\nbackground = \"map\"\n\
             [[lights]]\nposition = [0.8, 3.0, 0.6]\nshadows = {shadows}\n\
             [[objects]]\nmesh = \"sphere\"\ntranslation = [0.0, 0.8, 0.0]\nscale = 0.5\n\
             [[objects]]\nmesh = \"plane\"\nscale = 3.0\n[render.shadows]\nmap_size = 64\n"
        )
    };
    for shadows in [true, false, true] {
        let (_, _, report) = support::render(&mut r, &support::scene(&text(shadows)), 32, 24);
        assert_eq!(report.shadows.is_some(), shadows);
        assert!(report.passes.iter().any(|p| p.name == "background" && p.enabled), "the map background draws");
    }
}
