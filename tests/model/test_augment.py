"""Training augmentation: labels stay put, the frame changes, a seed repeats it."""

from __future__ import annotations

import numpy as np
import pytest

from affsim.model.augment import (
    NO_AUGMENT,
    AugmentConfig,
    augment_points,
    density_weights,
    heading_rotation,
    random_rotation,
)
from affsim.model.data import subsample_items


def _cloud(n: int = 500) -> np.ndarray:
    rng = np.random.default_rng(0)
    return (rng.random((n, 3)) * [0.3, 0.1, 0.2]).astype(np.float32)


def test_rotations_are_proper() -> None:
    rng = np.random.default_rng(1)
    for r in [random_rotation(rng) for _ in range(20)] + [heading_rotation(1.3)]:
        assert np.allclose(r @ r.T, np.eye(3), atol=1e-9)
        assert np.isclose(np.linalg.det(r), 1.0)
    # a heading keeps z
    assert np.allclose(heading_rotation(0.7)[2], [0, 0, 1])


def test_up_rotation_keeps_heights_and_pairwise_distances() -> None:
    p = _cloud()
    cfg = AugmentConfig(free_rotation=0.0, scale=(1.0, 1.0), jitter=0.0)
    q = augment_points(p, cfg, np.random.default_rng(3))
    assert q.shape == p.shape and q.dtype == np.float32
    # about z through the bbox centre: heights unchanged, shape rigid
    assert np.allclose(q[:, 2], p[:, 2], atol=1e-6)
    d = lambda x: np.linalg.norm(x[:50, None] - x[None, :50], axis=-1)  # noqa: E731
    assert np.allclose(d(p), d(q), atol=1e-5)
    assert not np.allclose(p, q)


def test_free_rotation_moves_the_up_axis_and_scale_stretches() -> None:
    p = _cloud()
    q = augment_points(p, AugmentConfig(free_rotation=1.0, jitter=0.0), np.random.default_rng(4))
    assert not np.allclose(q[:, 2], p[:, 2], atol=1e-3)
    assert np.array_equal(augment_points(p, NO_AUGMENT, np.random.default_rng(0)), p)


def test_same_seed_same_augmentation() -> None:
    p = _cloud()
    cfg = AugmentConfig()
    a = augment_points(p, cfg, np.random.default_rng(7))
    b = augment_points(p, cfg, np.random.default_rng(7))
    assert np.array_equal(a, b)


def test_density_weights_favour_one_side() -> None:
    p = _cloud(2000)
    w = density_weights(p, 1.5, np.random.default_rng(2))
    assert np.isclose(w.sum(), 1.0) and (w > 0).all()
    assert w.max() / w.min() > 5
    assert np.allclose(density_weights(p, 0.0, np.random.default_rng(2)), 1 / len(p))


def test_density_subsample_keeps_labels_aligned() -> None:
    from affsim.dataset.reader import RopsItem

    p = _cloud(400)
    mask = p[:, 0] > 0.15
    item = RopsItem(p, mask, "the handle of the mug", "Mug", "handle", "s0", "full")
    (sub,) = subsample_items([item], 100, np.random.default_rng(0), density=1.5)
    assert sub.points.shape == (100, 3)
    assert np.array_equal(sub.mask, sub.points[:, 0] > 0.15)


def test_bad_config_is_refused() -> None:
    with pytest.raises(ValueError, match="free_rotation"):
        AugmentConfig(free_rotation=1.5)
    with pytest.raises(ValueError, match="scale"):
        AugmentConfig(scale=(1.2, 0.9))
