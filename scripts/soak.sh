#!/usr/bin/env bash
# Soak test (docs/failure-behaviour.md, "Soak"): the pipelined trainer with expert data under
# ThreadSanitizer for MINUTES, with a metrics recorder attached over DDS, in cycles that each end
# one of three ways, chosen at random: SIGINT after a while (expect exit 130), SIGKILL while a
# checkpoint is being written (a checkpoint.xckpt.tmp.* file exists), or a disk that fills (the run
# folder is on a small tmpfs; a filler takes its free space: expect exit 4 naming the file). Every
# cycle but the first resumes the last. At the end: zero ThreadSanitizer reports, every resume
# started from a valid checkpoint and continued past it, no temp file left, and the final
# checkpoint evaluates. Exit 0 only then. Needs root for the tmpfs (without it the disk-full cycles
# are skipped, and it says so). Usage: scripts/soak.sh MINUTES [SEED]
set -euo pipefail
cd "$(dirname "$0")/.."
minutes=${1:?usage: scripts/soak.sh MINUTES [SEED]}
RANDOM=${2:-1}
root=$(pwd)
work=${XACKTR_SOAK_DIR:-/tmp/xacktr-soak}
cmake --preset soak >/dev/null
cmake --build --preset soak -j "$(nproc)" --target xacktr
bin=$root/build/soak/apps/xacktr/xacktr

umount "$work/disk" 2>/dev/null || true
rm -rf "$work"
mkdir -p "$work/disk" "$work/tsan"
disk_full=1
if ! mount -t tmpfs -o size=160m tmpfs "$work/disk" 2>/dev/null; then
  disk_full=0
  echo "soak: cannot mount a tmpfs (not root?): the disk-full cycles are skipped"
fi
trap 'kill $(jobs -p) 2>/dev/null || true; umount "$work/disk" 2>/dev/null || true' EXIT
run=$work/disk/run
export TSAN_OPTIONS="log_path=$work/tsan/report:second_deadlock_stack=1:suppressions=$root/tests/tsan.supp"
export XACKTR_LOG=info

"$bin" expert solve maze:my-way-home-very-sparse --episodes 4 --out "$work/expert.xexp" >"$work/solve.log" 2>&1
cat >"$work/config.json" <<EOF
{"env": "maze:my-way-home-very-sparse", "expert": "$work/expert.xexp", "mode": "pipelined",
 "num_envs": 4, "rollout_steps": 5, "fc_units": 32, "expert_batch": 8, "total_frames": 1000000000,
 "log_interval_updates": 1, "checkpoint_interval_updates": 4, "eval_interval_updates": 0,
 "progress_bar": false, "kfac": {"cold_iterations": 2, "refresh_interval_updates": 3, "refresh_lag_updates": 1}}
EOF
"$bin" metrics record --out "$work/metrics.csv" >"$work/metrics.log" 2>&1 &
recorder=$!

# Waits up to $2 seconds for pid $1 and sets `code` to its exit code; a run that has not stopped
# by then is killed and reported as 255 (a hang is a failure).
wait_for() {
  local pid=$1 limit=$2
  for _ in $(seq 1 $((limit * 10))); do
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  if kill -0 "$pid" 2>/dev/null; then
    kill -KILL "$pid"
    wait "$pid" 2>/dev/null || true
    code=255
    return
  fi
  set +e
  wait "$pid" 2>/dev/null
  code=$?
  set -e
}

# The last update in progress.csv (0 when none).
last_update() { tail -n +2 "$run/progress.csv" 2>/dev/null | tail -1 | cut -d, -f1 | grep . || echo 0; }

deadline=$(($(date +%s) + minutes * 60))
cycles=0 resumes=0 failures=0
declare -A ended
while (($(date +%s) < deadline)); do
  cycles=$((cycles + 1))
  kind=$((RANDOM % 3))
  ((disk_full)) || kind=$((RANDOM % 2))
  args=(train --config "$work/config.json" --out "$run" --seed 5)
  if [ -f "$run/checkpoint.xckpt" ]; then
    args+=(--resume)
    resumes=$((resumes + 1))
  fi
  log=$work/cycle-$cycles.log
  "$bin" "${args[@]}" >"$log" 2>&1 &
  pid=$!
  case $kind in
    0) # SIGINT after 20..60 s
      sleep $((20 + RANDOM % 40))
      kill -INT "$pid" 2>/dev/null || true
      expected=130 what=sigint ;;
    1) # SIGKILL while a checkpoint is being written (or after about 2 minutes without catching one)
      what=sigkill-later
      for _ in $(seq 1 20000); do
        if compgen -G "$run/checkpoint.xckpt.tmp.*" >/dev/null; then
          what=sigkill-in-write
          break
        fi
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.005
      done
      kill -KILL "$pid" 2>/dev/null || true
      expected=137 ;;
    2) # the disk fills after 20..50 s, and is freed once the run has stopped
      sleep $((20 + RANDOM % 30))
      dd if=/dev/zero of="$work/disk/filler" bs=1M 2>/dev/null || true
      expected=4 what=disk-full ;;
  esac
  wait_for "$pid" 180
  rm -f "$work/disk/filler"
  ended[$what]=$((${ended[$what]:-0} + 1))
  resumed_at=$(sed -n 's/.*resumed .* at update \([0-9]*\),.*/\1/p' "$log" | head -1)
  status=ok
  if [ "$code" -ne "$expected" ]; then
    status="exit $code, expected $expected"
  elif grep -q -- --resume <<<"${args[*]}" && [ -z "$resumed_at" ]; then
    status="did not resume"
  elif [ -n "$resumed_at" ] && [ "$(last_update)" -le "$resumed_at" ] && [ "$kind" -ne 1 ]; then
    status="no update after resuming at $resumed_at"
  elif [ "$what" = disk-full ] && ! grep -q "$run" "$log"; then
    status="the disk-full message names no file"
  fi
  [ "$status" = ok ] || failures=$((failures + 1))
  echo "soak: cycle $cycles ($what): exit $code, resumed at ${resumed_at:--}, last update $(last_update): $status"
done

# A last clean start and stop, then the checks.
args=(train --config "$work/config.json" --out "$run" --seed 5)
[ -f "$run/checkpoint.xckpt" ] && args+=(--resume)
"$bin" "${args[@]}" >"$work/final.log" 2>&1 &
pid=$!
sleep 30
kill -INT "$pid" 2>/dev/null || true
wait_for "$pid" 180
[ "$code" -eq 130 ] || { echo "soak: the final run ended with $code, expected 130"; failures=$((failures + 1)); }
leftovers=$(find "$run" -name '*.tmp.*' | wc -l)
"$bin" eval "$run" --episodes 1 >"$work/eval.log" 2>&1 || failures=$((failures + 1))
kill -INT "$recorder" 2>/dev/null || true
wait "$recorder" 2>/dev/null || true
reports=$(find "$work/tsan" -type f | wc -l)
samples=$(($(wc -l <"$work/metrics.csv" 2>/dev/null || echo 1) - 1))
echo "soak: $minutes min, $cycles cycles (sigint ${ended[sigint]:-0}, sigkill during a checkpoint write" \
  "${ended[sigkill-in-write]:-0}, sigkill later ${ended[sigkill-later]:-0}, disk full ${ended[disk-full]:-0}), $resumes resumes, last update $(last_update)," \
  "$samples metrics samples recorded, $reports ThreadSanitizer reports, $leftovers temp files left, $failures failed cycles"
[ "$reports" -eq 0 ] && [ "$leftovers" -eq 0 ] && [ "$failures" -eq 0 ]
