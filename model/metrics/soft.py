"""Soft-score metrics of one sample: AP, AUC, aIoU, SIM, MAE and MSE of its scores.

Notation and sources (``[3DAN]``, ``[LASO]``) as in :mod:`affsim.model.metrics`;
how :class:`~affsim.model.metrics.accumulate.SegmentationMetrics` aggregates
them over samples is stated in :mod:`affsim.model.metrics.accumulate`.

**Soft scores** (from the scores, not the binary mask):

* AP [3DAN]: sklearn's ``average_precision_score`` per sample, against the
  binary region passed in (3DAN's is its soft label ``>= 0.5``, which is how
  affsim imports AffordanceNet shapes).  AUC [3DAN, LASO]: ``roc_auc_score`` per sample.
  aIoU [3DAN, LASO]: per sample, the mean over thresholds ``t`` of
  ``IoU(scores >= t, GT)`` with the released code's thresholds
  ``np.linspace(0, 1, 20)`` (:data:`AIOU_THRESHOLDS`; the 3DAN paper's text
  says 0 to 0.99 in 0.01 steps, :data:`AFFORDANCENET_PAPER_THRESHOLDS`).  A
  sample with an empty region has no AP, AUC or aIoU (NaN, skipped by the
  ``nanmean``), as in both codes; AUC is also NaN when every point is in the
  region (sklearn raises there).
* MSE [3DAN]: squared error against the soft ground truth.
* SIM [LASO]: per sample ``sum_i min(p_i / (sum p + 1e-12), q_i / (sum q +
  1e-12))`` against the soft ground truth.
* MAE [LASO]: per sample ``mean_i |p_i - q_i|``.
"""

from __future__ import annotations

import math

import numpy as np

from affsim.checks import check_scores
from affsim.model.metrics.counts import check_mask

# aIoU thresholds of the released 3D AffordanceNet utils/eval.py and LASO eval_lyc.py.
AFFORDANCENET_CODE_THRESHOLDS: np.ndarray = np.linspace(0.0, 1.0, 20)
AIOU_THRESHOLDS: np.ndarray = AFFORDANCENET_CODE_THRESHOLDS
# 3D AffordanceNet's paper text (Deng et al., CVPR 2021, Sec. 5): "gradually tune up the
# threshold from 0 to 0.99 with 0.01 step"; selectable, not the default.
AFFORDANCENET_PAPER_THRESHOLDS: np.ndarray = np.arange(100) / 100.0
SIM_EPS = 1e-12  # LASO's eps in SIM: an all-zero map normalises to zeros, not NaN


# ---------------------------------------------------- soft, one sample each


