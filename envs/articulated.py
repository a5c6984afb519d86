"""affsim/Open-v0 and affsim/Push-v0: move a part of an articulated object where a question says.

Both are one-step envs on scenes that simulate the object's joints
(``SceneConfig(articulated=True)``: each moving part a link on its hinge or
slide, appliances' bases fixed where they stand).  What the asked region's
parts are on decides which joints count (:func:`region_joints`); an episode
succeeds if one of them moved far enough (:func:`affsim.sim.scoring.required_motion`)
and the first contact was on the region.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from affsim.envs import render as draw
from affsim.envs.action_modes import GraspActions, StrokeActions
from affsim.envs.actions import decode_grasp, decode_touch
from affsim.envs.base import AffordanceEnv
from affsim.envs.episodes import Episode
from affsim.objects.joints import Joint
from affsim.objects.labeled import LabeledObject
from affsim.sim.articulated import PullConfig, PushConfig, pull, push
from affsim.sim.grasp_pose import GraspPose
from affsim.sim.links import joint_values, set_joint_values, sim_joint_name
from affsim.sim.scene import Contact, Scene, SceneConfig
from affsim.sim.scoring import OPEN_MOTION, PUSH_MOTION, joint_motion, required_motion

OPEN_TERMS = ("moved_enough", "first_contact_in_region", "held")
PUSH_TERMS = ("moved_enough", "first_contact_in_region", "hit_object", "start_clear")
# Push-v0 starts the asked part ajar, this share of the way through its range
# (drawn uniformly), so that a push on either face moves it.
AJAR = (0.25, 0.6)


def region_joints(obj: LabeledObject, affordance: str) -> tuple[Joint, ...]:
    """The joints whose link carries a part with ``affordance`` (the joints an episode scores)."""
    carrying = {p.name for p in obj.parts if affordance in p.affordances}
    return tuple(j for j in obj.joints if carrying & set(j.parts))


def has_handle(joint: Joint) -> bool:
    """Whether a part named as a handle moves with ``joint``'s link (there is something to pull)."""
    return any("handle" in p for p in joint.parts)


def pull_side_mask(scene: Scene, cloud, gt_mask: np.ndarray, affordance: str) -> np.ndarray:
    """(N,) the region's points that stand toward where their link opens (ground truth).

    A point ``p`` of a link is on its pull side when ``(p - c) . v(p) > 0``, with
    ``c`` the link's centre of mass and ``v(p)`` the velocity of ``p`` as the
    joint opens: a door's handle on the face it swings toward, a drawer's
    front.  Only the oracle reads it (a door has handles on both faces, and
    only one of them opens it by a pull); a model-guided policy never does.
    """
    d = scene.data
    out = np.zeros(len(gt_mask), dtype=bool)
    names = scene.obj.part_names
    pts = np.asarray(cloud.points, dtype=np.float64)
    for j in region_joints(scene.obj, affordance):
        on = np.isin(cloud.part_ids, [names.index(p) for p in j.parts]) & gt_mask
        if not on.any():
            continue
        view = d.joint(sim_joint_name(j.name))
        axis, origin = view.xaxis.copy(), view.xanchor.copy()
        com = d.body(f"object/link/{j.name}").xipos.copy()
        v = np.cross(axis, pts[on] - origin) if j.kind == "hinge" else np.broadcast_to(axis, (int(on.sum()), 3))
        out[np.flatnonzero(on)] = np.einsum("ij,ij->i", pts[on] - com, v) > 0
    return out


def _moving_info(ep: Episode, before: dict[str, float], after: dict[str, float], table, opening_only: bool):
    """(moved_enough, the step info's joint entries)."""
    joints = region_joints(ep.entry.scene.obj, ep.affordance)
    name, moved = joint_motion(before, after, tuple(j.name for j in joints), opening_only=opening_only)
    joint = next((j for j in joints if j.name == name), None)
    need = required_motion(joint.kind, joint.range, table) if joint is not None else np.inf
    info = {
        "joint": name,
        "joint_kind": joint.kind if joint is not None else "",
        "joint_start": float(before.get(name, 0.0)),
        "joint_end": float(after.get(name, 0.0)),
        "joint_motion": float(moved),
        "required_motion": float(need),
        "joint_values": dict(after),
    }
    return bool(moved >= need), info


