//! The binding plan: how the textures and samplers a draw needs fit the device's per-stage
//! limits, planned as data before anything is created (see `docs/bindings.md`).
//!
//! A pass says what one pipeline variant needs, group by group ([`GroupNeeds`]): its uniforms
//! and its textures, each with the sampler it is read with. [`plan_stage`] then
//! * dedupes samplers by descriptor across the whole stage (twelve maps read with one sampler
//!   bind one sampler);
//! * when the textures are more than the device binds per stage, packs same-sized maps of one
//!   format and sampler into a `texture_2d_array`, largest class first, and refuses by name what
//!   still does not fit;
//! * when the distinct samplers are more than the device allows, reads the maps of the rarest
//!   with the most used sampler of maps, says which, and refuses what still does not fit;
//! * numbers the bindings, and writes the WGSL declarations and one `sample_<name>` function
//!   per 2-D or cube map, so a shader samples a map the same way wherever the plan put it.
//!
//! Pure: no device, so the worst case (every map of every material extension, a shadowing
//! light of each kind and the sampled environment at once) is checked by a unit test, and its
//! layouts by a GPU test.

use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Textures the renderer asks each stage for where the adapter has them: enough for the worst
/// case of `docs/bindings.md` with room to spare. Past it the adapter's own limit is asked.
pub const WANTED_SAMPLED_TEXTURES: u32 = 48;
/// Samplers the renderer asks for: wgpu's default limit, 16, is also the most any plan needs.
pub const WANTED_SAMPLERS: u32 = 16;

/// The per-stage binding limits of a device, as plain data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BindingLimits {
    pub sampled_textures: u32,
    pub samplers: u32,
    pub bind_groups: u32,
    /// Cube-map arrays can be bound (`DownlevelFlags::CUBE_ARRAY_TEXTURES`; WebGL2 has none).
    pub cube_arrays: bool,
}

impl BindingLimits {
    /// wgpu's `downlevel_defaults`, without cube-map arrays: what every adapter Kiln runs on
    /// offers (WebGL2 included).
    pub const DOWNLEVEL: BindingLimits =
        BindingLimits { sampled_textures: 16, samplers: 16, bind_groups: 4, cube_arrays: false };

    /// The limits of a device made with `limits` on an adapter with `flags`.
    pub fn of(limits: &wgpu::Limits, flags: wgpu::DownlevelFlags) -> Self {
        BindingLimits {
            sampled_textures: limits.max_sampled_textures_per_shader_stage,
            samplers: limits.max_samplers_per_shader_stage,
            bind_groups: limits.max_bind_groups,
            cube_arrays: flags.contains(wgpu::DownlevelFlags::CUBE_ARRAY_TEXTURES),
        }
    }

    /// The tighter of two limits, each count and feature.
    pub fn min(self, other: BindingLimits) -> BindingLimits {
        BindingLimits {
            sampled_textures: self.sampled_textures.min(other.sampled_textures),
            samplers: self.samplers.min(other.samplers),
            bind_groups: self.bind_groups.min(other.bind_groups),
            cube_arrays: self.cube_arrays && other.cube_arrays,
        }
    }
}

/// The limits Kiln requests of `adapter_limits`: wgpu's downlevel defaults at the adapter's own
/// texture resolution, and the per-stage texture and sampler counts raised to what the adapter
/// offers, up to [`WANTED_SAMPLED_TEXTURES`] and [`WANTED_SAMPLERS`] (never below the downlevel
/// floor, which every adapter wgpu opens meets). The headless renderer and the workbench's
/// device both ask for these.
pub fn required_limits(adapter_limits: &wgpu::Limits) -> wgpu::Limits {
    let base = wgpu::Limits::downlevel_defaults().using_resolution(adapter_limits.clone());
    let raise = |wanted: u32, floor: u32, offered: u32| wanted.min(offered).max(floor);
    wgpu::Limits {
        max_sampled_textures_per_shader_stage: raise(
            WANTED_SAMPLED_TEXTURES,
            base.max_sampled_textures_per_shader_stage,
            adapter_limits.max_sampled_textures_per_shader_stage,
        ),
        max_samplers_per_shader_stage: raise(
            WANTED_SAMPLERS,
            base.max_samplers_per_shader_stage,
            adapter_limits.max_samplers_per_shader_stage,
        ),
        ..base
    }
}

/// What kind of texture a binding is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TextureKind {
    D2,
    D2Array,
    Cube,
    CubeArray,
    /// Shadow maps: sampled with a comparison sampler.
    Depth2dArray,
    DepthCubeArray,
}

