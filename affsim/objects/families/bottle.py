"""Bottle: a hollow glass bottle standing upright, with a neck, a mouth ring and a cap.

Parts: body (contain, wrap_grasp: base, side and shoulder), neck (grasp),
lip (pour: the top of the neck, the bead ring and the threaded mouth), cap
(open).
Variants: the body is a ``water`` bottle (round shoulder, short neck), a
``wine`` bottle (long sloped shoulder and neck), a ``squat`` jar-like bottle
(wide mouth, abrupt shoulder) or a ``flask`` (no shoulder: tapers all the way
to the neck); the cap is a ``screw`` cap, a ``sport`` cap with a nozzle or a
T-``stopper``, as fits the body.
"""

from __future__ import annotations

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import Family, PartSpec

CAPS = {
    "water": ("screw", "sport"),
    "wine": ("screw", "stopper"),
    "squat": ("screw", "stopper"),
    "flask": ("screw", "sport", "stopper"),
}
# Per body: (total height, body radius, neck radius, neck length, shoulder height), metres.
RANGES = {
    "water": ((0.18, 0.27), (0.029, 0.036), (0.0125, 0.015), (0.015, 0.028), (0.03, 0.05)),
    "wine": ((0.28, 0.32), (0.035, 0.04), (0.0125, 0.0145), (0.06, 0.085), (0.04, 0.065)),
    "squat": ((0.105, 0.16), (0.034, 0.042), (0.018, 0.026), (0.012, 0.02), (0.012, 0.025)),
    "flask": ((0.15, 0.24), (0.03, 0.04), (0.011, 0.014), (0.018, 0.03), (0.06, 0.12)),
}


def _lerp(bounds: tuple[float, float], t: float) -> float:
    return bounds[0] + t * (bounds[1] - bounds[0])


def _shell(outer: np.ndarray, wall: float, **kwargs) -> g.Shape:
    profile, rows = g.curvature_bands(outer, wall, tol=0.0008)
    return g.lathe_shell(profile, wall, rows=rows, wedges=16, **kwargs)


def _profile(kind: str, radius: float, neck_r: float, shoulder: float, z_neck: float) -> np.ndarray:
    """Dense outer (r, z) profile of base, side and shoulder, ending at the neck."""
    heel = 0.12 * radius
    pts = [
        [radius - heel * (1 - np.sin(a)), heel * (1 - np.cos(a))]
        for a in np.linspace(0, np.pi / 2, 6)
    ]
    z0 = z_neck - shoulder
    pts += [[radius, z] for z in np.linspace(heel, z0, 4)[1:]]
    if kind == "wine":  # S-curve: leaves the side and meets the neck tangentially
        r = neck_r + (radius - neck_r) * (1 + np.cos(np.pi * np.linspace(0, 1, 16)[1:])) / 2
    elif kind == "flask":
        r = neck_r + (radius - neck_r) * np.cos(np.pi / 2 * np.linspace(0, 1, 16)[1:]) ** 0.8
    else:  # dome, ending at an angle into the neck
        r = neck_r + (radius - neck_r) * np.cos(np.pi / 2 * np.linspace(0, 1, 16)[1:])
    pts += list(zip(r, z0 + shoulder * np.linspace(0, 1, 16)[1:], strict=True))
    return np.asarray(pts, float)


def _cap(kind: str, neck_r: float, wall: float, z0: float, z_top: float, height: float) -> g.Shape:
    """Cap profile as a solid of revolution, from z0 (its skirt's lower edge) upward."""
    rc = neck_r + 0.0018
    if kind == "stopper":  # a stem down the mouth under a wide head
        stem = neck_r - wall - 0.0002
        prof = [
            (stem, z_top - 0.012),
            (stem, z_top - 0.0005),
            (rc + 0.001, z_top),
            (rc + 0.001, z_top + height - 0.002),
            (rc - 0.001, z_top + height),
        ]
    else:
        top = z_top + 0.0015
        prof = [(rc, z0), (rc, top - 0.0015), (rc - 0.0015, top)]
        if kind == "sport":  # push-pull nozzle on the cap
            prof[-1] = (0.62 * rc, top)
            prof += [
                (0.5 * rc, top + 0.001),
                (0.5 * rc, top + height - 0.003),
                (0.3 * rc, top + height),
            ]
    return g.lathe_solid(np.asarray(prof), sections=28)


