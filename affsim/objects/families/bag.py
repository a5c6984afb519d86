"""Bag: a thin fabric shell with an open mouth and carry handles.

Parts: body (contain), opening (open: the band round the mouth, or the zip
edges of a duffel), handles (grasp, lift: straps, an arched handle, a grab
loop and shoulder straps).
Variants: ``tote`` (flared shell, two flat straps), ``handbag`` (tapered
shell, one round arched handle), ``duffel`` (lying shell with an open zip
slot on top, two round handles), ``backpack`` (upright rounded shell, top grab
loop and two padded shoulder straps).  Every bag is open, so the inside that
``contain`` refers to is real surface, not a sealed cavity.
"""

from __future__ import annotations

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import Family, PartSpec

VARIANTS = ("tote", "handbag", "duffel", "backpack")
CORNER_POINTS = 5  # outline points per rounded corner


def _outline(width: float, depth: float, radius: float, inset: float = 0.0) -> np.ndarray:
    """Rounded-rectangle outline (k, 2), optionally offset inward by ``inset``."""
    return g.rounded_rect(width - 2 * inset, depth - 2 * inset, radius - inset, CORNER_POINTS)


def _band(rings: list[np.ndarray], edges: list[int] | None = None) -> g.Shape:
    """Wall between rings [out0, in0, out1, in1] (each (k, 3)): one slab per edge.

    Each slab is the hull of an outline edge's outer and inner points at both
    stations, so a convex outline gives pieces that follow the wall exactly.
    """
    out0, in0, out1, in1 = rings
    k = len(out0)
    slabs = []
    for i in range(k) if edges is None else edges:
        j = (i + 1) % k
        pts = [r[m] for r in (out0, in0, out1, in1) for m in (i, j)]
        slabs.append(g.hull(np.asarray(pts)))
    return g.union(slabs)


def _at(outline: np.ndarray, z: float) -> np.ndarray:
    """Outline (k, 2) lifted to height ``z`` as (k, 3)."""
    return np.c_[outline, np.full(len(outline), z)]


def _edge(width: float, depth: float, radius: float, x: np.ndarray | float) -> np.ndarray:
    """Half-depth of a rounded rectangle at ``x`` (where its long edge or corner arc is)."""
    radius = np.minimum(radius, np.minimum(width, depth) / 2)  # as rounded_rect clamps it
    dx = np.maximum(np.abs(x) - (width / 2 - radius), 0.0)
    return depth / 2 - radius + np.sqrt(np.maximum(radius**2 - dx**2, 0.0))


def _sweep(path: np.ndarray, side: np.ndarray, section: np.ndarray) -> g.Shape:
    """Sweep a convex ``section`` (m, 2) along ``path`` (k, 3), one hull per segment.

    Section coordinates are along ``side`` (a fixed direction, kept square to
    the path) and along the path-and-side normal.  Faster than ``g.tube`` (no
    normal repair) and it also makes flat straps.
    """
    tangent = np.gradient(path, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    s = side - (tangent @ side)[:, None] * tangent
    s /= np.linalg.norm(s, axis=1, keepdims=True)
    o = np.cross(tangent, s)
    ring = path[:, None] + section[None, :, :1] * s[:, None] + section[None, :, 1:] * o[:, None]
    return g.union(g.hull(np.concatenate([ring[i], ring[i + 1]])) for i in range(len(path) - 1))


def _strap(path: np.ndarray, side: np.ndarray, side_size: float, other_size: float) -> g.Shape:
    """Flat strap: a ``side_size`` x ``other_size`` rectangle swept along ``path``."""
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float) * 0.5
    return _sweep(path, side, corners * [side_size, other_size])


def _rod(path: np.ndarray, radius: float, side=(0.0, 1.0, 0.0)) -> g.Shape:
    """Round handle of ``radius`` along ``path`` (12-sided section)."""
    t = np.linspace(0.0, 2 * np.pi, 12, endpoint=False)
    return _sweep(path, np.asarray(side, float), radius * np.c_[np.cos(t), np.sin(t)])


def _arch(x_half: float, z0: float, rise: float, drop: float, count: int = 14) -> np.ndarray:
    """(x, z) of a handle: down ``drop`` at each end, a half-ellipse of ``rise`` between."""
    s = np.linspace(0.0, np.pi, count)
    top = np.stack([-x_half * np.cos(s), z0 + rise * np.sin(s)], axis=1)
    return np.concatenate([[[-x_half, z0 - drop]], top, [[x_half, z0 - drop]]])


