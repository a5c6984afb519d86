"""Display: a desktop monitor, its panel held on a neck above a foot.

Parts: screen (display: the panel inside the bezel), bezel (front frame,
back plate and the electronics bulge behind), stand (the neck), base (the
foot on the desk); only the screen carries an affordance.
Variants: ``pedestal`` (tall neck on an oval or squircle plate), ``v-legs``
(neck on two splayed prongs), ``flat-base`` (short neck on a wide thin
plate, panel close to the desk).  Screens are 21-34" at 16:10 to 21:9.
"""

from __future__ import annotations

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import Family, PartSpec

VARIANTS = ("pedestal", "v-legs", "flat-base")
INCH = 0.0254
PANEL_T = 0.0025  # display panel thickness inside the bezel


def _panel(width, height, thick, bulge, panel_w, panel_h, bottom_b):
    """Housing and screen, front face on y = 0 facing -y, bottom edge on z = 0.

    The screen sits flush (0.3 mm back) in a frame of four bars in front of
    the back plate: the only hidden faces are where parts touch, which the
    visible-surface culling removes (no bezel face lies behind the screen).
    """
    y1 = PANEL_T + 2e-4
    back = g.box_between((-width / 2, PANEL_T, 0.0), (width / 2, thick, height))
    x_in, z_lo, z_hi = panel_w / 2, bottom_b, bottom_b + panel_h
    bars = [
        g.box_between((-width / 2, 0.0, 0.0), (width / 2, y1, z_lo)),
        g.box_between((-width / 2, 0.0, z_hi), (width / 2, y1, height)),
        g.box_between((-width / 2, 0.0, z_lo), (-x_in, y1, z_hi)),
        g.box_between((x_in, 0.0, z_lo), (width / 2, y1, z_hi)),
    ]
    screen = g.box_between((-x_in, 3e-4, z_lo), (x_in, y1, z_hi))
    # Electronics bulge: a frustum from most of the back to a smaller plate.
    zc = 0.45 * height
    big = [
        (sx * 0.36 * width, thick - 1e-3, zc + sz * 0.34 * height)
        for sx in (-1, 1)
        for sz in (-1, 1)
    ]
    small = [
        (sx * 0.22 * width, thick + bulge, zc + sz * 0.2 * height)
        for sx in (-1, 1)
        for sz in (-1, 1)
    ]
    bulge_shape = g.hull(np.asarray(big + small))
    return g.union([back, *bars, bulge_shape]), screen


def _v_legs(y_hub, spread, length, thick):
    """Hub block plus two prongs running forward (-y) and outward from it."""
    # The hub reaches back behind the neck: a panel tilted back must not tip the stand over.
    parts = [g.box_between((-0.04, y_hub - 0.03, 0.0), (0.04, y_hub + 0.07, thick))]
    for sign in (-1.0, 1.0):
        a = sign * spread
        d = np.array([np.sin(a), -np.cos(a)])  # prong direction in xy
        n = np.array([d[1], -d[0]])
        root = np.array([0.0, y_hub])
        tip = root + length * d
        quad = [root + 0.022 * n, root - 0.022 * n, tip - 0.013 * n, tip + 0.013 * n]
        parts.append(g.prism(np.asarray(quad), 0.0, thick))
    return g.union(parts)


def build(rng: np.random.Generator):
    """Draw a monitor; returns shapes by part name and the drawn parameters."""
    variant = VARIANTS[rng.integers(len(VARIANTS))]
    diag = rng.uniform(21.0, 34.0) * INCH
    aspect = rng.uniform(1.6, 2.4)
    side = rng.uniform(0.004, 0.018)
    bottom_b = side + rng.uniform(0.0, 0.012)
    thick = rng.uniform(0.007, 0.012)
    bulge = rng.uniform(0.012, 0.028)
    tilt = np.deg2rad(rng.uniform(0.0, 12.0))
    neck_w, neck_d = rng.uniform(0.04, 0.075), rng.uniform(0.012, 0.025)
    base_t = rng.uniform(0.005, 0.01)

    panel_w = diag * aspect / np.hypot(aspect, 1.0)
    panel_h = panel_w / aspect
    width, height = panel_w + 2 * side, panel_h + side + bottom_b
    housing, screen = _panel(width, height, thick, bulge, panel_w, panel_h, bottom_b)
    if variant == "pedestal":
        clearance = rng.uniform(0.06, 0.14)
    elif variant == "v-legs":
        clearance = rng.uniform(0.04, 0.1)
    else:
        clearance = rng.uniform(0.015, 0.04)
    z0 = base_t + clearance
    y_back = thick + bulge
    # Tilt the panel back about the point where the neck holds it.
    pivot = np.array([0.0, y_back, z0 + 0.45 * height])
    housing = housing.translated((0, 0, z0)).rotated((1, 0, 0), -tilt, about=pivot)
    screen = screen.translated((0, 0, z0)).rotated((1, 0, 0), -tilt, about=pivot)
    embed = 0.008  # neck reaches this far into the bulge, whatever the tilt
    neck_y0 = y_back - embed
    neck_top = pivot[2] + 0.03
    stand = g.box_between(
        (-neck_w / 2, neck_y0, base_t - 1e-3), (neck_w / 2, neck_y0 + neck_d, neck_top)
    )
    # The foot reaches well in front of the screen: the panel's weight is ahead of the neck.
    foot_d, shape_n = rng.uniform(0.17, 0.25), rng.uniform(2.0, 4.0)
    foot_w = rng.uniform(0.2, 0.32) if variant != "flat-base" else rng.uniform(0.35, 0.55) * width
    yc = neck_y0 + neck_d / 2 - 0.25 * foot_d
    if variant == "v-legs":
        spread, length = np.deg2rad(25.0 + 15.0 * (shape_n - 2.0) / 2.0), 0.9 * foot_d
        base = _v_legs(neck_y0 + neck_d / 2, spread, length, base_t)
    elif variant == "pedestal":
        base = g.prism(
            g.superellipse(foot_w / 2, foot_d / 2, shape_n, 40) + np.array([0.0, yc]), 0.0, base_t
        )
    else:
        base = g.prism(
            g.rounded_rect(foot_w, foot_d, 0.01 + 0.01 * (shape_n - 2.0)) + np.array([0.0, yc]),
            0.0,
            base_t,
        )
    params = {
        "variant": variant,
        "screen_diagonal": diag,
        "aspect": aspect,
        "side_bezel": side,
        "bottom_bezel": bottom_b,
        "housing_thickness": thick,
        "bulge_depth": bulge,
        "tilt_deg": float(np.rad2deg(tilt)),
        "neck_width": neck_w,
        "neck_depth": neck_d,
        "base_thickness": base_t,
        "clearance": clearance,
        "foot_width": foot_w,
        "foot_depth": foot_d,
        "foot_shape": shape_n,
    }
    # Plain floats, not numpy scalars, so params compare and serialise simply.
    params = {k: float(v) if isinstance(v, float) else v for k, v in params.items()}
    return {"screen": screen, "bezel": housing, "stand": stand, "base": base}, params


FAMILY = Family(
    category="Display",
    parts={
        "screen": PartSpec(("display",), "electronics", "display panel"),
        "bezel": PartSpec((), "plastic", "front frame, back plate and bulge"),
        "stand": PartSpec((), "aluminium", "neck"),
        "base": PartSpec((), "aluminium", "foot on the desk"),
    },
    size_range=(0.45, 0.9),
    variants=VARIANTS,
    build=build,
    description="desktop monitor, 21-34 inch, 16:10 to 21:9, pedestal / V-legs / flat base",
)
