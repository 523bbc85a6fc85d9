"""xacktr.ExpertDataset against the command-line tool's view of the same file."""

import subprocess

import numpy as np
import pytest

import xacktr


def test_contents_match_expert_info_and_replay(dataset, tool):
    ds = xacktr.ExpertDataset(dataset, gamma=0.99)
    info = subprocess.run([tool, "expert", "info", str(dataset)], check=True, capture_output=True, text=True).stdout
    assert len(ds) == 2 == ds.meta["trajectories"]
    assert ds.meta["env_id"] == "maze:my-way-home-very-sparse"
    assert f"steps: {ds.meta['steps']} " in info, info
    assert f"trajectories: {len(ds)} " in info, info
    total = 0
    for t, reward in zip(ds, ds.total_rewards):
        steps = len(t["actions"])
        total += steps
        assert t["observations"].shape == (steps + 1, *ds.meta["observation_shape"])
        assert t["observations"].dtype == np.uint8
        assert t["actions"].min() >= 0 and t["actions"].max() < ds.meta["num_actions"]
        assert np.isclose(t["rewards"].sum(), reward)
        assert t["terminated"] and not t["truncated"]  # the solver reaches the vest
        # Returns: G_i = r_i + 0.99 G_{i+1}, G of the last step its reward.
        g = t["returns"]
        assert np.isclose(g[-1], t["rewards"][-1])
        assert np.allclose(g[:-1], t["rewards"][:-1] + 0.99 * g[1:], atol=1e-5)
    assert total == ds.meta["steps"]
    assert ds[-1]["seed"] == ds[1]["seed"]
    with pytest.raises(IndexError):
        ds[2]


def test_meta_gives_the_recording_preprocessing_as_make_keywords(dataset):
    ds = xacktr.ExpertDataset(dataset)
    pre = ds.meta["preprocess"]
    assert pre["frame_skip"] == 4 and pre["frame_stack"] == 4 and (pre["width"], pre["height"]) == (84, 84)
    assert isinstance(pre["grayscale"], bool) and isinstance(pre["sticky_action_prob"], float)
    # make and VectorEnv take them as they are, and give the dataset's observation shape.
    obs, _ = xacktr.make(ds.meta["env_id"], **pre).reset(seed=0)
    assert obs.shape == ds[0]["observations"].shape[1:] == tuple(ds.meta["observation_shape"])
    obs, _ = xacktr.VectorEnv(ds.meta["env_id"], 2, **pre).reset()
    assert obs.shape[1:] == tuple(ds.meta["observation_shape"])
    assert xacktr.ExpertDataset(dataset).meta["preprocess"] == pre


def test_a_damaged_file_is_the_librarys_error(work, dataset):
    damaged = work / "damaged.xexp"
    data = bytearray(dataset.read_bytes())
    data[100] ^= 0xFF
    damaged.write_bytes(bytes(data))
    with pytest.raises(xacktr.BadInputError, match="damaged.xexp"):
        xacktr.ExpertDataset(damaged)
    with pytest.raises(OSError):
        xacktr.ExpertDataset(work / "missing.xexp")
