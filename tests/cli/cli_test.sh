#!/usr/bin/env bash
# End-to-end checks of the xacktr tool: exit codes for bad arguments and damaged inputs, and a
# tiny expert -> train -> eval -> plot round trip on the maze. Usage: cli_test.sh XACKTR WORKDIR
set -u
xacktr=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
failures=0
passes=0
expect_rc() {  # expect_rc CODE DESCRIPTION COMMAND...
  local want=$1 what=$2
  shift 2
  "$@" >"$work/out.txt" 2>&1
  local got=$?
  if [ "$got" -ne "$want" ]; then
    echo "FAIL: $what: exit $got, expected $want"; cat "$work/out.txt"; failures=$((failures + 1))
  else
    echo "ok: $what"; passes=$((passes + 1))
  fi
}
expect_rc 0 "help" "$xacktr" --help
# --version names the kernels in use: the loaded nn/kfac variant and the CPU's level, or one ISA.
expect_rc 0 "version" "$xacktr" --version
grep -Eq "^kernels: nn (x86-64-v[234]|baseline) \(.*\), kfac (x86-64-v[234]|baseline), on a (x86-64-v[234]|baseline) CPU$|^kernels: nn .* \(one ISA: a build without ISA variants\)$" \
  "$work/out.txt" || { echo "FAIL: --version kernels line"; cat "$work/out.txt"; failures=$((failures + 1)); }
expect_rc 2 "no subcommand" "$xacktr"
expect_rc 2 "unknown subcommand" "$xacktr" frobnicate
grep -q "unknown subcommand 'frobnicate'" "$work/out.txt" || { echo "FAIL: unknown subcommand message"; failures=$((failures + 1)); }
expect_rc 2 "unknown env family" "$xacktr" render nosuch:env --out "$work/r"
expect_rc 2 "bad frames suffix" "$xacktr" train --frames 5X --out "$work/x"
expect_rc 0 "render maze" "$xacktr" render maze:my-way-home --steps 3 --out "$work/frames"
[ -f "$work/frames/frame_000003.png" ] || { echo "FAIL: no PNG written"; failures=$((failures + 1)); }
printf 'junk' >"$work/bad.xexp"
expect_rc 3 "damaged expert file" "$xacktr" expert info "$work/bad.xexp"
expect_rc 0 "expert solve" "$xacktr" expert solve maze:my-way-home-very-sparse --episodes 2 --out "$work/e.xexp"
expect_rc 0 "expert replay verifies" "$xacktr" expert replay "$work/e.xexp"
expect_rc 0 "train" "$xacktr" train --env maze:my-way-home-very-sparse --expert "$work/e.xexp" --envs 2 \
  --frames 320 --out "$work/run" --no-dds --expert-advantage simple
expect_rc 0 "eval" "$xacktr" eval "$work/run" --episodes 1
# The expert's stacks must be the agent's: another frame skip is refused naming the file; a mask
# flag that masks nothing on this env (the maze has no HUD) is not a difference.
expect_rc 3 "an expert of another frame skip" "$xacktr" train --env maze:my-way-home-very-sparse \
  --expert "$work/e.xexp" --envs 2 --frames 160 --out "$work/run-skip" --no-dds --set preprocess.frame_skip=2
grep -q "e.xexp: its observations were made with frame_skip 4 (this run: 2)" "$work/out.txt" ||
  { echo "FAIL: frame-skip mismatch message"; cat "$work/out.txt"; failures=$((failures + 1)); }
expect_rc 0 "an expert with an equivalent mask setting" "$xacktr" train --env maze:my-way-home-very-sparse \
  --expert "$work/e.xexp" --envs 2 --frames 160 --out "$work/run-nomask" --no-dds --set preprocess.mask_hud=false \
  --expert-advantage simple
# expert solve --mask: the dataset masks a region; a run must mask the same one (preprocess.mask).
expect_rc 0 "expert solve --mask" "$xacktr" expert solve maze:my-way-home-very-sparse --episodes 1 --mask 0,0,16,8 \
  --out "$work/masked.xexp"
expect_rc 3 "an expert with another masked region" "$xacktr" train --env maze:my-way-home-very-sparse \
  --expert "$work/masked.xexp" --envs 2 --frames 160 --out "$work/run-m1" --no-dds
grep -q "masked region \[0, 0, 16, 8\] (this run: none)" "$work/out.txt" ||
  { echo "FAIL: masked-region mismatch message"; cat "$work/out.txt"; failures=$((failures + 1)); }
