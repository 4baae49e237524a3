//! Writes the small glTF test models into `assets/models/`.
//!
//! `cargo run --example make_gltf`. Every file is built here from numbers (no downloaded data)
//! with serde_json, so each exercises a known part of the format with known answers:
//!
//! | file | exercises |
//! | --- | --- |
//! | `textured_cube.gltf` + `.bin` + PNGs | external buffer and images, u16 indices, no TANGENT (MikkTSpace), base colour, packed occlusion/roughness/metallic, normal map |
//! | `two_nodes.gltf` | data-URI buffer, a parent and a child node (TRS and matrix), two meshes, three primitives, u8/u32/no indices, COLOR_0, two materials, a camera and a point light |
//! | `embedded_textures.glb` | binary container with PNGs in buffer views, a nearest/clamp/mirror sampler, KHR_texture_transform, emissive texture and KHR_materials_emissive_strength |
//! | `mask_quad.gltf` | data-URI image with a checker alpha, alphaMode MASK, doubleSided |
//! | `blend_quads.gltf` | two overlapping half-transparent quads listed front first (BLEND) |
//! | `normal_tilt.gltf` | a quad whose normal map tilts every normal toward +u and image-up |
//! | `three_lights.gltf` | KHR_lights_punctual's three kinds on nodes: a ranged point light, a spot with its cone turned 45° down by its node, a directional light turned straight down under a parent, over a floor quad |

use std::path::Path;

use image::{Rgba, RgbaImage};
use serde_json::{Value, json};

/// A growing binary buffer with its views and accessors.
#[derive(Default)]
struct Buffer {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Buffer {
    fn align(&mut self) {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
    }

    fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        self.align();
        let mut v = json!({ "buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len() });
        if let Some(t) = target {
            v["target"] = json!(t);
        }
        self.bin.extend_from_slice(bytes);
        self.views.push(v);
        self.views.len() - 1
    }

    /// A float accessor of `n`-component elements; POSITION needs min and max.
    fn floats(&mut self, data: &[f32], n: usize, bounds: bool) -> usize {
        let ty = ["", "SCALAR", "VEC2", "VEC3", "VEC4"][n];
        let bytes: Vec<u8> = data.iter().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.view(&bytes, Some(34962));
        let mut a = json!({ "bufferView": view, "componentType": 5126, "count": data.len() / n, "type": ty });
        if bounds {
            let min: Vec<f32> =
                (0..n).map(|c| data.iter().skip(c).step_by(n).copied().fold(f32::MAX, f32::min)).collect();
            let max: Vec<f32> =
                (0..n).map(|c| data.iter().skip(c).step_by(n).copied().fold(f32::MIN, f32::max)).collect();
            a["min"] = json!(min);
            a["max"] = json!(max);
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    /// An index accessor stored as u8 (5121), u16 (5123) or u32 (5125).
    fn indices(&mut self, data: &[u32], component: u32) -> usize {
        let bytes: Vec<u8> = match component {
            5121 => data.iter().map(|&i| i as u8).collect(),
            5123 => data.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(),
            _ => data.iter().flat_map(|&i| i.to_le_bytes()).collect(),
        };
        let view = self.view(&bytes, Some(34963));
        self.accessors
            .push(json!({ "bufferView": view, "componentType": component, "count": data.len(), "type": "SCALAR" }));
        self.accessors.len() - 1
    }

    fn data_uri(&self) -> String {
        format!("data:application/octet-stream;base64,{}", base64(&self.bin))
    }
}

fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(A[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

fn png(img: &RgbaImage) -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).expect("encode PNG");
    out.into_inner()
}

/// Positions, normals and UVs of a w×h quad in the XY plane facing +Z, centred on `centre`.
/// UV (0, 0) is the top-left corner, as glTF's images are laid out.
fn quad(w: f32, h: f32, centre: [f32; 3]) -> (Vec<f32>, Vec<f32>, Vec<f32>, Vec<u32>) {
    let [cx, cy, cz] = centre;
    let corners = [(-1.0, 1.0, 0.0, 0.0), (1.0, 1.0, 1.0, 0.0), (1.0, -1.0, 1.0, 1.0), (-1.0, -1.0, 0.0, 1.0)];
    let mut p = Vec::new();
    let mut n = Vec::new();
    let mut t = Vec::new();
    for (x, y, u, v) in corners {
        p.extend([cx + x * w * 0.5, cy + y * h * 0.5, cz]);
        n.extend([0.0, 0.0, 1.0]);
        t.extend([u, v]);
    }
    // Counter-clockwise seen from +Z.
    (p, n, t, vec![0, 3, 2, 0, 2, 1])
}

fn write_gltf(path: &Path, doc: &Value) {
    std::fs::write(path, serde_json::to_string_pretty(doc).unwrap() + "\n").unwrap();
    println!("wrote {}", path.display());
}

fn write_glb(path: &Path, doc: &Value, bin: &[u8]) {
    let mut json = serde_json::to_vec(doc).unwrap();
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let mut bin = bin.to_vec();
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    std::fs::write(path, out).unwrap();
    println!("wrote {}", path.display());
}

fn asset() -> Value {
    json!({ "version": "2.0", "generator": "Kiln examples/make_gltf.rs" })
}

fn encode_normal(n: [f32; 3]) -> [u8; 3] {
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    n.map(|c| ((c / len * 0.5 + 0.5) * 255.0).round() as u8)
}

fn textured_cube(dir: &Path) {
    const S: u32 = 32;
    // Albedo: a two-colour checker of 4×4 cells (sRGB-encoded).
    let albedo = RgbaImage::from_fn(S, S, |x, y| {
        if (x / 8 + y / 8) % 2 == 0 { Rgba([200, 90, 40, 255]) } else { Rgba([230, 220, 200, 255]) }
    });
    // Normal map: rounded bumps, OpenGL convention (green = image up), from h = sin·sin.
    let normal = RgbaImage::from_fn(S, S, |x, y| {
        let k = std::f32::consts::TAU / 16.0;
        let (fx, fy) = (x as f32 + 0.5, y as f32 + 0.5);
        let dhdx = 0.6 * (k * fx).cos() * (k * fy).sin();
        let dhdy = 0.6 * (k * fx).sin() * (k * fy).cos();
        // Image y grows downwards, tangent-space +Y points up the image: ∂h/∂(up) = −∂h/∂y.
        let [r, g, b] = encode_normal([-dhdx, dhdy, 1.0]);
        Rgba([r, g, b, 255])
    });
    // Packed ORM: R occlusion (darker on cell borders), G roughness, B metallic (stripes).
    let orm = RgbaImage::from_fn(S, S, |x, y| {
        let border = x % 8 == 0 || y % 8 == 0;
        Rgba([
            if border { 120 } else { 255 },
            if (x / 8) % 2 == 0 { 70 } else { 200 },
            if y < 16 { 0 } else { 255 },
            255,
        ])
    });
    for (name, img) in [("albedo", &albedo), ("normal", &normal), ("orm", &orm)] {
        img.save(dir.join(format!("textured_cube_{name}.png"))).unwrap();
    }
    // The cube of edge 2, four vertices per face; the frame (n, t = +u, b = image up).
    let faces: [([f32; 3], [f32; 3]); 6] = [
        ([1.0, 0.0, 0.0], [0.0, 0.0, -1.0]),
        ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
        ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0]),
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
        ([0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]),
    ];
    let (mut p, mut n, mut uv, mut idx) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (fi, (nv, tv)) in faces.iter().enumerate() {
        let bv = [nv[1] * tv[2] - nv[2] * tv[1], nv[2] * tv[0] - nv[0] * tv[2], nv[0] * tv[1] - nv[1] * tv[0]];
        for (u, v) in [(0.0f32, 1.0f32), (1.0, 1.0), (1.0, 0.0), (0.0, 0.0)] {
            // v = 1 at the bottom of the image, so "up the image" is +b.
            let (su, sv) = (2.0 * u - 1.0, 1.0 - 2.0 * v);
            for c in 0..3 {
                p.push(nv[c] + tv[c] * su + bv[c] * sv);
            }
            n.extend_from_slice(nv);
            uv.extend([u, v]);
        }
        let b = 4 * fi as u32;
        idx.extend([b, b + 1, b + 2, b, b + 2, b + 3]);
    }
    let mut buf = Buffer::default();
    let pos = buf.floats(&p, 3, true);
    let nor = buf.floats(&n, 3, false);
    let tex = buf.floats(&uv, 2, false);
    let ind = buf.indices(&idx, 5123);
    let doc = json!({
        "asset": asset(),
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "name": "cube", "mesh": 0 }],
        "meshes": [{ "name": "cube", "primitives": [{
            "attributes": { "POSITION": pos, "NORMAL": nor, "TEXCOORD_0": tex },
            "indices": ind, "material": 0 }] }],
        "materials": [{
            "name": "tiles",
            "pbrMetallicRoughness": {
                "baseColorTexture": { "index": 0 },
                "metallicRoughnessTexture": { "index": 2 },
                "metallicFactor": 1.0, "roughnessFactor": 1.0 },
            "normalTexture": { "index": 1, "scale": 1.0 },
            "occlusionTexture": { "index": 2, "strength": 0.8 } }],
        "textures": [{ "source": 0, "sampler": 0 }, { "source": 1, "sampler": 0 }, { "source": 2, "sampler": 0 }],
        "samplers": [{ "magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497 }],
        "images": [
            { "uri": "textured_cube_albedo.png" },
            { "uri": "textured_cube_normal.png" },
            { "uri": "textured_cube_orm.png" }],
        "buffers": [{ "uri": "textured_cube.bin", "byteLength": buf.bin.len() }],
        "bufferViews": buf.views,
        "accessors": buf.accessors,
    });
    std::fs::write(dir.join("textured_cube.bin"), &buf.bin).unwrap();
    write_gltf(&dir.join("textured_cube.gltf"), &doc);
}

fn two_nodes(dir: &Path) {
    let mut buf = Buffer::default();
    // Mesh 0: one non-indexed triangle with vertex colours (red, green, blue).
    let tri_p = buf.floats(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0], 3, true);
    let tri_c = buf.floats(&[1.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0], 4, false);
    // Mesh 1, primitive 0: a quad with u8 indices; primitive 1: a triangle with u32 indices.
    let (qp, qn, quv, qi) = quad(1.0, 1.0, [0.0, 0.0, 0.0]);
    let quad_p = buf.floats(&qp, 3, true);
    let quad_n = buf.floats(&qn, 3, false);
    let quad_uv = buf.floats(&quv, 2, false);
    let quad_i = buf.indices(&qi, 5121);
    let tri2_i = buf.indices(&[0, 1, 2], 5125);
    let half = std::f32::consts::FRAC_1_SQRT_2;
    let doc = json!({
        "asset": asset(),
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": { "KHR_lights_punctual": { "lights": [
            { "name": "bulb", "type": "point", "color": [1.0, 0.9, 0.8], "intensity": 20.0, "range": 10.0 },
            { "name": "sun", "type": "directional", "intensity": 3.0 }] } },
        "scene": 0,
        "scenes": [{ "nodes": [0, 2, 3] }],
        "nodes": [
            // 90° about +Y, then 1 m along +X.
            { "name": "parent", "mesh": 0, "translation": [1.0, 0.0, 0.0], "rotation": [0.0, half, 0.0, half], "children": [1] },
            // Column-major: scale 0.5, then 2 m along +Y (in the parent's frame).
            { "name": "child", "mesh": 1, "matrix": [0.5, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 2.0, 0.0, 1.0] },
            { "name": "camera", "camera": 0, "translation": [0.0, 1.0, 5.0] },
            { "name": "bulb", "translation": [0.0, 3.0, 1.0], "extensions": { "KHR_lights_punctual": { "light": 0 } } }],
        "cameras": [{ "type": "perspective", "perspective": { "yfov": 0.6, "znear": 0.1, "zfar": 50.0 } }],
        "meshes": [
            { "name": "triangle", "primitives": [{ "attributes": { "POSITION": tri_p, "COLOR_0": tri_c }, "material": 0 }] },
            { "name": "quad_and_triangle", "primitives": [
                { "attributes": { "POSITION": quad_p, "NORMAL": quad_n, "TEXCOORD_0": quad_uv }, "indices": quad_i, "material": 1 },
                { "attributes": { "POSITION": quad_p }, "indices": tri2_i, "material": 0 }] }],
        "materials": [
            { "name": "red", "pbrMetallicRoughness": { "baseColorFactor": [1.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.5 }, "doubleSided": true },
            { "name": "green", "pbrMetallicRoughness": { "baseColorFactor": [0.0, 1.0, 0.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.8 } }],
        "buffers": [{ "uri": buf.data_uri(), "byteLength": buf.bin.len() }],
        "bufferViews": buf.views,
        "accessors": buf.accessors,
    });
    write_gltf(&dir.join("two_nodes.gltf"), &doc);
}

