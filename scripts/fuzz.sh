#!/usr/bin/env bash
# Runs every libFuzzer harness of fuzz/ (docs/fuzzing.md) for SECONDS each, after replaying its kept
# regression inputs (fuzz/regressions/<harness>/). Needs the `fuzz` preset built
# (cmake --preset fuzz && cmake --build --preset fuzz). Seeds come fresh from fuzz_seeds; the
# growing corpus stays in build/fuzz/corpus/<harness>/ between runs; a finding is written to
# build/fuzz/findings/ and makes the script exit 1 (copy it into fuzz/regressions/<harness>/ once
# fixed). Usage: scripts/fuzz.sh SECONDS [HARNESS...]; XACKTR_FUZZ_RUNS=N also ends each harness
# after N executions (libFuzzer's -runs), whichever comes first.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:?usage: scripts/fuzz.sh SECONDS [HARNESS...]}
shift
build=build/fuzz
bin=$build/fuzz
if [ ! -x "$bin/fuzz_seeds" ]; then
  echo "fuzz.sh: $bin/fuzz_seeds missing: build the fuzz preset first" >&2
  exit 2
fi
harnesses=("$@")
if ((${#harnesses[@]} == 0)); then
  mapfile -t harnesses < <(find "$bin" -maxdepth 1 -name 'fuzz_*' -type f -executable ! -name fuzz_seeds -printf '%f\n' | sort)
fi
rm -rf "$build/seeds"
"$bin/fuzz_seeds" "$build/seeds" >/dev/null
mkdir -p "$build/findings"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:allocator_may_return_null=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
limits=(-max_total_time="$seconds")
if [ -n "${XACKTR_FUZZ_RUNS:-}" ]; then limits+=(-runs="$XACKTR_FUZZ_RUNS"); fi
failed=()
printf '%-24s %12s %8s %8s\n' harness executions seconds corpus
for h in "${harnesses[@]}"; do
  regressions=(fuzz/regressions/"$h"/*)
  if [ -e "${regressions[0]}" ] && ! "$bin/$h" "${regressions[@]}" >"$build/findings/$h.regressions.log" 2>&1; then
    echo "fuzz.sh: $h fails a kept regression input: $build/findings/$h.regressions.log" >&2
    failed+=("$h")
    continue
  fi
  mkdir -p "$build/corpus/$h"
  log=$build/findings/$h.log
  if ! "$bin/$h" "${limits[@]}" -rss_limit_mb=3072 -malloc_limit_mb=2048 -timeout=20 \
      -artifact_prefix="$build/findings/$h-" -print_final_stats=1 \
      "$build/corpus/$h" "$build/seeds/$h" >"$log" 2>&1; then
    echo "fuzz.sh: $h found a problem (log: $log):" >&2
    grep -E 'property violated|ERROR:|runtime error|Test unit written' "$log" | head -5 >&2 || true
    failed+=("$h")
    continue
  fi
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  took=$(grep -o 'Done [0-9]* runs in [0-9]* second' "$log" | awk '{print $5}')
  printf '%-24s %12s %8s %8s\n' "$h" "${runs:-?}" "${took:-?}" "$(find "$build/corpus/$h" -type f | wc -l)"
done
if ((${#failed[@]})); then
  echo "fuzz.sh: findings in: ${failed[*]}" >&2
  exit 1
fi
echo "fuzz.sh: ${#harnesses[@]} harnesses, no finding"
