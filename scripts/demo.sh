#!/usr/bin/env bash
# make demo: the whole pipeline on the built-in cushion-box:
#   bake the incoming SLF (cached) -> BTF leather-light -> generate the outgoing SLF (SH) ->
#   compress (local PCA) -> render several views -> contact sheets -> eval -> material swap
#   (slf swap to fabric and back, cached projections) -> the trust report
#   (slf fidelity) -> whole scenes: the cushion room with every surface an SLF (slf precompute,
#   slf render of the package), a glTF room and a Blender-style interior (an emissive ceiling panel)
#   the demo writes and imports -> report.md
# Every stage's wall time is measured here; out/demo/report.md collects images, metrics, timings.
# Usage: scripts/demo.sh SLF_BINARY OUT_DIR [QUALITY]   (QUALITY: default | high)
set -euo pipefail
SLF=${1:-build/bin/slf}
OUT=${2:-out/demo}
QUALITY=${3:-default}
case "$QUALITY" in
  default)
    BAKE_ARGS="--size 128 --directions hemicube:8 --spp 8"
    BTF_SIZE=32; UV_SCALE=4; BASIS=sh:8; CLUSTERS=64; COMPONENTS=4; RENDER_SIZE=640x400; SYNTH_SIZE=64
    ROOM_ARGS="--texel-density 24 --spp 16"; ROOM_SIZE=960x600
    FIDELITY_ARGS="--atlas 128 --spp-image 128 --spp 8"; FRAME_SPP=256 ;;
  high)
    BAKE_ARGS="--size 512 --directions hemicube --spp 16"
    BTF_SIZE=64; UV_SCALE=8; BASIS=sh:10; CLUSTERS=128; COMPONENTS=4; RENDER_SIZE=1280x800; SYNTH_SIZE=256
    ROOM_ARGS="--quality final"; ROOM_SIZE=1920x1200
    FIDELITY_ARGS="--atlas 128 --spp-image 1024 --spp 64"; FRAME_SPP=1024 ;;
  *) echo "demo: QUALITY must be default or high, got '$QUALITY'" >&2; exit 2 ;;
esac
mkdir -p "$OUT"
TIMES="$OUT/timings.tsv"
: > "$TIMES"
now() { date +%s.%N; }
# stage NAME COMMAND...: runs the command, appends "NAME<TAB>seconds" to the timings table.
stage() {
  local name=$1; shift
  echo "== $name"
  local t0; t0=$(now)
  "$@"
  printf '%s\t%.2f\n' "$name" "$(echo "$(now) - $t0" | bc -l)" >> "$TIMES"
}
T_START=$(now)

# --- a quick self-check of the raw-SLF tools on the analytic SLF (a few seconds) ------------------
stage "synth: analytic SLF ${SYNTH_SIZE}^2, export/import round trip" bash -c '
  "$0" synth --size "$2" --directions parabolic:8 -o "$1/synth.exr" --mesh-out "$1/synth.obj" &&
  "$0" export "$1/synth.exr" -o "$1/views" && "$0" -q import "$1/views" -o "$1/reimported.exr" &&
  "$0" info "$1/reimported.exr" | sed -n 2,3p' "$SLF" "$OUT" "$SYNTH_SIZE"

# --- the cushion-box pipeline --------------------------------------------------------------------
LI="$OUT/cushion_Li_${QUALITY}.exr"
BAKE_CACHED=no
if [ -f "$LI" ]; then
  BAKE_CACHED=yes
  echo "== bake: $LI exists (cached; delete it to bake again)"
else
  # shellcheck disable=SC2086
  stage "bake incoming SLF (Embree path tracer)" \
    bash -c '"$0" bake incoming cushion-box '"$BAKE_ARGS"' -o "$1" --json > "$2"' "$SLF" "$LI" "$OUT/bake.json"
fi
stage "contact sheet of the incoming SLF" "$SLF" slices "$LI" --count 9 -o "$OUT/cushion_Li_slices.png"

BTF="$OUT/leather-light_${BTF_SIZE}.btf.exr"
if [ -f "$BTF" ]; then echo "== btf: $BTF exists (cached)"; else
  stage "BTF leather-light (${BTF_SIZE}^2 texels, ubo81 x ubo81)" "$SLF" btf make leather-light --size "$BTF_SIZE" -o "$BTF"