def build(rng: np.random.Generator):
    kind = ("water", "wine", "squat", "flask")[rng.integers(4)]
    cap = CAPS[kind][rng.integers(len(CAPS[kind]))]
    height_r, radius_r, neck_r_r, neck_len_r, shoulder_r = RANGES[kind]
    height = _lerp(height_r, rng.uniform())
    radius = _lerp(radius_r, rng.uniform())
    neck_r = _lerp(neck_r_r, rng.uniform())
    neck_len = _lerp(neck_len_r, rng.uniform())
    shoulder = _lerp(shoulder_r, rng.uniform())
    wall = rng.uniform(0.002, 0.0032)
    finish = rng.uniform(0.012, 0.016)  # bead ring plus threaded mouth
    bead = rng.uniform(0.0015, 0.0025)
    lip_share = rng.uniform(0.3, 0.45)  # upper part of the neck that belongs to the pour zone
    cap_h = rng.uniform(0.014, 0.02) if cap != "screw" else rng.uniform(0.011, 0.016)

    cap_above = cap_h if cap == "stopper" else 0.0015 + (cap_h if cap == "sport" else 0.0)
    z_top = height - cap_above
    z_finish = z_top - finish
    z_lip = z_finish - lip_share * neck_len
    z_neck = z_finish - neck_len
    shoulder = min(shoulder, 0.75 * z_neck)  # a short flask tapers from near its base
    body = _profile(kind, radius, neck_r, shoulder, z_neck)
    taper = 1.04 if kind == "wine" else 1.0  # wine necks thicken a little toward the shoulder
    neck = np.array(
        [
            [neck_r * (taper - (taper - 1) * s), z_neck + s * (z_lip - z_neck)]
            for s in np.linspace(0, 1, 4)
        ]
    )
    # The hand closes on the neck and the top of the shoulder: that band is the neck part.
    z_grip = z_neck - 0.25 * shoulder
    k = int(np.searchsorted(body[:, 1], z_grip))
    split = [[np.interp(z_grip, body[:, 1], body[:, 0]), z_grip]]
    body, neck = np.concatenate([body[:k], split]), np.concatenate([split, body[k:-1], neck])
    zb = z_finish + (finish - 0.006 if cap == "stopper" else 0.0)  # stoppers: bead at the very top
    # Up the neck, out over the bead ring, then the threaded mouth the cap screws on
    # (a stopper's bottle ends at its bead).
    lip = [[neck_r, z_lip], [neck_r, zb - 0.0005], [neck_r + bead, zb + 0.001]]
    if cap == "stopper":
        lip += [[neck_r + bead, z_top]]
    else:
        lip += [
            [neck_r + bead, zb + 0.003],
            [neck_r + 0.0003, zb + 0.0045],
            [neck_r + 0.0003, z_top],
        ]
    lip = np.asarray(lip)
    lip = lip[np.concatenate([[True], np.diff(lip[:, 1]) > 1e-5])]
    shapes = {
        "body": _shell(body, wall, bottom=1.6 * wall, closed_top=False),
        "neck": _shell(neck, wall, open_below=True, closed_top=False),
        "lip": g.lathe_shell(lip, wall, open_below=True, wedges=16, rows=2),
        "cap": _cap(cap, neck_r, wall, zb + 0.0045 if cap != "stopper" else z_top, z_top, cap_h),
    }
    params = {
        "variant": f"{kind}/{cap}-cap",
        "height": height,
        "radius": radius,
        "neck_radius": neck_r,
        "neck_length": neck_len,
        "shoulder_height": shoulder,
        "wall_thickness": wall,
        "finish_height": finish,
        "bead": bead,
        "lip_share": lip_share,
        "cap_height": cap_h,
    }
    return shapes, params


FAMILY = Family(
    category="Bottle",
    parts={
        "body": PartSpec(("contain", "wrap_grasp"), "glass", "base, side wall and shoulder"),
        "neck": PartSpec(("grasp",), "glass", "top of the shoulder and lower neck"),
        "lip": PartSpec(("pour",), "glass", "upper neck, bead ring and mouth"),
        "cap": PartSpec(("open",), "plastic", "screw cap, sport cap or stopper"),
    },
    size_range=(0.10, 0.33),
    variants=tuple(f"{k}/{c}-cap" for k, caps in CAPS.items() for c in caps),
    build=build,
    description="glass bottle, 10-32 cm, water/wine/squat/flask body, screw/sport cap or stopper",
)