fn embedded_textures(dir: &Path) {
    // Albedo: four coloured quadrants; emissive: a white cross on black.
    let albedo = RgbaImage::from_fn(8, 8, |x, y| match (x < 4, y < 4) {
        (true, true) => Rgba([255, 0, 0, 255]),
        (false, true) => Rgba([0, 255, 0, 255]),
        (true, false) => Rgba([0, 0, 255, 255]),
        (false, false) => Rgba([255, 255, 255, 255]),
    });
    let emissive = RgbaImage::from_fn(8, 8, |x, y| {
        if x == 3 || x == 4 || y == 3 || y == 4 { Rgba([255; 4]) } else { Rgba([0, 0, 0, 255]) }
    });
    let mut buf = Buffer::default();
    let (qp, qn, quv, qi) = quad(2.0, 2.0, [0.0, 0.0, 0.0]);
    let pos = buf.floats(&qp, 3, true);
    let nor = buf.floats(&qn, 3, false);
    let tex = buf.floats(&quv, 2, false);
    let ind = buf.indices(&qi, 5123);
    let img0 = buf.view(&png(&albedo), None);
    let img1 = buf.view(&png(&emissive), None);
    buf.align();
    let doc = json!({
        "asset": asset(),
        "extensionsUsed": ["KHR_texture_transform", "KHR_materials_emissive_strength"],
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "name": "panel", "mesh": 0 }],
        "meshes": [{ "name": "panel", "primitives": [{
            "attributes": { "POSITION": pos, "NORMAL": nor, "TEXCOORD_0": tex }, "indices": ind, "material": 0 }] }],
        "materials": [{
            "name": "embedded",
            "pbrMetallicRoughness": {
                "baseColorTexture": { "index": 0, "extensions": { "KHR_texture_transform": { "offset": [0.5, 0.0], "scale": [2.0, 2.0], "rotation": 0.0 } } },
                "metallicFactor": 0.0, "roughnessFactor": 0.6 },
            "emissiveTexture": { "index": 1 },
            "emissiveFactor": [1.0, 0.5, 0.25],
            "extensions": { "KHR_materials_emissive_strength": { "emissiveStrength": 4.0 } } }],
        "textures": [{ "source": 0, "sampler": 0 }, { "source": 1, "sampler": 0 }],
        "samplers": [{ "magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33648 }],
        "images": [
            { "bufferView": img0, "mimeType": "image/png" },
            { "bufferView": img1, "mimeType": "image/png" }],
        "buffers": [{ "byteLength": buf.bin.len() }],
        "bufferViews": buf.views,
        "accessors": buf.accessors,
    });
    write_glb(&dir.join("embedded_textures.glb"), &doc, &buf.bin);
}