fi
"$SLF" btf info "$BTF" --json > "$OUT/btf.json"
stage "BTF contact sheet" "$SLF" btf slices "$BTF" --count 9 -o "$OUT/btf_slices.png"

LO="$OUT/cushion_Lo.exr"
stage "generate outgoing SLF ($BASIS, parabolic:8)" bash -c \
  '"$0" generate "$1" --btf "$2" --uv-scale "$3" --basis "$4" --view-directions parabolic:8 -o "$5" --json > "$6"' \
  "$SLF" "$LI" "$BTF" "$UV_SCALE" "$BASIS" "$LO" "$OUT/generate.json"
stage "generate naive (reference quadrature, for the basis error)" bash -c \
  '"$0" generate "$1" --btf "$2" --uv-scale "$3" --basis naive --view-directions parabolic:8 -o "$4" --float --json > "$5"' \
  "$SLF" "$LI" "$BTF" "$UV_SCALE" "$OUT/cushion_Lo_naive.exr" "$OUT/generate_naive.json"
stage "contact sheet of the outgoing SLF" "$SLF" slices "$LO" --count 16 -o "$OUT/cushion_Lo_slices.png"

SLFC="$OUT/cushion.slfc"
stage "compress (local PCA, $CLUSTERS clusters x $COMPONENTS components)" bash -c \
  '"$0" compress "$1" -o "$2" --clusters "$3" --components "$4" --json > "$5"' \
  "$SLF" "$LO" "$SLFC" "$CLUSTERS" "$COMPONENTS" "$OUT/compress.json"
stage "eval compressed vs uncompressed Lo" bash -c '"$0" eval "$1" "$2" --json --heatmap "$3" > "$4"' \
  "$SLF" "$LO" "$SLFC" "$OUT/heatmaps" "$OUT/eval.json"
stage "eval compressed vs naive-quadrature Lo" bash -c '"$0" eval "$1" "$2" --json > "$3"' \
  "$SLF" "$OUT/cushion_Lo_naive.exr" "$SLFC" "$OUT/eval_naive.json"

MESH="$OUT/cushion.obj"
stage "export the cushion mesh" "$SLF" -q scene export-mesh cushion-box -o "$MESH"
# The cushion sits at (0, 0, 0.55), 0.9 x 0.5 m; orbit around it.
RENDER_OK=yes
stage "render 6 turntable views (EGL, tone-mapped PNG + HDR EXR)" "$SLF" render "$SLFC" --mesh "$MESH" \
  --camera orbit:30,35,1.6,0,0,0.55 --views 6 --size "$RENDER_SIZE" --msaa 4 --filter trilinear \
  --tonemap neutral --auto-exposure -o "$OUT/cushion.png" --hdr "$OUT/cushion.exr" || RENDER_OK=no
stage "render the cluster map" "$SLF" render "$SLFC" --mesh "$MESH" --camera orbit:30,35,1.6,0,0,0.55 \
  --size "$RENDER_SIZE" --view clusters --tonemap clamp -o "$OUT/cushion_clusters.png" || RENDER_OK=no

# --- material swap: the designer changes the material (projections cached per scene and material) --
FABRIC="$OUT/fabric_${BTF_SIZE}.btf.exr"
if [ -f "$FABRIC" ]; then echo "== btf: $FABRIC exists (cached)"; else
  stage "BTF fabric (${BTF_SIZE}^2 texels)" "$SLF" btf make fabric --size "$BTF_SIZE" -o "$FABRIC"
