"""Affordance segmentation metrics: pure numpy, no torch.

Every metric follows a released evaluator, named beside it below; where affsim
has to depart from one (a case the original cannot meet), the departure is
stated.  Sources (repository, path):

* ``[ADLLM]`` iLearn-Lab/ICLR25-3D_ADLLM, ``evaluators/affordance_eval.py``
  (``affordance_acc``, the evaluator every config in ``configs/eval`` and
  ``configs/phi_train`` names).  Its sibling ``evaluators/affap_eval.py`` is
  not used by any config; its ``aff_eval.py`` only dumps predictions "to align
  with OpenAD's Over_all_data metrics", and the script that turns that dump
  into the class-level table is not released, so the class level follows:
* ``[OpenAD]`` Fsoft-AIC/Open-Vocabulary-Affordance-Detection-in-3D-Point-Clouds,
  ``utils/eval.py`` (mIoU, Acc, mAcc pooled over the points of a split).
* ``[3DAN]`` Gorilla-Lab-SCUT/AffordanceNet, ``utils/eval.py`` (AP, AUC, aIoU, MSE).
* ``[LASO]`` yl3800/LASO, ``eval_lyc.py`` (SIM, MAE; its aIoU and AUC as in 3DAN).

Notation: one sample is one (cloud, question) pair with N points, a binary
region GT and a binary prediction P (``scores >= threshold``); TP, FP, FN, TN
count its points.  There are 18 classes, the affordances of
:data:`affsim.vocab.AFFORDANCES`, and no "none" / background class: a point
outside the asked region is a negative of that sample.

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
  region (sklearn raises there).  Aggregation [3DAN]: the ``nanmean`` over the
  samples of each affordance, then the mean over affordances that have a value.
* MSE [3DAN]: squared error against the soft ground truth pooled over every
  point of every sample (3DAN sums the per-affordance means of its 18 columns;
  an affsim sample asks for one affordance, so there is one term).
* SIM [LASO]: per sample ``sum_i min(p_i / (sum p + 1e-12), q_i / (sum q +
  1e-12))`` against the soft ground truth, then the mean over samples.
* MAE [LASO]: per sample ``mean_i |p_i - q_i|``, then the mean over samples
  (not pooled over points: a sample weighs the same whatever its N).

Binary masks come from scores by ``scores >= threshold`` (0.5 by default):
``>=`` so that a hard 0/1 prediction is its own mask at any threshold in
(0, 1], and so that aIoU's threshold 0 selects every point, as in 3DAN.  (The
released 3D-ADLLM ``generate`` binarises ``sigmoid > 0.4``; pass
``threshold=0.4`` to reproduce it, which differs only for a score of exactly
0.4.)

All values are fractions in [0, 1] (MSE, MAE are mean errors of scores in
[0, 1]); :func:`affsim.model.evaluation.format_tables` shows percentages.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from affsim import vocab
from affsim.checks import check_scores
from affsim.io import jsonable

DEFAULT_THRESHOLD = 0.5
# aIoU thresholds of the released 3D AffordanceNet utils/eval.py and LASO eval_lyc.py.
AFFORDANCENET_CODE_THRESHOLDS: np.ndarray = np.linspace(0.0, 1.0, 20)
AIOU_THRESHOLDS: np.ndarray = AFFORDANCENET_CODE_THRESHOLDS
# 3D AffordanceNet's paper text (Deng et al., CVPR 2021, Sec. 5): "gradually tune up the
# threshold from 0 to 0.99 with 0.01 step"; selectable, not the default.
AFFORDANCENET_PAPER_THRESHOLDS: np.ndarray = np.arange(100) / 100.0
SIM_EPS = 1e-12  # LASO's eps in SIM: an all-zero map normalises to zeros, not NaN


# --------------------------------------------------------------- validation


def _check_mask(mask: np.ndarray, shape: tuple[int, ...], name: str = "gt") -> np.ndarray:
    m = np.asarray(mask)
    if m.shape != shape:
        raise ValueError(f"{name} has shape {m.shape}, expected {shape}")
    if m.dtype != np.bool_:
        if not np.all((m == 0) | (m == 1)):
            raise ValueError(f"{name} must be a boolean mask (or 0/1), got dtype {m.dtype}")
        m = m.astype(bool)
    return m


def _check_threshold(threshold: float) -> float:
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
    return check_scores(scores) >= _check_threshold(threshold)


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
    g = np.atleast_2d(_check_mask(gt, np.asarray(pred).shape))
    if p.ndim != 2:
        raise ValueError(f"masks must be (B, N) or (N,), got shape {np.asarray(pred).shape}")
    tp = np.sum(p & g, axis=-1, dtype=np.int64)
    fp = np.sum(p & ~g, axis=-1, dtype=np.int64)
    fn = np.sum(~p & g, axis=-1, dtype=np.int64)
    tn = np.sum(~p & ~g, axis=-1, dtype=np.int64)
    return Counts(tp, fp, fn, tn)


def _ratio(num: np.ndarray, den: np.ndarray, empty: float) -> np.ndarray:
    num = np.asarray(num, dtype=np.float64)
    den = np.asarray(den, dtype=np.float64)
    out = np.full(np.broadcast(num, den).shape, empty, dtype=np.float64)
    np.divide(num, den, out=out, where=den > 0)
    return out


def iou(counts: Counts) -> np.ndarray:
    """Per-sample IoU ``TP / (TP + FP + FN)`` [ADLLM]; 0 for an empty prediction.

    An empty prediction on an empty region is 0 too (the released evaluator
    skips every empty prediction while counting it in the mean).

    Returns:
        (B,) float64.
    """
    return _ratio(counts.tp, counts.tp + counts.fp + counts.fn, empty=0.0)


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
    acc = _ratio(counts.tp + counts.tn, n, empty=0.0)
    return np.where(counts.pred > 0, acc, 0.0)


def precision(counts: Counts) -> np.ndarray:
    """Per-sample precision ``TP / (TP + FP)`` [ADLLM]; 0 for an empty prediction.

    Returns:
        (B,) float64.
    """
    return _ratio(counts.tp, counts.tp + counts.fp, empty=0.0)


def recall(counts: Counts) -> np.ndarray:
    """Per-sample recall ``TP / GT`` [ADLLM]; 0 for an empty region (or prediction).

    Returns:
        (B,) float64.
    """
    return _ratio(counts.tp, counts.gt, empty=0.0)


def _nanmean(x: np.ndarray) -> float:
    x = np.asarray(x, dtype=np.float64)
    x = x[np.isfinite(x)]
    return float(x.mean()) if x.size else math.nan


# ------------------------------------------------------------ class level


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
    iou_c = np.where(present, _ratio(tp, tp + fp + fn, empty=0.0), math.nan)
    acc_c = np.where(present, _ratio(tp, tp + fn, empty=0.0), math.nan)
    total = n_points.sum()
    acc = float((counts.tp.sum() + counts.tn.sum()) / total) if total > 0 else math.nan
    return ClassLevel(
        miou=_nanmean(iou_c),
        acc=acc,
        macc=_nanmean(acc_c),
        iou_per_class=iou_c,
        acc_per_class=acc_c,
        n_per_class=n,
    )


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


# ---------------------------------------------------- soft, one sample each


def _one_row(scores: np.ndarray, gt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s = check_scores(scores).ravel()
    g = _check_mask(gt, np.asarray(scores).shape).ravel()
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


# ------------------------------------------------------------ accumulation


@dataclass(frozen=True)
class SoftMetrics:
    """Soft-score metrics (fractions / mean errors).

    Aggregation follows each dataset's released code:

    * ``ap``, ``auc``, ``aiou`` (3D AffordanceNet, ``utils/eval.py``): per
      sample, then the mean over the samples of each affordance (samples with
      an empty region skipped), then the mean over affordances.
    * ``mse`` (3D AffordanceNet): squared error pooled over every point of
      every sample (one affordance per sample here, so no sum over classes).
    * ``sim`` (LASO, ``eval_lyc.py``): per sample, then the mean over samples.
    * ``mae`` (LASO): per-sample mean absolute error, then the mean over samples.

    ``mse``, ``sim`` and ``mae`` compare with the soft ground truth; ``ap``,
    ``auc`` and ``aiou`` with the binary region.
    """

    ap: float
    auc: float
    aiou: float
    mse: float
    sim: float
    mae: float


@dataclass(frozen=True)
class GroupRow:
    """Metrics of the samples of one affordance or one category.

    Attributes:
        n: samples in the group.
        iou: TP / (TP + FP + FN) pooled over the group's points (IoU_c for an
            affordance); 0 if there is no TP, FP or FN.
        acc: TP / GT pooled (TP_c / GT_c for an affordance); 0 if GT is empty.
        miou_i, mprec_i, mrec_i, map50_i: instance-level means over the group.
        ap, auc, aiou, sim, mae: per-sample values averaged over the group.
        mse: pooled over the group's points.
    """

    n: int
    iou: float
    acc: float
    miou_i: float
    mprec_i: float
    mrec_i: float
    map50_i: float
    ap: float
    auc: float
    aiou: float
    sim: float
    mse: float
    mae: float


@dataclass(frozen=True)
class SegmentationResult:
    """Everything :class:`SegmentationMetrics` computes.

    Attributes:
        threshold: the score threshold of the binary metrics.
        n_samples: samples seen.
        class_level, instance_level, soft: the headline numbers.
        per_affordance: all 18 affordances in vocab order (``n == 0`` and NaN
            for an affordance without samples).
        per_category: the categories seen, in vocab order.
        per_sample: per-sample arrays, (n_samples,) each, in input order
            (``iou``, ``accuracy``, ``precision``, ``recall``, ``ap``, ``auc``,
            ``aiou``, ``sim``, ``mae``, ``mse``, ``tp``, ``fp``, ``fn``, ``tn``).
    """

    threshold: float
    n_samples: int
    class_level: ClassLevel
    instance_level: InstanceLevel
    soft: SoftMetrics
    per_affordance: Mapping[str, GroupRow]
    per_category: Mapping[str, GroupRow]
    per_sample: Mapping[str, np.ndarray] = field(repr=False, compare=False)

    def as_dict(self, *, samples: bool = False) -> dict[str, Any]:
        """A JSON-able dict (NaN -> None); ``samples`` adds the per-sample arrays."""
        cl = self.class_level
        out: dict[str, Any] = {
            "threshold": self.threshold,
            "n_samples": self.n_samples,
            "class_level": {"miou": cl.miou, "acc": cl.acc, "macc": cl.macc},
            "instance_level": _dataclass_dict(self.instance_level),
            "soft": _dataclass_dict(self.soft),
            "per_affordance": {k: _dataclass_dict(v) for k, v in self.per_affordance.items()},
            "per_category": {k: _dataclass_dict(v) for k, v in self.per_category.items()},
        }
        if samples:
            out["per_sample"] = {k: v.tolist() for k, v in self.per_sample.items()}
        return jsonable(out)


def _dataclass_dict(obj: Any) -> dict[str, Any]:
    return {f.name: getattr(obj, f.name) for f in fields(obj)}


_SAMPLE_KEYS = ("iou", "accuracy", "precision", "recall", "ap", "auc", "aiou", "sim", "mae", "mse")


class SegmentationMetrics:
    """Accumulates batches of predictions and computes every metric at the end.

    Only per-sample statistics are kept (no point arrays), so memory grows
    with the number of samples, not points.

    Args:
        threshold: binary mask = ``scores >= threshold``.
        aiou_thresholds: the thresholds of aIoU (default :data:`AIOU_THRESHOLDS`,
            the released code's ``np.linspace(0, 1, 20)``).

    Example:
        >>> m = SegmentationMetrics()
        >>> m.update(scores, gt, soft, ["grasp"] * len(scores), ["Mug"] * len(scores))
        >>> m.compute().class_level.miou
    """

    def __init__(
        self,
        threshold: float = DEFAULT_THRESHOLD,
        aiou_thresholds: np.ndarray = AIOU_THRESHOLDS,
    ) -> None:
        self.threshold = _check_threshold(threshold)
        t = np.asarray(aiou_thresholds, dtype=np.float64).ravel()
        if t.size == 0 or t.min() < 0.0 or t.max() > 1.0:
            raise ValueError(f"aiou_thresholds must be non-empty and in [0, 1], got {t}")
        self.aiou_thresholds = t
        self.reset()

    def reset(self) -> None:
        """Forget every sample."""
        self._tp: list[np.ndarray] = []
        self._fp: list[np.ndarray] = []
        self._fn: list[np.ndarray] = []
        self._n_points: list[np.ndarray] = []
        self._sq: list[np.ndarray] = []  # per-sample sums of squared error (pooled MSE)
        self._abs: list[np.ndarray] = []  # per-sample sums of absolute error
        self._soft: dict[str, list[np.ndarray]] = {k: [] for k in ("ap", "auc", "aiou", "sim")}
        self._classes: list[int] = []
        self._categories: list[str] = []

    def __len__(self) -> int:
        return len(self._classes)

    def update(
        self,
        scores: np.ndarray,
        gt: np.ndarray,
        soft_gt: np.ndarray,
        affordances: Sequence[str],
        categories: Sequence[str],
    ) -> None:
        """Add a batch.

        Args:
            scores: (B, N) predicted scores in [0, 1].
            gt: (B, N) bool region of the asked affordance.
            soft_gt: (B, N) soft ground truth in [0, 1].
            affordances: B affordance names (canonical or 3D AffordanceNet file keys).
            categories: B category names.

        Raises:
            ValueError: on shapes that disagree, scores outside [0, 1] or unknown names.
        """
        s = check_scores(scores)
        if s.ndim != 2:
            raise ValueError(f"scores must be (B, N), got shape {s.shape}")
        g = _check_mask(gt, s.shape)
        q = check_scores(soft_gt, name="soft gt")
        if q.shape != s.shape:
            raise ValueError(f"soft gt has shape {q.shape}, expected {s.shape}")
        b = s.shape[0]
        if len(affordances) != b or len(categories) != b:
            raise ValueError(
                f"got {len(affordances)} affordances and {len(categories)} categories for {b} samples"
            )
        classes = [vocab.affordance_index(a) for a in affordances]
        cats = [vocab.canonical_category(c) for c in categories]
        counts = confusion_counts(s >= self.threshold, g)
        self._tp.append(counts.tp)
        self._fp.append(counts.fp)
        self._fn.append(counts.fn)
        self._n_points.append(np.full(b, s.shape[1], dtype=np.int64))
        self._sq.append(np.sum((s - q) ** 2, axis=1))
        self._abs.append(np.sum(np.abs(s - q), axis=1))
        self._soft["ap"].append(np.array([average_precision(s[i], g[i]) for i in range(b)]))
        self._soft["auc"].append(np.array([roc_auc(s[i], g[i]) for i in range(b)]))
        self._soft["aiou"].append(
            np.array([average_iou(s[i], g[i], self.aiou_thresholds) for i in range(b)])
        )
        self._soft["sim"].append(np.array([similarity(s[i], q[i]) for i in range(b)]))
        self._classes += classes
        self._categories += cats

    def compute(self) -> SegmentationResult:
        """All metrics of the samples seen so far."""

        def cat(parts: list[np.ndarray], dtype) -> np.ndarray:
            return np.concatenate(parts).astype(dtype) if parts else np.zeros(0, dtype)

        tp, fp, fn = cat(self._tp, np.int64), cat(self._fp, np.int64), cat(self._fn, np.int64)
        n_points = cat(self._n_points, np.int64)
        counts = Counts(tp, fp, fn, n_points - tp - fp - fn)
        sq, ab = cat(self._sq, np.float64), cat(self._abs, np.float64)
        soft = {k: cat(v, np.float64) for k, v in self._soft.items()}
        mae = _ratio(ab, n_points, math.nan)
        classes = np.asarray(self._classes, dtype=np.int64)
        cats = np.asarray(self._categories, dtype=object)
        per_sample = {
            "iou": iou(counts),
            "accuracy": accuracy(counts),
            "precision": precision(counts),
            "recall": recall(counts),
            **soft,
            "mae": mae,
            "mse": _ratio(sq, n_points, math.nan),
            "tp": counts.tp,
            "fp": counts.fp,
            "fn": counts.fn,
            "tn": counts.tn,
        }

        def group(sel: np.ndarray) -> GroupRow:
            c = Counts(counts.tp[sel], counts.fp[sel], counts.fn[sel], counts.tn[sel])
            inst = instance_level(c)
            gtp, gfp, gfn = c.tp.sum(), c.fp.sum(), c.fn.sum()
            n = int(sel.sum())
            return GroupRow(
                n=n,
                iou=float(_ratio(gtp, gtp + gfp + gfn, 0.0)) if n else math.nan,
                acc=float(_ratio(gtp, gtp + gfn, 0.0)) if n else math.nan,
                miou_i=inst.miou,
                mprec_i=inst.mprec,
                mrec_i=inst.mrec,
                map50_i=inst.map50,
                ap=_nanmean(soft["ap"][sel]),
                auc=_nanmean(soft["auc"][sel]),
                aiou=_nanmean(soft["aiou"][sel]),
                sim=_nanmean(soft["sim"][sel]),
                mse=float(_ratio(sq[sel].sum(), n_points[sel].sum(), math.nan)),
                mae=_nanmean(mae[sel]),
            )

        per_aff = {a: group(classes == i) for i, a in enumerate(vocab.AFFORDANCES)}
        per_cat = {c: group(cats == c) for c in vocab.CATEGORIES if np.any(cats == c)}
        # AffordanceNet: per-sample -> mean per affordance -> mean over affordances
        soft_metrics = SoftMetrics(
            ap=_nanmean([r.ap for r in per_aff.values()]),
            auc=_nanmean([r.auc for r in per_aff.values()]),
            aiou=_nanmean([r.aiou for r in per_aff.values()]),
            mse=float(_ratio(sq.sum(), n_points.sum(), math.nan)),
            sim=_nanmean(soft["sim"]),
            mae=_nanmean(mae),  # LASO: per-sample MAE, then the mean over samples
        )
        return SegmentationResult(
            threshold=self.threshold,
            n_samples=len(classes),
            class_level=class_level(counts, classes),
            instance_level=instance_level(counts),
            soft=soft_metrics,
            per_affordance=per_aff,
            per_category=per_cat,
            per_sample=per_sample,
        )
