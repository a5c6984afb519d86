"""Spread per-face values across a mesh's shared edges.

Helpers of :mod:`affsim.importers.transfer`: filling faces no labelled point
reached, and merging seam artefacts into their neighbours.  Walking the
surface instead of jumping through space keeps a label on the side of a thin
wall it was painted on.
"""

from __future__ import annotations

import numpy as np
import trimesh


def _edge_pairs(mesh: trimesh.Trimesh) -> np.ndarray:
    """(2e, 2) int64 face pairs sharing an edge, both directions."""
    pairs = np.asarray(mesh.face_adjacency, dtype=np.int64).reshape(-1, 2)
    return np.concatenate([pairs, pairs[:, ::-1]])


def fill_across_edges(mesh: trimesh.Trimesh, scores: np.ndarray, known: np.ndarray) -> np.ndarray:
    """Give faces without votes the mean score of their voted edge neighbours.

    Spreads ring by ring across shared edges until nothing changes, in place
    on ``scores`` (f, k).  Walking the surface rather than taking the nearest
    points in space keeps labels from jumping a gap: the hidden end of a
    handle inside a mug wall, or a wall's inside versus its outside.

    Returns:
        (f,) bool, the faces that now have a score (voted or reached).
    """
    known = known.copy()
    pairs = _edge_pairs(mesh)
    while True:
        step = pairs[known[pairs[:, 0]] & ~known[pairs[:, 1]]]
        if len(step) == 0:
            return known
        total = np.zeros_like(scores)
        count = np.zeros(len(scores))
        np.add.at(total, step[:, 1], scores[step[:, 0]])
        np.add.at(count, step[:, 1], 1.0)
        reached = count > 0
        scores[reached] = total[reached] / count[reached, None]
        known |= reached


def _spread(pairs: np.ndarray, values: np.ndarray, known: np.ndarray) -> np.ndarray:
    """Copy ``values`` from known faces to unknown edge neighbours, ring by ring."""
    values, known = values.copy(), known.copy()
    while True:
        step = pairs[known[pairs[:, 0]] & ~known[pairs[:, 1]]]
        if len(step) == 0:
            return values
        # One neighbour per face: the first listed (deterministic).
        target, first = np.unique(step[:, 1], return_index=True)
        values[target] = values[step[first, 0]]
        known[target] = True


def dissolve_small_parts(
    mesh: trimesh.Trimesh, face_labels: np.ndarray, min_area: float
) -> np.ndarray:
    """Merge rare affordance sets into their neighbours' sets.

    Args:
        mesh: the surface the (f, 18) bool ``face_labels`` belong to.
        face_labels: per-face labels.
        min_area: sets covering less than this fraction of the area dissolve.

    Returns:
        (f, 18) bool labels.  A rare set on a surface piece that touches no
        other set (a separate small key or button) is kept.
    """
    _, inverse = np.unique(face_labels, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    area = mesh.area_faces
    share = np.bincount(inverse, weights=area) / area.sum()
    small = share[inverse] < min_area
    if not small.any():
        return face_labels
    rows = _spread(_edge_pairs(mesh), np.arange(len(area)), ~small)
    return face_labels[rows]
