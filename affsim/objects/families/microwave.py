"""Microwave: a countertop oven with a side-hinged window door and a control panel.

Parts: door (open), window (open), handle or release button (open), cavity (contain:
liner and turntable hub), turntable (contain), top (support), body (walls, electronics
bay, feet, hinges) and controls (panel, keys or dials), the last two without affordance.
Variants: the door opens with a vertical ``bar``, an edge ``grip`` or a ``button`` on the
panel; the panel has a ``keypad`` or two ``dials``; the door is ``closed`` or swung ``open``.
The front faces -y; the door hinges on its left edge, the panel is on the right.
"""

from __future__ import annotations

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import Family, PartSpec
from affsim.objects.joints import Joint

OPENERS = ("bar", "grip", "button")
DOOR_RANGE = (0.0, 1.9)  # rad: shut to the widest drawn swing (109 degrees)
CONTROLS = ("keypad", "dials")
DOORS = ("closed", "open")

SHEET = 0.0015  # sheet-metal gauge of walls and hollow panels (the brief's minimum)
OV = 0.0005  # how far touching panels reach into each other: joints are buried, not coincident


def _door_handle(kind: str, x: float, front: float, z0: float, z1: float,
                 size: float, reach: float) -> g.Shape:
    """A vertical pull at the door's free edge ``x``, standing in front of y = ``front``."""
    if kind == "bar":  # round bar on two standoffs
        xb, y = x - 0.03, front - reach
        parts = [g.cylinder(size, (xb, y, z0), (xb, y, z1))]
        parts += [g.cylinder(0.7 * size, (xb, front + OV, z), (xb, y, z))
                  for z in (z0 + 0.02, z1 - 0.02)]
        return g.union(parts)
    # grip: a web along the edge carrying a plate that overhangs toward the hinge,
    # so fingers hook behind the plate
    web = g.box_between((x - 0.008, front - reach, z0), (x - 0.002, front + OV, z1))
    plate = g.box_between((x - 0.04, front - reach, z0),
                          (x - 0.002, front - reach + size, z1))
    return g.union([web, plate])


def _controls(kind: str, lo, hi) -> g.Shape:
    """Hollow panel ``lo..hi`` over the bay front with a display and a keypad or two dials."""
    (x0, y, z0), (x1, _, z1) = lo, hi
    xc, w, h = (x0 + x1) / 2, x1 - x0, z1 - z0
    parts = [g.hollow_box(lo, hi),
             g.box_between((x0 + 0.15 * w, y - 0.0015, z1 - 0.25 * h),
                           (x1 - 0.15 * w, y + OV, z1 - 0.12 * h))]  # display
    if kind == "keypad":  # 4 rows of 3 keys, scaled to the panel so they clear the button
        kw, kh = 0.22 * w, 0.06 * h
        for zk in z1 - 0.32 * h - 0.1 * h * np.arange(4):
            parts += [g.box_between((xk - kw / 2, y - 0.003, zk - kh), (xk + kw / 2, y + OV, zk))
                      for xk in xc + np.array([-0.3, 0.0, 0.3]) * w]
    else:
        for zk in (z1 - 0.38 * h, z1 - 0.62 * h):
            parts.append(g.cylinder(0.18 * w, (xc, y + OV, zk), (xc, y - 0.015, zk)))
            parts.append(g.box_between((xc - 0.004, y - 0.025, zk - 0.16 * w),
                                       (xc + 0.004, y - 0.014, zk + 0.16 * w)))  # finger ridge
    return g.union(parts)


