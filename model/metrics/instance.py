"""The instance-level metrics: per-sample IoU, accuracy, precision, recall and their means.

Notation and sources (``[ADLLM]``, ...) as in :mod:`affsim.model.metrics`.

**Instance level** [ADLLM]: one value per sample, then the plain mean over all
samples (empty cases included, as values, never skipped).

* A sample with an **empty prediction** scores 0 in all five metrics: the
  evaluator skips it (``continue``) while still counting it in the divisor.
  So an empty prediction on an empty region is IoU 0 (not 1), and its
  accuracy is 0 (not ``TN / N``).
* ``mIoU^i``: ``TP / (TP + FP + FN)``.
* ``mAcc^i``: point accuracy ``(TP + TN) / N`` (``(pred == gt).mean()``).  A
  whole-object prediction scores ``GT / N``, the region's share of the points;
  a perfect one 1.
* ``mPrec^i``: ``TP / (TP + FP)``; 0 for an empty prediction.
* ``mRec^i``: ``TP / (TP + FN)``; 0 for an empty region (and, as above, for
  an empty prediction).
* ``mAP50^i``: the share of samples with IoU ``> 0.5`` (strict, as
  ``_iou > 0.5``).  ``affap_eval.py``'s unused ``ap50`` would count ``>= 0.5``.
* [ADLLM] averages per batch of 40 and then over batches (LAVIS'
  ``SmoothedValue.global_avg``); affsim takes the mean over samples, which is
  the same number whenever the batches are equal in size and does not depend
  on the batch size.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from affsim.model.metrics.counts import Counts, ratio


def iou(counts: Counts) -> np.ndarray:
    """Per-sample IoU ``TP / (TP + FP + FN)`` [ADLLM]; 0 for an empty prediction.

    An empty prediction on an empty region is 0 too (the released evaluator
    skips every empty prediction while counting it in the mean).

    Returns:
        (B,) float64.
    """
    return ratio(counts.tp, counts.tp + counts.fp + counts.fn, empty=0.0)


def accuracy(counts: Counts) -> np.ndarray:
    """Per-sample point accuracy ``(TP + TN) / N`` [ADLLM]; 0 for an empty prediction.

    The instance-level ``mAcc^i`` is its mean.  A whole-object prediction
    scores ``GT / N``.  An empty prediction scores 0, not ``TN / N``: the
    released evaluator skips it while counting it.

    Returns:
        (B,) float64.

    Raises:
        ValueError: if ``counts`` has no ``tn``.
    """
    n = counts.n  # raises without tn
    acc = ratio(counts.tp + counts.tn, n, empty=0.0)
    return np.where(counts.pred > 0, acc, 0.0)


def precision(counts: Counts) -> np.ndarray:
    """Per-sample precision ``TP / (TP + FP)`` [ADLLM]; 0 for an empty prediction.

    Returns:
        (B,) float64.
    """
    return ratio(counts.tp, counts.tp + counts.fp, empty=0.0)


def recall(counts: Counts) -> np.ndarray:
    """Per-sample recall ``TP / GT`` [ADLLM]; 0 for an empty region (or prediction).

    Returns:
        (B,) float64.
    """
    return ratio(counts.tp, counts.gt, empty=0.0)


# --------------------------------------------------------- instance level


@dataclass(frozen=True)
class InstanceLevel:
    """The instance-level metrics [ADLLM]: per-sample values, then the mean (fractions).

    Every sample counts, an empty prediction as 0 in all five.

    Attributes:
        miou: mIoU^i.
        macc: mAcc^i, mean point accuracy (TP + TN) / N.
        mprec: mPrec^i.
        mrec: mRec^i (an empty region counts as recall 0).
        map50: mAP50^i, share of samples with IoU > 0.5.
    """

    miou: float
    macc: float
    mprec: float
    mrec: float
    map50: float


def instance_level(counts: Counts) -> InstanceLevel:
    """Means over samples of per-sample IoU, accuracy, precision and recall [ADLLM].

    Args:
        counts: per-sample counts, (B,) each, with ``tn`` (see :func:`confusion_counts`).

    Returns:
        InstanceLevel (NaN everywhere for zero samples).
    """
    if counts.tp.size == 0:
        return InstanceLevel(math.nan, math.nan, math.nan, math.nan, math.nan)
    ious = iou(counts)
    return InstanceLevel(
        miou=float(ious.mean()),
        macc=float(accuracy(counts).mean()),
        mprec=float(precision(counts).mean()),
        mrec=float(recall(counts).mean()),
        map50=float(np.mean(ious > 0.5)),
    )
