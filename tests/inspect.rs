//! The buffer inspector's pass: non-finite texels get their own colours, a value range is remapped
//! to [0, 1], and one channel can be shown alone.

mod support;

use kiln::render::pipelines::PipelineCache;
use kiln::render::readback::read_texture;
use kiln::render::tools::inspect::{
    Channel, InspectPass, InspectSettings, Mapping, NAN_COLOR, NEG_INF_COLOR, POS_INF_COLOR,
};

/// A 1-row Rgba32Float texture holding `texels`.
fn source(texels: &[[f32; 4]]) -> wgpu::Texture {
    let ctx = support::gpu();
    let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("inspect test source"),
        size: wgpu::Extent3d { width: texels.len() as u32, height: 1, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba32Float,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    ctx.queue.write_texture(
        texture.as_image_copy(),
        bytemuck::cast_slice(texels),
        wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(16 * texels.len() as u32), rows_per_image: None },
        texture.size(),
    );
    texture
}

/// The inspector's output for `texels`, as bytes 0..=255 per channel.
fn inspect(texels: &[[f32; 4]], settings: InspectSettings) -> Vec<[u8; 4]> {
    let ctx = support::gpu();
    let pipelines = PipelineCache::new();
    let mut pass = InspectPass::new(&ctx.device, &support::shaders(), &pipelines).expect("inspect pass");
    let out = pass.run(&ctx, &pipelines, &source(texels), 0, 0, &settings).expect("inspect pipeline");
    assert_eq!(out.format(), wgpu::TextureFormat::Rgba8Unorm);
    read_texture(&ctx, &out).unwrap().texels.iter().map(|t| t.map(|c| (c * 255.0).round() as u8)).collect()
}

fn bytes(c: [f32; 4]) -> [u8; 4] {
    c.map(|v| (v * 255.0).round() as u8)
}

const LINEAR: InspectSettings = InspectSettings {
    channel: Channel::Rgb,
    min: 0.0,
    max: 1.0,
    srgb_encode: false,
    highlight_nonfinite: true,
    mapping: Mapping::Range,
    ev: 0.0,
    log_min: -12.0,
    log_max: 8.0,
};

#[test]
fn nan_and_infinite_texels_are_painted_in_distinct_colours() {
    let texels = [
        [f32::NAN, 0.2, 0.2, 1.0],
        [0.2, f32::INFINITY, 0.2, 1.0],
        [0.2, 0.2, f32::NEG_INFINITY, 1.0],
        [0.2, 0.2, 0.2, f32::NAN],
        [f32::INFINITY, f32::NAN, 0.2, 1.0],
        [0.2, 0.2, 0.2, 1.0],
    ];
    let out = inspect(&texels, LINEAR);
    assert_eq!(out[0], bytes(NAN_COLOR), "NaN in red");
    assert_eq!(out[1], bytes(POS_INF_COLOR), "+Inf in green");
    assert_eq!(out[2], bytes(NEG_INF_COLOR), "-Inf in blue");
    assert_eq!(out[3], bytes(NAN_COLOR), "NaN in alpha is flagged too, whatever the channel shown");
    assert_eq!(out[4], bytes(NAN_COLOR), "NaN wins over Inf");
    assert_eq!(out[5], [51, 51, 51, 255], "a finite texel is shown as its value");
    let colours = [NAN_COLOR, POS_INF_COLOR, NEG_INF_COLOR].map(bytes);
    assert!(colours[0] != colours[1] && colours[1] != colours[2] && colours[0] != colours[2]);
}

#[test]
fn highlighting_off_shows_no_highlight_colour_for_infinities() {
    let out = inspect(
        &[[f32::INFINITY, 0.0, 0.0, 1.0], [f32::NEG_INFINITY, 0.0, 0.0, 1.0]],
        InspectSettings { highlight_nonfinite: false, ..LINEAR },
    );
    // Clamped like any other value: +Inf is full red, -Inf black.
    assert_eq!(out[0], [255, 0, 0, 255]);
    assert_eq!(out[1], [0, 0, 0, 255]);
}

