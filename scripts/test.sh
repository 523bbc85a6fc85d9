#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds the release and tsan presets, runs ctest
# on both and the smoke test under every installed BLAS/LAPACK alternative, then builds the fuzz
# preset and runs every libFuzzer harness briefly (XACKTR_FUZZ_SECONDS each, default 15). Exit code
# 0 only when every test passed.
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
echo "== fuzz: build, kept regression inputs, ${XACKTR_FUZZ_SECONDS:=15} s per harness"
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz -j "$jobs"
bash scripts/fuzz.sh "$XACKTR_FUZZ_SECONDS"
echo "== all tests passed in $(( $(date +%s) - start )) s"
