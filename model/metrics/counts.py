"""Binary masks from scores, and their confusion counts per sample.

Also the checks and the arithmetic the other metric modules share: a mask
check, a threshold check, a division that is a fixed value where the
denominator is 0, and a mean over the finite values.  Notation and sources
(``[ADLLM]``, ...) as in :mod:`affsim.model.metrics`.

Binary masks come from scores by ``scores >= threshold`` (0.5 by default):
``>=`` so that a hard 0/1 prediction is its own mask at any threshold in
(0, 1], and so that aIoU's threshold 0 selects every point, as in 3DAN.  (The
released 3D-ADLLM ``generate`` binarises ``sigmoid > 0.4``; pass
``threshold=0.4`` to reproduce it, which differs only for a score of exactly
0.4.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from affsim.checks import check_scores

DEFAULT_THRESHOLD = 0.5


# --------------------------------------------------------------- validation


def check_mask(mask: np.ndarray, shape: tuple[int, ...], name: str = "gt") -> np.ndarray:
    """The boolean mask ``mask``, checked to have ``shape`` (a 0/1 array is converted).

    Raises:
        ValueError: on another shape, or values other than 0 and 1.
    """
    m = np.asarray(mask)
    if m.shape != shape:
        raise ValueError(f"{name} has shape {m.shape}, expected {shape}")
    if m.dtype != np.bool_:
        if not np.all((m == 0) | (m == 1)):
            raise ValueError(f"{name} must be a boolean mask (or 0/1), got dtype {m.dtype}")
        m = m.astype(bool)
    return m


def check_threshold(threshold: float) -> float:
    """``threshold`` as a float, checked to be in [0, 1].

    Raises:
        ValueError: if it is outside [0, 1].
    """
    t = float(threshold)
    if not 0.0 <= t <= 1.0:
        raise ValueError(f"threshold must be in [0, 1], got {threshold!r}")
    return t


def binarize(scores: np.ndarray, threshold: float = DEFAULT_THRESHOLD) -> np.ndarray:
    """The predicted mask ``scores >= threshold``.

    Args:
        scores: (..., N) floats in [0, 1].
        threshold: in [0, 1].

    Returns:
        (..., N) bool.
    """
    return check_scores(scores) >= check_threshold(threshold)


# ------------------------------------------------------- binary, per sample


@dataclass(frozen=True)
class Counts:
    """Confusion counts of predicted vs. ground-truth masks, one per sample.

    Attributes:
        tp, fp, fn: (B,) int64.
        tn: (B,) int64, or None for counts built without it (then the metrics
            that need the number of points, point accuracy and ``Acc^c``, raise).
    """

    tp: np.ndarray
    fp: np.ndarray
    fn: np.ndarray
    tn: np.ndarray | None = None

    @property
    def gt(self) -> np.ndarray:
        """(B,) points in the ground-truth region."""
        return self.tp + self.fn

    @property
    def pred(self) -> np.ndarray:
        """(B,) points in the predicted region."""
        return self.tp + self.fp

    @property
    def n(self) -> np.ndarray:
        """(B,) points of each sample."""
        if self.tn is None:
            raise ValueError(
                "these Counts have no tn, so no point count: build them with confusion_counts"
            )
        return self.tp + self.fp + self.fn + self.tn


def confusion_counts(pred: np.ndarray, gt: np.ndarray) -> Counts:
    """TP, FP, FN and TN of each row.

    Args:
        pred: (B, N) or (N,) bool predicted masks.
        gt: same shape, bool ground-truth masks.

    Returns:
        Counts with (B,) arrays ((1,) for 1-D input).
    """
    p = np.atleast_2d(np.asarray(pred, dtype=bool))
    g = np.atleast_2d(check_mask(gt, np.asarray(pred).shape))
    if p.ndim != 2:
        raise ValueError(f"masks must be (B, N) or (N,), got shape {np.asarray(pred).shape}")
    tp = np.sum(p & g, axis=-1, dtype=np.int64)
    fp = np.sum(p & ~g, axis=-1, dtype=np.int64)
    fn = np.sum(~p & g, axis=-1, dtype=np.int64)
    tn = np.sum(~p & ~g, axis=-1, dtype=np.int64)
    return Counts(tp, fp, fn, tn)


def ratio(num: np.ndarray, den: np.ndarray, empty: float) -> np.ndarray:
    """``num / den`` element-wise, ``empty`` where ``den <= 0`` (float64, broadcast)."""
    num = np.asarray(num, dtype=np.float64)
    den = np.asarray(den, dtype=np.float64)
    out = np.full(np.broadcast(num, den).shape, empty, dtype=np.float64)
    np.divide(num, den, out=out, where=den > 0)
    return out


def nanmean(x: np.ndarray) -> float:
    """Mean of the finite values of ``x``; NaN if there is none."""
    x = np.asarray(x, dtype=np.float64)
    x = x[np.isfinite(x)]
    return float(x.mean()) if x.size else math.nan
