"""Scissors: two steel blades crossing at a pivot screw, plastic finger rings, lying flat.

Parts: handles (grasp: both finger rings and their shanks), blades (cut: both
blades from the pivot to the tip zone), tips (stab: the last 15-22% of each
blade), pivot (none: the screw).
Variants: ``equal-rings`` (two matching round rings) or ``large-loop`` (one
long loop for several fingers); ``pointed`` or ``blunt`` (rounded) tips.
The blades stand open by 4-25 degrees.
"""

from __future__ import annotations

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import Family, PartSpec

RINGS = ("equal-rings", "large-loop")
TIPS = ("pointed", "blunt")


def _blade_rings(length: float, width: float, thick: float, tip: str, root: float) -> np.ndarray:
    """(k, 4, 3) cross-sections of the lower blade along +x, pivot at the origin.

    The straight cutting edge runs from above the pivot down to the point on
    y = 0; the back curves in to meet it.  The edge is bevelled on the
    underside, the flat inner face (z = thick) slides on the other blade.
    """
    u = np.concatenate([[-root / length], np.linspace(0, 1, 22)])
    lift = 0.35 * width * (1 - u.clip(0))  # edge height above the axis
    if tip == "pointed":
        w = width * (1 - u.clip(0)) ** 0.85 + 0.0008
        half = w / 2
    else:  # the blade narrows less and ends in a half round
        w = width * (1 - 0.55 * u.clip(0))
        half = w / 2 * np.sqrt(np.clip(1 - ((u - 0.86) / 0.14).clip(0) ** 2, 0.08, 1))
    mid = lift - w / 2
    edge, back = mid + half, mid - half
    x = u * length
    zeros = np.zeros_like(x)
    return np.stack(
        [
            np.stack([x, back, zeros], -1),
            np.stack([x, back, zeros + thick], -1),
            np.stack([x, edge, zeros + thick], -1),
            np.stack([x, edge, zeros + 0.6 * thick], -1),
        ],
        axis=1,
    )


def _turn(points: np.ndarray, angle: float) -> np.ndarray:
    """Points (..., 3) turned by ``angle`` about the z axis (the pivot)."""
    c, s = np.cos(angle), np.sin(angle)
    return points @ np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def _ring(
    center: tuple[float, float], semi: tuple[float, float], rr: float, height: float, angle: float
) -> g.Shape:
    """Flat plastic finger ring on the table: a closed tube squashed to ``height``."""
    path = g.superellipse(semi[0], semi[1], 2.3, 24)
    path = _turn(np.c_[path + np.asarray(center), np.zeros(len(path))], angle)
    squash = np.diag([1.0, 1.0, height / (2 * rr), 1.0])
    squash[2, 3] = height / 2
    return g.tube(path, rr, 12, closed=True).transformed(squash)


def _shank(
    root: float,
    width: float,
    side: int,
    z_blade: tuple[float, float],
    ring_front: np.ndarray,
    rr: float,
    height: float,
) -> np.ndarray:
    """Corners of the plastic bar from a blade's root behind the pivot to its ring.

    The root is mirrored in y for the upper blade (``side`` -1).
    """
    lift = 0.35 * width
    near = [
        [-root - 0.002, side * y, z]
        for y in (lift - width * 0.85, lift - width * 0.15)
        for z in z_blade
    ]
    far = [
        [ring_front[0] - 0.5 * rr, ring_front[1] + s * 1.2 * rr, z]
        for s in (-1, 1)
        for z in (0.0, height)
    ]
    return np.asarray(near + far)


def build(rng: np.random.Generator):
    rings_kind = RINGS[rng.integers(len(RINGS))]
    tip = TIPS[rng.integers(len(TIPS))]
    blade_len = rng.uniform(0.055, 0.115)
    width = rng.uniform(0.011, 0.017) * (1.0 + 0.3 * (blade_len - 0.055) / 0.06)
    thick = rng.uniform(0.0015, 0.0022)
    tip_frac = rng.uniform(0.15, 0.22)
    opening = np.radians(rng.uniform(4.0, 25.0))
    shank_len = rng.uniform(0.012, 0.022)
    ring_a = (rng.uniform(0.010, 0.014), rng.uniform(0.008, 0.011))  # inner semi-axes (x, y)
    loop_stretch = rng.uniform(1.9, 2.4) if rings_kind == "large-loop" else 1.0
    ring_b = (ring_a[0] * loop_stretch, ring_a[1] * (1.08 if rings_kind == "large-loop" else 1.0))
    rr = rng.uniform(0.003, 0.004)  # half width of the ring's plastic band
    ring_h = rng.uniform(0.006, 0.009)
    pivot_r = rng.uniform(0.0025, 0.0035)
    root = 0.012  # steel behind the pivot before the plastic starts

    rings = _blade_rings(blade_len, width, thick, tip, root)
    tip_at = int(np.searchsorted(rings[:, 0, 0], blade_len * (1 - tip_frac)))
    halves = {"blades": [], "tips": [], "handles": []}
    for side, semi in ((1, ring_a), (-1, ring_b)):
        # Open: the lower blade turns clockwise, the upper one counter-clockwise.
        angle = -side * opening / 2
        # The upper blade is the lower one turned over about the x axis onto z = thick.
        flip = side < 0
        half = rings * [1, -1, -1] + [0, 0, 2 * thick] if flip else rings
        half = _turn(half, angle)
        halves["blades"].append(g.loft(half[: tip_at + 1], cap_end=False))
        halves["tips"].append(g.loft(half[tip_at:], cap_start=False))
        # Each half's ring lies on the side away from its blade, both flat on the table.
        center = (-(root + shank_len + semi[0] + rr), side * (semi[1] + rr + 0.001))
        halves["handles"].append(_ring(center, semi, rr, ring_h, angle))
        z_blade = (thick, 2 * thick) if flip else (0.0, thick)
        front = np.array([center[0] + semi[0], center[1]])
        halves["handles"].append(
            g.hull(_turn(_shank(root, width, side, z_blade, front, rr, ring_h), angle))
        )
    shapes = {k: g.union(v) for k, v in halves.items()}
    shapes["pivot"] = g.union(
        [
            g.cylinder(pivot_r, (0, 0, 0.0002), (0, 0, 2 * thick + 0.0004), 20),
            g.cylinder(1.5 * pivot_r, (0, 0, 2 * thick), (0, 0, 2 * thick + 0.001), 20),
        ]
    )
    params = {
        "variant": f"{rings_kind}/{tip}",
        "blade_length": blade_len,
        "blade_width": width,
        "blade_thickness": thick,
        "tip_fraction": tip_frac,
        "opening_angle": float(opening),
        "shank_length": shank_len,
        "ring_semi_x": ring_a[0],
        "ring_semi_y": ring_a[1],
        "loop_stretch": loop_stretch,
        "ring_band": 2 * rr,
        "ring_height": ring_h,
        "pivot_radius": pivot_r,
    }
    return shapes, params


FAMILY = Family(
    category="Scissors",
    parts={
        "handles": PartSpec(("grasp",), "plastic", "both finger rings and their shanks"),
        "blades": PartSpec(("cut",), "steel", "both blades from the pivot to the tip zone"),
        "tips": PartSpec(("stab",), "steel", "the pointed (or rounded) last fifth of each blade"),
        "pivot": PartSpec((), "steel", "pivot screw through both blades"),
    },
    size_range=(0.10, 0.24),
    variants=tuple(f"{r}/{t}" for r in RINGS for t in TIPS),
    build=build,
    description="office/kitchen scissors lying flat, 10-24 cm, equal rings or a large loop, opened 4-25 deg",
)
