"""With Gymnasium importable, xacktr registers every env under gymnasium_id() and returns
Gymnasium's own Space types and Env base class (run against tests/python/gymnasium_stub, a
stand-in with Gymnasium's id rules, in a child interpreter so this session's xacktr stays the
Gymnasium-free one)."""

import os
import pathlib
import subprocess
import sys

import xacktr

STUB = pathlib.Path(__file__).parent / "gymnasium_stub"

CHILD = """
import gymnasium, xacktr
assert set(gymnasium.registry) == {xacktr.gymnasium_id(i) for i in xacktr.env_ids()}, gymnasium.registry
env = gymnasium.make(xacktr.gymnasium_id("cart:montezuma-like"), seed=3, frame_stack=2)
assert isinstance(env, gymnasium.Env)
assert isinstance(env.observation_space, gymnasium.spaces.Box) and env.observation_space.shape == (2, 84, 84)
assert isinstance(env.action_space, gymnasium.spaces.Discrete) and env.action_space.n == 18
obs, info = env.reset()
assert obs.shape == (2, 84, 84) and info["lives"] == 5
print("ok", xacktr.gymnasium_id("maze:my-way-home"))
"""


def test_gymnasium_ids_have_no_colon():
    assert xacktr.gymnasium_id("cart:montezuma-like") == "xacktr/cart-montezuma-like-v0"
    assert all(":" not in xacktr.gymnasium_id(i) for i in xacktr.env_ids())


def test_with_gymnasium_importable_the_envs_are_registered_and_use_its_types():
    path = os.pathsep.join([str(STUB), os.environ.get("PYTHONPATH", "")])
    out = subprocess.run([sys.executable, "-c", CHILD], env={**os.environ, "PYTHONPATH": path}, check=True,
                         capture_output=True, text=True)
    assert out.stdout.strip() == "ok xacktr/maze-my-way-home-v0", out.stderr
