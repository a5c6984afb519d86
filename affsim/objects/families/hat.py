"""Hat: a felt or cotton crown over the head, with a brim or a cap's visor.

Parts: crown (wear), brim (grasp: the full brim, or a cap's visor), band
(no affordance: the ribbon round a fedora's or top hat's crown).
Variants: ``fedora`` (tapered crown, flat brim curling up), ``bucket``
(short crown, brim sloping down), ``top-hat`` (tall straight crown, narrow
brim), ``cap`` (domed crown, front visor).  Crowns are oval like a head.
The hat rests crown up on its brim (a cap on its crown rim and visor).
"""

from __future__ import annotations

import itertools

import numpy as np

from affsim.objects import geometry as g
from affsim.objects.family import Family, PartSpec

VARIANTS = ("fedora", "bucket", "top-hat", "cap")


def _crown(
    radius: float, height: float, top_ratio: float, dome: float, wall: float, z0: float
) -> g.Shape:
    """Upside-down vessel from ``z0`` up: a wall from ``radius`` narrowing to a domed top.

    Built as a lathe shell with its floor at the bottom, then flipped, so the
    floor becomes the closed top and the mouth opens downward.
    """
    # Profile in "depth below the top" d, from the top (d = 0) to the rim (d = height).
    top_r = radius * top_ratio
    cap = dome * height  # depth over which the top rounds off into the wall
    s = np.linspace(0.0, 1.0, 6)[1:]
    d_dome = cap * (1 - np.cos(0.5 * np.pi * s))
    r_dome = top_r * 0.35 + (top_r - top_r * 0.35) * np.sin(0.5 * np.pi * s)
    d_wall = np.linspace(cap, height, 5)[1:]
    r_wall = top_r + (radius - top_r) * (d_wall - cap) / max(height - cap, 1e-6)
    prof = np.concatenate([[[top_r * 0.35, 0.0]], np.c_[r_dome, d_dome], np.c_[r_wall, d_wall]])
    shell = g.lathe_shell(prof, wall, bottom=wall, wedges=20, rows=4)
    return shell.transformed(g.translation((0, 0, z0 + height)) @ g.rotation((1, 0, 0), np.pi))


def _brim(r_in: float, width: float, lift: float, wall: float) -> g.Shape:
    """Annular brim from ``r_in`` outward, its inner edge at z = 0.

    ``lift`` > 0 curls the edge up (the sheet lies above z = 0); ``lift`` < 0
    slopes it straight down (the sheet lies below).  The profile always rises
    outward so that lathe_shell closes the lip at the outer edge; a down
    brim is that shape flipped.
    """
    t = np.linspace(0.0, 1.0, 5)
    z = abs(lift) * (t**2 if lift > 0 else t) + 1e-4 * t  # strictly increasing z
    brim = g.lathe_shell(np.c_[r_in + width * t, z], wall, wedges=24, rows=2)
    return brim if lift > 0 else brim.rotated((1, 0, 0), np.pi)


def _visor(radius: float, length: float, spread: float, wall: float, lift: float) -> g.Shape:
    """Cap visor: a crescent plate in front (+x) of the crown, one hull per sector."""
    angles = np.linspace(-spread, spread, 13)
    pieces = []
    for a0, a1 in itertools.pairwise(angles):
        pts = []
        for a in (a0, a1):
            inner = (radius - 0.006) * np.array([np.cos(a), np.sin(a)])
            # Elliptic front edge: full length ahead, tapering to the crown at the sides.
            reach = radius + length * np.sqrt(max(1 - (a / spread) ** 2, 0.0))
            outer = reach * np.array([np.cos(a), np.sin(a)])
            for p in (inner, outer):
                z = lift * max(p[0] - radius, 0.0) / length  # tilts slightly up toward the tip
                pts += [[*p, z], [*p, z + wall]]
        pieces.append(g.hull(np.asarray(pts)))
    return g.union(pieces)


