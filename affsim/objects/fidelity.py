"""How closely an object's convex collision pieces follow its visual surface.

Two one-sided distances, both in metres:

* surface -> pieces: for visible surface points, how far outside the nearest
  piece they lie, measured as the largest signed distance to the piece's face
  planes (0 inside; the distance to the piece grown by that much on every face);
* pieces -> surface: for points on the boundary of the union of pieces (piece
  surface points not buried in another piece), the exact distance to the
  visual mesh.

The tolerance the library promises (checked for every category in the tests):
the 95th percentile of both is at most ``TOLERANCE_P95`` of the bounding-box
diagonal plus 1 mm, and the 99.5th percentile at most ``TOLERANCE_P995``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from affsim.objects.labeled import LabeledObject

TOLERANCE_P95 = 0.01  # of the bbox diagonal, plus ABSOLUTE_SLACK
TOLERANCE_P995 = 0.03
ABSOLUTE_SLACK = 1.0e-3  # m


@dataclass(frozen=True)
class Fidelity:
    """Distance percentiles (metres) between the visual surface and the pieces."""

    surface_to_pieces_p95: float
    surface_to_pieces_p995: float
    pieces_to_surface_p95: float
    pieces_to_surface_p995: float
    diagonal: float

    def within_tolerance(self) -> bool:
        """Whether both directions meet the library's stated tolerance."""
        p95 = TOLERANCE_P95 * self.diagonal + ABSOLUTE_SLACK
        p995 = TOLERANCE_P995 * self.diagonal + ABSOLUTE_SLACK
        return (
            max(self.surface_to_pieces_p95, self.pieces_to_surface_p95) <= p95
            and max(self.surface_to_pieces_p995, self.pieces_to_surface_p995) <= p995
        )


def outside_distance(points: np.ndarray, pieces: list[trimesh.Trimesh]) -> np.ndarray:
    """(k,) distance of each point outside the nearest convex piece (0 if inside)."""
    best = np.full(len(points), np.inf)
    for piece in pieces:
        best = np.minimum(best, _signed_plane_distance(points, piece))
    return np.maximum(best, 0.0)


def _signed_plane_distance(points: np.ndarray, piece: trimesh.Trimesh) -> np.ndarray:
    n = piece.face_normals
    d = np.einsum("ij,ij->i", n, piece.triangles[:, 0])
    return (points @ n.T - d[None]).max(axis=1)


def _union_boundary_samples(
    pieces: list[trimesh.Trimesh], n: int, rng: np.random.Generator
) -> np.ndarray:
    """Points on piece surfaces that are not inside or on another piece."""
    areas = np.array([p.area for p in pieces])
    counts = rng.multinomial(n, areas / areas.sum())
    pts = []
    for i, (piece, k) in enumerate(zip(pieces, counts, strict=True)):
        if k:
            tri = piece.triangles[
                rng.choice(len(piece.faces), size=k, p=piece.area_faces / piece.area)
            ]
            uv = rng.random((k, 2))
            flip = uv.sum(axis=1) > 1
            uv[flip] = 1 - uv[flip]
            q = (
                tri[:, 0]
                + uv[:, :1] * (tri[:, 1] - tri[:, 0])
                + uv[:, 1:] * (tri[:, 2] - tri[:, 0])
            )
            free = np.ones(k, dtype=bool)
            for j, other in enumerate(pieces):
                if j != i:
                    # Seams between neighbouring pieces count as buried (<= +1e-6).
                    free &= _signed_plane_distance(q, other) > 1e-6
            pts.append(q[free])
    return np.concatenate(pts)


def collision_fidelity(obj: LabeledObject, n: int = 1500, seed: int = 0) -> Fidelity:
    """Measure how closely ``obj``'s convex pieces follow its visual surface."""
    rng = np.random.default_rng(seed)
    pieces = [q for p in obj.parts for q in p.pieces]
    surf = obj.sample_points(n, rng).xyz.astype(np.float64)
    s2p = outside_distance(surf, pieces)
    boundary = _union_boundary_samples(pieces, n, rng)
    _, p2s, _ = trimesh.proximity.closest_point(obj.mesh, boundary)
    return Fidelity(
        surface_to_pieces_p95=float(np.percentile(s2p, 95)),
        surface_to_pieces_p995=float(np.percentile(s2p, 99.5)),
        pieces_to_surface_p95=float(np.percentile(p2s, 95)),
        pieces_to_surface_p995=float(np.percentile(p2s, 99.5)),
        diagonal=float(np.linalg.norm(obj.extents)),
    )
