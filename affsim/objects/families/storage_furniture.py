"""StorageFurniture: a panel-built cabinet, wardrobe, dresser or bookcase.

Parts: per door ``door_<k>`` (open) and its ``door_handle_<k>`` (open); per drawer
``drawer_<k>`` (open; the drawer front), its ``drawer_handle_<k>`` (open) and
``drawer_box_<k>`` (contain; the tray behind the front); interior (contain; bottom,
back panel, shelves and dividers), carcass (none; sides and top), base (none; plinth or
legs).  Doors are numbered left to right, drawers row by row from the bottom, left to
right in a row; an object has only the doors and drawers its front shows.
Variants: the front is ``one-door``, ``two-doors``, ``drawers`` (a chest of drawers, one
or two columns), ``doors-over-drawers`` or ``shelves-over-doors`` (open shelves above a
cupboard); the base is a recessed ``plinth`` or four ``legs``; handles are ``bar`` or ``knob``.

Frame: x across the front, y from the front (-y) to the back (+y), z up.  Doors and
drawers are closed.

Joints: each door is a hinge ``door_<k>`` about the vertical line of its hinge edge (the
side away from its handle) on the carcass front plane, range :data:`DOOR_RANGE`; each
drawer a slide ``drawer_<k>`` along -y (out of the front), range 0 to
:data:`DRAWER_TRAVEL` of its box depth.  Each link carries its handle (and a drawer its
box); all are built and rest at 0, shut.
"""

from __future__ import annotations

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import BuildResult, Family, PartSpec
from affsim.objects.joints import Joint

FRONTS = ("one-door", "two-doors", "drawers", "doors-over-drawers", "shelves-over-doors")
BASES = ("plinth", "legs")
HANDLES = ("bar", "knob")

# (width, height, depth) ranges in metres per front layout.
_SIZES = {
    "one-door": ((0.4, 0.6), (0.5, 0.9), (0.35, 0.5)),
    "two-doors": ((0.7, 1.1), (0.8, 2.0), (0.4, 0.6)),
    "drawers": ((0.5, 1.2), (0.55, 1.2), (0.4, 0.55)),
    "doors-over-drawers": ((0.8, 1.2), (1.4, 2.0), (0.45, 0.6)),
    "shelves-over-doors": ((0.6, 1.0), (1.2, 2.0), (0.28, 0.4)),
}
_GAP = 0.003  # between neighbouring fronts
_BACK = 0.008  # hardboard back panel
DOOR_RANGE = (0.0, 1.9)  # rad: shut to 109 degrees
DRAWER_TRAVEL = 0.8  # share of a drawer box's depth it pulls out: the back stays in the runners
MAX_DOORS = 2  # two-doors, doors-over-drawers, shelves-over-doors
MAX_DRAWERS = 14  # a chest under 1.2 m at a 16 cm pitch has 7 rows, in 2 columns when wide


def _handle(kind: str, centre: np.ndarray, along: str, length: float) -> g.Shape:
    """A bar on two standoffs (``along`` "x" or "z") or a turned knob, sticking out along -y.

    ``centre`` is the handle's centre on the front face.
    """
    out = np.array([0.0, -1.0, 0.0])
    if kind == "knob":
        knob = g.lathe_solid(
            [[0.007, 0.0], [0.007, 0.014], [0.016, 0.022], [0.012, 0.032]], sections=16
        )
        return knob.rotated((1, 0, 0), np.pi / 2).translated(centre + 0.001 * -out)
    axis = np.array([1.0, 0.0, 0.0]) if along == "x" else np.array([0.0, 0.0, 1.0])
    bar_c = centre + 0.03 * out
    shapes = [g.cylinder(0.006, bar_c - axis * length / 2, bar_c + axis * length / 2, sections=12)]
    for s in (-1, 1):
        foot = centre + axis * s * (length / 2 - 0.012)
        shapes.append(g.cylinder(0.005, foot - 0.001 * out, foot + 0.03 * out, sections=10))
    return g.union(shapes)


def _drawer_box(x0: float, x1: float, y0: float, y1: float, z0: float, z1: float) -> g.Shape:
    """Open tray of 12 mm boards: floor, two sides and a back (the front is separate)."""
    w = 0.012
    return g.union(
        [
            g.box_between((x0, y0, z0), (x1, y1, z0 + w)),
            g.box_between((x0, y0, z0 + w), (x0 + w, y1, z1)),
            g.box_between((x1 - w, y0, z0 + w), (x1, y1, z1)),
            g.box_between((x0 + w, y1 - w, z0 + w), (x1 - w, y1, z1)),
        ]
    )


