"""Clock: an analogue dial with hands in a case, wall or desk style.

Parts: face (display: dial, hour marks, hands), case (the round shell or
square block round the dial), base (wooden plinth of a mantel clock), bells
(an alarm clock's two bells, their posts and the hammer), legs (an alarm
clock's legs and feet); only the face carries an affordance.
Variants: ``wall`` (large round wall clock lying face up), ``stand`` (round
clock upright on a plinth), ``square`` (square desk clock with a round dial
and bezel ring), ``alarm`` (twin-bell alarm clock on two legs).
"""

from __future__ import annotations

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import Family, PartSpec

VARIANTS = ("wall", "stand", "square", "alarm")
DIAL_T = 0.002  # dial plate thickness
UPRIGHT = (np.array([1.0, 0.0, 0.0]), np.pi / 2)  # dial normal +z -> -y, 12 o'clock -> up


def _hand(length: float, tail: float, width: float, angle: float, z0: float) -> g.Shape:
    """Tapered hand pointing ``angle`` clockwise from 12 (+y), 1.5 mm thick from ``z0``."""
    quad = np.array(
        [[-width / 2, -tail], [width / 2, -tail], [width / 6, length], [-width / 6, length]]
    )
    return g.prism(quad, z0, z0 + 0.0015).rotated((0, 0, 1), -angle)


