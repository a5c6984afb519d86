"""The voxel thinning keeps the points, and leaves the rng where, the earlier loop did."""

from __future__ import annotations

import numpy as np
import pytest

from affsim.sim import sensors
from affsim.sim.sensors import _voxel_thin, resample


def _earlier_loop(points, target, rng):
    """The implementation before voxel counting skipped the stable sort."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    size = (float(np.prod(np.maximum(hi - lo, 1e-4))) / target) ** (1 / 3)
    for _ in range(6):
        cells = np.floor((points - lo) / size).astype(np.int64)
        dims = cells.max(axis=0) + 1
        keys = (cells[:, 0] * dims[1] + cells[:, 1]) * dims[2] + cells[:, 2]
        order = rng.permutation(len(points))
        _, first = np.unique(keys[order], return_index=True)
        if len(first) >= target or size < 1e-4:
            return np.sort(order[first])
        size *= 0.7
    return np.sort(order[first])


def _clouds(seed: int):
    rng = np.random.default_rng(seed)
    sphere = rng.normal(size=(20000, 3))
    yield sphere / np.linalg.norm(sphere, axis=1, keepdims=True) * 0.05  # a surface: refines
    yield rng.uniform(0, 0.1, (9000, 3))  # a volume: first grid is enough
    yield np.c_[rng.uniform(0, 0.2, (5000, 2)), np.zeros(5000)]  # flat: degenerate axis
    yield np.repeat(rng.uniform(0, 0.1, (50, 3)), 40, axis=0)  # few distinct points: all rounds


@pytest.mark.parametrize("dense_grid", [0, 64, 10**9])  # always sort, the default, always flags
@pytest.mark.parametrize("seed", range(4))
def test_same_points_and_rng_state_as_the_earlier_loop(
    seed: int, dense_grid: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(sensors, "_DENSE_GRID", dense_grid)
    for k, points in enumerate(_clouds(seed)):
        for target in (512, 4096):
            a, b = np.random.default_rng(seed * 10 + k), np.random.default_rng(seed * 10 + k)
            np.testing.assert_array_equal(
                _voxel_thin(points, target, a), _earlier_loop(points, target, b)
            )
            assert a.bit_generator.state == b.bit_generator.state


def test_resample_gives_exactly_n_distinct_points() -> None:
    pts = np.random.default_rng(0).normal(size=(30000, 3))
    for sampler in ("fps", "voxel", "random"):
        idx = resample(pts, 1024, sampler, np.random.default_rng(1))
        assert idx.shape == (1024,) and len(np.unique(idx)) == 1024
