#!/usr/bin/env bash
# Installs the Debian 12 packages xacktr needs, only when one is missing. Run as root.
# --test: also what only the test suite uses (the other BLAS/LAPACK alternatives, so that
# scripts/blas-alternatives-smoke.sh runs xacktr under each; OpenBLAS's pthread variant then becomes
# the system's default libblas.so.3 / liblapack.so.3, as numpy or PyTorch would make it) and clang
# with its libFuzzer and sanitizer runtimes for the fuzz preset, and pytest for the Python package.
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libopencv-dev
  libopenblas-serial-dev
  cyclonedds-dev cyclonedds-tools
  cc65
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev nlohmann-json3-dev
  libreaderwriterqueue-dev libconcurrentqueue-dev libboost-dev
  python3-dev pybind11-dev python3-numpy
  libopenmpi-dev openmpi-bin
)
if [ "${1:-}" = --test ]; then
  packages+=(libblas3 liblapack3 libopenblas0-pthread libblis4-serial clang-14 libclang-rt-14-dev python3-pytest python3-torch)
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "xacktr: installing missing Debian packages: ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then
    echo "xacktr: error: run as root (or install: apt-get install ${missing[*]})" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