def build(rng: np.random.Generator):
    """Draw a hat; returns shapes by part name and the drawn parameters."""
    variant = VARIANTS[rng.integers(len(VARIANTS))]
    head_r = rng.uniform(0.078, 0.086)  # inner half-width: 55-61 cm circumference with
    oval = rng.uniform(1.12, 1.22)  # the front-back over side-side ratio of a head
    wall = rng.uniform(0.0025, 0.004)
    u = rng.uniform(size=4)
    radius = head_r + wall
    shapes: dict[str, g.Shape] = {}
    band_h = 0.0
    if variant == "cap":
        height, top_ratio, dome = 0.1 + 0.03 * u[0], 0.95, 0.85 + 0.1 * u[1]
        brim_w, lift = 0.065 + 0.02 * u[2], 0.01 + 0.012 * u[3]  # a finger fits under the tip
        shapes["crown"] = _crown(radius, height, top_ratio, dome, wall, 0.0)
        shapes["brim"] = _visor(radius, brim_w, 1.25, 1.5 * wall, lift)
        button = g.ellipsoid((0.008, 0.008, 0.004), (0, 0, height), subdivisions=2)
        shapes["crown"] = g.union([shapes["crown"], button])
    else:
        if variant == "fedora":
            height, top_ratio, dome = 0.1 + 0.03 * u[0], 0.8 + 0.1 * u[1], 0.25
            brim_w, lift = 0.045 + 0.025 * u[2], 0.008 + 0.015 * u[3]
        elif variant == "bucket":
            height, top_ratio, dome = 0.075 + 0.02 * u[0], 0.85 + 0.1 * u[1], 0.2
            brim_w, lift = 0.04 + 0.025 * u[2], -(0.02 + 0.02 * u[3])
        else:  # top-hat: tall, straight or slightly widening toward the top
            height, top_ratio, dome = 0.14 + 0.04 * u[0], 1.0 + 0.08 * u[1], 0.06
            brim_w, lift = 0.035 + 0.015 * u[2], 0.01 + 0.01 * u[3]
        brim_t = 1.2 * wall
        z0 = 0.0 if lift > 0 else -brim_t  # the crown's rim runs through the brim's inner edge
        shapes["brim"] = _brim(radius - 0.5 * wall, brim_w, lift, brim_t)
        shapes["crown"] = _crown(radius, height, top_ratio, dome, wall, z0)
        if variant != "bucket":
            band_h = rng.uniform(0.2, 0.3) * height
            r_lo = radius + 0.6e-3  # ribbon 0.6 mm proud; the rest is sunk into the crown
            r_hi = r_lo + (radius * top_ratio - radius) * band_h / (height * (1 - dome))
            prof = np.array([[r_lo, 0.5 * wall], [r_hi, 0.5 * wall + band_h]])
            shapes["band"] = g.lathe_shell(prof, 0.0035, wedges=16, rows=1)
    shapes = {k: s.scaled((oval, 1.0, 1.0)) for k, s in shapes.items()}
    params = {
        "variant": variant,
        "head_radius": head_r,
        "ovality": oval,
        "wall_thickness": wall,
        "crown_height": height,
        "top_ratio": top_ratio,
        "dome": dome,
        "brim_width": brim_w,
        "brim_lift": lift,
        "band_height": band_h,
    }
    # Plain floats, not numpy scalars, so params compare and serialise simply.
    params = {k: float(v) if isinstance(v, float) else v for k, v in params.items()}
    return shapes, params


FAMILY = Family(
    category="Hat",
    parts={
        "crown": PartSpec(("wear",), "fabric", "the part over the head, open below"),
        "brim": PartSpec(("grasp",), "fabric", "brim or visor"),
        "band": PartSpec((), "fabric", "ribbon round the crown"),
    },
    size_range=(0.2, 0.4),
    variants=VARIANTS,
    build=build,
    description="felt or cotton hat, 22-38 cm across: fedora, bucket hat, top hat or cap",
)