impl TextureKind {
    fn wgsl(self) -> &'static str {
        match self {
            TextureKind::D2 => "texture_2d<f32>",
            TextureKind::D2Array => "texture_2d_array<f32>",
            TextureKind::Cube => "texture_cube<f32>",
            TextureKind::CubeArray => "texture_cube_array<f32>",
            TextureKind::Depth2dArray => "texture_depth_2d_array",
            TextureKind::DepthCubeArray => "texture_depth_cube_array",
        }
    }

    fn is_depth(self) -> bool {
        matches!(self, TextureKind::Depth2dArray | TextureKind::DepthCubeArray)
    }

    fn view_dimension(self) -> wgpu::TextureViewDimension {
        match self {
            TextureKind::D2 => wgpu::TextureViewDimension::D2,
            TextureKind::D2Array | TextureKind::Depth2dArray => wgpu::TextureViewDimension::D2Array,
            TextureKind::Cube => wgpu::TextureViewDimension::Cube,
            TextureKind::CubeArray | TextureKind::DepthCubeArray => wgpu::TextureViewDimension::CubeArray,
        }
    }
}

/// A sampler by what it does: two maps whose keys are equal share one sampler binding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SamplerKey {
    pub address_u: AddressMode,
    pub address_v: AddressMode,
    pub mag_linear: bool,
    pub min_linear: bool,
    pub mip_linear: bool,
    pub anisotropy: u16,
    /// A depth comparison sampler (shadow maps).
    pub compare: bool,
}

/// wgpu's address modes, ordered so that keys sort.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum AddressMode {
    ClampToEdge,
    Repeat,
    MirrorRepeat,
}

impl SamplerKey {
    /// Trilinear, repeating: the usual material map.
    pub const REPEAT: SamplerKey = SamplerKey {
        address_u: AddressMode::Repeat,
        address_v: AddressMode::Repeat,
        mag_linear: true,
        min_linear: true,
        mip_linear: true,
        anisotropy: 1,
        compare: false,
    };
    /// Bilinear, clamped: look-up tables, cubes, screen-space targets.
    pub const CLAMP: SamplerKey =
        SamplerKey { address_u: AddressMode::ClampToEdge, address_v: AddressMode::ClampToEdge, ..Self::REPEAT };
    /// A less-equal comparison: shadow maps.
    pub const SHADOW: SamplerKey = SamplerKey { compare: true, mip_linear: false, ..Self::CLAMP };
}

/// A texture a variant reads.
#[derive(Debug, Clone, PartialEq)]
pub struct TextureNeed {
    /// Its name in WGSL (`albedo_map`) and in errors.
    pub name: String,
    pub kind: TextureKind,
    pub sampler: SamplerKey,
    /// Size and format, for a map that may be packed into an array with maps like it (a
    /// material's maps); `None` for a texture that is bound as it is (a cube, a frame target).
    pub packable: Option<(u32, u32, wgpu::TextureFormat)>,
}

impl TextureNeed {
    pub fn new(name: &str, kind: TextureKind, sampler: SamplerKey) -> Self {
        TextureNeed { name: name.to_string(), kind, sampler, packable: None }
    }

    /// A material map of `size` and `format`: packable.
    pub fn map(name: &str, sampler: SamplerKey, (width, height): (u32, u32), format: wgpu::TextureFormat) -> Self {
        TextureNeed { packable: Some((width, height, format)), ..Self::new(name, TextureKind::D2, sampler) }
    }
}

/// One bind group of a variant as a pass asks for it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GroupNeeds {
    pub group: u32,
    /// Uniform buffers, by name, bound first in this order.
    pub uniforms: Vec<String>,
    pub textures: Vec<TextureNeed>,
}

/// A binding as planned.
#[derive(Debug, Clone, PartialEq)]
pub enum Bound {
    Uniform {
        name: String,
    },
    Sampler {
        name: String,
        key: SamplerKey,
    },
    /// One texture, or an array whose layers are `layers` (packed maps, in layer order).
    Texture {
        name: String,
        kind: TextureKind,
        layers: Vec<String>,
    },
}

/// One binding of one group.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedBinding {
    pub binding: u32,
    pub bound: Bound,
}

/// Where a map the pass asked for ended up.
#[derive(Debug, Clone, PartialEq)]
pub struct MapPlace {
    pub group: u32,
    /// The texture binding: the map's own, or the array it was packed into.
    pub binding: u32,
    /// Its layer in the array, when packed.
    pub layer: Option<u32>,
    pub sampler_group: u32,
    pub sampler_binding: u32,
}

