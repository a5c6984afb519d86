"""The :class:`Shape` type (a surface plus its convex pieces) and rigid transforms.

Every geometry builder (:mod:`affsim.objects.geometry`) returns a
:class:`Shape`.  Conventions: metres, right-handed, z up; points are ``(k, 3)``
float64 arrays; transforms are 4x4 homogeneous matrices.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import trimesh

__all__ = [
    "DEFAULT_SECTIONS",
    "ArrayLike",
    "Shape",
    "frame_from_z",
    "rotation",
    "translation",
    "union",
]

ArrayLike = Sequence[float] | np.ndarray

DEFAULT_SECTIONS = 32  # angular resolution of revolved and swept surfaces


@dataclass(frozen=True, eq=False)
class Shape:
    """A visual surface plus the convex pieces that fill it.

    Attributes:
        mesh: the visual surface, outward-facing normals.
        pieces: convex meshes whose union approximates the bounded solid.
    """

    mesh: trimesh.Trimesh
    pieces: tuple[trimesh.Trimesh, ...]

    def transformed(self, matrix: np.ndarray) -> Shape:
        """A copy moved by the 4x4 homogeneous ``matrix``."""
        m = np.asarray(matrix, dtype=float)
        mirror = np.linalg.det(m[:3, :3]) < 0
        mesh = _moved(self.mesh, m, mirror)
        return Shape(mesh, tuple(_moved(p, m, mirror) for p in self.pieces))

    def translated(self, offset: ArrayLike) -> Shape:
        """A copy shifted by ``offset`` (3,)."""
        return self.transformed(translation(offset))

    def rotated(self, axis: ArrayLike, angle: float, about: ArrayLike = (0, 0, 0)) -> Shape:
        """A copy rotated by ``angle`` radians about ``axis`` through ``about``."""
        about = np.asarray(about, dtype=float)
        m = translation(about) @ rotation(axis, angle) @ translation(-about)
        return self.transformed(m)

    def scaled(self, factors: ArrayLike) -> Shape:
        """A copy scaled per axis about the origin (convexity is preserved)."""
        m = np.diag([*np.broadcast_to(np.asarray(factors, float), (3,)), 1.0])
        return self.transformed(m)

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) axis-aligned bounds of the visual mesh."""
        return self.mesh.bounds


def _moved(mesh: trimesh.Trimesh, m: np.ndarray, mirror: bool) -> trimesh.Trimesh:
    # A fresh Trimesh from moved vertices: trimesh's copy + apply_transform
    # re-validates and caches far more than a rigid move needs (~10x slower).
    faces = mesh.faces[:, ::-1] if mirror else mesh.faces
    return trimesh.Trimesh(mesh.vertices @ m[:3, :3].T + m[:3, 3], faces.copy(), process=False)


def union(shapes: Iterable[Shape]) -> Shape:
    """Concatenate surfaces and piece lists (no boolean operation)."""
    shapes = list(shapes)
    if not shapes:
        raise ValueError("union() needs at least one shape")
    mesh = trimesh.util.concatenate([s.mesh for s in shapes])
    pieces = tuple(p for s in shapes for p in s.pieces)
    return Shape(mesh, pieces)


# --------------------------------------------------------------------------- transforms


def translation(offset: ArrayLike) -> np.ndarray:
    """4x4 translation matrix."""
    m = np.eye(4)
    m[:3, 3] = np.asarray(offset, dtype=float)
    return m


def rotation(axis: ArrayLike, angle: float) -> np.ndarray:
    """4x4 rotation by ``angle`` radians about the unit direction ``axis``."""
    return trimesh.transformations.rotation_matrix(float(angle), np.asarray(axis, float))


def frame_from_z(direction: ArrayLike) -> np.ndarray:
    """3x3 rotation whose third column is the unit vector along ``direction``."""
    z = np.asarray(direction, dtype=float)
    z = z / np.linalg.norm(z)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)