def _columns(lo: float, hi: float, n: int, divider: float) -> list[tuple[float, float]]:
    """Split [lo, hi] into n equal spans separated by ``divider``-wide gaps."""
    span = (hi - lo - (n - 1) * divider) / n
    return [(lo + i * (span + divider), lo + i * (span + divider) + span) for i in range(n)]


def build(rng: np.random.Generator) -> BuildResult:
    """Draw one piece of storage furniture.

    Args:
        rng: the only source of randomness.

    Returns:
        Shapes by part name, every drawn parameter plus ``"variant"``, and the doors'
        hinges and drawers' slides.
    """
    front = FRONTS[rng.integers(len(FRONTS))]
    base = BASES[rng.integers(len(BASES))]
    handle = HANDLES[rng.integers(len(HANDLES))]
    (w_lo, w_hi), (h_lo, h_hi), (d_lo, d_hi) = _SIZES[front]
    width = w_lo + rng.uniform() * (w_hi - w_lo)
    height = h_lo + rng.uniform() * (h_hi - h_lo)
    depth = d_lo + rng.uniform() * (d_hi - d_lo)
    t = rng.uniform(0.016, 0.022)  # board thickness
    base_h = rng.uniform(0.06, 0.1) if base == "plinth" else rng.uniform(0.1, 0.18)
    leg_r = rng.uniform(0.015, 0.025)
    bar_len = rng.uniform(0.1, 0.2)
    split = rng.uniform(0.2, 0.45)  # share of the inner height taken by the lower zone
    shelf_pitch = rng.uniform(0.28, 0.4)
    drawer_pitch = rng.uniform(0.16, 0.24)

    hw, zb = width / 2, base_h
    yf = -depth / 2 + t  # carcass front plane; fronts lie in front of it
    xi0, xi1, zi0, zi1 = -hw + t, hw - t, zb + t, height - t  # interior box
    yi1 = depth / 2 - _BACK
    carcass = [
        g.box_between((s * hw - (s > 0) * t, yf, zb), (s * hw + (s < 0) * t, depth / 2, zi1))
        for s in (-1, 1)
    ]
    carcass.append(g.box_between((-hw, yf, zi1), (hw, depth / 2, height)))
    interior = [
        g.box_between((xi0, yf, zb), (xi1, depth / 2, zi0)),
        g.box_between((xi0, yi1, zi0), (xi1, depth / 2, zi1)),
    ]
    links: dict[str, g.Shape] = {}  # the doors' and drawers' shapes by part name
    joints: list[Joint] = []
    y_face = -depth / 2  # outer face of every front

    def add_shelves(z0: float, z1: float) -> None:
        n = max(1, int((z1 - z0) / shelf_pitch))
        for z in np.linspace(z0, z1, n + 2)[1:-1]:
            interior.append(
                g.box_between((xi0, yf + 0.02, z - t / 2), (xi1, yi1 + 0.001, z + t / 2))
            )

    def add_doors(z0: float, z1: float, count: int) -> None:
        for k, (x0, x1) in enumerate(_columns(-hw, hw, count, _GAP)):
            name = f"door_{k}"
            links[name] = g.box_between(
                (x0 + _GAP / 2, y_face, z0 + _GAP / 2),
                (x1 - _GAP / 2, yf + 0.001, z1 - _GAP / 2),
            )
            # Handle by the free edge: the right edge of a single or left door, else the left.
            left_hinge = count == 1 or k == 0
            x_h = x1 - 0.05 if left_hinge else x0 + 0.05
            z_h = float(np.clip(1.0, z0 + 0.1 + bar_len / 2, z1 - 0.1 - bar_len / 2))
            links[f"door_handle_{k}"] = _handle(handle, np.array([x_h, y_face, z_h]), "z", bar_len)
            # Opening swings the free edge out to -y: about -z on a left hinge, +z on a right.
            x_pin = x0 + _GAP / 2 if left_hinge else x1 - _GAP / 2
            axis = (0.0, 0.0, -1.0 if left_hinge else 1.0)
            link = (name, f"door_handle_{k}")
            joints.append(Joint(name, "hinge", link, axis, (x_pin, yf, 0.0), DOOR_RANGE))

    def add_drawers(z0: float, z1: float) -> None:
        rows = max(1, round((z1 - z0) / drawer_pitch))
        cols = 2 if width > 0.9 else 1
        fronts_x = _columns(-hw, hw, cols, _GAP)
        inner_x = _columns(xi0, xi1, cols, t)
        if cols == 2:
            interior.append(g.box_between((-t / 2, yf, z0), (t / 2, yi1 + 0.001, z1)))
        if rows * cols > MAX_DRAWERS:  # a bug here: the part table has no row for the rest
            raise ValueError(f"{rows * cols} drawers drawn, the part table has {MAX_DRAWERS}")
        for fz0, fz1 in _columns(z0, z1, rows, _GAP):
            for (fx0, fx1), (ix0, ix1) in zip(fronts_x, inner_x, strict=True):
                k = sum(j.kind == "slide" for j in joints)
                link = (f"drawer_{k}", f"drawer_handle_{k}", f"drawer_box_{k}")
                links[link[0]] = g.box_between(
                    (fx0 + _GAP / 2, y_face, fz0), (fx1 - _GAP / 2, yf + 0.001, fz1)
                )
                c = np.array([(fx0 + fx1) / 2, y_face, (fz0 + fz1) / 2])
                length = min(bar_len, 0.6 * (fx1 - fx0))
                links[link[1]] = _handle(handle, c, "x", length)
                bz0, bz1 = max(fz0 + 0.01, zi0 + 0.001), min(fz1 - 0.03, zi1 - 0.001)
                y_box0, y_box1 = yf - 0.001, yi1 - 0.02
                links[link[2]] = _drawer_box(ix0 + 0.002, ix1 - 0.002, y_box0, y_box1, bz0, bz1)
                travel = DRAWER_TRAVEL * (y_box1 - y_box0)
                joints.append(Joint(link[0], "slide", link, (0.0, -1.0, 0.0), c, (0.0, travel)))

    z_split = zb + split * (height - zb)
    if front in ("one-door", "two-doors"):
        add_doors(zb, height, 1 if front == "one-door" else 2)
        add_shelves(zi0, zi1)
    elif front == "drawers":
        add_drawers(zb, height)
    else:
        interior.append(
            g.box_between((xi0, yf, z_split - t / 2), (xi1, yi1 + 0.001, z_split + t / 2))
        )
        if front == "doors-over-drawers":
            add_drawers(zb, z_split)
            add_doors(z_split, height, 2)
        else:
            add_doors(zb, z_split, 2)
        add_shelves(z_split, zi1)

    if base == "plinth":  # a ring of boards, the kick board set 4 cm back for the toes
        px0, px1, py0, py1, pz = -hw + 0.01, hw - 0.01, yf + 0.04, depth / 2 - 0.02, zb + 0.002
        base_shape = g.union(
            [
                g.box_between((px0, py0, 0.0), (px1, py0 + t, pz)),
                g.box_between((px0, py1 - t, 0.0), (px1, py1, pz)),
                g.box_between((px0, py0 + t, 0.0), (px0 + t, py1 - t, pz)),
                g.box_between((px1 - t, py0 + t, 0.0), (px1, py1 - t, pz)),
            ]
        )
    else:
        base_shape = g.union(
            [
                g.cylinder(
                    leg_r,
                    (sx * (hw - 0.05), sy * (depth / 2 - 0.05), 0.0),
                    (sx * (hw - 0.05), sy * (depth / 2 - 0.05), zb + 0.002),
                    sections=16,
                )
                for sx in (-1, 1)
                for sy in (-1, 1)
            ]
        )

    shapes = {
        "carcass": g.union(carcass),
        "interior": g.union(interior),
        "base": base_shape,
        **links,
    }
    params = {
        "variant": f"{front}/{base}/{handle}",
        "width": width,
        "height": height,
        "depth": depth,
        "board_thickness": t,
        "base_height": base_h,
        "leg_radius": leg_r,
        "handle_length": bar_len,
        "zone_split": split,
        "shelf_pitch": shelf_pitch,
        "drawer_pitch": drawer_pitch,
    }
    return shapes, params, tuple(joints)


