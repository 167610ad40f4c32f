#!/usr/bin/env bash
# ctest (label mpi): `mpirun -np NP slf ...` against one process, byte for byte.
#   mpi_cli.sh MPIRUN SLF NP CASE      CASE: bake | bake-kill | compress | compress-kill | compress-subsample |
#                                            generate | precompute
# bake:      incoming and image bakes at NP ranks give the files of one process.
# bake-kill: a rank SIGKILLed mid-bake fails the job (non-zero, no output); a rerun at another
#            rank count resumes from the checkpoint to the one-process file.
# compress:  compression at NP ranks (small shards; clusters also fitted one group at a time)
#            gives the file of one process; a truncated input (every rank's error) and a damaged
#            last share (one rank's error) are one error line each at NP ranks.
# compress-kill: a rank SIGKILLed mid-fit fails the job; a rerun at another rank count resumes
#            from the root's fit checkpoint to the one-process file.
# compress-subsample: the same as compress with the subsample stage of large inputs; under a
#            memory limit below the whole SLF, NP ranks (each holding its band) still compress it.
# generate:  texel shards split over the ranks, gathered to the root: the one-process file; the
#            root's progress counts the whole job's texels.
# precompute: a scene package at NP ranks, every file as one process writes it.
set -euo pipefail
MPIRUN=$1 SLF=$2 NP=$3 CASE=$4
DIR=$(mktemp -d "${TMPDIR:-/tmp}/slf-mpi-XXXXXX")
trap 'rm -rf "$DIR"' EXIT
cd "$DIR"
mpi() { "$MPIRUN" --oversubscribe --allow-run-as-root -np "$1" "${@:2}"; }
fail() { echo "FAIL: $*" >&2; exit 1; }
# SIGKILLs one rank of the background job $1 (mpirun's last child, not mpirun), waits for the job
# and checks that it failed, left no output $2 and kept its checkpoint $3.
kill_a_rank() {
  local job=$1 out=$2 ckpt=$3 launcher victim status
  launcher=$(pgrep -P "$job" -f "$MPIRUN" | head -n 1 || true)
  [ -n "$launcher" ] || fail "no mpirun found"
  victim=$(pgrep -P "$launcher" -f "$SLF" | tail -n 1 || true)
  [ -n "$victim" ] || fail "no rank to kill (the job finished first?)"
  kill -9 "$victim"
  set +e
  wait "$job"
  status=$?
  set -e
  [ "$status" -ne 0 ] || fail "the job succeeded although a rank was killed"
  [ ! -e "$out" ] || fail "a failed job left its output"
  [ -e "$ckpt" ] || fail "no checkpoint after the failed job"
}

# Runs the job "$@" that must fail: exit status 2, exactly one error line matching $2, no output $3.
# $1 says what the input is.
expect_one_error() {
  local what=$1 pattern=$2 out=$3 status
  shift 3
  set +e
  "$@" 2> err.txt
  status=$?
  set -e
  [ "$status" -eq 2 ] || fail "$what exited $status, expected 2: $(cat err.txt)"
  [ "$(grep -c "$pattern" err.txt)" -eq 1 ] || fail "$what: not one error line naming the file: $(cat err.txt)"
  [ ! -e "$out" ] || fail "$what: output after an error"
}

case "$CASE" in
bake)
  INC=(bake incoming cushion-box --size 32 --directions hemicube:8 --spp 4 --tile 4 --threads 1)
  "$SLF" --quiet "${INC[@]}" -o one.exr
  mpi "$NP" "$SLF" --quiet "${INC[@]}" -o many.exr
  cmp one.exr many.exr || fail "incoming bake at $NP ranks differs from one process"
  [ ! -e many.exr.ckpt ] || fail "checkpoint left after a finished bake"
  IMG=(bake image cushion-box --width 24 --height 16 --spp 2 --tile 4 --threads 1)
  "$SLF" --quiet "${IMG[@]}" -o one_img.exr
  mpi "$NP" "$SLF" --quiet "${IMG[@]}" -o many_img.exr
  cmp one_img.exr many_img.exr || fail "image bake at $NP ranks differs from one process"
  # An error on every rank: one error line from the root, exit status 2, no output.
  set +e
  mpi "$NP" "$SLF" --quiet bake incoming no-such-scene.json -o bad.exr 2> err.txt
  status=$?
  set -e
  [ "$status" -eq 2 ] || fail "bad input exited $status, expected 2"
  grep -q '^error: .*no-such-scene' err.txt || fail "no error line naming the file: $(cat err.txt)"
  [ ! -e bad.exr ] || fail "output after an error"
  ;;
