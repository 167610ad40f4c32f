#!/usr/bin/env bash
# Seed corpora of the fuzz targets, made by the project's own commands (small sizes):
#   fuzz/make_corpus.sh SLF_BINARY FUZZ_BIN_DIR OUT_DIR
# SLF_BINARY: a built `slf`; FUZZ_BIN_DIR: the fuzz targets (build-fuzz/fuzz), whose seed writers
# (SLF_FUZZ_WRITE_SEEDS) make the projection-cache, checkpoint and package-manifest seeds with
# the library's writers and the fixed source stamp / job the targets use; OUT_DIR/<target>/.
# glTF and UBO2003 names have no writer in the project: their seeds are written here (a
# triangle as .gltf and .glb, a complete 2 x 2 name list).
set -euo pipefail
slf=$(realpath "$1"); bin=$(realpath "$2"); out=$3
mkdir -p "$out"; out=$(realpath "$out")
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
q=--quiet
for t in slf_exr slfc btf_exr projection_cache checkpoint fit_checkpoint scene_json directions_json obj gltf ubo_names env_map slfscene; do
  mkdir -p "$out/$t"
done

# Raw SLFs (HALF and FLOAT, three compressions, named and explicit sets) and their meshes.
"$slf" synth -o "$out/slf_exr/p2.exr" --size 4 --directions parabolic:2 --mesh-out "$out/obj/cube.obj" --mesh-resolution 1 $q
"$slf" synth -o "$out/slf_exr/uniform3-none.exr" --size 4 --directions uniform:3 --compression none $q
"$slf" synth -o "$out/slf_exr/p2-piz.exr" --size 8 --directions parabolic:2 --compression piz $q
"$slf" resample "$out/slf_exr/p2.exr" -o "$out/slf_exr/p2-float.exr" --float $q
# View folders: per-view images (environment-map seeds too) and directions.json manifests.
"$slf" export "$out/slf_exr/p2.exr" -o "$work/views" $q
cp "$work/views/directions.json" "$out/directions_json/parabolic2.json"
cp "$work/views/view_000.exr" "$out/env_map/view-rgba.exr"
"$slf" export "$out/slf_exr/p2.exr" -o "$work/views-float" --float $q
cp "$work/views-float/view_001.exr" "$out/env_map/view-rgba-float.exr"
printf '{"directions": [[0, 0, 1], [0.6, 0, 0.8], [0, 0.6, 0.8], [-0.6, 0, 0.8]],\n "files": ["view_000.exr", "view_001.exr", "view_002.exr", "view_003.exr"]}\n' \
  > "$out/directions_json/explicit4.json"
