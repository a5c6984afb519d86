"""Geometry primitives that come with their own convex decomposition.

Every builder returns a :class:`Shape`: a visual surface (``trimesh.Trimesh``,
outward normals, not necessarily watertight) and a tuple of convex pieces whose
union approximates the solid the surface bounds.  Procedural objects are made
only from these, so MuJoCo never needs CoACD for them.

Conventions: metres, right-handed, z up.  Points are ``(k, 3)`` float64 arrays.
Profiles for solids of revolution are ``(k, 2)`` arrays of ``(r, z)``.

Approximation error, by construction (stated here, checked in the tests):
revolved pieces are hulls of polygonal wedges, so with ``W`` wedges a curved
wall of radius ``r`` is followed within ``r * (1 - cos(pi / W))`` (0.5% of r at
W = 32); swept tubes within the same bound for their ring count.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.spatial import ConvexHull

ArrayLike = Sequence[float] | np.ndarray

DEFAULT_SECTIONS = 32  # angular resolution of revolved and swept surfaces


@dataclass(frozen=True, eq=False)
class Shape:
    """A visual surface plus the convex pieces that fill it.

    Attributes:
        mesh: the visual surface, outward-facing normals.
        pieces: convex meshes whose union approximates the bounded solid.
    """

    mesh: trimesh.Trimesh
    pieces: tuple[trimesh.Trimesh, ...]

    def transformed(self, matrix: np.ndarray) -> Shape:
        """A copy moved by the 4x4 homogeneous ``matrix``."""
        m = np.asarray(matrix, dtype=float)
        mirror = np.linalg.det(m[:3, :3]) < 0
        mesh = _moved(self.mesh, m, mirror)
        return Shape(mesh, tuple(_moved(p, m, mirror) for p in self.pieces))

    def translated(self, offset: ArrayLike) -> Shape:
        """A copy shifted by ``offset`` (3,)."""
        return self.transformed(translation(offset))

    def rotated(self, axis: ArrayLike, angle: float, about: ArrayLike = (0, 0, 0)) -> Shape:
        """A copy rotated by ``angle`` radians about ``axis`` through ``about``."""
        about = np.asarray(about, dtype=float)
        m = translation(about) @ rotation(axis, angle) @ translation(-about)
        return self.transformed(m)

    def scaled(self, factors: ArrayLike) -> Shape:
        """A copy scaled per axis about the origin (convexity is preserved)."""
        m = np.diag([*np.broadcast_to(np.asarray(factors, float), (3,)), 1.0])
        return self.transformed(m)

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) axis-aligned bounds of the visual mesh."""
        return self.mesh.bounds


def _moved(mesh: trimesh.Trimesh, m: np.ndarray, mirror: bool) -> trimesh.Trimesh:
    # A fresh Trimesh from moved vertices: trimesh's copy + apply_transform
    # re-validates and caches far more than a rigid move needs (~10x slower).
    faces = mesh.faces[:, ::-1] if mirror else mesh.faces
    return trimesh.Trimesh(mesh.vertices @ m[:3, :3].T + m[:3, 3], faces.copy(), process=False)


def union(shapes: Iterable[Shape]) -> Shape:
    """Concatenate surfaces and piece lists (no boolean operation)."""
    shapes = list(shapes)
    if not shapes:
        raise ValueError("union() needs at least one shape")
    mesh = trimesh.util.concatenate([s.mesh for s in shapes])
    pieces = tuple(p for s in shapes for p in s.pieces)
    return Shape(mesh, pieces)


# --------------------------------------------------------------------------- transforms


def translation(offset: ArrayLike) -> np.ndarray:
    """4x4 translation matrix."""
    m = np.eye(4)
    m[:3, 3] = np.asarray(offset, dtype=float)
    return m


def rotation(axis: ArrayLike, angle: float) -> np.ndarray:
    """4x4 rotation by ``angle`` radians about the unit direction ``axis``."""
    return trimesh.transformations.rotation_matrix(float(angle), np.asarray(axis, float))