bake-kill)
  INC=(bake incoming cushion-box --size 48 --directions hemicube:8 --spp 8 --tile 4 --threads 1)
  "$SLF" --quiet "${INC[@]}" -o one.exr
  mpi "$NP" "$SLF" --quiet "${INC[@]}" -o many.exr &
  job=$!
  # Once some tiles are in the checkpoint, SIGKILL one rank (mpirun's last child, not mpirun).
  tile_bytes=$((16 * 192 * 3 * 4))
  for _ in $(seq 1 2000); do
    if [ -e many.exr.ckpt ] && [ "$(stat -c %s many.exr.ckpt)" -gt $((6 * tile_bytes)) ]; then break; fi
    sleep 0.01
  done
  kill_a_rank "$job" many.exr many.exr.ckpt
  # Resume at another rank count.
  NP2=$(( NP == 2 ? 3 : 2 ))
  mpi "$NP2" "$SLF" --quiet "${INC[@]}" --json -o many.exr > resumed.json
  grep -q '"tiles_resumed": [1-9]' resumed.json || fail "nothing resumed: $(cat resumed.json)"
  cmp one.exr many.exr || fail "resumed bake differs from one process"
  ;;
compress)
  # A small baked Li (resampled to parabolic:8 by compress), 8 clusters x 2 components, in shards
  # of 256 texels, so that every rank holds rows (and the last shard is short).
  "$SLF" --quiet bake incoming cushion-box --size 32 --directions hemicube:8 --spp 2 --tile 8 -o li.exr
  CMP=(compress li.exr --clusters 8 --components 2 --threads 1 --shard-rows 256 --json)
  "$SLF" --quiet "${CMP[@]}" -o one.slfc > one.json
  grep -q '"valid_texels": \([6-9][0-9][0-9]\|[1-9][0-9][0-9][0-9]\)' one.json || fail "fewer texels than 3 shards: $(head -c 300 one.json)"
  mpi "$NP" "$SLF" --quiet "${CMP[@]}" -o many.slfc > many.json
  cmp one.slfc many.slfc || fail "compression at $NP ranks differs from one process"
  # The clusters fitted one at a time (each its own sum over the ranks): the same file.
  mpi "$NP" "$SLF" --quiet "${CMP[@]}" --fit-scatter-bytes 1 -o grouped.slfc > /dev/null
  cmp one.slfc grouped.slfc || fail "compression with clusters fitted one at a time at $NP ranks differs from one process"
  [ ! -e many.slfc.ckpt ] || fail "checkpoint left after a finished compression"
  # The default shards (65536 texels): one shard, so every rank but the root holds nothing.
  "$SLF" --quiet compress li.exr --clusters 8 --components 2 --threads 1 -o one_shard.slfc
  mpi "$NP" "$SLF" --quiet compress li.exr --clusters 8 --components 2 --threads 1 -o one_shard_many.slfc
  cmp one_shard.slfc one_shard_many.slfc || fail "compression of one shard at $NP ranks differs from one process"
  # More ranks than the shards fill: 506 texels in two 256-texel shards at NP + 3 ranks, so that the
  # last ranks' ranges are empty at the end of the rows.
  "$SLF" --quiet synth --size 25 --directions parabolic:8 -o s25.exr
  "$SLF" --quiet compress s25.exr --clusters 4 --components 2 --shard-rows 256 --threads 1 -o s25_one.slfc > /dev/null
  mpi $((NP + 3)) "$SLF" --quiet compress s25.exr --clusters 4 --components 2 --shard-rows 256 --threads 1 -o s25_many.slfc > /dev/null
  cmp s25_one.slfc s25_many.slfc || fail "compression of 2 shards at $((NP + 3)) ranks differs from one process"
  # The shared read (each rank decodes a share of the rows): a truncated SLF is one error line
  # naming it, exit status 2, no output.
  head -c 20000 li.exr > cut.exr
  expect_one_error "a truncated SLF" '^error: .*cut.exr' cut.slfc \
    mpi "$NP" "$SLF" --quiet compress cut.exr --clusters 8 --components 2 -o cut.slfc
  # An error of one rank's own share: the last rows (the end of the last part, the last rank's
  # share) damaged. That rank reports it, in one line, and the job ends with exit status 2.
  "$SLF" --quiet synth --size 200 --directions parabolic:8 -o tall.exr
  size=$(stat -c %s tall.exr)
  dd if=/dev/zero of=tall.exr bs=1 seek=$((size - 3000)) count=1000 conv=notrunc status=none
  expect_one_error "a damaged last share" '^error: .*tall.exr.*decompression' tall.slfc \
    mpi "$NP" "$SLF" --quiet compress tall.exr --clusters 8 --components 2 -o tall.slfc
  ;;
