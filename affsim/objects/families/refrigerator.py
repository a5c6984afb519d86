"""Refrigerator: an insulated cabinet of one or two compartments behind hinged doors.

Parts: per door ``door_<k>`` (open), its pull ``door_handle_<k>`` (open) and the bins on
its inside ``door_bins_<k>`` (contain), k = 0 and, with two compartments, 1; liner,
shelves and crisper (contain); body (insulated walls, mullion, feet, hinges; no affordance).
Variants: layout ``single`` door (mini fridge to tall larder), ``top-freezer``,
``bottom-freezer`` or ``side-by-side``; ``bar`` or ``edge`` handles; doors ``closed`` or
some swung ``open``.  The front faces -y.

Joints: each door is a hinge ``door_<k>`` about the vertical line of its hinge edge on the
cabinet's front plane, carrying its handle and bins; range :data:`DOOR_RANGE`, value the
drawn swing, rest 0 (shut).  Door 0 is the left one (side-by-side) or the lower one.
"""

from __future__ import annotations

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import Family, PartSpec
from affsim.objects.joints import Joint

LAYOUTS = ("single", "top-freezer", "bottom-freezer", "side-by-side")
HANDLES = ("bar", "edge")
DOORS = ("closed", "open")
DOOR_RANGE = (0.0, 1.9)  # rad: shut to the widest drawn swing (109 degrees)
MAX_DOORS = 2  # compartments, each behind its own door
# (height range, width range) per layout, metres
SIZES = {
    "single": ((0.8, 1.85), (0.48, 0.65)),
    "top-freezer": ((1.45, 1.85), (0.55, 0.8)),
    "bottom-freezer": ((1.5, 1.9), (0.58, 0.8)),
    "side-by-side": ((1.7, 1.85), (0.83, 0.95)),
}

SHEET = 0.0015  # sheet-metal gauge of the hollow panels (the brief's minimum)
OV = 0.0005  # how far touching panels reach into each other: joints are buried, not coincident
LINER = 0.002  # plastic inner liner
GAP = 0.003  # clearance between neighbouring doors


def _tray(lo, hi, t: float = 0.003) -> g.Shape:
    """Open-topped box ``lo..hi`` (a crisper drawer or a door bin) from five slabs."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    return g.union([
        g.box_between((x0, y0, z0), (x1, y1, z0 + t)),
        g.box_between((x0, y0, z0 + t - OV), (x0 + t, y1, z1)),
        g.box_between((x1 - t, y0, z0 + t - OV), (x1, y1, z1)),
        g.box_between((x0 + t - OV, y0, z0 + t - OV), (x1 - t + OV, y0 + t, z1)),
        g.box_between((x0 + t - OV, y1 - t, z0 + t - OV), (x1 - t + OV, y1, z1)),
    ])


def _handle(kind: str, x: float, side: int, front: float, z0: float, z1: float,
            size: float, reach: float) -> g.Shape:
    """Vertical pull at the door's free edge ``x``; ``side`` points from the edge into the door."""
    if kind == "bar":  # round bar on two standoffs
        xb, y = x + side * 0.045, front - reach
        parts = [g.cylinder(size, (xb, y, z0), (xb, y, z1))]
        parts += [g.cylinder(0.7 * size, (xb, front + OV, z), (xb, y, z))
                  for z in (z0 + 0.03, z1 - 0.03)]
        return g.union(parts)
    # edge: a web along the edge carrying a plate that overhangs into the door face,
    # so fingers hook behind the plate
    xs = sorted((x + side * 0.004, x + side * 0.01))
    web = g.box_between((xs[0], front - reach, z0), (xs[1], front + OV, z1))
    xp = sorted((x + side * 0.004, x + side * 0.05))
    plate = g.box_between((xp[0], front - reach, z0), (xp[1], front - reach + size, z1))
    return g.union([web, plate])


