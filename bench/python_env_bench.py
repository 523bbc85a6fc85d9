#!/usr/bin/env python3
"""Agent steps/s from Python, side by side in one run (docs/BENCHMARKS.md, "Python"):
  cpp     bench/actor_pool_bench: the C++ ActorPool alone, N envs stepped by M threads as the
          VectorEnv steps them (the driving thread and M-1 actor threads)
  cpp-M   the same with M actor threads and a driving thread that sleeps through each step (as
          the trainer's inference thread does)
  vector  xacktr.VectorEnv(N envs, num_threads=M).step with random actions (numpy in and out)
  loop    a plain Python loop over N xacktr.make envs (reset on episode end)
  subproc a subprocess vector env as Gymnasium's AsyncVectorEnv builds one: W worker processes
          (default one per env) each stepping its share of xacktr.make envs, actions and
          observations through pipes
All with the training preprocessing (84x84 gray, frame skip 4, stack 4). The four alternate
within each repeat, so load on the machine hits all alike; medians over the repeats.

    PYTHONPATH=build/release-native/python /usr/bin/python3 bench/python_env_bench.py \
        --tool build/release-native/bench/actor_pool_bench
"""

import argparse
import multiprocessing as mp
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


def subproc_worker(pipe, env_id, seeds):
    envs = [xacktr.make(env_id, seed=s) for s in seeds]
    obs = np.stack([e.reset()[0] for e in envs])
    pipe.send(obs)
    while (actions := pipe.recv()) is not None:
        for i, (e, a) in enumerate(zip(envs, actions)):
            o, _, terminated, truncated, _ = e.step(int(a))
            obs[i] = e.reset()[0] if terminated or truncated else o
        pipe.send(obs)


def subproc_rate(env_id, n, workers, seconds):
    share = np.array_split(np.arange(n), workers)
    ctx = mp.get_context("fork")
    pipes, procs = [], []
    for ids in share:
        parent, child = ctx.Pipe()
        procs.append(ctx.Process(target=subproc_worker, args=(child, env_id, ids.tolist()), daemon=True))
        procs[-1].start()
        pipes.append(parent)
    obs = np.concatenate([p.recv() for p in pipes])
    actions_n = xacktr.make(env_id).action_space.n
    rng = np.random.default_rng(7)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        actions = rng.integers(0, actions_n, n)
        for p, ids in zip(pipes, share):
            p.send(actions[ids])
        obs = np.concatenate([p.recv() for p in pipes])
        steps += 1
    rate = steps * n / (time.perf_counter() - start)
    for p, proc in zip(pipes, procs):
        p.send(None)
        proc.join()
    assert obs.shape[0] == n
    return rate


def cpp_rate(tool, env_id, n, actor_threads, caller_steps, seconds):
    out = subprocess.run([tool, env_id, str(n), str(actor_threads), str(seconds), "1", str(int(caller_steps))],
                         check=True, capture_output=True, text=True).stdout
    return float(out.split("median")[1])


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tool", required=True, help="the actor_pool_bench program")
    p.add_argument("--env", default="maze:my-way-home-very-sparse")
    p.add_argument("--num-envs", type=int, default=32)
    p.add_argument("--threads", type=int, default=2, help="threads stepping the envs (>= 2)")
    p.add_argument("--seconds", type=float, default=3.0)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--subprocess-workers", type=int, default=0, help="worker processes (0: one per env)")
    a = p.parse_args()
    workers = a.subprocess_workers or a.num_envs
    rates = {"cpp": [], f"cpp-{a.threads}": [], "vector": [], "loop": [], "subproc": []}
    for _ in range(a.repeats):
        rates["cpp"].append(cpp_rate(a.tool, a.env, a.num_envs, a.threads - 1, True, a.seconds))
        rates[f"cpp-{a.threads}"].append(cpp_rate(a.tool, a.env, a.num_envs, a.threads, False, a.seconds))
        rates["vector"].append(vector_rate(a.env, a.num_envs, a.threads, a.seconds))
        rates["loop"].append(loop_rate(a.env, a.num_envs, a.seconds))
        rates["subproc"].append(subproc_rate(a.env, a.num_envs, workers, a.seconds))
    med = {k: statistics.median(v) for k, v in rates.items()}
    print(f"{a.env}, {a.num_envs} envs, {a.threads} stepping threads, {workers} subprocess workers, "
          f"{a.repeats} x {a.seconds} s each:")
    for k, v in rates.items():
        print(f"  {k:8s} median {med[k]:8.0f} agent steps/s   runs: {', '.join(f'{x:.0f}' for x in v)}")
    print(f"  VectorEnv / C++ ActorPool: {med['vector'] / med['cpp']:.3f}   "
          f"VectorEnv / Python loop of single envs: {med['vector'] / med['loop']:.2f}   "
          f"VectorEnv / subprocess vector env: {med['vector'] / med['subproc']:.2f}")
    print(f"  C++ ActorPool, driving thread stepping / sleeping: {med['cpp'] / med[f'cpp-{a.threads}']:.3f}")


if __name__ == "__main__":
    main()
