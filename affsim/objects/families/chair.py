"""Chair: a seat on legs, a pedestal or a sled frame, with a back and optional arms.

Parts: seat (sit), back (support), armrests (support), legs / base / sled (move).
Variants: the base is ``four-legs`` (wooden legs with stretchers), ``pedestal`` (an
office chair: gas column and five-spoke star base on casters) or ``sled`` (two bent
tube runners); the chair has ``arms`` or is ``armless``.

Frame: x across the seat, y from the front (-y) to the back (+y), z up.
"""

from __future__ import annotations

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import BuildResult, Family, PartSpec

BASES = ("four-legs", "pedestal", "sled")
ARMS = ("arms", "armless")


def _board(width: float, height: float, thickness: float, radius: float) -> g.Shape:
    """Upright board centred at the origin: width along x, height along z, thickness along y."""
    outline = g.rounded_rect(width, height, radius)
    return g.prism(outline, -thickness / 2, thickness / 2).rotated((1, 0, 0), np.pi / 2)


def _cushion(width: float, depth: float, z0: float, z1: float, radius: float) -> g.Shape:
    """Seat slab with a chamfered underside, one convex piece."""
    inset = min(0.012, 0.3 * (z1 - z0))
    top = g.rounded_rect(width, depth, radius)
    bottom = g.rounded_rect(width - 2 * inset, depth - 2 * inset, max(radius - inset, 0.002))
    return g.hull(
        np.concatenate([np.c_[top, np.full(len(top), z1)], np.c_[bottom, np.full(len(bottom), z0)]])
    )


def _rounded_path(corners: np.ndarray, radius: float, count: int = 6) -> np.ndarray:
    """Polyline through ``corners`` (k, 3) with every interior corner filleted by ``radius``."""
    pts = [corners[0]]
    for a, p, b in zip(corners[:-2], corners[1:-1], corners[2:], strict=True):
        u, v = (a - p) / np.linalg.norm(a - p), (b - p) / np.linalg.norm(b - p)
        half = 0.5 * np.arccos(np.clip(u @ v, -1.0, 1.0))
        reach = radius / np.tan(half)
        bisector = (u + v) / np.linalg.norm(u + v)
        centre = p + bisector * radius / np.sin(half)
        start, stop = p + u * reach - centre, p + v * reach - centre
        for s in np.linspace(0.0, 1.0, count):
            d = (1 - s) * start + s * stop
            pts.append(centre + radius * d / np.linalg.norm(d))
    pts.append(corners[-1])
    return np.asarray(pts)


def _four_legs(w: float, d: float, top: float, t: float, taper: float) -> g.Shape:
    """Four tapered square legs under the seat corners, joined by side and front stretchers."""
    xs, ys = w / 2 - t / 2 - 0.01, d / 2 - t / 2 - 0.01
    shapes = []
    for sx in (-1, 1):
        for sy in (-1, 1):
            c = np.array([sx * xs, sy * ys])
            sq = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * t / 2
            pts = [[*(c + q * taper), 0.0] for q in sq] + [[*(c + q), top] for q in sq]
            shapes.append(g.hull(pts))
    rail_z, s = 0.32 * top, 0.55 * t  # stretchers low enough to clear the sitter's heels
    for sx in (-1, 1):
        shapes.append(
            g.box_between(
                (sx * xs - s / 2, -ys, rail_z - s / 2), (sx * xs + s / 2, ys, rail_z + s / 2)
            )
        )
    shapes.append(
        g.box_between((-xs, -ys - s / 2, rail_z - s / 2), (xs, -ys + s / 2, rail_z + s / 2))
    )
    return g.union(shapes)