#[test]
fn remap_maps_min_to_black_and_max_to_white() {
    let (min, max) = (2.0, 6.0);
    let values = [min, max, 4.0, 3.0, -10.0, 100.0];
    let texels: Vec<[f32; 4]> = values.iter().map(|&v| [v, v, v, 1.0]).collect();
    let out = inspect(&texels, InspectSettings { min, max, ..LINEAR });
    let grey: Vec<u8> = out.iter().map(|t| t[0]).collect();
    assert_eq!(grey[0], 0, "min is black");
    assert_eq!(grey[1], 255, "max is white");
    assert!((grey[2] as i32 - 128).abs() <= 1, "the middle of the range is mid grey, got {}", grey[2]);
    assert!((grey[3] as i32 - 64).abs() <= 1, "a quarter of the range, got {}", grey[3]);
    assert_eq!(grey[4], 0, "below min clamps to black");
    assert_eq!(grey[5], 255, "above max clamps to white");
    // An inverted range inverts the ramp.
    let inverted = inspect(&texels, InspectSettings { min: max, max: min, ..LINEAR });
    assert_eq!(inverted[0][0], 255);
    assert_eq!(inverted[1][0], 0);
}

#[test]
fn an_empty_range_does_not_produce_nan() {
    let out = inspect(&[[1.0, 1.0, 1.0, 1.0], [2.0, 2.0, 2.0, 1.0]], InspectSettings { min: 1.0, max: 1.0, ..LINEAR });
    assert_eq!(out[0], [0, 0, 0, 255]);
    assert_eq!(out[1], [255, 255, 255, 255]);
}

#[test]
fn channel_isolation_shows_the_chosen_channel_in_grey() {
    let t = [[0.25, 0.5, 0.75, 0.125]];
    let grey = |v: f32| {
        let b = (v * 255.0).round() as u8;
        [b, b, b, 255]
    };
    let luminance = 0.2126 * 0.25 + 0.7152 * 0.5 + 0.0722 * 0.75;
    for (channel, expected) in [
        (Channel::Rgb, [64, 128, 191, 255]),
        (Channel::R, grey(0.25)),
        (Channel::G, grey(0.5)),
        (Channel::B, grey(0.75)),
        (Channel::A, grey(0.125)),
        (Channel::Luminance, grey(luminance)),
    ] {
        let out = inspect(&t, InspectSettings { channel, ..LINEAR })[0];
        for c in 0..4 {
            assert!((out[c] as i32 - expected[c] as i32).abs() <= 1, "{channel:?}: got {out:?}, expected {expected:?}");
        }
    }
}

#[test]
fn srgb_encoding_shows_linear_values_as_the_display_would() {
    let out = inspect(&[[0.5, 0.0, 1.0, 1.0]], InspectSettings { srgb_encode: true, ..LINEAR })[0];
    // sRGB(0.5) = 1.055 · 0.5^(1/2.4) − 0.055 = 0.7354 → 188.
    assert!((out[0] as i32 - 188).abs() <= 1, "got {out:?}");
    assert_eq!(out[1], 0);
    assert_eq!(out[2], 255);
}