def _face(radius: float, hours: float, second: float, tick: float, marks: int) -> g.Shape:
    """Dial disc (top at z = 0, facing +z), hour marks and three hands."""
    parts = [g.cylinder(radius, (0, 0, -DIAL_T), (0, 0, 0), 48)]
    for i in range(marks):
        a = 2 * np.pi * i / marks
        major = i % (marks // 4) == 0
        length = tick * (1.6 if major else 1.0)
        w = max(0.012 * radius, 0.0012) * (2.0 if major else 1.0)
        bar = g.box_between((-w / 2, 0.93 * radius - length, -2e-4), (w / 2, 0.93 * radius, 0.0012))
        parts.append(bar.rotated((0, 0, 1), -a))
    minute = 2 * np.pi * (hours % 1.0)
    parts.append(_hand(0.52 * radius, 0.12 * radius, 0.07 * radius, 2 * np.pi * hours / 12, -2e-4))
    parts.append(_hand(0.8 * radius, 0.15 * radius, 0.05 * radius, minute, 0.0011))
    parts.append(_hand(0.88 * radius, 0.2 * radius, max(0.012 * radius, 0.0015), second, 0.0024))
    parts.append(g.cylinder(0.05 * radius, (0, 0, -2e-4), (0, 0, 0.0045), 16))  # centre boss
    return g.union(parts)


def _case_profile(radius: float, depth: float, bevel: float) -> np.ndarray:
    """Outer (r, z) profile of a round case, back at z = 0, barrel-bevelled by ``bevel``."""
    return np.c_[
        radius * np.array([1 - bevel, 1.0, 1 - 0.3 * bevel]), np.array([0.0, 0.55, 1.0]) * depth
    ]


def _round_case(radius: float, wall: float, depth: float, recess: float, bevel: float) -> g.Shape:
    """Round case for a dial whose top is at z = 0: a solid back up to the dial, a rim above.

    The back is solid (no hidden cavity behind the dial) and the rim is a
    thin band standing on it, ``recess`` proud of the dial.
    """
    prof = _case_profile(radius, depth, bevel)
    z_f = depth - recess - DIAL_T  # top of the back, where the dial sits
    joint = [np.interp(z_f, prof[:, 1], prof[:, 0]), z_f]
    back = g.lathe_solid(np.concatenate([prof[prof[:, 1] < z_f - 1e-4], [joint]]), 48)
    rim_prof = np.concatenate([[joint], prof[prof[:, 1] > z_f + 1e-4]])
    rim = g.lathe_shell(rim_prof, wall, open_below=True, rows=1, sections=48)
    return g.union([back, rim]).translated((0, 0, recess - depth))


def build(rng: np.random.Generator):
    """Draw a clock; returns shapes by part name and the drawn parameters."""
    shapes, params = _build(rng)
    return shapes, {k: float(v) if isinstance(v, float) else v for k, v in params.items()}


def _build(rng: np.random.Generator):
    """The variants' geometry; params may hold numpy floats."""
    variant = VARIANTS[rng.integers(len(VARIANTS))]
    hours, second = rng.uniform(0.0, 12.0), rng.uniform(0.0, 2 * np.pi)
    marks = (4, 12)[rng.integers(2)]
    u = rng.uniform(size=4)
    recess = rng.uniform(0.006, 0.012)
    bevel = rng.uniform(0.0, 0.06)
    if variant == "wall":
        radius, depth, wall = 0.11 + 0.09 * u[0], 0.016 + 0.012 * u[1], 0.006 + 0.012 * u[2]
    elif variant == "alarm":
        radius, depth, wall = 0.045 + 0.025 * u[0], 0.035 + 0.025 * u[1], 0.004 + 0.004 * u[2]
    elif variant == "stand":
        radius, depth, wall = 0.055 + 0.035 * u[0], 0.03 + 0.02 * u[1], 0.005 + 0.01 * u[2]
    else:  # square: radius is the dial's; the block is a margin wider
        radius, depth, wall = 0.04 + 0.03 * u[0], 0.03 + 0.02 * u[1], 0.003 + 0.005 * u[2]
    # Dial edge 0.3 mm into the case wall, where the bevelled wall meets it.
    r_at_dial = np.interp(depth - recess, *_case_profile(radius, depth, bevel)[:, ::-1].T)
    dial_r = (radius if variant == "square" else r_at_dial) - wall + 3e-4
    tick = (0.05 + 0.05 * u[3]) * dial_r
    face = _face(dial_r, hours, second, tick, marks)
    params: dict[str, float | int | str] = {
        "variant": variant,
        "radius": radius,
        "depth": depth,
        "rim_width": wall,
        "recess": recess,
        "bevel": bevel,
        "time_hours": hours,
        "second_angle": second,
        "hour_marks": marks,
        "tick_length": tick,
    }
    if variant == "square":
        # Square block; the "radius" is the dial's, the block is wider by a margin.
        half = radius + rng.uniform(0.006, 0.02)
        corner = rng.uniform(0.003, 0.3 * half)
        block = g.prism(g.rounded_rect(2 * half, 2 * half, corner, 5), -depth, 0.0)
        ring_h = recess + DIAL_T  # the dial stands proud of the block by DIAL_T
        ring = g.lathe_shell(np.array([[radius, -1e-3], [radius, ring_h]]), wall, wedges=24, rows=1)
        face = face.translated((0, 0, DIAL_T - 3e-4))  # dial stands proud of the block face
        case = g.union([block, ring])
        params |= {"block_half_width": half, "block_corner": corner}
        shapes = {"face": face, "case": case}
        shapes = {k: s.rotated(*UPRIGHT) for k, s in shapes.items()}
        return shapes, params
    case = _round_case(radius, wall, depth, recess, bevel)
    if variant == "wall":
        return {"face": face, "case": case}, params
    face, case = face.rotated(*UPRIGHT), case.rotated(*UPRIGHT)
    shapes = {"face": face, "case": case}
    y_mid = depth / 2 - recess  # upright, the case spans y in [-recess, depth - recess]
    if variant == "stand":
        embed = rng.uniform(0.004, 0.008)
        bw, bd, bh = (
            rng.uniform(1.1, 1.6) * radius,
            depth + rng.uniform(0.01, 0.03),
            rng.uniform(0.015, 0.035),
        )
        zc = bh + radius - embed
        shapes = {k: s.translated((0, 0, zc)) for k, s in shapes.items()}
        shapes["base"] = g.box_between((-bw / 2, y_mid - bd / 2, 0.0), (bw / 2, y_mid + bd / 2, bh))
        params |= {"base_width": bw, "base_depth": bd, "base_height": bh, "embed": embed}
        return shapes, params
    # Alarm clock: legs splayed below, bells on posts above, the hammer between them.
    drop, spread = rng.uniform(0.01, 0.02), np.deg2rad(rng.uniform(35.0, 50.0))
    bell_r, bell_a = rng.uniform(0.32, 0.45) * radius, np.deg2rad(rng.uniform(35.0, 48.0))
    foot_r = rng.uniform(0.011, 0.015)
    zc = radius + drop + 0.004
    shapes = {k: s.translated((0, 0, zc)) for k, s in shapes.items()}
    legs, bells = [], []
    lift = np.array([0.0, 0.0, 0.002])  # half the foot disc's thickness
    for sign in (-1.0, 1.0):
        root = np.array(
            [sign * 0.85 * radius * np.sin(spread), y_mid, zc - 0.85 * radius * np.cos(spread)]
        )
        foot = np.array([sign * (radius * np.sin(spread) + 0.2 * drop), y_mid, 0.002])
        legs += [
            g.cylinder(0.0035, root, foot, 12),
            # Feet elongated front to back: the only support against tipping that way.
            g.prism(g.superellipse(foot_r, 1.7 * foot_r, 2.0, 20) + foot[:2], 0.0, 2 * lift[2]),
        ]
        axis = np.array([sign * np.sin(bell_a), 0.0, np.cos(bell_a)])
        centre = np.array([0.0, y_mid, zc]) + (radius + 0.25 * bell_r) * axis
        bells.append(_bell(bell_r, centre, axis))
        bells.append(
            g.cylinder(0.003, centre - 0.5 * bell_r * axis, centre + 0.5 * bell_r * axis, 12)
        )
    top = np.array([0.0, y_mid, zc + radius + 0.5 * bell_r])
    bells.append(g.cylinder(0.002, top - [0, 0, 0.6 * bell_r], top, 10))
    bells.append(g.ellipsoid((0.005, 0.005, 0.004), top, subdivisions=1))
    shapes |= {"legs": g.union(legs), "bells": g.union(bells)}
    params |= {
        "leg_drop": drop,
        "leg_spread": spread,
        "bell_radius": bell_r,
        "bell_angle": bell_a,
        "foot_radius": foot_r,
    }
    return shapes, params


def _bell(radius: float, centre: np.ndarray, axis: np.ndarray) -> g.Shape:
    """Thin brass dome of ``radius``, rim at ``centre``, apex along ``axis``."""
    s = np.linspace(0.0, 1.0, 6)
    prof = np.c_[
        radius * (0.15 + 0.85 * np.sin(0.5 * np.pi * s)),
        0.8 * radius * (1 - np.cos(0.5 * np.pi * s)),
    ]
    dome = g.lathe_shell(prof, 0.0015, bottom=0.0015, wedges=12, rows=2, sections=24)
    m = np.eye(4)
    m[:3, :3] = g.frame_from_z(axis)
    m[:3, 3] = centre
    # Flip apex up with the rim at z = 0, then point the apex along the axis.
    flip = g.translation((0, 0, 0.8 * radius)) @ g.rotation((1, 0, 0), np.pi)
    return dome.transformed(m @ flip)


FAMILY = Family(
    category="Clock",
    parts={
        "face": PartSpec(("display",), "plastic", "dial, hour marks and hands"),
        "case": PartSpec((), "plastic", "round shell or square block round the dial"),
        "base": PartSpec((), "wood", "plinth"),
        "bells": PartSpec((), "brass", "alarm bells, their posts and the hammer"),
        "legs": PartSpec((), "steel", "legs and feet"),
    },
    size_range=(0.09, 0.42),
    variants=VARIANTS,
    build=build,
    description="analogue clock: wall clock lying face up, mantel, square desk or twin-bell alarm",
)
