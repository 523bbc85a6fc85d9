"""xacktr.Policy: a shipped model acting from Python as `xacktr eval` does."""

import re
import subprocess

import numpy as np
import pytest

import xacktr


def greedy_episode(policy, seed):
    env = policy.make_env(seed)
    obs, _ = env.reset()
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, _ = env.step(int(policy.act(obs[None], greedy=True)[0]))
        total += reward
        steps += 1
        if terminated or truncated:
            return total, steps


def test_a_greedy_episode_equals_the_tools_evaluation(models, tool):
    model = models / "very-sparse-expert-acktr"
    policy = xacktr.Policy.load(model)
    assert policy.env_id == "maze:my-way-home-very-sparse"
    total, steps = greedy_episode(policy, seed=9001)
    out = subprocess.run([tool, "eval", str(model), "--greedy", "--episodes", "1", "--seed", "9001"], check=True,
                         capture_output=True, text=True).stdout
    m = re.search(r"episode 0: return ([0-9.]+), (\d+) steps", out)
    assert m, out
    assert (total, steps) == (float(m.group(1)), int(m.group(2)))


def test_act_and_value_on_batches(models):
    policy = xacktr.Policy.load(models / "very-sparse-expert-acktr", seed=3)
    envs = xacktr.VectorEnv(policy.env_id, 5, seed=2, **policy.preprocess)
    obs, _ = envs.reset()
    greedy = policy.act(obs, greedy=True)
    assert greedy.shape == (5,) and greedy.dtype == np.int32
    assert np.array_equal(greedy, policy.act(obs, greedy=True))
    assert all(0 <= a < policy.num_actions for a in policy.act(obs))
    values = policy.value(obs)
    assert values.shape == (5,) and values.dtype == np.float32 and np.all(np.isfinite(values))
    # One observation at a time gives the same values as the batch.
    assert np.allclose(policy.value(obs[:1]), values[:1], atol=1e-5)
    a, b = xacktr.Policy.load(models / "very-sparse-expert-acktr", seed=7), xacktr.Policy.load(
        models / "very-sparse-expert-acktr", seed=7)
    assert np.array_equal(a.act(obs), b.act(obs))


def test_bad_batches_and_folders(models, work):
    policy = xacktr.Policy.load(models / "very-sparse-expert-acktr")
    with pytest.raises(ValueError, match="shaped"):
        policy.act(np.zeros((2, 4, 84, 83), np.uint8))
    with pytest.raises(ValueError, match="uint8"):
        policy.act(np.zeros((2, 4, 84, 84), np.float32))
    empty = work / "not-a-run"
    empty.mkdir(exist_ok=True)
    with pytest.raises((OSError, ValueError)):
        xacktr.Policy.load(empty)
