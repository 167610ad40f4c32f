#!/usr/bin/env bash
# The tree stays formatted: clang-format (the repository's .clang-format, docs/code-style.md)
# over every tracked C++ file. Prints the files that differ and exits 1 if any does.
# With --fix: formats them in place instead.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=(--dry-run --Werror)
[ "${1:-}" = "--fix" ] && mode=(-i)
mapfile -t files < <(git ls-files '*.cpp' '*.h' | grep -v '^tests/data/')
clang-format "${mode[@]}" "${files[@]}"
echo "check-format: ${#files[@]} files formatted as .clang-format says"
