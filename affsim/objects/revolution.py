"""Solids and thin-walled vessels of revolution about the z axis, with their pieces.

Profiles are ``(k, 2)`` arrays of ``(r, z)``.  Revolved pieces are hulls of
polygonal wedges, so with ``W`` wedges a curved wall of radius ``r`` is
followed within ``r * (1 - cos(pi / W))`` (0.5% of r at W = 32).
"""

from __future__ import annotations

import itertools

import numpy as np
import trimesh
from scipy.spatial import ConvexHull

from affsim.objects.outlines import resample_path
from affsim.objects.shape import DEFAULT_SECTIONS, ArrayLike, Shape
from affsim.objects.solids import convex_mesh

__all__ = ["auto_wedges", "curvature_bands", "lathe_shell", "lathe_solid", "offset_profile"]


def _revolve_strip(profile: np.ndarray, sections: int) -> trimesh.Trimesh:
    """Surface of revolution of an open (r, z) polyline about the z axis.

    Winding: a polyline walked with the solid on its left (counter-clockwise in
    the (r, z) half-plane, e.g. up the outside of a wall) gets outward normals.
    """
    prof = np.asarray(profile, dtype=float)
    theta = np.linspace(0.0, 2 * np.pi, sections, endpoint=False)
    cos, sin = np.cos(theta), np.sin(theta)
    k = len(prof)
    verts = np.empty((k, sections, 3))
    verts[:, :, 0] = prof[:, :1] * cos[None]
    verts[:, :, 1] = prof[:, :1] * sin[None]
    verts[:, :, 2] = prof[:, 1:2]
    idx = np.arange(k * sections).reshape(k, sections)
    nxt = np.roll(idx, -1, axis=1)
    a, b, c, d = idx[:-1], idx[1:], nxt[1:], nxt[:-1]
    faces = np.concatenate(
        [np.stack([a, d, c], -1).reshape(-1, 3), np.stack([a, c, b], -1).reshape(-1, 3)]
    )
    mesh = trimesh.Trimesh(verts.reshape(-1, 3), faces, process=True)
    # Collapse the zero-area triangles of rings that sit on the axis.
    mesh.update_faces(mesh.nondegenerate_faces(height=1e-12))
    mesh.remove_unreferenced_vertices()
    return mesh


def _wedge_pieces(
    outer: np.ndarray, inner: np.ndarray, wedges: int, rows: int
) -> list[trimesh.Trimesh]:
    """Convex hulls of the wall between matched outer/inner (r, z) polylines.

    The profile is cut into at most ``rows`` bands; each piece is the hull of
    all profile points of its band at two neighbouring angles, so a curved
    wall stays covered with few pieces.
    """
    theta = np.linspace(0.0, 2 * np.pi, wedges + 1)
    # Push the inner points out so each flat inner chord is tangent to the true
    # inner wall: the pieces then never reach into the cavity (an inside
    # surface stays visible), at the cost of a sliver of wall at wedge seams.
    inner = inner.copy()
    inner[:, 0] = np.minimum(inner[:, 0] / np.cos(np.pi / wedges), outer[:, 0] - 1e-5)
    cuts = np.unique(
        np.linspace(0, len(outer) - 1, min(rows, len(outer) - 1) + 1).round().astype(int)
    )
    pieces = []
    for lo, hi in itertools.pairwise(cuts):
        band = np.concatenate([outer[lo : hi + 1], inner[lo : hi + 1]])
        for j in range(wedges):
            pts = [
                [r * np.cos(t), r * np.sin(t), z] for t in (theta[j], theta[j + 1]) for r, z in band
            ]
            pieces.append(convex_mesh(np.asarray(pts)))
    return pieces


def _disc_piece(r0: float, z0: float, r1: float, z1: float, sections: int) -> trimesh.Trimesh:
    """Convex frustum between circles (r0 at z0) and (r1 at z1)."""
    theta = np.linspace(0.0, 2 * np.pi, sections, endpoint=False)
    pts = [[r * np.cos(t), r * np.sin(t), z] for r, z in ((r0, z0), (r1, z1)) for t in theta]
    return convex_mesh(np.asarray(pts))


def lathe_solid(profile: ArrayLike, sections: int = DEFAULT_SECTIONS) -> Shape:
    """Solid of revolution of an outer profile (k, 2) of (r, z), z increasing.

    The surface is closed by flat caps on the axis at the first and last z.
    Pieces are one convex frustum per profile segment (exact for the polygonal
    profile, whatever its concavity along z).
    """
    prof = np.asarray(profile, dtype=float)
    if np.any(np.diff(prof[:, 1]) <= 0) or np.any(prof[:, 0] <= 0):
        raise ValueError("lathe_solid profile needs r > 0 and strictly increasing z")
    closed = np.concatenate([[[0.0, prof[0, 1]]], prof, [[0.0, prof[-1, 1]]]])
    mesh = _revolve_strip(closed, sections)
    pieces = tuple(
        _disc_piece(prof[i, 0], prof[i, 1], prof[i + 1, 0], prof[i + 1, 1], sections)
        for i in range(len(prof) - 1)
    )
    return Shape(mesh, pieces)