/// The stage's bindings: every group numbered, and where each map the pass asked for is.
#[derive(Debug, Clone, PartialEq)]
pub struct StagePlan {
    pub groups: Vec<(u32, Vec<PlannedBinding>)>,
    pub places: BTreeMap<String, MapPlace>,
    /// Maps read with another sampler than they asked for, because the device has too few:
    /// (map, the sampler it asked for, the one it gets).
    pub merged_samplers: Vec<(String, SamplerKey, SamplerKey)>,
}

/// A variant the device cannot bind.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BindingError {
    #[error("the variant needs {needed} bind groups; this adapter binds {limit}")]
    TooManyGroups { needed: u32, limit: u32 },
    #[error(
        "the variant reads {needed} textures in one stage, {limit} even with same-sized maps packed into arrays, and this adapter binds {limit_per_stage} per stage; the maps no other map shares a size, format and sampler with: {unpacked}"
    )]
    TooManyTextures { needed: u32, limit: u32, limit_per_stage: u32, unpacked: String },
    #[error(
        "the variant reads with {needed} distinct samplers, and this adapter allows {limit} per stage; only material maps can share another's sampler, and too few of them are left"
    )]
    TooManySamplers { needed: u32, limit: u32 },
    #[error("`{texture}` is a cube-map array, and this adapter has none (DownlevelFlags::CUBE_ARRAY_TEXTURES)")]
    NoCubeArrays { texture: String },
}

/// Plans the bindings of one shader stage: see the module's header.
pub fn plan_stage(groups: &[GroupNeeds], limits: BindingLimits) -> Result<StagePlan, BindingError> {
    let needed_groups = groups.iter().map(|g| g.group + 1).max().unwrap_or(0);
    if needed_groups > limits.bind_groups {
        return Err(BindingError::TooManyGroups { needed: needed_groups, limit: limits.bind_groups });
    }
    let groups = &without_cube_arrays(groups, limits)?;
    // Textures, each possibly packed with others: (group, layers), each layer a need.
    let mut bound: Vec<(u32, Vec<&TextureNeed>)> =
        groups.iter().flat_map(|g| g.textures.iter().map(move |t| (g.group, vec![t]))).collect();
    pack_until_within(&mut bound, limits.sampled_textures)?;
    let (samplers, merged) = dedupe_samplers(&bound, limits.samplers)?;
    Ok(number(groups, &bound, &samplers, merged))
}

/// Where the device has no cube-map arrays, shadow cubes become 2-D depth arrays (six layers a
/// light, one per face, which the shadow pass renders and the lighting pass picks by direction);
/// a colour cube array has no such form and is refused by name.
fn without_cube_arrays(groups: &[GroupNeeds], limits: BindingLimits) -> Result<Vec<GroupNeeds>, BindingError> {
    let mut groups = groups.to_vec();
    if !limits.cube_arrays {
        for t in groups.iter_mut().flat_map(|g| &mut g.textures) {
            match t.kind {
                TextureKind::DepthCubeArray => t.kind = TextureKind::Depth2dArray,
                TextureKind::CubeArray => return Err(BindingError::NoCubeArrays { texture: t.name.clone() }),
                _ => {}
            }
        }
    }
    Ok(groups)
}

/// Packs same-sized maps of one format and sampler into arrays, the largest class first, until
/// the textures fit `limit`.
fn pack_until_within(bound: &mut Vec<(u32, Vec<&TextureNeed>)>, limit: u32) -> Result<(), BindingError> {
    let needed = bound.len() as u32;
    if needed <= limit {
        return Ok(());
    }
    type Class = (u32, (u32, u32, wgpu::TextureFormat), SamplerKey);
    let class_of = |layers: &[&TextureNeed], group: u32| -> Option<Class> {
        let [t] = layers else { return None };
        t.packable.map(|size| (group, size, t.sampler))
    };
    let mut classes: Vec<(Class, usize)> = Vec::new();
    for (group, layers) in bound.iter() {
        if let Some(c) = class_of(layers, *group) {
            match classes.iter_mut().find(|(k, _)| *k == c) {
                Some((_, n)) => *n += 1,
                None => classes.push((c, 1)),
            }
        }
    }
    classes.retain(|(_, n)| *n > 1);
    // Stable: the class that saves most first, ties in the order the pass listed them.
    classes.sort_by_key(|(_, n)| std::cmp::Reverse(*n));
    for (class, _) in classes {
        if bound.len() as u32 <= limit {
            break;
        }
        let first = bound.iter().position(|(g, l)| class_of(l, *g) == Some(class)).expect("the class was counted");
        let mut layers = Vec::new();
        bound.retain(|(g, l)| {
            if class_of(l, *g) == Some(class) {
                layers.extend(l.iter().copied());
                false
            } else {
                true
            }
        });
        bound.insert(first.min(bound.len()), (class.0, layers));
    }
    if bound.len() as u32 > limit {
        let unpacked = bound
            .iter()
            .filter(|(_, l)| l.len() == 1 && l[0].packable.is_some())
            .map(|(_, l)| l[0].name.as_str())
            .collect::<Vec<_>>();
        return Err(BindingError::TooManyTextures {
            needed,
            limit: bound.len() as u32,
            limit_per_stage: limit,
            unpacked: unpacked.join(", "),
        });
    }
    Ok(())
}