def _contact_info(c: Contact | None, affordance: str, instead: np.ndarray) -> tuple[bool, str, np.ndarray, bool]:
    """(in the region, the part's name, where: the contact, else ``instead``, whether touched)."""
    if c is None:
        return False, "", np.asarray(instead, dtype=np.float64).copy(), False
    return affordance in c.affordances, c.part_name, np.asarray(c.position, dtype=np.float64).copy(), True


class _ArticulatedEnv(AffordanceEnv):
    """What Open-v0 and Push-v0 share: articulated scenes, the region's joints in the reset info."""

    def _scene_config(self) -> SceneConfig:
        return SceneConfig(articulated=True)

    def _start_values(self, obj: LabeledObject, affordance: str, rng: np.random.Generator) -> dict[str, float]:
        return {j.name: j.rest for j in obj.joints}

    def _pose_joints(self, scene: Scene, affordance: str, rng: np.random.Generator) -> None:
        set_joint_values(scene, self._start_values(scene.obj, affordance, rng))

    def _episode_info(self) -> dict[str, Any]:
        info = super()._episode_info()
        ep = self._episode
        assert ep is not None
        info["region_joints"] = tuple(j.name for j in region_joints(ep.entry.scene.obj, ep.affordance))
        return info

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = super().reset(seed=seed, options=options)
        info["joint_values"] = joint_values(self.scene)
        return obs, info


