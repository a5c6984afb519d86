"""Physical properties a part may set beyond its material: density, mass, wall, friction.

A procedural part leaves every field unset and weighs its convex pieces'
volume times its material's density, as before.  An imported part may say
more (:class:`PartPhysics`):

* ``density``: kg/m^3 in place of the material's;
* ``wall_thickness``: the part is a hollow shell of this wall (metres) over
  its visual surface instead of solid: a closed kettle body is not a steel
  block.  Its mass is surface area x wall x density, and its inertia that of
  the thin shell (:func:`shell_moments`);
* ``mass``: kg; the part's mass properties are scaled to it (the centre of
  mass and the shape of the inertia stay those of its geometry);
* ``friction``: the sliding friction of its collision pieces, in place of
  the scene's ``PhysicsConfig.object_friction[0]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import trimesh

MAX_PART_MASS = 1000.0  # kg: a part heavier than this is a typo, not an object to lift
MAX_DENSITY = 25_000.0  # kg/m^3: past osmium
MAX_WALL = 0.1  # m
MAX_FRICTION = 5.0  # sliding coefficient; rubber on rubber is about 1-2


def _check(name: str, value: float | None, high: float, unit: str, fix: str) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number ({unit}) or unset, got {value!r}")
    if not 0 < value <= high:
        raise ValueError(f"{name} must be in (0, {high:g}] {unit}, got {value!r}: {fix}")
    return float(value)


@dataclass(frozen=True)
class PartPhysics:
    """What a part sets of its own physics; ``None`` keeps the default.

    Attributes:
        density: kg/m^3; None: the part material's density.
        mass: kg; None: from the geometry and density.
        wall_thickness: m; None: solid (the convex pieces' volume), else a
            hollow shell of this wall over the visual surface.
        friction: sliding friction of the part's collision pieces; None: the
            scene's default.
    """

    density: float | None = None
    mass: float | None = None
    wall_thickness: float | None = None
    friction: float | None = None

    def __post_init__(self) -> None:
        checks = (
            (
                "density",
                MAX_DENSITY,
                "kg/m^3",
                "give the material's density, e.g. 1050 for plastic",
            ),
            ("mass", MAX_PART_MASS, "kg", "give the mass in kilograms (0.8 for a kettle)"),
            ("wall_thickness", MAX_WALL, "m", "give the wall in metres (0.003 for 3 mm)"),
            ("friction", MAX_FRICTION, "", "give a sliding coefficient, e.g. 0.8"),
        )
        for name, high, unit, fix in checks:
            object.__setattr__(self, name, _check(name, getattr(self, name), high, unit, fix))

    @property
    def is_default(self) -> bool:
        """No field set: the part weighs as a procedural part does."""
        return self == PartPhysics()

    def to_json(self) -> dict[str, float]:
        """The set fields (JSON-ready)."""
        return {k: v for k, v in vars(self).items() if v is not None}


# Moments of one body about the object origin: mass (kg), first moment m c (3,)
# and second moment integral of x x^T dm (3, 3).
Moments = tuple[float, np.ndarray, np.ndarray]


def solid_moments(pieces: tuple[trimesh.Trimesh, ...], density: float) -> Moments:
    """Moments of convex pieces filled at ``density`` (overlaps counted twice)."""
    total, first, second = 0.0, np.zeros(3), np.zeros((3, 3))
    for q in pieces:
        mp = q.mass_properties
        m = float(mp.volume) * density
        c = np.asarray(mp.center_mass)
        total += m
        first += m * c
        inertia = np.asarray(mp.inertia) * density + m * (c @ c * np.eye(3) - np.outer(c, c))
        second += 0.5 * np.trace(inertia) * np.eye(3) - inertia
    return total, first, second


def shell_moments(mesh: trimesh.Trimesh, density: float, wall: float) -> Moments:
    """Moments of a thin shell of ``wall`` metres over ``mesh``'s surface.

    Each triangle of area ``A`` weighs ``A * wall * density``; its second
    moment is ``A/12 (sum_i v_i v_i^T + s s^T)`` with ``s`` the sum of its
    corners (exact for a uniform triangle).
    """
    tris = np.asarray(mesh.triangles, dtype=np.float64)
    area = 0.5 * np.linalg.norm(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), axis=1)
    rho = density * wall * area  # kg per unit of the triangle's area integral
    s = tris.sum(axis=1)
    first = (rho[:, None] * s / 3.0).sum(axis=0)
    outer = np.einsum("fij,fik->fjk", tris, tris) + np.einsum("fj,fk->fjk", s, s)
    second = np.einsum("f,fjk->jk", rho / 12.0, outer)
    return float(rho.sum()), first, second


def to_inertia(moments: Moments) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, centre of mass (3,), inertia about it (3, 3)) from moments."""
    m, first, second = moments
    com = first / m
    about_origin = np.trace(second) * np.eye(3) - second
    inertia = about_origin - m * (com @ com * np.eye(3) - np.outer(com, com))
    return m, com, 0.5 * (inertia + inertia.T)
