//! Every `#[repr(C)]` mirror of a WGSL struct has the size and field offsets naga computes for it.

use std::mem::{offset_of, size_of};

use kiln::render::brdf_probe::{ProbeInput, ProbeOutput};
use kiln::render::passes::pbr_forward::gpu_data as fwd;
use kiln::render::passes::tonemap::gpu_data as tm;
use kiln::shaders::ShaderLibrary;

/// (size, [(member name, offset)]) of the WGSL struct `name` in `shader`.
fn wgsl_layout(shader: &str, name: &str) -> (u32, Vec<(String, u32)>) {
    let lib = ShaderLibrary::with_root(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders"));
    let s = lib.load(shader, &[]).unwrap();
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

#[test]
fn pbr_forward_uniforms_match_wgsl() {
    let frame = wgsl_layout("pbr_forward.wgsl", "FrameUniforms");
    assert_eq!(frame.0 as usize, size_of::<fwd::FrameUniforms>());
    assert_eq!(offset(&frame, "camera_position"), offset_of!(fwd::FrameUniforms, camera_position));
    assert_eq!(offset(&frame, "exposure"), offset_of!(fwd::FrameUniforms, exposure));
    assert_eq!(offset(&frame, "light_count"), offset_of!(fwd::FrameUniforms, light_count));
    assert_eq!(offset(&frame, "output_max"), offset_of!(fwd::FrameUniforms, output_max));
    assert_eq!(offset(&frame, "lights"), offset_of!(fwd::FrameUniforms, lights));
    let light = wgsl_layout("pbr_forward.wgsl", "PointLight");
    assert_eq!(light.0 as usize, size_of::<fwd::PointLight>());
    assert_eq!(offset(&light, "intensity"), offset_of!(fwd::PointLight, intensity));

    let object = wgsl_layout("pbr_forward.wgsl", "ObjectUniforms");
    assert_eq!(object.0 as usize, size_of::<fwd::ObjectUniforms>());
    for (wgsl, rust) in [
        ("normal_from_local", offset_of!(fwd::ObjectUniforms, normal_from_local)),
        ("albedo", offset_of!(fwd::ObjectUniforms, albedo)),
        ("roughness", offset_of!(fwd::ObjectUniforms, roughness)),
        ("emissive", offset_of!(fwd::ObjectUniforms, emissive)),
        ("metallic", offset_of!(fwd::ObjectUniforms, metallic)),
        ("normal_scale", offset_of!(fwd::ObjectUniforms, normal_scale)),
        ("uv_scale", offset_of!(fwd::ObjectUniforms, uv_scale)),
        ("winding", offset_of!(fwd::ObjectUniforms, winding)),
        ("alpha", offset_of!(fwd::ObjectUniforms, alpha)),
        ("alpha_cutoff", offset_of!(fwd::ObjectUniforms, alpha_cutoff)),
        ("occlusion_strength", offset_of!(fwd::ObjectUniforms, occlusion_strength)),
        ("uv_offset", offset_of!(fwd::ObjectUniforms, uv_offset)),
        ("uv_rotation", offset_of!(fwd::ObjectUniforms, uv_rotation)),
        ("roughness_channel", offset_of!(fwd::ObjectUniforms, roughness_channel)),
        ("metallic_channel", offset_of!(fwd::ObjectUniforms, metallic_channel)),
        ("occlusion_channel", offset_of!(fwd::ObjectUniforms, occlusion_channel)),
    ] {
        assert_eq!(offset(&object, wgsl), rust, "ObjectUniforms.{wgsl}");
    }
}

#[test]
fn tonemap_uniforms_match_wgsl() {
    let t = wgsl_layout("tonemap.wgsl", "TonemapUniforms");
    assert_eq!(t.0 as usize, size_of::<tm::TonemapUniforms>());
    assert_eq!(offset(&t, "hdr"), offset_of!(tm::TonemapUniforms, hdr));
}

#[test]
fn brdf_probe_records_match_wgsl() {
    let i = wgsl_layout("brdf_probe.wgsl", "ProbeInput");
    assert_eq!(i.0 as usize, size_of::<ProbeInput>());
    assert_eq!(offset(&i, "light_intensity"), offset_of!(ProbeInput, light_intensity));
    let o = wgsl_layout("brdf_probe.wgsl", "ProbeOutput");
    assert_eq!(o.0 as usize, size_of::<ProbeOutput>());
    assert_eq!(offset(&o, "light"), offset_of!(ProbeOutput, light));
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
fn inspect_uniforms_match_wgsl() {
    use kiln::render::passes::inspect::gpu_data::InspectUniforms;
    let t = wgsl_layout("inspect.wgsl", "InspectUniforms");
    assert_eq!(t.0 as usize, size_of::<InspectUniforms>());
    for (wgsl, rust) in [
        ("flags", offset_of!(InspectUniforms, flags)),
        ("range_min", offset_of!(InspectUniforms, range_min)),
        ("range_max", offset_of!(InspectUniforms, range_max)),
        ("nan_color", offset_of!(InspectUniforms, nan_color)),
        ("pos_inf_color", offset_of!(InspectUniforms, pos_inf_color)),
        ("neg_inf_color", offset_of!(InspectUniforms, neg_inf_color)),
    ] {
        assert_eq!(offset(&t, wgsl), rust, "InspectUniforms.{wgsl}");
    }
}
