"""Policies: the oracle beats random; PredictorPolicy takes any Predictor or informed one."""

from __future__ import annotations

import numpy as np
import pytest

from affsim.envs.policies import OraclePolicy, PredictorPolicy, RandomPolicy, make_policy
from affsim.envs.predictor import Predictor, is_informed
from tests.envs.helpers import TopOfCategory, make

EPISODES = 4


def _success(env, policy, seeds) -> float:
    wins = 0.0
    for s in seeds:
        obs, info = env.reset(seed=s)
        wins += env.step(policy(obs, info))[1]
    return wins / len(seeds)


@pytest.mark.slow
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


def test_predictor_policy_tells_an_informed_predictor_the_episode_truth() -> None:
    env = make("affsim/Touch-v0")
    pred = TopOfCategory()
    assert is_informed(pred) and not isinstance(pred, Predictor)
    policy = PredictorPolicy(env, pred, seed=0)
    assert policy.informed
    obs, info = env.reset(seed=3)
    a = policy(obs, info)
    assert pred.asked == [(info["category"], info["affordance"])]
    assert a.shape == (6,) and policy.last.planned
    # No predict_items: act_batch asks predict_item per cloud, each with its own truth.
    obs2, info2 = env.reset(seed=4)
    pred.asked.clear()
    batch = policy.act_batch([obs, obs2], [info, info2])
    assert batch.shape == (2, 6)
    assert pred.asked == [
        (info["category"], info["affordance"]),
        (info2["category"], info2["affordance"]),
    ]
    with pytest.raises(KeyError, match="'category' and 'affordance'"):
        policy(obs, {})


def test_an_object_with_both_interfaces_is_treated_as_informed() -> None:
    class Both(HeightPredictor, TopOfCategory):
        def __init__(self) -> None:
            TopOfCategory.__init__(self)
            self.batches: list[tuple[list[str], list[str]]] = []

        def predict(self, points, instruction):
            raise AssertionError("an informed predictor must not be asked the question")

        def predict_items(self, points, categories, affordances):
            self.batches.append((list(categories), list(affordances)))
            return np.stack(
                [
                    self.predict_item(p, c, a)
                    for p, c, a in zip(points, categories, affordances, strict=True)
                ]
            )

    env = make("affsim/Touch-v0")
    pred = Both()
    assert isinstance(pred, Predictor) and is_informed(pred)
    policy = make_policy("predictor", env, seed=0, predictor=pred)
    obs, info = env.reset(seed=0)
    policy(obs, info)
    policy.act_batch([obs], [info])
    assert pred.batches == [([info["category"]], [info["affordance"]])]
    assert pred.asked == [(info["category"], info["affordance"])] * 2
    np.testing.assert_array_equal(
        policy.scores(obs, info), TopOfCategory().predict_item(obs["points"], "Mug", "grasp")
    )
