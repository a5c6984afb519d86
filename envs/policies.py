"""Policies for the affsim environments: random, oracle, and any Predictor.

A policy maps one observation and its reset ``info`` to an action::

    policy = OraclePolicy(env, seed=0)
    obs, info = env.reset(seed=0)
    action = policy(obs, info)

The oracle and :class:`PredictorPolicy` share one path: per-point region
scores -> the region planner of :mod:`affsim.sim.planner` -> the env's action
encoding, so their success rates differ only by the segmentation.  Besides
the observation the planner reads the sensor extrinsics
(``info["camera_positions"]``, to orient normals), never ground truth; only
the oracle reads ``info["gt_mask"]``, and only an informed reference
(:class:`affsim.envs.predictor.InformedPredictor`) driven by :class:`PredictorPolicy`
reads ``info["category"]`` and ``info["affordance"]``.

Each policy owns a ``np.random.Generator`` (``seed``) for the planner's
sampling, so a run is reproducible.  ``policy.seed_episode(s)`` starts a fresh
generator for the episode ``reset(seed=s)`` (:func:`episode_rng`):
``affsim eval-policy`` does so before every episode, so an episode's plan
depends on its own seed alone, not on the episodes before it, their order, the
number of workers or where the planning ran.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import gymnasium as gym
import numpy as np

from affsim.envs.actions import (
    GRASP_DIM,
    TOUCH_DIM,
    Workspace,
    encode_grasp,
    encode_touch,
    unit,
)
from affsim.envs.predictor import InformedPredictor, Predictor, check_scores, is_informed
from affsim.sim.grasp_pose import GripperSpec
from affsim.sim.handle_planner import HandlePlannerConfig, plan_handle_grasps
from affsim.sim.planner import GraspPlannerConfig, TouchPlannerConfig, plan_grasps, plan_touch

# Mixed into each episode's policy seed so that the policy's draws are not the
# env's own (gymnasium seeds the env's generator with the same integer).
POLICY_STREAM = 0x5EED_A11C


def episode_rng(policy_seed: int | None, episode_seed: int) -> np.random.Generator:
    """The policy's generator for the episode ``reset(seed=episode_seed)``.

    A function of both seeds alone; ``policy_seed`` None counts as 0.
    """
    return np.random.default_rng([POLICY_STREAM, int(policy_seed or 0), int(episode_seed)])


@dataclass(frozen=True)
class PlanInfo:
    """What the last call planned (for diagnostics and evaluation records).

    Attributes:
        planned: the planner found a candidate (else a fallback action was sent).
        region_points: points scoring >= 0.5.
        quality: the candidate's planner quality (NaN when not planned).
    """

    planned: bool
    region_points: int
    quality: float


# What each one-step task's action is: a probe stroke or a grasp pose (Open-v0
# grasps a handle, then pulls; Push-v0 strokes, then pushes on).
ACTION_KIND = MappingProxyType({"touch": "touch", "grasp": "grasp", "open": "grasp", "push": "touch"})


def _task(env: gym.Env) -> tuple[str, float]:
    base = env.unwrapped
    task = getattr(base, "task", None)
    if task not in ACTION_KIND:
        raise TypeError(f"expected a one-step affsim env (Touch, Grasp, Open or Push), got {type(base).__name__}")
    return task, float(base.scene_config.gripper.max_opening)


class RandomPolicy:
    """Uniform actions: a random point of the workspace and a random unit direction.

    Directions are uniform on the sphere (not uniform in the Box), yaw and
    width uniform.  A lower bound every model should beat.
    """

    def __init__(self, env: gym.Env, seed: int | None = None) -> None:
        self.task, _ = _task(env)
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.last = PlanInfo(False, 0, float("nan"))

    def seed_episode(self, episode_seed: int) -> None:
        """Draw the next episode's action from :func:`episode_rng`."""
        self.rng = episode_rng(self.seed, episode_seed)

    def __call__(self, obs: dict[str, Any], info: dict[str, Any]) -> np.ndarray:
        point = self.rng.uniform(-1.0, 1.0, size=3)
        direction = unit(self.rng.normal(size=3))
        if ACTION_KIND[self.task] == "touch":
            return np.concatenate([point, direction]).astype(np.float32)
        yaw_width = self.rng.uniform(-1.0, 1.0, size=2)
        return np.concatenate([point, direction, yaw_width]).astype(np.float32)