fi
SWAP_CACHE="$OUT/swap-cache"
rm -rf "$SWAP_CACHE"; mkdir -p "$SWAP_CACHE"
# swap_to NAME BTF: slf swap Li -> NAME.slfc, the projected Li cached across swaps.
swap_to() {
  "$SLF" swap "$LI" --btf "$2" --uv-scale "$UV_SCALE" --basis "$BASIS" --clusters "$CLUSTERS" --components "$COMPONENTS" \
    --li-cache "$SWAP_CACHE/li.proj" --btf-cache "$SWAP_CACHE/$1.btf.proj" -o "$OUT/cushion_$1.slfc" --json > "$OUT/swap_$1.json"
}
stage "material swap leather-light -> fabric (slf swap; Li and BTF projected, cached)" swap_to fabric "$FABRIC"
stage "material swap fabric -> leather-light (slf swap; the cached Li projection)" swap_to leather-light "$BTF"
stage "render the swapped material (fabric)" "$SLF" render "$OUT/cushion_fabric.slfc" --mesh "$MESH" \
  --camera orbit:30,35,1.6,0,0,0.55 --size "$RENDER_SIZE" --msaa 4 --filter trilinear --tonemap neutral --auto-exposure \
  -o "$OUT/cushion_fabric.png" || RENDER_OK=no

# --- the trust report: real-time vs path-traced reference, with the error budget per stage -------
stage "fidelity report: cushion with leather-light, camera closeup" bash -c \
  '"$0" -q fidelity cushion-box --btf "$1" --uv-scale "$2" --camera closeup -o "$3" '"$FIDELITY_ARGS"' --json > "$3.json"' \
  "$SLF" "$BTF" "$UV_SCALE" "$OUT/fidelity" || RENDER_OK=no

# --- whole scenes: the paper's Figure 3 (every surface of the room an SLF) ------------------------
ROOM="$OUT/room.slfscene"
# shellcheck disable=SC2086
stage "precompute the whole room: 12 SLF objects (bake, compress)" bash -c \
  '"$0" -q precompute cushion-room -o "$1" '"$ROOM_ARGS"' --json > "$2"' "$SLF" "$ROOM" "$OUT/room.json"
for cam in overview closeup corner; do
  stage "render the room: camera $cam" "$SLF" -q render "$ROOM" --camera "$cam" --size "$ROOM_SIZE" --msaa 4 \
    --filter trilinear --auto-exposure -o "$OUT/room_$cam.png" --hdr "$OUT/room_$cam.exr" || RENDER_OK=no
done
# The half-mirror back wall seen from two places: its view-dependent reflection moves.
stage "render the mirror wall from two viewpoints" bash -c \
  '"$0" -q render "$1" --camera look-at:-0.9,-1.2,1.1,0.3,1.5,0.7 --size "$2" --auto-exposure -o "$3/room_mirror_a.png" &&
   "$0" -q render "$1" --camera look-at:0.9,-1.2,1.1,-0.3,1.5,0.7 --size "$2" --auto-exposure -o "$3/room_mirror_b.png"' \
  "$SLF" "$ROOM" "$ROOM_SIZE" "$OUT" || RENDER_OK=no

# The whole frame a designer looks at, against the path tracer (two seeds, noise removed).
stage "whole-frame fidelity: the room, camera overview" bash -c \
  '"$0" -q fidelity "$1" --camera overview --width 320 --height 240 --spp-image "$2" -o "$3/room_fidelity" --json > "$3/room_fidelity.json"' \
  "$SLF" "$ROOM" "$FRAME_SPP" "$OUT" || RENDER_OK=no

# --- the room through OpenSceneGraph (osgSLF, its osgDB kit), beside slf render's closeup ----------
# osgslf_render: an OSG pbuffer (GLX, so under xvfb-run), the same camera and tone mapping. Xvfb
# -noreset: see tests/xvfb_run.h (a reset signals xvfb-run again and can turn its exit status into 5).
OSG_RENDER="$(dirname "$SLF")/osgslf_render"
export DEMO_OSG=no
if [ -x "$OSG_RENDER" ] && command -v xvfb-run >/dev/null 2>&1; then
  rm -f "$OUT/osg.png" "$OUT/osg.exr"
  stage "render the room through OpenSceneGraph (osgSLF): camera closeup" bash -c \
    'timeout 300 xvfb-run -a -s "-screen 0 640x480x24 -noreset" "$0" "$1" --camera closeup --size "$2" --filter trilinear \
       --auto-exposure -o "$3/osg.png" --hdr "$3/osg.exr"' "$OSG_RENDER" "$ROOM" "$ROOM_SIZE" "$OUT" \
    || echo "== OpenSceneGraph render failed (see above); the report leaves it out"
  [ -f "$OUT/osg.png" ] && DEMO_OSG=yes
