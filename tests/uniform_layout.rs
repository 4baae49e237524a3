//! Every `#[repr(C)]` mirror of a WGSL struct has the size and field offsets naga computes for it.

use std::mem::{offset_of, size_of};

use kiln::render::brdf_probe::{ProbeInput, ProbeOutput};
use kiln::render::scene_gpu::gpu_data as fwd;
use kiln::shaders::ShaderLibrary;

/// (size, [(member name, offset)]) of the WGSL struct `name` in `shader`.
fn wgsl_layout(shader: &str, name: &str) -> (u32, Vec<(String, u32)>) {
    wgsl_layout_with(shader, &[], name)
}

fn wgsl_layout_with(shader: &str, defines: &[&str], name: &str) -> (u32, Vec<(String, u32)>) {
    let lib = ShaderLibrary::with_root(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders"));
    let s = lib.load(shader, defines).unwrap();
    for (_, ty) in s.module.types.iter() {
        if ty.name.as_deref() == Some(name) {
            if let naga::TypeInner::Struct { members, span } = &ty.inner {
                return (*span, members.iter().map(|m| (m.name.clone().unwrap_or_default(), m.offset)).collect());
            }
        }
    }
    panic!("{shader} has no struct {name}");
}

fn offset(layout: &(u32, Vec<(String, u32)>), member: &str) -> usize {
    layout.1.iter().find(|(n, _)| n == member).unwrap_or_else(|| panic!("no member {member}")).1 as usize
}

/// Asserts that the Rust struct `$ty` has the WGSL struct's size and, for every WGSL member
/// that is not padding, the same offset; and that the listed fields are exactly those members,
/// so a member added on one side only fails here.
macro_rules! assert_layout {
    ($shader:expr, $defines:expr, $ty:ty, [$($field:ident),+ $(,)?]) => {{
        let name = stringify!($ty).rsplit("::").next().unwrap();
        let wgsl = wgsl_layout_with($shader, $defines, name);
        assert_eq!(wgsl.0 as usize, size_of::<$ty>(), "size of {name}");
        let listed = [$((stringify!($field), offset_of!($ty, $field))),+];
        for (field, rust) in listed {
            assert_eq!(offset(&wgsl, field), rust, "{name}.{field}");
        }
        let members: Vec<&str> =
            wgsl.1.iter().map(|(n, _)| n.as_str()).filter(|n| !n.starts_with("_pad")).collect();
        let names: Vec<&str> = listed.iter().map(|(n, _)| *n).collect();
        assert_eq!(members, names, "{name}: every WGSL member is checked");
    }};
}

#[test]
fn scene_uniforms_match_wgsl() {
    assert_layout!(
        "pbr_forward.wgsl",
        &[],
        fwd::FrameUniforms,
        [
            clip_from_world,
            camera_position,
            exposure,
            ambient,
            light_count,
            output_max,
            environment_intensity,
            specular_max_lod,
            background_lod,
            lights,
            world_from_clip,
            environment_sh,
            environment_rotation,
            dfg_size,
            time,
        ]
    );
    assert_layout!(
        "pbr_forward.wgsl",
        &[],
        fwd::Light,
        [
            position,
            range,
            intensity,
            kind,
            direction,
            cone_scale,
            cone_outer_versine,
            shadow_layer,
            light_size,
            range_window
        ]
    );
    assert_eq!(size_of::<fwd::Light>(), 64, "the light record docs/lights_and_shadows.md describes");
    assert_layout!(
        "pbr_forward.wgsl",
        &[],
        fwd::ObjectUniforms,
        [
            world_from_local,
            normal_from_local,
            albedo,
            roughness,
            emissive,
            metallic,
            normal_scale,
            emitter,
            uv_scale,
            winding,
            alpha,
            alpha_cutoff,
            occlusion_strength,
            uv_offset,
            uv_rotation,
            roughness_channel,
            metallic_channel,
            occlusion_channel,
            local_from_world,
            analytic_sphere,
        ]
    );
}

#[test]
fn post_uniforms_match_wgsl() {
    use kiln::render::passes::bloom::gpu_data::BloomStepUniforms;
    use kiln::render::passes::composite::gpu_data::CompositeUniforms;
    use kiln::render::passes::shafts::gpu_data::{ShaftLight, ShaftsUniforms};
    assert_layout!(
        "bloom.wgsl",
        &[],
        BloomStepUniforms,
        [source_texel, direction, threshold, knee, factor, karis, radius]
    );
    assert_layout!("composite.wgsl", &[], CompositeUniforms, [bloom_intensity, shafts_intensity]);
    use kiln::render::passes::depth_resolve::gpu_data::DepthParams;
    assert_layout!("depth_resolve.wgsl", &[], DepthParams, [near, far]);
    use kiln::render::passes::user_post::PostFrame;
    assert_layout!("user_post.wgsl", &[], PostFrame, [size, inv_size, time, exposure, output_max]);
    assert_layout!("shafts.wgsl", &[], ShaftLight, [uv, fade, color]);
    assert_layout!(
        "shafts.wgsl",
        &[],
        ShaftsUniforms,
        [samples, light_count, jitter, density, weight, decay, exposure, lights]
    );
    assert_eq!(wgsl_u32("shafts.wgsl", "MAX_SHAFT_LIGHTS"), kiln::render::passes::shafts::MAX_SHAFT_LIGHTS as u32);
    assert_eq!(wgsl_u32("pbr_forward.wgsl", "MAX_LIGHTS"), kiln::render::scene_gpu::MAX_LIGHTS as u32);
}

#[test]
fn shadow_uniforms_match_wgsl() {
    use kiln::render::shadows::{LayerUniforms, MAX_SHADOW_LAYERS, ShadowLayer, ShadowUniforms};
    assert_layout!("pbr_forward.wgsl", &["SHADOWS"], ShadowLayer, [clip_from_world, origin, axis, texel]);
    assert_layout!(
        "pbr_forward.wgsl",
        &["SHADOWS"],
        ShadowUniforms,
        [layers, map_size, depth_bias, normal_bias, pcf_radius, filter_kind, pcf_taps, blocker_taps]
    );
    assert_layout!("shadows.wgsl", &[], LayerUniforms, [clip_from_world, origin, axis]);
    let lib = ShaderLibrary::with_root(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders"));
    let s = lib.load("pbr_forward.wgsl", &["SHADOWS"]).unwrap();
    let (_, c) = s.module.constants.iter().find(|(_, c)| c.name.as_deref() == Some("MAX_SHADOW_LAYERS")).unwrap();
    assert!(
        matches!(s.module.global_expressions[c.init], naga::Expression::Literal(naga::Literal::U32(n)) if n as usize == MAX_SHADOW_LAYERS)
    );
}

#[test]
fn environment_uniforms_match_wgsl() {
    use kiln::render::environment::{BakeParams, DfgParams};
    assert_layout!(
        "environment.wgsl",
        &[],
        BakeParams,
        [face, samples, size, roughness, source_texel_solid_angle, source_max_lod, source_lod]
    );
    assert_layout!("dfg.wgsl", &[], DfgParams, [size, samples]);
}

/// The value of the WGSL `const NAME: u32` in `shader` (composed with its imports).
fn wgsl_u32(shader: &str, name: &str) -> u32 {
    let lib = ShaderLibrary::with_root(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders"));
    let s = lib.load(shader, &[]).unwrap();
    let m = &s.module;
    let (_, c) = m
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("{shader} has no constant {name}"));
    match m.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::U32(v)) => v,
        ref e => panic!("{name} is not a u32 literal: {e:?}"),
    }
}

