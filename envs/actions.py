"""Normalised action codecs of the affsim environments (pure numpy).

Both environments take a ``Box(-1, 1)`` action.  Positions are normalised to
the episode's *workspace*: an axis-aligned box around the observed point
cloud, computed from the observation alone (:meth:`Workspace.from_points`),
so a policy can encode an action from what it sees.

* Touch (6,): ``[point (3), direction (3)]``: the aimed point in workspace
  coordinates and the stroke direction (into the surface; normalised on
  decoding, a zero vector means straight down).
* Grasp (8,): ``[position (3), approach (3), yaw (1), width (1)]``: the tool
  centre point in workspace coordinates, the approach direction (normalised
  on decoding, zero means straight down), the yaw of the closing axis about
  the approach (-1..1 -> -pi..pi, see :func:`affsim.sim.grasp_pose.pose_from_approach_yaw`)
  and the opening (-1..1 -> 0..max_opening).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from affsim.sim.grasp_pose import GraspPose, pose_from_approach_yaw, yaw_of

TOUCH_DIM = 6
GRASP_DIM = 8
WORKSPACE_SCALE = 1.25  # the workspace is the cloud's bounding box grown by this factor ...
WORKSPACE_MARGIN = 0.03  # ... plus this many metres on every side
DOWN = np.array([0.0, 0.0, -1.0])


@dataclass(frozen=True, eq=False)
class Workspace:
    """An axis-aligned box in the world frame that normalised positions map to.

    Attributes:
        centre: (3,) metres.
        half_extent: (3,) metres, all positive.
    """

    centre: np.ndarray
    half_extent: np.ndarray

    @classmethod
    def from_points(cls, points: np.ndarray) -> Workspace:
        """The workspace of an observed cloud (N, 3): its bounding box, grown."""
        p = np.asarray(points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0:
            raise ValueError(f"points must be (N, 3) with N > 0, got shape {p.shape}")
        lo, hi = p.min(axis=0), p.max(axis=0)
        half = 0.5 * (hi - lo) * WORKSPACE_SCALE + WORKSPACE_MARGIN
        return cls(0.5 * (lo + hi), half)

    @property
    def low(self) -> np.ndarray:
        return self.centre - self.half_extent

    @property
    def high(self) -> np.ndarray:
        return self.centre + self.half_extent

    def to_world(self, u: np.ndarray) -> np.ndarray:
        """Normalised (..., 3) in [-1, 1] -> world (..., 3)."""
        return self.centre + np.asarray(u, dtype=np.float64) * self.half_extent

    def to_normalised(self, p: np.ndarray) -> np.ndarray:
        """World (..., 3) -> normalised (..., 3); 1 is the workspace's face (not clipped)."""
        return (np.asarray(p, dtype=np.float64) - self.centre) / self.half_extent


def unit(v: np.ndarray, default: np.ndarray = DOWN) -> np.ndarray:
    """``v`` normalised, or ``default`` for a (near) zero or non-finite vector."""
    v = np.asarray(v, dtype=np.float64)
    n = float(np.linalg.norm(v))
    if not np.isfinite(n) or n < 1e-6:
        return np.asarray(default, dtype=np.float64).copy()
    return v / n


def check_action(action: object, shape: tuple[int, ...]) -> np.ndarray:
    """``action`` as a float64 array of exactly ``shape`` with finite values (not clipped).

    Exactly: a (2, 3) array holds 6 values but is not a (6,) action, and
    reshaping it would hide a caller's batching or layout mistake.
    """
    shape = tuple(shape)
    n = int(np.prod(shape))
    accepted = f"exactly the action space's shape {shape} ({n} values)"
    try:
        raw = np.asarray(action)
    except (TypeError, ValueError):
        raise TypeError(f"action must be numbers with {accepted}, got {action!r}") from None
    # Checked before the cast: asarray(complex, float64) drops the imaginary
    # part with only a warning.
    if np.iscomplexobj(raw):
        raise TypeError(
            f"action must be real numbers, not complex, with {accepted}, got {action!r}"
        )
    try:
        a = raw.astype(np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"action must be numbers with {accepted}, got {action!r}") from None
    if a.shape != shape:
        raise ValueError(f"action must have {accepted}, got shape {a.shape}: {action!r}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"action must be finite values in [-1, 1], got {a}")
    return a


def _check(action: np.ndarray, dim: int) -> np.ndarray:
    return np.clip(check_action(action, (dim,)), -1.0, 1.0)


def encode_touch(point: np.ndarray, direction: np.ndarray, workspace: Workspace) -> np.ndarray:
    """(6,) float32 action for a touch aimed at ``point`` (3,) along ``direction`` (3,).

    A point outside the workspace is clipped to its face.
    """
    u = np.clip(workspace.to_normalised(point), -1.0, 1.0)
    return np.concatenate([u, unit(direction)]).astype(np.float32)


def decode_touch(action: np.ndarray, workspace: Workspace) -> tuple[np.ndarray, np.ndarray]:
    """(aimed point (3,), unit direction (3,)) of a touch action (clipped to [-1, 1])."""
    a = _check(action, TOUCH_DIM)
    return workspace.to_world(a[:3]), unit(a[3:6])


def encode_grasp(pose: GraspPose, workspace: Workspace, max_opening: float) -> np.ndarray:
    """(8,) float32 action for a grasp pose (position, rotation, width)."""
    u = np.clip(workspace.to_normalised(pose.position), -1.0, 1.0)
    yaw = yaw_of(np.asarray(pose.rotation, dtype=np.float64)) / np.pi
    width = 2.0 * float(np.clip(pose.width / max_opening, 0.0, 1.0)) - 1.0
    return np.concatenate([u, pose.approach, [yaw, width]]).astype(np.float32)


def decode_grasp(action: np.ndarray, workspace: Workspace, max_opening: float) -> GraspPose:
    """The GraspPose of a grasp action (clipped to [-1, 1])."""
    a = _check(action, GRASP_DIM)
    width = 0.5 * (a[7] + 1.0) * max_opening
    return pose_from_approach_yaw(workspace.to_world(a[:3]), unit(a[3:6]), np.pi * a[6], width)
