"""Table: a wooden top on four legs, a central pedestal or two trestles.

Parts: top (support), legs (move; the four legs or the trestle frame), base (move; the
pedestal column and foot), apron (none; the rails under a four-legged top).
Variants: the support is ``four-legs``, ``pedestal`` or ``trestle``; the top is
``rectangular`` (rounded corners) or ``round`` (a circle on a pedestal, otherwise an oval).

Frame: x along the table's length, y across it, z up.
"""

from __future__ import annotations

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import BuildResult, Family, PartSpec

BASES = ("four-legs", "pedestal", "trestle")
TOPS = ("rectangular", "round")

# Length ranges (m) per support and top: a pedestal carries only a small top, trestles long ones.
_LENGTHS = {
    ("four-legs", "rectangular"): (0.9, 1.8),
    ("four-legs", "round"): (0.9, 1.4),
    ("pedestal", "rectangular"): (0.75, 1.2),
    ("pedestal", "round"): (0.7, 1.1),
    ("trestle", "rectangular"): (1.2, 1.9),
    ("trestle", "round"): (1.2, 1.8),
}

# Proper rotation taking a prism's (u, v, w) to (y, z, x): outline in yz, extruded along x.
_YZX = np.array([[0, 0, 1, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float)


def _tapered_leg(x: float, y: float, t: float, taper: float, top: float) -> g.Shape:
    """Square leg, ``t`` wide at the top and ``taper * t`` at the floor."""
    sq = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * t / 2
    pts = [[x + a * taper, y + b * taper, 0.0] for a, b in sq] + [
        [x + a, y + b, top] for a, b in sq
    ]
    return g.hull(pts)


def _four_legs(hx: float, hy: float, t: float, taper: float, top: float) -> g.Shape:
    """Legs at (+-hx, +-hy)."""
    return g.union(
        [_tapered_leg(sx * hx, sy * hy, t, taper, top) for sx in (-1, 1) for sy in (-1, 1)]
    )


def _apron(hx: float, hy: float, t: float, z0: float, z1: float) -> g.Shape:
    """Four rails joining the leg tops, set 1 cm back from the legs' outer faces."""
    a, w = 0.02, t / 2 - 0.01  # rail thickness, offset of the rail's outer face from leg centre
    return g.union(
        [
            g.box_between((-hx, sy * (hy + w) - a / 2, z0), (hx, sy * (hy + w) + a / 2, z1))
            for sy in (-1, 1)
        ]
        + [
            g.box_between((sx * (hx + w) - a / 2, -hy, z0), (sx * (hx + w) + a / 2, hy, z1))
            for sx in (-1, 1)
        ]
    )


def _pedestal(top: float, column_r: float, foot_r: float, spider: float) -> g.Shape:
    """Turned column on a domed round foot, with a cross-shaped bracket under the top."""
    foot = g.lathe_solid(
        [[foot_r, 0.0], [foot_r, 0.025], [0.55 * foot_r, 0.06], [1.3 * column_r, 0.1]], sections=40
    )
    column = g.lathe_solid(
        [
            [1.3 * column_r, 0.095],
            [column_r, 0.2],
            [0.8 * column_r, 0.45 * top],
            [column_r, top - 0.06],
            [1.5 * column_r, top - 0.015],
        ],
        sections=24,
    )
    arms = [
        g.box_between((-spider, -0.03, top - 0.025), (spider, 0.03, top + 0.002)),
        g.box_between((-0.03, -spider, top - 0.025), (0.03, spider, top + 0.002)),
    ]
    return g.union([foot, column, *arms])


def _trestle(x: float, depth: float, t: float, top: float, height: float) -> g.Shape:
    """Two end frames (foot, post, cleat) at +-x, joined by a stretcher."""
    shapes = []
    for sx in (-1, 1):
        cx, foot_y, foot_t = sx * x, 0.4 * depth, 1.3 * t
        # Foot with bevelled ends: a trapezoid in yz extruded along x.
        trapezoid = [[-foot_y, 0.0], [foot_y, 0.0], [foot_y - 0.05, 0.065], [-foot_y + 0.05, 0.065]]
        foot = g.prism(trapezoid, -foot_t / 2, foot_t / 2).transformed(_YZX)
        shapes.append(foot.translated((cx, 0, 0)))
        post_y = 0.12 * depth
        shapes.append(g.box_between((cx - t / 2, -post_y, 0.06), (cx + t / 2, post_y, top - 0.04)))
        cleat_y = 0.42 * depth
        shapes.append(
            g.box_between(
                (cx - foot_t / 2, -cleat_y, top - 0.045), (cx + foot_t / 2, cleat_y, top + 0.002)
            )
        )
    z = 0.3 * height
    shapes.append(g.box_between((-x, -0.025, z - 0.045), (x, 0.025, z + 0.045)))
    return g.union(shapes)


def build(rng: np.random.Generator) -> BuildResult:
    """Draw one table.

    Args:
        rng: the only source of randomness.

    Returns:
        Shapes by part name, and every drawn parameter plus ``"variant"``.
    """
    base = BASES[rng.integers(len(BASES))]
    top_kind = TOPS[rng.integers(len(TOPS))]
    height = rng.uniform(0.71, 0.77)
    top_t = rng.uniform(0.022, 0.045)
    lo, hi = _LENGTHS[(base, top_kind)]
    length = lo + rng.uniform() * (hi - lo)
    u_shape = rng.uniform()
    if top_kind == "rectangular":  # depth/length; a pedestal's top is near square
        ratio = 0.72 + 0.28 * u_shape if base == "pedestal" else 0.5 + 0.2 * u_shape
        depth = float(np.clip(length * ratio, 0.6, 1.0))
    else:  # length/depth of the oval; a pedestal's round top is a circle
        ratio = {"four-legs": 1.0 + 0.5 * u_shape, "pedestal": 1.0, "trestle": 1.3 + 0.5 * u_shape}[
            base
        ]
        depth = length / ratio
    corner = rng.uniform(0.005, 0.08)
    leg_t = rng.uniform(0.04, 0.075)
    inset = rng.uniform(0.02, 0.1)
    taper = rng.uniform(0.6, 1.0)
    apron_h = rng.uniform(0.06, 0.11)
    column_r = rng.uniform(0.04, 0.065)
    foot_frac = rng.uniform(0.55, 0.7)  # pedestal foot diameter / top's smaller side

    under = height - top_t
    if top_kind == "rectangular":
        outline = g.rounded_rect(length, depth, corner)
        reach_x, reach_y = length / 2, depth / 2
    else:
        outline = g.superellipse(length / 2, depth / 2, 2.0, count=48)
        # Legs go on a rectangle inscribed in the oval, so they stay under the top.
        reach_x, reach_y = 0.68 * length / 2, 0.68 * depth / 2
    shapes = {"top": g.prism(outline, under, height)}
    hx, hy = reach_x - inset - leg_t / 2, reach_y - inset - leg_t / 2
    if base == "four-legs":
        shapes["legs"] = _four_legs(hx, hy, leg_t, taper, under + 0.003)
        shapes["apron"] = _apron(hx, hy, leg_t, under - apron_h, under + 0.002)
    elif base == "pedestal":
        foot_r = 0.5 * foot_frac * min(length, depth)
        shapes["base"] = _pedestal(under, column_r, foot_r, 0.3 * min(length, depth))
    else:
        shapes["legs"] = _trestle(reach_x - inset - 0.06, depth, leg_t, under, height)

    params = {
        "variant": f"{base}/{top_kind}",
        "height": height,
        "top_thickness": top_t,
        "length": length,
        "depth": depth,
        "shape_ratio": ratio,
        "corner_radius": corner,
        "leg_thickness": leg_t,
        "leg_inset": inset,
        "leg_taper": taper,
        "apron_height": apron_h,
        "column_radius": column_r,
        "foot_fraction": foot_frac,
    }
    return shapes, params


FAMILY = Family(
    category="Table",
    parts={
        "top": PartSpec(("support",), "wood", "table top"),
        "legs": PartSpec(("move",), "wood", "four legs or the trestle frame"),
        "base": PartSpec(("move",), "wood", "pedestal column and round foot"),
        "apron": PartSpec((), "wood", "rails under the top between the legs"),
    },
    size_range=(0.7, 1.95),
    variants=tuple(f"{b}/{t}" for b in BASES for t in TOPS),
    build=build,
    description="table 0.71-0.77 m high, 0.7-1.9 m long, legs/pedestal/trestle, rect or round",
)