/// The distinct samplers of the stage, each in the group of its first texture; over `limit`,
/// the maps of the rarest sampler that only a material's maps use are read with the most used
/// other sampler of maps (else the most used filtering one), until the samplers fit. Returns the samplers and, for each map
/// read with another sampler than it asked for, (map, asked, given).
#[allow(clippy::type_complexity)]
fn dedupe_samplers(
    bound: &[(u32, Vec<&TextureNeed>)],
    limit: u32,
) -> Result<(Vec<(u32, SamplerKey)>, Vec<(String, SamplerKey, SamplerKey)>), BindingError> {
    // The sampler each binding is read with; folding rewrites it, so a fold of a fold holds.
    let mut reads: Vec<SamplerKey> = bound.iter().map(|(_, layers)| layers[0].sampler).collect();
    let distinct = |reads: &[SamplerKey]| -> Vec<(SamplerKey, u32, usize)> {
        let mut uses: Vec<(SamplerKey, u32, usize)> = Vec::new();
        for (key, (group, _)) in reads.iter().zip(bound) {
            match uses.iter_mut().find(|(k, ..)| k == key) {
                Some((.., n)) => *n += 1,
                None => uses.push((*key, *group, 1)),
            }
        }
        uses
    };
    loop {
        let uses = distinct(&reads);
        if uses.len() as u32 <= limit {
            let merged = bound
                .iter()
                .zip(&reads)
                .flat_map(|((_, layers), given)| layers.iter().map(move |t| (t, *given)))
                .filter(|(t, given)| t.sampler != *given)
                .map(|(t, given)| (t.name.clone(), t.sampler, given))
                .collect();
            return Ok((uses.into_iter().map(|(k, g, _)| (g, k)).collect(), merged));
        }
        // Only a material's maps may be read with another sampler: a table or a shadow map
        // keeps its own.
        let only_maps = |key: SamplerKey| {
            bound
                .iter()
                .zip(&reads)
                .filter(|(_, k)| **k == key)
                .all(|((_, l), _)| l.iter().all(|t| t.packable.is_some()))
        };
        let gone = uses.iter().filter(|(k, ..)| !k.compare && only_maps(*k)).min_by_key(|(.., n)| *n).map(|u| u.0);
        // Another map's sampler first (a repeating map stays repeating where it can), else any
        // filtering one.
        let instead = gone.and_then(|gone| {
            let other = |k: &SamplerKey| *k != gone && !k.compare;
            let most_used = |maps: bool| {
                uses.iter().filter(|(k, ..)| other(k) && (!maps || only_maps(*k))).max_by_key(|(.., n)| *n).map(|u| u.0)
            };
            most_used(true).or_else(|| most_used(false))
        });
        let (Some(gone), Some(instead)) = (gone, instead) else {
            return Err(BindingError::TooManySamplers { needed: uses.len() as u32, limit });
        };
        reads.iter_mut().filter(|k| **k == gone).for_each(|k| *k = instead);
    }
}

