#!/usr/bin/env bash
# Data-parallel training throughput on one machine, side by side (docs/scale-out.md):
#   ranks  mpirun -np 2 xacktr train, nn_threads 1 per rank (2 ranks x 1 thread)
#   one    xacktr train,             nn_threads 2           (1 process x 2 threads)
# the very-sparse maze with the expert (configs/demo-maze-very-sparse.json otherwise), run
# alternately ROUNDS times for UPDATES updates each from scratch; prints each run's frames/s and
# the median ratio. Usage: mpi_train_bench.sh XACKTR [UPDATES] [ROUNDS]   (defaults 60 3)
set -euo pipefail
xacktr=$1
updates=${2:-60}
rounds=${3:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
here=$(cd "$(dirname "$0")/.." && pwd)
"$xacktr" expert solve maze:my-way-home-very-sparse --episodes 66 --out "$work/e.xexp" >/dev/null
frames=$((updates * 32 * 20 * 4))
fps() {  # fps NAME NN_THREADS LAUNCH...
  local name=$1 threads=$2
  shift 2
  sed "s/\"nn_threads\": [0-9]*/\"nn_threads\": $threads/" "$here/configs/demo-maze-very-sparse.json" >"$work/$name.json"
  rm -rf "$work/$name"
  "$@" "$xacktr" train --config "$work/$name.json" --expert "$work/e.xexp" --frames "$frames" --out "$work/$name" \
    --no-dds --eval-interval 0 2>/dev/null | tr '\r' '\n' | sed -n 's/^done: .* \([0-9]*\) frames\/s$/\1/p'
}
ratios=()
for r in $(seq 1 "$rounds"); do
  ranks=$(fps ranks 1 mpirun --oversubscribe -np 2)
  one=$(fps one 2)
  ratio=$(echo "scale=3; $ranks / $one" | bc)
  ratios+=("$ratio")
  echo "round $r: 2 ranks x 1 thread $ranks frames/s, 1 process x 2 threads $one frames/s, ratio $ratio"
done
printf '%s\n' "${ratios[@]}" | sort -n | awk '{a[NR]=$1} END {print "median ratio (2 ranks / 1 process):", a[int((NR+1)/2)]}'