else
  echo "== OpenSceneGraph render skipped ($OSG_RENDER or xvfb-run missing: build with SLF_OSG=ON)"
fi

# --- a designer's scene: glTF in (+Y up, no lightmap uvs, emissive lamp, spot light, camera) -------
stage "write a glTF 2.0 room (scripts/make_demo_gltf.py)" /usr/bin/python3 "$(dirname "$0")/make_demo_gltf.py" "$OUT/gltf_room.gltf"
stage "import the glTF scene (atlases generated)" bash -c \
  '"$0" -q scene import "$1" -o "$2" --texel-density 12 --json > "$3"' "$SLF" "$OUT/gltf_room.gltf" "$OUT/gltf_room/scene.json" "$OUT/gltf_import.json"
stage "precompute the imported scene" bash -c \
  '"$0" -q precompute "$1" -o "$2" --texel-density 24 --spp 16 --json > "$3"' \
  "$SLF" "$OUT/gltf_room/scene.json" "$OUT/gltf_room.slfscene" "$OUT/gltf_room.json"
stage "render the imported scene from its camera" "$SLF" -q render "$OUT/gltf_room.slfscene" --camera door \
  --size "$ROOM_SIZE" --filter trilinear --auto-exposure -o "$OUT/gltf_room_door.png" || RENDER_OK=no
stage "whole-frame fidelity: the glTF room, camera door" bash -c \
  '"$0" -q fidelity "$1" --camera door --width 320 --height 200 --spp-image "$2" -o "$3/gltf_room_fidelity" --json > "$3/gltf_room_fidelity.json"' \
  "$SLF" "$OUT/gltf_room.slfscene" "$FRAME_SPP" "$OUT" || RENDER_OK=no

# --- a Blender-style interior: lit only by an emissive ceiling panel hung 1 cm below the ceiling -----
stage "write the Blender-style interior (scripts/make_interior_gltf.py)" /usr/bin/python3 "$(dirname "$0")/make_interior_gltf.py" "$OUT/interior.gltf"
stage "import the interior" bash -c \
  '"$0" -q scene import "$1" -o "$2" --texel-density 16 --json > "$3"' "$SLF" "$OUT/interior.gltf" "$OUT/interior/scene.json" "$OUT/interior_import.json"
stage "precompute the interior (photons for the scattered light)" bash -c \
  '"$0" -q precompute "$1" -o "$2" --json > "$3"' "$SLF" "$OUT/interior/scene.json" "$OUT/interior.slfscene" "$OUT/interior.json"
stage "render the interior from its camera" "$SLF" -q render "$OUT/interior.slfscene" --camera Camera \
  --size "$ROOM_SIZE" --filter trilinear --auto-exposure -o "$OUT/interior.png" || RENDER_OK=no
stage "whole-frame fidelity: the interior, camera Camera" bash -c \
  '"$0" -q fidelity "$1" --camera Camera --width 320 --height 200 --spp-image "$2" -o "$3/interior_fidelity" --json > "$3/interior_fidelity.json"' \
  "$SLF" "$OUT/interior.slfscene" "$FRAME_SPP" "$OUT" || RENDER_OK=no
T_TOTAL=$(echo "$(now) - $T_START" | bc -l)

# --- report --------------------------------------------------------------------------------------
/usr/bin/python3 - "$OUT" "$QUALITY" "$T_TOTAL" "$BAKE_CACHED" "$BAKE_ARGS" "$BASIS" "$UV_SCALE" "$RENDER_OK" <<'PY'
import json, os, sys, glob
out, quality, total, cached, bake_args, basis, uv_scale, render_ok = sys.argv[1:9]
def load(name):
    p = os.path.join(out, name)
    try:
        with open(p) as f: return json.load(f)
    except (OSError, ValueError): return None
def fmt(v, nd=4):
    if isinstance(v, float): return f"{v:.{nd}g}"
    return str(v)
L = [f"# slfkit demo: cushion-box ({quality})", ""]
L.append("Pipeline: `bake incoming` -> `btf make leather-light` -> `generate` -> `compress` -> `render`, "
         "`slices`, `eval`, `swap` (another material). All paths below are relative to this file.")