/// Numbers each group: uniforms, then samplers, then textures.
fn number(
    groups: &[GroupNeeds],
    bound: &[(u32, Vec<&TextureNeed>)],
    samplers: &[(u32, SamplerKey)],
    merged: Vec<(String, SamplerKey, SamplerKey)>,
) -> StagePlan {
    let mut plan = StagePlan { groups: Vec::new(), places: BTreeMap::new(), merged_samplers: merged };
    let mut sampler_at: Vec<(SamplerKey, u32, u32)> = Vec::new();
    for g in groups {
        let mut bindings = Vec::new();
        let mut next = 0;
        for name in &g.uniforms {
            bindings.push(PlannedBinding { binding: next, bound: Bound::Uniform { name: name.clone() } });
            next += 1;
        }
        for (i, (_, key)) in samplers.iter().enumerate().filter(|(_, (group, _))| *group == g.group) {
            let name = format!("sampler_{}_{i}", g.group);
            bindings.push(PlannedBinding { binding: next, bound: Bound::Sampler { name, key: *key } });
            sampler_at.push((*key, g.group, next));
            next += 1;
        }
        plan.groups.push((g.group, bindings));
    }
    let merged = plan.merged_samplers.clone();
    let sampler_of = |name: &str, asked: SamplerKey| -> (u32, u32) {
        let key = plan_merged(&merged, name).unwrap_or(asked);
        sampler_at.iter().find(|(k, ..)| *k == key).map(|(_, g, b)| (*g, *b)).expect("every sampler is bound")
    };
    let mut places = BTreeMap::new();
    for (group, layers) in bound {
        let (_, bindings) = plan.groups.iter_mut().find(|(g, _)| g == group).expect("a group the pass listed");
        let binding = bindings.len() as u32;
        let (name, kind, names) = match layers.as_slice() {
            [one] => (one.name.clone(), one.kind, vec![]),
            many => {
                (format!("{}_array", many[0].name), TextureKind::D2Array, many.iter().map(|t| t.name.clone()).collect())
            }
        };
        for (layer, t) in layers.iter().enumerate() {
            let (sampler_group, sampler_binding) = sampler_of(&t.name, t.sampler);
            let layer = (layers.len() > 1).then_some(layer as u32);
            places.insert(t.name.clone(), MapPlace { group: *group, binding, layer, sampler_group, sampler_binding });
        }
        bindings.push(PlannedBinding { binding, bound: Bound::Texture { name, kind, layers: names } });
    }
    plan.places = places;
    plan
}

fn plan_merged(merged: &[(String, SamplerKey, SamplerKey)], name: &str) -> Option<SamplerKey> {
    merged.iter().find(|(n, ..)| n == name).map(|(.., instead)| *instead)
}

impl StagePlan {
    /// The WGSL name of the texture binding `map` is read from (its own, or its array).
    pub fn texture_name(&self, map: &str) -> Option<&str> {
        let place = self.places.get(map)?;
        self.binding(place.group, place.binding).and_then(|b| match &b.bound {
            Bound::Texture { name, .. } => Some(name.as_str()),
            _ => None,
        })
    }

    /// The WGSL name of the sampler `map` is read with.
    pub fn sampler_name(&self, map: &str) -> Option<&str> {
        let place = self.places.get(map)?;
        self.binding(place.sampler_group, place.sampler_binding).and_then(|b| match &b.bound {
            Bound::Sampler { name, .. } => Some(name.as_str()),
            _ => None,
        })
    }

    fn binding(&self, group: u32, binding: u32) -> Option<&PlannedBinding> {
        self.groups.iter().find(|(g, _)| *g == group)?.1.iter().find(|b| b.binding == binding)
    }

    /// Sampled textures bound in the stage.
    pub fn texture_count(&self) -> usize {
        self.bindings().filter(|b| matches!(b.bound, Bound::Texture { .. })).count()
    }

    pub fn sampler_count(&self) -> usize {
        self.bindings().filter(|b| matches!(b.bound, Bound::Sampler { .. })).count()
    }

    fn bindings(&self) -> impl Iterator<Item = &PlannedBinding> {
        self.groups.iter().flat_map(|(_, b)| b)
    }

    /// The layout entries of `group`, visible to the fragment stage (uniforms to both stages).
    pub fn layout_entries(&self, group: u32) -> Vec<wgpu::BindGroupLayoutEntry> {
        let Some((_, bindings)) = self.groups.iter().find(|(g, _)| *g == group) else { return Vec::new() };
        bindings
            .iter()
            .map(|b| {
                let (visibility, ty) = match &b.bound {
                    Bound::Uniform { .. } => (
                        wgpu::ShaderStages::VERTEX_FRAGMENT,
                        wgpu::BindingType::Buffer {
                            ty: wgpu::BufferBindingType::Uniform,
                            has_dynamic_offset: false,
                            min_binding_size: None,
                        },
                    ),
                    Bound::Sampler { key, .. } => (
                        wgpu::ShaderStages::FRAGMENT,
                        wgpu::BindingType::Sampler(if key.compare {
                            wgpu::SamplerBindingType::Comparison
                        } else {
                            wgpu::SamplerBindingType::Filtering
                        }),
                    ),
                    Bound::Texture { kind, .. } => (
                        wgpu::ShaderStages::FRAGMENT,
                        wgpu::BindingType::Texture {
                            sample_type: if kind.is_depth() {
                                wgpu::TextureSampleType::Depth
                            } else {
                                wgpu::TextureSampleType::Float { filterable: true }
                            },
                            view_dimension: kind.view_dimension(),
                            multisampled: false,
                        },
                    ),
                };
                wgpu::BindGroupLayoutEntry { binding: b.binding, visibility, ty, count: None }
            })
            .collect()
    }

