"""Mug: a thin-walled ceramic cup with a rim band and a side handle.

Parts: body (contain, wrap_grasp), rim (pour), handle (grasp).
Variants: the handle is a round ``c`` loop, a squared ``d`` loop or a small
``ear``; the body is ``straight``, ``tapered`` or ``barrel``.
"""

from __future__ import annotations

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import Family, PartSpec

HANDLES = ("c", "d", "ear")
BODIES = ("straight", "tapered", "barrel")


def _outer_radius(
    z: np.ndarray, height: float, radius: float, taper: float, body: str
) -> np.ndarray:
    """Outer wall radius at heights ``z``; ``radius`` is the radius at the top."""
    u = z / height
    if body == "straight":
        return np.full_like(u, radius)
    if body == "tapered":  # narrower foot
        return radius * (1.0 - taper * (1.0 - u))
    return radius * (1.0 - taper * (2.0 * u - 1.0) ** 2)  # barrel: widest mid-height


def _handle_path(kind: str, x0: float, z_lo: float, z_hi: float, reach: float) -> np.ndarray:
    """Centreline (k, 3) of a handle in the xz plane starting inside the wall at x0."""
    zc, half = (z_lo + z_hi) / 2, (z_hi - z_lo) / 2
    if kind == "c":
        t = np.linspace(-np.pi / 2, np.pi / 2, 20)
        return np.stack([x0 + reach * np.cos(t), np.zeros_like(t), zc + half * np.sin(t)], 1)
    if kind == "ear":
        t = np.linspace(-np.pi / 2, np.pi / 2, 16)
        return np.stack([x0 + reach * np.cos(t) ** 0.7, np.zeros_like(t), zc + half * np.sin(t)], 1)
    # "d": out along the top, down the far side, back along the bottom, rounded corners
    c = min(0.4 * reach, 0.4 * half)
    pts = [[x0, 0, z_hi]]
    pts += [
        [x0 + reach - c + c * np.sin(a), 0, z_hi - c + c * np.cos(a)]
        for a in np.linspace(0, np.pi / 2, 6)
    ]
    pts += [
        [x0 + reach - c + c * np.sin(a), 0, z_lo + c + c * np.cos(a)]
        for a in np.linspace(np.pi / 2, np.pi, 6)
    ]
    pts += [[x0, 0, z_lo]]
    return g.resample_path(np.asarray(pts, float), 24)


def build(rng: np.random.Generator):
    height = rng.uniform(0.08, 0.115)
    radius = rng.uniform(0.034, 0.048)
    wall = rng.uniform(0.003, 0.0055)
    rim_frac = rng.uniform(0.08, 0.14)
    body = BODIES[rng.integers(len(BODIES))]
    taper = rng.uniform(0.08, 0.2) if body != "straight" else 0.0
    handle = HANDLES[rng.integers(len(HANDLES))]
    handle_span = rng.uniform(0.5, 0.7) * height  # vertical extent of the handle
    handle_center = rng.uniform(0.45, 0.55) * height
    handle_reach = rng.uniform(0.022, 0.032) * (0.7 if handle == "ear" else 1.0)
    handle_thickness = rng.uniform(0.0045, 0.0065)

    z = np.linspace(0.0, height, 12)
    r = _outer_radius(z, height, radius, taper, body)
    z_rim = height * (1.0 - rim_frac)
    below = z < z_rim - 1e-6
    body_prof = np.concatenate(
        [
            np.c_[r[below], z[below]],
            [[float(_outer_radius(np.array([z_rim]), height, radius, taper, body)[0]), z_rim]],
        ]
    )
    rim_prof = np.array([body_prof[-1], [r[-1], height]])
    body_shape = g.lathe_shell(body_prof, wall, bottom=1.5 * wall, closed_top=False)
    rim_shape = g.lathe_shell(rim_prof, wall, open_below=True)

    z_lo = handle_center - handle_span / 2
    z_hi = handle_center + handle_span / 2
    # Start the handle half a thickness inside the wall so the pieces overlap it.
    wall_r = float(_outer_radius(np.array([handle_center]), height, radius, taper, body)[0])
    x0 = wall_r - 0.5 * handle_thickness
    handle_shape = g.tube(_handle_path(handle, x0, z_lo, z_hi, handle_reach), handle_thickness)

    params = {
        "variant": f"{handle}-handle/{body}",
        "height": height,
        "radius": radius,
        "wall_thickness": wall,
        "rim_fraction": rim_frac,
        "taper": taper,
        "handle_span": handle_span,
        "handle_reach": handle_reach,
        "handle_thickness": handle_thickness,
    }
    return {"body": body_shape, "rim": rim_shape, "handle": handle_shape}, params


FAMILY = Family(
    category="Mug",
    parts={
        "body": PartSpec(("contain", "wrap_grasp"), "ceramic", "cup wall and floor"),
        "rim": PartSpec(("pour",), "ceramic", "top band of the wall and the lip"),
        "handle": PartSpec(("grasp",), "ceramic", "side loop"),
    },
    size_range=(0.08, 0.13),
    variants=tuple(f"{h}-handle/{b}" for h in HANDLES for b in BODIES),
    build=build,
    description="ceramic cup, 8-11.5 cm tall, c/d/ear handle, straight/tapered/barrel body",
)