compress-kill)
  # A rank SIGKILLed mid-fit (after the root has checkpointed an iteration) fails the job with no
  # output; a rerun at the other rank count resumes the fit to the one-process file.
  "$SLF" --quiet synth --size 200 --directions parabolic:8 -o li.exr
  CMP=(compress li.exr --clusters 64 --components 4 --tolerance 0 --iterations 25 --shard-rows 2048 --threads 1)
  "$SLF" --quiet "${CMP[@]}" -o one.slfc --no-checkpoint
  mpi "$NP" "$SLF" --quiet "${CMP[@]}" -o many.slfc &
  job=$!
  for _ in $(seq 1 3000); do
    if [ -e many.slfc.ckpt ]; then break; fi
    sleep 0.01
  done
  [ -e many.slfc.ckpt ] || fail "no checkpoint written"
  kill_a_rank "$job" many.slfc many.slfc.ckpt
  NP2=$(( NP == 2 ? 3 : 2 ))
  mpi "$NP2" "$SLF" --quiet "${CMP[@]}" --json -o many.slfc > resumed.json
  grep -q '"resumed_iterations": [1-9]' resumed.json || fail "nothing resumed: $(head -c 300 resumed.json)"
  cmp one.slfc many.slfc || fail "resumed compression differs from one process"
  [ ! -e many.slfc.ckpt ] || fail "checkpoint left after a finished compression"
  ;;
compress-subsample)
  # Above 2 x 131072 valid texels the fit seeds and iterates on a subsample first, then on all
  # rows (docs/architecture.md, "Compressing"): 600^2 synthetic texels, about 279000 valid.
  "$SLF" --quiet synth --size 600 --directions parabolic:8 -o big.exr
  # --candidates 3: the stage on all rows in the reduced span reassigns among 3 of the 8 clusters.
  CMP=(compress big.exr --clusters 8 --components 2 --candidates 3 --threads 1 --json)
  "$SLF" --quiet "${CMP[@]}" -o one.slfc > one.json
  grep -q '"warm_start_iterations": [1-9]' one.json || fail "no subsample stage: $(head -c 300 one.json)"
  grep -q '"warm_start_dims": [1-9]' one.json || fail "the subsample stage was not reduced: $(head -c 300 one.json)"
  grep -q '"stage": 1' one.json || fail "no reduced stage on all rows: $(head -c 300 one.json)"
  mpi "$NP" "$SLF" --quiet "${CMP[@]}" -o many.slfc > many.json
  cmp one.slfc many.slfc || fail "compression with a subsample stage at $NP ranks differs from one process"
  # Each rank holds only its band of the SLF: with a memory limit below the whole SLF (276 MB as
  # floats) but above a rank's band, one process refuses the input and NP ranks compress it, to
  # the same file.
  set +e
  "$SLF" --quiet --max-memory 200M "${CMP[@]}" -o limited_one.slfc > /dev/null 2> err.txt
  status=$?
  set -e
  [ "$status" -eq 2 ] || fail "one process within 200M exited $status, expected 2: $(cat err.txt)"
  grep -q '^error: big.exr: expected an SLF within the memory limit' err.txt || fail "not the memory limit: $(cat err.txt)"
  mpi "$NP" "$SLF" --quiet --max-memory 200M "${CMP[@]}" -o limited.slfc > /dev/null
  cmp one.slfc limited.slfc || fail "compression in bands within 200M at $NP ranks differs from one process"
  ;;