class _PlannerPolicy:
    """Scores -> region planner -> action (shared by the oracle and PredictorPolicy)."""

    def __init__(
        self,
        env: gym.Env,
        seed: int | None = None,
        *,
        grasp_config: GraspPlannerConfig | None = None,
        touch_config: TouchPlannerConfig | None = None,
        handle_config: HandlePlannerConfig | None = None,
    ) -> None:
        self.task, self.max_opening = _task(env)
        base = env.unwrapped
        self.spec: GripperSpec = base.scene_config.gripper
        self.standoff = float(base.config.touch_standoff)
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.grasp_config = grasp_config or GraspPlannerConfig()
        self.touch_config = touch_config or TouchPlannerConfig()
        self.handle_config = handle_config or HandlePlannerConfig()
        self.last = PlanInfo(False, 0, float("nan"))

    def seed_episode(self, episode_seed: int) -> None:
        """Plan the next episode with :func:`episode_rng`."""
        self.rng = episode_rng(self.seed, episode_seed)

    def scores(self, obs: dict[str, Any], info: dict[str, Any]) -> np.ndarray:
        raise NotImplementedError

    def __call__(self, obs: dict[str, Any], info: dict[str, Any]) -> np.ndarray:
        return self.act_from_scores(obs, info, self.scores(obs, info))

    def act_from_scores(
        self, obs: dict[str, Any], info: dict[str, Any], scores: np.ndarray
    ) -> np.ndarray:
        """The planned action for per-point ``scores`` (N,) in [0, 1]."""
        points = np.asarray(obs["points"], dtype=np.float32)
        s = check_scores(scores, len(points))
        ws = Workspace.from_points(points)
        vps = info.get("camera_positions")
        n_region = int((s >= 0.5).sum())
        if ACTION_KIND[self.task] == "touch":
            cand = plan_touch(
                points,
                s,
                rng=self.rng,
                viewpoints=vps,
                standoff=self.standoff,
                spec=self.spec,
                config=self.touch_config,
            )
            if cand is None:
                self.last = PlanInfo(False, n_region, float("nan"))
                return self._fallback(points, s, ws)
            self.last = PlanInfo(True, n_region, cand.quality)
            return encode_touch(cand.point, cand.direction, ws)
        if self.task == "open":  # a handle to pull, approached into its face
            cands = plan_handle_grasps(
                points, s, spec=self.spec, rng=self.rng, viewpoints=vps, config=self.handle_config
            )
        else:
            cands = plan_grasps(
                points, s, spec=self.spec, rng=self.rng, viewpoints=vps, config=self.grasp_config
            )
        if not cands:
            self.last = PlanInfo(False, n_region, float("nan"))
            return self._fallback(points, s, ws)
        self.last = PlanInfo(True, n_region, cands[0].quality)
        return encode_grasp(cands[0].pose, ws, self.max_opening)

    def _fallback(self, points: np.ndarray, s: np.ndarray, ws: Workspace) -> np.ndarray:
        # Nothing plannable: aim straight down at the best-scoring point, hand wide open.
        target = points[int(np.argmax(s))].astype(np.float64)
        if ACTION_KIND[self.task] == "touch":
            return encode_touch(target, np.array([0.0, 0.0, -1.0]), ws)
        u = np.clip(ws.to_normalised(target), -1.0, 1.0)
        return np.concatenate([u, [0.0, 0.0, -1.0], [0.0, 1.0]]).astype(np.float32)


class OraclePolicy(_PlannerPolicy):
    """Plans on the ground-truth region (``info["gt_mask"]``): the upper bound of the pipeline.

    On affsim/Open-v0 it plans on the region's pull side (``info["gt_pull_mask"]``):
    the oracle may read the joints, a model-guided policy may not.
    """

    def scores(self, obs: dict[str, Any], info: dict[str, Any]) -> np.ndarray:
        if "gt_mask" not in info:
            raise KeyError("OraclePolicy needs the reset info's 'gt_mask'")
        pull = info.get("gt_pull_mask")
        if pull is not None and np.any(pull):
            # Open-v0: the oracle may read the joints, so it pulls the handle on the
            # side the part opens toward (a door has one on each face).
            return np.asarray(pull, dtype=np.float32)
        return np.asarray(info["gt_mask"], dtype=np.float32)


