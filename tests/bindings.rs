//! The binding plan's worst case on a real device: every map of the material extensions to come
//! on one material, a shadowing light of each kind and the sampled environment, planned for this
//! adapter's limits (as Kiln requests them), built into a pipeline, bound with real textures and
//! drawn, all without a validation error; and the same at the downlevel limits every adapter has,
//! where the maps are packed into an array and the shadow cubes, without cube-map arrays, are a
//! 2-D depth array, as `docs/bindings.md` states.

mod support;

use kiln::render::GpuContext;
use kiln::render::bindings::{BindingError, BindingLimits, Bound, StagePlan, TextureKind, plan_stage, worst_case};

const SIZE: u32 = 8;

/// The limits of the test device, as Kiln requests them.
fn limits_here(ctx: &GpuContext) -> BindingLimits {
    BindingLimits::of(&ctx.device.limits(), ctx.adapter.get_downlevel_capabilities().flags)
}

#[test]
fn the_worst_case_with_maps_of_one_size_binds_and_draws_on_this_adapter_and_packed_at_the_downlevel_limits() {
    let ctx = support::gpu();
    let needs = worst_case(|_| (SIZE, SIZE));
    let limits = limits_here(&ctx);
    let plan = plan_stage(&needs, limits).unwrap_or_else(|e| panic!("{e} (limits {limits:?})"));
    bind_and_draw(&ctx, &plan);
    // At the limits every adapter has: the sixteen maps in one array, shadow cubes as layers.
    let downlevel = limits.min(BindingLimits::DOWNLEVEL);
    let packed = plan_stage(&needs, downlevel).unwrap_or_else(|e| panic!("{e} (limits {downlevel:?})"));
    assert_eq!(packed.texture_count(), 11, "{:?}", packed.groups);
    assert!(packed.places["thickness_map"].layer.is_some(), "packed");
    bind_and_draw(&ctx, &packed);
}

#[test]
fn the_worst_case_with_maps_of_every_size_binds_and_draws_where_the_adapter_has_the_textures_and_is_refused_by_name_where_not()
 {
    let ctx = support::gpu();
    let limits = limits_here(&ctx);
    let needs = worst_case(|i| (SIZE + i as u32, SIZE));
    let textures: u32 = needs.iter().map(|g| g.textures.len() as u32).sum();
    match plan_stage(&needs, limits) {
        Ok(plan) => {
            assert!(textures <= limits.sampled_textures, "{textures} textures planned within {limits:?}");
            assert_eq!(plan.texture_count() as u32, textures, "nothing needed packing");
            bind_and_draw(&ctx, &plan);
        }
        Err(e) => {
            assert!(textures > limits.sampled_textures, "refused within the limits: {e}");
            let expected = format!("reads {textures} textures in one stage");
            assert!(matches!(e, BindingError::TooManyTextures { .. }) && e.to_string().contains(&expected), "{e}");
        }
    }
}

