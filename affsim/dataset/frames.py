"""Up-axis frames of point clouds: the rotations between a file's up axis and affsim's +z.

3D AffordanceNet's clouds are centred, in the unit sphere and **y up**
(ShapeNet's orientation); affsim's are z up.  The rotations
(:func:`up_rotation`, proper: det +1) only permute and negate coordinates, so
:func:`to_z_up` and :func:`from_z_up` are exact inverses; they are the ones
:class:`affsim.model.predictor.AffordancePredictor` applies to its input clouds.
"""

from __future__ import annotations

import numpy as np

__all__ = ["FILE_UP_AXIS", "UP_AXES", "check_up_axis", "from_z_up", "to_z_up", "up_rotation"]

UP_AXES: tuple[str, ...] = ("z", "y", "x")  # a cloud's up axis, rotated onto +z
FILE_UP_AXIS = "y"  # 3D AffordanceNet's (ShapeNet's) up axis

# Proper rotations taking each up axis onto +z; "y" is +90 degrees about x,
# (x, y, z) -> (x, -z, y), as affsim.importers.placement.y_up_to_z_up.
_UP_ROTATIONS = {
    "z": np.eye(3),
    "y": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),
    "x": np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]),
}


def check_up_axis(up_axis: object) -> str:
    """``up_axis`` if it is one of :data:`UP_AXES`, else a ValueError naming them."""
    if not isinstance(up_axis, str) or up_axis not in UP_AXES:
        raise ValueError(
            f"unknown up axis {up_axis!r}; valid: {', '.join(map(repr, UP_AXES))} "
            '(affsim clouds are "z" up, 3D AffordanceNet files "y" up)'
        )
    return up_axis


def up_rotation(up_axis: str) -> np.ndarray:
    """The (3, 3) rotation (det +1) that takes the ``up_axis`` unit vector onto +z."""
    return _UP_ROTATIONS[check_up_axis(up_axis)].copy()


def to_z_up(points: np.ndarray, up_axis: str) -> np.ndarray:
    """Rotate (..., 3) points so that ``up_axis`` becomes +z (same dtype; exact: the
    rotation only permutes and negates coordinates)."""
    r = up_rotation(up_axis)
    p = np.asarray(points)
    if up_axis == "z":
        return p.copy()
    return (p @ r.T.astype(p.dtype)).astype(p.dtype, copy=False)


def from_z_up(points: np.ndarray, up_axis: str) -> np.ndarray:
    """The inverse of :func:`to_z_up`: z-up (..., 3) points into a frame with ``up_axis`` up."""
    r = up_rotation(up_axis)
    p = np.asarray(points)
    if up_axis == "z":
        return p.copy()
    return (p @ r.astype(p.dtype)).astype(p.dtype, copy=False)
