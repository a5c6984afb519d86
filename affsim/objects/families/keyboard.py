"""Keyboard: a wedge-shaped plastic case carrying a standard ANSI key layout.

Parts: keys (press: every keycap), case (no affordance).
Variants: the layout is ``full`` (function row, navigation cluster, numpad,
104 keys), ``tenkeyless`` (no numpad, 87 keys) or ``compact`` (the 60% alpha
block, 61 keys); the keycaps are ``sculpted`` (tall, strongly tapered) or
``low-profile`` (short, nearly straight).

The layout helpers are public: the Laptop family reuses them.
"""

from __future__ import annotations

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import Family, PartSpec

LAYOUTS = ("full", "tenkeyless", "compact")
CAPS = ("sculpted", "low-profile")

# Key widths (in key units, "u") of the alpha block, from the number row down
# to the space-bar row: each row is 15 u wide.
MAIN_ROWS: tuple[tuple[float, ...], ...] = (
    (1,) * 13 + (2,),
    (1.5,) + (1,) * 12 + (1.5,),
    (1.75,) + (1,) * 11 + (2.25,),
    (2.25,) + (1,) * 10 + (2.75,),
    (1.25,) * 3 + (6.25,) + (1.25,) * 4,
)
# Numpad as (x, y, w, h) in u, y up from its bottom row; "+" and Enter are 2 u tall.
NUMPAD: tuple[tuple[float, float, float, float], ...] = (
    *((x, 4.0, 1.0, 1.0) for x in range(4)),
    *((x, y, 1.0, 1.0) for y in (3.0, 2.0, 1.0) for x in range(3)),
    (3.0, 2.0, 1.0, 2.0),
    (3.0, 0.0, 1.0, 2.0),
    (0.0, 0.0, 2.0, 1.0),
    (2.0, 0.0, 1.0, 1.0),
)

Key = tuple[float, float, float, float]


def rows_to_keys(
    rows: tuple[tuple[float, ...], ...], x0: float = 0.0, y0: float = 0.0
) -> list[Key]:
    """Keys (x, y, w, h) in u of rows listed top (back) row first; y grows to the back."""
    keys = []
    for r, widths in enumerate(rows):
        y = y0 + len(rows) - 1 - r
        x = x0
        for w in widths:
            keys.append((x, y, float(w), 1.0))
            x += w
    return keys


def layout(kind: str) -> list[Key]:
    """The keys of a ``full``, ``tenkeyless`` or ``compact`` layout, in u."""
    keys = rows_to_keys(MAIN_ROWS)
    if kind == "compact":
        return keys
    # Function row half a unit above the number row: Esc, then three groups of four.
    keys.append((0.0, 5.5, 1.0, 1.0))
    keys += [(x0 + i, 5.5, 1.0, 1.0) for x0 in (2.0, 6.5, 11.0) for i in range(4)]
    nav = 15.25
    keys += [(nav + i, y, 1.0, 1.0) for y in (5.5, 4.0, 3.0) for i in range(3)]
    keys += [(nav + 1, 1.0, 1.0, 1.0)] + [(nav + i, 0.0, 1.0, 1.0) for i in range(3)]
    if kind == "full":
        keys += [(nav + 3.25 + x, y, w, h) for x, y, w, h in NUMPAD]
    return keys


def keycaps(
    keys: list[Key], pitch: float, height: float, inset: float, gap: float, sink: float
) -> g.Shape:
    """One tapered keycap hull per key, standing on z = 0 (sunk ``sink`` below it).

    Args:
        keys: (x, y, w, h) in key units.
        pitch: metres per key unit.
        height: cap top above z = 0.
        inset: how much smaller the top face is than the foot, per side.
        gap: clearance between neighbouring caps.
        sink: depth of the cap foot below z = 0, so caps overlap the deck.
    """
    caps = []
    for x, y, w, h in keys:
        x0, y0 = x * pitch + gap / 2, y * pitch + gap / 2
        x1, y1 = (x + w) * pitch - gap / 2, (y + h) * pitch - gap / 2
        foot = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
        top = [
            [x0 + inset, y0 + inset],
            [x1 - inset, y0 + inset],
            [x1 - inset, y1 - inset],
            [x0 + inset, y1 - inset],
        ]
        pts = [[*p, -sink] for p in foot] + [[*p, height] for p in top]
        caps.append(g.hull(np.asarray(pts)))
    return g.union(caps)


