"""Open-v0 and Push-v0 vectorised the standard ways: gym.make_vec with its defaults, and async workers."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from affsim.envs import make_vec
from tests.envs.helpers import small

ARTICULATED = ("affsim/Open-v0", "affsim/Push-v0")


def _episode_pair(venv: gym.vector.VectorEnv) -> tuple[dict, dict]:
    obs, info = venv.reset(seed=[0, 1])
    assert obs["points"].shape == (2, 512, 3) and len(obs["instruction"]) == 2
    # each worker's joints, as Gymnasium stacks a dict: {joint: (2,) values, "_joint": (2,) mask}
    values = info["joint_values"]
    assert values and all(np.asarray(v).shape == (2,) for v in values.values())
    _, reward, terminated, truncated, step_info = venv.step(np.zeros((2, *venv.single_action_space.shape), np.float32))
    assert terminated.all() and not truncated.any() and reward.shape == (2,)
    assert step_info["final_info"]["joint_motion"].shape == (2,)
    venv.close()
    return obs, step_info["final_info"]


@pytest.mark.parametrize("env_id", ARTICULATED)
def test_make_vec_with_its_defaults_steps_whole_episodes(env_id: str) -> None:
    venv = gym.make_vec(env_id, 2, **small(env_id))
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.SAME_STEP
    _episode_pair(venv)


@pytest.mark.subprocess
@pytest.mark.parametrize("env_id", ARTICULATED)
def test_async_workers_give_the_episodes_of_one_process(env_id: str) -> None:
    obs_s, fin_s = _episode_pair(make_vec(env_id, 2, "sync", **small(env_id)))
    obs_a, fin_a = _episode_pair(make_vec(env_id, 2, "async", **small(env_id)))
    assert np.array_equal(obs_s["points"], obs_a["points"])
    assert np.array_equal(fin_s["joint_motion"], fin_a["joint_motion"])  # the same physics in the workers


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ARTICULATED)
def test_sb3_checks_and_steps_them_in_its_vec_env(env_id: str) -> None:
    import warnings

    from affsim.envs.wrappers import EncodeInstruction

    env_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    vec_env = pytest.importorskip("stable_baselines3.common.vec_env")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # SB3's advice on the (N, 3) point Box; errors still fail
        env_checker.check_env(EncodeInstruction(gym.make(env_id, **small(env_id))), warn=True)
    venv = vec_env.DummyVecEnv([lambda: EncodeInstruction(gym.make(env_id, **small(env_id)))] * 2)
    venv.seed(0)
    obs = venv.reset()
    assert obs["points"].shape == (2, 512, 3)
    _, rewards, dones, infos = venv.step(np.zeros((2, *venv.action_space.shape), np.float32))
    assert dones.all() and rewards.shape == (2,) and all("joint_motion" in i for i in infos)
    venv.close()
