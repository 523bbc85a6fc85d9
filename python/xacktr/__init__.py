"""xacktr from Python: the project's environments, vector envs, expert datasets and trained
policies (docs/python.md).

    import xacktr
    env = xacktr.make("maze:my-way-home-very-sparse", seed=0)      # 4x84x84 uint8 observations
    obs, info = env.reset()
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

    envs = xacktr.VectorEnv("cart:montezuma-like", num_envs=32, num_threads=2, seed=1)
    obs, info = envs.reset()                                        # (32, 4, 84, 84)
    obs, rewards, terminated, truncated, info = envs.step(actions)  # a view: see VectorEnv

Errors of the library keep their message: a caller's mistake (a bad action, shape or option) is
a ValueError, a damaged file an xacktr.BadInputError (also a ValueError), an unreadable one an
OSError.
"""

from __future__ import annotations

import json
import os

import numpy as np

from . import _xacktr
from ._xacktr import BadInputError, Error, env_ids

__all__ = ["make", "VectorEnv", "ExpertDataset", "Policy", "Box", "Discrete", "BadInputError", "Error", "env_ids",
           "gymnasium_id"]

try:  # Gymnasium is optional (not in Debian); when present its Space types are returned
    import gymnasium as _gym
except ImportError:  # pragma: no cover - depends on the machine
    _gym = None


class Discrete:
    """The actions 0..n-1 (the attributes of gymnasium.spaces.Discrete)."""

    def __init__(self, n: int, seed: int | None = None):
        self.n = int(n)
        self.shape = ()
        self.dtype = np.dtype(np.int64)
        self._rng = np.random.default_rng(seed)

    def sample(self) -> int:
        return int(self._rng.integers(self.n))

    def contains(self, x) -> bool:
        return isinstance(x, (int, np.integer)) and 0 <= int(x) < self.n

    def __repr__(self) -> str:
        return f"Discrete({self.n})"


class Box:
    """uint8 observations in [0, 255] of a fixed shape (the attributes of gymnasium.spaces.Box)."""

    def __init__(self, shape, dtype=np.uint8):
        self.shape = tuple(int(s) for s in shape)
        self.dtype = np.dtype(dtype)
        self.low = np.zeros(self.shape, self.dtype)
        self.high = np.full(self.shape, 255, self.dtype)

    def contains(self, x) -> bool:
        return isinstance(x, np.ndarray) and x.shape == self.shape and x.dtype == self.dtype

    def __repr__(self) -> str:
        return f"Box(0, 255, {self.shape}, {self.dtype})"


def _spaces(shape, n):
    if _gym is not None:
        return _gym.spaces.Box(0, 255, tuple(shape), np.uint8), _gym.spaces.Discrete(n)
    return Box(shape), Discrete(n)


class _Env(_gym.Env if _gym is not None else object):
    """One environment with the Gymnasium calling convention (made by xacktr.make); a
    gymnasium.Env when Gymnasium is importable."""

    metadata = {"render_modes": ["rgb_array"]}
    render_mode = "rgb_array"

    def __init__(self, core: _xacktr.Env):
        self._core = core
        self.observation_space, self.action_space = _spaces(core.observation_shape, core.num_actions)
        self.spec_id = core.id

    def reset(self, *, seed: int | None = None, options=None):
        """Starts an episode: with a seed, episode k from here on is seeded from (seed, k)."""
        return self._core.reset(seed)

    def step(self, action):
        """(observation, reward, terminated, truncated, info); ValueError for a bad action."""
        return self._core.step(action)

    def render(self):
        return self._core.render()

    def snapshot(self) -> bytes:
        return self._core.snapshot()

    def restore(self, snapshot: bytes) -> None:
        self._core.restore(snapshot)

    def action_meanings(self):
        return self._core.action_meanings()

    @property
    def content_hash(self) -> int:
        return self._core.content_hash

    @property
    def info_names(self):
        return self._core.info_names

    @property
    def milestone_names(self):
        """The game's milestones (the cartridge's key, door, jewel; none for the maze): info["milestones"]
        lists those the episode has reached."""
        return self._core.milestone_names

    def close(self) -> None:
        pass


def make(env_id: str, seed: int = 0, raw: bool = False, **preprocess) -> _Env:
    """One env: the training preprocessing by default (frame skip 4 with max-pooling, grayscale,
    HUD masked, 84x84, 4 stacked frames; keyword arguments change it: frame_skip, width, height,
    frame_stack, grayscale, max_pool, mask_hud, sticky_action_prob, noop_max, episodic_life,
    max_episode_steps), or the raw core (RGB frames) with raw=True."""
    return _Env(_xacktr.Env(env_id, seed, raw, **preprocess))