expect_rc 0 "an expert with the same masked region" "$xacktr" train --env maze:my-way-home-very-sparse \
  --expert "$work/masked.xexp" --envs 2 --frames 160 --out "$work/run-m2" --no-dds --set 'preprocess.mask=[0,0,16,8]' \
  --expert-advantage simple
expect_rc 0 "train --set" "$xacktr" train --env maze:my-way-home-very-sparse --expert "$work/e.xexp" --envs 2 \
  --frames 160 --out "$work/run-set" --no-dds --set kfac.kl_clip=0.01 --set eval_episodes=3
if grep -q '"kl_clip": 0.01,' "$work/run-set/config.json" && grep -q '"eval_episodes": 3' "$work/run-set/config.json"; then
  echo "ok: --set reached config.json"; passes=$((passes + 1))
else
  echo "FAIL: --set did not reach config.json"; cat "$work/run-set/config.json"; failures=$((failures + 1))
fi
expect_rc 2 "--set of an unknown key" "$xacktr" train --frames 160 --out "$work/run-x" --no-dds --set kfac.lr=1
grep -q "unknown key 'kfac.lr'" "$work/out.txt" || { echo "FAIL: --set unknown key message"; failures=$((failures + 1)); }
# --resume takes the run's own settings (2 envs, the simple expert advantage) from its
# config.json: with the defaults (32 envs) the checkpoint would not match.
expect_rc 0 "resume with the run's configuration" "$xacktr" train --out "$work/run" --resume --frames 640 --no-dds
if grep -q "2 envs x 20 steps, 640 frames" "$work/out.txt" && grep -q "done: 4 updates, 640 frames" "$work/out.txt"; then
  echo "ok: resume continued the 2-env run to 640 frames"; passes=$((passes + 1))
else
  echo "FAIL: resume did not continue the 2-env run"; cat "$work/out.txt"; failures=$((failures + 1))
fi
# A model folder evaluates exactly as its run: the same returns and lengths on the same seed.
expect_rc 0 "export" "$xacktr" export "$work/run" --out "$work/model"
expect_rc 0 "eval the run" "$xacktr" eval "$work/run" --episodes 2 --seed 99
grep '^episode' "$work/out.txt" >"$work/run-episodes.txt"
expect_rc 0 "eval the model" "$xacktr" eval "$work/model" --episodes 2 --seed 99
if [ -s "$work/run-episodes.txt" ] && grep '^episode' "$work/out.txt" | cmp -s - "$work/run-episodes.txt" &&
  [ "$(stat -c %s "$work/model/policy.xckpt")" -lt "$(stat -c %s "$work/run/checkpoint.xckpt")" ]; then
  echo "ok: the exported model evaluates as its run and is smaller"; passes=$((passes + 1))
else
  echo "FAIL: exported model"; cat "$work/out.txt" "$work/run-episodes.txt"; failures=$((failures + 1))
