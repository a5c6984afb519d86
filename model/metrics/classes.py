"""The class-level metrics: confusion counts pooled over the samples of each affordance.

Notation and sources (``[OpenAD]``, ...) as in :mod:`affsim.model.metrics`.

**Class level** [OpenAD], on the binary per-question masks: for each class
``c`` the counts of *all* samples that ask for ``c`` are summed (pooled).

* ``IoU_c = TP_c / (TP_c + FP_c + FN_c)``; a class whose samples have no TP,
  FP or FN scores 0 (OpenAD divides by ``union + 1e-6``; affsim takes the
  limit, 0, without the 1e-6 relative bias, so a perfect class is exactly 1).
  ``mIoU^c`` is the mean of ``IoU_c`` over the classes.
* ``mAcc^c``: the mean over classes of ``TP_c / GT_c`` (OpenAD's "avg class
  acc"); 0 for a class whose samples have no region point.
* ``Acc^c``: point accuracy pooled over every point of every sample,
  ``sum (TP + TN) / sum N`` (OpenAD's "point accuracy", ``total_correct /
  total_seen``).  OpenAD skips nothing, so here an empty prediction's true
  negatives are correct points, unlike in ``mAcc^i``.
* Which classes are averaged: OpenAD averages over its fixed class list, and
  its test splits contain every class.  affsim averages over the classes that
  have at least one sample in the evaluated set (the same whenever every class
  occurs) and reports a class without a sample as NaN (``None`` in JSON), so
  that a subset of affordances (e.g. one category, or the real shapes) is not
  dragged down by zeros for classes it never asks about.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from affsim import vocab
from affsim.model.metrics.counts import Counts, nanmean, ratio


@dataclass(frozen=True)
class ClassLevel:
    """The class-level metrics [OpenAD] (fractions).

    Attributes:
        miou: mIoU^c, mean over present classes of pooled IoU_c (0 for a class
            with no TP, FP or FN).
        acc: Acc^c, point accuracy pooled over every point, sum (TP + TN) / sum N.
        macc: mAcc^c, mean over present classes of TP_c / GT_c (0 for GT_c = 0).
        iou_per_class: (18,) IoU_c in vocab order; NaN for a class with no sample.
        acc_per_class: (18,) TP_c / GT_c; NaN for a class with no sample.
        n_per_class: (18,) samples asking for each class.
    """

    miou: float
    acc: float
    macc: float
    iou_per_class: np.ndarray = field(repr=False)
    acc_per_class: np.ndarray = field(repr=False)
    n_per_class: np.ndarray = field(repr=False)


def class_level(counts: Counts, classes: np.ndarray) -> ClassLevel:
    """Class-level IoU and accuracy with points pooled per class [OpenAD].

    Args:
        counts: per-sample counts, (B,) each, with ``tn`` (see :func:`confusion_counts`).
        classes: (B,) int class index of each sample (vocab order, 0..17).

    Returns:
        ClassLevel; classes without a sample are NaN and excluded from the means.
    """
    k = vocab.NUM_AFFORDANCES
    cls = np.asarray(classes, dtype=np.int64)
    if cls.shape != counts.tp.shape:
        raise ValueError(f"classes has shape {cls.shape}, expected {counts.tp.shape}")
    if cls.size and (cls.min() < 0 or cls.max() >= k):
        raise ValueError(f"class indices must be in [0, {k}), got range [{cls.min()}, {cls.max()}]")
    n_points = counts.n
    n = np.bincount(cls, minlength=k)
    tp = np.bincount(cls, weights=counts.tp, minlength=k)
    fp = np.bincount(cls, weights=counts.fp, minlength=k)
    fn = np.bincount(cls, weights=counts.fn, minlength=k)
    present = n > 0
    iou_c = np.where(present, ratio(tp, tp + fp + fn, empty=0.0), math.nan)
    acc_c = np.where(present, ratio(tp, tp + fn, empty=0.0), math.nan)
    total = n_points.sum()
    acc = float((counts.tp.sum() + counts.tn.sum()) / total) if total > 0 else math.nan
    return ClassLevel(
        miou=nanmean(iou_c),
        acc=acc,
        macc=nanmean(acc_c),
        iou_per_class=iou_c,
        acc_per_class=acc_c,
        n_per_class=n,
    )
