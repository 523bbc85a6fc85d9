"""xacktr.make: the Gymnasium calling convention, seeding, snapshots and bad input."""

import numpy as np
import pytest

import xacktr

MAZE = "maze:my-way-home-very-sparse"


def play(env, actions):
    out = []
    for a in actions:
        obs, reward, terminated, truncated, _ = env.step(a)
        out.append((obs.copy(), reward, terminated, truncated))
    return out


def test_reset_and_step_follow_gymnasium():
    env = xacktr.make(MAZE, seed=1)
    obs, info = env.reset()
    assert obs.shape == (4, 84, 84) and obs.dtype == np.uint8
    assert env.observation_space.shape == (4, 84, 84)
    assert env.action_space.n == len(env.action_meanings()) == env.action_space.n
    assert set(env.info_names) <= set(info)
    obs, reward, terminated, truncated, info = env.step(0)
    assert obs.shape == (4, 84, 84)
    assert isinstance(reward, float)
    assert isinstance(terminated, bool) and isinstance(truncated, bool)
    assert "life_lost" in info
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8


def test_a_seed_gives_the_same_frames_and_resets_continue_the_sequence():
    actions = [i % 4 for i in range(40)]
    a, b = xacktr.make("maze:my-way-home", seed=0), xacktr.make("maze:my-way-home", seed=0)
    first_a, _ = a.reset(seed=5)
    first_b, _ = b.reset(seed=5)
    assert np.array_equal(first_a, first_b)
    for (oa, ra, *_), (ob, rb, *_) in zip(play(a, actions), play(b, actions)):
        assert np.array_equal(oa, ob) and ra == rb
    # The dense maze starts in a random place: the next episodes differ from the first, alike in both.
    later_a = [a.reset()[0] for _ in range(4)]
    later_b = [b.reset()[0] for _ in range(4)]
    assert all(np.array_equal(x, y) for x, y in zip(later_a, later_b))
    assert any(not np.array_equal(x, first_a) for x in later_a)
    starts = {a.reset(seed=s)[0].tobytes() for s in range(6)}
    assert len(starts) > 1


def test_a_time_limit_truncates_and_a_finished_episode_needs_a_reset():
    env = xacktr.make(MAZE, max_episode_steps=5)
    env.reset(seed=2)
    flags = [env.step(0)[2:4] for _ in range(5)]
    assert flags[:4] == [(False, False)] * 4
    assert flags[4] == (False, True)
    with pytest.raises(ValueError, match="reset"):
        env.step(0)
    env.reset()
    env.step(0)


def test_restoring_a_snapshot_replays_exactly_and_a_damaged_one_changes_nothing():
    env = xacktr.make("cart:montezuma-like", seed=3)
    env.reset()
    play(env, [i % 18 for i in range(30)])
    snap = env.snapshot()
    actions = [(7 * i) % 18 for i in range(40)]
    first = play(env, actions)
    env.restore(snap)
    second = play(env, actions)
    for (oa, ra, ta, ua), (ob, rb, tb, ub) in zip(first, second):
        assert np.array_equal(oa, ob) and (ra, ta, ua) == (rb, tb, ub)
    env.restore(snap)
    damaged = bytearray(snap)
    damaged[len(damaged) // 2] ^= 0xFF
    with pytest.raises(xacktr.BadInputError):
        env.restore(bytes(damaged))
    assert isinstance(xacktr.BadInputError("x"), ValueError)
    third = play(env, actions)  # still the restored state
    assert all(np.array_equal(x[0], y[0]) for x, y in zip(first, third))


def test_bad_actions_ids_and_options_are_value_errors():
    env = xacktr.make(MAZE)
    env.reset()
    for bad in (99, -1, 1.5, "left", None, True, 2**64, np.array([1]), np.array(1.5), np.float32(2.0)):
        with pytest.raises(ValueError):
            env.step(bad)
    env.step(np.int64(1))  # numpy integers are integers
    env.step(np.uint8(2))
    with pytest.raises(ValueError, match="nosuch"):
        xacktr.make("nosuch:env")
    with pytest.raises(ValueError, match="frame_skipp"):
        xacktr.make(MAZE, frame_skipp=2)
    with pytest.raises(ValueError, match="frame_skip"):
        xacktr.make(MAZE, frame_skip=2.5)
    with pytest.raises(ValueError, match="raw"):
        xacktr.make(MAZE, raw=True, frame_skip=2)
    for bad in ({"frame_skip": 0}, {"frame_stack": 0}, {"width": -5, "height": 84}, {"sticky_action_prob": 2.0},
                {"sticky_action_prob": float("nan")}):
        with pytest.raises(ValueError):
            xacktr.make(MAZE, **bad)


def test_raw_envs_and_action_names():
    raw = xacktr.make("cart:montezuma-like", raw=True)
    obs, _ = raw.reset()
    assert obs.ndim == 3 and obs.shape[2] == 3
    names = raw.action_meanings()
    assert len(names) == 18 and names[:2] == ["NOOP", "FIRE"]
    assert raw.content_hash == xacktr.make("cart:montezuma-like").content_hash
    assert "cart:montezuma-like" in xacktr.env_ids()