fi
# The shipped models (models/README.md) still load and play their games: a change to a level
# or cartridge that invalidates them fails here until they are retrained and exported again.
models=$(cd "$(dirname "$0")/../../models" && pwd)
for model in "$models"/*/; do
  expect_rc 0 "shipped model $(basename "$model")" "$xacktr" eval "$model" --episodes 1 --seed 9001
done
# The cartridge's evaluations count its milestones (first key, door, jewel: any score takes one).
expect_rc 0 "milestones of a cartridge evaluation" "$xacktr" eval "$models/montezuma-like-expert-acktr" --episodes 3 --seed 9001
scored=$(grep -c '^episode [0-9]*: return [1-9]' "$work/out.txt")
keys=$(sed -n 's/^milestones: key \([0-9]\), door [0-9], jewel [0-9] of 3 episodes$/\1/p' "$work/out.txt")
if [ -n "$keys" ] && [ "$keys" -le "$scored" ] && { [ "$scored" -eq 0 ] || grep -q "^milestones: .*[1-9]" "$work/out.txt"; }; then
  echo "ok: a cartridge evaluation counts key, door and jewel ($scored of 3 scored, $keys with a key)"
  passes=$((passes + 1))
else
  echo "FAIL: the milestones of a cartridge evaluation"; cat "$work/out.txt"; failures=$((failures + 1))
fi
expect_rc 2 "export into the run folder" "$xacktr" export "$work/run" --out "$work/run"
printf 'junk' >"$work/model/policy.xckpt"
expect_rc 3 "damaged model" "$xacktr" eval "$work/model" --episodes 1
grep -q "policy.xckpt" "$work/out.txt" || { echo "FAIL: damaged model message"; failures=$((failures + 1)); }
# The video holds one frame per agent step of episode 0: the AVI headers say so (avih
# dwTotalFrames, strh dwLength) and the file holds that many JPEG images (start-of-image markers;
# 0xFFD8 cannot occur inside JPEG entropy-coded data).
expect_rc 0 "eval video" "$xacktr" eval "$work/run" --episodes 1 --video "$work/eval.avi"
steps=$(sed -n 's/^episode 0: return .*, \([0-9]*\) steps$/\1/p' "$work/out.txt")
avi_u32() {  # avi_u32 FILE TAG OFFSET: the u32 at OFFSET bytes after the first TAG
  local at
  at=$(LC_ALL=C grep -obUa "$2" "$1" | head -1 | cut -d: -f1)
  [ -n "$at" ] && od -An -tu4 -j $((at + $3)) -N4 "$1" | tr -d ' '
}
if [ -z "$steps" ] || [ ! -s "$work/eval.avi" ] || [ "$(head -c 4 "$work/eval.avi")" != RIFF ]; then
  echo "FAIL: eval video: no AVI or no episode length"; failures=$((failures + 1))
else
  total=$(avi_u32 "$work/eval.avi" avih 24)
  length=$(avi_u32 "$work/eval.avi" strh 40)
  images=$(LC_ALL=C grep -obUaP '\xff\xd8\xff' "$work/eval.avi" | wc -l)
  if [ "$total" = "$steps" ] && [ "$length" = "$steps" ] && [ "$images" -eq "$steps" ]; then
    echo "ok: eval video has $steps frames"; passes=$((passes + 1))
  else
    echo "FAIL: eval video: episode of $steps steps, AVI says $total / $length frames, $images JPEG images"
    failures=$((failures + 1))
  fi
fi
expect_rc 0 "plot" "$xacktr" plot "$work/run" --out "$work/curve.png"
[ -s "$work/curve.png" ] || { echo "FAIL: no plot"; failures=$((failures + 1)); }
# Metrics over DDS on the loopback interface: train publishes RuntimeHealth with every logged
# update, `metrics record` writes it to CSV and `metrics watch` shows it.
loopback="file://$(cd "$(dirname "$0")/../.." && pwd)/metrics/config/cyclonedds-loopback.xml"
domain=$((1 + $$ % 100))
health_run="health-$$"
printf '{"log_interval_updates": 1, "actor_threads": 2}\n' >"$work/log_every_update.json"
# `record` and `train` run without CYCLONEDDS_URI (the built-in loopback default), `watch` with the
# shipped loopback file: the default reaches the same local peers.
env -u CYCLONEDDS_URI "$xacktr" metrics record --domain "$domain" --run "$health_run" --seconds 500 \
  --out "$work/metrics.csv" >"$work/record.txt" 2>&1 &
record_pid=$!
CYCLONEDDS_URI=$loopback "$xacktr" metrics watch --plain --domain "$domain" --run "$health_run" --seconds 500 \
  >"$work/watch.txt" 2>&1 &
watch_pid=$!
# --dds-wait: training starts once both subscribers are matched, so no best-effort sample is lost.
expect_rc 0 "train publishes metrics" env -u CYCLONEDDS_URI "$xacktr" train \
  --config "$work/log_every_update.json" --env maze:my-way-home-very-sparse --envs 4 --frames 960 \
  --out "$work/$health_run" --dds-domain "$domain" --dds-wait 60 --expert "$work/e.xexp" --expert-advantage simple
sleep 1  # the last samples cross the loopback interface
kill -TERM "$record_pid" "$watch_pid"
wait "$record_pid"; record_rc=$?
wait "$watch_pid"; watch_rc=$?
# Columns (docs/metrics.md): 1 topic, 4 update, 22 threads, 23 parameter_version, 24 max lag.
# Synchronous mode: lag 0 and the learner's version equals the update just logged.
health_rows=$(awk -F, '$1 == "RuntimeHealth" { n++ } END { print n + 0 }' "$work/metrics.csv" 2>/dev/null)
good_rows=$(awk -F, '$1 == "RuntimeHealth" && $22 ~ /^inference=[0-9.e-]+;learner=[0-9.e-]+;actor-0=[0-9.e-]+;actor-1=[0-9.e-]+$/ &&
  $24 == "0" && $23 == $4 && $4 >= 1 && $4 <= 3 { n++ } END { print n + 0 }' "$work/metrics.csv" 2>/dev/null)
if [ "$record_rc" -eq 130 ] && [ "${health_rows:-0}" -ge 1 ] && [ "$good_rows" = "$health_rows" ]; then
  echo "ok: metrics record wrote $health_rows RuntimeHealth rows"; passes=$((passes + 1))
else
  echo "FAIL: metrics record: exit $record_rc, $good_rows of $health_rows RuntimeHealth rows as expected"
  cat "$work/record.txt" "$work/metrics.csv"; failures=$((failures + 1))
fi
if [ "$watch_rc" -eq 130 ] && grep -q "$health_run.*update 3 ranks 1 params v3 lag max 0 .*busy: inference" "$work/watch.txt"; then
  echo "ok: metrics watch shows the health"; passes=$((passes + 1))
else
  echo "FAIL: metrics watch: exit $watch_rc"; tail -20 "$work/watch.txt"; failures=$((failures + 1))
fi
# --optimizer sgd / rmsprop: a 4-update run and a 2-update run resumed to 4 write byte-identical
# checkpoints (synchronous mode), and the resume takes the optimizer from the run's config.json.
for optimizer in sgd rmsprop; do
  "$xacktr" train --env maze:my-way-home-very-sparse --envs 2 --frames 640 --out "$work/$optimizer-straight" \
    --no-dds --optimizer "$optimizer" >/dev/null 2>&1
  "$xacktr" train --env maze:my-way-home-very-sparse --envs 2 --frames 320 --out "$work/$optimizer-resumed" \
    --no-dds --optimizer "$optimizer" >/dev/null 2>&1
  expect_rc 0 "resume an $optimizer run" "$xacktr" train --out "$work/$optimizer-resumed" --resume --frames 640 --no-dds
  if grep -q "optimizer $optimizer," "$work/out.txt" &&
    cmp -s "$work/$optimizer-straight/checkpoint.xckpt" "$work/$optimizer-resumed/checkpoint.xckpt"; then
    echo "ok: $optimizer: checkpoint and resume bit for bit"; passes=$((passes + 1))
  else
    echo "FAIL: $optimizer: the resumed run's checkpoint differs from the straight run's"; cat "$work/out.txt"
    failures=$((failures + 1))
  fi
done
# xacktr experiment: a 2 settings x 2 seeds x 2 updates grid, stopped by SIGINT after its first
# run finished (exit 130), then run again: the finished run is skipped, the others resume or
# start, and summary.md / summary.csv / curves.png cover all four.
cat >"$work/grid.json" <<'SPEC'
{"name": "tiny grid", "seeds": [1, 2],
 "base": {"env": "maze:my-way-home-very-sparse", "num_envs": 2, "total_frames": 320,
          "expert_advantage": "simple", "log_interval_updates": 1},
 "dataset": {"env": "maze:my-way-home-very-sparse", "episodes": 2},
 "settings": [{"name": "expert-acktr", "config": {}}, {"name": "acktr", "config": {"expert": ""}}],
 "threshold": 0.5, "eval": {"episodes": 2, "seed": 777}}
SPEC
"$xacktr" experiment "$work/grid.json" --out "$work/grid" >"$work/grid1.txt" 2>&1 &
grid_pid=$!
for _ in $(seq 1 900); do grep -q "seed 1: finished" "$work/grid1.txt" && break; sleep 0.1; done
kill -INT "$grid_pid"
wait "$grid_pid"; grid_rc=$?
expect_rc 0 "experiment resumes the grid" "$xacktr" experiment "$work/grid.json" --out "$work/grid"
finished=$(awk -F, 'NR > 1 { n += $3 } END { print n + 0 }' "$work/grid/summary.csv" 2>/dev/null)
if [ "$grid_rc" -eq 130 ] && grep -q "expert-acktr seed 1: finished before, skipped" "$work/out.txt" &&
  [ "$finished" = 4 ] && [ -s "$work/grid/curves.png" ] && grep -q "| acktr | 2 of 2 |" "$work/grid/summary.md"; then
  echo "ok: experiment: interrupted (exit 130), resumed, skipped the finished run, summarized 4 runs"
  passes=$((passes + 1))
else
  echo "FAIL: experiment: first exit $grid_rc, $finished runs finished"; cat "$work/grid1.txt" "$work/out.txt"
  failures=$((failures + 1))
fi
expect_rc 0 "experiment --summarize" "$xacktr" experiment "$work/grid" --summarize
# On the cartridge, a run's final evaluation counts the milestones and the summary has their table.
cat >"$work/cart-grid.json" <<'SPEC'
{"name": "tiny cartridge grid", "seeds": [1],
 "base": {"env": "cart:montezuma-like", "num_envs": 2, "total_frames": 320, "expert": ""},
 "settings": [{"name": "acktr", "config": {}}], "eval": {"episodes": 2, "seed": 777}}
SPEC
expect_rc 0 "cartridge experiment" "$xacktr" experiment "$work/cart-grid.json" --out "$work/cart-grid"
if grep -q '"name": "jewel"' "$work/cart-grid/acktr/seed-1/final_eval.json" &&
  grep -q "^| acktr | 1 | .* | [0-2] of 2 |$" "$work/cart-grid/summary.md" &&
  grep -q "first key (training) | key (final eval)" "$work/cart-grid/summary.md"; then
  echo "ok: a cartridge run's final evaluation and summary count its milestones"; passes=$((passes + 1))
else
  echo "FAIL: milestones in a cartridge experiment"; cat "$work/cart-grid/summary.md" "$work/out.txt"
  failures=$((failures + 1))
fi
printf '{"name": "x", "seeds": [1], "settings": [{"name": "a"}], "sedes": 1}\n' >"$work/bad-grid.json"
expect_rc 3 "experiment spec with an unknown key" "$xacktr" experiment "$work/bad-grid.json" --out "$work/grid-bad"
grep -q "bad-grid.json: the spec: unknown key 'sedes'" "$work/out.txt" ||
  { echo "FAIL: the bad spec's message"; cat "$work/out.txt"; failures=$((failures + 1)); }
# SIGINT mid-run: "stopped: ...", a checkpoint and exit 130 (not 0, so a script can tell an
# interrupted run from a finished one); --resume then finishes it with exit 0.
printf '{"log_interval_updates": 1}\n' >"$work/log1.json"
"$xacktr" train --config "$work/log1.json" --env maze:my-way-home-very-sparse --envs 2 --frames 1M \
  --out "$work/int" --no-dds >"$work/int.txt" 2>&1 &
int_pid=$!
for _ in $(seq 1 600); do grep -q "update 2 frames" "$work/int.txt" && break; sleep 0.1; done
kill -INT "$int_pid"
wait "$int_pid"; int_rc=$?
stopped=$(sed -n 's/^stopped: \([0-9]*\) updates.*/\1/p' "$work/int.txt")
if [ "$int_rc" -eq 130 ] && [ -n "$stopped" ] && [ -f "$work/int/checkpoint.xckpt" ] && ! grep -q "^done:" "$work/int.txt"; then
  echo "ok: SIGINT stops with exit 130 after $stopped updates"; passes=$((passes + 1))
  expect_rc 0 "resume after SIGINT" "$xacktr" train --out "$work/int" --resume --frames $(((stopped + 1) * 160)) --no-dds
  grep -q "^done: $((stopped + 1)) updates" "$work/out.txt" ||
    { echo "FAIL: the resume did not finish update $((stopped + 1))"; cat "$work/out.txt"; failures=$((failures + 1)); }
