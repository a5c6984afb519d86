"""Point paths and 2-D outlines that builders sweep, revolve or extrude.

Pure numpy: arcs, arc-length resampling, superellipses and rounded rectangles
as ``(k, 2)`` or ``(k, 3)`` float64 arrays; no meshes.
"""

from __future__ import annotations

import numpy as np

from affsim.objects.shape import ArrayLike

__all__ = ["arc", "resample_path", "rounded_rect", "superellipse"]


def resample_path(path: ArrayLike, count: int) -> np.ndarray:
    """``count`` points (count, d) evenly spaced by arc length along a polyline (k, d)."""
    pts = np.asarray(path, dtype=float)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], count)
    return np.stack([np.interp(t, s, pts[:, i]) for i in range(pts.shape[1])], axis=1)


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
