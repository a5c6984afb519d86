"""affsim/Touch-v0: touch the part of an object that answers a question."""

from __future__ import annotations

from typing import Any

import numpy as np

from affsim.envs.action_modes import StrokeActions
from affsim.envs.actions import decode_touch
from affsim.envs.base import AffordanceEnv
from affsim.envs.episodes import Episode
from affsim.sim.primitives import touch
from affsim.sim.scoring import score_touch

TOUCH_TERMS = ("in_region", "hit_object", "hit_table", "start_clear")


class TouchEnv(StrokeActions, AffordanceEnv):
    """Touch the region of an object that a free-language question asks for.

    ## Description

    Each episode places one procedural object (a mug, a knife, a door ...), or
    one of ``objects=`` (a library of your own meshes, ``affsim import``), at a
    random pose on a table, asks a question about it ("Where would you press to
    switch this on?") and shows the object as a partial, fused point cloud from
    ``n_cameras`` depth cameras.  The agent answers with one straight probe
    stroke.  A 4 mm sphere-tipped probe sweeps along the stroke until its first
    contact; the episode succeeds if that contact lies on a part carrying the
    asked affordance.  Episodes are one step long.

    Episodes draw, with ``env.np_random``: a category uniformly from the
    configured ones, then one of its configured affordances uniformly, an object
    ``k`` of the split (seed ``SPLIT_OFFSETS[split] + k``, see
    :mod:`affsim.envs.config`), a question from the instruction split and style, the
    object's position in ``[-placement_range, placement_range]^2`` and yaw, and
    the camera viewpoints.  With ``objects=``: a category, then object ``k``
    of its objects in the split, then one of that object's affordances.

    ## Observation

    ``Dict``:

    * ``points``: ``Box(-10, 10, (n_points, 3), float32)``, world frame (metres,
      z up, the table top is z = 0).
    * ``instruction``: ``Text(max_length=256, charset=string.printable)``.
    * optional (kwargs): ``rgb`` ``(H, W, 3) uint8`` and ``depth`` ``(H, W)
      float32`` from the first sensor camera, ``normals`` ``(n_points, 3)``.

    Ground truth is never in the observation: ``reset`` returns it in ``info``
    (``gt_mask`` (N,) bool: the points on the asked region; ``part_ids``,
    ``part_names``, ``region_parts``, ``category``, ``affordance``,
    ``question``, ``object_seed``), along with sensor extrinsics
    (``camera_positions`` (K, 3)) and the episode's workspace.

    ## Action

    ``Box(-1, 1, (6,), float32)``: ``[point (3), direction (3)]``.  ``point`` is
    where the stroke aims, in the episode's workspace (the observed cloud's
    bounding box grown by 25% plus 3 cm per side, :class:`affsim.envs.actions.Workspace`);
    ``direction`` points into the surface and is normalised (zero: straight
    down).  The probe starts ``touch_standoff`` before the point and sweeps at
    most ``touch_standoff + touch_reach`` (each in (0, 0.5] m).  Use
    :meth:`encode_action` and :meth:`decode_action` to convert from and to
    world coordinates.

    ## Reward and Success

    ``reward = float(info["success"])``; ``terminated`` is always True.
    ``info["success"]``: the first probe contact is on a part carrying the
    affordance and the stroke did not start inside geometry.  The probe stops
    at the table (``hit_table``); a stroke that starts below the table top,
    with the tip inside the object, or in a cavity the object closes on every
    side (a shut refrigerator) fails with ``start_clear`` False and
    ``info["start_blocked"]`` naming why (``below_table``, ``inside_object``,
    ``enclosed``; "" for a clear start).  Named terms in
    ``info["terms"]``: ``in_region``, ``hit_object``, ``hit_table``,
    ``start_clear``.  Also in ``info``: ``part`` (the part touched, "" if
    none), ``contact_position`` (3,) (where the probe tip stopped: the first
    contact, else the end of the sweep), ``distance_to_region`` (m,
    0 on a region part; from the contact, or from the aimed point if nothing
    was touched, to a fixed surface sample of the region), ``travel``,
    ``aimed_point``, ``direction``, ``blowup``, ``start_blocked``.

    ## Arguments

    ``gym.make("affsim/Touch-v0", render_mode=None, **kwargs)``; every kwarg is
    JSON-serialisable and documented in :class:`affsim.envs.config.EnvConfig`:
    ``objects`` (your own objects, :mod:`affsim.envs.objects`; instances are
    Python-only, not JSON), ``categories``, ``affordances``, ``split`` (train/val/test objects),
    ``objects_per_split``, ``instruction_split`` (train, closed, paraphrase,
    open), ``style`` (template, reasoning, both), ``n_points``, ``n_cameras``,
    ``camera_width``/``camera_height``, ``elevation``, ``depth_noise``,
    ``dropout``, ``sampler``, ``placement_range``, ``observe_rgb``,
    ``observe_depth``, ``observe_normals``, ``touch_standoff``,
    ``touch_reach``, ``max_cached_scenes``, ``render_width``/``render_height``.
    ``render_mode="rgb_array"`` renders a fixed view with the region's parts
    in orange, the stroke as a blue arrow and the contact as a green (in the
    region) or red sphere.  ``reset(options=...)`` may fix ``category``,
    ``affordance``, ``object_index`` or ``question``.

    ## Version History

    * v0: initial release.  Fixed within v0 (a validity bug, issue 23): the
      probe passed through the table, so strokes from under it could reach an
      object's underside and ``hit_table`` was never true; strokes starting in
      a shut cavity counted.
    * v0, within the release: ``objects=`` (a library from ``affsim import``, a
      list of library or object folders, or LabeledObject instances; splits by
      object id, ``split="all"``) draws your own objects instead of the
      procedural ones; without it every seed gives the same episode as before
      (``info`` gains ``object_id``).
    * v1 (``affsim/Touch-v1``, the same class): ``min_region_points=20`` by
      default, so an episode whose asked region shows fewer than 20 points in
      the observation (a closed appliance asked "contain") is redrawn from the
      same generator, as the oracle benchmark draws them; ``info["redraws"]``
      counts the replaced draws (every id reports it; 0 on -v0, whose
      default keeps the raw distribution).
    """

    task = "touch"

    def _execute(self, action: np.ndarray, ep: Episode) -> dict[str, Any]:
        cfg = self.config
        point, direction = decode_touch(action, ep.workspace)
        start = point - cfg.touch_standoff * direction
        res = touch(
            ep.entry.scene, start, direction, max_distance=cfg.touch_standoff + cfg.touch_reach
        )
        # A stroke from below the table, inside the object or shut in its cavity.
        start_clear = not res.start_blocked
        in_region = score_touch(res, ep.affordance)
        success = bool(in_region and start_clear)
        # Where the probe tip stopped: at the first contact, else at the end of the sweep.
        tip = start + float(res.distance) * direction
        if res.contact is not None:
            contact = np.asarray(res.contact.position, dtype=np.float64).copy()
            dist = 0.0 if in_region else float(self._distance_to_region(ep, contact[None])[0])
        else:
            contact = None
            dist = float(self._distance_to_region(ep, point[None])[0])
        ep.overlay = {"start": start, "point": point, "contact": contact, "success": success}
        return {
            "success": success,
            "terms": {
                "in_region": bool(in_region),
                "hit_object": bool(res.hit),
                "hit_table": bool(res.hit_table),
                "start_clear": bool(start_clear),
            },
            "part": res.contact.part_name if res.contact is not None else "",
            "contact_position": contact if contact is not None else tip,
            "distance_to_region": dist,
            "travel": float(res.distance),
            "aimed_point": point.copy(),
            "direction": direction.copy(),
            "blowup": res.blowup,
            "start_blocked": res.start_blocked,
        }
