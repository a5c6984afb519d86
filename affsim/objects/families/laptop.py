"""Laptop: an opened notebook computer standing on its base.

Parts: screen (display: the panel set into the lid), keyboard (press: the
keycaps), touchpad (press, where present), base (the lower case with the
palm rest), lid (the lid's back, bezel and hinge barrel); base and lid carry
no affordance.
Variants: with or without a ``touchpad`` (``no-touchpad`` models pointing-
stick machines), and with a ``numpad`` on wide (15"+) bases or ``no-numpad``.
The lid opens 95-130 degrees; the screen is 13-17.3" at 1.5-1.78 aspect.
"""

from __future__ import annotations

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.families.keyboard import MAIN_ROWS, NUMPAD, keycaps, rows_to_keys
from affsim.objects.family import Family, PartSpec
from affsim.objects.joints import Joint

PADS = ("touchpad", "no-touchpad")
PADS_NUM = ("numpad", "no-numpad")
INCH = 0.0254
# The bottom row of a laptop: Ctrl Fn Super Alt Space Alt Ctrl, then the arrows.
BOTTOM_ROW = (1.25, 1.0, 1.0, 1.25, 5.25, 1.25, 1.0)


LID_RANGE = (0.0, float(np.deg2rad(135.0)))  # rad: shut to past the widest drawn 130 degrees

def _clip(poly: np.ndarray, axis: int, value: float, keep_above: bool) -> np.ndarray:
    """Convex polygon (k, 2) cut by the line ``poly[:, axis] = value``, one side kept."""
    out = []
    sign = 1.0 if keep_above else -1.0
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        da, db = sign * (a[axis] - value), sign * (b[axis] - value)
        if da >= 0:
            out.append(a)
        if da * db < 0:
            out.append(a + (b - a) * da / (da - db))
    return np.asarray(out)


def _laptop_keys(numpad: bool) -> list[tuple[float, float, float, float]]:
    """Keys (x, y, w, h) in u: half-height function row, alpha block, arrows, numpad."""
    keys = rows_to_keys((*MAIN_ROWS[:-1], BOTTOM_ROW))
    keys += [(x, 0.0, 1.0, 1.0) for x in (12.0, 14.0)]  # left, right arrows
    keys += [(13.0, 0.5, 1.0, 0.5), (13.0, 0.0, 1.0, 0.5)]  # up / down, half height
    width = 15.0 + (4.5 if numpad else 0.0)
    keys += [(i * width / 16, 5.0, width / 16, 0.6) for i in range(16)]  # Esc, F1-F12, ...
    if numpad:
        keys += [(15.5 + x, y, w, h) for x, y, w, h in NUMPAD]
    return keys


def _lid(width, height, thick, panel_w, panel_h, bottom, panel_t):
    """Lid standing up from the hinge line (y = 0, z = 0), its screen facing -y.

    Returns (lid, screen): the back plate plus four bezel bars round a
    flush panel: the only hidden faces are where parts touch, which the
    visible-surface culling removes (no bezel face lies behind the screen).
    """
    back = g.box_between((-width / 2, -thick + panel_t, 0.0), (width / 2, 0.0, height))
    y0, y1 = -thick, -thick + panel_t + 2e-4
    x_in, z_lo, z_hi = panel_w / 2, bottom, bottom + panel_h
    bars = [
        g.box_between((-width / 2, y0, 0.0), (width / 2, y1, z_lo)),
        g.box_between((-width / 2, y0, z_hi), (width / 2, y1, height)),
        g.box_between((-width / 2, y0, z_lo), (-x_in, y1, z_hi)),
        g.box_between((x_in, y0, z_lo), (width / 2, y1, z_hi)),
    ]
    # Panel 0.3 mm behind the bezel face, as on a real lid.
    screen = g.box_between((-x_in, y0 + 3e-4, z_lo), (x_in, y1, z_hi))
    hinge = g.cylinder(
        0.5 * thick, (-0.4 * width, -0.5 * thick, 0.0), (0.4 * width, -0.5 * thick, 0.0), 16
    )
    return g.union([back, *bars, hinge]), screen


