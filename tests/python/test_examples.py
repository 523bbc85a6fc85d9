"""The PyTorch examples run as written, for a few updates (their longer runs: docs/python.md)."""

import math
import pathlib
import sys

import pytest

torch = pytest.importorskip("torch")
sys.path.insert(0, str(pathlib.Path(__file__).parents[2] / "examples" / "python"))

import bc_torch  # noqa: E402
import ppo_torch  # noqa: E402


def test_ppo_trains_a_few_updates_on_the_vector_env():
    result = ppo_torch.main(["--env-id", "maze:my-way-home", "--total-steps", "256", "--num-envs", "2",
                             "--num-steps", "64", "--epochs", "1", "--num-threads", "1"])
    assert result["updates"] == 2
    assert math.isfinite(result["last_loss"])  # it ran the PPO update


def test_bc_learns_the_demonstrations_and_evaluates(dataset):
    result = bc_torch.main([str(dataset), "--epochs", "3", "--eval-episodes", "1", "--batch", "64"])
    assert len(result["eval_returns"]) == 1
    assert result["losses"][-1] < result["losses"][0]  # it fits the demonstrations