/// Builds `plan` into a pipeline that reads every texture, binds real resources and draws,
/// all inside one validation scope that must stay empty.
fn bind_and_draw(ctx: &GpuContext, plan: &StagePlan) {
    let device = &ctx.device;

    // The fragment shader reads every texture the plan bound.
    let mut reads = String::new();
    for (map, _) in &plan.places {
        let texture = plan.texture_name(map).unwrap();
        let sampler = plan.sampler_name(map).unwrap();
        let kind = plan
            .groups
            .iter()
            .flat_map(|(_, b)| b)
            .find_map(|b| match &b.bound {
                Bound::Texture { name, kind, .. } if name == texture => Some(*kind),
                _ => None,
            })
            .unwrap();
        reads.push_str(&match kind {
            TextureKind::Depth2dArray => format!("c.x += textureSampleCompare({texture}, {sampler}, uv, 0, 0.5);\n"),
            TextureKind::DepthCubeArray => {
                format!("c.x += textureSampleCompare({texture}, {sampler}, vec3f(uv, 1.0), 0, 0.5);\n")
            }
            TextureKind::Cube => format!("c += sample_{map}(vec3f(uv, 1.0));\n"),
            _ => format!("c += sample_{map}(uv);\n"),
        });
    }
    let source = format!(
        "struct Block {{ v: vec4f }}\n\
         @group(0) @binding(0) var<uniform> frame: Block;\n\
         @group(1) @binding(0) var<uniform> object: Block;\n\
         @group(1) @binding(1) var<uniform> params: Block;\n\
         {}\n\
         @vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4f {{\n\
             let p = vec2f(f32((i << 1u) & 2u), f32(i & 2u));\n\
             return vec4f(p * 2.0 - 1.0, 0.0, 1.0);\n\
         }}\n\
         @fragment fn fs(@builtin(position) position: vec4f) -> @location(0) vec4f {{\n\
             let uv = position.xy / {SIZE}.0;\n\
             var c = frame.v + object.v + params.v;\n\
             {reads}\
             return c;\n\
         }}\n",
        plan.wgsl()
    );

    // Internal errors too: on GL, what the GLSL writer refuses is one.
    let ((), error) = kiln::render::gpu_util::in_error_scopes(&device, || {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("bindings worst case"),
            source: wgpu::ShaderSource::Wgsl(source.clone().into()),
        });
        let layouts: Vec<wgpu::BindGroupLayout> = (0..3)
            .map(|g| {
                device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("bindings worst case"),
                    entries: &plan.layout_entries(g),
                })
            })
            .collect();
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("bindings worst case"),
            bind_group_layouts: &layouts.iter().map(Some).collect::<Vec<_>>(),
            immediate_size: 0,
        });
        let format = wgpu::TextureFormat::Rgba16Float;
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("bindings worst case"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs"),
                compilation_options: Default::default(),
                targets: &[Some(format.into())],
            }),
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            multiview_mask: None,
            cache: None,
        });

        // Real resources for every binding: a uniform block, one sampler per key, and a texture of
        // each kind (arrays with as many layers as the plan packed into them).
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("block"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM,
            mapped_at_creation: false,
        });
        let mut keep_views = Vec::new();
        let mut keep_samplers = Vec::new();
        for (_, bindings) in &plan.groups {
            for b in bindings {
                match &b.bound {
                    Bound::Sampler { key, .. } => keep_samplers.push(device.create_sampler(&wgpu::SamplerDescriptor {
                        compare: key.compare.then_some(wgpu::CompareFunction::LessEqual),
                        mag_filter: wgpu::FilterMode::Linear,
                        min_filter: wgpu::FilterMode::Linear,
                        ..Default::default()
                    })),
                    Bound::Texture { kind, layers, .. } => {
                        let depth = matches!(kind, TextureKind::Depth2dArray | TextureKind::DepthCubeArray);
                        let layer_count = match kind {
                            TextureKind::Cube => 6,
                            TextureKind::CubeArray | TextureKind::DepthCubeArray => 12,
                            TextureKind::D2Array => layers.len().max(2) as u32,
                            TextureKind::Depth2dArray => 2,
                            TextureKind::D2 => 1,
                        };
                        let texture = device.create_texture(&wgpu::TextureDescriptor {
                            label: Some("binding"),
                            size: wgpu::Extent3d { width: SIZE, height: SIZE, depth_or_array_layers: layer_count },
                            mip_level_count: 1,
                            sample_count: 1,
                            dimension: wgpu::TextureDimension::D2,
                            format: if depth {
                                wgpu::TextureFormat::Depth32Float
                            } else {
                                wgpu::TextureFormat::Rgba8Unorm
                            },
                            usage: wgpu::TextureUsages::TEXTURE_BINDING,
                            view_formats: &[],
                        });
                        let dimension = match kind {
                            TextureKind::D2 => wgpu::TextureViewDimension::D2,
                            TextureKind::D2Array | TextureKind::Depth2dArray => wgpu::TextureViewDimension::D2Array,
                            TextureKind::Cube => wgpu::TextureViewDimension::Cube,
                            TextureKind::CubeArray | TextureKind::DepthCubeArray => {
                                wgpu::TextureViewDimension::CubeArray
                            }
                        };
                        keep_views.push(texture.create_view(&wgpu::TextureViewDescriptor {
                            dimension: Some(dimension),
                            ..Default::default()
                        }));
                    }
                    Bound::Uniform { .. } => {}
                }
            }
        }
        let (mut views, mut samplers) = (keep_views.iter(), keep_samplers.iter());
        let groups: Vec<wgpu::BindGroup> = plan
            .groups
            .iter()
            .map(|(g, bindings)| {
                let entries: Vec<wgpu::BindGroupEntry> = bindings
                    .iter()
                    .map(|b| wgpu::BindGroupEntry {
                        binding: b.binding,
                        resource: match &b.bound {
                            Bound::Uniform { .. } => uniform.as_entire_binding(),
                            Bound::Sampler { .. } => wgpu::BindingResource::Sampler(samplers.next().unwrap()),
                            Bound::Texture { .. } => wgpu::BindingResource::TextureView(views.next().unwrap()),
                        },
                    })
                    .collect();
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("bindings worst case"),
                    layout: &layouts[*g as usize],
                    entries: &entries,
                })
            })
            .collect();
        let target = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("out"),
            size: wgpu::Extent3d { width: SIZE, height: SIZE, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let view = target.create_view(&Default::default());
        let mut encoder = device.create_command_encoder(&Default::default());
        let binds: Vec<Option<&wgpu::BindGroup>> = groups.iter().map(Some).collect();
        kiln::render::gpu_util::fullscreen_groups(
            &mut encoder,
            "bindings worst case",
            &pipeline,
            &binds,
            &view,
            true,
            None,
        );
        ctx.queue.submit([encoder.finish()]);
    });
    assert!(error.is_none(), "{}\n--- shader ---\n{source}", error.unwrap());
}