else
  echo "FAIL: SIGINT: exit $int_rc, stopped after '$stopped' updates"; cat "$work/int.txt"; failures=$((failures + 1))
fi
# A disk that fills at the first periodic checkpoint (a 4 MiB tmpfs; the checkpoint is ~50 MB):
# exit 4, a message naming the file, no temp file left. Needs root's mount; skipped without it.
mkdir -p "$work/small"
if mount -t tmpfs -o size=4m tmpfs "$work/small" 2>/dev/null; then
  printf '{"checkpoint_interval_updates": 2}\n' >"$work/ckpt2.json"
  expect_rc 4 "full disk at a periodic checkpoint" "$xacktr" train --config "$work/ckpt2.json" \
    --env maze:my-way-home-very-sparse --envs 2 --frames 800 --out "$work/small/run" --no-dds
  if grep -q "checkpoint.xckpt.*No space left on device" "$work/out.txt" && ! ls "$work/small/run" | grep -q '\.tmp\.'; then
    echo "ok: the full-disk error names the checkpoint and leaves no temp file"; passes=$((passes + 1))
  else
    echo "FAIL: full disk: message or temp files"; cat "$work/out.txt"; ls -la "$work/small/run"; failures=$((failures + 1))
  fi
  umount "$work/small"
else
  echo "skip: full disk (cannot mount a tmpfs here)"
fi
head -c 100 "$work/run/checkpoint.xckpt" >"$work/run/truncated" && mv "$work/run/truncated" "$work/run/checkpoint.xckpt"
expect_rc 3 "truncated checkpoint" "$xacktr" eval "$work/run" --episodes 1
echo "$passes passed, $failures failed"
[ "$failures" -eq 0 ]
