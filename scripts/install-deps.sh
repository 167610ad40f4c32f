#!/usr/bin/env bash
# Installs every Debian 12 package slfkit needs to build, test, benchmark and run its demo.
# Idempotent: packages already present are skipped by apt. Works as root or through sudo.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  ccache                   # compiler cache (a clean build is ~9 min on 2 cores)
  time                     # /usr/bin/time: peak memory in benchmarks
  bc python3               # the demo script: stage timings and report.md
  libeigen3-dev            # linear algebra, eigen-solvers
  libopenexr-dev libimath-dev openexr   # HDR I/O (+ exrheader)
  libzstd-dev              # zstd frames around .slfc files on disk (slf compress --zstd)
  openimageio-tools        # oiiotool, used by tests to check our files are readable
  libopenblas-dev          # SGEMM in the compressor
  libtbb-dev               # parallel loops
  libcli11-dev             # command line
  nlohmann-json3-dev       # manifests and scene files
  libstb-dev               # PNG writing
  libfmt-dev               # formatting
  libgtest-dev libgmock-dev libbenchmark-dev
  libembree-dev            # ray tracing (bake)
  libtinyobjloader-dev libtinygltf-dev   # OBJ / glTF meshes (scene)
  libassimp-dev            # FBX, COLLADA, OBJ, PLY ... scene import (slf scene import, package)
  libepoxy-dev libegl-dev libegl-mesa0 libgl1-mesa-dri libgl-dev   # headless OpenGL 4.5 (render)
  libglfw3-dev libimgui-dev   # viewer window + Dear ImGui (glfw/opengl3 backends)
  xvfb xauth               # viewer smoke tests under a virtual X server; stock osgviewer's window (Xvfb -fbdir, tests/osg)
  clang libclang-rt-14-dev # libFuzzer targets (make fuzz; libclang_rt.fuzzer)
  clang-format             # the layout check (scripts/check-format.sh, docs/code-style.md)
  libopenmpi-dev openmpi-bin   # MPI bake, generation and compression (mpirun -np N slf ...)
  libopenscenegraph-dev openscenegraph   # osgSLF: the OpenSceneGraph node kit; osgviewer for packages
  libmeshoptimizer-dev     # simplified meshes for the final pass
  nodejs                   # the Khronos glTF-Validator (npm gltf-validator) in the export tests
)
# npm: Debian's package, unless the installed nodejs brings its own (NodeSource's does, and
# conflicts with Debian's npm).
if ! command -v npm >/dev/null 2>&1; then PACKAGES+=(npm); fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# The glTF-Validator for the export tests, after the packages (npm), whichever exit is taken.
trap 'rc=$?; [ $rc -ne 0 ] || bash "$(dirname "$0")/install-gltf-validator.sh" || exit 1' EXIT
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1
  fi
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
