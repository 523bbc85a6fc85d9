#!/usr/bin/env bash
# The main job: installs what is missing, builds the portable Release (the release preset: its
# network and K-FAC kernels load the AVX-512 / AVX2 / SSE2 variant this CPU runs, docs/CONTRIBUTING.md
# "ISA variants"), then trains expert-augmented ACKTR on the very-sparse maze until
# it solves it: the automatic expert writes 66 demonstrations, training shows progress on the
# terminal, and the run ends with a 20-episode evaluation, a plot and one sentence saying how
# often the agent reached the vest.
# Environment: XACKTR_DEMO_FRAMES (default 1M raw frames, about 3 minutes on 2 idle cores),
# XACKTR_DEMO_PRESET (default release, the portable build the tests use; release-native = -march=native).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
preset=${XACKTR_DEMO_PRESET:-release}
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -j "$(nproc)" --target xacktr
xacktr=./build/$preset/apps/xacktr/xacktr
run=runs/demo-very-sparse
frames=${XACKTR_DEMO_FRAMES:-1M}
mkdir -p "$run"
echo "== expert demonstrations (automatic maze expert)"
solve_log=$($xacktr expert solve maze:my-way-home-very-sparse --episodes 66 --out "$run/expert.xexp")
tail -n 1 <<<"$solve_log"
$xacktr expert info "$run/expert.xexp"
echo "== training: expert-augmented ACKTR, $frames frames"
$xacktr train --config configs/demo-maze-very-sparse.json --expert "$run/expert.xexp" --frames "$frames" \
  --out "$run" --plot "$run/curve.png" --no-dds
echo "== evaluation (20 episodes)"
$xacktr eval "$run" --episodes 20 | tee "$run/eval.txt"
reached=$(grep -c '^episode [0-9]*: return [1-9]' "$run/eval.txt" || true)
expert=$(sed -n 's/^solved \([0-9]*\)\/\([0-9]*\) episodes.*/\1 of \2/p' <<<"$solve_log" | tail -n 1)
echo "== done: curve $run/curve.png, logs $run/progress.csv, checkpoint $run/checkpoint.xckpt"
echo "The agent reached the vest in $reached of 20 evaluation episodes (the automatic expert reached it in $expert demonstrations)."
