"""The visible outer surface of an object assembled from overlapping parts.

Parts are built as separate closed surfaces that touch or overlap at joints: a
key sits on a keyboard deck, a chair leg enters the seat, a handle's ends are
buried in a mug wall.  The faces where they meet lie inside the solid.  A
surface sample that kept them would put labelled points where no sensor can
see, so sampling uses only the faces whose outside is empty space.

A face is hidden when a point just outside it (``probe`` along its normal) lies
deeper than ``depth`` inside some convex collision piece.  Large faces are first
split by longest-edge bisection so that a deck partly covered by keys keeps its
uncovered area.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import trimesh

PROBE = 1.0e-3  # m: how far outside a face the emptiness test looks
DEPTH = 2.5e-4  # m: a probe this deep inside a piece marks the face hidden
PLANE_BLOCK = 16  # a piece's face planes tested at a time (see _inside_planes)


def bisect_to_size(triangles: np.ndarray, max_edge: float, max_faces: int = 400_000) -> np.ndarray:
    """Split triangles (f, 3, 3) at their longest edge until all edges <= max_edge.

    The result is a non-conforming soup (T-junctions are harmless for area
    sampling), with the same total area.
    """
    done = []
    todo = np.asarray(triangles, dtype=float)
    while len(todo):
        e = np.stack(
            [
                np.linalg.norm(todo[:, 1] - todo[:, 0], axis=1),
                np.linalg.norm(todo[:, 2] - todo[:, 1], axis=1),
                np.linalg.norm(todo[:, 0] - todo[:, 2], axis=1),
            ],
            axis=1,
        )
        longest = e.argmax(axis=1)
        small = e.max(axis=1) <= max_edge
        done.append(todo[small])
        todo = todo[~small]
        longest = longest[~small]
        if len(todo) == 0 or sum(len(d) for d in done) + 2 * len(todo) > max_faces:
            done.append(todo)
            break
        # Rotate vertices so the longest edge is (v0, v1), then split at its midpoint.
        order = (np.arange(3)[None, :] + longest[:, None]) % 3
        t = np.take_along_axis(todo, order[:, :, None], axis=1)
        mid = 0.5 * (t[:, 0] + t[:, 1])
        todo = np.concatenate(
            [np.stack([t[:, 0], mid, t[:, 2]], 1), np.stack([mid, t[:, 1], t[:, 2]], 1)]
        )
    return np.concatenate(done) if done else np.zeros((0, 3, 3))


def _piece_planes(piece: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray]:
    normals = piece.face_normals
    offsets = np.einsum("ij,ij->i", normals, piece.triangles[:, 0])
    return normals, offsets


def hidden_mask(
    centers: np.ndarray,
    normals: np.ndarray,
    pieces: Sequence[trimesh.Trimesh],
    probe: float = PROBE,
    depth: float = DEPTH,
) -> np.ndarray:
    """(f,) bool: faces whose outside (``probe`` along ``normals``) is solid."""
    q = centers + probe * normals
    hidden = np.zeros(len(q), dtype=bool)
    if len(q) == 0:
        return hidden
    # Why sorted: each piece's box holds a few hundred of the ~20k probes, and
    # a binary search along the box's thinnest axis finds them without testing
    # every probe against every piece (that test was most of a fresh object's
    # first sample).
    orders = np.ascontiguousarray(np.argsort(q, axis=0, kind="stable").T)  # (3, f)
    coords = np.ascontiguousarray(np.take_along_axis(q, orders.T, axis=0).T)  # sorted per axis
    for piece in pieces:
        lo, hi = piece.bounds
        ax = int(np.argmin(hi - lo))
        # probes with lo + depth < q[ax] < hi - depth, then the same test on the other axes
        near = orders[ax][
            np.searchsorted(coords[ax], lo[ax] + depth, side="right") : np.searchsorted(
                coords[ax], hi[ax] - depth, side="left"
            )
        ]
        if len(near) == 0:
            continue
        inside = np.all((q[near] > lo + depth) & (q[near] < hi - depth), axis=1)
        cand = near[inside & ~hidden[near]]
        if len(cand) == 0:
            continue
        hidden[_inside_planes(q, cand, *_piece_planes(piece), depth)] = True
    return hidden


def _inside_planes(
    q: np.ndarray, cand: np.ndarray, n: np.ndarray, d: np.ndarray, depth: float
) -> np.ndarray:
    """The candidates (indices into q) deeper than ``depth`` behind every plane
    (n (P, 3), offsets d (P,)).  Planes go in blocks, and a candidate in front of
    one block is dropped: most probes near a piece are outside it, and the first
    block already rules them out."""
    for s in range(0, len(n), PLANE_BLOCK):
        if len(cand) == 0:
            break
        signed = (q[cand] @ n[s : s + PLANE_BLOCK].T - d[None, s : s + PLANE_BLOCK]).max(axis=1)
        cand = cand[signed < -depth]
    return cand


def visible_surface(
    meshes: Sequence[trimesh.Trimesh],
    pieces: Sequence[trimesh.Trimesh],
    max_edge: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Visible triangles of several part meshes.

    Args:
        meshes: the part surfaces, outward normals.
        pieces: every convex collision piece of the object.
        max_edge: split faces to at most this edge length before culling.

    Returns:
        triangles (f, 3, 3), face normals (f, 3), and part index (f,) into
        ``meshes``.  A part that would lose every face keeps its original faces.
    """
    tris, norms, owner = [], [], []
    for i, mesh in enumerate(meshes):
        t = mesh.triangles
        n = mesh.face_normals
        # Bisect face by face so each sub-triangle keeps its parent's normal.
        fine = bisect_to_size(t, max_edge)
        if len(fine) != len(t):
            fn = np.cross(fine[:, 1] - fine[:, 0], fine[:, 2] - fine[:, 0])
            length = np.linalg.norm(fn, axis=1, keepdims=True)
            keep = length[:, 0] > 0
            fine, fn = fine[keep], fn[keep] / length[keep]
            t, n = fine, fn
        tris.append(t)
        norms.append(n)
        owner.append(np.full(len(t), i, dtype=np.int32))
    t, n, pid = np.concatenate(tris), np.concatenate(norms), np.concatenate(owner)
    # One test for every part's faces (a face's visibility does not depend on its part).
    hid = hidden_mask(t.mean(axis=1), n, pieces)
    for i in range(len(meshes)):
        own = pid == i
        if own.any() and hid[own].all():
            hid[own] = False  # a part that would lose every face keeps them all
    return t[~hid], n[~hid], pid[~hid]