    /// The WGSL declarations of every sampler and texture of the plan, and for each 2-D or cube
    /// map the pass asked for, `sample_<name>(coordinates) -> vec4f`, which reads it wherever
    /// it was put (its own binding, or its layer of an array). Uniforms are declared by the
    /// shader itself, whose structs they are.
    pub fn wgsl(&self) -> String {
        let mut out = String::new();
        let mut texture_names = BTreeMap::new();
        let mut sampler_names = BTreeMap::new();
        for (group, bindings) in &self.groups {
            for b in bindings {
                let decl = match &b.bound {
                    Bound::Uniform { .. } => continue,
                    Bound::Sampler { name, key } => {
                        sampler_names.insert((*group, b.binding), name.clone());
                        let ty = if key.compare { "sampler_comparison" } else { "sampler" };
                        format!("var {name}: {ty};")
                    }
                    Bound::Texture { name, kind, .. } => {
                        texture_names.insert((*group, b.binding), (name.clone(), *kind));
                        format!("var {name}: {};", kind.wgsl())
                    }
                };
                let _ = writeln!(out, "@group({group}) @binding({}) {decl}", b.binding);
            }
        }
        for (map, place) in &self.places {
            let (texture, kind) = &texture_names[&(place.group, place.binding)];
            let sampler = &sampler_names[&(place.sampler_group, place.sampler_binding)];
            let body = match (kind, place.layer) {
                (TextureKind::D2, None) => format!("textureSample({texture}, {sampler}, uv)"),
                (TextureKind::D2Array, Some(layer)) => format!("textureSample({texture}, {sampler}, uv, {layer}u)"),
                (TextureKind::Cube, None) => format!("textureSample({texture}, {sampler}, uv)"),
                _ => continue,
            };
            let coordinates = if *kind == TextureKind::Cube { "vec3f" } else { "vec2f" };
            let _ = writeln!(out, "fn sample_{map}(uv: {coordinates}) -> vec4f {{ return {body}; }}");
        }
        out
    }
}

