"""Knife: a flat steel blade with a point, on a wooden handle, lying flat on the table.

Parts: handle (grasp), blade (cut), tip (stab, the last 15-20% of the blade),
bolster (none, a steel collar some knives have between handle and blade).
Variants: the blade is a ``chef`` knife (curved belly, dropped point), a short
``paring`` knife, a long serrated ``bread`` knife or a tall square ``cleaver``;
the handle is ``straight``, ``contoured`` (finger bulge, flared butt) or
``round``; with or without a bolster.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull

from affsim.objects import geometry as g
from affsim.objects.family import Family, PartSpec
from affsim.objects.materials import density

BLADES = ("chef", "paring", "bread", "cleaver")
BLADE_ODDS = (0.35, 0.25, 0.25, 0.15)  # cleavers are the rare kind in a kitchen drawer
HANDLES = ("straight", "contoured", "round")
BOLSTERS = ("bolster", "plain")
# Per blade: (total length, blade share of it, blade height at the heel, spine thickness), metres.
RANGES = {
    "chef": ((0.24, 0.295), (0.57, 0.63), (0.038, 0.05), (0.0018, 0.0026)),
    "paring": ((0.205, 0.23), (0.42, 0.48), (0.017, 0.024), (0.0014, 0.0019)),
    "bread": ((0.26, 0.295), (0.6, 0.65), (0.025, 0.032), (0.0016, 0.0022)),
    "cleaver": ((0.24, 0.295), (0.55, 0.6), (0.07, 0.095), (0.003, 0.0045)),
}
EDGE = 0.0003  # m: thickness left at the cutting edge


def _lerp(bounds: tuple[float, float], t: float) -> float:
    return bounds[0] + t * (bounds[1] - bounds[0])


def _blade_edges(
    kind: str, u: np.ndarray, height: float, shape: dict
) -> tuple[np.ndarray, np.ndarray]:
    """Spine and edge y (spine at y = 0 over the heel) along the blade, u = 0 heel .. 1 point."""
    drop, belly_start, belly_power = shape["tip_drop"], shape["belly_start"], shape["belly_power"]
    if kind == "cleaver":
        spine = -0.15 * height * np.clip((u - 0.93) / 0.07, 0, 1) ** 2  # rounded front corner
        edge = -height + 0.08 * height * np.clip((u - belly_start) / (1 - belly_start), 0, 1) ** 2
        return spine, edge
    start = 0.85 if kind == "bread" else 0.55
    spine = -drop * height * np.clip((u - start) / (1 - start), 0, 1) ** 2
    rise = np.clip((u - belly_start) / (1 - belly_start), 0, 1) ** belly_power
    edge = -height + (1 - drop) * height * rise
    return np.maximum(spine, edge + 0.0008), edge


def _blade_rings(
    kind: str, length: float, height: float, spine_t: float, shape: dict
) -> tuple[np.ndarray, int]:
    """(k, 4, 3) trapezoid cross-sections of a flat-ground blade along +x."""
    # Bread knives: two rings per serration along the straight edge, then the tip.
    count = 2 * int(length * shape["belly_start"] / shape["pitch"]) + 1
    u = np.linspace(0, 1, 28)
    if kind == "bread":
        u = np.r_[
            np.linspace(0, shape["belly_start"], count), np.linspace(shape["belly_start"], 1, 9)
        ]
    tip_u = 1 - shape["tip_fraction"]
    u = np.unique(np.concatenate([u, [tip_u]]))
    spine, edge = _blade_edges(kind, u, height, shape)
    if kind == "bread":  # sawtooth serrations (a triangle wave) on the straight part of the edge
        pitch = 2 * length * shape["belly_start"] / (count - 1)
        wave = 1 - np.abs(2 * np.mod(u * length / pitch, 1.0) - 1)
        edge = edge + shape["serration"] * wave * (u < shape["belly_start"])
    ts = np.maximum(spine_t * (1 - (0.45 if kind == "cleaver" else 0.7) * u), 2 * EDGE)
    x = np.where(u == 0, -0.004, u * length)  # the heel ring starts inside the handle
    # Trapezoid: spine top, spine bottom, edge bottom, edge top.
    y = np.stack([spine, spine, edge, edge], 1)
    z = np.stack([ts, -ts, np.full_like(ts, -EDGE), np.full_like(ts, EDGE)], 1) / 2
    rings = np.stack([np.broadcast_to(x[:, None], y.shape), y, z], -1)
    return rings, int(np.searchsorted(u, tip_u))


def _section(x: float, yc: float, outline: np.ndarray, sy: float, sz: float) -> np.ndarray:
    """(16, 3) ring at ``x``: the (16, 2) outline scaled by (sy, sz), centred at y = yc."""
    return np.c_[np.full(len(outline), x), yc + sy * outline[:, 0], sz * outline[:, 1]]


def _handle_rings(
    style: str, x0: float, x1: float, width: float, thick: float, yc: float, exponent: float
) -> np.ndarray:
    """(k, 16, 3) superellipse cross-sections from the butt (x0) to the front (x1)."""
    v = np.linspace(0, 1, 15)
    if style == "contoured":  # bulge for the palm, dip before the front, flared butt
        s = (
            0.9
            + 0.14 * np.sin(np.pi * v)
            - 0.08 * np.exp(-(((v - 0.85) / 0.08) ** 2))
            + 0.1 * (1 - v) ** 8
        )
    elif style == "round":
        s = 1.05 - 0.12 * v
    else:
        s = np.ones_like(v)
    s = s * np.sqrt(np.clip(1 - ((0.07 - v) / 0.07).clip(0) ** 2, 0.2, 1))  # rounded butt
    # Every other point of 32: no vertex at the very bottom, so the handle lies on a flat.
    outline = g.superellipse(width / 2, thick / 2, 2.0 if style == "round" else exponent, 32)[1::2]
    return np.stack(
        [_section(x, yc, outline, si, si) for x, si in zip(x0 + v * (x1 - x0), s, strict=True)]
    )


def _rest_flat(shapes: dict[str, g.Shape], margin: float = 0.001) -> dict[str, g.Shape]:
    """Turn the knife onto the face of its convex hull it settles on when laid flat.

    The blade is thinner than the handle and its steel outweighs the wood, so
    a knife on a table leans from the handle's underside onto the blade's flat.
    Of the hull faces within 20 degrees of lying flat, take the flattest that
    holds the centre of mass by ``margin`` (else the one holding it best), so
    that it starts at rest rather than balanced on the edge of a face.
    """
    mass = com = 0.0
    for name, shape in shapes.items():
        for piece in shape.pieces:
            m = piece.volume * density(FAMILY_PARTS[name].material)
            mass, com = mass + m, com + m * piece.center_mass
    com = com / mass
    verts = np.concatenate([s.mesh.vertices for s in shapes.values()])
    planes = np.unique(ConvexHull(verts).equations.round(9), axis=0)
    best = (-np.inf, None)
    for plane in planes[np.argsort(planes[:, 2])]:
        n = plane[:3] / np.linalg.norm(plane[:3])
        if n[2] > -np.cos(np.radians(20)):
            break
        basis = g.frame_from_z(n)[:, :2]
        face = verts[np.abs(verts @ plane[:3] + plane[3]) < 1e-7] @ basis
        if len(face) < 3 or np.ptp(face, axis=0).min() < 1e-6:
            continue  # an edge-on sliver
        eq = ConvexHull(face).equations
        hold = -np.max(eq[:, :2] @ (com @ basis) + eq[:, 2])  # distance inside the face
        if hold > best[0]:
            best = (hold, n)
        if hold >= margin:
            break
    n = best[1]
    axis = np.cross(n, [0.0, 0.0, -1.0]) if n is not None else np.zeros(3)
    if np.linalg.norm(axis) < 1e-9:
        return shapes
    angle = np.arccos(np.clip(-n[2], -1.0, 1.0))
    return {k: s.rotated(axis / np.linalg.norm(axis), angle, com) for k, s in shapes.items()}


def build(rng: np.random.Generator):
    kind = BLADES[rng.choice(len(BLADES), p=BLADE_ODDS)]
    style = HANDLES[rng.integers(len(HANDLES))]
    bolster = BOLSTERS[rng.integers(2)] if kind != "cleaver" else "plain"
    length_r, share_r, height_r, spine_r = RANGES[kind]
    total = _lerp(length_r, rng.uniform())
    blade_len = total * _lerp(share_r, rng.uniform())
    height = _lerp(height_r, rng.uniform())
    spine_t = _lerp(spine_r, rng.uniform())
    shape = {
        "tip_fraction": rng.uniform(0.15, 0.2),
        "tip_drop": rng.uniform(0.55, 0.7) if kind != "bread" else rng.uniform(0.35, 0.5),
        "belly_start": rng.uniform(0.35, 0.5)
        if kind in ("chef", "paring")
        else rng.uniform(0.88, 0.93),
        "belly_power": rng.uniform(1.8, 2.6),
        "pitch": rng.uniform(0.006, 0.008),
        "serration": rng.uniform(0.0008, 0.0012) if kind == "bread" else 0.0,
    }
    width = rng.uniform(0.016, 0.02) if kind == "paring" else rng.uniform(0.022, 0.028)
    thick = width * (rng.uniform(0.68, 0.82) if style != "round" else rng.uniform(0.88, 0.95))
    exponent = rng.uniform(2.4, 4.0)
    bolster_len = rng.uniform(0.008, 0.014) if bolster == "bolster" else 0.0

    rings, tip_at = _blade_rings(kind, blade_len, height, spine_t, shape)
    yc = -0.4 * width  # the handle lines up with the spine, the edge hangs below it
    handle_len = total - blade_len - bolster_len
    butt, front = -handle_len - bolster_len, -bolster_len + 0.002
    shapes = {
        "handle": g.loft(_handle_rings(style, butt, front, width, thick, yc, exponent)),
        "blade": g.loft(rings[: tip_at + 1], cap_end=False),
        "tip": g.loft(rings[tip_at:], cap_start=False),
    }
    if bolster == "bolster":
        outline = g.superellipse(width / 2, thick / 2, exponent, 32)[1::2]
        scale = [(1.06, 1.06), (1.04, 1.0), (0.9, 2.2 * spine_t / thick)]
        xs = (-bolster_len, -0.3 * bolster_len, 0.003)
        sections = [_section(x, yc, outline, *sc) for x, sc in zip(xs, scale, strict=True)]
        shapes["bolster"] = g.loft(np.stack(sections))
    shapes = _rest_flat(shapes)

    params = {
        "variant": f"{kind}/{style}-handle/{bolster}",
        "total_length": total,
        "blade_length": blade_len,
        "handle_length": handle_len,
        "blade_height": height,
        "spine_thickness": spine_t,
        "handle_width": width,
        "handle_thickness": thick,
        "handle_exponent": exponent,
        "bolster_length": bolster_len,
        **shape,
    }
    return shapes, params


FAMILY_PARTS = {
    "handle": PartSpec(("grasp",), "wood", "grip scales from the butt to the bolster"),
    "blade": PartSpec(("cut",), "steel", "flat-ground blade from heel to the tip zone"),
    "tip": PartSpec(("stab",), "steel", "last 15-20% of the blade, ending in the point"),
    "bolster": PartSpec((), "steel", "collar between handle and blade (some variants)"),
}

FAMILY = Family(
    category="Knife",
    parts=FAMILY_PARTS,
    size_range=(0.20, 0.30),
    # Cleavers have no bolster.
    variants=tuple(
        f"{k}/{h}-handle/{b}" for k in BLADES for h in HANDLES for b in BOLSTERS[k == "cleaver" :]
    ),
    build=build,
    description="kitchen knife lying flat, 20.5-29.5 cm, chef/paring/bread/cleaver, 3 handle shapes",
)
