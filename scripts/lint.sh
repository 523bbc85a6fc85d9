#!/usr/bin/env bash
# Style and static checks on the project's own C++ sources: clang-format (fails on any diff) and,
# when a build folder with compile_commands.json exists, clang-tidy with the repo's .clang-tidy.
# Usage: scripts/lint.sh [build-dir]   (default build/release)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
mapfile -t files < <(git ls-files '*.cpp' '*.h' | grep -v '^roms-free-levels/carts/' | grep -v '^roms-free-levels/sdk/')
echo "clang-format: ${#files[@]} files"
clang-format --dry-run --Werror "${files[@]}"
if [ -f "$build/compile_commands.json" ]; then
  mapfile -t sources < <(printf '%s\n' "${files[@]}" | grep '\.cpp$' | grep -v '^tests/' | grep -v '^bench/' | grep -v '^fuzz/')
  echo "clang-tidy: ${#sources[@]} files"
  clang-tidy -p "$build" --quiet "${sources[@]}"
  # The fuzz/ harnesses are only in the fuzz preset's compile database.
  if [ -f build/fuzz/compile_commands.json ]; then
    mapfile -t harnesses < <(printf '%s\n' "${files[@]}" | grep '^fuzz/.*\.cpp$')
    echo "clang-tidy (fuzz preset): ${#harnesses[@]} files"
    clang-tidy -p build/fuzz --quiet "${harnesses[@]}"
  fi
else
  echo "clang-tidy: skipped (no $build/compile_commands.json; configure a preset first)"
fi
