"""The two actions of the one-step envs, shared by the envs that take them.

A grasp pose (``affsim/Grasp-v0``, ``affsim/Open-v0``: grasp, then lift or
pull) or a probe stroke (``affsim/Touch-v0``, ``affsim/Push-v0``: touch, or
push on).  Each mixin gives an :class:`affsim.envs.base.AffordanceEnv`
subclass its ``action_dim`` and the world-frame ``encode_action`` /
``decode_action`` of :mod:`affsim.envs.actions`; the stroke also draws
itself in ``render``.
"""

from __future__ import annotations

from typing import ClassVar

import mujoco
import numpy as np

from affsim.envs import render as draw
from affsim.envs.actions import (
    GRASP_DIM,
    TOUCH_DIM,
    decode_grasp,
    decode_touch,
    encode_grasp,
    encode_touch,
)
from affsim.envs.episodes import Episode
from affsim.sim.grasp_pose import GraspPose

__all__ = ["GraspActions", "StrokeActions"]


class GraspActions:
    """``Box(-1, 1, (8,))`` grasp poses (:func:`affsim.envs.actions.encode_grasp`)."""

    action_dim: ClassVar[int] = GRASP_DIM

    @property
    def max_opening(self) -> float:
        return float(self.scene_config.gripper.max_opening)

    def encode_action(self, pose: GraspPose) -> np.ndarray:
        """(8,) float32 action for a world-frame grasp pose."""
        return encode_grasp(pose, self.workspace, self.max_opening)

    def decode_action(self, action: np.ndarray) -> GraspPose:
        """The world-frame GraspPose of an action."""
        return decode_grasp(action, self.workspace, self.max_opening)


class StrokeActions:
    """``Box(-1, 1, (6,))`` probe strokes (:func:`affsim.envs.actions.encode_touch`).

    ``render`` draws the last stroke as a blue arrow and its first contact as
    a green (success) or red sphere, from the episode's overlay
    (``start``, ``point``, ``contact`` or None, ``success``).
    """

    action_dim: ClassVar[int] = TOUCH_DIM

    def encode_action(self, point: np.ndarray, direction: np.ndarray) -> np.ndarray:
        """(6,) float32 action aiming at world ``point`` (3,) along ``direction`` (3,)."""
        return encode_touch(point, direction, self.workspace)

    def decode_action(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(aimed point (3,), unit direction (3,)) in the world frame."""
        return decode_touch(action, self.workspace)

    def _draw_action(self, scn: mujoco.MjvScene, ep: Episode) -> None:
        o = ep.overlay
        if not o:
            return
        size = max(0.004, 0.02 * ep.view_radius)
        draw.add_segment(scn, o["start"], o["point"], 0.5 * size, draw.ACTION_RGBA, arrow=True)
        if o["contact"] is not None:
            draw.add_sphere(scn, o["contact"], size, draw.HIT_RGBA if o["success"] else draw.MISS_RGBA)
