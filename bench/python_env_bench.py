#!/usr/bin/env python3
"""Agent steps/s from Python, side by side in one run (docs/BENCHMARKS.md, "Python"):
  cpp     bench/actor_pool_bench: the C++ ActorPool alone, N envs on M actor threads
  vector  xacktr.VectorEnv(N envs, M threads).step with random actions (numpy in and out)
  loop    a plain Python loop over N xacktr.make envs (reset on episode end)
All with the training preprocessing (84x84 gray, frame skip 4, stack 4). The three alternate
within each repeat, so load on the machine hits all alike; medians over the repeats.

    PYTHONPATH=build/release-native/python /usr/bin/python3 bench/python_env_bench.py \
        --tool build/release-native/bench/actor_pool_bench
"""

import argparse
import statistics
import subprocess
import time

import numpy as np

import xacktr


def vector_rate(env_id, n, threads, seconds):
    envs = xacktr.VectorEnv(env_id, n, num_threads=threads, seed=1)
    envs.reset()
    rng = np.random.default_rng(7)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        envs.step(rng.integers(0, envs.single_action_space.n, n))
        steps += 1
    return steps * n / (time.perf_counter() - start)


def loop_rate(env_id, n, seconds):
    envs = [xacktr.make(env_id, seed=i) for i in range(n)]
    for e in envs:
        e.reset()
    rng = np.random.default_rng(7)
    actions_n = envs[0].action_space.n
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for e, a in zip(envs, rng.integers(0, actions_n, n)):
            _, _, terminated, truncated, _ = e.step(int(a))
            if terminated or truncated:
                e.reset()
        steps += 1
    return steps * n / (time.perf_counter() - start)


def cpp_rate(tool, env_id, n, threads, seconds):
    out = subprocess.run([tool, env_id, str(n), str(threads), str(seconds), "1"], check=True,
                         capture_output=True, text=True).stdout
    return float(out.split("median")[1])


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tool", required=True, help="the actor_pool_bench program")
    p.add_argument("--env", default="maze:my-way-home-very-sparse")
    p.add_argument("--num-envs", type=int, default=32)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seconds", type=float, default=3.0)
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args()
    rates = {"cpp": [], "vector": [], "loop": []}
    for _ in range(a.repeats):
        rates["cpp"].append(cpp_rate(a.tool, a.env, a.num_envs, a.threads, a.seconds))
        rates["vector"].append(vector_rate(a.env, a.num_envs, a.threads, a.seconds))
        rates["loop"].append(loop_rate(a.env, a.num_envs, a.seconds))
    med = {k: statistics.median(v) for k, v in rates.items()}
    print(f"{a.env}, {a.num_envs} envs, {a.threads} actor threads, {a.repeats} x {a.seconds} s each:")
    for k, v in rates.items():
        print(f"  {k:6s} median {med[k]:8.0f} agent steps/s   runs: {', '.join(f'{x:.0f}' for x in v)}")
    print(f"  VectorEnv / C++ ActorPool: {med['vector'] / med['cpp']:.3f}   "
          f"VectorEnv / Python loop of single envs: {med['vector'] / med['loop']:.2f}")


if __name__ == "__main__":
    main()