class PredictorPolicy(_PlannerPolicy):
    """Plans on a model's scores: ``predictor.predict(points, instruction)``.

    An :class:`affsim.envs.predictor.InformedPredictor` (one with
    ``predict_item(points, category, affordance)``, e.g. the references of
    ``affsim.model.priors``) is instead told the episode's true category and asked
    affordance from the reset info (``info["category"]``,
    ``info["affordance"]``) and never sees the instruction; ``informed`` says
    which way this policy asks.

    Args:
        env: the affsim env the actions are for.
        predictor: any object with the :class:`affsim.envs.predictor.Predictor`
            methods, or an :class:`affsim.envs.predictor.InformedPredictor`.
        seed: seeds the planner.
    """

    def __init__(
        self,
        env: gym.Env,
        predictor: Predictor | InformedPredictor,
        seed: int | None = None,
        **kw,
    ) -> None:
        self.informed = is_informed(predictor)
        if not self.informed and not isinstance(predictor, Predictor):
            raise TypeError(
                f"{type(predictor).__name__} is not a Predictor: it needs predict(points, instruction) "
                "and predict_batch(points, instructions), or (an informed reference) "
                "predict_item(points, category, affordance)"
            )
        super().__init__(env, seed, **kw)
        self.predictor = predictor
        self.last_batch: list[PlanInfo] = []

    @staticmethod
    def _truth(info: dict[str, Any]) -> tuple[str, str]:
        missing = [k for k in ("category", "affordance") if k not in info]
        if missing:
            raise KeyError(
                f"an informed predictor needs the reset info's {' and '.join(map(repr, missing))}"
            )
        return str(info["category"]), str(info["affordance"])

    def scores(self, obs: dict[str, Any], info: dict[str, Any]) -> np.ndarray:
        points = np.asarray(obs["points"], dtype=np.float32)
        if self.informed:
            raw = self.predictor.predict_item(points, *self._truth(info))
        else:
            raw = self.predictor.predict(points, str(obs["instruction"]))
        return check_scores(raw, len(points))

    def _score_batch(self, points: np.ndarray, obs: list[dict], infos: list[dict]) -> np.ndarray:
        if not self.informed:
            return np.asarray(
                self.predictor.predict_batch(points, [str(o["instruction"]) for o in obs])
            )
        truth = [self._truth(i) for i in infos]
        cats, affs = [c for c, _ in truth], [a for _, a in truth]
        batch = getattr(self.predictor, "predict_items", None)
        if callable(batch):
            return np.asarray(batch(points, cats, affs))
        return np.stack(
            [
                np.asarray(self.predictor.predict_item(p, c, a))
                for p, c, a in zip(points, cats, affs, strict=True)
            ]
        )

    def score_batch(self, obs: list[dict[str, Any]], infos: list[dict[str, Any]]) -> np.ndarray:
        """(B, N) scores of B observations in one batch call.

        ``predict_batch`` for a Predictor; ``predict_items`` (else
        ``predict_item`` per cloud) for an informed one.
        """
        points = np.stack([np.asarray(o["points"], dtype=np.float32) for o in obs])
        scores = self._score_batch(points, obs, infos)
        if scores.shape != points.shape[:2]:
            raise ValueError(
                f"the predictor's batch scores have shape {scores.shape}, expected {points.shape[:2]}"
            )
        return scores

    def act_batch(self, obs: list[dict[str, Any]], infos: list[dict[str, Any]]) -> np.ndarray:
        """(B, D) actions for B observations, scored in one batch call (:meth:`score_batch`)."""
        scores = self.score_batch(obs, infos)
        actions, self.last_batch = [], []
        for o, i, s in zip(obs, infos, scores, strict=True):
            actions.append(self.act_from_scores(o, i, s))
            self.last_batch.append(self.last)
        return np.stack(actions)


# The policies by name (make_policy, eval-policy's --policy): a new policy is a class
# above and one line here.
POLICY_CLASSES: MappingProxyType[str, type] = MappingProxyType(
    {"random": RandomPolicy, "oracle": OraclePolicy, "predictor": PredictorPolicy}
)
POLICIES: tuple[str, ...] = tuple(POLICY_CLASSES)


def make_policy(
    name: str,
    env: gym.Env,
    seed: int | None = None,
    predictor: Predictor | InformedPredictor | None = None,
):
    """A policy by name: "random", "oracle" or "predictor" (which needs ``predictor``).

    ``predictor`` is a Predictor, or an informed reference
    (:class:`affsim.envs.predictor.InformedPredictor`) told each episode's true
    category and affordance.
    """
    if name not in POLICIES:
        raise ValueError(f"unknown policy {name!r}; valid: {', '.join(POLICIES)}")
    if name == "predictor":
        if predictor is None:
            raise ValueError("policy 'predictor' needs a predictor object")
        return PredictorPolicy(env, predictor, seed)
    return POLICY_CLASSES[name](env, seed)


__all__ = [
    "GRASP_DIM",
    "POLICIES",
    "POLICY_CLASSES",
    "POLICY_STREAM",
    "TOUCH_DIM",
    "OraclePolicy",
    "PlanInfo",
    "PredictorPolicy",
    "RandomPolicy",
    "episode_rng",
    "make_policy",
]
