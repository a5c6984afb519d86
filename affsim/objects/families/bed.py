"""Bed: a foam mattress on a wooden frame or a divan base, with a headboard.

Parts: mattress (lay; the sleeping surface between the edges), edges (sit; the two long
rounded side bands of the mattress), headboard (support), footboard (none), frame (none;
rails, slats and legs, or the divan box).
Variants: ``single`` or ``double`` width; ``legs`` (raised frame) or ``divan`` (box base);
with a ``footboard`` or ``no-footboard``.

Frame: x across the bed, y from the foot (-y) to the head (+y), z up.
"""

from __future__ import annotations

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import BuildResult, Family, PartSpec

WIDTHS = ("single", "double")
BASES = ("legs", "divan")
ENDS = ("footboard", "no-footboard")

# Proper rotations taking a prism's (u, v, w): outline in xz, extruded along y ...
_XZY = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float)
# ... and outline in yz, extruded along x.
_YZX = np.array([[0, 0, 1, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float)


def _corner_arc(cx: float, cz: float, r: float, a0: float, a1: float) -> np.ndarray:
    """Points (6, 2) on a quarter circle in a 2D outline."""
    t = np.linspace(a0, a1, 6)
    return np.stack([cx + r * np.cos(t), cz + r * np.sin(t)], axis=1)


def _slab(a: tuple[float, float, float], b: tuple[float, float, float]) -> g.Shape:
    """Axis-aligned box between two opposite corners given in any order."""
    return g.box_between(np.minimum(a, b), np.maximum(a, b))


def _edge_band(x_in: float, x_out: float, z0: float, z1: float, r: float, length: float) -> g.Shape:
    """Mattress side band: flat inner face at ``x_in``, rounded outer corners toward ``x_out``.

    The ends are chamfered by ``r`` to meet the rounded ends of the core.
    """
    s = np.sign(x_out - x_in)
    cx = x_out - s * r
    arcs = np.concatenate(
        [_corner_arc(cx, z0 + r, r, -np.pi / 2, 0.0), _corner_arc(cx, z1 - r, r, 0.0, np.pi / 2)]
    )
    arcs[:, 0] = cx + s * (arcs[:, 0] - cx)  # mirror the arcs for the left band
    outline = np.concatenate([[[x_in, z0]], arcs, [[x_in, z1]]])
    squeezed = outline.copy()
    squeezed[:, 1] = z0 + r + (outline[:, 1] - z0) * (z1 - z0 - 2 * r) / (z1 - z0)
    pts = [[x, y, z] for y in (-length / 2 + r, length / 2 - r) for x, z in outline]
    pts += [[x, y, z] for y in (-length / 2, length / 2) for x, z in squeezed]
    return g.hull(pts)


def _core(width: float, length: float, z0: float, z1: float, r: float) -> g.Shape:
    """Mattress core between the bands, with rounded head and foot ends."""
    outline = g.rounded_rect(length, z1 - z0, r) + np.array([0.0, (z0 + z1) / 2])
    return g.prism(outline, -width / 2, width / 2).transformed(_YZX)


def _board(
    width: float, y: float, t: float, z_lo: float, z1: float, radius: float, post: float
) -> g.Shape:
    """Head- or footboard: two square posts from the floor and a panel between them.

    The panel spans ``z_lo`` to ``z1`` with its top corners rounded by ``radius``.
    """
    pw = width - 2 * post + 0.004
    outline = g.rounded_rect(pw, 2 * (z1 - z_lo), min(radius, 0.45 * pw, 0.9 * (z1 - z_lo)))
    outline = np.concatenate([outline[outline[:, 1] >= 0.0], [[pw / 2, 0.0], [-pw / 2, 0.0]]])
    # The prism's w axis maps to -y.
    panel = g.prism(outline + np.array([0.0, z_lo]), -y - t / 2, -y + t / 2).transformed(_XZY)
    posts = [
        _slab(
            (sx * width / 2, y - post / 2, 0.0), (sx * (width / 2 - post), y + post / 2, z1 + 0.02)
        )
        for sx in (-1, 1)
    ]
    return g.union([panel, *posts])


def _legs_frame(
    w: float,
    length: float,
    rail_t: float,
    rail_h: float,
    top: float,
    leg_t: float,
    slats: int,
    centre_legs: bool,
) -> g.Shape:
    """Side and end rails around the mattress, slats across, legs under the corners."""
    hx, hy, z0 = w / 2 + rail_t, length / 2 + rail_t, top - rail_h
    lip = top + 0.04  # rails stand 4 cm above the slats and hold the mattress
    shapes = [_slab((sx * w / 2, -hy, z0), (sx * hx, hy, lip)) for sx in (-1, 1)]
    shapes += [_slab((-w / 2, sy * length / 2, z0), (w / 2, sy * hy, lip)) for sy in (-1, 1)]
    slat_w = 0.07
    for y in np.linspace(-length / 2 + slat_w, length / 2 - slat_w, slats):
        shapes.append(
            _slab(
                (-w / 2 - 0.002, y - slat_w / 2, top - 0.02),
                (w / 2 + 0.002, y + slat_w / 2, top + 0.002),
            )
        )
    ys = (
        (-hy + leg_t / 2, 0.0, hy - leg_t / 2) if centre_legs else (-hy + leg_t / 2, hy - leg_t / 2)
    )
    for sx in (-1, 1):
        for y in ys:
            x = sx * (hx - leg_t / 2)
            shapes.append(
                _slab(
                    (x - leg_t / 2, y - leg_t / 2, 0.0), (x + leg_t / 2, y + leg_t / 2, z0 + 0.005)
                )
            )
    if centre_legs:  # a centre rail on the middle legs carries the slats of a wide bed
        shapes.append(_slab((-0.03, -length / 2, z0), (0.03, length / 2, top - 0.018)))
    return g.union(shapes)


def _divan(w: float, length: float, top: float, foot_h: float) -> g.Shape:
    """Hollow box base of 15 mm panels on short feet; the mattress sinks 5 mm into its deck."""
    p = 0.015
    shapes = [_slab((-w / 2, -length / 2, top - p), (w / 2, length / 2, top + 0.005))]
    shapes += [
        _slab((sx * w / 2, -length / 2, foot_h), (sx * (w / 2 - p), length / 2, top - p + 0.001))
        for sx in (-1, 1)
    ]
    shapes += [
        _slab(
            (-w / 2 + p, sy * length / 2, foot_h),
            (w / 2 - p, sy * (length / 2 - p), top - p + 0.001),
        )
        for sy in (-1, 1)
    ]
    for sx in (-1, 1):
        for sy in (-1, 1):  # corner blocks inside the box carry the feet
            c = np.array([sx * (w / 2 - 0.05), sy * (length / 2 - 0.05)])
            shapes.append(_slab((*(c - 0.0355), foot_h), (*(c + 0.0355), top - p + 0.001)))
            shapes.append(g.cylinder(0.025, (*c, 0.0), (*c, foot_h + 0.003), sections=16))
    return g.union(shapes)


def build(rng: np.random.Generator) -> BuildResult:
    """Draw one bed.

    Args:
        rng: the only source of randomness.

    Returns:
        Shapes by part name, and every drawn parameter plus ``"variant"``.
    """
    width_kind = WIDTHS[rng.integers(len(WIDTHS))]
    base = BASES[rng.integers(len(BASES))]
    end = ENDS[rng.integers(len(ENDS))]
    u_w = rng.uniform()
    width = 0.9 + 0.1 * u_w if width_kind == "single" else 1.35 + 0.25 * u_w  # mattress
    length = rng.uniform(1.9, 2.05)
    thick = rng.uniform(0.16, 0.28)
    top = rng.uniform(0.25, 0.4)  # where the mattress bottom rests
    edge_w = rng.uniform(0.1, 0.16)  # width of the sittable side band
    round_r = rng.uniform(0.02, 0.05)
    head_h = rng.uniform(0.9, 1.3)
    board_t = rng.uniform(0.02, 0.035)
    board_r = rng.uniform(0.0, 0.2)
    foot_h = rng.uniform(0.45, 0.65)
    rail_t = rng.uniform(0.025, 0.045)
    rail_h = rng.uniform(0.12, 0.2)
    leg_t = rng.uniform(0.05, 0.08)
    foot_h = max(foot_h, top + 0.1)  # a footboard stands clear of the frame

    z0, z1 = top, top + thick
    core_w = width - 2 * edge_w
    shapes = {
        "mattress": _core(core_w + 0.002, length, z0, z1, round_r),
        "edges": g.union(
            [
                _edge_band(sx * (core_w / 2), sx * width / 2, z0, z1, round_r, length)
                for sx in (-1, 1)
            ]
        ),
    }
    outer_w = width + 2 * rail_t + 0.01
    post = leg_t
    y_head = length / 2 + (rail_t if base == "legs" else 0.0) + post / 2 - 0.002
    shapes["headboard"] = _board(outer_w, y_head, board_t, top, head_h, board_r, post)
    if end == "footboard":
        shapes["footboard"] = _board(outer_w, -y_head, board_t, top, foot_h, board_r, post)
    if base == "legs":
        slats = 12 if width_kind == "single" else 14
        shapes["frame"] = _legs_frame(
            width, length, rail_t, rail_h, top, leg_t, slats, width_kind == "double"
        )
    else:
        shapes["frame"] = _divan(width, length, top, 0.04)

    params = {
        "variant": f"{width_kind}/{base}/{end}",
        "mattress_width": width,
        "mattress_length": length,
        "mattress_thickness": thick,
        "mattress_height": top,
        "edge_width": edge_w,
        "edge_radius": round_r,
        "headboard_height": head_h,
        "board_thickness": board_t,
        "board_corner_radius": board_r,
        "footboard_height": foot_h,
        "rail_thickness": rail_t,
        "rail_height": rail_h,
        "leg_thickness": leg_t,
    }
    return shapes, params


FAMILY = Family(
    category="Bed",
    parts={
        "mattress": PartSpec(("lay",), "foam", "sleeping surface of the mattress"),
        "edges": PartSpec(("sit",), "foam", "long rounded side bands of the mattress"),
        "headboard": PartSpec(("support",), "wood", "posts and panel at the head end"),
        "footboard": PartSpec((), "wood", "lower posts and panel at the foot end"),
        "frame": PartSpec((), "wood", "rails, slats and legs, or the divan box"),
    },
    size_range=(1.9, 2.35),
    variants=tuple(f"{w}/{b}/{e}" for w in WIDTHS for b in BASES for e in ENDS),
    build=build,
    description="bed, 1.9-2.05 m mattress, single/double, legs or divan base, footboard optional",
)
