"""Earphone (headphones): a headband with two ear cups, lying flat on the table.

The cups are swivelled flat, as headphones are put down on a desk: the band's
arc lies in a horizontal plane, standing on its edge between the cups.

Parts: headband (grasp), cushion (grasp: padding under the band, some
variants), cups (listen: the housings and their speaker faces), pads (listen:
the ear cushions), yokes (none: sliders, forks and hinge pins).
Variants: ``over-ear`` or ``on-ear`` (cup size); ``round`` or ``oval`` cups;
``fork`` (a yoke around the cup) or ``stem`` (a single arm) mount; ``padded``
or ``plain`` band; ``pads-down`` or ``pads-up`` on the table.
"""

from __future__ import annotations

import itertools

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import Family, PartSpec

SIZES = ("over-ear", "on-ear")
CUPS = ("round", "oval")
MOUNTS = ("fork", "stem")
BANDS = ("padded", "plain")
POSES = ("pads-down", "pads-up")


def _sweep_flat(path: np.ndarray, radial: float, vertical: float) -> g.Shape:
    """A band of rounded-rectangle section swept along a path in a horizontal plane."""
    tangent = np.gradient(path, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    side = np.cross(tangent, [0.0, 0.0, 1.0])
    outline = g.rounded_rect(radial, vertical, 0.35 * min(radial, vertical), 4)
    rings = (
        path[:, None, :]
        + outline[None, :, :1] * side[:, None, :]
        + outline[None, :, 1:] * np.array([0, 0, 1.0])
    )
    return g.loft(rings)


def _cup(
    radius: float, depth: float, pad_r: float, pad_flat: float, stretch: float
) -> tuple[g.Shape, g.Shape]:
    """Housing and pad of one cup, pads up, back on z = 0, centred on the z axis."""
    e = 0.4 * depth  # rounded back edge
    a = np.linspace(0, np.pi / 2, 4)
    prof = np.concatenate(
        [np.c_[radius - e * (1 - np.sin(a)), e * (1 - np.cos(a))], [[radius, depth]]]
    )
    prof[0, 0] = max(prof[0, 0], 0.5 * radius)
    housing = g.lathe_solid(prof, sections=28)
    ring = g.superellipse(radius - 0.7 * pad_r, radius - 0.7 * pad_r, 2.0, 20)
    pad = g.tube(np.c_[ring, np.zeros(len(ring))], pad_r, 12, closed=True)
    pad = pad.scaled((1, 1, pad_flat)).translated((0, 0, depth + 0.7 * pad_r * pad_flat))
    return housing.scaled((1, stretch, 1)), pad.scaled((1, stretch, 1))


def build(rng: np.random.Generator):
    size, cups, mount, band, pose = (
        opts[rng.integers(2)] for opts in (SIZES, CUPS, MOUNTS, BANDS, POSES)
    )
    over = size == "over-ear"
    radius = rng.uniform(0.04, 0.048) if over else rng.uniform(0.028, 0.036)
    depth = rng.uniform(0.016, 0.022) if over else rng.uniform(0.012, 0.017)
    pad_r = rng.uniform(0.009, 0.012) if over else rng.uniform(0.0065, 0.009)
    pad_flat = rng.uniform(0.7, 0.9)
    stretch = rng.uniform(1.15, 1.3) if cups == "oval" else 1.0
    half_span = max(rng.uniform(0.058, 0.072), radius + 0.014)
    arch = rng.uniform(0.07, 0.095)
    arch_power = rng.uniform(0.75, 1.0)  # < 1 squares the arch's shoulders
    slider = rng.uniform(0.008, 0.025)
    band_t = rng.uniform(0.005, 0.009)
    band_w = rng.uniform(0.018, 0.035)
    rod = rng.uniform(0.0025, 0.0035)  # fork / arm radius
    cushion_t = rng.uniform(0.006, 0.01)

    housing, pad = _cup(radius, depth, pad_r, pad_flat, stretch)
    pad_h = 1.7 * pad_r * pad_flat  # how far the pad stands above the housing
    if pose == "pads-down":  # turn the cup over about x onto its pad
        housing, pad = (
            s.rotated((1, 0, 0), np.pi).translated((0, 0, depth + pad_h)) for s in (housing, pad)
        )
    z_mid = (pad_h if pose == "pads-down" else 0.0) + depth / 2
    # The band stands on its edge on the table beside the cups: with the cups it
    # makes a wide tripod, so the heavy end can't tip the headphones over.
    band_w = min(band_w, depth + pad_h)
    z_band = band_w / 2
    ry = radius * stretch
    gap = 0.003
    apex = ry + gap + rod if mount == "fork" else ry - 0.002
    y0 = apex + slider

    theta = np.linspace(0, np.pi, 25)
    path = np.c_[
        -half_span * np.cos(theta),
        y0 + arch * np.sin(theta) ** arch_power,
        np.full_like(theta, z_band),
    ]
    shapes = {"headband": _sweep_flat(path, band_t, band_w)}
    if band == "padded":
        tangent = np.gradient(path, axis=0)
        inner = np.cross(tangent / np.linalg.norm(tangent, axis=1, keepdims=True), [0.0, 0.0, 1.0])
        mid = path[5:-5] + (0.5 * band_t + 0.45 * cushion_t) * inner[5:-5]
        shapes["cushion"] = _sweep_flat(mid, cushion_t, 0.8 * band_w)
    cup_parts, pad_parts, yokes = [], [], []
    for sx in (-1, 1):
        cx = sx * half_span
        cup_parts.append(housing.translated((cx, 0, 0)))
        pad_parts.append(pad.translated((cx, 0, 0)))
        # Slider: a flat strip from inside the band's end down to the hinge height.
        ends = [(y0 + 0.008, z_band), (apex - rod, z_mid)]
        yokes.append(
            g.hull(
                [
                    (cx + dx, y, max(z + dz, 0.001))  # never below the table
                    for y, z in ends
                    for dx in (-0.004, 0.004)
                    for dz in (-0.3 * band_w, 0.3 * band_w)
                ]
            )
        )
        if mount == "fork":  # a half ring around the cup, pinned to it at both sides
            arc = g.arc((cx, 0, z_mid), 1.0, 0, np.pi, ((1, 0, 0), (0, 1, 0)), 10)
            arc = (arc - [cx, 0, z_mid]) * [radius + gap + rod, ry + gap + rod, 0] + [cx, 0, z_mid]
            yokes.append(g.tube(arc, rod, 10))
            for s in (-1, 1):
                yokes.append(
                    g.cylinder(
                        1.2 * rod,
                        (cx + s * (radius + gap + rod), 0, z_mid),
                        (cx + s * (radius - 0.003), 0, z_mid),
                        12,
                    )
                )
        else:  # one arm into a hinge block on the cup's rim
            yokes.append(
                g.box_between(
                    (cx - 0.006, ry - 0.004, z_mid - 0.35 * depth),
                    (cx + 0.006, apex + rod, z_mid + 0.35 * depth),
                )
            )
    shapes.update(cups=g.union(cup_parts), pads=g.union(pad_parts), yokes=g.union(yokes))
    params = {
        "variant": f"{size}/{cups}/{mount}/{band}/{pose}",
        "cup_radius": radius,
        "cup_depth": depth,
        "pad_radius": pad_r,
        "pad_flatten": pad_flat,
        "cup_stretch": stretch,
        "half_span": half_span,
        "arch_height": arch,
        "arch_power": arch_power,
        "slider_length": slider,
        "band_thickness": band_t,
        "band_width": band_w,
        "rod_radius": rod,
        "cushion_thickness": cushion_t if band == "padded" else 0.0,
    }
    return shapes, params


FAMILY = Family(
    category="Earphone",
    parts={
        "headband": PartSpec(("grasp",), "plastic", "arched band over the head"),
        "cushion": PartSpec(("grasp",), "leather", "padding under the band (padded variants)"),
        "cups": PartSpec(("listen",), "plastic", "ear cup housings with the speaker faces"),
        "pads": PartSpec(("listen",), "foam", "ear cushions on the cups"),
        "yokes": PartSpec((), "aluminium", "sliders, forks or arms and hinge pins"),
    },
    size_range=(0.14, 0.27),
    variants=tuple("/".join(v) for v in itertools.product(SIZES, CUPS, MOUNTS, BANDS, POSES)),
    build=build,
    description="headphones lying flat, 15-26 cm, over/on-ear, round/oval cups, fork/stem mount",
)