fn mask_quad(dir: &Path) {
    // 4×4 cells, alternately opaque and fully transparent.
    let img = RgbaImage::from_fn(16, 16, |x, y| {
        if (x / 4 + y / 4) % 2 == 0 { Rgba([240, 240, 240, 255]) } else { Rgba([240, 240, 240, 0]) }
    });
    let mut buf = Buffer::default();
    let (qp, qn, quv, qi) = quad(2.0, 2.0, [0.0, 0.0, 0.0]);
    let pos = buf.floats(&qp, 3, true);
    let nor = buf.floats(&qn, 3, false);
    let tex = buf.floats(&quv, 2, false);
    let ind = buf.indices(&qi, 5123);
    let doc = json!({
        "asset": asset(),
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "name": "quad", "mesh": 0 }],
        "meshes": [{ "name": "quad", "primitives": [{
            "attributes": { "POSITION": pos, "NORMAL": nor, "TEXCOORD_0": tex }, "indices": ind, "material": 0 }] }],
        "materials": [{
            "name": "checker_mask",
            "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 }, "metallicFactor": 0.0, "roughnessFactor": 0.9 },
            "alphaMode": "MASK", "alphaCutoff": 0.5, "doubleSided": true }],
        "textures": [{ "source": 0, "sampler": 0 }],
        // Nearest, so that the cut edges fall exactly on the cell borders.
        "samplers": [{ "magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33071 }],
        "images": [{ "uri": format!("data:image/png;base64,{}", base64(&png(&img))) }],
        "buffers": [{ "uri": buf.data_uri(), "byteLength": buf.bin.len() }],
        "bufferViews": buf.views,
        "accessors": buf.accessors,
    });
    write_gltf(&dir.join("mask_quad.gltf"), &doc);
}

