#!/usr/bin/python3
"""Writes the demo's second scene as a glTF 2.0 file, the way a designer's tool would hand it over:
+Y up, metres, a node hierarchy with transforms, metallic-roughness materials, an emissive lamp
shade (KHR_materials_emissive_strength), a spot light (KHR_lights_punctual), a perspective camera,
and meshes WITHOUT lightmap uvs (slf scene import generates the atlases).

Usage: make_demo_gltf.py OUT.gltf   (standard library only: json, struct, base64, math)
"""
import base64
import json
import math
import struct
import sys


def box(sx, sy, sz, inward=False):
    """A box centred at the origin (glTF axes), 24 vertices with flat normals, 12 triangles."""
    hx, hy, hz = sx / 2, sy / 2, sz / 2
    faces = [((1, 0, 0), (0, 1, 0), (0, 0, 1)), ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
             ((0, 1, 0), (0, 0, 1), (1, 0, 0)), ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
             ((0, 0, 1), (1, 0, 0), (0, 1, 0)), ((0, 0, -1), (0, 1, 0), (1, 0, 0))]
    pos, nrm, idx = [], [], []
    for n, a, b in faces:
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


def main(out_path):
    eye = [1.3, 1.6, 2.1]
    meshes_src = {
        "room": box(4.0, 2.6, 5.0, inward=True),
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

    for name, (pos, nrm, idx) in meshes_src.items():
        p = add_view(struct.pack(f"<{3 * len(pos)}f", *[c for v in pos for c in v]), 34962)
        n = add_view(struct.pack(f"<{3 * len(nrm)}f", *[c for v in nrm for c in v]), 34962)
        i = add_view(struct.pack(f"<{len(idx)}I", *idx), 34963)
        lo = [min(v[k] for v in pos) for k in range(3)]
        hi = [max(v[k] for v in pos) for k in range(3)]
        accessors += [{"bufferView": p, "componentType": 5126, "count": len(pos), "type": "VEC3", "min": lo, "max": hi},
                      {"bufferView": n, "componentType": 5126, "count": len(nrm), "type": "VEC3"},
                      {"bufferView": i, "componentType": 5125, "count": len(idx), "type": "SCALAR"}]
        a = len(accessors) - 3
        mesh_index[name] = len(meshes)
        meshes.append({"name": name, "primitives": [{"attributes": {"POSITION": a, "NORMAL": a + 1}, "indices": a + 2,
                                                      "material": None}]})

    materials = [
        {"name": "plaster", "pbrMetallicRoughness": {"baseColorFactor": [0.75, 0.72, 0.68, 1], "metallicFactor": 0,
                                                     "roughnessFactor": 0.9}},
        {"name": "oak", "pbrMetallicRoughness": {"baseColorFactor": [0.45, 0.3, 0.18, 1], "metallicFactor": 0,
                                                 "roughnessFactor": 0.6}},
        {"name": "chrome", "pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.9, 0.9, 1], "metallicFactor": 1,
                                                    "roughnessFactor": 0.05}},
        {"name": "lamp", "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0},
         "emissiveFactor": [1.0, 0.85, 0.6], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 40}}},
    ]
    for name, mat in (("room", 0), ("table", 1), ("leg", 1), ("ball", 2), ("shade", 3)):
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
        # Camera at the door looking into the room (-Z forward in its frame, rotated about y).
        {"name": "door", "camera": 0, "translation": eye, "rotation": look_rotation(eye, [0.2, 0.8, -0.6])},
        {"name": "spot", "translation": [0.2, 2.5, -0.6], "rotation": [-0.7071068, 0, 0, 0.7071068],
         "extensions": {"KHR_lights_punctual": {"light": 0}}},
    ]
    gltf = {
        "asset": {"version": "2.0", "generator": "slfkit scripts/make_demo_gltf.py"},
        "extensionsUsed": ["KHR_materials_emissive_strength", "KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"name": "spot", "type": "spot", "color": [1, 0.95, 0.9], "intensity": 6,
             "spot": {"innerConeAngle": 0.35, "outerConeAngle": 0.6}}]}},
        "scene": 0,
        "scenes": [{"nodes": [0, 1, 6, 7, 8, 9]}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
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