/// Every `const <PREFIX>…: u32` of `shader`.
fn wgsl_constants_with_prefix(shader: &str, prefix: &str) -> Vec<String> {
    let lib = ShaderLibrary::with_root(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders"));
    let s = lib.load(shader, &[]).unwrap();
    let mut names: Vec<String> =
        s.module.constants.iter().filter_map(|(_, c)| c.name.clone()).filter(|n| n.starts_with(prefix)).collect();
    names.sort();
    names
}

/// `PREFIX_` + the scene-format name of `value` in upper case: `aces_hill` → `TONEMAP_ACES_HILL`.
fn constant_name<T: serde::Serialize>(prefix: &str, value: T) -> String {
    let name = serde_json::to_value(value).unwrap();
    format!("{prefix}{}", name.as_str().unwrap().to_ascii_uppercase())
}

/// The WGSL id constants of `shader` named `PREFIX<NAME>` are exactly the variants of `all`, each
/// equal to the variant's `shader_id()`.
fn assert_ids<T: serde::Serialize + Copy>(shader: &str, prefix: &str, all: &[T], id: impl Fn(T) -> u32) {
    let mut expected = Vec::new();
    for &v in all {
        let name = constant_name(prefix, v);
        assert_eq!(wgsl_u32(shader, &name), id(v), "{shader}: {name}");
        expected.push(name);
    }
    expected.sort();
    assert_eq!(
        wgsl_constants_with_prefix(shader, prefix),
        expected,
        "{shader}: no {prefix}* constant without a variant"
    );
}

#[test]
fn shader_id_constants_match_rust() {
    use kiln::render::tools::inspect::Channel;
    use kiln::settings::{BrdfModel, Tonemapper};
    assert_ids("tonemap.wgsl", "TONEMAP_", &Tonemapper::ALL, Tonemapper::shader_id);
    assert_ids("pbr_forward.wgsl", "BRDF_", &BrdfModel::ALL, BrdfModel::shader_id);
    use kiln::scene::{LightKind, RangeWindow};
    assert_ids("pbr_forward.wgsl", "LIGHT_", &LightKind::ALL, LightKind::shader_id);
    assert_ids("pbr_forward.wgsl", "RANGE_WINDOW_", &[RangeWindow::Smooth, RangeWindow::Gltf], RangeWindow::shader_id);
    use kiln::settings::ShadowFilter;
    let with_shadows = |name: &str| {
        let lib = ShaderLibrary::with_root(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders"));
        let s = lib.load("pbr_forward.wgsl", &["SHADOWS"]).unwrap();
        let (_, c) = s.module.constants.iter().find(|(_, c)| c.name.as_deref() == Some(name)).unwrap();
        match s.module.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::U32(v)) => v,
            ref e => panic!("{name}: {e:?}"),
        }
    };
    for f in ShadowFilter::ALL {
        assert_eq!(with_shadows(&constant_name("SHADOW_FILTER_", f)), f.shader_id(), "{f:?}");
    }
    assert_ids("inspect.wgsl", "CHANNEL_", &Channel::ALL, Channel::shader_id);
    use kiln::render::tools::inspect::Mapping;
    for (m, name) in
        [(Mapping::Range, "MAPPING_RANGE"), (Mapping::Exposure, "MAPPING_EXPOSURE"), (Mapping::Log2, "MAPPING_LOG2")]
    {
        assert_eq!(wgsl_u32("inspect.wgsl", name), m.shader_id(), "{name}");
    }
    assert_eq!(wgsl_constants_with_prefix("inspect.wgsl", "MAPPING_").len(), Mapping::ALL.len());
    use kiln::settings::{DebugEncoding, DebugView};
    assert_ids("debug_view.wgsl", "DEBUG_VIEW_", &DebugView::ALL, DebugView::shader_id);
    // The tone map's DISPLAY override, one value per encoding of a debug view.
    use kiln::render::passes::tonemap::TonemapKey;
    for (encoding, name) in [
        (DebugEncoding::Radiance, "DISPLAY_TONEMAPPED"),
        (DebugEncoding::LinearColor, "DISPLAY_LINEAR_COLOR"),
        (DebugEncoding::Data, "DISPLAY_DATA"),
    ] {
        let key = TonemapKey { tonemapper: Tonemapper::Aces, hdr: true, display: encoding };
        let display = key.constants().iter().find(|(n, _)| *n == "DISPLAY").unwrap().1;
        assert_eq!(display, wgsl_u32("tonemap.wgsl", name) as f64, "{encoding:?}");
    }
    use kiln::render::tools::inspect::gpu_data::{FLAG_HIGHLIGHT_NONFINITE, FLAG_SRGB_ENCODE};
    assert_eq!(wgsl_u32("inspect.wgsl", "FLAG_SRGB_ENCODE"), FLAG_SRGB_ENCODE);
    assert_eq!(wgsl_u32("inspect.wgsl", "FLAG_HIGHLIGHT_NONFINITE"), FLAG_HIGHLIGHT_NONFINITE);
}

