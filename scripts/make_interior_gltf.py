#!/usr/bin/python3
"""Writes a small interior as a glTF 2.0 file the way Blender's exporter hands one over (issue 30's
"Blender-style interior"): +Y up, metres, Principled-style materials (base colour, roughness 0.5,
metallic 0: the glTF metallic-roughness BRDF with F0 = 0.04), TEXCOORD_0 on every mesh but NO
lightmap uvs, smooth-shaded meshes split at their seams, one perspective camera, and no punctual
light: the room is lit only by an emissive ceiling panel.

The panel is what makes this room hard for a path tracer, as in the file the issue describes:
  * it is a white (base colour 1.0) double-sided emitter hung 1 cm below the ceiling, so light
    leaves its back, bounces between it and the ceiling through the 1 cm gap and escapes at its rim
    (a bright band on the ceiling around the panel);
  * everything else (coloured walls, a pillow-shaped cushion, a monkey head made of intersecting
    parts, a low table) is lit indirectly or by that one panel.

Usage: make_interior_gltf.py OUT.gltf   (standard library only; beside make_demo_gltf.py)
"""
import base64
import json
import math
import struct
import sys

from make_demo_gltf import look_rotation  # the same camera convention as the demo's glTF room

ROOM = (4.0, 2.7, 4.0)  # x, y (up), z extents in metres; the room spans y in [0, 2.7]
PANEL = (1.2, 0.8)  # the ceiling panel's x and z extents
PANEL_GAP = 0.01  # between the panel and the ceiling


def quad(corner, ea, eb, normal, flip=False):
    """One quad corner + s ea + t eb (s, t in [0, 1]) with a flat normal and [0, 1]^2 uvs."""
    pos = [[corner[i] + s * ea[i] + t * eb[i] for i in range(3)] for s, t in ((0, 0), (1, 0), (1, 1), (0, 1))]
    idx = [0, 1, 2, 0, 2, 3] if not flip else [0, 2, 1, 0, 3, 2]
    return pos, [list(normal)] * 4, [[0, 1], [1, 1], [1, 0], [0, 0]], idx


def merge(parts):
    pos, nrm, uv, idx = [], [], [], []
    for p, n, t, i in parts:
        base = len(pos)
        pos += p
        nrm += n
        uv += t
        idx += [base + k for k in i]
    return pos, nrm, uv, idx


def room_walls():
    """The room's inside as three meshes (the floor and ceiling white, the left wall red, the right
    wall green, the back and front walls white), faces pointing inwards."""
    x, y, z = ROOM[0] / 2, ROOM[1], ROOM[2] / 2
    white = merge([
        quad([-x, 0, z], [2 * x, 0, 0], [0, 0, -2 * z], (0, 1, 0)),  # floor
        quad([-x, y, -z], [2 * x, 0, 0], [0, 0, 2 * z], (0, -1, 0)),  # ceiling
        quad([-x, 0, -z], [2 * x, 0, 0], [0, y, 0], (0, 0, 1)),  # back wall
        quad([x, 0, z], [-2 * x, 0, 0], [0, y, 0], (0, 0, -1)),  # front wall (behind the camera)
    ])
    red = merge([quad([-x, 0, z], [0, 0, -2 * z], [0, y, 0], (1, 0, 0))])
    green = merge([quad([x, 0, -z], [0, 0, 2 * z], [0, y, 0], (-1, 0, 0))])
    return white, red, green


def panel():
    """The emitter: one double-sided quad facing down (its back faces the ceiling)."""
    hx, hz = PANEL[0] / 2, PANEL[1] / 2
    return merge([quad([-hx, 0, -hz], [2 * hx, 0, 0], [0, 0, 2 * hz], (0, -1, 0))])


def grid_surface(f, rings, segments):
    """A closed smooth surface from f(u, v) -> (position, normal), u in [0, 1] around, v in [0, 1]
    pole to pole; one seam at u = 0 / 1 whose vertices are duplicated, as Blender exports a uv seam."""
    pos, nrm, uv, idx = [], [], [], []
    for i in range(rings + 1):
        for j in range(segments + 1):
            u, v = j / segments, i / rings
            p, n = f(u, v)
            pos.append(p)
            nrm.append(n)
            uv.append([u, v])
    for i in range(rings):
        for j in range(segments):
            a, b = i * (segments + 1) + j, (i + 1) * (segments + 1) + j
            if i > 0:
                idx += [a, a + 1, b]
            if i < rings - 1:
                idx += [a + 1, b + 1, b]
    return pos, nrm, uv, idx


def normalize(v):
    n = math.sqrt(sum(c * c for c in v)) or 1.0
    return [c / n for c in v]


