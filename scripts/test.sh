#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds the release and tsan presets, runs ctest
# on both, then the smoke test under every installed BLAS/LAPACK alternative. Exit code 0 only when
# every test passed.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh --test
jobs=$(nproc)
start=$(date +%s)
for preset in release tsan; do
  echo "== configure + build: $preset"
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset" -j "$jobs"
done
echo "== ctest: release"
ctest --preset release -j "$jobs"
echo "== xacktr under each BLAS/LAPACK alternative"
bash scripts/blas-alternatives-smoke.sh build/release
echo "== ctest: tsan"
ctest --preset tsan -j "$jobs"
echo "== all tests passed in $(( $(date +%s) - start )) s"