def build(rng: np.random.Generator):
    layout = LAYOUTS[rng.integers(len(LAYOUTS))]
    handle = HANDLES[rng.integers(len(HANDLES))]
    door_state = DOORS[rng.integers(len(DOORS))]
    hinge_right = bool(rng.integers(2))
    (h_lo, h_hi), (w_lo, w_hi) = SIZES[layout]
    height = rng.uniform(h_lo, h_hi)
    width = rng.uniform(w_lo, w_hi)
    depth = rng.uniform(0.58, 0.72) * (0.85 if height < 1.2 else 1.0)  # mini fridges are shallow
    wall = rng.uniform(0.035, 0.055)
    door_t = rng.uniform(0.05, 0.075)
    base_h = rng.uniform(0.05, 0.1)
    foot_h = rng.uniform(0.01, 0.025)
    split = rng.uniform(0.0, 1.0)  # where the freezer divides off, mapped per layout below
    mullion = rng.uniform(0.04, 0.065)
    shelf_pitch = rng.uniform(0.26, 0.36)
    shelf_depth = rng.uniform(0.75, 0.92)
    bin_depth = rng.uniform(0.06, 0.09)
    handle_frac = rng.uniform(0.3, 0.6)
    handle_size = rng.uniform(0.009, 0.014)
    handle_reach = rng.uniform(0.03, 0.05)
    angles = rng.uniform(0.4, 1.9, size=2)
    second_open = rng.uniform() < 0.6

    w2, d2 = width / 2, depth / 2
    y0, yb = -d2 + door_t, d2 - wall  # cabinet front plane (behind the doors), inner back
    zb, zt = foot_h + base_h, height - wall  # inner floor and roof
    xi0, xi1 = -w2 + wall, w2 - wall
    body = [
        g.hollow_box((-w2, y0, foot_h), (xi0, d2, height)),
        g.hollow_box((xi1, y0, foot_h), (w2, d2, height)),
        g.hollow_box((xi0 - OV, y0, zt), (xi1 + OV, d2, height)),
        g.hollow_box((xi0 - OV, y0, foot_h), (xi1 + OV, d2, zb)),
        g.hollow_box((xi0 - OV, yb, zb - OV), (xi1 + OV, d2, zt + OV)),
        *(g.cylinder(0.02, (sx * (w2 - 0.05), y, 0.0), (sx * (w2 - 0.05), y, foot_h + OV))
          for sx in (-1, 1) for y in (y0 + 0.05, d2 - 0.06)),
    ]
    # Compartments as (inner lo, inner hi, door x0, x1, z0, z1, hinge sign, fresh?).
    sx = 1 if hinge_right else -1
    if layout == "side-by-side":
        xm = -w2 + (0.38 + 0.07 * split) * width
        body.append(g.hollow_box((xm - mullion / 2, y0, zb - OV), (xm + mullion / 2, yb + OV, zt + OV)))
        left = ((xi0, y0, zb), (xm - mullion / 2, yb, zt), -w2, xm - GAP / 2, zb, height, -1)
        right = ((xm + mullion / 2, y0, zb), (xi1, yb, zt), xm + GAP / 2, w2, zb, height, 1)
        comps = [(*left, False), (*right, True)]  # freezer on the left
    elif layout == "single":
        comps = [((xi0, y0, zb), (xi1, yb, zt), -w2, w2, zb, height, sx, True)]
    else:
        frac = (0.25 + 0.07 * split) if layout == "top-freezer" else (0.28 + 0.08 * split)
        zm = height - frac * height if layout == "top-freezer" else zb + frac * height
        body.append(g.hollow_box((xi0 - OV, y0, zm - mullion / 2), (xi1 + OV, yb + OV, zm + mullion / 2)))
        lower = ((xi0, y0, zb), (xi1, yb, zm - mullion / 2), -w2, w2, zb, zm - GAP / 2, sx)
        upper = ((xi0, y0, zm + mullion / 2), (xi1, yb, zt), -w2, w2, zm + GAP / 2, height, sx)
        fresh_low = layout == "top-freezer"
        comps = [(*lower, fresh_low), (*upper, not fresh_low)]

    liner, shelves, crisper = [], [], []
    links, joints = {}, []  # door k's shapes by part name; its hinge
    for k, (lo, hi, dx0, dx1, dz0, dz1, hinge, fresh) in enumerate(comps):
        liner.append(g.open_front_liner(lo, hi, LINER))
        (cx0, _, cz0), (cx1, _, cz1) = lo, hi
        sx0, sx1 = cx0 + LINER - OV, cx1 - LINER + OV
        y_front = yb - shelf_depth * (yb - y0 - bin_depth - 0.01)
        z_shelf, first = cz0 + LINER, 1  # no shelf lies on the floor ...
        if fresh and cz1 - cz0 > 0.7:  # ... unless it covers a crisper drawer
            z_shelf, first = z_shelf + 0.2, 0
            crisper.append(_tray((sx0 + 0.005, y_front, cz0 + LINER - OV),
                                 (sx1 - 0.005, yb - LINER - 0.01, z_shelf - 0.01)))
        n = max(2, int((cz1 - z_shelf) / shelf_pitch))
        for z in z_shelf + (cz1 - z_shelf) * np.arange(first, n) / n:
            shelves.append(g.box_between((sx0, y_front, z), (sx1, yb - LINER + OV, z + 0.005)))
        # Door with its bins and handle, modelled closed, then swung about the hinge line.
        xh = dx0 if hinge < 0 else dx1
        door = [g.hollow_box((dx0, -d2, dz0), (dx1, y0 + OV, dz1))]
        bin_z = np.linspace(cz0 + 0.08, cz1 - 0.2, max(1, int((cz1 - cz0) / 0.35)))
        door_bins = [_tray((cx0 + 0.02, y0, z), (cx1 - 0.02, y0 + bin_depth, z + 0.08))
                     for z in bin_z]
        length = min(handle_frac * (dz1 - dz0), 0.75)
        zc = float(np.clip(1.0, dz0 + length / 2 + 0.04, dz1 - length / 2 - 0.04))  # near waist
        pull = _handle(handle, dx1 if hinge < 0 else dx0, hinge, -d2, zc - length / 2,
                       zc + length / 2, handle_size, handle_reach)
        body += [g.cylinder(0.006, (xh - hinge * 0.012, y0, z), (xh - hinge * 0.012, y0, z + 0.03))
                 for z in (dz0 + 0.01, dz1 - 0.04)]  # hinge pins
        angles[k] *= door_state == "open" and (k == 0 or second_open)
        if angles[k]:
            turn = hinge * angles[k], (xh, y0, 0.0)
            door = [s.rotated((0, 0, 1), *turn) for s in door]
            door_bins = [s.rotated((0, 0, 1), *turn) for s in door_bins]
            pull = pull.rotated((0, 0, 1), *turn)
        link = {f"door_{k}": g.union(door), f"door_handle_{k}": pull,
                f"door_bins_{k}": g.union(door_bins)}
        links.update(link)
        # The door turned by hinge * angle about +z: opening is about hinge * z.
        joints.append(Joint(f"door_{k}", "hinge", tuple(link), axis=(0.0, 0.0, float(hinge)),
                            anchor=(xh, y0, 0.0), range=DOOR_RANGE, value=float(angles[k])))

    shapes = {"body": g.union(body), "liner": g.union(liner), "shelves": g.union(shelves),
              **links}
    if crisper:
        shapes["crisper"] = g.union(crisper)
    params = {
        "variant": f"{layout}/{handle}/{door_state}",
        "height": height, "width": width, "depth": depth, "wall": wall, "door_thickness": door_t,
        "base_height": base_h, "foot_height": foot_h, "split": split, "mullion": mullion,
        "shelf_pitch": shelf_pitch, "shelf_depth": shelf_depth, "bin_depth": bin_depth,
        "handle_fraction": handle_frac, "handle_size": handle_size,
        "handle_reach": handle_reach, "hinge_right": int(hinge_right),
        "door_angle_0": float(angles[0]),
        "door_angle_1": float(angles[1]) if len(comps) > 1 else 0.0,
    }
    return shapes, params, tuple(joints)