L.append("")
L.append("## Timings (wall seconds, this run)")
L.append("")
L.append("| stage | seconds |"); L.append("|---|---:|")
with open(os.path.join(out, "timings.tsv")) as f:
    for line in f:
        name, s = line.rstrip("\n").split("\t"); L.append(f"| {name} | {s} |")
L.append(f"| **total** | **{float(total):.2f}** |")
if cached == "yes": L.append(""); L.append("The incoming SLF came from the cache (delete it to bake again).")
try: L.append(""); L.append(f"Load average at the end: {open('/proc/loadavg').read().split()[:3]}, {os.cpu_count()} cores.")
except OSError: pass
b = load("bake.json")
L += ["", "## Bake", "", f"`slf bake incoming cushion-box {bake_args}`", ""]
if b: L.append(f"{b['valid_texels']} valid texels, {b['directions']} directions, {b['spp']} spp: "
               f"{b['rays']:.4g} rays in {b['seconds']:.1f} s ({b['rays_per_second']/1e6:.2f} Mrays/s).")
L += ["", "Incoming SLF, 9 of its directions:", "", "![incoming SLF](cushion_Li_slices.png)", ""]
bt = load("btf.json")
L += ["## Material", "", f"`leather-light` synthetic BTF, tiled {uv_scale} x over the atlas.", ""]
if bt: L += ["```", json.dumps(bt, indent=1)[:1500], "```", ""]
L += ["![BTF slices](btf_slices.png)", ""]
g, gn = load("generate.json"), load("generate_naive.json")
L += ["## Generation", "", "| basis | project Li (s) | project BTF (s) | convolve (s) |", "|---|---:|---:|---:|"]
for j in (g, gn):
    if j: L.append(f"| {j['basis']} | {j['seconds_project_incoming']:.3f} | {j['seconds_project_btf']:.3f} | {j['seconds_convolve']:.3f} |")
L += ["", "Outgoing SLF, 16 of its 64 parabolic view directions:", "", "![outgoing SLF](cushion_Lo_slices.png)", ""]
c, e, en = load("compress.json"), load("eval.json"), load("eval_naive.json")
L += ["## Compression and error", ""]
def metrics(title, j):
    if not j: return [f"{title}: not available", ""]
    rows = [f"{title}:", "", "| metric | value |", "|---|---:|"]
    for k, v in j.items():
        if isinstance(v, (int, float)) and not isinstance(v, bool): rows.append(f"| {k} | {fmt(v)} |")
    return rows + [""]
L += metrics("`slf compress` summary", c)
L += metrics(f"Compressed vs the uncompressed {basis} Lo (`slf eval`)", e)
L += metrics("Compressed vs naive-quadrature Lo (basis + compression error)", en)
heat = sorted(glob.glob(os.path.join(out, "heatmaps", "*.png")))[:4]
if heat: L += ["Error heat maps (first views):", ""] + [f"![heat map]({os.path.relpath(h, out)})" for h in heat] + [""]
L += ["## Renders", ""]
views = sorted(glob.glob(os.path.join(out, "cushion_[0-9][0-9][0-9].png")))
if render_ok != "yes": L += ["**`slf render` failed; see the demo's log.**", ""]
for v in views: L.append(f"![{os.path.basename(v)}]({os.path.basename(v)})")
if os.path.exists(os.path.join(out, "cushion_clusters.png")):
    L += ["", "Cluster map (false colour):", "", "![clusters](cushion_clusters.png)"]
L += ["", "HDR (linear) renders: `cushion_NNN.exr`."]
L += ["", "## Material swap", "",
      "`slf swap` re-generates and re-compresses the cushion for another BTF from the same incoming SLF: the projected "
      "Li is cached per scene and each projected BTF per material, so a swap costs the convolution and the compression.", "",
      "| swap | Li projection | BTF projection | convolve (s) | compress (s) | swap proper (s) | whole command (s) | fit relative RMS |",
      "|---|---|---|---:|---:|---:|---:|---:|"]