def _numbered(kind: str, count: int, spec: PartSpec) -> dict[str, PartSpec]:
    return {f"{kind}_{k}": spec for k in range(count)}


FAMILY = Family(
    category="StorageFurniture",
    parts={
        **_numbered("door", MAX_DOORS, PartSpec(("open",), "mdf", "hinged door leaf")),
        **_numbered("drawer", MAX_DRAWERS, PartSpec(("open",), "mdf", "drawer front")),
        **_numbered("door_handle", MAX_DOORS, PartSpec(("open",), "aluminium", "bar pull or knob")),
        **_numbered(
            "drawer_handle", MAX_DRAWERS, PartSpec(("open",), "aluminium", "bar pull or knob")
        ),
        "interior": PartSpec(("contain",), "mdf", "bottom, back panel, shelves and dividers"),
        **_numbered(
            "drawer_box", MAX_DRAWERS, PartSpec(("contain",), "mdf", "tray behind the front")
        ),
        "carcass": PartSpec((), "mdf", "side panels and top"),
        "base": PartSpec((), "wood", "recessed plinth or four legs"),
    },
    size_range=(0.45, 2.05),
    variants=tuple(f"{f}/{b}/{h}" for f in FRONTS for b in BASES for h in HANDLES),
    build=build,
    description="cabinet/wardrobe/dresser/bookcase 0.5-2 m: doors, drawers, shelves over doors",
)