def _per_door(kind: str, spec: PartSpec) -> dict[str, PartSpec]:
    return {f"{kind}_{k}": spec for k in range(MAX_DOORS)}


FAMILY = Family(
    category="Refrigerator",
    parts={
        # Walls and doors are ~0.5 mm steel skins over foam; as 1.5 mm sheet boxes (the
        # minimum gauge) aluminium's density gives about the right mass.
        **_per_door("door", PartSpec(("open",), "aluminium", "hinged compartment door")),
        **_per_door("door_handle", PartSpec(("open",), "aluminium", "vertical bar or edge pull")),
        "liner": PartSpec(("contain",), "plastic", "inner liner of each compartment"),
        "shelves": PartSpec(("contain",), "glass", "glass shelves"),
        "crisper": PartSpec(("contain",), "plastic", "crisper drawer at the bottom"),
        **_per_door("door_bins", PartSpec(("contain",), "plastic", "bins inside the door")),
        "body": PartSpec((), "aluminium", "insulated walls, mullion, feet and hinge pins"),
    },
    size_range=(0.75, 1.95),
    variants=tuple(f"{lay}/{h}/{d}" for lay in LAYOUTS for h in HANDLES for d in DOORS),
    build=build,
    description="refrigerator, 0.8-1.9 m tall: single door, top/bottom freezer or side-by-side",
)
