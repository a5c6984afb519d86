"""Dishwasher: a sheet-metal cabinet with a drop-down front door, a tub and two wire racks.

Parts: door (open), handle (open), tub (contain: liner, spray arms, rack runners),
racks (contain), top (support), body (sides, back, base, feet, hinges) and controls
(buttons and display), the last two without affordance.
Variants: the handle is a horizontal ``bar``, a full-width ``lip`` or a short ``tab``;
the controls sit on the door ``front`` or on its ``top`` edge; the cabinet is ``full``
(60 cm) or ``slim`` (45 cm) wide; the door is ``closed`` or dropped ``open``.
The front faces -y; the door hinges about its bottom edge.
"""

from __future__ import annotations

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import Family, PartSpec
from affsim.objects.joints import Joint

HANDLES = ("bar", "lip", "tab")
CONTROLS = ("front", "top")
WIDTHS = ("full", "slim")
DOORS = ("closed", "open")

SHEET = 0.0015  # sheet-metal gauge of hollow panels (the brief's minimum)
OV = 0.0005  # how far touching panels reach into each other: joints are buried, not coincident
SIDE = SHEET  # cabinet side and back sheets
LINER = 0.003  # plastic tub wall


DOOR_RANGE = (0.0, float(np.pi / 2))  # rad: shut to level (the drawn drops reach 1.4)

def _rack(lo, hi, rod: float, n_x: int, n_y: int, tine_rows: tuple[float, ...]) -> g.Shape:
    """Wire basket in ``lo..hi``: floor grid, top and mid rails, corner posts, upright tines.

    ``tine_rows`` are y fractions of the depth where a row of plate tines stands.
    """
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    h = rod / 2
    xs, ys = np.linspace(x0 + h, x1 - h, n_x), np.linspace(y0 + h, y1 - h, n_y)
    bars = [g.box_between((x - h, y0, z0), (x + h, y1, z0 + rod)) for x in xs]
    # The cross wires sit half a rod higher so each crossing is welded, not coincident.
    bars += [g.box_between((x0, y - h, z0 + h), (x1, y + h, z0 + 3 * h)) for y in ys]
    for z in (z1 - rod, (z0 + z1) / 2):
        bars += [g.box_between((x0, y - h, z), (x1, y + h, z + rod)) for y in (ys[0], ys[-1])]
        bars += [g.box_between((x - h, y0, z + h), (x + h, y1, z + 3 * h)) for x in (xs[0], xs[-1])]
    bars += [g.box_between((x - h, y - h, z0), (x + h, y + h, z1)) for x in xs[[0, -1]]
             for y in ys[[0, -1]]]
    tine_top = z0 + 0.6 * (z1 - z0)
    for f in tine_rows:
        y = y0 + f * (y1 - y0)
        bars += [g.box_between((x - h, y - h, z0 + rod), (x + h, y + h, tine_top))
                 for x in xs[1:-1]]
    return g.union(bars)


def _handle(kind: str, width: float, front: float, z: float, size: float, reach: float):
    """Handle centred on x = 0 in front of the door face at y = ``front``, at height ``z``."""
    if kind == "bar":  # round bar on two standoffs
        y = front - reach
        parts = [g.cylinder(size, (-width / 2, y, z), (width / 2, y, z))]
        parts += [g.cylinder(0.7 * size, (sx * (width / 2 - 0.03), front + OV, z),
                             (sx * (width / 2 - 0.03), y, z)) for sx in (-1, 1)]
        return g.union(parts)
    # lip / tab: a forward plate with a downturned front edge the fingers hook behind
    plate = g.box_between((-width / 2, front - reach, z - size / 2),
                          (width / 2, front + OV, z + size / 2))
    lip = g.box_between((-width / 2, front - reach, z - size - 0.012),
                        (width / 2, front - reach + size, z + size / 2))
    return g.union([plate, lip])