for name, title in (("fabric", "leather-light -> fabric"), ("leather-light", "fabric -> leather-light")):
    j = load(f"swap_{name}.json")
    if not j: L.append(f"| {title} | not available | | | | | | |"); continue
    sec = j["seconds"]
    L.append(f"| {title} | {j['li_cache']} | {j['btf_cache']} | {sec['convolve']:.3f} | {sec['compress']:.3f} | "
             f"{j['seconds_generation_and_compression']:.3f} | {j['seconds_total']:.2f} | {100 * j['fit_relative_rms']:.2f} % |")
if os.path.exists(os.path.join(out, "cushion_fabric.png")): L += ["", "The cushion in fabric:", "", "![fabric](cushion_fabric.png)"]
L.append("")
def package_section(title, summary_name, images, note):
    rows = [f"## {title}", "", note, ""]
    j = load(summary_name)
    if j:
        photons = (f" Light tracing: {j['photons']:,} photons, {j['photon_deposits']:,} deposits on the texels, "
                   f"{j['seconds_photons']:.1f} s." if j.get("photons") else "")
        rows += [f"{len(j['objects'])} objects, package {j['package_bytes'] / 1e6:.2f} MB on disk, precomputed in {j['seconds']:.1f} s.{photons}", "",
                 "| object | route | atlas | bake (s) | compress (s) | .slfc bytes |", "|---|---|---:|---:|---:|---:|"]
        for o in j["objects"]:
            rows.append(f"| {o['name']} | {o['route']} | {o['atlas_size']}² | {o['seconds_bake']:.2f} | {o['seconds_compress']:.2f} | {o['slfc_bytes']} |")
        rows.append("")
    for img in images:
        if os.path.exists(os.path.join(out, img)): rows.append(f"![{img}]({img})")
    return rows + [""]
fid = load("fidelity.json")
L += ["## Trust report: real-time vs path-traced reference", ""]
if fid:
    f = fid["realtime_vs_reference"]
    L += [f"`slf fidelity cushion-box --btf leather-light --camera closeup` ([full report](fidelity/report.md)): relative RMSE "
          f"**{100 * f['relative_rmse_noise_removed']:.2f} %** with the reference's noise removed "
          f"({100 * f['relative_rmse']:.2f} % against the {fid['image']['spp']}-spp reference, whose own noise is "
          f"{100 * fid['reference_noise_relative_rmse']:.2f} %), Delta E mean {f['delta_e_mean']:.2f}.", "",
          "| stage | relative RMSE (noise removed) | share |", "|---|---:|---:|"]
    for st in fid["stages"]:
        L.append(f"| {st['title']} | {100 * st['metrics']['relative_rmse_noise_removed']:.2f} % | {100 * st['added_relative_rmse']:+.2f} % |")
    L += ["", "| reference | real-time | relative error (white = 10 %) |", "|---|---|---|",
          "| ![](fidelity/reference.png) | ![](fidelity/S7_realtime.png) | ![](fidelity/heat_realtime.png) |", ""]
else:
    L += ["not available (see the demo's log)", ""]
L += [""] + package_section("Whole scene: the cushion room (the paper's Figure 3)", "room.json",
    ["room_overview.png", "room_closeup.png", "room_corner.png", "room_mirror_a.png", "room_mirror_b.png"],
    "`slf precompute cushion-room` makes every wall, the floor, the ceiling, the pedestal and the cushion an SLF object "
    "(reference outgoing bake with full global illumination, local PCA per object) and `slf render room.slfscene` draws "
    "them all. The last two images look at the half-mirror back wall from two places: the reflection moves with the "
    "viewer, which a diffuse lightmap cannot show. Each texel's samples are shared by its 64 view directions and every "
    "SLF is denoised in texture space before compression (docs/architecture.md, \"Data flow\").")