# Uniform ranges of every drawn parameter, per variant (metres, or ratios).
_COMMON = {"wall_thickness": (0.0018, 0.003), "mouth_band": (0.025, 0.045)}
RANGES: dict[str, dict[str, tuple[float, float]]] = {
    "tote": {
        **_COMMON, "width": (0.32, 0.44), "depth": (0.1, 0.18), "height": (0.28, 0.4),
        "taper": (0.05, 0.17), "pinch": (0.0, 0.25), "corner_radius": (0.012, 0.027),
        "handle_spacing": (0.1, 0.16), "handle_rise": (0.12, 0.24),
        "strap_width": (0.025, 0.04), "strap_thickness": (0.0025, 0.004),
    },
    "handbag": {
        **_COMMON, "width": (0.24, 0.34), "depth": (0.09, 0.15), "height": (0.17, 0.26),
        "taper": (-0.25, -0.1), "pinch": (0.1, 0.4), "corner_radius": (0.02, 0.04),
        "handle_rise": (0.08, 0.15), "handle_radius": (0.005, 0.008),
    },
    "backpack": {
        **_COMMON, "width": (0.27, 0.34), "depth": (0.15, 0.22), "height": (0.38, 0.48),
        "taper": (-0.12, 0.0), "pinch": (0.1, 0.3), "corner_radius": (0.04, 0.06),
        "loop_radius": (0.005, 0.008), "strap_width": (0.045, 0.065),
        "strap_thickness": (0.005, 0.008), "strap_bow": (0.02, 0.05),
    },
    "duffel": {
        "wall_thickness": _COMMON["wall_thickness"], "length": (0.42, 0.62), "depth": (0.22, 0.3),
        "height_ratio": (0.9, 1.1), "corner_ratio": (0.28, 0.42), "slot_width": (0.04, 0.07),
        "handle_radius": (0.008, 0.012), "handle_rise": (0.07, 0.12),
        "handle_spacing": (0.18, 0.28),
    },
}  # fmt: skip


def _upright(p: dict) -> tuple[g.Shape, g.Shape, g.Shape]:
    """Shell standing on its floor (body, opening band on top) and its handles."""
    width, depth, height, wall, radius = (
        p[k] for k in ("width", "depth", "height", "wall_thickness", "corner_radius")
    )
    z_rim = height - p["mouth_band"]
    w_top, d_top = width * (1 + p["taper"]), depth * (1 - p["pinch"])
    outer = [_outline(width, depth, radius), _outline(w_top, d_top, radius)]
    inner = [_outline(width, depth, radius, wall), _outline(w_top, d_top, radius, wall)]
    u = z_rim / height
    out_rim, in_rim = ((1 - u) * a + u * b for a, b in (outer, inner))
    body = _band([_at(outer[0], 0.0), _at(inner[0], 0.0), _at(out_rim, z_rim), _at(in_rim, z_rim)])
    floor = g.prism(inner[0] * 1.002, 0.0, 1.5 * wall)  # inside the walls: no coincident faces
    opening = _band(
        [_at(out_rim, z_rim), _at(in_rim, z_rim), _at(outer[1], height), _at(inner[1], height)]
    )
    if p["variant"] == "tote":
        handles = _tote_handles(p, d_top)
    elif p["variant"] == "handbag":
        r = p["handle_radius"]
        xz = _arch(0.5 * w_top - 0.6 * r, height, p["handle_rise"], 0.7 * p["mouth_band"])
        handles = _rod(np.c_[xz[:, 0], np.zeros(len(xz)), xz[:, 1]], r)  # ends in the end walls
    else:
        handles = _backpack_handles(p, w_top, d_top)
    return g.union([body, floor]), opening, handles


def _tote_handles(p: dict, d_top: float) -> g.Shape:
    """Two flat straps, one on each long wall, sewn on below the mouth."""
    depth, height, t = p["depth"], p["height"], p["strap_thickness"]
    xz = _arch(
        p["handle_spacing"] / 2, height, p["handle_rise"], 0.8 * p["mouth_band"] + p["strap_width"]
    )
    # Follow the (possibly pinched) wall, sitting on its outside.
    y_wall = depth / 2 + (d_top - depth) / 2 * np.minimum(xz[:, 1], height) / height
    straps = []
    for sign in (-1.0, 1.0):
        path = np.c_[xz[:, 0], sign * (y_wall + 0.5 * t - 0.4e-3), xz[:, 1]]
        straps.append(_strap(path, np.array([0.0, 1.0, 0.0]), t, p["strap_width"]))
    return g.union(straps)