class VectorEnv:
    """num_envs envs stepped together by num_threads threads, the calling one included (0 or 1:
    the calling thread alone), the GIL released while they step. step(actions) takes an integer array of num_envs actions and returns
    (observations, rewards, terminated, truncated, info) as numpy arrays; an env whose episode
    ended is reset at once (its observation is the next episode's first; info["episode_return"]
    and info["episode_length"] hold the finished episode's, 0 elsewhere, info["episode_milestones"]
    its milestones as bits: bit m = milestone_names[m]; info["env_id"] numbers the rows).

    Observations are a read-only view, not a copy: valid through the next step() or reset(),
    overwritten by the one after. Copy them (obs.copy(), or into your own buffer) to keep them.

    With batch_size < num_envs, the asynchronous mode (EnvPool's): send(actions, env_ids) queues
    actions for those envs and returns at once; recv() returns whichever batch_size envs finished
    their step first (info["env_id"] says which), as copies; num_threads worker threads step
    them (the calling thread returns at once, so it steps none); step(actions, env_ids) is send then
    recv; reset() starts new episodes everywhere and returns the first batch_size envs. Each env
    follows exactly the actions sent to it, so its trajectory does not depend on timing; only the
    grouping into batches does."""

    def __init__(self, env_id: str, num_envs: int, num_threads: int = 1, seed: int = 0,
                 batch_size: int | None = None, **preprocess):
        self.num_envs = num_envs
        self.batch_size = num_envs if batch_size is None else batch_size
        self.is_async = self.batch_size < num_envs
        if self.is_async:
            self._core = _xacktr.AsyncVectorEnv(env_id, num_envs, max(1, num_threads), self.batch_size, seed,
                                                **preprocess)
        elif self.batch_size == num_envs:
            self._core = _xacktr.VectorEnv(env_id, num_envs, num_threads, seed, **preprocess)
        else:
            raise ValueError(f"batch_size must be 1..num_envs ({num_envs}), not {batch_size}")
        self.single_observation_space, self.single_action_space = _spaces(
            self._core.observation_shape, self._core.num_actions)
        self.observation_space = _spaces((self.batch_size, *self._core.observation_shape), 1)[0]
        self.milestone_names = self._core.milestone_names

    def reset(self, *, seed: int | None = None, options=None):
        return self._core.reset(seed)

    def step(self, actions, env_ids=None):
        if not self.is_async:
            return self._core.step(np.asarray(actions))
        self.send(actions, env_ids)
        return self.recv()

    def send(self, actions, env_ids) -> None:
        """Asynchronous mode: queue one action for each listed env (each returned by recv())."""
        self._require_async()
        self._core.send(np.asarray(actions), np.asarray(env_ids))

    def recv(self):
        """Asynchronous mode: the first batch_size envs whose step finished."""
        self._require_async()
        return self._core.recv()

    def _require_async(self):
        if not self.is_async:
            raise ValueError("send()/recv() are the asynchronous mode's: make the VectorEnv with batch_size < num_envs")

    def action_meanings(self):
        return self._core.action_meanings()

    def close(self) -> None:
        pass


class ExpertDataset:
    """An expert dataset file as numpy, decoded lazily: dataset[i] replays trajectory i (checking
    it) and returns a dict of observations (steps+1, k, H, W) uint8, actions, rewards, returns
    (discounted by gamma), terminated and truncated (how it ended, as Env.step says: a time limit
    is truncated, not terminated), seed and source. len() and iteration work."""

    def __init__(self, path, gamma: float = 0.99):
        self._core = _xacktr.ExpertDataset(str(path))
        self.gamma = gamma
        self.meta = self._core.meta

    def __len__(self) -> int:
        return len(self._core)

    def __getitem__(self, index: int) -> dict:
        return self._core.trajectory(index, self.gamma)

    def __iter__(self):
        for i in range(len(self)):
            yield self[i]

    @property
    def total_rewards(self):
        return self._core.total_rewards


class Policy:
    """A trained policy: Policy.load(run folder or model folder, e.g. models/...)."""

    def __init__(self, core: _xacktr.Policy, preprocess: dict):
        self._core = core
        self.env_id = core.env_id
        self.num_actions = core.num_actions
        self.observation_shape = core.observation_shape
        self.preprocess = preprocess

    @classmethod
    def load(cls, path, seed: int = 0, threads: int = 1) -> "Policy":
        """seed: the Rng of sampled actions; threads: the network's threads."""
        core = _xacktr.Policy(str(path), seed, threads)
        with open(os.path.join(path, "config.json"), encoding="utf-8") as f:
            preprocess = {k: v for k, v in json.load(f).get("preprocess", {}).items() if k != "mask"}
        return cls(core, preprocess)

    def make_env(self, seed: int = 0) -> _Env:
        """An env of the game this policy was trained on, with its training preprocessing."""
        return make(self.env_id, seed, **self.preprocess)

    def act(self, observations, greedy: bool = False):
        """int32 actions for a (batch, k, H, W) uint8 batch (one observation: add the axis)."""
        return self._core.act(np.asarray(observations), greedy)

    def value(self, observations):
        return self._core.value(np.asarray(observations))


def gymnasium_id(env_id: str) -> str:
    """The id under which env_id is registered with Gymnasium (when it is importable):
    "cart:montezuma-like" -> "xacktr/cart-montezuma-like-v0" (gymnasium.make reads a ':' in an id
    as "import this module first", so the family separator becomes '-')."""
    return "xacktr/" + env_id.replace(":", "-") + "-v0"


if _gym is not None:
    for _id in env_ids():
        _gym.register(id=gymnasium_id(_id), entry_point=lambda _id=_id, **kw: make(_id, **kw))