/// The worst case `docs/bindings.md` plans for: every map of the material extensions to come
/// on one material (six today, ten more), a shadowing light of each kind, the sampled
/// environment, the sheen and transmission inputs, all in one variant.
pub fn worst_case(map_size: impl Fn(usize) -> (u32, u32)) -> Vec<GroupNeeds> {
    let names = [
        "albedo",
        "roughness",
        "metallic",
        "normal",
        "emissive",
        "occlusion",
        "specular",
        "specular_color",
        "clearcoat",
        "clearcoat_roughness",
        "clearcoat_normal",
        "sheen_color",
        "sheen_roughness",
        "anisotropy",
        "transmission",
        "thickness",
    ];
    let material = names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            TextureNeed::map(&format!("{n}_map"), SamplerKey::REPEAT, map_size(i), wgpu::TextureFormat::Rgba8Unorm)
        })
        .collect();
    let frame = vec![
        TextureNeed::new("dfg_table", TextureKind::D2, SamplerKey::CLAMP),
        TextureNeed::new("environment_specular", TextureKind::Cube, SamplerKey::CLAMP),
        TextureNeed::new("environment_irradiance", TextureKind::Cube, SamplerKey::CLAMP),
        TextureNeed::new("environment_map", TextureKind::D2, SamplerKey::CLAMP),
        TextureNeed::new("environment_cdf", TextureKind::D2, SamplerKey::CLAMP),
        TextureNeed::new("sheen_table", TextureKind::D2, SamplerKey::CLAMP),
        TextureNeed::new("sheen_specular", TextureKind::Cube, SamplerKey::CLAMP),
        TextureNeed::new("transmission_copy", TextureKind::D2, SamplerKey::CLAMP),
        // Spot lights and the sun's cascades in one array; point lights' cubes in another.
        TextureNeed::new("shadow_maps", TextureKind::Depth2dArray, SamplerKey::SHADOW),
        TextureNeed::new("shadow_cubes", TextureKind::DepthCubeArray, SamplerKey::SHADOW),
    ];
    vec![
        GroupNeeds { group: 0, uniforms: vec!["frame".into()], textures: vec![] },
        GroupNeeds { group: 1, uniforms: vec!["object".into(), "params".into()], textures: material },
        GroupNeeds { group: 2, uniforms: vec![], textures: frame },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    const RGBA8: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

    fn tier_a() -> BindingLimits {
        BindingLimits {
            sampled_textures: WANTED_SAMPLED_TEXTURES,
            samplers: WANTED_SAMPLERS,
            bind_groups: 4,
            cube_arrays: true,
        }
    }

    #[test]
    fn maps_read_alike_share_one_sampler() {
        let maps = ["albedo", "roughness", "normal"].map(|n| TextureNeed::map(n, SamplerKey::REPEAT, (64, 64), RGBA8));
        let needs = [GroupNeeds { group: 1, uniforms: vec!["object".into()], textures: maps.to_vec() }];
        let plan = plan_stage(&needs, BindingLimits::DOWNLEVEL).unwrap();
        assert_eq!((plan.texture_count(), plan.sampler_count()), (3, 1));
        let places: Vec<u32> = plan.places.values().map(|p| p.sampler_binding).collect();
        assert_eq!(places, [1, 1, 1], "uniform at 0, the one sampler at 1");
        assert!(
            plan.wgsl()
                .contains("fn sample_albedo(uv: vec2f) -> vec4f { return textureSample(albedo, sampler_1_0, uv); }")
        );
    }

    #[test]
    fn within_the_limit_nothing_is_packed() {
        let maps: Vec<TextureNeed> =
            (0..16).map(|i| TextureNeed::map(&format!("m{i}"), SamplerKey::REPEAT, (64, 64), RGBA8)).collect();
        let plan =
            plan_stage(&[GroupNeeds { group: 1, uniforms: vec![], textures: maps }], BindingLimits::DOWNLEVEL).unwrap();
        assert_eq!(plan.texture_count(), 16);
        assert!(plan.places.values().all(|p| p.layer.is_none()));
    }

    #[test]
    fn over_the_limit_same_sized_maps_are_packed_and_what_cannot_be_is_named() {
        // 20 maps: 12 of 1024² and 8 of distinct sizes.
        let mut maps: Vec<TextureNeed> =
            (0..12).map(|i| TextureNeed::map(&format!("big{i}"), SamplerKey::REPEAT, (1024, 1024), RGBA8)).collect();
        maps.extend((0..8).map(|i| TextureNeed::map(&format!("odd{i}"), SamplerKey::REPEAT, (100 + i, 64), RGBA8)));
        let needs = [GroupNeeds { group: 1, uniforms: vec![], textures: maps.clone() }];
        let plan = plan_stage(&needs, BindingLimits::DOWNLEVEL).unwrap();
        assert_eq!(plan.texture_count(), 9, "the twelve 1024² maps share one array");
        assert_eq!(plan.places["big3"].layer, Some(3));
        assert!(plan.wgsl().contains("textureSample(big0_array, sampler_1_0, uv, 3u)"), "{}", plan.wgsl());
        // Nothing to pack: refused with the counts and the names.
        let odd: Vec<TextureNeed> =
            (0..17).map(|i| TextureNeed::map(&format!("odd{i}"), SamplerKey::REPEAT, (100 + i, 64), RGBA8)).collect();
        let e = plan_stage(&[GroupNeeds { group: 1, uniforms: vec![], textures: odd }], BindingLimits::DOWNLEVEL)
            .unwrap_err();
        assert!(matches!(e, BindingError::TooManyTextures { needed: 17, limit_per_stage: 16, .. }), "{e}");
        assert!(e.to_string().contains("odd16"), "{e}");
    }

    #[test]
    fn too_many_distinct_samplers_fold_the_rarest_maps_onto_the_most_used_one() {
        let mut maps: Vec<TextureNeed> =
            (0..4).map(|i| TextureNeed::map(&format!("common{i}"), SamplerKey::REPEAT, (64, 64), RGBA8)).collect();
        let odd = SamplerKey { anisotropy: 8, ..SamplerKey::REPEAT };
        maps.push(TextureNeed::map("rare", odd, (64, 64), RGBA8));
        let limits = BindingLimits { samplers: 1, ..tier_a() };
        let plan = plan_stage(&[GroupNeeds { group: 1, uniforms: vec![], textures: maps }], limits).unwrap();
        assert_eq!(plan.sampler_count(), 1);
        assert_eq!(plan.merged_samplers, [("rare".to_string(), odd, SamplerKey::REPEAT)]);
    }

    #[test]
    fn a_map_folded_twice_is_read_with_the_sampler_that_is_bound() {
        // Three rare samplers folded in turn: each map ends on the one sampler still bound.
        let keys: Vec<SamplerKey> = (1..=3).map(|a| SamplerKey { anisotropy: a * 2, ..SamplerKey::REPEAT }).collect();
        let mut maps: Vec<TextureNeed> =
            (0..3).map(|i| TextureNeed::map(&format!("common{i}"), SamplerKey::REPEAT, (64, 64), RGBA8)).collect();
        for (i, k) in keys.iter().enumerate() {
            maps.push(TextureNeed::map(&format!("rare{i}"), *k, (64, 64), RGBA8));
        }
        let cube = TextureNeed::new("sky", TextureKind::Cube, SamplerKey::CLAMP);
        let needs = [
            GroupNeeds { group: 1, uniforms: vec![], textures: maps },
            GroupNeeds { group: 2, uniforms: vec![], textures: vec![cube] },
        ];
        let plan = plan_stage(&needs, BindingLimits { samplers: 2, ..tier_a() }).unwrap();
        assert_eq!(plan.sampler_count(), 2, "the maps' one sampler and the cube's");
        for i in 0..3 {
            assert_eq!(plan.sampler_name(&format!("rare{i}")), plan.sampler_name("common0"), "rare{i}");
        }
        assert_eq!(plan.sampler_name("sky"), Some("sampler_2_1"), "the cube keeps its own");
        assert!(plan.merged_samplers.iter().all(|(_, _, given)| *given == SamplerKey::REPEAT));
    }

    #[test]
    fn samplers_that_only_tables_and_shadows_use_are_never_folded_and_too_many_are_refused() {
        let needs = [GroupNeeds {
            group: 2,
            uniforms: vec![],
            textures: vec![
                TextureNeed::new("table", TextureKind::D2, SamplerKey::CLAMP),
                TextureNeed::new("shadows", TextureKind::Depth2dArray, SamplerKey::SHADOW),
            ],
        }];
        let e = plan_stage(&needs, BindingLimits { samplers: 1, ..tier_a() }).unwrap_err();
        assert_eq!(e, BindingError::TooManySamplers { needed: 2, limit: 1 });
    }

    #[test]
    fn without_cube_arrays_shadow_cubes_become_depth_arrays_and_colour_cube_arrays_are_refused() {
        let shadows = TextureNeed::new("shadow_cubes", TextureKind::DepthCubeArray, SamplerKey::SHADOW);
        let needs = [GroupNeeds { group: 2, uniforms: vec![], textures: vec![shadows] }];
        let plan = plan_stage(&needs, BindingLimits::DOWNLEVEL).unwrap();
        assert!(plan.wgsl().contains("var shadow_cubes: texture_depth_2d_array;"), "{}", plan.wgsl());
        let with = plan_stage(&needs, tier_a()).unwrap();
        assert!(with.wgsl().contains("var shadow_cubes: texture_depth_cube_array;"), "{}", with.wgsl());
        let probes = TextureNeed::new("probes", TextureKind::CubeArray, SamplerKey::CLAMP);
        let needs = [GroupNeeds { group: 2, uniforms: vec![], textures: vec![probes] }];
        let e = plan_stage(&needs, BindingLimits::DOWNLEVEL).unwrap_err();
        assert!(matches!(e, BindingError::NoCubeArrays { ref texture } if texture == "probes"), "{e}");
    }

    #[test]
    fn the_worst_case_fits_an_adapter_with_the_wanted_limits_unpacked() {
        let plan = plan_stage(&worst_case(|i| (512 + i as u32, 512)), tier_a()).unwrap();
        assert_eq!(plan.texture_count(), 26, "16 maps and 10 frame textures, each its own binding");
        assert_eq!(plan.sampler_count(), 3, "repeat, clamp and shadow: deduped across the stage");
        assert!(plan.places.values().all(|p| p.layer.is_none()));
    }

    #[test]
    fn the_worst_case_fits_the_downlevel_limits_when_its_maps_share_a_size_and_is_refused_by_name_when_not() {
        let plan = plan_stage(&worst_case(|_| (1024, 1024)), BindingLimits::DOWNLEVEL).unwrap();
        assert_eq!(plan.texture_count(), 11, "the 16 maps in one array, and the 10 frame textures");
        let e = plan_stage(&worst_case(|i| (512 + i as u32, 512)), BindingLimits::DOWNLEVEL).unwrap_err();
        assert!(matches!(e, BindingError::TooManyTextures { needed: 26, limit_per_stage: 16, .. }), "{e}");
    }

    #[test]
    fn the_requested_limits_raise_the_binding_counts_only_as_far_as_the_adapter_goes() {
        let generous = wgpu::Limits { max_sampled_textures_per_shader_stage: 1 << 20, ..wgpu::Limits::default() };
        let r = required_limits(&generous);
        assert_eq!((r.max_sampled_textures_per_shader_stage, r.max_samplers_per_shader_stage), (48, 16));
        let webgl = wgpu::Limits::downlevel_webgl2_defaults();
        let r = required_limits(&webgl);
        assert_eq!(r.max_sampled_textures_per_shader_stage, 16, "never above what the adapter offers");
        assert_eq!(BindingLimits::of(&r, wgpu::DownlevelFlags::empty()), BindingLimits::DOWNLEVEL);
    }
}
