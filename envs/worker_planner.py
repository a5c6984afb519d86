"""Planning where the env runs: a vector env's workers plan their own episodes.

An ``AsyncVectorEnv`` resets and steps its sub-environments in parallel, but
a policy called in the main process plans their episodes one after another,
and on Grasp the planning is about half of an episode.  :class:`WorkerPlanner`
wraps each sub-environment with the planner half of a policy, built in the
worker, so that ``venv.call("plan")`` plans every sub-environment's current
episode at once::

    venv = affsim.envs.make_vec("affsim/Grasp-v1", 2, wrappers=[planner_wrapper("oracle", 0)])
    obs, infos = venv.reset(seed=[0, 1])
    actions, plans = zip(*venv.call("plan"))
    venv.step(np.stack(actions))

A model's scores are computed where the model is (batched, in the main
process) and handed to each worker first: ``venv.set_attr("pending_scores",
[scores_0, scores_1])``, then ``venv.call("plan")`` (policy ``"scores"``).

A reset with a seed plans its episode with
:func:`affsim.envs.policies.episode_rng` (the policy seed and the reset
seed), as ``affsim eval-policy`` does in one process: the same seeds give the
same plans whichever process planned them.
"""

from __future__ import annotations

import functools
from typing import Any

import gymnasium as gym
import numpy as np

from affsim.envs.policies import OraclePolicy, PlanInfo, RandomPolicy

__all__ = ["WORKER_POLICIES", "WorkerPlanner", "planner_wrapper"]

# "scores": plan on scores set by the caller (a model's, computed elsewhere).
WORKER_POLICIES = ("oracle", "random", "scores")


class WorkerPlanner(gym.Wrapper):
    """An env that also plans its current episode: :meth:`plan` -> (action, PlanInfo).

    Args:
        env: an affsim Touch or Grasp env.
        policy: "oracle" (the ground-truth region), "random", or "scores"
            (plan on ``pending_scores``, set before each :meth:`plan`).
        seed: the policy seed (:func:`affsim.envs.policies.episode_rng`).
    """

    def __init__(self, env: gym.Env, policy: str = "oracle", seed: int | None = 0) -> None:
        if policy not in WORKER_POLICIES:
            raise ValueError(f"unknown worker policy {policy!r}; valid: {', '.join(WORKER_POLICIES)}")
        super().__init__(env)
        self.policy_name = policy
        self._policy = RandomPolicy(env, seed) if policy == "random" else OraclePolicy(env, seed)
        self.pending_scores: np.ndarray | None = None
        self._current: tuple[dict[str, Any], dict[str, Any]] | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        if seed is not None:
            self._policy.seed_episode(seed)
        self._current, self.pending_scores = (obs, info), None
        return obs, info

    def plan(self) -> tuple[np.ndarray, PlanInfo]:
        """The action for the episode now reset, and what was planned.

        Raises:
            RuntimeError: called before a reset, or (policy "scores") before
                ``pending_scores`` was set for this episode.
        """
        if self._current is None:
            raise RuntimeError("plan() needs an episode: reset the env first")
        obs, info = self._current
        if self.policy_name == "scores":
            if self.pending_scores is None:
                raise RuntimeError(
                    "policy 'scores' plans on the caller's scores: set them first, "
                    "venv.set_attr('pending_scores', [scores per sub-env])"
                )
            action = self._policy.act_from_scores(obs, info, self.pending_scores)
        else:
            action = self._policy(obs, info)
        return action, self._policy.last


def planner_wrapper(policy: str = "oracle", seed: int | None = 0):
    """A picklable ``env -> WorkerPlanner(env, policy, seed)`` for ``gym.make_vec(wrappers=...)``."""
    if policy not in WORKER_POLICIES:
        raise ValueError(f"unknown worker policy {policy!r}; valid: {', '.join(WORKER_POLICIES)}")
    return functools.partial(WorkerPlanner, policy=policy, seed=seed)
