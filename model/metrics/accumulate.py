"""Accumulate batches of predictions and compute every metric of the samples seen.

Per sample, by :mod:`~affsim.model.metrics.counts`,
:mod:`~affsim.model.metrics.instance`, :mod:`~affsim.model.metrics.classes`
and :mod:`~affsim.model.metrics.soft`; over samples, per affordance and per
category, here.  Sources (``[3DAN]``, ``[LASO]``) as in :mod:`affsim.model.metrics`.

**Soft scores over samples:**

* AP, AUC, aIoU [3DAN]: the ``nanmean`` over the samples of each
  affordance, then the mean over affordances that have a value.
* MSE [3DAN]: squared error against the soft ground truth pooled over every
  point of every sample (3DAN sums the per-affordance means of its 18 columns;
  an affsim sample asks for one affordance, so there is one term).
* SIM [LASO]: per sample, then the mean over samples.
* MAE [LASO]: per sample, then the mean over samples (not pooled over points:
  a sample weighs the same whatever its N).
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
from affsim.model.metrics.classes import ClassLevel, class_level
from affsim.model.metrics.counts import (
    DEFAULT_THRESHOLD,
    Counts,
    check_mask,
    check_threshold,
    confusion_counts,
    nanmean,
    ratio,
)
from affsim.model.metrics.instance import (
    InstanceLevel,
    accuracy,
    instance_level,
    iou,
    precision,
    recall,
)
from affsim.model.metrics.soft import (
    AIOU_THRESHOLDS,
    average_iou,
    average_precision,
    roc_auc,
    similarity,
)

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
        self.threshold = check_threshold(threshold)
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
        g = check_mask(gt, s.shape)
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
        mae = ratio(ab, n_points, math.nan)
        classes = np.asarray(self._classes, dtype=np.int64)
        cats = np.asarray(self._categories, dtype=object)
        per_sample = {
            "iou": iou(counts),
            "accuracy": accuracy(counts),
            "precision": precision(counts),
            "recall": recall(counts),
            **soft,
            "mae": mae,
            "mse": ratio(sq, n_points, math.nan),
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
                iou=float(ratio(gtp, gtp + gfp + gfn, 0.0)) if n else math.nan,
                acc=float(ratio(gtp, gtp + gfn, 0.0)) if n else math.nan,
                miou_i=inst.miou,
                mprec_i=inst.mprec,
                mrec_i=inst.mrec,
                map50_i=inst.map50,
                ap=nanmean(soft["ap"][sel]),
                auc=nanmean(soft["auc"][sel]),
                aiou=nanmean(soft["aiou"][sel]),
                sim=nanmean(soft["sim"][sel]),
                mse=float(ratio(sq[sel].sum(), n_points[sel].sum(), math.nan)),
                mae=nanmean(mae[sel]),
            )

        per_aff = {a: group(classes == i) for i, a in enumerate(vocab.AFFORDANCES)}
        per_cat = {c: group(cats == c) for c in vocab.CATEGORIES if np.any(cats == c)}
        # AffordanceNet: per-sample -> mean per affordance -> mean over affordances
        soft_metrics = SoftMetrics(
            ap=nanmean([r.ap for r in per_aff.values()]),
            auc=nanmean([r.auc for r in per_aff.values()]),
            aiou=nanmean([r.aiou for r in per_aff.values()]),
            mse=float(ratio(sq.sum(), n_points.sum(), math.nan)),
            sim=nanmean(soft["sim"]),
            mae=nanmean(mae),  # LASO: per-sample MAE, then the mean over samples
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
