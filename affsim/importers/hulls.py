"""Convex hulls that never fail, and a convexity test for open surfaces.

Helpers of :mod:`affsim.importers.coacd_cache`.  Points are (k, 3) float64,
metres.
"""

from __future__ import annotations

import numpy as np
import trimesh
from scipy.spatial import ConvexHull, QhullError

from affsim.objects.geometry import convex_mesh


def principal_axes(centred: np.ndarray) -> np.ndarray:
    """(3, 3) unit principal directions of centred points (k, 3), widest first.

    The thin SVD (``full_matrices=False``): a full one of a (k, 3) array also
    builds a (k, k) matrix, 1.8 GB for 15k points.  Fewer than three points
    are padded with zero rows, which changes no direction, so three axes come
    back for any ``k``.
    """
    c = np.asarray(centred, dtype=float).reshape(-1, 3)
    if len(c) < 3:
        c = np.concatenate([c, np.zeros((3 - len(c), 3))])
    _, _, axes = np.linalg.svd(c, full_matrices=False)
    return axes


def is_flat(points: np.ndarray, thickness: float) -> bool:
    """Whether ``points`` (k, 3) lie within ``thickness`` of one plane (or a line)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    centred = pts - pts.mean(axis=0)
    axes = principal_axes(centred)
    return bool(np.ptp(centred @ axes[2]) < thickness)


def safe_hull(points: np.ndarray, min_thickness: float) -> trimesh.Trimesh:
    """Convex hull of ``points`` (k, 3), thickened first if they are flat or a line.

    A flat panel or a single triangle has no volume, which qhull refuses and
    MuJoCo cannot weigh; offsetting copies of the points by half the thickness
    along their thinnest directions gives a slab instead.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    centred = pts - pts.mean(axis=0)
    axes = principal_axes(centred)
    spread = np.ptp(centred @ axes.T, axis=0)
    for axis, width in zip(axes, spread, strict=True):
        if width < min_thickness:
            pts = np.concatenate(
                [pts - 0.5 * min_thickness * axis, pts + 0.5 * min_thickness * axis]
            )
    try:
        return convex_mesh(pts)
    except QhullError:
        # Fewer than three independent directions survived (a single point).
        lo = pts.min(axis=0) - 0.5 * min_thickness
        hi = pts.max(axis=0) + 0.5 * min_thickness
        corners = np.array(
            [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
        )
        return convex_mesh(corners)


def is_convex(mesh: trimesh.Trimesh, tolerance: float) -> bool:
    """Whether every vertex and face centre lies on ``mesh``'s convex hull.

    Works for open surfaces too (trimesh's ``is_convex`` needs a watertight
    mesh).  ``tolerance`` is a fraction of the bounding-box diagonal.  A flat
    component counts as convex: CoACD cannot cut a surface with no volume, so
    a non-convex flat panel (an L-shaped sheet) is filled to its outline.
    """
    pts = np.asarray(mesh.vertices)
    try:
        hull = ConvexHull(pts)
    except QhullError:
        return True
    tol = tolerance * float(np.linalg.norm(np.ptp(pts, axis=0)))
    probe = np.concatenate([pts, mesh.triangles_center])
    normals, offsets = hull.equations[:, :3], hull.equations[:, 3]
    # Blocks of probes keep the (probes x planes) matrix near 10^7 entries.
    block = max(1, 10_000_000 // len(offsets))
    for start in range(0, len(probe), block):
        # Depth below the hull surface: -max over planes of (n . x + offset).
        depth = -(probe[start : start + block] @ normals.T + offsets).max(axis=1)
        if depth.max() > tol:
            return False
    return True