# Compressed SLFs: HALF weights and 8-bit quantised weights, several levels.
"$slf" compress "$out/slf_exr/p2.exr" -o "$out/slfc/half.slfc" --clusters 2 --components 1 --iterations 2 --no-checkpoint $q
"$slf" compress "$out/slf_exr/p2-piz.exr" -o "$out/slfc/u8.slfc" --clusters 2 --components 2 --bits 8 --iterations 2 --no-checkpoint $q
# Block-compressed weights (version 2, blocks parts) and zstd frames around the OpenEXR file.
"$slf" compress "$out/slf_exr/p2.exr" -o "$out/slfc/bc4.slfc" --clusters 2 --components 2 --weights bc4 --iterations 2 --no-checkpoint $q
"$slf" compress "$out/slf_exr/p2.exr" -o "$out/slfc/bc5-zstd.slfc" --clusters 2 --components 3 --weights bc5 --zstd 3 --iterations 2 --no-checkpoint $q
"$slf" compress "$out/slf_exr/p2.exr" -o "$out/slfc/half-zstd.slfc" --clusters 2 --components 1 --zstd 1 --iterations 2 --no-checkpoint $q
# BTFs: analytic presets on small sets, HALF.
"$slf" btf make lambert:0.5 -o "$out/btf_exr/lambert.btf.exr" --size 2 --directions parabolic:2 $q
"$slf" btf make ggx:0.3 -o "$out/btf_exr/ggx.btf.exr" --size 2 --directions hemicube --view-directions parabolic:2 $q
# Scenes: an imported one (scene import of the synth mesh) and one using the target's files.
"$slf" scene import "$out/obj/cube.obj" -o "$work/imported/scene.json" $q
cp "$work/imported/scene.json" "$out/scene_json/imported.json"
cp "$work"/imported/scene.meshes/*.obj "$out/obj/" 2>/dev/null || true
cat > "$out/scene_json/quad.json" <<'JSON'
{"version": 1,
 "object": {"name": "quad", "mesh": "quad.obj", "transform": {"translate": [0, 0, 0.5], "rotate_deg": [0, 0, 30], "scale": 1},
            "material": {"diffuse": [0.7, 0.65, 0.55]}},
 "surfaces": [{"name": "room", "box": {"min": [-1.5, -1.5, 0], "max": [1.5, 1.5, 2.4], "inward": true,
                                       "faces": {"-x": {"diffuse": [0.63, 0.09, 0.07]}, "+y": {"mirror": 0.5}, "+z": null}},
               "material": {"diffuse": 0.72}}],
 "lights": [{"name": "ceiling", "type": "quad", "corner": [-0.4, -0.4, 2.39], "edge_u": [0, 0.8, 0], "edge_v": [0.8, 0, 0],
             "radiance": [14, 12.5, 10]},
            {"name": "spot", "type": "spot", "position": [0, 0, 2], "direction": [0, 0, -1], "intensity": 3, "outer_cone_deg": 40}],
 "environment": {"map": "sky.exr", "scale": 1.0},
 "cameras": [{"name": "overview", "position": [0, -1.45, 1.35], "look_at": [0, 0, 0.6], "up": [0, 0, 1], "fov_deg": 62,
              "width": 32, "height": 24}]}
JSON
cat > "$out/scene_json/objects.json" <<'JSON'
{"objects": [{"name": "a", "quad": {"corner": [0, 0, 0], "edge_u": [1, 0, 0], "edge_v": [0, 1, 0]}, "atlas_size": 16},
             {"name": "b", "quad": {"corner": [0, 0, 1], "edge_u": [0, 1, 0], "edge_v": [1, 0, 0]}, "uv_scale": 2, "slf": false}],
 "environment": {"radiance": [0.1, 0.1, 0.1]}}
JSON
# glTF: one triangle with uvs (positions, normals, uvs, ushort indices), as .gltf and .glb.
python3 - "$out/gltf" <<'PY'
import base64, json, struct, sys
out = sys.argv[1]
pos = struct.pack('<9f', 0, 0, 0, 1, 0, 0, 0, 1, 0)
nrm = struct.pack('<9f', 0, 0, 1, 0, 0, 1, 0, 0, 1)
uv = struct.pack('<6f', 0, 0, 1, 0, 0, 1)
idx = struct.pack('<3H', 0, 1, 2) + b'\0\0'
blob = pos + nrm + uv + idx
def doc(uri):
    buf = {"byteLength": len(blob)}
    if uri: buf["uri"] = uri
    return {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
            "nodes": [{"name": "root", "children": [1], "translation": [0, 0, 1]}, {"name": "tri", "mesh": 0, "scale": [2, 2, 2]}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3, "material": 0}]}],
            "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.2, 0.1, 1], "metallicFactor": 0}}],
            "buffers": [buf],
            "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 36},
                            {"buffer": 0, "byteOffset": 72, "byteLength": 24}, {"buffer": 0, "byteOffset": 96, "byteLength": 6}],
            "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
                          {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"},
                          {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC2"},
                          {"bufferView": 3, "componentType": 5123, "count": 3, "type": "SCALAR"}]}
with open(out + "/triangle.gltf", "w") as f:
    json.dump(doc("data:application/octet-stream;base64," + base64.b64encode(blob).decode()), f)
j = json.dumps(doc(None)).encode()
j += b' ' * ((4 - len(j) % 4) % 4)
glb = struct.pack('<4sII', b'glTF', 2, 12 + 8 + len(j) + 8 + len(blob)) + struct.pack('<I4s', len(j), b'JSON') + j \
      + struct.pack('<I4s', len(blob), b'BIN\0') + blob
open(out + "/triangle.glb", "wb").write(glb)
PY
# UBO2003 names: a complete 2 lights x 2 views list, and one with a missing pair.
printf 'tl000_pl000_tv000_pv000.exr\ntl000_pl000_tv030_pv090.exr\ntl030_pl090_tv000_pv000.exr\ntl030_pl090_tv030_pv090.exr\nnotes.txt\n' \
  > "$out/ubo_names/complete.txt"
printf 'tl015_pl060_tv030_pv120.exr\ntl15.5_pl60_tv30_pv120.png\ntv030_pv120_tl015_pl060.jpg\n' > "$out/ubo_names/mixed.txt"
# The library's own writers, with the targets' fixed stamps and jobs.
for t in projection_cache checkpoint fit_checkpoint slfscene; do
  SLF_FUZZ_WRITE_SEEDS="$out/$t" "$bin/fuzz_$t"
done
for t in "$out"/*; do echo "make_corpus: $(basename "$t"): $(ls "$t" | wc -l) seeds"; done