#[test]
fn a_renamed_id_constant_is_caught() {
    // The check above must be able to fail: a tone mapper whose WGSL constant is missing.
    let missing = std::panic::catch_unwind(|| wgsl_u32("tonemap.wgsl", "TONEMAP_NOT_A_MAPPER"));
    assert!(missing.is_err());
    assert_eq!(constant_name("TONEMAP_", kiln::settings::Tonemapper::AcesHill), "TONEMAP_ACES_HILL");
}

#[test]
fn brdf_probe_records_match_wgsl() {
    let i = wgsl_layout("brdf_probe.wgsl", "ProbeInput");
    assert_eq!(i.0 as usize, size_of::<ProbeInput>());
    assert_eq!(offset(&i, "light"), offset_of!(ProbeInput, light));
    let o = wgsl_layout("brdf_probe.wgsl", "ProbeOutput");
    assert_eq!(o.0 as usize, size_of::<ProbeOutput>());
    assert_eq!(offset(&o, "light"), offset_of!(ProbeOutput, light));
    assert_eq!(offset(&o, "incident"), offset_of!(ProbeOutput, incident));
}

#[test]
fn vertex_layout_matches_the_pipeline() {
    // vertex_attr_array! in pbr_forward.rs packs locations 0..4 as 3, 3, 4, 2 and 4 floats.
    assert_eq!(size_of::<kiln::mesh::Vertex>(), 64);
    assert_eq!(offset_of!(kiln::mesh::Vertex, tangent), 24);
    assert_eq!(offset_of!(kiln::mesh::Vertex, uv), 40);
    assert_eq!(offset_of!(kiln::mesh::Vertex, color), 48);
}

