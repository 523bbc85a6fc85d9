#!/usr/bin/env bash
# nn_vs_torch: the paper network in xacktr::nn (bench/nn_bench) and in PyTorch
# (bench/nn_torch_bench.py) side by side in one session: forward at batch 32 and forward+backward at
# batch 640, samples/s and fraction of each one's GEMM roof measured in the same program run.
# Runs alternate (for each repeat: each nn_bench build, each followed by a torch run), so that load
# from other processes hits both; ours/torch ratios are taken per adjacent pair, then the median.
#
#   bench/nn_vs_torch.sh [--repeats N] [--threads T] [--seconds S] [BUILD_DIR ...]
#
# BUILD_DIR: a build folder holding bench/nn_bench (default: build/release and build/release-native,
# those that exist). PyTorch is NOT a project dependency: without it (Debian python3-torch) this
# prints how to install it and exits 0. The torch run uses OpenBLAS when libopenblas0-pthread is
# installed (nn_torch_bench.py switches to it whatever the system-wide libblas.so.3 choice).
# Raw outputs go to $TMPDIR (path printed).
set -euo pipefail
cd "$(dirname "$0")/.."

repeats=5
threads=2
seconds=2
builds=()
while [ $# -gt 0 ]; do
  case "$1" in
    --repeats) repeats=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    -h | --help) sed -n '2,15p' "$0"; exit 0 ;;
    -*) echo "nn_vs_torch: unknown option $1" >&2; exit 2 ;;
    *) builds+=("$1"); shift ;;
  esac
done
if [ ${#builds[@]} -eq 0 ]; then
  for b in build/release build/release-native; do [ -x "$b/bench/nn_bench" ] && builds+=("$b"); done
fi
if [ ${#builds[@]} -eq 0 ]; then
  echo "nn_vs_torch: no nn_bench found; build it first, e.g."
  echo "  cmake --preset release && cmake --build --preset release --target nn_bench"
  exit 2
fi
for b in "${builds[@]}"; do
  [ -x "$b/bench/nn_bench" ] || { echo "nn_vs_torch: $b/bench/nn_bench not found" >&2; exit 2; }
done

# Debian's torch is for Debian's interpreter; a python3 earlier on PATH (pyenv, venv) may lack it.
python=""
for candidate in ${PYTHON:-} /usr/bin/python3 python3; do
  if command -v "$candidate" >/dev/null 2>&1 && "$candidate" -c 'import torch' >/dev/null 2>&1; then
    python=$candidate
    break
  fi
done
if [ -z "$python" ]; then
  echo "nn_vs_torch: PyTorch is not installed, so there is nothing to compare with (not an error)."
  echo "  It is a bench-only tool, not a project dependency. To run the comparison:"
  echo "    sudo apt-get install python3-torch libopenblas0-pthread"
  echo "    bench/nn_vs_torch.sh ${builds[*]}"
  exit 0
fi

out=$(mktemp -d "${TMPDIR:-/tmp}/nn_vs_torch.XXXXXX")
echo "nn_vs_torch: $repeats repeats, $threads threads, ${seconds}s per measurement; raw output in $out"
for ((r = 1; r <= repeats; ++r)); do
  for ((i = 0; i < ${#builds[@]}; ++i)); do
    cut -d' ' -f1 /proc/loadavg >"$out/load.$r.$i"
    "${builds[$i]}/bench/nn_bench" --threads "$threads" --seconds "$seconds" >"$out/ours.$r.$i"
    "$python" bench/nn_torch_bench.py --threads "$threads" --seconds "$seconds" >"$out/torch.$r.$i"
    echo "  repeat $r/$repeats, ${builds[$i]} done (load $(cut -d' ' -f1 /proc/loadavg))"
  done
done

"$python" - "$out" "$repeats" "${builds[@]}" <<'EOF'
import statistics, sys

out, repeats, builds = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
KEYS = {"roof": "(roof)", "fwd": "forward, batch 32", "fb": "forward+backward, batch 640"}

def parse(path):
    """{'roof': GFLOP/s, 'fwd': (samples/s, fraction), 'fb': (...)} from a bench's table."""
    got, blas = {}, ""
    with open(path, encoding="utf-8") as f:
        for line in f:
            if line.startswith("nn_torch_bench: BLAS"):
                blas = line.split("BLAS", 1)[1].strip()
            tok = line.split()
            for key, label in KEYS.items():
                if label in line and len(tok) >= 3 and tok[-1].endswith("%"):
                    if key == "roof":
                        got[key] = float(tok[-2])
                    else:
                        got[key] = (float(tok[-3]), float(tok[-1].rstrip("%")) / 100)
    missing = set(KEYS) - set(got)
    if missing:
        sys.exit(f"nn_vs_torch: {path}: no {', '.join(sorted(missing))} line")
    return got, blas

def spread(values, fmt):
    m = statistics.median(values)
    return f"{fmt.format(m)} [{fmt.format(min(values))}-{fmt.format(max(values))}]"

rows, loads, blas = [], [], ""
torch_runs = []
for i, b in enumerate(builds):
    ours, torch, ratio_f, ratio_fb = [], [], [], []
    for r in range(1, repeats + 1):
        o, _ = parse(f"{out}/ours.{r}.{i}")
        t, blas = parse(f"{out}/torch.{r}.{i}")
        loads.append(float(open(f"{out}/load.{r}.{i}").read()))
        ours.append(o)
        torch.append(t)
        ratio_f.append(o["fwd"][0] / t["fwd"][0])
        ratio_fb.append(o["fb"][0] / t["fb"][0])
    torch_runs += torch
    rows.append((f"xacktr nn ({b})", ours, ratio_f, ratio_fb))
rows.append(("PyTorch 1.13 + OpenBLAS" if "openblas" in blas else f"PyTorch ({blas})", torch_runs, None, None))

print(f"\nmedian [min-max] over {repeats} repeat(s); load average at the runs {min(loads):.1f}-{max(loads):.1f}; "
      f"torch BLAS: {blas}")
head = f"{'':44s} {'roof GFLOP/s':>18s} | {'fwd b32 samples/s':>20s} {'of roof':>18s} {'vs torch':>17s} |" \
       f" {'fwd+bwd b640 /s':>18s} {'of roof':>18s} {'vs torch':>17s}"
print(head)
for name, runs, rf, rfb in rows:
    def col(key, idx):
        return [x[key][idx] for x in runs]
    pct = lambda v: spread([100 * x for x in v], "{:.1f}").replace(" [", "% [")
    print(f"{name:44s} {spread([x['roof'] for x in runs], '{:.1f}'):>18s} |"
          f" {spread(col('fwd', 0), '{:.0f}'):>20s} {pct(col('fwd', 1)):>18s}"
          f" {(spread(rf, '{:.2f}') + 'x') if rf else '':>17s} |"
          f" {spread(col('fb', 0), '{:.0f}'):>18s} {pct(col('fb', 1)):>18s}"
          f" {(spread(rfb, '{:.2f}') + 'x') if rfb else '':>17s}")
print("Goals: forward >= 70 % of the same-run roof, forward+backward >= 60 %, ahead of PyTorch; compare only runs on a quiet machine.")
EOF
