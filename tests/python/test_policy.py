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


def test_a_cartridge_episode_reaches_the_milestones_the_tool_counts(models, tool):
    model = models / "montezuma-like-expert-acktr"
    policy = xacktr.Policy.load(model)
    env = policy.make_env(9001)
    assert env.milestone_names == ["key", "door", "jewel"]
    obs, info = env.reset()
    assert info["milestones"] == []
    total = 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(int(policy.act(obs[None], greedy=True)[0]))
        total += reward
        if terminated or truncated:
            break
    out = subprocess.run([tool, "eval", str(model), "--greedy", "--episodes", "1", "--seed", "9001"], check=True,
                         capture_output=True, text=True).stdout
    m = re.search(r"milestones: key (\d), door (\d), jewel (\d) of 1 episodes", out)
    assert m, out
    counted = [name for name, n in zip(["key", "door", "jewel"], m.groups()) if n == "1"]
    assert info["milestones"] == counted
    assert (total > 0) == bool(counted)  # every point on the cartridge comes from taking an object
    # The same episode in a VectorEnv (its env 0 plays make(seed=s)'s episodes) ends with these bits.
    envs = xacktr.VectorEnv(policy.env_id, 1, seed=9001, **policy.preprocess)
    assert envs.milestone_names == env.milestone_names
    obs, _ = envs.reset()
    while True:
        obs, _, terminated, truncated, vinfo = envs.step(policy.act(obs, greedy=True))
        if terminated[0] or truncated[0]:
            break
    bits = int(vinfo["episode_milestones"][0])
    assert [n for i, n in enumerate(envs.milestone_names) if bits >> i & 1] == counted
    assert vinfo["episode_return"][0] == total
    # And in the asynchronous mode (env 0 of 2, one env per batch), where the pool's workers step it.
    envs = xacktr.VectorEnv(policy.env_id, 2, seed=9001, batch_size=1, num_threads=2, **policy.preprocess)
    obs, ainfo = envs.reset()
    while True:
        obs, _, terminated, truncated, ainfo = envs.step(policy.act(obs, greedy=True), ainfo["env_id"])
        if ainfo["env_id"][0] == 0 and (terminated[0] or truncated[0]):
            break
    assert int(ainfo["episode_milestones"][0]) == bits and ainfo["episode_return"][0] == total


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
