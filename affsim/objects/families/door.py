"""Door: a closed wooden door leaf standing in its frame, with a handle on both faces.

Parts: panel (push; the leaf: slab, or stiles, rails and infill panels), glass (push; the
glazing of a glazed leaf), handle (open, pull; both sides), frame (none; jambs, head,
threshold, stops and hinges).
Variants: the handle is a ``lever`` on a backplate, a ``knob`` on a backplate or a
vertical pull ``bar``; the leaf is ``flat``, ``panelled`` or ``glazed`` (glass above a
panelled lower half).

Frame: the door plane is xz, x across the opening (hinges at -x), y through the door, z up.
"""

from __future__ import annotations

import itertools

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import BuildResult, Family, PartSpec
from affsim.objects.joints import Joint

HANDLES = ("lever", "knob", "bar")
LEAVES = ("flat", "panelled", "glazed")

_GAP = 0.003  # between leaf and frame
_SILL = 0.015  # threshold height; the leaf clears it by another 4 mm
LEAF_RANGE = (0.0, float(np.deg2rad(100.0)))  # rad: shut to just past square to the wall


def _framed_leaf(
    w: float,
    z0: float,
    z1: float,
    t: float,
    stile: float,
    bottom_rail: float,
    rows: int,
    cols: int,
    glass_from: float | None,
) -> tuple[g.Shape, g.Shape | None]:
    """Stiles and rails of full thickness around recessed infill panels.

    Above ``glass_from`` (if given) the top row holds a glass pane instead.

    Returns:
        (stiles, rails and infill; the glass or None).
    """
    x0, x1 = -w / 2, w / 2
    inner_z0, inner_z1 = z0 + bottom_rail, z1 - stile
    mid = 0.8 * stile  # intermediate rails and the mullion
    wood = [
        g.box_between((x0, -t / 2, z0), (x0 + stile, t / 2, z1)),
        g.box_between((x1 - stile, -t / 2, z0), (x1, t / 2, z1)),
    ]
    # Row boundaries: even rows below the glass, one glazed row above it.
    lower_top = glass_from if glass_from is not None else inner_z1
    edges = list(np.linspace(inner_z0, lower_top, rows + 1))
    if glass_from is not None:
        edges.append(inner_z1)
    rail_z = [(z0, inner_z0), (inner_z1, z1)]
    rail_z += [(e - mid / 2, e + mid / 2) for e in edges[1:-1]]
    wood += [
        g.box_between((x0 + stile - 0.002, -t / 2, a), (x1 - stile + 0.002, t / 2, b))
        for a, b in rail_z
    ]
    span = (w - 2 * stile - (cols - 1) * mid) / cols
    xs = [
        (x0 + stile + i * (span + mid), x0 + stile + i * (span + mid) + span) for i in range(cols)
    ]
    for a, b in itertools.pairwise(xs):  # mullions between the columns
        wood.append(
            g.box_between((a[1] - 0.002, -t / 2, inner_z0), (b[0] + 0.002, t / 2, inner_z1))
        )
    infill, glass = [], []
    for k, (za, zb) in enumerate(itertools.pairwise(edges)):
        za, zb = za + (mid / 2 if k > 0 else 0.0), zb - (mid / 2 if k < len(edges) - 2 else 0.0)
        glazed = glass_from is not None and k == len(edges) - 2
        thick = 0.006 if glazed else 0.4 * t  # the panels sit in grooves 5 mm deep
        for xa, xb in xs:
            piece = g.box_between(
                (xa - 0.005, -thick / 2, za - 0.005), (xb + 0.005, thick / 2, zb + 0.005)
            )
            (glass if glazed else infill).append(piece)
    return g.union(wood + infill), (g.union(glass) if glass else None)