class OpenEnv(GraspActions, _ArticulatedEnv):
    """Open (or pull) the moving part of an object by the region a free-language question names.

    ## Description

    Each episode places one articulated procedural object (a dishwasher, a
    door in its frame, a microwave, a refrigerator, a cabinet) with every
    joint shut, asks a question about opening it ("How would you open this
    microwave?") and shows it as a fused partial point cloud.  The agent
    answers with one parallel-jaw grasp pose, as in ``affsim/Grasp-v0``.  The
    hand moves to a pre-grasp 10 cm back along the approach, approaches,
    closes, and then pulls compliantly (:func:`affsim.sim.articulated.pull`):
    let go of its position servo, it is driven by a bounded 40 N force along
    the direction it has actually moved, at first straight back out along
    the approach, so that it follows the door's arc or the drawer's slide; a
    part that does not come is pushed instead.  Episodes are one step long.

    Episodes are drawn as in ``affsim/Touch-v0`` over the pairs of
    :data:`affsim.envs.config.OPEN_PAIRS`, and, as the -v1 ids do, redrawn while
    the asked region shows fewer than ``min_region_points`` (20) points.  Only
    a part with a handle on it is asked (:func:`has_handle`): a microwave whose
    door a push button opens (a third of them) is redrawn, as
    ``info["redraws"]`` counts.

    ## Observation

    As ``affsim/Touch-v0``.  The reset ``info`` adds ``region_joints`` (the
    joints whose moving part carries the asked region), ``joint_values``
    ({joint: value}, radians or metres; all shut, 0) and ``gt_pull_mask``
    (the region's points on the side their part opens toward: a door's
    handle on the face it swings to; ground truth, for the oracle,
    :func:`pull_side_mask`).

    ## Action

    ``Box(-1, 1, (8,), float32)``: a grasp, as ``affsim/Grasp-v0``
    (:meth:`encode_action` from a :class:`affsim.sim.grasp_pose.GraspPose`).

    ## Reward and Success

    ``reward = float(info["success"])``; ``terminated`` is always True.
    ``info["success"]``: one of the region's joints opened by at least 30
    degrees (a hinge) or 15 cm (a slide), or half its range if that is less,
    and the hand's first contact with the object was on a part carrying the
    affordance.  Named terms in ``info["terms"]``: ``moved_enough``,
    ``first_contact_in_region``, ``held`` (both fingers on the object after
    closing).  Also in ``info``: ``joint`` (the region joint that opened
    most), ``joint_kind``, ``joint_start``, ``joint_end``, ``joint_motion``,
    ``required_motion``, ``joint_values`` (every joint at the end), ``part``
    (first touched), ``contact_position`` (where, else the TCP),
    ``distance_to_region`` (m from there to the region; 0 on it), ``parts`` (touched after
    closing), ``travel`` (the hand's pulling path, m), ``stop`` (why the pull
    ended: distance, stalled, lost, time, not_held, start_blocked, blowup),
    ``pushed`` (the part did not come and was pushed), ``approach_blocked``,
    ``blowup``.

    ## Arguments

    ``gym.make("affsim/Open-v0", render_mode=None, **kwargs)`` with the
    kwargs of :class:`affsim.envs.config.EnvConfig` (see ``affsim/Touch-v0``).
    ``render_mode="rgb_array"`` renders the scene after the step: the door
    where the pull left it, the region in orange, the approach as a blue
    arrow and the first contact as a green (in the region) or red sphere.

    ## Version History

    * v0: initial release.
    """

    task = "open"

    def _accept(self, obj: LabeledObject, affordance: str) -> bool:
        """the asked part has no handle to pull (a microwave door that a push button opens)"""
        return any(has_handle(j) for j in region_joints(obj, affordance))

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = super().reset(seed=seed, options=options)
        info["gt_pull_mask"] = pull_side_mask(self.scene, self._episode.cloud, info["gt_mask"], self._episode.affordance)
        return obs, info

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        super().__init__(render_mode, **kwargs)
        self.pull_config = PullConfig()

    def _execute(self, action: np.ndarray, ep: Episode) -> dict[str, Any]:
        pose = decode_grasp(action, ep.workspace, self.max_opening)
        res = pull(ep.entry.scene, pose, self.pull_config)
        moved, joint_info = _moving_info(ep, res.joints_before, res.joints_after, OPEN_MOTION, True)
        # Where the hand first touched the object, else the grasp's TCP.
        in_region, part, where, touched = _contact_info(res.first_contact, ep.affordance, pose.position)
        ep.overlay = {"pose": pose, "contact": where if touched else None, "success": bool(moved and in_region)}
        return {
            "success": bool(moved and in_region),
            "terms": {"moved_enough": moved, "first_contact_in_region": bool(in_region), "held": bool(res.held)},
            "part": part,
            "contact_position": where,
            "distance_to_region": 0.0 if in_region else float(self._distance_to_region(ep, where[None])[0]),
            "parts": tuple(dict.fromkeys(c.part_name for c in res.contacts)),
            **joint_info,
            "travel": float(res.travel),
            "stop": res.stop,
            "pushed": bool(res.pushed),
            "approach_blocked": bool(res.approach_blocked),
            "blowup": res.blowup,
        }

    def _draw_action(self, scn: mujoco.MjvScene, ep: Episode) -> None:
        o = ep.overlay
        if not o:
            return
        pose: GraspPose = o["pose"]
        size = max(0.003, 0.015 * ep.view_radius)
        pre = pose.position - self.pull_config.grasp.pregrasp_distance * pose.approach
        draw.add_segment(scn, pre, pose.position, 0.5 * size, draw.ACTION_RGBA, arrow=True)
        if o["contact"] is not None:
            draw.add_sphere(scn, o["contact"], size, draw.HIT_RGBA if o["success"] else draw.MISS_RGBA)