def frame_from_z(direction: ArrayLike) -> np.ndarray:
    """3x3 rotation whose third column is the unit vector along ``direction``."""
    z = np.asarray(direction, dtype=float)
    z = z / np.linalg.norm(z)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)


# --------------------------------------------------------------------------- convex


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


# --------------------------------------------------------------------------- revolution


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


# --------------------------------------------------------------------------- sweeps


def _transport_frames(path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Parallel-transport normal/binormal frames along a polyline (k, 3)."""
    tangents = np.gradient(path, axis=0)
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    normals = np.empty_like(path)
    normals[0] = frame_from_z(tangents[0])[:, 0]
    for i in range(1, len(path)):
        n = normals[i - 1] - np.dot(normals[i - 1], tangents[i]) * tangents[i]
        norm = np.linalg.norm(n)
        normals[i] = n / norm if norm > 1e-9 else frame_from_z(tangents[i])[:, 0]
    binormals = np.cross(tangents, normals)
    return normals, binormals


def tube(
    path: ArrayLike,
    radius: float | ArrayLike,
    sections: int = 16,
    *,
    closed: bool = False,
) -> Shape:
    """A round tube of ``radius`` swept along ``path`` (k, 3).

    Args:
        path: centreline points; use many for curves (the pieces are hulls of
            consecutive rings).
        radius: scalar or (k,) radius per path point.
        sections: ring resolution.
        closed: join the last point back to the first (a ring), no end caps.
    """
    pts = np.asarray(path, dtype=float)
    if pts.ndim != 2 or pts.shape[0] < 2:
        raise ValueError("tube path needs at least two (x, y, z) points")
    radii = np.broadcast_to(np.asarray(radius, dtype=float), (len(pts),))
    if np.any(radii <= 0):
        raise ValueError("tube radius must be positive")
    if closed:
        # Pad so gradients at the seam see both neighbours.
        ext = np.concatenate([pts[-1:], pts, pts[:1]])
        n, b = _transport_frames(ext)
        n, b = n[1:-1], b[1:-1]
    else:
        n, b = _transport_frames(pts)
    theta = np.linspace(0.0, 2 * np.pi, sections, endpoint=False)
    rings = pts[:, None, :] + radii[:, None, None] * (
        np.cos(theta)[None, :, None] * n[:, None, :] + np.sin(theta)[None, :, None] * b[:, None, :]
    )
    k = len(pts)
    idx = np.arange(k * sections).reshape(k, sections)
    rows = list(range(k - 1)) + ([k - 1] if closed else [])
    faces = []
    for i in rows:
        j = (i + 1) % k
        a, bb = idx[i], idx[j]
        a2, b2 = np.roll(a, -1), np.roll(bb, -1)
        faces.append(np.stack([a, b2, bb], -1))
        faces.append(np.stack([a, a2, b2], -1))
    verts = rings.reshape(-1, 3)
    if not closed:
        c0, c1 = len(verts), len(verts) + 1
        verts = np.concatenate([verts, pts[:1], pts[-1:]])
        first, last = idx[0], idx[-1]
        faces.append(np.stack([np.full(sections, c0), np.roll(first, -1), first], -1))
        faces.append(np.stack([np.full(sections, c1), last, np.roll(last, -1)], -1))
    # Wound outward by construction (checked in the tests): no fix_normals,
    # which costs ~20 ms per tube.
    mesh = trimesh.Trimesh(verts, np.concatenate(faces), process=True)
    pieces = tuple(convex_mesh(np.concatenate([rings[i], rings[(i + 1) % k]])) for i in rows)
    return Shape(mesh, pieces)


def resample_path(path: ArrayLike, count: int) -> np.ndarray:
    """``count`` points (count, d) evenly spaced by arc length along a polyline (k, d)."""
    pts = np.asarray(path, dtype=float)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], count)
    return np.stack([np.interp(t, s, pts[:, i]) for i in range(pts.shape[1])], axis=1)


def loft(rings: np.ndarray, *, cap_start: bool = True, cap_end: bool = True) -> Shape:
    """Surface through (k, m, 3) convex rings, one convex piece per pair of rings.

    Like :func:`tube` for arbitrary convex cross-sections (knife handles,
    scissor blades, headphone bands); an end left uncapped continues into
    another part without a hidden joint face.
    """
    k, m, _ = rings.shape
    verts = rings.reshape(-1, 3)
    idx = np.arange(k * m).reshape(k, m)
    a, b = idx[:-1], idx[1:]
    a2, b2 = np.roll(a, -1, axis=1), np.roll(b, -1, axis=1)
    faces = np.concatenate([np.stack([a, b, b2], -1), np.stack([a, b2, a2], -1)]).reshape(-1, 3)
    tri = verts[faces]
    axis = np.repeat(0.5 * (rings[:-1] + rings[1:]).mean(axis=1), m, axis=0)
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    if np.einsum("ij,ij->", normal, tri.mean(axis=1) - np.tile(axis, (2, 1))) < 0:
        faces = faces[:, ::-1]
    faces, extra = [faces], []
    for end, flag, step in ((0, cap_start, 1), (k - 1, cap_end, -1)):
        if not flag:
            continue
        centre = rings[end].mean(axis=0)
        fan = np.stack([np.full(m, len(verts) + len(extra)), idx[end], np.roll(idx[end], -1)], -1)
        n = np.cross(rings[end] - centre, np.roll(rings[end], -1, axis=0) - centre).sum(axis=0)
        if n @ (rings[end + step].mean(axis=0) - centre) > 0:  # must face away from the body
            fan = fan[:, ::-1]
        extra.append(centre)
        faces.append(fan)
    mesh = trimesh.Trimesh(
        np.concatenate([verts, *[e[None] for e in extra]]), np.concatenate(faces)
    )
    pieces = tuple(convex_mesh(np.concatenate([rings[i], rings[i + 1]])) for i in range(k - 1))
    return Shape(mesh, pieces)


def arc(
    center: ArrayLike,
    radius: float,
    start: float,
    stop: float,
    plane: tuple[ArrayLike, ArrayLike] = ((1, 0, 0), (0, 0, 1)),
    count: int = 16,
) -> np.ndarray:
    """Points (count, 3) on a circular arc in the plane spanned by ``plane``.

    Angles in radians, measured from the plane's first axis toward its second.
    """
    u, v = (np.asarray(a, dtype=float) for a in plane)
    t = np.linspace(start, stop, count)
    return np.asarray(center, float) + radius * (np.cos(t)[:, None] * u + np.sin(t)[:, None] * v)


def superellipse(a: float, b: float, exponent: float, count: int = 32) -> np.ndarray:
    """Closed convex outline (count, 2): |x/a|^n + |y/b|^n = 1 (n >= 2 is convex)."""
    t = np.linspace(0.0, 2 * np.pi, count, endpoint=False)
    c, s = np.cos(t), np.sin(t)
    e = 2.0 / exponent
    return np.stack([a * np.sign(c) * np.abs(c) ** e, b * np.sign(s) * np.abs(s) ** e], axis=1)


def rounded_rect(width: float, depth: float, radius: float, count: int = 6) -> np.ndarray:
    """Convex outline (k, 2) of a width x depth rectangle with rounded corners."""
    radius = min(radius, width / 2 - 1e-6, depth / 2 - 1e-6)
    corners = [
        (width / 2 - radius, depth / 2 - radius, 0.0),
        (-width / 2 + radius, depth / 2 - radius, np.pi / 2),
        (-width / 2 + radius, -depth / 2 + radius, np.pi),
        (width / 2 - radius, -depth / 2 + radius, 1.5 * np.pi),
    ]
    pts = []
    for cx, cy, a0 in corners:
        t = np.linspace(a0, a0 + np.pi / 2, count)
        pts.append(np.stack([cx + radius * np.cos(t), cy + radius * np.sin(t)], axis=1))
    return np.concatenate(pts)