def _one_row(scores: np.ndarray, gt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s = check_scores(scores).ravel()
    g = check_mask(gt, np.asarray(scores).shape).ravel()
    return s, g


def average_precision(scores: np.ndarray, gt: np.ndarray) -> float:
    """Average precision of one sample's scores against its binary region.

    sklearn's ``average_precision_score``: ``sum_n (R_n - R_{n-1}) P_n`` over
    the distinct score values taken as thresholds, high to low (no
    interpolation).  3D AffordanceNet computes it per sample (``utils/eval.py``).

    Args:
        scores: (N,) floats in [0, 1].
        gt: (N,) bool.

    Returns:
        AP in [0, 1]; NaN if the region is empty.
    """
    s, g = _one_row(scores, gt)
    n_pos = int(g.sum())
    if n_pos == 0:
        return math.nan
    order = np.argsort(-s, kind="stable")
    s, g = s[order], g[order]
    # the last index of each run of equal scores: one threshold per distinct value
    ends = np.r_[np.flatnonzero(np.diff(s)), s.size - 1]
    tps = np.cumsum(g)[ends]
    prec = tps / (ends + 1.0)
    rec = tps / n_pos
    return float(np.sum(np.diff(rec, prepend=0.0) * prec))


def average_ranks(x: np.ndarray) -> np.ndarray:
    """1-based ranks of ``x``, ties given the mean of the ranks they span.

    Args:
        x: (N,) numbers.

    Returns:
        (N,) float64.
    """
    x = np.asarray(x).ravel()
    order = np.argsort(x, kind="stable")
    xs = x[order]
    starts = np.r_[0, np.flatnonzero(np.diff(xs)) + 1]
    ends = np.r_[starts[1:], xs.size]
    ranks = np.empty(xs.size, dtype=np.float64)
    ranks[order] = np.repeat((starts + 1 + ends) / 2.0, ends - starts)
    return ranks


def roc_auc(scores: np.ndarray, gt: np.ndarray) -> float:
    """Area under the ROC curve of one sample (Mann-Whitney U from average ranks).

    A perfect ranking is 1, a reversed one 0, all scores tied 0.5: sklearn's
    ``roc_auc_score``, which 3D AffordanceNet and LASO call per sample.

    Args:
        scores: (N,) floats in [0, 1].
        gt: (N,) bool.

    Returns:
        AUC in [0, 1]; NaN if the sample has no positive or no negative point.
    """
    s, g = _one_row(scores, gt)
    n_pos = int(g.sum())
    n_neg = g.size - n_pos
    if n_pos == 0 or n_neg == 0:
        return math.nan
    rank_sum = average_ranks(s)[g].sum()
    return float((rank_sum - n_pos * (n_pos + 1) / 2.0) / (n_pos * n_neg))


def average_iou(
    scores: np.ndarray, gt: np.ndarray, thresholds: np.ndarray = AIOU_THRESHOLDS
) -> float:
    """3D AffordanceNet's aIoU of one sample: the mean over thresholds of IoU(scores >= t, gt).

    Threshold 0 selects every point, so even a perfect hard prediction scores
    below 1 (by ``(1 - GT/N) / len(thresholds)``), as in the original.

    Args:
        scores: (N,) floats in [0, 1].
        gt: (N,) bool.
        thresholds: (T,) in [0, 1]; default the released code's
            ``np.linspace(0, 1, 20)`` (:data:`AIOU_THRESHOLDS`).

    Returns:
        aIoU in [0, 1]; NaN if the region is empty.
    """
    s, g = _one_row(scores, gt)
    n_pos = int(g.sum())
    if n_pos == 0:
        return math.nan
    t = np.asarray(thresholds, dtype=np.float64)
    # counts of scores >= t from sorted arrays: one searchsorted per threshold set
    n_pred = s.size - np.searchsorted(np.sort(s), t, side="left")
    tp = n_pos - np.searchsorted(np.sort(s[g]), t, side="left")
    return float(np.mean(tp / (n_pred + n_pos - tp)))


def similarity(pred: np.ndarray, target: np.ndarray, eps: float = SIM_EPS) -> float:
    """LASO's SIM (histogram intersection) of one sample.

    Each map is normalised to sum 1, then ``sum_i min(p_i, q_i)``.  Identical
    maps give 1, disjoint ones 0.

    Args:
        pred: (N,) scores in [0, 1].
        target: (N,) soft ground truth in [0, 1].
        eps: added to each sum (LASO: 1e-12), so an all-zero map gives 0.

    Returns:
        SIM in [0, 1].
    """
    p = check_scores(pred).ravel()
    q = check_scores(target, name="soft gt").ravel()
    if p.shape != q.shape:
        raise ValueError(f"pred has shape {p.shape}, soft gt {q.shape}")
    p = p / (p.sum() + eps)
    q = q / (q.sum() + eps)
    return float(np.minimum(p, q).sum())


def mean_absolute_error(pred: np.ndarray, target: np.ndarray) -> float:
    """Mean over points of ``|pred - target|`` (LASO's MAE) of one sample."""
    p = check_scores(pred).ravel()
    q = check_scores(target, name="soft gt").ravel()
    return float(np.mean(np.abs(p - q))) if p.size else math.nan


def mean_squared_error(pred: np.ndarray, target: np.ndarray) -> float:
    """Mean over points of ``(pred - target)^2`` (3D AffordanceNet's MSE) of one sample."""
    p = check_scores(pred).ravel()
    q = check_scores(target, name="soft gt").ravel()
    return float(np.mean((p - q) ** 2)) if p.size else math.nan
