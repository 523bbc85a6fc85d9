"""xacktr.VectorEnv: batches, the thread count, single envs, the observation lifetime, bad input."""

import numpy as np
import pytest

import xacktr

MAZE = "maze:my-way-home-very-sparse"


def run(envs, steps, rng_seed=0):
    rng = np.random.default_rng(rng_seed)
    obs, _ = envs.reset(seed=11)
    out = [obs.copy()]
    for _ in range(steps):
        actions = rng.integers(0, envs.single_action_space.n, envs.num_envs)
        obs, rewards, terminated, truncated, info = envs.step(actions)
        out.append((obs.copy(), rewards.copy(), terminated.copy(), truncated.copy(), info["episode_length"].copy()))
    return out


def test_batches_have_the_documented_shapes_and_types():
    envs = xacktr.VectorEnv(MAZE, num_envs=3, num_threads=2, seed=1)
    obs, info = envs.reset()
    assert obs.shape == (3, 4, 84, 84) and obs.dtype == np.uint8
    assert list(info["env_id"]) == [0, 1, 2]
    obs, rewards, terminated, truncated, info = envs.step(np.zeros(3, np.int64))
    assert rewards.shape == (3,) and rewards.dtype == np.float32
    assert terminated.dtype == np.bool_ and truncated.dtype == np.bool_
    assert set(info) == {"env_id", "episode_return", "episode_length"}


def test_results_do_not_depend_on_the_thread_count():
    a = run(xacktr.VectorEnv(MAZE, 4, num_threads=0, max_episode_steps=6), 20)
    b = run(xacktr.VectorEnv(MAZE, 4, num_threads=2, max_episode_steps=6), 20)
    assert np.array_equal(a[0], b[0])
    for x, y in zip(a[1:], b[1:]):
        assert all(np.array_equal(u, v) for u, v in zip(x, y))


def test_one_env_of_a_vector_env_steps_as_a_single_env_across_episodes():
    vec = xacktr.VectorEnv("maze:my-way-home", 1, num_threads=1, seed=4, max_episode_steps=7)
    single = xacktr.make("maze:my-way-home", seed=4, max_episode_steps=7)
    vobs, _ = vec.reset(seed=4)
    sobs, _ = single.reset(seed=4)
    assert np.array_equal(vobs[0], sobs)
    ended, length = 0, 0
    for t in range(20):
        a = (3 * t) % single.action_space.n
        vobs, vr, vterm, vtrunc, info = vec.step(np.array([a]))
        sobs, sr, sterm, strunc, _ = single.step(a)
        length += 1
        assert vr[0] == sr and vterm[0] == sterm and vtrunc[0] == strunc
        if sterm or strunc:
            ended += 1
            assert info["episode_length"][0] == length <= 7
            length = 0
            sobs, _ = single.reset()  # the vector env reset itself: its obs is the next episode's
        else:
            assert info["episode_length"][0] == 0
        assert np.array_equal(vobs[0], sobs), t
    assert ended >= 2


def test_observations_are_read_only_views_valid_through_the_next_step():
    envs = xacktr.VectorEnv("maze:my-way-home", 2, seed=3)
    envs.reset()
    first = envs.step(np.array([1, 2]))[0]
    kept = first.copy()
    assert not first.flags.writeable
    second = envs.step(np.array([1, 2]))[0]
    assert np.array_equal(first, kept)  # still valid after one more step
    assert not np.shares_memory(first, second)
    del envs  # the views keep the envs' buffers alive
    assert second.sum() >= 0


def test_bad_actions_are_value_errors():
    envs = xacktr.VectorEnv(MAZE, 2)
    envs.reset()
    for bad in (np.zeros(3, np.int64), np.zeros((2, 1), np.int64), np.array([0.5, 1.0]), np.array([0, 99])):
        with pytest.raises(ValueError):
            envs.step(bad)
    with pytest.raises(ValueError):
        xacktr.VectorEnv(MAZE, 0)
