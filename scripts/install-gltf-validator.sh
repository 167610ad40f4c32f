#!/usr/bin/env bash
# The Khronos glTF-Validator (npm package gltf-validator, a library) for the glTF export tests
# (tests/gltf/validate.mjs), installed into the project-local folder tools/node_modules (ignored
# by git) so that the tests find it without the network. Idempotent: does nothing when the pinned
# version is already there. Called by scripts/install-deps.sh; SLF_SKIP_GLTF_VALIDATOR=1 skips it.
set -euo pipefail
VERSION=2.0.0-dev.3.10
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PREFIX="$ROOT/tools"
PKG="$PREFIX/node_modules/gltf-validator/package.json"

if [ "${SLF_SKIP_GLTF_VALIDATOR:-0}" = 1 ]; then echo "install-gltf-validator: skipped"; exit 0; fi
if [ -f "$PKG" ] && grep -q "\"version\": *\"$VERSION\"" "$PKG"; then
  echo "install-gltf-validator: gltf-validator $VERSION present"
  exit 0
fi
if ! command -v npm >/dev/null 2>&1; then
  echo "install-gltf-validator: npm not found (scripts/install-deps.sh installs nodejs and npm)" >&2
  exit 1
fi
mkdir -p "$PREFIX"
echo "install-gltf-validator: installing gltf-validator@$VERSION into $PREFIX/node_modules"
npm install --no-save --no-audit --no-fund --prefix "$PREFIX" "gltf-validator@$VERSION"
