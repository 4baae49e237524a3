//! glTF 2.0 meshes: the node hierarchy flattened into one triangle mesh.
//!
//! Positions, normals, tangents and the first UV set are read through the `gltf` crate; node
//! transforms (TRS or matrix) are applied, so a model lands as its author placed it. A missing
//! normal is replaced by the face normal (flat shading); a missing tangent by a vector
//! perpendicular to the normal, which is enough for maps-free materials.

use glam::{Mat3, Mat4, Vec3};

use crate::assets::AssetPath;
use crate::mesh::{Mesh, Vertex};

#[derive(Debug, Clone, thiserror::Error)]
#[error("{path}: {message}")]
pub struct GltfError {
    pub path: String,
    pub message: String,
}

fn any_perpendicular(n: Vec3) -> Vec3 {
    let helper = if n.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
    (helper - n * n.dot(helper)).normalize_or_zero()
}

/// Checks the cross-references the `gltf` crate's own validator indexes without bounds checks
/// (it panics on an out-of-range accessor), so a malformed file becomes an error, not a crash.
fn check_references(bytes: &[u8]) -> Result<(), String> {
    let json: std::borrow::Cow<[u8]> = if bytes.starts_with(b"glTF") {
        gltf::Glb::from_slice(bytes).map_err(|e| e.to_string())?.json
    } else {
        bytes.into()
    };
    let root: gltf::json::Root =
        gltf::json::deserialize::from_slice(&json).map_err(|e| format!("invalid JSON: {e}"))?;
    let check = |what: String, index: usize, len: usize| {
        if index < len { Ok(()) } else { Err(format!("{what} refers to index {index}, but the file has {len}")) }
    };
    for (mi, mesh) in root.meshes.iter().enumerate() {
        let name = mesh.name.clone().unwrap_or_else(|| format!("#{mi}"));
        for (pi, p) in mesh.primitives.iter().enumerate() {
            for (semantic, accessor) in &p.attributes {
                check(
                    format!("mesh `{name}` primitive {pi} attribute {semantic:?}"),
                    accessor.value(),
                    root.accessors.len(),
                )?;
            }
            if let Some(i) = &p.indices {
                check(format!("mesh `{name}` primitive {pi} indices"), i.value(), root.accessors.len())?;
            }
            if let Some(m) = &p.material {
                check(format!("mesh `{name}` primitive {pi} material"), m.value(), root.materials.len())?;
            }
        }
    }
    for (ai, a) in root.accessors.iter().enumerate() {
        if let Some(v) = &a.buffer_view {
            check(format!("accessor {ai} bufferView"), v.value(), root.buffer_views.len())?;
        }
    }
    for (vi, v) in root.buffer_views.iter().enumerate() {
        check(format!("bufferView {vi} buffer"), v.buffer.value(), root.buffers.len())?;
    }
    for (ni, n) in root.nodes.iter().enumerate() {
        if let Some(m) = &n.mesh {
            check(format!("node {ni} mesh"), m.value(), root.meshes.len())?;
        }
        for c in n.children.iter().flatten() {
            check(format!("node {ni} child"), c.value(), root.nodes.len())?;
        }
    }
    for (si, s) in root.scenes.iter().enumerate() {
        for n in &s.nodes {
            check(format!("scene {si} node"), n.value(), root.nodes.len())?;
        }
    }
    Ok(())
}

/// Loads every triangle primitive of the default scene (or the first scene) of a glTF file.
pub fn load_mesh(path: &AssetPath) -> Result<Mesh, GltfError> {
    let display = path.display_path().display().to_string();
    let err = |message: String| GltfError { path: display.clone(), message };
    let file = path.disk_path().ok_or_else(|| err("not found".into()))?;
    let bytes = std::fs::read(&file).map_err(|e| err(e.to_string()))?;
    check_references(&bytes).map_err(err)?;
    let (doc, buffers, _images) = gltf::import(&file).map_err(|e| err(e.to_string()))?;
    let scene =
        doc.default_scene().or_else(|| doc.scenes().next()).ok_or_else(|| err("the file has no scene".into()))?;
    let mut mesh = Mesh::default();
    let mut stack: Vec<(gltf::Node, Mat4)> = scene.nodes().map(|n| (n, Mat4::IDENTITY)).collect();
    while let Some((node, parent)) = stack.pop() {
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        for child in node.children() {
            stack.push((child, world));
        }
        let Some(m) = node.mesh() else { continue };
        let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
        for (pi, prim) in m.primitives().enumerate() {
            let what = format!("mesh `{}` primitive {pi}", m.name().unwrap_or("unnamed"));
            if prim.mode() != gltf::mesh::Mode::Triangles {
                log::warn!("{display}: {what}: mode {:?} skipped (only triangles are drawn)", prim.mode());
                continue;
            }
            let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
            let positions: Vec<[f32; 3]> =
                reader.read_positions().ok_or_else(|| err(format!("{what} has no POSITION attribute")))?.collect();
            let count = positions.len();
            let indices: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..count as u32).collect(),
            };
            if let Some(bad) = indices.iter().find(|&&i| i as usize >= count) {
                return Err(err(format!("{what}: index {bad} is out of range ({count} vertices)")));
            }
            let normals: Option<Vec<[f32; 3]>> = reader.read_normals().map(|n| n.collect());
            let tangents: Option<Vec<[f32; 4]>> = reader.read_tangents().map(|t| t.collect());
            let uvs: Option<Vec<[f32; 2]>> = reader.read_tex_coords(0).map(|t| t.into_f32().collect());
            let to_vertex = |i: usize, face_normal: Option<Vec3>| {
                let p = world.transform_point3(Vec3::from(positions[i]));
                let n = match (&normals, face_normal) {
                    (Some(ns), _) => (normal_matrix * Vec3::from(ns[i])).normalize_or_zero(),
                    (None, Some(f)) => f,
                    (None, None) => Vec3::Y,
                };
                let t = match &tangents {
                    Some(ts) => {
                        let t = ts[i];
                        (world.transform_vector3(Vec3::new(t[0], t[1], t[2])).normalize_or_zero(), t[3])
                    }
                    None => (any_perpendicular(n), 1.0),
                };
                Vertex {
                    position: p.into(),
                    normal: n.into(),
                    tangent: [t.0.x, t.0.y, t.0.z, t.1],
                    uv: uvs.as_ref().map_or([0.0; 2], |u| u[i]),
                }
            };
            // A negative determinant mirrors the winding; swap to keep triangles front-facing.
            let flip = world.determinant() < 0.0;
            for tri in indices.chunks_exact(3) {
                let (a, b, c) = (
                    tri[0] as usize,
                    if flip { tri[2] } else { tri[1] } as usize,
                    if flip { tri[1] } else { tri[2] } as usize,
                );
                let face = if normals.is_none() {
                    let [pa, pb, pc] = [a, b, c].map(|i| world.transform_point3(Vec3::from(positions[i])));
                    Some((pb - pa).cross(pc - pa).normalize_or_zero())
                } else {
                    None
                };
                let base = mesh.vertices.len() as u32;
                for i in [a, b, c] {
                    mesh.vertices.push(to_vertex(i, face));
                }
                mesh.indices.extend_from_slice(&[base, base + 1, base + 2]);
            }
        }
    }
    if mesh.indices.is_empty() {
        return Err(err("the scene holds no triangles".into()));
    }
    Ok(mesh)
}
