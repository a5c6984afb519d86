"""Does a model read the question?  Two pure measures on predicted masks.

For an item (a cloud, its asked affordance ``a`` and ground-truth region) take
another affordance ``b`` of the same shape that is present in the same view
(:func:`swap_affordance`, drawn deterministically from the item's index) and
ask the model about ``b`` instead (the *swapped* question).  Then:

* **mask overlap** (:func:`mask_overlap`): the IoU between the masks predicted
  for ``a`` and for ``b`` on the same cloud, beside the same IoU of the
  ground-truth regions of ``a`` and ``b``.  A model that ignores the question
  predicts the same mask for both: overlap 1.0 (100 %).  Two identical masks,
  both empty ones included, overlap 1 (the measure asks "same mask?", not "good
  mask?").
* **swapped mIoU** (:func:`question_sensitivity`): the mIoU of the masks
  predicted for the swapped questions, scored against the *original* region
  ``a``, beside the unswapped mIoU on the same items.  A model that reads the
  question falls towards the overlap of the two true regions; one that ignores
  it keeps its unswapped mIoU exactly.

Both mIoUs (class level ``mIoU^c`` and instance level ``mIoU^i``) come from
:mod:`affsim.model.metrics` (``confusion_counts``, ``class_level``,
``instance_level``), so they follow the suite's metric conventions.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from affsim import vocab
from affsim.model.metrics import (
    DEFAULT_THRESHOLD,
    binarize,
    class_level,
    confusion_counts,
    instance_level,
)


def mask_overlap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per-row IoU of two sets of boolean masks; identical rows (both empty too) give 1.

    Args:
        a, b: (B, N) or (N,) bool.

    Returns:
        (B,) float64 in [0, 1] ((1,) for 1-D input).
    """
    x = np.atleast_2d(np.asarray(a, dtype=bool))
    y = np.atleast_2d(np.asarray(b, dtype=bool))
    if x.shape != y.shape or x.ndim != 2:
        raise ValueError(f"masks must have the same (B, N) shape, got {x.shape} and {y.shape}")
    inter = (x & y).sum(-1)
    union = (x | y).sum(-1)
    return np.where(union > 0, inter / np.maximum(union, 1), 1.0)


def swap_affordance(affordance: str, present: Sequence[str], index: int) -> str | None:
    """The affordance a swapped question asks about: another of ``present``, by ``index``.

    Args:
        affordance: the item's own affordance.
        present: the affordances of the shape present in the item's view (any order).
        index: the item's position (makes the choice deterministic and spreads it).

    Returns:
        One of ``present`` other than ``affordance`` (sorted, then ``index``
        modulo their number), or None if there is no other.
    """
    others = sorted(set(present) - {affordance})
    return others[index % len(others)] if others else None


@dataclass(frozen=True)
class Sensitivity:
    """Question sensitivity of one predictor on one set of items (fractions).

    Attributes:
        n: items with another affordance present in their view.
        overlap: mean IoU between the masks predicted for own and swapped questions.
        overlap_gt: mean IoU between the two ground-truth regions.
        miou_c, miou_i: unswapped mIoU^c and mIoU^i on these items.
        swapped_miou_c, swapped_miou_i: the same for the swapped questions,
            scored against each item's own region.
    """

    n: int
    overlap: float
    overlap_gt: float
    miou_c: float
    miou_i: float
    swapped_miou_c: float
    swapped_miou_i: float

    def as_dict(self) -> dict:
        return asdict(self)


def question_sensitivity(
    own_scores: np.ndarray,
    swapped_scores: np.ndarray,
    own_gt: np.ndarray,
    swapped_gt: np.ndarray,
    affordances: Sequence[str],
    categories: Sequence[str],
    *,
    threshold: float = DEFAULT_THRESHOLD,
) -> Sensitivity:
    """Overlap and swapped mIoU of a predictor on B items.

    Args:
        own_scores: (B, N) scores for each item's own question.
        swapped_scores: (B, N) scores for its swapped question.
        own_gt: (B, N) bool region of the item's own affordance.
        swapped_gt: (B, N) bool region of the swapped affordance.
        affordances: B own affordances (the classes of mIoU^c).
        categories: B categories.
        threshold: mask = scores >= threshold.
    """
    own = np.asarray(own_scores, dtype=np.float32)
    swapped = np.asarray(swapped_scores, dtype=np.float32)
    g, h = np.asarray(own_gt, dtype=bool), np.asarray(swapped_gt, dtype=bool)
    if not (own.shape == swapped.shape == g.shape == h.shape) or own.ndim != 2:
        raise ValueError(
            f"scores and masks must all be (B, N): {own.shape}, {swapped.shape}, {g.shape}, {h.shape}"
        )
    if own.shape[0] == 0:
        nan = float("nan")
        return Sensitivity(0, nan, nan, nan, nan, nan, nan)
    miou_c, miou_i = _mious_at(own, g, affordances, categories, threshold)
    sw_c, sw_i = _mious_at(swapped, g, affordances, categories, threshold)
    return Sensitivity(
        n=int(own.shape[0]),
        overlap=float(mask_overlap(own >= threshold, swapped >= threshold).mean()),
        overlap_gt=float(mask_overlap(g, h).mean()),
        miou_c=miou_c,
        miou_i=miou_i,
        swapped_miou_c=sw_c,
        swapped_miou_i=sw_i,
    )


def _mious_at(
    scores: np.ndarray,
    gt: np.ndarray,
    affordances: Sequence[str],
    categories: Sequence[str],
    threshold: float,
) -> tuple[float, float]:
    """(mIoU^c, mIoU^i) of binarised scores, by :mod:`affsim.model.metrics`' definitions."""
    if len(affordances) != len(gt) or len(categories) != len(gt):
        raise ValueError(
            f"{len(gt)} items but {len(affordances)} affordances and {len(categories)} categories"
        )
    counts = confusion_counts(binarize(scores, threshold), gt)
    classes = np.array([vocab.affordance_index(a) for a in affordances], dtype=np.int64)
    return class_level(counts, classes).miou, instance_level(counts).miou
