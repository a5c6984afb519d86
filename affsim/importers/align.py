"""Rigid-plus-scale alignment of a point cloud to a mesh surface sample.

Used by :mod:`affsim.importers.transfer`.  Points are (n, 3) float64; a
transform is a (4, 4) similarity (rotation times scale, then translation).
"""

from __future__ import annotations

import itertools

import numpy as np
import trimesh
from scipy.spatial import cKDTree

# The 24 proper rotations that map axes onto axes (signed permutations, det +1).
AXIS_ROTATIONS = tuple(
    m
    for perm in itertools.permutations(range(3))
    for signs in itertools.product((1.0, -1.0), repeat=3)
    if np.isclose(np.linalg.det(m := np.eye(3)[list(perm)] * np.array(signs)[:, None]), 1.0)
)


def surface_sample(mesh: trimesh.Trimesh, count: int, seed: int) -> np.ndarray:
    """(count, 3) area-weighted uniform points on ``mesh`` (same seed, same points)."""
    rng = np.random.default_rng(seed)
    areas = mesh.area_faces
    face = rng.choice(len(areas), size=count, p=areas / areas.sum())
    uv = rng.random((count, 2))
    flip = uv.sum(axis=1) > 1
    uv[flip] = 1 - uv[flip]
    t = mesh.triangles[face]
    return t[:, 0] + uv[:, :1] * (t[:, 1] - t[:, 0]) + uv[:, 1:] * (t[:, 2] - t[:, 0])


def normaliser(points: np.ndarray) -> np.ndarray:
    """4x4 similarity taking ``points`` to zero mean inside the unit sphere."""
    centre = points.mean(axis=0)
    radius = float(np.linalg.norm(points - centre, axis=1).max())
    m = np.eye(4) / radius
    m[3, 3] = 1.0
    m[:3, 3] = -centre / radius
    return m


def apply(m: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """(n, 3) ``pts`` moved by the (4, 4) transform ``m``."""
    return pts @ m[:3, :3].T + m[:3, 3]


# Points used per side when scoring a start or an ICP step: enough for a mean
# distance good to a few percent, and 5-10x cheaper than the full sets.
SCORE_POINTS = 1024


def _thin(points: np.ndarray, count: int = SCORE_POINTS) -> np.ndarray:
    """Every k-th point, at most ``count`` (deterministic, spread over the array)."""
    return points[:: max(1, len(points) // count)]


def _score(src: np.ndarray, target: np.ndarray, tree_t: cKDTree) -> float:
    # Symmetric: a one-sided distance would let a cloud shrink into a corner.
    d1, _ = tree_t.query(src)
    d2, _ = cKDTree(src).query(target)
    return 0.5 * float(d1.mean() + d2.mean())


def icp(
    src: np.ndarray,
    target: np.ndarray,
    start: np.ndarray,
    iterations: int,
    max_scale_change: float,
    tree_t: cKDTree | None = None,
) -> np.ndarray:
    """Point-to-point ICP (Umeyama similarity per step) from ``start``.

    Args:
        src: (n, 3) points to move.
        target: (m, 3) points to move onto.
        start: (4, 4) initial transform.
        iterations: most refinement steps.
        max_scale_change: the scale stays within [1/this, this].
        tree_t: a cKDTree of ``target``, if already built.

    Returns:
        (4, 4) similarity taking ``src`` onto ``target``.
    """
    tree_t = cKDTree(target) if tree_t is None else tree_t
    m = start.copy()
    for _ in range(iterations):
        moved = apply(m, src)
        d, idx = tree_t.query(moved)
        # Trim far matches: a partial cloud has no partner for hidden surface.
        keep = d <= 3.0 * np.median(d) + 1e-12
        p, q = src[keep], target[idx[keep]]
        pc, qc = p - p.mean(axis=0), q - q.mean(axis=0)
        u, s, vt = np.linalg.svd(qc.T @ pc)
        d_fix = np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))])
        rot = u @ d_fix @ vt
        scale = float(np.trace(np.diag(s) @ d_fix) / (pc**2).sum())
        scale = float(np.clip(scale, 1 / max_scale_change, max_scale_change))
        new = np.eye(4)
        new[:3, :3] = scale * rot
        new[:3, 3] = q.mean(axis=0) - scale * rot @ p.mean(axis=0)
        if np.allclose(new, m, atol=1e-7):
            break
        m = new
    return m


def align(
    cloud: np.ndarray,
    target: np.ndarray,
    *,
    search_rotations: bool = True,
    icp_iterations: int = 30,
    max_scale_change: float = 1.25,
    keep_orientation_margin: float = 0.1,
) -> tuple[np.ndarray, float]:
    """Best similarity of a normalised cloud onto a normalised surface sample.

    Args:
        cloud: (n, 3) points, zero mean in the unit sphere.
        target: (m, 3) surface sample, normalised the same way.
        search_rotations: start from all 24 axis-aligned rotations, else only
            from the identity.
        icp_iterations: ICP steps after each of the four best starts (0: none).
        max_scale_change: bound on ICP's scale.
        keep_orientation_margin: keep the identity start's result unless
            another is lower by more than this fraction.

    Returns:
        (4, 4) transform and its symmetric mean nearest-neighbour distance.
    """
    tree = cKDTree(target)
    cloud, few = _thin(cloud), _thin(target)
    rotations = AXIS_ROTATIONS if search_rotations else AXIS_ROTATIONS[:1]
    starts = []
    for r in rotations:
        m = np.eye(4)
        m[:3, :3] = r
        starts.append((_score(apply(m, cloud), few, tree), m))
    # Identity is rotation 0; refine it and the three best others.
    order = [0, *[int(i) for i in np.argsort([s for s, _ in starts]) if i != 0][:3]]
    refined = []
    for i in order:
        m = starts[i][1]
        if icp_iterations:
            m = icp(cloud, target, m, icp_iterations, max_scale_change, tree)
        refined.append((_score(apply(m, cloud), few, tree), m))
    best = min(refined, key=lambda r: r[0])
    if refined[0][0] <= (1 + keep_orientation_margin) * best[0]:
        best = refined[0]
    return best[1], best[0]
