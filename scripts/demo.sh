#!/usr/bin/env bash
# make demo: the whole pipeline that exists, on the built-in default.
# Usage: scripts/demo.sh SLF_BINARY OUT_DIR [QUALITY]
set -euo pipefail
SLF=${1:-build/bin/slf}
OUT=${2:-out/demo}
QUALITY=${3:-default}
case "$QUALITY" in
  default) SIZE=256 ;;
  high) SIZE=1024 ;;
  *) echo "demo: QUALITY must be default or high, got '$QUALITY'" >&2; exit 2 ;;
esac
mkdir -p "$OUT"
echo "== synthesise an analytic SLF (${SIZE}x${SIZE} texels, parabolic 8x8 view directions) and its mesh"
"$SLF" synth --size "$SIZE" --directions parabolic:8 -o "$OUT/synth.exr" --mesh-out "$OUT/synth.obj"
echo "== slf info"
"$SLF" info "$OUT/synth.exr"
echo "== contact sheet of view slices"
"$SLF" slices "$OUT/synth.exr" --count 9 -o "$OUT/synth_slices.png"
echo "== export as a per-view folder and import it back"
"$SLF" export "$OUT/synth.exr" -o "$OUT/views"
"$SLF" import "$OUT/views" -o "$OUT/reimported.exr"
"$SLF" info "$OUT/reimported.exr" | sed -n 2,3p
echo "== compress the demo SLF by local PCA (128 clusters x 4 components) and measure it"
"$SLF" compress "$OUT/synth.exr" -o "$OUT/synth.slfc" --clusters 128 --components 4
"$SLF" eval "$OUT/synth.exr" "$OUT/synth.slfc" --heatmap "$OUT/heatmaps"
echo "== render the compressed demo SLF from several views (PNG tone-mapped, EXR linear HDR)"
if [ ! -f "$OUT/synth.slfc" ]; then
  "$SLF" compress "$OUT/synth.exr" -o "$OUT/synth.slfc" --clusters 128 --components 4
fi
"$SLF" render "$OUT/synth.slfc" --mesh "$OUT/synth.obj" --camera orbit:30,20,3 --views 6 --size 960x540 \
  --msaa 4 --filter trilinear --tonemap neutral --auto-exposure -o "$OUT/render.png" --hdr "$OUT/render.exr"
"$SLF" render "$OUT/synth.slfc" --mesh "$OUT/synth.obj" --camera orbit:30,20,3 --size 960x540 --view clusters \
  --tonemap clamp -o "$OUT/render_clusters.png"
echo "== bake the incoming SLF of the built-in cushion-box (Embree path tracer; cached, delete the file to redo)"
case "$QUALITY" in
  high) BAKE_ARGS="--size 512 --directions hemicube --spp 16" ;;
  *) BAKE_ARGS="--size 128 --directions hemicube:8 --spp 8" ;;
esac
LI="$OUT/cushion_Li_${QUALITY}.exr"
if [ -f "$LI" ]; then echo "demo: $LI exists, skipping the bake"; else
  # shellcheck disable=SC2086
  "$SLF" bake incoming cushion-box $BAKE_ARGS -o "$LI"
fi
"$SLF" info "$LI"
"$SLF" slices "$LI" --count 9 -o "$OUT/cushion_Li_slices.png"
echo "demo: outputs in $OUT/"
ls -la "$OUT"