def _handle(
    kind: str, x: float, z: float, t: float, size: float, plate: tuple[float, float]
) -> g.Shape:
    """Handles on both faces of the leaf; ``x, z`` is the spindle (or bar centre).

    Levers and knobs sit on a long backplate (``plate`` = width, height) with a keyhole
    escutcheon below the spindle; a bar is ``size`` long on two standoffs.
    """
    shapes = []
    pw, ph = plate
    for s in (-1, 1):  # s: which face, outward normal (0, s, 0)
        face = s * t / 2
        if kind == "bar":
            y_bar = face + s * 0.065
            shapes.append(
                g.cylinder(0.017, (x, y_bar, z - size / 2), (x, y_bar, z + size / 2), sections=16)
            )
            for dz in (-1, 1):
                zz = z + dz * (size / 2 - 0.05)
                shapes.append(
                    g.cylinder(0.01, (x, face - s * 0.001, zz), (x, y_bar, zz), sections=12)
                )
            continue
        y0 = face + s * 0.01  # plate front
        # The spindle sits a third of the way down the plate, the keyhole below it.
        shapes.append(
            g.box_between(
                (x - pw / 2, min(face, y0) - 0.0005, z - 0.65 * ph),
                (x + pw / 2, max(face, y0) + 0.0005, z + 0.35 * ph),
            )
        )
        shapes.append(
            g.cylinder(
                0.012, (x, y0 - s * 0.001, z - 0.45 * ph), (x, y0 + s * 0.004, z - 0.45 * ph)
            )
        )
        if kind == "lever":
            neck_end = y0 + s * 0.05
            shapes.append(g.cylinder(0.012, (x, y0 - s * 0.001, z), (x, neck_end + s * 0.01, z)))
            # The lever points toward the hinges (-x), as levers usually do.
            shapes.append(
                g.capsule(0.011, (x + 0.005, neck_end, z), (x - size, neck_end, z - 0.004))
            )
        else:
            knob = g.lathe_solid(
                [[0.011, 0.0], [0.009, 0.03], [size, 0.045], [size, 0.058], [0.6 * size, 0.068]],
                sections=24,
            )
            # Lathe axis +z -> outward: rotate about x by -s*90 deg.
            shapes.append(
                knob.rotated((1, 0, 0), -s * np.pi / 2).translated((x, y0 - s * 0.001, z))
            )
    return g.union(shapes)


