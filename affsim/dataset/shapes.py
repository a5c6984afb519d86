"""One dataset record per shape: a full-shape cloud and partial views.

A record holds, for one procedural object, the full-shape cloud (2048 points
on the visible surface) and ``V`` partial views made like 3D AffordanceNet's:
a dense, area-uniform surface sample seen from a viewpoint, hidden points
removed, then resampled to 2048 points.  The resampling is a uniform random
subset: the dense sample is already uniform over the surface, so farthest-point
sampling would cost 10x more for no gain in coverage.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from affsim.objects.labeled import LabeledObject
from affsim.pointcloud import hidden_point_removal, view_directions

DENSE_POINTS = 16_000  # surface sample that partial views are cut from (~30% is visible)
SOFT_LEVELS = 255  # soft labels are stored quantised to uint8


@dataclass(frozen=True, eq=False)
class ShapeRecord:
    """Arrays of one shape, ready to be stacked into a shard.

    Attributes:
        full_points: (P, 3) float32, object frame.
        full_labels: (P, 18) bool.
        full_soft: (P, 18) uint8, soft labels x 255.
        full_part_ids: (P,) int8.
        partial_points: (V, P, 3) float32.
        partial_labels: (V, P, 18) bool.
        partial_soft: (V, P, 18) uint8.
        partial_part_ids: (V, P) int8.
        view_dirs: (V, 3) float32 unit vectors from the object to each camera.
    """

    full_points: np.ndarray
    full_labels: np.ndarray
    full_soft: np.ndarray
    full_part_ids: np.ndarray
    partial_points: np.ndarray
    partial_labels: np.ndarray
    partial_soft: np.ndarray
    partial_part_ids: np.ndarray
    view_dirs: np.ndarray


def _subsample(n: int, k: int, rng: np.random.Generator) -> np.ndarray:
    if n >= k:
        return np.sort(rng.choice(n, size=k, replace=False))
    return np.concatenate([np.arange(n), rng.choice(n, size=k - n, replace=True)])


def _quantise(soft: np.ndarray) -> np.ndarray:
    return np.round(np.clip(soft, 0.0, 1.0) * SOFT_LEVELS).astype(np.uint8)


def make_record(
    obj: LabeledObject,
    rng: np.random.Generator,
    *,
    n_points: int = 2048,
    n_views: int = 4,
    partial: bool = True,
) -> ShapeRecord:
    """Sample the full-shape cloud and ``n_views`` partial views of ``obj``.

    Partial viewpoints are spread evenly in azimuth with a random offset and
    an elevation drawn from 10..50 degrees, at three bounding radii.
    """
    full = obj.sample_points(n_points, rng, soft=True)
    v = n_views if partial else 0
    pp = np.zeros((v, n_points, 3), np.float32)
    pl = np.zeros((v, n_points, full.labels.shape[1]), bool)
    ps = np.zeros((v, n_points, full.labels.shape[1]), np.uint8)
    pi = np.zeros((v, n_points), np.int8)
    dirs = np.zeros((v, 3), np.float32)
    if partial:
        dense = obj.sample_points(DENSE_POINTS, rng, soft=True)
        centre = (obj.bounds[0] + obj.bounds[1]) / 2
        radius = float(np.linalg.norm(obj.extents)) / 2
        offset = float(rng.uniform(0, 360))
        for k in range(v):
            d = view_directions(
                1, elevation_deg=float(rng.uniform(10, 50)), azimuth0_deg=offset + 360 * k / v
            )[0]
            visible = hidden_point_removal(dense.xyz, centre + 3.0 * radius * d)
            idx = visible[_subsample(len(visible), n_points, rng)]
            pp[k], pl[k] = dense.xyz[idx], dense.labels[idx]
            ps[k], pi[k] = _quantise(dense.soft_labels[idx]), dense.part_ids[idx]
            dirs[k] = d
    return ShapeRecord(
        full_points=full.xyz,
        full_labels=full.labels,
        full_soft=_quantise(full.soft_labels),
        full_part_ids=full.part_ids.astype(np.int8),
        partial_points=pp,
        partial_labels=pl,
        partial_soft=ps,
        partial_part_ids=pi,
        view_dirs=dirs,
    )