def _backpack_handles(p: dict, w_top: float, d_top: float) -> g.Shape:
    """Grab loop over the back wall's top edge plus two bowed shoulder straps."""
    width, depth, height, t = p["width"], p["depth"], p["height"], p["strap_thickness"]
    xz = _arch(0.045, height, 0.05, 0.02)
    parts = [
        _rod(
            np.c_[xz[:, 0], np.full(len(xz), d_top / 2 - 0.6 * p["loop_radius"]), xz[:, 1]],
            p["loop_radius"],
        )
    ]
    z = np.linspace(0.06, height - 0.04, 12)
    u = (z - z[0]) / (z[-1] - z[0])
    f = z / height  # the outline is lofted linearly from floor to top
    w_z, d_z = width + (w_top - width) * f, depth + (d_top - depth) * f
    for sign in (-1.0, 1.0):
        x = sign * w_z * (0.3 - 0.17 * u)  # apart at the bottom, together at the top
        y = (
            _edge(w_z, d_z, p["corner_radius"], x)
            + 0.5 * t
            - 0.5e-3
            + p["strap_bow"] * np.sin(np.pi * u) ** 0.8
        )
        parts.append(_strap(np.c_[x, y, z], np.array([1.0, 0.0, 0.0]), p["strap_width"], t))
    return g.union(parts)


def _duffel(p: dict) -> tuple[g.Shape, g.Shape, g.Shape]:
    """Lying shell along x: walls with the top strip left open, end caps, two handles."""
    length, depth, wall, handle_r = p["length"], p["depth"], p["wall_thickness"], p["handle_radius"]
    height, radius = depth * p["height_ratio"], depth * p["corner_ratio"]
    # Outline in the (z, y) section: rounded_rect's x is the world height here.
    out2 = _outline(height, depth, radius)
    in2 = _outline(height, depth, radius, wall)

    def section(o: np.ndarray, x: float) -> np.ndarray:
        return np.c_[np.full(len(o), x), o[:, 1], height / 2 + o[:, 0]]

    rings = [section(o, x) for x in (-length / 2, length / 2) for o in (out2, in2)]
    # The zip slot: drop the outline edges across the top, keep their neighbours as its lips.
    mid = (out2 + np.roll(out2, -1, axis=0)) / 2
    half, k = p["slot_width"] / 2, len(out2)
    open_edges = [i for i in range(k) if mid[i, 0] > height / 2 - radius and abs(mid[i, 1]) < half]
    open_edges = open_edges or [int(np.argmax(mid[:, 0]))]
    lips = sorted({(min(open_edges) - 1) % k, (max(open_edges) + 1) % k} - set(open_edges))
    walls = [i for i in range(k) if i not in open_edges and i not in lips]
    caps = [  # end panels inside the walls' ends
        g.hull(np.concatenate([section(in2 * 1.002, x), section(in2 * 1.002, x + s * wall)]))
        for x, s in ((-length / 2, 1), (length / 2, -1))
    ]
    # Handles sit on the shoulders beside the slot, ends sunk into the wall.
    handles = []
    for sign in (-1.0, 1.0):
        y = sign * min(half + 0.012 + handle_r, depth / 2 - 0.4 * radius)
        z_surf = height / 2 + float(_edge(depth, height, radius, y))
        xz = _arch(p["handle_spacing"] / 2, z_surf, p["handle_rise"], 0.7 * handle_r)
        handles.append(_rod(np.c_[xz[:, 0], np.full(len(xz), y), xz[:, 1]], handle_r))
    return g.union([_band(rings, walls), *caps]), _band(rings, lips), g.union(handles)


def build(rng: np.random.Generator):
    """Draw a bag; returns shapes by part name and the drawn parameters."""
    variant = VARIANTS[rng.integers(len(VARIANTS))]
    params = {"variant": variant}
    params |= {k: rng.uniform(lo, hi) for k, (lo, hi) in RANGES[variant].items()}
    body, opening, handles = _duffel(params) if variant == "duffel" else _upright(params)
    return {"body": body, "opening": opening, "handles": handles}, params


FAMILY = Family(
    category="Bag",
    parts={
        "body": PartSpec(("contain",), "fabric", "walls and floor of the shell"),
        "opening": PartSpec(("open",), "fabric", "band round the mouth / zip edges"),
        "handles": PartSpec(("grasp", "lift"), "fabric", "straps, arched handle or grab loop"),
    },
    size_range=(0.22, 0.7),
    variants=VARIANTS,
    build=build,
    description="open fabric bag, 24-65 cm: tote, handbag, lying duffel or backpack",
)