def offset_profile(outer: ArrayLike, thickness: float) -> np.ndarray:
    """Inner wall (k, 2) at ``thickness`` inside an (r, z) outer profile.

    Offsets along the profile's inward normal, so sloped bowl walls keep their
    true thickness.
    """
    out = np.asarray(outer, dtype=float)
    tangent = np.gradient(out, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    inward = np.stack([tangent[:, 1], -tangent[:, 0]], axis=1)  # rotate (dr, dz) by -90deg
    inner = out - thickness * inward
    inner[:, 0] = np.maximum(inner[:, 0], 1e-4)
    return inner


def _profile_hull_depth(points: np.ndarray) -> float:
    """Deepest any of the (k, 2) points lies inside their own convex hull."""
    eq = ConvexHull(points).equations
    return float(np.max(np.min(-(points @ eq[:, :2].T + eq[:, 2]), axis=1)))


def curvature_bands(
    outer: np.ndarray, thickness: float, tol: float = 0.0008, per_band: int = 3
) -> tuple[np.ndarray, int]:
    """Resample a dense (r, z) profile so that ``lathe_shell(rows=bands)`` follows its curves.

    Use it for strongly curved vessel walls (bottles, bowls, vases): evenly cut
    rows would let wall pieces bridge a curve.

    ``lathe_shell`` fills each band of wall with one hull per wedge; a band that
    curves lets the hull bridge the curve, into the cavity or out of the
    surface.  Bands grow along the profile while no wall point lies deeper than
    ``tol`` inside the band's hull, then each gets ``per_band`` segments so the
    evenly spaced row cuts land on the band ends.

    Returns:
        the resampled profile and the band count (``rows``).
    """
    inner = offset_profile(outer, thickness)
    cuts, i = [0], 0
    while i < len(outer) - 1:
        j = i + 1
        while (
            j + 1 < len(outer)
            and _profile_hull_depth(np.concatenate([outer[i : j + 2], inner[i : j + 2]])) <= tol
        ):
            j += 1
        cuts.append(j)
        i = j
    pts = [outer[:1]] + [
        resample_path(outer[a : b + 1], per_band + 1)[1:] for a, b in itertools.pairwise(cuts)
    ]
    return np.concatenate(pts), len(cuts) - 1


def auto_wedges(radius: float, thickness: float) -> int:
    """Fewest wedges (multiple of 8, 16..48) with seam sliver <= thickness / 3."""
    for w in range(16, 49, 8):
        if radius * (1.0 / np.cos(np.pi / w) - 1.0) <= thickness / 3:
            return w
    return 48


def lathe_shell(
    outer: ArrayLike,
    thickness: float,
    *,
    bottom: float | None = None,
    closed_top: bool = True,
    open_below: bool = False,
    sections: int = DEFAULT_SECTIONS,
    wedges: int | None = None,
    rows: int = 4,
) -> Shape:
    """A thin-walled vessel of revolution, open at the top.

    Args:
        outer: (k, 2) outer (r, z) profile, z increasing.
        thickness: wall thickness (m).
        bottom: thickness of a flat floor at the lowest z; ``None`` for no floor.
        closed_top: include the annular lip at the top z (False leaves the wall
            open there, for a band that another part continues).
        open_below: leave the wall open at the lowest z (for a band that sits
            on another part); implies no floor.
        sections: angular resolution of the visual surface.
        wedges: angular count of convex wall pieces; by default the fewest
            (a multiple of 8, at most 48) whose seam sliver is under a third of
            the wall thickness.
        rows: at most this many bands of wall pieces along the profile.

    Returns:
        Shape whose pieces are wall wedges (plus a floor disc).
    """
    out = np.asarray(outer, dtype=float)
    if np.any(np.diff(out[:, 1]) <= 0):
        raise ValueError("lathe_shell outer profile needs strictly increasing z")
    inner = offset_profile(out, thickness)
    if wedges is None:
        wedges = auto_wedges(float(out[:, 0].max()), thickness)
    if bottom is not None and not open_below:
        inner = inner.copy()
        inner[0, 1] = out[0, 1] + bottom
        # keep the inner profile monotone after lifting its first point
        for i in range(1, len(inner)):
            inner[i, 1] = max(inner[i, 1], inner[i - 1, 1] + 1e-5)
    strips: list[np.ndarray] = []
    outer_walk = out.copy()
    if bottom is not None and not open_below:
        outer_walk = np.concatenate([[[0.0, out[0, 1]]], outer_walk])
    if closed_top:
        up_and_down = np.concatenate([outer_walk, inner[::-1]])
        if bottom is not None and not open_below:
            up_and_down = np.concatenate([up_and_down, [[0.0, inner[0, 1]]]])
        strips.append(up_and_down)
    else:
        strips.append(outer_walk)
        down = inner[::-1]
        if bottom is not None and not open_below:
            down = np.concatenate([down, [[0.0, inner[0, 1]]]])
        strips.append(down)
    meshes = [_revolve_strip(s, sections) for s in strips]
    mesh = trimesh.util.concatenate(meshes)
    pieces = _wedge_pieces(out, inner, wedges, rows)
    if bottom is not None and not open_below:
        pieces.append(_disc_piece(out[0, 0], out[0, 1], inner[0, 0], inner[0, 1], sections))
    return Shape(mesh, tuple(pieces))
