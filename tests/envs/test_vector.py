"""Vector envs: SyncVectorEnv and AsyncVectorEnv (2 workers), same-step autoreset."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from affsim.envs import make_vec
from tests.envs.helpers import SMALL


def _run(venv: gym.vector.VectorEnv) -> tuple[dict, dict]:
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.SAME_STEP
    obs, info = venv.reset(seed=[0, 1])
    assert obs["points"].shape == (2, 512, 3) and len(obs["instruction"]) == 2
    assert info["gt_mask"].shape == (2, 512)
    obs2, reward, terminated, truncated, info2 = venv.step(venv.action_space.sample())
    assert terminated.all() and not truncated.any() and reward.shape == (2,)
    # Same-step autoreset: the finished episodes' infos, and the next episodes' observations.
    assert info2["final_info"]["success"].shape == (2,)
    assert "gt_mask" in info2 and not np.array_equal(obs2["points"], obs["points"])
    venv.close()
    return obs, info


@pytest.mark.subprocess
@pytest.mark.slow
def test_sync_and_async_give_the_same_episodes(env_id: str) -> None:
    obs_s, info_s = _run(make_vec(env_id, 2, "sync", **SMALL))
    obs_a, info_a = _run(make_vec(env_id, 2, "async", **SMALL))
    assert np.array_equal(obs_s["points"], obs_a["points"])
    assert obs_s["instruction"] == obs_a["instruction"]
    assert list(info_s["category"]) == list(info_a["category"])
