#!/usr/bin/env python3
"""Converts the Stanford bunny from the npm package `bunny` into assets/models/bunny.glb.

    python3 scripts/make_bunny.py [path/to/bunny/index.js]

Without a path it fetches the package with `npm pack bunny` into a temporary folder. The mesh
(1839 vertices, 3674 triangles: the low-resolution scan the package ships) is moved so that it
stands on y = 0, centred in x and z, and scaled to 1 m tall; normals are smooth (area-weighted
averages of the faces around each vertex); triangles wind counter-clockwise seen from outside.
The .glb holds one mesh, u16 indices and one material. Standard library only.
"""

import json
import math
import os
import struct
import subprocess
import sys
import tarfile
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "assets", "models", "bunny.glb")


def load(index_js):
    text = open(index_js).read()
    parts = {}
    for stmt in text.split("exports.")[1:]:
        name, value = stmt.split("=", 1)
        parts[name.strip()] = json.loads(value.strip().rstrip(";"))
    return parts["positions"], parts["cells"]


def fetch():
    tmp = tempfile.mkdtemp()
    subprocess.run(["npm", "pack", "bunny@1.0.1", "--silent"], cwd=tmp, check=True, stdout=subprocess.DEVNULL)
    tgz = [f for f in os.listdir(tmp) if f.endswith(".tgz")][0]
    with tarfile.open(os.path.join(tmp, tgz)) as t:
        t.extractall(tmp, filter="data")
    return os.path.join(tmp, "package", "index.js")


def sub(a, b):
    return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def main():
    positions, cells = load(sys.argv[1] if len(sys.argv) > 1 else fetch())
    lo = [min(p[i] for p in positions) for i in range(3)]
    hi = [max(p[i] for p in positions) for i in range(3)]
    scale = 1.0 / (hi[1] - lo[1])
    centre = [(lo[0] + hi[0]) / 2, lo[1], (lo[2] + hi[2]) / 2]
    positions = [[(p[i] - centre[i]) * scale for i in range(3)] for p in positions]
    # Outward winding: the signed volume of a closed-ish mesh is positive for counter-clockwise faces.
    volume = sum(
        sum(a * b for a, b in zip(positions[c[0]], cross(positions[c[1]], positions[c[2]]))) for c in cells
    )
    if volume < 0:
        cells = [[c[0], c[2], c[1]] for c in cells]
    normals = [[0.0, 0.0, 0.0] for _ in positions]
    for c in cells:
        a, b, d = (positions[i] for i in c)
        n = cross(sub(b, a), sub(d, a))  # length = twice the area: area weighting for free
        for i in c:
            for k in range(3):
                normals[i][k] += n[k]
    for n in normals:
        length = math.sqrt(sum(x * x for x in n)) or 1.0
        n[:] = [x / length for x in n] if length > 0 else [0.0, 1.0, 0.0]

    pos_bytes = b"".join(struct.pack("<3f", *p) for p in positions)
    nor_bytes = b"".join(struct.pack("<3f", *n) for n in normals)
    idx_bytes = b"".join(struct.pack("<3H", *c) for c in cells)
    pad = lambda b, fill=b"\0": b + fill * (-len(b) % 4)
    bin_chunk = pad(pos_bytes) + pad(nor_bytes) + pad(idx_bytes)
    o_nor = len(pad(pos_bytes))
    o_idx = o_nor + len(pad(nor_bytes))
    lo = [min(p[i] for p in positions) for i in range(3)]
    hi = [max(p[i] for p in positions) for i in range(3)]
    doc = {
        "asset": {"version": "2.0", "generator": "Kiln scripts/make_bunny.py",
                  "copyright": "Stanford Computer Graphics Laboratory (Stanford 3D Scanning Repository)"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "bunny", "mesh": 0}],
        "meshes": [{"name": "bunny", "primitives": [
            {"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": 0}]}],
        "materials": [{"name": "glazed_ceramic", "pbrMetallicRoughness": {
            "baseColorFactor": [0.82, 0.8, 0.76, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.35}}],
        "buffers": [{"byteLength": len(bin_chunk)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": len(pos_bytes), "target": 34962},
            {"buffer": 0, "byteOffset": o_nor, "byteLength": len(nor_bytes), "target": 34962},
            {"buffer": 0, "byteOffset": o_idx, "byteLength": len(idx_bytes), "target": 34963}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": len(positions), "type": "VEC3", "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5126, "count": len(normals), "type": "VEC3"},
            {"bufferView": 2, "componentType": 5123, "count": 3 * len(cells), "type": "SCALAR"}],
    }
    json_chunk = pad(json.dumps(doc, separators=(",", ":")).encode(), b" ")
    total = 12 + 8 + len(json_chunk) + 8 + len(bin_chunk)
    with open(OUT, "wb") as f:
        f.write(b"glTF" + struct.pack("<II", 2, total))
        f.write(struct.pack("<I", len(json_chunk)) + b"JSON" + json_chunk)
        f.write(struct.pack("<I", len(bin_chunk)) + b"BIN\0" + bin_chunk)
    print(f"wrote {OUT}: {len(positions)} vertices, {len(cells)} triangles, {total} bytes")


if __name__ == "__main__":
    main()