def build(rng: np.random.Generator):
    """Draw a keyboard; returns shapes by part name and the drawn parameters."""
    kind = LAYOUTS[rng.integers(len(LAYOUTS))]
    caps = CAPS[rng.integers(len(CAPS))]
    pitch = rng.uniform(0.0185, 0.0195)
    gap = rng.uniform(0.0008, 0.0015) + (0.001 if caps == "low-profile" else 0.0)
    if caps == "sculpted":
        key_h, inset = rng.uniform(0.008, 0.011), rng.uniform(0.0022, 0.0032)
    else:
        key_h, inset = rng.uniform(0.0035, 0.005), rng.uniform(0.0003, 0.0008)
    border = rng.uniform(0.006, 0.016)
    back_margin = rng.uniform(0.0, 0.025)  # logo strip / indicator area behind the keys
    tilt = np.deg2rad(rng.uniform(2.0, 7.0))
    front_h = rng.uniform(0.009, 0.015)
    corner = rng.uniform(0.003, 0.012)

    keys = layout(kind)
    k = np.asarray(keys)
    x_lo, x_hi = k[:, 0].min() * pitch, (k[:, 0] + k[:, 2]).max() * pitch
    y_lo, y_hi = k[:, 1].min() * pitch, (k[:, 1] + k[:, 3]).max() * pitch
    width = x_hi - x_lo + 2 * border
    depth = (y_hi - y_lo) + 2 * border + back_margin
    # Case: a wedge, its top a plane rising toward the back at the tilt angle.
    outline = g.rounded_rect(width, depth, corner, 4)
    top_z = front_h + (outline[:, 1] + depth / 2) * np.tan(tilt)
    case = g.hull(np.concatenate([np.c_[outline, np.zeros(len(outline))], np.c_[outline, top_z]]))

    cap_shape = keycaps(keys, pitch, key_h, inset, gap, 0.0006)
    # Place the key grid on the deck: keys' front edge one border behind the case front.
    grid = g.translation((-(x_lo + x_hi) / 2, -y_lo - depth / 2 + border, front_h))
    # Tilt about the deck's front edge: a cap s behind it lands on the deck plane
    # (s cos, s sin), just (1 - cos) s further forward than drawn (< 1 mm).
    front = np.array([0.0, -depth / 2, front_h])
    tilt_m = g.translation(front) @ g.rotation((1, 0, 0), tilt) @ g.translation(-front)
    cap_shape = cap_shape.transformed(tilt_m @ grid)  # one transform: each copies every piece
    params = {
        "variant": f"{kind}/{caps}",
        "key_pitch": pitch,
        "key_gap": gap,
        "key_height": key_h,
        "key_taper": inset,
        "border": border,
        "back_margin": back_margin,
        "tilt_deg": float(np.rad2deg(tilt)),
        "front_height": front_h,
        "corner_radius": corner,
        "num_keys": len(keys),
    }
    return {"keys": cap_shape, "case": case}, params


FAMILY = Family(
    category="Keyboard",
    parts={
        "keys": PartSpec(("press",), "plastic", "keycaps"),
        "case": PartSpec((), "plastic", "wedge-shaped housing"),
    },
    size_range=(0.28, 0.5),
    variants=tuple(f"{k}/{c}" for k in LAYOUTS for c in CAPS),
    build=build,
    description="ANSI keyboard, 29-48 cm wide: full/tenkeyless/60% layout, sculpted or low keys",
)
