"""Vase: a tall open ceramic vessel standing on its base, with a lip band at the mouth.

Parts: body (contain, wrap_grasp: foot, belly and neck), lip (pour: the top
band of the wall and the mouth).
Variants: ``amphora`` (narrow foot, wide belly, narrow neck, flared lip),
``cylinder`` (straight, slightly widening), ``bulb`` (round bulb under a long
narrow neck) or ``flared`` (a trumpet on a stepped foot).  Every body has a
cross-section under 6.5 cm (neck, waist or base) a hand or gripper can close on.
"""

from __future__ import annotations

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import Family, PartSpec

BODIES = ("amphora", "cylinder", "bulb", "flared")
HEIGHTS = {
    "amphora": (0.2, 0.4),
    "cylinder": (0.15, 0.26),
    "bulb": (0.13, 0.25),
    "flared": (0.18, 0.32),
}


def _lerp(bounds: tuple[float, float], t: float) -> float:
    return bounds[0] + t * (bounds[1] - bounds[0])


def _smooth(t: np.ndarray) -> np.ndarray:
    """0 -> 1 with zero slope at both ends."""
    return 0.5 - 0.5 * np.cos(np.pi * np.clip(t, 0, 1))


def _radius(body: str, z: np.ndarray, height: float, shape: dict) -> np.ndarray:
    """Outer radius at heights ``z``."""
    u = z / height
    foot, belly, neck, mouth = shape["foot"], shape["belly"], shape["neck"], shape["mouth"]
    zb, zn = shape["belly_at"], shape["neck_at"]
    if body == "amphora":
        up = foot + (belly - foot) * np.sin(np.pi / 2 * np.clip(u / zb, 0, 1)) ** 0.8
        down = neck + (belly - neck) * (1 - _smooth((u - zb) / (zn - zb)))
        lip = neck + (mouth - neck) * np.clip((u - zn) / (1 - zn), 0, 1) ** 2
        return np.where(u < zb, up, np.where(u < zn, down, lip))
    if body == "cylinder":  # base radius "foot", widening to "mouth"; rounded heel
        heel = 1 - 0.08 * np.clip(1 - z / 0.008, 0, 1) ** 2
        return heel * (foot + (mouth - foot) * u**1.5)
    if body == "bulb":  # sphere on a flat, then a smooth neck that flares at the mouth
        centre = np.sqrt(belly**2 - foot**2)
        sphere = np.sqrt(np.clip(belly**2 - (z - centre) ** 2, 0, None))
        tail = neck + (belly - neck) * (1 - _smooth((z - centre) / (zn * height - centre)))
        lip = neck + (mouth - neck) * np.clip((u - zn) / (1 - zn), 0, 1) ** 2
        return np.where(z < centre, sphere, np.where(u < zn, tail, lip))
    # flared: stepped foot, narrow waist, trumpet flare to the mouth
    step = neck + (foot - neck) * (1 - _smooth(u / zb))
    flare = neck + (mouth - neck) * np.clip((u - zb) / (1 - zb), 0, 1) ** shape["flare_power"]
    return np.where(u < zb, step, flare)


def build(rng: np.random.Generator):
    body = BODIES[rng.integers(len(BODIES))]
    height = _lerp(HEIGHTS[body], rng.uniform())
    t_belly, t_neck, t_mouth, t_foot = rng.uniform(size=4)
    if body == "amphora":
        belly = height * _lerp((0.19, 0.27), t_belly)
        shape = {
            "belly": belly,
            "neck": min(belly * _lerp((0.35, 0.5), t_neck), 0.03),
            "foot": belly * _lerp((0.45, 0.6), t_foot),
        }
        shape["mouth"] = shape["neck"] * _lerp((1.2, 1.6), t_mouth)
        shape.update(belly_at=rng.uniform(0.35, 0.5), neck_at=rng.uniform(0.78, 0.86))
    elif body == "cylinder":
        foot = _lerp((0.028, 0.032), t_foot)
        shape = {
            "foot": foot,
            "mouth": foot * _lerp((1.0, 1.3), t_mouth),
            "belly": 0.0,
            "neck": 0.0,
        }
        shape.update(
            belly_at=rng.uniform(), neck_at=rng.uniform()
        )  # unused; keeps the draws aligned
    elif body == "bulb":
        belly = _lerp((0.045, 0.07), t_belly)
        shape = {
            "belly": belly,
            "foot": belly * _lerp((0.5, 0.65), t_foot),
            "neck": _lerp((0.011, 0.018), t_neck),
        }
        shape["mouth"] = shape["neck"] * _lerp((1.2, 1.8), t_mouth)
        shape.update(belly_at=rng.uniform(), neck_at=rng.uniform(0.82, 0.9))
    else:
        neck = _lerp((0.02, 0.03), t_neck)
        shape = {
            "neck": neck,
            "foot": neck + _lerp((0.015, 0.025), t_foot),
            "mouth": _lerp((0.05, 0.075), t_mouth),
            "belly": 0.0,
        }
        shape.update(belly_at=rng.uniform(0.1, 0.18), neck_at=rng.uniform())
    shape["flare_power"] = rng.uniform(1.5, 2.5)
    wall = rng.uniform(0.0035, 0.0055) * (0.75 if body == "bulb" else 1.0)
    floor = rng.uniform(0.006, 0.01)  # a thick floor keeps the centre of mass low
    lip_frac = rng.uniform(0.06, 0.1)

    # Dense in z where the profile turns fastest: near the foot and at the top.
    s = np.linspace(0, 1, 90)
    z = height * (s - np.sin(2 * np.pi * s) / (2 * np.pi) * 0.6)
    outer = np.c_[_radius(body, z, height, shape), z]
    z_lip = height * (1 - lip_frac)
    k = int(np.searchsorted(z, z_lip))
    split = [[float(_radius(body, np.array([z_lip]), height, shape)[0]), z_lip]]
    lower, upper = np.concatenate([outer[:k], split]), np.concatenate([split, outer[k:]])
    lower_prof, lower_rows = g.curvature_bands(lower, wall, tol=0.0011)
    upper_prof, upper_rows = g.curvature_bands(upper, wall, tol=0.0011)
    shapes = {
        "body": g.lathe_shell(
            lower_prof, wall, bottom=floor, closed_top=False, wedges=16, rows=lower_rows
        ),
        "lip": g.lathe_shell(upper_prof, wall, open_below=True, wedges=16, rows=upper_rows),
    }
    params = {
        "variant": body,
        "height": height,
        **{f"{k}_radius": v for k, v in shape.items() if k in ("belly", "neck", "foot", "mouth")},
        "belly_at": shape["belly_at"],
        "neck_at": shape["neck_at"],
        "flare_power": shape["flare_power"],
        "wall_thickness": wall,
        "floor_thickness": floor,
        "lip_fraction": lip_frac,
    }
    return shapes, params


FAMILY = Family(
    category="Vase",
    parts={
        "body": PartSpec(("contain", "wrap_grasp"), "ceramic", "floor, belly and neck"),
        "lip": PartSpec(("pour",), "ceramic", "top band of the wall and the mouth"),
    },
    size_range=(0.12, 0.42),
    variants=BODIES,
    build=build,
    description="ceramic vase, 13-40 cm tall, amphora/cylinder/bulb/flared",
)