def build(rng: np.random.Generator) -> BuildResult:
    """Draw one door.

    Args:
        rng: the only source of randomness.

    Returns:
        Shapes by part name, and every drawn parameter plus ``"variant"``.
    """
    handle = HANDLES[rng.integers(len(HANDLES))]
    leaf = LEAVES[rng.integers(len(LEAVES))]
    leaf_h = rng.uniform(1.95, 2.1)
    leaf_w = rng.uniform(0.7, 0.95)
    leaf_t = rng.uniform(0.035, 0.045)
    jamb_t = rng.uniform(0.03, 0.045)
    frame_d = rng.uniform(0.08, 0.13)  # wall depth the jambs line
    handle_z = rng.uniform(0.95, 1.05)
    backset = rng.uniform(0.06, 0.07)  # spindle to the leaf's latch edge
    u_size = rng.uniform()
    size = {
        "lever": 0.12 + 0.04 * u_size,
        "knob": 0.028 + 0.006 * u_size,
        "bar": 0.4 + 0.5 * u_size,
    }[handle]
    stile = rng.uniform(0.09, 0.13)
    bottom_rail = rng.uniform(0.15, 0.22)
    rows = int(rng.integers(2, 5))
    cols = int(rng.integers(1, 3))
    glass_frac = rng.uniform(0.4, 0.6)  # glazed share of the leaf height
    plate_w = rng.uniform(0.05, 0.065)
    plate_h = rng.uniform(0.24, 0.29)

    z0 = _SILL + 0.004
    z1 = z0 + leaf_h
    shapes: dict[str, g.Shape] = {}
    if leaf == "flat":
        shapes["panel"] = g.box_between(
            (-leaf_w / 2, -leaf_t / 2, z0), (leaf_w / 2, leaf_t / 2, z1)
        )
    else:
        glass_from = z1 - glass_frac * leaf_h if leaf == "glazed" else None
        n_rows = max(1, rows - 2) if leaf == "glazed" else rows
        wood, glass = _framed_leaf(
            leaf_w, z0, z1, leaf_t, stile, bottom_rail, n_rows, cols, glass_from
        )
        shapes["panel"] = wood
        if glass is not None:
            shapes["glass"] = glass
    hx = leaf_w / 2 - backset
    shapes["handle"] = _handle(handle, hx, handle_z, leaf_t, size, (plate_w, plate_h))

    # Frame: jambs, head, threshold, a stop strip behind the leaf, three hinges.
    xo, fy, top = leaf_w / 2 + _GAP, frame_d / 2, z1 + _GAP
    frame = [
        g.box_between(
            (s * xo - (s < 0) * jamb_t, -fy, 0.0), (s * xo + (s > 0) * jamb_t, fy, top + jamb_t)
        )
        for s in (-1, 1)
    ]
    frame.append(g.box_between((-xo - 0.001, -fy, top), (xo + 0.001, fy, top + jamb_t)))
    frame.append(g.box_between((-xo - 0.001, -fy, 0.0), (xo + 0.001, fy, _SILL)))
    ys = (leaf_t / 2 + 0.001, leaf_t / 2 + 0.013)
    for s in (-1, 1):
        frame.append(
            g.box_between(
                (s * xo - (s > 0) * 0.012, ys[0], _SILL), (s * xo + (s < 0) * 0.012, ys[1], top)
            )
        )
    frame.append(g.box_between((-xo + 0.002, ys[0], top - 0.012), (xo - 0.002, ys[1], top)))
    for hz in (z0 + 0.25, (z0 + z1) / 2, z1 - 0.2):
        frame.append(
            g.cylinder(
                0.007,
                (-leaf_w / 2 - _GAP / 2, -leaf_t / 2 - 0.004, hz - 0.05),
                (-leaf_w / 2 - _GAP / 2, -leaf_t / 2 - 0.004, hz + 0.05),
                sections=12,
            )
        )
    shapes["frame"] = g.union(frame)

    params = {
        "variant": f"{handle}/{leaf}",
        "leaf_height": leaf_h,
        "leaf_width": leaf_w,
        "leaf_thickness": leaf_t,
        "jamb_thickness": jamb_t,
        "frame_depth": frame_d,
        "handle_height": handle_z,
        "backset": backset,
        "handle_size": size,
        "stile_width": stile,
        "bottom_rail": bottom_rail,
        "panel_rows": rows,
        "panel_columns": cols,
        "glass_fraction": glass_frac,
        "plate_width": plate_w,
        "plate_height": plate_h,
    }
    # The leaf swings on the frame's hinge pins, away from the stop strip behind
    # it (toward -y): its free (+x) edge turns toward -y, about -z.
    pins = (-leaf_w / 2 - _GAP / 2, -leaf_t / 2 - 0.004, 0.0)
    leaf_parts = tuple(p for p in ("panel", "glass", "handle") if p in shapes)
    leaf_joint = Joint("leaf", "hinge", leaf_parts, axis=(0.0, 0.0, -1.0), anchor=pins, range=LEAF_RANGE)
    return shapes, params, (leaf_joint,)


FAMILY = Family(
    category="Door",
    parts={
        "panel": PartSpec(("push",), "wood", "door leaf"),
        "glass": PartSpec(("push",), "glass", "glazing of a glazed leaf"),
        "handle": PartSpec(("open", "pull"), "aluminium", "lever, knob or pull bar on both faces"),
        "frame": PartSpec((), "wood", "jambs, head, threshold, stops and hinges"),
    },
    size_range=(1.9, 2.2),
    variants=tuple(f"{h}/{leaf}" for h in HANDLES for leaf in LEAVES),
    build=build,
    description="door 0.7-0.95 x 1.95-2.1 m in a frame, lever/knob/bar, flat/panelled/glazed",
)
