"""Bowl: an open thin-walled ceramic bowl with a rim band, optionally on a foot ring.

Parts: body (contain, wrap_grasp: floor and wall), rim (pour: the top band of
the wall and the lip), foot (none: the ring some bowls stand on).
Variants: the wall is ``hemispherical`` (rounded), ``conical`` (straight
flaring sides) or ``flat-bottomed`` (wide floor, rounded corner, steep side);
the bowl stands ``footed`` on a foot ring or ``footless`` on its floor.
"""

from __future__ import annotations

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import Family, PartSpec

BODIES = ("hemispherical", "conical", "flat-bottomed")
FEET = ("footed", "footless")
# Per body: (height / radius, floor radius / radius).
RATIOS = {
    "hemispherical": ((0.6, 0.9), (0.3, 0.42)),
    "conical": ((0.5, 0.78), (0.35, 0.5)),
    "flat-bottomed": ((0.4, 0.62), (0.6, 0.75)),
}


def _lerp(bounds: tuple[float, float], t: float) -> float:
    return bounds[0] + t * (bounds[1] - bounds[0])


def _profile(body: str, radius: float, height: float, floor_r: float, z0: float) -> np.ndarray:
    """Dense outer (r, z) wall profile from the floor edge (at z0) to the rim top."""
    t = np.linspace(0, 1, 40)
    if body == "hemispherical":  # elliptical arc from the floor edge up to a vertical rim
        phi0 = np.arcsin(floor_r / radius)
        phi = phi0 + t * (np.pi / 2 - phi0)
        r, z = radius * np.sin(phi), height * (np.cos(phi0) - np.cos(phi)) / np.cos(phi0)
    elif body == "conical":  # straight flaring side, a slight belly
        r = floor_r + (radius - floor_r) * (t + 0.12 * np.sin(np.pi * t))
        z = height * t
    else:  # quarter round from the floor, then a steep, slightly flared side
        corner = 0.35 * height
        a = np.linspace(0, np.pi / 2, 14)[:-1]
        side = np.linspace(0, 1, 27)
        r = np.concatenate(
            [floor_r + corner * np.sin(a), floor_r + corner + (radius - floor_r - corner) * side]
        )
        z = np.concatenate([corner * (1 - np.cos(a)), corner + (height - corner) * side])
    return np.c_[r, z + z0]


def _shell(outer: np.ndarray, wall: float, **kwargs) -> g.Shape:
    profile, rows = g.curvature_bands(outer, wall, tol=0.0008)
    return g.lathe_shell(profile, wall, rows=rows, wedges=16, **kwargs)


def build(rng: np.random.Generator):
    body = BODIES[rng.integers(len(BODIES))]
    foot = FEET[rng.integers(len(FEET))]
    radius = rng.uniform(0.055, 0.12)
    height_ratio_r, floor_ratio_r = RATIOS[body]
    height = radius * _lerp(height_ratio_r, rng.uniform())
    floor_r = radius * _lerp(floor_ratio_r, rng.uniform())
    wall = rng.uniform(0.003, 0.0055) * (0.8 + 0.4 * (radius - 0.055) / 0.065)
    rim_frac = rng.uniform(0.08, 0.14)
    foot_h = rng.uniform(0.006, 0.011) if foot == "footed" else 0.0
    foot_r = floor_r * rng.uniform(0.75, 0.95)

    outer = _profile(body, radius, height, floor_r, foot_h)
    z_rim = foot_h + height * (1 - rim_frac)
    k = int(np.searchsorted(outer[:, 1], z_rim))
    lower = np.concatenate([outer[:k], [[np.interp(z_rim, outer[:, 1], outer[:, 0]), z_rim]]])
    upper = np.concatenate([lower[-1:], outer[k:]])
    shapes = {
        "body": _shell(lower, wall, bottom=1.3 * wall, closed_top=False),
        "rim": _shell(upper, wall, open_below=True),
    }
    if foot == "footed":
        # Built upside down so that the closed lip is the face on the table, then
        # flipped: the open end is buried in the underside of the floor.
        band = np.array([[foot_r, 0.0], [foot_r * 0.97, foot_h + 0.5 * wall]])
        ring = g.lathe_shell(band, 0.8 * wall, wedges=16, rows=1)
        shapes["foot"] = ring.scaled((1, 1, -1)).translated((0, 0, foot_h + 0.5 * wall))
    params = {
        "variant": f"{body}/{foot}",
        "radius": radius,
        "height": height,
        "floor_radius": floor_r,
        "wall_thickness": wall,
        "rim_fraction": rim_frac,
        "foot_height": foot_h,
        "foot_radius": foot_r,
    }
    return shapes, params


FAMILY = Family(
    category="Bowl",
    parts={
        "body": PartSpec(("contain", "wrap_grasp"), "ceramic", "floor and wall"),
        "rim": PartSpec(("pour",), "ceramic", "top band of the wall and the lip"),
        "foot": PartSpec((), "ceramic", "foot ring under the floor (footed bowls)"),
    },
    size_range=(0.10, 0.25),
    variants=tuple(f"{b}/{f}" for b in BODIES for f in FEET),
    build=build,
    description="ceramic bowl, 11-24 cm across, hemispherical/conical/flat-bottomed, with or without a foot ring",
)