def build(rng: np.random.Generator):
    opener = OPENERS[rng.integers(len(OPENERS))]
    controls = CONTROLS[rng.integers(len(CONTROLS))]
    door_state = DOORS[rng.integers(len(DOORS))]
    width = rng.uniform(0.44, 0.56)
    height = rng.uniform(0.26, 0.34)
    depth = rng.uniform(0.34, 0.46)
    panel_w = rng.uniform(0.1, 0.14)
    door_t = rng.uniform(0.03, 0.05)
    foot_h = rng.uniform(0.008, 0.02)
    window_w = rng.uniform(0.55, 0.75)  # fractions of the door face
    window_h = rng.uniform(0.5, 0.72)
    handle_frac = rng.uniform(0.5, 0.8)
    handle_size = rng.uniform(0.007, 0.012)
    handle_reach = rng.uniform(0.02, 0.035)
    turntable_frac = rng.uniform(0.8, 0.95)
    angle = rng.uniform(0.35, 1.9) if door_state == "open" else 0.0

    w2, d2 = width / 2, depth / 2
    y0 = -d2 + door_t  # case front plane, behind the door
    xc = w2 - panel_w  # the cavity's right wall is the electronics bay's left side
    z_roof = height - SHEET
    body = [
        g.box_between((-w2, y0, foot_h), (-w2 + SHEET, d2, z_roof + OV)),
        g.box_between((-w2 + SHEET - OV, y0, foot_h), (xc + OV, d2 - SHEET + OV, foot_h + SHEET)),
        g.box_between((-w2 + SHEET - OV, d2 - SHEET, foot_h), (xc + OV, d2, z_roof + OV)),
        g.hollow_box((xc, y0, foot_h), (w2, d2, z_roof + OV)),
        *(g.cylinder(0.012, (x, y, 0.0), (x, y, foot_h + OV))
          for x in (-w2 + 0.04, w2 - 0.04) for y in (y0 + 0.04, d2 - 0.04)),
        *(g.cylinder(0.004, (-w2 + 0.004, y0, z), (-w2 + 0.004, y0, z + 0.03))
          for z in (foot_h + 0.015, z_roof - 0.045)),  # hinge pins
    ]
    top = g.box_between((-w2, y0, z_roof), (w2, d2, height))
    lo, hi = (-w2 + SHEET, y0, foot_h + SHEET), (xc, d2 - SHEET, z_roof)
    floor = lo[2] + SHEET
    cx, cy = (lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2
    tt_r = 0.5 * turntable_frac * min(hi[0] - lo[0], hi[1] - lo[1])
    cavity = g.union([g.open_front_liner(lo, hi, SHEET),
                      g.cylinder(0.02, (cx, cy, floor - OV), (cx, cy, floor + 0.012))])
    turntable = g.cylinder(tt_r, (cx, cy, floor + 0.012 - OV), (cx, cy, floor + 0.018), sections=48)

    dx1 = xc - 0.002
    dz0, dz1 = foot_h, height
    door = g.hollow_box((-w2, -d2, dz0), (dx1, y0 + OV, dz1))
    wx = -w2 + 0.45 * (dx1 + w2)  # the window sits toward the hinge, away from the handle
    ww, wh, wz = window_w * (dx1 + w2), window_h * (dz1 - dz0), (dz0 + dz1) / 2
    window = g.box_between((wx - ww / 2, -d2 - 0.002, wz - wh / 2),
                           (wx + ww / 2, -d2 + OV, wz + wh / 2))
    swing = {"door": door, "window": window}
    hz = handle_frac * (dz1 - dz0) / 2
    if opener != "button":
        swing["handle"] = _door_handle(opener, dx1, -d2, wz - hz, wz + hz,
                                       handle_size, handle_reach)
    # The door and what it carries are modelled closed, then swung about the hinge line.
    shapes = {k: s.rotated((0, 0, 1), -angle, (-w2, y0, 0.0)) if angle else s
              for k, s in swing.items()}
    if opener == "button":
        shapes["button"] = g.box_between((xc + 0.2 * panel_w, -d2 - 0.008, dz0 + 0.025),
                                         (w2 - 0.2 * panel_w, -d2 + OV, dz0 + 0.055))
    shapes.update({
        "cavity": cavity, "turntable": turntable, "top": top, "body": g.union(body),
        "controls": _controls(controls, (xc + 0.002, -d2, dz0), (w2, y0 + OV, dz1)),
    })
    params = {
        "variant": f"{opener}/{controls}/{door_state}",
        "width": width, "height": height, "depth": depth, "panel_width": panel_w,
        "door_thickness": door_t, "foot_height": foot_h, "window_width": window_w,
        "window_height": window_h, "handle_fraction": handle_frac, "handle_size": handle_size,
        "handle_reach": handle_reach, "turntable_fraction": turntable_frac, "door_angle": angle,
    }
    # The door turns about the hinge line by -angle about +z: opening is about -z.
    door_joint = Joint("door", "hinge", tuple(swing), axis=(0.0, 0.0, -1.0),
                       anchor=(-w2, y0, 0.0), range=DOOR_RANGE, value=angle)
    return shapes, params, (door_joint,)


FAMILY = Family(
    category="Microwave",
    parts={
        "door": PartSpec(("open",), "plastic", "side-hinged door frame"),
        "window": PartSpec(("open",), "glass", "viewing window in the door"),
        "handle": PartSpec(("open",), "plastic", "vertical bar or edge grip on the door"),
        "button": PartSpec(("open",), "plastic", "door-release push button on the panel"),
        "cavity": PartSpec(("contain",), "steel", "oven cavity liner and turntable hub"),
        "turntable": PartSpec(("contain",), "glass", "glass turntable plate"),
        "top": PartSpec(("support",), "aluminium", "top of the case"),
        # Real cases are ~0.6 mm painted steel; at the 1.5 mm minimum sheet, aluminium's
        # density gives about the right mass.
        "body": PartSpec((), "aluminium", "side, floor and back walls, bay, feet, hinges"),
        "controls": PartSpec((), "plastic", "control panel face, display, keys or dials"),
    },
    size_range=(0.4, 1.0),
    variants=tuple(f"{o}/{c}/{d}" for o in OPENERS for c in CONTROLS for d in DOORS),
    build=build,
    description="countertop microwave, 44-56 cm wide, bar/grip/button opener, keypad or dials",
)
