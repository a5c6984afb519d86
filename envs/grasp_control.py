"""affsim/GraspControl-v0: drive the gripper step by step to grasp and lift by the asked part."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from scipy.spatial import cKDTree

from affsim import vocab
from affsim.envs import render as draw
from affsim.envs.actions import DOWN, check_action
from affsim.envs.base import POINT_BOUND, EpisodeEnv, copy_obs
from affsim.envs.config import EnvConfig
from affsim.envs.grasp_control_config import (
    CONTROL_DIM,
    GRIPPER_KEYS,
    SCORE_MODES,
    TERMS,
    ControlConfig,
)
from affsim.envs.predictor import Predictor, check_scores
from affsim.sim.grasp_pose import GripperSpec, pose_from_approach_yaw
from affsim.sim.gripper import mat_to_quat
from affsim.sim.primitives import GraspResult
from affsim.sim.scene import Scene
from affsim.sim.scoring import GraspScore, score_grasp

# ControlConfig and the constants live in affsim.envs.grasp_control_config;
# this module stays their public home too.
__all__ = [
    "CONTROL_DIM",
    "GRIPPER_KEYS",
    "SCORE_MODES",
    "TERMS",
    "ControlConfig",
    "GraspControlEnv",
    "grasp_state",
    "hand_quat",
]


@dataclass
class _Control:
    """The control state of one episode (the scene holds the physics)."""

    target: np.ndarray  # (3,) commanded TCP position, world frame
    yaw: float  # commanded rotation about the approach, rad
    opening: float  # commanded pad gap, m
    low: np.ndarray  # (3,) bounds of the TCP target
    high: np.ndarray  # (3,)
    rest_com_z: float  # the object's centre of mass height at rest, m
    region_tree: cKDTree | None  # the region's surface sample, object frame (None: empty)
    static: dict[str, Any]  # the observation entries that do not change within an episode
    held_steps: int = 0  # consecutive steps the success predicate has held
    done: bool = False


def hand_quat(q0: np.ndarray, yaw: float) -> np.ndarray:
    """(4,) quaternion of the top-down hand at ``yaw``: ``q0`` (yaw 0) turned about its own z.

    ``pose_from_approach_yaw`` rotates the closing axis about the approach by
    ``yaw``, which is ``R0 @ Rz(yaw)``; composing quaternions is much cheaper than
    rebuilding the frame at every physics step.
    """
    out = np.empty(4)
    mujoco.mju_mulQuat(out, q0, np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]))
    return out


def grasp_state(
    scene: Scene, affordance: str, rest_com_z: float, min_lift: float
) -> tuple[GraspResult, GraspScore]:
    """Grasp-v0's success predicate on the current state (before the hold time).

    The state is read (:meth:`affsim.sim.scene.Scene.grasp_outcome`, the predicate
    :func:`affsim.sim.primitives.grasp` ends with) as the :class:`GraspResult` of a
    grasp whose contacts are the finger contacts now, and scored by
    :func:`affsim.sim.scoring.score_grasp`: lifted (centre of mass up >= ``min_lift``
    from rest, off the table) and held (both fingers on the object), with every
    finger contact on a part carrying ``affordance``.
    """
    out = scene.grasp_outcome(rest_com_z, min_lift)
    result = GraspResult(
        success=bool(out.success),
        lifted=out.lifted,
        held=out.held,
        lift_height=out.lift_height,
        contacts=out.contacts,
        final_contacts=out.contacts,
        trajectory={},
    )
    return result, score_grasp(result, affordance)


class GraspControlEnv(EpisodeEnv):
    """Grasp an object by the part a question asks for, one small gripper motion per step.

    ## Description

    The episodes of ``affsim/Grasp-v0`` (the same liftable objects, grasp
    affordances, object splits, questions, placements and partial point clouds,
    drawn with ``env.np_random`` in the same way), but instead of naming one
    grasp pose the agent drives the simulated Franka-like parallel-jaw hand:
    each step moves the tool centre point (TCP, between the pads) by up to
    ``max_translation``, turns the hand about its approach axis by up to
    ``max_rotation`` and sets the finger opening, then simulates
    ``1 / control_hz`` seconds (``env.unwrapped.dt``, a whole number of 2 ms
    physics steps).  The hand approaches from above (its approach axis is world
    -z throughout) and starts ``start_height`` above the top of the observed
    cloud, open, at a random yaw.  The episode succeeds when the object is
    lifted and held with every finger contact inside the asked region for
    ``hold_time`` seconds.

    ## Observation

    ``Dict``:

    * ``points``: ``Box(-10, 10, (n_points, 3), float32)``, the cloud observed at
      reset (world frame; it is not re-rendered while the object moves).
    * ``scores`` (only with ``scores="gt"`` or ``"predictor"``):
      ``Box(0, 1, (n_points,), float32)``, per point: the ground-truth region
      (1 inside) or the Predictor's scores, computed once at reset.
    * ``gripper_position``: ``Box(-10, 10, (3,), float32)``, the TCP, world frame.
    * ``gripper_approach``, ``gripper_closing_axis``: ``Box(-1, 1, (3,),
      float32)`` unit vectors (the hand's z and y axes, world frame); with the
      position they are the hand's full pose, without a quaternion's double cover.
    * ``gripper_opening``: ``Box(0, 0.1, (1,), float32)`` (0 to the gripper's
      ``max_opening``), the pad gap in metres.
    * ``instruction``: ``Text(256, printable)``, the question.
    * optional ``rgb``, ``depth``, ``normals`` (kwargs), as observed at reset.

    The gripper entries are measured (the hand lags its target through the
    weld that drags it).  Ground truth (``gt_mask`` and the rest) is only in
    the reset ``info``, as in ``affsim/Grasp-v0``.

    ## Action

    ``Box(-1, 1, (5,), float32)``: ``[dx, dy, dz, dyaw, fingers]``.  The TCP
    target moves by ``max_translation * [dx, dy, dz]`` (world frame), kept in the
    episode's workspace (the observed cloud's box grown, from the fingertips
    just above the table to ``lift_target`` above the start) and within
    ``max_lead`` of the hand; the hand turns by ``max_rotation * dyaw`` about
    its approach; ``fingers`` in ``[-1, 1]`` sets the commanded opening
    ``0..10 cm`` (-1 closes: each finger's position actuator squeezes, force
    limited to 40 N).  The targets are interpolated over the step's physics
    steps.

    ## Reward and Success

    ``reward = reach_weight * reach + contact_weight * contact_in_region +
    lift_weight * lift + success_bonus * success``, with the terms, each in
    ``[0, 1]``, in ``info["terms"]``:

    * ``reach``: ``1 - tanh(d / reach_scale)``, ``d`` the mean distance from the
      two finger pads to the nearest point of a fixed surface sample of the
      region (moving with the object);
    * ``contact_in_region``: the fraction of the two fingers touching a region part;
    * ``lift``: the centre of mass's rise over ``lift_target`` (clipped), counted
      only while both fingers touch and every contact is in the region;
    * ``success``: 1 on the step that completes the hold.

    ``info["success"]`` is Grasp-v0's definition, from
    :func:`affsim.sim.scoring.score_grasp` on the current contacts: lifted
    (centre of mass up >= ``min_lift``, off the table) and held (both fingers on
    the object), with every finger contact on a part carrying the affordance,
    continuously for ``hold_time`` s.  ``terminated`` is True on success or on a
    physics blow-up (``info["blowup"]``); ``truncated`` at the registration's
    ``max_episode_steps`` (50, 5 s at the default 10 Hz).  Also in ``info``:
    ``lifted``, ``held``, ``contacts_in_region`` (fraction of contacts),
    ``n_contacts``, ``parts`` (touched), ``pad_distance`` (m),
    ``lift_height`` (m), ``held_time`` (s).

    ## Arguments

    ``gym.make("affsim/GraspControl-v0", render_mode=None, predictor=None,
    **kwargs)``: the kwargs of :class:`affsim.envs.config.EnvConfig` (as
    ``affsim/Grasp-v0``; the touch_* ones are unused) plus those of
    :class:`ControlConfig`: ``scores``, ``control_hz``, ``max_translation``,
    ``max_rotation``, ``max_lead``, ``start_height``, ``start_jitter``,
    ``min_lift``, ``hold_time``, ``lift_target``, ``reach_scale`` and the reward
    weights.  All are JSON-serialisable except ``predictor``: an object with the
    :class:`affsim.envs.predictor.Predictor` methods, required by (and only allowed
    with) ``scores="predictor"``; an env made with one has a spec that does not
    serialise to JSON.  ``render_mode="rgb_array"`` renders the fixed view of
    the other envs (the region's parts in orange) with the hand where it is and
    the TCP target as a blue sphere; ``metadata["render_fps"]`` is
    ``1 / dt``.  ``reset(options=...)`` takes those of ``affsim/Grasp-v0``.

    ## Version History

    * v0: initial release.
    * v0, within the release: ``objects=`` (a library from ``affsim import``, a
      list of library or object folders, or LabeledObject instances; splits by
      object id, ``split="all"``) draws your own objects instead of the
      procedural ones; without it every seed gives the same episode as before
      (``info`` gains ``object_id``).
    * v1 (``affsim/GraspControl-v1``, the same class): ``min_region_points=20`` by
      default, so an episode whose asked region shows fewer than 20 points in
      the observation (a closed appliance asked "contain") is redrawn from the
      same generator, as the oracle benchmark draws them; ``info["redraws"]``
      counts the replaced draws (every id reports it; 0 on -v0, whose
      default keeps the raw distribution).  And ``squeeze=True``: the
      fingers action spans the actuators' target from the planner's squeeze
      (-1: closed past zero, pressing at the 40 N force limit) to fully open,
      where -v0's -1 commanded a zero gap and so squeezed only kp x half-width.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array"],
        "render_fps": 10,  # the default control_hz; each instance states its own
        # Multi-step episodes: Gymnasium's default autoreset (reset on the call after the end).
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }
    task = "grasp_control"
    config_task = "grasp"  # the grasp pairs, objects and splits of Grasp-v0
    action_dim = CONTROL_DIM

    def __init__(
        self, render_mode: str | None = None, predictor: Predictor | None = None, **kwargs: Any
    ) -> None:
        names = {f.name for f in fields(ControlConfig)}
        valid = sorted(names | {f.name for f in fields(EnvConfig)} - {"task"})
        unknown = sorted(set(kwargs) - set(valid))
        if unknown:
            raise TypeError(f"unknown affsim env kwargs {unknown}; valid: {', '.join(valid)}")
        self.control = ControlConfig(**{k: v for k, v in kwargs.items() if k in names})
        if (self.control.scores == "predictor") != (predictor is not None):
            raise ValueError(
                f'pass a predictor exactly when scores="predictor" (scores={self.control.scores!r}, predictor={predictor!r})'
            )
        if predictor is not None and not isinstance(predictor, Predictor):
            raise TypeError(
                f"{type(predictor).__name__} is not a Predictor: it needs predict(points, instruction) and predict_batch(points, instructions)"
            )
        self.predictor = predictor
        super().__init__(render_mode, **{k: v for k, v in kwargs.items() if k not in names})
        self._gripper: GripperSpec = self.scene_config.gripper
        timestep = self.scene_config.physics.timestep
        self.n_substeps = max(1, round(1.0 / (self.control.control_hz * timestep)))
        self.dt = self.n_substeps * timestep  # s of simulated time per step (the real one)
        self.metadata = {**type(self).metadata, "render_fps": 1.0 / self.dt}
        self.max_opening = float(self._gripper.max_opening)
        # Yaw 0 of the top-down hand; other yaws are this turned about its own z.
        self._q0 = mat_to_quat(pose_from_approach_yaw(np.zeros(3), DOWN, 0.0, 0.0).rotation)
        self._hold_steps = math.ceil(self.control.hold_time / self.dt - 1e-9)
        self._control: _Control | None = None

    # ----------------------------------------------------------------- spaces

    def _observation_space(self) -> spaces.Dict:
        base = super()._observation_space().spaces
        n = self.config.n_points
        d: dict[str, spaces.Space] = {"points": base.pop("points")}
        if self.control.scores != "none":
            d["scores"] = spaces.Box(0.0, 1.0, shape=(n,), dtype=np.float32)
        d["gripper_position"] = spaces.Box(-POINT_BOUND, POINT_BOUND, shape=(3,), dtype=np.float32)
        d["gripper_approach"] = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        d["gripper_closing_axis"] = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        opening = float(self.scene_config.gripper.max_opening)
        d["gripper_opening"] = spaces.Box(0.0, opening, shape=(1,), dtype=np.float32)
        d.update(base)  # instruction and the optional images / normals
        return spaces.Dict(d)

    # ------------------------------------------------------------------ reset

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Start an episode: Grasp-v0's draw, then the hand above the object, open.

        Args:
            seed: seeds ``self.np_random`` (None: continue its stream).
            options: as ``affsim/Grasp-v0`` (``category``, ``affordance``,
                ``object_index``, ``question``).
        """
        obs, info = super().reset(seed=seed, options=options)
        ep = self._episode
        assert ep is not None
        rng = self.np_random
        cfg, g = self.control, self._gripper
        scene = ep.entry.scene
        points = obs["points"]
        static = dict(obs)
        if cfg.scores == "gt":
            static["scores"] = info["gt_mask"].astype(np.float32)
        elif cfg.scores == "predictor":
            assert self.predictor is not None
            scores = self.predictor.predict(points, str(obs["instruction"]))
            static["scores"] = check_scores(scores, len(points))
        ws = ep.workspace
        jitter = rng.uniform(-cfg.start_jitter, cfg.start_jitter, size=2)
        yaw = float(rng.uniform(-np.pi, np.pi))
        start = np.array(
            [
                ws.centre[0] + jitter[0],
                ws.centre[1] + jitter[1],
                float(points[:, 2].max()) + cfg.start_height,
            ]
        )
        # The fingertips reach fingertip_z below the TCP: keep them 2 mm off the table.
        low = np.array([ws.low[0], ws.low[1], g.fingertip_z + 0.002])
        high = np.array([ws.high[0], ws.high[1], start[2] + cfg.lift_target])
        start = np.clip(start, low, high)
        opening = self.max_opening
        scene.reset_hand(start, hand_quat(self._q0, yaw), opening)
        mujoco.mj_forward(scene.model, scene.data)
        aff = ep.affordance
        entry = ep.entry
        region = entry.xyz[entry.labels[:, vocab.AFFORDANCE_INDEX[aff]]]
        self._control = _Control(
            target=start.copy(),
            yaw=yaw,
            opening=opening,
            low=low,
            high=high,
            rest_com_z=float(scene.object_frame.xipos[2]),
            region_tree=cKDTree(region) if len(region) else None,
            static=static,
        )
        info.update(dt=self.dt, start_position=start.copy(), start_yaw=yaw)
        return self._observe(), info

    def _observe(self) -> dict[str, Any]:
        c = self._control
        assert c is not None and self._episode is not None
        scene = self._episode.entry.scene
        hand = scene.hand_frame
        rot = hand.xmat.reshape(3, 3)
        gap = scene.finger_gap()
        obs = copy_obs(c.static)
        # nan_to_num: after a blow-up the state may hold NaN; the episode ends, the
        # observation still lies in its space.
        obs["gripper_position"] = _box(hand.xpos, POINT_BOUND)
        obs["gripper_approach"] = _box(rot[:, 2], 1.0)
        obs["gripper_closing_axis"] = _box(rot[:, 1], 1.0)
        obs["gripper_opening"] = np.clip(
            np.nan_to_num(np.array([gap]), nan=0.0), 0.0, self.max_opening
        ).astype(np.float32)
        return {k: obs[k] for k in self.observation_space.spaces}

    # ------------------------------------------------------------------- step

    def step(self, action: np.ndarray) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        """Move the targets by ``action``, simulate ``dt`` seconds, score the state."""
        c, ep = self._control, self._episode
        if c is None or ep is None or c.done:
            raise gym.error.ResetNeeded("call reset() before step() (and after an episode ends)")
        a = np.clip(check_action(action, self.action_space.shape), -1.0, 1.0)
        cfg = self.control
        scene = ep.entry.scene
        m, d = scene.model, scene.data
        hand = scene.hand_frame.xpos.copy()
        target = np.clip(c.target + cfg.max_translation * a[:3], c.low, c.high)
        lead = target - hand
        n = float(np.linalg.norm(lead))
        if n > cfg.max_lead:
            # Blocked by the object or the table, the hand lags its target and the weld
            # pushes ever harder; capping the lead caps that force.
            target = hand + lead * (cfg.max_lead / n)
        yaw = c.yaw + cfg.max_rotation * float(a[3])
        u_open = 0.5 * (float(a[4]) + 1.0)
        if cfg.squeeze:
            low = self.scene_config.dynamics.squeeze_target  # < 0: closed and pressing
            half = low + u_open * (self.max_opening / 2 - low)
            opening = max(0.0, 2.0 * half)  # the commanded gap (a squeeze commands none)
        else:
            opening = u_open * self.max_opening
            half = opening / 2
        scene.set_fingers(half)
        p0, y0 = c.target, c.yaw
        k = self.n_substeps
        for i in range(1, k + 1):
            u = i / k
            scene.set_hand_pose(p0 + u * (target - p0), hand_quat(self._q0, y0 + u * (yaw - y0)))
            mujoco.mj_step(m, d)
        # mj_step leaves positions and contacts of the state before its last integration;
        # recompute them for the state itself (as an unpickled scene has them), so that
        # what is observed and scored is the state, and a pickled copy steps bit for bit.
        mujoco.mj_forward(m, d)
        # Wrapped after interpolating, so a turn across +-pi is interpolated the short way.
        c.target, c.yaw, c.opening = target, float(np.angle(np.exp(1j * yaw))), opening
        blowup = scene.blowup()
        result, score = grasp_state(scene, ep.affordance, c.rest_com_z, cfg.min_lift)
        c.held_steps = c.held_steps + 1 if score.success and not blowup else 0
        success = c.held_steps >= max(1, self._hold_steps)
        terms, dist = self._terms(scene, ep.affordance, c, result, score, success)
        reward = (
            cfg.reach_weight * terms["reach"]
            + cfg.contact_weight * terms["contact_in_region"]
            + cfg.lift_weight * terms["lift"]
            + cfg.success_bonus * terms["success"]
        )
        terminated = bool(success or blowup)
        c.done = terminated
        info = self._episode_info()
        info.update(
            success=bool(success),
            terms=terms,
            lifted=result.lifted,
            held=result.held,
            contacts_in_region=float(score.contacts_in_region),
            n_contacts=len(result.contacts),
            parts=tuple(dict.fromkeys(cc.part_name for cc in result.contacts)),
            pad_distance=dist,
            lift_height=result.lift_height,
            held_time=c.held_steps * self.dt,
            blowup=blowup,
        )
        return self._observe(), float(reward), terminated, False, info

    def _terms(
        self,
        scene: Scene,
        affordance: str,
        c: _Control,
        result: GraspResult,
        score: GraspScore,
        success: bool,
    ) -> tuple[dict[str, float], float]:
        """The reward terms (each in [0, 1]) and the pads' mean distance to the region (m)."""
        cfg = self.control
        # The region sample is in the object frame: move the pads there rather than the
        # region to the world, so the tree is built once per episode.
        pads = scene.to_object(scene.data.geom_xpos[scene.pad_geoms])
        if c.region_tree is None or not np.all(np.isfinite(pads)):
            dist = math.inf
        else:
            dist = float(np.mean(c.region_tree.query(pads)[0]))
        fingers_in = {cc.finger for cc in result.contacts if affordance in cc.affordances}
        lift = result.lift_height / cfg.lift_target if score.all_contacts_in_region else 0.0
        terms = {
            "reach": float(1.0 - math.tanh(dist / cfg.reach_scale)) if math.isfinite(dist) else 0.0,
            "contact_in_region": len(fingers_in) / 2.0,
            "lift": float(np.clip(lift, 0.0, 1.0)) if math.isfinite(lift) else 0.0,
            "success": float(success),
        }
        return terms, dist

    # ----------------------------------------------------------------- render

    def _draw_action(self, scn: mujoco.MjvScene, ep) -> None:
        c = self._control
        if c is not None:
            size = max(0.003, 0.012 * ep.view_radius)
            draw.add_sphere(scn, c.target, size, draw.ACTION_RGBA)


def _box(v: np.ndarray, bound: float) -> np.ndarray:
    return np.clip(np.nan_to_num(np.asarray(v, dtype=np.float64), nan=0.0), -bound, bound).astype(
        np.float32
    )