fn blend_quads(dir: &Path) {
    let mut buf = Buffer::default();
    let (fp, fnrm, _, fi) = quad(2.0, 2.0, [0.0, 0.0, 0.0]);
    let (bp, _, _, _) = quad(2.0, 2.0, [0.0, 0.0, -1.0]);
    let front = buf.floats(&fp, 3, true);
    let normals = buf.floats(&fnrm, 3, false);
    let back = buf.floats(&bp, 3, true);
    let ind = buf.indices(&fi, 5123);
    let doc = json!({
        "asset": asset(),
        "scene": 0,
        "scenes": [{ "nodes": [0, 1] }],
        // The front quad is listed first: only sorting draws the back one first.
        "nodes": [{ "name": "front", "mesh": 0 }, { "name": "back", "mesh": 1 }],
        "meshes": [
            { "name": "front", "primitives": [{ "attributes": { "POSITION": front, "NORMAL": normals }, "indices": ind, "material": 0 }] },
            { "name": "back", "primitives": [{ "attributes": { "POSITION": back, "NORMAL": normals }, "indices": ind, "material": 1 }] }],
        "materials": [
            { "name": "red_glass", "alphaMode": "BLEND", "emissiveFactor": [1.0, 0.0, 0.0],
              "pbrMetallicRoughness": { "baseColorFactor": [0.0, 0.0, 0.0, 0.5], "metallicFactor": 0.0, "roughnessFactor": 1.0 } },
            { "name": "blue_glass", "alphaMode": "BLEND", "emissiveFactor": [0.0, 0.0, 1.0],
              "pbrMetallicRoughness": { "baseColorFactor": [0.0, 0.0, 0.0, 0.5], "metallicFactor": 0.0, "roughnessFactor": 1.0 } }],
        "buffers": [{ "uri": buf.data_uri(), "byteLength": buf.bin.len() }],
        "bufferViews": buf.views,
        "accessors": buf.accessors,
    });
    write_gltf(&dir.join("blend_quads.gltf"), &doc);
}