def _star_base(top: float, spread: float) -> g.Shape:
    """Office base: five tapered spokes on casters, a hub, a gas column and a seat plate."""
    wheel_r, hub_r = 0.025, 0.045
    zb = 2 * wheel_r + 0.012  # spoke underside, above the caster stems
    shapes = [g.cylinder(hub_r, (0, 0, zb - 0.005), (0, 0, zb + 0.075))]
    for k in range(5):
        phi = -np.pi / 2 + 2 * np.pi * k / 5  # one spoke straight forward
        u, p = np.array([np.cos(phi), np.sin(phi), 0]), np.array([-np.sin(phi), np.cos(phi), 0])
        tip, ez = spread * u, np.array([0.0, 0.0, 1.0])
        # Deep and wide at the hub, thinner toward the tip.
        pts = [s * 0.02 * p + z * ez for s in (-1, 1) for z in (zb, zb + 0.05)]
        pts += [tip + s * 0.016 * p + z * ez for s in (-1, 1) for z in (zb, zb + 0.028)]
        shapes.append(g.hull(pts))
        c = tip - 0.015 * u
        shapes.append(g.cylinder(0.006, (*c[:2], wheel_r), (*c[:2], zb + 0.01)))
        hub = c + wheel_r * ez
        shapes.append(g.cylinder(wheel_r, hub - 0.015 * p, hub + 0.015 * p, sections=20))
    shapes.append(g.cylinder(0.032, (0, 0, zb + 0.07), (0, 0, zb + 0.22)))  # column shroud
    shapes.append(g.cylinder(0.014, (0, 0, zb + 0.2), (0, 0, top - 0.03)))  # gas spring rod
    shapes.append(g.box_between((-0.1, -0.1, top - 0.045), (0.1, 0.1, top + 0.002)))
    return g.union(shapes)


def _sled(w: float, d: float, top: float, r: float) -> g.Shape:
    """Two tube runners: up from the floor to the seat at front and back, plus cross bars."""
    x, shapes = w / 2 - 0.03, []
    z_top = top + 0.3 * r  # tube ends reach into the seat
    for sx in (-1, 1):
        corners = np.array(
            [
                [sx * x, -d / 2 + 0.05, z_top],
                [sx * x, -d / 2 - 0.01, r],
                [sx * x, d / 2 - 0.02, r],
                [sx * x, d / 2 - 0.05, z_top],
            ]
        )
        shapes.append(g.tube(_rounded_path(corners, 0.06, 4), r, sections=12))
    for y in (-d / 2 + 0.05, d / 2 - 0.05):
        shapes.append(
            g.cylinder(0.8 * r, (-x, y, top - 0.8 * r), (x, y, top - 0.8 * r), sections=12)
        )
    return g.union(shapes)


