#!/usr/bin/env bash
# The main job: installs what is missing, builds Release tuned for this machine (the
# release-native preset: -march=native, about 2x faster training than the portable build on an
# AVX2 CPU, docs/BENCHMARKS.md), then runs a short expert-augmented ACKTR training on the
# very-sparse maze: the automatic expert writes 66 demonstrations, training shows progress on the
# terminal, and the run ends with an evaluation and a plot.
# Environment: XACKTR_DEMO_FRAMES (default 60k raw frames, a few minutes on 2 cores),
# XACKTR_DEMO_PRESET (default release-native; release = the portable build the tests use).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
preset=${XACKTR_DEMO_PRESET:-release-native}
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -j "$(nproc)" --target xacktr
xacktr=./build/$preset/apps/xacktr/xacktr
run=runs/demo-very-sparse
frames=${XACKTR_DEMO_FRAMES:-60k}
mkdir -p "$run"
echo "== expert demonstrations (automatic maze expert)"
$xacktr expert solve maze:my-way-home-very-sparse --episodes 66 --out "$run/expert.xexp" | tail -n 1
$xacktr expert info "$run/expert.xexp"
echo "== training: expert-augmented ACKTR, $frames frames"
$xacktr train --config configs/demo-maze-very-sparse.json --expert "$run/expert.xexp" --frames "$frames" \
  --out "$run" --plot "$run/curve.png" --no-dds
echo "== evaluation"
$xacktr eval "$run" --episodes 5
echo "== done: curve $run/curve.png, logs $run/progress.csv, checkpoint $run/checkpoint.xckpt"
