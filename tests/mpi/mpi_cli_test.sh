#!/usr/bin/env bash
# `mpirun -np 2 xacktr train` end to end (docs/scale-out.md): two runs write the same checkpoint
# bytes, a resume under 2 ranks continues bit for bit, a checkpoint refuses another rank count, an
# uneven split and ranks on different kernels are refused, and a killed rank ends the job within
# 10 s naming it while the last checkpoint stays valid. Usage: mpi_cli_test.sh MPIEXEC XACKTR WORKDIR (as root, with
# OMPI_ALLOW_RUN_AS_ROOT=1 and OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 set).
set -u
mpiexec=$1
xacktr=$2
work=$3
rm -rf "$work" && mkdir -p "$work"
failures=0
passes=0
check() {  # check DESCRIPTION CONDITION...
  local what=$1
  shift
  if "$@"; then
    echo "ok: $what"; passes=$((passes + 1))
  else
    echo "FAIL: $what"; cat "$work/out.txt"; failures=$((failures + 1))
  fi
}
ranks2() { "$mpiexec" --oversubscribe -np 2 "$xacktr" "$@"; }
echo '{"checkpoint_interval_updates": 2}' >"$work/config.json"
train_args=(--config "$work/config.json" --env maze:my-way-home-very-sparse --expert "$work/e.xexp"
  --expert-advantage simple --no-dds)

"$xacktr" expert solve maze:my-way-home-very-sparse --episodes 2 --out "$work/e.xexp" >"$work/out.txt" 2>&1
check "expert solve" test $? -eq 0
ranks2 train "${train_args[@]}" --envs 4 --frames 480 --out "$work/a" >"$work/out.txt" 2>&1
check "2 ranks train" test $? -eq 0
check "rank 0 alone reports the run" grep -q "data-parallel: 2 ranks (mpi), 2 envs and 128 expert samples each" "$work/out.txt"
check "rank 0 alone prints the summary" test "$(grep -c "done: 2 updates, 640 frames" "$work/out.txt")" -eq 1
ranks2 train "${train_args[@]}" --envs 4 --frames 480 --out "$work/b" >"$work/out.txt" 2>&1
check "two 2-rank runs write the same checkpoint bytes" cmp -s "$work/a/checkpoint.xckpt" "$work/b/checkpoint.xckpt"

ranks2 train "${train_args[@]}" --envs 4 --frames 240 --out "$work/c" >"$work/out.txt" 2>&1
ranks2 train --out "$work/c" --resume --frames 480 --no-dds >"$work/out.txt" 2>&1
check "resume under 2 ranks" test $? -eq 0
check "the resumed run ends with the straight run's bytes" cmp -s "$work/a/checkpoint.xckpt" "$work/c/checkpoint.xckpt"

"$xacktr" train --out "$work/c" --resume --frames 720 --no-dds >"$work/out.txt" 2>&1
check "one process refuses a 2-rank checkpoint (exit 3)" test $? -eq 3
check "the refusal names both rank counts" grep -q "written by a run of 2 rank(s), and this run has 1: resume it with mpirun -np 2" "$work/out.txt"

ranks2 train "${train_args[@]}" --envs 3 --frames 240 --out "$work/d" >"$work/out.txt" 2>&1
check "3 envs over 2 ranks is refused" test $? -ne 0
check "the refusal says why" grep -q "must be multiples of the rank count (2)" "$work/out.txt"

# Ranks on different kernels (what hosts of different CPUs load in a portable build) are refused
# at the start, each naming its own; here rank 0 is pinned to the baseline variant. Only where the
# pin changes what this build loads (a build with ISA variants on an AVX2 CPU).
baseline=GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2
if [ "$(env "$baseline" "$xacktr" --version | grep '^kernels')" != "$("$xacktr" --version | grep '^kernels')" ]; then
  "$mpiexec" --oversubscribe -np 1 -x "$baseline" "$xacktr" train "${train_args[@]}" --envs 4 --frames 480 \
    --out "$work/k" : -np 1 "$xacktr" train "${train_args[@]}" --envs 4 --frames 480 --out "$work/k" \
    >"$work/out.txt" 2>&1
  check "ranks on different kernels are refused" test $? -ne 0
  check "the refusal names the baseline rank's kernels" grep -q "the ranks run different nn / kfac kernels (this rank: nn baseline" "$work/out.txt"
  check "no checkpoint is written" test ! -e "$work/k/checkpoint.xckpt"
else
  echo "skip: ranks on different kernels (this build loads one variant whatever the CPU)"
fi

# A killed rank: rank 1 gets SIGKILL once a checkpoint exists; mpirun must end rank 0 too.
ranks2 train "${train_args[@]}" --envs 4 --frames 10M --out "$work/k" >"$work/out.txt" 2>&1 &
job=$!
for _ in $(seq 1 300); do [ -f "$work/k/checkpoint.xckpt" ] && break; sleep 0.1; done
rank1=""
for p in $(pgrep -f "$work/k"); do
  if tr '\0' '\n' <"/proc/$p/environ" 2>/dev/null | grep -qx "OMPI_COMM_WORLD_RANK=1"; then rank1=$p; fi
done
check "found rank 1 of the running job" test -n "$rank1"
killed_at=$(date +%s.%N)
kill -9 "$rank1" 2>/dev/null
rc=0
for _ in $(seq 1 100); do kill -0 "$job" 2>/dev/null || break; sleep 0.1; done
if kill -0 "$job" 2>/dev/null; then
  pkill -9 -f "$work/k"; rc=124
else
  wait "$job"; rc=$?
fi
took=$(echo "$(date +%s.%N) - $killed_at" | bc)
echo "the job ended ${took} s after the kill, exit $rc"
check "the job ends non-zero within 10 s of the kill" test "$rc" -ne 0 -a "$rc" -ne 124
check "the message names the lost rank" grep -q "process rank 1 .* exited on signal 9" "$work/out.txt"
ranks2 train --out "$work/k" --resume --frames 2400 --no-dds >"$work/out.txt" 2>&1
check "the last checkpoint of the killed job resumes" test $? -eq 0

echo "$passes passed, $failures failed"
[ "$failures" -eq 0 ]
