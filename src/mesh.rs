//! Triangle meshes as plain data, and the built-in shapes.
//!
//! Every mesh has positions, unit normals, tangents (xyz plus handedness in w, for normal maps)
//! and UVs. The built-ins are generated analytically, so their normals and tangents are exact at
//! the vertices; the sphere's tessellation is a setting so that its cost and error can be traded.

use std::f32::consts::{PI, TAU};

use bytemuck::{Pod, Zeroable};

/// One vertex. Keep in sync with `VertexIn` in shaders/pbr_forward.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub tangent: [f32; 4],
    pub uv: [f32; 2],
    /// Linear RGBA vertex colour (glTF COLOR_0); multiplies the base colour. 1 when absent.
    pub color: [f32; 4],
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
}

/// Default sphere tessellation: 128 segments around, 64 from pole to pole. At 512 px a unit sphere
/// at the default camera spans ~480 px, and the chord sagitta r(1 − cos(π/128)) is 0.07 px.
pub const DEFAULT_SPHERE_SEGMENTS: u32 = 128;

impl Mesh {
    /// A UV sphere of radius 1: `segments` around the Y axis, `segments / 2` rings.
    pub fn sphere(segments: u32) -> Mesh {
        let seg = segments.max(3);
        let rings = (seg / 2).max(2);
        let mut m = Mesh::default();
        for r in 0..=rings {
            let v = r as f32 / rings as f32;
            let theta = v * PI; // from +Y down
            let (st, ct) = theta.sin_cos();
            for s in 0..=seg {
                let u = s as f32 / seg as f32;
                let phi = u * TAU;
                let (sp, cp) = phi.sin_cos();
                let n = [st * sp, ct, st * cp];
                // dP/dφ, which is the tangent direction of increasing u.
                let t = [cp, 0.0, -sp];
                m.vertices.push(Vertex {
                    position: n,
                    normal: n,
                    tangent: [t[0], t[1], t[2], 1.0],
                    uv: [u, v],
                    color: [1.0; 4],
                });
            }
        }
        let row = seg + 1;
        for r in 0..rings {
            for s in 0..seg {
                let a = r * row + s;
                let b = a + row;
                // Counter-clockwise seen from outside.
                if r != 0 {
                    m.indices.extend_from_slice(&[a, b, a + 1]);
                }
                if r != rings - 1 {
                    m.indices.extend_from_slice(&[a + 1, b, b + 1]);
                }
            }
        }
        m
    }

    /// A 2×2 square in the XZ plane at y = 0, facing +Y.
    pub fn plane() -> Mesh {
        let n = [0.0, 1.0, 0.0];
        let t = [1.0, 0.0, 0.0, 1.0];
        let vertices = [[-1.0, 1.0], [1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]]
            .iter()
            .map(|&[x, z]| Vertex {
                position: [x, 0.0, z],
                normal: n,
                tangent: t,
                uv: [(x + 1.0) * 0.5, (z + 1.0) * 0.5],
                color: [1.0; 4],
            })
            .collect();
        Mesh { vertices, indices: vec![0, 1, 2, 0, 2, 3] }
    }

    /// A cube of edge 2 centred on the origin, with a flat normal and full UV square per face.
    pub fn cube() -> Mesh {
        let mut m = Mesh::default();
        // (normal, tangent = +u, bitangent = +v)
        let faces: [([f32; 3], [f32; 3]); 6] = [
            ([1.0, 0.0, 0.0], [0.0, 0.0, -1.0]),
            ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
            ([0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
            ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0]),
            ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
            ([0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]),
        ];
        for (n, t) in faces {
            let nv = glam::Vec3::from(n);
            let tv = glam::Vec3::from(t);
            let bv = nv.cross(tv);
            let base = m.vertices.len() as u32;
            for (u, v) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
                let p = nv + tv * (2.0 * u - 1.0) + bv * (2.0 * v - 1.0);
                m.vertices.push(Vertex {
                    position: p.into(),
                    normal: n,
                    tangent: [t[0], t[1], t[2], 1.0],
                    uv: [u, 1.0 - v],
                    color: [1.0; 4],
                });
            }
            m.indices.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
        m
    }

    /// A torus around the Y axis with major radius 1 and minor radius 0.35.
    pub fn torus(segments: u32) -> Mesh {
        let (major, minor) = (1.0f32, 0.35f32);
        let around = segments.max(3);
        let tube = (segments / 2).max(3);
        let mut m = Mesh::default();
        for i in 0..=around {
            let u = i as f32 / around as f32;
            let (sp, cp) = (u * TAU).sin_cos();
            for j in 0..=tube {
                let v = j as f32 / tube as f32;
                let (st, ct) = (v * TAU).sin_cos();
                let n = [ct * sp, st, ct * cp];
                let p = [(major + minor * ct) * sp, minor * st, (major + minor * ct) * cp];
                m.vertices.push(Vertex {
                    position: p,
                    normal: n,
                    tangent: [cp, 0.0, -sp, 1.0],
                    uv: [u, v],
                    color: [1.0; 4],
                });
            }
        }
        let row = tube + 1;
        for i in 0..around {
            for j in 0..tube {
                let a = i * row + j;
                let b = a + row;
                m.indices.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
            }
        }
        m
    }
}

/// The MikkTSpace view of an indexed triangle mesh.
struct MikkGeometry<'a> {
    mesh: &'a mut Mesh,
}