fn normal_tilt(dir: &Path) {
    // Every texel's normal leans 40° from the surface normal, halfway between +u and image-up.
    let (s, c) = 40f32.to_radians().sin_cos();
    let [r, g, b] = encode_normal([s * std::f32::consts::FRAC_1_SQRT_2, s * std::f32::consts::FRAC_1_SQRT_2, c]);
    let img = RgbaImage::from_pixel(4, 4, Rgba([r, g, b, 255]));
    let mut buf = Buffer::default();
    let (qp, qn, quv, qi) = quad(2.0, 2.0, [0.0, 0.0, 0.0]);
    let pos = buf.floats(&qp, 3, true);
    let nor = buf.floats(&qn, 3, false);
    let tex = buf.floats(&quv, 2, false);
    let ind = buf.indices(&qi, 5123);
    let doc = json!({
        "asset": asset(),
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "name": "plane", "mesh": 0 }],
        "meshes": [{ "name": "plane", "primitives": [{
            "attributes": { "POSITION": pos, "NORMAL": nor, "TEXCOORD_0": tex }, "indices": ind, "material": 0 }] }],
        "materials": [{
            "name": "tilted",
            "pbrMetallicRoughness": { "baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0 },
            "normalTexture": { "index": 0 } }],
        "textures": [{ "source": 0 }],
        "images": [{ "uri": format!("data:image/png;base64,{}", base64(&png(&img))) }],
        "buffers": [{ "uri": buf.data_uri(), "byteLength": buf.bin.len() }],
        "bufferViews": buf.views,
        "accessors": buf.accessors,
    });
    write_gltf(&dir.join("normal_tilt.gltf"), &doc);
}

fn three_lights(dir: &Path) {
    let mut buf = Buffer::default();
    let (qp, qn, quv, qi) = quad(4.0, 4.0, [0.0, 0.0, 0.0]);
    let quad_p = buf.floats(&qp, 3, true);
    let quad_n = buf.floats(&qn, 3, false);
    let quad_uv = buf.floats(&quv, 2, false);
    let quad_i = buf.indices(&qi, 5121);
    let half = std::f32::consts::FRAC_1_SQRT_2;
    // sin and cos of 22.5°: a quaternion of −45° about +X.
    let (s, c) = (0.382_683_43f32, 0.923_879_5f32);
    let doc = json!({
        "asset": asset(),
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": { "KHR_lights_punctual": { "lights": [
            { "name": "bulb", "type": "point", "color": [1.0, 0.5, 0.25], "intensity": 20.0, "range": 10.0 },
            { "name": "spot", "type": "spot", "intensity": 40.0,
              "spot": { "innerConeAngle": 0.2, "outerConeAngle": 0.6 } },
            { "name": "sun", "type": "directional", "color": [1.0, 1.0, 0.9], "intensity": 3.0 }] } },
        "scene": 0,
        "scenes": [{ "nodes": [0, 1, 2, 3] }],
        "nodes": [
            { "name": "floor", "mesh": 0, "rotation": [-half, 0.0, 0.0, half] },
            { "name": "bulb", "translation": [1.0, 2.0, 0.0], "extensions": { "KHR_lights_punctual": { "light": 0 } } },
            // −Z turned 45° down toward −Y.
            { "name": "spot", "translation": [0.0, 2.0, 1.0], "rotation": [-s, 0.0, 0.0, c],
              "extensions": { "KHR_lights_punctual": { "light": 1 } } },
            // The parent turns −Z straight down; the sun inherits it.
            { "name": "sun_parent", "rotation": [-half, 0.0, 0.0, half], "children": [4] },
            { "name": "sun", "translation": [0.0, 0.0, 5.0], "extensions": { "KHR_lights_punctual": { "light": 2 } } }],
        "meshes": [{ "name": "floor", "primitives": [
            { "attributes": { "POSITION": quad_p, "NORMAL": quad_n, "TEXCOORD_0": quad_uv }, "indices": quad_i, "material": 0 }] }],
        "materials": [{ "name": "grey", "pbrMetallicRoughness": { "baseColorFactor": [0.5, 0.5, 0.5, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.7 } }],
        "buffers": [{ "uri": buf.data_uri(), "byteLength": buf.bin.len() }],
        "bufferViews": buf.views,
        "accessors": buf.accessors,
    });
    write_gltf(&dir.join("three_lights.gltf"), &doc);
}

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/models");
    std::fs::create_dir_all(&dir).expect("create assets/models");
    textured_cube(&dir);
    two_nodes(&dir);
    embedded_textures(&dir);
    mask_quad(&dir);
    blend_quads(&dir);
    normal_tilt(&dir);
    three_lights(&dir);
}