#[test]
fn the_renderer_inspects_a_frame_target_and_refuses_a_depth_buffer() {
    let mut r = support::renderer();
    let scene = support::scene("[[objects]]\nmesh = \"sphere\"\n");
    r.inject_after_lighting(vec![([5, 7], [f32::NAN, 1.0, 1.0, 1.0]), ([9, 2], [f32::INFINITY, 1.0, 1.0, 1.0])]);
    let frame = r.render(&scene, 32, 24).unwrap();
    let hdr = frame.target("scene_hdr").unwrap();
    let view = r.inspect(hdr, &InspectSettings::default()).unwrap();
    assert_eq!((view.width(), view.height()), (32, 24));
    let img = read_texture(&support::gpu(), &view).unwrap();
    let px = |x: u32, y: u32| bytes(img.get(x, y));
    assert_eq!(px(5, 7), bytes(NAN_COLOR));
    assert_eq!(px(9, 2), bytes(POS_INF_COLOR));
    let flagged = img.texels.iter().filter(|t| bytes(**t) == bytes(NAN_COLOR)).count();
    assert_eq!(flagged, 1, "only the injected texel is NaN");
    let depth = frame.target("depth").unwrap();
    let err = r.inspect(depth, &InspectSettings::default()).unwrap_err();
    assert!(err.to_string().contains("depth"), "{err}");
}

#[test]
fn the_inspector_shows_every_face_and_level_of_the_baked_environment() {
    let mut r = support::renderer();
    let scene = support::scene(
        "[environment]\nmap = \"builtin:environments/park.exr\"\n[render]\nenvironment_size = 32\n[[objects]]\nmesh = \"sphere\"\n",
    );
    let frame = r.render(&scene, 16, 16).unwrap();
    // 32, 16 and 8 texels: three specular levels of six faces, the source's level 0, the table.
    let names: Vec<&str> = frame.environment.iter().map(|t| t.name.as_str()).collect();
    assert_eq!(names.len(), 1 + 6 + 3 * 6, "{names:?}");
    let level = frame.target("environment_specular_l2_-z").expect("the roughest level's −Z face");
    let view = r.inspect(level, &InspectSettings::default()).unwrap();
    assert_eq!((view.width(), view.height()), (8, 8));
    let img = r.read_target(level).unwrap();
    assert_eq!((img.width, img.height), (8, 8));
    assert!(img.texels.iter().all(|t| t[..3].iter().all(|c| c.is_finite() && *c >= 0.0)));
    // The faces differ: the park's sky (+Y) is brighter than its ground (−Y).
    let mean = |name: &str| {
        let img = r.read_target(frame.target(name).unwrap()).unwrap();
        img.texels.iter().map(|t| t[1] as f64).sum::<f64>() / img.texels.len() as f64
    };
    assert!(mean("environment_source_l0_+y") > mean("environment_source_l0_-y"));
    let dfg = r.read_target(frame.target("dfg").unwrap()).unwrap();
    assert_eq!((dfg.width, dfg.height), (64, 64));
}

#[test]
fn exposure_mapping_multiplies_by_two_to_the_ev_and_clamps() {
    // An HDR target of 0.125, 0.25 and 983: at +2 EV, 0.5, 1 and clamped white.
    let texels = [[0.125, 0.125, 0.125, 1.0], [0.25, 0.25, 0.25, 1.0], [983.0, 983.0, 983.0, 1.0]];
    let out = inspect(&texels, InspectSettings { mapping: Mapping::Exposure, ev: 2.0, ..LINEAR });
    assert_eq!(out[0][0], 128);
    assert_eq!(out[1][0], 255);
    assert_eq!(out[2][0], 255);
}

#[test]
fn log2_mapping_spans_its_stops_and_shows_black_for_zero() {
    // −12 … 8 stops: 2^-2 is halfway, 2^8 white, 0 and negative values black.
    let texels = [[0.25, 0.25, 0.25, 1.0], [256.0, 256.0, 256.0, 1.0], [0.0; 4], [-1.0, -1.0, -1.0, 1.0]];
    // sRGB encoding is asked for and not applied: the logarithm is already perceptual.
    let out = inspect(&texels, InspectSettings { mapping: Mapping::Log2, srgb_encode: true, ..LINEAR });
    assert_eq!(out[0][0], 128, "{:?}", out[0]);
    assert_eq!(out[1][0], 255);
    assert_eq!(out[2][0], 0);
    assert_eq!(out[3][0], 0);
}