impl bevy_mikktspace::Geometry for MikkGeometry<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.indices.len() / 3
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.vertices[self.mesh.indices[face * 3 + vert] as usize].position
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.vertices[self.mesh.indices[face * 3 + vert] as usize].normal
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.mesh.vertices[self.mesh.indices[face * 3 + vert] as usize].uv
    }
    fn set_tangent(&mut self, tangent_space: Option<bevy_mikktspace::TangentSpace>, face: usize, vert: usize) {
        let Some(ts) = tangent_space else { return };
        let [x, y, z, w] = ts.tangent_encoded();
        // glTF's UV origin is the top-left corner (v grows downwards in the image) while
        // MikkTSpace's bitangent follows increasing v, so the handedness flips: the bitangent
        // cross(n, t)·w must point up the image, as the shader and glTF normal maps expect.
        self.mesh.vertices[self.mesh.indices[face * 3 + vert] as usize].tangent = [x, y, z, -w];
    }
}

impl Mesh {
    /// Replaces every tangent with the MikkTSpace tangent (xyz, handedness in w, glTF's
    /// convention). Vertices shared by faces with different tangent frames keep the last one
    /// written, so split vertices along UV seams first; glTF exporters already do.
    pub fn generate_tangents(&mut self) {
        // The generator reports no errors (its error type is empty).
        let _ = bevy_mikktspace::generate_tangents(&mut MikkGeometry { mesh: self });
    }

    /// Replaces every normal with the area-weighted average of the faces sharing the vertex
    /// (smooth shading across shared vertices; a mesh without shared vertices stays faceted).
    pub fn compute_smooth_normals(&mut self) {
        let mut sums = vec![glam::Vec3::ZERO; self.vertices.len()];
        for tri in self.indices.chunks_exact(3) {
            let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| glam::Vec3::from(self.vertices[i as usize].position));
            // The cross product's length is twice the area: the weighting comes for free.
            let face = (b - a).cross(c - a);
            for &i in tri {
                sums[i as usize] += face;
            }
        }
        for (v, n) in self.vertices.iter_mut().zip(sums) {
            v.normal = n.try_normalize().unwrap_or(glam::Vec3::Y).into();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn check_winding_faces_outward(m: &Mesh) {
        for tri in m.indices.chunks(3) {
            let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| Vec3::from(m.vertices[i as usize].position));
            let face = (b - a).cross(c - a);
            if face.length() < 1e-9 {
                continue;
            }
            let n: Vec3 = tri.iter().map(|&i| Vec3::from(m.vertices[i as usize].normal)).sum();
            assert!(face.dot(n) > 0.0, "triangle {tri:?} winds against its normals");
        }
    }

    #[test]
    fn sphere_vertices_are_on_the_unit_sphere_with_exact_normals() {
        let m = Mesh::sphere(DEFAULT_SPHERE_SEGMENTS);
        for v in &m.vertices {
            let p = Vec3::from(v.position);
            assert!((p.length() - 1.0).abs() < 1e-6);
            assert!((Vec3::from(v.normal) - p).length() < 1e-6);
            assert!(Vec3::from_slice(&v.tangent[..3]).dot(p).abs() < 1e-6, "tangent is not tangent");
        }
        check_winding_faces_outward(&m);
    }

    #[test]
    fn builtin_meshes_wind_counter_clockwise_outward() {
        check_winding_faces_outward(&Mesh::cube());
        check_winding_faces_outward(&Mesh::plane());
        check_winding_faces_outward(&Mesh::torus(64));
    }

    #[test]
    fn mikktspace_tangents_follow_u_with_the_shaders_handedness() {
        // The built-in plane's analytic frame is the convention pbr_forward.wgsl uses
        // (tangent +X along u, w = +1): MikkTSpace must reproduce it.
        let analytic = Mesh::plane();
        let mut m = analytic.clone();
        for v in &mut m.vertices {
            v.tangent = [0.0; 4];
        }
        m.generate_tangents();
        for (g, a) in m.vertices.iter().zip(&analytic.vertices) {
            assert!((Vec3::from_slice(&g.tangent[..3]) - Vec3::from_slice(&a.tangent[..3])).length() < 1e-5, "{g:?}");
            assert_eq!(g.tangent[3], a.tangent[3], "handedness");
        }
        // Mirroring the texture in u mirrors the frame: the tangent turns around and w flips.
        for v in &mut m.vertices {
            v.uv[0] = 1.0 - v.uv[0];
        }
        m.generate_tangents();
        for v in &m.vertices {
            assert!((Vec3::from_slice(&v.tangent[..3]) - Vec3::NEG_X).length() < 1e-5, "{v:?}");
            assert_eq!(v.tangent[3], -1.0);
        }
    }

    #[test]
    fn smooth_normals_average_the_faces_around_a_vertex() {
        let mut m = Mesh::sphere(32);
        let exact: Vec<[f32; 3]> = m.vertices.iter().map(|v| v.normal).collect();
        m.compute_smooth_normals();
        // Seam and pole vertices are duplicated, so they only see their own side's faces.
        let inner = m
            .vertices
            .iter()
            .zip(&exact)
            .filter(|(v, _)| v.uv[0] > 0.0 && v.uv[0] < 1.0 && v.uv[1] > 0.05 && v.uv[1] < 0.95);
        for (v, e) in inner {
            assert!(Vec3::from(v.normal).dot(Vec3::from(*e)) > 0.999, "{v:?}");
        }
    }

    #[test]
    fn sphere_silhouette_error_is_subpixel_at_512px() {
        // Radius in pixels of a unit sphere 4 m away under a 30° vertical FOV at 512 px.
        let radius_px = 256.0 / (15f32.to_radians().tan() * (16f32 - 1.0).sqrt());
        let sagitta = radius_px * (1.0 - (PI / DEFAULT_SPHERE_SEGMENTS as f32).cos());
        assert!(sagitta < 0.25, "sagitta {sagitta} px");
    }
}
