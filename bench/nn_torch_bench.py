#!/usr/bin/env python3
"""PyTorch reference for bench/nn_bench.cpp: the same paper network, the same measurements.

Forward at batch 32 (inference, no_grad) and forward+backward at batch 640 on --threads threads,
next to a float32 GEMM (torch.mm 1536^3) measured in the same run with the same thread count, in
rounds that interleave the GEMM with the measurements (each round's ratio is taken within the
round; the median round is printed), in the same table format as nn_bench. Needs Debian's
python3-torch, which is NOT a project dependency, and runs on OpenBLAS when it is installed:

    sudo apt-get install python3-torch libopenblas0-pthread
    /usr/bin/python3 bench/nn_torch_bench.py --threads 2

Debian's torch calls the system BLAS (libblas.so.3, the update-alternatives choice; the reference
BLAS by default, 5-7x slower). When /usr/lib/x86_64-linux-gnu/openblas-pthread exists and another
BLAS got loaded, the script re-executes itself with that directory first on LD_LIBRARY_PATH, so it
uses OpenBLAS whatever the system-wide choice (--system-blas keeps the system's). The BLAS that was
actually loaded is printed. bench/nn_vs_torch.sh runs this next to nn_bench.
"""
import argparse
import os
import statistics
import sys
import time

OPENBLAS_DIR = "/usr/lib/x86_64-linux-gnu/openblas-pthread"
REEXEC_MARK = "XACKTR_NN_TORCH_BENCH_REEXEC"


def loaded_blas():
    """Paths of the BLAS libraries mapped into this process (after torch is imported)."""
    found = []
    try:
        with open("/proc/self/maps", encoding="utf-8") as maps:
            for line in maps:
                path = line.split()[-1] if len(line.split()) >= 6 else ""
                name = os.path.basename(path)
                if ("blas" in name) and path not in found:
                    found.append(path)
    except OSError:
        pass
    return found


def seconds_per_call(fn, seconds):
    """Median seconds per call of fn over 3-7 blocks of calls filling about `seconds` (as nn_bench)."""
    fn()
    t0 = time.perf_counter()
    fn()
    once = max(1e-6, time.perf_counter() - t0)
    blocks = min(7, max(3, int(seconds / once)))
    per_block = max(1, int(seconds / blocks / once))
    times = []
    for _ in range(blocks):
        start = time.perf_counter()
        for _ in range(per_block):
            fn()
        times.append((time.perf_counter() - start) / per_block)
    return statistics.median(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n", maxsplit=1)[0])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--actions", type=int, default=18)
    parser.add_argument("--seconds", type=float, default=2.0, help="per measurement, over all rounds")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--system-blas", action="store_true", help="do not switch to OpenBLAS")
    args = parser.parse_args()
    if args.threads < 1 or args.actions < 1 or args.seconds <= 0 or args.rounds < 1:
        parser.error("threads, actions, seconds and rounds must be positive")

    # Thread counts are read when the libraries load, so set them before importing torch.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", str(args.threads))
    os.environ.setdefault("OMP_NUM_THREADS", str(args.threads))
    try:
        import torch
        from torch import nn
    except ImportError:
        print(f"nn_torch_bench: no torch for {sys.executable}; on Debian: "
              "apt-get install python3-torch libopenblas0-pthread, then run with /usr/bin/python3", file=sys.stderr)
        return 2

    blas = loaded_blas()
    on_openblas = any("openblas" in p for p in blas)
    if not on_openblas and not args.system_blas and os.path.isdir(OPENBLAS_DIR) and REEXEC_MARK not in os.environ:
        env = dict(os.environ)
        env[REEXEC_MARK] = "1"
        env["LD_LIBRARY_PATH"] = OPENBLAS_DIR + (":" + env["LD_LIBRARY_PATH"] if env.get("LD_LIBRARY_PATH") else "")
        sys.stdout.flush()
        os.execve(sys.executable, [sys.executable, os.path.abspath(__file__)] + sys.argv[1:], env)

    torch.set_num_threads(args.threads)
    torch.manual_seed(1)

    g = 1536
    a, b = torch.rand(g, g), torch.rand(g, g)
    c = torch.empty(g, g)

    trunk = nn.Sequential(
        nn.Conv2d(4, 32, 8, stride=4), nn.ReLU(),
        nn.Conv2d(32, 64, 4, stride=2), nn.ReLU(),
        nn.Conv2d(64, 64, 3, stride=1), nn.ReLU(),
        nn.Flatten(), nn.Linear(3136, 512), nn.ReLU())
    policy, value = nn.Linear(512, args.actions), nn.Linear(512, 1)
    params = list(trunk.parameters()) + list(policy.parameters()) + list(value.parameters())

    def forward(obs):
        h = trunk(obs.float() / 255.0)
        return policy(h), value(h)

    # Multiply-adds per sample, as NetworkLayout::macs_per_sample() counts them (weights, no bias).
    macs = 32 * 256 * 400 + 64 * 512 * 81 + 64 * 576 * 49 + 512 * 3136 + (args.actions + 1) * 512
    fwd_flops = 2.0 * macs
    fwd_bwd_flops = 3.0 * fwd_flops - 2.0 * 32 * 256 * 400  # no input gradient for conv1

    obs32 = torch.randint(0, 256, (32, 4, 84, 84), dtype=torch.uint8)
    obs640 = torch.randint(0, 256, (640, 4, 84, 84), dtype=torch.uint8)

    def gemm():
        torch.mm(a, b, out=c)

    def infer():
        with torch.no_grad():
            forward(obs32)

    def train():
        for p in params:
            p.grad = None
        logits, v = forward(obs640)
        (logits.sum() + v.sum()).backward()

    roofs, fwd_rates, fb_rates, fwd_fracs, fb_fracs = [], [], [], [], []
    slice_s = args.seconds / args.rounds
    for _ in range(args.rounds):
        roof = 2.0 * g ** 3 / seconds_per_call(gemm, slice_s) / 1e9
        f = 32 / seconds_per_call(infer, slice_s)
        fb = 640 / seconds_per_call(train, slice_s)
        roofs.append(roof)
        fwd_rates.append(f)
        fb_rates.append(fb)
        fwd_fracs.append(f * fwd_flops / 1e9 / roof)
        fb_fracs.append(fb * fwd_bwd_flops / 1e9 / roof)

    blas_names = ", ".join(blas) if blas else "none found"
    print(f"nn_torch_bench: paper network ({args.actions} actions, {fwd_flops / 1e6:.2f} MFLOP/sample forward), "
          f"{args.threads} thread(s), torch {torch.__version__}, median of {args.rounds} rounds")
    print(f"nn_torch_bench: BLAS {blas_names}")
    print(f"{'measurement':50s} {'samples/s':>10s} {'GFLOP/s':>9s} {'of roof':>8s}")
    print(f"{'torch.mm 1536^3 float (roof)':50s} {'-':>10s} {statistics.median(roofs):9.1f} {100:7.1f}%")
    for name, rates, fracs, flops in (("forward, batch 32 (inference)", fwd_rates, fwd_fracs, fwd_flops),
                                      ("forward+backward, batch 640 (training)", fb_rates, fb_fracs, fwd_bwd_flops)):
        rate = statistics.median(rates)
        print(f"{name:50s} {rate:10.0f} {rate * flops / 1e9:9.1f} {100 * statistics.median(fracs):7.1f}%")
    return 0


if __name__ == "__main__":
    sys.exit(main())