def ellipsoid(centre, radii, rings=20, segments=40):
    def f(u, v):
        th, ph = math.pi * v, 2 * math.pi * u
        s = [math.sin(th) * math.cos(ph), math.cos(th), math.sin(th) * math.sin(ph)]
        p = [centre[k] + radii[k] * s[k] for k in range(3)]
        return p, normalize([s[k] / radii[k] for k in range(3)])
    return grid_surface(f, rings, segments)


def pillow(size, e=0.35, rings=32, segments=64):
    """A cushion: a superellipsoid with flattened top and bottom (exponent e < 1 squares it off),
    its normals from the surface's finite differences."""
    def point(u, v):
        th, ph = math.pi * v, 2 * math.pi * u

        def sp(c, ex):
            return math.copysign(abs(c) ** ex, c)
        return [size[0] / 2 * sp(math.sin(th), e) * sp(math.cos(ph), e), size[1] / 2 * sp(math.cos(th), 0.6),
                size[2] / 2 * sp(math.sin(th), e) * sp(math.sin(ph), e)]

    def f(u, v):
        p = point(u, v)
        d = 1e-4
        du = [a - b for a, b in zip(point(u + d, v), point(u - d, v))]
        vv = min(max(v, 2 * d), 1 - 2 * d)
        dv = [a - b for a, b in zip(point(u, vv + d), point(u, vv - d))]
        n = [du[1] * dv[2] - du[2] * dv[1], du[2] * dv[0] - du[0] * dv[2], du[0] * dv[1] - du[1] * dv[0]]
        if v <= 2 * d or v >= 1 - 2 * d:
            n = [0, 1 if v < 0.5 else -1, 0]
        n = normalize(n)
        # The normal must point away from the centre.
        if sum(n[k] * p[k] for k in range(3)) < 0:
            n = [-c for c in n]
        return p, n
    return grid_surface(f, rings, segments)


def monkey_head():
    """A monkey head of intersecting parts, as Suzanne's eyes intersect her head: a skull, a
    muzzle, two ears and two eyes; texels inside the other parts are never seen."""
    parts = [
        ellipsoid([0, 0, 0], [0.15, 0.16, 0.14]),  # skull
        ellipsoid([0, -0.06, 0.09], [0.11, 0.07, 0.08]),  # muzzle
        ellipsoid([0.16, 0.02, -0.01], [0.05, 0.07, 0.02], 12, 24),  # ears
        ellipsoid([-0.16, 0.02, -0.01], [0.05, 0.07, 0.02], 12, 24),
        ellipsoid([0.055, 0.04, 0.115], [0.035, 0.035, 0.03], 12, 24),  # eyes
        ellipsoid([-0.055, 0.04, 0.115], [0.035, 0.035, 0.03], 12, 24),
    ]
    return merge(parts)


def box(sx, sy, sz):
    hx, hy, hz = sx / 2, sy / 2, sz / 2
    return merge([
        quad([-hx, hy, hz], [2 * hx, 0, 0], [0, 0, -2 * hz], (0, 1, 0)),
        quad([-hx, -hy, -hz], [2 * hx, 0, 0], [0, 0, 2 * hz], (0, -1, 0)),
        quad([-hx, -hy, hz], [2 * hx, 0, 0], [0, 2 * hy, 0], (0, 0, 1)),
        quad([hx, -hy, -hz], [-2 * hx, 0, 0], [0, 2 * hy, 0], (0, 0, -1)),
        quad([hx, -hy, hz], [0, 0, -2 * hz], [0, 2 * hy, 0], (1, 0, 0)),
        quad([-hx, -hy, -hz], [0, 0, 2 * hz], [0, 2 * hy, 0], (-1, 0, 0)),
    ])


def principled(name, colour, roughness=0.5, **extra):
    m = {"name": name, "pbrMetallicRoughness": {"baseColorFactor": list(colour) + [1.0], "metallicFactor": 0.0,
                                                "roughnessFactor": roughness}}
    m.update(extra)
    return m


