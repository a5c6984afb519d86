"""Gymnasium citizenship: check_env, determinism, pickling, spaces, info, render.

Parametrised over every registered id (:data:`affsim.envs.ENV_IDS`), as
Gymnasium's own tests loop over its registry; what holds only for one-step
episodes over :data:`affsim.envs.registration.ONE_STEP_ENV_IDS`.
"""

from __future__ import annotations

import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.registration import EnvSpec
from gymnasium.utils.env_checker import check_env, data_equivalence

from affsim.envs import ENV_IDS
from affsim.envs.registration import ENVS, ONE_STEP_ENV_IDS
from tests.envs.helpers import make, small
from tests.helpers import sweep

# Touch-v0 and Grasp-v0 in the fast tier, every other id in the full suite.
every_id = pytest.mark.parametrize("env_id", sweep(ENV_IDS, fast=2))


def test_ids_are_registered() -> None:
    assert {"affsim/Touch-v0", "affsim/Grasp-v0"} <= set(gym.registry)
    assert set(ENV_IDS) <= set(gym.registry) and len(set(ENV_IDS)) == len(ENV_IDS)
    assert {"affsim/Touch-v0", "affsim/Grasp-v0", "affsim/Touch-v1"} <= set(ONE_STEP_ENV_IDS)


@every_id
def test_registration_is_the_table_row(env_id: str) -> None:
    spec, entry = gym.spec(env_id), ENVS[env_id]
    assert spec.entry_point == entry.entry_point and spec.kwargs == dict(entry.kwargs)
    assert spec.max_episode_steps == entry.max_episode_steps
    assert (entry.max_episode_steps is None) == (env_id in ONE_STEP_ENV_IDS)
    creator = gym.envs.registration.load_env_creator(spec.vector_entry_point)
    assert creator.args == (env_id,)  # the vector entry point builds this very id


@pytest.mark.subprocess
def test_module_prefix_registers_without_import() -> None:
    code = (
        "import gymnasium as gym\n"
        "env = gym.make('envs:affsim/Grasp-v0', categories=['Mug'])\n"
        "print(type(env.unwrapped).__name__, env.action_space.shape)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "GraspEnv (8,)" in out.stdout


@every_id
def test_spec_kwargs_are_json(env_id: str) -> None:
    env = make(env_id, elevation=[30, 60])
    spec = EnvSpec.from_json(env.spec.to_json())
    assert spec.kwargs["categories"] == small(env_id)["categories"]
    assert type(spec.make().unwrapped) is type(env.unwrapped)


@every_id
def test_check_env(env_id: str) -> None:
    env = make(env_id, render_mode="rgb_array", render_width=160, render_height=120)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any checker warning fails the test ...
        warnings.filterwarnings("ignore", message=".*different from the unwrapped.*")
        check_env(env.unwrapped)
    env.close()


def _episode(env: gym.Env, seed: int, action: np.ndarray):
    obs, info = env.reset(seed=seed)
    return obs, info, env.step(action)


@every_id
def test_seeded_episodes_are_identical(env_id: str) -> None:
    env = make(env_id)
    action = env.action_space.sample()
    obs_a, info_a, step_a = _episode(env, 7, action)
    _episode(env, 8, action)  # a different episode in between (and the scene cache warm)
    obs_b, info_b, step_b = _episode(make(env_id), 7, action)
    assert data_equivalence(obs_a, obs_b, exact=True)
    assert data_equivalence(info_a, info_b, exact=True)
    assert data_equivalence(step_a, step_b, exact=True)
    obs_c, _info_c = env.reset(seed=8)
    assert not np.array_equal(obs_c["points"], obs_a["points"])


@every_id
def test_env_pickles_mid_episode(env_id: str) -> None:
    env = make(env_id).unwrapped
    env.reset(seed=3)
    clone = pickle.loads(pickle.dumps(env))
    action = env.action_space.sample()
    step_a, step_b = env.step(action), clone.step(action)
    assert data_equivalence(step_a, step_b, exact=True)
    env.close()
    clone.close()


@every_id
def test_observation_and_info(env_id: str) -> None:
    env = make(env_id, observe_rgb=True, observe_depth=True, observe_normals=True)
    obs, info = env.reset(seed=0)
    assert obs in env.observation_space
    assert obs["points"].shape == (512, 3) and obs["points"].dtype == np.float32
    assert obs["rgb"].shape == (240, 320, 3) and obs["rgb"].dtype == np.uint8
    assert obs["depth"].shape == (240, 320) and obs["normals"].shape == (512, 3)
    assert isinstance(obs["instruction"], str) and obs["instruction"] == info["question"]
    assert info["category"] in small(env_id)["categories"]
    assert info["gt_mask"].shape == (512,) and info["gt_mask"].dtype == bool
    assert 0 < info["gt_mask"].sum() < 512
    assert set(info["region_parts"]) <= set(info["part_names"])
    assert "gt_mask" not in obs and "affordance" not in obs


@pytest.mark.parametrize("env_id", ONE_STEP_ENV_IDS)
def test_step_info_and_one_step_episodes(env_id: str) -> None:
    env = make(env_id).unwrapped
    with pytest.raises(gym.error.ResetNeeded):
        env.step(env.action_space.sample())
    env.reset(seed=1)
    _obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert terminated is True and truncated is False
    assert reward == float(info["success"]) and isinstance(info["success"], bool)
    assert isinstance(info["terms"], dict) and info["distance_to_region"] >= 0.0
    assert isinstance(info["part"], str)
    with pytest.raises(gym.error.ResetNeeded):
        env.step(env.action_space.sample())
    with pytest.raises(ValueError, match="finite"):
        env.reset(seed=1)
        env.step(np.full(env.action_space.shape, np.nan))


def test_reset_options_fix_the_episode() -> None:
    env = make("affsim/Grasp-v0").unwrapped
    _, info = env.reset(seed=0, options={"category": "mug", "affordance": "wrap_grasp"})
    assert (info["category"], info["affordance"]) == ("Mug", "wrap_grasp")
    _, info = env.reset(seed=0, options={"object_index": 5, "question": "Hold it."})
    assert info["object_seed"] == 5 and info["question"] == "Hold it."
    with pytest.raises(ValueError, match="colour"):
        env.reset(options={"colour": "red"})
    with pytest.raises(ValueError, match="Door"):
        env.reset(options={"category": "Door"})


def test_render_shows_region_and_action() -> None:
    env = make("affsim/Touch-v0", render_mode="rgb_array", render_width=320, render_height=240)
    base = env.unwrapped
    obs, info = env.reset(seed=2)
    before = env.render()
    assert before.shape == (240, 320, 3) and before.dtype == np.uint8
    orange = (before[..., 0] > 200) & (before[..., 1] < 160) & (before[..., 2] < 80)
    assert orange.sum() > 20  # the region's parts are coloured
    point = obs["points"][np.flatnonzero(info["gt_mask"])[0]]
    env.step(base.encode_action(point, np.array([0.0, 0.0, -1.0])))
    after = env.render()
    assert np.abs(after.astype(int) - before.astype(int)).sum() > 0  # the stroke is drawn
    env.close()
    env.close()  # closing twice is allowed
