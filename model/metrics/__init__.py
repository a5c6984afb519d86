"""Affordance segmentation metrics: pure numpy, no torch.

Every metric follows a released evaluator, named beside it in the module that
computes it; where affsim has to depart from one (a case the original cannot
meet), the departure is stated.  Sources (repository, path):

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

The package, one job per module, each with the conventions of the code it
holds: :mod:`~affsim.model.metrics.counts` (binary masks from scores and their
confusion counts), :mod:`~affsim.model.metrics.instance` (the instance level),
:mod:`~affsim.model.metrics.classes` (the class level),
:mod:`~affsim.model.metrics.soft` (soft scores of one sample) and
:mod:`~affsim.model.metrics.accumulate` (batches in, every metric out).

All values are fractions in [0, 1] (MSE, MAE are mean errors of scores in
[0, 1]); :func:`affsim.model.eval_tables.format_tables` shows percentages.
"""

from affsim.model.metrics.accumulate import (
    GroupRow,
    SegmentationMetrics,
    SegmentationResult,
    SoftMetrics,
)
from affsim.model.metrics.classes import ClassLevel, class_level
from affsim.model.metrics.counts import DEFAULT_THRESHOLD, Counts, binarize, confusion_counts
from affsim.model.metrics.instance import (
    InstanceLevel,
    accuracy,
    instance_level,
    iou,
    precision,
    recall,
)
from affsim.model.metrics.soft import (
    AFFORDANCENET_CODE_THRESHOLDS,
    AFFORDANCENET_PAPER_THRESHOLDS,
    AIOU_THRESHOLDS,
    SIM_EPS,
    average_iou,
    average_precision,
    average_ranks,
    mean_absolute_error,
    mean_squared_error,
    roc_auc,
    similarity,
)

__all__ = [
    "AFFORDANCENET_CODE_THRESHOLDS",
    "AFFORDANCENET_PAPER_THRESHOLDS",
    "AIOU_THRESHOLDS",
    "DEFAULT_THRESHOLD",
    "SIM_EPS",
    "ClassLevel",
    "Counts",
    "GroupRow",
    "InstanceLevel",
    "SegmentationMetrics",
    "SegmentationResult",
    "SoftMetrics",
    "accuracy",
    "average_iou",
    "average_precision",
    "average_ranks",
    "binarize",
    "class_level",
    "confusion_counts",
    "instance_level",
    "iou",
    "mean_absolute_error",
    "mean_squared_error",
    "precision",
    "recall",
    "roc_auc",
    "similarity",
]