def frame_section(name, title):
    j = load(name + ".json")
    rows = [f"### {title}: the whole frame against the path tracer", ""]
    if not j:
        return rows + ["not available (see the demo's log)", ""]
    fr = j["frame"]
    rmse = {x["blur"]: x["relative_rmse"] for x in fr["relative_rmse"]}
    rows += [f"`slf fidelity {os.path.basename(j['package'])} --camera {j['camera']}` ([full report]({name}/report.md)): "
             f"relative RMSE of luminance per pixel **{100 * rmse[1]:.1f} %** (5×5 blur {100 * rmse[5]:.1f} %, 15×15 "
             f"{100 * rmse[15]:.1f} %), mean ratio {fr['mean_ratio']:.3f}, firefly figure (99.9th percentile of "
             f"|ratio − 1|) {fr['firefly_p999']:.2f}, {100 * fr['fraction_off_10pct_5x5']:.0f} % of pixels more than 10 % off "
             f"after a 5×5 blur; the reference's own noise removed (two seeds of {j['reference']['spp']} spp).", ""]
    aa = next((s for s in j.get("stages", []) if s.get("measured") and s["stage"] == "rendering: anti-aliasing"), None)
    if aa:
        ss = {x["blur"]: x["relative_rmse_supersampled"] for x in aa["scales"]}
        rows += [f"Drawn {aa['supersample']}×{aa['supersample']} larger and filtered down (the report's anti-aliasing "
                 f"stage), the same frame is {100 * ss[1]:.1f} % off per pixel: the rest of the {100 * rmse[1]:.1f} % is "
                 f"edge aliasing of 4× MSAA against the path tracer's pixel filter.", ""]
    rows += ["| object | pixels | relative RMSE | share of the squared error |", "|---|---:|---:|---:|"]
    for o in sorted(j["objects"], key=lambda o: -o["error_share"])[:6]:
        rows.append(f"| {o['name']} | {o['pixels']} | {100 * o['relative_rmse']:.1f} % | {100 * o['error_share']:.0f} % |")
    rows += ["", f"![reference, real-time, |ratio − 1|]({name}/side_by_side.png)", ""]
    return rows
L += frame_section("room_fidelity", "The cushion room")
if os.environ.get("DEMO_OSG") == "yes":
    L += ["## The room in OpenSceneGraph (osgSLF)", "",
          "The same package and camera through OpenSceneGraph 3.6: the osgSLF node kit's SLF material (the textures and "
          "GLSL programs of `slf render` as an `osg::StateSet`, the eye from OSG's cull visitor), rendered off-screen by "
          "`osgslf_render` (no MSAA; `slf render` here uses 4x). `osgviewer room.slfscene` shows the same "
          "(docs/osg.md).", "",
          "| slf render | OpenSceneGraph (osgSLF) |", "|---|---|", "| ![](room_closeup.png) | ![](osg.png) |", ""]
gi = load("gltf_import.json")
L += package_section("A designer's scene: glTF in", "gltf_room.json", ["gltf_room_door.png"],
    "`scripts/make_demo_gltf.py` writes a glTF 2.0 room the way a modelling tool would (+Y up, node hierarchy, "
    "metallic-roughness materials, an emissive lamp shade with KHR_materials_emissive_strength, a KHR_lights_punctual "
    "spot, a camera, no lightmap uvs); `slf scene import` turns it into the project's scene JSON with generated "
    "atlases, `slf precompute` and `slf render --camera door` do the rest.")
L += frame_section("gltf_room_fidelity", "The glTF room")
if gi: L += ["Import summary:", "", "```", json.dumps(gi, indent=1)[:2500], "```", ""]
L += package_section("A Blender-style interior: an emissive panel under the ceiling", "interior.json", ["interior.png"],
    "`scripts/make_interior_gltf.py` writes the kind of file Blender exports for a small room (Principled materials, "
    "coloured walls, a cushion, a monkey head of intersecting parts, no lightmap uvs) lit only by a white, double-sided "
    "emissive panel 1 cm below the ceiling. The light that bounces in that gap and escapes at its rim is a small, very "
    "bright secondary source: traced from each texel it gave a room full of fireflies (`--indirect paths`); "
    "`slf precompute` now traces it from the emitters instead (light tracing into the atlases, docs/architecture.md). "
    "The path-traced reference below still shows such speckles: its own noise is removed from the figures.")
L += frame_section("interior_fidelity", "The interior")
with open(os.path.join(out, "report.md"), "w") as f: f.write("\n".join(L) + "\n")
PY
echo "demo: total $(printf %.1f "$T_TOTAL") s; report in $OUT/report.md"
column -t -s $'\t' "$TIMES"
[ "$RENDER_OK" = yes ] || { echo "demo: slf render failed" >&2; exit 1; }
