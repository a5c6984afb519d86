"""TrashCan: a thin-walled plastic bin, round or rounded-square, always with a lid.

Parts: body (contain), rim (pour), lid (open), hinge and pedal (no affordance).
Variants: ``pedal`` bin (foot pedal, lid hinged at the back), ``flip`` lid (hinged,
with a front tab) or ``swing`` top (domed hood with a pivoting flap); ``round`` or
``square`` (a superellipse, so corner roundness varies continuously).  Hinged lids
are shut or propped open.  The front (pedal, tab) faces -y.
"""

from __future__ import annotations

import numpy as np
import trimesh

from affsim.objects import geometry as g
from affsim.objects.family import Family, PartSpec
from affsim.objects.joints import Joint

LIDS = ("pedal", "flip", "swing")
SHAPES = ("round", "square")
OV = 0.0005  # how far touching parts reach into each other: joints are buried, not coincident
SECTIONS = 28  # outline points; also the wall pieces per band


LID_RANGE = (0.0, 1.4)  # rad: shut to past the widest drawn 1.1 (63 degrees)

def _offset(poly: np.ndarray, d: float) -> np.ndarray:
    """Convex counter-clockwise polygon (k, 2) moved inward by ``d`` (mitred corners)."""
    edge = np.roll(poly, -1, axis=0) - poly
    n = np.stack([edge[:, 1], -edge[:, 0]], 1) / np.linalg.norm(edge, axis=1, keepdims=True)
    n_prev = np.roll(n, 1, axis=0)  # outward normals of the edges meeting at each vertex
    return poly - d * (n + n_prev) / (1.0 + np.sum(n * n_prev, axis=1, keepdims=True))


def _cap(ring: np.ndarray) -> np.ndarray:
    """Fan faces (k - 2, 3) over a convex ring of indices."""
    return np.stack([np.full(len(ring) - 2, ring[0]), ring[1:-1], ring[2:]], 1)


def _vessel(outline, profile, thickness: float, *, floor: float | None = None,
            lip: bool = True) -> g.Shape:
    """Thin-walled vessel whose horizontal sections are a scaled convex outline.

    The lathe_shell of a non-round vessel: the outer wall at height ``z`` is
    ``s * outline`` for each ``(s, z)`` row of ``profile`` (z increasing).  The inner
    wall is the outline offset inward, so each wall piece (one per outline edge and
    profile segment) follows both faces exactly, with no seam slivers.

    Args:
        outline: (k, 2) convex counter-clockwise outline.
        profile: (m, 2) rows of (scale, z).
        thickness: wall thickness, measured across the (possibly sloped) wall.
        floor: thickness of a flat floor at the lowest z; ``None`` leaves it open.
        lip: close the top with the annulus between the walls.
    """
    outline, profile = np.asarray(outline, float), np.asarray(profile, float)
    k, m = len(outline), len(profile)
    s, z = profile[:, 0], profile[:, 1]
    radius = float(np.mean(np.linalg.norm(outline, axis=1)))
    slope = np.gradient(s, z) * radius  # horizontal run per unit height of the wall
    z_in = z.copy()
    if floor is not None:
        z_in[0] += floor
    outer = np.stack([np.c_[si * outline, np.full(k, zi)] for si, zi in zip(s, z, strict=True)])
    inner = np.stack([np.c_[_offset(si * outline, thickness * np.hypot(1.0, sl)), np.full(k, zi)]
                      for si, sl, zi in zip(s, slope, z_in, strict=True)])
    verts = np.concatenate([outer.reshape(-1, 3), inner.reshape(-1, 3)])
    o_idx = np.arange(m * k).reshape(m, k)
    i_idx = o_idx + m * k

    def strip(idx: np.ndarray) -> np.ndarray:
        a, b = idx[:-1], idx[1:]
        a2, b2 = np.roll(a, -1, axis=1), np.roll(b, -1, axis=1)
        return np.concatenate([np.stack([a, a2, b2], -1).reshape(-1, 3),
                               np.stack([a, b2, b], -1).reshape(-1, 3)])

    # Each group with the direction its normals must face; wrongly wound groups are flipped.
    center = np.r_[0.0, 0.0, z.mean()]
    groups = [(strip(o_idx), "out"), (strip(i_idx), "in")]
    if lip:
        groups.append((strip(np.stack([o_idx[-1], i_idx[-1]])), (0, 0, 1)))
    if floor is not None:
        groups += [(_cap(o_idx[0]), (0, 0, -1)), (_cap(i_idx[0]), (0, 0, 1))]
    faces = []
    for f, want in groups:
        tri = verts[f]
        normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        if isinstance(want, str):
            radial = tri.mean(1) - center
            radial[:, 2] = 0.0
            score = np.sum(normal * radial) * (1 if want == "out" else -1)
        else:
            score = np.sum(normal @ np.asarray(want, float))
        faces.append(f if score > 0 else f[:, ::-1])
    mesh = trimesh.Trimesh(verts, np.concatenate(faces), process=False)
    pieces = [g.convex_mesh(np.concatenate([outer[j:j + 2, [i, (i + 1) % k]].reshape(-1, 3),
                                            inner[j:j + 2, [i, (i + 1) % k]].reshape(-1, 3)]))
              for j in range(m - 1) for i in range(k)]
    if floor is not None:
        pieces.append(g.convex_mesh(np.concatenate([outer[0], inner[0]])))
    return g.Shape(mesh, tuple(pieces))


