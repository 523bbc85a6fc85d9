"""xacktr.VectorEnv: batches, the thread count, single envs, the observation lifetime, bad input."""

import gc
import weakref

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
    assert set(info) == {"env_id", "episode_return", "episode_length", "episode_milestones"}
    assert info["episode_milestones"].dtype == np.uint32 and envs.milestone_names == []  # the maze has none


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
    third = envs.step(np.array([3, 3]))[0]
    assert np.shares_memory(first, third)  # two buffers alternate: the one after overwrote it
    assert np.array_equal(first, third)
    # The views keep the native envs (and so their buffers) alive.
    core = weakref.ref(envs._core)
    kept_third = third.copy()
    del envs, first, second
    gc.collect()
    assert core() is not None
    assert np.array_equal(third, kept_third)
    del third
    gc.collect()
    assert core() is None


def test_seeds_match_make_and_unseeded_resets_move_on():
    vec = xacktr.VectorEnv("maze:my-way-home", 2, seed=8)
    first = vec.reset()[0].copy()  # a view: later resets overwrite it
    assert np.array_equal(first[0], xacktr.make("maze:my-way-home", seed=8).reset()[0])
    starts = [vec.reset()[0].copy() for _ in range(4)]
    assert any(not np.array_equal(s, first) for s in starts)
    # An unseeded second reset does not replay the first episodes of the neighbouring seed.
    zero, one = xacktr.VectorEnv("maze:my-way-home", 2, seed=0), xacktr.VectorEnv("maze:my-way-home", 2, seed=1)
    zero.reset()
    assert not np.array_equal(zero.reset()[0], one.reset()[0])
    again = xacktr.VectorEnv("maze:my-way-home", 2, seed=8)
    assert np.array_equal(again.reset()[0], first)


def test_bad_actions_are_value_errors():
    envs = xacktr.VectorEnv(MAZE, 2)
    envs.reset()
    for bad in (np.zeros(3, np.int64), np.zeros((2, 1), np.int64), np.array([0.5, 1.0]), np.array([0, 99]),
                np.array([2**32 + 1, 0]), np.array([-1, 0])):
        with pytest.raises(ValueError):
            envs.step(bad)
    with pytest.raises(ValueError):
        xacktr.VectorEnv(MAZE, 0)


def test_the_async_mode_returns_each_env_once_per_send_and_follows_its_actions():
    n, batch = 6, 2
    envs = xacktr.VectorEnv(MAZE, n, num_threads=2, seed=5, batch_size=batch, max_episode_steps=9)
    assert envs.is_async and envs.observation_space.shape == (batch, 4, 84, 84)
    obs, info = envs.reset(seed=5)
    ids = info["env_id"]
    assert obs.shape == (batch, 4, 84, 84) and len(set(ids)) == batch
    traces = {i: [] for i in range(n)}
    for i, o in zip(ids, obs):
        traces[i].append(o.copy())
    for _ in range(40):
        actions = np.array([(len(traces[i]) - 1) % 4 for i in ids])  # env i's step s: action s mod 4
        obs, rewards, terminated, truncated, info = envs.step(actions, ids)
        ids = info["env_id"]
        assert len(set(ids)) == batch and obs.shape[0] == batch
        for i, o in zip(ids, obs):
            traces[i].append(o.copy())
    # Each env's observations are those of the same env stepped alone with the same actions:
    # env i of a synchronous vector env of the same seed, fed action (step index mod 4).
    sync = xacktr.VectorEnv(MAZE, n, num_threads=1, seed=5, max_episode_steps=9)
    sobs, _ = sync.reset(seed=5)
    expected = {i: [sobs[i].copy()] for i in range(n)}
    for t in range(1, max(len(v) for v in traces.values())):
        sobs = sync.step(np.full(n, (t - 1) % 4))[0]
        for i in range(n):
            expected[i].append(sobs[i].copy())
    for i in range(n):
        assert traces[i], f"env {i} never returned"
        for t, o in enumerate(traces[i]):
            assert np.array_equal(o, expected[i][t]), (i, t)


def test_async_misuse_is_a_value_error():
    envs = xacktr.VectorEnv(MAZE, 4, num_threads=1, batch_size=2)
    _, info = envs.reset()
    ids = info["env_id"]
    envs.send(np.zeros(2, np.int64), ids)
    with pytest.raises(ValueError, match="not idle"):
        envs.send(np.zeros(1, np.int64), ids[:1])
    with pytest.raises(ValueError):
        envs.send(np.array([0.5]), np.array([0]))
    with pytest.raises(ValueError):
        xacktr.VectorEnv(MAZE, 4, batch_size=5)
    with pytest.raises(ValueError, match="asynchronous"):
        xacktr.VectorEnv(MAZE, 2).recv()
