"""Convex primitives: hulls, boxes, cylinders, capsules, ellipsoids, prisms.

Each builder returns a :class:`~affsim.objects.shape.Shape` whose pieces are
convex (mostly the surface itself), so MuJoCo never needs CoACD for them.
"""

from __future__ import annotations

import numpy as np
import trimesh
from scipy.spatial import ConvexHull

from affsim.objects.shape import DEFAULT_SECTIONS, ArrayLike, Shape, frame_from_z, union

__all__ = [
    "box",
    "box_between",
    "capsule",
    "convex_mesh",
    "cylinder",
    "ellipsoid",
    "hollow_box",
    "hull",
    "open_front_liner",
    "prism",
]


def convex_mesh(points: ArrayLike) -> trimesh.Trimesh:
    """Convex hull of ``points`` (k, 3) as a mesh with outward winding.

    Calls qhull directly: trimesh's ``convex_hull`` repairs and re-checks the
    result, which costs ~10x more and is never needed for a fresh hull.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    qh = ConvexHull(pts)
    used = np.unique(qh.simplices)
    remap = np.full(len(pts), -1)
    remap[used] = np.arange(len(used))
    faces = remap[qh.simplices]
    verts = pts[used]
    tri = verts[faces]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    flip = np.einsum("ij,ij->i", normal, qh.equations[:, :3]) < 0
    faces[flip] = faces[flip][:, ::-1]
    return trimesh.Trimesh(verts, faces, process=False)


def hull(points: ArrayLike) -> Shape:
    """The convex hull of ``points`` (k, 3): surface and single piece."""
    mesh = convex_mesh(points)
    return Shape(mesh, (mesh.copy(),))


def box(extents: ArrayLike, center: ArrayLike = (0, 0, 0)) -> Shape:
    """Axis-aligned box of size ``extents`` (3,) centred at ``center``."""
    ext = np.asarray(extents, dtype=float)
    if np.any(ext <= 0):
        raise ValueError(f"box extents must be positive, got {ext.tolist()}")
    mesh = trimesh.creation.box(extents=ext)
    mesh.apply_translation(np.asarray(center, dtype=float))
    return Shape(mesh, (mesh.copy(),))


def box_between(lo: ArrayLike, hi: ArrayLike) -> Shape:
    """Axis-aligned box spanning corners ``lo`` and ``hi``."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return box(hi - lo, (lo + hi) / 2)


def hollow_box(lo: ArrayLike, hi: ArrayLike, sheet: float = 0.0015) -> Shape:
    """A box drawn as one closed surface but filled only by its six sheet walls.

    Appliance carcasses and doors are hollow; filled solid, a dishwasher would
    weigh a quarter of a tonne.  Boxes too thin to hollow come back solid.
    """
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    solid = box_between(lo, hi)
    if np.min(hi - lo) <= 4 * sheet:
        return solid
    pieces = []
    for axis in range(3):
        for end in (0, 1):
            a, b = lo.copy(), hi.copy()
            if end == 0:
                b[axis] = lo[axis] + sheet
            else:
                a[axis] = hi[axis] - sheet
            pieces.append(box_between(a, b).mesh)
    return Shape(solid.mesh, tuple(pieces))


def open_front_liner(lo: ArrayLike, hi: ArrayLike, t: float, overlap: float = 0.0005) -> Shape:
    """Five slabs of thickness ``t`` lining the box ``lo..hi`` from inside, open at -y.

    Each slab reaches ``overlap`` into the wall behind it, burying that wall's
    inner face (a joint is buried, never coincident).
    """
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    ov = overlap
    return union(
        [
            box_between((x0 - ov, y0, z0), (x0 + t, y1, z1)),
            box_between((x1 - t, y0, z0), (x1 + ov, y1, z1)),
            box_between((x0, y0, z0 - ov), (x1, y1, z0 + t)),
            box_between((x0, y0, z1 - t), (x1, y1, z1 + ov)),
            box_between((x0, y1 - t, z0), (x1, y1 + ov, z1)),
        ]
    )


def cylinder(
    radius: float,
    p0: ArrayLike,
    p1: ArrayLike,
    sections: int = DEFAULT_SECTIONS,
) -> Shape:
    """Solid cylinder of ``radius`` with its axis from ``p0`` to ``p1``."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    if radius <= 0 or np.linalg.norm(p1 - p0) <= 0:
        raise ValueError(f"cylinder needs radius > 0 and p0 != p1 (r={radius})")
    mesh = trimesh.creation.cylinder(radius=radius, segment=np.stack([p0, p1]), sections=sections)
    return Shape(mesh, (mesh.copy(),))


def capsule(radius: float, p0: ArrayLike, p1: ArrayLike, count: int = 16) -> Shape:
    """Capsule (rounded rod) of ``radius`` from ``p0`` to ``p1``."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    length = float(np.linalg.norm(p1 - p0))
    if radius <= 0:
        raise ValueError(f"capsule radius must be positive, got {radius}")
    mesh = trimesh.creation.capsule(height=max(length, 1e-9), radius=radius, count=[count, count])
    # trimesh's capsule is centred on the origin along z: shift it to span 0..length.
    mesh.apply_translation([0.0, 0.0, length / 2])
    m = np.eye(4)
    m[:3, :3] = frame_from_z(p1 - p0 if length > 0 else [0, 0, 1])
    m[:3, 3] = p0
    mesh.apply_transform(m)
    return Shape(mesh, (mesh.copy(),))


def ellipsoid(radii: ArrayLike, center: ArrayLike = (0, 0, 0), subdivisions: int = 3) -> Shape:
    """Solid ellipsoid with semi-axes ``radii`` (3,)."""
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions)
    mesh.apply_scale(np.asarray(radii, dtype=float))
    mesh.apply_translation(np.asarray(center, dtype=float))
    return Shape(mesh, (mesh.copy(),))


def prism(polygon: ArrayLike, z0: float, z1: float) -> Shape:
    """Right prism over a convex polygon (k, 2) in the xy plane, from z0 to z1.

    Rotate or transform the result for other orientations.  Non-convex outlines
    are built as a union of convex prisms.
    """
    poly = np.asarray(polygon, dtype=float).reshape(-1, 2)
    if poly.shape[0] < 3 or z1 <= z0:
        raise ValueError("prism needs >= 3 polygon vertices and z1 > z0")
    pts = np.concatenate([np.c_[poly, np.full(len(poly), z0)], np.c_[poly, np.full(len(poly), z1)]])
    return hull(pts)
