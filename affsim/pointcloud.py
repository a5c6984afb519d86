"""Point-cloud operations shared by datasets and sensors (pure numpy).

Points are (n, 3) arrays; every function that draws randomness takes an
explicit ``np.random.Generator``.  The checks of a cloud and of its per-point
scores are :func:`affsim.checks.check_cloud` and :func:`affsim.checks.check_scores`.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull


def farthest_point_sample(points: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """Indices (k,) of a farthest-point subsample, starting from a random point.

    If ``k`` exceeds the number of points, all indices are returned followed by
    random repeats, so the output always has length ``k``.
    """
    n = len(points)
    if k <= 0:
        raise ValueError(f"sample size must be positive, got {k}")
    if n == 0:
        raise ValueError("cannot sample from an empty point cloud")
    if k >= n:
        extra = rng.choice(n, size=k - n, replace=True) if k > n else np.zeros(0, dtype=np.int64)
        return np.concatenate([rng.permutation(n), extra]).astype(np.int64)
    # Separate coordinate columns: reducing over a length-3 axis is ~5x
    # slower in numpy than three fused element-wise passes.
    x, y, z = (np.ascontiguousarray(points[:, i], dtype=np.float64) for i in range(3))
    chosen = np.empty(k, dtype=np.int64)
    chosen[0] = int(rng.integers(n))
    dist = np.full(n, np.inf)
    tmp = np.empty(n)
    for i in range(k):
        if i:
            chosen[i] = int(np.argmax(dist))
        c = chosen[i]
        np.subtract(x, x[c], out=tmp)
        d = tmp * tmp
        np.subtract(y, y[c], out=tmp)
        d += tmp * tmp
        np.subtract(z, z[c], out=tmp)
        d += tmp * tmp
        np.minimum(dist, d, out=dist)
    return chosen


def hidden_point_removal(
    points: np.ndarray, viewpoint: np.ndarray, gamma: float = 2.5
) -> np.ndarray:
    """Indices of the points visible from ``viewpoint`` (Katz et al., 2007).

    Spherical flipping about the viewpoint followed by a convex hull: points
    on the hull of the flipped cloud (plus the viewpoint) are visible.

    Args:
        points: (n, 3) surface points.
        viewpoint: (3,) camera position, outside the object.
        gamma: log10 of the flipping radius relative to the farthest point;
            larger keeps more points near silhouettes.

    Returns:
        (m,) sorted indices of visible points.
    """
    p = np.asarray(points, dtype=np.float64) - np.asarray(viewpoint, dtype=np.float64)
    norm = np.linalg.norm(p, axis=1, keepdims=True)
    norm = np.maximum(norm, 1e-12)
    radius = norm.max() * (10.0**gamma)
    flipped = p + 2.0 * (radius - norm) * (p / norm)
    hull = ConvexHull(np.vstack([flipped, np.zeros((1, 3))]))
    visible = hull.vertices[hull.vertices < len(p)]
    return np.sort(visible)


def view_directions(
    count: int, elevation_deg: float = 30.0, azimuth0_deg: float = 45.0
) -> np.ndarray:
    """(count, 3) unit vectors from the object toward evenly spaced cameras."""
    az = np.deg2rad(azimuth0_deg + 360.0 * np.arange(count) / count)
    el = np.deg2rad(elevation_deg)
    return np.stack(
        [np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.full(count, np.sin(el))], axis=1
    )
