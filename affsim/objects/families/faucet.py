"""Faucet: a deck-mounted mixer tap with a spout and a lever or two knobs.

Parts: spout (grasp), handle (open: the lever with its cartridge cap, or both knobs),
body (column or hub and knob risers) and base (deck escutcheon or plate), the last two
without affordance.
Variants: handle ``top-lever`` (basin mixer), ``side-lever`` (kitchen mixer),
``cross-knobs`` or ``round-knobs`` (two valves on a plate); spout ``arched`` (gooseneck),
``straight`` (from the front of the body) or ``angular`` (up, over and down).  A top lever
leaves no room for a spout from the top of the column, so it only comes with a straight one.
The spout points to -y, over the basin.
"""

from __future__ import annotations

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import Family, PartSpec

HANDLES = ("top-lever", "side-lever", "cross-knobs", "round-knobs")
SPOUTS = ("arched", "straight", "angular")
COMBOS = tuple((h, s) for h in HANDLES for s in SPOUTS if h != "top-lever" or s == "straight")
OV = 0.0005  # how far touching parts reach into each other: joints are buried, not coincident


def _spout_path(kind: str, z0: float, reach: float, rise: float, stem: float, r: float):
    """Centreline (k, 3) from inside the column top (or front) to the outlet, pointing down."""
    if kind == "arched":  # straight stem, then a half ellipse over to the outlet
        t = np.linspace(0.0, np.pi, 22)
        z1 = z0 + 0.01 + stem
        arc = np.c_[np.zeros_like(t), -reach / 2 * (1 - np.cos(t)), z1 + rise * np.sin(t)]
        return np.concatenate([[[0.0, 0.0, z0]], arc])
    # angular: up, a tight bend forward, along, a tight bend down
    rb = 2.5 * r
    up = z0 + rise
    bend1 = g.arc((0, -rb, up), rb, 0.0, np.pi / 2, ((0, 1, 0), (0, 0, 1)), 6)
    bend2 = g.arc((0, -reach + rb, up), rb, np.pi / 2, 0.0, ((0, -1, 0), (0, 0, 1)), 6)
    tail = [[0.0, -reach, up - 0.015]]
    return np.concatenate([[[0.0, 0.0, z0]], bend1, bend2, tail])


def _lever(start, direction, length: float, width: float, thick: float) -> g.Shape:
    """A flat tapering lever blade from ``start`` along unit ``direction``."""
    d = np.asarray(direction, float)
    side = np.array([1.0, 0.0, 0.0])
    up = np.cross(d, side)
    pts = [np.asarray(start) + a * length * d + sw * w / 2 * side + st * t / 2 * up
           for a, w, t in ((0.0, width, thick), (1.0, 0.75 * width, 0.8 * thick))
           for sw in (-1, 1) for st in (-1, 1)]
    return g.hull(pts)


def _knob(kind: str, x: float, z: float, radius: float, height: float) -> g.Shape:
    """A valve knob on the riser top at (x, 0, z): a four-spoke cross or a fluted dome."""
    if kind == "round-knobs":
        prof = [[0.55 * radius, 0.0], [radius, 0.35 * height], [0.92 * radius, 0.8 * height],
                [0.5 * radius, height]]
        return g.lathe_solid(prof, sections=24).translated((x, 0.0, z - OV))
    hub = g.cylinder(0.009, (x, 0, z - OV), (x, 0, z + 0.022), 16)
    parts = [hub]
    for a in np.pi / 4 + np.arange(4) * np.pi / 2:  # spokes with ball ends
        end = (x + radius * np.cos(a), radius * np.sin(a), z + 0.016)
        parts += [g.tube(np.array([(x, 0, z + 0.014), end]), 0.005, 10),
                  g.ellipsoid((0.0065, 0.0065, 0.0065), end, subdivisions=1)]
    return g.union(parts)