def main(out_path):
    white, red, green = room_walls()
    meshes_src = {"walls": white, "red wall": red, "green wall": green, "panel": panel(),
                  "cushion": pillow((0.5, 0.16, 0.4)), "monkey": monkey_head(), "table": box(0.9, 0.05, 0.6),
                  "leg": box(0.05, 0.4, 0.05)}
    materials = [
        principled("White", (0.8, 0.8, 0.8)),
        principled("Red", (0.7, 0.08, 0.06)),
        principled("Green", (0.1, 0.55, 0.12)),
        principled("Emitter", (1.0, 1.0, 1.0), doubleSided=True, emissiveFactor=[1.0, 1.0, 1.0],
                   extensions={"KHR_materials_emissive_strength": {"emissiveStrength": 12.0}}),
        principled("Fabric", (0.2, 0.3, 0.65), roughness=0.9),
        principled("Monkey", (0.8, 0.55, 0.3), roughness=0.4),
        principled("Wood", (0.45, 0.3, 0.18), roughness=0.6),
    ]
    material_of = {"walls": 0, "red wall": 1, "green wall": 2, "panel": 3, "cushion": 4, "monkey": 5, "table": 6,
                   "leg": 6}

    blob = bytearray()
    views, accessors, meshes, mesh_index = [], [], [], {}

    def add_view(data, target):
        while len(blob) % 4:
            blob.append(0)
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data), "target": target})
        blob.extend(data)
        return len(views) - 1

    for name, (pos, nrm, uv, idx) in meshes_src.items():
        p = add_view(struct.pack(f"<{3 * len(pos)}f", *[c for v in pos for c in v]), 34962)
        n = add_view(struct.pack(f"<{3 * len(nrm)}f", *[c for v in nrm for c in v]), 34962)
        t = add_view(struct.pack(f"<{2 * len(uv)}f", *[c for v in uv for c in v]), 34962)
        i = add_view(struct.pack(f"<{len(idx)}H" if len(pos) < 65536 else f"<{len(idx)}I", *idx), 34963)
        lo = [min(v[k] for v in pos) for k in range(3)]
        hi = [max(v[k] for v in pos) for k in range(3)]
        a = len(accessors)
        accessors += [{"bufferView": p, "componentType": 5126, "count": len(pos), "type": "VEC3", "min": lo, "max": hi},
                      {"bufferView": n, "componentType": 5126, "count": len(nrm), "type": "VEC3"},
                      {"bufferView": t, "componentType": 5126, "count": len(uv), "type": "VEC2"},
                      {"bufferView": i, "componentType": 5123 if len(pos) < 65536 else 5125, "count": len(idx),
                       "type": "SCALAR"}]
        mesh_index[name] = len(meshes)
        meshes.append({"name": name, "primitives": [{
            "attributes": {"POSITION": a, "NORMAL": a + 1, "TEXCOORD_0": a + 2}, "indices": a + 3,
            "material": material_of[name]}]})

    eye = [1.2, 1.45, 1.85]
    nodes = [
        {"name": "Walls", "mesh": mesh_index["walls"]},
        {"name": "Red wall", "mesh": mesh_index["red wall"]},
        {"name": "Green wall", "mesh": mesh_index["green wall"]},
        {"name": "Panel", "mesh": mesh_index["panel"], "translation": [0, ROOM[1] - PANEL_GAP, -0.3]},
        {"name": "Table", "mesh": mesh_index["table"], "translation": [0.1, 0.425, -0.5], "children": [5, 6, 7, 8]},
        {"name": "Leg.001", "mesh": mesh_index["leg"], "translation": [-0.4, -0.225, 0.25]},
        {"name": "Leg.002", "mesh": mesh_index["leg"], "translation": [0.4, -0.225, 0.25]},
        {"name": "Leg.003", "mesh": mesh_index["leg"], "translation": [-0.4, -0.225, -0.25]},
        {"name": "Leg.004", "mesh": mesh_index["leg"], "translation": [0.4, -0.225, -0.25]},
        {"name": "Cushion", "mesh": mesh_index["cushion"], "translation": [-0.9, 0.08, 0.1],
         "rotation": [0, math.sin(0.3), 0, math.cos(0.3)]},
        {"name": "Suzanne", "mesh": mesh_index["monkey"], "translation": [0.15, 0.6, -0.45],
         "rotation": [0, math.sin(0.2), 0, math.cos(0.2)]},
        {"name": "Camera", "camera": 0, "translation": eye, "rotation": look_rotation(eye, [-0.2, 0.9, -0.8])},
    ]
    gltf = {
        "asset": {"version": "2.0", "generator": "slfkit scripts/make_interior_gltf.py (Blender-style export)"},
        "extensionsUsed": ["KHR_materials_emissive_strength"],
        "scene": 0,
        "scenes": [{"name": "Scene", "nodes": [0, 1, 2, 3, 4, 9, 10, 11]}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
        "cameras": [{"name": "Camera", "type": "perspective",
                     "perspective": {"yfov": 0.9, "aspectRatio": 1.6, "znear": 0.1, "zfar": 100}}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": len(blob),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(blob)).decode()}],
    }
    with open(out_path, "w") as f:
        json.dump(gltf, f, indent=1)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: make_interior_gltf.py OUT.gltf")
    main(sys.argv[1])
