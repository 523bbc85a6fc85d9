#!/usr/bin/env bash
# Runs xacktr under every installed Debian BLAS/LAPACK alternative (reference, OpenBLAS serial /
# pthread / OpenMP, BLIS): for each libblas.so.3 choice, with the LAPACK of the same folder (else
# netlib's reference LAPACK) and that folder's libopenblas.so.0, it runs the K-FAC
# eigendecomposition test and a 13-update training (the first K-FAC preconditioner is computed at
# update 10), and checks which solver answered: LAPACK ssyevd under an OpenBLAS, Eigen's otherwise.
# Needs root (update-alternatives); restores every alternative's previous setting on exit. The
# switch is system-wide: a program started elsewhere on the machine meanwhile gets that BLAS
# (an xacktr run resumed then is correct, but not bit-identical to one under the usual BLAS).
#   scripts/blas-alternatives-smoke.sh BUILD_DIR     (e.g. build/release)
set -euo pipefail
build=$(cd "$1" && pwd)
xacktr=$build/apps/xacktr/xacktr
kfac_tests=$build/tests/xacktr_kfac_tests
if [ "$(id -u)" -ne 0 ]; then
  echo "blas-alternatives-smoke: skipped (needs root to switch the alternatives)"
  exit 0
fi
arch=$(gcc -print-multiarch)
blas=libblas.so.3-$arch lapack=liblapack.so.3-$arch openblas=libopenblas.so.0-$arch
work=$(mktemp -d)
saved=()
for name in "$blas" "$lapack" "$openblas"; do
  status=$(update-alternatives --query "$name" 2>/dev/null | sed -n 's/^Status: //p') || true
  value=$(update-alternatives --query "$name" 2>/dev/null | sed -n 's/^Value: //p') || true
  [ -n "$status" ] && saved+=("$name $status $value")
done
restore() {
  for entry in "${saved[@]}"; do
    read -r name status value <<<"$entry"
    if [ "$status" = auto ]; then update-alternatives --quiet --auto "$name"; else update-alternatives --quiet --set "$name" "$value"; fi
  done
  rm -rf "$work"
}
trap restore EXIT
listed() { update-alternatives --list "$1" 2>/dev/null | grep -qx "$2"; }
reference_lapack=$(update-alternatives --list "$lapack" | grep '/lapack/' | head -1 || true)
failures=0 runs=0
for blas_lib in $(update-alternatives --list "$blas"); do
  dir=$(dirname "$blas_lib")
  lapack_lib=$dir/liblapack.so.3
  listed "$lapack" "$lapack_lib" || lapack_lib=$reference_lapack
  [ -n "$lapack_lib" ] || { echo "skip $blas_lib: no LAPACK to pair it with"; continue; }
  update-alternatives --quiet --set "$blas" "$blas_lib"
  update-alternatives --quiet --set "$lapack" "$lapack_lib"
  listed "$openblas" "$dir/libopenblas.so.0" && update-alternatives --quiet --set "$openblas" "$dir/libopenblas.so.0"
  want="Eigen SelfAdjointEigenSolver"
  case "$lapack_lib" in */openblas*) want="LAPACK ssyevd" ;; esac
  what="BLAS $blas_lib, LAPACK $lapack_lib"
  runs=$((runs + 1))
  if ! "$kfac_tests" --gtest_filter='KfacPreconditioners.Eigendecomposition*' >"$work/kfac.txt" 2>&1; then
    echo "FAIL: $what: kfac eigendecomposition test"; cat "$work/kfac.txt"; failures=$((failures + 1)); continue
  fi
  rm -rf "$work/run"
  if ! "$xacktr" train --env maze:my-way-home-very-sparse --envs 2 --frames 2k --out "$work/run" --no-dds \
    >"$work/train.txt" 2>&1; then
    echo "FAIL: $what: xacktr train"; cat "$work/train.txt"; failures=$((failures + 1)); continue
  fi
  answered=$(sed -n 's/^K-FAC eigendecompositions: //p' "$work/train.txt")
  if [[ "$answered" != "$want"* ]] || ! grep -q "^done: 13 updates" "$work/train.txt"; then
    echo "FAIL: $what: expected '$want', 13 updates; got '$answered'"; cat "$work/train.txt"
    failures=$((failures + 1)); continue
  fi
  echo "ok: $what: $answered"
done
echo "blas-alternatives-smoke: $runs alternatives, $failures failed"
[ "$failures" -eq 0 ]
