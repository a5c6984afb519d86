"""affsim/GraspControl-v0: Gymnasium citizenship, determinism, vector envs, SB3, the success path."""

from __future__ import annotations

import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.registration import EnvSpec
from gymnasium.utils.env_checker import check_env, data_equivalence

from affsim.envs import make_vec
from affsim.envs.grasp_control import DOWN, GRIPPER_KEYS, TERMS, ControlConfig, hand_quat
from affsim.envs.policies import OraclePolicy
from affsim.envs.wrappers import EncodeInstruction, decode_instruction
from affsim.sim.grasp_pose import GripperSpec
from tests.envs.helpers import SMALL

ENV_ID = "affsim/GraspControl-v0"


def make(**kwargs) -> gym.Env:
    return gym.make(ENV_ID, **{**SMALL, **kwargs})


class HeightPredictor:
    """A stand-in model: scores the upper half of the cloud."""

    def predict(self, points: np.ndarray, instruction: str) -> np.ndarray:
        z = points[:, 2]
        return (z >= np.median(z)).astype(np.float32)

    def predict_batch(self, points: np.ndarray, instructions) -> np.ndarray:
        return np.stack([self.predict(p, q) for p, q in zip(points, instructions, strict=True)])


def test_registration_declares_the_time_limit_and_json_kwargs() -> None:
    spec = gym.spec(ENV_ID)
    assert spec.max_episode_steps == 50
    env = make(scores="gt", control_hz=20)
    again = EnvSpec.from_json(env.spec.to_json())
    assert again.kwargs["scores"] == "gt" and again.max_episode_steps == 50
    base = env.unwrapped
    # The real control period: a whole number of 2 ms physics steps.
    assert base.n_substeps == 25 and math.isclose(base.dt, 0.05)
    assert math.isclose(env.metadata["render_fps"], 20.0)
    assert env.action_space.shape == (5,)


def test_config_validation_quotes_the_bad_value() -> None:
    with pytest.raises(ValueError, match="'nope'"):
        ControlConfig(scores="nope")
    with pytest.raises(ValueError, match=r"-0\.01"):
        ControlConfig(max_translation=-0.01)
    with pytest.raises(TypeError, match="colour"):
        make(colour="red")
    with pytest.raises(ValueError, match="predictor"):
        make(scores="predictor")  # a predictor object is required
    with pytest.raises(TypeError, match="not a Predictor"):
        make(scores="predictor", predictor=object())


@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
def test_check_env(render_mode: str | None) -> None:
    env = make(render_mode=render_mode, render_width=160, render_height=120, scores="gt")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any checker warning fails the test ...
        warnings.filterwarnings("ignore", message=".*different from the unwrapped.*")
        check_env(env.unwrapped)
    env.close()


def test_observation_scores_and_gripper_state() -> None:
    env = make(scores="gt")
    obs, info = env.reset(seed=0)
    assert obs in env.observation_space and set(GRIPPER_KEYS) <= set(obs)
    assert obs["points"].shape == (512, 3) and obs["scores"].dtype == np.float32
    assert np.array_equal(obs["scores"], info["gt_mask"].astype(np.float32))
    assert np.allclose(obs["gripper_approach"], DOWN, atol=1e-6)  # top-down hand
    assert math.isclose(float(obs["gripper_opening"][0]), GripperSpec().max_opening, abs_tol=1e-6)  # starts open
    assert obs["instruction"] == info["question"] and "gt_mask" not in obs
    assert "scores" not in make().reset(seed=0)[0]
    pred = make(scores="predictor", predictor=HeightPredictor())
    obs_p, _ = pred.reset(seed=0)
    assert np.array_equal(obs_p["scores"], HeightPredictor().predict(obs_p["points"], ""))


def test_hand_quat_is_pose_from_approach_yaw() -> None:
    from affsim.sim.grasp_pose import pose_from_approach_yaw
    from affsim.sim.gripper import mat_to_quat

    q0 = mat_to_quat(pose_from_approach_yaw(np.zeros(3), DOWN, 0.0, 0.0).rotation)
    for yaw in (-2.5, -0.3, 0.0, 1.1, 3.0):
        q = mat_to_quat(pose_from_approach_yaw(np.zeros(3), DOWN, yaw, 0.0).rotation)
        assert np.allclose(hand_quat(q0, yaw) * np.sign(q @ hand_quat(q0, yaw)), q, atol=1e-12)


