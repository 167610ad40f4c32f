#!/usr/bin/python3
"""Writes the demo's second scene as a glTF 2.0 file, the way a designer's tool would hand it over:
+Y up, metres, a node hierarchy with transforms, metallic-roughness materials, an emissive lamp
shade (KHR_materials_emissive_strength), a spot light (KHR_lights_punctual), a perspective camera,
textures beside the file (a checker floor tiled by KHR_texture_transform, a striped cushion print,
a detailed picture on the wall; sRGB PNGs, TEXCOORD_0), and meshes WITHOUT lightmap uvs
(slf scene import generates the atlases).

Usage: make_demo_gltf.py OUT.gltf   (standard library only: json, struct, base64, math, zlib)
"""
import base64
import json
import math
import os
import struct
import sys
import zlib


def write_png(path, w, h, pixel):
    """An 8-bit RGB PNG; pixel(x, y) -> (r, g, b)."""
    rows = b"".join(b"\x00" + bytes(c for x in range(w) for c in pixel(x, y)) for y in range(h))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
                chunk(b"IDAT", zlib.compress(rows, 9)) + chunk(b"IEND", b""))


def checker(x, y):
    return (205, 196, 180) if ((x // 32) + (y // 32)) % 2 else (58, 44, 36)


def stripes(x, y):
    u = x / 256.0
    band = int(u * 12) % 3
    base = [(170, 40, 48), (236, 226, 200), (40, 70, 130)][band]
    dot = ((x % 21) - 10) ** 2 + ((y % 21) - 10) ** 2 < 12
    return (250, 240, 210) if dot and band != 1 else base


def picture(x, y):
    """A detailed picture: sky, sun, hills and a lake, 256 x 192."""
    u, v = x / 256.0, y / 192.0
    if (u - 0.72) ** 2 + (v - 0.28) ** 2 < 0.006:
        return (255, 214, 90)
    hill = 0.55 + 0.08 * math.sin(u * 9.0) + 0.04 * math.sin(u * 23.0 + 1.0)
    if v < hill:
        t = v / hill
        return (int(90 + 120 * t), int(150 + 70 * t), int(230 - 20 * t))
    if v < 0.8:
        g = int(90 + 60 * math.sin(u * 40.0) * math.sin(v * 50.0))
        return (40, max(0, min(255, g + 40)), 50)
    ripple = int(20 * math.sin(u * 60.0 + v * 30.0))
    return (30, 80 + ripple, 140 + ripple)


def face_uvs(n):
    """Per-face (s, t) in [0, 1] for a box of 6 faces of 4 vertices each."""
    return [list(uv) for _ in range(n) for uv in ((0, 1), (1, 1), (1, 0), (0, 0))]


def box(sx, sy, sz, inward=False, skip=()):
    """A box centred at the origin (glTF axes), 24 vertices with flat normals, 12 triangles
    (faces whose index is in `skip` left out)."""
    hx, hy, hz = sx / 2, sy / 2, sz / 2
    faces = [((1, 0, 0), (0, 1, 0), (0, 0, 1)), ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
             ((0, 1, 0), (0, 0, 1), (1, 0, 0)), ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
             ((0, 0, 1), (1, 0, 0), (0, 1, 0)), ((0, 0, -1), (0, 1, 0), (1, 0, 0))]
    pos, nrm, idx = [], [], []
    for k, (n, a, b) in enumerate(faces):
        if k in skip:
            continue
        c = [n[i] * (hx, hy, hz)[i] for i in range(3)]
        ea = [a[i] * (hx, hy, hz)[i] for i in range(3)]
        eb = [b[i] * (hx, hy, hz)[i] for i in range(3)]
        base = len(pos)
        for s, t in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            pos.append([c[i] + s * ea[i] + t * eb[i] for i in range(3)])
            nrm.append([-v for v in n] if inward else list(n))
        quad = [base, base + 1, base + 2, base, base + 2, base + 3]
        if inward:
            quad = [base, base + 2, base + 1, base, base + 3, base + 2]
        idx += quad
    return pos, nrm, idx


def sphere(r, rings=24, segments=48):
    pos, nrm, idx = [], [], []
    for i in range(rings + 1):
        th = math.pi * i / rings
        for j in range(segments + 1):
            ph = 2 * math.pi * j / segments
            n = [math.sin(th) * math.cos(ph), math.cos(th), math.sin(th) * math.sin(ph)]
            pos.append([r * v for v in n])
            nrm.append(n)
    for i in range(rings):
        for j in range(segments):
            a, b = i * (segments + 1) + j, (i + 1) * (segments + 1) + j
            if i > 0:
                idx += [a, a + 1, b]
            if i < rings - 1:
                idx += [a + 1, b + 1, b]
    return pos, nrm, idx


def quat_mul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return [aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz]


def look_rotation(eye, target):
    """The node rotation (x, y, z, w) that points a glTF camera (-Z forward, +Y up) at target."""
    d = [target[i] - eye[i] for i in range(3)]
    yaw = math.atan2(-d[0], -d[2])
    pitch = math.atan2(d[1], math.hypot(d[0], d[2]))
    q_yaw = [0, math.sin(yaw / 2), 0, math.cos(yaw / 2)]
    q_pitch = [math.sin(pitch / 2), 0, 0, math.cos(pitch / 2)]
    return quat_mul(q_yaw, q_pitch)


def quad_xz(sx, sz):
    """A quad in the x-z plane facing +y, centred at the origin, uvs [0, 1]^2."""
    hx, hz = sx / 2, sz / 2
    return ([[-hx, 0, hz], [hx, 0, hz], [hx, 0, -hz], [-hx, 0, -hz]], [[0, 1, 0]] * 4, [0, 1, 2, 0, 2, 3],
            [[0, 1], [1, 1], [1, 0], [0, 0]])


def quad_xy(sx, sy):
    """A quad in the x-y plane facing +z, centred at the origin, uvs [0, 1]^2 (v down)."""
    hx, hy = sx / 2, sy / 2
    return ([[-hx, -hy, 0], [hx, -hy, 0], [hx, hy, 0], [-hx, hy, 0]], [[0, 0, 1]] * 4, [0, 1, 2, 0, 2, 3],
            [[0, 1], [1, 1], [1, 0], [0, 0]])


def main(out_path):
    eye = [1.3, 1.6, 2.1]
    folder = os.path.dirname(os.path.abspath(out_path))
    write_png(os.path.join(folder, "floor_checker.png"), 64, 64, checker)
    write_png(os.path.join(folder, "cushion_print.png"), 256, 256, stripes)
    write_png(os.path.join(folder, "picture.png"), 256, 192, picture)
    cushion = box(0.45, 0.1, 0.35)
    meshes_src = {
        "room": box(4.0, 2.6, 5.0, inward=True, skip=(3,)),  # the floor is its own textured mesh
        "floor": quad_xz(4.0, 5.0),
        "picture": quad_xy(0.9, 0.675),
        "cushion": cushion + (face_uvs(6),),
        "table": box(1.2, 0.06, 0.8),
        "leg": box(0.06, 0.7, 0.06),
        "ball": sphere(0.22),
        "shade": sphere(0.12, 12, 24),
    }
    blob = bytearray()
    views, accessors, meshes = [], [], []
    mesh_index = {}

    def add_view(data, target):
        while len(blob) % 4:
            blob.append(0)
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data), "target": target})
        blob.extend(data)
        return len(views) - 1

    for name, src in meshes_src.items():
        pos, nrm, idx = src[0], src[1], src[2]
        uvs = src[3] if len(src) > 3 else None
        p = add_view(struct.pack(f"<{3 * len(pos)}f", *[c for v in pos for c in v]), 34962)
        n = add_view(struct.pack(f"<{3 * len(nrm)}f", *[c for v in nrm for c in v]), 34962)
        i = add_view(struct.pack(f"<{len(idx)}I", *idx), 34963)
        lo = [min(v[k] for v in pos) for k in range(3)]
        hi = [max(v[k] for v in pos) for k in range(3)]
        accessors += [{"bufferView": p, "componentType": 5126, "count": len(pos), "type": "VEC3", "min": lo, "max": hi},
                      {"bufferView": n, "componentType": 5126, "count": len(nrm), "type": "VEC3"},
                      {"bufferView": i, "componentType": 5125, "count": len(idx), "type": "SCALAR"}]
        a = len(accessors) - 3
        attributes = {"POSITION": a, "NORMAL": a + 1}
        if uvs:
            t = add_view(struct.pack(f"<{2 * len(uvs)}f", *[c for v in uvs for c in v]), 34962)
            accessors.append({"bufferView": t, "componentType": 5126, "count": len(uvs), "type": "VEC2"})
            attributes["TEXCOORD_0"] = len(accessors) - 1
        mesh_index[name] = len(meshes)
        meshes.append({"name": name, "primitives": [{"attributes": attributes, "indices": a + 2, "material": None}]})

    materials = [
        {"name": "plaster", "pbrMetallicRoughness": {"baseColorFactor": [0.75, 0.72, 0.68, 1], "metallicFactor": 0,
                                                     "roughnessFactor": 0.9}},
        {"name": "oak", "pbrMetallicRoughness": {"baseColorFactor": [0.45, 0.3, 0.18, 1], "metallicFactor": 0,
                                                 "roughnessFactor": 0.6}},
        {"name": "chrome", "pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.9, 0.9, 1], "metallicFactor": 1,
                                                    "roughnessFactor": 0.05}},
        {"name": "lamp", "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0},
         "emissiveFactor": [1.0, 0.85, 0.6], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 40}}},
        {"name": "floor tiles", "pbrMetallicRoughness": {
            "baseColorTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"scale": [5, 6.25]}}},
            "metallicFactor": 0, "roughnessFactor": 0.8}},
        {"name": "cushion print", "pbrMetallicRoughness": {"baseColorTexture": {"index": 1}, "metallicFactor": 0,
                                                           "roughnessFactor": 1}},
        {"name": "picture", "pbrMetallicRoughness": {"baseColorTexture": {"index": 2}, "metallicFactor": 0,
                                                     "roughnessFactor": 0.9}},
    ]
    for name, mat in (("room", 0), ("table", 1), ("leg", 1), ("ball", 2), ("shade", 3), ("floor", 4), ("cushion", 5),
                      ("picture", 6)):
        meshes[mesh_index[name]]["primitives"][0]["material"] = mat

    # Nodes: y is up. The table is a parent with its legs as children.
    nodes = [
        {"name": "room", "mesh": mesh_index["room"], "translation": [0, 1.3, 0]},
        {"name": "table", "mesh": mesh_index["table"], "translation": [0.2, 0.73, -0.6], "children": [2, 3, 4, 5]},
        {"name": "leg.fl", "mesh": mesh_index["leg"], "translation": [-0.55, -0.38, 0.35]},
        {"name": "leg.fr", "mesh": mesh_index["leg"], "translation": [0.55, -0.38, 0.35]},
        {"name": "leg.bl", "mesh": mesh_index["leg"], "translation": [-0.55, -0.38, -0.35]},
        {"name": "leg.br", "mesh": mesh_index["leg"], "translation": [0.55, -0.38, -0.35]},
        {"name": "ball", "mesh": mesh_index["ball"], "translation": [0.35, 0.98, -0.55]},
        {"name": "lamp shade", "mesh": mesh_index["shade"], "translation": [-1.2, 2.2, -1.5]},
        {"name": "floor", "mesh": mesh_index["floor"], "translation": [0, 0, 0]},
        {"name": "cushion", "mesh": mesh_index["cushion"], "translation": [-0.1, 0.81, -0.5], "rotation": [0, 0.2588190, 0, 0.9659258]},
        {"name": "picture", "mesh": mesh_index["picture"], "translation": [-0.4, 1.5, -2.49]},
        # Camera at the door looking into the room (-Z forward in its frame, rotated about y).
        {"name": "door", "camera": 0, "translation": eye, "rotation": look_rotation(eye, [0.2, 0.8, -0.6])},
        {"name": "spot", "translation": [0.2, 2.5, -0.6], "rotation": [-0.7071068, 0, 0, 0.7071068],
         "extensions": {"KHR_lights_punctual": {"light": 0}}},
    ]
    gltf = {
        "asset": {"version": "2.0", "generator": "slfkit scripts/make_demo_gltf.py"},
        "extensionsUsed": ["KHR_materials_emissive_strength", "KHR_lights_punctual", "KHR_texture_transform"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"name": "spot", "type": "spot", "color": [1, 0.95, 0.9], "intensity": 6,
             "spot": {"innerConeAngle": 0.35, "outerConeAngle": 0.6}}]}},
        "scene": 0,
        "scenes": [{"nodes": [0, 1, 6, 7, 8, 9, 10, 11, 12]}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
        "images": [{"uri": "floor_checker.png"}, {"uri": "cushion_print.png"}, {"uri": "picture.png"}],
        "samplers": [{"wrapS": 10497, "wrapT": 10497}],
        "textures": [{"source": 0, "sampler": 0}, {"source": 1}, {"source": 2}],
        "cameras": [{"name": "door", "type": "perspective",
                     "perspective": {"yfov": 1.0, "aspectRatio": 1.6, "znear": 0.05, "zfar": 50}}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": len(blob),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(blob)).decode()}],
    }
    with open(out_path, "w") as f:
        json.dump(gltf, f, indent=1)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: make_demo_gltf.py OUT.gltf")
    main(sys.argv[1])