def build(rng: np.random.Generator):
    width_kind = WIDTHS[rng.integers(len(WIDTHS))]
    handle = HANDLES[rng.integers(len(HANDLES))]
    controls = CONTROLS[rng.integers(len(CONTROLS))]
    door_state = DOORS[rng.integers(len(DOORS))]
    width = rng.uniform(0.58, 0.60) if width_kind == "full" else rng.uniform(0.44, 0.46)
    height = rng.uniform(0.815, 0.875)
    depth = rng.uniform(0.56, 0.62)
    door_t = rng.uniform(0.045, 0.065)
    base_h = rng.uniform(0.09, 0.13)  # toe-kick zone under the tub
    kick = rng.uniform(0.03, 0.06)  # how far the kick plate is recessed
    top_t = rng.uniform(0.008, 0.03)
    foot_h = rng.uniform(0.008, 0.025)
    rod = rng.uniform(0.004, 0.0055)
    upper_frac = rng.uniform(0.47, 0.55)  # upper rack height in the tub
    panel_h = rng.uniform(0.06, 0.1)
    handle_frac = rng.uniform(0.45, 0.8)
    handle_size = rng.uniform(0.008, 0.013)
    handle_reach = rng.uniform(0.025, 0.042)
    angle = rng.uniform(0.3, 1.4) if door_state == "open" else 0.0

    w2, d2 = width / 2, depth / 2
    y0 = -d2 + door_t  # carcass front plane, behind the door
    z_ceil = height - top_t
    body = [
        *(g.box_between((x, y0, foot_h), (x + SIDE, d2, z_ceil + OV)) for x in (-w2, w2 - SIDE)),
        g.box_between((-w2 + SIDE - OV, d2 - SIDE, foot_h), (w2 - SIDE + OV, d2, z_ceil + OV)),
        g.hollow_box((-w2 + SIDE - OV, y0 + kick, foot_h), (w2 - SIDE + OV, d2 - SIDE + OV, base_h)),
        *(g.cylinder(0.015, (sx * (w2 - 0.04), y, 0.0), (sx * (w2 - 0.04), y, foot_h + OV))
          for sx in (-1, 1) for y in (y0 + kick + 0.03, d2 - 0.05)),
        *(g.cylinder(0.008, (sx * (w2 - 0.035), y0, base_h), (sx * (w2 - SIDE / 2), y0, base_h))
          for sx in (-1, 1)),  # hinge pins: the door's only link to the cabinet when open
    ]
    top = g.hollow_box((-w2, -d2, z_ceil), (w2, d2, height))

    # Tub: liner, spray arms under each rack, runners carrying the upper rack.
    xl, xr = -w2 + SIDE + LINER, w2 - SIDE - LINER
    yb, zb, zt = d2 - SIDE - LINER, base_h + LINER, z_ceil - LINER
    rx0, rx1, ry0, ry1 = xl + 0.012, xr - 0.012, y0 + 0.012, yb - 0.02
    yc = (ry0 + ry1) / 2
    low_z0, low_z1 = zb + 0.025, zb + 0.025 + rng.uniform(0.17, 0.2)
    up_z0 = zb + upper_frac * (zt - zb)
    up_z1 = up_z0 + rng.uniform(0.12, 0.15)
    arm = 0.4 * (xr - xl)
    tub = [
        g.open_front_liner((-w2 + SIDE, y0, base_h), (w2 - SIDE, d2 - SIDE, z_ceil), LINER),
        g.cylinder(0.02, (0, yc, zb - OV), (0, yc, zb + 0.014)),
        g.box_between((-arm, yc - 0.015, zb + 0.01), (arm, yc + 0.015, zb + 0.02)),
        g.box_between((-arm, yc - 0.015, up_z0 - 0.025), (arm, yc + 0.015, up_z0 - 0.015)),
        g.box_between((-0.012, yc, up_z0 - 0.025), (0.012, yb + OV, up_z0 - 0.012)),
        *(g.box_between((x0, ry0, up_z0 - 0.01), (x1, ry1, up_z0 + rod))
          for x0, x1 in ((xl - OV, rx0 + rod), (rx1 - rod, xr + OV))),
    ]
    wheel_r = (low_z0 - zb) / 2 + OV / 2  # wheels touch both the tub floor and the rack
    wheel_z = zb + wheel_r - OV / 2
    racks = [
        _rack((rx0, ry0, low_z0), (rx1, ry1, low_z1), rod, 8, 6, (0.3, 0.7)),
        _rack((rx0, ry0, up_z0), (rx1, ry1, up_z1), rod, 8, 6, (0.5,)),
        *(g.cylinder(wheel_r, (x - 0.006, y, wheel_z), (x + 0.006, y, wheel_z))
          for x in (rx0 + 0.01, rx1 - 0.01) for y in (ry0 + 0.04, ry1 - 0.04)),
    ]

    # Door, handle and controls, modelled closed and then swung about the hinge line.
    door_top = z_ceil - (0.003 if controls == "front" else 0.007)
    dw = width - 0.004
    door = g.hollow_box((-dw / 2, -d2, base_h), (dw / 2, y0 + OV, door_top))
    if controls == "front":
        zc, yf = door_top - panel_h / 2, -d2 - 0.003
        ctl = [g.box_between((-dw / 2, yf, door_top - panel_h), (dw / 2, -d2 + OV, door_top))]
        ctl.append(g.box_between((-0.2 * dw, yf - 0.002, zc - 0.012),
                                 (-0.05 * dw, yf + OV, zc + 0.012)))  # display
        ctl += [g.box_between((x - 0.008, yf - 0.004, zc - 0.006), (x + 0.008, yf + OV, zc + 0.006))
                for x in np.linspace(0.05 * dw, 0.4 * dw, 6)]
        handle_z = door_top - panel_h - 0.045
    else:
        yk, zk = y0 - 0.02, door_top - OV  # hidden controls on the door's top edge
        ctl = [g.box_between((x - 0.01, yk - 0.007, zk), (x + 0.01, yk + 0.007, zk + 0.0035))
               for x in np.linspace(0.1 * dw, 0.42 * dw, 6)]
        ctl.append(g.box_between((-0.1 * dw, yk - 0.008, zk), (0.05 * dw, yk + 0.008, zk + 0.0025)))
        handle_z = door_top - (0.045 if handle == "bar" else handle_size / 2 + 0.002)
    h_width = {"bar": handle_frac * dw, "lip": dw - 0.01, "tab": 0.35 * handle_frac * dw}[handle]
    handle_shape = _handle(handle, h_width, -d2, handle_z, handle_size, handle_reach)
    hinge = (0.0, y0, base_h)
    swing = {k: s.rotated((1, 0, 0), angle, hinge) if angle else s
             for k, s in (("door", door), ("handle", handle_shape), ("controls", g.union(ctl)))}

    params = {
        "variant": f"{handle}/{controls}/{width_kind}/{door_state}",
        "width": width, "height": height, "depth": depth, "door_thickness": door_t,
        "base_height": base_h, "kick_recess": kick, "top_thickness": top_t, "foot_height": foot_h,
        "rack_rod": rod, "upper_rack_fraction": upper_frac, "lower_rack_height": low_z1 - low_z0,
        "upper_rack_height": up_z1 - up_z0, "panel_height": panel_h, "handle_fraction": handle_frac,
        "handle_size": handle_size, "handle_reach": handle_reach, "door_angle": angle,
    }
    shapes = {"body": g.union(body), "top": top, "tub": g.union(tub), "racks": g.union(racks)}
    shapes.update(swing)
    # The door drops by +angle about +x through its bottom edge, carrying handle and controls.
    door_joint = Joint("door", "hinge", tuple(swing), axis=(1.0, 0.0, 0.0), anchor=hinge,
                       range=DOOR_RANGE, value=angle, counterbalanced=True)
    return shapes, params, (door_joint,)


FAMILY = Family(
    category="Dishwasher",
    parts={
        "door": PartSpec(("open",), "steel", "drop-down front door"),
        "handle": PartSpec(("open",), "steel", "bar, lip or tab pull on the door"),
        "tub": PartSpec(("contain",), "plastic", "tub liner, spray arms and rack runners"),
        "racks": PartSpec(("contain",), "steel", "lower and upper wire racks"),
        "top": PartSpec(("support",), "steel", "worktop over the cabinet"),
        "body": PartSpec((), "steel", "sides, back, toe-kick base, feet and hinges"),
        "controls": PartSpec((), "plastic", "buttons and display on the door"),
    },
    size_range=(0.8, 1.45),
    variants=tuple(
        f"{h}/{c}/{w}/{d}" for h in HANDLES for c in CONTROLS for w in WIDTHS for d in DOORS
    ),
    build=build,
    description="built-in dishwasher, 44-60 cm wide, 82-88 cm tall, bar/lip/tab handle, "
    "door shut or dropped open",
)