def build(rng: np.random.Generator):
    handle, spout = COMBOS[rng.integers(len(COMBOS))]
    knobs = handle.endswith("knobs")
    col_r = rng.uniform(0.016, 0.024)
    col_h = rng.uniform(0.05, 0.1) if knobs else rng.uniform(0.06, 0.16)
    base_t = rng.uniform(0.006, 0.012)
    base_scale = rng.uniform(1.5, 2.2)
    spacing = rng.uniform(0.1, 0.2)  # knob centres: 4" centreset to 8" widespread
    spout_r = rng.uniform(0.008, 0.012)
    reach = rng.uniform(0.1, 0.22)
    rise = rng.uniform(0.06, 0.16)
    stem = rng.uniform(0.0, 0.08)
    tilt = rng.uniform(0.0, 0.25)
    lever_len = rng.uniform(0.06, 0.12)
    lever_w = rng.uniform(0.012, 0.022)
    lever_tilt = rng.uniform(0.1, 0.5)
    knob_r = rng.uniform(0.02, 0.03)
    riser_h = rng.uniform(0.02, 0.04)

    r_base = base_scale * col_r
    if knobs:  # bevelled plate under the hub and both valves
        length, width = spacing + 2 * r_base, 2 * r_base
        bottom = np.c_[g.rounded_rect(length, width, 0.45 * width, 5), np.zeros(20)]
        top = np.c_[g.rounded_rect(length - 0.006, width - 0.006, 0.45 * width - 0.003, 5),
                    np.full(20, base_t)]
        base = g.hull(np.concatenate([bottom, top]))
    else:
        base = g.lathe_solid([[r_base, 0.0], [r_base, 0.6 * base_t], [0.85 * r_base, base_t]])
    column = g.lathe_solid([[col_r, base_t - OV], [col_r, base_t + 0.85 * col_h],
                            [0.94 * col_r, base_t + col_h]])
    body = [column]
    z_top = base_t + col_h
    if knobs:
        body += [g.cylinder(0.016, (sx * spacing / 2, 0, base_t - OV),
                            (sx * spacing / 2, 0, base_t + riser_h), 20) for sx in (-1, 1)]
        parts = [_knob(handle, sx * spacing / 2, base_t + riser_h, knob_r, 0.03) for sx in (-1, 1)]
        handle_shape = g.union(parts)
    elif handle == "top-lever":  # cartridge cap on the column, blade pointing back and up
        cap = g.cylinder(0.9 * col_r, (0, 0, z_top - OV), (0, 0, z_top + 0.02), 24)
        d = (0.0, np.cos(lever_tilt), np.sin(lever_tilt))
        handle_shape = g.union([cap, _lever((0, 0, z_top + 0.012), d, lever_len, lever_w, 0.008)])
    else:  # side lever: cartridge out of the +x side, a pin handle pointing up and back
        zc = base_t + 0.6 * col_h
        x1 = col_r + 0.018
        cart = g.cylinder(0.013, (0.5 * col_r, 0, zc), (x1, 0, zc), 20)
        pin_end = (x1 - 0.006, lever_len * np.sin(lever_tilt), zc + lever_len * np.cos(lever_tilt))
        pin = g.tube(np.array([(x1 - 0.006, 0, zc), pin_end]), lever_w / 2, 12)
        knob = g.ellipsoid((0.6 * lever_w,) * 3, pin_end, subdivisions=2)
        handle_shape = g.union([cart, pin, knob])

    if spout == "straight":  # from the front of the body, dipping a little toward the outlet
        z_s = base_t + 0.78 * col_h
        tilt = min(tilt, max(0.0, np.arctan((z_s - base_t - 0.035) / reach)))
        tip = np.array([0.0, -reach, z_s - reach * np.tan(tilt)])
        spout_shape = g.union([
            g.tube(np.stack([(0.0, 0.0, z_s), tip]), spout_r, 16),
            g.cylinder(1.1 * spout_r, tip + np.array([0, 0, 0.4 * spout_r]),
                       tip - np.array([0, 0, 1.6 * spout_r]), 16),
        ])
    else:
        path = _spout_path(spout, z_top - 0.01, reach, rise, stem, spout_r)
        outlet = path[-1]
        spout_shape = g.union([
            g.tube(path, spout_r, 16),
            g.cylinder(1.1 * spout_r, outlet + np.array([0, 0, 0.01]),
                       outlet - np.array([0, 0, 0.008]), 16),  # aerator
        ])

    params = {
        "variant": f"{handle}/{spout}",
        "column_radius": col_r, "column_height": col_h, "base_thickness": base_t,
        "base_scale": base_scale, "knob_spacing": spacing, "spout_radius": spout_r,
        "reach": reach, "rise": rise, "stem": stem, "tilt": float(tilt), "lever_length": lever_len,
        "lever_width": lever_w, "lever_tilt": lever_tilt, "knob_radius": knob_r,
        "riser_height": riser_h,
    }
    shapes = {"spout": spout_shape, "handle": handle_shape, "body": g.union(body), "base": base}
    return shapes, params


FAMILY = Family(
    category="Faucet",
    parts={
        # The spout is a hollow brass tube, which weighs about what a solid aluminium rod does;
        # modelled solid in brass, long goosenecks would tip the tap over.
        "spout": PartSpec(("grasp",), "aluminium", "spout tube and aerator"),
        "handle": PartSpec(("open",), "brass", "lever and cartridge cap, or the two knobs"),
        "body": PartSpec((), "brass", "column or hub, and the knob risers"),
        "base": PartSpec((), "brass", "deck escutcheon or plate"),
    },
    size_range=(0.12, 0.45),
    variants=tuple(f"{h}/{s}" for h, s in COMBOS),
    build=build,
    description="deck-mounted mixer tap, lever or two knobs, arched/straight/angular spout",
)