generate)
  # 450 x 450 texels: 4 shards of kGenerateShardTexels (65536; the last one short), split over the
  # ranks. A non-integer uv scale gives every texel four bilinear BTF taps (all four corner passes).
  "$SLF" --quiet synth --size 450 --directions parabolic:4 -o li.exr
  "$SLF" --quiet btf make leather-light --size 8 --directions parabolic:6 -o m.btf.exr
  for basis in sh:4 wavelet:6 naive; do
    GEN=(generate li.exr --btf m.btf.exr --basis "$basis" --uv-scale 3.3 --view-directions parabolic:4 --float --threads 1)
    "$SLF" --quiet "${GEN[@]}" -o one.exr
    mpi "$NP" "$SLF" --quiet "${GEN[@]}" -o many.exr
    cmp one.exr many.exr || fail "generate ($basis) at $NP ranks differs from one process"
  done
  # Progress: the root reports the whole job's stages, the counts of one process.
  "$SLF" "${GEN[@]}" -o one.exr 2> one_progress.txt
  mpi "$NP" "$SLF" "${GEN[@]}" -o many.exr 2> many_progress.txt
  for stage in "project incoming" "convolve"; do
    want=$(grep "^$stage (naive): [0-9]* texels in" one_progress.txt | sed 's/ in .*//')
    got=$(grep "^$stage (naive): [0-9]* texels in" many_progress.txt | sed 's/ in .*//')
    [ -n "$want" ] && [ "$want" = "$got" ] || fail "$stage at $NP ranks reported '$got', one process '$want'"
  done
  ;;
precompute)
  # The whole pipeline on a built-in scene (preview quality, a small atlas): the package folder of
  # one process, file for file. Same package name in two folders (the manifest names its folder).
  mkdir one many
  PRE=(precompute cushion-box --quality preview --texel-density 8 --threads 1)
  (cd one && "$SLF" --quiet "${PRE[@]}" -o room.slfscene)
  (cd many && mpi "$NP" "$SLF" --quiet "${PRE[@]}" -o room.slfscene)
  diff -r one many > diff.txt || fail "precompute at $NP ranks differs from one process: $(head -c 400 diff.txt)"
  [ -n "$(ls many/room.slfscene/objects/*.slfc)" ] || fail "no .slfc in the package"
  # A BTF object (incoming bake, generation, compression) beside a reference one.
  "$SLF" --quiet btf make lambert:0.9 --size 2 --directions ubo81 -o a.btf.exr
  cat > scene.json <<'JSON'
{"objects": [{"name": "ball", "builtin": "sphere", "btf": "a.btf.exr", "atlas_size": 16},
  {"name": "floor", "quad": {"corner": [-2, -2, -1], "edge_u": [4, 0, 0], "edge_v": [0, 4, 0]}, "atlas_size": 8}],
 "environment": {"radiance": 1}}
JSON
  PRE=(precompute "$DIR/scene.json" --quality preview --spp 2 --threads 1 --json)
  (cd one && "$SLF" --quiet "${PRE[@]}" -o btf.slfscene > ../one.json)
  (cd many && mpi "$NP" "$SLF" --quiet "${PRE[@]}" -o btf.slfscene > ../many.json)
  grep -q '"route": "btf"' many.json || fail "no BTF object precomputed: $(cat many.json)"
  diff -r one/btf.slfscene many/btf.slfscene > diff.txt || fail "BTF precompute at $NP ranks differs: $(head -c 400 diff.txt)"
  ;;
*) fail "unknown case $CASE" ;;
esac
echo "ok: $CASE at $NP ranks"
