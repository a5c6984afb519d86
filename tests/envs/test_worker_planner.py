"""WorkerPlanner: a vector env's workers plan their episodes, the same plans as one process."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from affsim.envs.policies import OraclePolicy
from affsim.envs.registration import make_vec
from affsim.envs.worker_planner import WorkerPlanner, planner_wrapper

SMALL = {"categories": ["Mug", "Knife"], "n_points": 512, "n_cameras": 1}


def _one_process_plans(env_id: str, seeds: list[int], policy_seed: int) -> list[np.ndarray]:
    env = gym.make(env_id, **SMALL)
    policy = OraclePolicy(env, seed=policy_seed)
    out = []
    for s in seeds:
        obs, info = env.reset(seed=s)
        policy.seed_episode(s)
        out.append(policy(obs, info))
    env.close()
    return out


@pytest.mark.subprocess
def test_async_workers_plan_what_one_process_plans() -> None:
    seeds = [3, 4]
    # the standard path: affsim's make_vec (async, the declared autoreset mode)
    venv = make_vec("affsim/Grasp-v1", 2, wrappers=[planner_wrapper("oracle", seed=7)], **SMALL)
    try:
        venv.reset(seed=seeds)
        planned = venv.call("plan")
    finally:
        venv.close()
    expected = _one_process_plans("affsim/Grasp-v1", seeds, policy_seed=7)
    for (action, info), want in zip(planned, expected, strict=True):
        np.testing.assert_array_equal(action, want)
        assert info.planned


def test_scores_policy_plans_on_the_scores_it_is_given() -> None:
    env = WorkerPlanner(gym.make("affsim/Touch-v1", **SMALL), policy="scores", seed=0)
    with pytest.raises(RuntimeError, match="reset"):
        env.plan()
    obs, info = env.reset(seed=1)
    with pytest.raises(RuntimeError, match="pending_scores"):
        env.plan()
    # the ground truth as scores: the oracle's plan, drawn from the same generator
    env.set_wrapper_attr("pending_scores", np.asarray(info["gt_mask"], np.float32))
    action, plan = env.plan()
    oracle = OraclePolicy(env, seed=0)
    oracle.seed_episode(1)
    np.testing.assert_array_equal(action, oracle(obs, info))
    assert plan.planned and plan.region_points == int(info["gt_mask"].sum())
    env.close()


def test_unknown_worker_policy_is_named() -> None:
    with pytest.raises(ValueError, match=r"unknown worker policy 'model'.*oracle, random, scores"):
        planner_wrapper("model")


def test_sync_make_vec_takes_the_wrappers_too() -> None:
    venv = make_vec(
        "affsim/Touch-v1", 2, vectorization_mode="sync", wrappers=[planner_wrapper("random", 0)], **SMALL
    )
    venv.reset(seed=[0, 1])
    (a0, _), (a1, _) = venv.call("plan")
    assert a0.shape == a1.shape == venv.single_action_space.shape and not np.array_equal(a0, a1)
    venv.close()