def build(rng: np.random.Generator):
    """Draw a laptop; returns shapes by part name and the drawn parameters."""
    diag = rng.uniform(13.0, 17.3) * INCH
    aspect = rng.uniform(1.5, 1.78)
    side = rng.uniform(0.004, 0.012)  # side bezel
    top_b, bottom_b = rng.uniform(0.005, 0.012), rng.uniform(0.012, 0.028)
    base_h = rng.uniform(0.012, 0.021)
    lid_t = rng.uniform(0.005, 0.008)
    angle = np.deg2rad(rng.uniform(95.0, 130.0))
    pitch = rng.uniform(0.018, 0.0192)
    key_h = rng.uniform(0.0015, 0.0025)  # keycap top above the deck
    pad = PADS[0] if rng.random() < 0.75 else PADS[1]  # most laptops have one
    want_numpad = rng.random() < 0.5
    pad_w, pad_d = rng.uniform(0.3, 0.42), rng.uniform(0.65, 0.85)  # fractions of free space
    corner = rng.uniform(0.004, 0.012)

    panel_w = diag * aspect / np.hypot(aspect, 1.0)
    panel_h = panel_w / aspect
    width = panel_w + 2 * side
    lid_h = panel_h + top_b + bottom_b
    depth = lid_h  # the lid closes exactly over the base
    numpad = want_numpad and width >= 0.355  # 15.6"+ bases, keys squeezed to fit
    pitch = min(pitch, (width - 0.016) / (19.5 if numpad else 15.0))
    variant = f"{pad}/{'numpad' if numpad else 'no-numpad'}"

    # Keyboard: centred on the base's width (numpad included), 1.5-2.5 cm in front of the hinge.
    keys = _laptop_keys(numpad)
    kw = (19.5 if numpad else 15.0) * pitch
    kd = 5.6 * pitch
    back_gap = 0.015 + 0.01 * (depth - 0.19) / 0.08
    key_y1 = depth - back_gap
    kb = keycaps(keys, pitch, key_h, 0.0004, 0.0025, 0.0006)
    kb = kb.translated((-kw / 2, key_y1 - kd, base_h))
    # Base: lower slab, plus a deck ring round the touchpad pocket (or the full deck).
    outline = g.rounded_rect(width, depth, corner, 5) + np.array([0.0, depth / 2])
    shapes: dict[str, g.Shape] = {}
    free = key_y1 - kd  # palm rest depth in front of the keys
    pocket = 0.002  # deep enough that the pad hides the pocket floor (see surface.py)
    if pad == "touchpad":
        tw, td = pad_w * width, pad_d * (free - 0.01)
        px0, px1 = -tw / 2, tw / 2
        py0 = max(corner + 0.002, (free - td) / 2)  # clear of the rounded front corners
        py1 = py0 + td
        lower = g.prism(outline, 0.0, base_h - pocket)
        deck = [
            g.prism(_clip(outline, 1, py1, True), base_h - pocket - 1e-4, base_h),
            g.prism(_clip(outline, 1, py0, False), base_h - pocket - 1e-4, base_h),
            g.box_between((-width / 2 + 1e-3, py0, base_h - pocket - 1e-4), (px0, py1, base_h)),
            g.box_between((px1, py0, base_h - pocket - 1e-4), (width / 2 - 1e-3, py1, base_h)),
        ]
        shapes["base"] = g.union([lower, *deck])
        # Pad top 0.3 mm below the deck, sitting on the pocket floor.
        shapes["touchpad"] = g.box_between(
            (px0, py0, base_h - pocket - 2e-4), (px1, py1, base_h - 3e-4)
        )
    else:
        shapes["base"] = g.prism(outline, 0.0, base_h)
        tw = td = 0.0
    shapes["keyboard"] = kb
    lid, screen = _lid(width, lid_h, lid_t, panel_w, panel_h, bottom_b, 0.002)
    # Hinge line at the base's back top edge; tilt the lid back past vertical.
    hinge = np.array([0.0, depth - 0.5 * lid_t, base_h])
    tilt = angle - np.pi / 2
    back_edge = hinge + np.array([0.0, 0.5 * lid_t, 0.0])  # lid back flush with the base's
    m = g.translation(hinge) @ g.rotation((1, 0, 0), -tilt) @ g.translation(back_edge - hinge)
    lid, screen = lid.transformed(m), screen.transformed(m)
    shapes["lid"], shapes["screen"] = lid, screen
    params = {
        "variant": variant,
        "screen_diagonal": diag,
        "aspect": aspect,
        "side_bezel": side,
        "top_bezel": top_b,
        "bottom_bezel": bottom_b,
        "base_height": base_h,
        "lid_thickness": lid_t,
        "lid_angle_deg": float(np.rad2deg(angle)),
        "key_pitch": pitch,
        "key_height": key_h,
        "touchpad_width": tw,
        "touchpad_depth": td,
        "corner_radius": corner,
    }
    # Plain floats, not numpy scalars, so params compare and serialise simply.
    params = {k: float(v) if isinstance(v, float) else v for k, v in params.items()}
    # Placed by a turn of -(angle - 90 deg) about +x through the hinge line, so
    # opening turns about -x; 0 is the lid shut over the base.
    lid_joint = Joint("lid", "hinge", ("lid", "screen"), axis=(-1.0, 0.0, 0.0), anchor=hinge,
                      range=LID_RANGE, value=float(angle))
    return shapes, params, (lid_joint,)


FAMILY = Family(
    category="Laptop",
    parts={
        "screen": PartSpec(("display",), "electronics", "display panel set in the lid"),
        "keyboard": PartSpec(("press",), "plastic", "keycaps"),
        "touchpad": PartSpec(("press",), "glass", "touchpad in the palm rest"),
        "base": PartSpec((), "plastic", "lower case and palm rest"),
        "lid": PartSpec((), "plastic", "lid back, bezel and hinge"),
    },
    size_range=(0.28, 0.5),
    variants=tuple(f"{p}/{n}" for p in PADS for n in PADS_NUM),
    build=build,
    description="open laptop, 13-17.3 inch screen, lid at 95-130 deg, with/without touchpad",
)
