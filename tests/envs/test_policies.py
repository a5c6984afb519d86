"""Policies: the oracle beats random; PredictorPolicy takes any Predictor."""

from __future__ import annotations

import numpy as np
import pytest
from env_fixtures import make

from envs.policies import OraclePolicy, PredictorPolicy, RandomPolicy, make_policy
from envs.predictor import Predictor

EPISODES = 4


def _success(env, policy, seeds) -> float:
    wins = 0.0
    for s in seeds:
        obs, info = env.reset(seed=s)
        wins += env.step(policy(obs, info))[1]
    return wins / len(seeds)


def test_oracle_beats_random(env_id: str) -> None:
    env = make(env_id, n_cameras=2)
    seeds = range(100, 100 + EPISODES)
    oracle = _success(env, OraclePolicy(env, seed=0), seeds)
    random = _success(env, RandomPolicy(env, seed=0), seeds)
    # A bar, not a benchmark: 512-point partial views are hard on mug handles.
    assert oracle >= 0.5 and oracle > random


class HeightPredictor:
    """A stand-in model: scores the upper half of the cloud."""

    def predict(self, points: np.ndarray, instruction: str) -> np.ndarray:
        z = points[:, 2]
        return (z >= np.median(z)).astype(np.float32)

    def predict_batch(self, points: np.ndarray, instructions) -> np.ndarray:
        return np.stack([self.predict(p, q) for p, q in zip(points, instructions, strict=True)])


def test_predictor_policy_plans_on_scores() -> None:
    env = make("affsim/Touch-v0")
    assert isinstance(HeightPredictor(), Predictor)
    policy = PredictorPolicy(env, HeightPredictor(), seed=0)
    obs, info = env.reset(seed=0)
    a = policy(obs, info)
    assert a.shape == (6,) and a.dtype == np.float32 and policy.last.planned
    batch = policy.act_batch([obs, obs], [info, info])
    assert batch.shape == (2, 6) and len(policy.last_batch) == 2
    env.step(a)


def test_predictor_policy_rejects_bad_predictors() -> None:
    env = make("affsim/Touch-v0")
    with pytest.raises(TypeError, match="not a Predictor"):
        PredictorPolicy(env, object())

    class Wrong(HeightPredictor):
        def predict(self, points, instruction):
            return np.ones(3, dtype=np.float32)

    obs, info = env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        PredictorPolicy(env, Wrong())(obs, info)
    with pytest.raises(ValueError, match="unknown policy"):
        make_policy("greedy", env)
