"""The PyTorch examples run as written, for a few updates (their longer runs: docs/python.md)."""

import pathlib
import sys

import pytest

torch = pytest.importorskip("torch")
sys.path.insert(0, str(pathlib.Path(__file__).parents[2] / "examples" / "python"))

import bc_torch  # noqa: E402
import ppo_torch  # noqa: E402


def test_ppo_trains_a_few_updates_on_the_vector_env():
    returns = ppo_torch.main(["--env-id", "maze:my-way-home", "--total-steps", "256", "--num-envs", "2",
                              "--num-steps", "64", "--epochs", "1", "--num-threads", "1"])
    assert isinstance(returns, list)


def test_bc_learns_the_demonstrations_and_evaluates(dataset):
    returns = bc_torch.main([str(dataset), "--epochs", "2", "--eval-episodes", "1", "--batch", "64"])
    assert len(returns) == 1