#[test]
fn depth_layer_uniforms_match_wgsl() {
    use kiln::render::tools::depth_layer::DepthLayerUniforms;
    let t = wgsl_layout("depth_layer.wgsl", "DepthLayerUniforms");
    assert_eq!(t.0 as usize, size_of::<DepthLayerUniforms>());
    assert_eq!(offset(&t, "layer"), offset_of!(DepthLayerUniforms, layer));
}

#[test]
fn inspect_uniforms_match_wgsl() {
    use kiln::render::tools::inspect::gpu_data::InspectUniforms;
    let t = wgsl_layout("inspect.wgsl", "InspectUniforms");
    assert_eq!(t.0 as usize, size_of::<InspectUniforms>());
    for (wgsl, rust) in [
        ("flags", offset_of!(InspectUniforms, flags)),
        ("range_min", offset_of!(InspectUniforms, range_min)),
        ("range_max", offset_of!(InspectUniforms, range_max)),
        ("mapping", offset_of!(InspectUniforms, mapping)),
        ("exposure", offset_of!(InspectUniforms, exposure)),
        ("log_min", offset_of!(InspectUniforms, log_min)),
        ("log_max", offset_of!(InspectUniforms, log_max)),
        ("nan_color", offset_of!(InspectUniforms, nan_color)),
        ("pos_inf_color", offset_of!(InspectUniforms, pos_inf_color)),
        ("neg_inf_color", offset_of!(InspectUniforms, neg_inf_color)),
    ] {
        assert_eq!(offset(&t, wgsl), rust, "InspectUniforms.{wgsl}");
    }
}
