"""Swept surfaces: round tubes along a path and lofts through convex rings.

Each returns a :class:`~affsim.objects.shape.Shape` with one convex piece per
pair of consecutive rings.  Swept tubes follow their centreline within the
same bound as revolved walls (:mod:`affsim.objects.revolution`), for their
ring count.
"""

from __future__ import annotations

import numpy as np
import trimesh

from affsim.objects.shape import ArrayLike, Shape, frame_from_z
from affsim.objects.solids import convex_mesh

__all__ = ["loft", "tube"]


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