def build(rng: np.random.Generator) -> BuildResult:
    """Draw one chair.

    Args:
        rng: the only source of randomness.

    Returns:
        Shapes by part name, and every drawn parameter plus ``"variant"``.
    """
    base = BASES[rng.integers(len(BASES))]
    arms = ARMS[rng.integers(len(ARMS))]
    height = rng.uniform(0.82, 0.98)
    seat_h = rng.uniform(0.43, 0.48)  # seat surface above the floor
    seat_w = rng.uniform(0.40, 0.50)
    seat_d = rng.uniform(0.40, 0.48)
    seat_t = rng.uniform(0.025, 0.045) + (0.025 if base == "pedestal" else 0.0)
    corner = rng.uniform(0.01, 0.08)
    tilt = rng.uniform(0.04, 0.22)  # back recline, radians
    back_t = rng.uniform(0.018, 0.035) + (0.02 if base == "pedestal" else 0.0)
    u_frac = rng.uniform()
    panel_frac = {
        "four-legs": 0.3 + 0.4 * u_frac,
        "pedestal": 0.6 + 0.3 * u_frac,
        "sled": 0.6 + 0.35 * u_frac,
    }[base]
    leg_t = rng.uniform(0.028, 0.045)
    taper = rng.uniform(0.65, 1.0)
    star_r = rng.uniform(0.28, 0.33)
    tube_r = rng.uniform(0.009, 0.012)
    arm_h = rng.uniform(0.18, 0.24)  # armrest above the seat
    arm_w = rng.uniform(0.04, 0.06)

    bottom = seat_h - seat_t
    seat = _cushion(seat_w, seat_d, bottom, seat_h, corner)
    # Back: built upright about a pivot on the seat's rear edge, then reclined.
    length = (height - seat_h) / np.cos(tilt)
    z_panel = length * (1 - panel_frac)
    pivot_y = seat_d / 2 - back_t / 2 + (back_t / 2 + 0.008 if base == "pedestal" else 0.0)
    back_parts = [
        _board(seat_w * 0.96, length - z_panel, back_t, min(corner * 2, 0.1)).translated(
            (0, 0, (z_panel + length) / 2)
        )
    ]
    if base == "pedestal":  # a spine from under the seat to the back panel
        back_parts.append(
            g.box_between(
                (-0.035, -back_t / 2, -seat_t - 0.02), (0.035, back_t / 2, z_panel + 0.02)
            )
        )
        back_parts.append(
            g.box_between(
                (-0.035, -0.12 - back_t, -seat_t - 0.02), (0.035, -back_t / 2 + 0.002, -seat_t)
            )
        )
    else:  # two posts over the rear legs
        px = seat_w / 2 - leg_t / 2 - 0.01
        back_parts += [
            g.box_between(
                (sx * px - leg_t / 2, -back_t / 2, -0.5 * seat_t),
                (sx * px + leg_t / 2, back_t / 2, z_panel + 0.02),
            )
            for sx in (-1, 1)
        ]
    back = g.union(back_parts).rotated((1, 0, 0), -tilt).translated((0, pivot_y, seat_h))

    shapes = {"seat": seat, "back": back}
    if arms == "arms":
        ax, pad_t = seat_w / 2 - arm_w / 2, 0.025
        y_end = pivot_y + arm_h * np.tan(tilt)
        pads = []
        for sx in (-1, 1):
            pads.append(
                g.box_between(
                    (sx * ax - arm_w / 2, -seat_d / 2 + 0.03, seat_h + arm_h),
                    (sx * ax + arm_w / 2, y_end, seat_h + arm_h + pad_t),
                )
            )
            pads.append(
                g.box_between(
                    (sx * ax - 0.35 * arm_w, -seat_d / 2 + 0.05, seat_h - 0.01),
                    (sx * ax + 0.35 * arm_w, -seat_d / 2 + 0.08, seat_h + arm_h + 0.002),
                )
            )
        shapes["armrests"] = g.union(pads)
    if base == "four-legs":
        shapes["legs"] = _four_legs(seat_w, seat_d, bottom + 0.004, leg_t, taper)
    elif base == "pedestal":
        shapes["base"] = _star_base(bottom, star_r)
    else:
        shapes["sled"] = _sled(seat_w, seat_d, bottom, tube_r)

    params = {
        "variant": f"{base}/{arms}",
        "height": height,
        "seat_height": seat_h,
        "seat_width": seat_w,
        "seat_depth": seat_d,
        "seat_thickness": seat_t,
        "corner_radius": corner,
        "back_tilt": tilt,
        "back_thickness": back_t,
        "back_panel_fraction": panel_frac,
        "leg_thickness": leg_t,
        "leg_taper": taper,
        "star_radius": star_r,
        "tube_radius": tube_r,
        "arm_height": arm_h,
        "arm_width": arm_w,
    }
    return shapes, params


FAMILY = Family(
    category="Chair",
    parts={
        "seat": PartSpec(("sit",), "wood", "seat board or cushion"),
        "back": PartSpec(("support",), "wood", "backrest panel with its posts or spine"),
        "armrests": PartSpec(("support",), "wood", "arm pads and their front posts"),
        "legs": PartSpec(("move",), "wood", "four legs and stretchers"),
        "base": PartSpec(("move",), "plastic", "star base, casters and gas column"),
        "sled": PartSpec(("move",), "aluminium", "bent tube runners and cross bars"),
    },
    size_range=(0.8, 1.0),
    variants=tuple(f"{b}/{a}" for b in BASES for a in ARMS),
    build=build,
    description="chair 0.82-0.98 m: four legs, office star base or sled runners, arms optional",
)
