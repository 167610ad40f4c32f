#!/usr/bin/python3
"""Time to error of whole frames: precompute seconds against per-pixel error, both routes.

Usage: time_to_error.py BUILD_DIR OUT.json WORK_DIR

For the demo's two rooms (the built-in cushion-room from its camera `overview`, 320 x 240; the
glTF room of scripts/make_demo_gltf.py, imported, from its camera `door`, 320 x 200) and the
Blender-style interior of scripts/make_interior_gltf.py (an emissive ceiling panel hung 1 cm
below the ceiling; imported, from its camera `Camera`, 320 x 200), and for --spp 1, 2, 4, 8, 16
at the preview preset (the interior: 2, 4, 8), it precomputes the package in these routes:
  * "shared + denoised": slfkit's default (samples shared among view directions, the diffuse
    light scattered at least once from light tracing, then denoised, mirrors drawn by the
    renderer: planar reflections and reflection probes);
  * "paths": the same with --indirect paths (each texel's samples trace the scattered light);
  * "mirrors baked": the default with --mirrors baked (the cushion-room only: its mirror walls);
  * "independent": the old route (--independent-directions --no-denoise: spp paths per direction);
and measures the whole frame with `slf fidelity` against the same path-traced reference (two
seeds of 512 samples per pixel, kept in a reference cache so that every point compares with the
same pictures). Writes OUT.json: per scene and route the points (spp, precompute seconds, bake
seconds, relative RMSE at 1 x 1, 5 x 5 and 15 x 15, mean ratio, firefly p99.9), and the machine.
Standard library only.
"""

import json
import os
import subprocess
import sys
import time

ROUTES = {"shared + denoised": [], "paths": ["--indirect", "paths"], "mirrors baked": ["--mirrors", "baked"],
          "independent": ["--independent-directions", "--no-denoise"]}


def machine():
    cpu = ""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"cpu": cpu, "threads": os.cpu_count()}


def run(cmd):
    t0 = time.monotonic()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr.strip()}")
    return p.stdout, time.monotonic() - t0


def main():
    build, out_json, work = sys.argv[1], sys.argv[2], sys.argv[3]
    slf = os.path.join(build, "bin", "slf")
    here = os.path.dirname(os.path.abspath(__file__))
    os.makedirs(work, exist_ok=True)
    cache = os.path.join(work, "reference-cache")
    gltf = os.path.join(work, "gltf_room.gltf")
    run(["/usr/bin/python3", os.path.join(here, "..", "scripts", "make_demo_gltf.py"), gltf])
    gltf_scene = os.path.join(work, "gltf_room", "scene.json")
    run([slf, "-q", "scene", "import", gltf, "-o", gltf_scene, "--texel-density", "12"])
    interior = os.path.join(work, "interior.gltf")
    run(["/usr/bin/python3", os.path.join(here, "..", "scripts", "make_interior_gltf.py"), interior])
    interior_scene = os.path.join(work, "interior", "scene.json")
    run([slf, "-q", "scene", "import", interior, "-o", interior_scene])
    all_spp = [1, 2, 4, 8, 16]
    scenes = {
        "cushion-room": {"scene": "cushion-room", "camera": "overview", "size": ["--width", "320", "--height", "240"],
                         "spps": all_spp, "routes": list(ROUTES)},
        "gltf-room": {"scene": gltf_scene, "camera": "door", "size": ["--width", "320", "--height", "200"],
                      "spps": all_spp, "routes": ["shared + denoised", "paths", "independent"]},
        "interior": {"scene": interior_scene, "camera": "Camera", "size": ["--width", "320", "--height", "200"],
                     "spps": [2, 4, 8], "routes": ["shared + denoised", "paths", "independent"]},
    }
    result = {"machine": machine(), "spp_image": 512, "scenes": {}}
    for name, s in scenes.items():
        routes = {}
        for route in s["routes"]:
            flags = ROUTES[route]
            points = []
            for spp in s["spps"]:
                pkg = os.path.join(work, f"{name}-{spp}.slfscene")
                text, wall = run([slf, "-q", "precompute", s["scene"], "-o", pkg, "--spp", str(spp), "--json"] + flags)
                pre = json.loads(text)
                rep, _ = run([slf, "-q", "fidelity", pkg, "--camera", s["camera"], "--spp-image", "512", "--reference-cache", cache,
                              "-o", os.path.join(work, f"{name}-{spp}-report"), "--json"] + s["size"])
                frame = json.loads(rep)["frame"]
                rmse = {str(x["blur"]): x["relative_rmse"] for x in frame["relative_rmse"]}
                points.append({
                    "spp": spp,
                    "precompute_seconds": pre["seconds"],
                    "bake_seconds": sum(o["seconds_bake"] for o in pre["objects"]),
                    "denoise_seconds": sum(o.get("seconds_denoise", 0) for o in pre["objects"]),
                    "wall_seconds": wall,
                    "relative_rmse_1x1": rmse.get("1"),
                    "relative_rmse_5x5": rmse.get("5"),
                    "relative_rmse_15x15": rmse.get("15"),
                    "mean_ratio": frame["mean_ratio"],
                    "firefly_p999": frame["firefly_p999"],
                    "photon_seconds": pre.get("seconds_photons", 0),
                    "reference_noise_1x1": next((x.get("reference_noise_relative_rmse") for x in frame["relative_rmse"]
                                                 if x["blur"] == 1), None),
                })
                print(f"time_to_error: {name} {route} spp {spp}: {pre['seconds']:.1f} s, "
                      f"{100 * rmse.get('1', float('nan')):.1f} % per pixel", flush=True)
            routes[route] = points
        result["scenes"][name] = routes
    with open(out_json + ".tmp", "w", encoding="utf-8") as f:
        json.dump(result, f, indent=2)
    os.replace(out_json + ".tmp", out_json)


if __name__ == "__main__":
    main()