def build(rng: np.random.Generator):
    lid_kind = LIDS[rng.integers(len(LIDS))]
    shape = SHAPES[rng.integers(len(SHAPES))]
    height = rng.uniform(0.28, 0.72)  # body and rim
    width = float(np.clip(height * rng.uniform(0.45, 0.75), 0.2, 0.42))
    aspect = rng.uniform(0.7, 1.0) if shape == "square" else 1.0  # depth / width
    exponent = rng.uniform(3.5, 8.0) if shape == "square" else 2.0  # corner squareness
    taper = rng.uniform(0.8, 1.0)  # foot scale relative to the top
    wall = rng.uniform(0.0025, 0.004)
    rim_frac = rng.uniform(0.06, 0.12)
    plate = rng.uniform(0.004, 0.008)
    skirt = rng.uniform(0.012, 0.025)
    lid_angle = max(0.0, rng.uniform(-0.6, 1.1))  # about a third of hinged lids are shut
    hood = rng.uniform(0.2, 0.35) * width
    mouth = rng.uniform(0.45, 0.65)  # swing-top opening relative to the hood base
    flap_angle = rng.uniform(0.0, 0.35)
    pedal_w = rng.uniform(0.08, 0.14)
    pedal_reach = rng.uniform(0.04, 0.07)

    r = width / 2
    outline = g.superellipse(r, r * aspect, exponent, SECTIONS)
    z_rim = height * (1.0 - rim_frac)
    s_rim = taper + (1.0 - taper) * z_rim / height
    shapes = {
        "body": _vessel(outline, [[taper, 0.0], [s_rim, z_rim]], wall, floor=1.5 * wall, lip=False),
        "rim": _vessel(outline, [[s_rim, z_rim - OV], [1.0, height]], wall),
    }
    y_back = r * aspect
    if lid_kind == "swing":
        u = np.array([0.0, 0.55, 1.0])
        prof = np.c_[1.0 - (1.0 - mouth) * u**1.5, height - OV + hood * u]
        dome = _vessel(outline, prof, wall)
        opening = _offset(mouth * outline, wall * 2.0) * 0.97
        z_top = height - OV + hood
        flap = g.prism(opening, z_top - 0.004, z_top).rotated((1, 0, 0), flap_angle, (0, 0, z_top))
        pin = g.cylinder(0.004, (-mouth * r, 0, z_top - 0.002), (mouth * r, 0, z_top - 0.002), 12)
        shapes["lid"] = g.union([dome, flap, pin])
        lid_angle = 0.0
    else:
        s_lid = 1.0 + (wall + 0.002) / r  # the skirt clears the rim by 2 mm
        lid = _vessel(outline, [[s_lid, 0.0], [s_lid, skirt]], wall, floor=plate)
        # Upside down: plate on top, resting OV deep on the rim's lip.
        lid = lid.rotated((1, 0, 0), np.pi).translated((0, 0, height + plate - OV))
        y_hinge, z_hinge = s_lid * y_back + 0.004, height + plate - OV - skirt
        if lid_kind == "flip":
            y_front = -s_lid * y_back
            tab = g.box_between((-0.03, y_front - 0.022, height + plate - 0.006),
                                (0.03, y_front + 0.004, height + plate - OV))
            lid = g.union([lid, tab])
        # Pivot at the bottom of the back skirt: an opened lid swings up and back, clear of the rim.
        if lid_angle:
            lid = lid.rotated((1, 0, 0), -lid_angle, (0, y_hinge, z_hinge))
        shapes["lid"] = lid
        shapes["hinge"] = g.union([
            g.box_between((-0.04, y_back - 0.003, z_hinge - 0.025),
                          (0.04, y_hinge + 0.006, z_hinge)),
            g.cylinder(0.005, (-0.045, y_hinge, z_hinge), (0.045, y_hinge, z_hinge), 12),
        ])
        lid_angle = float(lid_angle)
    if lid_kind == "pedal":
        y_foot = -taper * y_back
        shapes["pedal"] = g.union([
            g.box_between((-pedal_w / 2, y_foot - pedal_reach, 0.012),
                          (pedal_w / 2, y_foot + 0.01, 0.024)),
            g.box_between((-pedal_w / 2, y_foot - pedal_reach, 0.024 - OV),
                          (pedal_w / 2, y_foot - pedal_reach + 0.008, 0.034)),  # toe lip
        ])
    params = {
        "variant": f"{lid_kind}/{shape}",
        "height": height, "width": width, "aspect": aspect, "exponent": exponent,
        "taper": taper, "wall_thickness": wall, "rim_fraction": rim_frac, "lid_plate": plate,
        "lid_skirt": skirt, "lid_angle": lid_angle, "hood_height": hood, "mouth": mouth,
        "flap_angle": flap_angle, "pedal_width": pedal_w, "pedal_reach": pedal_reach,
    }
    if lid_kind == "swing":  # the flap is one mesh with the hood: no joint to give it
        return shapes, params
    # The lid turns by -lid_angle about +x through the pin: opening is about -x.
    lid_joint = Joint("lid", "hinge", ("lid",), axis=(-1.0, 0.0, 0.0),
                      anchor=(0.0, y_hinge, z_hinge), range=LID_RANGE, value=lid_angle)
    return shapes, params, (lid_joint,)


FAMILY = Family(
    category="TrashCan",
    parts={
        "body": PartSpec(("contain",), "plastic", "bin wall and floor"),
        "rim": PartSpec(("pour",), "plastic", "top band of the wall and its lip"),
        "lid": PartSpec(("open",), "plastic", "hinged lid with tab, or swing-top hood and flap"),
        "hinge": PartSpec((), "plastic", "lid hinge block and pin at the back"),
        "pedal": PartSpec((), "steel", "foot pedal at the front"),
    },
    size_range=(0.25, 1.15),
    variants=tuple(f"{lid}/{s}" for lid in LIDS for s in SHAPES),
    build=build,
    description="plastic bin 0.28-0.8 m tall, round or square, pedal/flip/swing lid",
)
