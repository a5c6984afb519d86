"""affsim/Grasp-v0: grasp and lift an object by the part that answers a question."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from affsim.envs import render as draw
from affsim.envs.action_modes import GraspActions
from affsim.envs.actions import decode_grasp
from affsim.envs.base import AffordanceEnv
from affsim.envs.episodes import Episode
from affsim.sim.grasp_pose import GraspPose
from affsim.sim.primitives import GraspConfig, grasp
from affsim.sim.scoring import score_grasp

GRASP_TERMS = ("lifted_and_held", "contacts_in_region", "all_contacts_in_region", "lifted", "held")


class GraspEnv(GraspActions, AffordanceEnv):
    """Grasp an object where a free-language question says, and lift it.

    ## Description

    Each episode places one liftable procedural object (Mug, Bottle, Knife,
    Scissors, Bowl, Vase, Bag, Hat, Earphone) at a random pose on a table, asks
    a question about it ("I'm thirsty, where do I hold this mug so I don't burn
    myself?") and shows it as a partial, fused point cloud.  The agent answers
    with one parallel-jaw grasp pose.  The simulated Franka-like hand moves to a
    pre-grasp 10 cm back along the approach, approaches, closes, lifts 10 cm and
    holds for 1 s (:func:`affsim.sim.primitives.grasp`, default ``GraspConfig``);
    the episode succeeds if the object is lifted and held with every finger
    contact inside the asked region.  Episodes are one step long.

    Episodes are drawn as in ``affsim/Touch-v0`` (uniform category, then
    affordance, object ``k`` of the split, question, pose, viewpoints), over the
    grasp pairs of :data:`affsim.envs.config.GRASP_PAIRS`; with ``objects=``
    over each object's grasp, wrap_grasp and lift regions
    (:mod:`affsim.envs.objects`).

    ## Observation

    As ``affsim/Touch-v0``: ``Dict(points Box(-10, 10, (n_points, 3), float32),
    instruction Text(256, printable))`` plus optional ``rgb``, ``depth``,
    ``normals``; ground truth (``gt_mask`` and the rest) only in the reset
    ``info``.

    ## Action

    ``Box(-1, 1, (8,), float32)``: ``[position (3), approach (3), yaw (1),
    width (1)]``.  ``position`` is the tool centre point (between the pads) in
    the episode's workspace (:class:`affsim.envs.actions.Workspace`); ``approach`` is
    the direction from the palm toward the object (normalised; zero: straight
    down); ``yaw`` in ``[-1, 1]`` turns the closing axis by ``pi * yaw`` about
    the approach from its reference (world x, or y when approaching along x);
    ``width`` in ``[-1, 1]`` maps to an opening of 0..10 cm.  Use
    :meth:`encode_action` (from a :class:`affsim.sim.grasp_pose.GraspPose`) and
    :meth:`decode_action`.

    ## Reward and Success

    ``reward = float(info["success"])``; ``terminated`` is always True.
    ``info["success"]``: lifted (centre of mass up >= 3 cm, off the table) and
    held (both fingers touching it at the end), with both fingers' contacts
    right after closing all on parts carrying the affordance
    (:func:`affsim.sim.scoring.score_grasp`).  Named terms in ``info["terms"]``:
    ``lifted_and_held``, ``contacts_in_region`` (fraction), ``all_contacts_in_region``,
    ``lifted``, ``held``.  Also in ``info``: ``parts`` (the parts the fingers
    touched), ``part`` (the first, "" if none), ``n_contacts``,
    ``distance_to_region`` (m: mean over contacts, 0 for a contact on a region
    part; from the tool centre point when nothing was touched), ``lift_height``,
    ``phase``, ``blowup``, ``position``, ``approach``, ``yaw``, ``width``.

    ## Arguments

    ``gym.make("affsim/Grasp-v0", render_mode=None, **kwargs)`` with the kwargs
    of :class:`affsim.envs.config.EnvConfig` (see ``affsim/Touch-v0``; the touch_*
    ones are unused).  ``render_mode="rgb_array"`` renders a fixed view of the
    scene (after ``step``, the hand and the object where the grasp left them)
    with the region's parts in orange, the commanded approach as a blue arrow
    and pad line, and each finger contact as a green (in the region) or red
    sphere.

    ## Version History

    * v0: initial release.
    * v0, within the release: ``objects=`` (a library from ``affsim import``, a
      list of library or object folders, or LabeledObject instances; splits by
      object id, ``split="all"``) draws your own objects instead of the
      procedural ones; without it every seed gives the same episode as before
      (``info`` gains ``object_id``).
    * v1 (``affsim/Grasp-v1``, the same class): ``min_region_points=20`` by
      default, so an episode whose asked region shows fewer than 20 points in
      the observation (a closed appliance asked "contain") is redrawn from the
      same generator, as the oracle benchmark draws them; ``info["redraws"]``
      counts the replaced draws (every id reports it; 0 on -v0, whose
      default keeps the raw distribution).
    """

    task = "grasp"

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        super().__init__(render_mode, **kwargs)
        self.grasp_config = GraspConfig()

    def _execute(self, action: np.ndarray, ep: Episode) -> dict[str, Any]:
        pose = decode_grasp(action, ep.workspace, self.max_opening)
        scene = ep.entry.scene
        res = grasp(scene, pose, self.grasp_config)
        sc = score_grasp(res, ep.affordance)
        contacts = res.contacts
        positions = np.array([c.position for c in contacts], dtype=np.float64).reshape(-1, 3)
        if len(contacts):
            in_region = np.array([ep.affordance in c.affordances for c in contacts])
            # every contact on the region: no distance to measure (nor its sample to draw)
            d = np.zeros(len(contacts))
            if not in_region.all():
                d[~in_region] = self._distance_to_region(ep, positions[~in_region])
            dist = float(d.mean())
        else:
            dist = float(self._distance_to_region(ep, pose.position[None])[0])
        # Drawn where the fingers touch at the end (the object has been lifted since closing).
        shown = res.final_contacts or contacts
        ep.overlay = {
            "pose": pose,
            "contacts": np.array([c.position for c in shown], dtype=np.float64).reshape(-1, 3),
            "in_region": [ep.affordance in c.affordances for c in shown],
        }
        parts = tuple(dict.fromkeys(c.part_name for c in contacts))
        return {
            "success": bool(sc.success),
            "terms": {
                "lifted_and_held": bool(sc.lifted_and_held),
                "contacts_in_region": float(sc.contacts_in_region),
                "all_contacts_in_region": bool(sc.all_contacts_in_region),
                "lifted": bool(res.lifted),
                "held": bool(res.held),
            },
            "parts": parts,
            "part": parts[0] if parts else "",
            "n_contacts": len(contacts),
            "distance_to_region": dist,
            "lift_height": float(res.lift_height),
            "phase": res.phase,
            "blowup": res.blowup,
            "position": np.asarray(pose.position, dtype=np.float64).copy(),
            "approach": np.asarray(pose.approach, dtype=np.float64).copy(),
            "yaw": float(np.pi * action[6]),
            "width": float(pose.width),
        }

    def _draw_action(self, scn: mujoco.MjvScene, ep: Episode) -> None:
        o = ep.overlay
        if not o:
            return
        pose: GraspPose = o["pose"]
        size = max(0.003, 0.015 * ep.view_radius)
        tcp, z, y = pose.position, pose.approach, pose.closing_axis
        pre = tcp - self.grasp_config.pregrasp_distance * z
        draw.add_segment(scn, pre, tcp, 0.5 * size, draw.ACTION_RGBA, arrow=True)
        half = 0.5 * pose.width * y
        draw.add_segment(scn, tcp - half, tcp + half, 0.4 * size, draw.ACTION_RGBA)
        for p, ok in zip(o["contacts"], o["in_region"], strict=True):
            draw.add_sphere(scn, p, size, draw.HIT_RGBA if ok else draw.MISS_RGBA)
