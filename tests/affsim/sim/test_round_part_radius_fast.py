"""round_part_radius's one-pass prefilter returns what the four full slab passes return."""

from __future__ import annotations

import numpy as np
import pytest

from affsim.sim.normals import _quartiles, round_part_radius


def _four_full_passes(rel, normal, slab, gap, max_depth, roundness) -> float:
    """The implementation before the prefilter: every slab over every point."""
    depth = -rel @ normal
    e1 = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    best = np.inf
    for ang in np.deg2rad([0.0, 45.0, 90.0, 135.0]):
        u = np.cos(ang) * e1 + np.sin(ang) * e2
        off, across = rel @ u, rel @ np.cross(normal, u)
        sel = (np.abs(across) <= slab) & (depth > 0) & (depth <= max_depth)
        sel &= np.abs(off) <= max_depth
        order = np.argsort(depth[sel], kind="stable")
        dep, lat = depth[sel][order], off[sel][order]
        gaps = np.flatnonzero(np.diff(dep, prepend=0.0) > gap)
        end = gaps[0] if len(gaps) else len(dep)
        dep, lat = dep[:end], lat[:end]
        use = dep >= max(0.001, 0.25 * dep.max(initial=0.0))
        if use.sum() < 4:
            continue
        radii = (lat[use] ** 2 + dep[use] ** 2) / (2.0 * dep[use])
        q1, med, q3 = np.percentile(radii, [25, 50, 75])
        if (q3 - q1) <= roundness * med and dep.max() >= 0.3 * med:
            best = min(best, float(med))
    return best


def _cylinder(rng, radius, n=3000):
    """Points on a z-axis cylinder, seen relative to a point on its +x side."""
    a = rng.uniform(0, 2 * np.pi, n)
    z = rng.uniform(-0.05, 0.05, n)
    pts = np.stack([radius * np.cos(a), radius * np.sin(a), z], axis=1)
    return pts - np.array([radius, 0.0, 0.0]) + rng.normal(0, 2e-4, (n, 3))


@pytest.mark.parametrize("seed", range(12))
def test_same_radius_as_four_full_passes(seed: int) -> None:
    rng = np.random.default_rng(seed)
    args = (0.003, 0.006, 0.035, 0.25)
    cases = [
        (_cylinder(rng, rng.uniform(0.005, 0.03)), np.array([1.0, 0.0, 0.0])),
        (rng.uniform(-0.05, 0.05, (2000, 3)), rng.normal(size=3)),  # scattered: mostly inf
        (_cylinder(rng, 0.012) @ _rotation(rng).T, None),
    ]
    for rel, normal in cases:
        normal = _rotation(rng)[:, 0] if normal is None else normal / np.linalg.norm(normal)
        assert round_part_radius(rel, normal, *args) == _four_full_passes(rel, normal, *args)
    # points exactly on the prefilter's boundary (depth = max_depth, offset = max_depth)
    edge = np.array([[0.035, 0.0, 0.035], [0.035, 0.003, 0.0], [0.0351, 0.0, 0.0]])
    rel = np.concatenate([_cylinder(rng, 0.02), -edge[:, [0, 2, 1]]])
    n = np.array([1.0, 0.0, 0.0])
    assert round_part_radius(rel, n, *args) == _four_full_passes(rel, n, *args)


def _rotation(rng) -> np.ndarray:
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q


def test_quartiles_are_numpys_percentiles_to_the_bit() -> None:
    rng = np.random.default_rng(0)
    for n in [*range(1, 40), 97, 256, 1001]:
        for values in (rng.uniform(0.001, 0.05, n), rng.integers(0, 4, n) * 0.01):
            assert _quartiles(values) == tuple(np.percentile(values, [25, 50, 75]))
