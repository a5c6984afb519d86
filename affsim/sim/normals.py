"""Surface geometry of observed point clouds, and the input handling planners share.

Pure numpy/scipy.  Normals come from PCA over each point's k nearest
neighbours, refined by a local quadric fit; PCA gives an axis, not a
direction, so the sign is chosen from the cameras that saw the point when
their positions are known, else away from the cloud's centroid.
:func:`round_part_radius` sizes a round part from its visible side alone;
:func:`sheet_edge` tells a thin sheet's free edge (a brim) from one side.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import QhullError, cKDTree

from affsim.checks import check_cloud, check_scores
from affsim.pointcloud import hidden_point_removal

# A camera whose ray meets the normal at |cos| below this cannot tell its sign.
GRAZING_COS = 0.2
# Planner scores this far outside [0, 1] are clipped, not refused (a caller's rounding).
SCORE_TOLERANCE = 1e-6


def check_positive(obj: object, *names: str) -> None:
    """Raise ``ValueError`` quoting the value unless each named attribute of ``obj`` is > 0."""
    for name in names:
        value = getattr(obj, name)
        if not value > 0:
            raise ValueError(f"{type(obj).__name__}.{name} must be positive, got {value!r}")


def check_planner_scores(scores: object, n: int) -> np.ndarray:
    """(n,) float64 region scores or a 0/1 mask, in [0, 1] (:func:`affsim.checks.check_scores`)."""
    return check_scores(scores, (n,), integers=True, tolerance=SCORE_TOLERANCE)


def check_viewpoints(viewpoints: np.ndarray | None) -> np.ndarray | None:
    """(V, 3) float64 camera positions from a (3,) or (V, 3) array, or ``None``."""
    if viewpoints is None:
        return None
    v = np.asarray(viewpoints, dtype=np.float64)
    v = v[None] if v.shape == (3,) else v
    if v.ndim != 2 or v.shape[1] != 3 or len(v) == 0 or not np.isfinite(v).all():
        raise ValueError(f"viewpoints must be finite with shape (3,) or (V, 3), got {v.shape}")
    return v


def check_normals(normals: np.ndarray, n: int) -> np.ndarray:
    """(N, 3) float64 unit normals; ``ValueError`` on a shape or value problem."""
    nr = np.asarray(normals, dtype=np.float64)
    if nr.shape != (n, 3):
        raise ValueError(f"normals must have shape ({n}, 3) to match points, got {nr.shape}")
    length = np.linalg.norm(nr, axis=1)
    if not np.isfinite(nr).all() or (length < 1e-9).any():
        raise ValueError("normals must be finite and non-zero")
    return nr / length[:, None]


def select_region(
    scores: np.ndarray, threshold: float, min_points: int, fallback_fraction: float
) -> tuple[np.ndarray, bool]:
    """Sorted indices of the region (scores >= threshold) and whether the fallback was used.

    A model that is unsure everywhere still names its most likely points, so
    a region of fewer than ``min_points`` points falls back to the top
    ``fallback_fraction`` of the scores (at least ``min_points``).
    """
    region = np.flatnonzero(scores >= threshold)
    if len(region) >= min(min_points, len(scores)):
        return region, False
    count = min(len(scores), max(min_points, int(np.ceil(fallback_fraction * len(scores)))))
    return np.sort(np.argsort(-scores, kind="stable")[:count]), True


def prepare_cloud(
    points: np.ndarray,
    scores: np.ndarray,
    rng: np.random.Generator,
    normals: np.ndarray | None,
    viewpoints: np.ndarray | None,
    k: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """Checked planner inputs: points (N, 3), scores (N,), unit normals (N, 3), viewpoints (V, 3).

    Normals are estimated (with ``k`` neighbours, oriented by the viewpoints)
    when not given.  Raises ``ValueError`` naming the bad input, ``TypeError``
    for an rng that is not a ``numpy.random.Generator``.
    """
    p = check_cloud(points)
    s = check_planner_scores(scores, len(p))
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    vps = check_viewpoints(viewpoints)
    n = check_normals(normals, len(p)) if normals is not None else estimate_normals(p, k, vps)
    return p, s, n, vps


def estimate_normals(
    points: np.ndarray,
    k: int = 16,
    viewpoint: np.ndarray | None = None,
    *,
    refine: bool = True,
) -> np.ndarray:
    """Unit normals by PCA over the k nearest neighbours, consistently oriented.

    With ``refine`` a quadric fitted to the neighbourhood (in its PCA frame)
    gives the normal at the point itself.  A plane fitted to a one-sided
    neighbourhood — the silhouette of a partial view, an edge — tilts by
    25-35 degrees on a mug handle; the quadric brings that to about 15, which
    is what lets the antipodal grasp search find pairs on one-view clouds.

    Orientation: with ``viewpoint`` (one camera (3,) or several (V, 3)), each
    point visible from a camera (hidden-point removal on the cloud itself)
    faces the cameras that see it; the rest take the sign that agrees with
    their oriented neighbours, and failing that face the nearest camera.
    Without cameras every normal points away from the cloud's centroid, which
    is wrong on concave or flat parts (a mug's inner wall, a knife lying flat)
    — pass the cameras when they are known.

    Args:
        points: (N, 3) observed points, N >= 3.
        k: neighbours per point (clamped to N).
        viewpoint: (3,) or (V, 3) camera positions, or ``None``.
        refine: refine the PCA normal with a local quadric fit (needs k >= 10).

    Returns:
        (N, 3) float64 unit normals.
    """
    p = check_cloud(points)
    vps = check_viewpoints(viewpoint)
    if len(p) < 3:
        raise ValueError(f"estimating normals needs at least 3 points, got {len(p)}")
    if k < 3:
        raise ValueError(f"k must be at least 3 neighbours, got {k}")
    kk = min(int(k), len(p))
    tree = cKDTree(p)
    _, idx = tree.query(p, k=kk)
    nb = p[idx] - p[idx].mean(axis=1, keepdims=True)
    cov = np.einsum("nki,nkj->nij", nb, nb)
    _, vec = np.linalg.eigh(cov)
    n = vec[:, :, 0]  # eigenvector of the smallest eigenvalue: across the surface
    if refine and kk >= 10:
        n = _quadric_refine(p, idx, vec)
    if vps is None:
        outward = p - p.mean(axis=0)
        return n * np.where(np.einsum("ij,ij->i", n, outward) < 0, -1.0, 1.0)[:, None]

    vote = np.zeros(len(p))
    for v in vps:
        try:
            seen = hidden_point_removal(p, v) if len(p) >= 4 else np.arange(len(p))
        except QhullError:  # degenerate cloud (e.g. collinear): trust every point is seen
            seen = np.arange(len(p))
        d = v - p[seen]
        vote[seen] += np.einsum("ij,ij->i", n[seen], d / np.linalg.norm(d, axis=1, keepdims=True))
    n = n * np.where(vote < 0, -1.0, 1.0)[:, None]
    # At grazing angles the vote is noise (HPR keeps points just past the
    # silhouette), so those points, and the unseen ones, follow their
    # confidently oriented neighbours instead.
    known = np.abs(vote) >= GRAZING_COS
    for _ in range(3):
        if known.all():
            break
        weight = known[idx].astype(float)
        agree = np.einsum("nk,nkj,nj->n", weight, n[idx], n)
        settle = ~known & (weight.sum(axis=1) > 0)
        n[settle & (agree < 0)] *= -1.0
        known |= settle
    if not known.all():
        d = vps[np.argmin(np.linalg.norm(p[:, None] - vps[None], axis=2), axis=1)] - p
        n[~known & (np.einsum("ij,ij->i", n, d) < 0)] *= -1.0
    return n


def _quadric_refine(p: np.ndarray, idx: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """Normals of quadrics w = f(u, v) fitted in each PCA frame, at the point itself.

    Args:
        p: (N, 3) points.
        idx: (N, k) neighbour indices (the point itself first).
        frames: (N, 3, 3) PCA eigenvectors, smallest eigenvalue first.

    Returns:
        (N, 3) unit normals (unoriented); the PCA normal where the fit is unreliable.
    """
    rel = p[idx] - p[:, None]  # about the point, so the gradient is read at u = v = 0
    scale = np.maximum(np.linalg.norm(rel, axis=2).max(axis=1), 1e-12)[:, None]
    local = np.einsum("nkj,nji->nki", rel, frames) / scale[..., None]  # (w, v, u) columns
    w, v, u = local[..., 0], local[..., 1], local[..., 2]
    a = np.stack([u * u, u * v, v * v, u, v, np.ones_like(u)], axis=2)
    ata = np.einsum("nki,nkj->nij", a, a) + 1e-6 * np.eye(6)
    coef = np.linalg.solve(ata, np.einsum("nki,nk->ni", a, w)[..., None])[..., 0]
    grad = coef[:, 3:5]  # dw/du, dw/dv at the point (scale cancels)
    n = frames[:, :, 0] - grad[:, :1] * frames[:, :, 2] - grad[:, 1:] * frames[:, :, 1]
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    # A steep fitted gradient means the patch is not one sheet (a thin wall's two faces, noise).
    steep = np.linalg.norm(grad, axis=1) > np.tan(np.deg2rad(60.0))
    n[steep] = frames[steep, :, 0]
    return n


def _cross3(a, b) -> np.ndarray:
    """``np.cross`` of two 3-vectors, the same arithmetic without its ~100 us of overhead."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]],
        dtype=np.float64,
    )