class PushEnv(StrokeActions, _ArticulatedEnv):
    """Push the part of an object that a free-language question names, and move it.

    ## Description

    Each episode places a door standing in its frame with its leaf ajar (25
    to 60% of the way open, drawn), asks where to push it, and shows it as a
    fused partial point cloud.  The agent answers with one probe stroke, as
    in ``affsim/Touch-v0``.  The probe sweeps to its first contact (the same
    start checks as a touch), then drives on along the stroke for 20 cm at
    0.2 m/s (reached over 0.5 s), stopping early where the force on it passes 80 N
    (:func:`affsim.sim.articulated.push`).  Episodes are one step long.

    Episodes are drawn as in ``affsim/Touch-v0`` over the pairs of
    :data:`affsim.envs.config.PUSH_PAIRS` (redrawn while the asked region shows
    fewer than ``min_region_points`` points, 20 by default).

    ## Observation

    As ``affsim/Open-v0`` (``region_joints`` and ``joint_values`` in the reset info).

    ## Action

    ``Box(-1, 1, (6,), float32)``: ``[point (3), direction (3)]``, a stroke as
    in ``affsim/Touch-v0`` (:meth:`encode_action`).

    ## Reward and Success

    ``reward = float(info["success"])``; ``terminated`` is always True.
    ``info["success"]``: one of the region's joints moved (either way) by at
    least 10 degrees or 5 cm, or half its range if that is less, the probe's
    first contact was on a part carrying the affordance and the stroke started
    clear.  Named terms: ``moved_enough``, ``first_contact_in_region``,
    ``hit_object``, ``start_clear``.  Also in ``info``: the joint entries of
    ``affsim/Open-v0``, ``part``, ``contact_position`` (else where the sweep
    ended), ``distance_to_region``, ``travel`` (how far
    the probe was driven past the contact), ``stop`` (distance, force,
    no_contact, blowup), ``start_blocked``, ``blowup``.

    ## Arguments

    As ``affsim/Open-v0``, plus ``touch_standoff`` and ``touch_reach`` (the
    stroke's start and sweep, as ``affsim/Touch-v0``).

    ## Version History

    * v0: initial release.
    """

    task = "push"

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        super().__init__(render_mode, **kwargs)
        self.push_config = PushConfig()

    def _start_values(self, obj: LabeledObject, affordance: str, rng: np.random.Generator) -> dict[str, float]:
        values = {j.name: j.rest for j in obj.joints}
        u = float(rng.uniform(*AJAR))
        for j in region_joints(obj, affordance):
            lo, hi = j.range
            values[j.name] = lo + u * (hi - lo)
        return values

    def _execute(self, action: np.ndarray, ep: Episode) -> dict[str, Any]:
        cfg = self.config
        point, direction = decode_touch(action, ep.workspace)
        start = point - cfg.touch_standoff * direction
        res = push(
            ep.entry.scene,
            start,
            direction,
            max_distance=cfg.touch_standoff + cfg.touch_reach,
            cfg=self.push_config,
        )
        moved, joint_info = _moving_info(ep, res.joints_before, res.joints_after, PUSH_MOTION, False)
        contact = res.touch.contact if res.touch.hit else None
        # Where the probe first touched, else where its sweep ended (as Touch-v0).
        tip = start + float(res.touch.distance) * direction
        in_region, part, where, touched = _contact_info(contact, ep.affordance, tip)
        start_clear = not res.touch.start_blocked
        success = bool(moved and in_region and start_clear)
        ep.overlay = {"start": start, "point": point, "contact": where if touched else None, "success": success}
        return {
            "success": success,
            "terms": {
                "moved_enough": moved,
                "first_contact_in_region": bool(in_region),
                "hit_object": bool(res.touch.hit),
                "start_clear": bool(start_clear),
            },
            "part": part,
            "contact_position": where,
            "distance_to_region": 0.0 if in_region else float(self._distance_to_region(ep, where[None])[0]),
            **joint_info,
            "travel": float(res.travel),
            "stop": res.stop,
            "start_blocked": res.touch.start_blocked,
            "blowup": res.blowup,
        }
