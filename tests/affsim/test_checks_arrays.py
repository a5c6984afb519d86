"""affsim.checks' array checks: one check of clouds and of per-point scores."""

from __future__ import annotations

import numpy as np
import pytest

from affsim.checks import check_cloud, check_scores


def test_check_cloud() -> None:
    p = check_cloud([[0, 0, 0], [1, 2, 3]])
    assert p.dtype == np.float64 and p.shape == (2, 3)
    with pytest.raises(ValueError, match=r"points must have shape \(N, 3\), got \(3,\)"):
        check_cloud([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="empty point cloud"):
        check_cloud(np.zeros((0, 3)))
    with pytest.raises(
        ValueError, match=r"contact points contain NaN or inf in 1 rows \(first: \[1\]\)"
    ):
        check_cloud([[0, 0, 0], [np.nan, 0, 0]], "contact points")


def test_check_scores_returns_a_new_array_of_the_dtype() -> None:
    raw = np.array([0.0, 0.25, 1.0], np.float32)
    s = check_scores(raw, (3,), dtype=np.float32)
    assert s.dtype == np.float32 and np.array_equal(s, raw) and s is not raw
    assert check_scores(np.array([True, False])).dtype == np.float64
    assert check_scores(np.zeros((2, 0))).shape == (2, 0)  # empty: nothing to range-check


@pytest.mark.parametrize(
    ("kwargs", "scores", "match"),
    [
        ({"shape": (4,)}, np.zeros(3), r"^scores must have shape \(4,\), got \(3,\)$"),
        (
            {"shape": (1, 4), "source": "M.predict_batch"},
            np.zeros((1, 3)),
            r"^M\.predict_batch returned shape \(1, 3\), expected \(1, 4\)$",
        ),
        ({}, np.array([0, 1]), r"^scores must be floats in \[0, 1\], got dtype int64$"),
        ({"bools": False}, np.array([True]), r"got dtype bool"),
        (
            {"source": "predictor"},
            np.array([0.5, 1.5]),
            r"^predictor scores must be finite and in \[0, 1\], got range \[0\.5, 1\.5\]$",
        ),
        (
            {"name": "soft gt"},
            np.array([0.5, np.nan]),
            r"^soft gt must be finite and in \[0, 1\], got range \[0\.5, 0\.5\] and 1 NaN or inf",
        ),
        ({}, np.array([np.inf]), r"got no finite value and 1 NaN or inf values$"),
    ],
)
def test_check_scores_errors_name_what_is_wrong(kwargs: dict, scores, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        check_scores(scores, **kwargs)


def test_integers_and_tolerance_are_opt_in() -> None:
    assert check_scores(np.array([0, 1]), integers=True).tolist() == [0.0, 1.0]
    s = check_scores(np.array([-1e-7, 1 + 1e-7]), tolerance=1e-6)
    assert s.tolist() == [0.0, 1.0]  # clipped, not refused
    with pytest.raises(ValueError, match="in \\[0, 1\\]"):
        check_scores(np.array([-1e-5]), tolerance=1e-6)
    with pytest.raises(ValueError, match="in \\[0, 1\\]"):
        check_scores(np.array([1 + 1e-7]))