def _tangent_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors spanning the plane square to the unit ``normal``."""
    e1 = _cross3(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    return e1, _cross3(normal, e1)


# The four slab orientations of round_part_radius: 0, 45, 90 and 135 degrees.
_SLAB_COS_SIN = tuple(
    (float(np.cos(a)), float(np.sin(a))) for a in np.deg2rad([0.0, 45.0, 90.0, 135.0])
)


def _quartiles(values: np.ndarray) -> tuple[float, float, float]:
    """``np.percentile(values, [25, 50, 75])`` (its default linear method, the
    same arithmetic, so the same floats: tested) without its ~100 us of overhead.

    Args:
        values: (M,) finite floats, M >= 1.
    """
    v = np.sort(values)
    n = len(v)
    out = []
    for q in (0.25, 0.5, 0.75):
        virtual = n * q + (1 + q * (1 - 1 - 1)) - 1  # numpy's virtual index, alpha = beta = 1
        lo = int(np.floor(virtual))
        hi = min(lo + 1, n - 1)
        lo = min(max(lo, 0), n - 1)
        gamma = virtual - np.floor(virtual)
        a, b = v[lo], v[hi]
        diff = b - a
        out.append(float(b - diff * (1 - gamma) if gamma >= 0.5 else a + diff * gamma))
    return out[0], out[1], out[2]


def round_part_radius(
    rel: np.ndarray,
    normal: np.ndarray,
    slab: float,
    gap: float,
    max_depth: float,
    roundness: float,
) -> float:
    """Radius of a round part seen from one side at a point, or inf if it is not round.

    In thin slabs (half-width ``slab``) through the line along -normal, four
    orientations, the visible surface behind the point, up to the first jump
    in depth larger than ``gap``, is fitted with a circle tangent there: a
    point at depth t and offset l gives the radius (l^2 + t^2) / (2 t).  A
    slab across a round part yields consistent radii (interquartile range
    within ``roundness`` of the median); the smallest consistent one (the slab
    across, not along, a cylinder) is returned.  A flat face whose sides run
    straight back, or a sharp edge, gives scattered radii and no answer.

    Args:
        rel: (M, 3) surface points relative to the point (only the part's own:
            other parts behind it would bend the fit).
        normal: (3,) unit outward normal at the point.
        slab, gap, max_depth: lengths, metres.
        roundness: tolerated relative spread of the fitted radii.

    Returns:
        The radius in metres, ``inf`` when no slab is consistent.
    """
    depth = -rel @ normal
    # Every slab below keeps only points with 0 < depth <= max_depth, |offset| <=
    # max_depth and |across| <= slab, so none lies farther than sqrt(max_depth^2 +
    # slab^2) from the line: drop the rest once (a superset, by the margin), not
    # four times.  The same points reach the fit, in the same order.
    lateral2 = np.einsum("ij,ij->i", rel, rel) - depth * depth
    near = (depth > 0) & (depth <= max_depth)
    near &= lateral2 <= (max_depth**2 + slab**2) * (1 + 1e-9) + 1e-12
    rel, depth = rel[near], depth[near]
    e1, e2 = _tangent_basis(normal)
    best = np.inf
    for c, s in _SLAB_COS_SIN:
        u = c * e1 + s * e2
        off, across = rel @ u, rel @ _cross3(normal, u)
        sel = (np.abs(across) <= slab) & (np.abs(off) <= max_depth)  # depth: prefiltered
        if np.count_nonzero(sel) < 4:
            continue  # fewer than four points could never be used
        order = np.argsort(depth[sel], kind="stable")
        dep, lat = depth[sel][order], off[sel][order]
        # The first jump in depth larger than gap ends the surface (np.diff with
        # prepend=0, without its overhead: the same subtractions).
        steps = np.empty_like(dep)
        steps[0] = dep[0]
        np.subtract(dep[1:], dep[:-1], out=steps[1:])
        jump = steps > gap
        if jump.any():
            end = int(jump.argmax())
            dep, lat = dep[:end], lat[:end]
        if len(dep) < 4:
            continue
        deepest = float(dep[-1])  # sorted
        use = dep >= max(0.001, 0.25 * deepest)
        if np.count_nonzero(use) < 4:
            continue
        radii = (lat[use] ** 2 + dep[use] ** 2) / (2.0 * dep[use])
        q1, med, q3 = _quartiles(radii)
        # Under ~45 degrees of arc seen says nothing about the far side.
        if (q3 - q1) <= roundness * med and deepest >= 0.3 * med:
            best = min(best, float(med))
    return best


def sheet_edge(
    rel: np.ndarray, normal: np.ndarray, radius: float, flatness: float, min_points: int = 12
) -> bool:
    """Whether a point lies on a flat face at the face's visible edge (a brim, a visor).

    Seen from one side, a thin sheet shows its face and, at its free edge,
    nothing beyond: the face's points within ``radius`` that lie in its
    plane (within ``flatness`` along the normal) leave a wide empty sector
    round the point.  A face seen in its middle is surrounded by points; a
    curved surface (a bottle's body), or a solid's edge where the next face
    turns away, leaves the plane within ``radius``.

    Args:
        rel: (M, 3) surface points relative to the point.
        normal: (3,) unit outward normal at the point.
        radius, flatness: lengths, metres.
        min_points: fewer points in the plane say nothing (a sparse cloud
            leaves wide sectors empty by chance).

    Returns:
        True when at least ``min_points`` and three quarters of the points
        within ``radius`` lie in the plane and, seen from the point, they
        leave an empty sector of at least 160 degrees.
    """
    depth = rel @ normal
    dist2 = np.einsum("ij,ij->i", rel, rel)
    near = (dist2 <= radius * radius) & (dist2 > 1e-12)
    flat = near & (np.abs(depth) <= flatness)
    if flat.sum() < min_points or flat.sum() < 0.75 * near.sum():
        return False
    e1, e2 = _tangent_basis(normal)
    angles = np.sort(np.arctan2(rel[flat] @ e2, rel[flat] @ e1))
    gaps = np.diff(angles, append=angles[0] + 2 * np.pi)
    return bool(gaps.max() >= np.deg2rad(160.0))


def concave_face(
    rel: np.ndarray, normal: np.ndarray, radius: float, min_sag: float, min_points: int = 12
) -> bool:
    """Whether a point lies on a surface that curves toward its normal (a
    bowl's or a mug's inside): the surface points between ``radius / 2`` and
    ``radius`` from it lie, in the median, at least ``min_sag`` out along the
    normal.  A flat face, a solid's convex side or a box's face does not.

    Args:
        rel: (M, 3) surface points relative to the point.
        normal: (3,) unit outward normal at the point.
        radius, min_sag: lengths, metres.
        min_points: fewer points in the ring say nothing.
    """
    dist2 = np.einsum("ij,ij->i", rel, rel)
    ring = (dist2 <= radius * radius) & (dist2 >= 0.25 * radius * radius)
    if ring.sum() < min_points:
        return False
    return bool(np.median(rel[ring] @ normal) >= min_sag)
