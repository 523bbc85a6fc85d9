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
                             "--num-steps", "64", "--epochs", "1", "--num-threads", "1", "--eval-episodes", "0"])
    assert result["updates"] == 2
    assert math.isfinite(result["last_loss"])  # it ran the PPO update
    assert "eval_returns" not in result


def test_ppo_on_the_cartridge_clips_rewards_and_evaluates_with_milestones():
    result = ppo_torch.main(["--env-id", "cart:montezuma-like", "--total-steps", "64", "--num-envs", "2",
                             "--num-steps", "32", "--epochs", "1", "--clip-rewards", "--eval-episodes", "2"])
    assert result["updates"] == 1 and math.isfinite(result["last_loss"])
    assert len(result["eval_returns"]) == 2 and len(result["eval_milestones"]) == 2
    for ret, bits in zip(result["eval_returns"], result["eval_milestones"]):
        assert (ret > 0) == (bits != 0)  # every point on the cartridge comes from taking an object


def test_bc_learns_the_demonstrations_and_ppo_fine_tunes_what_it_saved(dataset, work):
    saved = work / "bc.pt"
    result = bc_torch.main([str(dataset), "--epochs", "3", "--eval-episodes", "1", "--batch", "64",
                            "--save", str(saved)])
    assert len(result["eval_returns"]) == 1
    assert result["losses"][-1] < result["losses"][0]  # it fits the demonstrations
    clone = ppo_torch.load_agent(saved, "maze:my-way-home-very-sparse", 4, 8)
    tuned = work / "ppo.pt"
    ppo_torch.main(["--env-id", "maze:my-way-home-very-sparse", "--total-steps", "64", "--num-envs", "2",
                    "--num-steps", "32", "--epochs", "1", "--lr", "0", "--init", str(saved), "--save", str(tuned),
                    "--eval-episodes", "0"])
    after = ppo_torch.load_agent(tuned, "maze:my-way-home-very-sparse", 4, 8)
    for a, b in zip(clone.state_dict().values(), after.state_dict().values()):
        assert torch.equal(a, b)  # learning rate 0: the fine-tuned network is the loaded one
    with pytest.raises(ValueError, match="a network for maze:my-way-home-very-sparse"):
        ppo_torch.load_agent(saved, "cart:montezuma-like", 4, 18)