def _rollout(env: gym.Env, seed: int, steps: int = 8):
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [(obs, info)]
    for _ in range(steps):
        out.append(env.step(rng.uniform(-1, 1, size=5).astype(np.float32)))
    return out


def test_seeded_episodes_are_identical() -> None:
    env = make(scores="gt")
    a = _rollout(env, 7)
    _rollout(env, 8)  # a different episode in between (and the scene cache warm)
    b = _rollout(make(scores="gt"), 7)
    assert data_equivalence(a, b, exact=True)
    assert not np.array_equal(
        a[-1][0]["gripper_position"], _rollout(env, 8)[-1][0]["gripper_position"]
    )


def test_env_pickles_mid_episode() -> None:
    env = make().unwrapped
    env.reset(seed=3)
    env.step(np.array([0.3, -0.2, -1.0, 0.5, 1.0], dtype=np.float32))
    clone = pickle.loads(pickle.dumps(env))
    for a in np.random.default_rng(0).uniform(-1, 1, size=(4, 5)).astype(np.float32):
        assert data_equivalence(env.step(a), clone.step(a), exact=True)
    env.close()
    clone.close()


def test_steps_info_terms_and_time_limit() -> None:
    env = make(control_hz=50)  # cheap steps: the limit is still 50 of them
    env.reset(seed=1)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full(5, np.nan, dtype=np.float32))
    for t in range(50):
        _obs, reward, terminated, truncated, info = env.step(np.zeros(5, dtype=np.float32))
        assert set(info["terms"]) == set(TERMS)
        assert all(0.0 <= v <= 1.0 for v in info["terms"].values())
        assert not terminated and info["success"] is False and info["blowup"] == ""
        assert truncated == (t == 49)
    assert reward == pytest.approx(0.25 * info["terms"]["reach"])  # hovering: reach only


def test_one_step_policies_refuse_the_control_env() -> None:
    with pytest.raises(TypeError, match="GraspControlEnv"):
        OraclePolicy(make())


def _scripted_grasp(obs: dict, info: dict, t: int, step: float) -> np.ndarray:
    """Above the region's centroid, down, close, lift (the hand's yaw unchanged)."""
    region = obs["points"][info["gt_mask"]]
    goal = region.mean(axis=0).astype(np.float64)
    goal[2] = max(float(np.median(region[:, 2])), 0.013)
    if t < 6:
        goal[2] += 0.05
    elif t >= 18:
        goal[2] += 0.12
    move = np.clip((goal - obs["gripper_position"]) / step, -1.0, 1.0)
    return np.concatenate([move, [0.0, 1.0 if t < 12 else -1.0]]).astype(np.float32)


def test_a_scripted_grasp_of_a_knife_handle_succeeds() -> None:
    env = make(categories=["Knife"])
    obs, info = env.reset(seed=0)
    step = env.unwrapped.control.max_translation
    for t in range(50):
        obs, reward, terminated, truncated, out = env.step(_scripted_grasp(obs, info, t, step))
        if terminated or truncated:
            break
    assert terminated and out["success"] and out["parts"] == ("handle",)
    assert out["terms"] == {
        "reach": out["terms"]["reach"],
        "contact_in_region": 1.0,
        "lift": 1.0,
        "success": 1.0,
    }
    assert out["held_time"] >= 1.0 and reward > 50.0
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.zeros(5, dtype=np.float32))


@pytest.mark.subprocess
@pytest.mark.slow
def test_sync_and_async_vector_envs_agree() -> None:
    def run(mode: str):
        venv = make_vec(ENV_ID, 2, mode, **SMALL, scores="gt")
        obs, _ = venv.reset(seed=[0, 1])
        assert obs["points"].shape == (2, 512, 3) and obs["gripper_position"].shape == (2, 3)
        acts = np.random.default_rng(0).uniform(-1, 1, size=(3, 2, 5)).astype(np.float32)
        steps = [venv.step(a) for a in acts]
        venv.close()
        return obs, [(s[0], s[1]) for s in steps]

    assert data_equivalence(run("sync"), run("async"), exact=True)


def test_sb3_check_env() -> None:
    env_checker = pytest.importorskip(
        "stable_baselines3.common.env_checker", reason="stable-baselines3 is not installed"
    )
    env = EncodeInstruction(make(scores="gt"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # SB3's advice on the (N, 3) point Box; errors still fail
        env_checker.check_env(env, warn=True)
    obs, info = env.reset(seed=0)
    assert decode_instruction(obs["instruction"]) == info["question"]
    env.close()
